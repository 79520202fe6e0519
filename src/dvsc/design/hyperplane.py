"""Sliding hyperplane design: pole placement (Section 2.5) and LQR with a preset real eigenvalue (Section 2.4).

LQR hyperplane with a preset real eigenvalue (Tang)
===================================================

For single-input ``(A, B)``, the discrete LQR ``u = -F x`` with weights
``Q, R`` satisfies the return-difference equality

    (R + B'PB) (1 + F Phi(1/z)) (1 + F Phi(z)) = R + Phi(1/z)' Q Phi(z),
    Phi(z) = (zI - A)^-1 B,

and ``det(zI - A + BF) = det(zI - A) (1 + F Phi(z))``. For a real
``alpha`` with ``0 < |alpha| < 1`` and neither ``alpha`` nor ``1/alpha`` an
eigenvalue of ``A``, the right side vanishes at ``z = alpha`` exactly when
``alpha`` or ``1/alpha`` is a zero of ``1 + F Phi``; the closed loop is
stable, so ``1/alpha`` is not, and therefore

    alpha is an eigenvalue of A - B F   <=>   R + Phi(1/alpha)' Q Phi(alpha) = 0     (eq. 2.50 at z = alpha)

which, with ``v = Phi(alpha)``, ``w = Phi(1/alpha)`` and
``W = (v w' + w v') / 2``, is the single linear equation ``<W, Q> = -R``
(``<X, Y> = trace(X'Y)``). The design takes the ``Q`` nearest ``Qd`` on that
hyperplane (``method="least_squares"``, closed form) or on its intersection
with the PSD cone (``method="constrained"``), then ``F`` from the checked
``dlqr`` and ``G`` the left eigenvector of ``A - B F`` at ``alpha``
(``G B > 0``, unit 2-norm). Inside the boundary layer the DVSC law (2.33) is
then exactly this LQR: ``F = G (A - alpha I) / (G B)`` (eq. 4.2).

In which coordinates "nearest" is measured
-----------------------------------------
A Frobenius distance between two quadratic forms depends on the state
coordinates; it is invariant under orthogonal changes only. On the thesis
plant the raw coordinates (position, velocity, acceleration, jerk in inches
and seconds) make ``W``'s entries span 30 orders of magnitude: the raw
Frobenius-nearest ``Q`` just retunes the jerk weight by ~1e-18, a change
that ``eigh`` of a matrix of norm 1e14 cannot even resolve, and the answer
changes if the units change. Diagonal (power-of-two) state scaling fixes
the numbers but not the definition: the scaling is computed from ``(A, B)``
and does not rotate with the state, so a design measured in scaled
coordinates would change under an orthogonal change of coordinates.

``metric="reachability"`` (the default) measures the distance in the
coordinates ``z`` of the n-step input sequence that reaches ``x`` from rest,
``x = Ctrb z`` with ``Ctrb = [B, AB, ..., A^{n-1}B]``::

    dist(Q, Qd) = || Ctrb' (Q - Qd) Ctrb ||_F ,   (Ctrb' Q Ctrb)_ij = (A^i B)' Q (A^j B).

Every entry of ``Ctrb' Q Ctrb`` has the same unit (cost per input squared,
the unit of ``R``), so this Frobenius norm is dimensionally consistent, and
since ``Ctrb -> S^-1 Ctrb`` under any change of state coordinates
``x = S x'`` (while ``Q -> S' Q S`` and ``W -> S^-1 W S^-T``), the whole
problem in ``z`` is *identical* in every state coordinate system: the design
is invariant under every similarity (orthogonal or not, units included) and
under scaling of the input, so the exact power-of-two scaling used for the
numerics cannot change the answer. It needs ``(A, B)`` controllable (a
numerically singular ``Ctrb`` raises :class:`DesignError`).

``metric="given"`` is the plain Frobenius distance in the coordinates the
data are given in (Tang's formulation; orthogonally invariant). Use it only
for well-scaled data: it is numerically meaningless on the thesis plant.

The constrained problem and its dual
------------------------------------
In the metric coordinates the problem is
``min ||X - Xd||_F  s.t.  X >= 0, <W, X> = c`` (``c = -R``). With
``X(lam) = Proj_PSD(Xd - lam W)`` (eigendecomposition, negative
eigenvalues set to zero) the dual function is concave with derivative
``r(lam) = <W, X(lam)> - c`` (Danskin). Because the projection onto a
closed convex set is firmly non-expansive,
``<P(U) - P(V), U - V> >= ||P(U) - P(V)||^2``; with ``U - V = (lam2 - lam1) W``
this gives ``(lam2 - lam1)(r(lam1) - r(lam2)) >= ||X(lam1) - X(lam2)||^2 >= 0``:
``r`` is non-increasing and ``||W||^2``-Lipschitz, and wherever ``r`` is flat
``X(lam)`` does not move (so the primal solution is unique). The root of
``r`` is found by a safeguarded (semismooth) Newton iteration inside a
bracket, with bisection fallback; ``r'`` comes from the derivative of the
eigenvalue projection (Loewner divided differences). Feasibility: some
``X >= 0`` has ``<W, X> = c < 0`` iff ``W`` has a negative eigenvalue
(``W = sym(v w')`` has eigenvalues ``(v'w +- |v||w|)/2``, so only when
``Phi(1/alpha)`` is a positive multiple of ``Phi(alpha)`` is the problem
infeasible; the inertia of ``W``, hence feasibility, is coordinate free);
then Slater's condition holds and the dual root exists.

After the root is found, one exact step along the constraint normal inside
the active face of the PSD cone (``least_squares``: along ``W``) restores
``R + w'Qv = 0`` to rounding *in the plant's scaled coordinates*, where it
is evaluated accurately (the metric coordinates have condition number
``cond(Ctrb)``, about 1e4 on the thesis plant).

Engines: ``engine="numpy"`` (default) and ``engine="numba"`` run the same
algorithm; the compiled one (one fused kernel, compiled on first use and
cached on disk) is ~5x faster and is what ``benchmarks/bench_hyperplane.py``
times against cvxpy.
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass
from typing import Any, Literal

import numpy as np

from .._json import jsonable as _jsonable

from .._validate import as_matrix, as_positive, as_scalar, check_AB
from ..errors import DesignError, DimensionError, InfeasibleError, InputError
from .control_law import equivalent_feedback, sliding_matrix

__all__ = [
    "PlacementHyperplane",
    "placement_hyperplane",
    "TangConstraint",
    "tang_constraint",
    "HyperplaneProjection",
    "project_psd",
    "nearest_psd_on_hyperplane",
    "nearest_symmetric_on_hyperplane",
    "WeightSolution",
    "nearest_weight",
    "WeightProblem",
    "weight_problem",
    "HyperplaneDesign",
    "lqr_hyperplane",
    "QLTRDesign",
    "qltr_hyperplanes",
]

Method = Literal["least_squares", "constrained"]
Metric = Literal["reachability", "given"]
Engine = Literal["numpy", "numba"]
_EPS = np.finfo(float).eps


# --------------------------------------------------------------------------
# small helpers
# --------------------------------------------------------------------------


class _Result:
    def to_dict(self) -> dict[str, Any]:
        return {f.name: _jsonable(getattr(self, f.name)) for f in dataclasses.fields(self)}  # type: ignore[arg-type]


def _scaling(A: np.ndarray, B: np.ndarray) -> np.ndarray:
    """Exact power-of-two state scaling ``x = T x_s`` balancing ``[[A, B], [0, 0]]``.

    The same construction as :func:`dvsc.lti.state_scaling` (LAPACK ``gebal``
    without permutation, centred at 1), called directly because it runs in
    every design; any exact scaling would do, since the designs here do not
    depend on the state coordinates (module docstring).
    """
    from scipy.linalg.lapack import dgebal

    n = A.shape[0]
    M = np.zeros((n + 1, n + 1))
    M[:n, :n] = A
    M[:n, n] = B[:, 0]
    _, _, _, d, info = dgebal(M, permute=0, scale=1)
    T = np.asarray(d[:n], dtype=float)
    if info != 0 or not np.all(np.isfinite(T)) or np.any(T <= 0):  # pragma: no cover - LAPACK failure
        return np.ones(n)
    T = np.exp2(np.round(np.log2(T)))
    return T / np.exp2(np.round(np.mean(np.log2(T))))


def _fast_inputs(A: Any, B: Any, Qd: Any) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """``(A, B, Qd)`` as C-contiguous float arrays; the full checks only when the cheap ones fail."""
    if (
        type(A) is np.ndarray and type(B) is np.ndarray and type(Qd) is np.ndarray
        and A.dtype == np.float64 and B.dtype == np.float64 and Qd.dtype == np.float64
        and A.ndim == 2 and B.ndim == 2 and A.shape[0] == A.shape[1] == B.shape[0] == Qd.shape[0]
        and B.shape[1] == 1 and Qd.shape == A.shape
    ):
        return np.ascontiguousarray(A), B, np.ascontiguousarray(Qd)  # finiteness, symmetry: in the kernel
    A, B = _single_input(A, B)
    n = A.shape[0]
    Qd = as_matrix(Qd, "Qd", shape=(n, n))
    return np.ascontiguousarray(A), B, np.ascontiguousarray(Qd)


def _single_input(A: Any, B: Any) -> tuple[np.ndarray, np.ndarray]:
    A, B = check_AB(A, B)
    if B.shape[1] != 1:
        raise DimensionError(f"B must be a single column (single-input design); got {B.shape[1]} columns")
    if not np.any(B):
        raise InputError("B must not be zero")
    return A, B


def _eig_scaled(M: np.ndarray, T: np.ndarray) -> np.ndarray:
    return np.linalg.eigvals(M * (1.0 / T)[:, None] * T[None, :]).astype(complex)


def _pole_plot(ax, poles, marks: dict[str, complex], title: str):
    if ax is None:
        from ..report.plots import new_figure

        _, ax = new_figure(figsize=(4.8, 4.6))
    t = np.linspace(0, 2 * np.pi, 400)
    ax.plot(np.cos(t), np.sin(t), color="0.6", lw=0.8)
    p = np.asarray(poles, dtype=complex)
    ax.plot(p.real, p.imag, "x", color="#0000cc", ms=8, label="closed-loop poles")
    for k, z in marks.items():
        ax.plot([np.real(z)], [np.imag(z)], "o", mfc="none", color="#cc0000", ms=11, label=k)
    ax.set_aspect("equal")
    ax.set_xlabel("Re z")
    ax.set_ylabel("Im z")
    ax.set_title(title)
    ax.legend(loc="lower left", fontsize=8)
    ax.grid(True, alpha=0.3)
    return ax


# --------------------------------------------------------------------------
# Hyperplane by pole placement (Section 2.5, listing A.1)
# --------------------------------------------------------------------------


@dataclass(frozen=True)
class PlacementHyperplane(_Result):
    """Sliding hyperplane from pole placement (Section 2.5, listing A.1).

    Attributes
    ----------
    F : (1, n) ndarray
        Placement gain, ``eig(A - B F) = requested_poles`` (``u = -F x``).
    G : (n,) ndarray
        Left eigenvector of ``A - B F`` at ``lam`` (unit 2-norm, ``G B > 0``).
    lam : float
        The real pole chosen as ``alpha = 1 - K/phi``.
    A_eq : (n, n) ndarray
        Sliding dynamics ``A - B G (A - lam I)/(G B)`` (eq. 2.37).
    sliding_poles : (n,) complex ndarray
        ``eig(A_eq)`` (scaled coordinates), ordered to match ``requested_poles``;
        it contains ``lam`` itself and the ``n - 1`` poles of the motion on
        ``S = 0`` (:attr:`surface_poles`).
    requested_poles : (n,) complex ndarray
    max_pole_error : float
        ``max |sliding_poles - requested_poles| / max(|requested|, 1)``.
    surface_poles : (n - 1,) complex ndarray
        ``sliding_poles`` without ``lam``.
    placement_error : float
        H1's ``place`` achieved-pole error for ``F`` itself.
    """

    F: np.ndarray
    G: np.ndarray
    lam: float
    A_eq: np.ndarray
    sliding_poles: np.ndarray
    requested_poles: np.ndarray
    max_pole_error: float
    surface_poles: np.ndarray
    placement_error: float

    def plot(self, ax: Any = None):
        """Requested vs achieved poles of ``A_eq`` in the z-plane."""
        return _pole_plot(ax, self.sliding_poles, {"lambda": self.lam}, "sliding dynamics A_eq")


def placement_hyperplane(A: Any, B: Any, poles: Any, lam: float, *, tol: float = 1e-8) -> PlacementHyperplane:
    """Sliding hyperplane by pole placement (Section 2.5, listing A.1).

    ``F = place(A, B, poles)``; ``G`` = left eigenvector of ``A - B F`` at the
    real pole ``lam`` (``G B > 0``, unit norm, replacing listing A.1's
    ``null((A - B F - lam I)')'`` whose sign is arbitrary, ERRATA); and the
    sliding dynamics ``A_eq = A - B G (A - lam I) / (G B)`` (eq. 2.37), whose
    eigenvalues are reported against ``poles``.

    Parameters
    ----------
    A : (n, n) array_like
    B : (n, 1) array_like
    poles : (n,) array_like
        Closed-loop poles (real or conjugate pairs).
    lam : float
        One of the real ``poles``: the boundary-layer eigenvalue
        ``1 - K/phi`` (listing A.1 takes ``cpole(4)``).
    tol : float
        Accepted relative pole error of ``A_eq``.

    Raises
    ------
    InputError
        ``lam`` is not (to 1e-12 relative) one of the real requested poles.
    PlacementError
        From :func:`dvsc.lti.place`.
    DesignError
        ``eig(A_eq)`` misses the requested poles by more than ``tol``.
    """
    from ..lti import left_eigenvector, match_poles, place

    A, B = _single_input(A, B)
    lam = as_scalar(lam, "lam")
    req = np.asarray(poles, dtype=complex).ravel()
    real = req[np.abs(req.imag) <= 1e-14 * np.maximum(1.0, np.abs(req))]
    if real.size == 0 or np.min(np.abs(real.real - lam)) > 1e-12 * max(1.0, abs(lam)):
        raise InputError(
            f"lam must be one of the real requested poles (it becomes a closed-loop eigenvalue with "
            f"left eigenvector G); got lam = {lam:.12g}, real poles {np.array2string(real.real, precision=12)}"
        )
    pr = place(A, B, req)
    F = np.asarray(pr.F, dtype=float).reshape(1, -1)
    G = np.asarray(left_eigenvector(A - B @ F, lam, B=B[:, 0]), dtype=float).ravel()
    A_eq = sliding_matrix(A, B, G, lam)
    T = _scaling(A, B)
    ach, err = match_poles(req, _eig_scaled(A_eq, T))
    max_err = float(np.max(err))
    if not max_err <= tol:
        raise DesignError(
            f"eig(A_eq) misses the requested poles: max relative error {max_err:.3g} > tol = {tol:g}"
        )
    i = int(np.argmin(np.abs(ach - lam)))
    return PlacementHyperplane(
        F=F,
        G=G,
        lam=lam,
        A_eq=A_eq,
        sliding_poles=ach,
        requested_poles=req,
        max_pole_error=max_err,
        surface_poles=np.delete(ach, i),
        placement_error=float(pr.max_rel_error),
    )


# --------------------------------------------------------------------------
# The eigenvalue constraint (eq. 2.50 at z = alpha)
# --------------------------------------------------------------------------


@dataclass(frozen=True)
class TangConstraint(_Result):
    """``R + Phi(1/alpha)' Q Phi(alpha) = 0``, i.e. ``<W, Q> = -R`` (eq. 2.50 at z = alpha).

    ``v = Phi(alpha) = (alpha I - A)^-1 B``, ``w = Phi(1/alpha)``,
    ``W = (v w' + w v') / 2`` (all in the given coordinates; computed in the
    exact power-of-two scaled ones, ``x = T x_s``).
    """

    alpha: float
    v: np.ndarray
    w: np.ndarray
    W: np.ndarray
    T: np.ndarray

    def residual(self, Q: Any, R: float) -> float:
        """Relative residual ``|R + w'Qv| / (R + |w|'|Q||v|)``, evaluated in scaled coordinates."""
        Q = np.asarray(Q, dtype=float)
        Qs = Q * self.T[:, None] * self.T[None, :]
        vs, ws = self.v / self.T, self.w / self.T
        val = R + ws @ Qs @ vs
        mag = R + np.abs(ws) @ np.abs(Qs) @ np.abs(vs)
        return float(abs(val) / mag)


def _check_alpha(alpha: Any) -> float:
    alpha = as_scalar(alpha, "alpha")
    if not (-1 < alpha < 1) or alpha == 0:
        raise InputError(
            f"alpha must be real with 0 < |alpha| < 1 (eq. 2.47: alpha in (-1, 1), alpha != 0); got {alpha!r}"
        )
    return alpha


def tang_constraint(A: Any, B: Any, alpha: float, *, tol: float = 1e-10) -> TangConstraint:
    """The linear eigenvalue constraint on ``Q`` (eq. 2.50 at ``z = alpha``).

    Raises
    ------
    InputError
        ``alpha`` out of range, or ``alpha`` or ``1/alpha`` (numerically) an
        eigenvalue of ``A`` (``|z - lambda_i(A_s)| <= tol * max(||A_s||_1, |z|)``
        in scaled coordinates), where ``Phi`` is not defined.
    """
    A, B = _single_input(A, B)
    return _tang(A, B, _check_alpha(alpha), tol)


def _tang(A: np.ndarray, B: np.ndarray, alpha: float, tol: float = 1e-10) -> TangConstraint:
    n = A.shape[0]
    T = _scaling(A, B)
    A_s = A * (1.0 / T)[:, None] * T[None, :]
    b_s = B[:, 0] / T
    nA = float(np.max(np.sum(np.abs(A_s), axis=0)))
    ev = np.linalg.eigvals(A_s)
    I = np.eye(n)
    out = []
    for z, name in ((alpha, "alpha"), (1.0 / alpha, "1/alpha")):
        gap = float(np.min(np.abs(ev - z)))
        if gap <= tol * max(nA, abs(z)):
            raise InputError(
                f"{name} = {z:.12g} is an eigenvalue of A (|z - lambda(A)| / ||A|| = "
                f"{gap / max(nA, abs(z)):.2e}); Phi(z) = (zI - A)^-1 B is not defined there, so the "
                f"preset-eigenvalue LQR design does not apply: choose another alpha"
            )
        out.append(np.linalg.solve(z * I - A_s, b_s))
    vs, ws = out
    v, w = vs * T, ws * T
    W = 0.5 * (np.outer(v, w) + np.outer(w, v))
    return TangConstraint(alpha=alpha, v=v, w=w, W=W, T=T)


# --------------------------------------------------------------------------
# Nearest symmetric / PSD matrix on a hyperplane
# --------------------------------------------------------------------------


def project_psd(X: Any) -> np.ndarray:
    """Frobenius-nearest positive semidefinite matrix to symmetric ``X`` (negative eigenvalues zeroed)."""
    X = as_matrix(X, "X", square=True)
    X = 0.5 * (X + X.T)
    d, V = np.linalg.eigh(X)
    Y = V[:, d > 0] * np.sqrt(d[d > 0])
    return Y @ Y.T


@dataclass(frozen=True)
class HyperplaneProjection(_Result):
    """Solution of ``min ||X - Xd||_F  s.t. <W, X> = c`` (and ``X >= 0`` when ``psd``).

    ``X = Proj(Xd - multiplier W)``; ``factor`` is ``Y`` with ``X = Y Y'``
    (PSD case, rank columns); ``residual`` is ``|<W, X> - c| / (|c| + |W|.|X|)``.
    """

    X: np.ndarray
    multiplier: float
    residual: float
    iterations: int
    psd: bool
    factor: np.ndarray | None = None
    basis: np.ndarray | None = None
    eigenvalues: np.ndarray | None = None


def nearest_symmetric_on_hyperplane(Xd: Any, W: Any, c: float) -> HyperplaneProjection:
    """Closed form ``X = Xd - ((<W, Xd> - c)/||W||^2) W`` (the least-squares method)."""
    Xd, W = _sym_pair(Xd, W)
    c = as_scalar(c, "c")
    ww = float(np.sum(W * W))
    lam = (float(np.sum(W * Xd)) - c) / ww
    X = Xd - lam * W
    return HyperplaneProjection(X=X, multiplier=lam, residual=_hp_residual(X, W, c), iterations=0, psd=False)


def _sym_pair(Xd: Any, W: Any) -> tuple[np.ndarray, np.ndarray]:
    Xd = as_matrix(Xd, "Xd", square=True)
    W = as_matrix(W, "W", shape=Xd.shape)
    W = 0.5 * (W + W.T)
    if not np.any(W):
        raise InputError("W must not be zero (the hyperplane <W, X> = c is then empty or everything)")
    return 0.5 * (Xd + Xd.T), W


def _hp_residual(X: np.ndarray, W: np.ndarray, c: float) -> float:
    return float(abs(np.sum(W * X) - c) / (abs(c) + np.sum(np.abs(W) * np.abs(X)) + np.finfo(float).tiny))


def nearest_psd_on_hyperplane(
    Xd: Any, W: Any, c: float, *, maxiter: int = 200
) -> HyperplaneProjection:
    """``min ||X - Xd||_F  s.t.  X >= 0,  <W, X> = c`` via its one-dimensional dual.

    ``X(lam) = Proj_PSD(Xd - lam W)`` and the root of the non-increasing
    ``r(lam) = <W, X(lam)> - c`` (module docstring: monotonicity proof,
    uniqueness, feasibility), found by safeguarded semismooth Newton inside
    a bracket with bisection fallback, each step one symmetric
    eigendecomposition.

    Raises
    ------
    InfeasibleError
        No PSD matrix lies on the hyperplane: ``c < 0`` and ``W >= 0``, or
        ``c > 0`` and ``W <= 0`` (to ``n eps ||W||``).
    """
    Xd, W = _sym_pair(Xd, W)
    return _nearest_psd(Xd, W, as_scalar(c, "c"), maxiter)


def _nearest_psd(Xd: np.ndarray, W: np.ndarray, c: float, maxiter: int = 200) -> HyperplaneProjection:
    n = Xd.shape[0]
    wn = float(np.linalg.norm(W))
    Wh = W / wn
    ew = np.linalg.eigvalsh(Wh)
    ftol = 8 * n * _EPS
    if (c < 0 and ew[0] >= -ftol) or (c > 0 and ew[-1] <= ftol):
        sign = "positive" if c < 0 else "negative"
        raise InfeasibleError(
            f"no positive semidefinite Q satisfies the constraint <W, Q> = {c:.6g}: W is {sign} "
            f"semidefinite (eigenvalues {np.array2string(ew * wn, precision=4)}); for the preset-eigenvalue "
            f"LQR this means Phi(1/alpha) is a positive multiple of Phi(alpha), and no LQR weight Q >= 0 "
            f"puts alpha in the closed loop (the least-squares method may still give an indefinite Q)"
        )
    s = max(float(np.linalg.norm(Xd)), abs(c) / wn)
    if s == 0:
        Z = np.zeros_like(Xd)
        return HyperplaneProjection(
            X=Z, multiplier=0.0, residual=0.0, iterations=0, psd=True, factor=Z[:, :0], basis=Z[:, :0],
            eigenvalues=np.zeros(0),
        )
    Xh = Xd / s
    ch = c / (wn * s)
    k16 = 16 * n * _EPS

    def evaluate(lam: float):
        d, V = np.linalg.eigh(Xh - lam * Wh)
        Wt = V.T @ Wh @ V
        pos = d > 0  # exact sign test: on graded matrices eigh resolves tiny eigenvalues accurately
        dpos = np.where(pos, d, 0.0)
        r = float(dpos @ np.diagonal(Wt)) - ch  # <Wh, X(lam)>, X = sum_i max(d_i, 0) v_i v_i'
        # r'(lam) = -sum_ij Gamma_ij Wt_ij^2 with the Loewner divided differences of max(., 0);
        # eigenvalue ties at rounding level use the one-sided values
        den = d[:, None] - d[None, :]
        tie = np.abs(den) <= n * _EPS * max(abs(d[0]), abs(d[-1]))
        posf = pos.astype(float)
        Gm = np.where(tie, 0.5 * (posf[:, None] + posf[None, :]), (dpos[:, None] - dpos[None, :]) / np.where(tie, 1.0, den))
        dr = -float(np.sum(Gm * Wt * Wt))
        # rounding level of r: eigenvector and eigenvalue errors ~ n eps ||X(lam)|| ||Wh||
        tol = k16 * (float(np.sum(np.abs(d))) + abs(ch))
        return r, dr, V, d, pos, tol

    lo, hi = -np.inf, np.inf
    lam = float(np.sum(Wh * Xh)) - ch  # least-squares multiplier: the answer when it is PSD
    best = None
    step = 0.0
    it = 0
    for it in range(1, maxiter + 1):
        r, dr, V, d, pos, tol = evaluate(lam)
        if best is None or abs(r) < abs(best[0]):
            best = (r, lam, V, d, pos)
        if abs(r) <= tol:
            break
        if r > 0:
            lo = lam
        else:
            hi = lam
        if np.isfinite(lo) and np.isfinite(hi) and hi - lo <= 4 * _EPS * max(abs(lo), abs(hi)):
            break
        cand = lam - r / dr if dr < 0 else np.nan
        if lo < cand < hi:
            new = cand
        elif np.isfinite(lo) and np.isfinite(hi):
            new = 0.5 * (lo + hi)
        else:
            # one-sided: r is 1-Lipschitz (||Wh|| = 1), so the root is at least |r| away
            step = max(abs(r), 2 * step)
            new = lam + (step if r > 0 else -step)
            if not np.isfinite(new) or abs(new) > 1e30:
                raise InfeasibleError(
                    "no finite multiplier solves the constrained problem (the constraint is only "
                    "approached asymptotically); the problem is numerically infeasible"
                )
        lam = new
    r, lam, V, d, pos = best
    Vp, dp = V[:, pos], d[pos]
    Y = Vp * np.sqrt(dp)
    X = Y @ Y.T
    X = 0.5 * (X + X.T)
    return HyperplaneProjection(
        X=X * s,
        multiplier=lam * s / wn,
        residual=_hp_residual(X * s, W, c),
        iterations=it,
        psd=True,
        factor=Y * np.sqrt(s),
        basis=Vp,
        eigenvalues=dp * s,
    )


# --------------------------------------------------------------------------
# Compiled kernel (numba): the whole nearest-weight step in one call
# --------------------------------------------------------------------------
# Same algorithm as the numpy reference above (:func:`_nearest_psd`), fused so
# that a design costs a few LAPACK calls instead of ~100 numpy dispatches. The
# numpy path stays as the reference (tests compare the two).

_KERNELS: dict[str, Any] = {}
_nb_newton: Any = None
_nb_weight: Any = None
_nb_balance: Any = None


def _kernels() -> dict[str, Any]:
    """The compiled kernels (numba, cached on disk); ``{}`` without numba or with ``DVSC_DESIGN_JIT=0``
    (``engine="numba"`` then falls back to the numpy implementation)."""
    global _nb_newton, _nb_weight, _nb_balance
    if _KERNELS:
        return _KERNELS
    import os

    if os.environ.get("DVSC_DESIGN_JIT", "1") == "0":
        return _KERNELS
    try:
        from numba import njit
    except ImportError:  # pragma: no cover - numba is a dependency
        return _KERNELS
    # bind the jitted callees to the module globals the callers use before compiling the callers
    _nb_newton = njit(cache=True)(_py_newton)
    _nb_balance = njit(cache=True)(_py_balance)
    _nb_weight = njit(cache=True)(_py_weight)
    _KERNELS.update(newton=_nb_newton, balance=_nb_balance, weight=_nb_weight, full=njit(cache=True)(_py_full))
    return _KERNELS


def _py_newton(Xh, Wh, ch, maxiter):
    # contiguous operands for the BLAS products below (a no-op for the C arrays _py_weight passes;
    # a strided view would otherwise make numba's `@` slow and raise NumbaPerformanceWarning)
    Xh = np.ascontiguousarray(Xh)
    Wh = np.ascontiguousarray(Wh)
    n = Xh.shape[0]
    k16 = 16.0 * n * _EPS
    lam = np.sum(Wh * Xh) - ch
    lo = -np.inf
    hi = np.inf
    step = 0.0
    best_r = np.inf
    best_lam = lam
    best_d = np.zeros(n)
    best_V = np.zeros((n, n))
    it = 0
    code = 0
    for it in range(1, maxiter + 1):
        d, V = np.linalg.eigh(Xh - lam * Wh)
        Wt = V.T @ Wh @ V
        r = -ch
        for i in range(n):
            if d[i] > 0:
                r += d[i] * Wt[i, i]
        noise = n * _EPS * max(abs(d[0]), abs(d[n - 1]))
        dr = 0.0
        for i in range(n):
            pi = d[i] > 0
            for j in range(n):
                pj = d[j] > 0
                den = d[i] - d[j]
                if abs(den) <= noise:
                    g = 0.5 * ((1.0 if pi else 0.0) + (1.0 if pj else 0.0))
                else:
                    g = ((d[i] if pi else 0.0) - (d[j] if pj else 0.0)) / den
                dr -= g * Wt[i, j] * Wt[i, j]
        tol = k16 * (np.sum(np.abs(d)) + abs(ch))
        if abs(r) < abs(best_r):
            best_r = r
            best_lam = lam
            best_d = d.copy()
            best_V = V.copy()
        if abs(r) <= tol:
            break
        if r > 0:
            lo = lam
        else:
            hi = lam
        if np.isfinite(lo) and np.isfinite(hi) and hi - lo <= 4 * _EPS * max(abs(lo), abs(hi)):
            break
        cand = lam - r / dr if dr < 0 else np.nan
        if lo < cand < hi:
            lam = cand
        elif np.isfinite(lo) and np.isfinite(hi):
            lam = 0.5 * (lo + hi)
        else:
            step = max(abs(r), 2 * step)
            lam = lam + (step if r > 0 else -step)
            if not np.isfinite(lam) or abs(lam) > 1e30:
                code = 5
                break
    return best_lam, best_d, best_V, it, code

def _py_weight(A_s, b_s, Qd_s, T, alpha, R, reach, psd, maxiter):
    # returns Q_s, vs, ws, L_s, multiplier, iterations, dist, nxd, cond, code
    n = A_s.shape[0]
    I = np.eye(n)
    Q_s = np.zeros((n, n))
    L_s = np.zeros((n, n))
    vs = np.zeros(n)
    ws = np.zeros(n)
    nA = 0.0
    for j in range(n):
        nA = max(nA, np.sum(np.abs(A_s[:, j])))
    ev = np.linalg.eigvals(A_s.astype(np.complex128))
    for k in range(2):
        z = alpha if k == 0 else 1.0 / alpha
        if np.min(np.abs(ev - z)) <= 1e-10 * max(nA, abs(z)):
            return Q_s, vs, ws, L_s, 0.0, 0, 0.0, 0.0, 0.0, 1 + k
    vs = np.linalg.solve(alpha * I - A_s, b_s)
    ws = np.linalg.solve(I / alpha - A_s, b_s)
    cond = 0.0
    if reach:
        beta = 2.0 ** np.round(-np.log2(np.sqrt(np.sum(b_s * b_s))))
        L_s[:, 0] = b_s * beta
        for k in range(1, n):
            for i in range(n):
                acc = 0.0
                for j in range(n):
                    acc += A_s[i, j] * L_s[j, k - 1]
                L_s[i, k] = acc
        sv = np.linalg.svd(L_s)[1]
        cond = sv[0] / sv[n - 1] if sv[n - 1] > 0 else np.inf
        if not cond < 1e12:
            return Q_s, vs, ws, L_s, 0.0, 0, 0.0, 0.0, cond, 3
    else:
        for i in range(n):
            L_s[i, i] = 1.0 / T[i]
        cond = np.max(T) / np.min(T)
    Xd = L_s.T @ Qd_s @ L_s
    Xd = 0.5 * (Xd + Xd.T)
    vz = np.linalg.solve(L_s, vs)
    wz = np.linalg.solve(L_s, ws)
    Wz = 0.5 * (np.outer(vz, wz) + np.outer(wz, vz))
    Lit = np.linalg.inv(L_s).T
    c = -R
    if not psd:
        wwn = np.sum(Wz * Wz)
        lamq = (np.sum(Wz * Xd) - c) / wwn
        Xs = Xd - lamq * Wz
        Q_s = Lit @ Xs @ Lit.T
        Q_s = 0.5 * (Q_s + Q_s.T)
        vt = Lit @ vz
        wt = Lit @ wz
        D = 0.5 * (np.outer(vt, wt) + np.outer(wt, vt))
        for _ in range(2):
            delta = R + ws @ (Q_s @ vs)
            if abs(delta) <= 4 * _EPS * (R + np.abs(ws) @ (np.abs(Q_s) @ np.abs(vs))):
                break
            dD = 0.5 * ((ws @ vt) * (wt @ vs) + (ws @ wt) * (vt @ vs))
            if dD == 0 or not np.isfinite(dD):
                break
            Q_s = Q_s + (-delta / dD) * D
        Xf = L_s.T @ Q_s @ L_s
        return Q_s, vs, ws, L_s, lamq, 0, np.sqrt(np.sum((Xf - Xd) ** 2)), np.sqrt(np.sum(Xd * Xd)), cond, 0
    wn = np.sqrt(np.sum(Wz * Wz))
    Wh = Wz / wn
    ew = np.linalg.eigvalsh(Wh)
    if ew[0] >= -8 * n * _EPS:
        return Q_s, vs, ws, L_s, 0.0, 0, 0.0, 0.0, cond, 4
    sc = max(np.sqrt(np.sum(Xd * Xd)), abs(c) / wn)
    Xh = Xd / sc
    ch = c / (wn * sc)
    lam, d, V, it, code = _nb_newton(Xh, Wh, ch, maxiter)
    if code != 0:
        return Q_s, vs, ws, L_s, 0.0, it, 0.0, 0.0, cond, code
    k = 0
    for i in range(n):
        if d[i] > 0:
            k += 1
    Vp = np.zeros((n, k))
    E = np.zeros((k, k))
    j = 0
    for i in range(n):
        if d[i] > 0:
            Vp[:, j] = V[:, i]
            E[j, j] = d[i] * sc
            j += 1
    Zb = Lit @ Vp
    M = Vp.T @ Wz @ Vp
    a = Zb.T @ vs
    b = Zb.T @ ws
    for _ in range(2):
        if k == 0:
            break
        delta = R + b @ (E @ a)
        if abs(delta) <= 4 * _EPS * (R + np.abs(b) @ (np.abs(E) @ np.abs(a))):
            break
        dD = b @ (M @ a)
        if dD == 0 or not np.isfinite(dD):
            break
        Enew = E + (-delta / dD) * M
        if np.linalg.eigvalsh(0.5 * (Enew + Enew.T))[0] < 0:
            break
        E = Enew
    if k > 0:
        e, U = np.linalg.eigh(0.5 * (E + E.T))
        Zf = Zb @ U
        for j in range(k):
            Zf[:, j] *= np.sqrt(max(e[j], 0.0))
        Q_s = Zf @ Zf.T
        Q_s = 0.5 * (Q_s + Q_s.T)
    Xf = L_s.T @ Q_s @ L_s
    return Q_s, vs, ws, L_s, lam * sc / wn, it, np.sqrt(np.sum((Xf - Xd) ** 2)), np.sqrt(np.sum(Xd * Xd)), cond, 0

def _py_balance(A, b):
    # power-of-two Osborne balancing of [[A, b], [0, 0]] (LAPACK gebal's iteration, no permutation),
    # centred at 1: x = T x_s
    n = A.shape[0]
    M = np.zeros((n + 1, n + 1))
    M[:n, :n] = A
    M[:n, n] = b
    d = np.ones(n + 1)
    for sweep in range(100):
        changed = False
        for i in range(n + 1):
            c = 0.0
            r = 0.0
            for j in range(n + 1):
                if j != i:
                    c += M[j, i] * M[j, i]
                    r += M[i, j] * M[i, j]
            c = np.sqrt(c)
            r = np.sqrt(r)
            if c == 0.0 or r == 0.0:
                continue
            s0 = c + r
            f = 1.0
            while c < r / 2.0 and f < 2.0**500:
                c *= 2.0
                r /= 2.0
                f *= 2.0
            while c >= r * 2.0 and f > 2.0**-500:
                c /= 2.0
                r *= 2.0
                f /= 2.0
            if f != 1.0 and c + r < 0.95 * s0:
                d[i] *= f
                for j in range(n + 1):
                    M[i, j] /= f
                    M[j, i] *= f
                changed = True
        if not changed:
            break
    T = d[:n].copy()
    g = 0.0
    for i in range(n):
        g += np.log2(T[i])
    T = T / 2.0 ** np.round(g / n)
    return T

def _py_full(A, b, Qd, alpha, R, reach, psd, maxiter):
    A = np.ascontiguousarray(A)  # no-op for the C arrays nearest_weight passes (see _py_newton)
    b = np.ascontiguousarray(b)
    Qd = np.ascontiguousarray(Qd)
    n = A.shape[0]
    z1 = np.zeros((n, n))
    z0 = np.zeros(n)
    if not (np.all(np.isfinite(A)) and np.all(np.isfinite(b)) and np.all(np.isfinite(Qd))):
        return z1, z0, z0, z0, z1, z1, 0.0, 0, 0.0, 0.0, 0.0, 0.0, 6
    qn = np.max(np.abs(Qd))
    if np.max(np.abs(Qd - Qd.T)) > 1e-12 * qn:
        return z1, z0, z0, z0, z1, z1, 0.0, 0, 0.0, 0.0, 0.0, 0.0, 7
    if np.max(np.abs(b)) == 0.0:
        return z1, z0, z0, z0, z1, z1, 0.0, 0, 0.0, 0.0, 0.0, 0.0, 8
    T = _nb_balance(A, b)
    A_s = np.empty((n, n))
    Qd_s = np.empty((n, n))
    for i in range(n):
        for j in range(n):
            A_s[i, j] = A[i, j] / T[i] * T[j]
            Qd_s[i, j] = 0.5 * (Qd[i, j] + Qd[j, i]) * T[i] * T[j]
    b_s = b / T
    Q_s, vs, ws, L_s, mult, it, dist, nxd, cond, code = _nb_weight(A_s, b_s, Qd_s, T, alpha, R, reach, psd, maxiter)
    Q = np.empty((n, n))
    L = np.empty((n, n))
    for i in range(n):
        for j in range(n):
            Q[i, j] = Q_s[i, j] / T[i] / T[j]
            L[i, j] = L_s[i, j] * T[i]
    val = R + ws @ (Q_s @ vs)
    mag = R + np.abs(ws) @ (np.abs(Q_s) @ np.abs(vs))
    return Q, T, vs * T, ws * T, L, Q_s, mult, it, dist, nxd, cond, abs(val) / mag, code



# --------------------------------------------------------------------------
# The weight nearest Qd (metric coordinates)
# --------------------------------------------------------------------------


@dataclass(frozen=True)
class WeightSolution(_Result):
    """The ``Q`` nearest ``Qd`` with ``alpha`` a closed-loop eigenvalue (before the Riccati solve).

    ``L`` is the metric basis, ``x = L z`` (``Ctrb`` or the identity); the
    distance is ``||L'(Q - Qd)L||_F`` (``distance``) and
    ``relative_distance = distance / ||L' Qd L||_F``.
    """

    Q: np.ndarray
    Qd: np.ndarray
    R: float
    alpha: float
    method: str
    metric: str
    multiplier: float
    distance: float
    relative_distance: float
    constraint_residual: float
    iterations: int
    L: np.ndarray
    metric_condition: float
    constraint: TangConstraint


def _metric_basis(A_s: np.ndarray, b_s: np.ndarray, T: np.ndarray, metric: str) -> tuple[np.ndarray, float]:
    """Scaled-coordinate basis L_s (x_s = L_s z) of the metric and its condition number."""
    n = A_s.shape[0]
    if metric == "given":
        # x = z: in scaled coordinates x_s = T^-1 z
        return np.diag(1.0 / T), float(np.max(T) / np.min(T))
    if metric != "reachability":
        raise InputError(f"metric must be 'reachability' or 'given'; got {metric!r}")
    beta = 2.0 ** np.round(-np.log2(np.linalg.norm(b_s)))  # input scaling: leaves the argmin unchanged
    cols = [b_s * beta]
    for _ in range(n - 1):
        cols.append(A_s @ cols[-1])
    L_s = np.column_stack(cols)
    sv = np.linalg.svd(L_s, compute_uv=False)
    cond = float(sv[0] / sv[-1]) if sv[-1] > 0 else np.inf
    if not cond < 1e12:
        raise DesignError(
            f"(A, B) is not (numerically) controllable: the reachability matrix has condition number "
            f"{cond:.2e} in scaled coordinates, so the reachability metric is undefined; use "
            f"metric='given' (Frobenius in the given coordinates) or remove the uncontrollable modes"
        )
    return L_s, cond


@dataclass(frozen=True)
class WeightProblem(_Result):
    """The nearest-weight problem in metric coordinates ``z`` (``x_s = L_s z``, ``x = T x_s``).

    ``min ||X - Xd||_F  s.t.  <W, X> = c  (and X >= 0)`` with ``X = L_s' Q_s L_s``,
    ``Xd = L_s' Qd_s L_s``, ``W = sym(v_z w_z')``, ``c = -R``: exactly what
    :func:`nearest_psd_on_hyperplane` solves inside :func:`nearest_weight`
    (and what the benchmark hands to cvxpy).
    """

    Xd: np.ndarray
    W: np.ndarray
    c: float
    L_s: np.ndarray
    T: np.ndarray
    vz: np.ndarray
    wz: np.ndarray
    Qd: np.ndarray
    R: float
    metric: str
    metric_condition: float
    constraint: TangConstraint


def weight_problem(
    A: Any, B: Any, Qd: Any, alpha: float, *, R: float = 1.0, metric: Metric = "reachability"
) -> WeightProblem:
    """Build the nearest-weight problem of :func:`nearest_weight` in its metric coordinates."""
    A, B = _single_input(A, B)
    n = A.shape[0]
    Qd = as_matrix(Qd, "Qd", shape=(n, n))
    # symmetric to 1e-12 of its largest entry: the compiled engine's test (``_py_full``); an
    # entrywise relative test rejects congruence transforms U' Qd U of low-rank Qd, whose
    # small entries carry round-off of the size of the large ones
    if not np.max(np.abs(Qd - Qd.T), initial=0.0) <= 1e-12 * np.max(np.abs(Qd), initial=0.0):
        raise InputError("Qd must be symmetric")
    Qd = 0.5 * (Qd + Qd.T)
    R = as_positive(R, "R")
    con = _tang(A, B, _check_alpha(alpha))
    T = con.T
    A_s = A * (1.0 / T)[:, None] * T[None, :]
    b_s = B[:, 0] / T
    L_s, cond = _metric_basis(A_s, b_s, T, metric)
    Qd_s = Qd * T[:, None] * T[None, :]
    Xd = L_s.T @ Qd_s @ L_s
    vz = np.linalg.solve(L_s, con.v / T)
    wz = np.linalg.solve(L_s, con.w / T)
    Wz = 0.5 * (np.outer(vz, wz) + np.outer(wz, vz))
    return WeightProblem(
        Xd=0.5 * (Xd + Xd.T), W=Wz, c=-R, L_s=L_s, T=T, vz=vz, wz=wz, Qd=Qd, R=R, metric=metric,
        metric_condition=cond, constraint=con,
    )


def nearest_weight(
    A: Any,
    B: Any,
    Qd: Any,
    alpha: float,
    *,
    R: float = 1.0,
    method: Method = "constrained",
    metric: Metric = "reachability",
    engine: Engine = "numpy",
) -> WeightSolution:
    """Weight ``Q`` nearest ``Qd`` such that the LQR ``(A, B, Q, R)`` has ``alpha`` as a closed-loop eigenvalue.

    Solves the linear constraint ``R + Phi(1/alpha)' Q Phi(alpha) = 0``
    (eq. 2.50 at ``z = alpha``) for the symmetric ``Q`` (``least_squares``)
    or PSD ``Q`` (``constrained``) nearest ``Qd`` in the metric ``metric``
    (module docstring). This is the inverse-optimal step of Tang's
    procedure (Section 2.4.2); :func:`lqr_hyperplane` adds ``F``, ``G`` and
    the checks.

    ``engine="numpy"`` (default) runs the numpy implementation (~0.5-1 ms);
    ``engine="numba"`` the same algorithm fused into one compiled kernel
    (~0.1-0.2 ms; compiled on first use, tens of seconds, then cached on
    disk), for loops over many designs. The two agree to ~1e-13.
    """
    if method not in ("least_squares", "constrained"):
        raise InputError(f"method must be 'least_squares' or 'constrained'; got {method!r}")
    if metric not in ("reachability", "given"):
        raise InputError(f"metric must be 'reachability' or 'given'; got {metric!r}")
    if engine not in ("numpy", "numba"):
        raise InputError(f"engine must be 'numpy' or 'numba'; got {engine!r}")
    kern = _kernels() if engine == "numba" else {}
    if not kern:
        return _nearest_weight_reference(A, B, Qd, alpha, R=R, method=method, metric=metric)
    A, B, Qd = _fast_inputs(A, B, Qd)
    R = as_positive(R, "R")
    alpha = _check_alpha(alpha)
    Q, T, v, w, L, Q_s, mult, its, dist, nxd, cond, cres, code = kern["full"](
        A, np.ascontiguousarray(B[:, 0]), Qd, alpha, R, metric == "reachability", method == "constrained", 200
    )
    if code == 6:
        raise InputError("A, B and Qd must be finite")
    if code == 7:
        raise InputError("Qd must be symmetric")
    if code == 8:
        raise InputError("B must not be zero")
    if code in (1, 2):
        z, name = (alpha, "alpha") if code == 1 else (1.0 / alpha, "1/alpha")
        raise InputError(
            f"{name} = {z:.12g} is an eigenvalue of A; Phi(z) = (zI - A)^-1 B is not defined there, so "
            f"the preset-eigenvalue LQR design does not apply: choose another alpha"
        )
    if code == 3:
        raise DesignError(
            f"(A, B) is not (numerically) controllable: the reachability matrix has condition number "
            f"{cond:.2e} in scaled coordinates, so the reachability metric is undefined; use "
            f"metric='given' (Frobenius in the given coordinates) or remove the uncontrollable modes"
        )
    if code == 4:
        raise InfeasibleError(
            f"no positive semidefinite Q satisfies the constraint R + Phi(1/alpha)' Q Phi(alpha) = 0 "
            f"(R = {R:g}): W = sym(Phi(alpha) Phi(1/alpha)') is positive semidefinite, i.e. Phi(1/alpha) "
            f"is a positive multiple of Phi(alpha), and no LQR weight Q >= 0 puts alpha = {alpha:g} in "
            f"the closed loop (the least-squares method may still give an indefinite Q)"
        )
    if code == 5:
        raise InfeasibleError(
            "no finite multiplier solves the constrained problem (the constraint is only approached "
            "asymptotically); the problem is numerically infeasible"
        )
    con = TangConstraint(alpha=alpha, v=v, w=w, W=0.5 * (np.outer(v, w) + np.outer(w, v)), T=T)
    return WeightSolution(
        Q=Q,
        Qd=Qd,
        R=R,
        alpha=alpha,
        method=method,
        metric=metric,
        multiplier=float(mult),
        distance=float(dist),
        relative_distance=float(dist / nxd) if nxd > 0 else np.inf,
        constraint_residual=float(cres),
        iterations=int(its),
        L=L,
        metric_condition=float(cond),
        constraint=con,
    )


def _nearest_weight_reference(
    A: Any, B: Any, Qd: Any, alpha: float, *, R: float = 1.0, method: Method = "constrained",
    metric: Metric = "reachability",
) -> WeightSolution:
    """The numpy reference of :func:`nearest_weight` (uncompiled; tests compare the two)."""
    wp = weight_problem(A, B, Qd, alpha, R=R, metric=metric)
    con, T, L_s, Xd, Wz, vz, wz, R, Qd = wp.constraint, wp.T, wp.L_s, wp.Xd, wp.W, wp.vz, wp.wz, wp.R, wp.Qd
    cond = wp.metric_condition
    vs, ws_ = con.v / T, con.w / T
    if method == "least_squares":
        sol = nearest_symmetric_on_hyperplane(Xd, Wz, -R)
        Linv_t = np.linalg.inv(L_s).T
        Q_s = Linv_t @ sol.X @ Linv_t.T
        Q_s = 0.5 * (Q_s + Q_s.T)
        # polish: the z-problem is solved to rounding relative to ||Xd||, and mapping back through
        # L_s^-1 (condition number metric_condition) loses more; one exact step along the
        # constraint normal (D_z = Wz, i.e. D_s = sym(vt wt')) restores R + w'Qv = 0 to rounding
        # in the scaled coordinates, where it is evaluated accurately.
        vt, wt = Linv_t @ vz, Linv_t @ wz
        for _ in range(2):
            delta = R + ws_ @ (Q_s @ vs)
            if abs(delta) <= 4 * _EPS * (R + np.abs(ws_) @ np.abs(Q_s) @ np.abs(vs)):
                break
            dD = 0.5 * ((ws_ @ vt) * (wt @ vs) + (ws_ @ wt) * (vt @ vs))
            if dD == 0 or not np.isfinite(dD):
                break
            mu = -delta / dD
            Q_s = Q_s + mu * 0.5 * (np.outer(vt, wt) + np.outer(wt, vt))
    else:
        sol = _nearest_psd(Xd, Wz, -R)
        Zb = np.linalg.solve(L_s.T, sol.basis)  # x_s-coordinates image of the active eigenspace
        E = np.diag(sol.eigenvalues)
        M = sol.basis.T @ Wz @ sol.basis
        # polish within the face {Zb E Zb', E >= 0} of the PSD cone (same reason as above): one
        # exact step of E along M fixes the constraint, evaluated in scaled coordinates
        a, b = Zb.T @ vs, Zb.T @ ws_
        for _ in range(2):
            delta = R + b @ E @ a
            if abs(delta) <= 4 * _EPS * (R + np.abs(b) @ np.abs(E) @ np.abs(a)):
                break
            dD = b @ M @ a
            if dD == 0 or not np.isfinite(dD) or E.size == 0:
                break
            mu = -delta / dD
            Enew = E + mu * M
            if np.linalg.eigvalsh(0.5 * (Enew + Enew.T))[0] < 0:
                break  # the step would leave the face: keep the unpolished (still PSD) solution
            E = Enew
        e, U = np.linalg.eigh(0.5 * (E + E.T))
        Zf = (Zb @ U) * np.sqrt(np.maximum(e, 0.0))
        Q_s = Zf @ Zf.T
    Q_s = 0.5 * (Q_s + Q_s.T)
    Q = Q_s * (1.0 / T)[:, None] * (1.0 / T)[None, :]
    dist = float(np.linalg.norm(L_s.T @ Q_s @ L_s - Xd))
    nxd = float(np.linalg.norm(Xd))
    L = L_s * T[:, None]
    return WeightSolution(
        Q=Q,
        Qd=Qd,
        R=R,
        alpha=con.alpha,
        method=method,
        metric=metric,
        multiplier=sol.multiplier,
        distance=dist,
        relative_distance=dist / nxd if nxd > 0 else np.inf,
        constraint_residual=con.residual(Q, R),
        iterations=sol.iterations,
        L=L,
        metric_condition=cond,
        constraint=con,
    )


# --------------------------------------------------------------------------
# LQR hyperplane (Tang) and qLTR hyperplanes
# --------------------------------------------------------------------------


@dataclass(frozen=True)
class HyperplaneDesign(_Result):
    """LQR sliding hyperplane with a preset real eigenvalue ``alpha`` (Section 2.4).

    Attributes
    ----------
    Q : (n, n) ndarray
        Weight nearest ``Qd`` with ``alpha`` in the closed loop.
    F : (1, n) ndarray
        LQR gain (``u = -F x``), equal to ``G (A - alpha I) / (G B)``.
    G : (n,) ndarray
        Sliding surface: left eigenvector of ``A - B F`` at ``alpha``
        (unit 2-norm, ``G B > 0``).
    alpha, R : float
    P : (n, n) ndarray
        Stabilizing DARE solution for ``(A, B, Q, R)``.
    riccati_residual : float
        Relative Riccati residual reported by :func:`dvsc.lti.dlqr`.
    closed_loop_poles : (n,) complex ndarray
        ``eig(A - B F)`` (scaled coordinates), nearest to ``alpha`` first.
    alpha_error : float
        ``|alpha - nearest closed-loop eigenvalue|`` (absolute).
    alpha_rel_error : float
        ``alpha_error / |alpha|``.
    alpha_separation : float
        Distance from ``alpha`` to the next closed-loop eigenvalue (``alpha``
        is required to be simple).
    structure_error : float
        ``||F - G (A - alpha I)/(G B)||_2 / ||F||_2`` (given coordinates).
    structure_error_scaled : float
        The same in the scaled coordinates (each state entry weighted alike).
    method : str
    Qd : (n, n) ndarray
    metric : str
    constraint_residual : float
        Relative residual of ``R + Phi(1/alpha)' Q Phi(alpha) = 0``.
    distance, relative_distance : float
        ``||L'(Q - Qd)L||_F`` and that over ``||L' Qd L||_F``.
    multiplier : float
        Dual variable of the constraint.
    q_min_eig : float
        Smallest eigenvalue of ``Q`` over its largest magnitude, in scaled
        coordinates (rounding level for ``constrained``; a ``least_squares``
        Q below -1e-10 is refused, Remark 5.2).
    weight : WeightSolution
    """

    Q: np.ndarray
    F: np.ndarray
    G: np.ndarray
    alpha: float
    R: float
    P: np.ndarray
    riccati_residual: float
    closed_loop_poles: np.ndarray
    alpha_error: float
    structure_error: float
    method: str
    Qd: np.ndarray
    alpha_rel_error: float
    alpha_separation: float
    structure_error_scaled: float
    metric: str
    constraint_residual: float
    distance: float
    relative_distance: float
    multiplier: float
    q_min_eig: float
    weight: WeightSolution

    def summary(self) -> dict[str, Any]:
        """The scalar checks (for notes and logs)."""
        return {
            k: getattr(self, k)
            for k in (
                "alpha",
                "method",
                "metric",
                "alpha_error",
                "alpha_rel_error",
                "alpha_separation",
                "structure_error",
                "structure_error_scaled",
                "riccati_residual",
                "constraint_residual",
                "relative_distance",
                "q_min_eig",
            )
        }

    def plot(self, ax: Any = None):
        """Closed-loop poles in the z-plane with ``alpha`` marked."""
        return _pole_plot(ax, self.closed_loop_poles, {"alpha": self.alpha}, f"LQR hyperplane ({self.method})")


def lqr_hyperplane(
    A: Any,
    B: Any,
    Qd: Any,
    alpha: float,
    *,
    R: float = 1.0,
    method: Method = "constrained",
    metric: Metric = "reachability",
    engine: Engine = "numpy",
    alpha_tol: float = 1e-9,
    simple_tol: float = 1e-6,
    structure_tol: float = 1e-6,
) -> HyperplaneDesign:
    """LQR sliding hyperplane with a preset real closed-loop eigenvalue (Tang, Section 2.4.2).

    1. ``Q`` nearest ``Qd`` such that ``R + Phi(1/alpha)' Q Phi(alpha) = 0``
       (:func:`nearest_weight`; ``least_squares``: symmetric ``Q``, closed
       form; ``constrained``: ``Q >= 0``, dual Newton), distance measured in
       the reachability coordinates by default (module docstring explains
       why and what that buys: invariance under every change of state
       coordinates).
    2. ``F, P`` from the checked :func:`dvsc.lti.dlqr` ``(A, B, Q, R)``
       (eqs. 2.40-2.41).
    3. ``G`` = left eigenvector of ``A - B F`` at ``alpha`` (``G B > 0``).
    4. Checks: ``alpha`` is a closed-loop eigenvalue to ``alpha_tol``
       (relative), is simple (the next eigenvalue is farther than
       ``simple_tol * max(1, |alpha|)``), and
       ``||F - G (A - alpha I)/(GB)|| / ||F|| <= structure_tol``.

    Parameters
    ----------
    A : (n, n) array_like
        Discrete plant.
    B : (n, 1) array_like
    Qd : (n, n) array_like
        Desired state weight (symmetric; e.g. ``rho C'C``).
    alpha : float
        Preset real eigenvalue, ``0 < |alpha| < 1`` (eq. 2.47; the DVSC
        constraints of :func:`solve_constraints` need ``alpha < 0``).
    R : float
        Control weight (> 0; the thesis fixes 1).
    method : {"constrained", "least_squares"}
    metric : {"reachability", "given"}
    engine : {"numpy", "numba"}
        See :func:`nearest_weight` (same answer; numba is faster once compiled).

    Returns
    -------
    HyperplaneDesign

    Raises
    ------
    InputError
        ``alpha`` out of range or zero; ``alpha`` or ``1/alpha`` an
        eigenvalue of ``A``; bad shapes; ``Qd`` not symmetric.
    InfeasibleError
        ``constrained``: no ``Q >= 0`` puts ``alpha`` in the closed loop.
    RiccatiError
        No stabilizing DARE solution for the ``Q`` found.
    DesignError
        ``least_squares`` gave an indefinite ``Q`` (Remark 5.2: the thesis'
        scripts failed in ``dlqr`` here; use ``constrained``);
        ``alpha`` not a closed-loop eigenvalue to ``alpha_tol``, not simple,
        or ``F`` lacks the eq. (4.2) structure; uncontrollable ``(A, B)``
        with the reachability metric.
    """
    from ..lti import dlqr, left_eigenvector

    A, B = _single_input(A, B)
    ws = nearest_weight(A, B, Qd, alpha, R=R, method=method, metric=metric, engine=engine)
    alpha = ws.alpha
    n = A.shape[0]
    T = ws.constraint.T
    Q_s = ws.Q * T[:, None] * T[None, :]
    eq = np.linalg.eigvalsh(Q_s)
    qmin = float(eq[0] / max(abs(eq[-1]), abs(eq[0]), np.finfo(float).tiny))
    if qmin < -1e-10:
        raise DesignError(
            f"the {method} weight Q is indefinite (smallest/largest eigenvalue {qmin:.3g} in scaled "
            f"coordinates), so dlqr cannot use it: this is the failure of Remark 5.2. Use "
            f"method='constrained' (nearest Q >= 0), or a larger weight such as a larger rho"
        )
    lq = dlqr(A, B, ws.Q, np.array([[ws.R]]))
    F = np.asarray(lq.K, dtype=float).reshape(1, -1)
    poles = _eig_scaled(A - B @ F, T)
    dist = np.abs(poles - alpha)
    order = np.argsort(dist)
    poles = poles[order]
    a_err = float(dist[order[0]])
    a_rel = a_err / abs(alpha)
    sep = float(dist[order[1]]) if n > 1 else np.inf
    if not sep > simple_tol * max(1.0, abs(alpha)):
        raise DesignError(
            f"alpha = {alpha:.12g} is not a simple eigenvalue of A - B F: the two nearest closed-loop "
            f"eigenvalues are {poles[0]:.10g} and {poles[1]:.10g} (separation {sep:.2e}); the sliding "
            f"surface G (left eigenvector) is not well defined. Choose another alpha or Qd"
        )
    if not a_rel <= alpha_tol:
        raise DesignError(
            f"alpha = {alpha:.12g} is not a closed-loop eigenvalue to {alpha_tol:g}: nearest is "
            f"{poles[0]:.12g} (relative error {a_rel:.2e}; constraint residual {ws.constraint_residual:.2e}, "
            f"Riccati residual {float(lq.residual):.2e})"
        )
    G = np.asarray(left_eigenvector(A - B @ F, alpha, B=B[:, 0]), dtype=float).ravel()
    Fs = equivalent_feedback(A, B, G, alpha)
    struct = float(np.linalg.norm(F - Fs) / np.linalg.norm(F))
    struct_s = float(np.linalg.norm((F - Fs) * T) / np.linalg.norm(F * T))
    if not min(struct, struct_s) <= structure_tol:
        raise DesignError(
            f"F does not have the eq. (4.2) structure F = G (A - alpha I)/(G B): relative error "
            f"{struct:.2e} (scaled {struct_s:.2e}) > {structure_tol:g}"
        )
    return HyperplaneDesign(
        Q=ws.Q,
        F=F,
        G=G,
        alpha=alpha,
        R=ws.R,
        P=np.asarray(lq.P, dtype=float),
        riccati_residual=float(lq.residual),
        closed_loop_poles=poles,
        alpha_error=a_err,
        structure_error=struct,
        method=method,
        Qd=ws.Qd,
        alpha_rel_error=a_rel,
        alpha_separation=sep,
        structure_error_scaled=struct_s,
        metric=metric,
        constraint_residual=ws.constraint_residual,
        distance=ws.distance,
        relative_distance=ws.relative_distance,
        multiplier=ws.multiplier,
        q_min_eig=qmin,
        weight=ws,
    )


@dataclass(frozen=True)
class QLTRDesign(_Result):
    """qLTR hyperplanes (Section 4.5, Conjecture 4.1): one :class:`HyperplaneDesign` per ``rho``.

    ``Qd = rho C'C``, ``R`` fixed; ``H`` is the (fixed) prediction observer
    gain of the target filter loop, kept for the loop and recovery analysis
    (``dvsc.analysis``).
    """

    designs: tuple[HyperplaneDesign, ...]
    rhos: tuple[float, ...]
    H: np.ndarray
    alpha: float
    A: np.ndarray
    B: np.ndarray
    C: np.ndarray
    method: str = "constrained"

    def __len__(self) -> int:
        return len(self.designs)

    def __iter__(self):
        return iter(self.designs)

    def __getitem__(self, i: int) -> HyperplaneDesign:
        return self.designs[i]

    def gains(self) -> np.ndarray:
        """``(len(rhos), n)`` array of the ``F`` rows."""
        return np.vstack([d.F for d in self.designs])

    def surfaces(self) -> np.ndarray:
        """``(len(rhos), n)`` array of the ``G`` rows."""
        return np.vstack([d.G for d in self.designs])


def qltr_hyperplanes(
    A: Any,
    B: Any,
    C: Any,
    H: Any,
    alpha: float,
    rhos: Any,
    *,
    method: Method = "constrained",
    R: float = 1.0,
    metric: Metric = "reachability",
    engine: Engine = "numpy",
) -> QLTRDesign:
    """qLTR sliding hyperplanes (Section 4.5 step 3, Conjecture 4.1): ``Qd = rho C'C`` for each ``rho``.

    Parameters
    ----------
    A, B, C : array_like
        Discrete plant (single input; C may have several rows).
    H : (n, p) array_like
        Fixed prediction observer gain (eq. 3.22), e.g. ``H = A M`` from the
        Chapter 5 ``dlqe``; stored for the recovery analysis.
    alpha : float
    rhos : sequence of float > 0
    method, R, metric, engine
        As :func:`lqr_hyperplane`.

    Raises
    ------
    Whatever :func:`lqr_hyperplane` raises for a given ``rho``; the message
    is prefixed with that ``rho``.
    """
    from ..errors import DvscError

    A, B = _single_input(A, B)
    n = A.shape[0]
    C = as_matrix(C, "C", shape=(None, n))
    H = as_matrix(H, "H", shape=(n, C.shape[0]))
    rl = np.atleast_1d(np.asarray(rhos, dtype=float)).ravel()
    if rl.size == 0:
        raise InputError("rhos must contain at least one value")
    if not np.all(np.isfinite(rl)) or np.any(rl <= 0):
        raise InputError(f"every rho must be finite and > 0; got {rl.tolist()}")
    out = []
    for rho in rl:
        try:
            out.append(lqr_hyperplane(A, B, rho * (C.T @ C), alpha, R=R, method=method, metric=metric, engine=engine))
        except DvscError as exc:
            raise type(exc)(f"rho = {rho:g}: {exc}") from exc
    return QLTRDesign(
        designs=tuple(out),
        rhos=tuple(float(r) for r in rl),
        H=H,
        alpha=float(alpha),
        A=A,
        B=B,
        C=C,
        method=method,
    )
