"""Hard-disk-drive plants of the thesis.

Two models are provided:

* :func:`goh_plant`: the voice-coil-motor (VCM) actuator of Goh et al. used in
  Example 2.1, eq. (2.51), in MATLAB ``tf2ss`` controller canonical form
  (eqs. 2.52-2.55). Its ZOH discretization at ``ts = 40e-6`` s is eqs.
  (2.56, 2.57).
* :func:`disk_drive_plant`: the symbolic 4th-order drive of Chapter 5,
  eqs. (5.1, 5.2) with Table 5.1 (as corrected in ERRATA.md), in the form of
  listing C.1 (``Acont``/``Bcont``; eqs. 5.3-5.6). Its discretization is
  eqs. (5.7, 5.8).

Both return continuous python-control ``StateSpace`` systems; the
``*_discrete`` variants return the exact zero-order-hold discretization
computed by :func:`dvsc.lti.c2d` (``dt`` set to the sampling time).

Imports of :mod:`dvsc.lti` are done inside the functions so that
``dvsc.models`` can be imported by ``dvsc.lti``'s own tests without a cycle.
"""

from __future__ import annotations

from dataclasses import asdict, dataclass, replace

import numpy as np

from ..errors import InputError
from ._common import as_poly, check_nonnegative, check_positive, statespace, zoh

__all__ = [
    "GohParameters",
    "goh_plant",
    "goh_plant_discrete",
    "DiskDriveParameters",
    "disk_drive_plant",
    "disk_drive_plant_discrete",
    "disk_drive_transfer_function",
]


# --------------------------------------------------------------------------
# Goh et al. VCM plant, eq. (2.51)
# --------------------------------------------------------------------------


@dataclass(frozen=True)
class GohParameters:
    """Transfer function of the Goh et al. VCM actuator, eq. (2.51).

    ``G(s) = (4.3817e10 s + 4.3247e15) / (s^2 (s^2 + 1.5962e3 s + 9.7631e7))``
    maps the VCM input voltage to head position in tracks (Example 2.1 uses
    the position in tracks, listing A.1 ``sp = 1``).

    Parameters
    ----------
    num, den
        Polynomial coefficients, highest power first (listing A.1
        ``mnum_goh``, ``mden_goh``). ``den[0]`` must be nonzero and the
        transfer function proper.
    ts
        Sampling time used for the discrete model (Section 2.5.1: 40e-6 s).
    tpi
        Tracks per inch (listing A.1: 17500).

    Raises
    ------
    InputError
        A non-numeric, non-finite or improper transfer function, or ``ts`` /
        ``tpi`` not positive.

    Examples
    --------
    >>> p = GohParameters()
    >>> p.den[:3], p.ts
    ((1.0, 1596.2, 97631000.0), 4e-05)
    >>> GohParameters(num=(1.0, 2.0, 3.0, 4.0, 5.0, 6.0))
    Traceback (most recent call last):
    ...
    dvsc.errors.InputError: GohParameters: the transfer function must be proper; num has degree 5 but den has degree 4
    """

    num: tuple[float, ...] = (4.3817e10, 4.3247e15)
    den: tuple[float, ...] = (1.0, 1.5962e3, 9.7631e7, 0.0, 0.0)
    ts: float = 40e-6
    tpi: float = 17500.0

    def __post_init__(self) -> None:
        o = "GohParameters"
        num = as_poly(o, "num", self.num)
        den = as_poly(o, "den", self.den)
        # strip leading zeros of num (a user may pad it)
        while len(num) > 1 and num[0] == 0.0:
            num = num[1:]
        if den[0] == 0.0:
            raise InputError(f"{o}.den must have a nonzero leading coefficient; got {list(den)}")
        if len(den) < 2:
            raise InputError(f"{o}.den must have degree >= 1; got {list(den)}")
        if len(num) > len(den):
            raise InputError(
                f"{o}: the transfer function must be proper; num has degree {len(num) - 1} "
                f"but den has degree {len(den) - 1}"
            )
        if all(v == 0.0 for v in num):
            raise InputError(f"{o}.num must not be identically zero")
        object.__setattr__(self, "num", num)
        object.__setattr__(self, "den", den)
        object.__setattr__(self, "ts", check_positive(o, "ts", self.ts))
        object.__setattr__(self, "tpi", check_positive(o, "tpi", self.tpi))

    def replace(self, **changes) -> "GohParameters":
        """A copy with some fields changed (validated again)."""
        return replace(self, **changes)

    def to_dict(self) -> dict:
        return {k: (list(v) if isinstance(v, tuple) else v) for k, v in asdict(self).items()}


