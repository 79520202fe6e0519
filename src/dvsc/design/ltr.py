"""LQG/LTR recovery at the plant output (Sections 3.1-3.2, Example 3.1).

With the filter gain ``H`` of the target loop held fixed, the state feedback
``F`` is the cheap-control LQR gain for ``Q = C'C``, ``R = rho I`` and
``rho -> 0`` (eq. 3.4, Lemma 3.1): continuous ``lqr``, or in discrete time
``lqrd`` (continuous cost, sampled; Section 3.4) or ``dlqr`` (discrete
cost on the ZOH plant). The model-based compensator is

    K(s) = F (sI - A + BF + HC)^{-1} H                 (Lemma 3.1; eq. 4.8)

with ``u = -K y``, and in discrete time one of the observer forms of
Section 3.2.2:

* ``"prediction"`` (eqs. 3.20-3.21): ``x(k+1|k) = A x + B u + H_p (y - C x)``,
  ``u = -F x(k|k-1)``; ``K(z) = F (zI - A + BF + H_p C)^{-1} H_p``.
* ``"current"`` (eqs. 3.22-3.24): the filtered estimate
  ``x(k|k) = x(k|k-1) + H_f (y - C x(k|k-1))`` is fed back, ``u = -F x(k|k)``;
  ``K(z) = F(I - H_f C) (zI - (A - BF)(I - H_f C))^{-1} (A - BF) H_f + F H_f``.
* ``"predicting_current"``: eq. 3.22 alone, i.e. the prediction form with
  ``H_p = A H_f``.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any, ClassVar, Literal, Sequence

import numpy as np

from .._result import Result
from .._tol import RICCATI_RESIDUAL_MAX
from .._validate import as_matrix, as_positive, as_vector, check_AB, check_AC
from ..errors import InputError
from ..lti import c2d, dlqr, lqr, lqrd
from ._inputs import choice, positive
from ._interop import system_args
from .target import TargetFilter

__all__ = ["LTRDesign", "lqg_ltr", "recover_target", "compensator", "compensator_matrices"]

Form = Literal["prediction", "current", "predicting_current"]
FORMS: tuple[str, ...] = ("prediction", "current", "predicting_current")


@system_args("A", "B", "C", domain="any")
def compensator_matrices(
    A: Any,
    B: Any,
    C: Any,
    F: Any,
    H: Any,
    *,
    form: Form = "prediction",
    discrete: bool = False,
) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """``(Ak, Bk, Ck, Dk)`` of the model-based compensator, ``u = -K y``.

    Parameters
    ----------
    A : (n, n) array_like or control.StateSpace
        Design plant; a system stands for ``A, B, C`` (a discrete one sets ``discrete``).
    B : (n, m) array_like
    C : (p, n) array_like
    F : (m, n) array_like
        State feedback ``u = -F x_hat``.
    H : (n, p) array_like
        ``H_p`` for ``form="prediction"``, ``H_f`` (current-estimator gain)
        for the two current forms.
    form : {"prediction", "current", "predicting_current"}
    discrete : bool
        Whether the plant is discrete (the current forms need it).

    Returns
    -------
    (Ak, Bk, Ck, Dk) : tuple of ndarray

    Raises
    ------
    InputError, DimensionError
        Bad shapes, an unknown form, a current form in continuous time.

    Examples
    --------
    >>> Ak, Bk, Ck, Dk = compensator_matrices([[1.0]], [[1.0]], [[1.0]], [[0.5]], [[0.2]], discrete=True)
    >>> Ak.tolist(), Dk.tolist()
    ([[0.3]], [[0.0]])
    """
    A, B = check_AB(A, B)
    A, C = check_AC(A, C)
    n, m = B.shape
    p = C.shape[0]
    F = as_matrix(F, "F", shape=(m, n))
    H = as_matrix(H, "H", shape=(n, p))
    choice(form, "form", FORMS)
    if form != "prediction" and not discrete:
        raise InputError(f"form={form!r} is a discrete-time observer (Section 3.2.4); give dt")
    if form == "current":
        Abf = A - B @ F
        IHC = np.eye(n) - H @ C
        return Abf @ IHC, Abf @ H, F @ IHC, F @ H
    Hp = H if form == "prediction" else A @ H
    return A - B @ F - Hp @ C, Hp, F, np.zeros((m, p))


@system_args("A", "B", "C", dt="dt", domain="any")
def compensator(
    A: Any,
    B: Any,
    C: Any,
    F: Any,
    H: Any,
    *,
    form: Form = "prediction",
    dt: float | None = None,
) -> Any:
    """The model-based compensator ``K`` as a python-control ``StateSpace``.

    Implements ``K(s) = F (sI - A + BF + HC)^{-1} H`` (Lemma 3.1, Figure 3.3)
    and its discrete twins for the observer forms of eqs. (3.20)-(3.24).
    Convention: ``u = -K y`` (negative feedback), so the loop broken at the
    plant output is ``G K`` (Figures 3.1, 4.3, 5.4).

    Parameters
    ----------
    A : (n, n) array_like or control.StateSpace
        Design plant (discrete when ``dt`` is given); a system stands for
        ``A, B, C`` and gives ``dt``.
    B : (n, m) array_like
    C : (p, n) array_like
    F : (m, n) array_like
        State feedback ``u = -F x_hat``.
    H : (n, p) array_like
        ``form="prediction"``: the prediction gain ``H_p`` (eq. 3.20; the
        thesis's ``H``). ``form="current"`` and ``"predicting_current"``: the
        current-estimator gain ``H_f`` (eqs. 3.22-3.23; ``M`` of ``dlqe``).
    form : {"prediction", "current", "predicting_current"}
    dt : float, optional
        Sampling time (None: continuous; only ``"prediction"`` is allowed).

    Returns
    -------
    control.StateSpace

    Raises
    ------
    InputError, DimensionError
        As :func:`compensator_matrices`; a non-positive ``dt``.

    Examples
    --------
    >>> K = compensator([[1.0]], [[1.0]], [[1.0]], [[0.5]], [[0.2]], dt=0.1)
    >>> K.A.tolist(), K.dt
    ([[0.3]], 0.1)
    """
    # python-control costs ~1.3 s CPU to import (measured by the lead); only this constructor needs it
    import control

    if dt is not None:
        dt = as_positive(dt, "dt")
    Ak, Bk, Ck, Dk = compensator_matrices(A, B, C, F, H, form=form, discrete=dt is not None)
    return control.ss(Ak, Bk, Ck, Dk, dt if dt is not None else 0)


@dataclass(frozen=True, repr=False)
class LTRDesign(Result):
    """One LQG/LTR recovery design (Example 3.1).

    The loop and recovery analysis of a design is in :mod:`dvsc.analysis`
    (``compensator_loop(d.A, d.B, d.C, d.F, d.H, omega, dt=d.dt)``,
    ``recovery_error(d.A, d.B, d.C, d.F, d.H, omega, dt=d.dt)``); ``.plot()``
    draws the compensator loop.

    Attributes
    ----------
    rho : float
        Control weight, ``R = rho I``.
    F : ndarray (m, n)
        Cheap-control LQR gain, ``u = -F x_hat``.
    H : ndarray (n, p)
        Observer gain in prediction form (the target filter's ``H``).
    A, B, C : ndarray
        The design plant the compensator and loops use (discrete when ``dt``).
    dt : float or None
    discretization : str
        ``"continuous"``, ``"lqrd"`` or ``"dlqr"``.
    lqr : LQRResult
        The checked Riccati solution (``lqr.residual`` is its relative residual).
    closed_loop_poles : ndarray
        Eigenvalues of ``A - B F``.

    Examples
    --------
    >>> d = lqg_ltr([[-1.0]], [[1.0]], [[1.0]], [[2.0]], [1e-2])[0]
    >>> d.discretization, d.compensator().A.shape
    ('continuous', (1, 1))
    """

    _plot_kind: ClassVar[str] = "ltr_design"

    rho: float
    F: np.ndarray
    H: np.ndarray
    A: np.ndarray = field(repr=False)
    B: np.ndarray = field(repr=False)
    C: np.ndarray = field(repr=False)
    dt: float | None
    discretization: str
    lqr: Any = field(repr=False, metadata={"json": False})
    closed_loop_poles: np.ndarray = field(repr=False)

    @property
    def riccati_residual(self) -> float:
        return float(self.lqr.residual)

    def compensator(self, form: Form = "prediction", *, H_f: Any | None = None) -> Any:
        """``K`` as a python-control system (``u = -K y``); the current forms need ``H_f``."""
        if form == "prediction":
            return compensator(self.A, self.B, self.C, self.F, self.H, form=form, dt=self.dt)
        if H_f is None:
            raise InputError(f"form={form!r} needs the current-estimator gain H_f (the target filter's M)")
        return compensator(self.A, self.B, self.C, self.F, H_f, form=form, dt=self.dt)

    def to_statespace(self) -> Any:
        """The prediction-form compensator ``K`` (:meth:`compensator`)."""
        return self.compensator()

    def to_dict(self) -> dict[str, Any]:
        """JSON-ready fields (the plant matrices left out) plus the Riccati residual."""
        d = super().to_dict()
        for k in ("A", "B", "C"):
            d.pop(k, None)
        d["riccati_residual"] = self.riccati_residual
        return d


def _rhos(rhos: Any) -> list[float]:
    rl = as_vector(rhos, "rhos", finite=False)
    if rl.size == 0:
        raise InputError("rhos must hold at least one value")
    return [as_positive(r, "rho") for r in rl]


@system_args("A", "B", "C", domain="continuous")
def lqg_ltr(
    A: Any,
    B: Any,
    C: Any,
    H: Any,
    rhos: Sequence[float],
    *,
    ts: float | None = None,
    discretization: Literal["lqrd", "dlqr"] = "lqrd",
    tol: float = RICCATI_RESIDUAL_MAX,
) -> tuple[LTRDesign, ...]:
    """Cheap-control recovery designs ``F(rho)``, ``Q = C'C``, ``R = rho I`` (Lemma 3.1).

    Parameters
    ----------
    A : (n, n) array_like or control.StateSpace
        The *continuous* design plant (for Example 3.1 the
        integrator-augmented RPV, eqs. 3.8-3.9); a continuous system stands for ``A, B, C``.
    B : (n, m) array_like
    C : (p, n) array_like
    H : (n, p) array_like
        The fixed target-filter gain (prediction form; discrete if ``ts``).
    rhos : sequence of float
        Control weights (``rho -> 0`` recovers the target loop).
    ts : float, optional
        Sampling time: ``F`` is then a discrete gain and the returned design
        plant is the ZOH discretization (done once) of ``A, B``.
    discretization : {"lqrd", "dlqr"}
        With ``ts``: ``"lqrd"`` (default; continuous cost, ERRATA on listing
        B.2) or ``"dlqr"`` (discrete cost ``sum x'C'Cx + rho u'u`` on the ZOH plant).
    tol : float
        Riccati residual tolerance; every solution is checked.

    Returns
    -------
    tuple of LTRDesign
        In the order of ``rhos``.

    Raises
    ------
    InputError, DimensionError
        Bad arguments, a discrete system, an empty or non-positive ``rhos``.
    RiccatiError
        A Riccati solution fails its check.

    Examples
    --------
    >>> ds = lqg_ltr([[-1.0]], [[1.0]], [[1.0]], [[2.0]], [1.0, 1e-4])
    >>> [round(float(d.F[0, 0]), 6) for d in ds]
    [0.414214, 99.005]
    """
    A, B = check_AB(A, B)
    A, C = check_AC(A, C)
    n, m = B.shape
    H = as_matrix(H, "H", shape=(n, C.shape[0]))
    choice(discretization, "discretization", ("lqrd", "dlqr"))
    rho_list = _rhos(rhos)
    tol = positive(tol, "tol")
    Q = C.T @ C
    if ts is not None:
        ts = as_positive(ts, "ts")
        Ad, Bd = c2d(A, B, ts)
    out = []
    for rho in rho_list:
        R = rho * np.eye(m)
        if ts is None:
            res, Ap, Bp, kind = lqr(A, B, Q, R, tol=tol), A, B, "continuous"
        elif discretization == "lqrd":
            res, Ap, Bp, kind = lqrd(A, B, Q, R, ts, tol=tol), Ad, Bd, "lqrd"
        else:
            res, Ap, Bp, kind = dlqr(Ad, Bd, Q, R, tol=tol), Ad, Bd, "dlqr"
        F = np.asarray(res.K, dtype=float)
        out.append(LTRDesign(rho=rho, F=F, H=H, A=Ap, B=Bp, C=C, dt=ts, discretization=kind, lqr=res,
                             closed_loop_poles=np.linalg.eigvals(Ap - Bp @ F)))
    return tuple(out)


def recover_target(
    target: Any,
    rhos: Sequence[float],
    *,
    discretization: Literal["lqrd", "dlqr"] = "lqrd",
    tol: float = RICCATI_RESIDUAL_MAX,
) -> tuple[LTRDesign, ...]:
    """:func:`lqg_ltr` for a :class:`dvsc.design.target.TargetFilter` (continuous or discrete).

    Parameters
    ----------
    target : TargetFilter
        From :func:`dvsc.design.target.target_filter` (a discrete one keeps its continuous plant).
    rhos, discretization, tol
        As :func:`lqg_ltr`.

    Returns
    -------
    tuple of LTRDesign

    Raises
    ------
    InputError
        ``target`` is not a TargetFilter, or a discrete one without its continuous plant.
    RiccatiError
        As :func:`lqg_ltr`.

    Examples
    --------
    >>> from dvsc.design.target import target_filter
    >>> tf = target_filter([[-1.0]], [[1.0]], [[1.0]], method="athans", crossover=10.0)
    >>> len(recover_target(tf, [1e-2, 1e-4]))
    2
    """
    if not isinstance(target, TargetFilter):
        raise InputError(f"target must be a TargetFilter; got {type(target).__name__}")
    if target.discrete:
        if target.A_c is None:
            raise InputError("this discrete target filter has no continuous plant (A_c); call lqg_ltr with dlqr data")
        return lqg_ltr(target.A_c, target.B_c, target.C, target.H, rhos, ts=target.ts, discretization=discretization,
                       tol=tol)
    return lqg_ltr(target.A, target.B, target.C, target.H, rhos, tol=tol)
