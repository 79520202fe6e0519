"""The weight ``Q`` nearest ``Qd`` that puts a preset real eigenvalue in the LQR closed loop (Section 2.4.2).

The eigenvalue constraint
=========================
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
``W = (v w' + w v') / 2``, is the single linear equation ``<W, Q> = -R``.
The design takes the ``Q`` nearest ``Qd`` on that hyperplane
(``method="least_squares"``, closed form) or on its intersection with the
PSD cone (``method="constrained"``, :mod:`dvsc.design.engine`).

In which coordinates "nearest" is measured
------------------------------------------
A Frobenius distance between two quadratic forms depends on the state
coordinates. On the thesis plant the raw coordinates (position ... jerk in
inches and seconds) make ``W``'s entries span 30 orders of magnitude: the
raw Frobenius-nearest ``Q`` just retunes the jerk weight by ~1e-18, which
``eigh`` of a matrix of norm 1e14 cannot even resolve, and the answer
changes with the units. ``metric="reachability"`` (the default) measures
the distance in the coordinates ``z`` of the n-step input sequence that
reaches ``x`` from rest, ``x = Ctrb z``, ``Ctrb = [B, AB, ..., A^{n-1}B]``::

    dist(Q, Qd) = || Ctrb' (Q - Qd) Ctrb ||_F ,   (Ctrb' Q Ctrb)_ij = (A^i B)' Q (A^j B).

Every entry of ``Ctrb' Q Ctrb`` has the unit of ``R``, and since
``Ctrb -> S^-1 Ctrb`` under any change of state coordinates ``x = S x'``,
the problem in ``z`` is *identical* in every state coordinate system: the
design is invariant under every similarity (units included) and under
scaling of the input. It needs ``(A, B)`` controllable (a numerically
singular ``Ctrb`` raises :class:`DesignError`). ``metric="given"`` is the
plain Frobenius distance in the given coordinates (Tang's formulation); use
it only for well-scaled data.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Any, Literal

import numpy as np

from .._result import Result
from ..errors import InputError
from . import engine
from ._inputs import check_alpha, choice, plant_arrays, positive, weight_matrix
from ._interop import system_args

__all__ = [
    "TangConstraint",
    "tang_constraint",
    "WeightProblem",
    "weight_problem",
    "WeightSolution",
    "PreparedPlant",
    "prepare_plant",
    "nearest_weight",
]

Method = Literal["least_squares", "constrained"]
Metric = Literal["reachability", "given"]
METHODS: tuple[str, ...] = ("constrained", "least_squares")
METRICS: tuple[str, ...] = ("reachability", "given")
#: plants of the last few ``(A, b, metric)`` of :func:`nearest_weight` (:func:`_cached_plant`), oldest first
_PLANTS: dict[tuple, engine.Plant] = {}
_PLANTS_MAX = 16


@dataclass(frozen=True, repr=False)
class TangConstraint(Result):
    """``R + Phi(1/alpha)' Q Phi(alpha) = 0``, i.e. ``<W, Q> = -R`` (eq. 2.50 at ``z = alpha``).

    Attributes
    ----------
    alpha : float
    v, w : (n,) ndarray
        ``Phi(alpha) = (alpha I - A)^-1 B`` and ``Phi(1/alpha)`` in the given
        coordinates (computed in the exact power-of-two scaled ones, ``x = T x_s``).
    T : (n,) ndarray
        The scaling.

    Examples
    --------
    >>> c = tang_constraint([[0.5]], [[1.0]], 0.3)
    >>> c.residual([[0.5666666666666667]], 1.0) < 1e-15
    True
    """

    alpha: float
    v: np.ndarray
    w: np.ndarray
    T: np.ndarray

    @property
    def W(self) -> np.ndarray:
        """``(v w' + w v') / 2``."""
        return 0.5 * (np.multiply.outer(self.v, self.w) + np.multiply.outer(self.w, self.v))

    def residual(self, Q: Any, R: float) -> float:
        """Relative residual ``|R + w'Qv| / (R + |w|'|Q||v|)``, evaluated in scaled coordinates."""
        Qs = np.asarray(Q, dtype=float) * np.multiply.outer(self.T, self.T)
        vs, ws = self.v / self.T, self.w / self.T
        val = R + ws @ Qs @ vs
        mag = R + np.abs(ws) @ np.abs(Qs) @ np.abs(vs)
        return float(abs(val) / mag)


@system_args("A", "B")
def tang_constraint(A: Any, B: Any, alpha: float, *, tol: float = engine.SINGULAR_RCOND) -> TangConstraint:
    """The linear eigenvalue constraint on ``Q`` (eq. 2.50 at ``z = alpha``).

    Parameters
    ----------
    A : (n, n) array_like or control.StateSpace
        Discrete plant (a system stands for ``A, B``).
    B : (n, 1) array_like
    alpha : float
        ``0 < |alpha| < 1``.
    tol : float
        ``alpha I - A`` or ``I/alpha - A`` with a reciprocal condition number
        (1-norm, scaled coordinates) at or below ``tol`` counts as singular.

    Returns
    -------
    TangConstraint

    Raises
    ------
    InputError
        ``alpha`` out of range, or ``alpha`` or ``1/alpha`` (numerically) an
        eigenvalue of ``A``, where ``Phi`` is not defined.

    Examples
    --------
    >>> c = tang_constraint([[0.5]], [[1.0]], 0.3)
    >>> round(float(c.v[0]), 12), round(float(c.w[0]), 12)
    (-5.0, 0.352941176471)
    """
    A, b = plant_arrays(A, B)
    con = engine.Plant(A, b, "given").constraint(check_alpha(alpha), positive(tol, "tol"))
    return _tang(con)


def _tang(con: engine.Constraint) -> TangConstraint:
    T = con.plant.T
    return TangConstraint(alpha=con.alpha, v=con.vs * T, w=con.ws * T, T=T.copy())  # (plants may be cached)


@dataclass(frozen=True, repr=False)
class WeightProblem(Result):
    """The nearest-weight problem in metric coordinates ``z`` (``x_s = L_s z``, ``x = T x_s``).

    ``min ||X - Xd||_F  s.t.  <W, X> = c  (and X >= 0)`` with ``X = L_s' Q_s L_s``,
    ``Xd = L_s' Qd_s L_s``, ``W = sym(v_z w_z')``, ``c = -R``: exactly what the
    engine solves inside :func:`nearest_weight` (and what the benchmark hands to cvxpy).

    Attributes
    ----------
    Xd, W : (n, n) ndarray
    c : float
    L_s, T, vz, wz : ndarray
        Metric basis (scaled coordinates), scaling, constraint vectors in ``z``.
    Qd : (n, n) ndarray
    R : float
    metric : str
    metric_condition : float
    constraint : TangConstraint

    Examples
    --------
    >>> wp = weight_problem([[0.5]], [[1.0]], [[1.0]], 0.3)
    >>> wp.metric, wp.W.shape
    ('reachability', (1, 1))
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