def goh_plant(p: GohParameters | None = None) -> "control.StateSpace":  # noqa: F821
    """Continuous Goh VCM plant in MATLAB ``tf2ss`` form.

    Implements eq. (2.51) realised as eqs. (2.52-2.55): controller canonical
    form ``A = [-den(2:end); eye(n-1, n)]``, ``B = e1``, ``C = num`` padded on
    the left (computed by :func:`dvsc.lti.tf2ss`).

    Parameters
    ----------
    p
        :class:`GohParameters`; the thesis values by default.

    Returns
    -------
    control.StateSpace
        Continuous system (4 states, 1 input, 1 output, position in tracks).

    Raises
    ------
    InputError
        If ``p`` is not a GohParameters (or ``ts`` is not a positive number).

    Examples
    --------
    >>> sys = goh_plant()
    >>> sys.nstates, sys.isctime()
    (4, True)
    """
    return statespace(*goh_matrices(p))


def goh_matrices(p: GohParameters | None = None, *, ts: float | None = None) -> tuple[np.ndarray, ...]:
    """``(A, B, C, D)`` of :func:`goh_plant` (``ts`` given: of its ZOH discretization).

    Plain arrays, without python-control (whose import costs ~1.3 s CPU), for
    callers that only need the numbers (``dvsc models``).

    Examples
    --------
    >>> A, B, C, D = goh_matrices()
    >>> A.shape, B.shape
    ((4, 4), (4, 1))

    Parameters
    ----------
    p
        :class:`GohParameters`; the thesis values by default.
    ts
        Sampling time (s) for the ZOH discretization; continuous when None.

    Returns
    -------
    (A, B, C, D)
        float arrays (4x4, 4x1, 1x4, 1x1).

    Raises
    ------
    InputError
        If ``p`` is not a GohParameters or ``ts`` is not positive.
    """
    from ..lti import tf2ss  # dvsc.lti imports scipy.linalg (~0.4 s); models alone stay light

    p = GohParameters() if p is None else p
    if not isinstance(p, GohParameters):
        raise InputError(f"p must be a GohParameters; got {type(p).__name__}")
    A, B, C, D = tf2ss(np.array(p.num), np.array(p.den))
    A, B = zoh("goh_matrices", A, B, ts)
    return A, B, C, D


def goh_plant_discrete(p: GohParameters | None = None, *, ts: float | None = None):
    """Zero-order-hold discretization of :func:`goh_plant` (eqs. 2.56, 2.57).

    Parameters
    ----------
    p
        :class:`GohParameters`.
    ts
        Sampling time; ``p.ts`` (40e-6 s) by default.

    Returns
    -------
    control.StateSpace
        Discrete system with ``dt = ts``; C and D unchanged.

    Raises
    ------
    InputError
        If ``p`` is not a GohParameters (or ``ts`` is not a positive number).

    Examples
    --------
    >>> sys = goh_plant_discrete()
    >>> sys.dt, sys.nstates
    (4e-05, 4)
    """
    p = GohParameters() if p is None else p
    ts = p.ts if ts is None else check_positive("goh_plant_discrete", "ts", ts)
    return statespace(*goh_matrices(p, ts=ts), ts)


# --------------------------------------------------------------------------
# Symbolic 4th-order drive of Chapter 5, eqs. (5.1)-(5.6)
# --------------------------------------------------------------------------

_C_GOH = 1.0 / 9.7631e7


