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

from dataclasses import dataclass, field
from typing import Any, Literal

import numpy as np

from .._json import jsonable as _jsonable

from .._validate import as_matrix, as_positive, as_scalar, check_AB, check_AC
from ..errors import DesignError, DimensionError, InputError

__all__ = [
    "TargetFilter",
    "target_filter",
    "target_noise_input",
    "dlqe_target_filter",
    "chapter5_target_filter",
    "CHAPTER5_G",
    "CHAPTER5_Q",
    "CHAPTER5_R",
]

#: listing C.2: ``dlqe(A, diag([.5e-1 0 0 0]), C, diag([1e0 0 0 0]), 1)``
CHAPTER5_G = np.diag([0.05, 0.0, 0.0, 0.0])
CHAPTER5_Q = np.diag([1.0, 0.0, 0.0, 0.0])
CHAPTER5_R = 1.0


@dataclass(frozen=True)
class TargetFilter:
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
    """

    A: np.ndarray
    B: np.ndarray
    C: np.ndarray
    H: np.ndarray
    L: np.ndarray | None
    mu: float | None
    kalman: Any = field(repr=False)
    discrete: bool
    ts: float | None = None
    M: np.ndarray | None = None
    A_c: np.ndarray | None = field(default=None, repr=False)
    B_c: np.ndarray | None = field(default=None, repr=False)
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

    def system(self):
        """The target loop ``C (sI - A)^{-1} H`` as a python-control ``StateSpace``."""
        import control

        p = self.C.shape[0]
        return control.ss(self.A, self.H, self.C, np.zeros((p, p)), self.ts if self.discrete else 0)

    def plant(self):
        """The design plant ``(A, B, C, 0)`` as a python-control ``StateSpace``."""
        import control

        return control.ss(self.A, self.B, self.C, np.zeros((self.C.shape[0], self.B.shape[1])), self.ts if self.discrete else 0)

    def loop(self, omega: Any):
        """:class:`dvsc.analysis.LoopResponse` of the target loop over ``omega``."""
        from ..analysis.frequency import target_loop

        return target_loop(self.A, self.C, self.H, omega, dt=self.dt, name=f"target ({self.method})")

    def to_dict(self) -> dict[str, Any]:
        return {
            "A": _jsonable(self.A),
            "B": _jsonable(self.B),
            "C": _jsonable(self.C),
            "H": _jsonable(self.H),
            "L": _jsonable(self.L),
            "mu": self.mu,
            "discrete": self.discrete,
            "ts": self.ts,
            "M": _jsonable(self.M),
            "method": self.method,
            "crossover_request": self.crossover_request,
            "shift": self.shift,
            "riccati_residual": float(self.kalman.residual),
            "observer_poles": _jsonable(self.observer_poles),
        }

    def plot(self, ax: Any = None, omega: Any = None) -> Any:
        """Sigma plot of the target loop (dB vs rad/s)."""
        if omega is None:
            hi = np.pi / self.ts if self.discrete else 1e5
            omega = np.logspace(-3, np.log10(hi), 400)
        return self.loop(omega).plot(ax=ax)


def _inverse_or_shift(A: np.ndarray, shift: float | None) -> tuple[np.ndarray, float | None]:
    n = A.shape[0]
    As = A if shift is None else A - shift * np.eye(n)
    s = np.linalg.svd(As, compute_uv=False)
    rcond = s[-1] / s[0] if s[0] > 0 else 0.0
    if rcond < 1e3 * np.finfo(float).eps:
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

    ``A, B, C`` are the plant's (not the augmented) matrices. With
    ``integrators`` the result is ``[L_low; L_high]`` ((m + n) x p, integrator
    states first as in eq. 3.8); without, ``L_high`` alone (n x p).

    ``shift``: if given, ``(A - shift I)^{-1}`` replaces ``A^{-1}`` (matching
    at ``s = shift`` rather than ``s = 0``). Without it a singular ``A``
    raises :class:`DesignError`.

    Raises
    ------
    DesignError
        ``A`` singular (and no ``shift``), ``C A^{-1} B`` singular or not square,
        or ``C C'`` singular.
    """
    A, B = check_AB(A, B)
    A, C = check_AC(A, C)
    if method not in ("athans", "odell"):
        raise InputError(f"method must be 'athans' or 'odell'; got {method!r}")
    if shift is not None:
        shift = as_scalar(shift, "shift")
    p, m = C.shape[0], B.shape[1]
    Ainv, shift = _inverse_or_shift(A, shift)
    need_low = integrators or method == "odell"
    if need_low:
        if p != m:
            raise DesignError(
                f"eqs. 3.16/3.19 need a square plant (C A^-1 B invertible); the plant has {p} outputs and {m} inputs"
            )
        G0 = C @ Ainv @ B
        sv = np.linalg.svd(G0, compute_uv=False)
        if sv[-1] <= 1e3 * np.finfo(float).eps * sv[0]:
            raise DesignError(
                f"C A^-1 B is singular (singular values {np.array2string(sv, precision=3)}): the plant has a "
                "transmission zero at s = 0" + ("" if shift is None else f" - shift {shift}") + "; eqs. 3.16/3.19 need its inverse"
            )
        G0inv = np.linalg.inv(G0)
        L_low = -G0inv
    if method == "athans":
        CCt = C @ C.T
        if np.linalg.matrix_rank(CCt) < p:
            raise DesignError("C C' is singular (C has dependent rows); eq. 3.17 needs (C C')^-1")
        L_high = C.T @ np.linalg.inv(CCt)
    else:
        L_high = Ainv @ B @ G0inv
    if integrators:
        return np.vstack([L_low, L_high])
    return L_high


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
    tol: float = 1e-10,
) -> TargetFilter:
    """Kalman-based target filter loop (Sections 3.1.1-3.1.2, Example 3.1).

    Implements eqs. (3.8)-(3.19): augment with integrators (eqs. 3.8-3.9),
    choose ``L`` by Athans (3.16-3.17) or O'Dell (3.19), ``mu = 1/w_c^2``
    (3.18), and solve the filter Riccati equation (3.14) with
    ``Q = L L'``, ``R = mu I``, noise input ``I``.

    Parameters
    ----------
    A, B, C : arrays or control.StateSpace for A
        Continuous plant (``A`` may be a continuous ``StateSpace``, then ``B``
        and ``C`` are taken from it and must be passed as None).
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

    Raises
    ------
    DesignError
        Singular ``A`` without ``shift`` and the other cases of
        :func:`target_noise_input`.
    RiccatiError
        No stabilizing filter Riccati solution (from :mod:`dvsc.lti`).
    """
    from .. import lti

    if B is None and C is None and not isinstance(A, np.ndarray):
        from .._validate import as_statespace_arrays

        A, B, C, _D, dt0 = as_statespace_arrays(A, "A")
        if dt0 is not None:
            raise InputError("target_filter needs the continuous plant (pass ts to get the discrete design)")
    A, B = check_AB(A, B)
    A, C = check_AC(A, C)
    wc = as_positive(crossover, "crossover")
    L = target_noise_input(A, B, C, method=method, integrators=integrators, shift=shift)
    if integrators:
        from ..models import augment_integrators

        Aa, Ba, Ca = augment_integrators(A, B, C)
    else:
        Aa, Ba, Ca = A, B, C
    na = Aa.shape[0]
    p = Ca.shape[0]
    mu = 1.0 / wc**2
    Q = L @ L.T
    R = mu * np.eye(p)
    if ts is None:
        kal = lti.lqe(Aa, np.eye(na), Ca, Q, R, tol=tol)
        return TargetFilter(
            A=Aa, B=Ba, C=Ca, H=kal.L, L=L, mu=mu, kalman=kal, discrete=False,
            method=method, crossover_request=wc, shift=shift,
        )
    ts = as_positive(ts, "ts")
    kal = lti.lqed(Aa, np.eye(na), Ca, Q, R, ts, tol=tol)
    Ad, Bd = lti.c2d(Aa, Ba, ts)
    H = Ad @ kal.M
    return TargetFilter(
        A=Ad, B=Bd, C=Ca, H=H, L=L, mu=mu, kalman=kal, discrete=True, ts=ts, M=kal.M,
        A_c=Aa, B_c=Ba, method=method, crossover_request=wc, shift=shift,
    )


