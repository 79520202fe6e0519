"""Disturbance and noise signals for the closed-loop simulations.

Every signal is a frozen dataclass with ``sample(n_steps, ts, seed=None)``
returning the sequence ``d(0), ..., d(n_steps - 1)`` (one float per sample
period) and can be added to another with ``+``.

Random numbers: :class:`WhiteNoise` and :class:`ShapedNoise` seeded with an
int, a ``SeedSequence``, a :class:`Stream` (or ``None``: fresh entropy) draw
from the counter-based Gaussian streams of :mod:`dvsc.simulate._rng`
(SplitMix64 + ziggurat), the generator the compiled kernels use inside the
closed-loop step, so a seed gives the same sequence bit for bit in
``sample``, in :func:`~dvsc.simulate.simulate_obdvsc` and in
:func:`~dvsc.simulate.simulate_batch`. Passing a ``numpy.random.Generator``
instead draws from it (``rng.standard_normal``) as before; such runs are
materialised, not fused into the kernels. Other random signals draw from a
``numpy.random.Generator`` (PCG64) seeded from the same seed.

Thesis conditions (Table 2.2, Section 2.5.3)
--------------------------------------------
* input bias +/- 0.04 V (:data:`THESIS_BIAS`);
* periodic vibration at 120 and 240 Hz (:data:`THESIS_VIBRATION_HZ`;
  spindle 7200 RPM); the thesis gives its size only as "10 g", which is not
  a voltage at the plant input. We therefore let the caller give the
  amplitude; the default :func:`thesis_vibration` amplitude of 0.02 V per
  harmonic (half the bias) is our choice, documented here, not the thesis's;
* random disturbance: white noise through the windage shaping filter of
  eq. (2.58) (0 dB at low frequency). The thesis does not give the noise
  intensity; :class:`ShapedNoise` takes either the RMS of the resulting
  stationary disturbance (``rms``) or the two-sided power spectral density
  of the continuous white noise (``intensity``).

Discretizing the shaping filter
-------------------------------
A continuous filter ``x' = Af x + Bf w``, ``d = Cf x + Df w`` driven by
continuous white noise of intensity ``q`` (``E w(t) w(s) = q delta(t-s)``)
is sampled exactly by (``method="exact"``)::

    x(k+1) = e^{Af ts} x(k) + v(k),   v(k) ~ N(0, Qd),
    Qd = int_0^ts e^{Af s} Bf q Bf' e^{Af' s} ds       (Van Loan)

which needs ``n_f`` normal draws per step (``Qd`` has full rank). The
thesis's Simulink picture (Figure 2.9: a random number block, held over the
sample period, into the filter) is ``method="zoh"``: the ZOH-discretized
filter ``(Ad, Bd) = c2d(Af, Bf, ts)`` driven by a held white sequence of
variance ``q / ts`` (so that the low-frequency PSD equals ``q``); one draw
per step. Both use the exact power-of-two-scaled exponentials of
:mod:`dvsc.lti` (the windage model spans 30 orders of magnitude). When
``rms`` is given the intensity is set so that the stationary discrete
sequence has exactly that RMS (discrete Lyapunov equation, solved in scaled
coordinates). The filter starts from its stationary distribution
(``start="stationary"``, default) or from rest (``start="zero"``).
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any, Literal, Sequence

import numpy as np

from .._validate import as_matrix, as_positive, as_scalar, as_statespace_arrays, as_vector
from ..errors import InputError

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
]

#: Input bias of Table 2.2 (volts).
THESIS_BIAS = 0.04
#: Vibration frequencies of Table 2.2 (Hz): spindle fundamental (7200 RPM) and its 2nd harmonic.
THESIS_VIBRATION_HZ = (120.0, 240.0)

SeedLike = Any  # int | numpy.random.SeedSequence | numpy.random.Generator | None


def as_generator(seed: SeedLike) -> np.random.Generator:
    """A ``numpy.random.Generator`` from an int, SeedSequence, Generator or ``None`` (fresh entropy)."""
    if isinstance(seed, np.random.Generator):
        return seed
    if isinstance(seed, bool):
        raise InputError(f"seed must be an int, SeedSequence, Generator or None; got bool {seed!r}")
    if seed is None or isinstance(seed, (int, np.integer, np.random.SeedSequence)):
        return np.random.Generator(np.random.PCG64(seed))
    raise InputError(f"seed must be an int, SeedSequence, Generator or None; got {type(seed).__name__} {seed!r}")


@dataclass(frozen=True)
class Stream:
    """Seed of trajectory ``index`` of a batch seeded with ``seed``.

    ``simulate_batch(..., seeds=s)`` runs trajectory ``i`` with the random
    numbers of ``simulate_obdvsc(..., seed=Stream(s, i))``; ``Stream(s, 0)``
    is the same as ``s``.
    """

    seed: Any = None
    index: int = 0

    def __post_init__(self):
        if isinstance(self.index, bool) or not isinstance(self.index, (int, np.integer)) or self.index < 0:
            raise InputError(f"Stream.index must be an int >= 0; got {self.index!r}")
        if not (isinstance(self.seed, (int, np.integer, np.random.SeedSequence)) and not isinstance(self.seed, bool)):
            raise InputError(f"Stream.seed must be an int or SeedSequence; got {type(self.seed).__name__}")
        object.__setattr__(self, "index", int(self.index))

    @property
    def seed_sequence(self) -> np.random.SeedSequence:
        s = self.seed
        return s if isinstance(s, np.random.SeedSequence) else np.random.SeedSequence(int(s))


def _child_ss(ss: np.random.SeedSequence, j: int) -> np.random.SeedSequence:
    """Child ``j`` of ``ss``, as ``ss.spawn(j + 1)[j]`` on a fresh ``ss`` (without mutating ``ss``)."""
    return np.random.SeedSequence(ss.entropy, spawn_key=tuple(ss.spawn_key) + (j + ss.n_children_spawned,),
                                  pool_size=ss.pool_size)


def spawn_seed(seed: SeedLike, n: int) -> list:
    """``n`` child seeds of ``seed`` (None -> Nones; a Generator is shared; a Stream keeps its index)."""
    if seed is None:
        return [None] * n
    if isinstance(seed, np.random.Generator):
        return [seed] * n
    if isinstance(seed, Stream):
        ss = seed.seed_sequence
        return [Stream(_child_ss(ss, j), seed.index) for j in range(n)]
    if isinstance(seed, bool):
        raise InputError(f"seed must be an int, SeedSequence, Stream, Generator or None; got bool {seed!r}")
    if isinstance(seed, (int, np.integer)):
        ss = np.random.SeedSequence(int(seed))
    elif isinstance(seed, np.random.SeedSequence):
        ss = seed
    else:
        raise InputError(f"seed must be an int, SeedSequence, Stream, Generator or None; got {type(seed).__name__} {seed!r}")
    return [_child_ss(ss, j) for j in range(n)]


def stream_of(seed: SeedLike) -> tuple[np.random.SeedSequence, int] | None:
    """``(SeedSequence, index)`` of a counter stream, or ``None`` for a numpy Generator."""
    if isinstance(seed, np.random.Generator):
        return None
    if isinstance(seed, Stream):
        return seed.seed_sequence, seed.index
    if seed is None:
        return np.random.SeedSequence(), 0
    if isinstance(seed, bool):
        raise InputError(f"seed must be an int, SeedSequence, Stream, Generator or None; got bool {seed!r}")
    if isinstance(seed, (int, np.integer)):
        return np.random.SeedSequence(int(seed)), 0
    if isinstance(seed, np.random.SeedSequence):
        return seed, 0
    raise InputError(f"seed must be an int, SeedSequence, Stream, Generator or None; got {type(seed).__name__} {seed!r}")


def _rng_from(seed: SeedLike) -> np.random.Generator:
    """numpy Generator for the non-counter random signals (a Stream index > 0 adds a spawn level)."""
    if isinstance(seed, Stream):
        ss = seed.seed_sequence
        if seed.index:
            ss = np.random.SeedSequence(ss.entropy, spawn_key=tuple(ss.spawn_key) + (seed.index,), pool_size=ss.pool_size)
        return np.random.Generator(np.random.PCG64(ss))
    return as_generator(seed)


def _stream_normals(src: tuple, c0: int, count: int) -> np.ndarray:
    """``count`` normals from draw ``c0`` of the counter stream ``src = (ss, index)`` (numpy reference)."""
    from ._rng import normals, stream_keys

    base, gamma = stream_keys(src[0], src[1])
    return normals(base, gamma, np.arange(c0, c0 + count, dtype=np.uint64))


def _n_steps(n_steps: Any) -> int:
    if isinstance(n_steps, bool) or not isinstance(n_steps, (int, np.integer)) or n_steps < 0:
        raise InputError(f"n_steps must be a non-negative int; got {n_steps!r}")
    return int(n_steps)


class Disturbance:
    """Base class: a scalar signal sampled once per period. Add signals with ``+``."""

    #: True when ``sample`` draws random numbers.
    random: bool = False
    #: True when the signal draws from the counter streams (and can be fused into the kernels).
    _counter: bool = False

    def sample(self, n_steps: int, ts: float, seed: SeedLike = None) -> np.ndarray:
        """Return ``d(k)`` for ``k = 0 .. n_steps - 1`` (1-D float array)."""
        n = _n_steps(n_steps)
        ts = as_positive(ts, "ts")
        if not self.random:
            return self._sample(n, ts, None)
        if self._counter:
            src = stream_of(seed)
            return self._sample(n, ts, _rng_from(seed) if src is None else src)
        return self._sample(n, ts, _rng_from(seed))

    def _sample(self, n: int, ts: float, rng: np.random.Generator | None) -> np.ndarray:  # pragma: no cover
        raise NotImplementedError

    def __add__(self, other: "Disturbance") -> "SumDisturbance":
        if not isinstance(other, Disturbance):
            return NotImplemented
        left = self.terms if isinstance(self, SumDisturbance) else (self,)
        right = other.terms if isinstance(other, SumDisturbance) else (other,)
        return SumDisturbance(tuple(left) + tuple(right))

    def to_dict(self) -> dict:
        out: dict = {"type": type(self).__name__}
        for k, v in self.__dict__.items():
            if isinstance(v, np.ndarray):
                out[k] = v.tolist()
            elif isinstance(v, tuple) and v and isinstance(v[0], Disturbance):
                out[k] = [t.to_dict() for t in v]
            elif isinstance(v, DiscreteShapingFilter):
                out[k] = v.to_dict()
            else:
                out[k] = v
        return out


@dataclass(frozen=True)
class Zero(Disturbance):
    """No disturbance."""

    def _sample(self, n, ts, rng):
        return np.zeros(n)


@dataclass(frozen=True)
class Bias(Disturbance):
    """Constant input bias ``d(k) = value`` (thesis: +/- 0.04 V, :data:`THESIS_BIAS`).

    ``start`` (seconds) switches the bias on at ``t = start`` (0 before).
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
    """Sum of sinusoids ``d(k) = sum_i a_i sin(2 pi f_i k ts + p_i)`` (periodic vibration).

    ``frequencies`` in Hz, ``phases`` in radians (default 0).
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
    """
    a = as_scalar(amplitude, "amplitude")
    return Sinusoids((a, a), THESIS_VIBRATION_HZ)


