"""Seeds of the random signals: ints, SeedSequences, per-trajectory :class:`Stream` s, numpy Generators.

A seed given to a simulation is split into independent children (one per
signal, one per term of a sum) with :func:`spawn_seed`; counter-stream
signals (:class:`~dvsc.simulate.WhiteNoise`, :class:`~dvsc.simulate.ShapedNoise`)
turn the child into the keys of :mod:`dvsc.simulate._rng`.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np

from ..errors import InputError
from ._rng import normals, stream_keys

__all__ = ["SeedLike", "check_seed", "as_generator", "Stream", "spawn_seed", "stream_of"]

SeedLike = Any  # int >= 0 | numpy.random.SeedSequence | Stream | numpy.random.Generator | None

_KINDS = "an int >= 0, SeedSequence, Stream, Generator or None"


def check_seed(seed: Any, name: str = "seed") -> None:
    """Raise :class:`InputError` unless ``seed`` is a usable seed.

    Parameters
    ----------
    seed : object
    name : str
        Used in the message.

    Raises
    ------
    InputError
        A bool, a negative int, text or any other type.

    Examples
    --------
    >>> check_seed(3)
    >>> check_seed(-1)
    Traceback (most recent call last):
    ...
    dvsc.errors.InputError: seed must be an int >= 0, SeedSequence, Stream, Generator or None; got -1
    """
    if seed is None or isinstance(seed, (np.random.SeedSequence, np.random.Generator, Stream)):
        return
    if isinstance(seed, (bool, np.bool_)) or not isinstance(seed, (int, np.integer)):
        raise InputError(f"{name} must be {_KINDS}; got {type(seed).__name__} {seed!r:.60}")
    if seed < 0:
        raise InputError(f"{name} must be {_KINDS}; got {seed}")


def as_generator(seed: SeedLike) -> np.random.Generator:
    """A ``numpy.random.Generator`` from an int, SeedSequence, Generator or ``None`` (fresh entropy).

    Parameters
    ----------
    seed : int, SeedSequence, Generator or None

    Returns
    -------
    numpy.random.Generator

    Raises
    ------
    InputError
        Anything else (see :func:`check_seed`).

    Examples
    --------
    >>> float(as_generator(1).standard_normal()) == float(np.random.default_rng(1).standard_normal())
    True
    """
    check_seed(seed)
    if isinstance(seed, np.random.Generator):
        return seed
    if isinstance(seed, Stream):
        return _rng_from(seed)
    return np.random.Generator(np.random.PCG64(seed))


@dataclass(frozen=True)
class Stream:
    """Seed of trajectory ``index`` of a batch seeded with ``seed``.

    ``simulate_batch(..., seeds=s)`` runs trajectory ``i`` with the random
    numbers of ``simulate_obdvsc(..., seed=Stream(s, i))``; ``Stream(s, 0)``
    is the same as ``s``.

    Parameters
    ----------
    seed : int >= 0 or SeedSequence
    index : int >= 0

    Raises
    ------
    InputError

    Examples
    --------
    >>> Stream(5, 2).index
    2
    """

    seed: Any = None
    index: int = 0

    def __post_init__(self):
        if isinstance(self.index, bool) or not isinstance(self.index, (int, np.integer)) or self.index < 0:
            raise InputError(f"Stream.index must be an int >= 0; got {self.index!r}")
        if not isinstance(self.seed, np.random.SeedSequence):
            if isinstance(self.seed, (bool, np.bool_)) or not isinstance(self.seed, (int, np.integer)) or self.seed < 0:
                raise InputError(f"Stream.seed must be an int >= 0 or SeedSequence; got {self.seed!r:.60}")
        object.__setattr__(self, "index", int(self.index))

    @property
    def seed_sequence(self) -> np.random.SeedSequence:
        """The seed as a ``SeedSequence``."""
        s = self.seed
        return s if isinstance(s, np.random.SeedSequence) else np.random.SeedSequence(int(s))


def _child_ss(ss: np.random.SeedSequence, j: int) -> np.random.SeedSequence:
    """Child ``j`` of ``ss``, as ``ss.spawn(j + 1)[j]`` on a fresh ``ss`` (without mutating ``ss``)."""
    return np.random.SeedSequence(ss.entropy, spawn_key=tuple(ss.spawn_key) + (j + ss.n_children_spawned,),
                                  pool_size=ss.pool_size)


def spawn_seed(seed: SeedLike, n: int) -> list:
    """``n`` child seeds of ``seed`` (None -> Nones; a Generator is shared; a Stream keeps its index).

    Child ``j`` does not depend on ``n`` (``spawn_seed(s, 3)[:2] == spawn_seed(s, 2)``).

    Parameters
    ----------
    seed : int, SeedSequence, Stream, Generator or None
    n : int

    Returns
    -------
    list

    Raises
    ------
    InputError
        An unusable seed (:func:`check_seed`).

    Examples
    --------
    >>> a, b = spawn_seed(7, 2)
    >>> a.spawn_key, b.spawn_key
    ((0,), (1,))
    """
    check_seed(seed)
    if seed is None:
        return [None] * n
    if isinstance(seed, np.random.Generator):
        return [seed] * n
    if isinstance(seed, Stream):
        ss = seed.seed_sequence
        return [Stream(_child_ss(ss, j), seed.index) for j in range(n)]
    ss = seed if isinstance(seed, np.random.SeedSequence) else np.random.SeedSequence(int(seed))
    return [_child_ss(ss, j) for j in range(n)]


def stream_of(seed: SeedLike) -> tuple[np.random.SeedSequence, int] | None:
    """``(SeedSequence, index)`` of a counter stream, or ``None`` for a numpy Generator.

    Examples
    --------
    >>> stream_of(Stream(3, 4))[1]
    4
    """
    check_seed(seed)
    if isinstance(seed, np.random.Generator):
        return None
    if isinstance(seed, Stream):
        return seed.seed_sequence, seed.index
    if seed is None:
        return np.random.SeedSequence(), 0
    if isinstance(seed, np.random.SeedSequence):
        return seed, 0
    return np.random.SeedSequence(int(seed)), 0


def _rng_from(seed: SeedLike) -> np.random.Generator:
    """numpy Generator for the non-counter random signals (a Stream index > 0 adds a spawn level)."""
    if isinstance(seed, Stream):
        ss = seed.seed_sequence
        if seed.index:
            ss = np.random.SeedSequence(ss.entropy, spawn_key=tuple(ss.spawn_key) + (seed.index,), pool_size=ss.pool_size)
        return np.random.Generator(np.random.PCG64(ss))
    return as_generator(seed)


def stream_normals(src: tuple, c0: int, count: int) -> np.ndarray:
    """``count`` normals from draw ``c0`` of the counter stream ``src = (ss, index)`` (numpy reference)."""
    base, gamma = stream_keys(src[0], src[1])
    return normals(base, gamma, np.arange(c0, c0 + count, dtype=np.uint64))
