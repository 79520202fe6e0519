"""The multi-input DVSC controller as implemented: prediction observer, the law per channel, its linear part.

One control step (signal conventions of :class:`MultiImplementedController`)::

    inputs    y        measured head position (output units); r target (reference "error": the law sees y - r)
    observer  innov = y_c - C x_hat,   y_c = y (- r)                               (eq. 2.28)
    sliding   S = -G x_hat  (x_d = 0; the reference enters through y_c)          (Section 2.3.3)
    law       u_c = (G B)^-1 [G (I - A) x_hat + K sw(S)]                        (:mod:`dvsc.design.multi`)
              inside the layer: u_c = -F x_hat,  F = (G B)^-1 (G A - Lambda G)
    update    x_hat(k+1) = A x_hat + B u_a + H innov,   u_a the input the plant gets (= u_c in the linear loop)

The linear system inside the layer (:attr:`MultiImplementedController.A` ...)
has inputs ``[y, r]`` and outputs ``[u_1 .. u_m, S_1 .. S_m]``; the full law is
the same system with one more input ``v`` (``m`` entries) added to ``u_c``,
``v = (G B)^-1 K (sw(S) - Phi^-1 S)``, which does not change ``S`` within the
step. :meth:`MultiImplementedController.applied_form` has the plant input
``u_a`` as an explicit input (inputs ``[y, r, u_a]``) for a loop that limits
what the actuators get (the PZT stroke): the observer then sees the applied input.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any, ClassVar

import numpy as np

from .._result import Result
from .._validate import as_matrix, as_system
from ..errors import InputError
from .multi import MultiDvscLaw

__all__ = ["MultiImplementedController", "multi_implemented_controller", "CONVENTIONS"]

#: The signal conventions of :class:`MultiImplementedController`, kept in its JSON (module docstring).
CONVENTIONS = ("discrete LTI inside the boundary layer (every |S_i| <= phi_i, or ||Phi^-1 S|| <= 1 for the unit "
               "vector); inputs: y = measured head position, r = target (the law sees y - r); outputs: u_i = "
               "actuator inputs, S_i = -G x_hat; law: u_c = -F x_hat + v, F = (G B)^-1 (G A - Lambda G), full law "
               "v = (G B)^-1 K (sw(S) - Phi^-1 S); observer x_hat(k+1) = A x_hat + B u_a + H (y - r - C x_hat)")


@dataclass(frozen=True, repr=False)
class MultiImplementedController(Result):
    """The multi-input DVSC controller inside the boundary layer (module docstring).

    Attributes
    ----------
    A, B, C, D : ndarray
        Inputs ``[y, r]``, outputs :attr:`outputs`.
    ts : float
    inputs, outputs, states : tuple of str
    law : MultiDvscLaw
    H : (n, 1) ndarray
        Prediction observer gain.
    model_C : (1, n) ndarray
        The measured row of the design model.
    Bv, Dv : ndarray
        Columns of the full law's extra input ``v`` (``m`` entries).
    name, conventions : str

    Examples
    --------
    >>> k = multi_implemented_controller((np.eye(2), np.eye(2), [[1.0, 1.0]]), np.eye(2), K=[0.5, 1.0],
    ...                                  phi=[1.0, 1.0], H=[[0.1], [0.1]], ts=1e-4, names=("vcm", "pzt"))
    >>> k.outputs, k.A.shape
    (('u_vcm', 'u_pzt', 'S_vcm', 'S_pzt'), (2, 2))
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
    H: np.ndarray
    model_C: np.ndarray
    Bv: np.ndarray
    Dv: np.ndarray
    name: str = "DVSC"
    conventions: str = CONVENTIONS

    @property
    def m(self) -> int:
        """Number of actuators."""
        return self.law.m

    @property
    def poles(self) -> np.ndarray:
        """Eigenvalues of ``A`` (the controller's own poles)."""
        return np.linalg.eigvals(self.A)

    def applied_form(self) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        """``(A, B, C, D)`` with inputs ``[y, r, u_a (m)]`` (the applied plant input) and the same outputs."""
        law, H, Cm = self.law, self.H, self.model_C
        A = law.A - H @ Cm
        B = np.hstack([H, -H, law.B])
        return A, B, self.C.copy(), np.zeros((self.C.shape[0], B.shape[1]))

    def statespace(self) -> Any:
        """The controller inside the layer as a discrete ``control.StateSpace`` with named signals."""
        import control  # ~1.3 s CPU to import (docs/STATUS.md): only when a system object is asked for

        return control.ss(self.A, self.B, self.C, self.D, self.ts, inputs=list(self.inputs),
                          outputs=list(self.outputs), states=list(self.states), name=self.name)


def multi_implemented_controller(model: Any, G: Any, *, K: Any, phi: Any, H: Any, switching: str = "sat",
                                 ts: float | None = None, names: tuple[str, ...] | None = None,
                                 name: str = "DVSC") -> MultiImplementedController:
    """The multi-input DVSC controller as implemented (module docstring), with a prediction observer.

    Parameters
    ----------
    model : control.StateSpace or (A, B, C)
        Discrete design model (delay states included), ``m`` inputs and one measured output.
    G : (m, n) array_like
        Sliding matrix.
    K, phi : float or (m,) array_like
        Sliding gains and boundary layers per channel (``alpha_i = 1 - K_i / phi_i``).
    H : (n, 1) array_like
        Prediction observer gain (the target filter's).
    switching : {"sat", "sgn", "unit"}
        Kept for the full law.
    ts : float, optional
        Sample time with a tuple model.
    names : tuple of str, optional
        Actuator names (default ``1 .. m``): outputs ``u_<name>``, ``S_<name>``.
    name : str

    Returns
    -------
    MultiImplementedController

    Raises
    ------
    InputError, DimensionError
        A continuous model, more than one measured output, a gain of the wrong size, ``G B`` singular.

    Examples
    --------
    >>> k = multi_implemented_controller((np.eye(2), np.eye(2), [[1.0, 1.0]]), np.eye(2), K=0.5, phi=1.0,
    ...                                  H=[[0.1], [0.1]], ts=1e-4)
    >>> k.inputs, k.law.alpha.tolist()
    (('y', 'r'), [0.5, 0.5])
    """
    args = model[:3] if isinstance(model, tuple) else (model,)
    s = as_system(*args, dt=ts, name="model", domain="discrete")
    if s.C.shape[0] != 1:
        raise InputError(f"the design model must have one measured output (the head position); got {s.C.shape[0]}")
    n, m = s.B.shape
    law = MultiDvscLaw.make(s.A, s.B, G, K=K, phi=phi, switching=switching)
    Hm = as_matrix(H, "H", shape=(n, 1))
    nm = tuple(str(i + 1) for i in range(m)) if names is None else tuple(str(x) for x in names)
    if len(nm) != m:
        raise InputError(f"names must give one name per actuator ({m}); got {len(nm)}")
    A = s.A - s.B @ law.F - Hm @ s.C
    B = np.hstack([Hm, -Hm])
    C = np.vstack([-law.F, -law.G])
    D = np.zeros((2 * m, 2))
    outs = tuple(f"u_{x}" for x in nm) + tuple(f"S_{x}" for x in nm)
    Dv = np.vstack([np.eye(m), np.zeros((m, m))])
    return MultiImplementedController(A, B, C, D, float(s.dt), ("y", "r"), outs, tuple(f"x_hat[{i}]" for i in range(n)),
                                      law, Hm, s.C.copy(), s.B.copy(), Dv, str(name))
