"""Kalman estimators: ``lqe`` (continuous), ``dlqe`` and ``lqed`` (discrete), MATLAB conventions.

All three solve the filter Riccati equation as the dual regulator problem
through the checked, scaled and refined solvers of :mod:`dvsc.lti.riccati`,
so the same residual definition, error bounds and errors apply (with
``A -> A'``, ``B -> C'``, ``Q -> G Q G'``, ``N -> G N``). Like
python-control, each also takes a system: ``lqe(sys, Q, R[, N])`` uses
``G = sys.B`` and ``C = sys.C``.

python-control's ``dlqe`` returns only the prediction gain ``L``; the thesis
(listing A.1, C.2: ``[T,P,Z,E] = dlqe(...)``, ``H = A*T``) uses MATLAB's
current-estimator gain ``M``, so :func:`dlqe` returns both.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any, ClassVar

import numpy as np

from .._result import Result
from .._tol import EPS, RICCATI_RESIDUAL_MAX
from .._validate import as_matrix, as_positive, as_system, check_AB, check_AC, is_system
from ..errors import DimensionError, InputError
from ._are_checks import check_hermitian
from ._are_residual import GainSolver
from ._common import check_finite
from .discretize import c2d, van_loan_block
from .riccati import RiccatiSolution, _solve

__all__ = ["KalmanResult", "DiscreteKalmanResult", "lqe", "dlqe", "lqed"]

#: A noise covariance counts as positive semi-definite when its smallest eigenvalue
#: is above ``-PSD_ULPS q eps ||Q||`` (round-off of a covariance assembled in double).
PSD_ULPS = 16.0


@dataclass(frozen=True, repr=False)
class KalmanResult(Result):
    """Continuous Kalman filter (MATLAB ``lqe``).

    Attributes
    ----------
    L : (n, p) ndarray
        Gain ``(P C' + G N) R^-1``.
    P : (n, n) ndarray
        Error covariance (the filter Riccati solution).
    poles : (n,) complex ndarray
        Estimator poles ``eig(A - L C)``.
    residual, residual_original : float
        Relative Riccati residual (scaled / original coordinates, upper bounds).
    newton_steps : int
    stability_margin, condition, forward_error, gain_forward_error : float
        As in :class:`dvsc.lti.RiccatiSolution` (for ``P`` and ``L``).

    Examples
    --------
    >>> k = lqe([[-1.0]], [[1.0]], [[1.0]], [[1.0]], [[1.0]])
    >>> k.discrete, bool(k.poles[0].real < 0)
    (False, True)
    """

    _plot_kind: ClassVar[str] = "lti_kalman"

    L: np.ndarray
    P: np.ndarray
    poles: np.ndarray
    residual: float
    residual_original: float = float("nan")
    newton_steps: int = 0
    stability_margin: float = float("nan")
    condition: float = float("inf")
    forward_error: float = float("inf")
    gain_forward_error: float = float("inf")

    @property
    def discrete(self) -> bool:
        """False: a continuous filter."""
        return False


@dataclass(frozen=True, repr=False)
class DiscreteKalmanResult(Result):
    """Discrete Kalman filter, MATLAB ``dlqe`` conventions.

    Attributes
    ----------
    M : (n, p) ndarray
        Current-estimator (innovation) gain ``P C' (C P C' + R)^-1``
        (``x[n|n] = x[n|n-1] + M (y[n] - C x[n|n-1])``).
    L : (n, p) ndarray
        Prediction gain ``A M``
        (``x[n+1|n] = A x[n|n-1] + B u + L (y - C x[n|n-1])``).
    P : (n, n) ndarray
        A-priori error covariance (the Riccati solution).
    Z : (n, n) ndarray
        A-posteriori covariance ``(I - M C) P``.
    poles : (n,) complex ndarray
        ``eig(A - L C)``.
    residual, residual_original, newton_steps, stability_margin, condition, forward_error, gain_forward_error
        As in :class:`KalmanResult` (``gain_forward_error`` refers to ``L``).
    Ad, Qd, Rd : ndarray or None
        The discrete data for :func:`lqed` (``None`` otherwise).

    Examples
    --------
    >>> k = dlqe([[1.0]], [[1.0]], [[1.0]], [[1.0]], [[1.0]])
    >>> k.discrete, float(k.L[0, 0]).__round__(6), float(k.Z[0, 0]).__round__(6)
    (True, 0.618034, 0.618034)
    """

    _plot_kind: ClassVar[str] = "lti_kalman"

    M: np.ndarray
    L: np.ndarray
    P: np.ndarray
    Z: np.ndarray
    poles: np.ndarray
    residual: float
    residual_original: float = float("nan")
    newton_steps: int = 0
    stability_margin: float = float("nan")
    Ad: np.ndarray | None = None
    Qd: np.ndarray | None = None
    Rd: np.ndarray | None = None
    condition: float = float("inf")
    forward_error: float = float("inf")
    gain_forward_error: float = float("inf")

    @property
    def discrete(self) -> bool:
        """True: a discrete filter."""
        return True


def _unpack(fname: str, domain: str, A, G, C, Q, R, N, *, allow_N: bool):
    """``(A, G, C, Q, R, N)`` from the matrices or from ``(sys, Q, R[, N])`` (``G = sys.B``)."""
    if is_system(A):
        if Q is not None and not allow_N:
            raise InputError(f"{fname}(sys, Q, R) takes three arguments; got more")
        sd = as_system(A, domain=domain, name="sys")  # type: ignore[arg-type]
        return sd.A, sd.B, sd.C, G, C, (Q if allow_N else None)
    if any(x is None for x in (G, C, Q, R)):
        raise InputError(f"{fname} needs (A, G, C, Q, R) or (sys, Q, R)")
    return A, G, C, Q, R, N


def _gqg(A, G, C, Q, R, N):
    """Checked filter data: ``A``, ``C``, ``W = G Q G'``, ``R``, ``G N``."""
    A, C = check_AC(A, C)
    p = C.shape[0]
    A, G = check_AB(A, G, nameB="G")
    q = G.shape[1]
    Q = as_matrix(Q, "Q")
    if Q.shape != (q, q):
        raise DimensionError(f"Q is {Q.shape[0]}x{Q.shape[1]}; G has {q} column(s), so Q must be {q}x{q}")
    R = as_matrix(R, "R")
    if R.shape != (p, p):
        raise DimensionError(f"R is {R.shape[0]}x{R.shape[1]}; C has {p} row(s), so R must be {p}x{p}")
    GN = None
    if N is not None:
        N = as_matrix(N, "N")
        if N.shape != (q, p):
            raise DimensionError(f"N is {N.shape[0]}x{N.shape[1]}; it must be {q}x{p}")
        GN = G @ N
    check_hermitian(Q, "Q", "process noise covariance")
    eq = np.linalg.eigvalsh(0.5 * (Q + Q.T))
    if eq[0] < -PSD_ULPS * q * EPS * max(abs(eq[0]), abs(eq[-1])):
        raise InputError(
            f"Q (process noise covariance) must be positive semi-definite; its smallest "
            f"eigenvalue is {eq[0]:.3g} (largest {eq[-1]:.3g})"
        )
    W = G @ Q @ G.T
    return A, C, 0.5 * (W + W.T), R, GN


