"""The one engine of the constrained LQR hyperplane (Section 2.4.2): dual Newton over the PSD projection.

Every constrained or least-squares weight in :mod:`dvsc.design` (and
:func:`dvsc.design.nearest_psd_on_hyperplane`) is computed here; there is no
second implementation.

The problem and its dual
------------------------
In metric coordinates ``z`` (:mod:`dvsc.design.weight` explains the metric)
the problem is ``min ||X - Xd||_F  s.t.  X >= 0, <W, X> = c`` with
``W = sym(a b')`` (``a = Phi(alpha)``, ``b = Phi(1/alpha)`` in ``z``) and
``c = -R``. With ``X(lam) = Proj_PSD(Xd - lam W)`` (eigendecomposition,
negative eigenvalues set to zero) the dual function is concave with
derivative ``r(lam) = <W, X(lam)> - c`` (Danskin). The projection onto a
closed convex set is firmly non-expansive,
``<P(U) - P(V), U - V> >= ||P(U) - P(V)||^2``; with ``U - V = (lam2 - lam1) W``
this gives ``(lam2 - lam1)(r(lam1) - r(lam2)) >= ||X(lam1) - X(lam2)||^2``:
``r`` is non-increasing and ``||W||^2``-Lipschitz, and wherever ``r`` is
flat ``X(lam)`` does not move (the primal solution is unique). The root of
``r`` is found by a safeguarded semismooth Newton iteration inside a bracket
with bisection fallback. With the eigendecomposition
``Xd - lam W = V diag(d) V'``, ``Wt = V' W V`` and ``P = {i : d_i > 0}``,
``N`` the rest, the Newton derivative (Loewner divided differences of
``max(., 0)``) is::

    r'(lam) = -( sum_{i,j in P} Wt_ij^2 + 2 sum_{i in P, j in N} d_i / (d_i - d_j) Wt_ij^2 ),

and since ``W = U diag(s) U'`` has rank ``r`` (2 for the LQR constraint:
``sym(a b') = u1 u1' - u2 u2'``, ``u1, u2 = (a +- b)/2``), ``Wt`` is never
formed whole: with ``P = V'U`` its blocks are ``P diag(s) P'``, so each step
costs one symmetric eigendecomposition and a few ``n x r`` products.

Feasibility: some ``X >= 0`` has ``<W, X> = c < 0`` iff ``W`` has a negative
eigenvalue. ``sym(a b')`` has eigenvalues ``(a'b +- |a||b|)/2`` (closed
form), so the problem is infeasible only when ``b`` is a positive multiple
of ``a``; otherwise Slater's condition holds and the dual root exists.

Polish
------
After the root is found, one exact step along the constraint normal inside
the active face of the PSD cone (``least_squares``: along ``W``) restores
``R + w'Qv = 0`` to rounding *in the plant's scaled coordinates*, where it
is evaluated accurately (the metric coordinates have condition number
``cond(Ctrb)``, about 1e4 on the thesis plant).

Engine
------
One implementation, in numpy and direct LAPACK calls
(:mod:`dvsc.design._lapack`). At these sizes the cost is Python-level
dispatch, so what does not depend on ``Qd`` and ``R`` lives in :class:`Plant`
and :class:`Constraint` (built once per plant: :func:`dvsc.design.nearest_weight`
keeps the last few, a :class:`dvsc.design.weight.PreparedPlant` one), ``W``
stays factored (``W = U diag(s) U'``, rank 2), the code makes few numpy calls
(``ndarray.dot``: 0.35 us for an 8 x 8 product, ``@`` 0.75 us; raw LAPACK;
Python floats for a handful of scalars, where they give the same numbers),
and a first-order finish saves the last eigendecomposition when it is exact
to rounding: if no eigenvalue of ``Xd - lam W`` can change sign over the
final Newton step ``dl`` (``min |d| >= 2 |dl|``, as ``||W||_2 <= 1``) and the
second-order terms (at most ``dl^2 / (2 min |d|)``) are below the rounding
level, the projection at ``lam + dl`` is the first-order update of the
current eigendecomposition. Eigenvalues at rounding level in the common null
space of ``Xd`` and ``W`` (a rank-deficient ``Qd``, as in Chapter 5) are
inert and left out of that test. On the benchmark's 19 problems this takes
the dual steps from 78 to 68 (the Chapter 5 ones from 2 to 1). A
neighbouring problem's multiplier can start the iteration (``start=``; along
a ``rho`` grid it saved 15 % of the steps on random plants, along ``alpha``
it does not help and the least-squares start is kept). A compiled (numba)
version was measured at 99x cvxpy, but its cold compile took 47-56 s on the
2-core machine under load (the bound asked for is ~5 s), so numpy is the one
engine; ``benchmarks/bench_hyperplane.py`` times it against cvxpy/Clarabel.
"""

