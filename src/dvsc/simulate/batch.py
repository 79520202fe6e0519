"""Many closed-loop runs in one call: ``simulate_batch`` (numba, parallel over trajectories)."""

from __future__ import annotations

from typing import Any, Literal

import numpy as np

from .._validate import as_positive, as_scalar
from ..errors import DimensionError, InputError, SimulationError
from .closed_loop import DEFAULT_FLUSH, LoopArrays
from .loop import DvscController, Observer, Plant, as_plant
from .results import BatchResult
from .signals import Disturbance, ShapedNoise, WhiteNoise
from .trajectory import ReferenceModel

__all__ = ["simulate_batch"]



def _plants(plant: Any, T: int | None):
    """Stack plants: one plant (shared) or a sequence of plants of equal size."""
    if isinstance(plant, (list,)) or (isinstance(plant, tuple) and plant and isinstance(plant[0], Plant)):
        ps = [as_plant(p)[0] for p in plant]
        if not ps:
            raise InputError("plant list is empty")
        n = ps[0].n
        for i, p in enumerate(ps):
            if p.n != n:
                raise DimensionError(f"plant {i} has {p.n} states; plant 0 has {n} (all must be the same size)")
        Ap = np.stack([p.A for p in ps])
        Bp = np.stack([p.B for p in ps])
        Cp = np.stack([p.C for p in ps])
        return ps[0], Ap, Bp, Cp, None
    p, dt = as_plant(plant)
    return p, p.A[None], p.B[None], p.C[None], dt


def _per_traj(x: Any, T: int, width: int, name: str) -> np.ndarray:
    a = np.zeros((1, width)) if x is None else np.asarray(x, float)
    if a.ndim == 1:
        a = a[None, :]
    if a.ndim != 2 or a.shape[1] != width or a.shape[0] not in (1, T):
        raise DimensionError(f"{name} must be ({width},) or ({T}, {width}); got {np.shape(x)}")
    if not np.all(np.isfinite(a)):
        raise InputError(f"{name} must be finite")
    return np.ascontiguousarray(np.broadcast_to(a, (T, width)))


def _time_major(x: Any, T: int, N: int, name: str) -> np.ndarray:
    """Scalar, (N,), (T,) constant per trajectory, or (T, N) -> (N, 1) or (N, T)."""
    a = np.asarray(x, float)
    if a.ndim == 0:
        return np.full((N, 1), float(a))
    if a.ndim == 1 and a.size == N and (T == 1 or T != N):
        return np.ascontiguousarray(a[:, None])
    if a.ndim == 1 and a.size == T:
        return np.ascontiguousarray(np.broadcast_to(a[None, :], (N, T)))
    if a.ndim == 2 and a.shape == (T, N):
        return np.ascontiguousarray(a.T)
    raise DimensionError(f"{name} must be a scalar, ({N},), ({T},) or ({T}, {N}); got shape {a.shape}")


def _seeds(seeds: Any, T: int):
    """('per', [seed_i]) for a sequence of seeds; ('batch', Generator) for one seed / Generator / None."""
    if isinstance(seeds, np.random.Generator):
        return "batch", np.random.SeedSequence(int(seeds.integers(0, 2**63)))
    if seeds is None:
        return "batch", np.random.SeedSequence()
    if isinstance(seeds, bool):
        raise InputError(f"seeds must be an int, SeedSequence, Generator, None or one seed per trajectory; got {seeds!r}")
    if isinstance(seeds, (int, np.integer)):
        return "batch", np.random.SeedSequence(int(seeds))
    if isinstance(seeds, np.random.SeedSequence):
        return "batch", seeds
    seeds = list(seeds)
    if len(seeds) != T:
        raise DimensionError(f"seeds must have one entry per trajectory ({T}); got {len(seeds)}")
    return "per", seeds


def _to_blocks(a: np.ndarray, T: int, nb: int) -> np.ndarray:
    """(T, N) per-trajectory rows -> block-major (nb, N, BLOCK); padded lanes repeat the last row."""
    from ._codegen import BLOCK

    pad = np.minimum(np.arange(nb * BLOCK), T - 1)
    return np.ascontiguousarray(a[pad].reshape(nb, BLOCK, a.shape[1]).transpose(0, 2, 1))


class _Fused:
    """One noise term generated inside the kernel: filter constants, draw offset, per-trajectory keys."""

    def __init__(self, target: int, consts: tuple, nf: int, nw: int, off: int, base: np.ndarray,
                 gamma: np.ndarray, f0: np.ndarray):
        self.target, self.consts, self.nf, self.nw, self.off = target, consts, nf, nw, off
        self.base, self.gamma, self.f0 = base, gamma, f0


