"""Checked algebraic Riccati solvers and LQR gains (``lqr``, ``dlqr``, ``lqrd``).

Every solution is computed in exact power-of-two scaled coordinates
(:func:`dvsc.lti.scaling.state_scaling` for the states, a power of two per
input, a power of two for the cost), started from SciPy's
``solve_discrete_are`` / ``solve_continuous_are`` and then refined by Newton
steps (Hewer's iteration for the DARE, Kleinman's for the CARE, in correction
form ``X <- X + dX``) until the relative residual stops decreasing. The
closed loop is checked for stability and the relative residual is reported
with every result; a :class:`~dvsc.errors.RiccatiError` names the condition
that failed when there is no stabilizing solution.

Relative residual (the number reported as ``residual``)
-------------------------------------------------------
Discrete (DARE), with ``G = R + B'XB``, ``L = B'XA + N'``::

    Res = A'XA - X - L' G^-1 L + Q
    residual = ||Res||_F / (||A'XA||_F + ||X||_F + ||L' G^-1 L||_F + ||Q||_F)

Continuous (CARE), with ``L = B'X + N'``::

    Res = A'X + XA - L' R^-1 L + Q
    residual = ||Res||_F / (2 ||A'X||_F + ||L' R^-1 L||_F + ||Q||_F)

``residual`` is evaluated in the scaled coordinates in which the equation is
solved (where the entries of ``X`` are of comparable size, so the Frobenius
norm does not hide the small entries); ``residual_original`` is the same
formula evaluated, in floating point, on the unscaled data and the returned
``P``. Both are dimensionless, invariant to scaling the cost, and of the order
of the unit round-off for a backward-stable solution of a well-posed problem.

Measured baselines (SciPy 1.17.1, python-control 0.10.2; the test
``tests/lti/test_lti_riccati.py::test_baseline_figures`` prints them):

* Chapter 5 ``dlqr`` (disk drive of listing C.1 discretized at ts = 40e-6,
  Q = rho C'C, R = 1): SciPy's ``solve_discrete_are`` (and ``control.dlqr``,
  which calls it) on the *unscaled* data does find the stabilizing solution
  (unlike GNU Octave, ERRATA), with relative residual between 2e-17 and
  4e-14 up to rho = 1e12, 1.9e-12 ... 8.7e-12 for rho = 1e13 ... 1e16,
  4.0e-11 at 1e17 and 7.2e-10 at rho = 1e18 (above the 1e-10 target). The
  first solve in scaled coordinates is no better by itself (worst 4.0e-9 at
  rho = 1e17); at most one Newton (Hewer) step brings every decade
  rho = 1 ... 1e18 to <= 8.6e-16 (8.1e-16 when re-evaluated at 50 digits).
* RPV ``lqr`` (integrator-augmented model of listing B.1, Q = Caug'Caug,
  R = rho I): SciPy's ``solve_continuous_are`` / ``control.lqr`` unscaled give
  residual 1.1e-12 at rho = 1e-10, 7.2e-11 at 1e-12 and 0.41 at rho = 1e-15,
  where the gain is 73 % wrong (ERRATA quotes 5 % for MATLAB). Scaled, the
  first solve is at 3.6e-14 and one Newton (Kleinman) step gives 1e-17.
"""

from __future__ import annotations

import warnings
from dataclasses import dataclass
from typing import Any

import numpy as np
import scipy.linalg as sla

from .._validate import as_matrix, as_positive, check_AB
from ..errors import DimensionError, InputError, RiccatiError
from ._common import ToDictMixin, pole_map
from .scaling import input_scaling, pow2, state_scaling

__all__ = ["RiccatiSolution", "LQRResult", "care", "dare", "lqr", "dlqr", "lqrd", "riccati_residual"]

_EPS = np.finfo(float).eps


