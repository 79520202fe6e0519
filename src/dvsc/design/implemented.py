"""The DVSC controller as it is implemented: observer, augmentation, feedforward, law, fixed blocks.

:func:`implemented_controller` builds the linear system the controller is
inside the boundary layer (``|S| <= phi``), exactly as it runs, so that loop
analysis describes the loop that is simulated (issue 10.4: with
``augmentation = "bias"`` the design margins of the plant-only loop were
8.18 dB / 41.3 deg where the loop run had 6.79 dB / 33.1 deg).

One control step (signal conventions of :attr:`ImplementedController.statespace`)
-------------------------------------------------------------------------------
::

    inputs   y      measured plant output (sensor reading, output units)
             r      target (only with reference = "error" or a reference model)
    meas     y_c = Fy(y)        (Fy = output_blocks; y - r for reference = "error")
    observer innov = y_c - C_a xi,  prediction: x_est = xi;  current: x_est = xi + M innov
             x_hat = x_est[:n],  d_hat = d_row x_est                  (eqs. 2.25-2.32)
    sliding  S = G (x_d - x_hat)                                        (Section 2.3.3)
    law      u_c = [G (I - A) x_hat + G (x_d(k+1) - x_d(k)) + K sat(S/phi)] / (G B)   (eq. 2.33)
             inside the layer: u_c = -F x_hat + [G (A_ref - I) + (K/phi) G] x_d / GB + G B_ref r / GB,
             F = G (A - alpha I) / (G B), alpha = 1 - K/phi            (eq. 4.2)
    ffwd     u_l = u_c - d_hat   (feedforward on; Section 2.3.3)  or  u_l = u_c
    outputs  u = Fu(u_l)  (Fu = input_blocks; u goes to the plant)
             S, and d_hat when the observer is augmented
    update   prediction: xi(k+1) = A_a xi + B_a u_o + H innov           (eq. 2.28)
             current:    xi(k+1) = A_a x_est + B_a u_o                  (eqs. 3.22-3.23)
             u_o = u (observer_input = "plant", default: the observer sees what
             the plant gets) or u_l ("law"); x_d(k+1) = A_ref x_d + B_ref r.

States are ``[xi (observer, n_a); x_d (n, with a reference model);
input-block states; output-block states]``. Without a reference (regulation)
``x_d = 0``. The full nonlinear law is this system with one more input
``v`` added to ``u_c`` (:attr:`ImplementedController.full_statespace`):
``v = (K / GB) (sat(S/phi) - S/phi)`` (``switching = "sat"``) or
``(K / GB) (sgn(S) - S/phi)`` (``"sgn"``); ``S`` does not depend on ``v``
within the step, so there is no algebraic loop.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any, Literal, Sequence

import numpy as np

from .._result import Result
from .._validate import as_positive, as_system, as_vector
from ..errors import DimensionError, InputError
from ..models.augment import augment_bias, augment_disturbance_state
from ..models.disturbances import as_disturbances
from .blocks import SAMPLE_TIME_RTOL, FixedBlock, series_matrices
from .control_law import equivalent_feedback

__all__ = ["DvscLaw", "ObserverModel", "ImplementedController", "implemented_controller", "augmented_model",
           "KalmanWeights", "kalman_weights", "CONVENTIONS"]

Augmentation = Literal["none", "bias", "disturbance-state"]

#: The signal conventions of :attr:`ImplementedController.statespace`, kept in its JSON (module docstring).
CONVENTIONS = (
    "discrete LTI inside the boundary layer |S| <= phi; inputs: y = measured plant output (before output_blocks), "
    "r = target (reference 'error': the law sees y - r; reference 'model': x_d(k+1) = A_ref x_d + B_ref r); "
    "outputs: u = plant input (after input_blocks), S = G (x_d - x_hat), d_hat = d_row x_est (input units); "
    "law: u_c = -F x_hat + [G (A_ref - I) + (K/phi) G] x_d / GB + G B_ref r / GB + v, F = G (A - alpha I) / GB, "
    "alpha = 1 - K/phi, u = blocks(u_c - d_hat) with feedforward; full law: v = (K/GB)(sat(S/phi) - S/phi) "
    "(sgn: (K/GB)(sgn(S) - S/phi)) on the extra input of full_statespace"
)


@dataclass(frozen=True, repr=False)
class DvscLaw(Result):
    """Parameters of the full nonlinear DVSC law (eq. 2.33) on the design model ``(A, B)``.

    Attributes
    ----------
    A, B : ndarray
        Design model (``(n, n)``, ``(n, 1)``).
    G : ndarray
        Sliding surface row ``(n,)``; ``S = G (x_d - x_hat)``.
    K, phi, alpha : float
        Sliding gain, boundary layer, ``alpha = 1 - K/phi``.
    switching : {"sat", "sgn"}
    GB : float
    F : ndarray
        ``(1, n)``, eq. 4.2.

    Examples
    --------
    >>> law = DvscLaw.make([[1.0, 1e-4], [0.0, 1.0]], [[5e-9], [1e-4]], [1.0, 1e-4], K=0.5, phi=1.0)
    >>> law.alpha, law.F.shape
    (0.5, (1, 2))
    """

    A: np.ndarray
    B: np.ndarray
    G: np.ndarray
    K: float
    phi: float
    alpha: float
    switching: str
    GB: float
    F: np.ndarray

    @classmethod
    def make(cls, A: Any, B: Any, G: Any, *, K: float, phi: float, switching: str = "sat") -> "DvscLaw":
        """Check and complete the parameters (``alpha``, ``GB``, ``F``)."""
        A = np.asarray(A, dtype=float)
        B = np.asarray(B, dtype=float).reshape(-1, 1)
        g = as_vector(G, "G", size=A.shape[0])
        K, phi = as_positive(K, "K"), as_positive(phi, "phi")
        if switching not in ("sat", "sgn"):
            raise InputError(f"switching must be 'sat' or 'sgn'; got {switching!r}")
        alpha = 1.0 - K / phi
        F = equivalent_feedback(A, B, g, alpha)
        return cls(A, B, g, K, phi, alpha, switching, float(g @ B[:, 0]), F)


@dataclass(frozen=True, repr=False)
class ObserverModel(Result):
    """The observer as implemented: augmented model, gains, form.

    Attributes
    ----------
    A, B, C : ndarray
        Augmented model (``(n_a, n_a)``, ``(n_a, 1)``, ``(1, n_a)``).
    H : ndarray
        Prediction gain ``(n_a,)`` (``A - H C`` is the error dynamics).
    M : ndarray or None
        Current-estimator gain (``form = "current"``; then ``H = A M``).
    form : {"prediction", "current"}
    augmentation : {"none", "bias", "disturbance-state", "custom"}
    n_x : int
        Plant states estimated (``x_hat = x_est[:n_x]``).
    d_row : ndarray
        ``d_hat = d_row x_est``.

    Examples
    --------
    >>> import numpy as np
    >>> Aa, Ba, Ca, d_row, n_x = augmented_model(np.eye(1) * 0.9, [[1.0]], [[1.0]], "bias")
    >>> Aa.tolist(), d_row.tolist()
    ([[0.9, 1.0], [0.0, 1.0]], [0.0, 1.0])
    """

    A: np.ndarray
    B: np.ndarray
    C: np.ndarray
    H: np.ndarray
    M: np.ndarray | None
    form: str
    augmentation: str
    n_x: int
    d_row: np.ndarray

    @property
    def poles(self) -> np.ndarray:
        """Eigenvalues of ``A - H C``."""
        return np.linalg.eigvals(self.A - np.outer(self.H, self.C[0]))


def augmented_model(A: Any, B: Any, C: Any, augmentation: Augmentation = "none", disturbance_model: Any = None
                    ) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray, int]:
    """The observer's model ``(A_a, B_a, C_a, d_row, n_x)`` for an augmentation.

    ``"none"``: the plant; ``"bias"``: eqs. 2.26-2.27 (:func:`dvsc.models.augment_bias`);
    ``"disturbance-state"``: eqs. 2.31-2.32 (:func:`dvsc.models.augment_disturbance_state`;
    the unknown ``w_ds`` is not fed to the observer). ``B_a`` is the control column only.

    Parameters
    ----------
    A, B, C : array_like
        Discrete design model (single input, single output).
    augmentation : {"none", "bias", "disturbance-state"}
    disturbance_model : tuple (Ads, Bds, Cds[, Dds]), control.StateSpace or FilteredNoise, optional
        The input-disturbance model (discrete, at the controller rate; a
        ``FilteredNoise`` gives its :meth:`~dvsc.models.disturbances.FilteredNoise.discrete`
        model at ``ts`` through a system's ``dt`` only, so pass it as
        ``noise.discrete(ts).statespace``); required for ``"disturbance-state"``.

    Returns
    -------
    (A_a, B_a, C_a, d_row, n_x) : tuple

    Raises
    ------
    InputError
        An unknown augmentation, a missing or superfluous disturbance model.
    DimensionError
        Shapes that do not fit.

    Examples
    --------
    >>> Aa, Ba, Ca, d_row, n_x = augmented_model([[0.9]], [[1.0]], [[1.0]], "disturbance-state",
    ...                                          ([[0.5]], [[1.0]], [[2.0]]))
    >>> Aa.tolist(), d_row.tolist(), n_x
    ([[0.9, 2.0], [0.0, 0.5]], [0.0, 2.0], 1)
    """
    A, B, C = (np.atleast_2d(np.asarray(m, dtype=float)) for m in (A, B, C))
    n = A.shape[0]
    if augmentation == "none":
        if disturbance_model is not None:
            raise InputError("disturbance_model is only used with augmentation = 'disturbance-state'")
        return A.copy(), B.copy(), C.copy(), np.zeros(n), n
    if augmentation == "bias":
        Aa, Ba, Ca = augment_bias(A, B, C)
        return Aa, Ba, Ca, np.eye(n + 1)[n], n
    if augmentation != "disturbance-state":
        raise InputError(f"augmentation must be 'none', 'bias' or 'disturbance-state'; got {augmentation!r}")
    if disturbance_model is None:
        raise InputError("augmentation = 'disturbance-state' needs disturbance_model (Ads, Bds, Cds[, Dds])")
    if isinstance(disturbance_model, tuple):
        Ads, Bds, Cds = disturbance_model[:3]
        Dds = disturbance_model[3] if len(disturbance_model) > 3 else None
    else:
        s = as_system(disturbance_model, name="disturbance_model", domain="discrete")
        Ads, Bds, Cds, Dds = s.A, s.B, s.C, s.D
    Aa, Ba, Ca = augment_disturbance_state(A, B, C, Ads, Bds, Cds, Dds)
    return Aa, Ba[:, :1], Ca, np.concatenate([np.zeros(n), np.atleast_2d(np.asarray(Cds, float))[0]]), n


@dataclass(frozen=True, repr=False)
class ImplementedController(Result):
    """The implemented DVSC controller inside the boundary layer, as a discrete LTI system (module docstring).

    Attributes
    ----------
    A, B, C, D : ndarray
        Inputs ``inputs``, outputs ``outputs`` (module docstring).
    ts : float
    inputs, outputs, states : tuple of str
    law : DvscLaw
        The full nonlinear law's parameters.
    observer : ObserverModel
    feedforward : bool
    reference : {"none", "error", "model"}
    A_ref, B_ref : ndarray or None
        The reference model (``reference = "model"``).
    input_blocks, output_blocks : tuple of FixedBlock
    observer_input : {"plant", "law"}
    name : str
    Bv, Dv : ndarray
        Input column of the nonlinear correction ``v`` (:attr:`full_statespace`).
    conventions : str
        The sign and signal conventions in one paragraph (:data:`CONVENTIONS`).

    Examples
    --------
    >>> import numpy as np
    >>> A, B, C = [[1.0, 1e-4], [0.0, 1.0]], [[5e-9], [1e-4]], [[1.0, 0.0]]
    >>> k = implemented_controller((A, B, C), [1e4, 1.0], K=0.5, phi=1.0, H=[0.5, 2e3], ts=1e-4)
    >>> k.inputs, k.outputs, k.statespace.nstates
    (('y',), ('u', 'S'), 2)
    """

    A: np.ndarray
    B: np.ndarray
    C: np.ndarray
    D: np.ndarray
    ts: float
    inputs: tuple
    outputs: tuple
    states: tuple
    law: DvscLaw
    observer: ObserverModel
    feedforward: bool
    reference: str
    A_ref: np.ndarray | None
    B_ref: np.ndarray | None
    input_blocks: tuple = ()
    output_blocks: tuple = ()
    observer_input: str = "plant"
    name: str = "DVSC"
    Bv: np.ndarray = field(default_factory=lambda: np.zeros((0, 1)))
    Dv: np.ndarray = field(default_factory=lambda: np.zeros((0, 1)))
    conventions: str = CONVENTIONS

    @property
    def statespace(self) -> Any:
        """Discrete ``control.StateSpace`` with named inputs, outputs and states."""
        import control  # ~1.3 s to import (docs/STATUS.md): only when a system object is asked for

        return control.ss(self.A, self.B, self.C, self.D, self.ts, inputs=list(self.inputs),
                          outputs=list(self.outputs), states=list(self.states), name=self.name)

    @property
    def full_statespace(self) -> Any:
        """As :attr:`statespace` with the extra last input ``v`` (the nonlinear correction, module docstring)."""
        import control  # as in statespace

        return control.ss(self.A, np.hstack([self.B, self.Bv]), self.C, np.hstack([self.D, self.Dv]), self.ts,
                          inputs=[*self.inputs, "v"], outputs=list(self.outputs), states=list(self.states),
                          name=self.name)

    @property
    def y_to_u(self) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        """``(A, B, C, D)`` from ``y`` to ``u`` alone (``r = 0``), for loop analysis."""
        return self.A, self.B[:, :1], self.C[:1], self.D[:1, :1]

    @property
    def poles(self) -> np.ndarray:
        """Eigenvalues of ``A`` (the controller's own dynamics)."""
        return np.linalg.eigvals(self.A) if self.A.size else np.zeros(0, complex)


def _as_model(model: Any, ts: float | None):
    if isinstance(model, tuple):
        s = as_system(*model[:3], dt=ts, name="model", domain="discrete")
    else:
        s = as_system(model, dt=ts, name="model", domain="discrete")
    if s.B.shape[1] != 1 or s.C.shape[0] != 1:
        raise InputError(f"model must be single-input single-output (single-input DVSC); got {s.C.shape[0]}x{s.B.shape[1]}")
    return s


def _chain(blocks: Sequence[FixedBlock], ts: float, name: str):
    bl = tuple(blocks)
    for i, b in enumerate(bl):
        if not isinstance(b, FixedBlock):
            raise InputError(f"{name}[{i}] must be a FixedBlock; got {type(b).__name__}")
        if abs(b.ts - ts) > SAMPLE_TIME_RTOL * ts:
            raise InputError(f"{name}[{i}] ({b.name}) runs at ts = {b.ts:g} s; the controller at {ts:g} s")
    return bl, series_matrices(*((b.A, b.B, b.C, b.D) for b in bl))


def implemented_controller(
    model: Any,
    G: Any,
    *,
    K: float,
    phi: float,
    H: Any = None,
    observer: Any = None,
    form: Literal["prediction", "current"] = "prediction",
    augmentation: Augmentation = "none",
    disturbance_model: Any = None,
    feedforward: bool | None = None,
    reference: Any = None,
    input_blocks: Sequence[FixedBlock] = (),
    output_blocks: Sequence[FixedBlock] = (),
    observer_input: Literal["plant", "law"] = "plant",
    switching: Literal["sat", "sgn"] = "sat",
    ts: float | None = None,
    name: str = "DVSC",
) -> ImplementedController:
    """The DVSC controller as implemented, as a discrete LTI system inside the boundary layer.

    Parameters
    ----------
    model : control.StateSpace or (A, B, C)
        Discrete design model of the law (input-delay state included), SISO.
    G : array_like
        Sliding surface row (n entries).
    K, phi : float
        Sliding gain and boundary layer (``alpha = 1 - K/phi``).
    H : array_like, optional
        Observer gain for the augmented model: the prediction gain
        (``form = "prediction"``, eq. 2.28) or the current-estimator gain
        ``M`` (``form = "current"``, eq. 3.23; the prediction gain is ``A_a M``).
    observer : object, optional
        Instead of ``H``/``augmentation``: an observer with attributes ``A, B,
        C, H, n_x, d_row`` (e.g. :class:`dvsc.simulate.Observer`), prediction form.
    form : {"prediction", "current"}
    augmentation : {"none", "bias", "disturbance-state"}
    disturbance_model : optional
        For ``"disturbance-state"`` (see :func:`augmented_model`).
    feedforward : bool, optional
        ``u = u_c - d_hat`` (default: on when the observer estimates a disturbance).
    reference : None, "error", (A_ref, B_ref) or an object with ``A_ref``, ``B_ref``
        ``None``: regulation, input ``y`` only. ``"error"``: the controller
        uses ``y - r`` (Figures 4.3, 5.6). A reference model:
        ``x_d(k+1) = A_ref x_d + B_ref r`` (listings A.1, C.2).
    input_blocks, output_blocks : sequence of FixedBlock
        In series with the law's output (before the plant) and with the measurement.
    observer_input : {"plant", "law"}
        Whether the observer is fed the plant input after ``input_blocks``
        (default) or the law's output before them.
    switching : {"sat", "sgn"}
        Kept for the full law (:attr:`ImplementedController.law`).
    ts : float, optional
        Sample time with a tuple model.
    name : str

    Returns
    -------
    ImplementedController

    Raises
    ------
    InputError
        Wrong types, both or neither of ``H`` and ``observer``, an unknown
        form, augmentation, reference or observer input, ``G B = 0``,
        blocks at another sample time, feedforward without a disturbance estimate.
    DimensionError
        Gains or models of the wrong size.

    Examples
    --------
    >>> A, B, C = [[1.0, 1e-4], [0.0, 1.0]], [[5e-9], [1e-4]], [[1.0, 0.0]]
    >>> k = implemented_controller((A, B, C), [1e4, 1.0], K=0.5, phi=1.0, H=[0.5, 2e3, -1e4], ts=1e-4,
    ...                            augmentation="bias")
    >>> k.outputs, k.feedforward, k.observer.n_x
    (('u', 'S', 'd_hat'), True, 2)
    """
    s = _as_model(model, ts)
    ts_, n = float(s.dt), s.A.shape[0]
    law = DvscLaw.make(s.A, s.B, G, K=K, phi=phi, switching=switching)
    if (H is None) == (observer is None):
        raise InputError("give the observer gain H (with augmentation/form) or an observer object, not both or neither")
    if form not in ("prediction", "current"):
        raise InputError(f"form must be 'prediction' or 'current'; got {form!r}")
    if observer is not None and getattr(observer, "form", "prediction") != "prediction":
        raise InputError("observer is a current estimator (form='current'); give H= and form='current' instead")
    if observer is not None:
        Aa, Ba, Ca = (np.atleast_2d(np.asarray(getattr(observer, k), float)) for k in "ABC")
        Ba, Ca = Ba.reshape(-1, 1), Ca.reshape(1, -1)
        d_row, n_x, aug = np.ravel(np.asarray(observer.d_row, float)), int(observer.n_x), getattr(observer, "kind", "custom")
        gain = np.ravel(np.asarray(observer.H, float))
        if form != "prediction":
            raise InputError("an observer object is a prediction observer (eq. 2.28); use H= for form='current'")
        if n_x != n:
            raise DimensionError(f"observer estimates {n_x} plant states; the model has {n}")
    else:
        Aa, Ba, Ca, d_row, n_x = augmented_model(s.A, s.B, s.C, augmentation, disturbance_model)
        gain, aug = np.ravel(np.asarray(H, float)), augmentation
    na = Aa.shape[0]
    if gain.size != na or Ba.shape != (na, 1) or Ca.shape != (1, na) or d_row.size != na:
        raise DimensionError(f"the observer has {na} states; H has {gain.size} entries (needs {na})")
    M = gain if form == "current" else None
    Hp = Aa @ gain if form == "current" else gain
    obs = ObserverModel(Aa, Ba, Ca, Hp, M, form, aug, n_x, d_row)
    has_d = bool(np.any(d_row != 0))
    ff = has_d if feedforward is None else bool(feedforward)
    if ff and not has_d:
        raise InputError("feedforward = True needs a disturbance estimate: use augmentation 'bias' or 'disturbance-state'")
    if observer_input not in ("plant", "law"):
        raise InputError(f"observer_input must be 'plant' or 'law'; got {observer_input!r}")
    if reference is None or (isinstance(reference, str) and reference == "error"):
        mode, Ar, Br = ("none" if reference is None else "error"), None, None
    elif isinstance(reference, str):
        raise InputError(f"reference must be None, 'error' or a reference model (A_ref, B_ref); got {reference!r}")
    else:
        Ar, Br = (reference[0], reference[1]) if isinstance(reference, tuple) else (reference.A_ref, reference.B_ref)
        Ar, Br = np.asarray(Ar, float), np.ravel(np.asarray(Br, float))
        if Ar.shape != (n, n) or Br.size != n:
            raise DimensionError(f"the reference model must be {n}x{n} with {n} input entries (the model's states); "
                                 f"got A_ref {Ar.shape}, B_ref {Br.size}")
        mode = "model"
    ubl, (Au, Bu, Cu, Du) = _chain(input_blocks, ts_, "input_blocks")
    ybl, (Ay, By, Cy, Dy) = _chain(output_blocks, ts_, "output_blocks")

    nd = n if mode == "model" else 0
    nu_, ny_ = Au.shape[0], Ay.shape[0]
    nst = na + nd + nu_ + ny_
    ni = 1 if mode == "none" else 2
    I = np.eye(nst + ni + 1)  # columns: states | y | (r) | v
    X_xi, X_xd = I[:na], I[na:na + nd]
    X_xu, X_xy = I[na + nd:na + nd + nu_], I[na + nd + nu_:nst]
    U_y, U_v = I[nst:nst + 1], I[-1:]
    U_r = I[nst + 1:nst + 2] if ni == 2 else np.zeros_like(U_y)
    meas = U_y - U_r if mode == "error" else U_y
    y_c = Cy @ X_xy + Dy @ meas
    innov = y_c - Ca @ X_xi
    x_est = X_xi + (np.outer(M, innov[0]) if M is not None else 0.0)
    x_hat, d_hat = x_est[:n], d_row[None, :] @ x_est
    g = law.G[None, :]
    x_d = X_xd if mode == "model" else np.zeros_like(x_hat)
    S = g @ (x_d - x_hat)
    u_c = -law.F @ x_hat + U_v
    if mode == "model":
        u_c = u_c + (g @ (Ar - np.eye(n)) + (K / phi) * g) @ X_xd / law.GB + (g @ Br) / law.GB * U_r
    u_l = u_c - d_hat if ff else u_c
    u = Cu @ X_xu + Du @ u_l
    u_o = u if observer_input == "plant" else u_l
    xi_next = Aa @ (X_xi if M is None else x_est) + Ba @ u_o + (np.outer(Hp, innov[0]) if M is None else 0.0)
    rows = [xi_next]
    if mode == "model":
        rows.append(Ar @ X_xd + np.outer(Br, U_r[0]))
    rows += [Au @ X_xu + Bu @ u_l, Ay @ X_xy + By @ meas]
    Nx = np.vstack(rows)
    outs = [u, S] + ([d_hat] if has_d else [])
    Ny = np.vstack(outs)
    onames = ("u", "S") + (("d_hat",) if has_d else ())
    inames = ("y",) if mode == "none" else ("y", "r")
    snames = tuple(f"x_hat[{i}]" for i in range(n)) + tuple(f"d_state[{j}]" for j in range(na - n)) \
        + tuple(f"x_d[{i}]" for i in range(nd)) + tuple(f"u_block[{i}]" for i in range(nu_)) \
        + tuple(f"y_block[{i}]" for i in range(ny_))
    return ImplementedController(
        Nx[:, :nst], Nx[:, nst:nst + ni], Ny[:, :nst], Ny[:, nst:nst + ni], ts_, inames, onames, snames, law, obs, ff,
        mode, Ar, Br, ubl, ybl, observer_input, str(name), Nx[:, -1:], Ny[:, -1:])


@dataclass(frozen=True, repr=False)
class KalmanWeights(Result):
    """Target-filter weights for ``dlqe(A, G, C, Q, R)``; unpacks as ``G, Q, R``.

    Attributes
    ----------
    G : (n, 1) ndarray
        The plant's input column (input disturbances enter with the control).
    Q, R : (1, 1) ndarray
        Summed variances of the random input, and of the output + sensor, disturbances.
    used, left_out : tuple of str
        Names counted, and those left out (with why).

    Examples
    --------
    >>> import numpy as np
    >>> from dvsc.models.disturbances import force_noise, sensor_noise
    >>> G, Q, R = kalman_weights((np.eye(2), [[0.0], [1.0]], [[1.0, 0.0]]), [force_noise(0.1), sensor_noise(0.01)], ts=1e-4)
    >>> G.ravel().tolist(), round(float(Q[0, 0]), 12), float(R[0, 0])
    ([0.0, 1.0], 0.01, 0.0001)
    """

    G: np.ndarray
    Q: np.ndarray
    R: np.ndarray
    used: tuple[str, ...]
    left_out: tuple[str, ...]

    def __iter__(self):
        return iter((self.G, self.Q, self.R))


def kalman_weights(plant: Any, disturbances: Any, *, ts: float | None = None) -> KalmanWeights:
    """Kalman weights ``(G, Q, R)`` for the target filter from the actual disturbance statistics.

    Each random disturbance (:mod:`dvsc.models.disturbances`) is replaced by
    white noise **of the same variance** at the controller rate, where it
    enters: input disturbances become process noise through the plant's
    input column (``G = B``, ``Q`` = sum of their variances), output and
    sensor disturbances measurement noise (``R`` = sum of their variances).
    Exact for white disturbances; for shaped ones it keeps the power and
    drops the colour (a disturbance-state observer keeps it). Deterministic
    harmonics (RRO) are left out (a Kalman filter would treat them as noise)
    and listed in ``left_out``.

    Parameters
    ----------
    plant : control.StateSpace, or a tuple ``(A, B, C)``
        The discrete design model, single input.
    disturbances : disturbance model or a sequence of them
    ts : float, optional
        Controller sample time (taken from a system's ``dt``).

    Returns
    -------
    KalmanWeights

    Raises
    ------
    InputError
        No sample time; several inputs; no random input disturbance (``Q``
        would be 0 and the filter would ignore the measurement); no random
        output or sensor disturbance (``R`` would be 0).

    Examples
    --------
    >>> import numpy as np
    >>> from dvsc.models.disturbances import force_noise, rro, sensor_noise
    >>> w = kalman_weights((np.eye(2), [[0.0], [1.0]], [[1.0, 0.0]]),
    ...                    [force_noise(0.1), sensor_noise(0.01), rro(120.0, [0.1])], ts=1e-4)
    >>> w.left_out
    ('RRO (deterministic harmonics)',)
    """
    args = plant[:3] if isinstance(plant, tuple) else (plant,)
    s = as_system(*args, dt=ts, name="plant", domain="discrete")
    if s.B.shape[1] != 1:
        raise InputError(f"plant must have a single input; got {s.B.shape[1]}")
    q = r = 0.0
    used, left = [], []
    for d in as_disturbances(disturbances):
        if not d.random:
            left.append(f"{d.name} (deterministic harmonics)")
            continue
        v = d.variance(float(s.dt))
        q, r = (q + v, r) if d.where == "input" else (q, r + v)
        used.append(d.name)
    if q <= 0:
        raise InputError("kalman_weights: no random input disturbance (force_noise); the process noise Q would be 0 "
                         "and the filter would ignore the measurement")
    if r <= 0:
        raise InputError("kalman_weights: no random output or sensor disturbance; the measurement noise R would be 0")
    return KalmanWeights(s.B.copy(), np.array([[q]]), np.array([[r]]), tuple(used), tuple(left))
