"""Build the sampled design model from a :class:`~dvsc.project.schema.PlantSpec`.

A plant is given continuous (a named thesis model, a transfer function,
state-space matrices or a sum of second-order modes) or discrete (transfer
function or state space in z). A continuous plant is sampled by exact
zero-order hold (:func:`dvsc.lti.c2d`); an input delay ``tau = input_delay *
ts`` is included exactly by :func:`dvsc.lti.c2d_delay`, whose design model
has the extra state ``u(k-1)`` (state ``[x; u(k-1)]``, output row
``[C, 0]``).

A sum of modes ``y/u = sum_i g_i / (s^2 + 2 zeta_i w_i s + w_i^2)``
(``w_i = 2 pi f_i``; ``f_i = 0`` is a rigid-body mode ``g_i / s^2``) is
realised block-diagonally: per mode the states are its position and
velocity contribution, ``p' = v``, ``v' = -w^2 p - 2 zeta w v + g u``, and
``y = sum_i p_i``.
"""

from __future__ import annotations

import dataclasses
import math
import re
from dataclasses import dataclass
from typing import Any

import numpy as np

from ..errors import InputError
from .schema import ModeSpec, PlantSpec

__all__ = ["SampledPlant", "build_plant", "perturb_plant", "modal_realization"]


@dataclass(frozen=True)
class SampledPlant:
    """The design model: discrete ``(A, B, C, D)`` at ``ts`` plus where it came from.

    ``Ac, Bc, Cc`` are the continuous plant (``None`` for a discrete file);
    ``delay_state`` says whether the last state is the delayed input
    ``u(k-1)``. ``position_scale`` converts the output to the reporting
    unit (``tpi`` for tracks, else 1).
    """

    A: np.ndarray
    B: np.ndarray
    C: np.ndarray
    D: np.ndarray
    ts: float
    Ac: np.ndarray | None
    Bc: np.ndarray | None
    Cc: np.ndarray | None
    input_delay: float
    delay_state: bool
    position_scale: float
    unit: str
    state_names: tuple[str, ...]

    @property
    def n(self) -> int:
        return self.A.shape[0]

    def statespace(self):
        import control

        return control.StateSpace(self.A, self.B, self.C, self.D, self.ts)

    def to_dict(self) -> dict:
        from .util import jsonable

        return jsonable(
            {
                "A": self.A, "B": self.B, "C": self.C, "D": self.D, "ts": self.ts,
                "continuous": None if self.Ac is None else {"A": self.Ac, "B": self.Bc, "C": self.Cc},
                "input_delay_fraction": self.input_delay, "delay_state": self.delay_state,
                "position_scale": self.position_scale, "unit": self.unit,
                "state_names": list(self.state_names),
            }
        )


