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
3. checks (:func:`certify`): every closed-loop pole inside the stability
   region by more than the closed loop can move under a relative change of
   one unit round-off in the data (first-order, from the condition number);
   ``R + B^H X B`` nonsingular; the residual below the tolerance.
"""

from __future__ import annotations

from collections.abc import Iterator
from typing import NamedTuple

import numpy as np
import scipy.linalg as sla

from .._tol import EPS, TINY
from ..errors import RiccatiError
from . import _are_checks as checks
from ._are_residual import Evaluation, evaluate, floating
from ._lyap import LyapunovOperator
from .scaling import Scaling, balance, pow2

__all__ = ["Scaled", "Candidate", "Checked", "scale_problem", "solve_scaled", "gain_scale"]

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
#: ``R + B^H X B`` counts as singular when its reciprocal condition is below this
#: (m eps would be the round-off level; 1e3 more leaves room for the error in X).
GAIN_RCOND = 1e3 * EPS
#: Closed-loop poles whose distance from the exact ones is bounded (those nearest the boundary).
CERTIFY_POLES = 8
#: Newton's a-posteriori contraction factor (ratio of two successive corrections) must be
#: at most this for X to be certified near an exact solution with a nonsingular
#: linearisation: quadratic convergence makes it tiny, while at a solution with poles on
#: the boundary (a double root) Newton converges linearly with ratio 1/2.
CONTRACTION_MAX = 0.25
#: Boundary points where sigma_min(Ac - b I) is evaluated, golden-section refinements, and
#: inverse-iteration steps per point (each a lower bound of ||(Ac - b I)^-1|| that increases).
BOUNDARY_GRID = 64
GOLDEN_STEPS = 20
SMIN_STEPS = 4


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


class Checked(NamedTuple):
    """What :func:`certify` found about an accepted candidate."""

    condition: float
    stability_margin: float
    uncertainty: float
    correction: np.ndarray  #: the next (unapplied) Newton correction dX
    inverse_norm: float  #: estimate of ||Omega^-1||
    contraction: float  #: Newton's a-posteriori contraction factor q  #: bound on |computed - exact| of the closed-loop poles nearest the boundary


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


def _starts(s: Scaled, discrete: bool, X0_s: np.ndarray | None, errors: list[str]) -> Iterator[tuple[str, np.ndarray]]:
    if X0_s is not None:
        X = _warm_newton(s, X0_s, discrete)
        if X is not None:
            yield "warm", X
        else:
            errors.append("warm start: X0 does not give a stabilizing closed loop, or Newton did not converge")
    for balanced in (True, False):
        try:
            if discrete:
                yield "scipy", sla.solve_discrete_are(s.A, s.B, s.Q, s.R, s=s.N, balanced=balanced)
            else:
                yield "scipy", sla.solve_continuous_are(s.A, s.B, s.Q, s.R, s=s.N, balanced=balanced)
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
    cand = Candidate(X, ev, op, _ratio(dX, X), _ratio(dK, ev.K, gain_scale(s, ev, X, discrete)), 0, ev.rel, method)
    for _ in range(REFINE_MAXIT):
        fe = max(cand.fe_X, cand.fe_K)
        if fe <= FE_DONE or not np.isfinite(fe):
            break
        Xn = _hermitize(cand.X + dX)
        evn = evaluate(s.A, s.B, s.Q, s.R, s.N, Xn, discrete=discrete)
        opn, dXn, dKn = _correction(s, evn, discrete)
        fk = _ratio(dKn, evn.K, gain_scale(s, evn, Xn, discrete))
        new = Candidate(Xn, evn, opn, _ratio(dXn, Xn), fk, cand.steps + 1, ev.rel, method)
        fen = max(new.fe_X, new.fe_K)
        if not fen < fe:
            break
        cand, dX = new, dXn
        if fen > FE_STALL * fe:
            break
    return cand


# ----------------------------------------------------------------------------- checks


def _margins(ev: np.ndarray, discrete: bool) -> np.ndarray:
    return 1.0 - np.abs(ev) if discrete else -ev.real


def condition(s: Scaled, cand: Candidate, discrete: bool, *, inv: float | None = None) -> tuple[float, float]:
    """Relative condition number of ``X`` and the absolute data term (first-order perturbation bound).

    ``||dX||_F <~ ||Omega^-1|| (||dQ|| + 2 ||W|| ||dA|| + 2 ||W|| ||K|| ||dB|| + ||K||^2 ||dR|| + 2 ||K|| ||dN||)``
    with ``W = X`` (CARE) or ``Ac^H X`` (DARE); for relative perturbations of
    size 1 the bracket is the returned data term, and the condition number is
    ``||Omega^-1|| data / ||X||``.
    """
    X, K = cand.X, cand.ev.K
    W = cand.ev.Ac.conj().T @ X if discrete else X
    nw, nk = float(np.linalg.norm(W)), float(np.linalg.norm(K))
    f = np.linalg.norm
    data = float(
        f(s.Q) + 2 * nw * f(s.A) + 2 * nw * nk * f(s.B) + nk * nk * f(s.R) + 2 * nk * f(s.N)
    )
    if inv is None:
        inv = cand.op.inverse_norm() if cand.op is not None else np.inf
    return inv, data


class Contraction(NamedTuple):
    """Newton's a-posteriori evidence at the computed ``X`` (see :func:`_contraction`)."""

    q: float  #: ratio of the second to the first correction
    dX: np.ndarray  #: the next correction ``Omega^-1(-Res)``, the first-order error ``X* - X``
    GiBh: np.ndarray  #: ``G^-1 B^H``
    inv: float  #: estimate of ``||Omega^-1||``


