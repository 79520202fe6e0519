"""Nearest symmetric / positive semidefinite matrix on a hyperplane ``<W, X> = c`` (the step of Section 2.4.2).

These are the general forms of the two methods of
:func:`dvsc.design.nearest_weight`, for any symmetric ``W``; the
constrained one runs the same dual Newton iteration
(:func:`dvsc.design.engine.dual_newton`, whose docstring has the theory:
monotone dual residual, uniqueness, feasibility).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .._result import Result
from .._tol import EPS, TINY
from .._validate import as_matrix, as_scalar
from ..errors import InfeasibleError, InputError
from . import _lapack, engine
from ._inputs import positive_int

__all__ = ["HyperplaneProjection", "project_psd", "nearest_symmetric_on_hyperplane", "nearest_psd_on_hyperplane"]

#: ``W`` with at most this many ``n eps ||W||`` in an eigenvalue counts as semidefinite there
_SEMIDEFINITE_ULPS = 8.0
#: eigenvalues of ``W`` below this many ulps of its norm are dropped from its factor ``U diag(s) U'``
_RANK_ULPS = 4.0


@dataclass(frozen=True, repr=False)
class HyperplaneProjection(Result):
    """Solution of ``min ||X - Xd||_F  s.t. <W, X> = c`` (and ``X >= 0`` when ``psd``).

    Attributes
    ----------
    X : (n, n) ndarray
        ``Proj(Xd - multiplier W)``.
    multiplier : float
    residual : float
        ``|<W, X> - c| / (|c| + |W|.|X|)``.
    iterations : int
        Dual Newton steps (0 for the closed form).
    psd : bool
    factor : (n, r) ndarray or None
        ``Y`` with ``X = Y Y'`` (PSD case).

    Examples
    --------
    >>> p = nearest_symmetric_on_hyperplane([[1.0, 0.0], [0.0, 1.0]], [[1.0, 0.0], [0.0, 0.0]], 3.0)
    >>> p.psd, p.iterations
    (False, 0)
    """

    X: np.ndarray
    multiplier: float
    residual: float
    iterations: int
    psd: bool
    factor: np.ndarray | None = None


def _symmetric(X: object, name: str, shape: tuple[int, int] | None = None) -> np.ndarray:
    M = as_matrix(X, name, square=shape is None, shape=shape)
    return 0.5 * (M + M.T)


def _pair(Xd: object, W: object) -> tuple[np.ndarray, np.ndarray]:
    Xd = _symmetric(Xd, "Xd")
    W = _symmetric(W, "W", Xd.shape)
    if not W.any():
        raise InputError("W must not be zero (the hyperplane <W, X> = c is then empty or everything)")
    return Xd, W


def _residual(X: np.ndarray, W: np.ndarray, c: float) -> float:
    return float(abs(np.vdot(W, X) - c) / (abs(c) + np.vdot(np.abs(W), np.abs(X)) + TINY))


def project_psd(X: object) -> np.ndarray:
    """Frobenius-nearest positive semidefinite matrix to the symmetric part of ``X``.

    Parameters
    ----------
    X : (n, n) array_like

    Returns
    -------
    (n, n) ndarray
        ``V max(D, 0) V'`` for ``sym(X) = V D V'``.

    Raises
    ------
    InputError, DimensionError
        ``X`` not a finite square matrix.

    Examples
    --------
    >>> project_psd([[1.0, 0.0], [0.0, -2.0]]).tolist()
    [[1.0, 0.0], [0.0, 0.0]]
    """
    d, V = _lapack.eigh(_symmetric(X, "X"))
    Y = V[:, d > 0] * np.sqrt(d[d > 0])
    return Y @ Y.T


def nearest_symmetric_on_hyperplane(Xd: object, W: object, c: float) -> HyperplaneProjection:
    """Closed form ``X = Xd - ((<W, Xd> - c)/||W||^2) W`` (the least-squares method).

    Parameters
    ----------
    Xd, W : (n, n) array_like
        Symmetric (their symmetric parts are used); ``W`` nonzero.
    c : float

    Returns
    -------
    HyperplaneProjection

    Raises
    ------
    InputError, DimensionError
        Bad shapes or values, ``W = 0``.

    Examples
    --------
    >>> p = nearest_symmetric_on_hyperplane([[1.0, 0.0], [0.0, 1.0]], [[1.0, 0.0], [0.0, 0.0]], 3.0)
    >>> p.X.tolist(), p.multiplier
    ([[3.0, 0.0], [0.0, 1.0]], -2.0)
    """
    Xd, W = _pair(Xd, W)
    c = as_scalar(c, "c")
    lam = (float(np.vdot(W, Xd)) - c) / float(np.vdot(W, W))
    X = Xd - lam * W
    return HyperplaneProjection(X=X, multiplier=lam, residual=_residual(X, W, c), iterations=0, psd=False)


def nearest_psd_on_hyperplane(Xd: object, W: object, c: float, *, maxiter: int = engine.MAXITER) -> HyperplaneProjection:
    """``min ||X - Xd||_F  s.t.  X >= 0,  <W, X> = c`` via its one-dimensional dual.

    ``X(lam) = Proj_PSD(Xd - lam W)`` and the root of the non-increasing
    ``r(lam) = <W, X(lam)> - c`` (:mod:`dvsc.design.engine`: monotonicity,
    uniqueness, feasibility), found by safeguarded semismooth Newton with
    bisection fallback, each step one symmetric eigendecomposition.

    Parameters
    ----------
    Xd, W : (n, n) array_like
        Symmetric (their symmetric parts are used); ``W`` nonzero.
    c : float
    maxiter : int
        Limit of dual steps (>= 1).

    Returns
    -------
    HyperplaneProjection

    Raises
    ------
    InputError, DimensionError
        Bad shapes or values, ``W = 0``, ``maxiter`` not a positive integer.
    InfeasibleError
        No PSD matrix lies on the hyperplane: ``c < 0`` and ``W >= 0``, or
        ``c > 0`` and ``W <= 0`` (to ``8 n eps ||W||``).

    Examples
    --------
    >>> p = nearest_psd_on_hyperplane([[0.0, 0.0], [0.0, 0.0]], [[1.0, 0.0], [0.0, -1.0]], 2.0)
    >>> np.round(p.X, 12).tolist(), p.psd
    ([[2.0, 0.0], [0.0, 0.0]], True)
    """
    Xd, W = _pair(Xd, W)
    c = as_scalar(c, "c")
    maxiter = positive_int(maxiter, "maxiter")
    n = Xd.shape[0]
    wn = float(np.sqrt(np.vdot(W, W)))
    ew, Vw = _lapack.eigh(W / wn)
    ftol = _SEMIDEFINITE_ULPS * n * EPS
    if (c < 0 and ew[0] >= -ftol) or (c > 0 and ew[-1] <= ftol):
        sign = "positive" if c < 0 else "negative"
        raise InfeasibleError(
            f"no positive semidefinite X satisfies <W, X> = {c:.6g}: W is {sign} semidefinite "
            f"(eigenvalues {np.array2string(ew * wn, precision=4)})"
        )
    s = max(float(np.sqrt(np.vdot(Xd, Xd))), abs(c) / wn)
    if s == 0:  # Xd = 0 and c = 0
        Z = np.zeros_like(Xd)
        return HyperplaneProjection(X=Z, multiplier=0.0, residual=0.0, iterations=0, psd=True, factor=Z[:, :0])
    keep = np.abs(ew) > _RANK_ULPS * n * EPS
    U = Vw[:, keep] * np.sqrt(np.abs(ew[keep]))
    Xh, ch = Xd / s, c / (wn * s)
    lam0 = float(np.vdot(W / wn, Xh)) - ch  # least-squares multiplier: the answer when it is PSD
    lam, basis, E, it = engine.dual_newton(Xh, U, np.sign(ew[keep]), ch, lam0, maxiter)
    Y = engine.face_factor(basis, E) * np.sqrt(s)
    X = Y @ Y.T
    X = 0.5 * (X + X.T)
    return HyperplaneProjection(
        X=X, multiplier=lam * s / wn, residual=_residual(X, W, c), iterations=it, psd=True, factor=Y,
    )
