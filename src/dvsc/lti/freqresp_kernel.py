"""Compiled kernel of :mod:`dvsc.lti.freqresp`: ``C (dI - E)^{-1} B`` at many points ``d``.

For each system ``k`` the caller passes the balanced shifted state matrix
``Es`` (``A`` in continuous time, ``A - I`` in discrete time, see
:mod:`dvsc.lti.freqresp`), its Hessenberg form ``Hq = Q' Es Q`` with
``Bq = Q' Bs`` and ``Cq = Cs Q``.

At each point the shifted Hessenberg system ``(dI - Hq) X = Bq`` is solved
by Gaussian elimination with adjacent-row partial pivoting (the
backward-stable Hessenberg LU of Wilkinson; growth factor at most n):
O(n^2) per point instead of the O(n^3) of a dense solve. The orthogonal
reduction and the solve are normwise backward stable, so to first order
each entry of ``G = C (dI - E)^{-1} B`` carries the error

    |dG_ac| <= EPS * (|y_a| |B_c| + |C_a| |x_c| + |E| |y_a| |x_c|),

``x_c = (dI - E)^{-1} B_c`` and ``y_a = C_a (dI - E)^{-1}`` (2-norms, rotation
invariant, so computed in the Hessenberg coordinates with the factors at
hand: ``y_a`` costs one triangular solve). Where this bound relative to
``|G_ac|`` exceeds :data:`REFINE_ABOVE` (a point near a pole, e.g. an
integrator near ``z = 1``; an entry much smaller than ``|C| |B|`` would
suggest, e.g. a high relative degree near the Nyquist frequency), one step
of iterative refinement is done with the residual ``Bs - (dI - Es) X``
computed in the balanced *original* coordinates, where the structure of the
data (exact zeros, an integrator's zero row of ``A - I``) is intact, and
the output is formed there as ``Cs X``. One step in working precision makes
the solve componentwise backward stable (Skeel 1980), which the orthogonal
reduction alone is not.
"""

from __future__ import annotations

import numpy as np
from numba import njit, prange

__all__ = ["REFINE_ABOVE", "POINT_PLAIN", "POINT_REFINED", "POINT_SINGULAR", "solve_points"]

#: First-order error bound (relative, per entry) above which a point is refined:
#: the 1e-12 promised near z = 1 (issue 15.8). The bound overestimates the
#: actual error by one to two orders (measured: RPV 5e-9 bound where the error
#: is 6e-15), so a point left unrefined is well inside it; the random 14-state
#: systems of bench_frequency.py bound at 2.5e-14 (median), 9e-13 (worst), so
#: none is refined and the batch keeps its O(n^2) cost per point.
REFINE_ABOVE = 1e-12

#: Flags per (system, point) returned beside the response.
POINT_PLAIN = 0
POINT_REFINED = 1
POINT_SINGULAR = 2

_EPS = float(np.finfo(float).eps)

# points handled by one task of the parallel kernel (work arrays are
# allocated once per task)
_BLOCK = 64

# Below this many (system, point) pairs the thread-pool start-up of the
# parallel kernel costs more than it saves (measured: 4096 points of a
# 4-state system take ~1 ms serially).
_PARALLEL_MIN_POINTS = 4096


@njit(cache=True, nogil=True, error_model="numpy", inline="always")
def _l1(x):  # pragma: no cover - compiled
    return abs(x.real) + abs(x.imag)


@njit(cache=True, nogil=True, error_model="numpy", inline="always")
def _factor(W, n, ell, swp):  # pragma: no cover - compiled
    """Eliminate ``W[:, :n]`` (upper Hessenberg) and the right-hand columns with it.

    The multipliers ``ell`` and row swaps ``swp`` are kept so that another
    right-hand side can be solved with :func:`_apply` and :func:`_backsolve`.
    """
    ncol = W.shape[1]
    for i in range(n - 1):
        a0 = W[i, i]
        a1 = W[i + 1, i]
        if _l1(a1) > _l1(a0):
            e = a0 / a1
            W[i, i] = a1
            for c in range(i + 1, ncol):
                top = W[i + 1, c]
                bot = W[i, c]
                W[i, c] = top
                W[i + 1, c] = bot - e * top
            swp[i] = True
            ell[i] = e
        else:
            swp[i] = False
            if a1 != 0:
                e = a1 / a0
                for c in range(i + 1, ncol):
                    W[i + 1, c] -= e * W[i, c]
                ell[i] = e
            else:
                ell[i] = 0.0