@dataclass(frozen=True)
class RiccatiSolution(ToDictMixin):
    """Checked stabilizing solution of a continuous or discrete algebraic Riccati equation.

    ``X`` is the solution, ``K`` the gain (``u = -K x``), ``poles`` the
    eigenvalues of ``A - B K``. ``residual`` / ``residual_original``: relative
    residual (module docstring) in scaled / original coordinates;
    ``residual_initial``: the scaled residual of SciPy's first solve, before
    Newton refinement; ``newton_steps``: accepted refinement steps;
    ``stability_margin``: ``1 - max|pole|`` (discrete) or ``-max Re(pole)``
    (continuous); ``T``, ``S``, ``cost_scale``: the power-of-two state,
    input and cost scaling used (``x = T x_s``, ``u = S u_s``); ``method``:
    the first solve that was refined ("scipy", "doubling" or "kleinman").
    """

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


@dataclass(frozen=True)
class LQRResult(ToDictMixin):
    """LQR gain ``K`` (m x n, ``u = -K x``), Riccati solution ``P``, closed-loop ``poles``.

    ``residual`` is the relative Riccati residual in scaled coordinates
    (see :mod:`dvsc.lti.riccati`), ``residual_original`` the same in the
    original coordinates; ``discrete`` tells which Riccati equation was
    solved. For :func:`lqrd`, ``Ad, Bd, Qd, Rd, Nd`` hold the discrete
    equivalent problem (``None`` otherwise).
    """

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

    def plot(self, ax=None):
        """Closed-loop pole map (unit circle for discrete designs); returns the axes."""
        kind = "dlqr" if self.discrete else "lqr"
        return pole_map(ax, self.poles, discrete=self.discrete, title=f"{kind} poles, residual {self.residual:.1e}")


# ----------------------------------------------------------------------------- residuals


def _res_discrete(A, B, Q, R, N, X):
    AX = A.T @ X
    AXA = AX @ A
    L = B.T @ X @ A + N.T
    G = R + B.T @ X @ B
    G = 0.5 * (G + G.T)
    try:
        GiL = sla.solve(G, L, assume_a="pos")
    except (np.linalg.LinAlgError, ValueError):
        GiL = np.linalg.lstsq(G, L, rcond=None)[0]
    LGL = L.T @ GiL
    Res = AXA - X - LGL + Q
    Res = 0.5 * (Res + Res.T)
    den = (
        np.linalg.norm(AXA) + np.linalg.norm(X) + np.linalg.norm(LGL) + np.linalg.norm(Q)
    )
    rel = float(np.linalg.norm(Res) / den) if den > 0 else 0.0
    return Res, rel, GiL


def _res_continuous(A, B, Q, R, N, X):
    AX = A.T @ X
    L = B.T @ X + N.T
    RiL = sla.solve(R, L, assume_a="pos")
    LRL = L.T @ RiL
    Res = AX + AX.T - LRL + Q
    Res = 0.5 * (Res + Res.T)
    den = 2 * np.linalg.norm(AX) + np.linalg.norm(LRL) + np.linalg.norm(Q)
    rel = float(np.linalg.norm(Res) / den) if den > 0 else 0.0
    return Res, rel, RiL


def _evaluation_floor(A, B, Q, R, N, X, discrete):
    """eps * (size of the residual's terms in absolute value) / (the residual's denominator).

    The relative residual cannot be evaluated in floating point below about this
    value; it is about eps when the terms do not cancel and larger when they do.
    """
    aA, aB, aX = np.abs(A), np.abs(B), np.abs(X)
    if discrete:
        L = B.T @ X @ A + N.T
        G = R + B.T @ X @ B
        GiL = np.linalg.lstsq(G, L, rcond=None)[0]
        big = aA.T @ aX @ aA + aX + np.abs(L.T) @ np.abs(GiL) + np.abs(Q)
        big = big + np.abs(GiL).T @ (aB.T @ aX @ aA)  # rounding in forming L
        den = (
            np.linalg.norm(A.T @ X @ A) + np.linalg.norm(X) + np.linalg.norm(L.T @ GiL) + np.linalg.norm(Q)
        )
    else:
        L = B.T @ X + N.T
        RiL = np.linalg.lstsq(R, L, rcond=None)[0]
        big = 2 * aA.T @ aX + np.abs(L.T) @ np.abs(RiL) + np.abs(Q) + np.abs(RiL).T @ (aB.T @ aX)
        den = 2 * np.linalg.norm(A.T @ X) + np.linalg.norm(L.T @ RiL) + np.linalg.norm(Q)
    return float(_EPS * np.linalg.norm(big) / den) if den > 0 else 0.0


