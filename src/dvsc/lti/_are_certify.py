"""Certifying a refined Riccati solution: residual, Newton contraction, closed-loop stability.

:func:`certify` accepts a candidate only if

1. every computed closed-loop pole is inside the stability region and
   ``R + B^H X B`` is nonsingular (positive definite for the LQ use);
2. the relative residual is below the tolerance;
3. Newton's method contracts at ``X`` (:func:`_contraction`): the ratio of
   two successive corrections is at most :data:`CONTRACTION_MAX`, so an exact
   solution ``X*`` with a nonsingular linearisation lies within about twice
   the next correction. At a solution with closed-loop poles on the boundary
   (CAREX 11: poles exactly at +-i) Newton converges only linearly and this
   fails;
4. every closed-loop pole near the boundary is farther from it than the
   computed closed loop can be from the exact one (first-order eigenvalue
   perturbation; for multiple poles the distance of the closed loop to the
   boundary, its complex stability radius).

The data are taken as exact: the question is whether *this* problem has a
stabilizing solution, not a nearby one (CAREX 14 has closed-loop poles 5e-13
from the imaginary axis, robustly, and is solved).
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np
import scipy.linalg as sla

from .._tol import EPS, TINY
from ..errors import RiccatiError
from . import _are_checks as checks
from ._are_solve import Candidate, Scaled, refine, starts
from ._lyap import LyapunovOperator

__all__ = ["Checked", "certify", "condition", "solve_scaled"]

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
#: The ill-conditioning hint is added when ``kappa(Omega) eps`` exceeds this: the Newton
#: corrections then carry at most two correct digits.
HINT_KAPPA_EPS = 1e-2


class Checked(NamedTuple):
    """What :func:`certify` found about an accepted candidate."""

    condition: float
    stability_margin: float
    uncertainty: float
    correction: np.ndarray  #: the next (unapplied) Newton correction dX
    inverse_norm: float  #: estimate of ||Omega^-1||
    contraction: float  #: Newton's a-posteriori contraction factor q  #: bound on |computed - exact| of the closed-loop poles nearest the boundary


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

    ``X* - X = dX + dE + e``: ``dX`` the next correction, ``dE = Omega^-1`` of
    the residual's entrywise evaluation bound, ``||e|| <= q/(1-q) ||dX||``;
    ``Ac - Ac* = B (K* - K)`` with ``K* - K`` to first order
    ``G^-1 B^H (X* - X)`` (times ``Ac`` for the DARE). The actual directions
    of ``dX`` and ``dE`` are used (doubled for safety), the norm bound only
    for the small rest, so a solution whose huge entries ``B`` does not see is
    not penalised for their round-off.
    """
    ev = cand.ev
    nAc = float(np.linalg.norm(ev.Ac))
    right = ev.Ac if discrete else np.eye(cand.X.shape[0])
    dE = cand.op.solve(ev.Ebound) if cand.op is not None else np.full_like(c.dX, np.inf)
    lead = 2.0 * sum(float(np.linalg.norm(s.B @ (c.GiBh @ d @ right))) for d in (c.dX, dE))
    rest = c.q / max(1.0 - c.q, 0.5) * float(np.linalg.norm(c.dX))
    gb = float(np.linalg.norm(s.B @ c.GiBh)) * (nAc if discrete else 1.0)
    return lead + gb * rest + EPS * nAc


def _boundary_distance(op: LyapunovOperator, discrete: bool) -> float:
    """Estimate of ``min over the stability boundary of sigma_min(Ac - b I)`` (complex stability radius).

    A grid on the boundary (plus the points nearest each pole), refined by a
    golden-section search around the smallest value. Used for poles whose
    first-order bound fails (multiple or defective poles): no perturbation
    of norm below this moves any pole onto the boundary.
    """
    T, n = op.Tc, op.n
    lam = np.diag(T)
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


def _why(s: Scaled, discrete: bool, dual: bool) -> str:
    why = checks.diagnose(s.A, s.B, s.Q, s.R, s.N, discrete=discrete, dual=dual)
    return f"; {why}" if why else ""


def _kind(discrete: bool) -> tuple[str, str]:
    return ("discrete", "unit circle") if discrete else ("continuous", "imaginary axis")


