"""Accepting a refined Riccati solution: stability margin, residual, Newton contraction.

:func:`certify` accepts a candidate only if

1. every closed-loop pole is strictly inside the stability region by a
   margin relative to the data (:data:`MARGIN_REL`: ``1 - |z| > sqrt(eps)``,
   ``-Re(s) > sqrt(eps) |s|``); a pole closer than that cannot be told from
   a pole on the boundary (a pair of Hamiltonian / symplectic eigenvalues
   mirrored across the boundary merges under perturbations of order the
   square of their distance), so the problem is treated as having no
   stabilizing solution (CAREX 11: poles exactly at +-i, computed 1e-9
   inside; CAREX 14: 5e-13 inside);
2. ``R + B^H X B`` is nonsingular (positive definite for the LQ use);
3. the relative residual (an upper bound) is below the tolerance;
4. Newton's method contracts at ``X`` (:func:`_contraction`): the ratio of
   the next two corrections is at most :data:`CONTRACTION_MAX` (it is 1/4 at a
   double root, where Newton converges only linearly: CAREX 11, whose
   refinement drifts to poles 4e-8 inside while the exact ones are at +-i).
   The second correction (one more Lyapunov / Stein solve) is computed only
   where the a-priori bound ``q <= ||Omega^-1|| beta ||dX||``
   (:func:`_contraction_bound`) does not already put the ratio
   :data:`PROBE_SAFETY` times below the limit; the first correction is the
   refinement's own last one, not solved again.

A large condition number of ``X`` is not a reason to refuse: the badly
scaled thesis plants have 1e10 ... 1e33, with accurate solutions. It is
reported with the forward-error bounds.
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np

from .._tol import EPS, TINY
from ..errors import RiccatiError
from . import _are_checks as checks
from ._are_solve import Candidate, Scaled, refine, starts

__all__ = ["Checked", "certify", "condition", "solve_scaled", "MARGIN_REL"]

#: ``R + B^H X B`` counts as singular when its reciprocal condition is below this
#: (m eps would be the round-off level; 1e3 more leaves room for the error in X).
GAIN_RCOND = 1e3 * EPS
#: Smallest accepted stability margin, relative: a boundary double root of the
#: Hamiltonian / symplectic pencil splits by about sqrt(eps) under round-off, so a
#: closed-loop pole nearer the boundary than that is not distinguishable from one on it.
MARGIN_REL = float(np.sqrt(EPS))
#: Newton's a-posteriori contraction factor (ratio of the next two corrections, both with the
#: linearisation at X) must be at most this: near a solution with a nonsingular linearisation
#: it is of the order of the correction itself (quadratic convergence), while at a double root
#: of the equation (closed-loop poles on the boundary, CAREX 11) it is exactly 1/4.
CONTRACTION_MAX = 0.1
#: The ill-conditioning hint is added when ``kappa(Omega) eps`` exceeds this: the Newton
#: corrections then carry at most two correct digits.
HINT_KAPPA_EPS = 1e-2
#: The contraction probe (a second Stein / Lyapunov solve) is skipped when the a-priori bound
#: ``q <= ||Omega^-1|| beta ||dX||`` (see :func:`_contraction`) is below ``CONTRACTION_MAX`` by this
#: factor: ``||Omega^-1||`` is a power-iteration estimate (a lower bound, within ~2 of the true norm on
#: the thesis and CAREX/DAREX problems), and 1e4 leaves room for an estimate 1000x too low.
PROBE_SAFETY = 1e4


class Checked(NamedTuple):
    """What :func:`certify` found about an accepted candidate."""

    condition: float
    stability_margin: float
    correction: np.ndarray  #: the next (unapplied) Newton correction dX
    inverse_norm: float  #: estimate of ||Omega^-1||
    contraction: float  #: Newton's a-posteriori contraction factor q


def _margins(ev: np.ndarray, discrete: bool) -> np.ndarray:
    return 1.0 - np.abs(ev) if discrete else -ev.real


def _relative_margins(ev: np.ndarray, discrete: bool) -> np.ndarray:
    """The margins of :data:`MARGIN_REL`: ``1 - |z|``, or ``-Re(s) / |s|`` (0 for ``s = 0``)."""
    if discrete:
        return 1.0 - np.abs(ev)
    return -ev.real / np.maximum(np.abs(ev), TINY)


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
    and the correction after it is about ``Omega^-1(W)`` (the linearisation at
    ``X`` for both). ``q`` is the ratio of the two corrections: near a solution
    with a nonsingular linearisation it is of the order of ``||dX||``; at a
    double root of the equation (closed-loop poles on the boundary) it is 1/4
    (for ``f(x) = x^2``: ``dx = -x/2``, ``f(x + dx) = x^2/4``, ``/f'(x) = x/8``).
    """
    ev, op = cand.ev, cand.op
    GiBh = ev.Gs(s.B.conj().T)
    if op is None:
        return Contraction(np.inf, np.full_like(cand.X, np.inf), GiBh, np.inf)
    inv = op.inverse_norm()
    with np.errstate(all="ignore"):
        dX = cand.dX if cand.dX is not None else op.solve(-ev.Res)  # the refinement's last correction
        bound = _contraction_bound(s, cand, dX, GiBh, inv, discrete)
        if bound * PROBE_SAFETY <= CONTRACTION_MAX:
            return Contraction(float(bound), dX, GiBh, inv)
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