@dataclass(frozen=True)
class DiskDriveParameters:
    """Parameters of the symbolic 4th-order disk drive, Table 5.1 (corrected).

    The resonance model is eq. (5.1), ``R(s) = (a s^2 + b s + 1) / (c s^2 + d s + 1)``,
    and the drive, eq. (5.2) as corrected in ERRATA.md, is
    ``G(s) = Kt r / (s (J c s^3 + J d s^2 + J s + mu))`` for ``a = b = 0``
    (times ``a s^2 + b s + 1`` otherwise). Input is current (A), position is
    in inches (multiply by ``tpi`` for tracks).

    Defaults follow ERRATA.md: ``c = 1/9.7631e7`` and ``d = 1.5962e3 c``
    (listing C.1's "uncomment to match Goh" lines, = Table 5.1's 1.0243e-8 and
    1.6349e-5), ``ts = 40e-6`` s (Table 5.1's 50e-6 is a typo), ``tpi = 17500``.

    Parameters
    ----------
    J
        Actuator inertia (> 0). Table 5.1: 5e-5.
    r
        Actuator arm radius in inches (> 0). Table 5.1: 2.
    mu
        Coefficient of friction (>= 0). Table 5.1: 1e-4.
    Kt
        Torque constant (> 0). Table 5.1: 1000.
    c, d
        Resonance denominator coefficients (c > 0, d >= 0).
    a, b
        Resonance numerator coefficients (Table 5.1: 0). Nonzero values are
        an extension of the thesis: they only change the output row,
        ``C = [1, b, a, 0]`` (see :func:`disk_drive_plant`).
    ts
        Sampling time in seconds (> 0).
    tpi
        Tracks per inch (> 0).

    Raises
    ------
    InputError
        A parameter that is not a finite number of the stated sign.

    Examples
    --------
    >>> p = DiskDriveParameters()
    >>> round(p.gain / 1e15, 2)
    3.91
    >>> DiskDriveParameters(J=-1)
    Traceback (most recent call last):
    ...
    dvsc.errors.InputError: DiskDriveParameters.J must be > 0; got -1.0
    """

    J: float = 5e-5
    r: float = 2.0
    mu: float = 1e-4
    Kt: float = 1000.0
    c: float = _C_GOH
    d: float = 1.5962e3 * _C_GOH
    a: float = 0.0
    b: float = 0.0
    ts: float = 40e-6
    tpi: float = 17500.0

    def __post_init__(self) -> None:
        o = "DiskDriveParameters"
        for name in ("J", "r", "Kt", "c", "ts", "tpi"):
            object.__setattr__(self, name, check_positive(o, name, getattr(self, name)))
        for name in ("mu", "d", "a", "b"):
            object.__setattr__(self, name, check_nonnegative(o, name, getattr(self, name)))

    def replace(self, **changes) -> "DiskDriveParameters":
        """A copy with some fields changed (validated again)."""
        return replace(self, **changes)

    def to_dict(self) -> dict:
        return asdict(self)

    @property
    def gain(self) -> float:
        """``Kt r / (J c)``, the only nonzero entry of ``B_c`` (eq. 5.4, 3.91e15)."""
        return self.Kt * self.r / (self.J * self.c)


def disk_drive_plant(p: DiskDriveParameters | None = None):
    """Continuous symbolic 4th-order disk drive, listing C.1 form.

    Implements eqs. (5.2-5.6) as listing C.1::

        Acont = [0 1 0 0; 0 0 1 0; 0 0 0 1; 0 -mu/(J c) -1/c -d/c]
        Bcont = [0 0 0 Kt r/(J c)]'
        Ccont = [1 0 0 0]

    (state: position, velocity, acceleration, jerk, in inches). For nonzero
    resonance numerator coefficients ``a``, ``b`` (eq. 5.1) the output row
    becomes ``[1, b, a, 0]`` so that the transfer function is
    ``Kt r (a s^2 + b s + 1) / (s (J c s^3 + J d s^2 + J s + mu))``.

    Returns
    -------
    control.StateSpace
        Continuous system, 4 states, input current (A), output position (in).

    Parameters
    ----------
    p
        :class:`DiskDriveParameters`; the thesis values by default.

    Raises
    ------
    InputError
        If ``p`` is not a DiskDriveParameters (or ``ts`` is not a positive number).

    Examples
    --------
    >>> sys = disk_drive_plant()
    >>> sys.nstates, float(sys.B[3, 0]) > 3e15
    (4, True)
    """
    return statespace(*disk_drive_matrices(p))


