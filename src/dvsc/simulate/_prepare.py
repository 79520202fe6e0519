"""Checks and preparation shared by :func:`simulate_loop` and :func:`simulate_batch`.

Everything here runs before any large allocation: argument checks, the
memory estimate (refused above :func:`~dvsc.simulate.config.memory_limit`),
then the signal plans.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from .._format import num
from .._validate import as_positive, as_vector, positive_int
from ..errors import DimensionError, InputError
from .assemble import LoopParts
from .config import Disturbances, LoopStructure, Recording, memory_limit
from .loop import LtiBlock

#: Relative agreement required between sample times (equal to rounding of a decimal value).
_DT_REL = 1e-12

__all__ = ["check_steps", "check_ts", "check_loop", "check_memory", "merge", "initial_controller_state"]

#: Bytes per float64.
_F8 = 8


def check_steps(n_steps: Any) -> int:
    """``n_steps`` as a positive int (bools, floats and text are refused)."""
    return positive_int(n_steps, "n_steps")


def check_ts(ts: Any, dt: float | None, controller: Any = None, structure: LoopStructure | None = None) -> float:
    """The sample time: ``ts``, else the plant's own ``dt``, else that of a linear controller or a fixed block.

    Every sample time that is known must agree with the one used.
    """
    known = [("plant", dt)]
    if isinstance(controller, LtiBlock):
        known.append(("controller", controller.dt))
    if structure is not None:
        known += [("actuator_block", getattr(structure.actuator_block, "dt", None)),
                  ("sensor_block", getattr(structure.sensor_block, "dt", None))]
    known = [(k, v) for k, v in known if v is not None]
    if ts is None:
        if not known:
            raise InputError("ts must be given (or pass the plant as a discrete control.StateSpace)")
        ts = known[0][1]
    ts = as_positive(ts, "ts")
    for k, v in known:
        if abs(v - ts) > _DT_REL * ts:
            raise InputError(f"the {k}'s dt={v} contradicts ts={ts}")
    return ts


def merge(cfg: Any, cls: type, what: str, fields: dict[str, tuple[str, Any, Any]]) -> Any:
    """A config object from ``cfg`` or from the legacy keywords ``fields`` (``name: (field, value, default)``).

    Giving both a config object and a legacy keyword that differs from its default is refused.
    """
    changed = {f: v for name, (f, v, dflt) in fields.items() if not _is_default(v, dflt)}
    if cfg is None:
        return cls(**changed)
    if not isinstance(cfg, cls):
        raise InputError(f"{what} must be a dvsc.simulate.{cls.__name__}; got {type(cfg).__name__}")
    if changed:
        names = sorted(name for name, (f, v, d) in fields.items() if f in changed)
        raise InputError(f"give {', '.join(names)} inside {what}= or as keywords, not both")
    return cfg


def _is_default(v: Any, d: Any) -> bool:
    if v is d:
        return True
    if isinstance(v, (np.ndarray, list, tuple)) or isinstance(d, (np.ndarray, list, tuple)):
        return False
    try:
        return bool(v == d) and type(v) is type(d)
    except (TypeError, ValueError):
        return False


def check_loop(parts: LoopParts, st: LoopStructure, dist: Disturbances, N: int, batch: bool) -> None:
    """Consistency of the loop structure with the controller and the plant (no allocation)."""
    P, ctl = parts.plant, parts.controller
    if parts.dvsc:
        if st.kind == "error" and (st.x_d is not None or st.reference is not None):
            raise InputError("loop='error' uses x_d = 0; do not pass x_d or reference")
        if st.reference is not None and st.reference.A_ref.shape[0] != ctl.n:
            raise DimensionError(f"reference model has {st.reference.A_ref.shape[0]} states; controller has {ctl.n}")
        if st.x_d is not None and batch:
            raise InputError("x_d (explicit desired states) is for single runs; use reference= in batches")
    else:
        if st.reference is not None or st.x_d is not None:
            raise InputError("a LinearController acts on e = r - y_meas; reference= and x_d= are for the DVSC law")
        if st.xd0 is not None:
            raise InputError("xd0 is for the DVSC reference model; a LinearController has none")
    if dist.input_rate > 1 and P.rate != dist.input_rate:
        raise InputError(f"an input disturbance at {dist.input_rate} samples per period needs the plant at that rate "
                         f"(Plant.multirate(..., rate={dist.input_rate})); the plant's rate is {P.rate}")


def initial_controller_state(parts: LoopParts, xi0: Any) -> np.ndarray:
    """The observer's (DVSC) or linear controller's initial state (zeros by default)."""
    m = parts.observer.m if parts.dvsc else parts.controller.order
    if xi0 is None:
        return np.zeros(m)
    return as_vector(xi0, "xi0", size=m) if m else np.zeros(0)


def _gb(b: float) -> str:
    return f"{num(b / 1e9)} GB"


def check_memory(*, T: int, N: int, series: int, state_width: int, record_states: bool, signals: int,
                 limit: Any) -> int:
    """Estimate the bytes a run allocates and refuse above the limit (before anything is allocated).

    The estimate counts the recorded series (twice for batches: kernel layout
    and the unblocked copy), the recorded states and the materialised input
    sequences (``signals`` columns per step).
    """
    copies = 2 if T > 1 else 1
    est = _F8 * float(T) * (N + 1) * (series * copies + (state_width * copies if record_states else 0) + signals)
    lim = memory_limit(limit)
    if est > lim:
        raise InputError(
            f"this simulation would allocate about {_gb(est)} ({T} trajectory(ies) x {N} steps: "
            f"{series} recorded series, {'states recorded' if record_states else 'no states'}, {signals} input "
            f"sequence(s)), above the limit of {_gb(lim)}; record fewer series (record=...), "
            f"record_states=False, fewer steps, or raise the limit (memory_limit= or DVSC_SIM_MEMORY_LIMIT)")
    return int(est)


def recording_of(rec: Recording, dvsc: bool, plant_n: int, model_n: int) -> tuple[str, ...]:
    """The series names a run records (those the controller has)."""
    names = rec.names
    if not dvsc:
        names = tuple(k for k in names if k not in ("d_hat", "s_hat", "s"))
    elif plant_n != model_n:
        names = tuple(k for k in names if k != "s")
    return names
