"""Many closed-loop runs in one call: :func:`simulate_batch` (compiled, parallel over trajectories)."""

from __future__ import annotations

import os
from typing import Any, Literal

import numpy as np

from .._validate import as_matrix, positive_int
from ..errors import DimensionError, InputError, SimulationError
from . import engine
from ._prepare import check_loop, check_memory, check_steps, check_ts, merge, recording_of
from .assemble import LoopParts, assemble, fused_terms
from .closed_loop import simulate_loop
from .config import DEFAULT_FLUSH, Disturbances, LoopStructure, Recording
from .inputs import Channel, SeedPlan, plan_setpoint, plan_signal, seed_plan
from .loop import Observer, Plant, as_plant
from .results import BatchResult
from .trajectory import ReferenceModel

__all__ = ["simulate_batch"]

#: A ``metric_start`` given in seconds selects the sample it names although ``t / ts`` rounds.
_START_SLACK = 1e-9
#: The series ``record="outputs"`` keeps (the earlier default).
OUTPUTS = ("y", "u", "s_hat", "d_hat", "d")
_SUMMARY = ("rms", "max_abs_error", "rms_u", "peak_u", "fraction_outside", "reaching_violations", "pes_mean",
            "three_sigma_pes")


def _plants(plant: Any, ts: float | None) -> tuple[list[Plant], float | None]:
    """One plant (shared) or a list of plants of equal size."""
    if isinstance(plant, list) or (isinstance(plant, tuple) and plant and isinstance(plant[0], Plant)):
        if not plant:
            raise InputError("plant list is empty")
        ps = [as_plant(p, ts=ts)[0] for p in plant]
        n, rate = ps[0].n, ps[0].rate
        for i, p in enumerate(ps):
            if p.n != n:
                raise DimensionError(f"plant {i} has {p.n} states; plant 0 has {n} (all must be the same size)")
            if p.rate != rate:
                raise DimensionError(f"plant {i} has rate {p.rate}; plant 0 has rate {rate}")
        return ps, next((p.dt for p in ps if p.dt is not None), None)
    p, dt = as_plant(plant, ts=ts)
    return [p], dt


def _per_traj(x: Any, T: int, width: int, name: str) -> np.ndarray:
    if x is None:
        return np.zeros((T, width))
    a = as_matrix(x, name)  # 1-D -> one row; text, complex, non-finite refused
    if a.shape[1] != width or a.shape[0] not in (1, T):
        raise DimensionError(f"{name} must be ({width},) or ({T}, {width}); got {np.shape(x)}")
    return np.ascontiguousarray(np.broadcast_to(a, (T, width)))


def _n_traj(n_traj: Any, plants: list, st: LoopStructure, seeds: Any) -> int:
    cands = [len(plants)]
    for a in (st.x0, st.xi0):
        if a is not None and np.ndim(a) == 2:
            cands.append(np.shape(a)[0])
    if isinstance(seeds, (list, tuple, np.ndarray)):
        cands.append(len(seeds))
    if n_traj is None:
        return max(cands)
    return positive_int(n_traj, "n_traj")


def _recording(record: Any, recording: Recording | None) -> Recording:
    if recording is not None:
        if record != "outputs":
            raise InputError("give record inside recording= or as a keyword, not both")
        if not isinstance(recording, Recording):
            raise InputError(f"recording must be a dvsc.simulate.Recording; got {type(recording).__name__}")
        return recording
    if record not in ("none", "outputs", "states"):
        raise InputError(f"record must be 'none', 'outputs' or 'states'; got {record!r}")
    return Recording(series=() if record == "none" else OUTPUTS, states=record == "states")