def _filter_fields(sol: RiccatiSolution) -> dict[str, Any]:
    return dict(
        residual=sol.residual,
        residual_original=sol.residual_original,
        newton_steps=sol.newton_steps,
        stability_margin=sol.stability_margin,
        condition=sol.condition,
        forward_error=sol.forward_error,
        gain_forward_error=sol.gain_forward_error,
    )


def lqe(
    A: Any,
    G: Any,
    C: Any = None,
    Q: Any = None,
    R: Any = None,
    N: Any | None = None,
    *,
    tol: float = RICCATI_RESIDUAL_MAX,
) -> KalmanResult:
    """Continuous Kalman filter (MATLAB ``lqe``): ``x' = Ax + Bu + Gw``, ``y = Cx + v``.

    ``E[w w'] = Q``, ``E[v v'] = R``, ``E[w v'] = N``. ``P`` solves
    ``AP + PA' - (PC' + GN) R^-1 (CP + N'G') + GQG' = 0`` and
    ``L = (P C' + G N) R^-1`` (Section 3.4: ``[H,P,E] = lqe(...)``), as the
    dual LQR ``care(A', C', GQG', R, GN)``.

    Parameters
    ----------
    A : (n, n) array_like, or a continuous control.StateSpace
        With a system the remaining arguments are ``Q, R[, N]`` and ``G = sys.B``.
    G : (n, q) array_like
    C : (p, n) array_like
    Q : (q, q) array_like
        Process noise covariance, symmetric positive semi-definite.
    R : (p, p) array_like
        Measurement noise covariance, symmetric positive definite.
    N : (q, p) array_like, optional
        Cross covariance.
    tol : float
        Largest accepted relative Riccati residual.

    Returns
    -------
    KalmanResult

    Raises
    ------
    InputError, DimensionError
        Bad arguments, covariances not symmetric / definite as required.
    RiccatiError
        ``(A, C)`` not detectable, or as :func:`dvsc.lti.care`.

    Examples
    --------
    >>> k = lqe([[-1.0]], [[1.0]], [[1.0]], [[1.0]], [[1.0]])
    >>> float(k.P[0, 0]).__round__(6), float(k.L[0, 0]).__round__(6)
    (0.414214, 0.414214)
    """
    A, G, C, Q, R, N = _unpack("lqe", "continuous", A, G, C, Q, R, N, allow_N=True)
    A, C, W, R, GN = _gqg(A, G, C, Q, R, N)
    sol = _solve(A.T, C.T, W, R, GN, discrete=False, tol=tol, dual=True, X0=None, lq=True, complex_ok=False)
    return KalmanResult(L=sol.K.T, P=sol.X, poles=sol.poles, **_filter_fields(sol))


