"""The weight ``Q`` nearest ``Qd`` that puts ``m`` preset real eigenvalues in a multi-input LQR (issue 17).

The eigenvalue constraints
==========================
For ``(A, B)`` with ``m`` inputs and the LQR ``u = -F x`` of ``(Q, R)`` the
return-difference equality is (Section 2.4.2 for ``m = 1``)::

    (I + F Phi(1/z))' (R + B'PB) (I + F Phi(z)) = R + Phi(1/z)' Q Phi(z),   Phi(z) = (zI - A)^-1 B,

and ``det(zI - A + BF) = det(zI - A) det(I + F Phi(z))``. A real ``alpha``
(``0 < |alpha| < 1``, neither ``alpha`` nor ``1/alpha`` an eigenvalue of ``A``)
is a closed-loop eigenvalue with right eigenvector ``x = Phi(alpha) u`` exactly
when ``(I + F Phi(alpha)) u = 0`` (``u = -F x`` is the input direction of the
mode). Multiplying the equality by ``u`` shows ``M(alpha) u = 0`` with
``M(z) = R + Phi(1/z)' Q Phi(z)``; conversely ``M(alpha) u = 0`` makes the left
side singular, and since the stable closed loop cannot have ``1/alpha``,
``det(I + F Phi(alpha)) = 0``. So for a chosen direction ``u_i``::

    alpha_i is an eigenvalue of A - B F (with input direction u_i)
        <=>   Phi(1/alpha_i)' Q Phi(alpha_i) u_i = -R u_i                      (eq. 2.50 generalised)

which is ``m`` linear equations in ``Q`` per preset eigenvalue:
``<sym(v_i w_ij'), Q> = -(R u_i)_j`` with ``v_i = Phi(alpha_i) u_i`` and
``w_ij`` the ``j``-th column of ``Phi(1/alpha_i)``; ``m`` eigenvalues give ``m``
such (vector) constraints, ``m^2`` scalar ones. For ``m = 1`` (``u = 1``) it is
the single constraint ``R + Phi(1/alpha)' Q Phi(alpha) = 0`` of
:mod:`dvsc.design.weight`, and this module hands that case to it (same
numbers). A repeated ``alpha`` with ``k`` independent directions makes ``alpha``
an eigenvalue of geometric multiplicity ``k``.

Directions
----------
``directions="auto"`` takes, for each distinct ``alpha``, the right singular
vectors of ``R^-1/2 M_d(alpha) R^-T/2`` (``M_d`` with ``Qd``) for the smallest
singular values: the input directions in which ``Qd``'s own LQR is nearest to
having ``alpha``, so the correction ``Q - Qd`` is small. An explicit ``m x m``
matrix of directions (columns, one per ``alpha``) may be given.

Metric
------
As in the single-input case, "nearest" is measured in the coordinates ``z`` of
the input sequence that reaches ``x``: ``x = L z`` with ``L L' = Ctrb Ctrb'``,
``Ctrb = [B~, A B~, ..., A^(N-1) B~]``, ``B~ = B R^-1/2`` (``N = n`` steps by
default, ``horizon=``), ``L`` its Cholesky factor. Under ``x = S x'`` the
factor becomes ``S^-1 L U`` with ``U`` orthogonal, so ``||L'(Q - Qd)L||_F`` and
the design do not depend on the state coordinates (units included); with
``B~`` the input scaling drops out too. For ``m = 1`` this is the
reachability metric of :mod:`dvsc.design.weight`. ``metric="given"`` is the
Frobenius distance in the given coordinates.

The convex problem and its dual
-------------------------------
``min ||X - Xd||_F  s.t.  <W_k, X> = c_k (k = 1..m^2),  X >= 0`` (or ``X``
symmetric for ``method="least_squares"``: closed form through the Gram matrix
of the ``W_k``). With ``X(lam) = Proj_PSD(Xd - sum lam_k W_k)`` the dual
``h(lam) = ||X(lam)||^2 / 2 + lam'c`` is convex and continuously
differentiable, ``grad h = -(<W_k, X(lam)> - c_k) = -r``; its generalized
Hessian is ``J_kl = <Wt_k, Omega o Wt_l>`` (``Wt = V'W V`` in the eigenbasis of
``Xd - sum lam W``, ``Omega`` the Loewner divided differences of ``max(., 0)``,
as in :mod:`dvsc.design.engine`). The root of ``r`` is found by a
semismooth Newton iteration ``lam <- lam + t (J + mu I)^-1 r`` with an Armijo
line search on ``h`` (global convergence for a convex ``C^1`` function with a
Lipschitz gradient); a multiplier that runs away means no ``Q >= 0`` exists
(:class:`InfeasibleError`). A final exact step inside the active face of the
PSD cone restores every constraint to rounding in the scaled plant
coordinates, where it is evaluated accurately.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from .._result import Result
from .._tol import TINY
from .._validate import as_matrix, as_vector, check_AB
from ..errors import DesignError, DimensionError, InfeasibleError, InputError
from ..lti import state_scaling
from . import engine
from .multi_engine import dual_newton, face_polish, residual
from ._inputs import check_alpha, choice, positive_int, weight_matrix
from ._interop import system_args
from .weight import METHODS, METRICS, nearest_weight

__all__ = ["MultiWeightSolution", "multi_nearest_weight", "input_weight", "from_single", "DUAL_MAXITER",
           "CONSTRAINT_RESIDUAL_MAX"]

#: dual Newton steps allowed (5-15 are typical; the line search rarely halves more than a few times)
DUAL_MAXITER = 200
#: largest accepted relative constraint residual after the solve: the polish lands at ~1e-16, so a larger
#: one means the constraint set itself is inconsistent (more equations than a symmetric Q can meet)
CONSTRAINT_RESIDUAL_MAX = 1e-9
#: ``directions="optimal"``: Nelder-Mead stops at this change of the (normalised) directions, or after
#: this many evaluations per parameter (each evaluation is one convex solve)
_DIRECTION_XTOL = 1e-6
_DIRECTION_EVALS = 60
#: directions of one repeated ``alpha`` must be independent: reciprocal condition above this
_DIRECTION_RCOND = 1e-10


@dataclass(frozen=True, repr=False)
class MultiWeightSolution(Result):
    """The ``Q`` nearest ``Qd`` with the ``alpha_i`` closed-loop eigenvalues (before the Riccati solve).

    Attributes
    ----------
    Q, Qd : (n, n) ndarray
    R : (m, m) ndarray
    alphas : (m,) ndarray
    directions : (m, m) ndarray
        Column ``i`` is the input direction ``u_i`` of the mode at ``alpha_i``.
    method, metric : str
    multipliers : ndarray
        Dual variables of the ``m^2`` scalar constraints (normalised problem).
    distance : float
        ``||L'(Q - Qd)L||_F``.
    relative_distance : float or None
        ``distance / ||L' Qd L||_F`` (None when ``Qd`` is zero in the metric).
    constraint_residual : float
        Largest ``|(R u + Phi(1/alpha)' Q Phi(alpha) u)_j| / (|R u|_j + |w_j|'|Q||v|)`` (scaled coordinates).
    iterations : int
        Dual Newton steps (0 for least squares).
    metric_condition : float
        2-norm condition number of the metric basis ``L`` (scaled coordinates).
    horizon : int
        Steps of the reachability metric.
    min_eig : float
        Smallest over largest eigenvalue of ``L' Q L`` (metric coordinates, where the constrained method
        makes ``Q >= 0``; rounding-level negatives of the order ``n eps`` are expected after the polish).
    single : object or None
        For ``m = 1``: the :class:`dvsc.design.WeightSolution` this wraps (not in ``to_dict``).

    Examples
    --------
    >>> w = multi_nearest_weight(np.diag([0.5, 0.2]), np.eye(2), np.eye(2), [0.3, 0.1])
    >>> w.Q.shape, w.constraint_residual < 1e-12
    ((2, 2), True)
    """

    Q: np.ndarray
    Qd: np.ndarray
    R: np.ndarray
    alphas: np.ndarray
    directions: np.ndarray
    method: str
    metric: str
    multipliers: np.ndarray
    distance: float
    relative_distance: float | None
    constraint_residual: float
    iterations: int
    metric_condition: float
    horizon: int
    min_eig: float = 0.0
    single: Any = field(default=None, repr=False, metadata={"json": False})


def from_single(ws: Any) -> MultiWeightSolution:
    """A single-input :class:`dvsc.design.WeightSolution` as a :class:`MultiWeightSolution` (``m = 1``).

    Parameters
    ----------
    ws : WeightSolution

    Returns
    -------
    MultiWeightSolution
        The same numbers; ``single`` holds ``ws``.

    Raises
    ------
    AttributeError
        ``ws`` is not a weight solution.

    Examples
    --------
    >>> from dvsc.design import nearest_weight
    >>> from_single(nearest_weight([[0.5]], [[1.0]], [[1.0]], 0.3)).directions.tolist()
    [[1.0]]
    """
    return MultiWeightSolution(
        Q=ws.Q, Qd=ws.Qd, R=np.array([[ws.R]]), alphas=np.array([ws.alpha]), directions=np.ones((1, 1)),
        method=ws.method, metric=ws.metric, multipliers=np.array([ws.multiplier]), distance=ws.distance,
        relative_distance=ws.relative_distance, constraint_residual=ws.constraint_residual, iterations=ws.iterations,
        metric_condition=ws.metric_condition, horizon=int(ws.Q.shape[0]), single=ws)


def input_weight(R: Any, m: int) -> np.ndarray:
    """The input weight as an ``m x m`` symmetric positive definite matrix (scalar: ``R I``; 1-D: diagonal).

    Parameters
    ----------
    R : None, float, (m,) or (m, m) array_like
        None means the identity.
    m : int

    Returns
    -------
    (m, m) ndarray

    Raises
    ------
    InputError, DimensionError
        Not positive definite, not symmetric, the wrong size.

    Examples
    --------
    >>> input_weight([1.0, 4.0], 2).tolist()
    [[1.0, 0.0], [0.0, 4.0]]
    """
    if R is None:
        return np.eye(m)
    if np.ndim(R) == 0:
        Rm = np.eye(m) * as_vector(R, "R")[0]
    elif np.ndim(R) == 1:
        Rm = np.diag(as_vector(R, "R", size=m))
    else:
        Rm = weight_matrix(R, m, "R")
    try:
        np.linalg.cholesky(Rm)
    except np.linalg.LinAlgError:
        raise InputError(f"R must be positive definite (one weight > 0 per actuator); got eigenvalues "
                         f"{np.array2string(np.linalg.eigvalsh(Rm), precision=4)}") from None
    return Rm


def _alphas(alphas: Any, m: int) -> np.ndarray:
    a = np.full(m, float(as_vector(alphas, "alphas")[0])) if np.ndim(alphas) == 0 else as_vector(alphas, "alphas")
    if a.size != m:
        raise DimensionError(f"alphas must have one entry per input (m = {m}); got {a.size}")
    for v in a:
        check_alpha(v)
    return a


class _Plant:
    """``(A, B, R)`` in scaled coordinates ``x = T x_s`` with the metric basis ``x_s = L_s z``."""

    def __init__(self, A: np.ndarray, B: np.ndarray, R: np.ndarray, metric: str, horizon: int) -> None:
        n, m = B.shape
        self.n, self.m = n, m
        self.T = T = state_scaling(A, B)
        self.TT = np.multiply.outer(T, T)
        self.A_s = A * np.multiply.outer(1.0 / T, T)
        self.B_s = B / T[:, None]
        self.norm1 = float(abs(self.A_s).sum(0).max())
        self.Lr = np.linalg.cholesky(R)
        if metric == "reachability":
            Bt = np.linalg.solve(self.Lr, self.B_s.T).T  # B_s R^-T/2
            blocks, blk = [], Bt
            for _ in range(horizon):
                blocks.append(blk)
                blk = self.A_s @ blk
            K = np.hstack(blocks)
            sv = np.linalg.svd(K, compute_uv=False)
            self.cond = float(sv[0] / sv[-1]) if sv[-1] > 0 else math.inf
            if not self.cond < engine.METRIC_COND_MAX:
                raise DesignError(
                    f"(A, B) is not (numerically) controllable in {horizon} steps: the reachability matrix has "
                    f"condition number {self.cond:.2e} in scaled coordinates, so the reachability metric is "
                    f"undefined; use metric='given', a longer horizon, or remove the uncontrollable modes")
            W = K @ K.T
            self.L_s = np.linalg.cholesky(0.5 * (W + W.T))
        else:
            self.L_s = np.diag(1.0 / T)
            self.cond = float(T.max() / T.min())
        self.L_inv = np.linalg.inv(self.L_s)

    def phi(self, z: float, name: str) -> np.ndarray:
        """``(z I - A_s)^-1 B_s``, refusing a (numerically) singular ``z I - A_s``."""
        M = z * np.eye(self.n) - self.A_s
        rc = 1.0 / np.linalg.cond(M, 1)
        if not rc > engine.SINGULAR_RCOND:
            raise InputError(
                f"{name} = {z:.12g} is (numerically) an eigenvalue of A (zI - A has reciprocal condition {rc:.2e} "
                f"in scaled coordinates); Phi(z) = (zI - A)^-1 B is not defined there, so the preset-eigenvalue "
                f"LQR design does not apply: choose another alpha")
        return np.linalg.solve(M, self.B_s)


def _directions(plant: _Plant, Qd_s: np.ndarray, R: np.ndarray, alphas: np.ndarray,
                phis: list[tuple[np.ndarray, np.ndarray]], given: Any) -> np.ndarray:
    m = plant.m
    if not (isinstance(given, str) and given == "auto"):
        if isinstance(given, str):
            raise InputError(f"directions must be 'auto', 'optimal' or an m x m matrix (columns u_i); got {given!r}")
        U = as_matrix(given, "directions", shape=(m, m))
    else:
        U = np.zeros((m, m))
        Lr = plant.Lr
        done: set[int] = set()
        for i, a in enumerate(alphas):
            if i in done:
                continue
            grp = [j for j in range(m) if alphas[j] == a]
            done.update(grp)
            V, W = phis[i]
            Md = R + W.T @ Qd_s @ V
            Mt = np.linalg.solve(Lr, np.linalg.solve(Lr, Md.T).T)  # Lr^-1 Md Lr^-T
            _, _, vh = np.linalg.svd(Mt)
            Ut = np.linalg.solve(Lr.T, vh[::-1][:len(grp)].T)  # smallest singular values first
            for k, j in enumerate(grp):
                U[:, j] = Ut[:, k] / np.linalg.norm(Ut[:, k])
    for a in np.unique(alphas):
        cols = U[:, alphas == a]
        sv = np.linalg.svd(cols, compute_uv=False)
        if not sv[-1] > _DIRECTION_RCOND * max(sv[0], TINY):
            raise InputError(f"the directions of alpha = {a:g} (repeated {cols.shape[1]} times) must be independent; "
                             f"their singular values are {np.array2string(sv, precision=3)}")
    return U


def _constraints(plant: _Plant, R: np.ndarray, U: np.ndarray, phis: list) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Constraint vectors in scaled coordinates: ``(V, W, c)`` with ``w_k' Q_s v_k = c_k``, shape ``(n, m^2)``."""
    m = plant.m
    vs, ws, cs = [], [], []
    for i in range(m):
        Vi, Wi = phis[i]
        v = Vi @ U[:, i]
        Ru = R @ U[:, i]
        for j in range(m):
            vs.append(v)
            ws.append(Wi[:, j])
            cs.append(-Ru[j])
    return np.array(vs).T, np.array(ws).T, np.array(cs)