def _contraction_bound(s: Scaled, cand: Candidate, dX: np.ndarray, GiBh: np.ndarray, inv: float,
                       discrete: bool) -> float:
    """A-priori bound of the contraction factor: ``q <= ||Omega^-1|| ||W|| / ||dX|| <= ||Omega^-1|| beta ||dX||``.

    ``W`` is quadratic in ``dX``: ``||dX G_B dX|| <= ||B|| ||G^-1 B^H|| ||dX||^2`` (CARE) and
    ``||Ac^H dX B M^-1 B^H dX Ac|| <= ||Ac||^2 ||B||^2 ||M^-1|| ||dX||^2`` (DARE, ``M = G + B^H dX B``,
    ``||M^-1|| <= ||G^-1|| / (1 - ||G^-1|| ||B||^2 ||dX||)``); Frobenius norms bound the 2-norms.
    ``inf`` when ``M`` is not safely invertible that way (the probe then runs).
    """
    f = np.linalg.norm
    ndx, nb = float(f(dX)), float(f(s.B))
    if not (np.isfinite(ndx) and np.isfinite(inv)):
        return np.inf
    if discrete:
        gi = float(f(cand.ev.Gs.inverse()))
        shrink = 1.0 - gi * nb * nb * ndx
        if not (np.isfinite(gi) and shrink > 0):
            return np.inf
        beta = float(f(cand.ev.Ac)) ** 2 * nb * nb * gi / shrink
    else:
        beta = nb * float(f(GiBh))
    return inv * beta * ndx


def _why(s: Scaled, discrete: bool, dual: bool) -> str:
    why = checks.diagnose(s.A, s.B, s.Q, s.R, s.N, discrete=discrete, dual=dual)
    return f"; {why}" if why else ""


def _check_stable(s: Scaled, cand: Candidate, poles: np.ndarray, *, discrete: bool, dual: bool) -> None:
    rel = _relative_margins(poles, discrete)
    k = int(np.argmin(rel))
    if np.all(np.isfinite(cand.X)) and rel[k] > MARGIN_REL:
        return
    where = "|z| >= 1" if discrete else "Re(s) >= 0"
    if np.all(np.isfinite(cand.X)) and rel[k] > 0:
        boundary = "unit circle" if discrete else "imaginary axis"
        where = (
            f"{rel[k]:.2g} {'' if discrete else '(relative to |s|) '}from the {boundary}, below sqrt(eps) = "
            f"{MARGIN_REL:.1g}: not distinguishable from a pole on it"
        )
    raise RiccatiError(
        f"the Riccati solution is not stabilizing: closed-loop pole {complex(poles[k]):.6g} ({where})"
        + _why(s, discrete, dual)
    )


def _check_contraction(s: Scaled, con: Contraction, kappa: float, *, discrete: bool, dual: bool) -> None:
    if con.q <= CONTRACTION_MAX:
        return
    kind = "discrete" if discrete else "continuous"
    cause = (
        _floor_hint(kappa)[2:] if kappa * EPS >= 1
        else "so the linearised equation is singular there: closed-loop poles on the boundary"
    )
    raise RiccatiError(
        f"no stabilizing solution of the {kind} Riccati equation can be certified: Newton's method does not "
        f"contract at the computed solution (a-posteriori factor {con.q:.2g} > {CONTRACTION_MAX}); {cause}"
        + _why(s, discrete, dual)
    )


def certify(s: Scaled, cand: Candidate, *, discrete: bool, tol: float, lq: bool, dual: bool) -> Checked:
    """Raise :class:`RiccatiError` unless ``cand`` is a stabilizing solution within ``tol`` (module docstring)."""
    if cand.op is None:
        kind = "discrete" if discrete else "continuous"
        raise RiccatiError(f"the closed loop of the {kind} Riccati solution could not be factored")
    poles = cand.op.eigenvalues
    _check_stable(s, cand, poles, discrete=discrete, dual=dual)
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
    _check_contraction(s, con, kappa, discrete=discrete, dual=dual)
    return Checked(
        condition=float(cond), stability_margin=float(np.min(_margins(poles, discrete))), correction=con.dX,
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
