"""Checked algebraic Riccati solvers and LQR gains (``care``, ``dare``, ``lqr``, ``dlqr``, ``lqrd``).

Every solution is computed in exact power-of-two scaled coordinates, refined
by Newton steps whose residual is evaluated in double-double arithmetic, and
accepted only when the refinement's forward-error estimate stops improving
(:mod:`dvsc.lti._are_solve`). Each result reports

* ``residual`` / ``residual_original``: the relative residual (definition in
  :mod:`dvsc.lti._are_residual`) in scaled / original coordinates, evaluated
  so that it is an upper bound of the exact residual of the returned ``X``;
* ``condition``: the relative condition number of ``X`` (first-order
  sensitivity to relative changes in ``A, B, Q, R, N``);
* ``forward_error`` / ``gain_forward_error``: estimated bounds on
  ``||X - X*|| / ||X*||`` and ``||K - K*|| / ||K*||`` (Frobenius, the larger of
  the scaled and the original coordinates) against the exact solution of the
  given floating-point data;
* ``stability_margin``: ``1 - max|pole|`` (discrete) or ``-max Re(pole)``.

A :class:`~dvsc.errors.RiccatiError` names the condition that failed when
there is no stabilizing solution, or when the closed-loop poles are nearer
the stability boundary than ``sqrt(eps)`` (relative) and so cannot be told
from poles on it (CAREX 11: exactly at ``+-i``; CAREX 14: 5e-13 inside). A
large condition number alone is reported, never refused.

Measured (SciPy 1.17.1, python-control 0.10.2; ``tests/lti/test_lti_riccati.py``):

* Chapter 5 ``dlqr`` (listing C.1 at ts = 40e-6, Q = rho C'C, R = 1), every
  decade rho = 1 ... 1e18: worst residual 3.1e-17 (upper bound, equal to the
  50-digit value), forward error <= 3.2e-16; SciPy unscaled reaches 2.7e-10
  at rho = 1e18 (same evaluation).
* RPV ``lqr`` (listing B.1, Q = Caug'Caug, R = rho I) at rho = 1e-15:
  residual 1.4e-17, forward error 3.9e-15 at condition 8e17; SciPy /
  ``control.lqr`` unscaled give 0.41 with a gain 73 % wrong.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any, ClassVar

import numpy as np

from .._result import Result
from .._tol import EPS, RICCATI_RESIDUAL_MAX, TINY
from .._validate import as_matrix, as_positive
from ..errors import InputError, RiccatiError
from . import _are_checks as checks
from ._are_residual import evaluate, rescaled
from ._are_certify import Checked, solve_scaled
from ._are_solve import Candidate, Scaled, scale_problem

__all__ = ["RiccatiSolution", "LQRResult", "care", "dare", "riccati_residual"]


@dataclass(frozen=True, repr=False)
class RiccatiSolution(Result):
    """Checked stabilizing solution of a continuous or discrete algebraic Riccati equation.

    Attributes
    ----------
    X : (n, n) ndarray
        The stabilizing solution (Hermitian).
    K : (m, n) ndarray
        The gain (``u = -K x``): ``R^-1 (B^H X + N^H)`` or ``(R + B^H X B)^-1 (B^H X A + N^H)``.
    poles : (n,) complex ndarray
        Eigenvalues of ``A - B K``.
    residual, residual_original : float
        Relative residual in scaled / original coordinates (upper bounds, module docstring).
    residual_initial : float
        Scaled residual of the first solution, before refinement.
    newton_steps : int
        Accepted refinement steps.
    stability_margin : float
        ``1 - max|pole|`` (discrete) or ``-max Re(pole)`` (continuous).
    discrete : bool
        Which equation was solved.
    T, S : ndarray
        Power-of-two state and input scaling used (``x = T x_s``, ``u = S u_s``).
    cost_scale : float
        Power of two the cost was divided by.
    method : str
        The first solution that was refined: "scipy", "doubling", "kleinman" or "warm".
    condition : float
        Relative condition number of ``X`` (scaled coordinates).
    forward_error, gain_forward_error : float
        Estimated bounds on the relative errors of ``X`` and ``K`` (a gain whose
        exact value is zero, DAREX 15, has no correct digits relative to itself
        and reports about 1).

    Examples
    --------
    >>> sol = care([[1.0]], [[1.0]], [[1.0]], [[1.0]])
    >>> float(sol.X[0, 0]).__round__(12), sol.discrete, sol.method
    (2.414213562373, False, 'scipy')
    >>> bool(sol.forward_error < 1e-15 and sol.condition < 10)
    True
    """

    _plot_kind: ClassVar[str] = "lti_riccati"

    X: np.ndarray
    K: np.ndarray
    poles: np.ndarray
    residual: float
    residual_original: float
    residual_initial: float
    newton_steps: int
    stability_margin: float
    discrete: bool
    T: np.ndarray
    S: np.ndarray
    cost_scale: float
    method: str = "scipy"
    condition: float = float("inf")
    forward_error: float = float("inf")
    gain_forward_error: float = float("inf")


@dataclass(frozen=True, repr=False)
class LQRResult(Result):
    """LQR gain ``K`` (m x n, ``u = -K x``), Riccati solution ``P`` and closed-loop ``poles``.

    Attributes
    ----------
    K, P, poles
        Gain, Riccati solution, eigenvalues of ``A - B K``.
    residual, residual_original : float
        Relative Riccati residual in scaled / original coordinates (upper bounds).
    discrete : bool
        Which Riccati equation was solved.
    residual_initial, newton_steps, stability_margin, condition, forward_error, gain_forward_error, method
        As in :class:`RiccatiSolution`.
    scaling : ndarray
        The power-of-two state scaling ``T``.
    Ad, Bd, Qd, Rd, Nd : ndarray or None
        For :func:`lqrd`, the discrete equivalent problem (``None`` otherwise).

    Examples
    --------
    >>> from dvsc.lti import lqr
    >>> res = lqr([[1.0]], [[1.0]], [[1.0]], [[1.0]])
    >>> res.K.round(6), res.Ad is None
    (array([[2.414214]]), True)
    """

    _plot_kind: ClassVar[str] = "lti_lqr"

    K: np.ndarray
    P: np.ndarray
    poles: np.ndarray
    residual: float
    discrete: bool
    residual_original: float = float("nan")
    residual_initial: float = float("nan")
    newton_steps: int = 0
    stability_margin: float = float("nan")
    scaling: np.ndarray | None = None
    Ad: np.ndarray | None = None
    Bd: np.ndarray | None = None
    Qd: np.ndarray | None = None
    Rd: np.ndarray | None = None
    Nd: np.ndarray | None = None
    condition: float = float("inf")
    forward_error: float = float("inf")
    gain_forward_error: float = float("inf")
    method: str = "scipy"


# ----------------------------------------------------------------------------- the solve


def _options(tol: Any, dual: Any) -> float:
    tol = as_positive(tol, "tol")
    if not isinstance(dual, (bool, np.bool_)):
        raise InputError(f"dual must be True or False; got {dual!r}"[:120])
    return tol


def _warm_start(X0: Any, s: Scaled, n: int) -> np.ndarray | None:
    if X0 is None:
        return None
    X0 = as_matrix(X0, "X0", shape=(n, n), complex_ok=bool(np.iscomplexobj(s.A)))
    checks.check_hermitian(X0, "X0")
    return s.scaling.cost(X0) / s.c


def _rel_change(d: np.ndarray, x: np.ndarray) -> float:
    nd = float(np.linalg.norm(d))
    return 0.0 if nd == 0 else nd / max(float(np.linalg.norm(x)), TINY)


def _forward_errors(s: Scaled, cand: Candidate, chk: Checked, discrete: bool) -> tuple[float, float]:
    """Reported error bounds, the larger of the scaled and original coordinates.

    Twice the final (unapplied) Newton correction ``dX`` (``X* - X`` to first
    order; the factor covers the rest, ``q / (1 - q)`` with ``q <= 1/4``), grown
    by the solver's own relative error ``||Omega|| ||Omega^-1|| eps``, plus
    ``||Omega^-1||`` times the bound on the residual's evaluation error.
    """
    op = cand.op
    if op is None:
        return float("inf"), float("inf")
    inv = chk.inverse_norm
    grow = 2.0 + op.norm() * inv * EPS
    dX = chk.correction
    BH = s.B.conj().T
    dK = cand.ev.Gs(BH @ dX @ cand.ev.Ac if discrete else BH @ dX)
    sc = s.scaling
    fx = max(_rel_change(dX, cand.X), _rel_change(sc.solution(dX), sc.solution(cand.X)))
    fk = max(_rel_change(dK, cand.ev.K), _rel_change(sc.gain(dK), sc.gain(cand.ev.K)))
    evaluation = inv * cand.ev.bound / max(float(np.linalg.norm(cand.X)), TINY)
    return float(grow * fx + evaluation), float(grow * fk + EPS)


def _solve(
    A, B, Q, R, N, *, discrete: bool, tol: Any, dual: Any, X0: Any, lq: bool, complex_ok: bool
) -> RiccatiSolution:
    tol = _options(tol, dual)
    p = checks.check_problem(A, B, Q, R, N, complex_ok=complex_ok)
    s = scale_problem(p)
    checks.check_weights(p.Q, p.R, s.R, discrete=discrete, lq=lq)
    X0_s = _warm_start(X0, s, p.A.shape[0])
    pre = checks.pbh_precheck(s.A, s.B, discrete=discrete, dual=bool(dual))
    if pre:
        raise RiccatiError(pre)
    cand, chk = solve_scaled(s, discrete=discrete, tol=tol, lq=lq, dual=bool(dual), X0_s=X0_s)
    return _result(p, s, cand, chk, discrete)


class _ToOriginal:
    """``M -> c T^-1 M T^-1`` (a quadratic form back in original units) and its inverse ``back``."""

    def __init__(self, s: Scaled):
        self.sc, self.c = s.scaling, s.c

    def __call__(self, M: np.ndarray) -> np.ndarray:
        return self.c * self.sc.solution(M)

    def back(self, M: np.ndarray) -> np.ndarray:
        return self.sc.cost(M) / self.c


def _exact_image(p: checks.Problem, s: Scaled) -> bool:
    """Whether the scaled data map back to the original data bit for bit (powers of two, no under/overflow,
    and ``Q``, ``R`` Hermitian as given, so that the scaling's symmetrisation changed nothing)."""
    sc, c = s.scaling, s.c
    T, S = sc.T, sc.S
    return bool(
        np.array_equal(s.A * T[:, None] / T[None, :], p.A)
        and np.array_equal(s.B * T[:, None] / S[None, :], p.B)
        and np.array_equal(c * sc.solution(s.Q), p.Q)
        and np.array_equal(c * s.R / S[:, None] / S[None, :], p.R)
        and np.array_equal(c * s.N / T[:, None] / S[None, :], p.N)
    )


def _result(p: checks.Problem, s: Scaled, cand: Candidate, chk: Checked, discrete: bool) -> RiccatiSolution:
    sc = s.scaling
    Xo = s.c * sc.solution(cand.X)  # exact: powers of two only
    # the original-coordinate residual is the exact image of the scaled one (no second evaluation) when the
    # scaled problem is the original one in other units bit for bit; else it is evaluated there
    rel_o = rescaled(cand.ev, _ToOriginal(s), p.A.shape[0]) if _exact_image(p, s) else None
    if rel_o is None:
        rel_o = evaluate(p.A, p.B, p.Q, p.R, p.N, Xo, discrete=discrete).rel
    fx, fk = _forward_errors(s, cand, chk, discrete)
    return RiccatiSolution(
        X=Xo,
        K=sc.gain(cand.ev.K),
        poles=np.linalg.eigvals(cand.ev.Ac).astype(complex),
        residual=cand.ev.rel,
        residual_original=rel_o,
        residual_initial=cand.rel0,
        newton_steps=cand.steps,
        stability_margin=chk.stability_margin,
        discrete=discrete,
        T=sc.T,
        S=sc.S,
        cost_scale=s.c,
        method=cand.method,
        condition=chk.condition,
        forward_error=fx,
        gain_forward_error=fk,
    )


def _to_lqr(sol: RiccatiSolution, **extra: Any) -> LQRResult:
    return LQRResult(
        K=sol.K,
        P=sol.X,
        poles=sol.poles,
        residual=sol.residual,
        discrete=sol.discrete,
        residual_original=sol.residual_original,
        residual_initial=sol.residual_initial,
        newton_steps=sol.newton_steps,
        stability_margin=sol.stability_margin,
        scaling=sol.T,
        condition=sol.condition,
        forward_error=sol.forward_error,
        gain_forward_error=sol.gain_forward_error,
        method=sol.method,
        **extra,
    )


# ----------------------------------------------------------------------------- public


def dare(
    A: Any,
    B: Any,
    Q: Any,
    R: Any,
    N: Any | None = None,
    *,
    tol: float = RICCATI_RESIDUAL_MAX,
    dual: bool = False,
    X0: Any | None = None,
) -> RiccatiSolution:
    """Checked stabilizing solution of the discrete algebraic Riccati equation.

    ``A^H X A - X - (A^H X B + N)(R + B^H X B)^-1 (B^H X A + N^H) + Q = 0``, with
    ``K = (R + B^H X B)^-1 (B^H X A + N^H)`` making ``A - B K`` Schur stable.
    Real or complex data; ``Q`` Hermitian of any inertia, ``R`` Hermitian and
    possibly singular as long as ``R + B^H X B`` is nonsingular at the solution
    (every case of SciPy's DAREX test set that has a stabilizing solution).

    Parameters
    ----------
    A : (n, n) array_like
    B : (n, m) array_like
    Q : (n, n) array_like, Hermitian
    R : (m, m) array_like, Hermitian
    N : (n, m) array_like, optional
        Cross weight (zero if omitted).
    tol : float
        Largest accepted relative residual (default ``dvsc._tol.RICCATI_RESIDUAL_MAX``).
    dual : bool
        Only changes the wording of the errors for the filter (Kalman) use,
        ``dare(A', C', G Q G', R)``: "(A, C) is not detectable".
    X0 : (n, n) array_like, optional
        Warm start: an approximate solution (for instance the solution at a
        nearby weight) whose closed loop is stable. Newton's method starts
        there instead of SciPy's Schur solve; if it does not converge the
        usual start is used.

    Returns
    -------
    RiccatiSolution

    Raises
    ------
    InputError, DimensionError
        Text, complex where not allowed, wrong shapes, non-finite entries,
        ``Q`` or ``R`` not Hermitian.
    RiccatiError
        ``(A, B)`` not stabilizable (PBH test on ``|lambda| >= 1``), the
        symplectic pencil with eigenvalues on the unit circle, a solution
        whose stability cannot be certified, ``R + B^H X B`` singular, or a
        relative residual above ``tol``.

    Examples
    --------
    >>> sol = dare([[1.0, 0.1], [0.0, 1.0]], [[0.0], [0.1]], np.eye(2), [[1.0]])
    >>> bool(sol.residual < 1e-15 and sol.stability_margin > 0)
    True
    >>> sol.K.round(4)
    array([[0.917 , 1.6821]])
    """
    return _solve(A, B, Q, R, N, discrete=True, tol=tol, dual=dual, X0=X0, lq=False, complex_ok=True)


def care(
    A: Any,
    B: Any,
    Q: Any,
    R: Any,
    N: Any | None = None,
    *,
    tol: float = RICCATI_RESIDUAL_MAX,
    dual: bool = False,
    X0: Any | None = None,
) -> RiccatiSolution:
    """Checked stabilizing solution of the continuous algebraic Riccati equation.

    ``A^H X + X A - (X B + N) R^-1 (B^H X + N^H) + Q = 0``, with
    ``K = R^-1 (B^H X + N^H)`` making ``A - B K`` Hurwitz. Real or complex
    data; ``Q`` Hermitian of any inertia, ``R`` Hermitian positive definite.

    Parameters
    ----------
    A : (n, n) array_like
    B : (n, m) array_like
    Q : (n, n) array_like, Hermitian
    R : (m, m) array_like, Hermitian positive definite
    N : (n, m) array_like, optional
    tol : float
        Largest accepted relative residual.
    dual : bool
        Error wording for the filter use (see :func:`dare`).
    X0 : (n, n) array_like, optional
        Warm start for Newton's method (see :func:`dare`).

    Returns
    -------
    RiccatiSolution

    Raises
    ------
    InputError, DimensionError
        As :func:`dare`; also ``R`` not positive definite.
    RiccatiError
        ``(A, B)`` not stabilizable (PBH on ``Re(lambda) >= 0``), the
        Hamiltonian with eigenvalues on the imaginary axis, a solution whose
        stability cannot be certified, or a residual above ``tol``.

    Examples
    --------
    >>> sol = care([[0.0, 1.0], [0.0, 0.0]], [[0.0], [1.0]], np.eye(2), [[1.0]])
    >>> sol.X.round(6)
    array([[1.732051, 1.      ],
           [1.      , 1.732051]])
    """
    return _solve(A, B, Q, R, N, discrete=False, tol=tol, dual=dual, X0=X0, lq=False, complex_ok=True)


def riccati_residual(
    A: Any, B: Any, Q: Any, R: Any, X: Any, N: Any | None = None, *, discrete: bool
) -> float:
    """Relative residual of ``X`` in the DARE (``discrete=True``) or CARE, as an upper bound.

    Evaluated in double-double arithmetic (:mod:`dvsc.lti._are_residual`):
    the returned number is never below the exact relative residual of the
    given floating-point ``X``.

    Parameters
    ----------
    A, B, Q, R : array_like
        The equation's data (as for :func:`dare` / :func:`care`).
    X : (n, n) array_like
        The candidate solution.
    N : (n, m) array_like, optional
    discrete : bool
        Which equation.

    Returns
    -------
    float

    Raises
    ------
    InputError, DimensionError
        Bad matrices.

    Examples
    --------
    >>> X = np.array([[np.sqrt(2.0)]])
    >>> riccati_residual([[0.0]], [[1.0]], [[2.0]], [[1.0]], X, discrete=False) < 1e-16
    True
    """
    if not isinstance(discrete, (bool, np.bool_)):
        raise InputError(f"discrete must be True or False; got {discrete!r}"[:120])
    p = checks.check_problem(A, B, Q, R, N, complex_ok=True)
    X = as_matrix(X, "X", shape=p.A.shape, complex_ok=True)
    return evaluate(p.A, p.B, p.Q, p.R, p.N, X, discrete=bool(discrete)).rel
