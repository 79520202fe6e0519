"""Windage (model-based) disturbance of Example 2.1, eq. (2.58), Table 2.1.

``H(s) = Ka (s^2 + 2 zz1 wz1 s + wz1^2) / ((s^2 + 2 zp1 wp1 s + wp1^2)(s^2 + 2 zp2 wp2 s + wp2^2))``

with ``Ka = wp1^2 wp2^2 / wz1^2`` (listing A.2; eq. 2.59 prints ``/ wz1``,
which does not give the stated 0 dB at low frequency, see ERRATA.md). It
shapes white noise into the disturbance at the plant input (Figure 2.9).
Table 2.1 is in Hz; listing A.2 multiplies by 2 pi.

Listing A.2 also applies mismatch factors (for the observer's model):
``wp1 = 2 pi f_p1 percent_f1``, ``wz1 = 2 pi f_z1 percent_f1``,
``wp2 = 2 pi f_p2 percent_f2`` and every damping ratio times ``percent_z``.
:meth:`WindageParameters.mismatched` gives listing A.2's values (0.8, 1.2,
1.2); the discretization of that model is eqs. (2.60-2.62).
"""

from __future__ import annotations

from dataclasses import asdict, dataclass, replace

import numpy as np

from ..errors import InputError
from ._common import check_nonnegative, check_positive, statespace, zoh

__all__ = [
    "WindageParameters",
    "windage_model",
    "windage_model_discrete",
    "windage_transfer_function",
]


@dataclass(frozen=True)
class WindageParameters:
    """Poles, zeros and mismatch factors of the windage model (Table 2.1, listing A.2).

    Parameters
    ----------
    f_p1, f_p2
        Pole natural frequencies in Hz (Table 2.1: 600, 1200).
    zeta_p1, zeta_p2
        Pole damping ratios (0.008, 0.006).
    f_z1
        Zero natural frequency in Hz (750).
    zeta_z1
        Zero damping ratio (0.2).
    percent_f1, percent_f2, percent_z
        Mismatch factors of listing A.2 (1 = nominal): ``percent_f1`` scales
        the first pole and the zero frequency, ``percent_f2`` the second pole
        frequency, ``percent_z`` every damping ratio.
    ts
        Sampling time for the discrete model (40e-6 s).

    Raises
    ------
    InputError
        A frequency, damping or gain that is not a finite number of the stated sign.

    Examples
    --------
    >>> WindageParameters().ts
    4e-05
    >>> m = WindageParameters.mismatched()
    >>> (m.percent_f1, m.percent_f2, m.percent_z)
    (0.8, 1.2, 1.2)
    """

    f_p1: float = 600.0
    f_p2: float = 1200.0
    zeta_p1: float = 0.008
    zeta_p2: float = 0.006
    f_z1: float = 750.0
    zeta_z1: float = 0.2
    percent_f1: float = 1.0
    percent_f2: float = 1.0
    percent_z: float = 1.0
    ts: float = 40e-6

    def __post_init__(self) -> None:
        o = "WindageParameters"
        for name in ("f_p1", "f_p2", "f_z1", "percent_f1", "percent_f2", "percent_z", "ts"):
            object.__setattr__(self, name, check_positive(o, name, getattr(self, name)))
        for name in ("zeta_p1", "zeta_p2", "zeta_z1"):
            object.__setattr__(self, name, check_nonnegative(o, name, getattr(self, name)))

    @classmethod
    def mismatched(cls, **changes) -> "WindageParameters":
        """The observer's (mismatched) model of listing A.2.

        ``percent_f1 = 0.8``, ``percent_f2 = 1.2``, ``percent_z = 1.2``; other
        fields as Table 2.1 unless given in ``changes``.
        """
        kw = dict(percent_f1=0.8, percent_f2=1.2, percent_z=1.2)
        kw.update(changes)
        return cls(**kw)

    def replace(self, **changes) -> "WindageParameters":
        """A copy with some fields changed (validated again)."""
        return replace(self, **changes)

    def to_dict(self) -> dict:
        return asdict(self)

    # effective values in rad/s, as listing A.2 computes them
    @property
    def wp1(self) -> float:
        return 2 * np.pi * self.f_p1 * self.percent_f1

    @property
    def wp2(self) -> float:
        return 2 * np.pi * self.f_p2 * self.percent_f2

    @property
    def wz1(self) -> float:
        return 2 * np.pi * self.f_z1 * self.percent_f1

    @property
    def zp1(self) -> float:
        return self.zeta_p1 * self.percent_z

    @property
    def zp2(self) -> float:
        return self.zeta_p2 * self.percent_z

    @property
    def zz1(self) -> float:
        return self.zeta_z1 * self.percent_z

    @property
    def Ka(self) -> float:
        """``wp1^2 wp2^2 / wz1^2`` (listing A.2; 0 dB at low frequency)."""
        return self.wp1**2 * self.wp2**2 / self.wz1**2


