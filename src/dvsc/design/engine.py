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
(:mod:`dvsc.design._lapack`). At the sizes of these problems (``n`` of a
few to a few tens) the cost is Python-level dispatch, not arithmetic: an
8 x 8 ``dsyevd`` is ~5 us, and every other numpy call 0.3-1 us. So
everything that does not depend on ``Qd`` and ``R`` lives in :class:`Plant`
and :class:`Constraint` (built once per call, or once per grid through
:class:`dvsc.design.weight.PreparedPlant`), ``W`` stays in factored form
(``W = U diag(s) U'``, rank 2), and the code is written for few calls:
``ndarray.dot`` instead of the ``@`` operator (0.3 us against 0.8-0.9 us for
an 8 x 8 product: ``matmul`` is a generalised ufunc with its own dispatch),
Python floats for scalars and lists for the sorted eigenvalues, ``dgesv``
for factor-and-solve in one call, ``dsyevd`` called without a wrapper, and
reductions (``sum``, ``max``: ~1 us each) replaced by dot products. A
first-order finish saves the last eigendecomposition when it is exact to
rounding: if no eigenvalue of ``Xd - lam W`` can change sign over the final
Newton step ``dl`` (``min |d| >= 2 |dl|``, as ``||W||_2 <= 1``) and the
second-order terms (at most ``dl^2 / (2 min |d|)``) are below the rounding
level, the projection at ``lam + dl`` is the first-order update of the
current eigendecomposition. Eigenvalues at rounding level in the common null
space of ``Xd`` and ``W`` (a rank-deficient ``Qd``, as in Chapter 5) are
inert and left out of that test. On the benchmark's 19 problems this takes
the dual steps from 78 to 68 (the Chapter 5 ones from 2 to 1). A
neighbouring problem's multiplier can start the iteration (``start=``;
along a ``rho`` grid it saved 15 % of the steps on random plants, along
``alpha`` it does not help and the least-squares start is kept). A compiled
(numba) version of the whole computation was measured at 99x cvxpy, but its
cold compile took 47-56 s on the 2-core machine under load (the bound asked
for is ~5 s), so numpy is the one engine; ``benchmarks/bench_hyperplane.py``
times it against cvxpy/Clarabel.
"""

from __future__ import annotations

import math
from bisect import bisect_left, bisect_right

import numpy as np

from .._tol import EPS
from ..errors import DesignError, InfeasibleError, InputError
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
#: exact Newton steps of the least-squares polish (the constraint is linear: one suffices, a second absorbs rounding)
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
#: up to this many (P, N) eigenvalue pairs the Newton derivative of a rank-2 ``W`` is summed in Python floats
#: (:func:`_rank2_derivative`); beyond, numpy's per-call cost is amortised (12 states, 36 pairs: 6.6 us in
#: Python against 8.7 us in numpy, measured)
_PAIRS_PY = 64
_IDENTITIES: dict[int, np.ndarray] = {}
_ONES: dict[int, np.ndarray] = {}
_dsyevd, _dgebal, _dgetrf, _dgetri, _dgesv, _dlange = (
    _lapack.dsyevd, _lapack.dgebal, _lapack.dgetrf, _lapack.dgetri, _lapack.dgesv, _lapack.dlange)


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
    comparable in size. (The same numbers as
    :func:`dvsc.lti.scaling.state_scaling_unchecked` ``(A, b[:, None])``, in
    5 us against its 22 us, measured: that one serves complex data and output
    matrices too.)
    """
    return _balanced(A, b)[0]