def _check_contraction(s: Scaled, con: Contraction, kappa: float, pole: complex, margin: float,
                       *, discrete: bool, dual: bool) -> None:
    if con.q <= CONTRACTION_MAX:
        return
    kind, where = _kind(discrete)
    cause = (
        _floor_hint(kappa)[2:] if kappa * EPS >= 1
        else "so the linearised equation is singular there: closed-loop poles on the boundary"
    )
    raise RiccatiError(
        f"no stabilizing solution of the {kind} Riccati equation can be certified: Newton's method "
        f"does not contract at the computed solution (a-posteriori factor {con.q:.2g} > {CONTRACTION_MAX}; "
        f"closed-loop pole {pole:.6g} is {margin:.2g} from the {where}); {cause}" + _why(s, discrete, dual)
    )


def _check_poles(s: Scaled, cand: Candidate, con: Contraction, poles: np.ndarray, marg: np.ndarray,
                 cond: float, *, discrete: bool, dual: bool) -> float:
    """The poles nearest the boundary are farther from it than from the exact ones; the largest such gap."""
    idx = np.argsort(marg)[:CERTIFY_POLES]
    dAc = _closed_loop_change(s, cand, con, discrete)
    unc = np.array([dAc * _eigen_condition(cand.op.Tc, int(j)) for j in idx])
    bad = np.flatnonzero(~(marg[idx] > unc))
    if not bad.size:
        return float(np.max(unc))
    beta = _boundary_distance(cand.op, discrete)  # multiple / defective poles: the stability radius
    if beta > dAc:
        return float(np.max(np.minimum(unc, dAc)))
    j = int(idx[bad[0]])
    kind, where = _kind(discrete)
    raise RiccatiError(
        f"no stabilizing solution of the {kind} Riccati equation can be certified: the closed-loop "
        f"pole {complex(poles[j]):.6g} is {marg[j]:.2g} from the {where}, within the uncertainty "
        f"{unc[bad[0]]:.2g} of the computed solution (distance of the closed loop to the boundary "
        f"{beta:.2g} <= {dAc:.2g}; condition number of X: {cond:.2g})" + _why(s, discrete, dual)
    )


def certify(s: Scaled, cand: Candidate, *, discrete: bool, tol: float, lq: bool, dual: bool) -> Checked:
    """Raise :class:`RiccatiError` unless ``cand`` is a certified stabilizing solution within ``tol``."""
    if cand.op is None:
        raise RiccatiError(f"the closed loop of the {_kind(discrete)[0]} Riccati solution could not be factored")
    poles = np.diag(cand.op.Tc)  # the order _eigen_condition indexes
    marg = _margins(poles, discrete)
    k = int(np.argmin(marg))
    if not np.all(np.isfinite(cand.X)) or not marg[k] > 0:
        raise RiccatiError(
            "the Riccati solution is not stabilizing: closed-loop pole "
            f"{complex(poles[k]):.6g} ({'|z| >= 1' if discrete else 'Re(s) >= 0'})" + _why(s, discrete, dual)
        )
    _check_gain_matrix(cand.ev.G, discrete=discrete, lq=lq)
    con = _contraction(s, cand, discrete)
    nX = float(np.linalg.norm(cand.X))
    _, data = condition(s, cand, discrete, inv=con.inv)
    cond = con.inv * data / nX if nX > 0 else (0.0 if con.inv * data == 0 else np.inf)
    kappa = cand.op.norm() * con.inv
    if not cand.ev.rel <= tol:
        raise RiccatiError(
            f"the Riccati solution's relative residual is {cand.ev.rel:.3g} after {cand.steps} Newton "
            f"step(s) (first solve by {cand.method}: {cand.rel0:.3g}); the tolerance is {tol:.3g}"
            + _floor_hint(kappa)
        )
    _check_contraction(s, con, kappa, complex(poles[k]), float(marg[k]), discrete=discrete, dual=dual)
    unc = _check_poles(s, cand, con, poles, marg, cond, discrete=discrete, dual=dual)
    return Checked(
        condition=float(cond), stability_margin=float(marg[k]), uncertainty=unc, correction=con.dX,
        inverse_norm=float(con.inv), contraction=float(con.q),
    )


def _floor_hint(kappa: float) -> str:
    if not kappa * EPS >= HINT_KAPPA_EPS:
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
    for method, X in starts(s, discrete, X0_s, errors):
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