@dataclass(frozen=True)
class WhiteNoise(Disturbance):
    """Discrete white Gaussian noise of standard deviation ``std`` (e.g. sensor noise)."""

    std: float = 1.0
    seed: Any = None
    random = True
    _counter = True

    def __post_init__(self):
        s = as_scalar(self.std, "WhiteNoise.std")
        if s < 0:
            raise InputError(f"WhiteNoise.std must be >= 0; got {s}")
        object.__setattr__(self, "std", s)

    def sample(self, n_steps, ts, seed=None):
        return super().sample(n_steps, ts, self.seed if seed is None else seed)

    def _sample(self, n, ts, rng):
        if isinstance(rng, np.random.Generator):
            return self.std * rng.standard_normal(n)
        return self.std * _stream_normals(rng, 0, n)


@dataclass(frozen=True)
class Samples(Disturbance):
    """A given sequence ``d(k)`` (repeated with ``periodic=True``, else zero after its end)."""

    values: Any = ()
    periodic: bool = False

    def __post_init__(self):
        object.__setattr__(self, "values", as_vector(self.values, "Samples.values"))

    def _sample(self, n, ts, rng):
        v = self.values
        if self.periodic:
            return v[np.arange(n) % v.size].copy()
        d = np.zeros(n)
        m = min(n, v.size)
        d[:m] = v[:m]
        return d