def riccati_residual(A: Any, B: Any, Q: Any, R: Any, X: Any, N: Any | None = None, *, discrete: bool) -> float:
    """Relative residual of ``X`` in the DARE (``discrete=True``) or CARE (see module docstring)."""
    A, B, Q, R, N = _check(A, B, Q, R, N)
    X = as_matrix(X, "X", shape=A.shape)
    f = _res_discrete if discrete else _res_continuous
    return f(A, B, Q, R, N, X)[1]


# ----------------------------------------------------------------------------- checks


def _check(A, B, Q, R, N):
    A, B = check_AB(A, B)
    n, m = B.shape
    Q = as_matrix(Q, "Q")
    if Q.shape != (n, n):
        raise DimensionError(f"Q is {Q.shape[0]}x{Q.shape[1]}; A is {n}x{n}, so Q must be {n}x{n}")
    R = as_matrix(R, "R")
    if R.shape != (m, m):
        raise DimensionError(
            f"R is {R.shape[0]}x{R.shape[1]}; B has {m} column(s), so R must be {m}x{m}"
        )
    if N is None:
        N = np.zeros((n, m))
    else:
        N = as_matrix(N, "N")
        if N.shape != (n, m):
            raise DimensionError(f"N is {N.shape[0]}x{N.shape[1]}; it must be {n}x{m} (like B)")
    return A, B, Q, R, N


def _check_symmetric(M, name):
    asym = np.linalg.norm(M - M.T)
    if asym > 1e-10 * max(np.linalg.norm(M), np.finfo(float).tiny):
        raise InputError(
            f"{name} must be symmetric; ||{name} - {name}'||_F / ||{name}||_F = "
            f"{asym / np.linalg.norm(M):.3g}"
        )


def _check_weights(Q_s, R_s, N_s, Q, R):
    """Q symmetric PSD, R symmetric PD, [[Q, N], [N', R]] PSD.

    Checked in the scaled coordinates (definiteness is invariant under the
    congruence); the messages quote the eigenvalues of the given ``Q``, ``R``.
    """
    _check_symmetric(Q_s, "Q")
    _check_symmetric(R_s, "R")
    Q_s = 0.5 * (Q_s + Q_s.T)
    R_s = 0.5 * (R_s + R_s.T)
    er = np.linalg.eigvalsh(R_s)
    if er[0] <= R_s.shape[0] * _EPS * max(abs(er[-1]), np.finfo(float).tiny) or er[-1] <= 0:
        e0 = np.linalg.eigvalsh(0.5 * (R + R.T))
        raise InputError(
            f"R must be positive definite; its smallest eigenvalue is {e0[0]:.3g} "
            f"(largest {e0[-1]:.3g})"
        )
    eq = np.linalg.eigvalsh(Q_s)
    qn = max(abs(eq[-1]), abs(eq[0]), np.finfo(float).tiny)
    if eq[0] < -1e-10 * qn:
        e0 = np.linalg.eigvalsh(0.5 * (Q + Q.T))
        raise InputError(
            f"Q must be positive semi-definite; its smallest eigenvalue is {e0[0]:.3g} "
            f"(largest {e0[-1]:.3g})"
        )
    if np.any(N_s):
        Qr = Q_s - N_s @ sla.solve(R_s, N_s.T, assume_a="pos")
        e = np.linalg.eigvalsh(0.5 * (Qr + Qr.T))
        if e[0] < -1e-10 * max(qn, np.max(np.abs(e))):
            raise InputError(
                "[[Q, N], [N', R]] must be positive semi-definite; Q - N R^-1 N' has "
                f"eigenvalue {e[0]:.3g}"
            )
    return Q_s, R_s


