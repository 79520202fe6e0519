"""Compiled helpers: shaping-filter loops and the single-trajectory driver.

The closed-loop kernels themselves are generated per loop structure by
:mod:`dvsc.simulate._codegen` (fully unrolled; the batched one vectorised
across blocks of trajectories). Both follow the step order documented in
:mod:`dvsc.simulate.closed_loop`; the numpy reference loop there is the
specification they are tested against (agreement ~1e-15 relative; FMA
contraction is allowed, so the last bit can differ from numpy).

Scaling: the Chapter 5 plant has B entries from 4e-4 to 1.5e11. A diagonal
power-of-two state scaling changes no rounding in a matrix-vector product
(every product and partial sum is scaled by the same power of two; tested
bit for bit in ``tests/simulate``), so it cannot improve accuracy here; its
only possible effect is on where subnormals start, and the flush threshold
(see ``closed_loop``) removes those. The kernels therefore run in the
caller's coordinates.
"""

from __future__ import annotations

import numpy as np
from numba import njit, prange

_INF = np.inf


@njit(cache=True)
def filter_sequence(Ad, Bw, Cd, Dw, x0, v):  # pragma: no cover - compiled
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


def run_single(L, reference, xd, r, xd0, d, v, x0, xi0, flush, record=True):
    """Run the generated single-trajectory kernel; returns (outputs, X, XI, x_d).

    With ``record=False`` the state arrays hold only the final states (one row).
    """
    from ..errors import SimulationError
    from ._codegen import Structure, const_vector, get_kernel

    N = d.size
    n, m, nc = L.n, L.m, L.nc
    if xd is not None:
        mode, xd_in = 2, np.ascontiguousarray(xd, float)
        Aref, Bref = np.zeros((nc, nc)), np.zeros(nc)
    elif reference is not None:
        mode, xd_in = 1, np.zeros((1, nc))
        Aref, Bref = np.asarray(reference.A_ref, float), np.asarray(reference.B_ref, float)
    else:
        mode, xd_in = 0, np.zeros((1, nc))
        Aref, Bref = np.zeros((nc, nc)), np.zeros(nc)
    cst, masks = const_vector(L, Aref, Bref, per_plant=False)
    d = np.ascontiguousarray(d, float)
    v = np.ascontiguousarray(v, float)
    r = np.ascontiguousarray(r, float)
    S = Structure(n=n, m=m, nc=nc, per_plant=False, xd_mode=mode, d_kind=int(np.any(d != 0)),
                  v_kind=int(np.any(v != 0)), r_kind=int(mode == 1 and np.any(r != 0)), sgn=bool(L.sgn),
                  record=2 if record else 1, single=True, nz=masks)
    kern = get_kernel(S)
    names = ("y", "y_meas", "u", "u_c", "d_hat", "s_hat", "s")
    out = {k: np.empty(N) for k in names}
    rows = N + 1 if record else 1
    X, XI, XD = np.empty((rows, n)), np.empty((rows, m)), np.zeros((rows, nc))
    x0 = np.ascontiguousarray(x0, float)
    xi0 = np.ascontiguousarray(xi0, float)
    xd0 = np.ascontiguousarray(xd0, float)
    X[0], XI[0] = x0, xi0
    XD[0] = xd_in[0] if mode == 2 else (xd0 if mode == 1 else 0.0)
    XF = np.empty(n + m)
    status = kern(cst, x0, xi0, xd0, r, xd_in, d, v, out["y"], out["y_meas"], out["u"], out["u_c"],
                  out["d_hat"], out["s_hat"], out["s"], X, XI, XD, XF, N, float(flush))
    if status >= 0:
        raise SimulationError(f"non-finite state in trajectory 0 at step {status}")
    if not record:
        X[0], XI[0] = XF[:n], XF[n:]
    if mode == 2:
        XD = xd_in
    return out, X, XI, XD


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


@njit(cache=True, nogil=True)
def filter_block(Ad, Bw, Cd, Dw, X, V, out):  # pragma: no cover - compiled
    """Lanes innermost: ``out[k, t] += Cd x_t(k) + Dw v[k, :, t]``; ``X`` (n, L) is updated in place."""
    n = Ad.shape[0]
    N = V.shape[0]
    nw = V.shape[1]
    Lw = V.shape[2]
    xn = np.empty((n, Lw))
    for k in range(N):
        ok = out[k]
        Vk = V[k]
        for j in range(n):
            c = Cd[j]
            Xj = X[j]
            for t in range(Lw):
                ok[t] += c * Xj[t]
        for j in range(nw):
            c = Dw[j]
            Vj = Vk[j]
            for t in range(Lw):
                ok[t] += c * Vj[t]
        for i in range(n):
            xi = xn[i]
            for t in range(Lw):
                xi[t] = 0.0
            for j in range(n):
                a = Ad[i, j]
                Xj = X[j]
                for t in range(Lw):
                    xi[t] += a * Xj[t]
            for j in range(nw):
                b = Bw[i, j]
                Vj = Vk[j]
                for t in range(Lw):
                    xi[t] += b * Vj[t]
        for i in range(n):
            Xi = X[i]
            xi = xn[i]
            for t in range(Lw):
                Xi[t] = xi[t]


@njit(cache=True, nogil=True)
def shaped_noise_block(seed, Ad, Bw, Cd, Dw, L0, stationary, out):  # pragma: no cover - compiled
    """Batch seeding: ``out[k, t] +=`` one realization of the sampled shaping filter per lane.

    Normals come from numba's thread-local Mersenne Twister seeded with ``seed``
    (so a block's realization does not depend on which thread runs it).
    """
    np.random.seed(seed)
    n = Ad.shape[0]
    nw = Bw.shape[1]
    N = out.shape[0]
    Lw = out.shape[1]
    X = np.zeros((n, Lw))
    if stationary:
        z = np.empty(n)
        for t in range(Lw):
            for j in range(n):
                z[j] = np.random.standard_normal()
            for i in range(n):
                a = 0.0
                for j in range(n):
                    a += L0[i, j] * z[j]
                X[i, t] = a
    V = np.empty((nw, Lw))
    xn = np.empty((n, Lw))
    for k in range(N):
        for j in range(nw):
            for t in range(Lw):
                V[j, t] = np.random.standard_normal()
        ok = out[k]
        for j in range(n):
            c = Cd[j]
            Xj = X[j]
            for t in range(Lw):
                ok[t] += c * Xj[t]
        for j in range(nw):
            c = Dw[j]
            Vj = V[j]
            for t in range(Lw):
                ok[t] += c * Vj[t]
        for i in range(n):
            xi = xn[i]
            for t in range(Lw):
                xi[t] = 0.0
            for j in range(n):
                a = Ad[i, j]
                Xj = X[j]
                for t in range(Lw):
                    xi[t] += a * Xj[t]
            for j in range(nw):
                b = Bw[i, j]
                Vj = V[j]
                for t in range(Lw):
                    xi[t] += b * Vj[t]
        for i in range(n):
            Xi = X[i]
            xi = xn[i]
            for t in range(Lw):
                Xi[t] = xi[t]


@njit(cache=True, nogil=True)
def white_noise_block(seed, std, out):  # pragma: no cover - compiled
    np.random.seed(seed)
    N = out.shape[0]
    Lw = out.shape[1]
    for k in range(N):
        for t in range(Lw):
            out[k, t] += std * np.random.standard_normal()
