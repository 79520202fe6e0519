"""Disturbance and noise signals for the closed-loop simulations.

Every signal is a frozen dataclass with ``sample(n_steps, ts, seed=None)``
returning the sequence ``d(0), ..., d(n_steps - 1)`` (one float per sample
period) and can be added to another with ``+``.

Random numbers: :class:`WhiteNoise` and :class:`~dvsc.simulate.shaped.ShapedNoise`
seeded with an int, a ``SeedSequence``, a :class:`~dvsc.simulate.seeds.Stream`
(or ``None``: fresh entropy) draw from the counter-based Gaussian streams of
:mod:`dvsc.simulate._rng` (SplitMix64 + ziggurat), the generator the
compiled kernels use inside the closed-loop step, so a seed gives the same
sequence bit for bit in ``sample``, in :func:`~dvsc.simulate.simulate_obdvsc`
and in :func:`~dvsc.simulate.simulate_batch`. Passing a
``numpy.random.Generator`` instead draws from it (``rng.standard_normal``);
such runs are materialised, not fused into the kernels.

Thesis conditions (Table 2.2, Section 2.5.3)
--------------------------------------------
* input bias +/- 0.04 V (:data:`THESIS_BIAS`);
* periodic vibration at 120 and 240 Hz (:data:`THESIS_VIBRATION_HZ`;
  spindle 7200 RPM); the thesis gives its size only as "10 g", which is not
  a voltage at the plant input. We therefore let the caller give the
  amplitude; the default :func:`thesis_vibration` amplitude of 0.02 V per
  harmonic (half the bias) is our choice, documented here, not the thesis's;
* random disturbance: white noise through the windage shaping filter of
  eq. (2.58) (0 dB at low frequency), :class:`~dvsc.simulate.shaped.ShapedNoise`.
  The thesis does not give the noise intensity; ``ShapedNoise`` takes either
  the RMS of the resulting stationary disturbance (``rms``) or the
  two-sided power spectral density of the continuous white noise (``intensity``).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np

from .._validate import as_positive, as_scalar, as_vector
from ..errors import InputError
from .seeds import SeedLike, Stream, as_generator, check_seed, spawn_seed, stream_normals, stream_of
from .shaped import DiscreteShapingFilter, ShapedNoise, filter_noise
from .signals_base import Disturbance, SumDisturbance, effective_seeds, n_steps_of

__all__ = [
    "Disturbance",
    "Zero",
    "Bias",
    "Sinusoids",
    "WhiteNoise",
    "ShapedNoise",
    "Samples",
    "SumDisturbance",
    "THESIS_BIAS",
    "THESIS_VIBRATION_HZ",
    "thesis_vibration",
    "as_generator",
    "DiscreteShapingFilter",
    "Stream",
    "spawn_seed",
    "stream_of",
    "effective_seeds",
    "filter_noise",
    "check_seed",
    "SeedLike",
]

#: Input bias of Table 2.2 (volts).
THESIS_BIAS = 0.04
#: Vibration frequencies of Table 2.2 (Hz): spindle fundamental (7200 RPM) and its 2nd harmonic.
THESIS_VIBRATION_HZ = (120.0, 240.0)


@dataclass(frozen=True)
class Zero(Disturbance):
    """No disturbance.

    Attributes
    ----------
    random : bool
        False.

    Examples
    --------
    >>> Zero().sample(2, 0.1).tolist()
    [0.0, 0.0]
    """

    def _sample(self, n, ts, rng):
        return np.zeros(n)


@dataclass(frozen=True)
class Bias(Disturbance):
    """Constant bias ``d(k) = value`` (thesis: +/- 0.04 V at the input, :data:`THESIS_BIAS`).

    Parameters
    ----------
    value : float
    start : float
        Switch-on time (s); 0 before it.

    Raises
    ------
    InputError
        Non-real or non-finite values.

    Examples
    --------
    >>> Bias(0.04, start=0.15).sample(3, 0.1).tolist()
    [0.0, 0.0, 0.04]
    """

    value: float = THESIS_BIAS
    start: float = 0.0

    def __post_init__(self):
        object.__setattr__(self, "value", as_scalar(self.value, "Bias.value"))
        object.__setattr__(self, "start", as_scalar(self.start, "Bias.start"))

    def _sample(self, n, ts, rng):
        d = np.full(n, self.value)
        if self.start > 0:
            d[np.arange(n) * ts < self.start] = 0.0
        return d


@dataclass(frozen=True)
class Sinusoids(Disturbance):
    """Sum of sinusoids ``d(k) = sum_i a_i sin(2 pi f_i k ts + p_i)`` (vibration, RRO).

    Parameters
    ----------
    amplitudes : array_like
    frequencies : array_like
        Hz (>= 0), one per amplitude.
    phases : array_like, optional
        Radians (default 0).

    Raises
    ------
    InputError, DimensionError
        Negative frequencies, lengths that differ, non-real entries.

    Examples
    --------
    >>> Sinusoids((1.0,), (0.25,)).sample(3, 1.0).round(12).tolist()
    [0.0, 1.0, 0.0]
    """

    amplitudes: Any = (0.02, 0.02)
    frequencies: Any = THESIS_VIBRATION_HZ
    phases: Any = None

    def __post_init__(self):
        a = as_vector(self.amplitudes, "Sinusoids.amplitudes")
        f = as_vector(self.frequencies, "Sinusoids.frequencies", size=a.size)
        p = np.zeros_like(a) if self.phases is None else as_vector(self.phases, "Sinusoids.phases", size=a.size)
        if np.any(f < 0):
            raise InputError(f"Sinusoids.frequencies must be >= 0 Hz; got {f.tolist()}")
        object.__setattr__(self, "amplitudes", tuple(a.tolist()))
        object.__setattr__(self, "frequencies", tuple(f.tolist()))
        object.__setattr__(self, "phases", tuple(p.tolist()))

    @classmethod
    def harmonics(cls, fundamental: float, amplitudes: Any, phases: Any = None) -> "Sinusoids":
        """Harmonics ``1, 2, ...`` of ``fundamental`` Hz (repeatable runout at spindle harmonics).

        Examples
        --------
        >>> Sinusoids.harmonics(120.0, (1.0, 0.5)).frequencies
        (120.0, 240.0)
        """
        f0 = as_positive(fundamental, "fundamental")
        a = as_vector(amplitudes, "amplitudes")
        return cls(a, f0 * np.arange(1, a.size + 1), phases)

    def _sample(self, n, ts, rng):
        t = np.arange(n) * ts
        d = np.zeros(n)
        for a, f, p in zip(self.amplitudes, self.frequencies, self.phases):
            d += a * np.sin(2.0 * np.pi * f * t + p)
        return d


def thesis_vibration(amplitude: float = 0.02) -> Sinusoids:
    """The Table 2.2 vibration: 120 Hz + 240 Hz, each of ``amplitude`` volts.

    The thesis gives no voltage for it ("10 g"); 0.02 V per harmonic (half
    the 0.04 V bias) is our documented default.

    Parameters
    ----------
    amplitude : float

    Returns
    -------
    Sinusoids

    Raises
    ------
    InputError

    Examples
    --------
    >>> thesis_vibration().frequencies
    (120.0, 240.0)
    """
    a = as_scalar(amplitude, "amplitude")
    return Sinusoids((a, a), THESIS_VIBRATION_HZ)


@dataclass(frozen=True)
class WhiteNoise(Disturbance):
    """Discrete white Gaussian noise of standard deviation ``std`` (sensor noise, force noise).

    Parameters
    ----------
    std : float
        >= 0.
    seed : int, SeedSequence, Stream, Generator or None
        Default seed (overridden by the simulation's seed).

    Raises
    ------
    InputError

    Examples
    --------
    >>> a = WhiteNoise(0.1).sample(4, 1e-3, seed=1)
    >>> bool(np.array_equal(a, WhiteNoise(0.1, seed=1).sample(4, 1e-3)))
    True
    """

    std: float = 1.0
    seed: Any = None
    random = True
    _counter = True

    def __post_init__(self):
        s = as_scalar(self.std, "WhiteNoise.std")
        if s < 0:
            raise InputError(f"WhiteNoise.std must be >= 0; got {s}")
        object.__setattr__(self, "std", s)
        check_seed(self.seed, "WhiteNoise.seed")

    def sample(self, n_steps, ts, seed=None):
        """``n_steps`` samples; ``seed=None`` uses the signal's own seed."""
        return super().sample(n_steps, ts, self.seed if seed is None else seed)

    def _sample(self, n, ts, rng):
        if isinstance(rng, np.random.Generator):
            return self.std * rng.standard_normal(n)
        return self.std * stream_normals(rng, 0, n)


@dataclass(frozen=True)
class Samples(Disturbance):
    """A given sequence ``d(k)`` (repeated with ``periodic=True``, else zero after its end).

    Parameters
    ----------
    values : array_like
        Real, finite samples (at least one when ``periodic``).
    periodic : bool

    Raises
    ------
    InputError
        Text, complex or non-finite values; an empty periodic sequence.

    Examples
    --------
    >>> Samples([1.0, 2.0], periodic=True).sample(5, 0.1).tolist()
    [1.0, 2.0, 1.0, 2.0, 1.0]
    """

    values: Any = ()
    periodic: bool = False

    def __post_init__(self):
        object.__setattr__(self, "values", as_vector(self.values, "Samples.values"))
        if not isinstance(self.periodic, (bool, np.bool_)):
            raise InputError(f"Samples.periodic must be True or False; got {self.periodic!r}")
        if self.periodic and self.values.size == 0:
            raise InputError("Samples.values is empty: a periodic sequence needs at least one sample")

    def _sample(self, n, ts, rng):
        v = self.values
        if self.periodic:
            return v[np.arange(n) % v.size].copy()
        d = np.zeros(n)
        m = min(n, v.size)
        d[:m] = v[:m]
        return d


# names kept for callers of the previous module layout
_n_steps = n_steps_of
