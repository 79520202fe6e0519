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

**Anti-windup** of a limited actuator ``l`` (the PZT command limit; :func:`anti_windup`, the model-recovery
anti-windup of Zaccarian and Teel, Modern Anti-windup Synthesis, 2011, ch. 4)::

    v_aw    = -F_aw xi                                   added to the controller's outputs v (row l of F_aw is 0)
    xi(k+1) = A xi + B v_aw + B_u (u_l,applied - u_l)     the model of what the limit took away
    the controller is fed y - C xi (its observer the law's outputs v, as without the limit)

``B_u`` is the column through which actuator ``l``'s applied input (after its blocks) enters the model and
``F_aw`` the LQR gain of ``(A, B_others)`` (``Qd = rho C'C``, ``R = I``; row ``l`` zero): the other actuators
(the VCM) take over what the limited one cannot do. With the model exact the plant state is that of the
unlimited loop plus ``xi``: the controller (observer, sliding variables, law) sees the loop it would have
had without the limit, and the limit's effect ``C xi`` decays through the Schur ``A - B F_aw``. The model
is driven by the very ``v_aw`` the actuators get (not through ``A - B F_aw`` formed once): its rounding
then stays that of the plant model's. Feeding the
observer the applied command alone is not enough here: with the PZT held the VCM row of ``F`` alone does not
stabilize the example (``A - B_vcm F_vcm`` has a pair at ``|z| = 1.03``, ~1.8 kHz), and back-calculating
``v`` through the PZT blocks runs their inverse (the trapezoidal integrator's zero at ``z = -1``).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any, ClassVar

import numpy as np

from .._result import Result
from .._validate import as_matrix, as_system
from ..errors import DvscError, InputError
from .multi import MultiDvscLaw

__all__ = ["MultiImplementedController", "multi_implemented_controller", "CONVENTIONS", "AntiWindup",
           "anti_windup", "AW_RHO"]

#: ``Qd = rho C'C`` (``R = I``) of the anti-windup gain: the hyperplane design's default weight
#: (:func:`dvsc.pipeline.dual.design_dual_dvsc`, ``rho = 1e6``, ``R_vcm = 1``), with the limited actuator
#: taken out. The example's anti-windup loop is in the cheap-control limit from ~1e4 up (its poles do not move).
AW_RHO = 1e6

#: The signal conventions of :class:`MultiImplementedController`, kept in its JSON (module docstring).
CONVENTIONS = ("discrete LTI inside the boundary layer (every |S_i| <= phi_i, or ||Phi^-1 S|| <= 1 for the unit "
               "vector); inputs: y = measured head position, r = target (the law sees y - r); outputs: u_i = "
               "actuator inputs, S_i = -G x_hat; law: u_c = -F x_hat + v, F = (G B)^-1 (G A - Lambda G), full law "
               "v = (G B)^-1 K (sw(S) - Phi^-1 S); observer x_hat(k+1) = A x_hat + B u_a + H (y - r - C x_hat)")


class ControllerSignals:
    """What every multi-input DVSC controller object answers from its ``A, B, C, D, ts``, signal names and
    ``law`` (the prediction form here, the current form in :mod:`dvsc.pipeline.dual_current`)."""

    @property
    def m(self) -> int:
        """Number of actuators."""
        return self.law.m  # type: ignore[attr-defined]

    @property
    def poles(self) -> np.ndarray:
        """Eigenvalues of ``A`` (the controller's own poles)."""
        return np.linalg.eigvals(self.A)  # type: ignore[attr-defined]

    def statespace(self) -> Any:
        """The controller inside the layer as a discrete ``control.StateSpace`` with named signals."""
        import control  # ~1.3 s CPU to import (docs/STATUS.md): only when a system object is asked for

        k: Any = self
        return control.ss(k.A, k.B, k.C, k.D, k.ts, inputs=list(k.inputs), outputs=list(k.outputs),
                          states=list(k.states), name=k.name)


@dataclass(frozen=True, repr=False)
class MultiImplementedController(ControllerSignals, Result):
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

    def applied_form(self) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        """``(A, B, C, D)`` with inputs ``[y, r, u_a (m)]`` (the applied plant input) and the same outputs."""
        law, H, Cm = self.law, self.H, self.model_C
        A = law.A - H @ Cm
        B = np.hstack([H, -H, law.B])
        return A, B, self.C.copy(), np.zeros((self.C.shape[0], B.shape[1]))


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


@dataclass(frozen=True, repr=False)
class AntiWindup(Result):
    """The anti-windup compensator of one limited actuator (module docstring).

    Attributes
    ----------
    limited : int
        The limited actuator (0-based).
    A, B : ndarray
        The controller's model (``xi(k+1) = A xi + B v_aw + Bu d``).
    F : (m, n) ndarray
        ``F_aw`` (``v_aw = -F_aw xi``), its row ``limited`` zero; ``A - B F_aw`` is Schur.
    Bu : (n,) ndarray
        Where the limited actuator's applied input (after its blocks) enters the model.
    C : (n,) ndarray
        The measured row of the model.
    rho : float

    Examples
    --------
    >>> aw = anti_windup(multi_implemented_controller((np.diag([1.0, 0.5]), np.eye(2), [[1.0, 1.0]]), np.eye(2),
    ...                                               K=0.5, phi=1.0, H=[[0.1], [0.1]], ts=1e-4))
    >>> aw.limited, aw.F[1].tolist(), bool(np.max(np.abs(np.linalg.eigvals(aw.closed))) < 1)
    (1, [0.0, 0.0], True)
    """

    _plot_kind: ClassVar[str | None] = None

    limited: int
    A: np.ndarray
    B: np.ndarray
    F: np.ndarray
    Bu: np.ndarray
    C: np.ndarray
    rho: float

    @property
    def closed(self) -> np.ndarray:
        """``A - B F_aw``, the compensator's own dynamics (Schur)."""
        return self.A - self.B @ self.F


def _chain_gain(blocks: Any) -> tuple[float, int]:
    """``(feedthrough, states)`` of one actuator's chain of SISO blocks."""
    d, ns = 1.0, 0
    for b in blocks:
        D = np.atleast_2d(np.asarray(b.D, float))
        d *= float(D[0, 0])
        ns += int(np.atleast_2d(np.asarray(b.A, float)).shape[0]) if np.size(b.A) else 0
    return d, ns


def anti_windup(controller: MultiImplementedController, blocks: Any = None, *, limited: int = -1,
                rho: float = AW_RHO) -> AntiWindup:
    """The anti-windup compensator of actuator ``limited`` (module docstring).

    Parameters
    ----------
    controller : MultiImplementedController
    blocks : sequence of sequences of blocks, optional
        Per actuator, the input blocks its design model includes
        (:meth:`~dvsc.models.dual_stage.DualStagePlant.with_input_blocks`: their states are the model's
        last ones, the bare model's rows of ``B`` carry the chain's feedthrough). Default: none.
    limited : int
        The limited actuator (default the last: the PZT); may count from the end.
    rho : float
        ``Qd = rho C'C`` of the other actuators' LQR gain.

    Returns
    -------
    AntiWindup

    Raises
    ------
    InputError
        A bad index or ``rho``, blocks that do not fit the model, a limited chain without feedthrough
        (its applied input cannot be placed in the model), an LQR problem without a stabilizing solution.

    Examples
    --------
    >>> k = multi_implemented_controller(([[1.0, 0.0], [0.0, 0.5]], [[1e-4, 0.0], [0.0, 1e-3]], [[1.0, 1.0]]),
    ...                                  [[1e4, 0.0], [0.0, 1e3]], K=[0.5, 0.6], phi=1.0, H=[[0.3], [0.1]], ts=1e-4)
    >>> aw = anti_windup(k)
    >>> aw.Bu.tolist(), bool(aw.F[0, 0] > 0)
    ([0.0, 0.001], True)
    """
    from ..lti import dlqr  # the Riccati solver: only when a compensator is built

    if not isinstance(controller, MultiImplementedController):
        raise InputError(f"controller must be a MultiImplementedController; got {type(controller).__name__}")
    law = controller.law
    n, m = law.B.shape
    if isinstance(limited, bool) or not isinstance(limited, (int, np.integer)) or not -m <= limited < m:
        raise InputError(f"limited must be an actuator index in -{m} .. {m - 1}; got {limited!r}")
    lc = int(limited) % m
    r = float(rho)
    if not 0.0 < r < float("inf"):
        raise InputError(f"rho must be a positive finite number; got {rho!r}")
    chains = [tuple(c) for c in blocks] if blocks is not None else [()] * m
    if len(chains) != m:
        raise InputError(f"blocks must give one sequence of input blocks per actuator ({m}); got {len(chains)}")
    gains = [_chain_gain(c) for c in chains]
    n_bare = n - sum(g[1] for g in gains)
    if n_bare < 1:
        raise InputError(f"the blocks have {n - n_bare} states; the controller's model has only {n}")
    d = gains[lc][0]
    if d == 0.0:
        raise InputError("the limited actuator's blocks have no feedthrough: its applied input cannot be placed "
                         "in the controller's model (no anti-windup)")
    Bu = np.zeros(n)
    Bu[:n_bare] = law.B[:n_bare, lc] / d
    others = [i for i in range(m) if i != lc]
    C = controller.model_C[0].copy()
    F = np.zeros((m, n))
    if others:
        try:
            res = dlqr(law.A, law.B[:, others], r * np.outer(C, C), np.eye(len(others)))
        except DvscError as exc:
            raise InputError(f"no anti-windup gain: the other actuators' LQR problem has no stabilizing "
                             f"solution ({exc})") from exc
        F[others] = res.K
    return AntiWindup(lc, law.A.copy(), law.B.copy(), F, Bu, C, r)
