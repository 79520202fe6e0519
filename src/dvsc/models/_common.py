"""Small helpers shared by the model modules (parameter checks, polynomials)."""

from __future__ import annotations

from typing import Any

import numpy as np

from .._validate import as_scalar
from ..errors import InputError

__all__ = ["check_positive", "check_nonnegative", "as_poly", "statespace"]


def check_positive(owner: str, name: str, value: Any) -> float:
    """``value`` as a finite float > 0, or :class:`InputError` naming ``owner.name``."""
    v = as_scalar(value, f"{owner}.{name}")
    if v <= 0:
        raise InputError(f"{owner}.{name} must be > 0; got {v}")
    return v


def check_nonnegative(owner: str, name: str, value: Any) -> float:
    """``value`` as a finite float >= 0, or :class:`InputError`."""
    v = as_scalar(value, f"{owner}.{name}")
    if v < 0:
        raise InputError(f"{owner}.{name} must be >= 0; got {v}")
    return v


def as_poly(owner: str, name: str, value: Any) -> tuple[float, ...]:
    """A finite 1-D coefficient sequence (highest power first) as a tuple of floats."""
    try:
        a = np.asarray(value, dtype=float)
    except (TypeError, ValueError):
        raise InputError(f"{owner}.{name} must be a sequence of numbers; got {value!r}") from None
    if a.ndim != 1 or a.size == 0:
        raise InputError(
            f"{owner}.{name} must be a non-empty 1-D coefficient sequence; got shape {a.shape}"
        )
    if not np.all(np.isfinite(a)):
        raise InputError(f"{owner}.{name} must be finite; got {a.tolist()}")
    return tuple(float(v) for v in a)


def statespace(A, B, C, D, dt=None, *, name=None):
    """A python-control ``StateSpace`` (continuous when ``dt`` is None)."""
    import control

    kw = {} if name is None else {"name": name}
    if dt is None:
        return control.ss(A, B, C, D, **kw)
    return control.ss(A, B, C, D, dt, **kw)
