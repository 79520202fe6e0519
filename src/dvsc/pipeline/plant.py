"""The sampled design model: a discrete ``(A, B, C, D)`` at ``ts`` and where it came from.

A plant is given continuous (a python-control system, matrices, a transfer
function, a sum of second-order modes or a named thesis model) or discrete.
A continuous plant is sampled by exact zero-order hold
(:func:`dvsc.lti.c2d`); an input delay ``tau = input_delay * ts`` (a
fraction of a sample) is included exactly by :func:`dvsc.lti.c2d_delay`,
whose design model has the extra state ``u(k-1)`` (state ``[x; u(k-1)]``,
output row ``[C, 0]``).

A sum of modes ``y/u = sum_i g_i / (s^2 + 2 zeta_i w_i s + w_i^2)``
(``w_i = 2 pi f_i``; ``f_i = 0`` is a rigid-body mode ``g_i / s^2``) is
realised block-diagonally: per mode the states are its position and
velocity contribution, ``p' = v``, ``v' = -w^2 p - 2 zeta w v + g u``, and
``y = sum_i p_i``.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from typing import Any, ClassVar

import numpy as np

from .. import models
from .._result import Result
from .._validate import SystemData, as_positive, as_scalar, as_system, reject_text
from ..errors import InputError
from ..lti import c2d, c2d_delay, tf2ss
from ..models._common import modal_blocks, mode_triple

__all__ = [
    "Mode",
    "SampledPlant",
    "modal_realization",
    "sample_plant",
    "discrete_plant",
    "plant_from_tf",
    "plant_from_modes",
    "model_plant",
    "MODELS",
]

#: Named thesis models: name -> (continuous plant builder, its parameter class, state names).
MODELS: dict[str, tuple[Any, Any, tuple[str, ...]]] = {
    "disk-drive": (models.disk_drive_matrices, models.DiskDriveParameters,
                   ("position", "velocity", "acceleration", "jerk")),
    "goh": (models.goh_matrices, models.GohParameters, ("x1", "x2", "x3", "x4")),
}


@dataclass(frozen=True)
class Mode:
    """One second-order mode ``gain / (s^2 + 2 damping w s + w^2)``, ``w = 2 pi frequency_hz``.

    Parameters
    ----------
    gain : float
    frequency_hz : float
        0 for a rigid-body mode ``gain / s^2``.
    damping : float

    Examples
    --------
    >>> Mode(4e7, 0.0, 0.0).rigid
    True
    """

    gain: float
    frequency_hz: float
    damping: float

    @property
    def rigid(self) -> bool:
        """A rigid-body mode (``frequency_hz == 0``): ``gain / s^2``."""
        return self.frequency_hz == 0


@dataclass(frozen=True, repr=False)
class SampledPlant(Result):
    """The design model: discrete ``(A, B, C, D)`` at ``ts`` plus where it came from.

    Attributes
    ----------
    A, B, C, D : ndarray
        The discrete design model (``u(k-1)`` appended when ``delay_state``).
    ts : float
        Sample time (s).
    continuous : SystemData or None
        The continuous plant it was sampled from (None for a discrete plant).
    input_delay : float
        Input delay as a fraction of a sample (``0 <= input_delay < 1``).
    delay_state : bool
        Whether the last state is the delayed input ``u(k-1)``.
    tpi : float or None
        Tracks per output unit; positions are then reported in tracks.
    output_unit, input_unit : str or None
        Units of the plant output and input (``"in"``, ``"A"``).
    state_names : tuple of str

    Examples
    --------
    >>> p = sample_plant([[0.0, 1.0], [0.0, 0.0]], [[0.0], [1.0]], [[1.0, 0.0]], ts=0.1)
    >>> p.n, p.unit, round(float(p.B[0, 0]), 6)
    (2, 'output units', 0.005)
    """

    _plot_kind: ClassVar[str] = "sampled_plant"

    A: np.ndarray
    B: np.ndarray
    C: np.ndarray
    D: np.ndarray
    ts: float
    continuous: SystemData | None = None
    input_delay: float = 0.0
    delay_state: bool = False
    tpi: float | None = None
    output_unit: str | None = None
    input_unit: str | None = None
    state_names: tuple[str, ...] = field(default=())

    @property
    def n(self) -> int:
        """Number of design states."""
        return int(self.A.shape[0])

    @property
    def position_scale(self) -> float:
        """Factor from the output unit to the reporting unit (``tpi`` for tracks, else 1)."""
        return float(self.tpi) if self.tpi else 1.0

    @property
    def unit(self) -> str:
        """The reporting unit of positions: ``"tracks"`` with ``tpi``, else the output unit."""
        return "tracks" if self.tpi else (self.output_unit or "output units")

    @property
    def Ac(self) -> np.ndarray | None:
        """Continuous ``A`` (None for a discrete plant)."""
        return None if self.continuous is None else self.continuous.A

    @property
    def Bc(self) -> np.ndarray | None:
        """Continuous ``B`` (None for a discrete plant)."""
        return None if self.continuous is None else self.continuous.B

    @property
    def Cc(self) -> np.ndarray | None:
        """Continuous ``C`` (None for a discrete plant)."""
        return None if self.continuous is None else self.continuous.C

    @property
    def system(self) -> SystemData:
        """The discrete design model as :class:`~dvsc._validate.SystemData`."""
        return SystemData(self.A, self.B, self.C, self.D, self.ts)

    def statespace(self) -> Any:
        """The discrete design model as a python-control ``StateSpace``."""
        import control  # ~1.3 s CPU to import (measured): not on the `dvsc check` path, which builds plants

        return control.StateSpace(self.A, self.B, self.C, self.D, self.ts)

    def to_statespace(self) -> Any:
        """Same as :meth:`statespace` (the name every dvsc result uses)."""
        return self.statespace()

    def to_dict(self) -> dict[str, Any]:
        d = super().to_dict()
        d.update(position_scale=self.position_scale, unit=self.unit)
        return d


def _names(n: int) -> tuple[str, ...]:
    return tuple(f"x{i + 1}" for i in range(n))


def _as_mode(m: Any, i: int) -> Mode:
    if isinstance(m, Mode):
        return m
    accepted = "a Mode, a (gain, frequency_hz, damping) triple or a mapping"
    return Mode(*mode_triple(m, f"modes[{i}]", accepted, gain_first=False))


def modal_realization(modes: Sequence[Any]) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Block-diagonal realization ``(A, B, C)`` of a sum of second-order modes (module docstring).

    Parameters
    ----------
    modes : sequence of Mode, (gain, frequency_hz, damping) or mappings

    Returns
    -------
    A : (2k, 2k) ndarray
    B : (2k, 1) ndarray
    C : (1, 2k) ndarray

    Raises
    ------
    InputError
        No mode, or a mode that is not a (gain, frequency_hz >= 0, damping >= 0) triple.

    Examples
    --------
    >>> A, B, C = modal_realization([Mode(1.0, 0.0, 0.0)])
    >>> A.tolist(), B.ravel().tolist(), C.ravel().tolist()
    ([[0.0, 1.0], [0.0, 0.0]], [0.0, 1.0], [1.0, 0.0])
    """
    ms = [_as_mode(m, i) for i, m in enumerate(modes)]
    if not ms:
        raise InputError("modes must contain at least one mode")
    return modal_blocks([(m.gain, m.frequency_hz, m.damping) for m in ms])


