"""Multi-input discrete VSC (issue 17): ``m`` sliding variables, one per actuator.

The thesis's law is single-input: ``G`` a row, one preset eigenvalue ``alpha``.
With ``m`` inputs (``B`` is ``n x m``, e.g. the voice-coil motor and the
piezoelectric microactuator of a dual-stage drive) the sliding matrix ``G`` is
``m x n`` and everything below generalises the thesis equations named beside it.

Derivation
----------
Sliding vector (Section 2.3.3, ``S = G (x_d - x_hat)`` in ``R^m``)::

    S(k) = G (x_d(k) - x(k)).

With the nominal plant ``x(k+1) = A x(k) + B u(k)``,

    S(k+1) = G x_d(k+1) - G A x(k) - G B u(k).

Asking each channel to approach its surface as in the single-input reaching law
(eqs. 2.33-2.36), ``S_i(k+1) = S_i(k) - K_i sat(S_i(k) / phi_i)``, and solving
for ``u`` with ``G B`` (``m x m``) invertible gives the **law** (eq. 2.33 for
``m = 1``)::

    u_c = (G B)^-1 [ G (I - A) x_hat + G (x_d(k+1) - x_d(k)) + K sw(S) ],    K = diag(K_i)

with ``sw(S)_i = sat(S_i / phi_i)`` (boundary layer per channel), ``sgn(S_i)``
(the ideal law), or the **unit-vector** variant
``sw(S) = w / max(||w||_2, 1)``, ``w_i = S_i / phi_i``: the switching term
points along ``S`` (scaled per channel) with unit size outside the ellipsoid
``||Phi^-1 S|| <= 1`` and is linear inside it.

**Inside the layer** (``|S_i| <= phi_i`` for every ``i``, or inside the
ellipsoid for the unit vector) ``sw(S) = Phi^-1 S`` and each channel obeys
``S_i(k+1) = alpha_i S_i(k)`` with

    alpha_i = 1 - K_i / phi_i                                              (eq. 2.42 per channel)

With ``x_d = 0`` the law is the linear feedback ``u = -F x_hat``::

    F = (G B)^-1 (G A - Lambda G),   Lambda = diag(alpha_1, ..., alpha_m)   (eq. 4.2: F = G (A - alpha I)/(G B))

and the error dynamics are ``A_eq = A - B F`` (eq. 2.37), for which
``G A_eq = Lambda G``: the rows of ``G`` are left eigenvectors of ``A_eq`` at
the ``alpha_i`` (eq. 2.37's ``G A_eq = alpha G``), the remaining ``n - m``
eigenvalues are the motion on ``S = 0``. Conversely, for any ``F`` whose closed
loop ``A - B F`` has real eigenvalues ``alpha_i`` with left eigenvectors
``g_i`` stacked as ``G``: ``G (A - B F) = Lambda G`` gives
``F = (G B)^-1 (G A - Lambda G)`` whenever ``G B`` is invertible (the
**structure identity**, checked by :mod:`dvsc.design.multi_hyperplane`).

**Constraints** (eqs. 2.42-2.47) hold channel by channel: each
``(alpha_i, dt, phi_i)`` gives ``K_i = phi_i (1 - alpha_i)``,
``gamma_i = phi_i (1 + alpha_i)`` and ``epsilon_i = -alpha_i phi_i / dt``
(:func:`dvsc.design.solve_constraints`), so every channel needs
``alpha_i in (-1, 0)``; ``gamma_i`` bounds the matched uncertainty seen by
channel ``i`` (``|(G w)_i| <= gamma_i``).

``m = 1`` is the single-input case: every function here then returns what its
single-input counterpart (:func:`dvsc.design.dvsc_law`,
:func:`dvsc.design.equivalent_feedback`, :func:`dvsc.design.solve_constraints`)
returns, bit for bit (tests/dual).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any, ClassVar, Literal

import numpy as np

from .._result import Result
from .._tol import EPS
from .._validate import as_matrix, as_vector, check_AB
from ..errors import DimensionError, DvscError, InputError
from ._inputs import choice, real_array
from ._interop import system_args
from .constraints import DvscParameters, solve_constraints
from .control_law import GB_ZERO_ULPS, dvsc_law, equivalent_feedback

__all__ = [
    "MultiDvscParameters",
    "solve_multi_constraints",
    "MultiDvscLaw",
    "multi_dvsc_law",
    "multi_sliding_function",
    "multi_equivalent_feedback",
    "multi_sliding_matrix",
    "surface_matrix",
    "gb_matrix",
    "MULTI_SWITCHINGS",
    "GB_RCOND_MIN",
]

MultiSwitching = Literal["sat", "sgn", "unit"]
MULTI_SWITCHINGS: tuple[str, ...] = ("sat", "sgn", "unit")
#: ``G B`` with a reciprocal condition number (2-norm) below this is singular for the law: its inverse
#: would lose more than ~11 of the 16 digits (single input: :data:`dvsc.design.control_law.GB_ZERO_ULPS`)
GB_RCOND_MIN = 1e-11
#: the channels' solved sample times must agree to this many ulps (each is solved from the same three numbers)
_DT_ULPS = 4.0


def surface_matrix(G: Any, n: int, m: int, name: str = "G") -> np.ndarray:
    """``G`` as an ``(m, n)`` matrix (a 1-D row is accepted for ``m = 1``).

    Parameters
    ----------
    G : array_like
        Sliding matrix, ``m`` rows of ``n`` entries.
    n, m : int
        States and inputs.
    name : str
        Argument name for messages.

    Returns
    -------
    (m, n) ndarray

    Raises
    ------
    InputError, DimensionError
        Not a finite real matrix of that shape.

    Examples
    --------
    >>> surface_matrix([1.0, 2.0], 2, 1).tolist()
    [[1.0, 2.0]]
    """
    if m == 1 and np.ndim(G) <= 1:
        g = as_vector(G, name)
        if g.size != n:
            raise DimensionError(f"{name} must have {n} entries (one per state); got {g.size}")
        return g.reshape(1, n)
    return as_matrix(G, name, shape=(m, n))


def gb_matrix(G: np.ndarray, B: np.ndarray) -> np.ndarray:
    """``G B`` (``m x m``), refused when singular to rounding (the law inverts it).

    Parameters
    ----------
    G : (m, n) ndarray
    B : (n, m) ndarray

    Returns
    -------
    (m, m) ndarray

    Raises
    ------
    InputError
        ``G B`` singular: ``m = 1`` below :data:`~dvsc.design.control_law.GB_ZERO_ULPS` ulps of
        ``|G| |B|``; else a reciprocal condition number below :data:`GB_RCOND_MIN`.

    Examples
    --------
    >>> gb_matrix(np.eye(2), np.diag([2.0, 3.0])).tolist()
    [[2.0, 0.0], [0.0, 3.0]]
    """
    gb = G @ B
    if gb.shape == (1, 1):
        mag = float((np.abs(G) @ np.abs(B))[0, 0])
        if not (np.isfinite(gb[0, 0]) and abs(gb[0, 0]) > GB_ZERO_ULPS * EPS * mag):
            raise InputError(f"G B must be nonzero (the law divides by it); got G B = {gb[0, 0]:.3g}, zero to "
                             f"rounding relative to |G| |B| = {mag:.3g}")
        return gb
    sv = np.linalg.svd(gb, compute_uv=False)
    if not (np.all(np.isfinite(sv)) and sv[-1] > GB_RCOND_MIN * sv[0]):
        raise InputError(f"G B must be invertible (the law solves with it); its singular values are "
                         f"{np.array2string(sv, precision=3)} (reciprocal condition below {GB_RCOND_MIN:g})")
    return gb


def _per_channel(x: Any, m: int, name: str, *, positive: bool = False) -> np.ndarray:
    """A scalar broadcast to ``m`` channels, or ``m`` values."""
    v = np.full(m, as_vector(x, name)[0]) if np.ndim(x) == 0 else as_vector(x, name, size=m)
    if positive and not np.all(v > 0):
        raise InputError(f"{name} must be > 0 in every channel; got {v.tolist()}")
    return v


# --------------------------------------------------------------------------
# constraints per channel
# --------------------------------------------------------------------------


@dataclass(frozen=True, repr=False)
class MultiDvscParameters(Result):
    """The DVSC quantities of each channel, each satisfying eqs. (2.42)-(2.47).

    Attributes
    ----------
    channels : tuple of DvscParameters
        One per input, in order.
    alpha, phi, K, gamma, epsilon : (m,) ndarray
        The same, channel by channel.
    dt : float
        Sample time (shared).

    Examples
    --------
    >>> p = solve_multi_constraints(alpha=[-0.5, -0.8], dt=25e-6, phi=[1.0, 2.0])
    >>> p.K.tolist(), p.m
    ([1.5, 3.6], 2)
    """

    _plot_kind: ClassVar[str | None] = None

    channels: tuple
    alpha: np.ndarray
    phi: np.ndarray
    K: np.ndarray
    gamma: np.ndarray
    epsilon: np.ndarray
    dt: float

    @property
    def m(self) -> int:
        """Number of channels."""
        return len(self.channels)

    def residuals(self) -> dict[str, float]:
        """The largest relative residual of eqs. (2.42)-(2.44) over the channels."""
        keys = self.channels[0].residuals().keys()
        return {k: max(c.residuals()[k] for c in self.channels) for k in keys}


def solve_multi_constraints(**three: Any) -> MultiDvscParameters:
    """Solve eqs. (2.42)-(2.44) for each channel from any three quantities (scalars are shared).

    Parameters
    ----------
    **three : float or sequence of float
        Exactly three of ``alpha, dt, phi, K, gamma, epsilon`` (keyword only);
        a sequence gives one value per channel, a scalar the same value to every
        channel. The solved ``dt`` must agree across channels (one sample time).

    Returns
    -------
    MultiDvscParameters

    Raises
    ------
    InputError
        As :func:`dvsc.design.solve_constraints` (message prefixed with the
        channel), sequences of different lengths, channels with different ``dt``.
    InfeasibleError
        A channel violates an inequality (the message names the channel).

    Examples
    --------
    >>> p = solve_multi_constraints(alpha=-0.92, dt=40e-6, phi=[40e-6, 1e-3])
    >>> [round(e, 12) for e in p.epsilon.tolist()]
    [0.92, 23.0]
    """
    sizes = {k: np.size(v) for k, v in three.items() if np.ndim(v) > 0}
    if len(set(sizes.values())) > 1:
        raise InputError(f"per-channel values must have one length; got {sizes}")
    m = next(iter(sizes.values()), 1)
    chans: list[DvscParameters] = []
    for i in range(m):
        kw = {k: (np.ravel(v)[i] if np.ndim(v) > 0 else v) for k, v in three.items()}
        try:
            chans.append(solve_constraints(**kw))
        except DvscError as exc:
            raise type(exc)(f"channel {i}: {exc}") from exc
    dts = [c.dt for c in chans]
    if max(dts) - min(dts) > _DT_ULPS * EPS * max(dts):
        raise InputError(f"the channels solve to different sample times dt = {dts}; the law has one sample time")
    col = lambda k: np.array([getattr(c, k) for c in chans])  # noqa: E731
    return MultiDvscParameters(tuple(chans), col("alpha"), col("phi"), col("K"), col("gamma"), col("epsilon"),
                               float(chans[0].dt))


# --------------------------------------------------------------------------
# the law
# --------------------------------------------------------------------------


def _states(x: Any, n: int, name: str) -> np.ndarray:
    a = real_array(x, name, finite=True)
    if a.ndim not in (1, 2) or a.shape[-1] != n:
        raise DimensionError(f"{name} must have shape (n,) or (N, n) with n = {n}; got shape {a.shape}")
    return a


def _switch(S: np.ndarray, phi: np.ndarray, switching: str) -> np.ndarray:
    if switching == "sgn":
        return np.sign(S)
    w = S / phi
    if switching == "sat":
        return np.clip(w, -1.0, 1.0)
    norm = np.sqrt(np.sum(w * w, axis=-1, keepdims=True))
    return w / np.maximum(norm, 1.0)


def multi_sliding_function(x_hat: Any, G: Any, *, x_d: Any | None = None) -> np.ndarray:
    """The sliding vector ``S = G (x_d - x_hat)`` (Section 2.3.3, one entry per channel).

    Parameters
    ----------
    x_hat : (n,) or (N, n) array_like
    G : (m, n) array_like
    x_d : array_like, optional
        Desired state (zero by default), broadcast against ``x_hat``.

    Returns
    -------
    (m,) or (N, m) ndarray

    Raises
    ------
    InputError, DimensionError
        Text, complex or non-finite values, shapes that do not fit.

    Examples
    --------
    >>> multi_sliding_function([1.0, 2.0], [[1.0, 0.0], [0.0, 1.0]]).tolist()
    [-1.0, -2.0]
    """
    Gm = as_matrix(G, "G")
    xh = _states(x_hat, Gm.shape[1], "x_hat")
    xd = np.zeros_like(xh) if x_d is None else _states(x_d, Gm.shape[1], "x_d")
    return (xd - xh) @ Gm.T


@dataclass(frozen=True, repr=False)
class MultiDvscLaw(Result):
    """The multi-input DVSC law on the design model ``(A, B)`` (module docstring).

    Attributes
    ----------
    A : (n, n) ndarray
    B : (n, m) ndarray
    G : (m, n) ndarray
        Sliding matrix, ``S = G (x_d - x_hat)``.
    K, phi, alpha : (m,) ndarray
        Sliding gains, boundary layers, ``alpha_i = 1 - K_i / phi_i``.
    switching : str
        ``"sat"``, ``"sgn"`` or ``"unit"``.
    GB : (m, m) ndarray
    F : (m, n) ndarray
        ``(G B)^-1 (G A - Lambda G)``: the law inside the layer is ``u = -F x_hat``.
    gb_condition : float
        2-norm condition number of ``G B``.

    Examples
    --------
    >>> law = MultiDvscLaw.make(np.eye(2), np.eye(2), np.eye(2), K=[0.5, 1.0], phi=[1.0, 1.0])
    >>> law.alpha.tolist(), law.F.tolist()
    ([0.5, 0.0], [[0.5, 0.0], [0.0, 1.0]])
    """

    A: np.ndarray
    B: np.ndarray
    G: np.ndarray
    K: np.ndarray
    phi: np.ndarray
    alpha: np.ndarray
    switching: str
    GB: np.ndarray
    F: np.ndarray
    gb_condition: float

    @property
    def m(self) -> int:
        """Number of inputs (channels)."""
        return int(self.B.shape[1])

    @classmethod
    def make(cls, A: Any, B: Any, G: Any, *, K: Any, phi: Any, switching: MultiSwitching = "sat") -> "MultiDvscLaw":
        """Check and complete the parameters (``alpha``, ``GB``, ``F``); see :func:`multi_dvsc_law` for the arguments."""
        A, B = check_AB(A, B)
        n, m = B.shape
        Gm = surface_matrix(G, n, m)
        Kv = _per_channel(K, m, "K", positive=True)
        ph = _per_channel(phi, m, "phi", positive=True)
        choice(switching, "switching", MULTI_SWITCHINGS)
        alpha = 1.0 - Kv / ph
        gb = gb_matrix(Gm, B)
        F = multi_equivalent_feedback(A, B, Gm, alpha)
        return cls(A, B, Gm, Kv, ph, alpha, switching, gb, F, float(np.linalg.cond(gb)))

    def u(self, x_hat: Any, x_d: Any | None = None, x_d_next: Any | None = None) -> np.ndarray:
        """The control effort ``u_c`` (``(m,)`` or ``(N, m)``) of the full law (module docstring)."""
        n = self.A.shape[0]
        xh = _states(x_hat, n, "x_hat")
        xd = np.zeros_like(xh) if x_d is None else _states(x_d, n, "x_d")
        xdn = xd if x_d_next is None else _states(x_d_next, n, "x_d_next")
        if self.m == 1:  # the single-input law itself (the unit vector of one channel is sat)
            sw = "sgn" if self.switching == "sgn" else "sat"
            return np.asarray(dvsc_law(xh, xd, xdn, A=self.A, B=self.B, G=self.G[0], K=float(self.K[0]),
                                       phi=float(self.phi[0]), switching=sw))[..., None]
        S = (xd - xh) @ self.G.T
        GIA = self.G - self.G @ self.A
        rhs = xh @ GIA.T + (xdn - xd) @ self.G.T + self.K * _switch(S, self.phi, self.switching)
        return np.linalg.solve(self.GB, rhs.T).T

    def inside(self, S: Any) -> np.ndarray | bool:
        """Whether ``S`` (``(m,)`` or ``(N, m)``) is inside the boundary layer, where the law is ``-F x_hat``."""
        Sv = real_array(S, "S", finite=True)
        w = Sv / self.phi
        if self.switching == "unit":
            out = np.sqrt(np.sum(w * w, axis=-1)) <= 1.0
        else:
            out = np.all(np.abs(w) <= 1.0, axis=-1)
        return bool(out) if np.ndim(out) == 0 else out


@system_args("A", "B", keyword=True)
def multi_dvsc_law(x_hat: Any, x_d: Any, x_d_next: Any, *, A: Any, B: Any = None, G: Any, K: Any, phi: Any,
                   switching: MultiSwitching = "sat") -> np.ndarray:
    """Multi-input discrete VSC control effort (eq. 2.33 per channel, module docstring).

    ``u_c = (G B)^-1 [G (I - A) x_hat + G (x_d(k+1) - x_d(k)) + K sw(S)]``,
    ``S = G (x_d - x_hat)``; with ``m = 1`` exactly :func:`dvsc.design.dvsc_law`
    (``"unit"`` then equals ``"sat"``).

    Parameters
    ----------
    x_hat, x_d, x_d_next : array_like, shape (n,) or (N, n)
        State estimate, desired state now and at the next sample.
    A : (n, n) array_like or control.StateSpace
        Discrete plant (a system stands for ``A, B``).
    B : (n, m) array_like
    G : (m, n) array_like
        Sliding matrix (a 1-D row for ``m = 1``).
    K, phi : float or (m,) array_like
        Sliding gains and boundary layers (> 0), per channel or shared.
    switching : {"sat", "sgn", "unit"}
        Boundary layer per channel, ideal switching, or the unit vector.

    Returns
    -------
    (m,) or (N, m) ndarray

    Raises
    ------
    InputError, DimensionError
        Bad shapes or values, ``G B`` singular, ``K`` or ``phi`` not positive, a bad ``switching``.

    Examples
    --------
    >>> A, B = [[1.0, 0.1], [0.0, 1.0]], [[0.005, 0.0], [0.1, 1.0]]
    >>> u = multi_dvsc_law([0.01, 0.0], [0.0, 0.0], [0.0, 0.0], A=A, B=B, G=np.eye(2), K=0.1, phi=1.0)
    >>> np.round(u, 10).tolist()
    [-0.2, 0.02]
    """
    if B is None:
        raise InputError("multi_dvsc_law needs B (or A=<a discrete control.StateSpace>)")
    return MultiDvscLaw.make(A, B, G, K=K, phi=phi, switching=switching).u(x_hat, x_d, x_d_next)


@system_args("A", "B")
def multi_equivalent_feedback(A: Any, B: Any, G: Any, alpha: Any) -> np.ndarray:
    """``F = (G B)^-1 (G A - Lambda G)``, the law inside the layer (eq. 4.2 generalised).

    For ``m = 1`` this is :func:`dvsc.design.equivalent_feedback` (same numbers).

    Parameters
    ----------
    A : (n, n) array_like or control.StateSpace
        Discrete plant (a system stands for ``A, B``).
    B : (n, m) array_like
    G : (m, n) array_like
    alpha : float or (m,) array_like
        ``alpha_i`` per channel (a scalar is shared).

    Returns
    -------
    (m, n) ndarray

    Raises
    ------
    InputError, DimensionError
        Bad shapes or values, ``G B`` singular.

    Examples
    --------
    >>> F = multi_equivalent_feedback(np.eye(2), np.eye(2), [[1.0, 1.0], [0.0, 1.0]], [0.5, -0.5])
    >>> F.tolist()
    [[0.5, -1.0], [0.0, 1.5]]
    """
    A, B = check_AB(A, B)
    n, m = B.shape
    Gm = surface_matrix(G, n, m)
    lam = _per_channel(alpha, m, "alpha")
    gb_matrix(Gm, B)
    if m == 1:
        return equivalent_feedback(A, B, Gm[0], float(lam[0]))
    return equivalent_feedback(A, B, Gm, lam)


@system_args("A", "B")
def multi_sliding_matrix(A: Any, B: Any, G: Any, alpha: Any) -> np.ndarray:
    """Error dynamics inside the layer ``A_eq = A - B F`` (eq. 2.37), with ``G A_eq = Lambda G``.

    Parameters
    ----------
    A : (n, n) array_like or control.StateSpace
        Discrete plant (a system stands for ``A, B``).
    B : (n, m) array_like
    G : (m, n) array_like
    alpha : float or (m,) array_like

    Returns
    -------
    (n, n) ndarray

    Raises
    ------
    InputError, DimensionError
        As :func:`multi_equivalent_feedback`.

    Examples
    --------
    >>> G = np.array([[1.0, 1.0], [0.0, 1.0]])
    >>> Aeq = multi_sliding_matrix(np.eye(2), np.eye(2), G, [0.5, -0.5])
    >>> np.allclose(G @ Aeq, np.diag([0.5, -0.5]) @ G)
    True
    """
    A, B = check_AB(A, B)
    return A - B @ multi_equivalent_feedback(A, B, G, alpha)