def _unstable(ev, discrete):
    if discrete:
        return ev[np.abs(ev) >= 1.0 - 1e-10]
    return ev[np.real(ev) >= -1e-10 * max(1.0, float(np.max(np.abs(ev))))]


def _pbh(A_s, B_s, lam):
    n = A_s.shape[0]
    scale = max(np.linalg.norm(A_s, 2), np.linalg.norm(B_s, 2), np.finfo(float).tiny)
    s = np.linalg.svd(np.hstack([A_s - lam * np.eye(n), B_s]), compute_uv=False)
    return float(s[n - 1]) / scale if s.size >= n else 0.0


_PBH_TOL = 1e-12


def _diagnose(A_s, B_s, Q_s, R_s, N_s, discrete, dual=False):
    """Name the existence condition that fails (stabilizability, or modes on the stability boundary)."""
    ev = np.linalg.eigvals(A_s)
    what = "|lambda| >= 1" if discrete else "Re(lambda) >= 0"
    for lam in _unstable(ev, discrete):
        marg = _pbh(A_s, B_s, lam)
        if marg < _PBH_TOL:
            if dual:
                return (
                    f"(A, C) is not detectable: the mode lambda = {complex(lam):.6g} ({what}) "
                    f"is unobservable (scaled PBH margin {marg:.2g})"
                )
            return (
                f"(A, B) is not stabilizable: the mode lambda = {complex(lam):.6g} ({what}) "
                f"is uncontrollable (scaled PBH margin sigma_min([A - lambda I, B]) = {marg:.2g})"
            )
    # modes of A - B R^-1 N' on the boundary that Q - N R^-1 N' does not see
    Ar = A_s - B_s @ sla.solve(R_s, N_s.T, assume_a="pos")
    Qr = Q_s - N_s @ sla.solve(R_s, N_s.T, assume_a="pos")
    w, V = np.linalg.eig(Ar)
    for k, lam in enumerate(w):
        on = abs(abs(lam) - 1) < 1e-8 if discrete else abs(np.real(lam)) < 1e-8 * max(1.0, abs(lam))
        if on:
            v = V[:, k]
            obs = float(np.real(np.conj(v) @ Qr @ v)) / max(np.linalg.norm(Qr), np.finfo(float).tiny)
            if obs < 1e-12 and dual:
                return (
                    f"the mode lambda = {complex(lam):.6g} lies on the "
                    f"{'unit circle' if discrete else 'imaginary axis'} and is not excited by the "
                    "process noise (G Q G'), so no stabilizing filter solution exists"
                )
            if obs < 1e-12:
                return (
                    f"the mode lambda = {complex(lam):.6g} lies on the "
                    f"{'unit circle' if discrete else 'imaginary axis'} and is unobservable "
                    "from Q (Q - N R^-1 N'), so no stabilizing solution exists"
                )
    return None


# ----------------------------------------------------------------------------- solver


def _sda(A, B, Q, R, N, maxit: int = 100):
    """Structure-preserving doubling for the DARE (Chu, Fan, Lin 2005), cross term removed first."""
    RiNt = sla.solve(R, N.T, assume_a="pos")
    A0 = A - B @ RiNt
    H = Q - N @ RiNt
    G = B @ sla.solve(R, B.T, assume_a="pos")
    Ak, Gk, Hk = A0, 0.5 * (G + G.T), 0.5 * (H + H.T)
    n = A.shape[0]
    I = np.eye(n)
    for _ in range(maxit):
        W = I + Gk @ Hk
        V1 = np.linalg.solve(W, Ak)
        V2 = np.linalg.solve(W, Gk)
        Gn = Gk + Ak @ V2 @ Ak.T
        Hn = Hk + V1.T @ Hk @ Ak
        An = Ak @ V1
        Gk, Ak = 0.5 * (Gn + Gn.T), An
        Hn = 0.5 * (Hn + Hn.T)
        done = np.linalg.norm(Hn - Hk) <= 1e-15 * np.linalg.norm(Hn)
        Hk = Hn
        if done or not np.all(np.isfinite(Hk)):
            break
    return Hk


