"""Riccati residuals evaluated so that the reported number is never below the true one.

Relative residual (the number every result reports)::

    DARE  Res = A^H X A - X - L^H G^-1 L + Q,   G = R + B^H X B,  L = B^H X A + N^H
          rel = ||Res||_F / (||A^H X A||_F + ||X||_F + ||L^H G^-1 L||_F + ||Q||_F)
    CARE  Res = A^H X + X A - L^H R^-1 L + Q,   L = B^H X + N^H
          rel = ||Res||_F / (2 ||A^H X||_F + ||L^H R^-1 L||_F + ||Q||_F)

:func:`evaluate` forms every product in double-double arithmetic
(:mod:`dvsc.lti._dd`, exact products), solves for ``G^-1 L`` with two steps
of iterative refinement, and adds an entrywise bound of what is left
(product round-off of order 1e-32 and the refinement's remaining error).
The reported ``rel`` is ``(||Res|| + ||bound||)(1 + c eps) / den``: an upper
bound of the exact relative residual of the given (floating-point) ``X``,
which a 50-digit evaluation confirms in the tests. :func:`floating` is the
plain double evaluation, used only inside the warm-start Newton phase.
"""

from __future__ import annotations

import warnings
from typing import NamedTuple

import numpy as np
import scipy.linalg as sla

from .._tol import EPS
from . import _dd
from ._dd import DD

__all__ = ["Evaluation", "GainSolver", "evaluate", "floating"]

#: Up to this many inputs :class:`GainSolver` applies an explicit inverse (see there).
EXPLICIT_MAX = 32


class GainSolver:
    """Solves with ``G`` (``R + B^H X B`` or ``R``), factored once; least squares if ``G`` is singular.

    Up to :data:`EXPLICIT_MAX` inputs the inverse is formed once, one column at
    a time, and applied by a matrix product: LAPACK solves with several
    right-hand sides wake OpenBLAS's worker threads, which on a loaded machine
    costs milliseconds per call for a 2 x 2 system (measured by H2 and here),
    while a product of that size stays single-threaded. The refinement in
    :func:`_refined_solve` corrects the inverse's round-off.
    """

    def __init__(self, G: np.ndarray):
        self.G = G
        self._lu = None
        self._inv: np.ndarray | None = None
        with warnings.catch_warnings():
            warnings.simplefilter("ignore", sla.LinAlgWarning)
            try:
                lu = sla.lu_factor(G, check_finite=False)
                d = np.abs(np.diag(lu[0]))
                if np.all(np.isfinite(lu[0])) and d.size and np.min(d) > 0:
                    self._lu = lu
            except (np.linalg.LinAlgError, ValueError):
                pass
        m = G.shape[0]
        if self._lu is not None and m <= EXPLICIT_MAX:
            eye = np.eye(m, dtype=G.dtype)
            self._inv = np.column_stack([sla.lu_solve(self._lu, eye[:, k], check_finite=False) for k in range(m)])

    def __call__(self, rhs: np.ndarray) -> np.ndarray:
        """``G^-1 rhs``."""
        if self._inv is not None:
            return self._inv @ rhs
        if self._lu is not None:
            return sla.lu_solve(self._lu, rhs, check_finite=False)
        return np.linalg.lstsq(self.G, rhs, rcond=None)[0]

    def inverse(self) -> np.ndarray:
        """``G^-1`` (``inf`` entries when ``G`` is singular)."""
        if self._inv is not None:
            return self._inv
        if self._lu is None:
            return np.full(self.G.shape, np.inf)
        return sla.lu_solve(self._lu, np.eye(self.G.shape[0], dtype=self.G.dtype), check_finite=False)


class Evaluation(NamedTuple):
    """The residual of one ``X``, its gain and the pieces the refinement needs."""

    Res: np.ndarray  #: residual matrix (the double nearest the double-double value)
    rel: float  #: relative residual, an upper bound (module docstring)
    K: np.ndarray  #: gain ``G^-1 L`` (DARE) / ``R^-1 L`` (CARE), to double precision
    Ac: np.ndarray  #: closed loop ``A - B K``
    G: np.ndarray  #: ``R + B^H X B`` (DARE) or ``R`` (CARE)
    bound: float  #: Frobenius norm of the entrywise evaluation-error bound (absolute)
    Gs: GainSolver  #: solves with ``G``
    Ebound: np.ndarray  #: the entrywise evaluation-error bound itself


def _h(M: np.ndarray) -> np.ndarray:
    return M.conj().T


def _abs(x: DD | np.ndarray) -> np.ndarray:
    return np.abs(x.hi) + np.abs(x.lo) if isinstance(x, DD) else np.abs(x)