def _contraction(s: Scaled, cand: Candidate, discrete: bool) -> Contraction:
    """Newton's a-posteriori contraction at ``X``.

    With the next correction ``dX = Omega^-1(-Res)``, the residual of
    ``X + dX`` is exactly the quadratic remainder ``W = dX G_B dX`` (CARE,
    ``G_B = B R^-1 B^H``) or ``Ac^H dX B (G + B^H dX B)^-1 B^H dX Ac`` (DARE),
    and the correction after it is ``Omega^-1(W)``. ``q`` is the ratio of the
    two corrections: near a solution with a nonsingular linearisation Newton
    converges quadratically and ``q`` is tiny; near a solution with poles on
    the boundary (a double root of the equation) it converges linearly and
    ``q`` is about 1/2.
    """
    ev, op = cand.ev, cand.op
    GiBh = ev.Gs(s.B.conj().T)
    if op is None:
        return Contraction(np.inf, np.full_like(cand.X, np.inf), GiBh, np.inf)
    inv = op.inverse_norm()
    with np.errstate(all="ignore"):
        dX = op.solve(-ev.Res)
        if discrete:
            EB = dX @ s.B
            M = ev.G + s.B.conj().T @ EB
            W = ev.Ac.conj().T @ EB @ np.linalg.lstsq(M, EB.conj().T @ ev.Ac, rcond=None)[0]
        else:
            W = dX @ s.B @ (GiBh @ dX)
        dX2 = op.solve(0.5 * (W + W.conj().T))
    ndx, nd2 = float(np.linalg.norm(dX)), float(np.linalg.norm(dX2))
    q = 0.0 if nd2 == 0 else (nd2 / ndx if ndx > 0 else np.inf)
    return Contraction(q if np.isfinite(q) else np.inf, dX, GiBh, inv)


def _closed_loop_change(s: Scaled, cand: Candidate, c: Contraction, discrete: bool) -> float:
    """Bound on ``||Ac - Ac*||_F`` for the exact solution ``X*`` near ``X``.

    ``X* - X = dX + e`` with ``||e|| <= q/(1-q) ||dX||`` plus the residual's
    evaluation bound; ``Ac - Ac* = B (K* - K)`` with ``K* - K`` to first order
    ``G^-1 B^H (X* - X)`` (times ``Ac`` for the DARE). The actual direction
    ``dX`` is used for the leading term (doubled for safety), the norm bound
    only for the small rest, so a solution whose huge entries ``B`` does not
    see is not penalised for their round-off.
    """
    nAc = float(np.linalg.norm(cand.ev.Ac))
    right = cand.ev.Ac if discrete else np.eye(cand.X.shape[0])
    lead = 2.0 * float(np.linalg.norm(s.B @ (c.GiBh @ c.dX @ right)))
    rest = c.q / max(1.0 - c.q, 0.5) * float(np.linalg.norm(c.dX)) + c.inv * cand.ev.bound
    gb = float(np.linalg.norm(s.B @ c.GiBh)) * (nAc if discrete else 1.0)
    return lead + gb * rest + EPS * nAc