def modal_realization(modes: tuple[ModeSpec, ...]) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Block-diagonal realization of a sum of second-order modes (see module docstring)."""
    k = len(modes)
    A = np.zeros((2 * k, 2 * k))
    B = np.zeros((2 * k, 1))
    C = np.zeros((1, 2 * k))
    for i, m in enumerate(modes):
        w = 2 * math.pi * m.frequency_hz
        A[2 * i, 2 * i + 1] = 1.0
        A[2 * i + 1, 2 * i] = -w * w
        A[2 * i + 1, 2 * i + 1] = -2 * m.damping * w
        B[2 * i + 1, 0] = m.gain
        C[0, 2 * i] = 1.0
    return A, B, C


def _continuous(spec: PlantSpec) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray, tuple[str, ...]]:
    if spec.kind == "model":
        from .. import models as M

        if spec.model == "disk-drive":
            sys = M.disk_drive_plant(M.DiskDriveParameters(**spec.parameters))
            names = ("position", "velocity", "acceleration", "jerk")
        else:
            sys = M.goh_plant(M.GohParameters(**spec.parameters))
            names = tuple(f"x{i + 1}" for i in range(4))
        return (np.asarray(sys.A, float), np.asarray(sys.B, float), np.asarray(sys.C, float),
                np.asarray(sys.D, float), names)
    if spec.kind == "tf":
        from ..lti import tf2ss

        A, B, C, D = tf2ss(spec.num, spec.den)
        return A, B, C, D, tuple(f"x{i + 1}" for i in range(A.shape[0]))
    if spec.kind == "ss":
        A = np.array(spec.A, float)
        return (A, np.array(spec.B, float), np.array(spec.C, float), np.array(spec.D, float),
                tuple(f"x{i + 1}" for i in range(A.shape[0])))
    A, B, C = modal_realization(spec.modes)
    names = []
    for i, m in enumerate(spec.modes):
        names += [f"mode{i}.p ({m.frequency_hz:g} Hz)", f"mode{i}.v"]
    return A, B, C, np.zeros((1, 1)), tuple(names)


def build_plant(spec: PlantSpec) -> SampledPlant:
    """The sampled design model of a plant spec (exact ZOH, exact input delay)."""
    from ..lti import c2d, c2d_delay

    scale = spec.tpi if spec.tpi else 1.0
    unit = "tracks" if spec.tpi else (spec.output_unit or "output units")
    if spec.time == "discrete":
        if spec.kind == "tf":
            from ..lti import tf2ss

            A, B, C, D = tf2ss(spec.num, spec.den)
        else:
            A, B, C, D = (np.array(getattr(spec, k), float) for k in "ABCD")
        names = tuple(f"x{i + 1}" for i in range(A.shape[0]))
        return SampledPlant(A, B, C, D, spec.ts, None, None, None, 0.0, False, scale, unit, names)
    Ac, Bc, Cc, Dc, names = _continuous(spec)
    if spec.input_delay > 0:
        Ad, Bd = c2d_delay(Ac, Bc, spec.ts, spec.input_delay * spec.ts)
        Cd = np.hstack([Cc, np.zeros((Cc.shape[0], Bc.shape[1]))])
        names = (*names, "u(k-1)")
        delay_state = True
    else:
        Ad, Bd = c2d(Ac, Bc, spec.ts)
        Cd = Cc.copy()
        delay_state = False
    return SampledPlant(Ad, Bd, Cd, Dc.copy(), spec.ts, Ac, Bc, Cc, spec.input_delay, delay_state, scale, unit, names)


_IDX = re.compile(r"\[(\d+)\]")


def perturb_plant(spec: PlantSpec, changes: dict[str, float], perturb: str) -> PlantSpec:
    """A copy of ``spec`` with key-path values changed (``relative``: multiplied; ``absolute``: replaced).

    Key paths as in a design file's ``[family]``: ``plant.parameters.J``,
    ``plant.modes[1].frequency_hz``, ``plant.num[0]``, ``plant.A[3][1]``,
    ``plant.input_delay``.
    """
    kw: dict[str, Any] = {}
    params = dict(spec.parameters)
    modes = [dataclasses.asdict(m) for m in spec.modes]
    arrays = {k: None for k in ("num", "den", "A", "B", "C")}

    def new(old: float, v: float) -> float:
        return old * v if perturb == "relative" else v

    for path, v in changes.items():
        rest = path.removeprefix("plant.")
        if rest == "input_delay":
            kw["input_delay"] = new(spec.input_delay, v)
        elif rest.startswith("parameters."):
            name = rest.split(".", 1)[1]
            if spec.kind == "model":
                from .. import models as M

                cls = {"disk-drive": M.DiskDriveParameters, "goh": M.GohParameters}[spec.model]
                nominal = params.get(name, getattr(cls(), name))
            else:
                raise InputError(f"{path}: the plant has no parameters table")
            params[name] = new(nominal, v)
        elif rest.startswith("modes["):
            i = int(_IDX.findall(rest)[0])
            field = rest.split(".", 1)[1]
            modes[i][field] = new(modes[i][field], v)
        else:
            name = rest.split("[", 1)[0]
            idx = [int(x) for x in _IDX.findall(rest)]
            if arrays[name] is None:
                src = getattr(spec, name)
                arrays[name] = [list(r) for r in src] if name in "ABC" else list(src)
            if name in ("num", "den"):
                arrays[name][idx[0]] = new(arrays[name][idx[0]], v)
            else:
                arrays[name][idx[0]][idx[1]] = new(arrays[name][idx[0]][idx[1]], v)
    if spec.kind == "model":
        kw["parameters"] = params
    if spec.kind == "modes":
        kw["modes"] = tuple(ModeSpec(**m) for m in modes)
    for k, a in arrays.items():
        if a is not None:
            kw[k] = tuple(tuple(r) for r in a) if k in "ABC" else tuple(a)
    return dataclasses.replace(spec, **kw)