def _delay_fraction(input_delay: Any) -> float:
    d = as_scalar(input_delay, "input_delay")
    if not 0.0 <= d < 1.0:
        raise InputError(f"input_delay is a fraction of a sample, 0 <= input_delay < 1; got {d:g}")
    return d


def _units(tpi: Any, output_unit: str | None, input_unit: str | None) -> dict[str, Any]:
    t = None if tpi is None else as_positive(tpi, "tpi")
    for name, u in (("output_unit", output_unit), ("input_unit", input_unit)):
        if u is not None and not isinstance(u, str):
            raise InputError(f"{name} must be a string such as 'in' or 'A'; got {u!r}")
    return {"tpi": t, "output_unit": output_unit, "input_unit": input_unit}


def sample_plant(sys_or_A: Any, B: Any = None, C: Any = None, D: Any = None, *, ts: float,
                 input_delay: float = 0.0, tpi: float | None = None, output_unit: str | None = None,
                 input_unit: str | None = None, state_names: Sequence[str] | None = None) -> SampledPlant:
    """Sample a continuous plant by exact ZOH, with an exact fractional input delay.

    Parameters
    ----------
    sys_or_A : control.StateSpace, control.TransferFunction or array_like
        The continuous plant, or its ``A`` matrix.
    B, C, D : array_like, optional
        The other matrices when ``sys_or_A`` is ``A``.
    ts : float
        Sample time (s), > 0.
    input_delay : float
        Input delay as a fraction of a sample, ``0 <= input_delay < 1``;
        > 0 adds the state ``u(k-1)`` (:func:`dvsc.lti.c2d_delay`).
    tpi : float, optional
        Tracks per output unit (positions are then reported in tracks).
    output_unit, input_unit : str, optional
    state_names : sequence of str, optional
        Names of the continuous states (default ``x1, x2, ...``).

    Returns
    -------
    SampledPlant

    Raises
    ------
    InputError
        A discrete system, a bad ``ts``, ``input_delay``, ``tpi`` or unit.
    DimensionError
        Matrices whose shapes do not fit.

    Examples
    --------
    >>> import control
    >>> p = sample_plant(control.tf([1.0], [1.0, 0.0, 0.0]), ts=1e-3, input_delay=0.5)
    >>> p.n, p.delay_state, p.state_names[-1]
    (3, True, 'u(k-1)')
    """
    sysd = as_system(sys_or_A, B, C, D, name="plant", domain="continuous")
    ts = as_positive(ts, "ts")
    delay = _delay_fraction(input_delay)
    names = _names(sysd.A.shape[0]) if state_names is None else tuple(str(s) for s in state_names)
    if len(names) != sysd.A.shape[0]:
        raise InputError(f"state_names has {len(names)} names; the plant has {sysd.A.shape[0]} states")
    if delay > 0:
        Ad, Bd = c2d_delay(sysd.A, sysd.B, ts, delay * ts)
        Cd = np.hstack([sysd.C, np.zeros((sysd.C.shape[0], sysd.B.shape[1]))])
        names = (*names, "u(k-1)")
    else:
        Ad, Bd = c2d(sysd.A, sysd.B, ts)
        Cd = sysd.C.copy()
    return SampledPlant(Ad, Bd, Cd, sysd.D.copy(), ts, continuous=sysd, input_delay=delay,
                        delay_state=delay > 0, state_names=names, **_units(tpi, output_unit, input_unit))


