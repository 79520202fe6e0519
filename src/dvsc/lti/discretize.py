"""Exact zero-order-hold discretization and Van Loan integrals.

SciPy's ``expm`` (Pade with scaling and squaring) is accurate in norm, but on
the thesis plants the entries span 30 orders of magnitude and a norm-wise
error of 1e-16 leaves the small entries with few correct digits (GNU Octave's
``c2d`` loses 6 significant digits on the windage model). Before every
exponential we scale the block matrix by an exact power-of-two diagonal
similarity (LAPACK ``gebal`` without permutation) and compute ``e^M - I``
(Taylor series of ``phi1`` plus squaring ``S <- S^2 + 2S``), never adding
the identity to small numbers; the entries are then all computed to near
machine precision relative to their own size, and mapping back is exact.
"""

from __future__ import annotations

from typing import Any

import numpy as np
import scipy.linalg as sla

from .._validate import as_matrix, as_positive, as_scalar, as_square, as_statespace_arrays, check_AB
from ..errors import InputError
from .scaling import _balance_vector

__all__ = ["c2d", "c2d_sys", "c2d_delay", "van_loan", "expm_scaled", "expm1_scaled"]


def _expm1_taylor(X: np.ndarray) -> np.ndarray:
    """``e^X - I`` by a degree-18 Taylor series of ``phi1`` and squaring ``S <- S^2 + 2 S``.

    Working with ``e^X - I`` (never forming ``I + small``) keeps every entry
    accurate relative to its own size: on the thesis models the
    component-wise relative error is about 2e-16, where SciPy's Pade-based
    ``expm`` leaves 7e-12 in the small entries of the integrator-augmented
    RPV and 5e-12 in the mismatched windage model (measured against mpmath).
    """
    n = X.shape[0]
    nrm = float(np.linalg.norm(X, 1))
    s = 0 if nrm <= 0.25 else int(np.ceil(np.log2(nrm / 0.25)))
    Xs = X / 2.0**s
    eye = np.eye(n)
    phi = eye.copy()
    for k in range(18, 0, -1):  # phi1(X) = sum X^k / (k+1)!, Horner
        phi = eye + (Xs @ phi) / (k + 1)
    S = Xs @ phi
    for _ in range(s):
        S = S @ S + 2.0 * S
    return S


def expm1_scaled(M: Any) -> np.ndarray:
    """``expm(M) - I`` computed as ``D (e^{D^-1 M D} - I) D^-1`` with ``D`` an exact power-of-two balancing.

    Component-wise accurate on the thesis models (see :func:`_expm1_taylor`).
    The result is cross-checked norm-wise against ``scipy.linalg.expm``.
    """
    M = as_square(M, "M")
    n = M.shape[0]
    d = _balance_vector(M)
    Ms = M * (1.0 / d)[:, None] * d[None, :]
    S = _expm1_taylor(Ms)
    E_ref = sla.expm(Ms)
    gap = np.linalg.norm(S + np.eye(n) - E_ref, 1)
    if not np.all(np.isfinite(S)) or gap > 1e-10 * max(1.0, np.linalg.norm(E_ref, 1)):
        # far outside the thesis regime (huge norms): trust SciPy's expm
        S = E_ref - np.eye(n)
    return S * d[:, None] * (1.0 / d)[None, :]


def expm_scaled(M: Any) -> np.ndarray:
    """``expm(M)`` from :func:`expm1_scaled` (exact power-of-two balancing, then ``I + (e^M - I)``)."""
    S = expm1_scaled(M)
    return S + np.eye(S.shape[0])


def c2d(A: Any, B: Any, ts: float) -> tuple[np.ndarray, np.ndarray]:
    """Exact zero-order-hold discretization (MATLAB ``[Ad, Bd] = c2d(A, B, ts)``).

    Produces eqs. (2.56)-(2.57) from the Goh plant and eq. (5.7) from listing
    C.1 (ERRATA: eq. 5.8 is printed 10x too small). ``Ad = e^{A ts}``, ``Bd = int_0^ts e^{A s} ds B`` (ERRATA: MATLAB's
    ``c2d``), from the exponential of the block matrix ``[[A, B], [0, 0]] ts``
    after exact power-of-two balancing.

    Parameters
    ----------
    A : (n, n) array_like
    B : (n, m) array_like
    ts : float, sampling time > 0

    Returns
    -------
    Ad : (n, n) ndarray
    Bd : (n, m) ndarray
    """
    A, B = check_AB(A, B)
    ts = as_positive(ts, "ts")
    n, m = B.shape
    M = np.zeros((n + m, n + m))
    M[:n, :n] = A * ts
    M[:n, n:] = B * ts
    S = expm1_scaled(M)
    return np.eye(n) + S[:n, :n], S[:n, n:].copy()


