"""Frequencies where a gain crosses a level (0 dB crossovers), located on a grid and refined."""

from __future__ import annotations

from typing import Callable, Literal

import numpy as np
import scipy.optimize

from .._validate import as_positive, as_vector
from ..errors import DimensionError, InputError

__all__ = ["crossover_frequencies", "BRENT_XTOL_REL"]

#: Relative tolerance of Brent's method on a crossing frequency: a few units
#: of round-off, so that the refined crossover is as exact as the response.
BRENT_XTOL_REL = 4 * np.finfo(float).eps

_DIRECTIONS = ("down", "up", "both")


def first_or_none(x: np.ndarray) -> float | None:
    """The first entry of ``x`` as a float, ``None`` when ``x`` is empty."""
    return float(x[0]) if x.size else None


def _interpolate(w0: float, w1: float, a: float, b: float) -> float:
    """Where a function with values ``a`` at ``w0`` and ``b`` at ``w1`` crosses 0, interpolated in log w."""
    t = a / (a - b)
    if w0 > 0:
        return float(np.exp(np.log(w0) + t * (np.log(w1) - np.log(w0))))
    return float(w0 + t * (w1 - w0))


def _refined(f: Callable[[float], float], w0: float, w1: float, guess: float) -> float:
    """Brent's method on ``f`` over ``[w0, w1]``; the interpolated ``guess`` if ``f`` does not bracket."""
    try:
        fa, fb = f(w0), f(w1)
    except (ValueError, ArithmeticError):
        return guess
    if fa == 0:
        return float(w0)
    if fb == 0:
        return float(w1)
    if not (np.isfinite(fa) and np.isfinite(fb)) or np.sign(fa) == np.sign(fb):
        return guess
    try:
        return float(scipy.optimize.brentq(f, w0, w1, xtol=BRENT_XTOL_REL * w1, rtol=BRENT_XTOL_REL))
    except RuntimeError:  # no convergence in brentq's iteration cap: keep the interpolation
        return guess


def crossover_frequencies(
    omega: np.ndarray,
    gain: np.ndarray,
    *,
    level: float = 1.0,
    refine: Callable[[float], float] | None = None,
    direction: Literal["down", "up", "both"] = "down",
) -> np.ndarray:
    """Frequencies where ``gain`` crosses ``level`` (default 1, i.e. 0 dB), ascending.

    A crossing between two grid points is located by linear interpolation
    of ``log(gain)`` against ``log(omega)``; with ``refine`` (a function
    ``w -> gain(w)``) it is then solved to full precision by Brent's method.

    Parameters
    ----------
    omega : array_like
        Frequencies (rad/s), 1-D; sorted here if given out of order (the
        gains move with them).
    gain : array_like
        Gains (absolute, not dB) at ``omega``, same length; ``nan``/``inf``
        and zero entries break a crossing (none is reported across them).
    level : float
        The level crossed (absolute), > 0.
    refine : callable, optional
        ``w -> gain(w)`` to solve each crossing exactly.
    direction : {"down", "up", "both"}
        ``"down"`` keeps only crossings where the gain falls through the
        level with rising frequency.

    Returns
    -------
    numpy.ndarray
        The crossing frequencies (rad/s), ascending; empty if none.

    Raises
    ------
    DimensionError
        ``omega`` and ``gain`` of different lengths.
    InputError
        Non-numeric data, a level <= 0, an unknown direction.

    Examples
    --------
    >>> w = np.logspace(-1, 2, 31)
    >>> crossover_frequencies(w, 10.0 / w).round(12)
    array([10.])
    >>> crossover_frequencies(w[::-1], (10.0 / w)[::-1]).round(12)  # order does not matter
    array([10.])
    """
    w = as_vector(omega, "omega", finite=True)
    g = as_vector(gain, "gain", finite=False)
    if w.size != g.size:
        raise DimensionError(f"omega has {w.size} entries but gain has {g.size}; they must match")
    level = as_positive(level, "level")
    if direction not in _DIRECTIONS:
        raise InputError(f"direction must be one of {_DIRECTIONS}; got {direction!r}")
    order = np.argsort(w, kind="stable")
    w, g = w[order], g[order]
    with np.errstate(divide="ignore", invalid="ignore"):
        lg = np.log(g) - np.log(level)
    ok = np.isfinite(lg)
    a, b = lg[:-1], lg[1:]
    pair = ok[:-1] & ok[1:] & (w[1:] > w[:-1])
    down = pair & (a >= 0) & (b < 0)
    up = pair & (a < 0) & (b >= 0)
    pick = {"down": down, "up": up, "both": down | up}[direction]
    f = None
    if refine is not None:
        def f(x: float) -> float:
            return float(np.log(refine(x)) - np.log(level))
    out = []
    for i in np.flatnonzero(pick):
        wc = _interpolate(w[i], w[i + 1], a[i], b[i])
        if f is not None:
            wc = _refined(f, float(w[i]), float(w[i + 1]), wc)
        out.append(wc)
    return np.asarray(out, dtype=float)
