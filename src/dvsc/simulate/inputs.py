"""The loop's exogenous signals, prepared for the engine: materialised arrays or in-kernel noise.

Every signal (input disturbance ``d``, output disturbance ``o``, sensor
noise ``v``, set point ``r``) becomes a :class:`Channel`: a part shared by
all trajectories, a part per trajectory, and noise terms generated inside
the kernels (:class:`Fused`: a :class:`~dvsc.simulate.WhiteNoise` or
:class:`~dvsc.simulate.ShapedNoise` seeded with a counter stream; no noise
array is materialised). A trajectory's seed is split with
:func:`~dvsc.simulate.seeds.spawn_seed` into children 0 (input), 1
(sensor) and 2 (output); batch seeding gives trajectory ``i`` the numbers of
``Stream(seed, i)`` (see :func:`~dvsc.simulate.simulate_batch`).
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

import numpy as np

from .._validate import as_vector
from ..errors import DimensionError, InputError
from ._rng import normals, stream_keys
from .seeds import Stream, spawn_seed, stream_of
from .shaped import ShapedNoise, _sqrt_psd
from .signals import WhiteNoise
from .signals_base import Disturbance, effective_seeds

__all__ = ["Fused", "Channel", "SeedPlan", "seed_plan", "plan_signal", "plan_setpoint", "SEED_CHILD"]

#: Which child of a trajectory's seed each signal draws with (0 and 1 as in earlier versions).
SEED_CHILD = {"d": 0, "v": 1, "o": 2}
_N_CHILDREN = 3


@dataclass
class Fused:
    """One noise term generated inside the kernel.

    ``out(k) = Cd f(k) + Dw w(k)``, ``f(k+1) = Ad f(k) + Bw w(k)``, with
    ``w(k)`` the unit normals ``off + k nw + j`` of the term's counter stream
    (keys ``base``, ``gamma`` per trajectory) and ``f(0) = f0``.
    """

    target: str
    Ad: np.ndarray
    Bw: np.ndarray
    Cd: np.ndarray
    Dw: np.ndarray
    off: int
    base: np.ndarray
    gamma: np.ndarray
    f0: np.ndarray

    @property
    def nf(self) -> int:
        return self.Ad.shape[0]

    @property
    def nw(self) -> int:
        return self.Bw.shape[1]


@dataclass
class Channel:
    """A signal of ``N`` steps for ``T`` trajectories: ``shared`` + ``lanes`` + in-kernel ``fused`` terms.

    ``shared``: ``(N,)`` (``(N, rate)`` for a multirate input) or ``None``;
    ``lanes``: ``(T, N)`` (``(T, N, rate)``) or ``None``.
    """

    shared: np.ndarray | None = None
    lanes: np.ndarray | None = None
    fused: list = field(default_factory=list)

    @property
    def empty(self) -> bool:
        return self.shared is None and self.lanes is None and not self.fused


@dataclass(frozen=True)
class SeedPlan:
    """How trajectories are seeded: ``"batch"`` (one seed, ``Stream(seed, i)``) or ``"per"`` (a list)."""

    mode: str
    seed: Any  # SeedSequence (batch) or list of seeds (per)

    def kid(self, i: int, target: str) -> Any:
        """The seed trajectory ``i`` gives signal ``target``, as ``simulate_obdvsc(seed=...)`` does."""
        s = Stream(self.seed, i) if self.mode == "batch" else self.seed[i]
        return spawn_seed(s, _N_CHILDREN)[SEED_CHILD[target]]


def seed_plan(seeds: Any, T: int) -> SeedPlan:
    """A :class:`SeedPlan` from an int / SeedSequence / Generator / None (batch) or one seed per trajectory.

    Raises
    ------
    InputError, DimensionError
    """
    if isinstance(seeds, np.random.Generator):
        return SeedPlan("batch", np.random.SeedSequence(int(seeds.integers(0, 2**63))))
    if seeds is None:
        return SeedPlan("batch", np.random.SeedSequence())
    if isinstance(seeds, (bool, np.bool_)):
        raise InputError(f"seeds must be an int, SeedSequence, Generator, None or one seed per trajectory; got {seeds!r}")
    if isinstance(seeds, (int, np.integer)):
        if seeds < 0:
            raise InputError(f"seeds must be an int >= 0; got {seeds}")
        return SeedPlan("batch", np.random.SeedSequence(int(seeds)))
    if isinstance(seeds, np.random.SeedSequence):
        return SeedPlan("batch", seeds)
    if isinstance(seeds, (str, bytes)):
        raise InputError(f"seeds must be an int, SeedSequence, Generator, None or one seed per trajectory; got {seeds!r}")
    seeds = list(seeds)
    if len(seeds) != T:
        raise DimensionError(f"seeds must have one entry per trajectory ({T}); got {len(seeds)}")
    for s in seeds:
        spawn_seed(s, 1)  # validates
    return SeedPlan("per", seeds)


def _fusable(term: Disturbance) -> bool:
    return term.random and getattr(term, "_counter", False) and isinstance(term, (ShapedNoise, WhiteNoise))


def _fused_term(term: Disturbance, target: str, ts: float, base: np.ndarray, gamma: np.ndarray) -> Fused:
    base, gamma = np.asarray(base, np.uint64), np.asarray(gamma, np.uint64)
    if isinstance(term, ShapedNoise):
        f = term.discrete(ts)
        nf = f.Ad.shape[0]
        off = nf if term.start == "stationary" else 0
        if off:
            z = normals(base[:, None], gamma[:, None], np.arange(nf, dtype=np.uint64)[None, :])
            f0 = z @ _sqrt_psd(f.Pss).T
        else:
            f0 = np.zeros((base.size, nf))
        return Fused(target, f.Ad, f.Bw, f.Cd[0], f.Dw[0], off, base, gamma, f0)
    return Fused(target, np.zeros((0, 0)), np.zeros((0, 1)), np.zeros(0), np.array([term.std]), 0, base, gamma,
                 np.zeros((base.size, 0)))


def _array_signal(sig: Any, T: int, n: int, name: str) -> Channel:
    """An array: scalar, (n,) shared, (T,) constant per trajectory, or (T, n)."""
    a = np.asarray(sig)
    if a.dtype.kind not in "biuf":
        as_vector(a.ravel() if a.ndim else a, name)  # raises the text / complex / object message
        raise InputError(f"{name} must be real numbers; got dtype {a.dtype}")
    a = a.astype(float)
    if not np.all(np.isfinite(a)):
        raise InputError(f"{name} must be finite")
    if a.ndim == 0:
        return Channel(shared=np.full(n, float(a)))
    if a.ndim == 1 and a.size == n and (T == 1 or T != n):
        return Channel(shared=np.ascontiguousarray(a))
    if a.ndim == 1 and a.size == T and T > 1:
        return Channel(lanes=np.ascontiguousarray(np.broadcast_to(a[:, None], (T, n))))
    if a.ndim == 2 and a.shape == (T, n):
        return Channel(shared=np.ascontiguousarray(a[0])) if T == 1 else Channel(lanes=np.ascontiguousarray(a))
    want = f"({n},)" if T == 1 else f"a scalar, ({n},), ({T},) or ({T}, {n})"
    raise DimensionError(f"{name} given as an array must be {want}; got shape {a.shape}")


def plan_signal(sig: Any, N: int, ts: float, T: int, seeds: SeedPlan, target: str, name: str, *,
                rate: int = 1, decimate: int = 1, fuse: bool = True) -> Channel:
    """Prepare one signal for ``T`` trajectories of ``N`` steps (see the module docstring).

    ``rate > 1``: an input disturbance with ``rate`` samples per period
    (sampled at ``ts / rate``, shape ``(.., N, rate)``); ``decimate > 1``: a
    signal given at ``decimate`` times the controller rate, sampled at the
    controller instants. Neither is fused. ``fuse=False`` materialises all
    noise (the numpy reference path).
    """
    if sig is None:
        return Channel()
    sub = rate * decimate
    n = N * sub
    dt = ts / sub

    def shape(a: np.ndarray) -> np.ndarray:  # (.., n) -> (.., N, rate) or decimated
        if rate > 1:
            return np.ascontiguousarray(a.reshape(a.shape[:-1] + (N, rate)))
        if decimate > 1:
            return np.ascontiguousarray(a[..., ::decimate])
        return a

    if isinstance(sig, (list, tuple)) and sig and all(isinstance(s, Disturbance) for s in sig):
        if len(sig) != T:
            raise DimensionError(f"{name}: give one Disturbance per trajectory ({T}); got {len(sig)}")
        rows = np.empty((T, n))
        for i, s in enumerate(sig):
            rows[i] = s.sample(n, dt, seeds.kid(i, target))
        return Channel(shared=shape(rows[0])) if T == 1 else Channel(lanes=shape(rows))
    if not isinstance(sig, Disturbance):
        ch = _array_signal(sig, T, n, name)
        return Channel(shared=None if ch.shared is None else shape(ch.shared),
                       lanes=None if ch.lanes is None else shape(ch.lanes))
    if not sig.random:
        return Channel(shared=shape(sig.sample(n, dt)))
    fuse = fuse and sub == 1
    plans = [effective_seeds(sig, seeds.kid(i, target)) for i in range(T)] if seeds.mode == "per" else None
    plan0 = plans[0] if plans is not None else effective_seeds(sig, seeds.kid(0, target))
    det, rows, fused = None, None, []
    for j, (term, eff0) in enumerate(plan0):
        if not term.random:
            x = term.sample(n, dt)
            det = x if det is None else det + x
            continue
        effs = [p[j][1] for p in plans] if plans is not None else None
        if seeds.mode == "batch":
            ok = fuse and _fusable(term) and isinstance(eff0, Stream)
        else:
            srcs = [stream_of(e) for e in effs]
            ok = fuse and _fusable(term) and all(s is not None for s in srcs)
        if ok:
            if seeds.mode == "batch":
                base, gamma = stream_keys(eff0.seed_sequence, eff0.index + np.arange(T))
            else:
                kk = [stream_keys(s[0], s[1]) for s in srcs]
                base = np.array([k[0] for k in kk], np.uint64)
                gamma = np.array([k[1] for k in kk], np.uint64)
            fused.append(_fused_term(term, target, ts, base, gamma))
            continue
        if rows is None:
            rows = np.zeros((T, n))
        for i in range(T):
            e = Stream(eff0.seed_sequence, eff0.index + i) if seeds.mode == "batch" else effs[i]
            rows[i] += term.sample(n, dt, e)
    if rows is not None:
        if det is not None:
            rows += det[None, :]
        return Channel(shared=shape(rows[0]), fused=fused) if T == 1 else Channel(lanes=shape(rows), fused=fused)
    return Channel(shared=None if det is None else shape(det), fused=fused)


def plan_setpoint(setpoint: Any, N: int, T: int) -> tuple[str, Any]:
    """The set point as ``("zero", 0)``, ``("const", r)``, ``("shared", (N,))``, ``("lane_const", (T,))``
    or ``("lanes", (T, N))``.

    Raises
    ------
    InputError, DimensionError
    """
    a = np.asarray(setpoint)
    if a.dtype.kind not in "biuf" or a.dtype == bool:
        if a.dtype == bool:
            raise InputError("setpoint must be real numbers; got bool values")
        as_vector(a.ravel() if a.ndim else a, "setpoint")
        raise InputError(f"setpoint must be real numbers; got dtype {a.dtype}")
    a = a.astype(float)
    if not np.all(np.isfinite(a)):
        raise InputError("setpoint must be finite")
    if a.ndim == 0:
        v = float(a.reshape(()))
        return ("zero", 0.0) if v == 0 else ("const", v)
    if a.ndim == 1 and a.size == N and (T == 1 or T != N):
        if np.all(a == a[0]):
            return ("zero", 0.0) if a[0] == 0 else ("const", float(a[0]))
        return "shared", np.ascontiguousarray(a)
    if a.ndim == 1 and a.size == T and T > 1:
        if np.all(a == a[0]):
            return ("zero", 0.0) if a[0] == 0 else ("const", float(a[0]))
        return "lane_const", np.ascontiguousarray(a)
    if a.ndim == 2 and a.shape == (T, N):
        if T == 1:
            return plan_setpoint(a[0], N, 1)
        return "lanes", np.ascontiguousarray(a)
    want = f"a scalar or ({N},)" if T == 1 else f"a scalar, ({N},), ({T},) or ({T}, {N})"
    raise DimensionError(f"setpoint must be {want} (n_steps = {N} values); got shape {a.shape}")
