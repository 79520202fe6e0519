"""Loop-based kernels for any :class:`~dvsc.simulate.program.Program` (large loops).

One compiled function of each kind serves every size and structure (numba
compiles it once per machine and caches it), so a 32-state loop costs no
code generation and no size-dependent compile. The program's rows are
passed in compressed sparse row form (``ptr``, ``col``, ``val``), so a
block-diagonal modal plant costs only its nonzeros. The batched kernel keeps
the lanes of a block innermost (``V[col, t]``), so each multiply-add row
vectorises across 64 trajectories.

Layout of the integer parameters ``D`` (both kernels)::

    D = [n, nc, nis, nil, nlc, nw, npx, nsc, iq, isw, nl, npin, nrec, ncols, o_sc]
"""

from __future__ import annotations

import numpy as np
from numba import njit

from ._rng_jit import zig_normal

__all__ = ["run_single", "run_batch", "dims"]


def dims(p, nrec: int) -> np.ndarray:
    """The integer parameters ``D`` of a program (see the module docstring)."""
    return np.array([p.n, p.nc, p.nis, p.nil, p.nlc, p.nw, p.npx, p.nsc, p.iq, p.isw, p.nl, len(p.pin), nrec,
                     p.ncols, p.o_sc], np.int64)


@njit(cache=True, nogil=True, inline="always")
def _nl(q, nl):  # pragma: no cover - compiled
    if nl == 2:
        return 1.0 if q > 0.0 else (-1.0 if q < 0.0 else 0.0)
    if nl == 1:
        return 1.0 if q > 1.0 else (-1.0 if q < -1.0 else q)
    return 0.0


@njit(cache=True, nogil=True, error_model="numpy", fastmath={"contract"})
def run_single(D, Rp, Rc, Rv, Ap_, Acc, Acv, PCp, PCc, PCv, XUp, XUc, XUv, pin, IN, DRQ, DRM, DRO, KEY,
               Z0, OUT, RECI, OZ, ZF, GM, N, flush):  # pragma: no cover - compiled
    """One trajectory. ``Z0``/``ZF``: ``[x; c]``; ``OUT[r, k]`` = scalar ``RECI[r]``; ``OZ[k+1]`` states
    when ``OZ`` has ``N + 1`` rows; ``GM[i]``: state ``i`` is flushed and checked (Program.guarded).
    Returns -1, or the step at which a state became non-finite."""
    n, nc, nis, nw, npx, nsc = D[0], D[1], D[2], D[5], D[6], D[7]
    iq, isw, nl, npin, nrec, ncols, o_sc = D[8], D[9], D[10], D[11], D[12], D[13], D[14]
    o_w = nc + nis
    V = np.zeros(ncols)
    V[o_sc - 1] = 1.0
    x = Z0[:n].copy()
    for i in range(nc):
        V[i] = Z0[n + i]
    XS = np.zeros(n + npin)
    xn = np.empty(n)
    cn = np.empty(nc)
    rec_states = OZ.shape[0] > 1
    status = -1
    for k in range(N):
        for j in range(nis):
            V[nc + j] = IN[k, j]
        for j in range(nw):
            q = DRQ[j]
            V[o_w + j] = zig_normal(KEY[2 * q], KEY[2 * q + 1], np.uint64(k * DRM[j] + DRO[j]))
        for i in range(npx):
            a = 0.0
            for p in range(PCp[i], PCp[i + 1]):
                a += PCv[p] * x[PCc[p]]
            V[o_sc + i] = a
        for i in range(npx, nsc):
            if i == isw:
                V[o_sc + i] = _nl(V[o_sc + iq], nl)
                continue
            a = 0.0
            for p in range(Rp[i], Rp[i + 1]):
                a += Rv[p] * V[Rc[p]]
            V[o_sc + i] = a
        for r in range(nc):
            a = 0.0
            for p in range(Ap_[r], Ap_[r + 1]):
                a += Acv[p] * V[Acc[p]]
            cn[r] = a
        for i in range(n):
            XS[i] = x[i]
        for p in range(npin):
            XS[n + p] = V[o_sc + pin[p]]
        for i in range(n):
            a = 0.0
            for p in range(XUp[i], XUp[i + 1]):
                a += XUv[p] * XS[XUc[p]]
            xn[i] = a
        for r in range(nrec):
            OUT[r, k] = V[o_sc + RECI[r]]
        acc = 0.0
        for i in range(n):
            v = xn[i]
            if GM[i] and abs(v) < flush:
                v = 0.0
            x[i] = v
            acc += abs(v) if GM[i] else 0.0
        for i in range(nc):
            v = cn[i]
            if GM[n + i] and abs(v) < flush:
                v = 0.0
            V[i] = v
            acc += abs(v) if GM[n + i] else 0.0
        if rec_states:
            for i in range(n):
                OZ[k + 1, i] = x[i]
            for i in range(nc):
                OZ[k + 1, n + i] = V[i]
        if not (acc < np.inf):
            status = k + 1
            break
    for i in range(n):
        ZF[i] = x[i]
    for i in range(nc):
        ZF[n + i] = V[i]
    return status