@dataclass(frozen=True, repr=False)
class WeightSolution(Result):
    """The ``Q`` nearest ``Qd`` with ``alpha`` a closed-loop eigenvalue (before the Riccati solve).

    Attributes
    ----------
    Q, Qd : (n, n) ndarray
    R, alpha : float
    method, metric : str
    multiplier : float
        Dual variable of the constraint.
    start : float
        The same multiplier for the problem normalised to ``||Xd|| = ||W|| = 1``;
        pass the solution as ``start=`` to a neighbouring problem (a ``rho``
        or ``alpha`` grid) to start its dual iteration there.
    distance : float
        ``||L'(Q - Qd)L||_F``, ``L`` the metric basis (``x = L z``).
    relative_distance : float or None
        ``distance / ||L' Qd L||_F``; None when ``L' Qd L`` is zero (``Qd = 0``,
        or so small that it underflows), where only the absolute distance means something.
    constraint_residual : float
        ``|R + w'Qv| / (R + |w|'|Q||v|)`` in scaled coordinates.
    iterations : int
        Dual Newton steps (0 for least squares).
    L : (n, n) ndarray
    metric_condition : float
        1-norm condition estimate of ``L`` in scaled coordinates.
    constraint : TangConstraint

    Examples
    --------
    >>> w = nearest_weight([[0.5]], [[1.0]], [[1.0]], 0.3)
    >>> w.method, w.relative_distance is not None
    ('constrained', True)
    """

    Q: np.ndarray
    Qd: np.ndarray
    R: float
    alpha: float
    method: str
    metric: str
    multiplier: float
    distance: float
    relative_distance: float | None
    constraint_residual: float
    iterations: int
    L: np.ndarray
    metric_condition: float
    constraint: TangConstraint = field(repr=False)
    start: float = 0.0


