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
from typing import Any, Literal, Sequence

import numpy as np

from .._json import jsonable as _jsonable

from .._validate import as_matrix, as_positive, check_AB, check_AC
from ..errors import InputError

__all__ = ["LTRDesign", "lqg_ltr", "recover_target", "compensator", "compensator_matrices"]

Form = Literal["prediction", "current", "predicting_current"]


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

    See :func:`compensator`; ``H`` is ``H_p`` for ``form="prediction"`` and
    ``H_f`` (current-estimator gain) for the two current forms.
    """
    A, B = check_AB(A, B)
    A, C = check_AC(A, C)
    n, m = B.shape
    p = C.shape[0]
    F = as_matrix(F, "F", shape=(m, n))
    H = as_matrix(H, "H", shape=(n, p))
    if form not in ("prediction", "current", "predicting_current"):
        raise InputError(f"form must be 'prediction', 'current' or 'predicting_current'; got {form!r}")
    if form != "prediction" and not discrete:
        raise InputError(f"form={form!r} is a discrete-time observer (Section 3.2.4); give dt")
    if form == "prediction":
        Hp = H
    elif form == "predicting_current":
        Hp = A @ H
    else:  # current
        Abf = A - B @ F
        IHC = np.eye(n) - H @ C
        return Abf @ IHC, Abf @ H, F @ IHC, F @ H
    return A - B @ F - Hp @ C, Hp, F, np.zeros((m, p))


def compensator(
    A: Any,
    B: Any,
    C: Any,
    F: Any,
    H: Any,
    *,
    form: Form = "prediction",
    dt: float | None = None,
):
    """The model-based compensator ``K`` as a python-control ``StateSpace``.

    Implements ``K(s) = F (sI - A + BF + HC)^{-1} H`` (Lemma 3.1, Figure 3.3)
    and its discrete twins for the observer forms of eqs. (3.20)-(3.24).
    Convention: ``u = -K y`` (negative feedback), so the loop broken at the
    plant output is ``G K`` (Figures 3.1, 4.3, 5.4).

    Parameters
    ----------
    A, B, C : arrays
        Design plant (discrete when ``dt`` is given).
    F : (m, n) array
        State feedback ``u = -F x_hat``.
    H : (n, p) array
        ``form="prediction"``: the prediction gain ``H_p`` (eq. 3.20; the
        thesis's ``H``). ``form="current"`` and ``"predicting_current"``: the
        current-estimator gain ``H_f`` (eqs. 3.22-3.23; ``M`` of ``dlqe``).
    form : {"prediction", "current", "predicting_current"}
    dt : float, optional
        Sampling time (None: continuous; only ``"prediction"`` is allowed).
    """
    import control

    Ak, Bk, Ck, Dk = compensator_matrices(A, B, C, F, H, form=form, discrete=dt is not None)
    if dt is not None:
        dt = as_positive(dt, "dt")
    return control.ss(Ak, Bk, Ck, Dk, dt if dt is not None else 0)


@dataclass(frozen=True)
class LTRDesign:
    """One LQG/LTR recovery design (Example 3.1).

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
    """

    rho: float
    F: np.ndarray
    H: np.ndarray
    A: np.ndarray = field(repr=False)
    B: np.ndarray = field(repr=False)
    C: np.ndarray = field(repr=False)
    dt: float | None
    discretization: str
    lqr: Any = field(repr=False)
    closed_loop_poles: np.ndarray = field(repr=False)

    @property
    def riccati_residual(self) -> float:
        return float(self.lqr.residual)

    def compensator(self, form: Form = "prediction", *, H_f: Any | None = None):
        """``K`` as a python-control system (``u = -K y``); the current forms need ``H_f``."""
        if form == "prediction":
            return compensator(self.A, self.B, self.C, self.F, self.H, form=form, dt=self.dt)
        if H_f is None:
            raise InputError(f"form={form!r} needs the current-estimator gain H_f (the target filter's M)")
        return compensator(self.A, self.B, self.C, self.F, H_f, form=form, dt=self.dt)

    def loop(self, omega: Any):
        """Compensator loop ``G K`` (:class:`dvsc.analysis.LoopResponse`)."""
        from ..analysis.frequency import compensator_loop

        return compensator_loop(self.A, self.B, self.C, self.F, self.H, omega, dt=self.dt, name=f"rho = {self.rho:g}")

    def recovery(self, omega: Any, **kwargs: Any):
        """:func:`dvsc.analysis.recovery_error` of this design."""
        from ..analysis.recovery import recovery_error

        return recovery_error(self.A, self.B, self.C, self.F, self.H, omega, dt=self.dt, **kwargs)

    def to_dict(self) -> dict[str, Any]:
        return {
            "rho": self.rho,
            "F": _jsonable(self.F),
            "H": _jsonable(self.H),
            "dt": self.dt,
            "discretization": self.discretization,
            "riccati_residual": self.riccati_residual,
            "closed_loop_poles": _jsonable(self.closed_loop_poles),
        }

    def plot(self, ax: Any = None, omega: Any = None) -> Any:
        """Sigma plot of the compensator loop."""
        if omega is None:
            hi = np.pi / self.dt if self.dt else 1e5
            omega = np.logspace(-3, np.log10(hi), 400)
        return self.loop(omega).plot(ax=ax)


def lqg_ltr(
    A: Any,
    B: Any,
    C: Any,
    H: Any,
    rhos: Sequence[float],
    *,
    ts: float | None = None,
    discretization: Literal["lqrd", "dlqr"] = "lqrd",
    tol: float = 1e-10,
) -> tuple[LTRDesign, ...]:
    """Cheap-control recovery designs ``F(rho)``, ``Q = C'C``, ``R = rho I`` (Lemma 3.1).

    Parameters
    ----------
    A, B, C : arrays
        The *continuous* design plant (for Example 3.1 the
        integrator-augmented RPV, eqs. 3.8-3.9).
    H : (n, p) array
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
        Riccati residual tolerance; every solution is checked and a
        :class:`dvsc.errors.RiccatiError` is raised if it fails.

    Returns
    -------
    tuple of LTRDesign, in the order of ``rhos``.
    """
    from .. import lti

    A, B = check_AB(A, B)
    A, C = check_AC(A, C)
    n, m = B.shape
    p = C.shape[0]
    H = as_matrix(H, "H", shape=(n, p))
    if discretization not in ("lqrd", "dlqr"):
        raise InputError(f"discretization must be 'lqrd' or 'dlqr'; got {discretization!r}")
    rho_list = [as_positive(r, "rho") for r in np.atleast_1d(np.asarray(rhos, dtype=float))]
    if not rho_list:
        raise InputError("rhos must hold at least one value")
    Q = C.T @ C
    if ts is not None:
        ts = as_positive(ts, "ts")
        Ad, Bd = lti.c2d(A, B, ts)
    out = []
    for rho in rho_list:
        R = rho * np.eye(m)
        if ts is None:
            res = lti.lqr(A, B, Q, R, tol=tol)
            Ap, Bp, kind = A, B, "continuous"
        elif discretization == "lqrd":
            res = lti.lqrd(A, B, Q, R, ts, tol=tol)
            Ap, Bp, kind = Ad, Bd, "lqrd"
        else:
            res = lti.dlqr(Ad, Bd, Q, R, tol=tol)
            Ap, Bp, kind = Ad, Bd, "dlqr"
        F = np.asarray(res.K, dtype=float)
        out.append(
            LTRDesign(
                rho=rho, F=F, H=H, A=Ap, B=Bp, C=C, dt=ts, discretization=kind, lqr=res,
                closed_loop_poles=np.linalg.eigvals(Ap - Bp @ F),
            )
        )
    return tuple(out)


def recover_target(
    target: Any,
    rhos: Sequence[float],
    *,
    discretization: Literal["lqrd", "dlqr"] = "lqrd",
    tol: float = 1e-10,
) -> tuple[LTRDesign, ...]:
    """:func:`lqg_ltr` for a :class:`dvsc.design.target.TargetFilter` (continuous or discrete)."""
    if target.discrete:
        if target.A_c is None:
            raise InputError("this discrete target filter has no continuous plant (A_c); call lqg_ltr with dlqr data")
        return lqg_ltr(target.A_c, target.B_c, target.C, target.H, rhos, ts=target.ts, discretization=discretization, tol=tol)
    return lqg_ltr(target.A, target.B, target.C, target.H, rhos, tol=tol)
