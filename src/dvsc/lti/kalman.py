"""Kalman estimators: ``lqe`` (continuous), ``dlqe`` and ``lqed`` (discrete), MATLAB conventions.

All three solve the filter Riccati equation as the dual regulator problem
through the checked, scaled and refined solvers of :mod:`dvsc.lti.riccati`,
so the same residual definition and errors apply (with ``A -> A'``,
``B -> C'``, ``Q -> G Q G'``, ``N -> G N``).

python-control's ``dlqe`` returns only the prediction gain ``L``; the thesis
(listing A.1, C.2: ``[T,P,Z,E] = dlqe(...)``, ``H = A*T``) uses MATLAB's
current-estimator gain ``M``, so :func:`dlqe` returns both.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np

from .._validate import as_matrix, as_positive, as_square, check_AB, check_AC
from ..errors import DimensionError, InputError
from ._common import ToDictMixin, pole_map
from .riccati import care, dare

__all__ = ["KalmanResult", "DiscreteKalmanResult", "lqe", "dlqe", "lqed"]


@dataclass(frozen=True)
class KalmanResult(ToDictMixin):
    """Continuous Kalman filter: gain ``L = (P C' + G N) R^-1``, error covariance ``P``,
    estimator ``poles = eig(A - L C)``, relative Riccati ``residual`` (scaled coordinates)."""

    L: np.ndarray
    P: np.ndarray
    poles: np.ndarray
    residual: float
    residual_original: float = float("nan")
    newton_steps: int = 0
    stability_margin: float = float("nan")

    def plot(self, ax=None):
        """Estimator pole map; returns the axes."""
        return pole_map(ax, self.poles, discrete=False, title="lqe estimator poles")


@dataclass(frozen=True)
class DiscreteKalmanResult(ToDictMixin):
    """Discrete Kalman filter, MATLAB ``dlqe`` conventions.

    ``M = P C' (C P C' + R)^-1`` is the current-estimator (innovation) gain
    (``x[n|n] = x[n|n-1] + M (y[n] - C x[n|n-1])``), ``L = A M`` the
    prediction gain (``x[n+1|n] = A x[n|n-1] + B u + L (y - C x[n|n-1])``),
    ``P`` the a-priori error covariance (the Riccati solution), ``Z = (I - M C) P``
    the a-posteriori covariance, ``poles = eig(A - L C)``.
    ``Ad``, ``Qd``, ``Rd`` hold the discrete data for :func:`lqed`.
    """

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

    def plot(self, ax=None):
        """Estimator pole map (with the unit circle); returns the axes."""
        return pole_map(ax, self.poles, discrete=True, title="dlqe estimator poles")


def _gqg(A, G, C, Q, R, N):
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
    if N is None:
        GN = None
    else:
        N = as_matrix(N, "N")
        if N.shape != (q, p):
            raise DimensionError(f"N is {N.shape[0]}x{N.shape[1]}; it must be {q}x{p}")
        GN = G @ N
    asym = np.linalg.norm(Q - Q.T)
    if asym > 1e-10 * max(np.linalg.norm(Q), np.finfo(float).tiny):
        raise InputError(
            f"Q (process noise covariance) must be symmetric; ||Q - Q'||_F / ||Q||_F = "
            f"{asym / np.linalg.norm(Q):.3g}"
        )
    eq = np.linalg.eigvalsh(0.5 * (Q + Q.T))
    if eq[0] < -1e-10 * max(abs(eq[0]), abs(eq[-1]), np.finfo(float).tiny):
        raise InputError(
            f"Q (process noise covariance) must be positive semi-definite; its smallest "
            f"eigenvalue is {eq[0]:.3g} (largest {eq[-1]:.3g})"
        )
    W = G @ Q @ G.T
    return A, C, 0.5 * (W + W.T), R, GN


def lqe(A: Any, G: Any, C: Any, Q: Any, R: Any, N: Any | None = None, *, tol: float = 1e-10) -> KalmanResult:
    """Continuous Kalman filter (MATLAB ``lqe``): ``x' = Ax + Bu + Gw``, ``y = Cx + v``.

    ``E[w w'] = Q``, ``E[v v'] = R``, ``E[w v'] = N``. ``P`` solves
    ``AP + PA' - (PC' + GN) R^-1 (CP + N'G') + GQG' = 0`` and
    ``L = (P C' + G N) R^-1`` (Section 3.4: ``[H,P,E] = lqe(...)``). Solved as
    the dual LQR ``care(A', C', GQG', R, GN)``; raises as :func:`dvsc.lti.care`.
    """
    A, C, W, R, GN = _gqg(A, G, C, Q, R, N)
    sol = care(A.T, C.T, W, R, GN, tol=tol, dual=True)
    L = sol.K.T
    return KalmanResult(
        L=L,
        P=sol.X,
        poles=sol.poles,
        residual=sol.residual,
        residual_original=sol.residual_original,
        newton_steps=sol.newton_steps,
        stability_margin=sol.stability_margin,
    )


def _dlqe(A, C, W, R, GN, tol, **extra):
    sol = dare(A.T, C.T, W, R, GN, tol=tol, dual=True)
    P = sol.X
    # M = P C' (C P C' + R)^-1, computed in the scaled coordinates for accuracy:
    # with x = D x_s for the filter (D = 1/T of the dual problem), P = D P_s D.
    T = sol.T
    C_s = C / T[None, :]  # dual B_s = T^-1 C' -> C_s = C T^-1
    P_s = P * T[:, None] * T[None, :]
    Sg = C_s @ P_s @ C_s.T + R
    Sg = 0.5 * (Sg + Sg.T)
    M_s = np.linalg.solve(Sg, C_s @ P_s).T  # = P_s C_s' Sg^-1 (Sg, P_s symmetric)
    M = M_s / T[:, None]
    L = A @ M
    Z_s = P_s - M_s @ (C_s @ P_s)
    Z = Z_s / T[:, None] / T[None, :]
    Z = 0.5 * (Z + Z.T)
    return DiscreteKalmanResult(
        M=M,
        L=L,
        P=P,
        Z=Z,
        poles=sol.poles,
        residual=sol.residual,
        residual_original=sol.residual_original,
        newton_steps=sol.newton_steps,
        stability_margin=sol.stability_margin,
        **extra,
    )


def dlqe(A: Any, G: Any, C: Any, Q: Any, R: Any, *, tol: float = 1e-10) -> DiscreteKalmanResult:
    """Discrete Kalman filter, MATLAB ``[M, P, Z, E] = dlqe(A, G, C, Q, R)``.

    Plant ``x[n+1] = A x[n] + B u[n] + G w[n]``, ``y[n] = C x[n] + v[n]`` with
    ``E[w w'] = Q``, ``E[v v'] = R``, ``w`` and ``v`` uncorrelated. ``P`` solves
    ``P = A P A' - A P C'(C P C' + R)^-1 C P A' + G Q G'``
    (the dual DARE ``dare(A', C', GQG', R)``). Returns
    ``M = P C' (C P C' + R)^-1`` (MATLAB's gain; listing C.2's ``T``),
    ``L = A M`` (prediction gain, thesis ``H = A T``; equal to the dual LQR
    gain transposed), ``Z = (I - M C) P``, ``poles = eig(A - L C)``.
    Raises as :func:`dvsc.lti.dare` (detectability of ``(A, C)`` is the dual
    stabilizability condition).
    """
    A, C, W, R, _ = _gqg(A, G, C, Q, R, None)
    return _dlqe(A, C, W, R, None, tol)


def lqed(
    A: Any, G: Any, C: Any, Q: Any, R: Any, ts: float, *, tol: float = 1e-10
) -> DiscreteKalmanResult:
    """Discrete Kalman filter for a continuous plant sampled every ``ts`` (MATLAB ``lqed``).

    ``Ad = e^{A ts}``, ``Qd = int_0^ts e^{A s} G Q G' e^{A' s} ds``
    (:func:`dvsc.lti.van_loan`), ``Rd = R / ts``, then :func:`dlqe` with
    ``(Ad, I, C, Qd, Rd)``. Returns the current-estimator gain ``M`` and
    ``L = Ad M`` (thesis eq. 3.22 uses ``H = Ad M``). ``A`` is continuous.
    """
    from .discretize import c2d, van_loan

    A = as_square(A, "A")
    A, C, W, R, _ = _gqg(A, G, C, Q, R, None)
    ts = as_positive(ts, "ts")
    n = A.shape[0]
    Ad, _B = c2d(A, np.zeros((n, 1)), ts)
    Qd = van_loan(A, None, W, ts)
    Rd = R / ts
    return _dlqe(Ad, C, Qd, Rd, None, tol, Ad=Ad, Qd=Qd, Rd=Rd)
