"""LQR gains on top of the checked Riccati solvers: ``lqr``, ``dlqr`` (MATLAB semantics) and ``lqrd``.

Each takes the matrices ``(A, B, Q, R[, N])`` or, as python-control does, a
system ``(sys, Q, R[, N])`` (a ``control.StateSpace`` / ``TransferFunction``,
through the interop decorator :func:`dvsc._validate.system_args`: continuous
for ``lqr`` and ``lqrd``, discrete for ``dlqr``). ``Q`` need not be positive semi-definite:
when the stabilizing solution exists (and ``R > 0``, resp.
``R + B'XB > 0``), completing the square shows that ``u = -K x`` minimises
the cost over every input that drives the state to zero.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from .._tol import RICCATI_RESIDUAL_MAX
from .._validate import as_positive, system_args
from ..errors import InputError
from . import _are_checks as checks
from .discretize import c2d, van_loan_block
from .riccati import LQRResult, RiccatiSolution, _solve, _to_lqr

__all__ = ["lqr", "dlqr", "lqrd"]


def _need(fname: str, *args: Any) -> None:
    if any(x is None for x in args):
        raise InputError(f"{fname} needs (A, B, Q, R[, N]) or (sys, Q, R[, N])")


@system_args("A", "B", domain="continuous")
def lqr(
    A: Any,
    B: Any,
    Q: Any = None,
    R: Any = None,
    N: Any | None = None,
    *,
    tol: float = RICCATI_RESIDUAL_MAX,
    X0: Any | None = None,
) -> LQRResult:
    """Continuous LQR: minimise ``int x'Qx + u'Ru + 2 x'Nu dt`` with ``u = -K x``.

    As MATLAB's ``lqr`` (Section 3.4 / listing B.1 with ``Q = C'C``,
    ``R = rho I``, ``rho -> 0`` for recovery, Lemma 3.1), with the Riccati
    solution checked and refined (:func:`dvsc.lti.care`).

    Parameters
    ----------
    A : (n, n) array_like, or a continuous control.StateSpace / TransferFunction
        With a system, the remaining arguments are ``Q, R[, N]``.
    B : (n, m) array_like
    Q : (n, n) array_like, Hermitian
    R : (m, m) array_like, Hermitian positive definite
    N : (n, m) array_like, optional
    tol : float
        Largest accepted relative Riccati residual.
    X0 : (n, n) array_like, optional
        Warm start for Newton's method (e.g. the solution at a nearby weight).

    Returns
    -------
    LQRResult

    Raises
    ------
    InputError, DimensionError
        Bad arguments (a discrete system included).
    RiccatiError
        As :func:`dvsc.lti.care`.

    Examples
    --------
    >>> res = lqr([[0.0, 1.0], [0.0, 0.0]], [[0.0], [1.0]], np.eye(2), [[1.0]])
    >>> res.K.round(6)
    array([[1.      , 1.732051]])
    """
    _need("lqr", B, Q, R)
    return _to_lqr(_solve(A, B, Q, R, N, discrete=False, tol=tol, dual=False, X0=X0, lq=True, complex_ok=True))


@system_args("A", "B", domain="discrete")
def dlqr(
    A: Any,
    B: Any,
    Q: Any = None,
    R: Any = None,
    N: Any | None = None,
    *,
    tol: float = RICCATI_RESIDUAL_MAX,
    X0: Any | None = None,
) -> LQRResult:
    """Discrete LQR: minimise ``sum x'Qx + u'Ru + 2 x'Nu`` with ``u(k) = -K x(k)``.

    As MATLAB's ``dlqr`` (Chapter 5 uses ``Q = rho C'C``, ``R = 1``, the
    weighting of eq. (4.3)), checked and refined (:func:`dvsc.lti.dare`).
    ``R`` may be singular when ``R + B'XB`` is positive definite.

    Parameters
    ----------
    A : (n, n) array_like, or a discrete control.StateSpace / TransferFunction
        With a system, the remaining arguments are ``Q, R[, N]``.
    B : (n, m) array_like
    Q : (n, n) array_like, Hermitian
    R : (m, m) array_like, Hermitian positive semi-definite
    N : (n, m) array_like, optional
    tol : float
        Largest accepted relative Riccati residual.
    X0 : (n, n) array_like, optional
        Warm start for Newton's method.

    Returns
    -------
    LQRResult

    Raises
    ------
    InputError, DimensionError
        Bad arguments (a continuous system included).
    RiccatiError
        As :func:`dvsc.lti.dare`; also ``R + B'XB`` not positive definite.

    Examples
    --------
    >>> res = dlqr([[1.0, 0.1], [0.0, 1.0]], [[0.0], [0.1]], np.eye(2), [[1.0]])
    >>> bool(np.all(np.abs(res.poles) < 1)), res.discrete
    (True, True)
    """
    _need("dlqr", B, Q, R)
    return _to_lqr(_solve(A, B, Q, R, N, discrete=True, tol=tol, dual=False, X0=X0, lq=True, complex_ok=True))


@system_args("A", "B", domain="continuous")
def lqrd(
    A: Any,
    B: Any,
    Q: Any = None,
    R: Any = None,
    ts: Any = None,
    N: Any | None = None,
    *,
    tol: float = RICCATI_RESIDUAL_MAX,
    X0: Any | None = None,
) -> LQRResult:
    """Discrete LQR gain for a continuous cost (MATLAB ``lqrd`` semantics).

    With ``u`` held constant over each sample of length ``ts``, the continuous
    cost ``int x'Qx + u'Ru + 2x'Nu dt`` equals ``sum [x;u]' W [x;u]`` with::

        W = [[Qd, Nd], [Nd', Rd]] = int_0^ts e^{F' s} [[Q, N], [N', R]] e^{F s} ds,
        F = [[A, B], [0, 0]]

    computed by Van Loan's block exponential (:func:`dvsc.lti.van_loan`);
    then ``dlqr(Ad, Bd, Qd, Rd, Nd)`` with ``(Ad, Bd) = c2d(A, B, ts)``.

    Parameters
    ----------
    A : (n, n) array_like, or a continuous control.StateSpace
        With a system the remaining arguments are ``Q, R, ts[, N]``.
    B : (n, m) array_like
    Q, R, N : array_like
        The continuous weights (real; ``R`` positive definite).
    ts : float
        Sampling time > 0.
    tol : float
        Largest accepted relative Riccati residual.
    X0 : (n, n) array_like, optional
        Warm start for the discrete Riccati equation.

    Returns
    -------
    LQRResult
        The discrete gain, with ``Ad, Bd, Qd, Rd, Nd`` kept.

    Raises
    ------
    InputError, DimensionError
        Bad arguments (complex data included).
    RiccatiError
        As :func:`dlqr`.
    NumericalError
        The discretization overflowed.

    Examples
    --------
    >>> res = lqrd([[0.0, 1.0], [0.0, 0.0]], [[0.0], [1.0]], np.eye(2), [[1.0]], 0.01)
    >>> res.Ad.shape, bool(np.all(np.abs(res.poles) < 1))
    ((2, 2), True)
    """
    if B is None or Q is None or R is None or ts is None:
        raise InputError("lqrd needs (A, B, Q, R, ts[, N]) or (sys, Q, R, ts[, N])")
    p = checks.check_problem(A, B, Q, R, N, complex_ok=False)
    ts = as_positive(ts, "ts")
    n, m = p.B.shape
    F = np.zeros((n + m, n + m))
    F[:n, :n] = p.A
    F[:n, n:] = p.B
    W = np.block([[p.Q, p.N], [p.N.T, p.R]])
    checks.check_hermitian(p.Q, "Q")
    checks.check_hermitian(p.R, "R")
    Wd = van_loan_block(F.T, 0.5 * (W + W.T), ts, "lqrd")
    Qd, Nd, Rd = Wd[:n, :n], Wd[:n, n:], Wd[n:, n:]
    Ad, Bd = c2d(p.A, p.B, ts)
    sol: RiccatiSolution = _solve(Ad, Bd, Qd, Rd, Nd, discrete=True, tol=tol, dual=False, X0=X0, lq=True, complex_ok=False)
    return _to_lqr(sol, Ad=Ad, Bd=Bd, Qd=Qd, Rd=Rd, Nd=Nd)
