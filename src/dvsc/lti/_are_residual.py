"""Riccati residuals evaluated so that the reported number is never below the true one.

Relative residual (the number every result reports)::

    DARE  Res = A^H X A - X - L^H G^-1 L + Q,   G = R + B^H X B,  L = B^H X A + N^H
          rel = ||Res||_F / (||A^H X A||_F + ||X||_F + ||L^H G^-1 L||_F + ||Q||_F)
    CARE  Res = A^H X + X A - L^H R^-1 L + Q,   L = B^H X + N^H
          rel = ||Res||_F / (2 ||A^H X||_F + ||L^H R^-1 L||_F + ||Q||_F)

:func:`evaluate` forms every product in double-double arithmetic
(:mod:`dvsc.lti._dd`, exact products; the DARE's five share two products,
and with one input the gain solve and ``L^H G^-1 L`` are elementwise), solves
for ``G^-1 L`` with one or two steps of iterative refinement, and adds an
entrywise bound of what is left (product round-off of order 1e-32 and the
refinement's remaining error). :func:`rescaled` maps the evaluation to other
power-of-two coordinates exactly (the original ones of a scaled problem).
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
#: Iterative-refinement steps of the gain solve ``G^-1 L`` at most; the second only where the first
#: leaves a residual above the evaluation errors of ``G`` and ``L`` (it does not on the thesis and
#: CAREX/DAREX problems: one step from a double solve reaches ~eps^2 kappa(G)).
REFINE_STEPS = 2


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
        if G.shape[0] == 1:
            self._one(G)
            return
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

    def _one(self, G: np.ndarray) -> None:
        """One input (every SISO design): the inverse is a division, no LAPACK call (LU of 1 x 1 is ``g``)."""
        g = G[0, 0]
        if np.isfinite(g) and g != 0:
            self._inv = np.array([[1.0 / g]], dtype=G.dtype)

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
    terms: tuple = ()  #: ``(weight, matrix)`` of the denominator's terms (module docstring), for :func:`rescaled`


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
    if (G.hi if isinstance(G, DD) else G).shape[0] == 1:  # one input: G K is a scalar times a row (elementwise)
        Gdd = G if isinstance(G, DD) else _dd.dd(G)

        def times(K: DD) -> DD:
            return _dd.mul(Gdd, K)
    else:
        def times(K: DD) -> DD:
            return _dd.matmul(G, K)
    K = _dd.dd(Gs(_dd.value(L)))
    r = _dd.add(L, _dd.neg(times(K)))
    Gi = np.abs(Gs.inverse())
    with np.errstate(invalid="ignore"):
        floor = dL + dG @ _abs(K) + _dd.product_error_bound(G, K)  # what no refinement can remove
        for step in range(REFINE_STEPS):
            K = _dd.add(K, _dd.dd(Gs(_dd.value(r))))
            r = _dd.add(L, _dd.neg(times(K)))
            # stop once the residual's share of the bound is below the evaluation errors' own share
            if step + 1 < REFINE_STEPS and not np.any(_abs(r) > floor):
                break
        err = Gi @ (_abs(r) + dL + dG @ _abs(K) + _dd.product_error_bound(G, K))
    return K, err, Gs


def evaluate(A, B, Q, R, N, X, *, discrete: bool) -> Evaluation:
    """Residual of ``X`` (module docstring), accurate to about 1e-32 relative to its terms.

    The DARE's five products share their factors: ``X [A B]`` and then
    ``[A B]^H (X [A B])`` hold ``A^H X A``, ``B^H X A`` and ``B^H X B`` (two
    exact products instead of five; the ``A^H X B`` block comes free).
    """
    n = A.shape[0]
    AH, BH = _h(A), _h(B)
    NH = _h(N)
    pe = _dd.product_error_bound
    if discrete:
        Z = np.hstack([A, B])
        ZH = _h(Z)
        XZ = _dd.matmul(X, Z)
        dXZ = pe(X, Z)
        ZXZ = _dd.matmul(ZH, XZ)
        dZXZ = np.abs(ZH) @ dXZ + pe(ZH, XZ)
        AXA = DD(ZXZ.hi[:n, :n], ZXZ.lo[:n, :n])
        dAXA = dZXZ[:n, :n]
        L = _dd.add(DD(ZXZ.hi[n:, :n], ZXZ.lo[n:, :n]), _dd.dd(NH))
        dL = dZXZ[n:, :n]
        G = _dd.add(DD(ZXZ.hi[n:, n:], ZXZ.lo[n:, n:]), _dd.dd(R))
        dG = dZXZ[n:, n:]
        K, dK, Gs = _refined_solve(G, L, dG, dL)
        first = _dd.add(AXA, _dd.neg(_dd.dd(X)))
        dfirst = dAXA
        Gd = _dd.value(G)
    else:
        XB = _dd.matmul(X, B)
        dXB = pe(X, B)
        AX = _dd.matmul(AH, X)
        dAX = pe(AH, X)
        first = _dd.add(AX, _dd.ctranspose(AX))
        dfirst = dAX + dAX.T
        L = _dd.add(_dd.ctranspose(XB), _dd.dd(NH))
        dL = dXB.T
        K, dK, Gs = _refined_solve(R, L, np.zeros_like(np.abs(R)), dL)
        Gd = R
    LH = _dd.ctranspose(L)
    LGL = _dd.mul(LH, K) if LH.hi.shape[1] == 1 else _dd.matmul(LH, K)  # one input: an outer product
    dLGL = dL.T @ _abs(K) + _abs(LH) @ dK + pe(LH, K)
    Res = _dd.add(_dd.add(first, _dd.neg(LGL)), _dd.dd(Q))
    Rv = _dd.value(Res)
    Rv = 0.5 * (Rv + _h(Rv))
    # what the double-double sums themselves may have dropped
    adds = _dd.UNIT * 4.0 * (_abs(first) + _abs(LGL) + np.abs(Q))
    Eb = dfirst + dLGL + adds
    Eb = 0.5 * (Eb + Eb.T)
    Kd = _dd.value(K)
    lgl = _dd.value(LGL)
    terms = (((1.0, _dd.value(AXA)), (1.0, X), (1.0, lgl), (1.0, Q)) if discrete
             else ((2.0, _dd.value(AX)), (1.0, lgl), (1.0, Q)))
    rel, bound = _relative(Rv, Eb, terms, n)
    return Evaluation(Res=Rv, rel=rel, K=Kd, Ac=A - B @ Kd, G=Gd, bound=bound, Gs=Gs, Ebound=Eb, terms=terms)


def _relative(Rv: np.ndarray, Eb: np.ndarray, terms: tuple, n: int) -> tuple[float, float]:
    """``(rel, bound)``: the relative residual bound of the module docstring from its pieces."""
    bound = float(np.linalg.norm(Eb))
    den = sum(w * float(np.linalg.norm(M)) for w, M in terms)
    num = (float(np.linalg.norm(Rv)) + bound) * (1.0 + 4.0 * (n + 2) * EPS)
    rel = num / den if den > 0 else (0.0 if num == 0 else np.inf)
    return float(rel), bound


def rescaled(ev: Evaluation, to_original, n: int) -> float | None:
    """The relative residual bound of ``ev``'s ``X`` in other coordinates, from ``ev`` itself.

    ``to_original`` maps a scaled Hermitian matrix (the residual, the bound, a
    denominator term) to the original coordinates, ``c T^-1 M T^-1``. When
    the scaled problem is an exact power-of-two image of the original one,
    the residual of the original ``X`` *is* that image of the scaled residual
    (every term of the equation transforms alike), and the entrywise bound
    transforms with it, so this is the bound :func:`evaluate` would give in
    the original coordinates, without a second double-double evaluation.
    None when a mapped matrix does not map back exactly (over- or underflow):
    then evaluate there.
    """
    mats = [ev.Res, ev.Ebound] + [M for _, M in ev.terms]
    out = []
    for M in mats:
        Mo = to_original(M)
        if not (np.all(np.isfinite(Mo)) and np.array_equal(to_original.back(Mo), M)):
            return None
        out.append(Mo)
    rel, _ = _relative(out[0], out[1], tuple((w, Mo) for (w, _), Mo in zip(ev.terms, out[2:])), n)
    return rel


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
