"""Batched evaluation of ``C (sI - A)^{-1} B`` at many points ``s``.

The state matrix of each system is reduced once to upper Hessenberg form,
``A = Q Hq Q'`` (:func:`scipy.linalg.hessenberg`, orthogonal ``Q``), so that

    C (sI - A)^{-1} B = (C Q) (sI - Hq)^{-1} (Q' B).

Each shifted Hessenberg system ``(sI - Hq) X = Q'B`` is solved by Gaussian
elimination with adjacent-row partial pivoting (the backward-stable
Hessenberg LU of Wilkinson; growth factor at most n), which costs O(n^2)
per point instead of the O(n^3) of a dense solve. The kernel is compiled
with numba and loops over (system, frequency) pairs in machine code, so
nothing in Python runs once per frequency.
"""

from __future__ import annotations

import numpy as np
import scipy.linalg
from numba import njit, prange


def balance_vector(A: np.ndarray, B: np.ndarray, C: np.ndarray) -> np.ndarray:
    """Power-of-two state scaling ``d`` that balances ``[[A, B], [C, 0]]``.

    LAPACK ``gebal`` (no permutation) on the padded block matrix; with
    ``x = d * x_s`` the scaled system ``(A_s, B_s, C_s) = (d^-1 A d, d^-1 B, C d)``
    has rows and columns of comparable size, and the similarity is exact
    (powers of two only change exponents). Without it the Hessenberg
    reduction of the disk-drive models (entries from 1e-14 to 1e11) loses
    up to 8 digits at high frequency.
    """
    n = A.shape[0]
    m = B.shape[1]
    p = C.shape[0]
    N = n + m + p
    M = np.zeros((N, N), dtype=A.dtype if np.iscomplexobj(A) else float)
    M[:n, :n] = A
    M[:n, n : n + m] = B
    M[n + m :, :n] = C
    if not np.any(M):
        return np.ones(n)
    _, (d, _perm) = scipy.linalg.matrix_balance(M, permute=False, separate=True)
    d = np.asarray(d[:n], dtype=float)
    d[~np.isfinite(d) | (d <= 0)] = 1.0
    return np.exp2(np.round(np.log2(d)))