def _dlqe(A, C, W, R, tol, **extra) -> DiscreteKalmanResult:
    sol = _solve(A.T, C.T, W, R, None, discrete=True, tol=tol, dual=True, X0=None, lq=True, complex_ok=False)
    P = sol.X
    # M = P C' (C P C' + R)^-1, computed in the scaled coordinates for accuracy:
    # with x = D x_s for the filter (D = 1/T of the dual problem), P = D P_s D.
    T = sol.T
    C_s = C / T[None, :]  # dual B_s = T^-1 C' -> C_s = C T^-1
    P_s = P * T[:, None] * T[None, :]
    Sg = C_s @ P_s @ C_s.T + R
    Sg = 0.5 * (Sg + Sg.T)
    M_s = GainSolver(Sg)(C_s @ P_s).T  # = P_s C_s' Sg^-1 (Sg, P_s symmetric)
    M = M_s / T[:, None]
    Z_s = P_s - M_s @ (C_s @ P_s)
    Z = Z_s / T[:, None] / T[None, :]
    check_finite("the filter gains", M, Z)
    return DiscreteKalmanResult(
        M=M, L=A @ M, P=P, Z=0.5 * (Z + Z.T), poles=sol.poles, **_filter_fields(sol), **extra
    )


def dlqe(
    A: Any, G: Any, C: Any = None, Q: Any = None, R: Any = None, *, tol: float = RICCATI_RESIDUAL_MAX
) -> DiscreteKalmanResult:
    """Discrete Kalman filter, MATLAB ``[M, P, Z, E] = dlqe(A, G, C, Q, R)``.

    Plant ``x[n+1] = A x[n] + B u[n] + G w[n]``, ``y[n] = C x[n] + v[n]`` with
    ``E[w w'] = Q``, ``E[v v'] = R``, ``w`` and ``v`` uncorrelated. ``P`` solves
    ``P = A P A' - A P C'(C P C' + R)^-1 C P A' + G Q G'`` (the dual DARE
    ``dare(A', C', GQG', R)``). ``M = P C' (C P C' + R)^-1`` is MATLAB's gain
    (listing C.2's ``T``), ``L = A M`` the prediction gain (thesis ``H = A T``;
    the dual LQR gain transposed), ``Z = (I - M C) P``.

    Parameters
    ----------
    A : (n, n) array_like, or a discrete control.StateSpace
        With a system the remaining arguments are ``Q, R`` and ``G = sys.B``.
    G : (n, q) array_like
    C : (p, n) array_like
    Q : (q, q) array_like
        Process noise covariance (symmetric positive semi-definite).
    R : (p, p) array_like
        Measurement noise covariance (symmetric positive semi-definite;
        ``C P C' + R`` must be positive definite).
    tol : float
        Largest accepted relative Riccati residual.

    Returns
    -------
    DiscreteKalmanResult

    Raises
    ------
    InputError, DimensionError
        Bad arguments.
    RiccatiError
        ``(A, C)`` not detectable (the dual stabilizability), or as :func:`dvsc.lti.dare`.

    Examples
    --------
    >>> k = dlqe([[1.0]], [[1.0]], [[1.0]], [[1.0]], [[1.0]])
    >>> float(k.P[0, 0]).__round__(6), float(k.M[0, 0]).__round__(6)
    (1.618034, 0.618034)
    """
    A, G, C, Q, R, _ = _unpack("dlqe", "discrete", A, G, C, Q, R, None, allow_N=False)
    A, C, W, R, _ = _gqg(A, G, C, Q, R, None)
    return _dlqe(A, C, W, R, tol)