def _boundary_distance(op: LyapunovOperator, discrete: bool) -> float:
    """Estimate of ``min over the stability boundary of sigma_min(Ac - b I)`` (complex stability radius).

    A grid on the boundary (plus the points nearest each pole), refined by a
    golden-section search around the smallest value. Used for poles whose
    first-order bound fails (multiple or defective poles): no perturbation
    of norm below this moves any pole onto the boundary.
    """
    T, n = op.T, op.n
    lam = op.eigenvalues
    if discrete:
        t = np.concatenate([np.linspace(-np.pi, np.pi, BOUNDARY_GRID, endpoint=False), np.angle(lam)])
        point = lambda u: np.exp(1j * u)  # noqa: E731
    else:
        r = 2.0 * float(np.linalg.norm(T)) + 1.0
        t = np.concatenate([np.linspace(-r, r, BOUNDARY_GRID), lam.imag])
        point = lambda u: 1j * u  # noqa: E731

    eye = np.eye(n)
    start = np.ones(n, dtype=complex) / np.sqrt(n)

    def smin(u: float) -> float:
        # 1 / ||(T - b I)^-1||_2 by inverse power iteration: triangular solves, O(n^2) each
        M = T - point(u) * eye
        v = start
        est = 0.0
        try:
            with np.errstate(all="ignore"):
                for _ in range(SMIN_STEPS):
                    w = sla.solve_triangular(M, v, check_finite=False)
                    est = max(est, float(np.linalg.norm(w)))
                    v = sla.solve_triangular(M, w / max(est, TINY), trans="C", check_finite=False)
                    v /= max(float(np.linalg.norm(v)), TINY)
        except np.linalg.LinAlgError:
            return 0.0
        return 1.0 / est if est > 0 and np.isfinite(est) else 0.0

    t = np.unique(t)
    vals = np.array([smin(u) for u in t])
    k = int(np.argmin(vals))
    lo, hi = t[max(k - 1, 0)], t[min(k + 1, t.size - 1)]
    g = (np.sqrt(5.0) - 1.0) / 2.0
    a, b = hi - g * (hi - lo), lo + g * (hi - lo)
    fa, fb = smin(a), smin(b)
    best = min(float(vals[k]), fa, fb)
    for _ in range(GOLDEN_STEPS):
        if fa < fb:
            hi, b, fb = b, a, fa
            a = hi - g * (hi - lo)
            fa = smin(a)
        else:
            lo, a, fa = a, b, fb
            b = lo + g * (hi - lo)
            fb = smin(b)
        best = min(best, fa, fb)
    return best


def _eigen_condition(T: np.ndarray, j: int) -> float:
    """``||x|| ||y|| / |y^H x|`` of the eigenvalue ``T[j, j]`` of an upper-triangular ``T`` (Schur form).

    The eigenvectors come from one triangular solve each (``y^H x = 1`` by
    construction); a repeated eigenvalue gives ``inf``. Unitary similarity
    leaves the value unchanged, so it is the condition of the closed-loop pole.
    """
    lam = T[j, j]
    n = T.shape[0]
    x = np.zeros(n, dtype=complex)
    y = np.zeros(n, dtype=complex)
    x[j] = y[j] = 1.0
    try:
        with np.errstate(all="ignore"):
            if j > 0:
                x[:j] = sla.solve_triangular(T[:j, :j] - lam * np.eye(j), -T[:j, j], check_finite=False)
            if j < n - 1:
                m = n - j - 1
                y[j + 1:] = sla.solve_triangular(
                    T[j + 1:, j + 1:].conj().T - np.conj(lam) * np.eye(m), -np.conj(T[j, j + 1:]), lower=True,
                    check_finite=False,
                )
    except np.linalg.LinAlgError:  # an exactly repeated eigenvalue: singular triangular system
        return float("inf")
    c = float(np.linalg.norm(x)) * float(np.linalg.norm(y))
    return c if np.isfinite(c) else float("inf")