class PreparedPlant:
    """A plant factored once for many weights (``rho`` and ``alpha`` grids, issue 11).

    Holds the scaling, the metric basis and its inverse, and (per ``alpha``,
    cached) the constraint vectors, so :meth:`weight` costs the dual
    iteration only. Build it with :func:`prepare_plant`.

    Attributes
    ----------
    n : int
        Number of states.
    metric : str

    Examples
    --------
    >>> p = prepare_plant([[0.5]], [[1.0]])
    >>> p.n, p.metric
    (1, 'reachability')
    """

    __slots__ = ("_plant",)

    def __init__(self, plant: engine.Plant) -> None:
        self._plant = plant

    @property
    def n(self) -> int:
        return self._plant.n

    @property
    def metric(self) -> str:
        return self._plant.metric

    def __repr__(self) -> str:
        return f"PreparedPlant(n={self.n}, metric={self.metric!r}, alphas={len(self._plant._alphas)})"

    def weight(
        self, Qd: Any, alpha: float, *, R: float = 1.0, method: Method = "constrained",
        start: WeightSolution | None = None,
    ) -> WeightSolution:
        """:func:`nearest_weight` on this plant (same arguments; ``start`` a neighbouring solution)."""
        plant = self._plant
        return _solve(plant, weight_matrix(Qd, plant.n), check_alpha(alpha), positive(R, "R"),
                      choice(method, "method", METHODS), _start(start))


def _start(start: Any) -> float | None:
    if start is None:
        return None
    if not isinstance(start, WeightSolution):
        raise InputError(f"start must be a WeightSolution (a neighbouring design's weight); got {start!r}")
    return start.start


def _solve(plant: engine.Plant, Qd: np.ndarray, alpha: float, R: float, method: str, start: float | None) -> WeightSolution:
    con = plant.constraint(alpha)
    Xd = plant.metric_weight(Qd)
    if method == "constrained":
        Q_s, mult, mult_h, its = engine.solve_constrained(con, Xd, R, start)
    else:
        (Q_s, mult, mult_h), its = engine.solve_least_squares(con, Xd, R), 0
    L_s = plant.L_s
    D = L_s.T.dot(Q_s).dot(L_s) - Xd
    D, x = D.ravel(), Xd.ravel()
    dist, nxd = math.sqrt(float(D.dot(D))), math.sqrt(float(x.dot(x)))
    resid = abs(R + float(con.ws.dot(Q_s.dot(con.vs)))) / (R + float(con.aws.dot(abs(Q_s).dot(con.avs))))
    return WeightSolution(
        Q=Q_s / plant.TT, Qd=Qd, R=R, alpha=alpha, method=method, metric=plant.metric,
        multiplier=mult, distance=dist, relative_distance=dist / nxd if nxd > 0 else None,
        constraint_residual=resid, iterations=its, L=plant.L.copy(), metric_condition=plant.cond,
        constraint=_tang(con), start=mult_h,
    )