def reduce_batch(
    A: np.ndarray, B: np.ndarray, C: np.ndarray
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Balance and reduce each system of a stack to Hessenberg form.

    A: (N, n, n), B: (N, n, m), C: (N, p, n). Returns ``(Hq, Bq, Cq)`` with
    ``C_k (sI - A_k)^{-1} B_k = Cq_k (sI - Hq_k)^{-1} Bq_k`` exactly in exact
    arithmetic: ``A_k = d Q Hq Q^H d^-1`` (``d`` from :func:`balance_vector`,
    ``Q`` orthogonal/unitary), ``Bq = Q^H d^-1 B``, ``Cq = C d Q``.
    """
    N, n, _ = A.shape
    dtype = complex if (np.iscomplexobj(A) or np.iscomplexobj(B) or np.iscomplexobj(C)) else float
    Hq = np.empty((N, n, n), dtype=dtype)
    Bq = np.empty(B.shape, dtype=dtype)
    Cq = np.empty(C.shape, dtype=dtype)
    for k in range(N):  # one reduction per system, never per frequency
        d = balance_vector(A[k], B[k], C[k])
        As = A[k] / d[:, None] * d[None, :]
        Bs = B[k] / d[:, None]
        Cs = C[k] * d[None, :]
        if n <= 2:
            Hq[k], Bq[k], Cq[k] = As, Bs, Cs
        else:
            Hk, Qk = scipy.linalg.hessenberg(As, calc_q=True)
            Hq[k] = Hk
            Bq[k] = np.conj(Qk).T @ Bs
            Cq[k] = Cs @ Qk
    return Hq, Bq, Cq


@njit(cache=True, nogil=True, error_model="numpy")
def _solve_point(Hk, Bk, Ck, sj, W, X, out_kj):  # pragma: no cover - compiled
    """One point: out_kj = Ck (sj I - Hk)^{-1} Bk, using the work arrays W, X."""
    n = Hk.shape[0]
    m = Bk.shape[1]
    p = Ck.shape[0]
    # W = [sI - Hq | Bq]; row r of a Hessenberg matrix starts at column r-1
    for r in range(n):
        c0 = r - 1 if r > 0 else 0
        for c in range(c0, n):
            W[r, c] = -Hk[r, c]
        W[r, r] += sj
        for c in range(m):
            W[r, n + c] = Bk[r, c]
    # forward elimination with adjacent-row pivoting (1-norm of the complex
    # pivot); a swap and the elimination are fused into one pass over the row
    for i in range(n - 1):
        a0 = W[i, i]
        a1 = W[i + 1, i]
        if abs(a1.real) + abs(a1.imag) > abs(a0.real) + abs(a0.imag):
            ell = a0 / a1
            W[i, i] = a1
            for c in range(i + 1, n + m):
                top = W[i + 1, c]
                bot = W[i, c]
                W[i, c] = top
                W[i + 1, c] = bot - ell * top
        elif a1 != 0:
            ell = a1 / a0
            for c in range(i + 1, n + m):
                W[i + 1, c] -= ell * W[i, c]
    # back substitution with the upper-triangular factor
    for i in range(n - 1, -1, -1):
        dinv = 1.0 / W[i, i]
        for c in range(m):
            acc = W[i, n + c]
            for q in range(i + 1, n):
                acc -= W[i, q] * X[q, c]
            X[i, c] = acc * dinv
    for a in range(p):
        for c in range(m):
            acc = 0j
            for q in range(n):
                acc += Ck[a, q] * X[q, c]
            out_kj[a, c] = acc


# frequencies handled by one task of the parallel kernel (work arrays are
# allocated once per task)
_BLOCK = 64


@njit(cache=True, nogil=True, parallel=True, error_model="numpy")
def _kernel(Hq, Bq, Cq, s, out):  # pragma: no cover - compiled
    N, n, _ = Hq.shape
    m = Bq.shape[2]
    nw = s.shape[0]
    nb = (nw + _BLOCK - 1) // _BLOCK
    for t in prange(N * nb):
        k = t // nb
        j0 = (t - k * nb) * _BLOCK
        j1 = min(nw, j0 + _BLOCK)
        W = np.empty((n, n + m), dtype=np.complex128)
        X = np.empty((n, m), dtype=np.complex128)
        for j in range(j0, j1):
            _solve_point(Hq[k], Bq[k], Cq[k], s[j], W, X, out[k, j])


@njit(cache=True, nogil=True, error_model="numpy")
def _kernel_serial(Hq, Bq, Cq, s, out):  # pragma: no cover - compiled
    N, n, _ = Hq.shape
    m = Bq.shape[2]
    nw = s.shape[0]
    W = np.empty((n, n + m), dtype=np.complex128)
    X = np.empty((n, m), dtype=np.complex128)
    for k in range(N):
        for j in range(nw):
            _solve_point(Hq[k], Bq[k], Cq[k], s[j], W, X, out[k, j])


# Below this many (system, frequency) points the thread-pool start-up of the
# parallel kernel costs more than it saves.
_PARALLEL_MIN_POINTS = 4096


def resolvent_products(
    Hq: np.ndarray, Bq: np.ndarray, Cq: np.ndarray, s: np.ndarray
) -> np.ndarray:
    """``Cq_k (s_j I - Hq_k)^{-1} Bq_k`` for every system k and point j.

    Hq: (N, n, n) upper Hessenberg; Bq: (N, n, m); Cq: (N, p, n); s: (nw,).
    Returns shape (N, nw, p, m), complex. A point that is an eigenvalue
    gives inf/nan entries (no exception).
    """
    N, n, _ = Hq.shape
    m = Bq.shape[2]
    p = Cq.shape[1]
    nw = s.shape[0]
    out = np.zeros((N, nw, p, m), dtype=complex)
    if n == 0 or N == 0 or nw == 0:
        return out
    dtype = complex if (np.iscomplexobj(Hq) or np.iscomplexobj(Bq) or np.iscomplexobj(Cq)) else float
    kern = _kernel if N * nw >= _PARALLEL_MIN_POINTS else _kernel_serial
    with np.errstate(all="ignore"):
        kern(
            np.ascontiguousarray(Hq, dtype=dtype),
            np.ascontiguousarray(Bq, dtype=dtype),
            np.ascontiguousarray(Cq, dtype=dtype),
            np.ascontiguousarray(s, dtype=complex),
            out,
        )
    return out