def disk_drive_matrices(p: DiskDriveParameters | None = None, *, ts: float | None = None) -> tuple[np.ndarray, ...]:
    """``(A, B, C, D)`` of :func:`disk_drive_plant` (``ts`` given: of its ZOH discretization).

    Plain arrays, without python-control.

    Examples
    --------
    >>> A, B, C, D = disk_drive_matrices()
    >>> float(B[3, 0]) > 1e15
    True

    Parameters
    ----------
    p
        :class:`DiskDriveParameters`; the thesis values by default.
    ts
        Sampling time (s) for the ZOH discretization; continuous when None.

    Returns
    -------
    (A, B, C, D)
        float arrays (4x4, 4x1, 1x4, 1x1).

    Raises
    ------
    InputError
        If ``p`` is not a DiskDriveParameters or ``ts`` is not positive.
    """
    p = DiskDriveParameters() if p is None else p
    if not isinstance(p, DiskDriveParameters):
        raise InputError(f"p must be a DiskDriveParameters; got {type(p).__name__}")
    A = np.array(
        [
            [0.0, 1.0, 0.0, 0.0],
            [0.0, 0.0, 1.0, 0.0],
            [0.0, 0.0, 0.0, 1.0],
            [0.0, -p.mu / (p.J * p.c), -1.0 / p.c, -p.d / p.c],
        ]
    )
    B = np.array([[0.0], [0.0], [0.0], [p.gain]])
    C = np.array([[1.0, p.b, p.a, 0.0]])
    D = np.zeros((1, 1))
    A, B = zoh("disk_drive_matrices", A, B, ts)
    return A, B, C, D


def disk_drive_plant_discrete(p: DiskDriveParameters | None = None, *, ts: float | None = None):
    """ZOH discretization of :func:`disk_drive_plant` (eqs. 5.7-5.10).

    Note that the printed eq. (5.8) is 10x too small (ERRATA.md); this
    function returns the exact ZOH ``B``.

    Parameters
    ----------
    p
        :class:`DiskDriveParameters`; the thesis values by default.
    ts
        Sampling time; ``p.ts`` (40e-6 s) by default.

    Returns
    -------
    control.StateSpace
        Discrete system with ``dt = ts``; C and D unchanged.

    Raises
    ------
    InputError
        If ``p`` is not a DiskDriveParameters (or ``ts`` is not a positive number).

    Examples
    --------
    >>> sys = disk_drive_plant_discrete()
    >>> sys.dt, sys.nstates
    (4e-05, 4)
    """
    p = DiskDriveParameters() if p is None else p
    ts = p.ts if ts is None else check_positive("disk_drive_plant_discrete", "ts", ts)
    return statespace(*disk_drive_matrices(p, ts=ts), ts)


def disk_drive_transfer_function(p: DiskDriveParameters | None = None) -> tuple[np.ndarray, np.ndarray]:
    """``(num, den)`` of eq. (5.2) (with the eq. 5.1 numerator), highest power first.

    ``num = Kt r [a, b, 1]``, ``den = [J c, J d, J, mu, 0]``.

    Parameters
    ----------
    p
        :class:`DiskDriveParameters`; the thesis values by default.

    Returns
    -------
    (num, den)
        1-D float arrays, highest power first.

    Raises
    ------
    AttributeError
        For an object that is not a DiskDriveParameters.

    Examples
    --------
    >>> num, den = disk_drive_transfer_function()
    >>> len(num), len(den), float(den[-1])
    (3, 5, 0.0)
    """
    p = DiskDriveParameters() if p is None else p
    num = p.Kt * p.r * np.array([p.a, p.b, 1.0])
    den = np.array([p.J * p.c, p.J * p.d, p.J, p.mu, 0.0])
    return num, den