def _kleinman(A, B, Q, R, N, maxit: int = 100):
    """Kleinman's Newton iteration for the CARE from Bass's stabilizing gain (cross term removed)."""
    RiNt = sla.solve(R, N.T, assume_a="pos")
    A0 = A - B @ RiNt
    Q0 = Q - N @ RiNt
    n = A.shape[0]
    beta = float(np.linalg.norm(A0, 2)) + 1.0
    W = sla.solve_continuous_lyapunov(-(A0 + beta * np.eye(n)), -2.0 * B @ B.T)
    # Bass (Armstrong 1975): with (A0 + beta I) W + W (A0 + beta I)' = 2 B B', K = B' W^-1
    # makes A0 - B K Hurwitz when (A0, B) is controllable
    K = B.T @ np.linalg.pinv(0.5 * (W + W.T))
    X = None
    for _ in range(maxit):
        Ak = A0 - B @ K
        Xn = sla.solve_continuous_lyapunov(Ak.T, -(Q0 + K.T @ R @ K))
        Xn = 0.5 * (Xn + Xn.T)
        K = sla.solve(R, B.T @ Xn, assume_a="pos")
        if X is not None and np.linalg.norm(Xn - X) <= 1e-15 * np.linalg.norm(Xn):
            X = Xn
            break
        X = Xn
    return X


def _lyap_direct(Ak, Res, discrete):
    """Solve Ak' dX Ak - dX + Res = 0 (discrete) or Ak' dX + dX Ak + Res = 0.

    The Stein equation is ill-conditioned when ``A - B K`` has eigenvalues
    near 1 (fast sampling, e.g. lqrd at ts = 1e-4); SciPy then warns. The
    correction is accepted only if it lowers the residual, so the warning is
    silenced here.
    """
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", sla.LinAlgWarning)
        if discrete:
            return sla.solve_discrete_lyapunov(
                Ak.T, Res, method="direct" if Ak.shape[0] <= 12 else "bilinear"
            )
        return sla.solve_continuous_lyapunov(Ak.T, -Res)


def _scale(A, B, Q, R, N, T):
    A_s = A * (1.0 / T)[:, None] * T[None, :]
    B_s = B / T[:, None]
    S = input_scaling(B_s)
    B_s = B_s * S[None, :]
    Q_s = Q * T[:, None] * T[None, :]
    R_s = R * S[:, None] * S[None, :]
    N_s = N * T[:, None] * S[None, :]
    return A_s, B_s, Q_s, R_s, N_s, S