def certify(s: Scaled, cand: Candidate, *, discrete: bool, tol: float, lq: bool, dual: bool) -> Checked:
    """Raise :class:`RiccatiError` unless ``cand`` is a certified stabilizing solution within ``tol``."""
    ev = cand.ev
    kind = "discrete" if discrete else "continuous"
    where = "unit circle" if discrete else "imaginary axis"
    op = cand.op
    if op is None:
        raise RiccatiError(f"the closed loop of the {kind} Riccati solution could not be factored (Schur)")
    poles = op.eigenvalues
    marg = _margins(poles, discrete)
    k = int(np.argmin(marg))
    if not np.all(np.isfinite(cand.X)) or not marg[k] > 0:
        why = checks.diagnose(s.A, s.B, s.Q, s.R, s.N, discrete=discrete, dual=dual)
        raise RiccatiError(
            "the Riccati solution is not stabilizing: closed-loop pole "
            f"{complex(poles[k]):.6g} ({'|z| >= 1' if discrete else 'Re(s) >= 0'})" + (f"; {why}" if why else "")
        )
    _check_gain_matrix(ev.G, discrete=discrete, lq=lq)
    con = _contraction(s, cand, discrete)
    q, inv = con.q, con.inv
    nX = float(np.linalg.norm(cand.X))
    _, data = condition(s, cand, discrete, inv=inv)
    cond = inv * data / nX if nX > 0 else (0.0 if inv * data == 0 else np.inf)
    kappa = (cand.op.norm() if cand.op is not None else np.inf) * inv
    if not cand.ev.rel <= tol:
        raise RiccatiError(
            f"the Riccati solution's relative residual is {cand.ev.rel:.3g} after {cand.steps} Newton "
            f"step(s) (first solve by {cand.method}: {cand.rel0:.3g}); the tolerance is {tol:.3g}"
            + _floor_hint(kappa)
        )
    if not q <= CONTRACTION_MAX:
        why = checks.diagnose(s.A, s.B, s.Q, s.R, s.N, discrete=discrete, dual=dual)
        cause = (
            _floor_hint(kappa)[2:]
            if kappa * EPS >= 1
            else "so the linearised equation is singular there: closed-loop poles on the boundary"
        )
        raise RiccatiError(
            f"no stabilizing solution of the {kind} Riccati equation can be certified: Newton's method "
            f"does not contract at the computed solution (a-posteriori factor {q:.2g} > {CONTRACTION_MAX}; "
            f"closed-loop pole {complex(poles[k]):.6g} is {marg[k]:.2g} from the {where}); {cause}"
            + (f"; {why}" if why else "")
        )
    idx = np.argsort(marg)[:CERTIFY_POLES]
    dAc = _closed_loop_change(s, cand, con, discrete)
    unc = np.array([dAc * _eigen_condition(op.T, int(j)) for j in idx])
    bad = np.flatnonzero(~(marg[idx] > unc))
    if bad.size:
        beta = _boundary_distance(op, discrete)
        if not beta > dAc:
            j = int(idx[bad[0]])
            why = checks.diagnose(s.A, s.B, s.Q, s.R, s.N, discrete=discrete, dual=dual)
            raise RiccatiError(
                f"no stabilizing solution of the {kind} Riccati equation can be certified: the closed-loop "
                f"pole {complex(poles[j]):.6g} is {marg[j]:.2g} from the {where}, within the uncertainty "
                f"{unc[bad[0]]:.2g} of the computed solution (distance of the closed loop to the boundary "
                f"{beta:.2g} <= {dAc:.2g}; condition number of X: {cond:.2g})" + (f"; {why}" if why else "")
            )
        unc = np.minimum(unc, dAc)
    return Checked(
        condition=float(cond),
        stability_margin=float(marg[k]),
        uncertainty=float(np.max(unc)),
        correction=con.dX,
        inverse_norm=float(inv),
        contraction=float(q),
    )


def _floor_hint(kappa: float) -> str:
    if not kappa * EPS >= 1e-2:
        return ""
    return (
        f"; the linearised equation's condition number ||Omega|| ||Omega^-1|| is {kappa:.2g} in these "
        "coordinates (even after exact balancing), so Newton's corrections carry little or no accuracy: "
        "the equation is ill-conditioned as posed; pose it in better-conditioned state coordinates"
    )


def _check_gain_matrix(G: np.ndarray, *, discrete: bool, lq: bool) -> None:
    if not discrete:
        return
    e = np.linalg.eigvalsh(0.5 * (G + G.conj().T))
    size = max(abs(float(e[0])), abs(float(e[-1])), TINY)
    if lq and not e[0] > GAIN_RCOND * size:
        raise RiccatiError(
            f"R + B'XB is not positive definite at the solution (eigenvalues {e[0]:.3g} ... {e[-1]:.3g}), "
            "so u = -K x does not minimise the cost"
        )
    if not np.min(np.abs(e)) > GAIN_RCOND * size:
        raise RiccatiError(f"R + B'XB is singular at the solution (eigenvalues {e[0]:.3g} ... {e[-1]:.3g})")


# ----------------------------------------------------------------------------- driver


def solve_scaled(
    s: Scaled, *, discrete: bool, tol: float, lq: bool, dual: bool, X0_s: np.ndarray | None
) -> tuple[Candidate, Checked]:
    """First solutions in turn, each refined and checked; the first that passes is returned."""
    errors: list[str] = []
    failure: RiccatiError | None = None
    for method, X in _starts(s, discrete, X0_s, errors):
        if not np.all(np.isfinite(X)):
            errors.append(f"{method}: non-finite solution")
            continue
        cand = refine(s, X, discrete=discrete, method=method)
        try:
            return cand, certify(s, cand, discrete=discrete, tol=tol, lq=lq, dual=dual)
        except RiccatiError as exc:
            failure = failure or exc
    if failure is not None:
        raise failure
    why = checks.diagnose(s.A, s.B, s.Q, s.R, s.N, discrete=discrete, dual=dual)
    raise RiccatiError(
        f"no stabilizing solution of the {'discrete' if discrete else 'continuous'} Riccati "
        f"equation: {why or '; '.join(errors)}"
    )