def lqed(
    A: Any, G: Any, C: Any = None, Q: Any = None, R: Any = None, ts: Any = None, *, tol: float = RICCATI_RESIDUAL_MAX
) -> DiscreteKalmanResult:
    """Discrete Kalman filter for a continuous plant sampled every ``ts`` (MATLAB ``lqed``).

    ``Ad = e^{A ts}``, ``Qd = int_0^ts e^{A s} G Q G' e^{A' s} ds``
    (:func:`dvsc.lti.van_loan`), ``Rd = R / ts``, then :func:`dlqe` with
    ``(Ad, I, C, Qd, Rd)``. Returns the current-estimator gain ``M`` and
    ``L = Ad M`` (thesis eq. 3.22 uses ``H = Ad M``).

    Parameters
    ----------
    A : (n, n) array_like, or a continuous control.StateSpace
        Continuous plant; with a system the remaining arguments are ``Q, R, ts``.
    G, C, Q, R : array_like
        As for :func:`lqe` (continuous intensities).
    ts : float
        Sampling time > 0.
    tol : float
        Largest accepted relative Riccati residual.

    Returns
    -------
    DiscreteKalmanResult
        With ``Ad``, ``Qd``, ``Rd`` kept.

    Raises
    ------
    InputError, DimensionError
        Bad arguments.
    RiccatiError
        As :func:`dlqe`.
    NumericalError
        The discretization overflowed.

    Examples
    --------
    >>> k = lqed([[-1.0]], [[1.0]], [[1.0]], [[1.0]], [[1.0]], 0.1)
    >>> bool(abs(k.poles[0]) < 1), k.Rd
    (True, array([[10.]]))
    """
    if is_system(A):
        if ts is not None:
            raise InputError("lqed(sys, Q, R, ts) takes four arguments; got more")
        sd = as_system(A, domain="continuous", name="sys")  # type: ignore[arg-type]
        A, G, C, Q, R, ts = sd.A, sd.B, sd.C, G, C, Q
    if any(x is None for x in (G, C, Q, R, ts)):
        raise InputError("lqed needs (A, G, C, Q, R, ts) or (sys, Q, R, ts)")
    A, C, W, R, _ = _gqg(A, G, C, Q, R, None)
    ts = as_positive(ts, "ts")
    n = A.shape[0]
    Ad, _B = c2d(A, np.zeros((n, 1)), ts)
    Qd = van_loan_block(A, W, ts, "lqed")
    Rd = R / ts
    return _dlqe(Ad, C, Qd, Rd, tol, Ad=Ad, Qd=Qd, Rd=Rd)
