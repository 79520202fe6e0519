"""The :class:`Disturbance` base class: a scalar signal sampled once per period, added with ``+``."""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np

from .._validate import as_positive, positive_int
from ..errors import InputError
from .seeds import SeedLike, _rng_from, spawn_seed, stream_of

__all__ = ["Disturbance", "SumDisturbance", "effective_seeds", "n_steps_of"]


def n_steps_of(n_steps: Any) -> int:
    """``n_steps`` as an int >= 0 (bools, floats and text are refused)."""
    return positive_int(n_steps, "n_steps", minimum=0)


class Disturbance:
    """Base class: a scalar signal sampled once per period. Add signals with ``+``.

    Subclasses implement ``_sample(n, ts, rng)``; :meth:`sample` validates the
    arguments and turns the seed into what the subclass draws from.

    Attributes
    ----------
    random : bool
        True when ``sample`` draws random numbers.

    Examples
    --------
    >>> from dvsc.simulate import Bias, Sinusoids
    >>> d = Bias(0.5) + Sinusoids((1.0,), (0.0,), (np.pi / 2,))
    >>> d.sample(3, 0.1).tolist()
    [1.5, 1.5, 1.5]
    """

    #: True when ``sample`` draws random numbers.
    random: bool = False
    #: True when the signal draws from the counter streams (and can be fused into the kernels).
    _counter: bool = False

    def sample(self, n_steps: int, ts: float, seed: SeedLike = None) -> np.ndarray:
        """Return ``d(k)`` for ``k = 0 .. n_steps - 1`` (1-D float array).

        Parameters
        ----------
        n_steps : int
        ts : float
            Sample period (s).
        seed : int, SeedSequence, Stream, Generator or None
            For random signals (see :mod:`dvsc.simulate.seeds`).

        Returns
        -------
        ndarray

        Raises
        ------
        InputError
            Bad ``n_steps``, ``ts`` or seed.
        """
        n = n_steps_of(n_steps)
        ts = as_positive(ts, "ts")
        if not self.random:
            return self._sample(n, ts, None)
        if self._counter:
            src = stream_of(seed)
            return self._sample(n, ts, _rng_from(seed) if src is None else src)
        return self._sample(n, ts, _rng_from(seed))

    def _sample(self, n: int, ts: float, rng: Any) -> np.ndarray:  # pragma: no cover
        raise NotImplementedError

    def __add__(self, other: "Disturbance") -> "Disturbance":
        if not isinstance(other, Disturbance):
            return NotImplemented
        left = self.terms if isinstance(self, SumDisturbance) else (self,)
        right = other.terms if isinstance(other, SumDisturbance) else (other,)
        return SumDisturbance(tuple(left) + tuple(right))

    def to_dict(self) -> dict:
        """JSON-ready description (type name and fields)."""
        out: dict = {"type": type(self).__name__}
        for k, v in self.__dict__.items():
            if k.startswith("_"):
                continue
            if isinstance(v, np.ndarray):
                out[k] = v.tolist()
            elif isinstance(v, tuple) and v and isinstance(v[0], Disturbance):
                out[k] = [t.to_dict() for t in v]
            elif hasattr(v, "to_dict"):
                out[k] = v.to_dict()
            else:
                out[k] = v
        return out


@dataclass(frozen=True)
class SumDisturbance(Disturbance):
    """Sum of disturbances (built by ``a + b``); each term draws with its own child of the seed.

    Parameters
    ----------
    terms : tuple of Disturbance

    Examples
    --------
    >>> from dvsc.simulate import Bias
    >>> (Bias(1.0) + Bias(2.0)).sample(2, 0.1).tolist()
    [3.0, 3.0]
    """

    terms: tuple = ()

    def __post_init__(self):
        bad = [type(t).__name__ for t in self.terms if not isinstance(t, Disturbance)]
        if bad:
            raise InputError(f"SumDisturbance terms must be Disturbance objects; got {bad}")

    @property
    def random(self) -> bool:  # type: ignore[override]
        return any(t.random for t in self.terms)

    def sample(self, n_steps, ts, seed=None):
        """Sum of the terms' samples (term ``j`` draws with child ``j`` of ``seed``)."""
        n = n_steps_of(n_steps)
        ts = as_positive(ts, "ts")
        d = np.zeros(n)
        for t, s in zip(self.terms, spawn_seed(seed, len(self.terms))):
            d = d + t.sample(n, ts, s)
        return d


def effective_seeds(sig: Disturbance, seed: SeedLike) -> list[tuple[Disturbance, Any]]:
    """``(term, seed it draws with)`` for every term of ``sig``, exactly as ``sig.sample(.., seed)`` does.

    Examples
    --------
    >>> from dvsc.simulate import Bias, WhiteNoise
    >>> [type(t).__name__ for t, _ in effective_seeds(Bias(1.0) + WhiteNoise(0.1), 3)]
    ['Bias', 'WhiteNoise']
    """
    if isinstance(sig, SumDisturbance):
        out = []
        for t, s in zip(sig.terms, spawn_seed(seed, len(sig.terms))):
            out += effective_seeds(t, s)
        return out
    if sig.random and seed is None:
        seed = getattr(sig, "seed", None)
    return [(sig, seed)]
