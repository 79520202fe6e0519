"""The Riccati solve: scaling, first solutions, Newton refinement on a forward-error criterion, checks.

Steps (all in exact power-of-two scaled coordinates, :func:`scale_problem`):

1. a first solution: Newton from the caller's ``X0`` (warm start), else
   SciPy's ``solve_*_are`` (balanced, then unbalanced), else the
   structure-preserving doubling (DARE) or Bass + Kleinman (CARE);
2. refinement (:func:`refine`): Newton steps in correction form
   (Hewer / Kleinman), ``Omega(dX) = -Res(X)`` with the residual evaluated in
   double-double (:mod:`dvsc.lti._are_residual`). With an exact residual the
   correction *is* the first-order error ``X* - X``, so its size is the
   forward-error estimate. A step is kept only if it lowers
   ``max(||dX|| / ||X||, ||dK|| / ||K||)`` (solution and gain), never because
   the residual alone fell;
3. checks (:func:`dvsc.lti._are_certify.certify`): the residual below the
   tolerance, Newton contracting at ``X`` (an exact solution nearby), and
   every closed-loop pole inside the stability region by more than the
   distance between the computed and the exact closed loop.
"""

from __future__ import annotations

import warnings
from collections.abc import Iterator
from typing import NamedTuple

import numpy as np
import scipy.linalg as sla

from .._tol import EPS, TINY
from . import _are_checks as checks
from ._are_residual import Evaluation, evaluate, floating
from ._lyap import LyapunovOperator
from .scaling import Scaling, balance, pow2

__all__ = ["Scaled", "Candidate", "scale_problem", "starts", "refine"]

#: Newton refinement stops once the correction is below one unit round-off of X
#: (X + dX then rounds to X: nothing more can be gained in double).
FE_DONE = EPS
#: ... or when a step gains less than this factor (the round-off floor is reached).
FE_STALL = 0.5
#: At most this many refinement steps (quadratic convergence needs 1-3 from SciPy's start).
REFINE_MAXIT = 8
#: The warm-start Newton phase hands over to the refinement once ``||dX|| / ||X||``
#: is below this (from there the double-double refinement converges in 1-2 steps).
WARM_DONE = 1e-8
#: Newton steps allowed from a warm start (Kleinman from a stabilizing gain
#: converges monotonically; 40 covers a start far from the solution).
WARM_MAXIT = 40
#: Doubling / Kleinman iterations stop when the update is below this (relative).
FALLBACK_TOL = 1e-15
FALLBACK_MAXIT = 100


class Scaled(NamedTuple):
    """Scaled data ``x = T x_s``, ``u = S u_s``, cost divided by ``c`` (all powers of two)."""

    A: np.ndarray
    B: np.ndarray
    Q: np.ndarray
    R: np.ndarray
    N: np.ndarray
    scaling: Scaling
    c: float


class Candidate(NamedTuple):
    """A refined solution in scaled coordinates, with the evidence about it."""

    X: np.ndarray
    ev: Evaluation
    op: LyapunovOperator | None
    fe_X: float  #: ||dX||_F / ||X||_F of the last (unapplied) correction
    fe_K: float  #: ||dK||_F / max(||K||_F, size of its terms) of the same correction
    steps: int
    rel0: float  #: relative residual of the start, before refinement
    method: str
    dX: np.ndarray | None = None  #: that correction itself, ``Omega^-1(-Res)`` (certify reuses it)


def _hermitize(X: np.ndarray) -> np.ndarray:
    X = 0.5 * (X + X.conj().T)
    if np.iscomplexobj(X):
        X[np.diag_indices_from(X)] = X.diagonal().real
    return X


def scale_problem(p: checks.Problem) -> Scaled:
    """Exact scaling of the states (:func:`balance`), inputs and cost."""
    sc = balance(p.A, p.B, inputs=True)
    A_s, B_s, _, _ = sc.system(p.A, p.B)
    Q_s = _hermitize(sc.cost(p.Q))
    R_s = _hermitize(sc.input_cost(p.R))
    N_s = sc.cross_cost(p.N)
    size = float(np.linalg.norm(R_s)) or float(np.linalg.norm(Q_s)) or 1.0
    c = float(pow2(np.array([max(size, TINY)]))[0])
    return Scaled(A_s, B_s, Q_s / c, R_s / c, N_s / c, sc, c)


