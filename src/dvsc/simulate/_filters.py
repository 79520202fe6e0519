"""Compiled shaping-filter loops (numba): noise sequences for the numpy reference path and benchmarks.

``d(k) = Cd x(k) + Dw v(k)``, ``x(k+1) = Ad x(k) + Bw v(k)`` with the sums
left to right, as the closed-loop kernels evaluate the same filter.
"""

from __future__ import annotations

import numpy as np
from numba import njit, prange

__all__ = ["filter_sequence", "filter_batch"]


@njit(cache=True)
def filter_sequence(Ad, Bw, Cd, Dw, x0, v):  # pragma: no cover - compiled
    """Output sequence of the filter for draws ``v`` (N, n_w) from state ``x0``."""
    n = Ad.shape[0]
    N = v.shape[0]
    nw = v.shape[1]
    out = np.empty(N)
    x = x0.copy()
    xn = np.empty(n)
    for k in range(N):
        acc = 0.0
        for j in range(n):
            acc += Cd[j] * x[j]
        for j in range(nw):
            acc += Dw[j] * v[k, j]
        out[k] = acc
        for i in range(n):
            a = 0.0
            for j in range(n):
                a += Ad[i, j] * x[j]
            for j in range(nw):
                a += Bw[i, j] * v[k, j]
            xn[i] = a
        for i in range(n):
            x[i] = xn[i]
    return out


@njit(cache=True, parallel=True)
def filter_batch(Ad, Bw, Cd, Dw, X0, V, out):  # pragma: no cover - compiled
    """``out[k, t] += Cd x_t(k) + Dw v[k, t]``, ``x_t(k+1) = Ad x_t + Bw v[k, t]`` for every t."""
    n = Ad.shape[0]
    N = V.shape[0]
    T = V.shape[1]
    nw = V.shape[2]
    for t in prange(T):
        x = X0[t].copy()
        xn = np.empty(n)
        for k in range(N):
            acc = 0.0
            for j in range(n):
                acc += Cd[j] * x[j]
            for j in range(nw):
                acc += Dw[j] * V[k, t, j]
            out[k, t] += acc
            for i in range(n):
                a = 0.0
                for j in range(n):
                    a += Ad[i, j] * x[j]
                for j in range(nw):
                    a += Bw[i, j] * V[k, t, j]
                xn[i] = a
            for i in range(n):
                x[i] = xn[i]
