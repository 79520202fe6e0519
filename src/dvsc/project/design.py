"""From a validated design file to a DVSC design: target filter, constraints, hyperplanes, loops.

The steps follow the thesis's design procedure (Section 4.5):

1. sample the plant (:mod:`dvsc.project.plant`) and diagnose it
   (:mod:`dvsc.project.diagnostics`);
2. design the target filter loop ``C Phi H`` (``[target]``): the Kalman
   filter ``dlqe(A, G, C, Q, R)`` with the prediction gain ``H = A M``
   (listing C.2), or, for a requested crossover, the same filter with ``Q``
   scaled by a bisection until the loop crosses 0 dB there;
3. solve the DVSC constraints (eqs. 2.42-2.47) from the three given values;
4. design the hyperplane: qLTR (``Qd = rho C'C``, Section 4.5 /
   Conjecture 4.1), LQR with preset ``alpha`` (Section 2.4) or pole
   placement (Section 2.5);
5. analyse each design inside the boundary layer, where the DVSC law is the
   linear feedback ``u = -F x_hat`` (eq. 4.2): compensator loop, recovery
   error (eqs. 4.7-4.20), margins and peak sensitivity.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from ..errors import DvscError, InfeasibleError, InputError
from .plant import SampledPlant
from .schema import DesignSpec, TargetSpec
from .util import jsonable

__all__ = [
    "TargetDesign",
    "HyperplaneAnalysis",
    "design_target",
    "frequency_grid",
    "solve_parameters",
    "hyperplane_designs",
    "analyse_hyperplane",
    "compensator_system",
]


def frequency_grid(spec: DesignSpec, ts: float) -> np.ndarray:
    """The analysis frequencies (rad/s): ``[frequency]`` or 1 rad/s .. Nyquist, log spaced."""
    f = spec.frequency
    nyq = math.pi / ts
    lo = f.w_min if f.w_min is not None else nyq * 1e-5
    hi = f.w_max if f.w_max is not None else nyq
    return np.logspace(math.log10(lo), math.log10(hi), f.points)


# ----------------------------------------------------------------------------
# target filter
# ----------------------------------------------------------------------------
@dataclass(frozen=True)
class TargetDesign:
    """The target filter: ``H = A M`` (prediction form) from ``dlqe(A, G, C, Q, R)``."""

    H: np.ndarray
    M: np.ndarray
    P: np.ndarray
    poles: np.ndarray
    residual: float
    G: np.ndarray
    Q: np.ndarray
    R: np.ndarray
    crossover: float | None
    requested_crossover: float | None
    q_scale: float  # the factor Q was multiplied by (1 for method = "kalman")

    def to_dict(self) -> dict:
        return jsonable({k: getattr(self, k) for k in self.__dataclass_fields__})


def _noise_matrices(t: TargetSpec, plant: SampledPlant) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    n = plant.n
    if isinstance(t.G, str):  # "input"
        G = plant.B.copy()
    else:
        G = np.array(t.G, float)
        if G.ndim == 1:
            G = np.diag(G)
    q = G.shape[1]
    if t.Q is None:
        Q = np.eye(q)
    else:
        Q = np.array(t.Q, float)
        if Q.ndim == 0:
            Q = Q * np.eye(q)
        elif Q.ndim == 1:
            Q = np.diag(Q)
    R = float(t.R)
    if G.shape[0] != n:
        raise InputError(f"target.G has {G.shape[0]} rows; the design model has {n} states")
    return G, Q, R


def _kalman(plant: SampledPlant, G, Q, R):
    """H4's ``dlqe_target_filter``: ``dlqe(A, G, C, Q, R)``, ``H = A M`` (listing C.2)."""
    from ..design.target import dlqe_target_filter

    tf = dlqe_target_filter(plant.A, plant.B, plant.C, G, Q, R, ts=plant.ts)
    return tf.kalman, tf.H


def _loop_crossover(plant: SampledPlant, H: np.ndarray, omega: np.ndarray) -> float | None:
    from ..analysis.frequency import target_loop

    return target_loop(plant.A, plant.C, H, omega, dt=plant.ts).crossover