# ----------------------------------------------------------------------------- first solutions


def _solve(G: np.ndarray, rhs: np.ndarray) -> np.ndarray:
    return sla.solve(G, rhs, assume_a="her" if G.shape[0] > 1 else "gen")


def _sda(s: Scaled) -> np.ndarray:
    """Structure-preserving doubling for the DARE (Chu, Fan, Lin 2005), cross term removed first."""
    RiNh = _solve(s.R, s.N.conj().T)
    Ak = s.A - s.B @ RiNh
    Gk = _hermitize(s.B @ _solve(s.R, s.B.conj().T))
    Hk = _hermitize(s.Q - s.N @ RiNh)
    eye = np.eye(s.A.shape[0])
    for _ in range(FALLBACK_MAXIT):
        W = eye + Gk @ Hk
        V1 = np.linalg.solve(W, Ak)
        V2 = np.linalg.solve(W, Gk)
        Gk = _hermitize(Gk + Ak @ V2 @ Ak.conj().T)
        Hn = _hermitize(Hk + V1.conj().T @ Hk @ Ak)
        Ak = Ak @ V1
        done = np.linalg.norm(Hn - Hk) <= FALLBACK_TOL * np.linalg.norm(Hn)
        Hk = Hn
        if done or not np.all(np.isfinite(Hk)):
            break
    return Hk


def _kleinman(s: Scaled) -> np.ndarray:
    """Kleinman's Newton iteration for the CARE from Bass's stabilizing gain (cross term removed)."""
    RiNh = _solve(s.R, s.N.conj().T)
    A0 = s.A - s.B @ RiNh
    Q0 = s.Q - s.N @ RiNh
    n = s.A.shape[0]
    beta = float(np.linalg.norm(A0)) + 1.0
    # Bass (Armstrong 1975): with (A0 + beta I) W + W (A0 + beta I)^H = 2 B B^H,
    # K = B^H W^-1 makes A0 - B K Hurwitz when (A0, B) is controllable
    with warnings.catch_warnings():  # SciPy warns for a near-singular Lyapunov equation; the result is checked
        warnings.simplefilter("ignore", RuntimeWarning)
        return _kleinman_iterate(s, A0, Q0, RiNh, beta, n)


def _kleinman_iterate(s: Scaled, A0, Q0, RiNh, beta: float, n: int) -> np.ndarray:
    W = sla.solve_continuous_lyapunov(-(A0 + beta * np.eye(n)), -2.0 * s.B @ s.B.conj().T)
    K = s.B.conj().T @ np.linalg.pinv(_hermitize(W))
    X = None
    for _ in range(FALLBACK_MAXIT):
        Ak = A0 - s.B @ K
        Xn = _hermitize(sla.solve_continuous_lyapunov(Ak.conj().T, -(Q0 + K.conj().T @ s.R @ K)))
        K = _solve(s.R, s.B.conj().T @ Xn)
        if X is not None and np.linalg.norm(Xn - X) <= FALLBACK_TOL * np.linalg.norm(Xn):
            return Xn
        X = Xn
    return X


def _stable(ev: np.ndarray, discrete: bool) -> bool:
    return bool(np.all(np.abs(ev) < 1.0) if discrete else np.all(ev.real < 0.0))


def _warm_newton(s: Scaled, X0_s: np.ndarray, discrete: bool) -> np.ndarray | None:
    """Newton (Hewer / Kleinman) from the caller's ``X0`` while its closed loop stays stable."""
    X = _hermitize(X0_s)
    for _ in range(WARM_MAXIT):
        Res, K = floating(s.A, s.B, s.Q, s.R, s.N, X, discrete=discrete)
        op = LyapunovOperator(s.A - s.B @ K, discrete=discrete)
        if not _stable(op.eigenvalues, discrete):
            return None
        dX = op.solve(-Res)
        if not np.all(np.isfinite(dX)):
            return None
        X = _hermitize(X + dX)
        if np.linalg.norm(dX) <= WARM_DONE * max(float(np.linalg.norm(X)), TINY):
            return X
    return None


def _scipy(s: Scaled, discrete: bool, balanced: bool) -> np.ndarray:
    """SciPy's solve of the scaled problem; its warnings (QZ, casts in its own balancing) are dropped,
    since the result is refined and checked here."""
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", RuntimeWarning)
        warnings.simplefilter("ignore", sla.LinAlgWarning)
        solver = sla.solve_discrete_are if discrete else sla.solve_continuous_are
        return solver(s.A, s.B, s.Q, s.R, s=s.N, balanced=balanced)


