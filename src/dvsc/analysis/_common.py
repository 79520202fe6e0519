"""Shared helpers of :mod:`dvsc.analysis` (JSON conversion, system input)."""

from __future__ import annotations

from typing import Any

import numpy as np

from .._json import jsonable  # noqa: F401  (re-exported for the analysis modules)

from .._validate import as_matrix, as_statespace_arrays
from ..errors import DimensionError, InputError


def as_omega(omega: Any, name: str = "omega") -> np.ndarray:
    """A 1-D array of finite, non-negative frequencies in rad/s."""
    try:
        w = np.asarray(omega, dtype=float)
    except (TypeError, ValueError):
        raise InputError(f"{name} must be a 1-D array of frequencies in rad/s; got {omega!r:.80}") from None
    if w.ndim == 0:
        w = w.reshape(1)
    if w.ndim != 1 or w.size == 0:
        raise InputError(f"{name} must be a non-empty 1-D array of frequencies; got shape {w.shape}")
    if not np.all(np.isfinite(w)):
        raise InputError(f"{name} must be finite; entry {int(np.argmin(np.isfinite(w)))} is not")
    if np.any(w < 0):
        raise InputError(f"{name} must be >= 0 rad/s; got min {w.min()}")
    return w


def as_dt(dt: Any) -> float | None:
    """``None`` (continuous) or a sampling time > 0."""
    if dt is None or dt is False or (not isinstance(dt, bool) and dt == 0):
        return None
    if dt is True:
        raise InputError("dt=True (unspecified sampling time) is not allowed; give dt in seconds")
    try:
        v = float(dt)
    except (TypeError, ValueError):
        raise InputError(f"dt must be None (continuous) or a sampling time > 0 s; got {dt!r}") from None
    if not np.isfinite(v) or v <= 0:
        raise InputError(f"dt must be None (continuous) or a sampling time > 0 s; got {dt!r}")
    return v


def system_arrays(sys: Any, name: str = "sys") -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray, float | None]:
    """(A, B, C, D, dt) of a python-control system, with D defaulted."""
    A, B, C, D, dt = as_statespace_arrays(sys, name)
    return A, B, C, D, dt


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
    if D is None:
        D = np.zeros((C.shape[0], B.shape[1]))
    else:
        D = as_matrix(D, "D", shape=(C.shape[0], B.shape[1]))
    return A, B, C, D