def _cached_plant(A: np.ndarray, b: np.ndarray, metric: str) -> engine.Plant:
    """``engine.Plant(A, b, metric)``, reused while the same bytes of ``A`` (C order) and ``b`` come again.

    A design sweep (``Qd``, ``rho`` or ``R`` on one plant) repeats the plant
    work (scaling, metric basis and its inverse, per ``alpha`` the constraint
    vectors) on every call: about 55 us of a call at 4-8 states (measured: the
    Chapter 5 call 119 us on a new plant, 66 us on a cached one). The key is
    the exact bytes, so a hit gives bit for bit the plant a fresh build would;
    nothing of a plant is handed out uncopied (:func:`_solve`, :func:`_tang`),
    so results never share its arrays. The last :data:`_PLANTS_MAX` are kept.
    """
    key = (A.shape, A.tobytes(), b.tobytes(), metric)
    plant = _PLANTS.get(key)
    if plant is None:
        plant = engine.Plant(A, b, metric)
        while len(_PLANTS) >= _PLANTS_MAX:
            try:
                del _PLANTS[next(iter(_PLANTS))]
            except (KeyError, RuntimeError, StopIteration):  # pragma: no cover - another thread got there
                break
        _PLANTS[key] = plant
    return plant


def _known_plant(A: Any, B: Any, metric: Any) -> engine.Plant | None:
    """The cached plant of exactly these float64 ``A, B`` (checked when it was built: skip the checks), or None."""
    if (type(A) is np.ndarray and type(B) is np.ndarray and A.dtype.char == "d" and B.dtype.char == "d"
            and A.ndim == 2 and B.shape == (A.shape[0], 1) and type(metric) is str):
        return _PLANTS.get((A.shape, A.tobytes(), B.tobytes(), metric))  # (B's bytes are those of b = B[:, 0])
    return None


@system_args("A", "B")
def prepare_plant(A: Any, B: Any, *, metric: Metric = "reachability") -> PreparedPlant:
    """Factor a single-input plant once for many nearest-weight problems.

    Parameters
    ----------
    A : (n, n) array_like or control.StateSpace
        Discrete plant (a system stands for ``A, B``).
    B : (n, 1) array_like
    metric : {"reachability", "given"}

    Returns
    -------
    PreparedPlant

    Raises
    ------
    InputError, DimensionError
        Bad shapes or values.
    DesignError
        ``(A, B)`` not numerically controllable with the reachability metric.

    Examples
    --------
    >>> p = prepare_plant([[0.5]], [[1.0]])
    >>> w1 = p.weight([[1.0]], 0.3)
    >>> w2 = p.weight([[2.0]], 0.3, start=w1)  # n = 1: one feasible Q >= 0
    >>> round(float(w1.Q[0, 0]), 10), round(float(w2.Q[0, 0]), 10)
    (0.5666666667, 0.5666666667)
    """
    A, b = plant_arrays(A, B)
    return PreparedPlant(engine.Plant(A, b, choice(metric, "metric", METRICS)))