def _solve(
    A, B, Q, R, N, *, discrete: bool, tol: float, maxit: int = 30, dual: bool = False
) -> RiccatiSolution:
    A, B, Q, R, N = _check(A, B, Q, R, N)
    # --- exact power-of-two scaling: x = T x_s, u = S u_s, cost / c
    T = state_scaling(A, B)
    A_s, B_s, Q_s, R_s, N_s, S = _scale(A, B, Q, R, N, T)
    _check_weights(Q_s, R_s, N_s, Q, R)
    # --- stabilizability (PBH on the unstable modes) before solving
    ev = np.linalg.eigvals(A_s)
    what = "|lambda| >= 1" if discrete else "Re(lambda) >= 0"
    for lam in _unstable(ev, discrete):
        marg = _pbh(A_s, B_s, lam)
        if marg < _PBH_TOL:
            if dual:
                raise RiccatiError(
                    f"(A, C) is not detectable: the mode lambda = {complex(lam):.6g} ({what}) "
                    f"is unobservable (scaled PBH margin sigma_min([A' - lambda I, C']) = "
                    f"{marg:.2g} < {_PBH_TOL:g}); no stabilizing filter Riccati solution exists"
                )
            raise RiccatiError(
                f"(A, B) is not stabilizable: the mode lambda = {complex(lam):.6g} ({what}) "
                f"is uncontrollable (scaled PBH margin sigma_min([A - lambda I, B]) = {marg:.2g} "
                f"< {_PBH_TOL:g}); no stabilizing Riccati solution exists"
            )
    # (tried and dropped: a second attempt with a scaling that also balances
    # sqrt|Q_ii|; it did not rescue listing A.1's disturbance-state dlqe at the
    # printed Q (up to 1e40): SciPy finds no finite solution there and the
    # doubling iteration converges to a solution with a closed-loop pole near
    # -6.2, so a RiccatiError is raised; at Q * 1e-16 it solves to 1e-16.)
    return _attempt(A, B, Q, R, N, T, discrete=discrete, tol=tol, maxit=maxit, dual=dual)


