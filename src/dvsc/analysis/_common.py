"""Shared helpers of :mod:`dvsc.analysis`: system input, the ``dt`` rule, JSON conversion."""

from __future__ import annotations

from typing import Any, Literal

import numpy as np

from .._json import jsonable  # noqa: F401  (re-exported for the analysis modules)
from .._validate import SystemData, as_matrix, as_system
from ..errors import DimensionError, InputError
from ..lti.freqresp import as_dt, as_omega  # noqa: F401  (re-exported)

__all__ = ["DT_REQUIRED", "jsonable", "as_dt", "as_omega", "system_input", "matrix_dt", "is_system",
           "system_arrays", "check_abcd", "db"]


class _Required:
    """Default of ``dt`` where plain matrices need it spelled out (issue 15.3)."""

    def __repr__(self) -> str:
        return "<required with plain matrices>"


#: Sentinel default of ``dt`` in the functions that take discrete or continuous
#: matrices: omitting it is an error (discrete data evaluated as continuous gave
#: crossover None and error NaN before, silently); ``dt=None`` says "continuous".
DT_REQUIRED: Any = _Required()

#: Relative difference under which two sample times are the same (as in dvsc._validate.as_system).
DT_AGREE_REL = 1e-12


def is_system(x: Any) -> bool:
    """A python-control ``StateSpace`` / ``TransferFunction`` (duck-typed: control is not imported)."""
    mod = type(x).__module__ or ""
    return mod.startswith("control") and type(x).__name__ in ("StateSpace", "TransferFunction")


def system_input(
    x: Any,
    name: str = "sys",
    *,
    dt: Any = None,
    domain: Literal["discrete", "continuous", "any"] = "any",
) -> SystemData:
    """A system given as python-control system, :class:`~dvsc._validate.SystemData` or tuple ``(A, B, C[, D])``.

    A tuple of plain matrices takes ``dt`` (``None``: continuous); a system
    brings its own and a ``dt`` given beside it must agree
    (:func:`dvsc._validate.as_system`).
    """
    if dt is DT_REQUIRED:
        dt = None
    if isinstance(x, SystemData):
        if dt is not None and (x.dt is None or abs(float(dt) - x.dt) > DT_AGREE_REL * x.dt):
            raise InputError(f"dt={dt} contradicts {name}.dt={x.dt}")
        sd = x
        if domain == "discrete" and sd.dt is None:
            raise InputError(f"{name} must be a discrete system; got a continuous one (dt=None)")
        if domain == "continuous" and sd.dt is not None:
            raise InputError(f"{name} must be a continuous system; got a discrete one (dt={sd.dt})")
        return sd
    if isinstance(x, (tuple, list)) and 3 <= len(x) <= 4 and not np.isscalar(x[0]):
        A, B, C, *D = x
        if np.size(A) == 0:  # a static gain: only D (as_system refuses empty state matrices)
            if not D:
                raise InputError(f"{name}: a system without states needs its D: (A, B, C, D)")
            Dm = as_matrix(D[0], f"{name}.D")
            p, m = Dm.shape
            return system_input(SystemData(np.zeros((0, 0)), np.zeros((0, m)), np.zeros((p, 0)), Dm, as_dt(dt)),
                                name, domain=domain)
        return as_system(A, B, C, D[0] if D else None, dt=as_dt(dt), name=name, domain=domain)
    if is_system(x):
        static = _static_gain(x, name)
        if static is not None:
            return system_input(static, name, dt=dt, domain=domain)
        return as_system(x, dt=as_dt(dt), name=name, domain=domain)
    raise InputError(f"{name} must be a control.StateSpace / TransferFunction or a tuple (A, B, C[, D]); "
                     f"got {type(x).__name__}")


def _static_gain(x: Any, name: str) -> SystemData | None:
    """A python-control system without states (a static gain) as SystemData, else None.

    (:func:`dvsc._validate.as_system` refuses empty state matrices; a gain is a valid controller.)
    """
    if type(x).__name__ == "StateSpace":
        if x.nstates:
            return None
        D = as_matrix(x.D, f"{name}.D")
    else:
        num, den = x.num, x.den
        if any(len(np.atleast_1d(np.trim_zeros(np.asarray(d, float), "f"))) != 1 for row in den for d in row):
            return None
        if any(len(np.atleast_1d(np.trim_zeros(np.asarray(q, float), "f"))) > 1 for row in num for q in row):
            return None
        D = as_matrix([[np.sum(np.asarray(q, float)) / np.sum(np.asarray(d, float)) for q, d in zip(rn, rd)]
                       for rn, rd in zip(num, den)], f"{name}.D")
    sdt = x.dt
    if sdt is True:
        raise InputError(f"{name} is discrete with an unspecified sampling time (dt=True); give dt in seconds")
    p, m = D.shape
    return SystemData(np.zeros((0, 0)), np.zeros((0, m)), np.zeros((p, 0)), D, None if not sdt else float(sdt))


def matrix_dt(dt: Any, name: str = "matrices") -> float | None:
    """The ``dt`` of plain matrices: required (:data:`DT_REQUIRED` is refused), ``None`` for continuous."""
    if dt is DT_REQUIRED:
        raise InputError(
            f"dt is required with plain matrices: give the sample time in s for discrete {name}, "
            "or dt=None for continuous ones (or pass a control.StateSpace, which carries its dt)"
        )
    return as_dt(dt)


def system_arrays(sys: Any, name: str = "sys") -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray, float | None]:
    """(A, B, C, D, dt) of a system given in any form :func:`system_input` accepts."""
    s = system_input(sys, name)
    return s.A, s.B, s.C, s.D, s.dt


def check_abcd(A: Any, B: Any, C: Any, D: Any | None) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """Validate one state-space quadruple (2-D arrays)."""
    A = as_matrix(A, "A", square=True)
    n = A.shape[0]
    B = as_matrix(B, "B")
    if B.shape[0] != n:
        raise DimensionError(f"B has {B.shape[0]} rows; A is {n}x{n}, so B needs {n} rows")
    C = as_matrix(C, "C")
    if C.shape[1] != n:
        raise DimensionError(f"C has {C.shape[1]} columns; A is {n}x{n}, so C needs {n} columns")
    D = np.zeros((C.shape[0], B.shape[1])) if D is None else as_matrix(D, "D", shape=(C.shape[0], B.shape[1]))
    return A, B, C, D


def db(x: Any) -> Any:
    """``20 log10 x`` (``-inf`` for 0, no warning)."""
    with np.errstate(divide="ignore"):
        return 20.0 * np.log10(x)