def design_target(spec: DesignSpec, plant: SampledPlant, omega: np.ndarray) -> TargetDesign:
    """The target filter of ``[target]`` (see module docstring)."""
    t = spec.target
    G, Q, R = _noise_matrices(t, plant)
    if t.method == "kalman":
        res, H = _kalman(plant, G, Q, R)
        wc = _loop_crossover(plant, H, omega)
        return TargetDesign(H, res.M, res.P, res.poles, float(res.residual), G, Q, R, wc, None, 1.0)
    # crossover: bracket, then bisect on log10(scale) of Q
    want = float(t.crossover)
    grid = np.logspace(math.log10(want) - 3, math.log10(min(want * 1e3, math.pi / plant.ts * 0.999)), 400)

    def wc_of(logs: float):
        _, H = _kalman(plant, G, Q * 10.0**logs, R)
        wc = _loop_crossover(plant, H, grid)
        return -math.inf if wc is None else wc  # no crossover: the loop is below 0 dB everywhere

    # Q is scaled about a reference size so that G Q G' is comparable to the output noise R
    ref = -math.log10(max(float(np.max(np.abs(G @ Q @ G.T))), 1e-300)) + math.log10(R)
    lo = hi = ref
    f0 = wc_of(ref)
    step = 2.0
    if f0 < want:
        while True:
            hi += step
            f = wc_of(hi)
            if f >= want:
                break
            lo = hi
            if hi - ref > 40:
                raise InfeasibleError(f"target.crossover = {want:g} rad/s is above the highest crossover reached by scaling Q "
                                      f"({f:.4g} rad/s); ask for a lower crossover")
    else:
        while True:
            lo -= step
            f = wc_of(lo)
            if f < want:
                break
            hi = lo
            if ref - lo > 40:
                raise InfeasibleError(f"target.crossover = {want:g} rad/s is below the lowest crossover reached by scaling Q "
                                      f"({f:.4g} rad/s)")
    for _ in range(60):
        mid = 0.5 * (lo + hi)
        if wc_of(mid) < want:
            lo = mid
        else:
            hi = mid
        if hi - lo < 1e-9:
            break
    res, H = _kalman(plant, G, Q * 10.0**hi, R)
    wc = _loop_crossover(plant, H, omega)
    return TargetDesign(H, res.M, res.P, res.poles, float(res.residual), G, Q * 10.0**hi, R, wc, want, 10.0**hi)


# ----------------------------------------------------------------------------
# constraints and hyperplanes
# ----------------------------------------------------------------------------
def solve_parameters(given: dict[str, float]):
    """All six DVSC quantities from the three given (H3's :func:`dvsc.design.solve_constraints`)."""
    from ..design import solve_constraints

    return solve_constraints(**given)


def hyperplane_designs(spec: DesignSpec, plant: SampledPlant, H: np.ndarray, alpha: float, rhos=None) -> tuple:
    """Library hyperplane designs for the file's method (one per rho for qLTR)."""
    from .. import design as D

    h = spec.hyperplane
    A, B, C = plant.A, plant.B, plant.C
    if h.method == "qltr":
        res = D.qltr_hyperplanes(A, B, C, H, alpha, list(rhos), method=h.lqr_method)
        return tuple(res.designs)
    if h.method == "lqr":
        Qd = np.array(h.Qd, float)
        if Qd.ndim == 0:
            Qd = Qd * np.eye(plant.n)
        elif Qd.ndim == 1:
            Qd = np.diag(Qd)
        return (D.lqr_hyperplane(A, B, Qd, alpha, R=h.R, method=h.lqr_method),)
    poles = list(h.poles)
    if h.domain == "s":
        poles = [complex(np.exp(p * plant.ts)) for p in poles]
    if len(poles) == plant.n - 1:
        poles.append(complex(alpha))
    poles = np.array([p.real if p.imag == 0 else p for p in poles])
    return (D.placement_hyperplane(A, B, poles, alpha),)


def compensator_system(plant: SampledPlant, F: np.ndarray, H: np.ndarray):
    """The prediction-form compensator ``K(z) = F (zI - A + BF + HC)^{-1} H`` (eq. 4.8), ``u = -K y``."""
    import control

    A, B, C = plant.A, plant.B, plant.C
    return control.StateSpace(A - B @ F - H @ C, H, F, np.zeros((F.shape[0], C.shape[0])), plant.ts)


