"""Prediction observers for the augmented (bias / disturbance-state) models (Sections 2.3.1-2.3.2, listing A.1).

The prediction observer (eq. 2.28) is
``xi(k+1) = (A - H C) xi(k) + B u(k) + H y(k)``. Listing A.1 designs its
gain in coordinates scaled by the expected maximum of each augmented state,
through a helper ``scale.m`` that the thesis does not print
(ERRATA.md). :func:`scale_by_max` is the equivalent used here, stated
exactly:

    x = M x_s,  M = diag(xmax)   (so each scaled state is about 1 at its expected maximum)
    A_s = M^-1 A M,  B_s = M^-1 B,  C_s = C M

and a gain ``H_s`` designed for ``(A_s, C_s)`` is ``H = M H_s`` in the
original coordinates (``A - H C = M (A_s - H_s C_s) M^-1``, same poles).
The listing's ``L = inv(M)`` is :attr:`ScaledModel.Minv`.

:func:`prediction_observer_gain` designs ``H`` by pole placement on the dual
(``(A_s', C_s')``, single output) or by ``dlqe`` (``H = A M_kalman``, the
prediction form of eq. 3.22), in the ``xmax`` coordinates when given, else in
the exact power-of-two coordinates of :func:`dvsc.lti.state_scaling`.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any, Literal

import numpy as np

from .._result import Result
from .._validate import as_matrix, as_vector, check_AB, check_AC
from ..errors import DimensionError, InputError
from ..lti import dlqe, place, state_scaling
from ._inputs import choice
from ._interop import system_args

__all__ = ["ScaledModel", "scale_by_max", "ObserverGain", "prediction_observer_gain", "unscale_gain"]


@dataclass(frozen=True, repr=False)
class ScaledModel(Result):
    """``(A_s, B_s, C_s)`` in the coordinates ``x = M x_s`` (``M = diag(xmax)``); ``Minv = M^-1``.

    Attributes
    ----------
    As, Bs, Cs : ndarray
        The scaled model.
    M, Minv : ndarray
        ``diag(xmax)`` and its inverse (listing A.1's ``L``).

    Examples
    --------
    >>> scale_by_max([[1.0]], [[1.0]], [[1.0]], [4.0]).Bs.tolist()
    [[0.25]]
    """

    As: np.ndarray
    Bs: np.ndarray
    Cs: np.ndarray
    M: np.ndarray
    Minv: np.ndarray


@system_args("A", "B", "C", domain="any")
def scale_by_max(A: Any, B: Any, C: Any, xmax: Any) -> ScaledModel:
    """State scaling by expected maxima (the listing A.1 ``scale.m`` equivalent, module docstring).

    Parameters
    ----------
    A : (n, n) array_like or control.StateSpace
        A system stands for ``A, B, C``.
    B : (n, m) array_like
    C : (p, n) array_like
    xmax : (n,) array_like
        Expected maximum of each state (> 0).

    Returns
    -------
    ScaledModel

    Raises
    ------
    InputError, DimensionError
        Bad shapes, a non-positive ``xmax``.

    Examples
    --------
    >>> sm = scale_by_max([[1.0, 2.0], [0.0, 1.0]], [[0.0], [1.0]], [[1.0, 0.0]], [2.0, 4.0])
    >>> sm.As.tolist()
    [[1.0, 4.0], [0.0, 1.0]]
    """
    A, B = check_AB(A, B)
    A, C = check_AC(A, C)
    n = A.shape[0]
    xm = as_vector(xmax, "xmax", size=n)
    if np.any(xm <= 0):
        raise InputError(f"xmax must be positive (expected state maxima); got {xm.tolist()}")
    return ScaledModel(
        As=A * (1.0 / xm)[:, None] * xm[None, :],
        Bs=B / xm[:, None],
        Cs=C * xm[None, :],
        M=np.diag(xm),
        Minv=np.diag(1.0 / xm),
    )


def unscale_gain(Hs: Any, xmax: Any) -> np.ndarray:
    """``H = diag(xmax) H_s``: a gain designed in :func:`scale_by_max` coordinates, in the original ones.

    Listing A.1 prints the bias-estimator gain ``Hs`` in scaled coordinates;
    ``unscale_gain(Hs, max)`` is the gain for the unscaled augmented model.

    Parameters
    ----------
    Hs : (n,) or (n, p) array_like
    xmax : (n,) array_like
        Expected state maxima (> 0).

    Returns
    -------
    (n, p) ndarray

    Raises
    ------
    InputError, DimensionError
        Text, complex or non-finite values, a non-positive ``xmax``, shapes that do not fit.

    Examples
    --------
    >>> unscale_gain([1.0, 2.0], [10.0, 0.5]).tolist()
    [[10.0], [1.0]]
    """
    Hs = as_vector(Hs, "Hs")[:, None] if np.ndim(Hs) == 1 else as_matrix(Hs, "Hs")
    xm = as_vector(xmax, "xmax", size=Hs.shape[0])
    if np.any(xm <= 0):
        raise InputError(f"xmax must be positive (expected state maxima); got {xm.tolist()}")
    return Hs * xm[:, None]


@dataclass(frozen=True, repr=False)
class ObserverGain(Result):
    """Prediction observer gain ``H`` (n x p) with ``poles = eig(A - H C)``.

    Attributes
    ----------
    H : (n, p) ndarray
        The gain in the original coordinates.
    Hs : (n, p) ndarray
        The gain in the design coordinates ``x = diag(scale) x_s``.
    poles : (n,) complex ndarray
    scale : (n,) ndarray
    method : str
        ``"place"`` or ``"dlqe"``.
    kalman : DiscreteKalmanResult or None
        The scaled ``dlqe`` design.

    Examples
    --------
    >>> og = prediction_observer_gain([[0.5]], [[1.0]], method="place", poles=[0.1])
    >>> round(float(og.H[0, 0]), 12), og.method
    (0.4, 'place')
    """

    H: np.ndarray
    Hs: np.ndarray
    poles: np.ndarray
    scale: np.ndarray
    method: str
    kalman: Any = None


@system_args("A", "C")
def prediction_observer_gain(
    A: Any,
    C: Any,
    *,
    method: Literal["place", "dlqe"],
    poles: Any | None = None,
    G: Any | None = None,
    Qn: Any | None = None,
    Rn: Any | None = None,
    xmax: Any | None = None,
) -> ObserverGain:
    """Gain ``H`` of the prediction observer (eq. 2.28) for an (augmented) model.

    Parameters
    ----------
    A : (n, n) array_like or control.StateSpace
        Discrete (augmented) model; a discrete system stands for ``A, C``.
    C : (p, n) array_like
    method : {"place", "dlqe"}
        ``"place"``: ``eig(A - H C) = poles`` (single output, by
        :func:`dvsc.lti.place` on ``(A_s', C_s')``). ``"dlqe"``: MATLAB
        ``dlqe(A_s, G_s, C_s, Qn, Rn)`` and ``H_s = A_s M`` (listing A.1:
        ``Hs2 = As2 * T``).
    poles : (n,) array_like, for ``"place"``
    G, Qn, Rn : array_like, for ``"dlqe"``
        Process-noise input matrix (n x q, in the *original* coordinates;
        ``G_s = diag(scale)^-1 G``), its covariance (q x q) and the
        measurement covariance (p x p). ``G`` defaults to the identity.
    xmax : (n,) array_like, optional
        Expected state maxima (listing A.1's ``max`` vectors); the design is
        done in :func:`scale_by_max` coordinates. Default: exact power-of-two
        :func:`dvsc.lti.state_scaling` of ``(A, C)``.

    Returns
    -------
    ObserverGain
        ``H`` in the original coordinates.

    Raises
    ------
    InputError, DimensionError
        Bad shapes or values, a missing argument of the method, several
        outputs with ``"place"``, an unknown method.
    PlacementError, RiccatiError
        From :func:`dvsc.lti.place` / :func:`dvsc.lti.dlqe`.

    Examples
    --------
    >>> og = prediction_observer_gain([[1.0, 0.1], [0.0, 1.0]], [[1.0, 0.0]], method="place", poles=[0.5, 0.6])
    >>> np.round(np.sort(og.poles.real), 10).tolist()
    [0.5, 0.6]
    """
    A, C = check_AC(A, C)
    choice(method, "method", ("place", "dlqe"))
    n = A.shape[0]
    sc = np.asarray(state_scaling(A, None, C), dtype=float) if xmax is None else as_vector(xmax, "xmax", size=n)
    if np.any(sc <= 0):
        raise InputError(f"xmax must be positive; got {sc.tolist()}")
    A_s = A * (1.0 / sc)[:, None] * sc[None, :]
    C_s = C * sc[None, :]
    kal = None
    if method == "place":
        if poles is None:
            raise InputError("method='place' needs poles")
        if C.shape[0] != 1:
            raise DimensionError(f"method='place' needs a single output (C with one row); got {C.shape[0]} rows")
        pr = place(A_s.T, C_s.T, poles)
        Hs = np.asarray(pr.F, dtype=float).reshape(1, -1).T
    elif method == "dlqe":
        if Qn is None or Rn is None:
            raise InputError("method='dlqe' needs Qn and Rn")
        Gm = np.eye(n) if G is None else as_matrix(G, "G", shape=(n, None))
        G_s = Gm / sc[:, None]
        kal = dlqe(A_s, G_s, C_s, Qn, Rn)
        Hs = np.asarray(kal.L, dtype=float)
    else:
        raise InputError(f"method must be 'place' or 'dlqe'; got {method!r}")
    H = Hs * sc[:, None]
    poles_out = np.linalg.eigvals(A_s - Hs @ C_s)
    return ObserverGain(H=H, Hs=Hs, poles=poles_out, scale=sc, method=method, kalman=kal)