def _fused_term(term, target: int, ts: float, base: np.ndarray, gamma: np.ndarray) -> _Fused:
    from ._rng import normals

    if isinstance(term, ShapedNoise):
        f = term.discrete(ts)
        nf, nw = f.Ad.shape[0], f.n_w
        consts = (f.Ad, f.Bw, f.Cd[0], f.Dw[0])
        off = nf if term.start == "stationary" else 0
        if off:
            from .signals import _sqrt_psd

            z = normals(base[:, None], gamma[:, None], np.arange(nf, dtype=np.uint64)[None, :])
            f0 = z @ _sqrt_psd(f.Pss).T
        else:
            f0 = np.zeros((base.size, nf))
        return _Fused(target, consts, nf, nw, off, base, gamma, f0)
    if isinstance(term, WhiteNoise):
        return _Fused(target, (np.zeros((0, 0)), np.zeros((0, 1)), np.zeros(0), np.array([term.std])), 0, 1, 0,
                      base, gamma, np.zeros((base.size, 0)))
    raise TypeError(type(term).__name__)  # pragma: no cover


def _fusable(term) -> bool:
    return term.random and getattr(term, "_counter", False) and isinstance(term, (ShapedNoise, WhiteNoise))


def _signal_blocks(sig: Any, N: int, ts: float, T: int, nb: int, mode: str, seeds, which: int, name: str,
                   fused: list) -> tuple[int, np.ndarray]:
    """(kind, array): 0 none, 1 shared (N, 1), 2 block-major (nb, N, BLOCK).

    Counter-stream noise terms (:class:`ShapedNoise`, :class:`WhiteNoise`) are
    not materialised: they are appended to ``fused`` and generated in the kernel.
    """
    from ._rng import stream_keys
    from .signals import Stream, effective_seeds, spawn_seed, stream_of

    if sig is None:
        return 0, np.zeros((1, 1))
    if isinstance(sig, (list, tuple)) and sig and isinstance(sig[0], Disturbance):
        if len(sig) != T:
            raise DimensionError(f"{name}: give one Disturbance per trajectory ({T}); got {len(sig)}")
        rows = np.empty((T, N))
        for i, s in enumerate(sig):
            rows[i] = s.sample(N, ts, _kid(seeds, i, which, mode))
        return 2, _to_blocks(rows, T, nb)
    if not isinstance(sig, Disturbance):
        arr = np.asarray(sig, float)
        if arr.ndim == 2 and arr.shape == (T, N) and T > 1:
            if not np.all(np.isfinite(arr)):
                raise InputError(f"{name} must be finite")
            return 2, _to_blocks(arr, T, nb)
        a = _time_major(sig, T, N, name)
        if a.shape[1] == 1:
            return 1, a
        return 2, _to_blocks(np.ascontiguousarray(a.T), T, nb)
    if not sig.random:
        return 1, np.ascontiguousarray(sig.sample(N, ts)[:, None])
    # per trajectory: the (term, seed) pairs that sig.sample(.., seed_i) would use
    if mode == "batch":
        plan0 = effective_seeds(sig, spawn_seed(Stream(seeds, 0), 2)[which])
        plans = None
    else:
        plans = [effective_seeds(sig, _kid(seeds, i, which, mode)) for i in range(T)]
        plan0 = plans[0]
    det = np.zeros(N)
    has_det = False
    rows = None
    for j, (term, eff0) in enumerate(plan0):
        if not term.random:
            det = det + term.sample(N, ts)
            has_det = True
            continue
        if mode == "batch":
            effs = None
            ok = _fusable(term) and isinstance(eff0, Stream)
        else:
            effs = [p[j][1] for p in plans]
            srcs = [stream_of(e) for e in effs]
            ok = _fusable(term) and all(sr is not None for sr in srcs)
        if ok:
            if mode == "batch":
                base, gamma = stream_keys(eff0.seed_sequence, eff0.index + np.arange(T))
            else:
                kk = [stream_keys(sr[0], sr[1]) for sr in srcs]
                base = np.array([k[0] for k in kk], np.uint64)
                gamma = np.array([k[1] for k in kk], np.uint64)
            fused.append(_fused_term(term, which, ts, np.asarray(base, np.uint64), np.asarray(gamma, np.uint64)))
            continue
        if rows is None:
            rows = np.zeros((T, N))
        for i in range(T):
            e = Stream(eff0.seed_sequence, eff0.index + i) if mode == "batch" else effs[i]
            rows[i] += term.sample(N, ts, e)
    if rows is not None:
        if has_det:
            rows += det[None, :]
        return 2, _to_blocks(rows, T, nb)
    if has_det:
        return 1, np.ascontiguousarray(det[:, None])
    return 0, np.zeros((1, 1))


