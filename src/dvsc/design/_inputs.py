"""Argument checks shared by the design modules (built on :mod:`dvsc._validate`).

Each helper names the argument, what was expected and what was given. The
hot paths (:func:`plant_arrays`, :func:`weight_matrix`) accept float64
numpy arrays after a few cheap tests and fall back to the full
:mod:`dvsc._validate` conversion otherwise, so a design call spends
microseconds, not tens of microseconds, on checking its input.
"""

from __future__ import annotations

import math
import numbers
from typing import Any

import numpy as np

from .._validate import as_matrix, as_positive, as_scalar, check_AB, reject_text
from ..errors import DimensionError, InputError

__all__ = [
    "SYMMETRY_REL",
    "plant_arrays",
    "single_input",
    "weight_matrix",
    "check_alpha",
    "positive",
    "choice",
    "positive_int",
    "real_array",
]

#: a weight counts as symmetric when its largest asymmetric entry is below this fraction of its
#: largest entry: congruence transforms ``U' Qd U`` of a low-rank ``Qd`` carry round-off of the
#: size of the large entries in their small ones, so an entrywise relative test would reject them
SYMMETRY_REL = 1e-12


def single_input(A: Any, B: Any) -> tuple[np.ndarray, np.ndarray]:
    """``A`` square and ``B`` one nonzero column with as many rows (full checks)."""
    A, B = check_AB(A, B)
    if B.shape[1] != 1:
        raise DimensionError(f"B must be a single column (single-input design); got {B.shape[1]} columns")
    if not np.any(B):
        raise InputError("B must not be zero")
    return A, B


def plant_arrays(A: Any, B: Any) -> tuple[np.ndarray, np.ndarray]:
    """``(A, b)``: ``A`` a C-contiguous float matrix, ``b`` the column of ``B`` as a 1-D array."""
    if type(A) is np.ndarray and type(B) is np.ndarray and A.dtype.char == "d" and B.dtype.char == "d":
        n = A.shape[0]
        if A.shape == (n, n) and B.shape == (n, 1) and math.isfinite(A.sum() + B.sum()) and B.any():
            return (A if A.flags.c_contiguous else A.copy()), B[:, 0].copy()
    A, B = single_input(A, B)
    return np.ascontiguousarray(A), B[:, 0].copy()


def weight_matrix(Qd: Any, n: int, name: str = "Qd") -> np.ndarray:
    """A finite symmetric ``n x n`` weight (symmetrised), see :data:`SYMMETRY_REL`."""
    if not (type(Qd) is np.ndarray and Qd.dtype.char == "d" and Qd.shape == (n, n) and math.isfinite(Qd.sum())):
        Qd = as_matrix(Qd, name, shape=(n, n))
    D = Qd - Qd.T
    if not D.any():  # exactly symmetric, the common case (a copy: 0.6 us against 3 us for the test below)
        return Qd.copy()
    if not abs(D).max() <= SYMMETRY_REL * abs(Qd).max():
        raise InputError(f"{name} must be symmetric (largest |{name} - {name}'| entry above "
                         f"{SYMMETRY_REL:g} of its largest entry)")
    return Qd - 0.5 * D


def check_alpha(alpha: Any) -> float:
    """A real ``alpha`` with ``0 < |alpha| < 1`` (eq. 2.47)."""
    a = alpha if type(alpha) is float else as_scalar(alpha, "alpha")
    if not (-1 < a < 1) or a == 0:
        raise InputError(
            f"alpha must be real with 0 < |alpha| < 1 (eq. 2.47: alpha in (-1, 1), alpha != 0); got {alpha!r}"
        )
    return a


def positive(x: Any, name: str) -> float:
    """A finite number > 0 (fast for a plain float)."""
    if type(x) is float and x > 0 and math.isfinite(x):
        return x
    return as_positive(x, name)


def choice(value: Any, name: str, options: tuple[str, ...]) -> str:
    """One of ``options`` (strings), else :class:`InputError` listing them."""
    if not isinstance(value, str) or value not in options:
        listed = ", ".join(repr(o) for o in options)
        raise InputError(f"{name} must be one of {listed}; got {value!r}")
    return value


def positive_int(x: Any, name: str) -> int:
    """An integer >= 1 (not a bool, not a float, not text)."""
    reject_text(x, name, "a positive integer")
    if isinstance(x, bool) or not isinstance(x, numbers.Integral):
        raise InputError(f"{name} must be a positive integer; got {type(x).__name__} {x!r}")
    if x < 1:
        raise InputError(f"{name} must be a positive integer (>= 1); got {x}")
    return int(x)


def real_array(x: Any, name: str, *, finite: bool = False) -> np.ndarray:
    """``x`` as a real float array of any shape: text, complex values and NaN refused (infinities only when
    ``finite`` is False)."""
    reject_text(x, name, "real numbers")
    try:
        a = np.asarray(x)
    except (TypeError, ValueError):
        raise InputError(f"{name} must be real numbers; got {type(x).__name__} {x!r:.60}") from None
    if a.dtype.kind not in "fiub":
        what = "complex values" if a.dtype.kind == "c" else f"{type(x).__name__} {x!r:.60}"
        raise InputError(f"{name} must be real numbers; got {what}")
    a = a.astype(float)
    bad = np.isnan(a) if not finite else ~np.isfinite(a)
    if bad.any():
        raise InputError(f"{name} must be {'finite' if finite else 'a number (not NaN)'}; got "
                         f"{a[bad].ravel()[0]} at index {tuple(int(i) for i in np.argwhere(bad)[0])}")
    return a