def starts(s: Scaled, discrete: bool, X0_s: np.ndarray | None, errors: list[str]) -> Iterator[tuple[str, np.ndarray]]:
    if X0_s is not None:
        X = _warm_newton(s, X0_s, discrete)
        if X is not None:
            yield "warm", X
        else:
            errors.append("warm start: X0 does not give a stabilizing closed loop, or Newton did not converge")
    for balanced in (True, False):
        try:
            yield "scipy", _scipy(s, discrete, balanced)
        except (np.linalg.LinAlgError, ValueError) as exc:
            errors.append(f"SciPy: {exc}")
    name = "doubling" if discrete else "kleinman"
    try:
        yield name, (_sda(s) if discrete else _kleinman(s))
    except (np.linalg.LinAlgError, ValueError) as exc:
        errors.append(f"{name}: {exc}")


# ----------------------------------------------------------------------------- refinement


def _correction(s: Scaled, ev: Evaluation, discrete: bool) -> tuple[LyapunovOperator | None, np.ndarray, np.ndarray]:
    """The Newton correction ``dX`` (``Omega(dX) = -Res``) and the gain change ``dK`` it implies."""
    try:
        op = LyapunovOperator(ev.Ac, discrete=discrete)
        with np.errstate(all="ignore"):
            dX = op.solve(-ev.Res)
    except (np.linalg.LinAlgError, ValueError):
        return None, np.full_like(ev.Res, np.inf), np.full_like(ev.K, np.inf)
    if not np.all(np.isfinite(dX)):
        return op, np.full_like(ev.Res, np.inf), np.full_like(ev.K, np.inf)
    BH = s.B.conj().T
    rhs = BH @ dX @ ev.Ac if discrete else BH @ dX
    try:
        dK = ev.Gs(rhs)
    except (np.linalg.LinAlgError, ValueError):
        dK = np.full_like(ev.K, np.inf)
    return op, dX, dK


def _ratio(d: np.ndarray, x: np.ndarray, floor: float = TINY) -> float:
    nd = float(np.linalg.norm(d))
    return 0.0 if nd == 0 else nd / max(float(np.linalg.norm(x)), floor)


def gain_scale(s: Scaled, ev: Evaluation, X: np.ndarray, discrete: bool) -> float:
    """Size of the terms the gain is formed from, ``||G^-1 B^H|| ||X|| (||A||)``: the gain's error
    is judged against it, so that a gain that is exactly zero (DAREX 15) does not stall the refinement."""
    GiBh = ev.Gs(s.B.conj().T)
    t = float(np.linalg.norm(GiBh)) * float(np.linalg.norm(X))
    return t * (float(np.linalg.norm(s.A)) if discrete else 1.0) + TINY


def refine(s: Scaled, X: np.ndarray, *, discrete: bool, method: str) -> Candidate:
    """Newton steps kept while they lower the forward-error estimate (module docstring)."""
    X = _hermitize(np.asarray(X))
    ev = evaluate(s.A, s.B, s.Q, s.R, s.N, X, discrete=discrete)
    op, dX, dK = _correction(s, ev, discrete)
    cand = Candidate(X, ev, op, _ratio(dX, X), _ratio(dK, ev.K, gain_scale(s, ev, X, discrete)), 0, ev.rel, method,
                     dX)
    for _ in range(REFINE_MAXIT):
        fe = max(cand.fe_X, cand.fe_K)
        if fe <= FE_DONE or not np.isfinite(fe):
            break
        Xn = _hermitize(cand.X + dX)
        evn = evaluate(s.A, s.B, s.Q, s.R, s.N, Xn, discrete=discrete)
        opn, dXn, dKn = _correction(s, evn, discrete)
        fk = _ratio(dKn, evn.K, gain_scale(s, evn, Xn, discrete))
        new = Candidate(Xn, evn, opn, _ratio(dXn, Xn), fk, cand.steps + 1, ev.rel, method, dXn)
        fen = max(new.fe_X, new.fe_K)
        if not fen < fe:
            break
        cand, dX = new, dXn
        if fen > FE_STALL * fe:
            break
    return cand


# ----------------------------------------------------------------------------- checks