def simulate_batch(
    plant: Any,
    observer: Observer | None,
    controller: Any,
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
    structure: LoopStructure | None = None,
    disturbances: Disturbances | None = None,
    recording: Recording | None = None,
    method: Literal["kernel", "reference"] = "kernel",
    memory_limit: float | None = None,
) -> BatchResult:
    """Run many closed-loop trajectories (DVSC or linear controller) in one compiled, parallel call.

    Trajectories may differ in initial conditions (``x0``, ``xi0``, ``xd0``:
    (n,) shared or (n_traj, n)), set points (scalar, (n_steps,), (n_traj,)
    or (n_traj, n_steps)), disturbance realizations (a Disturbance, one per
    trajectory, or arrays (n_steps,) / (n_traj, n_steps)) and plant matrices
    (``plant`` a list of equal-size plants). Each trajectory follows exactly
    the step of :func:`simulate_loop` and agrees with it to rounding.

    Parameters
    ----------
    plant : Plant, tuple, StateSpace, or a list of them
    observer : Observer or None
        ``None`` with a :class:`LinearController`.
    controller : DvscController or LinearController
    n_steps, ts, tpi, method, memory_limit
        As :func:`simulate_loop`; ``method="reference"`` runs the numpy
        reference loop once per trajectory (slow; for tests and doctests).
    n_traj : int, optional
        Default: the number of plants, initial conditions or seeds given.
    reference, setpoint, x0, xi0, xd0, feedforward, loop, flush
        Shorthands for :class:`LoopStructure` fields (or pass ``structure=``).
    disturbance, sensor_noise
        Shorthands for ``Disturbances(input=..., sensor=...)``.
    seeds : int, SeedSequence, Generator, None, or one seed per trajectory
        An int (or SeedSequence, Generator, None) is *batch seeding*:
        trajectory ``i`` draws exactly the numbers of
        ``simulate_obdvsc(..., seed=Stream(seeds, i))``
        (:class:`~dvsc.simulate.Stream`; ``Stream(s, 0)`` is ``s``). A
        sequence makes trajectory ``i`` draw those of ``seed=seeds[i]``.
        :class:`WhiteNoise` and :class:`ShapedNoise` terms are drawn and
        filtered inside the kernel (counter-based streams, no noise array);
        runs repeat bit for bit and do not depend on the thread count.
    record : {"none", "outputs", "states"}
        ``"none"``: final states and the in-kernel ``summary`` only;
        ``"outputs"``: also y, u, S_hat, d_hat, d (n_traj, n_steps);
        ``"states"``: also x and xi (n_traj, n_steps + 1, n). Or pass
        ``recording=Recording(series=..., states=...)`` for any selection.
    metric_start : float
        The summary metrics use steps with ``t >= metric_start`` (s).
    threads : int, optional
        Worker threads (default: ``NUMBA_NUM_THREADS`` or the usable cores);
        blocks of 64 trajectories are shared out between them.
    structure, disturbances, recording
        The option objects (:class:`LoopStructure`, :class:`Disturbances`,
        :class:`Recording`); their shorthands above must then be left at their defaults.

    Returns
    -------
    BatchResult

    Raises
    ------
    InputError, DimensionError
        Bad arguments, or a memory estimate above the limit.
    SimulationError
        A state became non-finite; the message names the first such trajectory and step.

    Examples
    --------
    >>> from dvsc.simulate import DvscController, Observer, WhiteNoise
    >>> A, B, C = [[1.0, 0.01], [0.0, 1.0]], [5e-5, 0.01], [1.0, 0.0]
    >>> ctl = DvscController(A, B, [10.0, 1.0], K=0.025, phi=0.05)
    >>> obs = Observer.plant(A, B, C, [1.0, 20.0])
    >>> b = simulate_batch((A, B, C), obs, ctl, n_steps=40, ts=0.01, n_traj=3, disturbance=WhiteNoise(0.01),
    ...                    seeds=7, method="reference")
    >>> b.summary["rms"].shape
    (3,)
    """
    st = merge(structure, LoopStructure, "structure", {
        "loop": ("kind", loop, "tracking"), "feedforward": ("feedforward", feedforward, True),
        "reference": ("reference", reference, None), "setpoint": ("setpoint", setpoint, 0.0),
        "x0": ("x0", x0, None), "xi0": ("xi0", xi0, None), "xd0": ("xd0", xd0, None),
        "flush": ("flush", flush, DEFAULT_FLUSH)})
    dist = merge(disturbances, Disturbances, "disturbances", {
        "disturbance": ("input", disturbance, None), "sensor_noise": ("sensor", sensor_noise, None)})
    rec = _recording(record, recording)
    if metric_start != 0.0:
        rec = Recording(rec.series, rec.states, metric_start)
    if seeds is not None and dist.seed is not None:
        raise InputError("give seeds= or disturbances.seed, not both")
    seeds = dist.seed if seeds is None else seeds
    if method not in ("kernel", "reference"):
        raise InputError(f"method must be 'kernel' or 'reference'; got {method!r}")
    plants, dt = _plants(plant, ts)
    ts = check_ts(ts, dt, controller, st)
    N = check_steps(n_steps)
    T = _n_traj(n_traj, plants, st, seeds)
    if len(plants) not in (1, T):
        raise DimensionError(f"{len(plants)} plants given for {T} trajectories")
    parts = LoopParts(plants[0], controller, observer, st)
    check_loop(parts, st, dist, N, batch=True)
    names = recording_of(rec, parts.dvsc, plants[0].n, controller.n if parts.dvsc else 0)
    nc_est = (observer.m + (controller.n if st.reference is not None else 0)) if parts.dvsc else controller.order
    lane_signals = sum(1 for s in (dist.input, dist.output, dist.sensor) if s is not None and not getattr(s, "random", False))
    check_memory(T=T, N=N, series=len(names), state_width=plants[0].n + nc_est, record_states=rec.states,
                 signals=lane_signals + (1 if np.ndim(st.setpoint) == 2 else 0), limit=memory_limit)
    plan = seed_plan(seeds, T)
    k0 = int(np.ceil(rec.metric_start / ts - _START_SLACK))
    if method == "reference":
        return _reference(plants, parts, st, dist, plan, names, rec, N, T, ts, tpi, k0)
    threads = int(os.environ.get("NUMBA_NUM_THREADS", len(os.sched_getaffinity(0)))) if threads is None else threads
    return _kernel(plants, parts, st, dist, plan, names, rec, N, T, ts, tpi, k0, int(threads))


