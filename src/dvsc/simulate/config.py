"""Options of a simulation, grouped: how the loop is wired, what disturbs it, what is kept.

:func:`~dvsc.simulate.simulate_obdvsc`, :func:`~dvsc.simulate.simulate_loop`
and :func:`~dvsc.simulate.simulate_batch` take these three frozen objects
(``structure=``, ``disturbances=``, ``recording=``); their older keyword
arguments (``setpoint=``, ``disturbance=``, ``record=``, ...) are shorthands
for the same fields.
"""

from __future__ import annotations

import os
from dataclasses import dataclass
from typing import Any, Literal

import numpy as np

from .._validate import as_positive, as_scalar, positive_int
from ..errors import InputError
from .loop import LtiBlock
from .seeds import check_seed
from .trajectory import ReferenceModel

__all__ = ["LoopStructure", "Disturbances", "Recording", "DEFAULT_FLUSH", "SERIES", "memory_limit"]

#: States with ``|x| < DEFAULT_FLUSH`` are set to zero after each step (see :mod:`dvsc.simulate.closed_loop`).
DEFAULT_FLUSH = 1e-280

#: Every series a run can record (the linear controller has no ``d_hat``, ``s_hat``, ``s``).
SERIES = ("y", "y_meas", "u", "u_c", "d", "d_hat", "s_hat", "s", "pes", "pes_true")

#: Environment variable overriding :func:`memory_limit` (bytes, or a fraction of RAM when below 1).
MEMORY_ENV = "DVSC_SIM_MEMORY_LIMIT"
#: Default limit on the arrays one simulation call may allocate: half the machine's RAM.
MEMORY_FRACTION = 0.5


def _rate(v: Any, name: str) -> int:
    return positive_int(v, name)


def _block(b: Any, name: str) -> LtiBlock | None:
    if b is None or isinstance(b, LtiBlock):
        return b
    return LtiBlock(b, name=name)


@dataclass(frozen=True, eq=False)
class LoopStructure:
    """How the loop is wired (Figure 2.8 and its extensions).

    Parameters
    ----------
    kind : {"tracking", "error"}
        ``"tracking"`` (Figure 2.8: ``x_d`` from the reference model, the
        observer sees the measured output) or ``"error"`` (Figures 4.3 / 5.6:
        unity feedback, ``x_d = 0``, the observer sees ``y_meas - r``).
        A linear controller always acts on ``e = r - y_meas``.
    feedforward : bool
        Apply ``u = u_c - d_hat`` (True) or ``u = u_c``.
    reference : ReferenceModel, optional
        Generates ``x_d`` from the set point (listings A.1 / C.2).
    setpoint : float or array_like
        ``r(k)``: a scalar or ``n_steps`` values (batch: also one per trajectory).
    x_d : array_like, optional
        Explicit desired states, ``n_steps + 1`` rows (overrides ``reference``).
    x0, xi0, xd0 : array_like, optional
        Initial plant, controller (observer, or linear-controller) and
        reference-model states (default zeros).
    actuator_block : LtiBlock, optional
        Fixed block in series with the controller output (e.g. a notch): the
        plant input is ``u = block(u_law)``.
    sensor_block : LtiBlock, optional
        Fixed block in series with the measured output: the controller sees
        ``block(y + o + v)``.
    observer_input : {"applied", "law"}
        Which input the observer is fed: the applied plant input ``u``
        (after ``actuator_block``; default) or the law's output.
    flush : float
        States with ``|x| < flush`` are set to 0 after each step (0: off).

    Raises
    ------
    InputError
        Unknown ``kind`` / ``observer_input``, a negative ``flush``.

    Examples
    --------
    >>> LoopStructure(kind="error", setpoint=1.0).kind
    'error'
    """

    kind: Literal["tracking", "error"] = "tracking"
    feedforward: bool = True
    reference: ReferenceModel | None = None
    setpoint: Any = 0.0
    x_d: Any = None
    x0: Any = None
    xi0: Any = None
    xd0: Any = None
    actuator_block: Any = None
    sensor_block: Any = None
    observer_input: Literal["applied", "law"] = "applied"
    flush: float = DEFAULT_FLUSH

    def __post_init__(self):
        if self.kind not in ("tracking", "error"):
            raise InputError(f"loop must be 'tracking' or 'error'; got {self.kind!r}")
        if self.observer_input not in ("applied", "law"):
            raise InputError(f"observer_input must be 'applied' or 'law'; got {self.observer_input!r}")
        if not isinstance(self.feedforward, (bool, np.bool_)):
            raise InputError(f"feedforward must be True or False; got {self.feedforward!r}")
        if self.reference is not None and not isinstance(self.reference, ReferenceModel):
            raise InputError(f"reference must be a ReferenceModel (dvsc.simulate.reference_model); "
                             f"got {type(self.reference).__name__}")
        flush = as_scalar(self.flush, "flush")
        if flush < 0:
            raise InputError(f"flush must be >= 0; got {flush}")
        object.__setattr__(self, "flush", flush)
        object.__setattr__(self, "feedforward", bool(self.feedforward))
        object.__setattr__(self, "actuator_block", _block(self.actuator_block, "actuator_block"))
        object.__setattr__(self, "sensor_block", _block(self.sensor_block, "sensor_block"))