def dlqe_target_filter(
    A: Any,
    B: Any,
    C: Any,
    G: Any,
    Q: Any,
    R: Any,
    *,
    ts: float,
    tol: float = 1e-10,
) -> TargetFilter:
    """Discrete target filter from ``dlqe(A, G, C, Q, R)`` with ``H = A M`` (listing C.2).

    ``A, B, C`` are the discrete design plant (sampling time ``ts``).
    """
    from .. import lti

    A, B = check_AB(A, B)
    A, C = check_AC(A, C)
    ts = as_positive(ts, "ts")
    p = C.shape[0]
    Rm = as_matrix(R, "R")
    if Rm.shape == (1, 1) and p > 1:
        Rm = Rm[0, 0] * np.eye(p)
    kal = lti.dlqe(A, G, C, Q, Rm, tol=tol)
    H = A @ kal.M
    return TargetFilter(
        A=A, B=B, C=C, H=H, L=None, mu=None, kalman=kal, discrete=True, ts=ts, M=kal.M, method="dlqe",
    )


def chapter5_target_filter(A: Any, C: Any, *, B: Any | None = None, ts: float = 40e-6) -> TargetFilter:
    """The Chapter 5 target filter (Section 5.2, listing C.2).

    ``[M, P, Z, E] = dlqe(A, diag([0.05 0 0 0]), C, diag([1 0 0 0]), 1)`` and
    ``H = A M`` on the discrete disk-drive model. Because ``A``'s first
    column is ``e1`` and ``C = e1'`` the Riccati solution is ``P = p e1 e1'``
    with ``p^2 = q (p + 1)``, ``q = 0.05^2`` (ERRATA), so ``H = p/(1+p) e1``
    and the target loop is ``h / (z - 1)``: crossover
    ``w_c = (2/ts) asin(h/2)`` (about 1219 rad/s at ``ts = 40e-6``).
    """
    A = as_matrix(A, "A", square=True)
    n = A.shape[0]
    C = as_matrix(C, "C", shape=(None, n))
    if n != 4:
        raise DimensionError(f"the Chapter 5 target filter is for the 4-state disk drive; A is {n}x{n}")
    if B is None:
        B = np.zeros((n, 1))
    return dlqe_target_filter(A, B, C, CHAPTER5_G, CHAPTER5_Q, CHAPTER5_R, ts=ts)