def _balanced(A: np.ndarray, b: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """``(T, A_s, b_s)``: :func:`scaling` and the scaled ``T^-1 A T``, ``T^-1 b`` (exact: powers of two).

    ``A_s`` is the block gebal returns balanced (the same numbers as
    ``A * outer(1/T, T)``: every factor is a power of two), copied to C order
    (a product with the strided view costs 0.5 us against 0.3 us).
    """
    n = A.shape[0]
    M = np.zeros((n + 1, n + 1))
    M[:n, :n] = A
    M[:n, n] = b
    Mb, _, _, d, info = _dgebal(M, permute=0, scale=1)
    dl = d.tolist()  # (Python floats: cheaper than array reductions at this size)
    del dl[n:]
    if info or not 0 < min(dl) <= max(dl) < math.inf:  # pragma: no cover - LAPACK failure
        return np.ones(n), A.copy(), b.copy()
    # gebal's factors are powers of two already; centre them by a power of two
    c = 2.0 ** -round(sum(map(math.log2, dl)) / n)
    # Mb[:n, n] = b_i d_n / d_i and b_s = b_i / (c d_i)
    return d[:n] * c, Mb[:n, :n].copy(), Mb[:n, n] * (1.0 / (c * float(d[n])))


def sym_rank2_eigenvalues(a: np.ndarray | None, b: np.ndarray | None,
                          gram: tuple[float, float, float] | None = None) -> tuple[float, float]:
    """The two nonzero eigenvalues ``(a'b -+ |a||b|)/2`` of ``sym(a b') = (a b' + b a')/2``, smaller first.

    Closed form, accurate to ``~n eps |a||b|`` absolutely (as ``eigh`` of the
    formed matrix would be): near ``b`` a positive multiple of ``a`` the
    smaller one is at rounding level, which the feasibility test allows for.
    ``gram`` may pass ``(a'a, a'b, b'b)`` (``a, b`` are then not used).
    """
    aa, ab, bb = (float(a.dot(a)), float(a.dot(b)), float(b.dot(b))) if gram is None else gram  # type: ignore[union-attr]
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
        self.T, self.A_s, self.b_s = T, A_s, b_s = _balanced(A, b)
        self.TT = T[:, None] * T
        self.norm1 = float(_dlange("1", A_s))
        self._alphas: dict[tuple[float, float], Constraint] = {}
        if metric != "reachability":
            self.L_s = np.diag(1.0 / T)
            self.L = _identity(n).copy()
            self.L_inv = np.diag(T)
            self.cond = float(T.max() / T.min())
            return
        # the Krylov basis [b_s, A_s b_s, ...], times a power of two (exact, and leaves the argmin
        # unchanged); Fortran-ordered, as LAPACK takes it
        v = b_s * 2.0 ** -round(math.log2(float(b_s.dot(b_s))) / 2)
        cols = [v]
        for _ in range(1, n):
            v = A_s.dot(v)
            cols.append(v)
        self.L_s = L = np.array(cols).T
        self.L = L * T[:, None]
        f, piv, info = _dgetrf(L)
        L_inv, info = _dgetri(f, piv) if info == 0 else (None, 1)
        # the exact 1-norm condition from the inverse the metric needs anyway (two dlange calls cost
        # less than dgecon's estimate, which can only be smaller)
        self.cond = math.inf if info else float(_dlange("1", L)) * float(_dlange("1", L_inv))
        if not self.cond < METRIC_COND_MAX:
            raise DesignError(
                f"(A, B) is not (numerically) controllable: the reachability matrix has condition number "
                f"{self.cond:.2e} in scaled coordinates, so the reachability metric is undefined; use "
                f"metric='given' (Frobenius in the given coordinates) or remove the uncontrollable modes"
            )
        self.L_inv = L_inv

    def constraint(self, alpha: float, rcond_min: float = SINGULAR_RCOND) -> "Constraint":
        """The eigenvalue constraint at ``alpha`` (cached)."""
        key = (alpha, rcond_min)
        con = self._alphas.get(key)
        if con is None:
            con = self._alphas[key] = Constraint(self, alpha, rcond_min)
        return con

    def metric_weight(self, Qd: np.ndarray) -> np.ndarray:
        """``Xd = L' Qd L`` (``= L_s' (T Qd T) L_s`` exactly: ``T`` is powers of two), symmetrised."""
        L = self.L
        Xd = L.T.dot(Qd).dot(L)
        Xd += Xd.T
        Xd *= 0.5
        return Xd


def _singular(plant: Plant, z: float, name: str, rc: float) -> InputError:
    """The error for ``z I - A`` (numerically) singular (see :class:`Constraint`)."""
    gap = float(np.min(np.abs(_lapack.eigvals(plant.A_s) - z)))
    return InputError(
        f"{name} = {z:.12g} is an eigenvalue of A (|z - lambda(A)| / ||A|| = "
        f"{gap / max(plant.norm1, abs(z)):.2e}; zI - A has reciprocal condition {rc:.2e} in scaled "
        f"coordinates); Phi(z) = (zI - A)^-1 B is not defined there, so the preset-eigenvalue LQR "
        f"design does not apply: choose another alpha"
    )


class Constraint:
    """``R + Phi(1/alpha)' Q Phi(alpha) = 0`` for one plant and ``alpha``: ``<W, X> = -R`` in ``z``.

    ``vs, ws`` are ``Phi(alpha), Phi(1/alpha)`` in scaled coordinates and
    ``VW_s`` those two columns (``VWt`` the rows), ``VW_z`` the same in metric coordinates,
    ``w_norm = ||W||_F`` for ``W = sym(vz wz')``, ``U`` the factor of
    ``W / ||W||_F = U diag(1, -1) U'`` and ``W_hat`` that matrix.
    """

    __slots__ = ("plant", "alpha", "vs", "ws", "VWt", "VW_s", "VW_z", "AB", "U", "W_hat", "w_norm", "_gram")

    def __init__(self, plant: Plant, alpha: float, rcond_min: float = SINGULAR_RCOND) -> None:
        self.plant, self.alpha = plant, alpha
        VWt = self.VWt = np.empty((2, plant.n))
        eye, A_s, b_s = _identity(plant.n), plant.A_s, plant.b_s
        for row, z, name in ((0, alpha, "alpha"), (1, 1.0 / alpha, "1/alpha")):
            # Phi(z) = (z I - A_s)^-1 b_s, refused where z I - A_s is (numerically) singular: reciprocal
            # condition 1 / (||z I - A_s||_1 ||(z I - A_s)^-1||_1) from the inverse (exact, and cheaper here
            # than LAPACK's estimate, which can only be larger), with ||A_s||_1 + |z| >= ||z I - A_s||_1
            # (that can only make the test stricter, and only where A_s is close to z I)
            M = eye * z
            M -= A_s
            f, piv, VWt[row], info = _dgesv(M, b_s)
            inv, info = _dgetri(f, piv) if info == 0 else (None, 1)
            rc = 0.0 if info else 1.0 / ((plant.norm1 + abs(z)) * float(_dlange("1", inv)))
            if not rc > rcond_min:
                raise _singular(plant, z, name, rc)
        self.vs, self.ws = VWt
        self.VW_s = VWt.T
        VW_z = self.VW_z = plant.L_inv.dot(self.VW_s)
        (aa, ab), (_, bb) = VW_z.T.dot(VW_z).tolist()
        self._gram = aa, ab, bb
        self.w_norm = math.sqrt(0.5 * (aa * bb + ab * ab))  # ||sym(a b')||_F
        self.AB = VW_z * (1.0 / math.sqrt(self.w_norm))  # sym of its columns' product: W / ||W||
        self.U = U = self.AB.dot(_HALVES)
        self.W_hat = (U * _SIGNS).dot(U.T)

    def eigenvalue_bounds(self) -> tuple[float, float]:
        """Smallest and largest eigenvalue of ``W / ||W||_F`` (:func:`sym_rank2_eigenvalues`)."""
        lo, hi = sym_rank2_eigenvalues(None, None, self._gram)  # type: ignore[arg-type]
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

    ``dl`` is ``d`` as Python floats; ``W = U diag(s) U'`` with ``s = +-1``
    (the signs of its eigenvalues; :func:`dual_newton` normalises ``W``);
    ``Wt = P diag(s) P'`` is used blockwise, never formed whole.
    """
    n = len(dl)
    if k == n:
        return 0.0
    Pp = P[k:]
    G = Pp.T.dot(Pp)  # ||Pp S Pp'||_F^2 = trace((S G)^2), G = Pp'Pp
    if G.shape == (2, 2):  # the rank-2 W, in Python floats
        (g0, g1), (_, g3) = G.tolist()
        s0, s1 = s.tolist()
        s_pp = g0 * g0 + 2.0 * (s0 * s1) * (g1 * g1) + g3 * g3
    else:
        SG = G * s
        s_pp = float(SG.ravel().dot(SG.T.ravel()))
    if k == 0:
        return -s_pp
    dp = d[k:, None]
    den = dp - d[:k]
    Dm = dp / den
    noise = _TIE_ULPS * n * EPS * max(-dl[0], dl[-1])
    if dl[k] - dl[k - 1] <= noise:  # the smallest d_i - d_j of the (P, N) block (d ascending)
        Dm[den <= noise] = 0.5
    Wpn = (Pp * s).dot(P[:k].T)  # the (P, N) block of Wt
    Wpn *= Wpn
    return -(s_pp + 2.0 * float(Dm.ravel().dot(Wpn.ravel())))


def _rank2_derivative(dl: list[float], Pa: list[float], Pb: list[float], k: int, g: tuple[float, float, float],
                      s0: float, s1: float) -> float:
    """:func:`_derivative` for a rank-2 ``W`` in Python floats (``Pa, Pb`` the columns of ``P``, ``g`` its sums).

    ``g = (sum a_i^2, sum a_i b_i, sum b_i^2)`` over ``i in P`` (rows ``[a_i, b_i]`` of
    ``P``), so ``||Wt_PP||_F^2 = g0^2 + 2 s0 s1 g1^2 + g3^2``; the ``(P, N)`` block is
    summed pair by pair. For the sizes this engine sees this is 2-3 times
    faster than the numpy form (8 states: 2.3-4 us against 7.7-8.4 us, measured);
    :func:`dual_newton` sums the same terms inline when no eigenvalues tie, and
    uses the numpy form above :data:`_PAIRS_PY` pairs.
    """
    n = len(dl)
    if k == n:
        return 0.0
    g0, g1, g3 = g
    s_pp = g0 * g0 + 2.0 * (s0 * s1) * (g1 * g1) + g3 * g3
    if k == 0:
        return -s_pp
    negative = list(zip(dl[:k], Pa[:k], Pb[:k]))
    cross = 0.0
    noise = _TIE_ULPS * n * EPS * max(-dl[0], dl[-1])
    for di, a, b in zip(dl[k:], Pa[k:], Pb[k:]):
        for dj, aj, bj in negative:
            t = s0 * (a * aj) + s1 * (b * bj)
            den = di - dj
            # ties: the one-sided divided difference 1/2 (as _derivative)
            cross += (0.5 if den <= noise else di / den) * (t * t)
    return -(s_pp + 2.0 * cross)


def dual_newton(
    Xh: np.ndarray, U: np.ndarray, s: np.ndarray, ch: float, lam: float, maxiter: int = MAXITER,
    W: np.ndarray | None = None,
) -> tuple[float, np.ndarray, np.ndarray, int]:
    """Root of ``r(lam) = <W, Proj_PSD(Xh - lam W)> - ch`` for ``W = U diag(s) U'`` with ``||W||_F = 1``.

    ``s`` holds the signs (+-1) of ``W``'s nonzero eigenvalues; ``W`` may be
    passed formed. Returns ``(lam, basis, E, iterations)``: the solution is
    ``basis diag(E) basis'`` (``E`` the positive eigenvalues of the best
    iterate); ``iterations`` counts eigendecompositions.

    Raises
    ------
    InfeasibleError
        The one-sided search passes ``|lam| > 1e30``: the constraint is only
        approached asymptotically.
    NumericalError
        LAPACK's symmetric eigensolver failed.
    """
    n = Xh.shape[0]
    tol_scale = _DUAL_ULPS * n * EPS
    # rounding level tol = tol_scale (sum|d| + |c|); sum|d| <= sqrt(n) ||Xh - lam W||_F <= sqrt(n) (1 + |lam|)
    # bounds it (bound0 + bound1 |lam|), and the exact sum is needed only where |r| comes near it
    bound1 = tol_scale * math.sqrt(n)
    bound0 = bound1 + tol_scale * abs(ch)
    tie_scale = _TIE_ULPS * n * EPS
    if W is None:
        W = (U * s).dot(U.T)
    sl = s.tolist()
    # a rank-2 W with one eigenvalue of each sign (every LQR constraint): r and r' in Python floats,
    # with Wt_ij = sign (a_i a_j - b_i b_j) for the rows [a_i, b_i] of P = V'U
    fast = len(sl) == 2 and sl[0] == -sl[1]
    sign = sl[0]
    lo, hi, step = -math.inf, math.inf, 0.0
    best: tuple | None = None
    prev: tuple | None = None
    it = 0
    for it in range(1, maxiter + 1):
        M = W * -lam
        M += Xh  # Xh - lam W, rounded the same way
        d, V, info = _dsyevd(M)
        if info:
            raise _lapack.eigh_failed(info)
        dl = d.tolist()
        k = bisect_right(dl, 0.0)  # d ascending: d[:k] <= 0 < d[k:]
        P = V.T.dot(U)
        pairs = False
        if fast:  # <W, X(lam)> = sum_P d_i Wt_ii, the sums of P_P'P_P and the (P, N) sum of r' in one pass
            Pf = P.ravel().tolist()
            rw = g0 = g1 = g3 = cross = 0.0
            pairs = 0 < k < n and k * (n - k) <= _PAIRS_PY and dl[k] - dl[k - 1] > tie_scale * max(-dl[0], dl[-1])
            if pairs and k == 1:  # the common case: one nonpositive eigenvalue
                d0, a0, b0 = dl[0], Pf[0], Pf[1]
                for di, a, b in zip(dl[1:], Pf[2::2], Pf[3::2]):
                    aa, bb = a * a, b * b
                    rw += di * (aa - bb)
                    g0 += aa
                    g1 += a * b
                    g3 += bb
                    t = a * a0 - b * b0
                    cross += di * (t * t / (di - d0))
            else:
                negative = list(zip(dl[:k], Pf[0:2 * k:2], Pf[1:2 * k:2])) if pairs else ()
                for di, a, b in zip(dl[k:], Pf[2 * k::2], Pf[2 * k + 1::2]):
                    aa, bb = a * a, b * b
                    rw += di * (aa - bb)
                    g0 += aa
                    g1 += a * b
                    g3 += bb
                    if pairs:
                        acc = 0.0
                        for dj, aj, bj in negative:
                            t = a * aj - b * bj
                            acc += t * t / (di - dj)
                        cross += di * acc
            r = sign * rw - ch
        else:
            Pp = P[k:]
            r = float(d[k:].dot((Pp * Pp).dot(s))) - ch  # <W, X(lam)> - c, X = sum_P d_i v_i v_i'
        if best is None or abs(r) < abs(best[0]):
            best = (r, lam, d, V, k)
        if abs(r) <= bound0 + bound1 * abs(lam) and abs(r) <= tol_scale * (sum(map(abs, dl)) + abs(ch)):
            break
        if r > 0:
            lo = lam
        else:
            hi = lam
        if hi - lo <= _BRACKET_ULPS * EPS * max(abs(lo), abs(hi)):  # (inf - finite is never below)
            break
        if pairs:
            dr = -(g0 * g0 - 2.0 * (g1 * g1) + g3 * g3 + 2.0 * cross)
        elif fast and k * (n - k) <= _PAIRS_PY:
            dr = _rank2_derivative(dl, Pf[::2], Pf[1::2], k, (g0, g1, g3), sign, -sign)
        else:
            dr = _derivative(d, dl, k, P, s)
        new, step = _next_multiplier(lam, r, dr, lo, hi, step)
        if prev is not None and dr < 0 and new == lam - r / dr and prev[3] == k:
            # two Newton points on one smooth piece (same active set): the cubic Hermite model of the
            # inverse lam(r) through both is a higher-order step (fewer eigendecompositions, module docstring)
            cand = _hermite_root(prev[0], prev[1], prev[2], lam, r, dr)
            if lo < cand < hi:
                new = cand
        prev = (lam, r, dr, k) if dr < 0 else None
        lam = new
    _, lam, d, V, k = best  # type: ignore[misc]
    return lam, V[:, k:], d[k:], it


def _hermite_root(l0: float, r0: float, d0: float, l1: float, r1: float, d1: float) -> float:
    """``lam(0)`` for the cubic Hermite interpolant of the inverse function ``lam(r)``.

    Through ``(r0, l0)`` and ``(r1, l1)`` with slopes ``1/d0``, ``1/d1``
    (``d = r'(lam) < 0``); exact when ``lam(r)`` is a cubic. NaN when
    ``r0 == r1``.
    """
    h = r1 - r0
    if h == 0:
        return math.nan
    t = -r0 / h
    t2 = t * t
    t3 = t2 * t
    return ((2.0 * t3 - 3.0 * t2 + 1.0) * l0 + (t3 - 2.0 * t2 + t) * (h / d0)
            + (3.0 * t2 - 2.0 * t3) * l1 + (t3 - t2) * (h / d1))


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
    """``F`` with ``F F' = basis diag(E) basis'`` (``E`` the positive eigenvalues of :func:`dual_newton`)."""
    return basis * np.sqrt(E)


def _gram(Z: np.ndarray) -> np.ndarray:
    """``Z Z'``, exactly symmetric (numpy computes ``Z.dot(Z.T)`` with BLAS ``syrk`` and mirrors it)."""
    return Z.dot(Z.T)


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
    E *= s
    return _polish_face(con, basis, E, R), lam * s / con.w_norm, lam, it


def _polish_face(con: Constraint, Vp: np.ndarray, E: np.ndarray, R: float) -> np.ndarray:
    """``Q_s = Zb E Zb'`` on the face of the solution, ``E`` moved along ``sym(a b')`` until ``R + w'Qv = 0``.

    ``Vp`` spans the active eigenspace (metric coordinates) and ``E`` (1-D)
    is the solution there; ``Zb = L_s^-T Vp`` maps the face to scaled
    coordinates, where the constraint ``R + b'E a = 0`` (``a, b = Zb' vs,
    Zb' ws``) is evaluated accurately. The constraint is linear in ``E`` with
    gradient ``sym(a b')`` (``= Vp' W Vp`` up to the rounding of ``L_s^-1``),
    so one exact step along it fixes it (on the benchmark's problems and 200
    random ones the residual was within :data:`_POLISH_ULPS` after it every
    time); a step that would leave the PSD cone (no Cholesky factor) is not taken.
    """
    k = Vp.shape[1]
    if k == 0:
        return np.zeros((con.plant.n, con.plant.n))
    Zb = con.plant.L_inv.T.dot(Vp)
    ab = con.VWt.dot(Zb)
    a, b = ab  # Zb' vs, Zb' ws
    Ea = E * a
    delta = R + float(b.dot(Ea))
    if abs(delta) <= _POLISH_ULPS * EPS * (R + float(abs(b).dot(abs(Ea)))):
        return _gram(Zb * np.sqrt(E))
    (aa, a_b), (_, bb) = ab.dot(ab.T).tolist()
    dD = 0.5 * (a_b * a_b + aa * bb)  # b' sym(a b') a
    if dD == 0 or not math.isfinite(dD):
        return _gram(Zb * np.sqrt(E))
    E_new = a[:, None] * b
    E_new += E_new.T
    E_new *= -0.5 * delta / dD  # - (delta / dD) sym(a b')
    E_new.ravel()[:: k + 1] += E
    chol = _lapack.cholesky(E_new)
    if chol is None:  # the step would leave the face: keep the (PSD) solution as it is
        return _gram(Zb * np.sqrt(E))
    return _gram(Zb.dot(chol))


def constraint_residual(con: Constraint, Q_s: np.ndarray, R: float) -> float:
    """``|R + ws' Q_s vs| / (R + |ws|' |Q_s| |vs|)``: the constraint's relative residual in scaled coordinates."""
    VWt = con.VWt
    aV = abs(VWt)
    return (abs(R + float(Q_s.dot(VWt[0]).dot(VWt[1])))
            / (R + float(abs(Q_s).dot(aV[0]).dot(aV[1]))))


def solve_least_squares(con: Constraint, Xd: np.ndarray, R: float) -> tuple[np.ndarray, float, float]:
    """Nearest symmetric ``Q`` on the constraint (closed form): ``(Q_s, multiplier, normalised multiplier)``."""
    s, Xh, ch = con.normalised(Xd, -R)
    lam = con.multiplier_ls(Xh, ch)
    W = con.AB.dot(con.AB[:, ::-1].T)  # a b' + b a' = 2 W_hat
    X = (Xh - (0.25 * lam) * (W + W.T)) * s
    Li = con.plant.L_inv
    Q_s = Li.T.dot(X).dot(Li)
    Q_s = 0.5 * (Q_s + Q_s.T)
    # the z-problem is solved to rounding relative to ||Xd||, and mapping back through L_s^-1
    # (condition number cond(L_s)) loses more; exact steps along the constraint normal
    # (D_s = sym(vt wt')) restore R + w'Qv = 0 to rounding in the scaled coordinates
    vt, wt = con.VW_z.T.dot(Li)  # rows: (Li' vz)', (Li' wz)'
    vs, ws = con.vs, con.ws
    dD = 0.5 * (float(ws.dot(vt)) * float(wt.dot(vs)) + float(ws.dot(wt)) * float(vt.dot(vs)))
    for _ in range(_POLISH_STEPS):
        delta = R + float(ws.dot(Q_s.dot(vs)))
        if abs(delta) <= _POLISH_ULPS * EPS * (R + float(abs(ws).dot(abs(Q_s).dot(abs(vs))))):
            break
        if dD == 0 or not math.isfinite(dD):
            break
        Q_s = Q_s - (delta / dD) * 0.5 * (np.multiply.outer(vt, wt) + np.multiply.outer(wt, vt))
    return Q_s, lam * s / con.w_norm, lam