def c2d_sys(sys: Any, ts: float):
    """ZOH-discretize a continuous ``control.StateSpace`` (C, D unchanged; ``dt = ts``)."""
    import control

    A, B, C, D, dt = as_statespace_arrays(sys, "sys")
    if dt:
        raise InputError(f"sys must be continuous (dt = 0 or None); got dt = {dt}")
    Ad, Bd = c2d(A, B, ts)
    return control.StateSpace(Ad, Bd, C, D, float(ts))


def c2d_delay(A: Any, B: Any, ts: float, tau: float) -> tuple[np.ndarray, np.ndarray]:
    """Exact ZOH discretization with an input delay ``0 <= tau < ts``.

    The plant ``x' = A x + B u(t - tau)`` under a zero-order hold sees, in
    sample interval ``k``, ``u(k-1)`` for ``tau`` seconds and then ``u(k)``.
    With the augmented state ``z(k) = [x(k); u(k-1)]`` (``n + m`` states)::

        x(k+1)   = Ad x(k) + B1 u(k-1) + B0 u(k)
        u(k)     = u(k)                       (stored for the next step)

        B0 = int_0^{ts - tau} e^{A s} ds B,   B1 = e^{A (ts - tau)} int_0^{tau} e^{A s} ds B

    so ``Ad_aug = [[Ad, B1], [0, 0]]`` and ``Bd_aug = [[B0], [I]]``. For
    ``tau = 0`` the extra states are decoupled (``B1 = 0``).
    """
    A, B = check_AB(A, B)
    ts = as_positive(ts, "ts")
    tau = as_scalar(tau, "tau")
    if not 0 <= tau < ts:
        raise InputError(f"tau must satisfy 0 <= tau < ts = {ts}; got tau = {tau}")
    n, m = B.shape
    Phi1, G1 = c2d(A, B, ts - tau)
    if tau > 0:
        Phi2, G2 = c2d(A, B, tau)
    else:
        Phi2, G2 = np.eye(n), np.zeros((n, m))
    Ad = Phi1 @ Phi2
    B1 = Phi1 @ G2
    B0 = G1
    Aa = np.zeros((n + m, n + m))
    Aa[:n, :n] = Ad
    Aa[:n, n:] = B1
    Ba = np.zeros((n + m, m))
    Ba[:n] = B0
    Ba[n:] = np.eye(m)
    return Aa, Ba


def van_loan(A: Any, G: Any, Q: Any, ts: float) -> np.ndarray:
    """Van Loan integral ``Qd = int_0^ts e^{A s} G Q G' e^{A' s} ds``.

    Computed from one block exponential (Van Loan 1978)::

        expm([[-A, G Q G'], [0, A']] ts) = [[., F12], [0, F22]],   Qd = F22' F12

    after exact power-of-two balancing. ``G`` may be ``None`` (identity).
    The result is symmetrised.
    """
    A = as_square(A, "A")
    n = A.shape[0]
    if G is None:
        G = np.eye(n)
    A, G = check_AB(A, G, nameB="G")
    q = G.shape[1]
    Q = as_matrix(Q, "Q", shape=(q, q))
    ts = as_positive(ts, "ts")
    W = G @ Q @ G.T
    M = np.zeros((2 * n, 2 * n))
    M[:n, :n] = -A * ts
    M[:n, n:] = W * ts
    M[n:, n:] = A.T * ts
    S = expm1_scaled(M)
    F12 = S[:n, n:]
    Qd = F12 + S[n:, n:].T @ F12  # F22' F12 with F22 = I + S22
    return 0.5 * (Qd + Qd.T)
