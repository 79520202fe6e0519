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


SINGLE_OUTPUTS = ("y", "y_meas", "u", "u_c", "d_hat", "s_hat", "s")


def _input(a: np.ndarray) -> tuple[int, np.ndarray]:
    """(1, contiguous array) or (0, dummy) for an input sequence that is exactly zero.

    A zero-stride (broadcast) constant is checked by its one value, without a pass over it.
    """
    a = np.asarray(a, float)
    if a.ndim == 1 and a.strides == (0,) and a.size:
        if a[0] == 0.0:
            return 0, np.zeros(1)
        return 1, np.full(a.size, a[0])
    if not np.any(a):
        return 0, np.zeros(1)
    return 1, np.ascontiguousarray(a)


def run_single(L, reference, xd, r, xd0, d, v, x0, xi0, flush, record=True, fused=(), outputs=SINGLE_OUTPUTS):
    """Run the generated single-trajectory kernel; returns (outputs, X, XI, x_d).

    ``d``, ``v``: the materialised parts of the disturbance and sensor noise (arrays of ``N``);
    ``fused``: noise terms generated in the kernel (``batch._Fused`` with one trajectory).
    Only the series named in ``outputs`` are written (plus ``"d"`` when noise is fused
    into the disturbance). With ``record=False`` the state arrays hold only the final
    states (one row).
    """
    from ..errors import SimulationError
    from ._codegen import Structure, const_vector, get_kernel

    N = np.shape(d)[0]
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
    cst, masks = const_vector(L, Aref, Bref, per_plant=False, noise=[f.consts for f in fused], single=True)
    d_kind, d = _input(d)
    v_kind, v = _input(v)
    r_kind, r = _input(r) if mode == 1 else (0, np.zeros(1))
    outs = tuple(k for k in SINGLE_OUTPUTS if k in outputs)
    if any(f.target == 0 for f in fused) and "d" in outputs:
        outs = outs + ("d",)
    S = Structure(n=n, m=m, nc=nc, per_plant=False, xd_mode=mode, d_kind=d_kind,
                  v_kind=v_kind, r_kind=r_kind, sgn=bool(L.sgn),
                  record=2 if record else 1, single=True, nz=masks,
                  noise=tuple((f.target, f.nf, f.nw, f.off) for f in fused), outs=outs)
    kern = get_kernel(S)
    dummy = np.empty(1)
    out = {k: (np.empty(N) if k in outs else dummy) for k in SINGLE_OUTPUTS + ("d",)}
    rows = N + 1 if record else 1
    X, XI, XD = np.empty((rows, n)), np.empty((rows, m)), np.zeros((rows, nc))
    x0 = np.ascontiguousarray(x0, float)
    xi0 = np.ascontiguousarray(xi0, float)
    xd0 = np.ascontiguousarray(xd0, float)
    X[0], XI[0] = x0, xi0
    XD[0] = xd_in[0] if mode == 2 else (xd0 if mode == 1 else 0.0)
    XF = np.empty(n + m)
    KEY = np.array([w for f in fused for w in (f.base[0], f.gamma[0])] or [0], np.uint64)
    F0 = np.concatenate([f.f0[0] for f in fused] + [np.zeros(1)])
    status = kern(cst, x0, xi0, xd0, r, xd_in, d, v, KEY, F0, out["y"], out["y_meas"], out["u"], out["u_c"],
                  out["d_hat"], out["s_hat"], out["s"], out["d"], X, XI, XD, XF, N, float(flush))
    if status >= 0:
        raise SimulationError(f"non-finite state in trajectory 0 at step {status}")
    if not record:
        X[0], XI[0] = XF[:n], XF[n:]
    if mode == 2:
        XD = xd_in
    res = {k: (out[k] if k in outs else None) for k in SINGLE_OUTPUTS + ("d",)}
    return res, X, XI, XD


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