def _attempt(A, B, Q, R, N, T, *, discrete, tol, maxit, dual) -> RiccatiSolution:
    A_s, B_s, Q_s, R_s, N_s, S = _scale(A, B, Q, R, N, T)
    Q_s = 0.5 * (Q_s + Q_s.T)
    R_s = 0.5 * (R_s + R_s.T)
    c = float(pow2(np.array([max(np.linalg.norm(R_s, 2), np.finfo(float).tiny)]))[0])
    Q_s, R_s, N_s = Q_s / c, R_s / c, N_s / c
    resf = _res_discrete if discrete else _res_continuous

    def refine(X):
        X = 0.5 * (X + X.T)
        Res, rel, GiL = resf(A_s, B_s, Q_s, R_s, N_s, X)
        rel0, steps = rel, 0
        for _ in range(maxit):
            if rel <= 4 * _EPS:
                break
            Ak = A_s - B_s @ GiL
            try:
                dX = _lyap_direct(Ak, Res, discrete)
            except (np.linalg.LinAlgError, ValueError):
                break
            Xn = X + 0.5 * (dX + dX.T)
            if not np.all(np.isfinite(Xn)):
                break
            Resn, reln, GiLn = resf(A_s, B_s, Q_s, R_s, N_s, Xn)
            if not reln < rel:
                break
            improvement = rel / max(reln, 1e-300)
            X, Res, rel, GiL = Xn, Resn, reln, GiLn
            steps += 1
            if improvement < 1.5:  # stagnating at round-off level
                break
        poles = np.linalg.eigvals(A_s - B_s @ GiL).astype(complex)
        margin = 1.0 - float(np.max(np.abs(poles))) if discrete else -float(np.max(np.real(poles)))
        return X, rel, GiL, steps, rel0, poles, margin

    def starts():
        # 1. SciPy (generalized Schur of the balanced pencil), 2. same unbalanced,
        # 3. a structure-preserving doubling (discrete) / Bass + Kleinman (continuous)
        #    fallback for pencils whose ordered QZ fails (seen on ill-conditioned
        #    similarity transforms of random systems, cond(T) ~ 1e6)
        for balanced in (True, False):
            try:
                if discrete:
                    yield "scipy", sla.solve_discrete_are(A_s, B_s, Q_s, R_s, s=N_s, balanced=balanced)
                else:
                    yield "scipy", sla.solve_continuous_are(A_s, B_s, Q_s, R_s, s=N_s, balanced=balanced)
            except (np.linalg.LinAlgError, ValueError) as exc:
                errors.append(f"SciPy: {exc}")
        try:
            if discrete:
                yield "doubling", _sda(A_s, B_s, Q_s, R_s, N_s)
            else:
                yield "kleinman", _kleinman(A_s, B_s, Q_s, R_s, N_s)
        except (np.linalg.LinAlgError, ValueError) as exc:
            errors.append(f"{'doubling' if discrete else 'Kleinman'}: {exc}")

    errors: list[str] = []
    best = None
    for method, X0 in starts():
        if not np.all(np.isfinite(X0)):
            errors.append(f"{method}: non-finite solution")
            continue
        cand = refine(X0) + (method,)
        stab_tol = 1e3 * _EPS * max(1.0, float(np.linalg.norm(A_s - B_s @ cand[2], 2)))
        ok = cand[6] > stab_tol
        if ok and (best is None or not best[-1] or cand[1] < best[1]):
            best = cand + (True,)
        elif best is None:
            best = cand + (False,)
        if ok and cand[1] <= tol:
            break
    if best is None:
        why = _diagnose(A_s, B_s, Q_s, R_s, N_s, discrete, dual)
        raise RiccatiError(
            f"no stabilizing solution of the {'discrete' if discrete else 'continuous'} Riccati "
            f"equation: {why or '; '.join(errors)}"
        )
    X, rel, K_s, steps, rel0, poles, margin, method, stable = best
    if not stable:
        why = _diagnose(A_s, B_s, Q_s, R_s, N_s, discrete, dual)
        k = int(np.argmax(np.abs(poles) if discrete else np.real(poles)))
        raise RiccatiError(
            "the Riccati solution is not stabilizing: closed-loop pole "
            f"{complex(poles[k]):.6g} ({'|z| >= 1' if discrete else 'Re(s) >= 0'})"
            + (f"; {why}" if why else "")
        )
    if not rel <= tol:
        floor = _evaluation_floor(A_s, B_s, Q_s, R_s, N_s, X, discrete)
        hint = ""
        if rel <= 100 * floor:
            hint = (
                f"; this is the round-off floor of evaluating the residual itself in these "
                f"coordinates (about {floor:.1g}: the terms cancel), so the problem is "
                "ill-conditioned as posed; pose it in better-conditioned state coordinates"
            )
        raise RiccatiError(
            f"the Riccati solution's relative residual is {rel:.3g} after {steps} Newton "
            f"step(s) (first solve by {method}: {rel0:.3g}); the tolerance is {tol:.3g}" + hint
        )
    # --- map back: X = c T^-1 X_s T^-1, K = S K_s T^-1
    Xo = c * X / T[:, None] / T[None, :]
    Xo = 0.5 * (Xo + Xo.T)
    Ko = S[:, None] * K_s / T[None, :]
    rel_o = resf(A, B, Q, R, N, Xo)[1]
    return RiccatiSolution(
        X=Xo,
        K=Ko,
        poles=poles,
        residual=rel,
        residual_original=rel_o,
        residual_initial=rel0,
        newton_steps=steps,
        stability_margin=margin,
        discrete=discrete,
        T=T,
        S=S,
        cost_scale=c,
        method=method,
    )


def dare(
    A: Any, B: Any, Q: Any, R: Any, N: Any | None = None, *, tol: float = 1e-10, dual: bool = False
) -> RiccatiSolution:
    """Checked stabilizing solution of the discrete algebraic Riccati equation.

    ``A'XA - X - (A'XB + N)(R + B'XB)^-1 (B'XA + N') + Q = 0``, with
    ``K = (R + B'XB)^-1 (B'XA + N')`` making ``A - B K`` Schur stable.

    Raises
    ------
    InputError / DimensionError
        Wrong shapes, non-finite entries, ``Q`` not symmetric PSD, ``R`` not
        symmetric PD, ``[[Q, N], [N', R]]`` not PSD.
    RiccatiError
        ``(A, B)`` not stabilizable (PBH on the modes ``|lambda| >= 1``), a mode
        on the unit circle unobservable from ``Q``, a non-stabilizing
        solution, or a relative residual above ``tol`` after refinement.

    ``dual=True`` only changes the wording of the errors for the filter
    (Kalman) use, ``dare(A', C', G Q G', R)``: "(A, C) is not detectable".
    """
    return _solve(A, B, Q, R, N, discrete=True, tol=tol, dual=dual)