@dataclass(frozen=True)
class DiscreteShapingFilter:
    """Sampled shaping filter ``x(k+1) = Ad x + Bw v``, ``d = Cd x + Dw v``, ``v ~ N(0, I)``.

    ``Pss`` is the stationary covariance of ``x``. Built by
    :meth:`ShapedNoise.discrete`.
    """

    Ad: np.ndarray
    Bw: np.ndarray
    Cd: np.ndarray
    Dw: np.ndarray
    Pss: np.ndarray
    intensity: float
    method: str

    @property
    def n_w(self) -> int:
        return self.Bw.shape[1]

    def stationary_rms(self) -> float:
        v = self.Cd @ self.Pss @ self.Cd.T + self.Dw @ self.Dw.T
        return float(np.sqrt(max(v[0, 0], 0.0)))

    def to_dict(self) -> dict:
        return {k: (v.tolist() if isinstance(v, np.ndarray) else v) for k, v in self.__dict__.items()}


def _sqrt_psd(Q: np.ndarray) -> np.ndarray:
    """A factor ``L`` with ``L L' = Q`` for a symmetric PSD ``Q`` of any scaling."""
    d = np.sqrt(np.abs(np.diag(Q)))
    d[d == 0] = 1.0
    t = 2.0 ** np.round(np.log2(d))  # exact power-of-two scaling
    Qs = Q / t[:, None] / t[None, :]
    w, V = np.linalg.eigh(0.5 * (Qs + Qs.T))
    w = np.clip(w, 0.0, None)
    return (V * np.sqrt(w)[None, :]) * t[:, None]