def _kid(seeds, i: int, which: int, mode: str):
    """The seed trajectory ``i`` gives signal ``which``: as ``simulate_obdvsc(seed=seed_i)`` does."""
    from .signals import Stream, spawn_seed

    s = Stream(seeds, i) if mode == "batch" else seeds[i]
    return spawn_seed(s, 2)[which]


def _run_blocks(kern, nb: int, args: tuple, threads: int | None) -> None:
    """Split the ``nb`` blocks of BLOCK trajectories over threads (the kernel is nogil)."""
    threads = max(1, min(int(threads), nb))
    if threads == 1:
        kern(0, nb, *args)
        return
    from concurrent.futures import ThreadPoolExecutor

    # interleaved chunks so that a slow (diverging, early-stopping) region does not idle a thread
    chunk = max(1, min(64, nb // (4 * threads) or 1))
    bounds = [(b, min(nb, b + chunk)) for b in range(0, nb, chunk)]
    with ThreadPoolExecutor(max_workers=threads) as ex:
        list(ex.map(lambda ab: kern(ab[0], ab[1], *args), bounds))


def simulate_batch(
    plant: Any,
    observer: Observer,
    controller: DvscController,
    *,
    n_steps: int,
    ts: float | None = None,
    n_traj: int | None = None,
    reference: ReferenceModel | None = None,
    setpoint: Any = 0.0,
    disturbance: Any = None,
    sensor_noise: Any = None,
    seeds: Any = None,
    x0: Any = None,
    xi0: Any = None,
    xd0: Any = None,
    feedforward: bool = True,
    loop: Literal["tracking", "error"] = "tracking",
    record: Literal["none", "outputs", "states"] = "outputs",
    metric_start: float = 0.0,
    tpi: float | None = None,
    flush: float = DEFAULT_FLUSH,
    threads: int | None = None,
) -> BatchResult:
    """Run many OBDVSC trajectories in one compiled, parallel call.

    Trajectories may differ in initial conditions (``x0``, ``xi0``, ``xd0``:
    (n,) shared or (n_traj, n)), set points (scalar, (n_steps,), (n_traj,)
    or (n_traj, n_steps)), disturbance realizations and plant matrices
    (``plant`` a list of equal-size plants). Each trajectory follows exactly
    the step order of :func:`simulate_obdvsc` and agrees with it to rounding.

    Seeds: :class:`WhiteNoise` and :class:`ShapedNoise` terms are drawn and
    filtered *inside* the kernel, one counter-based Gaussian stream per
    trajectory and term (:mod:`dvsc.simulate._rng`: SplitMix64 + ziggurat;
    no noise array is materialised). ``seeds`` an int (or SeedSequence,
    Generator, None) is *batch seeding*: trajectory ``i`` draws exactly the
    numbers of ``simulate_obdvsc(..., seed=Stream(seeds, i))``
    (:class:`dvsc.simulate.signals.Stream`; ``Stream(s, 0)`` is ``s``).
    ``seeds`` a sequence (one per trajectory) makes trajectory ``i`` draw
    those of ``simulate_obdvsc(..., seed=seeds[i])``. Either way the
    reference loop (``method="reference"``, numpy draws of the same
    streams) agrees with the batch to rounding, runs repeat bit for bit,
    and the result does not depend on the thread count. Other random
    signals (and numpy Generators given per trajectory) are sampled in
    Python per trajectory and passed as arrays.

    Memory: ``record="outputs"`` holds 4 x n_traj x n_steps floats (1.3 GB
    for 2e4 x 2e3) plus a copy when unblocking; use ``record="none"`` and the
    in-kernel ``summary`` for large batches.

    ``record``: ``"none"`` keeps final states and the in-kernel ``summary``
    metrics only; ``"outputs"`` adds y, u, S_hat, d_hat (n_traj, n_steps);
    ``"states"`` adds x and xi (n_traj, n_steps + 1, n). ``loop="error"``
    feeds the observer ``y - r`` with ``x_d = 0`` (Figures 4.3 / 5.6).

    ``threads``: worker threads (default: numba's thread count, i.e. the
    cores); the compiled kernel releases the GIL, and blocks of
    :data:`dvsc.simulate._codegen.BLOCK` trajectories are shared out between the threads.

    Raises
    ------
    SimulationError
        A state became non-finite; the message names the first such trajectory and step.
    """
    p0, Ap, Bp, Cp, dt = _plants(plant, n_traj)
    L = LoopArrays(p0, observer, controller, feedforward=bool(feedforward))
    if ts is None:
        if dt is None:
            raise InputError("ts must be given (or pass the plant as a discrete control.StateSpace)")
        ts = dt
    ts = as_positive(ts, "ts")
    if isinstance(n_steps, bool) or not isinstance(n_steps, (int, np.integer)) or n_steps < 1:
        raise InputError(f"n_steps must be a positive int; got {n_steps!r}")
    N = int(n_steps)
    cands = [Ap.shape[0]]
    for a in (x0, xi0):
        if a is not None and np.ndim(a) == 2:
            cands.append(np.shape(a)[0])
    if isinstance(seeds, (list, tuple, np.ndarray)):
        cands.append(len(seeds))
    if n_traj is None:
        T = max(cands)
    else:
        T = int(n_traj)
    if T < 1:
        raise InputError(f"n_traj must be >= 1; got {T}")
    if Ap.shape[0] not in (1, T):
        raise DimensionError(f"{Ap.shape[0]} plants given for {T} trajectories")
    if loop not in ("tracking", "error"):
        raise InputError(f"loop must be 'tracking' or 'error'; got {loop!r}")
    if record not in ("none", "outputs", "states"):
        raise InputError(f"record must be 'none', 'outputs' or 'states'; got {record!r}")
    flush = as_scalar(flush, "flush")
    k0 = int(np.ceil(as_scalar(metric_start, "metric_start") / ts - 1e-9))

    from ._codegen import BLOCK

    if threads is None:
        import numba

        threads = int(numba.config.NUMBA_NUM_THREADS)
    BL = BLOCK
    nb = (T + BL - 1) // BL
    mode, sd = _seeds(seeds, T)
    fused: list = []
    d_kind, D = _signal_blocks(disturbance, N, ts, T, nb, mode, sd, 0, "disturbance", fused)
    v_kind, V = _signal_blocks(sensor_noise, N, ts, T, nb, mode, sd, 1, "sensor_noise", fused)
    r = _time_major(setpoint, T, N, "setpoint")
    r_kind = 0 if not np.any(r != 0) else (1 if r.shape[1] == 1 else 2)
    Rm = _to_blocks(np.ascontiguousarray(r.T), T, nb) if r_kind == 2 else (r if r_kind == 1 else np.zeros((1, 1)))
    if reference is not None:
        if reference.A_ref.shape[0] != L.nc:
            raise DimensionError(f"reference model has {reference.A_ref.shape[0]} states; controller has {L.nc}")
        xd_mode, Aref, Bref = 1, np.ascontiguousarray(reference.A_ref), np.ascontiguousarray(reference.B_ref)
    else:
        xd_mode, Aref, Bref = 0, np.zeros((L.nc, L.nc)), np.zeros(L.nc)
    if loop == "error":
        xd_mode = 0
        if r_kind:
            # the observer sees y + v - r
            if v_kind == 2 or r_kind == 2:
                Vb = V if v_kind == 2 else (np.broadcast_to(V[None, :, :], (nb, N, BL)) if v_kind == 1 else 0.0)
                Rb = Rm if r_kind == 2 else np.broadcast_to(Rm[None, :, :], (nb, N, BL))
                V, v_kind = np.ascontiguousarray(Vb - Rb), 2
            else:
                V, v_kind = np.ascontiguousarray((V if v_kind else 0.0) - Rm), 1
    elif reference is None and r_kind:
        raise InputError("a nonzero setpoint needs a reference model (reference=) or loop='error'")
    x0a = _per_traj(x0, T, L.n, "x0")
    xi0a = _per_traj(xi0, T, L.m, "xi0")
    xd0a = _per_traj(xd0, T, L.nc, "xd0") if xd0 is not None else np.zeros((1, L.nc))

    rec = {"none": 0, "outputs": 1, "states": 2}[record]
    from ._codegen import Structure, const_vector, get_kernel

    per_plant = Ap.shape[0] > 1
    cst, masks = const_vector(L, Aref, Bref, per_plant=per_plant, noise=[f.consts for f in fused])
    S = Structure(n=L.n, m=L.m, nc=L.nc, per_plant=per_plant, xd_mode=xd_mode, d_kind=d_kind, v_kind=v_kind,
                  r_kind=r_kind, sgn=bool(L.sgn), record=rec, single=False, nz=masks,
                  noise=tuple((f.target, f.nf, f.nw, f.off) for f in fused))
    kern = get_kernel(S)
    pad = np.minimum(np.arange(nb * BL), T - 1)  # padded lanes repeat the last trajectory

    def blocks_rows(a):  # (T, rows) -> (nb, rows, BL)
        return np.ascontiguousarray(a[pad].reshape(nb, BL, -1).transpose(0, 2, 1))

    osum = L.n + L.m + L.nc
    nzr = osum + 7 + sum(f.nf for f in fused) + sum(f.nw for f in fused) + 2 * bool(fused)  # + scratch rows: normals, noise outputs
    Zt = np.zeros((T, nzr))
    Zt[:, :L.n] = x0a
    Zt[:, L.n:L.n + L.m] = xi0a
    if xd_mode:
        Zt[:, L.n + L.m:L.n + L.m + L.nc] = np.broadcast_to(xd0a, (T, L.nc))
    Zt[:, osum + 6] = -1.0
    row = osum + 7
    for f in fused:
        Zt[:, row:row + f.nf] = f.f0
        row += f.nf
    Z = blocks_rows(Zt)
    if fused:
        KEY = np.empty((nb, 2 * len(fused), BL), np.uint64)
        for q, f in enumerate(fused):
            KEY[:, 2 * q] = f.base[pad].reshape(nb, BL)
            KEY[:, 2 * q + 1] = f.gamma[pad].reshape(nb, BL)
    else:
        KEY = np.zeros((1, 1, 1), np.uint64)
    d_fused = any(f.target == 0 for f in fused)
    PM = blocks_rows(np.concatenate([Ap.reshape(T, -1), Bp, Cp], axis=1)) if per_plant else np.zeros((1, 1, 1))
    Rm = np.ascontiguousarray(Rm)
    shp = (nb, N, BL) if rec >= 1 else (1, 1, 1)
    o_y, o_u, o_sh, o_dh = (np.empty(shp) for _ in range(4))
    o_d = np.empty(shp) if d_fused else np.empty((1, 1, 1))
    if rec >= 2:
        o_x = np.empty((nb, N + 1, L.n + L.m, BL))
        o_x[:, 0] = Z[:, :L.n + L.m]
    else:
        o_x = np.empty((1, 1, 1, 1))
    status_b = np.full((nb, BL), -1, np.int64)
    args = (cst, PM, Z, Rm, D, V, KEY, o_y, o_u, o_sh, o_dh, o_d, o_x, status_b, N, k0, flush)
    _run_blocks(kern, nb, args, threads)
    Zt = Z.transpose(0, 2, 1).reshape(nb * BL, nzr)[:T]
    xf, xif = Zt[:, :L.n].copy(), Zt[:, L.n:L.n + L.m].copy()
    summ = Zt[:, osum:osum + 7]
    status = status_b.reshape(-1)[:T]

    def unblock(a):  # (nb, N, BL) -> (T, N)
        return a.transpose(0, 2, 1).reshape(nb * BL, a.shape[1])[:T]

    badt = np.flatnonzero(status >= 0)
    if badt.size:
        t = int(badt[0])
        raise SimulationError(
            f"non-finite state in trajectory {t} at step {int(status[t])} "
            f"({badt.size} trajectory(ies) failed; first listed)")
    cnt = max(N - k0, 1)
    summary = {
        "rms": np.sqrt(summ[:, 0] / cnt),
        "max_abs_error": summ[:, 1].copy(),
        "rms_u": np.sqrt(summ[:, 2] / cnt),
        "peak_u": summ[:, 3].copy(),
        "fraction_outside": summ[:, 4] / cnt,
        "reaching_violations": summ[:, 5].astype(np.int64),
    }
    kw: dict = {}
    if rec >= 1:
        kw.update(y=unblock(o_y), u=unblock(o_u), s_hat=unblock(o_sh), d_hat=unblock(o_dh),
                  d=(unblock(o_d) if d_fused else unblock(D) if d_kind == 2 else
                     (np.broadcast_to(D, (N, T)).T if d_kind == 1 else None)),
                  r=np.broadcast_to(r, (N, T)).T)
    if rec >= 2:
        ox = o_x.transpose(0, 3, 1, 2).reshape(nb * BL, N + 1, L.n + L.m)[:T]
        kw.update(x=ox[:, :, :L.n], xi=ox[:, :, L.n:])
    return BatchResult(ts=ts, phi=L.phi, n_x=L.n_x, x_final=xf, xi_final=xif, summary=summary, tpi=tpi,
                       info={"n_steps": N, "metric_start_step": k0, "loop": loop, "seeding": mode,
                             "flush": flush}, **kw)
