"""Exact (power-of-two) diagonal state scaling and scaled PBH margins.

The thesis plants span up to 30 orders of magnitude (the Chapter 5 discrete
``B`` runs from 4e-5 to 1.5e10, the Goh ``B`` from 1e-19 to 4e-5). Every
routine in :mod:`dvsc.lti` works in coordinates ``x = T * x_s`` with ``T`` a
vector of powers of two, so that the similarity transform itself is exact
(multiplying by a power of two only changes the floating-point exponent) and
the matrices the solvers see have entries of comparable size.
"""

from __future__ import annotations

from typing import Any, Literal

import numpy as np
import scipy.linalg as sla

from .._validate import as_square, check_AB, check_AC

__all__ = [
    "state_scaling",
    "input_scaling",
    "pow2",
    "controllability_margin",
    "observability_margin",
]


def pow2(x: np.ndarray) -> np.ndarray:
    """Round positive numbers to the nearest power of two (exact scaling factors)."""
    x = np.asarray(x, dtype=float)
    out = np.ones_like(x)
    ok = np.isfinite(x) & (x > 0)
    out[ok] = np.exp2(np.round(np.log2(x[ok])))
    return out


def _balance_vector(M: np.ndarray) -> np.ndarray:
    """Power-of-two diagonal ``d`` with ``diag(d)^-1 M diag(d)`` balanced (LAPACK gebal, no permutation)."""
    # (SciPy casts LAPACK's unused permutation output to int, which can warn; we use only d)
    with np.errstate(invalid="ignore"):
        _, (d, _perm) = sla.matrix_balance(M, permute=False, separate=True)
    return pow2(np.asarray(d, dtype=float))


def state_scaling(A: Any, B: Any | None = None, C: Any | None = None) -> np.ndarray:
    """Power-of-two diagonal state scaling ``T`` (``x = T * x_s``).

    ``T`` balances the block matrix ``[[A, B], [C, 0]]`` (or the parts given)
    by LAPACK's ``gebal`` without permutation, so that in the scaled
    coordinates ``A_s = T^-1 A T``, ``B_s = T^-1 B``, ``C_s = C T`` rows and
    columns have comparable norms. Every entry of ``T`` is a power of two, so
    the transformation introduces no rounding error.

    Parameters
    ----------
    A : (n, n) array_like
    B : (n, m) array_like, optional
    C : (p, n) array_like, optional

    Returns
    -------
    T : (n,) ndarray of powers of two, normalised so that its geometric mean
        is close to 1.
    """
    A = as_square(A, "A")
    n = A.shape[0]
    if B is not None:
        A, B = check_AB(A, B)
    if C is not None:
        A, C = check_AC(A, C)
    m = 0 if B is None else B.shape[1]
    p = 0 if C is None else C.shape[0]
    N = n + m + p
    M = np.zeros((N, N))
    M[:n, :n] = A
    if B is not None:
        M[:n, n:n + m] = B
    if C is not None:
        M[n + m:, :n] = C
    # the input rows and output columns are zero, so gebal leaves the inputs and
    # outputs unscaled: B and C enter as fixed couplings the states balance against
    d = _balance_vector(M)
    T = d[:n]
    # normalise (by a power of two) so that the geometric mean of T is about 1
    T = T / pow2(np.array([np.exp(np.mean(np.log(T)))]))[0]
    return T


def input_scaling(B_s: np.ndarray) -> np.ndarray:
    """Power-of-two input scaling ``S`` (``u = S * u_s``) giving ``B_s`` columns of norm about 1."""
    nrm = np.linalg.norm(B_s, axis=0)
    nrm[nrm == 0] = 1.0
    return pow2(1.0 / nrm)


def _pbh_min(A_s: np.ndarray, B_s: np.ndarray, modes: np.ndarray) -> float:
    n = A_s.shape[0]
    scale = max(np.linalg.norm(A_s, 2), np.linalg.norm(B_s, 2), np.finfo(float).tiny)
    worst = np.inf
    for lam in modes:
        Mlam = np.hstack([A_s - lam * np.eye(n), B_s])
        s = np.linalg.svd(Mlam, compute_uv=False)
        worst = min(worst, float(s[-1]) / scale if s.size >= n else 0.0)
    return worst


def _unstable_modes(ev: np.ndarray, discrete: bool | None) -> np.ndarray:
    if discrete is None:
        return ev
    if discrete:
        return ev[np.abs(ev) >= 1 - 1e-12]
    return ev[np.real(ev) >= -1e-12 * max(1.0, float(np.max(np.abs(ev))))]


def controllability_margin(
    A: Any, B: Any, *, modes: Literal["all", "unstable_discrete", "unstable_continuous"] = "all"
) -> float:
    """Scaled PBH controllability margin.

    ``min over eigenvalues lam of A of sigma_min([A_s - lam I, B_s]) / max(||A_s||_2, ||B_s||_2)``
    computed in the power-of-two scaled coordinates of :func:`state_scaling`
    (``A_s = T^-1 A T``, ``B_s = T^-1 B / s`` with ``s`` a power of two making
    ``B_s``'s columns of norm about 1). The value is 0 for an uncontrollable
    mode and of order 1 for a well-controllable one. Because it is evaluated
    after balancing, it is insensitive to how the states were scaled (not
    exactly invariant: the balancing's fixed point depends on the starting
    scaling; on the RPV re-scaled by 2^+-20 it moves by a factor of about 16,
    where the unbalanced PBH value would move by 1e12). ``modes`` restricts the
    minimum to unstable modes (``|lam| >= 1`` or ``Re lam >= 0``), which
    makes it a stabilizability margin. Returns ``inf`` when no mode qualifies.
    """
    A, B = check_AB(A, B)
    T = state_scaling(A, B)
    A_s = A * (1 / T)[:, None] * T[None, :]
    B_s = B / T[:, None]
    B_s = B_s * input_scaling(B_s)[None, :]
    ev = np.linalg.eigvals(A_s)
    disc = {"all": None, "unstable_discrete": True, "unstable_continuous": False}[modes]
    return _pbh_min(A_s, B_s, _unstable_modes(ev, disc))


def observability_margin(
    A: Any, C: Any, *, modes: Literal["all", "unstable_discrete", "unstable_continuous"] = "all"
) -> float:
    """Scaled PBH observability margin: :func:`controllability_margin` of ``(A', C')``."""
    A, C = check_AC(A, C)
    return controllability_margin(A.T, C.T, modes=modes)