@dataclass(frozen=True)
class HyperplaneAnalysis:
    """One hyperplane and its loops inside the boundary layer.

    ``F`` is the equivalent linear feedback of the DVSC law inside the layer
    (eq. 4.2), ``G`` the sliding row. ``recovery`` is H4's
    :class:`~dvsc.analysis.recovery.RecoveryResult`; ``recovery_error_db``
    its relative error below the target crossover (the auto-rho criterion).
    """

    rho: float | None
    F: np.ndarray
    G: np.ndarray
    Q: np.ndarray | None
    closed_loop_poles: np.ndarray
    sliding_poles: np.ndarray
    riccati_residual: float | None
    alpha_error: float | None
    structure_error: float | None
    GB: float
    recovery: Any = field(repr=False)
    recovery_error_db: float
    error_db_below_crossover: float
    crossover: float | None
    margins: Any
    peak_sensitivity: float
    eigvec_condition: float | None
    closed_loop_stable: bool
    design: Any = field(repr=False)

    def summary(self) -> dict:
        m = self.margins
        return jsonable({
            "rho": self.rho,
            "F": self.F, "G": self.G, "Q": self.Q, "GB": self.GB,
            "closed_loop_poles": self.closed_loop_poles,
            "sliding_poles": self.sliding_poles,
            "riccati_residual": self.riccati_residual,
            "alpha_error": self.alpha_error,
            "structure_error": self.structure_error,
            "recovery_error_db": self.recovery_error_db,
            "error_db_below_crossover": self.error_db_below_crossover,
            "crossover": self.crossover,
            "gain_margin_db": None if m is None else _db_or_inf(m.gm),
            "phase_margin_deg": None if m is None else m.pm,
            "peak_sensitivity": self.peak_sensitivity,
            "peak_sensitivity_db": 20 * math.log10(self.peak_sensitivity) if self.peak_sensitivity > 0 else None,
            "eigvec_condition": self.eigvec_condition,
            "closed_loop_stable": self.closed_loop_stable,
        })

    def to_dict(self) -> dict:
        d = self.summary()
        d["recovery"] = self.recovery.summary()
        return d


def _db_or_inf(g) -> float:
    if g is None:
        return float("nan")
    g = float(g)
    if not math.isfinite(g) or g <= 0:
        return float("inf") if not math.isfinite(g) else float("nan")
    return 20 * math.log10(g)


def _margins(L, omega: np.ndarray | None = None):
    """H4's margins, searched on the analysis grid (crossings are then refined to full precision)."""
    from ..analysis.margins import margins

    if omega is not None:
        ts = float(L.dt)
        w = np.unique(np.concatenate([omega[omega < math.pi / ts], [math.pi / ts]]))
        return margins(L, omega=w)
    return margins(L)


def analyse_hyperplane(plant: SampledPlant, target: TargetDesign, design: Any, alpha: float, omega: np.ndarray,
                       rho: float | None = None) -> HyperplaneAnalysis:
    """Loops, recovery error and margins of one hyperplane design (inside the boundary layer)."""
    from ..analysis.recovery import recovery_error
    from ..design import sliding_matrix

    A, B, C = plant.A, plant.B, plant.C
    G = np.atleast_2d(np.asarray(design.G, float))
    F = np.atleast_2d(np.asarray(design.F, float))
    H = target.H
    rec = recovery_error(A, B, C, F, H, omega, dt=plant.ts, on_defective="skip")
    Aeq = sliding_matrix(A, B, G, alpha)
    sl = np.linalg.eigvals(Aeq)
    cl = np.linalg.eigvals(A - B @ F)
    # the full inside-the-layer loop: plant + prediction observer + u = -F x_hat
    n = plant.n
    Acl = np.block([[A, -B @ F], [H @ C, A - B @ F - H @ C]])
    stable = bool(np.max(np.abs(np.linalg.eigvals(Acl))) < 1.0)
    K = compensator_system(plant, F, H)
    try:
        m = _margins(plant.statespace() * K, omega)
    except (DvscError, ValueError, np.linalg.LinAlgError):
        m = None
    ps = float(rec.compensator.peak_sensitivity)
    if m is not None and getattr(m, "peak_sensitivity", None) is not None:
        ps = float(m.peak_sensitivity)
    err_rel = float(rec.max_relative_error_db_below_crossover)
    err_abs = float(rec.max_error_db_below_crossover)
    cond = None if rec.residues is None else float(rec.residues.eigvec_condition)
    return HyperplaneAnalysis(
        rho=rho, F=F, G=G, Q=getattr(design, "Q", None), closed_loop_poles=cl, sliding_poles=sl,
        riccati_residual=getattr(design, "riccati_residual", None),
        alpha_error=getattr(design, "alpha_error", None),
        structure_error=getattr(design, "structure_error", None),
        GB=float((G @ B).item()), recovery=rec, recovery_error_db=err_rel, error_db_below_crossover=err_abs,
        crossover=rec.compensator_crossover, margins=m, peak_sensitivity=ps, eigvec_condition=cond,
        closed_loop_stable=stable, design=design,
    )
