"""LQR sliding hyperplane with a preset real eigenvalue (Tang, Section 2.4.2).

1. ``Q`` nearest ``Qd`` such that ``R + Phi(1/alpha)' Q Phi(alpha) = 0``
   (:func:`dvsc.design.nearest_weight`);
2. ``F, P`` from the checked :func:`dvsc.lti.dlqr` ``(A, B, Q, R)`` (eqs. 2.40-2.41);
3. ``G`` the left eigenvector of ``A - B F`` at ``alpha`` (``G B > 0``, unit 2-norm);
4. checks: ``alpha`` a simple closed-loop eigenvalue and ``F = G (A - alpha I)/(G B)`` (eq. 4.2).

Inside the boundary layer the DVSC law (2.33) is then exactly this LQR.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any, ClassVar

import numpy as np

from .._result import Result
from .._tol import TINY
from ..errors import DesignError, InputError
from ..lti import dlqr, left_eigenvector
from . import _lapack, engine
from ._inputs import check_alpha, choice, plant_arrays, positive, weight_matrix
from ._interop import system_args
from .control_law import equivalent_feedback
from .weight import METHODS, METRICS, Method, Metric, WeightSolution, _solve

__all__ = ["HyperplaneDesign", "lqr_hyperplane", "ALPHA_TOL", "SIMPLE_TOL", "STRUCTURE_TOL", "Q_INDEFINITE"]

#: accepted relative error of ``alpha`` as a closed-loop eigenvalue (the design lands at ~1e-13;
#: 1e-9 leaves the conditioning of a clustered spectrum four digits)
ALPHA_TOL = 1e-9
#: ``alpha`` must be farther than this (relative to ``max(1, |alpha|)``) from the next eigenvalue,
#: else its left eigenvector, the surface ``G``, is not well defined
SIMPLE_TOL = 1e-6
#: accepted relative distance of ``F`` from ``G (A - alpha I)/(G B)`` (eq. 4.2)
STRUCTURE_TOL = 1e-6
#: smallest/largest eigenvalue of a least-squares ``Q`` below which it is refused (Remark 5.2);
#: the constrained ``Q`` lands at rounding level, ~-1e-16
Q_INDEFINITE = -1e-10


@dataclass(frozen=True, repr=False)
class HyperplaneDesign(Result):
    """LQR sliding hyperplane with a preset real eigenvalue ``alpha`` (Section 2.4).

    Attributes
    ----------
    Q : (n, n) ndarray
        Weight nearest ``Qd`` with ``alpha`` in the closed loop.
    F : (1, n) ndarray
        LQR gain (``u = -F x``), equal to ``G (A - alpha I) / (G B)``.
    G : (n,) ndarray
        Sliding surface: left eigenvector of ``A - B F`` at ``alpha``
        (unit 2-norm, ``G B > 0``). Use ``G.reshape(1, -1)`` for the row of
        the multi-input form ``S = G x`` (issue 17).
    alpha, R : float
    P : (n, n) ndarray
        Stabilizing DARE solution for ``(A, B, Q, R)``.
    riccati_residual : float
        Relative Riccati residual reported by :func:`dvsc.lti.dlqr`.
    closed_loop_poles : (n,) complex ndarray
        ``eig(A - B F)`` (scaled coordinates), nearest to ``alpha`` first.
    alpha_error : float
        ``|alpha - nearest closed-loop eigenvalue|`` (absolute).
    structure_error : float
        ``||F - G (A - alpha I)/(G B)||_2 / ||F||_2`` (given coordinates).
    method : str
    Qd : (n, n) ndarray
    alpha_rel_error : float
        ``alpha_error / |alpha|``.
    alpha_separation : float or None
        Distance from ``alpha`` to the next closed-loop eigenvalue (None for ``n = 1``).
    structure_error_scaled : float
        The same as ``structure_error`` in the scaled coordinates.
    metric : str
    constraint_residual : float
        Relative residual of ``R + Phi(1/alpha)' Q Phi(alpha) = 0``.
    distance : float
        ``||L'(Q - Qd)L||_F``.
    relative_distance : float or None
        ``distance / ||L' Qd L||_F``; None when ``Qd`` is zero in the metric.
    multiplier : float
        Dual variable of the constraint.
    q_min_eig : float
        Smallest eigenvalue of ``Q`` over its largest magnitude, in scaled coordinates.
    weight : WeightSolution
    A, B : ndarray
        The plant (kept for :meth:`to_statespace`; not in ``to_dict``).
    dt : float or None
        Sample time when known (from a discrete system or ``dt=``).

    Examples
    --------
    >>> d = lqr_hyperplane([[0.5]], [[1.0]], [[1.0]], 0.3)
    >>> round(d.alpha_rel_error, 12), d.summary()["method"]
    (0.0, 'constrained')
    """

    _plot_kind: ClassVar[str] = "hyperplane_design"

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
    alpha_separation: float | None
    structure_error_scaled: float
    metric: str
    constraint_residual: float
    distance: float
    relative_distance: float | None
    multiplier: float
    q_min_eig: float
    weight: WeightSolution = field(repr=False)
    A: np.ndarray | None = field(default=None, repr=False, metadata={"json": False})
    B: np.ndarray | None = field(default=None, repr=False, metadata={"json": False})
    dt: float | None = None

    def summary(self) -> dict[str, Any]:
        """The scalar checks (for notes and logs)."""
        keys = ("alpha", "method", "metric", "alpha_error", "alpha_rel_error", "alpha_separation", "structure_error",
                "structure_error_scaled", "riccati_residual", "constraint_residual", "relative_distance", "q_min_eig")
        return {k: getattr(self, k) for k in keys}

    def to_statespace(self, dt: float | None = None) -> Any:
        """The closed loop inside the boundary layer, ``x+ = (A - B F) x + B v``, ``y = x``, as a ``control.StateSpace``.

        ``dt`` defaults to the design's (an :class:`InputError` when neither is known).
        """
        return _closed_loop_system(self.A, self.B, self.F, self.dt if dt is None else dt)


def _closed_loop_system(A: Any, B: Any, F: np.ndarray, dt: float | None) -> Any:
    # python-control costs ~1.3 s CPU to import (scipy.signal, matplotlib.pyplot; measured by the
    # lead), so only conversions to its systems import it
    import control

    if A is None or B is None:
        raise InputError("this design does not hold its plant; use control.ss(A - B @ F, B, I, 0, dt) yourself")
    if dt is None:
        raise InputError("the design's sample time is unknown: pass dt (s) to to_statespace, or design from a "
                         "discrete control.StateSpace")
    dt = positive(dt, "dt")
    n = A.shape[0]
    return control.ss(A - B @ F, B, np.eye(n), np.zeros((n, B.shape[1])), dt)


def _riccati_start(start: HyperplaneDesign | None, Q: np.ndarray) -> np.ndarray | None:
    """A warm start for ``dlqr``: the neighbour's ``P`` scaled by the ratio of the weights' sizes."""
    if start is None:
        return None
    q0 = float(np.abs(start.Q).max())
    return start.P * (float(np.abs(Q).max()) / q0) if q0 > 0 else None


def _closed_loop(A: np.ndarray, B: np.ndarray, F: np.ndarray, T: np.ndarray, alpha: float, n: int,
                 simple_tol: float, alpha_tol: float, ws: WeightSolution, residual: float):
    poles = _lapack.eigvals(np.ascontiguousarray((A - B @ F) * np.multiply.outer(1.0 / T, T)))
    dist = np.abs(poles - alpha)
    order = np.argsort(dist)
    poles = poles[order]
    a_err = float(dist[order[0]])
    sep = float(dist[order[1]]) if n > 1 else None
    if sep is not None and not sep > simple_tol * max(1.0, abs(alpha)):
        raise DesignError(
            f"alpha = {alpha:.12g} is not a simple eigenvalue of A - B F: the two nearest closed-loop "
            f"eigenvalues are {poles[0]:.10g} and {poles[1]:.10g} (separation {sep:.2e}); the sliding "
            f"surface G (left eigenvector) is not well defined. Choose another alpha or Qd"
        )
    if not a_err / abs(alpha) <= alpha_tol:
        raise DesignError(
            f"alpha = {alpha:.12g} is not a closed-loop eigenvalue to {alpha_tol:g}: nearest is "
            f"{poles[0]:.12g} (relative error {a_err / abs(alpha):.2e}; constraint residual "
            f"{ws.constraint_residual:.2e}, Riccati residual {residual:.2e})"
        )
    return poles, a_err, sep


def design(
    A: np.ndarray, B: np.ndarray, ws: WeightSolution, *, alpha_tol: float = ALPHA_TOL, simple_tol: float = SIMPLE_TOL,
    structure_tol: float = STRUCTURE_TOL, X0: np.ndarray | None = None, dt: float | None = None,
) -> HyperplaneDesign:
    """Steps 2-4 of the module docstring for a computed weight (checked inputs; used by the public functions)."""
    alpha, n, T = ws.alpha, A.shape[0], ws.constraint.T
    eq = np.linalg.eigvalsh(ws.Q * np.multiply.outer(T, T))
    qmin = float(eq[0] / max(abs(eq[-1]), abs(eq[0]), TINY))
    if qmin < Q_INDEFINITE:
        raise DesignError(
            f"the {ws.method} weight Q is indefinite (smallest/largest eigenvalue {qmin:.3g} in scaled "
            f"coordinates), so dlqr cannot use it: this is the failure of Remark 5.2. Use "
            f"method='constrained' (nearest Q >= 0), or a larger weight such as a larger rho"
        )
    lq = dlqr(A, B, ws.Q, np.array([[ws.R]]), X0=X0)
    F = np.asarray(lq.K, dtype=float).reshape(1, -1)
    poles, a_err, sep = _closed_loop(A, B, F, T, alpha, n, simple_tol, alpha_tol, ws, float(lq.residual))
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
        Q=ws.Q, F=F, G=G, alpha=alpha, R=ws.R, P=np.asarray(lq.P, dtype=float), riccati_residual=float(lq.residual),
        closed_loop_poles=poles, alpha_error=a_err, structure_error=struct, method=ws.method, Qd=ws.Qd,
        alpha_rel_error=a_err / abs(alpha), alpha_separation=sep, structure_error_scaled=struct_s, metric=ws.metric,
        constraint_residual=ws.constraint_residual, distance=ws.distance, relative_distance=ws.relative_distance,
        multiplier=ws.multiplier, q_min_eig=qmin, weight=ws, A=A, B=B, dt=dt,
    )


@system_args("A", "B", dt="dt")
def lqr_hyperplane(
    A: Any,
    B: Any,
    Qd: Any,
    alpha: float,
    *,
    R: float = 1.0,
    method: Method = "constrained",
    metric: Metric = "reachability",
    alpha_tol: float = ALPHA_TOL,
    simple_tol: float = SIMPLE_TOL,
    structure_tol: float = STRUCTURE_TOL,
    start: HyperplaneDesign | None = None,
    dt: float | None = None,
) -> HyperplaneDesign:
    """LQR sliding hyperplane with a preset real closed-loop eigenvalue (Tang, Section 2.4.2).

    Implements the module docstring's steps 1-4 (eqs. 2.40-2.41, 2.50, 4.2):
    the weight nearest ``Qd`` in the reachability metric by default
    (invariant under every change of state coordinates, see
    :mod:`dvsc.design.weight`), the checked ``dlqr``, and ``G``.

    Parameters
    ----------
    A : (n, n) array_like or control.StateSpace
        Discrete plant (a discrete system stands for ``A, B`` and gives ``dt``).
    B : (n, 1) array_like
    Qd : (n, n) array_like
        Desired state weight (symmetric; e.g. ``rho C'C``).
    alpha : float
        Preset real eigenvalue, ``0 < |alpha| < 1`` (eq. 2.47; the DVSC
        constraints of :func:`dvsc.design.solve_constraints` need ``alpha < 0``).
    R : float
        Control weight (> 0; the thesis fixes 1).
    method : {"constrained", "least_squares"}
        ``Q >= 0`` (dual Newton), or the symmetric closed form (may be indefinite: Remark 5.2).
    metric : {"reachability", "given"}
    alpha_tol, simple_tol, structure_tol : float
        Acceptance of the checks (:data:`ALPHA_TOL`, :data:`SIMPLE_TOL`, :data:`STRUCTURE_TOL`).
    start : HyperplaneDesign, optional
        A neighbouring design (the previous ``rho`` or ``alpha`` of a grid):
        its multiplier starts the dual iteration and its ``P`` (rescaled) the Riccati Newton iteration.
    dt : float, optional
        Sample time (s), kept for :meth:`HyperplaneDesign.to_statespace`.

    Returns
    -------
    HyperplaneDesign

    Raises
    ------
    InputError, DimensionError
        ``alpha`` out of range or zero; ``alpha`` or ``1/alpha`` an
        eigenvalue of ``A``; bad shapes; ``Qd`` not symmetric; a continuous system.
    InfeasibleError
        ``constrained``: no ``Q >= 0`` puts ``alpha`` in the closed loop.
    RiccatiError
        No stabilizing DARE solution for the ``Q`` found.
    DesignError
        ``least_squares`` gave an indefinite ``Q`` (Remark 5.2); ``alpha``
        not a closed-loop eigenvalue to ``alpha_tol``, not simple, or ``F``
        lacks the eq. (4.2) structure; uncontrollable ``(A, B)`` with the
        reachability metric.

    Examples
    --------
    >>> d = lqr_hyperplane([[0.5]], [[1.0]], [[1.0]], 0.3)
    >>> round(float(d.closed_loop_poles[0].real), 12), round(float(d.F[0, 0]), 12)
    (0.3, 0.2)
    """
    A, b = plant_arrays(A, B)
    if start is not None and not isinstance(start, HyperplaneDesign):
        raise InputError(f"start must be a HyperplaneDesign (a neighbouring design); got {start!r}")
    Qd = weight_matrix(Qd, A.shape[0])
    plant = engine.Plant(A, b, choice(metric, "metric", METRICS))
    ws = _solve(plant, Qd, check_alpha(alpha), positive(R, "R"), choice(method, "method", METHODS),
                None if start is None else start.weight.start)
    return design(
        A, b[:, None], ws, alpha_tol=positive(alpha_tol, "alpha_tol"), simple_tol=positive(simple_tol, "simple_tol"),
        structure_tol=positive(structure_tol, "structure_tol"), X0=_riccati_start(start, ws.Q),
        dt=None if dt is None else positive(dt, "dt"),
    )