@njit(cache=True, nogil=True, error_model="numpy", fastmath={"contract"})
def run_batch(b0, b1, D, Rp, Rc, Rv, Ap_, Acc, Acv, PCp, PCc, PCv, XUp, XUc, XUv, pin, INS, INL, LC,
              DRQ, DRM, DRO, KEY, Z, OUT, RECI, OZ, SUMI, STATUS, GM, N, k0, flush, phi):  # pragma: no cover
    """Blocks ``b0 .. b1 - 1`` of 64 lanes. ``PCv``/``XUv``: ``(plants, nnz, lanes)``, one plant block
    shared by all blocks or one per block; ``Z[b]``: rows ``[x, c, summary (9)]`` by lane."""
    n, nc, nis, nil, nlc, nw, npx, nsc = D[0], D[1], D[2], D[3], D[4], D[5], D[6], D[7]
    iq, isw, nl, npin, nrec, ncols, o_sc = D[8], D[9], D[10], D[11], D[12], D[13], D[14]
    BL = Z.shape[2]
    o_il = nc + nis
    o_lc = o_il + nil
    o_w = o_lc + nlc
    osum = n + nc
    ie, iu, ish, ipes = SUMI[0], SUMI[1], SUMI[2], SUMI[3]
    rec_states = OZ.shape[1] > 1
    for b in range(b0, b1):
        Zb = Z[b]
        bp = b if PCv.shape[0] > 1 else 0
        PCb = PCv[bp]
        XUb = XUv[bp]
        V = np.zeros((ncols, BL))
        XS = np.zeros((n + npin, BL))
        xn = np.empty((n, BL))
        cn = np.empty((nc, BL))
        for t in range(BL):
            V[o_sc - 1, t] = 1.0
            for i in range(nc):
                V[i, t] = Zb[n + i, t]
            for i in range(n):
                XS[i, t] = Zb[i, t]
            for j in range(nlc):
                V[o_lc + j, t] = LC[b, j, t]
        for k in range(N):
            mon = 1.0 if k >= k0 else 0.0
            for j in range(nis):
                v = INS[k, j]
                for t in range(BL):
                    V[nc + j, t] = v
            for j in range(nil):
                for t in range(BL):
                    V[o_il + j, t] = INL[b, k, j, t]
            for j in range(nw):
                q = DRQ[j]
                c = np.uint64(k * DRM[j] + DRO[j])
                for t in range(BL):
                    V[o_w + j, t] = zig_normal(KEY[b, 2 * q, t], KEY[b, 2 * q + 1, t], c)
            for i in range(npx):
                row = V[o_sc + i]
                row[:] = 0.0
                for p in range(PCp[i], PCp[i + 1]):
                    src = XS[PCc[p]]
                    a = PCb[p]
                    for t in range(BL):
                        row[t] += a[t] * src[t]
            for i in range(npx, nsc):
                row = V[o_sc + i]
                if i == isw:
                    sq = V[o_sc + iq]
                    for t in range(BL):
                        row[t] = _nl(sq[t], nl)
                    continue
                row[:] = 0.0
                for p in range(Rp[i], Rp[i + 1]):
                    a = Rv[p]
                    src = V[Rc[p]]
                    for t in range(BL):
                        row[t] += a * src[t]
            for r in range(nc):
                row = cn[r]
                row[:] = 0.0
                for p in range(Ap_[r], Ap_[r + 1]):
                    a = Acv[p]
                    src = V[Acc[p]]
                    for t in range(BL):
                        row[t] += a * src[t]
            for p in range(npin):
                src = V[o_sc + pin[p]]
                for t in range(BL):
                    XS[n + p, t] = src[t]
            for i in range(n):
                row = xn[i]
                row[:] = 0.0
                for p in range(XUp[i], XUp[i + 1]):
                    src = XS[XUc[p]]
                    a = XUb[p]
                    for t in range(BL):
                        row[t] += a[t] * src[t]
            for r in range(nrec):
                sr = V[o_sc + RECI[r]]
                for t in range(BL):
                    OUT[b, r, k, t] = sr[t]
            nbad = 0
            for t in range(BL):
                e = V[o_sc + ie, t]
                Zb[osum, t] += mon * (e * e)
                Zb[osum + 1, t] = max(Zb[osum + 1, t], mon * abs(e))
                u = V[o_sc + iu, t]
                Zb[osum + 2, t] += mon * (u * u)
                Zb[osum + 3, t] = max(Zb[osum + 3, t], mon * abs(u))
                if ish >= 0:
                    ash = abs(V[o_sc + ish, t])
                    Zb[osum + 4, t] += mon * (1.0 if ash > phi else 0.0)
                    pv = Zb[osum + 6, t]
                    Zb[osum + 5, t] += mon * (1.0 if (pv >= 0.0 and not (ash < pv)) else 0.0)
                    Zb[osum + 6, t] = ash if ash > phi else -1.0
                pe = V[o_sc + ipes, t]
                Zb[osum + 7, t] += mon * pe
                Zb[osum + 8, t] += mon * (pe * pe)
                acc = 0.0
                for i in range(n):
                    v = xn[i, t]
                    v = 0.0 if (GM[i] and abs(v) < flush) else v
                    XS[i, t] = v
                    Zb[i, t] = v
                    acc += abs(v) if GM[i] else 0.0
                for i in range(nc):
                    v = cn[i, t]
                    v = 0.0 if (GM[n + i] and abs(v) < flush) else v
                    V[i, t] = v
                    Zb[n + i, t] = v
                    acc += abs(v) if GM[n + i] else 0.0
                if rec_states:
                    for i in range(n + nc):
                        OZ[b, k + 1, i, t] = Zb[i, t]
                if not (acc < np.inf):
                    nbad += 1
                    if STATUS[b, t] < 0:
                        STATUS[b, t] = k + 1
            if nbad > 0:
                break
    return 0