@dataclass(frozen=True, eq=False)
class Disturbances:
    """What disturbs the loop; see the sign conventions in :mod:`dvsc.simulate.closed_loop`.

    Each signal is a :class:`~dvsc.simulate.Disturbance` (``Bias``,
    ``Sinusoids``, ``WhiteNoise``, ``ShapedNoise``, ``Samples``, sums), an
    array of samples, or ``None``.

    Parameters
    ----------
    input : Disturbance or array_like, optional
        Added to the plant input, ``x(k+1) = A x + B (u + d)`` (force noise,
        bias). With ``input_rate = N > 1`` it has ``N`` samples per controller
        period, each held over its sub-period (the plant must be a
        :meth:`~dvsc.simulate.Plant.multirate` plant of the same rate):
        ``n_steps * N`` values or a Disturbance sampled at ``ts / N``.
    output : Disturbance or array_like, optional
        Added to the plant output before it is measured (RRO, NRRO).
        With ``output_rate = N`` it is given at ``N`` times the controller
        rate and sampled at the controller instants (every N-th value).
    sensor : Disturbance or array_like, optional
        Sensor noise, added to the measured output.
    input_rate, output_rate : int
        Samples per controller period of ``input`` / ``output``.
    seed : int, SeedSequence, Stream, Generator or None
        Seeds the random signals: children 0, 1, 2 of ``seed`` go to the
        input, sensor and output signals (see :func:`dvsc.simulate.signals.spawn_seed`);
        ``None`` leaves each signal's own seed.

    Raises
    ------
    InputError
        Rates that are not positive ints, a negative int seed.

    Examples
    --------
    >>> from dvsc.simulate import Bias, WhiteNoise
    >>> Disturbances(input=Bias(0.04), sensor=WhiteNoise(1e-3), seed=1).input_rate
    1
    """

    input: Any = None
    output: Any = None
    sensor: Any = None
    input_rate: int = 1
    output_rate: int = 1
    seed: Any = None

    def __post_init__(self):
        object.__setattr__(self, "input_rate", _rate(self.input_rate, "input_rate"))
        object.__setattr__(self, "output_rate", _rate(self.output_rate, "output_rate"))
        check_seed(self.seed, "seed")


@dataclass(frozen=True)
class Recording:
    """What a run keeps.

    Parameters
    ----------
    series : "all" or tuple of str
        Names from :data:`SERIES` to record (the others are ``None`` in the
        result). Choosing another selection does not compile another kernel.
    states : bool
        Keep the states of every step (single runs: ``x``, ``xi``, ``x_d``;
        batches: ``x`` and ``xi``); otherwise only the final ones.
    metric_start : float
        Batches: the in-kernel summary metrics use steps with ``t >= metric_start`` (s).

    Raises
    ------
    InputError
        Unknown series names, a negative ``metric_start``.

    Examples
    --------
    >>> Recording(series=("y", "u"), states=False).series
    ('y', 'u')
    """

    series: Any = "all"
    states: bool = True
    metric_start: float = 0.0

    def __post_init__(self):
        if isinstance(self.series, str):
            if self.series != "all":
                raise InputError(f"record must be 'all' or names from {SERIES}; got {self.series!r}")
            names = SERIES
        else:
            names = tuple(self.series)
            bad = [k for k in names if not isinstance(k, str) or k not in SERIES]
            if bad:
                raise InputError(f"record must be 'all' or names from {SERIES}; got {bad}")
        object.__setattr__(self, "series", names if self.series != "all" else "all")
        if not isinstance(self.states, (bool, np.bool_)):
            raise InputError(f"record_states must be True or False; got {self.states!r}")
        object.__setattr__(self, "states", bool(self.states))
        ms = as_scalar(self.metric_start, "metric_start")
        if ms < 0:
            raise InputError(f"metric_start must be >= 0; got {ms}")
        object.__setattr__(self, "metric_start", ms)

    @property
    def names(self) -> tuple[str, ...]:
        """The recorded series' names (``"all"`` expanded)."""
        return SERIES if self.series == "all" else tuple(self.series)


_RAM: list[int] = []


def _total_ram() -> int:
    if not _RAM:
        try:
            _RAM.append(int(os.sysconf("SC_PAGE_SIZE")) * int(os.sysconf("SC_PHYS_PAGES")))
        except (AttributeError, ValueError, OSError):  # pragma: no cover - non-POSIX
            _RAM.append(8 << 30)
    return _RAM[0]


def memory_limit(limit: Any = None) -> int:
    """Largest number of bytes one simulation call may allocate for its arrays.

    Parameters
    ----------
    limit : float, optional
        Bytes (>= 1), or a fraction of the machine's RAM (< 1). Default: the
        environment variable ``DVSC_SIM_MEMORY_LIMIT`` (same meaning) if set,
        else half of the RAM.

    Returns
    -------
    int

    Raises
    ------
    InputError
        A non-positive or non-numeric limit (also from the environment variable).

    Examples
    --------
    >>> memory_limit(2e9)
    2000000000
    """
    if limit is None:
        env = os.environ.get(MEMORY_ENV)
        if env is None:
            return int(MEMORY_FRACTION * _total_ram())
        try:
            limit = float(env)
        except ValueError:
            raise InputError(f"{MEMORY_ENV} must be a number of bytes or a fraction of RAM; got {env!r}") from None
    v = as_positive(limit, "memory_limit")
    return int(v * _total_ram()) if v < 1 else int(v)