def _refined_solve(
    G: DD | np.ndarray, L: DD, dG: np.ndarray, dL: np.ndarray
) -> tuple[DD, np.ndarray, GainSolver]:
    """``G^-1 L`` to double-double accuracy, with an entrywise bound of its error.

    Two refinement steps with the residual ``L - G K`` formed exactly; the
    bound is ``|G^-1| (|r| + dL + dG |K|)`` with ``r`` the final residual and
    ``dG``, ``dL`` the bounds on ``G``'s and ``L``'s own evaluation errors.
    """
    Gs = GainSolver(_dd.value(G) if isinstance(G, DD) else G)
    K = _dd.dd(Gs(_dd.value(L)))
    for _ in range(2):
        r = _dd.add(L, _dd.neg(_dd.matmul(G, K)))
        K = _dd.add(K, _dd.dd(Gs(_dd.value(r))))
    r = _dd.add(L, _dd.neg(_dd.matmul(G, K)))
    with np.errstate(invalid="ignore"):
        err = np.abs(Gs.inverse()) @ (_abs(r) + dL + dG @ _abs(K) + _dd.product_error_bound(G, K))
    return K, err, Gs


def evaluate(A, B, Q, R, N, X, *, discrete: bool) -> Evaluation:
    """Residual of ``X`` (module docstring), accurate to about 1e-32 relative to its terms."""
    AH, BH = _h(A), _h(B)
    NH = _h(N)
    pe = _dd.product_error_bound
    XB = _dd.matmul(X, B)
    dXB = pe(X, B)
    if discrete:
        XA = _dd.matmul(X, A)
        dXA = pe(X, A)
        AXA = _dd.matmul(AH, XA)
        dAXA = np.abs(AH) @ dXA + pe(AH, XA)
        L = _dd.add(_dd.matmul(BH, XA), _dd.dd(NH))
        dL = np.abs(BH) @ dXA + pe(BH, XA)
        G = _dd.add(_dd.matmul(BH, XB), _dd.dd(R))
        dG = np.abs(BH) @ dXB + pe(BH, XB)
        K, dK, Gs = _refined_solve(G, L, dG, dL)
        first = _dd.add(AXA, _dd.neg(_dd.dd(X)))
        dfirst = dAXA
        Gd = _dd.value(G)
    else:
        AX = _dd.matmul(AH, X)
        dAX = pe(AH, X)
        first = _dd.add(AX, _dd.ctranspose(AX))
        dfirst = dAX + dAX.T
        L = _dd.add(_dd.ctranspose(XB), _dd.dd(NH))
        dL = dXB.T
        K, dK, Gs = _refined_solve(R, L, np.zeros_like(np.abs(R)), dL)
        Gd = R
    LH = _dd.ctranspose(L)
    LGL = _dd.matmul(LH, K)
    dLGL = dL.T @ _abs(K) + _abs(LH) @ dK + pe(LH, K)
    Res = _dd.add(_dd.add(first, _dd.neg(LGL)), _dd.dd(Q))
    Rv = _dd.value(Res)
    Rv = 0.5 * (Rv + _h(Rv))
    # what the double-double sums themselves may have dropped
    adds = _dd.UNIT * 4.0 * (_abs(first) + _abs(LGL) + np.abs(Q))
    Eb = dfirst + dLGL + adds
    Eb = 0.5 * (Eb + Eb.T)
    bound = float(np.linalg.norm(Eb))
    Kd = _dd.value(K)
    lgl = float(np.linalg.norm(_dd.value(LGL)))
    if discrete:
        den = float(np.linalg.norm(_dd.value(AXA))) + float(np.linalg.norm(X)) + lgl + float(np.linalg.norm(Q))
    else:
        den = 2.0 * float(np.linalg.norm(_dd.value(AX))) + lgl + float(np.linalg.norm(Q))
    n = A.shape[0]
    num = (float(np.linalg.norm(Rv)) + bound) * (1.0 + 4.0 * (n + 2) * EPS)
    rel = num / den if den > 0 else (0.0 if num == 0 else np.inf)
    return Evaluation(Res=Rv, rel=float(rel), K=Kd, Ac=A - B @ Kd, G=Gd, bound=bound, Gs=Gs, Ebound=Eb)


def floating(A, B, Q, R, N, X, *, discrete: bool) -> tuple[np.ndarray, np.ndarray]:
    """``(Res, K)`` in plain double (for the first Newton steps of a warm start)."""
    AH, BH = _h(A), _h(B)
    if discrete:
        XA = X @ A
        L = BH @ XA + _h(N)
        G = R + BH @ X @ B
        K = GainSolver(0.5 * (G + _h(G)))(L)
        Res = AH @ XA - X - _h(L) @ K + Q
    else:
        AX = AH @ X
        L = BH @ X + _h(N)
        K = GainSolver(R)(L)
        Res = AX + _h(AX) - _h(L) @ K + Q
    return 0.5 * (Res + _h(Res)), K
