"""Desired-state (x_d) generator of listings A.1 and C.2.

The listings shape a seek with the continuous polynomial::

    zeta = 0.96, wn = 4000 / (zeta m), tau1 = tau2 = 1 / (10 wn zeta)
    den  = conv([1, 2 zeta wn, wn^2], [tau1 tau2, tau1 + tau2, 1])

(``m = 0.2`` in listing A.1, ``m = 0.4`` in listing C.1), place the discrete
reference-model poles at ``exp(roots(den) ts)`` with ``Fd = acker(A, B, .)``,
and normalise the DC gain with ``pref = C (I - A + B Fd)^-1 B``. The desired
states then follow::

    x_d(k+1) = (A - B Fd) x_d(k) + B r(k) / pref

so that ``C x_d -> r`` for a constant set point ``r``. ``dx_d(k) = x_d(k+1) -
x_d(k)`` (eq. 2.35) feeds the DVSC law (eq. 2.33).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np

from .._validate import as_positive, as_vector, check_AB, check_AC, positive_int
from ..errors import DesignError, InputError
from ..lti import place

__all__ = ["ReferenceModel", "reference_model", "listing_trajectory_den", "TrajectoryGenerator"]


def listing_trajectory_den(m: float = 0.4) -> np.ndarray:
    """The seek-shaping polynomial of listings A.1 (``m = 0.2``) and C.2 (``m = 0.4``).

    Parameters
    ----------
    m : float
        The listings' speed factor (> 0).

    Returns
    -------
    ndarray
        Coefficients of ``den`` (degree 4), highest power first.

    Raises
    ------
    InputError
        ``m <= 0`` or not a number.

    Examples
    --------
    >>> listing_trajectory_den(0.4).size
    5
    """
    m = as_positive(m, "m")
    zeta = 0.96
    wn = 4000.0 / (zeta * m)
    tau1 = tau2 = 1.0 / (10.0 * wn * zeta)
    return np.convolve([1.0, 2.0 * zeta * wn, wn**2], [tau1 * tau2, tau1 + tau2, 1.0])


@dataclass(frozen=True)
class ReferenceModel:
    """``x_d(k+1) = A_ref x_d(k) + B_ref r(k)``, ``A_ref = A - B F_d``, ``B_ref = B / p_ref``.

    Built by :func:`reference_model`.

    Attributes
    ----------
    F_d : ndarray (1, n)
        Reference-model feedback (``u = -F_d x``).
    p_ref : float
        DC-gain normalisation ``C (I - A + B F_d)^-1 B``.
    A_ref, B_ref : ndarray
    poles, achieved_poles : ndarray
        Requested and placed poles.
    C : ndarray

    Examples
    --------
    >>> ref = reference_model([[1.0, 0.01], [0.0, 1.0]], [[5e-5], [0.01]], [[1.0, 0.0]], [1.0, 60.0, 900.0], 0.01)
    >>> round(float(ref.generate(2.0, 400)[-1, 0]), 6)
    2.0
    """

    F_d: np.ndarray
    p_ref: float
    A_ref: np.ndarray
    B_ref: np.ndarray
    poles: np.ndarray
    achieved_poles: np.ndarray
    C: np.ndarray

    def generate(self, r: Any, n_steps: int, xd0: Any = None) -> np.ndarray:
        """Desired states ``x_d(0..n_steps)`` (``n_steps + 1`` rows) for set points ``r``.

        ``r`` is a scalar (constant set point) or a sequence of ``n_steps``
        values ``r(0..n_steps-1)``. ``xd0`` defaults to zeros.

        Raises
        ------
        InputError
            ``r`` of the wrong length, non-numeric values.
        """
        return _generate(self.A_ref, self.B_ref, r, n_steps, xd0)

    def to_dict(self) -> dict:
        """JSON-ready fields (complex poles as ``[re, im]``)."""

        def c(v):
            v = np.asarray(v)
            if np.iscomplexobj(v):
                return [[float(z.real), float(z.imag)] for z in v.ravel()]
            return v.tolist()

        return {"F_d": c(self.F_d), "p_ref": self.p_ref, "A_ref": c(self.A_ref), "B_ref": c(self.B_ref),
                "poles": c(self.poles), "achieved_poles": c(self.achieved_poles), "C": c(self.C)}


def _generate(A_ref, B_ref, r, n_steps, xd0):
    n = A_ref.shape[0]
    n_steps = positive_int(n_steps, "n_steps", minimum=0)
    r = np.asarray(r)
    if r.ndim == 0:
        r = as_vector(r, "r")[0]
    r = np.asarray(r, float)
    if r.ndim == 0:
        r = np.full(n_steps, float(r))
    else:
        r = as_vector(r, "r")
        if r.size != n_steps:
            raise InputError(f"r must be a scalar or have n_steps = {n_steps} entries; got {r.size}")
    xd = np.zeros((n_steps + 1, n))
    xd[0] = 0.0 if xd0 is None else as_vector(xd0, "xd0", size=n)
    for k in range(n_steps):
        xd[k + 1] = A_ref @ xd[k] + B_ref * r[k]
    return xd


def reference_model(A: Any, B: Any, C: Any, den: Any, ts: float) -> ReferenceModel:
    """Reference model of listings A.1/C.2: ``F_d`` placing ``exp(roots(den) ts)``, and ``p_ref``.

    Parameters
    ----------
    A, B, C
        Discrete design model (n x n, n x 1, 1 x n).
    den
        Continuous shaping polynomial (degree n), e.g. :func:`listing_trajectory_den`.
    ts
        Sampling time (s).

    Returns
    -------
    ReferenceModel
        ``F_d`` (1 x n, ``u = -F_d x``), ``p_ref = C (I - A + B F_d)^-1 B``.

    Raises
    ------
    PlacementError
        If the poles cannot be placed accurately (from :func:`dvsc.lti.place`).
    DesignError
        If ``p_ref`` is zero (the reference model has a zero at z = 1).

    Examples
    --------
    >>> ref = reference_model([[1.0, 0.01], [0.0, 1.0]], [[5e-5], [0.01]], [[1.0, 0.0]], [1.0, 60.0, 900.0], 0.01)
    >>> ref.F_d.shape
    (1, 2)
    """
    A, B = check_AB(A, B)
    A, C = check_AC(A, C)
    ts = as_positive(ts, "ts")
    n = A.shape[0]
    if B.shape[1] != 1 or C.shape[0] != 1:
        raise InputError(f"reference_model needs a single-input single-output model; got B {B.shape}, C {C.shape}")
    den = as_vector(den, "den")
    if den.size != n + 1:
        raise InputError(f"den must have degree n = {n} ({n + 1} coefficients); got {den.size}")
    poles = np.exp(np.roots(den) * ts)
    res = place(A, B, poles)
    F_d = np.asarray(res.F, float).reshape(1, n)
    A_ref = A - B @ F_d
    p_ref = float((C @ np.linalg.solve(np.eye(n) - A_ref, B))[0, 0])
    if p_ref == 0 or not np.isfinite(p_ref):
        raise DesignError(f"p_ref = C (I - A + B F_d)^-1 B is {p_ref}; the reference model cannot track a set point")
    return ReferenceModel(F_d, p_ref, A_ref, B[:, 0] / p_ref, poles, np.asarray(res.achieved), C.copy())


class TrajectoryGenerator:
    """Convenience wrapper: ``TrajectoryGenerator(A, B, C, ts, den=None)`` with the listing C.2 shaping.

    Parameters
    ----------
    A, B, C : array_like
        Discrete design model.
    ts : float
    den : array_like, optional
        Shaping polynomial (default :func:`listing_trajectory_den` of ``m``).
    m : float

    Raises
    ------
    PlacementError, DesignError, InputError
        As :func:`reference_model`.

    Examples
    --------
    >>> g = TrajectoryGenerator([[1.0, 0.01], [0.0, 1.0]], [[5e-5], [0.01]], [[1.0, 0.0]], 0.01,
    ...                         den=[1.0, 60.0, 900.0])
    >>> g.generate(1.0, 3).shape
    (4, 2)
    """

    def __init__(self, A: Any, B: Any, C: Any, ts: float, den: Any = None, *, m: float = 0.4):
        self.model = reference_model(A, B, C, listing_trajectory_den(m) if den is None else den, ts)

    @property
    def F_d(self) -> np.ndarray:
        """``F_d`` of the reference model."""
        return self.model.F_d

    @property
    def p_ref(self) -> float:
        """``p_ref`` of the reference model."""
        return self.model.p_ref

    def generate(self, r: Any, n_steps: int, xd0: Any = None) -> np.ndarray:
        """:meth:`ReferenceModel.generate`."""
        return self.model.generate(r, n_steps, xd0)
