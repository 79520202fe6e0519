"""Target filter loop design for recovery at the plant output (Sections 3.1.1-3.1.2, 5.2).

The target loop is ``C_d (sI - A_d)^{-1} H`` (eq. 3.10) where ``H`` is the
gain of a fictitious Kalman filter for ``x' = A_d x + L zeta``,
``y = C_d x + theta`` with ``E[zeta zeta'] = I`` and ``E[theta theta'] = mu I``
(eqs. 3.11-3.14). ``A_d, B_d, C_d`` is the plant with a free integrator at
each input (eqs. 3.8-3.9) and ``L = [L_low; L_high]`` shapes the loop
through the frequency-domain equality (eq. 3.15):

* Athans (eqs. 3.16-3.17): ``L_low = -(C A^{-1} B)^{-1}``,
  ``L_high = C' (C C')^{-1}`` (singular values matched at low and high
  frequency);
* O'Dell (eq. 3.19): ``L_low = -(C A^{-1} B)^{-1}``,
  ``L_high = A^{-1} B (C A^{-1} B)^{-1}`` (matched at all frequencies);

and ``mu = 1 / w_c^2`` sets the crossover ``w_c`` (eq. 3.18). ``A, B, C``
here are the *plant's* (not the augmented) matrices, as in listing B.1.

In discrete time the same continuous data go to ``lqed`` (ERRATA: listing
B.2 discretizes twice; the text's intent is continuous data into ``lqed``)
and the target loop uses the prediction gain ``H = A_d M`` (eq. 3.22) with
the augmented plant discretized once. Chapter 5 designs the target filter
directly in discrete time with ``dlqe`` (listing C.2), see
:func:`chapter5_target_filter`.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Any, ClassVar, Literal

import numpy as np

from .._json import jsonable
from .._result import Result
from .._tol import EPS, RICCATI_RESIDUAL_MAX
from .._validate import as_matrix, as_positive, as_scalar, check_AB, check_AC
from ..errors import DesignError, DimensionError
from ..lti import c2d, dlqe, lqe, lqed
from ..lti.freqresp import ReducedSystems, sigma
from ..models import augment_integrators
from ._inputs import choice, positive
from ._interop import system_args

__all__ = [
    "TargetFilter",
    "target_filter",
    "target_noise_input",
    "dlqe_target_filter",
    "chapter5_target_filter",
    "CHAPTER5_G",
    "CHAPTER5_Q",
    "CHAPTER5_R",
    "SINGULAR_ULPS",
    "CROSSOVER_POINTS",
]

#: a matrix whose reciprocal condition (or smallest/largest singular value) is below this many
#: ulps is singular for eqs. 3.16-3.19: its inverse would carry fewer than ~13 correct digits
SINGULAR_ULPS = 1e3
#: default crossover grid size: at most :data:`dvsc.lti.freqresp.SMALL_POINTS` points, so that the
#: search runs in numpy (no numba compile) before its Brent refinement
CROSSOVER_POINTS = 64
#: relative accuracy of a refined crossover frequency
CROSSOVER_RTOL = 1e-12

#: listing C.2: ``dlqe(A, diag([.5e-1 0 0 0]), C, diag([1e0 0 0 0]), 1)``
CHAPTER5_G = np.diag([0.05, 0.0, 0.0, 0.0])
CHAPTER5_Q = np.diag([1.0, 0.0, 0.0, 0.0])
CHAPTER5_R = 1.0


@dataclass(frozen=True, repr=False)
class TargetFilter(Result):
    """A target filter loop design ``C (sI - A)^{-1} H`` (or ``C (zI - A)^{-1} H``).

    Attributes
    ----------
    A, B, C : ndarray
        The design plant the loop uses: the integrator-augmented plant
        (eqs. 3.8-3.9) when ``integrators`` was set; discrete (ZOH, once) when
        ``discrete``.
    H : ndarray (n, p)
        Observer (filter) gain in prediction form: the Kalman gain
        ``Sigma C' / mu`` (eq. 3.13) in continuous time, ``A M`` in discrete
        time (eq. 3.22).
    L : ndarray or None
        Fictitious noise input ``[L_low; L_high]`` (None for a ``dlqe`` design
        given its own ``G``).
    mu : float or None
        Measurement-noise intensity (eq. 3.18), None for ``dlqe`` designs.
    kalman : KalmanResult or DiscreteKalmanResult
        The checked Riccati solution (``residual`` is its relative residual).
    discrete : bool
    ts : float or None
    M : ndarray or None
        Current-estimator gain ``H_f`` (discrete designs): ``H = A M``.
    A_c, B_c : ndarray or None
        The continuous design plant before sampling (discrete designs of
        :func:`target_filter`).
    method : str
    crossover_request : float or None
        The ``w_c`` asked for (rad/s).
    shift : float or None
        The shift used in place of ``A^{-1}`` (see :func:`target_filter`).

    Examples
    --------
    >>> tf = dlqe_target_filter([[1.0]], [[1.0]], [[1.0]], [[0.05]], [[1.0]], 1.0, ts=1e-3)
    >>> round(float(tf.H[0, 0]), 7), tf.discrete, tf.to_dict()["method"]
    (0.0487656, True, 'dlqe')
    """

    _plot_kind: ClassVar[str] = "target_filter"

    A: np.ndarray
    B: np.ndarray
    C: np.ndarray
    H: np.ndarray
    L: np.ndarray | None
    mu: float | None
    kalman: Any = field(repr=False, metadata={"json": False})
    discrete: bool
    ts: float | None = None
    M: np.ndarray | None = None
    A_c: np.ndarray | None = field(default=None, repr=False, metadata={"json": False})
    B_c: np.ndarray | None = field(default=None, repr=False, metadata={"json": False})
    method: str = "athans"
    crossover_request: float | None = None
    shift: float | None = None

    @property
    def dt(self) -> float | None:
        return self.ts if self.discrete else None

    @property
    def observer_poles(self) -> np.ndarray:
        """Eigenvalues of ``A - H C`` (condition 2 of Lemma 3.1 / 1 of Conjecture 4.1)."""
        return np.linalg.eigvals(self.A - self.H @ self.C)

    def system(self) -> Any:
        """The target loop ``C (sI - A)^{-1} H`` as a python-control ``StateSpace``."""
        # python-control costs ~1.3 s CPU to import (measured by the lead); only conversions need it
        import control

        p = self.C.shape[0]
        return control.ss(self.A, self.H, self.C, np.zeros((p, p)), self.ts if self.discrete else 0)

    def to_statespace(self) -> Any:
        """The target loop as a python-control ``StateSpace`` (:meth:`system`)."""
        return self.system()

    def plant(self) -> Any:
        """The design plant ``(A, B, C, 0)`` as a python-control ``StateSpace``."""
        import control  # measured import cost, see system()

        zero = np.zeros((self.C.shape[0], self.B.shape[1]))
        return control.ss(self.A, self.B, self.C, zero, self.ts if self.discrete else 0)

    def sigma(self, omega: Any) -> np.ndarray:
        """Singular values of the target loop at ``omega`` (rad/s), ``(len(omega), p)`` descending."""
        return sigma(self.A, self.H, self.C, None, omega, dt=self.dt)

    def crossover(self, omega: Any = None, *, which: Literal["max", "min"] = "max") -> float:
        """First frequency (rad/s) where the largest (``"max"``) or smallest singular value of the loop falls through 1.

        Found on ``omega`` (default: :data:`CROSSOVER_POINTS` points, 1e-3
        to 1e5 rad/s or to Nyquist) and refined by Brent's method on the
        exact frequency response (:class:`dvsc.lti.freqresp.ReducedSystems`).

        Raises
        ------
        DesignError
            The singular value does not cross 1 on ``omega``.
        """
        choice(which, "which", ("max", "min"))
        w = self._grid() if omega is None else np.asarray(omega, dtype=float)
        col = 0 if which == "max" else -1
        red = ReducedSystems(self.A, self.H, self.C, None, dt=self.dt)

        def log_sv(x: float) -> float:
            return math.log(float(np.linalg.svd(red(np.array([x]))[0], compute_uv=False)[col]))

        f = np.log(self.sigma(w)[:, col])
        down = np.flatnonzero((f[:-1] >= 0) & (f[1:] < 0))
        if down.size == 0:
            raise DesignError(f"the target loop's {which} singular value does not cross 1 between "
                              f"{w[0]:.3g} and {w[-1]:.3g} rad/s; give a wider omega")
        i = int(down[0])
        # scipy.optimize costs ~0.15 s to import (measured by the lead); only the refinement needs it
        from scipy.optimize import brentq

        return float(brentq(log_sv, w[i], w[i + 1], rtol=CROSSOVER_RTOL))

    def _grid(self) -> np.ndarray:
        hi = 0.999 * math.pi / self.ts if self.discrete else 1e5
        return np.logspace(-3, math.log10(hi), CROSSOVER_POINTS)

    def to_dict(self) -> dict[str, Any]:
        """JSON-ready fields plus the Riccati residual and the observer poles."""
        d = super().to_dict()
        d["riccati_residual"] = float(self.kalman.residual)
        d["observer_poles"] = jsonable(self.observer_poles)
        return d


def _inverse_or_shift(A: np.ndarray, shift: float | None) -> tuple[np.ndarray, float | None]:
    n = A.shape[0]
    As = A if shift is None else A - shift * np.eye(n)
    s = np.linalg.svd(As, compute_uv=False)
    rcond = s[-1] / s[0] if s[0] > 0 else 0.0
    if rcond < SINGULAR_ULPS * EPS:
        ev = np.linalg.eigvals(A)
        small = ev[np.argsort(np.abs(ev))[:3]]
        if shift is None:
            raise DesignError(
                "A is singular (reciprocal condition number "
                f"{rcond:.2e}; eigenvalues nearest 0: {np.array2string(small, precision=3)}), "
                "but eqs. 3.16-3.19 need A^-1 (the loop is matched at s = 0). Pass shift=sigma "
                "(a real number that is not an eigenvalue of A, e.g. shift=-1.0) to use "
                "(A - sigma I)^-1 instead, i.e. to match at s = sigma as Section 3.1.2 suggests "
                "('artificially place fast poles within A')."
            )
        raise DesignError(
            f"A - shift*I is singular for shift={shift} (reciprocal condition number {rcond:.2e}); "
            f"shift must not be an eigenvalue of A (eigenvalues nearest 0: {np.array2string(small, precision=3)})"
        )
    return np.linalg.inv(As), shift


@system_args("A", "B", "C", domain="continuous")
def target_noise_input(
    A: Any,
    B: Any,
    C: Any,
    *,
    method: Literal["athans", "odell"],
    integrators: bool = True,
    shift: float | None = None,
) -> np.ndarray:
    """Fictitious noise input ``L`` of eqs. (3.16)-(3.17) or (3.19).

    Parameters
    ----------
    A : (n, n) array_like or control.StateSpace
        The continuous plant's (not the augmented) matrices; a continuous
        system stands for ``A, B, C``.
    B : (n, m) array_like
    C : (p, n) array_like
    method : {"athans", "odell"}
    integrators : bool
        With integrators the result is ``[L_low; L_high]`` ((m + n) x p,
        integrator states first as in eq. 3.8); without, ``L_high`` alone (n x p).
    shift : float, optional
        If given, ``(A - shift I)^{-1}`` replaces ``A^{-1}`` (matching at
        ``s = shift`` rather than ``s = 0``).

    Returns
    -------
    ndarray

    Raises
    ------
    InputError, DimensionError
        Bad shapes or values, a discrete system, an unknown method.
    DesignError
        ``A`` singular (and no ``shift``), ``C A^{-1} B`` singular or not square,
        or ``C C'`` singular.

    Examples
    --------
    >>> target_noise_input([[-1.0]], [[1.0]], [[2.0]], method="athans").tolist()
    [[0.5], [0.5]]
    """
    A, B = check_AB(A, B)
    A, C = check_AC(A, C)
    choice(method, "method", ("athans", "odell"))
    if shift is not None:
        shift = as_scalar(shift, "shift")
    p, m = C.shape[0], B.shape[1]
    Ainv, shift = _inverse_or_shift(A, shift)
    G0inv = None
    if integrators or method == "odell":
        if p != m:
            raise DesignError(
                f"eqs. 3.16/3.19 need a square plant (C A^-1 B invertible); the plant has {p} outputs and {m} inputs"
            )
        G0 = C @ Ainv @ B
        sv = np.linalg.svd(G0, compute_uv=False)
        if sv[-1] <= SINGULAR_ULPS * EPS * sv[0]:
            raise DesignError(
                f"C A^-1 B is singular (singular values {np.array2string(sv, precision=3)}): the plant has a "
                "transmission zero at s = 0" + ("" if shift is None else f" - shift {shift}")
                + "; eqs. 3.16/3.19 need its inverse"
            )
        G0inv = np.linalg.inv(G0)
    if method == "athans":
        CCt = C @ C.T
        if np.linalg.matrix_rank(CCt) < p:
            raise DesignError("C C' is singular (C has dependent rows); eq. 3.17 needs (C C')^-1")
        L_high = C.T @ np.linalg.inv(CCt)
    else:
        L_high = Ainv @ B @ G0inv
    return np.vstack([-G0inv, L_high]) if integrators else L_high


@system_args("A", "B", "C", domain="continuous")
def target_filter(
    A: Any,
    B: Any = None,
    C: Any = None,
    *,
    method: Literal["athans", "odell"],
    crossover: float,
    ts: float | None = None,
    integrators: bool = True,
    shift: float | None = None,
    tol: float = RICCATI_RESIDUAL_MAX,
) -> TargetFilter:
    """Kalman-based target filter loop (Sections 3.1.1-3.1.2, Example 3.1).

    Implements eqs. (3.8)-(3.19): augment with integrators (eqs. 3.8-3.9),
    choose ``L`` by Athans (3.16-3.17) or O'Dell (3.19), ``mu = 1/w_c^2``
    (3.18), and solve the filter Riccati equation (3.14) with
    ``Q = L L'``, ``R = mu I``, noise input ``I``.

    Parameters
    ----------
    A : (n, n) array_like or control.StateSpace
        Continuous plant; a continuous system (``StateSpace`` or
        ``TransferFunction``) stands for ``A, B, C``.
    B : (n, m) array_like
    C : (p, n) array_like
    method : {"athans", "odell"}
    crossover : float
        Requested crossover ``w_c`` (rad/s); ``mu = 1/w_c^2``.
    ts : float, optional
        Sampling time. If given, ``H`` comes from ``lqed`` on the continuous
        augmented data (ERRATA, listing B.2) and is returned in prediction
        form ``H = A_d M``; the augmented plant is discretized once (ZOH).
    integrators : bool
        Augment the plant with a free integrator per input (default True).
    shift : float, optional
        Use ``(A - shift I)^{-1}`` where eqs. 3.16-3.19 need ``A^{-1}``
        (explicit opt-in; a singular ``A`` otherwise raises).
    tol : float
        Riccati residual tolerance passed to :mod:`dvsc.lti`.

    Returns
    -------
    TargetFilter

    Raises
    ------
    InputError, DimensionError
        Bad arguments, a discrete system.
    DesignError
        Singular ``A`` without ``shift`` and the other cases of
        :func:`target_noise_input`.
    RiccatiError
        No stabilizing filter Riccati solution (from :mod:`dvsc.lti`).

    Examples
    --------
    >>> tf = target_filter([[-1.0]], [[1.0]], [[1.0]], method="athans", crossover=10.0)
    >>> tf.A.shape, round(tf.crossover(), 1)
    ((2, 2), 10.0)
    """
    if B is None or C is None:
        raise DimensionError("target_filter needs A, B and C (or one continuous control system)")
    A, B = check_AB(A, B)
    A, C = check_AC(A, C)
    wc = as_positive(crossover, "crossover")
    tol = positive(tol, "tol")
    L = target_noise_input(A, B, C, method=method, integrators=integrators, shift=shift)
    Aa, Ba, Ca = augment_integrators(A, B, C) if integrators else (A, B, C)
    na, p = Aa.shape[0], Ca.shape[0]
    mu = 1.0 / wc**2
    Q, R = L @ L.T, mu * np.eye(p)
    if ts is None:
        kal = lqe(Aa, np.eye(na), Ca, Q, R, tol=tol)
        return TargetFilter(
            A=Aa, B=Ba, C=Ca, H=kal.L, L=L, mu=mu, kalman=kal, discrete=False,
            method=method, crossover_request=wc, shift=shift,
        )
    ts = as_positive(ts, "ts")
    kal = lqed(Aa, np.eye(na), Ca, Q, R, ts, tol=tol)
    Ad, Bd = c2d(Aa, Ba, ts)
    return TargetFilter(
        A=Ad, B=Bd, C=Ca, H=Ad @ kal.M, L=L, mu=mu, kalman=kal, discrete=True, ts=ts, M=kal.M,
        A_c=Aa, B_c=Ba, method=method, crossover_request=wc, shift=shift,
    )


@system_args("A", "B", "C", dt="ts")
def dlqe_target_filter(
    A: Any,
    B: Any,
    C: Any,
    G: Any,
    Q: Any,
    R: Any,
    *,
    ts: float,
    tol: float = RICCATI_RESIDUAL_MAX,
) -> TargetFilter:
    """Discrete target filter from ``dlqe(A, G, C, Q, R)`` with ``H = A M`` (listing C.2).

    Parameters
    ----------
    A : (n, n) array_like or control.StateSpace
        The discrete design plant; a discrete system stands for ``A, B, C`` and gives ``ts``.
    B : (n, m) array_like
    C : (p, n) array_like
    G : (n, q) array_like
        Process-noise input.
    Q : (q, q) array_like
        Process-noise covariance.
    R : float or (p, p) array_like
        Measurement-noise covariance (a scalar means ``R I``).
    ts : float
        Sampling time (s).
    tol : float
        Riccati residual tolerance.

    Returns
    -------
    TargetFilter

    Raises
    ------
    InputError, DimensionError
        Bad arguments, a continuous system, ``ts`` contradicting the system's.
    RiccatiError
        From :func:`dvsc.lti.dlqe`.

    Examples
    --------
    >>> tf = dlqe_target_filter([[1.0]], [[1.0]], [[1.0]], [[0.05]], [[1.0]], 1.0, ts=1e-3)
    >>> round(float(tf.H[0, 0]), 7)
    0.0487656
    """
    A, B = check_AB(A, B)
    A, C = check_AC(A, C)
    ts = as_positive(ts, "ts")
    tol = positive(tol, "tol")
    p = C.shape[0]
    Rm = as_matrix(R, "R")
    if Rm.shape == (1, 1) and p > 1:
        Rm = Rm[0, 0] * np.eye(p)
    kal = dlqe(A, G, C, Q, Rm, tol=tol)
    return TargetFilter(
        A=A, B=B, C=C, H=A @ kal.M, L=None, mu=None, kalman=kal, discrete=True, ts=ts, M=kal.M, method="dlqe",
    )


@system_args("A", "C", dt="ts", extra=("B",))
def chapter5_target_filter(A: Any, C: Any, *, B: Any | None = None, ts: float = 40e-6) -> TargetFilter:
    """The Chapter 5 target filter (Section 5.2, listing C.2).

    ``[M, P, Z, E] = dlqe(A, diag([0.05 0 0 0]), C, diag([1 0 0 0]), 1)`` and
    ``H = A M`` on the discrete disk-drive model. Because ``A``'s first
    column is ``e1`` and ``C = e1'`` the Riccati solution is ``P = p e1 e1'``
    with ``p^2 = q (p + 1)``, ``q = 0.05^2`` (ERRATA), so ``H = p/(1+p) e1``
    and the target loop is ``h / (z - 1)``: crossover
    ``w_c = (2/ts) asin(h/2)`` (about 1219 rad/s at ``ts = 40e-6``).

    Parameters
    ----------
    A : (4, 4) array_like or control.StateSpace
        The discrete disk-drive model; a discrete system stands for ``A, B, C`` and gives ``ts``.
    C : (1, 4) array_like
    B : (4, 1) array_like, optional
        Kept in the result's design plant (zeros when not given).
    ts : float
        Sampling time (s).

    Returns
    -------
    TargetFilter

    Raises
    ------
    InputError, DimensionError
        Not a 4-state model, bad shapes or values.
    RiccatiError
        From :func:`dvsc.lti.dlqe`.

    Examples
    --------
    >>> from dvsc.models import disk_drive_matrices
    >>> A, B, C, D = disk_drive_matrices(ts=40e-6)
    >>> tf = chapter5_target_filter(A, C, B=B)
    >>> round(float(tf.H[0, 0]), 7), round(tf.crossover(), 2)
    (0.0487656, 1219.26)
    """
    A = as_matrix(A, "A", square=True)
    n = A.shape[0]
    C = as_matrix(C, "C", shape=(None, n))
    if n != 4:
        raise DimensionError(f"the Chapter 5 target filter is for the 4-state disk drive; A is {n}x{n}")
    B = np.zeros((n, 1)) if B is None else as_matrix(B, "B", shape=(n, None))
    return dlqe_target_filter(A, B, C, CHAPTER5_G, CHAPTER5_Q, CHAPTER5_R, ts=ts)