@system_args("A", "B")
def weight_problem(
    A: Any, B: Any, Qd: Any, alpha: float, *, R: float = 1.0, metric: Metric = "reachability"
) -> WeightProblem:
    """The nearest-weight problem of :func:`nearest_weight` in its metric coordinates.

    Parameters
    ----------
    A, B, Qd, alpha, R, metric
        As :func:`nearest_weight`.

    Returns
    -------
    WeightProblem

    Raises
    ------
    InputError, DimensionError, DesignError
        As :func:`nearest_weight`.

    Examples
    --------
    >>> wp = weight_problem([[0.5]], [[1.0]], [[1.0]], 0.3)
    >>> wp.c, wp.Xd.shape
    (-1.0, (1, 1))
    """
    A, b = plant_arrays(A, B)
    Qd = weight_matrix(Qd, A.shape[0])
    R = positive(R, "R")
    plant = engine.Plant(A, b, choice(metric, "metric", METRICS))
    con = plant.constraint(check_alpha(alpha))
    vz, wz = con.VW_z[:, 0].copy(), con.VW_z[:, 1].copy()
    return WeightProblem(
        Xd=plant.metric_weight(Qd), W=0.5 * (np.multiply.outer(vz, wz) + np.multiply.outer(wz, vz)), c=-R,
        L_s=plant.L_s, T=plant.T, vz=vz, wz=wz, Qd=Qd, R=R, metric=metric, metric_condition=plant.cond,
        constraint=_tang(con),
    )


@system_args("A", "B")
def nearest_weight(
    A: Any,
    B: Any,
    Qd: Any,
    alpha: float,
    *,
    R: float = 1.0,
    method: Method = "constrained",
    metric: Metric = "reachability",
    start: WeightSolution | None = None,
) -> WeightSolution:
    """Weight ``Q`` nearest ``Qd`` such that the LQR ``(A, B, Q, R)`` has ``alpha`` as a closed-loop eigenvalue.

    Solves the linear constraint ``R + Phi(1/alpha)' Q Phi(alpha) = 0``
    (eq. 2.50 at ``z = alpha``) for the symmetric ``Q`` (``least_squares``)
    or PSD ``Q`` (``constrained``) nearest ``Qd`` in the metric ``metric``
    (module docstring). This is the inverse-optimal step of Tang's
    procedure (Section 2.4.2); :func:`dvsc.design.lqr_hyperplane` adds ``F``,
    ``G`` and the checks. One engine (:mod:`dvsc.design.engine`), about
    0.1 ms for an 8-state plant; the plant work is kept for the last few
    ``A, B`` (exact bytes), so a sweep over ``Qd``, ``R`` or ``alpha`` pays it once.

    Parameters
    ----------
    A : (n, n) array_like or control.StateSpace
        Discrete plant (a discrete system stands for ``A, B``).
    B : (n, 1) array_like
    Qd : (n, n) array_like
        Desired weight (symmetric).
    alpha : float
        ``0 < |alpha| < 1``.
    R : float
        Control weight (> 0).
    method : {"constrained", "least_squares"}
    metric : {"reachability", "given"}
    start : WeightSolution, optional
        A neighbouring problem's solution: the dual iteration starts from its
        (normalised) multiplier instead of the least-squares one.

    Returns
    -------
    WeightSolution

    Raises
    ------
    InputError, DimensionError
        Bad shapes, non-finite or non-symmetric ``Qd``, ``alpha`` out of
        range or (with ``1/alpha``) an eigenvalue of ``A``, bad option strings.
    InfeasibleError
        ``constrained``: no ``Q >= 0`` puts ``alpha`` in the closed loop.
    DesignError
        ``(A, B)`` not numerically controllable with the reachability metric.

    Examples
    --------
    Scalar plant ``x+ = 0.5 x + u``: the closed loop ``a r / (r + b^2 p)`` is
    at 0.3 for exactly one ``q >= 0``.

    >>> w = nearest_weight([[0.5]], [[1.0]], [[1.0]], 0.3)
    >>> round(float(w.Q[0, 0]), 10), w.constraint_residual < 1e-15
    (0.5666666667, True)
    """
    plant = _known_plant(A, B, metric)
    if plant is None:
        A, b = plant_arrays(A, B)
    Qd = weight_matrix(Qd, A.shape[0])
    R = positive(R, "R")
    choice(method, "method", METHODS)
    alpha = check_alpha(alpha)
    start_h = _start(start)
    if plant is None:
        plant = _cached_plant(A, b, choice(metric, "metric", METRICS))
    return _solve(plant, Qd, alpha, R, method, start_h)
