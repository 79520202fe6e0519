"""Sensitivity ``S``, complementary sensitivity ``T`` and control sensitivity ``K S`` of a plant-controller pair.

Convention: negative feedback ``u = -K y`` (as the thesis's compensators,
Figures 3.3 and 4.3), loop broken at the plant output ``L = P K``,

    S = (I + P K)^{-1},   T = P K S,   K S  (the transfer to the plant input u,
    up to sign, from an output disturbance or a reference).

Peaks are exact (:func:`dvsc.analysis.closedloop.refine_peak`: grid, then
certified by level sets on a realization of each function); for MIMO loops the largest
singular value is used. An unstable closed loop has no peaks (None, with
the reason).
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any, Literal

import numpy as np

from .._format import db as fmt_db
from .._format import quantity
from .._result import Result
from .._validate import SystemData
from ..errors import DimensionError, InputError
from ..lti.freqresp import ReducedSystems, as_omega, singular_values
from ._common import db, system_input
from .closedloop import (add_pole_points, default_grid, refine_peak, sensitivity_realization, stability,
                         unity_feedback_poles)
from .responses import inverse_stack

__all__ = ["Sensitivities", "SensitivityPeak", "sensitivities", "sensitivity_peak", "series_loop"]

#: Relative difference under which two sample times count as one time base.
SAME_DT_REL = 1e-12

_WHICH = ("S", "T", "KS")


def series_loop(P: SystemData, K: SystemData) -> SystemData:
    """``L = P K`` (``K`` first, then ``P``) as one state space, states ``[x_P; x_K]``.

    Parameters
    ----------
    P, K : SystemData
        Plant and controller.

    Returns
    -------
    SystemData

    Raises
    ------
    InputError
        Different time bases.
    DimensionError
        ``P K`` not defined.

    Examples
    --------
    >>> P = SystemData(np.array([[0.0]]), np.array([[1.0]]), np.array([[1.0]]), np.zeros((1, 1)), None)
    >>> K = SystemData(np.zeros((0, 0)), np.zeros((0, 1)), np.zeros((1, 0)), np.array([[3.0]]), None)
    >>> series_loop(P, K).B
    array([[3.]])
    """
    if (P.dt is None) != (K.dt is None) or (P.dt is not None and abs(P.dt - K.dt) > SAME_DT_REL * P.dt):
        raise InputError(f"P and K must share a time base; got dt={P.dt} and dt={K.dt}")
    p, m = P.C.shape[0], P.B.shape[1]
    if K.C.shape[0] != m or K.B.shape[1] != p:
        raise DimensionError(f"P is {p}x{m}, so K must be {m}x{p} (inputs x outputs of P); "
                             f"got {K.C.shape[0]}x{K.B.shape[1]}")
    nP, nK = P.A.shape[0], K.A.shape[0]
    A = np.block([[P.A, P.B @ K.C], [np.zeros((nK, nP)), K.A]])
    B = np.vstack([P.B @ K.D, K.B])
    C = np.hstack([P.C, P.D @ K.C])
    return SystemData(A, B, C, P.D @ K.D, P.dt)


@dataclass(frozen=True, repr=False)
class SensitivityPeak(Result):
    """The exact peak of a closed-loop gain (``max_w sigma_max``).

    Attributes
    ----------
    which : str
        ``"S"``, ``"T"`` or ``"KS"``.
    value : float or None
        The peak (absolute); None when the closed loop is unstable.
    value_db : float or None
    omega : float or None
        Where it is (rad/s).
    closed_loop_stable : bool
    unstable_reason : str or None

    Examples
    --------
    >>> import control
    >>> pk = sensitivity_peak(control.tf([1.0], [1.0, -1.0], 0.1), control.tf([0.5], [1.0], 0.1))
    >>> round(pk.value, 6)  # S = (z - 1)/(z - 0.5): largest at z = -1, 2/1.5
    1.333333
    """

    which: str
    value: float | None
    value_db: float | None
    omega: float | None
    closed_loop_stable: bool
    unstable_reason: str | None = None

    def summary(self) -> str:
        """One line: the peak, or why there is none."""
        if not self.closed_loop_stable:
            return f"closed loop UNSTABLE ({self.unstable_reason}): no peak {self.which}"
        return f"peak |{self.which}| {fmt_db(self.value_db)} at {quantity(self.omega, 'rad/s')}"


@dataclass(frozen=True, repr=False)
class Sensitivities(Result):
    """``S``, ``T`` and ``K S`` of a plant-controller pair over frequency, with their exact peaks.

    Attributes
    ----------
    omega : ndarray (nw,)
    dt : float or None
    S, T : ndarray (nw, p, p), complex
    KS : ndarray (nw, m, p), complex
    sigma_S, sigma_T, sigma_KS : ndarray
        Singular values (descending) at each frequency.
    closed_loop_poles : ndarray
    closed_loop_stable : bool
    unstable_reason : str or None
    peaks : dict
        ``{"S": SensitivityPeak, "T": ..., "KS": ...}``.

    Examples
    --------
    >>> import control
    >>> r = sensitivities(control.tf([1.0], [1.0, -1.0], 0.1), control.tf([0.5], [1.0], 0.1), np.logspace(-2, 1.4, 50))
    >>> r.S.shape[1:], round(r.peaks["T"].value, 4)  # T = 0.5/(z - 0.5): 1 at z = 1
    ((1, 1), 1.0)
    """

    _plot_kind = "sensitivities"

    omega: np.ndarray
    dt: float | None
    S: np.ndarray = field(repr=False)
    T: np.ndarray = field(repr=False)
    KS: np.ndarray = field(repr=False)
    sigma_S: np.ndarray = field(repr=False)
    sigma_T: np.ndarray = field(repr=False)
    sigma_KS: np.ndarray = field(repr=False)
    closed_loop_poles: np.ndarray = field(repr=False)
    closed_loop_stable: bool
    unstable_reason: str | None
    peaks: dict = field(default_factory=dict)


class _Evaluator:
    """``S``, ``T``, ``K S`` at any frequencies from the reduced ``L = P K`` and ``K``."""

    def __init__(self, L: SystemData, K: SystemData) -> None:
        self.Lr = ReducedSystems(L.A, L.B, L.C, L.D, dt=L.dt)
        self.Kr = ReducedSystems(K.A, K.B, K.C, K.D, dt=K.dt)
        self.eye = np.eye(L.C.shape[0])

    def __call__(self, w: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        Lw = self.Lr(w)
        S = inverse_stack(self.eye + Lw)
        with np.errstate(all="ignore"):
            return S, Lw @ S, self.Kr(w) @ S

    def sigma_max(self, which: str):
        k = _WHICH.index(which)
        return lambda w: singular_values(self(np.asarray(w, dtype=float))[k])[:, 0]


def _loop(P: Any, K: Any, dt: Any, omega: Any) -> tuple:
    """``(K, L, closed-loop poles, stable, reason, grid, evaluator)`` of the loop ``L = P K``."""
    p = system_input(P, "P", dt=dt)
    k = system_input(K, "K", dt=dt)
    L = series_loop(p, k)
    cl = unity_feedback_poles(L)
    stable, reason = stability(cl, L.dt)
    poles = np.concatenate([cl, np.linalg.eigvals(L.A) if L.A.size else np.empty(0)])
    w = default_grid(poles, L.dt) if omega is None else add_pole_points(as_omega(omega), poles, L.dt)
    return k, L, cl, stable, reason, w, _Evaluator(L, k)


def _realization(L: SystemData, K: SystemData, which: str) -> tuple:
    """``(A, B, C, D)`` of ``S``, ``T`` or ``K S`` (states of ``L = P K``: ``[x_P; x_K]``), for the peak certificate.

    ``e = S r`` is the input of ``L``; ``T r = C x + D e`` its output; ``K S r = C_K x_K + D_K e``.
    """
    A, B, C_S, D_S = sensitivity_realization(L)
    if which == "S":
        return A, B, C_S, D_S
    if which == "T":
        return A, B, L.C + L.D @ C_S, L.D @ D_S
    nK = K.A.shape[0]
    CK = np.hstack([np.zeros((K.C.shape[0], L.A.shape[0] - nK)), K.C])
    return A, B, CK + K.D @ C_S, K.D @ D_S


def _peak(ev: _Evaluator, which: str, w: np.ndarray, values: np.ndarray, cl: np.ndarray, dt, stable, reason,
          system: tuple | None = None):
    if not stable:
        return SensitivityPeak(which, None, None, None, False, reason)
    v, x = refine_peak(ev.sigma_max(which), w, values, cl, dt, system=system)
    return SensitivityPeak(which, float(v), float(db(v)), float(x), True, None)


def sensitivities(P: Any, K: Any, omega: Any = None, *, dt: float | None = None) -> Sensitivities:
    """``S``, ``T``, ``K S`` of the loop ``P K`` (``u = -K y``) and their exact peaks.

    Parameters
    ----------
    P, K : control.StateSpace, control.TransferFunction or tuple (A, B, C[, D])
        Plant and controller on one time base (tuples take ``dt``).
    omega : array_like, optional
        Grid (rad/s); default spans the poles (as :func:`dvsc.analysis.margins`).
        Points are added around every lightly damped closed-loop pole.
    dt : float, optional
        Sample time of tuples of matrices.

    Returns
    -------
    Sensitivities

    Raises
    ------
    InputError
        Different time bases, ``I + D_P D_K`` singular.
    DimensionError
        ``P K`` not defined.

    Examples
    --------
    >>> import control
    >>> r = sensitivities(control.tf([1.0], [1.0, -1.0], 0.1), control.tf([0.5], [1.0], 0.1))
    >>> r.closed_loop_stable, round(r.peaks["S"].value_db, 3)
    (True, 2.499)
    """
    k, L, cl, stable, reason, w, ev = _loop(P, K, dt, omega)
    S, T, KS = ev(w)
    sv = {"S": singular_values(S), "T": singular_values(T), "KS": singular_values(KS)}
    peaks = {c: _peak(ev, c, w, sv[c][:, 0], cl, L.dt, stable, reason, _realization(L, k, c) if stable else None)
             for c in _WHICH}
    return Sensitivities(w, L.dt, S, T, KS, sv["S"], sv["T"], sv["KS"], cl, stable, reason, peaks)


def sensitivity_peak(
    P: Any, K: Any, *, omega: Any = None, dt: float | None = None, which: Literal["S", "T", "KS"] = "S"
) -> SensitivityPeak:
    """The exact peak of ``sigma_max(S)`` (or ``T``, ``K S``) for a plant-controller pair.

    Parameters
    ----------
    P, K : control.StateSpace, control.TransferFunction or tuple (A, B, C[, D])
        Plant and controller (``u = -K y``).
    omega : array_like, optional
        Grid (rad/s), refined around every complex closed-loop pole.
    dt : float, optional
        Sample time of tuples of matrices.
    which : {"S", "T", "KS"}
        Which closed-loop gain.

    Returns
    -------
    SensitivityPeak
        ``value`` None (with the reason) when the closed loop is unstable.

    Raises
    ------
    InputError
        Different time bases, an unknown ``which``.
    DimensionError
        ``P K`` not defined.

    Examples
    --------
    >>> import control
    >>> pk = sensitivity_peak(control.tf([1.0], [1.0, -1.0], 0.1), control.tf([0.5], [1.0], 0.1))
    >>> pk.summary()
    'peak |S| 2.5 dB at 31.4 rad/s'
    """
    if which not in _WHICH:
        raise InputError(f"which must be one of {_WHICH}; got {which!r}")
    k, L, cl, stable, reason, w, ev = _loop(P, K, dt, omega)
    f = ev.sigma_max(which)
    return _peak(ev, which, w, f(w) if stable else np.empty(0), cl, L.dt, stable, reason,
                 _realization(L, k, which) if stable else None)
