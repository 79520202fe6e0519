"""The checks of ``dvsc check`` that need numerics, and nothing that designs.

After the schema (:mod:`dvsc.project.schema`), :func:`feasibility` builds
the servo sections (blocks, baseline, disturbance models, sample files:
:mod:`dvsc.project.build_servo`), samples the plant, diagnoses it (zeros, PBH margins), solves the DVSC constraint
equations 2.42-2.47 from the three given values (and for every swept
alpha) and checks that the target filter's process noise reaches every mode
on the unit circle (else ``dlqe`` has no stabilizing solution). It designs
neither the target filter nor a hyperplane: on a 7-mode plant the crossover
search alone takes tens of seconds (issue 15.4). The family members are
checked by the schema (every perturbed value valid, the design model's size
kept); they are sampled at design time, where one that fails is reported by
name (sampling 400 members costs seconds, more than the whole check may).
Problems are worded in the file's terms (key paths, mode indices).
"""

from __future__ import annotations

import dataclasses
import math
from typing import Any

import numpy as np

from .._result import Result
from ..design import solve_constraints
from ..errors import DvscError, NumericalError
from ..lti import state_scaling
from .build import plant_of

__all__ = ["Feasibility", "feasibility", "unreached_modes"]

#: A scaled PBH value at or below this means the mode is lost (same threshold as the plant diagnostics).
PBH_LOST = 1e-10
#: A discrete mode counts as on the unit circle when ``| |z| - 1 | <=`` this: sampled integrators land at
#: exactly 1; 1e-9 also catches continuous poles a billionth of the sample rate from s = 0.
ON_CIRCLE = 1e-9
#: Two mode frequencies name the same mode when they agree to this (relative).
SAME_FREQUENCY = 1e-6
#: dvsc.dt and plant.ts are the same sample time when they agree to this (relative).
SAME_TS = 1e-12


@dataclasses.dataclass(frozen=True, repr=False)
class Feasibility(Result):
    """What the checks computed on their way.

    Attributes
    ----------
    plant : dvsc.pipeline.SampledPlant or None
    diagnostics : dvsc.pipeline.PlantDiagnostics or None
    parameters : dvsc.design.DvscParameters or None
    warnings, notes : tuple of str
    servo : dvsc.pipeline.servo_parts.ServoSetup or None
        The servo sections built (blocks, baseline, disturbance models, sample files).
    """

    plant: Any
    diagnostics: Any
    parameters: Any
    warnings: tuple = ()
    notes: tuple = ()
    servo: Any = dataclasses.field(default=None, metadata={"json": False})


def _first_line(exc: BaseException) -> str:
    s = str(exc).strip()
    return s.splitlines()[0] if s else type(exc).__name__


def _cnum(z: complex) -> str:
    z = complex(z)
    if z.imag == 0:
        return f"{z.real:.4g}"
    return f"{z.real:.4g}{z.imag:+.4g}j"


def unreached_modes(A: np.ndarray, M: np.ndarray, select: str) -> list[tuple[complex, float]]:
    """Modes of ``A`` that ``M`` does not reach (scaled PBH test), as ``(eigenvalue, PBH value)``.

    Parameters
    ----------
    A : (n, n) ndarray
    M : (n, m) ndarray
        Input (or, transposed, output) matrix.
    select : {"outside", "circle"}
        Modes with ``|z| >= 1`` or only those on the unit circle.

    Returns
    -------
    list of (complex, float)
        The modes whose PBH value is at most :data:`PBH_LOST`.
    """
    T = state_scaling(A, M, None)
    As = A * (1 / T)[:, None] * T[None, :]
    Ms = M / T[:, None]
    out = []
    for lam in np.linalg.eigvals(As):
        r = abs(lam)
        if (select == "circle" and abs(r - 1) > ON_CIRCLE) or (select == "outside" and r < 1 - ON_CIRCLE):
            continue
        P = np.hstack([As - lam * np.eye(A.shape[0]), Ms])
        s = np.linalg.svd(P, compute_uv=False)[-1] / max(np.linalg.norm(P, 2), np.finfo(float).tiny)
        if s <= PBH_LOST:
            out.append((complex(lam), float(s)))
    return out


def _mode_name(spec: Any, plant: Any, z: complex) -> str:
    """``the mode at z = 1, s = 0, 0 Hz: plant.modes[0]``: a discrete mode in the file's terms."""
    txt = f"the mode at z = {_cnum(z)}"
    if plant.continuous is not None and z != 0:
        s = np.log(complex(z)) / plant.ts
        hz = abs(s) / (2 * math.pi)
        txt += f", s = {_cnum(s)}, {hz:.4g} Hz"
        if spec.plant.kind == "modes":
            for i, m in enumerate(spec.plant.modes):
                if abs(hz - m.frequency_hz) <= SAME_FREQUENCY * max(1.0, m.frequency_hz):
                    txt += f": plant.modes[{i}]"
    return txt