def _lane(ch: Channel, i: int, N: int) -> Any:
    if ch.lanes is not None:
        return ch.lanes[i] + (0.0 if ch.shared is None else ch.shared)
    return ch.shared


def _reference(plants, parts, st, dist, plan: SeedPlan, names, rec, N, T, ts, tpi, k0) -> BatchResult:
    """Trajectory by trajectory with the numpy reference loop (the specification of the kernel)."""
    x0 = _per_traj(st.x0, T, plants[0].n, "x0")
    m = parts.observer.m if parts.dvsc else parts.controller.order
    xi0 = _per_traj(st.xi0, T, m, "xi0") if m else np.zeros((T, 0))
    xd0 = _per_traj(st.xd0, T, parts.controller.n, "xd0") if parts.dvsc else None
    rk, rv = plan_setpoint(st.setpoint, N, T)
    sigs = {}
    for tag, sig, kw in (("input", dist.input, {"rate": dist.input_rate}), ("output", dist.output,
                         {"decimate": dist.output_rate}), ("sensor", dist.sensor, {})):
        tgt = {"input": "d", "output": "o", "sensor": "v"}[tag]
        sigs[tag] = plan_signal(sig, N, ts, T, plan, tgt, tag, fuse=False, **kw)
    runs = []
    for i in range(T):
        r_i = {"zero": 0.0, "const": rv, "shared": rv, "lane_const": rv[i] if rk == "lane_const" else rv,
               "lanes": rv[i] if rk == "lanes" else rv}[rk]
        sti = LoopStructure(st.kind, st.feedforward, st.reference, r_i, None, x0[i], xi0[i],
                            None if xd0 is None else xd0[i], st.actuator_block, st.sensor_block,
                            st.observer_input, st.flush)
        di = Disturbances(_lane(sigs["input"], i, N), _lane(sigs["output"], i, N), _lane(sigs["sensor"], i, N))
        if dist.input_rate > 1 and di.input is not None:
            di = Disturbances(np.ravel(di.input), di.output, di.sensor, input_rate=dist.input_rate)
        runs.append(simulate_loop(plants[i if len(plants) > 1 else 0], parts.controller, observer=parts.observer,
                                  n_steps=N, ts=ts, structure=sti, disturbances=di, method="reference"))
    cnt = max(N - k0, 1)
    summ = {k: np.zeros(T) for k in _SUMMARY}
    for i, r in enumerate(runs):
        e, u, pes = r.error[k0:], r.u[k0:], r.pes[k0:]
        summ["rms"][i] = np.sqrt(np.sum(e * e) / cnt)
        summ["max_abs_error"][i] = np.max(np.abs(e)) if e.size else 0.0
        summ["rms_u"][i] = np.sqrt(np.sum(u * u) / cnt)
        summ["peak_u"][i] = np.max(np.abs(u)) if u.size else 0.0
        summ["pes_mean"][i] = np.sum(pes) / cnt
        summ["three_sigma_pes"][i] = 3.0 * np.sqrt(max(np.sum(pes * pes) / cnt - summ["pes_mean"][i] ** 2, 0.0))
        if r.s_hat is not None:
            a = np.abs(r.s_hat)
            summ["fraction_outside"][i] = np.sum(a[k0:] > r.phi) / cnt
            bad = (a[:-1] > r.phi) & ~(a[1:] < a[:-1])
            summ["reaching_violations"][i] = np.sum(bad[max(k0 - 1, 0):])
    summ["reaching_violations"] = summ["reaching_violations"].astype(np.int64)
    kw = {nm: np.array([getattr(r, nm) for r in runs]) for nm in names}
    if rec.states:
        kw.update(x=np.array([r.x for r in runs]), xi=np.array([r.xi for r in runs]))
    if names:
        kw["r"] = np.array([r.r for r in runs])
    return BatchResult(ts=ts, phi=parts.controller.phi if parts.dvsc else None, n_x=runs[0].n_x,
                       x_final=np.array([r.x[-1] for r in runs]), xi_final=np.array([r.xi[-1] for r in runs]),
                       summary=summ, tpi=tpi, info={"n_steps": N, "metric_start_step": k0, "loop": st.kind,
                                                    "seeding": plan.mode, "flush": st.flush, "method": "reference"},
                       **kw)