def _dlyap_scaled(A: np.ndarray, Q: np.ndarray) -> np.ndarray:
    import scipy.linalg as sla

    from ..lti.scaling import _balance_vector

    t = _balance_vector(A)
    As = A / t[:, None] * t[None, :]
    Qs = Q / t[:, None] / t[None, :]
    P = sla.solve_discrete_lyapunov(As, Qs)
    P = 0.5 * (P + P.T)
    return P * t[:, None] * t[None, :]


@dataclass(frozen=True)
class ShapedNoise(Disturbance):
    """White noise through a continuous shaping filter (windage model, eq. 2.58; Figure 2.9).

    Parameters
    ----------
    system
        Continuous shaping filter, a ``control.StateSpace`` / ``TransferFunction``
        or a tuple ``(A, B, C, D)``; single input, single output.
    rms
        RMS of the stationary sampled disturbance (set exactly), or
    intensity
        two-sided PSD ``q`` of the continuous white noise (give one of the two).
    method
        ``"exact"`` (default): exact sampling of the continuous process
        (Van Loan covariance, ``n_f`` draws per step); ``"zoh"``: held white
        noise of variance ``q/ts`` into the ZOH-discretized filter (Figure 2.9).
    start
        ``"stationary"`` (default) or ``"zero"`` initial filter state.
    seed
        Default seed (overridden by ``sample(..., seed=)``).
    """

    system: Any = None
    rms: float | None = None
    intensity: float | None = None
    method: Literal["exact", "zoh"] = "exact"
    start: Literal["stationary", "zero"] = "stationary"
    seed: Any = None
    random = True
    _counter = True
    _cache: dict = field(default_factory=dict, repr=False, compare=False)

    def __post_init__(self):
        if self.system is None:
            raise InputError("ShapedNoise.system must be given (a continuous shaping filter)")
        if isinstance(self.system, tuple):
            A, B, C, D = self.system
            A = as_matrix(A, "ShapedNoise.system A", square=True)
            B = as_matrix(B, "ShapedNoise.system B")
            if B.shape[0] != A.shape[0] and B.shape == (1, A.shape[0]):
                B = B.T
            C = as_matrix(C, "ShapedNoise.system C", shape=(None, A.shape[0]))
            D = as_matrix(0.0 if D is None else D, "ShapedNoise.system D")
            dt = None
        else:
            A, B, C, D, dt = as_statespace_arrays(self.system, "ShapedNoise.system")
        if dt:
            raise InputError(f"ShapedNoise.system must be continuous (dt = 0 or None); got dt = {dt}")
        if B.shape[1] != 1 or C.shape[0] != 1:
            raise InputError(f"ShapedNoise.system must be single-input single-output; got B {B.shape}, C {C.shape}")
        D = np.asarray(D, float).reshape(1, 1)
        if (self.rms is None) == (self.intensity is None):
            raise InputError("ShapedNoise needs exactly one of rms= or intensity=")
        if self.rms is not None:
            object.__setattr__(self, "rms", as_positive(self.rms, "ShapedNoise.rms"))
        else:
            object.__setattr__(self, "intensity", as_positive(self.intensity, "ShapedNoise.intensity"))
        if self.method not in ("exact", "zoh"):
            raise InputError(f"ShapedNoise.method must be 'exact' or 'zoh'; got {self.method!r}")
        if self.start not in ("stationary", "zero"):
            raise InputError(f"ShapedNoise.start must be 'stationary' or 'zero'; got {self.start!r}")
        if self.method == "exact" and np.any(D != 0):
            raise InputError("ShapedNoise with method='exact' needs D = 0 (continuous white noise has no finite variance)")
        object.__setattr__(self, "_abcd", (A, B, C, D))

    def to_dict(self) -> dict:
        A, B, C, D = self._abcd
        return {"type": "ShapedNoise", "A": A.tolist(), "B": B.tolist(), "C": C.tolist(), "D": D.tolist(),
                "rms": self.rms, "intensity": self.intensity, "method": self.method, "start": self.start,
                "seed": self.seed if isinstance(self.seed, (int, type(None))) else str(self.seed)}

    def discrete(self, ts: float) -> DiscreteShapingFilter:
        """The sampled filter with unit-variance noise input (see the module docstring)."""
        ts = as_positive(ts, "ts")
        if ts in self._cache:
            return self._cache[ts]
        from ..lti import c2d, van_loan

        A, B, C, D = self._abcd
        n = A.shape[0]
        q = 1.0 if self.intensity is None else self.intensity
        if self.method == "exact":
            Ad, _ = c2d(A, B, ts)
            Qd = van_loan(A, B, np.array([[q]]), ts)
            Bw = _sqrt_psd(Qd)
            Dw = np.zeros((1, n))
        else:
            Ad, Bd = c2d(A, B, ts)
            s = np.sqrt(q / ts)
            Bw = Bd * s
            Dw = D * s
        Pss = _dlyap_scaled(Ad, Bw @ Bw.T)
        filt = DiscreteShapingFilter(Ad, Bw, C.copy(), Dw, Pss, q, self.method)
        if self.rms is not None:
            g = self.rms / filt.stationary_rms()
            filt = DiscreteShapingFilter(Ad, Bw * g, C.copy(), Dw * g, Pss * g * g, q * g * g, self.method)
        self._cache[ts] = filt
        return filt

    def sample(self, n_steps, ts, seed=None):
        return super().sample(n_steps, ts, self.seed if seed is None else seed)

    def draw(self, n_steps: int, ts: float, seed: SeedLike = None) -> tuple[np.ndarray, np.ndarray]:
        """The raw draws: initial filter state ``x0`` (n_f,) and unit normals ``v`` (n_steps, n_w).

        ``sample`` is ``filter(x0, v)``; the batched kernel takes these draws.
        """
        n = _n_steps(n_steps)
        seed = self.seed if seed is None else seed
        src = stream_of(seed)
        return self._draw(n, ts, _rng_from(seed) if src is None else src)

    def _draw(self, n, ts, rng):
        """Counter streams (``rng = (ss, index)``): draws ``0 .. n_f - 1`` set the stationary
        start, then draw ``off + k n_w + j`` (``off = n_f`` or 0) drives input ``j`` at step ``k``."""
        filt = self.discrete(ts)
        nf = filt.Ad.shape[0]
        nw = filt.n_w
        if isinstance(rng, np.random.Generator):
            x0 = _sqrt_psd(filt.Pss) @ rng.standard_normal(nf) if self.start == "stationary" else np.zeros(nf)
            return x0, rng.standard_normal((n, nw))
        off = nf if self.start == "stationary" else 0
        x0 = _sqrt_psd(filt.Pss) @ _stream_normals(rng, 0, nf) if off else np.zeros(nf)
        return x0, _stream_normals(rng, off, n * nw).reshape(n, nw)

    def _sample(self, n, ts, rng):
        x0, v = self._draw(n, ts, rng)
        return filter_noise(self.discrete(ts), x0, v)


