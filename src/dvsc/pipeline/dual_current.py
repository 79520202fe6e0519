"""The multi-input DVSC with a current (filter-form) observer: the law acts on ``x_hat(k|k)`` (issue 17).

Why: the prediction observer of :func:`dvsc.design.multi_implemented.multi_implemented_controller`
computes ``u(k)`` from ``x_hat(k|k-1)``, so the measurement of sample ``k`` first acts at ``k + 1``.
On the dual-stage example that extra sample (25 us: 27 deg at 3 kHz on top of the plant's 0.4 / 0.25
sample input delays) is what keeps the recovered loop below its target: whatever ``rho``, alphas and
PZT weight, the loop broken at the sensor is the same (the qLTR is at its limit) and lags the
Kalman target by 7-17 deg at 2-3 kHz, crossing over at ~2.5 kHz for a 3-4 kHz target. The
baseline (a PID and an integral law with feedthrough) uses ``y(k)`` in ``u(k)``. The current
observer does too; its loop is the target's (crossover as requested), with the same
``G``, ``F``, ``K``, ``phi`` of the hyperplane design (eqs. 2.42-2.47 per channel).

One control step (signal conventions of :data:`CURRENT_CONVENTIONS`; ``M`` the target filter's gain,
``H = A M``, :class:`~dvsc.pipeline.target.TargetDesign`)::

    correct  x_hat = x_bar + M (y_c - C x_bar),   y_c = y - r           (filter form of eq. 2.28)
    sliding  S = -G x_hat
    law      u_c = (G B)^-1 [G (I - A) x_hat + K sw(S)];   inside the layer u_c = -F x_hat
    predict  x_bar(k+1) = A x_hat + B u_a,   u_a the input the plant gets

so inside the layers the controller is the LTI system ``x_bar(k+1) = (A - B F)(I - M C) x_bar +
(A - B F) M y_c``, ``u = -F (I - M C) x_bar - F M y_c`` (feedthrough ``-F M``). The sliding dynamics
are those of the prediction form with ``x_hat(k|k)`` in place of ``x_hat(k|k-1)``
(``S(k+1) = Lambda S(k)`` on the model inside the layer, :mod:`dvsc.design.multi`).

:class:`CurrentDvscController` keeps the fields of
:class:`~dvsc.design.multi_implemented.MultiImplementedController` plus ``M``;
:func:`loop_view` gives the prediction-shaped object the loop analysis
(:func:`dvsc.analysis.mimo.dual_loop`) reads (its ``A, B, C, D`` are the current form's), and
:meth:`CurrentDvscController.model_twin` the prediction-form controller with the same law and model
(what the anti-windup compensator is built from: it depends on the law and the model only).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any, ClassVar

import numpy as np

from .._result import Result
from .._validate import as_matrix, as_system
from ..design.multi import MultiDvscLaw
from ..design.multi_implemented import ControllerSignals, MultiImplementedController
from ..errors import InputError

__all__ = ["CurrentDvscController", "current_dvsc_controller", "loop_view", "OBSERVERS", "CURRENT_CONVENTIONS"]

#: The observer forms of the multi-input DVSC: ``"prediction"`` (:mod:`dvsc.design.multi_implemented`) and
#: ``"current"`` (this module).
OBSERVERS = ("prediction", "current")

#: The signal conventions of :class:`CurrentDvscController`, kept in its JSON (module docstring).
CURRENT_CONVENTIONS = ("discrete LTI inside the boundary layer (every |S_i| <= phi_i, or ||Phi^-1 S|| <= 1 for the "
                       "unit vector); inputs: y = measured head position, r = target (the law sees y - r); outputs: "
                       "u_i = actuator inputs, S_i = -G x_hat; current observer: x_hat = x_bar + M (y - r - C x_bar), "
                       "law u_c = -F x_hat + v, F = (G B)^-1 (G A - Lambda G), full law v = (G B)^-1 K (sw(S) - "
                       "Phi^-1 S); x_bar(k+1) = A x_hat + B u_a")


@dataclass(frozen=True, repr=False)
class CurrentDvscController(ControllerSignals, Result):
    """The multi-input DVSC with a current observer, inside the boundary layer (module docstring).

    Attributes
    ----------
    A, B, C, D : ndarray
        Inputs ``[y, r]``, outputs :attr:`outputs` (``D`` is the feedthrough ``[-F; -G] M [1, -1]``).
    ts : float
    inputs, outputs, states : tuple of str
    law : MultiDvscLaw
    M : (n, 1) ndarray
        Filter (current observer) gain.
    H : (n, 1) ndarray
        ``A M``, the prediction gain of the same target.
    model_C : (1, n) ndarray
    Bv, Dv : ndarray
        Columns of the full law's extra input ``v``.
    name, conventions : str

    Examples
    --------
    >>> k = current_dvsc_controller((np.eye(2), np.eye(2), [[1.0, 1.0]]), np.eye(2), K=[0.5, 1.0], phi=[1.0, 1.0],
    ...                             M=[[0.1], [0.1]], ts=1e-4, names=("vcm", "pzt"))
    >>> k.outputs, bool(np.allclose(k.D[:2, 0], -k.law.F @ k.M[:, 0]))
    (('u_vcm', 'u_pzt', 'S_vcm', 'S_pzt'), True)
    """

    _plot_kind: ClassVar[str | None] = None

    A: np.ndarray
    B: np.ndarray
    C: np.ndarray
    D: np.ndarray
    ts: float
    inputs: tuple
    outputs: tuple
    states: tuple
    law: MultiDvscLaw
    M: np.ndarray
    H: np.ndarray
    model_C: np.ndarray
    Bv: np.ndarray
    Dv: np.ndarray
    name: str = "DVSC"
    conventions: str = CURRENT_CONVENTIONS
    observer: ClassVar[str] = "current"

    def applied_form(self) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        """``(A, B, C, D)`` with inputs ``[y, r, u_a (m)]`` (the applied plant input) and the same outputs."""
        law, M, Cm = self.law, self.M, self.model_C
        n, m = law.B.shape
        P = np.eye(n) - M @ Cm
        A = law.A @ P
        B = np.hstack([law.A @ M, -law.A @ M, law.B])
        out = np.vstack([-law.F, -law.G])
        D = np.hstack([out @ M, -(out @ M), np.zeros((2 * m, m))])
        return A, B, out @ P, D

    def model_twin(self) -> MultiImplementedController:
        """The prediction-form controller with the same law, model and target (``H = A M``)."""
        law = self.law
        A = law.A - law.B @ law.F - self.H @ self.model_C
        return MultiImplementedController(A, np.hstack([self.H, -self.H]), np.vstack([-law.F, -law.G]),
                                          np.zeros_like(self.D), self.ts, self.inputs, self.outputs, self.states, law,
                                          self.H.copy(), self.model_C.copy(), self.Bv.copy(), self.Dv.copy(),
                                          self.name)


def current_dvsc_controller(model: Any, G: Any, *, K: Any, phi: Any, M: Any, switching: str = "sat",
                            ts: float | None = None, names: tuple[str, ...] | None = None,
                            name: str = "DVSC") -> CurrentDvscController:
    """The multi-input DVSC controller with a current observer (module docstring).

    Parameters
    ----------
    model : control.StateSpace or (A, B, C)
        Discrete design model, ``m`` inputs and one measured output.
    G : (m, n) array_like
        Sliding matrix.
    K, phi : float or (m,) array_like
        Sliding gains and boundary layers per channel.
    M : (n, 1) array_like
        Filter gain (the target filter's ``M``; ``H = A M``).
    switching : {"sat", "sgn", "unit"}
    ts : float, optional
        Sample time with a tuple model.
    names : tuple of str, optional
        Actuator names (default ``1 .. m``).
    name : str

    Returns
    -------
    CurrentDvscController

    Raises
    ------
    InputError, DimensionError
        A continuous model, more than one measured output, a gain of the wrong size, ``G B`` singular.

    Examples
    --------
    >>> k = current_dvsc_controller((np.eye(2), np.eye(2), [[1.0, 1.0]]), np.eye(2), K=0.5, phi=1.0,
    ...                             M=[[0.1], [0.1]], ts=1e-4)
    >>> k.inputs, k.law.alpha.tolist(), k.D.shape
    (('y', 'r'), [0.5, 0.5], (4, 2))
    """
    args = model[:3] if isinstance(model, tuple) else (model,)
    s = as_system(*args, dt=ts, name="model", domain="discrete")
    if s.C.shape[0] != 1:
        raise InputError(f"the design model must have one measured output (the head position); got {s.C.shape[0]}")
    n, m = s.B.shape
    law = MultiDvscLaw.make(s.A, s.B, G, K=K, phi=phi, switching=switching)
    Mm = as_matrix(M, "M", shape=(n, 1))
    nm = tuple(str(i + 1) for i in range(m)) if names is None else tuple(str(x) for x in names)
    if len(nm) != m:
        raise InputError(f"names must give one name per actuator ({m}); got {len(nm)}")
    ABF = s.A - s.B @ law.F
    P = np.eye(n) - Mm @ s.C
    out = np.vstack([-law.F, -law.G])
    A = ABF @ P
    B = np.hstack([ABF @ Mm, -(ABF @ Mm)])
    D = np.hstack([out @ Mm, -(out @ Mm)])
    outs = tuple(f"u_{x}" for x in nm) + tuple(f"S_{x}" for x in nm)
    Dv = np.vstack([np.eye(m), np.zeros((m, m))])
    return CurrentDvscController(A, B, out @ P, D, float(s.dt), ("y", "r"), outs,
                                 tuple(f"x_bar[{i}]" for i in range(n)), law, Mm, s.A @ Mm, s.C.copy(), s.B.copy(),
                                 Dv, str(name))


def loop_view(controller: Any) -> Any:
    """What :func:`dvsc.analysis.mimo.dual_loop` reads of ``controller`` (a current controller's LTI part).

    A :class:`CurrentDvscController` becomes a
    :class:`~dvsc.design.multi_implemented.MultiImplementedController` whose ``A, B, C, D`` are the current
    form's (same outputs and names); any other controller is returned as it is.

    Parameters
    ----------
    controller : CurrentDvscController, MultiImplementedController, DualBaseline or (A, B, C, D)

    Returns
    -------
    object

    Examples
    --------
    >>> k = current_dvsc_controller((np.eye(2), np.eye(2), [[1.0, 1.0]]), np.eye(2), K=0.5, phi=1.0,
    ...                             M=[[0.1], [0.1]], ts=1e-4)
    >>> v = loop_view(k)
    >>> type(v).__name__, bool(np.array_equal(v.D, k.D))
    ('MultiImplementedController', True)
    """
    if not isinstance(controller, CurrentDvscController):
        return controller
    k = controller
    return MultiImplementedController(k.A, k.B, k.C, k.D, k.ts, k.inputs, k.outputs, k.states, k.law, k.H, k.model_C,
                                      k.Bv, k.Dv, k.name, k.conventions)