@njit(cache=True, nogil=True, error_model="numpy", inline="always")
def _pivots(W, n, dinv):  # pragma: no cover - compiled
    """Inverse pivots ``dinv[i] = 1 / U_ii`` (one complex division each) and ``min |U_ii|`` (0: singular)."""
    piv = np.inf
    for i in range(n):
        u = W[i, i]
        a = _l1(u)
        if a < piv:
            piv = a
        dinv[i] = 1.0 / u if a > 0.0 else 0.0
    return piv


@njit(cache=True, nogil=True, error_model="numpy", inline="always")
def _backsolve(W, n, dinv, R, X):  # pragma: no cover - compiled
    """``X = U^{-1} R`` with the upper triangle ``U`` kept in ``W[:, :n]`` and ``dinv = 1 / diag(U)``."""
    m = R.shape[1]
    for i in range(n - 1, -1, -1):
        for c in range(m):
            acc = R[i, c]
            for q in range(i + 1, n):
                acc -= W[i, q] * X[q, c]
            X[i, c] = acc * dinv[i]


@njit(cache=True, nogil=True, error_model="numpy")
def _apply(ell, swp, R):  # pragma: no cover - compiled
    """Apply the stored elimination to a new right-hand side ``R`` in place."""
    m = R.shape[1]
    for i in range(ell.shape[0]):
        e = ell[i]
        if swp[i]:
            for c in range(m):
                top = R[i + 1, c]
                R[i + 1, c] = R[i, c] - e * top
                R[i, c] = top
        elif e != 0:
            for c in range(m):
                R[i + 1, c] -= e * R[i, c]


@njit(cache=True, nogil=True, error_model="numpy")
def _refine(Q, Es, Bs, Cs, d, W, dinv, ell, swp, X, Xo, R, out):  # pragma: no cover - compiled
    """One refinement step in the balanced original coordinates; ``out = Cs X``."""
    n = Es.shape[0]
    m = Bs.shape[1]
    p = Cs.shape[0]
    for r in range(n):  # Xo = Q X
        for c in range(m):
            acc = 0j
            for q in range(n):
                acc += Q[r, q] * X[q, c]
            Xo[r, c] = acc
    for r in range(n):  # residual Bs - (d I - Es) Xo, then rotated: R = Q^H residual
        for c in range(m):
            acc = Bs[r, c] - d * Xo[r, c]
            for q in range(n):
                acc += Es[r, q] * Xo[q, c]
            X[r, c] = acc  # X is free now: holds the residual
    for r in range(n):
        for c in range(m):
            acc = 0j
            for q in range(n):
                acc += np.conj(Q[q, r]) * X[q, c]
            R[r, c] = acc
    _apply(ell, swp, R)
    _backsolve(W, n, dinv, R, X)  # X = correction in Hessenberg coordinates
    for r in range(n):
        for c in range(m):
            acc = Xo[r, c]
            for q in range(n):
                acc += Q[r, q] * X[q, c]
            R[r, c] = acc  # refined solution, original coordinates
    for a in range(p):
        for c in range(m):
            acc = 0j
            for q in range(n):
                acc += Cs[a, q] * R[q, c]
            out[a, c] = acc


@njit(cache=True, nogil=True, error_model="numpy", inline="always")
def _left_norms(W, n, dinv, ell, swp, Cq, Z, YN):  # pragma: no cover - compiled
    """``YN[a] = |Cq_a (dI - Hq)^{-1}|`` for every row: ``Z U = Cq`` (row-oriented), then the eliminations."""
    p = Cq.shape[0]
    for a in range(p):
        for j in range(n):
            Z[a, j] = Cq[a, j]
    for i in range(n):  # each step sweeps one contiguous row of U for all rows of Z
        di = dinv[i]
        for a in range(p):
            zi = Z[a, i] * di
            Z[a, i] = zi
            for j in range(i + 1, n):
                Z[a, j] -= zi * W[i, j]
    for i in range(n - 2, -1, -1):
        e = ell[i]
        if swp[i]:
            for a in range(p):
                zi = Z[a, i + 1]
                Z[a, i + 1] = Z[a, i] - e * zi
                Z[a, i] = zi
        elif e != 0:
            for a in range(p):
                Z[a, i] -= e * Z[a, i + 1]
    for a in range(p):
        acc = 0.0
        for j in range(n):
            acc += Z[a, j].real ** 2 + Z[a, j].imag ** 2
        YN[a] = np.sqrt(acc)