def _noise_input(t: Any, plant: Any) -> np.ndarray:
    """``G Q^(1/2)``: the directions the target filter's process noise drives."""
    n = plant.n
    G = plant.B.copy() if t.G == "input" else np.array(t.G, float)
    if G.ndim == 1:
        G = np.diag(G)
    q = G.shape[1]
    Q = getattr(t, "Q", None)
    if Q is None or isinstance(Q, float):
        Qm = (1.0 if Q is None else Q) * np.eye(q)
    else:
        Qm = np.array(Q, float)
        Qm = np.diag(Qm) if Qm.ndim == 1 else Qm
    w, V = np.linalg.eigh(0.5 * (Qm + Qm.T))
    return (G @ V @ np.diag(np.sqrt(np.clip(w, 0.0, None))))[:n]


def _plant_checks(spec: Any, plant: Any, diag: Any) -> list[str]:
    out = []
    if not diag.stabilizable:
        hint = "; ".join(_mode_name(spec, plant, z) for z, _ in unreached_modes(plant.A, plant.B, "outside"))
        out.append("plant: the plant is not stabilizable - a mode with |z| >= 1 cannot be moved by the input "
                   f"(PBH margin {diag.stabilizability_margin:.2g}); no sliding hyperplane can stabilize it"
                   + (f" ({hint})" if hint else ""))
    if not diag.detectable:
        hint = "; ".join(_mode_name(spec, plant, z) for z, _ in unreached_modes(plant.A.T, plant.C.T, "outside"))
        out.append("plant: the plant is not detectable - a mode with |z| >= 1 does not show in the output "
                   f"(PBH margin {diag.detectability_margin:.2g}); no observer (target filter) can estimate it"
                   + (f" ({hint})" if hint else ""))
    if spec.hyperplane.method == "placement" and diag.controllability_margin <= PBH_LOST:
        out.append(f"hyperplane.method = 'placement': the plant is not controllable (margin "
                   f"{diag.controllability_margin:.2g}), so its poles cannot all be placed; use 'lqr' or 'qltr'")
    if diag.stabilizable and diag.detectable:
        lost = unreached_modes(plant.A, _noise_input(spec.target, plant), "circle")
        if lost:
            key = "target.G" if spec.target.G != "input" else "target"
            out.append(f"{key}: the target filter cannot be designed: the process noise G Q^(1/2) does not reach "
                       + "; ".join(_mode_name(spec, plant, z) for z, _ in lost)
                       + ", so dlqe has no stabilizing solution; the noise must reach every mode on the unit circle"
                       + (' (try target.G = "input", noise at the plant input)' if spec.target.G != "input" else ""))
    return out


def _constraint_checks(spec: Any) -> tuple[Any, list[str]]:
    given = spec.dvsc.given
    text = ", ".join(f"dvsc.{k} = {v:g}" for k, v in given.items())
    out = []
    params = None
    try:
        params = solve_constraints(**given)
    except DvscError as exc:
        out.append(f"dvsc ({text}): {_first_line(exc)}")
    if spec.sweep is not None and "alpha" in given:
        others = ", ".join(f"dvsc.{k} = {v:g}" for k, v in given.items() if k != "alpha")
        for a in spec.sweep.alpha:
            try:
                solve_constraints(**dict(given, alpha=a))
            except DvscError as exc:
                out.append(f"sweep.alpha = {a:g} (with {others}): {_first_line(exc)}")
    return params, out


def _warnings(spec: Any, params: Any) -> list[str]:
    out = []
    p = spec.plant
    if p.kind == "modes":
        for i, f, alias in p.nyquist_aliases:
            out.append(f"plant.modes[{i}].frequency_hz = {f:g} is above the Nyquist frequency {0.5 / p.ts:g} Hz: after "
                       f"sampling it appears aliased near {alias:.4g} Hz (the exact ZOH model includes this)")
    if params is not None and p.time == "continuous" and abs(params.dt - p.ts) > SAME_TS * p.ts:
        out.append(f"dvsc.dt = {params.dt:g} differs from plant.ts = {p.ts:g}: the constraint equations use dt as "
                   "the sampling period")
    return out


def feasibility(spec: Any) -> tuple[Feasibility, list[str]]:
    """Run the library checks of ``dvsc check`` (module docstring) on a schema-valid file.

    Parameters
    ----------
    spec : DesignSpec

    Returns
    -------
    (Feasibility, list of str)
        What was computed, and the problems (without the file name).
    """
    problems: list[str] = []
    plant = diag = None
    try:
        plant = plant_of(spec.plant)
        if not (np.all(np.isfinite(plant.A)) and np.all(np.isfinite(plant.B))):
            raise NumericalError("the sampled plant has non-finite entries")
    except (DvscError, np.linalg.LinAlgError) as exc:
        where = "plant.parameters" if spec.plant.kind == "model" else "plant"
        problems.append(f"{where}: the plant cannot be built: {_first_line(exc)}")
        plant = None
    if plant is not None:
        from ..pipeline.diagnostics import plant_diagnostics  # light module; see build.plant_of

        diag = plant_diagnostics(plant)
        problems += _plant_checks(spec, plant, diag)
    params, more = _constraint_checks(spec)
    problems += more
    servo = None
    if spec.servo or spec.target.method == "disturbances":
        from .build_servo import servo_setup  # the servo sections only when the file has them

        built = servo_setup(spec, spec.plant.ts)
        problems += built.problems
        servo = built.setup
    warnings = list(diag.warnings if diag is not None else ()) + _warnings(spec, params)
    notes = tuple(getattr(diag, "notes", ()) or ())
    return Feasibility(plant, diag, params, tuple(warnings), notes, servo), problems