from __future__ import annotations

import math
from bisect import bisect_left, bisect_right

import numpy as np

from .._tol import EPS
from ..errors import DesignError, InfeasibleError, InputError, NumericalError
from . import _lapack

__all__ = [
    "Plant",
    "Constraint",
    "scaling",
    "sym_rank2_eigenvalues",
    "dual_newton",
    "face_factor",
    "solve_constrained",
    "solve_least_squares",
    "MAXITER",
    "SINGULAR_RCOND",
]

#: default limit of dual Newton steps (2-9 are typical; bisection needs ~60 for a full bracket)
MAXITER = 200
#: ``zI - A`` with a reciprocal 1-norm condition at or below this is singular for the design:
#: ``Phi(z)`` would carry fewer than ~6 correct digits (eps / 1e-10)
SINGULAR_RCOND = 1e-10
#: reachability basis with a larger 1-norm condition: ``(A, B)`` is not numerically controllable
#: (``Ctrb`` then determines the metric to fewer than 4 digits)
METRIC_COND_MAX = 1e12
#: rounding level of ``r(lam)`` in units of ``n eps (sum |d| + |c|)``: eigenvector and
#: eigenvalue errors of ``eigh`` are ~``n eps ||X(lam)||``; 16 leaves a margin for the sums
_DUAL_ULPS = 16.0
#: a bracket shorter than this many ulps of its ends cannot be split further
_BRACKET_ULPS = 4.0
#: the polish stops when the constraint holds to this many ulps of its magnitude
_POLISH_ULPS = 4.0
#: exact Newton steps of the polish (the constraint is linear: one suffices, a second absorbs rounding)
_POLISH_STEPS = 2
#: ``W`` counts as semidefinite (problem infeasible) within this many ``n eps ||W||``
_FEASIBLE_ULPS = 8.0
#: a one-sided search beyond this multiplier means the constraint is met only asymptotically
_MULTIPLIER_MAX = 1e30
#: eigenvalue ties of ``Xd - lam W`` at ``n eps max|d|`` take the one-sided divided difference 1/2
_TIE_ULPS = 1.0
#: ``sym(a b') = u1 u1' - u2 u2'`` with ``[u1 u2] = [a b] _HALVES`` and signs ``_SIGNS``
_HALVES = np.array([[0.5, 0.5], [0.5, -0.5]])
_SIGNS = np.array([1.0, -1.0])
_IDENTITIES: dict[int, np.ndarray] = {}


def _identity(n: int) -> np.ndarray:
    """A shared read-only ``n x n`` identity (``np.eye`` costs 5 us a call at this size)."""
    eye = _IDENTITIES.get(n)
    if eye is None:
        eye = _IDENTITIES[n] = np.eye(n)
        eye.setflags(write=False)
    return eye