@njit(cache=True, nogil=True, error_model="numpy", inline="always")
def _worst_bound(W, n, dinv, ell, swp, Cq, X, bnorm, cnorm, normE, Z, XN, YN, out):  # pragma: no cover - compiled
    """Largest first-order error bound of an entry of ``out = Cq X``, relative to the entry (units of eps)."""
    m = X.shape[1]
    p = Cq.shape[0]
    for c in range(m):  # |x_c|
        acc = 0.0
        for q in range(n):
            acc += X[q, c].real ** 2 + X[q, c].imag ** 2
        XN[c] = np.sqrt(acc)
    _left_norms(W, n, dinv, ell, swp, Cq, Z, YN)
    worst = 0.0
    for a in range(p):
        if cnorm[a] == 0.0:
            continue  # a zero row of C: that output is exactly zero
        ya = YN[a]
        for c in range(m):
            xc = XN[c]
            bound = ya * bnorm[c] + cnorm[a] * xc + normE * ya * xc
            if bound == 0.0:
                continue
            g = abs(out[a, c])
            rel = bound / g if g > 0.0 else np.inf
            if rel > worst:
                worst = rel
    return worst


@njit(cache=True, nogil=True, error_model="numpy", inline="always")
def _point(Hq, Bq, Cq, Q, Es, Bs, Cs, bnorm, cnorm, normE, d, refine_above,
           W, X, Xo, R, ell, swp, Z, XN, YN, DI, out):  # pragma: no cover - compiled
    """One point: ``out = C (dI - E)^{-1} B``; returns its POINT_* flag."""
    n = Hq.shape[0]
    m = Bq.shape[1]
    p = Cq.shape[0]
    # W = [dI - Hq | Bq]; row r of a Hessenberg matrix starts at column r-1
    for r in range(n):
        c0 = r - 1 if r > 0 else 0
        for c in range(c0, n):
            W[r, c] = -Hq[r, c]
        W[r, r] += d
        for c in range(m):
            W[r, n + c] = Bq[r, c]
    _factor(W, n, ell, swp)
    piv = _pivots(W, n, DI)
    if piv == 0.0 or not np.isfinite(piv):
        for a in range(p):
            for c in range(m):
                out[a, c] = np.inf
        return POINT_SINGULAR
    for r in range(n):
        for c in range(m):
            R[r, c] = W[r, n + c]
    _backsolve(W, n, DI, R, X)
    for a in range(p):
        for c in range(m):
            acc = 0j
            for q in range(n):
                acc += Cq[a, q] * X[q, c]
            out[a, c] = acc
    worst = _worst_bound(W, n, DI, ell, swp, Cq, X, bnorm, cnorm, normE, Z, XN, YN, out)
    if not (_EPS * worst > refine_above):
        return POINT_PLAIN
    _refine(Q, Es, Bs, Cs, d, W, DI, ell, swp, X, Xo, R, out)
    return POINT_REFINED


@njit(cache=True, nogil=True, error_model="numpy", inline="always")
def _workspace(n, m, p):  # pragma: no cover - compiled
    # W, X, Xo, R, ell, swp, Z, XN, YN, DI of _point
    return (np.empty((n, n + m), dtype=np.complex128), np.empty((n, m), dtype=np.complex128),
            np.empty((n, m), dtype=np.complex128), np.empty((n, m), dtype=np.complex128),
            np.empty(max(n - 1, 0), dtype=np.complex128), np.empty(max(n - 1, 0), dtype=np.bool_),
            np.empty((p, n), dtype=np.complex128), np.empty(m), np.empty(p), np.empty(n, dtype=np.complex128))


