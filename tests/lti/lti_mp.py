"""High-precision (mpmath, 50 digits) references for the LTI tests."""

from __future__ import annotations

import mpmath as mp
import numpy as np

DPS = 50


def to_mp(M: np.ndarray) -> mp.matrix:
    M = np.atleast_2d(np.asarray(M, dtype=float))
    out = mp.matrix(M.shape[0], M.shape[1])
    for i in range(M.shape[0]):
        for j in range(M.shape[1]):
            out[i, j] = mp.mpf(float(M[i, j]))  # exact binary value
    return out


def to_np(M: mp.matrix) -> np.ndarray:
    return np.array([[float(M[i, j]) for j in range(M.cols)] for i in range(M.rows)])


def zoh_exact(A: np.ndarray, B: np.ndarray, ts: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(Ad - I, Ad, Bd) from mpmath's expm of [[A, B], [0, 0]] ts at 50 digits.

    The product A*ts is formed in floating point first, exactly as dvsc.lti.c2d
    does, so that the reference is the exact ZOH of the same binary data.
    """
    n, m = B.shape
    with mp.workdps(DPS):
        M = mp.zeros(n + m, n + m)
        At = to_mp(A * ts)
        Bt = to_mp(B * ts)
        for i in range(n):
            for j in range(n):
                M[i, j] = At[i, j]
            for j in range(m):
                M[i, n + j] = Bt[i, j]
        E = mp.expm(M)
        S = E - mp.eye(n + m)
        S_np = to_np(S)
        Ad = to_np(E)
    return S_np[:n, :n], Ad[:n, :n], S_np[:n, n:]


def van_loan_exact(A: np.ndarray, W: np.ndarray, ts: float) -> np.ndarray:
    """int_0^ts e^{As} W e^{A's} ds from the Van Loan block exponential at 50 digits."""
    n = A.shape[0]
    with mp.workdps(DPS):
        M = mp.zeros(2 * n, 2 * n)
        mA = to_mp(-A * ts)
        mW = to_mp(W * ts)
        mAt = to_mp(A.T * ts)
        for i in range(n):
            for j in range(n):
                M[i, j] = mA[i, j]
                M[i, n + j] = mW[i, j]
                M[n + i, n + j] = mAt[i, j]
        E = mp.expm(M)
        F12 = E[0:n, n : 2 * n]
        F22 = E[n : 2 * n, n : 2 * n]
        Qd = F22.T * F12
        return to_np(Qd)


def rel_entrywise(got: np.ndarray, ref: np.ndarray) -> float:
    """max over entries of |got - ref| / |ref|; entries with ref == 0 must be 0 in got too (else inf)."""
    got = np.asarray(got)
    ref = np.asarray(ref)
    nz = ref != 0
    err = float(np.max(np.abs(got[nz] - ref[nz]) / np.abs(ref[nz]))) if nz.any() else 0.0
    if np.any(got[~nz] != 0):
        return float("inf")
    return err


def dare_residual_mp(A, B, Q, R, X, N=None) -> float:
    """Relative DARE residual (dvsc definition) of the given float X, evaluated at 50 digits."""
    n, m = B.shape
    if N is None:
        N = np.zeros((n, m))
    with mp.workdps(DPS):
        mA, mB, mQ, mR, mX, mN = map(to_mp, (A, B, Q, R, X, N))
        AXA = mA.T * mX * mA
        L = mB.T * mX * mA + mN.T
        G = mR + mB.T * mX * mB
        LGL = L.T * mp.inverse(G) * L
        Res = AXA - mX - LGL + mQ
        den = mp.mnorm(AXA, "f") + mp.mnorm(mX, "f") + mp.mnorm(LGL, "f") + mp.mnorm(mQ, "f")
        return float(mp.mnorm(Res, "f") / den)


def care_residual_mp(A, B, Q, R, X, N=None) -> float:
    """Relative CARE residual (dvsc definition) of the given float X, evaluated at 50 digits."""
    n, m = B.shape
    if N is None:
        N = np.zeros((n, m))
    with mp.workdps(DPS):
        mA, mB, mQ, mR, mX, mN = map(to_mp, (A, B, Q, R, X, N))
        AX = mA.T * mX
        L = mB.T * mX + mN.T
        LRL = L.T * mp.inverse(mR) * L
        Res = AX + AX.T - LRL + mQ
        den = 2 * mp.mnorm(AX, "f") + mp.mnorm(LRL, "f") + mp.mnorm(mQ, "f")
        return float(mp.mnorm(Res, "f") / den)


def _kron_solve(Ac, Res, discrete):
    """Solve Ac' dX Ac - dX = -Res (discrete) or Ac' dX + dX Ac = -Res in mpmath (Kronecker form)."""
    n = Ac.rows
    L = mp.zeros(n * n, n * n)
    for i in range(n):
        for j in range(n):
            r = i * n + j
            for k in range(n):
                for l in range(n):
                    if discrete:
                        L[r, k * n + l] += Ac[k, i] * Ac[l, j]
                    else:
                        if l == j:
                            L[r, k * n + l] += Ac[k, i]
                        if k == i:
                            L[r, k * n + l] += Ac[l, j]
            if discrete:
                L[r, r] -= 1
    rhs = mp.matrix([-Res[i, j] for i in range(n) for j in range(n)])
    d = mp.lu_solve(L, rhs)
    out = mp.matrix(n, n)
    for i in range(n):
        for j in range(n):
            out[i, j] = d[i * n + j]
    return out


def riccati_newton_mp(A, B, Q, R, X0, *, discrete, N=None, steps=3):
    """The exact stabilizing solution near X0 by Newton's method at DPS digits: (X*, K*) as floats.

    Newton converges quadratically from a start accurate to ~1e-15, so 3 steps reach 50 digits; the
    result is rounded to double only at the end.
    """
    n, m = B.shape
    if N is None:
        N = np.zeros((n, m))
    with mp.workdps(DPS):
        mA, mB, mQ, mR, mN, X = map(to_mp, (A, B, Q, R, N, X0))
        for _ in range(steps):
            if discrete:
                G = mR + mB.T * X * mB
                K = mp.inverse(G) * (mB.T * X * mA + mN.T)
                Res = mA.T * X * mA - X - (mB.T * X * mA + mN.T).T * K + mQ
            else:
                K = mp.inverse(mR) * (mB.T * X + mN.T)
                Res = mA.T * X + X * mA - (mB.T * X + mN.T).T * K + mQ
            X = X + _kron_solve(mA - mB * K, Res, discrete)
            X = (X + X.T) / 2
        if discrete:
            K = mp.inverse(mR + mB.T * X * mB) * (mB.T * X * mA + mN.T)
        else:
            K = mp.inverse(mR) * (mB.T * X + mN.T)
        return to_np(X), to_np(K)