def care(
    A: Any, B: Any, Q: Any, R: Any, N: Any | None = None, *, tol: float = 1e-10, dual: bool = False
) -> RiccatiSolution:
    """Checked stabilizing solution of the continuous algebraic Riccati equation.

    ``A'X + XA - (XB + N) R^-1 (B'X + N') + Q = 0``, with
    ``K = R^-1 (B'X + N')`` making ``A - B K`` Hurwitz. Raises as :func:`dare`
    (stabilizability is checked on the modes with ``Re(lambda) >= 0``).
    """
    return _solve(A, B, Q, R, N, discrete=False, tol=tol, dual=dual)


def _to_lqr(sol: RiccatiSolution, **extra) -> LQRResult:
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
        **extra,
    )


def lqr(A: Any, B: Any, Q: Any, R: Any, N: Any | None = None, *, tol: float = 1e-10) -> LQRResult:
    """Continuous LQR: minimise ``int x'Qx + u'Ru + 2 x'Nu dt`` with ``u = -K x``.

    As MATLAB's ``lqr`` (used in Section 3.4 / listing B.1 with ``Q = C'C``,
    ``R = rho I``, ``rho -> 0`` for recovery, Lemma 3.1),
    but with the Riccati solution checked (relative residual, stability) and
    refined; see :func:`care` for the errors.
    """
    return _to_lqr(care(A, B, Q, R, N, tol=tol))


def dlqr(A: Any, B: Any, Q: Any, R: Any, N: Any | None = None, *, tol: float = 1e-10) -> LQRResult:
    """Discrete LQR: minimise ``sum x'Qx + u'Ru + 2 x'Nu`` with ``u(k) = -K x(k)``.

    As MATLAB's ``dlqr`` (Chapter 5 uses ``Q = rho C'C``, ``R = 1``, the
    weighting of eq. (4.3)), checked and refined; see :func:`dare` for the errors.
    """
    return _to_lqr(dare(A, B, Q, R, N, tol=tol))


def lqrd(
    A: Any, B: Any, Q: Any, R: Any, ts: float, N: Any | None = None, *, tol: float = 1e-10
) -> LQRResult:
    """Discrete LQR gain for a continuous cost (MATLAB ``lqrd`` semantics).

    With ``u`` held constant over each sample of length ``ts``, the continuous
    cost ``int x'Qx + u'Ru + 2x'Nu dt`` equals ``sum [x;u]' W [x;u]`` with::

        W = [[Qd, Nd], [Nd', Rd]] = int_0^ts e^{F' s} [[Q, N], [N', R]] e^{F s} ds,
        F = [[A, B], [0, 0]]

    computed by Van Loan's block exponential (:func:`dvsc.lti.van_loan`);
    then ``dlqr(Ad, Bd, Qd, Rd, Nd)`` with ``(Ad, Bd) = c2d(A, B, ts)``.
    Returns the discrete gain and keeps ``Ad, Bd, Qd, Rd, Nd`` in the result.
    """
    from .discretize import c2d, van_loan

    A, B, Q, R, N = _check(A, B, Q, R, N)
    ts = as_positive(ts, "ts")
    n, m = B.shape
    F = np.zeros((n + m, n + m))
    F[:n, :n] = A
    F[:n, n:] = B
    W = np.block([[Q, N], [N.T, R]])
    W = 0.5 * (W + W.T)
    Wd = van_loan(F.T, None, W, ts)
    Qd, Nd, Rd = Wd[:n, :n], Wd[:n, n:], Wd[n:, n:]
    Ad, Bd = c2d(A, B, ts)
    sol = dare(Ad, Bd, Qd, Rd, Nd, tol=tol)
    return _to_lqr(sol, Ad=Ad, Bd=Bd, Qd=Qd, Rd=Rd, Nd=Nd)