@system_args("A", "B")
def multi_nearest_weight(A: Any, B: Any, Qd: Any, alphas: Any, *, R: Any = None, directions: Any = "auto",
                         method: str = "constrained", metric: str = "reachability", horizon: int | None = None,
                         maxiter: int = DUAL_MAXITER) -> MultiWeightSolution:
    """Weight ``Q`` nearest ``Qd`` such that the LQR ``(A, B, Q, R)`` has every ``alpha_i`` as an eigenvalue.

    Solves ``Phi(1/alpha_i)' Q Phi(alpha_i) u_i = -R u_i`` for every ``i``
    (module docstring) for the PSD (``constrained``) or symmetric
    (``least_squares``) ``Q`` nearest ``Qd`` in the metric ``metric``. With one
    input it is :func:`dvsc.design.nearest_weight` (same numbers).

    Parameters
    ----------
    A : (n, n) array_like or control.StateSpace
        Discrete plant (a discrete system stands for ``A, B``).
    B : (n, m) array_like
    Qd : (n, n) array_like
        Desired state weight (symmetric), e.g. ``rho C'C``.
    alphas : float or (m,) array_like
        One preset real eigenvalue per input, ``0 < |alpha_i| < 1`` (a scalar is repeated).
    R : None, float, (m,) or (m, m) array_like
        Input weight (per actuator: 1-D); identity by default.
    directions : "auto", "optimal" or (m, m) array_like
        Input directions ``u_i`` (columns), module docstring; ``"optimal"``
        minimises the distance over them too (Nelder-Mead from ``"auto"``), so
        that only the ``m`` eigenvalue conditions constrain ``Q``.
    method : {"constrained", "least_squares"}
    metric : {"reachability", "given"}
    horizon : int, optional
        Steps of the reachability metric (default ``n``).
    maxiter : int
        Dual Newton steps allowed.

    Returns
    -------
    MultiWeightSolution

    Raises
    ------
    InputError, DimensionError
        Bad shapes or values; an ``alpha`` (or its inverse) an eigenvalue of
        ``A``; dependent directions of a repeated ``alpha``; bad option strings.
    InfeasibleError
        No ``Q`` (``>= 0`` for ``constrained``) meets the constraints with these directions.
    DesignError
        ``(A, B)`` not numerically controllable with the reachability metric.

    Examples
    --------
    >>> w = multi_nearest_weight(np.diag([0.5, 0.2]), np.eye(2), np.eye(2), [0.3, 0.1], R=[1.0, 2.0])
    >>> w.constraint_residual < 1e-12, w.directions.shape
    (True, (2, 2))
    """
    A, B = check_AB(A, B)
    n, m = B.shape
    Rm = input_weight(R, m)
    al = _alphas(alphas, m)
    Qd = weight_matrix(Qd, n)
    choice(method, "method", METHODS)
    choice(metric, "metric", METRICS)
    N = n if horizon is None else positive_int(horizon, "horizon")
    maxiter = positive_int(maxiter, "maxiter")
    if m == 1 and isinstance(directions, str) and directions in ("auto", "optimal") and horizon in (None, n):
        return from_single(nearest_weight(A, B, Qd, float(al[0]), R=float(Rm[0, 0]), method=method, metric=metric))
    plant = _Plant(A, B, Rm, metric, N)
    phis = [(plant.phi(a, "alpha"), plant.phi(1.0 / a, "1/alpha")) for a in al]
    Qd_s = Qd * plant.TT
    Xd = plant.L_s.T @ Qd_s @ plant.L_s
    Xd = 0.5 * (Xd + Xd.T)
    optimal = isinstance(directions, str) and directions == "optimal"
    U = _directions(plant, Qd_s, Rm, al, phis, "auto" if optimal else directions)
    sol = _solve_fixed(plant, Xd, Rm, U, phis, method, maxiter)
    if optimal:
        U, sol = _optimal_directions(plant, Xd, Rm, al, U, phis, method, maxiter, sol)
    if isinstance(sol, Exception):
        raise sol
    Q_s, lam, its, resid = sol
    Q = Q_s / plant.TT
    D = plant.L_s.T @ (Q_s - Qd_s) @ plant.L_s
    dist, nxd = float(np.linalg.norm(D)), float(np.linalg.norm(Xd))
    ex = np.linalg.eigvalsh(plant.L_s.T @ Q_s @ plant.L_s)
    emin = float(ex[0] / max(abs(ex[-1]), abs(ex[0]), TINY))
    return MultiWeightSolution(
        Q=0.5 * (Q + Q.T), Qd=Qd, R=Rm, alphas=al, directions=U, method=method, metric=metric, multipliers=lam,
        distance=dist, relative_distance=dist / nxd if nxd > 0 else None, constraint_residual=resid,
        iterations=its, metric_condition=plant.cond, horizon=N, min_eig=emin)