@njit(cache=True, nogil=True, error_model="numpy", inline="always")
def _points(Hq, Bq, Cq, Q, Es, Bs, Cs, bnorm, cnorm, normE, d, refine_above, out, flags, k, j0, j1,
            ws):  # pragma: no cover - compiled
    W, X, Xo, R, ell, swp, Z, XN, YN, DI = ws
    Hk, Bk, Ck, Qk, Ek, Bsk, Csk = Hq[k], Bq[k], Cq[k], Q[k], Es[k], Bs[k], Cs[k]
    bk, ck, nk, ok, fk = bnorm[k], cnorm[k], normE[k], out[k], flags[k]
    for j in range(j0, j1):
        fk[j] = _point(Hk, Bk, Ck, Qk, Ek, Bsk, Csk, bk, ck, nk, d[j], refine_above,
                       W, X, Xo, R, ell, swp, Z, XN, YN, DI, ok[j])


@njit(cache=True, nogil=True, parallel=True, error_model="numpy")
def _kernel_parallel(Hq, Bq, Cq, Q, Es, Bs, Cs, bnorm, cnorm, normE, d, refine_above, out, flags):  # pragma: no cover
    N, n, _ = Hq.shape
    m = Bq.shape[2]
    p = Cq.shape[1]
    nw = d.shape[0]
    nb = (nw + _BLOCK - 1) // _BLOCK
    for t in prange(N * nb):
        k = t // nb
        j0 = (t - k * nb) * _BLOCK
        _points(Hq, Bq, Cq, Q, Es, Bs, Cs, bnorm, cnorm, normE, d, refine_above, out, flags, k, j0,
                min(nw, j0 + _BLOCK), _workspace(n, m, p))


@njit(cache=True, nogil=True, error_model="numpy")
def _kernel_serial(Hq, Bq, Cq, Q, Es, Bs, Cs, bnorm, cnorm, normE, d, refine_above, out, flags):  # pragma: no cover
    N, n, _ = Hq.shape
    ws = _workspace(n, Bq.shape[2], Cq.shape[1])
    for k in range(N):
        _points(Hq, Bq, Cq, Q, Es, Bs, Cs, bnorm, cnorm, normE, d, refine_above, out, flags, k, 0, d.shape[0], ws)


def solve_points(
    Hq: np.ndarray,
    Bq: np.ndarray,
    Cq: np.ndarray,
    Q: np.ndarray,
    Es: np.ndarray,
    Bs: np.ndarray,
    Cs: np.ndarray,
    normE: np.ndarray,
    d: np.ndarray,
    refine_above: float = REFINE_ABOVE,
) -> tuple[np.ndarray, np.ndarray]:
    """``Cs_k (d_j I - Es_k)^{-1} Bs_k`` for every system k and point j, and per-point flags.

    Shapes: ``Hq, Q, Es`` (N, n, n); ``Bq, Bs`` (N, n, m); ``Cq, Cs`` (N, p, n);
    ``normE`` (N,) Frobenius norms of ``Es``; ``d`` (nw,) complex. Returns
    ``(G, flags)`` with ``G`` of shape (N, nw, p, m) complex and ``flags``
    (N, nw) int8 holding :data:`POINT_PLAIN`, :data:`POINT_REFINED` or
    :data:`POINT_SINGULAR` (a point on a pole: every entry ``inf``).
    """
    N, n, _ = Hq.shape
    m = Bq.shape[2]
    p = Cq.shape[1]
    nw = d.shape[0]
    out = np.zeros((N, nw, p, m), dtype=complex)
    flags = np.zeros((N, nw), dtype=np.int8)
    if n == 0 or N == 0 or nw == 0:
        return out, flags
    cplx = any(np.iscomplexobj(x) for x in (Hq, Bq, Cq, Q, Es, Bs, Cs))
    dtype = complex if cplx else float
    arrays = [np.ascontiguousarray(x, dtype=dtype) for x in (Hq, Bq, Cq, Q, Es, Bs, Cs)]
    kern = _kernel_parallel if N * nw >= _PARALLEL_MIN_POINTS else _kernel_serial
    with np.errstate(all="ignore"):
        bnorm = np.ascontiguousarray(np.linalg.norm(Bs, axis=1))  # (N, m) column norms
        cnorm = np.ascontiguousarray(np.linalg.norm(Cs, axis=2))  # (N, p) row norms
        kern(*arrays, bnorm, cnorm, np.ascontiguousarray(normE, dtype=float),
             np.ascontiguousarray(d, dtype=complex), float(refine_above), out, flags)
    return out, flags