def discrete_plant(sys_or_A: Any, B: Any = None, C: Any = None, D: Any = None, *, ts: float | None = None,
                   tpi: float | None = None, output_unit: str | None = None, input_unit: str | None = None,
                   state_names: Sequence[str] | None = None) -> SampledPlant:
    """A plant given in discrete time (matrices with ``ts``, or a discrete python-control system).

    Parameters
    ----------
    sys_or_A, B, C, D
        As :func:`sample_plant`, discrete.
    ts : float, optional
        Sample time (s); required with matrices, must agree with a system's ``dt``.
    tpi, output_unit, input_unit, state_names
        As :func:`sample_plant`.

    Returns
    -------
    SampledPlant

    Raises
    ------
    InputError
        A continuous system, no ``ts`` with matrices, or a contradicting ``ts``.

    Examples
    --------
    >>> discrete_plant([[1.0]], [[1.0]], [[1.0]], ts=0.1).continuous is None
    True
    """
    sysd = as_system(sys_or_A, B, C, D, dt=ts, name="plant", domain="discrete")
    names = _names(sysd.A.shape[0]) if state_names is None else tuple(str(s) for s in state_names)
    if len(names) != sysd.A.shape[0]:
        raise InputError(f"state_names has {len(names)} names; the plant has {sysd.A.shape[0]} states")
    return SampledPlant(sysd.A, sysd.B, sysd.C, sysd.D, float(sysd.dt), state_names=names,
                        **_units(tpi, output_unit, input_unit))