def windage_transfer_function(p: WindageParameters | None = None) -> tuple[np.ndarray, np.ndarray]:
    """``(num, den)`` of eq. (2.58), as listing A.2 builds them (rad/s).

    Parameters
    ----------
    p
        :class:`WindageParameters`; Table 2.1 by default.

    Returns
    -------
    (num, den)
        1-D float arrays, highest power first (degree 2 over degree 4).

    Raises
    ------
    InputError
        If ``p`` is not a WindageParameters.

    Examples
    --------
    >>> num, den = windage_transfer_function()
    >>> len(num), len(den)
    (3, 5)
    """
    p = WindageParameters() if p is None else p
    if not isinstance(p, WindageParameters):
        raise InputError(f"p must be a WindageParameters; got {type(p).__name__}")
    num = p.Ka * np.array([1.0, 2 * p.zz1 * p.wz1, p.wz1**2])
    den = np.convolve([1.0, 2 * p.zp1 * p.wp1, p.wp1**2], [1.0, 2 * p.zp2 * p.wp2, p.wp2**2])
    return num, den


def windage_model(p: WindageParameters | None = None):
    """Continuous windage disturbance model, eq. (2.58), ``tf2ss`` form.

    Implements listing A.2: ``[Awin, Bwin, Cwin, Dwin] = tf2ss(windage_num,
    windage_den)`` (MATLAB controller canonical form, via
    :func:`dvsc.lti.tf2ss`).

    Parameters
    ----------
    p
        :class:`WindageParameters`; Table 2.1 (nominal, the *actual*
        disturbance of Example 2.1) by default. Use
        ``WindageParameters.mismatched()`` for the observer's model.

    Returns
    -------
    control.StateSpace
        Continuous, 4 states, white-noise input, disturbance output (V).

    Raises
    ------
    InputError
        If ``p`` is not a WindageParameters.

    Examples
    --------
    >>> windage_model().nstates
    4
    """
    return statespace(*windage_matrices(p))


def windage_matrices(p: WindageParameters | None = None, *, ts: float | None = None) -> tuple[np.ndarray, ...]:
    """``(A, B, C, D)`` of :func:`windage_model` (``ts`` given: of its ZOH discretization).

    Plain arrays, without python-control.

    Examples
    --------
    >>> A, B, C, D = windage_matrices()
    >>> A.shape
    (4, 4)

    Parameters
    ----------
    p
        :class:`WindageParameters`; Table 2.1 by default.
    ts
        Sampling time (s) for the ZOH discretization; continuous when None.

    Returns
    -------
    (A, B, C, D)
        float arrays (4x4, 4x1, 1x4, 1x1).

    Raises
    ------
    InputError
        If ``p`` is not a WindageParameters or ``ts`` is not positive.
    """
    from ..lti import tf2ss  # dvsc.lti imports scipy.linalg (~0.4 s); models alone stay light

    num, den = windage_transfer_function(p)
    A, B, C, D = tf2ss(num, den)
    A, B = zoh("windage_matrices", A, B, ts)
    return A, B, C, D


def windage_model_discrete(p: WindageParameters | None = None, *, ts: float | None = None):
    """ZOH discretization of :func:`windage_model` (listing A.1 ``c2d(Awin, Bwin, ts)``).

    With ``WindageParameters.mismatched()`` this is eqs. (2.60-2.62).

    Parameters
    ----------
    p
        :class:`WindageParameters`; Table 2.1 by default.
    ts
        Sampling time; ``p.ts`` (40e-6 s) by default.

    Returns
    -------
    control.StateSpace
        Discrete system with ``dt = ts``.

    Raises
    ------
    InputError
        If ``p`` is not a WindageParameters or ``ts`` is not positive.

    Examples
    --------
    >>> windage_model_discrete(WindageParameters.mismatched()).dt
    4e-05
    """
    p = WindageParameters() if p is None else p
    ts = p.ts if ts is None else check_positive("windage_model_discrete", "ts", ts)
    return statespace(*windage_matrices(p, ts=ts), ts)