def _plant_stacks(plants: list, p, rate: int, d_empty: bool, dvsc_g) -> tuple:
    PC = np.array([np.vstack([q.C] + ([dvsc_g] if p.npx > 1 else [])) for q in plants])
    Ap = np.array([q.A for q in plants])
    if rate == 1 or d_empty:
        PB = np.array([q.B[None, :] for q in plants])
    else:
        PB = np.array([np.vstack([q.B[None, :], q.B_sub]) for q in plants])
    return PC, Ap, PB


def _kernel(plants, parts, st, dist, plan, names, rec, N, T, ts, tpi, k0, threads) -> BatchResult:
    P0 = plants[0]
    rate = dist.input_rate
    d = plan_signal(dist.input, N, ts, T, plan, "d", "disturbance", rate=rate)
    o = plan_signal(dist.output, N, ts, T, plan, "o", "output disturbance", decimate=dist.output_rate)
    v = plan_signal(dist.sensor, N, ts, T, plan, "v", "sensor_noise")
    r_plan = plan_setpoint(st.setpoint, N, T)
    if parts.dvsc and st.kind == "tracking" and st.reference is None and r_plan[0] != "zero":
        raise InputError("a nonzero setpoint needs a reference model (reference=) or loop='error'")
    p = assemble(parts, d, o, v, r_plan, xd_given=False, rate=rate)
    chans = {"d": d, "o": o, "v": v}

    def column(nm: str, lanes: bool) -> np.ndarray:
        tag, _, j = nm.partition("[")
        j = int(j[:-1]) if j else 0
        if tag == "r":
            return r_plan[1]
        a = chans[tag].lanes if lanes else chans[tag].shared
        return a[..., j] if a.ndim == (3 if lanes else 2) else a

    INS = np.stack([column(nm, False) for nm in p.shared_inputs], axis=1) if p.nis else None
    INL = np.stack([column(nm, True) for nm in p.lane_inputs], axis=2) if p.nil else None
    LC = np.stack([r_plan[1]], axis=1) if p.nlc else None
    fused = fused_terms(d, o, v)
    KEY = np.stack([w for f in fused for w in (f.base, f.gamma)], axis=1) if fused else np.zeros((T, 0), np.uint64)
    z0 = np.zeros((T, p.n + p.nc))
    z0[:, :p.n] = _per_traj(st.x0, T, P0.n, "x0")
    sl = p.states
    ctl_sl = sl.get("xi", sl.get("xk"))
    if ctl_sl is not None:
        z0[:, p.n + ctl_sl.start:p.n + ctl_sl.stop] = _per_traj(st.xi0, T, ctl_sl.stop - ctl_sl.start, "xi0")
    if "xd" in sl:
        z0[:, p.n + sl["xd"].start:p.n + sl["xd"].stop] = _per_traj(st.xd0, T, parts.controller.n, "xd0")
    for tag, ch in chans.items():
        for q, f in enumerate(ch.fused):
            if f.nf:
                s = sl[f"f_{tag}{q}"]
                z0[:, p.n + s.start:p.n + s.stop] = f.f0
    stacks = _plant_stacks(plants, p, rate, d.empty, parts.controller.G if parts.dvsc else None) \
        if len(plants) > 1 else None
    phi = parts.controller.phi if parts.dvsc else np.inf
    res = engine.run_batch(p, T, stacks, INS, INL, LC, KEY, z0, names, rec.states, N, k0, st.flush, phi, threads)
    bad = np.flatnonzero(res.status >= 0)
    if bad.size:
        t = int(bad[0])
        raise SimulationError(f"non-finite state in trajectory {t} at step {int(res.status[t])} "
                              f"({bad.size} trajectory(ies) failed; first listed)")
    S = res.summary
    cnt = max(N - k0, 1)
    mean = S[:, 7] / cnt
    summary = {"rms": np.sqrt(S[:, 0] / cnt), "max_abs_error": S[:, 1].copy(), "rms_u": np.sqrt(S[:, 2] / cnt),
               "peak_u": S[:, 3].copy(), "fraction_outside": S[:, 4] / cnt,
               "reaching_violations": S[:, 5].astype(np.int64), "pes_mean": mean,
               "three_sigma_pes": 3.0 * np.sqrt(np.maximum(S[:, 8] / cnt - mean * mean, 0.0))}
    kw: dict = dict(res.series)
    if names:
        rk, rv = r_plan
        kw["r"] = {"zero": lambda: np.zeros((T, N)), "const": lambda: np.full((T, N), rv),
                   "shared": lambda: np.broadcast_to(rv, (T, N)), "lane_const": lambda: np.broadcast_to(rv[:, None], (T, N)),
                   "lanes": lambda: rv}[rk]()
    if rec.states:
        kw.update(x=res.Z[:, :, :p.n], xi=res.Z[:, :, p.n + ctl_sl.start:p.n + ctl_sl.stop] if ctl_sl else None)
    xf = res.z_final
    return BatchResult(ts=ts, phi=parts.controller.phi if parts.dvsc else None,
                       n_x=parts.observer.n_x if parts.dvsc else 0, x_final=xf[:, :p.n].copy(),
                       xi_final=xf[:, p.n + ctl_sl.start:p.n + ctl_sl.stop].copy() if ctl_sl else np.zeros((T, 0)),
                       summary=summary, tpi=tpi,
                       info={"n_steps": N, "metric_start_step": k0, "loop": st.kind, "seeding": plan.mode,
                             "flush": st.flush, "kernel": res.kind}, **kw)