def plant_from_tf(num: Any, den: Any, *, ts: float, time: str = "continuous", **kw: Any) -> SampledPlant:
    """A SISO plant from transfer-function coefficients (highest power first), realised by :func:`dvsc.lti.tf2ss`.

    Parameters
    ----------
    num, den : array_like
        Numerator and denominator coefficients in ``s`` or ``z``.
    ts : float
        Sample time (s).
    time : {"continuous", "discrete"}
        Whether the coefficients are in ``s`` (then sampled) or in ``z``.
    **kw
        ``input_delay`` (continuous only), ``tpi``, ``output_unit``, ``input_unit``.

    Returns
    -------
    SampledPlant

    Raises
    ------
    InputError
        ``time`` not one of the two, or what :func:`sample_plant` raises.

    Examples
    --------
    >>> plant_from_tf([1.0], [1.0, 0.0, 0.0], ts=1e-3).n
    2
    """
    reject_text(num, "num", "a list of coefficients")
    reject_text(den, "den", "a list of coefficients")
    A, B, C, D = tf2ss(num, den)
    if time == "continuous":
        return sample_plant(A, B, C, D, ts=ts, **kw)
    if time == "discrete":
        if kw.pop("input_delay", 0.0):
            raise InputError("input_delay applies to a continuous plant; include the delay in a discrete tf")
        return discrete_plant(A, B, C, D, ts=ts, **kw)
    raise InputError(f"time must be 'continuous' or 'discrete'; got {time!r}")


def plant_from_modes(modes: Sequence[Any], *, ts: float, **kw: Any) -> SampledPlant:
    """A continuous sum of second-order modes (module docstring), sampled at ``ts``.

    Parameters
    ----------
    modes : sequence of Mode, (gain, frequency_hz, damping) or mappings
    ts : float
    **kw
        As :func:`sample_plant` (``input_delay``, ``tpi``, units).

    Returns
    -------
    SampledPlant
        State names ``mode0.p (f Hz)``, ``mode0.v``, ...

    Raises
    ------
    InputError
        See :func:`modal_realization` and :func:`sample_plant`.

    Examples
    --------
    >>> p = plant_from_modes([(4e7, 0, 0), (1.2e7, 3200, 0.03)], ts=40e-6, input_delay=0.4)
    >>> p.n, p.state_names[2]
    (5, 'mode1.p (3200 Hz)')
    """
    ms = [_as_mode(m, i) for i, m in enumerate(modes)]
    A, B, C = modal_realization(ms)
    names: list[str] = []
    for i, m in enumerate(ms):
        names += [f"mode{i}.p ({m.frequency_hz:g} Hz)", f"mode{i}.v"]
    return sample_plant(A, B, C, np.zeros((1, 1)), ts=ts, state_names=names, **kw)


def model_plant(name: str, parameters: Mapping[str, float] | None = None, *, ts: float, **kw: Any) -> SampledPlant:
    """A named thesis model (``"disk-drive"``: Chapter 5; ``"goh"``: Example 2.1), sampled at ``ts``.

    Parameters
    ----------
    name : {"disk-drive", "goh"}
    parameters : mapping, optional
        Fields of :class:`dvsc.models.DiskDriveParameters` / :class:`dvsc.models.GohParameters`.
    ts : float
    **kw
        As :func:`sample_plant`.

    Returns
    -------
    SampledPlant

    Raises
    ------
    InputError
        Unknown model or parameter name.

    Examples
    --------
    >>> p = model_plant("disk-drive", ts=40e-6, tpi=17500, output_unit="in")
    >>> p.n, p.unit, p.state_names[0]
    (4, 'tracks', 'position')
    """
    if name not in MODELS:
        raise InputError(f"model must be one of {', '.join(sorted(MODELS))}; got {name!r}")
    build, cls, names = MODELS[name]
    try:
        prm = cls(**dict(parameters or {}))
    except TypeError as exc:
        raise InputError(f"parameters of model {name!r}: {exc}") from None
    return sample_plant(*build(prm), ts=ts, state_names=names, **kw)
