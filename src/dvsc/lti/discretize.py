"""Exact zero-order-hold discretization and Van Loan integrals, checked a posteriori.

Every routine builds one block matrix and takes its exponential with
:func:`dvsc.lti.expm.expm1_bounded` (exact power-of-two balancing, ``e^M - I``
by Taylor series and squaring, an entrywise error bound, double-double
arithmetic when the bound in double is poor). The result is then checked:

* a non-finite result (overflow: ``c2d([[0, 1], [0, 0]], [[0], [1]], 1e300)``)
  raises :class:`~dvsc.errors.NumericalError`;
* an estimated norm-wise relative error above
  :data:`dvsc.lti.expm.ACCURACY` (1e-12) of ``Ad``, ``Bd`` or ``Qd`` issues an
  :class:`~dvsc.lti.AccuracyWarning` naming the estimate.

Component-wise relative error against 50-digit mpmath on the thesis models,
worst entry of ``Ad`` / ``Bd``: about 2e-16 (README "Numerical notes"). On
random strongly non-normal plants (``tests/lti/test_lti_c2d_accuracy.py``)
the double-double squaring brings most of the cases SciPy's ``expm`` gets
wrong (up to 87x off) back to 1e-16; the rest are flagged.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from .._tol import EPS
from .._validate import as_matrix, as_positive, as_scalar, as_square, as_system, check_AB, is_system
from ..errors import InputError
from ._are_checks import check_hermitian
from ._common import check_finite
from .expm import expm1_bounded, relative_bound, warn_if_inaccurate

__all__ = ["c2d", "c2d_sys", "c2d_delay", "van_loan"]

#: A delay at most this fraction of ts is treated as zero (``ts - tau`` rounds to ``ts``).
DELAY_NEGLIGIBLE = EPS

#: A noise intensity counts as positive semi-definite when its smallest eigenvalue is
#: above ``-PSD_ULPS * q * eps * ||Q||`` (the round-off of forming ``G Q G'``).
PSD_ULPS = 16.0


def _zoh(A: np.ndarray, B: np.ndarray, ts: float, what: str) -> tuple[np.ndarray, np.ndarray]:
    n, m = B.shape
    M = np.zeros((n + m, n + m))
    with np.errstate(over="ignore", invalid="ignore"):  # reported just below
        M[:n, :n] = A * ts
        M[:n, n:] = B * ts
    check_finite(f"{what}: A ts, B ts", M)
    r = expm1_bounded(M, lambda r: _zoh_bound(r, n))
    Ad = r.F[:n, :n].copy()
    Bd = r.S[:n, n:].copy()
    check_finite(f"{what} result (Ad, Bd)", Ad, Bd)
    warn_if_inaccurate(what, _zoh_bound(r, n), stacklevel=4)
    return Ad, Bd


def _zoh_bound(r, n: int) -> float:
    """The larger of the norm-wise relative error bounds of ``Ad`` and ``Bd``."""
    bd = relative_bound(r.S[:n, n:], r.E[:n, n:]) if r.S.shape[0] > n else 0.0
    return max(relative_bound(r.F[:n, :n], r.EF[:n, :n]), bd)


def c2d(A: Any, B: Any, ts: float) -> tuple[np.ndarray, np.ndarray]:
    """Exact zero-order-hold discretization (MATLAB ``[Ad, Bd] = c2d(A, B, ts)``).

    Produces eqs. (2.56)-(2.57) from the Goh plant and eq. (5.7) from listing
    C.1 (ERRATA: eq. 5.8 is printed 10x too small). ``Ad = e^{A ts}``,
    ``Bd = int_0^ts e^{A s} ds B``, from the exponential of the block matrix
    ``[[A, B], [0, 0]] ts`` after exact power-of-two balancing.

    Parameters
    ----------
    A : (n, n) array_like
        Real continuous state matrix.
    B : (n, m) array_like
        Real input matrix.
    ts : float
        Sampling time > 0 (s).

    Returns
    -------
    Ad : (n, n) ndarray
    Bd : (n, m) ndarray

    Raises
    ------
    InputError, DimensionError
        Text, complex, non-finite or misshapen arguments, ``ts <= 0``.
    NumericalError
        The result is not finite (overflow).

    Warns
    -----
    AccuracyWarning
        The estimated norm-wise relative error of ``Ad`` or ``Bd`` exceeds 1e-12.

    Examples
    --------
    >>> Ad, Bd = c2d([[0.0, 1.0], [0.0, 0.0]], [[0.0], [1.0]], 0.1)
    >>> Ad
    array([[1. , 0.1],
           [0. , 1. ]])
    >>> Bd
    array([[0.005],
           [0.1  ]])
    """
    A, B = check_AB(A, B)
    ts = as_positive(ts, "ts")
    return _zoh(A, B, ts, "c2d")


def c2d_sys(sys: Any, ts: float):
    """ZOH-discretize a continuous system (``C``, ``D`` unchanged; ``dt = ts``).

    Parameters
    ----------
    sys : control.StateSpace or control.TransferFunction
        A continuous system (``dt = 0``).
    ts : float
        Sampling time > 0 (s).

    Returns
    -------
    control.StateSpace
        The discrete system, ``dt = ts``.

    Raises
    ------
    InputError
        ``sys`` is not a continuous python-control system, or ``ts <= 0``.
    NumericalError
        The discretization overflowed.

    Examples
    --------
    >>> import control
    >>> sd = c2d_sys(control.tf([1.0], [1.0, 0.0]), 0.5)
    >>> sd.dt, float(sd.B[0, 0])
    (0.5, 0.5)
    """
    import control  # python-control costs ~1.3 s to import (docs/STATUS.md); only this function needs it

    ts = as_positive(ts, "ts")
    if not is_system(sys):
        raise InputError(f"sys must be a continuous control.StateSpace or TransferFunction; got {type(sys).__name__}")
    sd = as_system(sys, domain="continuous", name="sys")
    Ad, Bd = _zoh(sd.A, sd.B, ts, "c2d_sys")
    return control.StateSpace(Ad, Bd, sd.C, sd.D, ts)


def c2d_delay(A: Any, B: Any, ts: float, tau: float) -> tuple[np.ndarray, np.ndarray]:
    """Exact ZOH discretization with an input delay ``0 <= tau < ts``.

    The plant ``x' = A x + B u(t - tau)`` under a zero-order hold sees, in
    sample interval ``k``, ``u(k-1)`` for ``tau`` seconds and then ``u(k)``.
    With the augmented state ``z(k) = [x(k); u(k-1)]`` (``n + m`` states)::

        x(k+1) = Ad x(k) + B1 u(k-1) + B0 u(k)
        B0 = int_0^{ts - tau} e^{A s} ds B,   B1 = e^{A (ts - tau)} int_0^{tau} e^{A s} ds B

    so ``Ad_aug = [[Ad, B1], [0, 0]]`` and ``Bd_aug = [[B0], [I]]``. For
    ``tau = 0`` the extra states are decoupled (``B1 = 0``).

    Parameters
    ----------
    A : (n, n) array_like
    B : (n, m) array_like
    ts : float
        Sampling time > 0.
    tau : float
        Input delay, ``0 <= tau < ts``.

    Returns
    -------
    Ad_aug : (n + m, n + m) ndarray
    Bd_aug : (n + m, m) ndarray

    Raises
    ------
    InputError, DimensionError
        Bad arguments, ``tau`` outside ``[0, ts)``.
    NumericalError
        The discretization overflowed.

    Examples
    --------
    >>> Aa, Ba = c2d_delay([[0.0]], [[1.0]], 1.0, 0.25)
    >>> Aa
    array([[1.  , 0.25],
           [0.  , 0.  ]])
    >>> Ba
    array([[0.75],
           [1.  ]])
    """
    A, B = check_AB(A, B)
    ts = as_positive(ts, "ts")
    tau = as_scalar(tau, "tau")
    if not 0 <= tau < ts:
        raise InputError(f"tau must satisfy 0 <= tau < ts = {ts}; got tau = {tau}")
    if tau <= DELAY_NEGLIGIBLE * ts:
        tau = 0.0  # below one ulp of ts: ts - tau == ts, and B1 would be round-off (or subnormal) noise
    n, m = B.shape
    Phi1, G1 = _zoh(A, B, ts - tau, "c2d_delay")
    if tau > 0:
        Phi2, G2 = _zoh(A, B, tau, "c2d_delay")
    else:
        Phi2, G2 = np.eye(n), np.zeros((n, m))
    Aa = np.zeros((n + m, n + m))
    with np.errstate(over="ignore", invalid="ignore"):  # an overflow is reported just below
        Aa[:n, :n] = Phi1 @ Phi2
        Aa[:n, n:] = Phi1 @ G2
    Ba = np.zeros((n + m, m))
    Ba[:n] = G1
    Ba[n:] = np.eye(m)
    check_finite("c2d_delay result", Aa, Ba)
    return Aa, Ba


def _check_psd(Q: np.ndarray, name: str) -> None:
    check_hermitian(Q, name, "a noise intensity")
    e = np.linalg.eigvalsh(0.5 * (Q + Q.T))
    if e[0] < -PSD_ULPS * Q.shape[0] * EPS * max(abs(e[0]), abs(e[-1])):
        raise InputError(
            f"{name} must be positive semi-definite (a noise intensity); its smallest eigenvalue is "
            f"{e[0]:.3g} (largest {e[-1]:.3g})"
        )


def van_loan_block(A: np.ndarray, W: np.ndarray, ts: float, what: str = "van_loan") -> np.ndarray:
    """``int_0^ts e^{A s} W e^{A' s} ds`` for checked real ``A`` and symmetric ``W`` (no definiteness check)."""
    n = A.shape[0]
    M = np.zeros((2 * n, 2 * n))
    with np.errstate(over="ignore", invalid="ignore"):  # reported just below
        M[:n, :n] = -A * ts
        M[:n, n:] = W * ts
        M[n:, n:] = A.T * ts
    check_finite(f"{what}: A ts, W ts", M)
    r = expm1_bounded(M, lambda r: _van_loan_parts(r, n)[1])
    Qd, bound = _van_loan_parts(r, n)
    check_finite(f"{what} result", Qd)
    warn_if_inaccurate(what, bound, stacklevel=4)
    return 0.5 * (Qd + Qd.T)


def _van_loan_parts(r, n: int) -> tuple[np.ndarray, float]:
    """``Qd = F22' F12`` (as ``F12 + S22' F12``, no cancellation) and its relative error bound."""
    F12, S22 = r.S[:n, n:], r.S[n:, n:]
    E12, E22 = r.E[:n, n:], r.E[n:, n:]
    with np.errstate(over="ignore", invalid="ignore"):  # a non-finite Qd is reported by the caller
        Qd = F12 + S22.T @ F12
        aS, aF = np.abs(S22).T, np.abs(F12)
        EQ = E12 + E22.T @ aF + aS @ E12 + (n + 2) * EPS * (aS @ aF + np.abs(Qd))
    return Qd, relative_bound(Qd, EQ)


def van_loan(A: Any, G: Any, Q: Any, ts: float) -> np.ndarray:
    """Van Loan integral ``Qd = int_0^ts e^{A s} G Q G' e^{A' s} ds``.

    Computed from one block exponential (Van Loan 1978)::

        expm([[-A, G Q G'], [0, A']] ts) = [[., F12], [0, F22]],   Qd = F22' F12

    after exact power-of-two balancing. The result is symmetrised.

    Parameters
    ----------
    A : (n, n) array_like
        Real continuous state matrix.
    G : (n, q) array_like or None
        Noise input matrix (``None``: the identity).
    Q : (q, q) array_like
        Noise intensity: symmetric positive semi-definite.
    ts : float
        Sampling time > 0.

    Returns
    -------
    Qd : (n, n) ndarray

    Raises
    ------
    InputError, DimensionError
        Bad arguments; ``Q`` not symmetric or not positive semi-definite.
    NumericalError
        The result is not finite.

    Warns
    -----
    AccuracyWarning
        The estimated relative error of ``Qd`` exceeds 1e-12.

    Examples
    --------
    >>> van_loan([[0.0]], None, [[2.0]], 0.5)
    array([[1.]])
    """
    A = as_square(A, "A")
    n = A.shape[0]
    if G is None:
        G = np.eye(n)
    A, G = check_AB(A, G, nameB="G")
    q = G.shape[1]
    Q = as_matrix(Q, "Q", shape=(q, q))
    _check_psd(Q, "Q")
    ts = as_positive(ts, "ts")
    W = G @ (0.5 * (Q + Q.T)) @ G.T
    return van_loan_block(A, 0.5 * (W + W.T), ts)