def scaling(A: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Exact power-of-two state scaling ``x = T x_s`` balancing ``[[A, b], [0, 0]]`` (LAPACK gebal).

    Centred so that the geometric mean of ``T`` is a power of two near 1. The
    designs do not depend on the state coordinates, so any exact scaling would
    give the same answer; this one makes the matrices the solvers see
    comparable in size.
    """
    n = A.shape[0]
    M = np.zeros((n + 1, n + 1))
    M[:n, :n] = A
    M[:n, n] = b
    d = _lapack.balance(M)
    dl = [] if d is None else d[:n].tolist()  # (Python floats: cheaper than array reductions at this size)
    if not dl or not 0 < min(dl) <= max(dl) < math.inf:  # pragma: no cover - LAPACK failure
        return np.ones(n)
    # gebal's factors are powers of two already; centre them by a power of two
    return d[:n] * 2.0 ** -round(sum(map(math.log2, dl)) / n)


def sym_rank2_eigenvalues(a: np.ndarray, b: np.ndarray, gram: tuple[float, float, float] | None = None) -> tuple[float, float]:
    """The two nonzero eigenvalues ``(a'b -+ |a||b|)/2`` of ``sym(a b') = (a b' + b a')/2``, smaller first.

    Closed form, accurate to ``~n eps |a||b|`` absolutely (as ``eigh`` of the
    formed matrix would be): near ``b`` a positive multiple of ``a`` the
    smaller one is at rounding level, which the feasibility test allows for.
    ``gram`` may pass ``(a'a, a'b, b'b)``.
    """
    aa, ab, bb = (float(a @ a), float(a @ b), float(b @ b)) if gram is None else gram
    root = math.sqrt(aa * bb)
    return (ab - root) / 2, (ab + root) / 2


class Plant:
    """The single-input plant in scaled and metric coordinates (everything that depends on ``A, b`` only).

    ``x = T x_s`` (exact scaling) and ``x_s = L_s z`` (metric basis:
    ``[b, A b, ..., A^{n-1} b]`` scaled by a power of two for
    ``metric="reachability"``, ``diag(1/T)`` for ``metric="given"``), so
    ``x = L z`` with ``L = T L_s``; ``cond`` is the 1-norm condition of
    ``L_s``. Constraints are cached per ``alpha`` (:meth:`constraint`).
    """

    __slots__ = ("n", "T", "TT", "A_s", "b_s", "norm1", "metric", "L_s", "L", "L_inv", "cond", "_alphas")

    def __init__(self, A: np.ndarray, b: np.ndarray, metric: str) -> None:
        self.n = n = A.shape[0]
        self.metric = metric
        self.T = T = scaling(A, b)
        self.TT = T[:, None] * T
        self.A_s = A_s = A * ((1.0 / T)[:, None] * T)
        self.b_s = b / T
        # (dlange: the same column sums as abs(A_s).sum(0).max(), in 0.9 us against 2.3 us, measured)
        self.norm1 = float(_lapack.dlange("1", A_s))
        if metric == "reachability":
            L = self.L_s = self._krylov()
            f, piv, info = _lapack.dgetrf(L)
            rc = 0.0 if info else _lapack.rcond(f, float(abs(L).sum(0).max()))  # (numpy's sum: cond as before)
            self.cond = 1.0 / rc if rc > 0 else np.inf
            if not self.cond < METRIC_COND_MAX:
                raise DesignError(
                    f"(A, B) is not (numerically) controllable: the reachability matrix has condition number "
                    f"{self.cond:.2e} in scaled coordinates, so the reachability metric is undefined; use "
                    f"metric='given' (Frobenius in the given coordinates) or remove the uncontrollable modes"
                )
            self.L_inv = _lapack.lu_inverse(f, piv)
        else:
            self.L_s = np.diag(1.0 / T)
            self.L_inv = np.diag(T)
            self.cond = float(T.max() / T.min())
        self.L = self.L_s * T[:, None]
        self._alphas: dict[tuple[float, float], Constraint] = {}

    def _krylov(self) -> np.ndarray:
        n, A_s, b_s = self.n, self.A_s, self.b_s
        L = np.empty((n, n), order="F")  # contiguous columns to write into, and what LAPACK takes
        # input scaling by a power of two: exact, and leaves the argmin unchanged
        np.multiply(b_s, 2.0 ** -round(math.log2(float(b_s.dot(b_s))) / 2), out=L[:, 0])
        for k in range(1, n):
            np.dot(A_s, L[:, k - 1], out=L[:, k])
        return L

    def constraint(self, alpha: float, rcond_min: float = SINGULAR_RCOND) -> "Constraint":
        """The eigenvalue constraint at ``alpha`` (cached)."""
        key = (alpha, rcond_min)
        con = self._alphas.get(key)
        if con is None:
            if len(self._alphas) >= 256:  # (a plant may be cached: bounded)
                self._alphas.clear()
            con = self._alphas[key] = Constraint(self, alpha, rcond_min)
        return con

    def metric_weight(self, Qd: np.ndarray) -> np.ndarray:
        """``Xd = L_s' (T Qd T) L_s``, symmetrised."""
        L_s = self.L_s
        Xd = L_s.T.dot(Qd * self.TT).dot(L_s)
        return 0.5 * (Xd + Xd.T)


def _phi(plant: Plant, z: float, name: str, rcond_min: float) -> np.ndarray:
    """``(z I - A_s)^-1 b_s``, refusing a (numerically) singular ``z I - A_s``.

    The condition estimate uses ``||A_s||_1 + |z| >= ||z I - A_s||_1``: it can
    only make the test stricter, and only where ``A_s`` is close to ``z I``.
    """
    f, piv, info = _lapack.dgetrf(z * _identity(plant.n) - plant.A_s)
    rc = 0.0 if info else _lapack.rcond(f, plant.norm1 + abs(z))
    if rc <= rcond_min:
        gap = float(np.min(np.abs(_lapack.eigvals(plant.A_s) - z)))
        raise InputError(
            f"{name} = {z:.12g} is an eigenvalue of A (|z - lambda(A)| / ||A|| = "
            f"{gap / max(plant.norm1, abs(z)):.2e}; zI - A has reciprocal condition {rc:.2e} in scaled "
            f"coordinates); Phi(z) = (zI - A)^-1 B is not defined there, so the preset-eigenvalue LQR "
            f"design does not apply: choose another alpha"
        )
    return _lapack.lu_solve(f, piv, plant.b_s)


class Constraint:
    """``R + Phi(1/alpha)' Q Phi(alpha) = 0`` for one plant and ``alpha``: ``<W, X> = -R`` in ``z``.

    ``vs, ws`` are ``Phi(alpha), Phi(1/alpha)`` in scaled coordinates (``avs, aws``: absolute values),
    ``VW_s`` those two columns, ``VW_z`` the same in metric coordinates, ``w_norm = ||W||_F`` for
    ``W = sym(vz wz')``, ``U`` the factor of ``W / ||W||_F = U diag(1, -1) U'`` and ``W_hat`` that matrix.
    """

    __slots__ = ("plant", "alpha", "vs", "ws", "avs", "aws", "VW_s", "VW_z", "AB", "U", "W_hat", "w_norm", "_gram")

    def __init__(self, plant: Plant, alpha: float, rcond_min: float = SINGULAR_RCOND) -> None:
        self.plant, self.alpha = plant, alpha
        VWt = np.empty((2, plant.n))
        VWt[0] = _phi(plant, alpha, "alpha", rcond_min)
        VWt[1] = _phi(plant, 1.0 / alpha, "1/alpha", rcond_min)
        self.vs, self.ws = VWt
        self.avs, self.aws = abs(VWt)
        VW = self.VW_s = VWt.T
        VW_z = self.VW_z = plant.L_inv.dot(VW)
        (aa, ab), (_, bb) = VW_z.T.dot(VW_z).tolist()
        self._gram = aa, ab, bb
        self.w_norm = math.sqrt(0.5 * (aa * bb + ab * ab))  # ||sym(a b')||_F
        self.AB = VW_z * (1.0 / math.sqrt(self.w_norm))  # sym of its columns' product: W / ||W||
        self.U = U = self.AB.dot(_HALVES)
        self.W_hat = (U * _SIGNS).dot(U.T)

    def eigenvalue_bounds(self) -> tuple[float, float]:
        """Smallest and largest eigenvalue of ``W / ||W||_F`` (:func:`sym_rank2_eigenvalues`)."""
        lo, hi = sym_rank2_eigenvalues(self.VW_z[:, 0], self.VW_z[:, 1], self._gram)
        return lo / self.w_norm, hi / self.w_norm

    def infeasible(self, c: float) -> bool:
        """No ``X >= 0`` has ``<W, X> = c`` (``W`` semidefinite of the wrong sign, to rounding)."""
        if c == 0:
            return False
        w_min, w_max = self.eigenvalue_bounds()
        ftol = _FEASIBLE_ULPS * self.plant.n * EPS
        return w_min >= -ftol if c < 0 else w_max <= ftol

    def multiplier_ls(self, Xh: np.ndarray, ch: float) -> float:
        """The least-squares multiplier ``<W_hat, Xh> - ch`` of the normalised problem."""
        AB = self.AB
        return float(AB[:, 0].dot(Xh.dot(AB[:, 1]))) - ch

    def normalised(self, Xd: np.ndarray, c: float) -> tuple[float, np.ndarray, float]:
        """``(s, Xd / s, c / (||W|| s))`` with ``s = max(||Xd||, |c| / ||W||)``."""
        x = Xd.ravel()
        s = max(math.sqrt(float(x.dot(x))), abs(c) / self.w_norm)
        return s, Xd * (1.0 / s), c / (self.w_norm * s)


# --------------------------------------------------------------------------
# the dual Newton iteration
# --------------------------------------------------------------------------


def _derivative(d: np.ndarray, dl: list[float], k: int, P: np.ndarray, s: np.ndarray) -> float:
    """``r'(lam)`` (module docstring) from the eigenvalues ``d`` (ascending, ``d[:k] <= 0 < d[k:]``) and ``P = V'U``.

    ``dl`` is ``d`` as Python floats; ``W = U diag(s) U'``; ``Wt = P diag(s) P'``
    is used blockwise, never formed whole.
    """
    n = d.size
    if k == n:
        return 0.0
    Pp = P[k:]
    Psp = Pp * s
    G = Psp.T.dot(Pp)
    if G.shape == (2, 2):  # ||Pp S Pp'||_F^2 = trace((S Pp'Pp)^2), in Python floats for the rank-2 W
        g0, g1, g2, g3 = G.ravel().tolist()
        s_pp = g0 * g0 + 2.0 * g1 * g2 + g3 * g3
    else:
        s_pp = float(np.vdot(G, G.T))
    if k == 0:
        return -s_pp
    dp = d[k:, None]
    den = dp - d[:k]
    Dm = dp / den
    noise = _TIE_ULPS * n * EPS * max(-dl[0], dl[-1])
    if dl[k] - dl[k - 1] <= noise:  # the smallest d_i - d_j of the (P, N) block (d ascending)
        Dm[den <= noise] = 0.5
    Wpn = Psp.dot(P[:k].T)  # the (P, N) block of Wt
    Wpn *= Wpn
    return -(s_pp + 2.0 * float(Dm.ravel().dot(Wpn.ravel())))  # (np.vdot costs 1.9 us in dispatch here)


def _linear_finish(
    d: np.ndarray, V: np.ndarray, P: np.ndarray, s: np.ndarray, step: float, tol: float
) -> tuple[np.ndarray, np.ndarray] | None:
    """The solution at ``lam + step`` from the eigendecomposition at ``lam``, when first order is exact.

    ``Xh - (lam + step) W`` moves every eigenvalue by at most ``|step|``
    (``||W||_2 <= 1``), eigenvalue ``i`` by at most ``|step| ||P_i||^2``.
    Eigenvalues within ``2|step|`` of zero must be inert: ``|d_i| + |step| ||P_i||^2 <= tol``
    (rounding-level eigenvalues of the common null space of ``Xd`` and ``W``,
    as with a rank-deficient ``Qd``); they are left out. The others cannot
    change sign, and if the second-order terms, at most
    ``step^2 / (2 m)`` with ``m`` their smallest ``|d|``, are below the
    rounding level ``tol``, the projection is the first-order update: basis
    ``V_P + V_N C`` (``C_ij = -step Wt_ij / (d_j - d_i)``) and
    ``E = diag(d_P) - step Wt_PP``. Returns ``(basis, E)`` or None.
    """
    dl = d.tolist()
    n, reach = len(dl), 2.0 * abs(step)
    k0, k1 = bisect_right(dl, -reach), bisect_left(dl, reach)  # (d ascending: searchsorted's answers)
    if k1 == n:
        return None
    if k1 > k0 and P.shape[1] < 8:  # (Python floats, the same operations as numpy's below 8 columns, which
        astep = abs(step)            # sums pairwise from 8: 0.4 us a row against 4 us of small numpy calls)
        if max(abs(di) + astep * sum(p * p for p in row) for di, row in zip(dl[k0:k1], P[k0:k1].tolist())) > tol:
            return None
    elif k1 > k0:
        Pn = P[k0:k1]
        if float((abs(d[k0:k1]) + abs(step) * (Pn * Pn).sum(1)).max()) > tol:
            return None
    m = dl[k1] if k0 == 0 else min(dl[k1], -dl[k0 - 1])
    if not step * step <= m * tol:
        return None
    Psp = P[k1:] * s
    E = Psp.dot(P[k1:].T)
    E *= -step
    E += _identity(n - k1) * d[k1:]
    if k1 == 0:
        return V, E
    Wpn = Psp.dot(P[:k1].T)
    dp = d[k1:, None]
    return V[:, k1:] + V[:, :k1].dot(((-step) * Wpn / (dp - d[:k1])).T), E


def dual_newton(
    Xh: np.ndarray, U: np.ndarray, s: np.ndarray, ch: float, lam: float, maxiter: int = MAXITER,
    W: np.ndarray | None = None,
) -> tuple[float, np.ndarray, np.ndarray, int]:
    """Root of ``r(lam) = <W, Proj_PSD(Xh - lam W)> - ch`` for ``W = U diag(s) U'`` with ``||W||_F = 1``.

    Returns ``(lam, basis, E, iterations)``: the solution is
    ``basis E basis'`` with ``E`` the positive eigenvalues (1-D) of the best
    iterate, or a small positive definite matrix after the first-order finish
    (:func:`_linear_finish`); ``iterations`` counts eigendecompositions.
    ``W`` may pass ``(U * s).dot(U.T)`` formed already.

    Raises
    ------
    InfeasibleError
        The one-sided search passes ``|lam| > 1e30``: the constraint is only
        approached asymptotically.
    """
    n = Xh.shape[0]
    tol_scale = _DUAL_ULPS * n * EPS
    root_n = math.sqrt(n)
    if W is None:
        W = (U * s).dot(U.T)
    abs_ch = abs(ch)
    lo, hi, step = -math.inf, math.inf, 0.0
    best, best_r = None, math.inf  # (lam, d, V, k) of the smallest |r| so far, and that |r|
    it = 0
    dsyevd = _lapack.dsyevd  # (the raw routine: the loop is Python-dispatch bound, see _lapack)
    for it in range(1, maxiter + 1):
        d, V, info = dsyevd(Xh - lam * W)
        if info != 0:
            raise NumericalError(f"symmetric eigendecomposition failed (LAPACK dsyevd info = {info})")
        dl = d.tolist()
        k = bisect_right(dl, 0.0)  # d ascending: d[:k] <= 0 < d[k:]
        P = V.T.dot(U)
        r = float(d[k:].dot((P[k:] * P[k:]).dot(s))) - ch  # <W, X(lam)> - c, X = sum_P d_i v_i v_i'
        ar = abs(r)
        if ar < best_r or best is None:
            best, best_r = (lam, d, V, k), ar
        # rounding level tol = tol_scale (sum|d| + |c|); sum|d| <= sqrt(n) ||Xh - lam W||_F <= sqrt(n) (1 + |lam|)
        # bounds it, and the exact sum is needed only where |r| or the last step come near it
        bound = tol_scale * (root_n * (1.0 + abs(lam)) + abs_ch)
        tol = tol_scale * (sum(map(abs, dl)) + abs_ch) if ar <= bound else None
        if tol is not None and ar <= tol:
            break
        if r > 0:
            lo = lam
        else:
            hi = lam
        if hi - lo < math.inf and hi - lo <= _BRACKET_ULPS * EPS * max(abs(lo), abs(hi)):
            break
        dr = _derivative(d, dl, k, P, s)
        new, step = _next_multiplier(lam, r, dr, lo, hi, step)
        step_ = new - lam
        # a Newton step (not bisection) short enough for first order (dl^2 <= m tol needs at least
        # dl^2 <= max|d| bound): finish it without another eigendecomposition if that is exact
        if dr < 0 and new == lam - r / dr and step_ * step_ <= max(-dl[0], dl[-1]) * bound:
            if tol is None:
                tol = tol_scale * (sum(map(abs, dl)) + abs_ch)
            face = _linear_finish(d, V, P, s, step_, tol)
            if face is not None:
                return new, face[0], face[1], it
        lam = new
    lam, d, V, k = best  # type: ignore[misc]
    return lam, V[:, k:], d[k:], it


def _next_multiplier(lam: float, r: float, dr: float, lo: float, hi: float, step: float) -> tuple[float, float]:
    """Newton step if it stays inside the bracket, else bisection, else a doubling one-sided step."""
    cand = lam - r / dr if dr < 0 else math.nan
    if lo < cand < hi:
        return cand, step
    if math.isfinite(lo) and math.isfinite(hi):
        return 0.5 * (lo + hi), step
    # one-sided: r is 1-Lipschitz (||W|| = 1), so the root is at least |r| away
    step = max(abs(r), 2 * step)
    new = lam + (step if r > 0 else -step)
    if not abs(new) <= _MULTIPLIER_MAX:
        raise InfeasibleError(
            "no finite multiplier solves the constrained problem (the constraint is only approached "
            "asymptotically); the problem is numerically infeasible"
        )
    return new, step


def face_factor(basis: np.ndarray, E: np.ndarray) -> np.ndarray:
    """``F`` with ``F F' = basis E basis'`` (``E`` 1-D: diagonal; else symmetric PSD: Cholesky, or clipped eigenvalues)."""
    if E.ndim == 1:
        return basis * np.sqrt(E)
    chol = _lapack.cholesky(E)
    if chol is not None:
        return basis.dot(chol)
    e, U = _lapack.eigh(0.5 * (E + E.T))
    return basis.dot(U) * np.sqrt(np.maximum(e, 0.0))


def _gram(Z: np.ndarray) -> np.ndarray:
    Q = Z.dot(Z.T)
    return 0.5 * (Q + Q.T)


# --------------------------------------------------------------------------
# the nearest weight, both methods
# --------------------------------------------------------------------------


def solve_constrained(
    con: Constraint, Xd: np.ndarray, R: float, start: float | None = None, maxiter: int = MAXITER
) -> tuple[np.ndarray, float, float, int]:
    """Nearest ``Q >= 0`` on the constraint: ``(Q_s, multiplier, normalised multiplier, iterations)``.

    ``Xd`` is ``L_s' Qd_s L_s``; ``start`` a normalised multiplier to start
    from (a neighbouring problem's), else the least-squares one.

    Raises
    ------
    InfeasibleError
        No ``Q >= 0`` puts ``alpha`` in the closed loop, or the multiplier runs away.
    """
    if con.infeasible(-R):
        raise InfeasibleError(
            f"no positive semidefinite Q satisfies the constraint R + Phi(1/alpha)' Q Phi(alpha) = 0 "
            f"(R = {R:g}): W = sym(Phi(alpha) Phi(1/alpha)') is positive semidefinite, i.e. Phi(1/alpha) "
            f"is a positive multiple of Phi(alpha), and no LQR weight Q >= 0 puts alpha = {con.alpha:g} in "
            f"the closed loop (the least-squares method may still give an indefinite Q)"
        )
    s, Xh, ch = con.normalised(Xd, -R)
    lam0 = con.multiplier_ls(Xh, ch) if start is None else start
    lam, basis, E, it = dual_newton(Xh, con.U, _SIGNS, ch, lam0, maxiter, con.W_hat)
    return _polish_face(con, basis, E * s, R), lam * s / con.w_norm, lam, it


def _polish_face(con: Constraint, Vp: np.ndarray, E: np.ndarray, R: float) -> np.ndarray:
    """``Q_s = Zb E Zb'`` on the face of the solution, ``E`` moved along ``Vp' W Vp`` until ``R + w'Qv = 0``.

    ``Vp`` spans the active eigenspace (metric coordinates) and ``E`` is the
    solution there (1-D: diagonal); ``Zb = L_s^-T Vp`` maps the face to
    scaled coordinates, where the constraint ``R + b'E a = 0``
    (``a, b = Zb' vs, Zb' ws``) is evaluated accurately. The constraint is
    linear in ``E``, so one exact step along ``M = Vp' W Vp`` fixes it; a
    step that would leave the PSD cone (no Cholesky factor) is not taken.
    """
    if Vp.shape[1] == 0:
        return np.zeros((con.plant.n, con.plant.n))
    Zb = con.plant.L_inv.T.dot(Vp)
    ab = Zb.T.dot(con.VW_s)
    a, b = ab[:, 0], ab[:, 1]
    diagonal = E.ndim == 1
    Ea = E * a if diagonal else E.dot(a)
    delta = R + float(b.dot(Ea))
    tol = _POLISH_ULPS * EPS * (R + float(abs(b).dot(abs(Ea) if diagonal else abs(E).dot(abs(a)))))
    if abs(delta) <= tol:
        return _gram(face_factor(Zb, E))
    al_be = Vp.T.dot(con.VW_z)
    al, be = al_be[:, 0], al_be[:, 1]
    dD = 0.5 * (float(b.dot(al)) * float(be.dot(a)) + float(b.dot(be)) * float(al.dot(a)))  # b' M a
    if dD == 0 or not math.isfinite(dD):
        return _gram(face_factor(Zb, E))
    M = al_be.dot(al_be[:, ::-1].T)
    M = 0.25 * (M + M.T)  # sym(al be')
    if diagonal:
        E = _identity(E.size) * E
    factor = None
    for _ in range(_POLISH_STEPS):
        E_new = E - (delta / dD) * M
        chol = _lapack.cholesky(E_new)
        if chol is None:
            break  # the step would leave the face: keep the last (still PSD) solution
        E, factor = E_new, Zb.dot(chol)
        delta = R + float(b.dot(E.dot(a)))
        if abs(delta) <= tol:
            break
    return _gram(face_factor(Zb, E) if factor is None else factor)


def solve_least_squares(con: Constraint, Xd: np.ndarray, R: float) -> tuple[np.ndarray, float, float]:
    """Nearest symmetric ``Q`` on the constraint (closed form): ``(Q_s, multiplier, normalised multiplier)``."""
    s, Xh, ch = con.normalised(Xd, -R)
    lam = con.multiplier_ls(Xh, ch)
    W = con.AB @ con.AB[:, ::-1].T  # a b' + b a' = 2 W_hat
    X = (Xh - (0.25 * lam) * (W + W.T)) * s
    Li = con.plant.L_inv
    Q_s = Li.T @ X @ Li
    Q_s = 0.5 * (Q_s + Q_s.T)
    # the z-problem is solved to rounding relative to ||Xd||, and mapping back through L_s^-1
    # (condition number cond(L_s)) loses more; exact steps along the constraint normal
    # (D_s = sym(vt wt')) restore R + w'Qv = 0 to rounding in the scaled coordinates
    vw_t = Li.T @ con.VW_z
    vt, wt = vw_t[:, 0], vw_t[:, 1]
    vs, ws = con.vs, con.ws
    dD = 0.5 * (float(ws @ vt) * float(wt @ vs) + float(ws @ wt) * float(vt @ vs))
    for _ in range(_POLISH_STEPS):
        delta = R + float(ws @ (Q_s @ vs))
        if abs(delta) <= _POLISH_ULPS * EPS * (R + float(abs(ws) @ (abs(Q_s) @ abs(vs)))):
            break
        if dD == 0 or not math.isfinite(dD):
            break
        Q_s = Q_s - (delta / dD) * 0.5 * (np.multiply.outer(vt, wt) + np.multiply.outer(wt, vt))
    return Q_s, lam * s / con.w_norm, lam