def _solve_fixed(plant: _Plant, Xd: np.ndarray, Rm: np.ndarray, U: np.ndarray, phis: list, method: str,
                 maxiter: int) -> tuple | InfeasibleError:
    """The convex problem for fixed directions: ``(Q_s, multipliers, iterations, residual)``, or the error."""
    v, w, c = _constraints(plant, Rm, U, phis)
    Li = plant.L_inv
    a_z, b_z = Li @ v, Li @ w
    wn = np.sqrt(0.5 * (np.einsum("ik,ik->k", a_z, a_z) * np.einsum("ik,ik->k", b_z, b_z)
                        + np.einsum("ik,ik->k", a_z, b_z) ** 2))
    if not np.all(wn > 0):
        raise InputError("a constraint vanishes (Phi(alpha) u = 0): check B and the directions")
    a_h, b_h, c_h = a_z / np.sqrt(wn), b_z / np.sqrt(wn), c / wn
    s = max(float(np.linalg.norm(Xd)), float(np.abs(c_h).max()), TINY)
    Xh, ch = Xd / s, c_h / s
    Wk = 0.5 * (np.einsum("ik,jk->kij", a_h, b_h) + np.einsum("ik,jk->kij", b_h, a_h))
    Gram = np.einsum("kij,lij->kl", Wk, Wk)
    lam0 = np.linalg.lstsq(Gram, np.einsum("kij,ij->k", Wk, Xh) - ch, rcond=None)[0]
    try:
        if method == "least_squares":
            X = Xh - np.einsum("k,kij->ij", lam0, Wk)
            d, V = np.linalg.eigh(0.5 * (X + X.T))
            keep = np.abs(d) > 0
            Q_s = face_polish(plant, V[:, keep], np.diag(d[keep] * s), v, w, c, psd=False)
            lam, its = lam0, 0
        else:
            lam, d, V, _, its = dual_newton(Xh, a_h, b_h, ch, lam0, maxiter)
            P = d > 0
            Q_s = face_polish(plant, V[:, P], np.diag(d[P] * s), v, w, c, psd=True)
    except InfeasibleError as exc:
        return exc
    resid = residual(Q_s, v, w, c)
    if not resid <= CONSTRAINT_RESIDUAL_MAX:
        kind = "positive semidefinite" if method == "constrained" else "symmetric"
        if its >= maxiter:
            return InfeasibleError(
                f"the dual iteration for the {kind} Q did not converge in {maxiter} steps (relative constraint "
                f"residual {resid:.2e}): the {v.shape[1]} eigenvalue constraints are infeasible or nearly so with "
                f"these input directions; try directions='optimal', other alphas, or another Qd")
        return InfeasibleError(
            f"no {kind} Q meets the {v.shape[1]} eigenvalue constraints with these input directions (relative "
            f"residual {resid:.2e} after the solve; a symmetric n x n Q has {plant.n * (plant.n + 1) // 2} entries): "
            f"try directions='optimal', other alphas, or another Qd")
    return Q_s, lam, its, resid


