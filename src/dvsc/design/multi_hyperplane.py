"""Sliding hyperplanes for ``m`` inputs (issue 17): pole placement, Tang's LQR with ``m`` preset eigenvalues, qLTR.

All three (the placement lives in :mod:`dvsc.design.multi_placement`) end the same way (:mod:`dvsc.design.multi` has the derivation): a
closed loop ``A - B F`` with real eigenvalues ``alpha_1 .. alpha_m``, the rows of
``G`` its left eigenvectors there, and the checks the single-input designs
report, each against a named tolerance:

* every ``alpha_i`` a closed-loop eigenvalue (relative error, :data:`ALPHA_TOL`),
  separated from the rest of the spectrum (:data:`SIMPLE_TOL`; a repeated ``alpha``
  counts its own multiplicity), so that its left eigenspace, hence ``G``, is
  well defined;
* ``G B`` invertible (:func:`dvsc.design.multi.gb_matrix`);
* the **structure identity** ``F = (G B)^-1 (G A - Lambda G)`` (:data:`STRUCTURE_TOL`);
* LQR designs: the Riccati residual of :func:`dvsc.lti.dlqr` and the
  constraint residual of :func:`dvsc.design.multi_weight.multi_nearest_weight`.

Row ``i`` of ``G`` belongs to ``alpha_i`` (the boundary layer ``phi_i`` and gain
``K_i`` of channel ``i``); it has unit 2-norm and ``(G B)_ii > 0``. For a
repeated ``alpha`` the rows span its left eigenspace, chosen so that the
block of ``G B`` on its channels is diagonal positive.

With one input every function returns the single-input design
(:func:`dvsc.design.lqr_hyperplane`, :func:`dvsc.design.placement_hyperplane`,
:func:`dvsc.design.qltr_hyperplanes`) in the multi-input result (same numbers;
the original is kept as ``single``).
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any, ClassVar

import numpy as np

from .._result import Result
from .._tol import EIGENVALUE_REL, TINY
from .._validate import as_matrix, check_AB
from ..errors import DesignError, DvscError, InputError
from ..lti import dlqr, left_eigenvector, state_scaling
from ._inputs import positive
from ._interop import system_args
from .lqr import ALPHA_TOL, Q_INDEFINITE, SIMPLE_TOL, STRUCTURE_TOL, lqr_hyperplane
from .ltr import compensator
from .multi import gb_matrix, multi_equivalent_feedback
from .multi_weight import MultiWeightSolution, _alphas, from_single, input_weight, multi_nearest_weight
from .qltr import _rhos, qltr_hyperplanes

__all__ = ["MultiHyperplaneDesign", "multi_lqr_hyperplane", "MultiQLTRDesign", "multi_qltr_hyperplanes", "left_surfaces"]


def _scaled(M: np.ndarray, T: np.ndarray) -> np.ndarray:
    return M * np.multiply.outer(1.0 / T, T)


def left_surfaces(Acl: Any, B: Any, alphas: Any, *, tol: float = EIGENVALUE_REL,
                  simple_tol: float = SIMPLE_TOL) -> np.ndarray:
    """The rows of ``G``: left eigenvectors of ``Acl`` at ``alpha_1 .. alpha_m`` (module docstring).

    Parameters
    ----------
    Acl : (n, n) array_like
        Closed-loop matrix ``A - B F``.
    B : (n, m) array_like
        Input matrix (fixes signs and, for a repeated ``alpha``, the basis).
    alphas : (m,) array_like
    tol : float
        ``alpha`` must be an eigenvalue: ``sigma_min(Acl_s - alpha I) <= tol ||Acl_s||`` (scaled).
    simple_tol : float
        The next singular value must exceed ``simple_tol`` times the norm (the
        eigenspace has exactly the multiplicity of ``alpha`` in ``alphas``).

    Returns
    -------
    (m, n) ndarray

    Raises
    ------
    DesignError
        An ``alpha`` that is not an eigenvalue, or whose eigenspace is larger than its multiplicity.

    Examples
    --------
    >>> left_surfaces(np.diag([0.5, -0.5]), np.eye(2), [0.5, -0.5]).tolist()
    [[1.0, 0.0], [0.0, 1.0]]
    """
    Acl = as_matrix(Acl, "Acl", square=True)
    B = as_matrix(B, "B", shape=(Acl.shape[0], None))
    n, m = B.shape
    al = _alphas(alphas, m)
    T = state_scaling(Acl, B)
    Ms = _scaled(Acl, T)
    scale = max(float(np.linalg.norm(Ms, 2)), TINY)
    G = np.zeros((m, n))
    done: set[int] = set()
    for i, a in enumerate(al):
        if i in done:
            continue
        grp = [j for j in range(m) if al[j] == a]
        done.update(grp)
        k = len(grp)
        if k == 1:
            G[i] = left_eigenvector(Acl, float(a), B=B[:, i], tol=tol)
            continue
        U, s, _ = np.linalg.svd(Ms - a * np.eye(n))
        if s[-k] > tol * scale or (n > k and not s[-k - 1] > simple_tol * scale):
            raise DesignError(f"alpha = {a:.12g} (repeated {k} times) must be an eigenvalue of A - B F with a "
                              f"{k}-dimensional left eigenspace; singular values of A - B F - alpha I (scaled): "
                              f"{np.array2string(s[-k - 1:] / scale, precision=3)}")
        N = (U[:, -k:].T / T)  # rows g with g Acl = alpha g
        blk = N @ B[:, grp]
        if np.linalg.cond(blk) < 1.0 / simple_tol:
            N = np.linalg.solve(blk, N)
        N = N / np.linalg.norm(N, axis=1, keepdims=True)
        for r, j in enumerate(grp):
            G[j] = N[r] * (1.0 if N[r] @ B[:, j] >= 0 else -1.0)
    return G


def _eig_checks(A: np.ndarray, B: np.ndarray, F: np.ndarray, al: np.ndarray, T: np.ndarray, alpha_tol: float,
                simple_tol: float) -> tuple[np.ndarray, np.ndarray, float | None]:
    """Closed-loop poles (nearest the alphas first), per-alpha relative errors, the separation."""
    poles = np.linalg.eigvals(_scaled(A - B @ F, T))
    n = poles.size
    errs = np.zeros(al.size)
    sep = None
    used: list[int] = []
    for a in np.unique(al):
        k = int(np.sum(al == a))
        dist = np.abs(poles - a)
        order = np.argsort(dist)
        e = float(dist[order[k - 1]]) / abs(a)
        errs[al == a] = e
        used += order[:k].tolist()
        if n > k:
            s = float(dist[order[k]])
            sep = s if sep is None else min(sep, s)
            if not s > simple_tol * max(1.0, abs(a)):
                raise DesignError(f"alpha = {a:.12g} is not a simple eigenvalue of A - B F (the next closed-loop "
                                  f"eigenvalue {poles[order[k]]:.10g} is {s:.2e} away); G is not well defined")
        if not e <= alpha_tol:
            raise DesignError(f"alpha = {a:.12g} is not a closed-loop eigenvalue to {alpha_tol:g}: the nearest is "
                              f"{poles[order[k - 1]]:.12g} (relative error {e:.2e})")
    rest = [i for i in range(n) if i not in used]
    return np.concatenate([poles[used], poles[rest]]), errs, sep


def _structure(A: np.ndarray, B: np.ndarray, F: np.ndarray, G: np.ndarray, al: np.ndarray, T: np.ndarray,
               structure_tol: float) -> tuple[float, float]:
    Fs = multi_equivalent_feedback(A, B, G, al)
    e = float(np.linalg.norm(F - Fs) / np.linalg.norm(F))
    es = float(np.linalg.norm((F - Fs) * T) / np.linalg.norm(F * T))
    if not min(e, es) <= structure_tol:
        raise DesignError(f"F does not have the structure F = (G B)^-1 (G A - Lambda G): relative error {e:.2e} "
                          f"(scaled {es:.2e}) > {structure_tol:g}")
    return e, es


@dataclass(frozen=True, repr=False)
class MultiHyperplaneDesign(Result):
    """LQR sliding hyperplanes with ``m`` preset real eigenvalues (Section 2.4 for ``m`` inputs).

    Attributes
    ----------
    Q : (n, n) ndarray
        Weight nearest ``Qd`` with every ``alpha_i`` in the closed loop.
    F : (m, n) ndarray
        LQR gain (``u = -F x``), equal to ``(G B)^-1 (G A - Lambda G)``.
    G : (m, n) ndarray
        Sliding matrix; row ``i`` the left eigenvector at ``alpha_i``.
    alphas : (m,) ndarray
    R : (m, m) ndarray
    P : (n, n) ndarray
        Stabilizing DARE solution.
    riccati_residual : float
    closed_loop_poles : (n,) complex ndarray
        ``eig(A - B F)``, the ones at the alphas first.
    alpha_errors : (m,) ndarray
        Relative distance of each ``alpha_i`` to its closed-loop eigenvalue.
    alpha_separation : float or None
        Distance from the alphas to the rest of the spectrum.
    structure_error, structure_error_scaled : float
        ``||F - (G B)^-1 (G A - Lambda G)|| / ||F||`` (given, scaled coordinates).
    GB : (m, m) ndarray
    gb_condition : float
    method, metric : str
    Qd : (n, n) ndarray
    constraint_residual, distance : float
    relative_distance : float or None
    q_min_eig : float
        Smallest over largest eigenvalue of ``Q`` (scaled coordinates; the constrained method is judged by
        ``weight.min_eig``, in its metric coordinates).
    weight : MultiWeightSolution
    A, B : ndarray
        The plant (not in ``to_dict``).
    dt : float or None
    single : object or None
        For ``m = 1``: the :class:`dvsc.design.HyperplaneDesign` this wraps (not in ``to_dict``).

    Examples
    --------
    >>> d = multi_lqr_hyperplane(np.diag([0.5, 0.2]), np.eye(2), np.eye(2), [0.3, 0.1])
    >>> float(d.alpha_errors.max()) < 1e-12, d.structure_error < 1e-12
    (True, True)
    """

    _plot_kind: ClassVar[str | None] = None

    Q: np.ndarray
    F: np.ndarray
    G: np.ndarray
    alphas: np.ndarray
    R: np.ndarray
    P: np.ndarray
    riccati_residual: float
    closed_loop_poles: np.ndarray
    alpha_errors: np.ndarray
    alpha_separation: float | None
    structure_error: float
    structure_error_scaled: float
    GB: np.ndarray
    gb_condition: float
    method: str
    metric: str
    Qd: np.ndarray
    constraint_residual: float
    distance: float
    relative_distance: float | None
    q_min_eig: float
    weight: MultiWeightSolution = field(repr=False)
    A: np.ndarray | None = field(default=None, repr=False, metadata={"json": False})
    B: np.ndarray | None = field(default=None, repr=False, metadata={"json": False})
    dt: float | None = None
    single: Any = field(default=None, repr=False, metadata={"json": False})

    def summary(self) -> dict[str, Any]:
        """The scalar checks (for notes and logs)."""
        keys = ("method", "metric", "alpha_separation", "structure_error", "structure_error_scaled", "riccati_residual",
                "constraint_residual", "relative_distance", "q_min_eig", "gb_condition")
        out = {k: getattr(self, k) for k in keys}
        out.update(alphas=self.alphas.tolist(), alpha_rel_error=float(self.alpha_errors.max()))
        return out

    def to_statespace(self, dt: float | None = None) -> Any:
        """The closed loop inside the layer ``x+ = (A - B F) x + B v``, ``y = x``, as a ``control.StateSpace``."""
        import control  # ~1.3 s CPU to import (measured by the lead); only this conversion needs it

        dt = self.dt if dt is None else dt
        if dt is None or self.A is None:
            raise InputError("the sample time is unknown: pass dt (s), or design from a discrete control.StateSpace")
        n = self.A.shape[0]
        return control.ss(self.A - self.B @ self.F, self.B, np.eye(n), np.zeros((n, self.B.shape[1])),
                          positive(dt, "dt"))


def _wrap_single(A: np.ndarray, B: np.ndarray, d: Any, w: MultiWeightSolution, dt: float | None) -> MultiHyperplaneDesign:
    G = d.G.reshape(1, -1)
    return MultiHyperplaneDesign(
        Q=d.Q, F=d.F, G=G, alphas=np.array([d.alpha]), R=np.array([[d.R]]), P=d.P, riccati_residual=d.riccati_residual,
        closed_loop_poles=d.closed_loop_poles, alpha_errors=np.array([d.alpha_rel_error]),
        alpha_separation=d.alpha_separation, structure_error=d.structure_error,
        structure_error_scaled=d.structure_error_scaled, GB=G @ B, gb_condition=1.0, method=d.method,
        metric=d.metric, Qd=d.Qd, constraint_residual=d.constraint_residual, distance=d.distance,
        relative_distance=d.relative_distance, q_min_eig=d.q_min_eig, weight=w, A=A, B=B, dt=dt, single=d)


def _design(A: np.ndarray, B: np.ndarray, w: MultiWeightSolution, *, alpha_tol: float, simple_tol: float,
            structure_tol: float, X0: Any, dt: float | None) -> MultiHyperplaneDesign:
    al = w.alphas
    T = state_scaling(A, B)
    eq = np.linalg.eigvalsh(w.Q * np.multiply.outer(T, T))
    qmin = float(eq[0] / max(abs(eq[-1]), abs(eq[0]), TINY))
    # the constrained weight is PSD in the metric coordinates (to rounding there); the scaled ones can
    # magnify those rounding-level negatives by the metric's condition number, so judge it where it was made
    if (w.min_eig if w.method == "constrained" else qmin) < Q_INDEFINITE:
        raise DesignError(f"the {w.method} weight Q is indefinite (smallest/largest eigenvalue {qmin:.3g} in scaled "
                          f"coordinates), so dlqr cannot use it (Remark 5.2); use method='constrained'")
    lq = dlqr(A, B, w.Q, w.R, X0=X0)
    F = np.asarray(lq.K, dtype=float)
    poles, errs, sep = _eig_checks(A, B, F, al, T, alpha_tol, simple_tol)
    G = left_surfaces(A - B @ F, B, al, simple_tol=simple_tol)
    gb = gb_matrix(G, B)
    e, es = _structure(A, B, F, G, al, T, structure_tol)
    return MultiHyperplaneDesign(
        Q=w.Q, F=F, G=G, alphas=al, R=w.R, P=np.asarray(lq.P, dtype=float), riccati_residual=float(lq.residual),
        closed_loop_poles=poles, alpha_errors=errs, alpha_separation=sep, structure_error=e, structure_error_scaled=es,
        GB=gb, gb_condition=float(np.linalg.cond(gb)), method=w.method, metric=w.metric, Qd=w.Qd,
        constraint_residual=w.constraint_residual, distance=w.distance, relative_distance=w.relative_distance,
        q_min_eig=qmin, weight=w, A=A, B=B, dt=dt)


@system_args("A", "B", dt="dt")
def multi_lqr_hyperplane(A: Any, B: Any, Qd: Any, alphas: Any, *, R: Any = None, method: str = "constrained",
                         metric: str = "reachability", directions: Any = "auto", alpha_tol: float = ALPHA_TOL,
                         simple_tol: float = SIMPLE_TOL, structure_tol: float = STRUCTURE_TOL,
                         start: MultiHyperplaneDesign | None = None, dt: float | None = None) -> MultiHyperplaneDesign:
    """Tang's LQR sliding hyperplane with ``m`` preset real eigenvalues (module docstring).

    1. ``Q`` nearest ``Qd`` with every ``alpha_i`` a closed-loop eigenvalue
       (:func:`dvsc.design.multi_weight.multi_nearest_weight`);
    2. ``F, P`` from the checked :func:`dvsc.lti.dlqr` ``(A, B, Q, R)``;
    3. ``G``: left eigenvectors of ``A - B F`` at the alphas;
    4. the checks of the module docstring.

    Parameters
    ----------
    A : (n, n) array_like or control.StateSpace
        Discrete plant (a discrete system stands for ``A, B`` and gives ``dt``).
    B : (n, m) array_like
    Qd : (n, n) array_like
        Desired state weight, e.g. ``rho C'C``.
    alphas : float or (m,) array_like
        Preset eigenvalues, one per input, ``0 < |alpha_i| < 1`` (the DVSC constraints need ``alpha_i < 0``).
    R : None, float, (m,) or (m, m) array_like
        Input weight (per actuator).
    method : {"constrained", "least_squares"}
    metric : {"reachability", "given"}
    directions : "auto" or (m, m) array_like
        Input directions of the preset modes (:mod:`dvsc.design.multi_weight`).
    alpha_tol, simple_tol, structure_tol : float
        Acceptance of the checks.
    start : MultiHyperplaneDesign, optional
        A neighbouring design: its ``P`` (rescaled) starts the Riccati iteration.
    dt : float, optional
        Sample time (s), for :meth:`MultiHyperplaneDesign.to_statespace`.

    Returns
    -------
    MultiHyperplaneDesign

    Raises
    ------
    InputError, DimensionError
        Bad shapes or values (as :func:`~dvsc.design.multi_weight.multi_nearest_weight`).
    InfeasibleError
        No ``Q >= 0`` puts the alphas in the closed loop.
    RiccatiError
        No stabilizing DARE solution for that ``Q``.
    DesignError
        A check fails (alpha not placed or not simple, ``F`` without the structure, ``Q`` indefinite).

    Examples
    --------
    >>> d = multi_lqr_hyperplane(np.diag([0.5, 0.2]), np.eye(2), np.eye(2), [0.3, 0.1], R=[1.0, 2.0])
    >>> np.allclose(d.G @ (np.diag([0.5, 0.2]) - d.F), np.diag([0.3, 0.1]) @ d.G)
    True
    """
    A, B = check_AB(A, B)
    dt = None if dt is None else positive(dt, "dt")
    tols = {"alpha_tol": positive(alpha_tol, "alpha_tol"), "simple_tol": positive(simple_tol, "simple_tol"),
            "structure_tol": positive(structure_tol, "structure_tol")}
    if start is not None and not isinstance(start, MultiHyperplaneDesign):
        raise InputError(f"start must be a MultiHyperplaneDesign (a neighbouring design); got {type(start).__name__}")
    w = multi_nearest_weight(A, B, Qd, alphas, R=R, directions=directions, method=method, metric=metric)
    if w.single is not None:
        d = lqr_hyperplane(A, B, Qd, float(w.alphas[0]), R=float(w.R[0, 0]), method=method, metric=metric,
                           start=None if start is None else start.single, dt=dt, **tols)
        return _wrap_single(A, B, d, w, dt)
    X0 = None
    if start is not None:
        q0 = float(np.abs(start.Q).max())
        X0 = start.P * (float(np.abs(w.Q).max()) / q0) if q0 > 0 else None
    return _design(A, B, w, X0=X0, dt=dt, **tols)


# --------------------------------------------------------------------------
# qLTR
# --------------------------------------------------------------------------


@dataclass(frozen=True, repr=False)
class MultiQLTRDesign(Result):
    """qLTR hyperplanes for ``m`` inputs (Section 4.5 generalised): one design per ``rho``, ``Qd = rho C'C``.

    Attributes
    ----------
    designs : tuple of MultiHyperplaneDesign
    rhos : tuple of float
    H : (n, p) ndarray
        The target filter's prediction gain (the loop to recover at the output).
    alphas : (m,) ndarray
    R : (m, m) ndarray
        Input weight per actuator.
    A, B, C : ndarray
    dt : float or None
    single : object or None
        For ``m = 1``: the :class:`dvsc.design.QLTRDesign` (not in ``to_dict``).

    Examples
    --------
    >>> A, B = np.diag([0.5, 0.2, -0.3]), [[1.0, 0.0], [0.0, 1.0], [1.0, 1.0]]
    >>> q = multi_qltr_hyperplanes(A, B, [[1.0, 1.0, 1.0]], [[0.1]] * 3, [0.3, 0.1], [0.5, 1.0], dt=0.1)
    >>> len(q), q.compensator(0).ninputs, q.compensator(0).noutputs
    (2, 1, 2)
    """

    _plot_kind: ClassVar[str | None] = None

    designs: tuple = field(repr=False)
    rhos: tuple
    H: np.ndarray
    alphas: np.ndarray
    R: np.ndarray
    A: np.ndarray
    B: np.ndarray
    C: np.ndarray
    dt: float | None = None
    single: Any = field(default=None, repr=False, metadata={"json": False})

    def __len__(self) -> int:
        return len(self.designs)

    def __iter__(self):
        return iter(self.designs)

    def __getitem__(self, i: int) -> MultiHyperplaneDesign:
        return self.designs[i]

    def compensator(self, i: int = -1) -> Any:
        """``K(z) = F (zI - A + BF + HC)^-1 H`` of design ``i`` (``u = -K y``), a ``control.StateSpace``; needs ``dt``."""
        if self.dt is None:
            raise InputError("the sample time is unknown: give dt or design from a discrete control.StateSpace")
        return compensator(self.A, self.B, self.C, self.designs[i].F, self.H, dt=self.dt)


@system_args("A", "B", "C", dt="dt")
def multi_qltr_hyperplanes(A: Any, B: Any, C: Any, H: Any, alphas: Any, rhos: Any, *, R: Any = None,
                           method: str = "constrained", metric: str = "reachability", directions: Any = "auto",
                           dt: float | None = None) -> MultiQLTRDesign:
    """qLTR sliding hyperplanes for ``m`` inputs: :func:`multi_lqr_hyperplane` with ``Qd = rho C'C`` per ``rho``.

    Parameters
    ----------
    A : (n, n) array_like or control.StateSpace
        Discrete plant; a discrete system stands for ``A, B, C`` (and gives ``dt``).
    B : (n, m) array_like
    C : (p, n) array_like
        The outputs to recover at (the head position).
    H : (n, p) array_like
        Target filter prediction gain (kept for the loop analysis).
    alphas : float or (m,) array_like
    rhos : sequence of float > 0
    R : None, float, (m,) or (m, m) array_like
        Input weighting per actuator.
    method, metric, directions
        As :func:`multi_lqr_hyperplane`.
    dt : float, optional

    Returns
    -------
    MultiQLTRDesign

    Raises
    ------
    InputError, DimensionError
        Bad shapes, ``C = 0``, a bad ``rho``; what :func:`multi_lqr_hyperplane`
        raises for a ``rho`` (prefixed with it).

    Examples
    --------
    >>> A, B = np.diag([0.5, 0.2, -0.3]), [[1.0, 0.0], [0.0, 1.0], [1.0, 1.0]]
    >>> q = multi_qltr_hyperplanes(A, B, [[1.0, 1.0, 1.0]], [[0.1]] * 3, [0.3, 0.1], [1.0])
    >>> float(q[0].alpha_errors.max()) < 1e-12
    True
    """
    A, B = check_AB(A, B)
    n, m = B.shape
    C = as_matrix(C, "C", shape=(None, n))
    if not C.any():
        raise InputError("C must not be zero: Qd = rho C'C would be zero for every rho")
    H = as_matrix(H, "H", shape=(n, C.shape[0]))
    rl = _rhos(rhos)
    dt = None if dt is None else positive(dt, "dt")
    Rm = input_weight(R, m)
    al = _alphas(alphas, m)
    if m == 1 and isinstance(directions, str) and directions in ("auto", "optimal"):
        q = qltr_hyperplanes(A, B, C, H, float(al[0]), rl, method=method, R=float(Rm[0, 0]), metric=metric, dt=dt)
        designs = tuple(_wrap_single(A, B, d, from_single(d.weight), dt) for d in q)
        return MultiQLTRDesign(designs, q.rhos, H, al, Rm, A, B, C, dt, q)
    CtC = C.T @ C
    out: list[MultiHyperplaneDesign] = []
    for rho in rl:
        try:
            out.append(multi_lqr_hyperplane(A, B, rho * CtC, al, R=Rm, method=method, metric=metric,
                                            directions=directions, start=out[-1] if out else None, dt=dt))
        except DvscError as exc:
            raise type(exc)(f"rho = {rho:g}: {exc}") from exc
    return MultiQLTRDesign(tuple(out), tuple(float(r) for r in rl), H, al, Rm, A, B, C, dt)
