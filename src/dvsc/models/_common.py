"""Small helpers shared by the model modules (parameter checks, polynomials, modes, ZOH)."""

from __future__ import annotations

from typing import Any

import math
from collections.abc import Mapping, Sequence

import numpy as np

from .._validate import as_scalar
from ..errors import InputError

__all__ = ["check_positive", "check_nonnegative", "as_poly", "statespace", "zoh", "mode_triple", "modal_blocks"]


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


def zoh(owner: str, A: np.ndarray, B: np.ndarray, ts: Any) -> tuple[np.ndarray, np.ndarray]:
    """``(A, B)`` ZOH-discretized with ``ts`` (checked positive, named ``owner.ts``); unchanged when None."""
    if ts is None:
        return A, B
    from ..lti import c2d  # dvsc.lti imports scipy.linalg (~0.4 s); models alone stay light

    return c2d(A, B, check_positive(owner, "ts", ts))


def mode_triple(m: Any, where: str, accepted: str, *, gain_first: bool = True) -> tuple[float, float, float]:
    """``(gain, frequency_hz, damping)`` of a triple, a mapping or an object with those attributes.

    ``where`` names the mode in messages (``vcm.modes[2]``); ``accepted`` lists what a mode may be;
    ``gain_first=False`` checks the gain last (which message a mode with two bad values gets).
    """
    if isinstance(m, Mapping):
        m = (m.get("gain"), m.get("frequency_hz"), m.get("damping"))
    elif hasattr(m, "frequency_hz"):
        m = (m.gain, m.frequency_hz, m.damping)
    try:
        g, f, z = m
    except (TypeError, ValueError):
        raise InputError(f"{where} must be {accepted}; got {m!r}") from None
    if gain_first:
        g = as_scalar(g, f"{where}.gain")
    f = as_scalar(f, f"{where}.frequency_hz")
    z = as_scalar(z, f"{where}.damping")
    if f < 0 or z < 0:
        raise InputError(f"{where}: frequency_hz and damping must be >= 0; got {f:g} and {z:g}")
    return (g if gain_first else as_scalar(g, f"{where}.gain")), f, z


def modal_blocks(modes: Sequence[tuple[float, float, float]]) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Block-diagonal ``(A, B, C)`` of ``sum gain / (s^2 + 2 damping w s + w^2)``, ``w = 2 pi frequency_hz``."""
    k = len(modes)
    A, B, C = np.zeros((2 * k, 2 * k)), np.zeros((2 * k, 1)), np.zeros((1, 2 * k))
    for i, (g, f, z) in enumerate(modes):
        w = 2 * math.pi * f
        A[2 * i, 2 * i + 1] = 1.0
        if w:  # a rigid-body mode keeps exact zeros (not -0.0)
            A[2 * i + 1, 2 * i] = -w * w
            A[2 * i + 1, 2 * i + 1] = -2 * z * w
        B[2 * i + 1, 0] = g
        C[0, 2 * i] = 1.0
    return A, B, C