def _optimal_directions(plant: _Plant, Xd: np.ndarray, Rm: np.ndarray, al: np.ndarray, U0: np.ndarray, phis: list,
                        method: str, maxiter: int, sol0: Any) -> tuple[np.ndarray, Any]:
    """Directions minimising the distance (Nelder-Mead over the columns, normalised inside)."""
    # scipy.optimize costs ~0.1 s to import (measured by H3); only directions="optimal" needs it
    from scipy.optimize import minimize

    m = plant.m
    L_s = plant.L_s
    best: dict[str, Any] = {"f": math.inf, "U": U0, "sol": sol0}

    def f(p: np.ndarray) -> float:
        U = p.reshape(m, m)
        U = U / np.maximum(np.linalg.norm(U, axis=0), TINY)
        for a in np.unique(al):
            sv = np.linalg.svd(U[:, al == a], compute_uv=False)
            if not sv[-1] > _DIRECTION_RCOND * max(sv[0], TINY):
                return math.inf
        sol = _solve_fixed(plant, Xd, Rm, U, phis, method, maxiter)
        if isinstance(sol, Exception):
            return math.inf
        D = L_s.T @ sol[0] @ L_s - Xd
        val = float(np.linalg.norm(D))
        if val < best["f"]:
            best.update(f=val, U=U, sol=sol)
        return val

    f(U0.ravel())
    minimize(f, U0.ravel(), method="Nelder-Mead",
             options={"xatol": _DIRECTION_XTOL, "fatol": 0.0, "maxfev": _DIRECTION_EVALS * m * m})
    return best["U"], best["sol"]