def filter_noise(filt: DiscreteShapingFilter, x0: np.ndarray, v: np.ndarray) -> np.ndarray:
    """``d(k) = Cd x(k) + Dw v(k)``, ``x(k+1) = Ad x(k) + Bw v(k)`` for the draws ``v`` (n, n_w)."""
    from ._kernels import filter_sequence

    return filter_sequence(filt.Ad, filt.Bw, filt.Cd[0], filt.Dw[0], np.ascontiguousarray(x0, float),
                           np.ascontiguousarray(v, float))


@dataclass(frozen=True)
class SumDisturbance(Disturbance):
    """Sum of disturbances (built by ``a + b``). Random terms draw from one generator in order."""

    terms: tuple = ()

    @property
    def random(self) -> bool:  # type: ignore[override]
        return any(t.random for t in self.terms)

    def sample(self, n_steps, ts, seed=None):
        n = _n_steps(n_steps)
        ts = as_positive(ts, "ts")
        d = np.zeros(n)
        children = _child_seeds(self.terms, seed)
        for t, s in zip(self.terms, children):
            d = d + t.sample(n, ts, s)
        return d


def _child_seeds(terms: Sequence[Disturbance], seed: SeedLike) -> list:
    """Seeds for the terms: from ``seed`` (one child per term) or each term's own seed (``None``)."""
    return spawn_seed(seed, len(terms))


def effective_seeds(sig: Disturbance, seed: SeedLike) -> list[tuple[Disturbance, Any]]:
    """``(term, seed it draws with)`` for every term of ``sig``, exactly as ``sig.sample(.., seed)`` does."""
    if isinstance(sig, SumDisturbance):
        out = []
        for t, s in zip(sig.terms, _child_seeds(sig.terms, seed)):
            out += effective_seeds(t, s)
        return out
    if sig.random and seed is None:
        seed = getattr(sig, "seed", None)
    return [(sig, seed)]
