"""Compiled twin of :mod:`dvsc.simulate._rng`: the ziggurat normal of a counter stream, in numba.

Kept apart from the numpy reference so that importing the signals does not
import numba (0.4 s measured with ``python -X importtime``). The generated
kernels call :func:`zig_normal` for the rare draws the vectorised fast path
rejects; their cache key includes a hash of this file (numba's cache checks
only the caller's own source).
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from ._rng import AUX_SALT, FI, KI, M52, MUL1, MUL2, WI, ZIG_R, _INV_R

__all__ = ["WI", "KI", "zig_normal", "normals_compiled"]

_U30, _U27, _U31 = np.uint64(30), np.uint64(27), np.uint64(31)
_UM1, _UM2 = np.uint64(MUL1), np.uint64(MUL2)


@njit(cache=True, nogil=True, inline="always")
def _mix(z):  # pragma: no cover - compiled
    z = (z ^ (z >> _U30)) * _UM1
    z = (z ^ (z >> _U27)) * _UM2
    return z ^ (z >> _U31)


@njit(cache=True, nogil=True)
def zig_normal(base, gamma, c):  # pragma: no cover - compiled
    """Normal number ``c`` of stream ``(base, gamma)`` (uint64); same as :func:`normals`."""
    one = np.uint64(1)
    z = _mix(base + gamma * (c + one))
    idx = z & np.uint64(255)
    r = z >> np.uint64(8)
    rabs = (r >> one) & np.uint64(M52)
    x = np.float64(rabs) * WI[idx]
    if (r & one) != np.uint64(0):
        x = -x
    if rabs < KI[idx]:
        return x
    ab = _mix(base ^ np.uint64(AUX_SALT))
    j = np.uint64(0)
    sc = 2.0**-53
    s64 = np.uint64(64)
    s11 = np.uint64(11)
    while True:
        if idx == 0:
            while True:
                w1 = _mix(ab + gamma * (c * s64 + j + one))
                w2 = _mix(ab + gamma * (c * s64 + j + np.uint64(2)))
                j += np.uint64(2)
                xx = -_INV_R * math.log1p(-(np.float64(w1 >> s11) * sc))
                yy = -math.log1p(-(np.float64(w2 >> s11) * sc))
                if yy + yy > xx * xx:
                    if ((rabs >> np.uint64(8)) & one) != np.uint64(0):
                        return -(ZIG_R + xx)
                    return ZIG_R + xx
        w = _mix(ab + gamma * (c * s64 + j + one))
        j += one
        if (FI[idx - 1] - FI[idx]) * (np.float64(w >> s11) * sc) + FI[idx] < math.exp(-0.5 * x * x):
            return x
        z = _mix(ab + gamma * (c * s64 + j + one))
        j += one
        idx = z & np.uint64(255)
        r = z >> np.uint64(8)
        rabs = (r >> one) & np.uint64(M52)
        x = np.float64(rabs) * WI[idx]
        if (r & one) != np.uint64(0):
            x = -x
        if rabs < KI[idx]:
            return x


@njit(cache=True, nogil=True)
def normals_compiled(base, gamma, c0, out):  # pragma: no cover - compiled
    """``out[i] = N(stream, c0 + i)`` (compiled; for tests and long single draws)."""
    for i in range(out.size):
        out[i] = zig_normal(base, gamma, c0 + np.uint64(i))
