"""One closed-loop run: :func:`simulate_loop` (any controller) and :func:`simulate_obdvsc` (Figure 2.8).

Signals and signs
-----------------
Per controller step ``k`` (time ``k ts``), in this order::

    y(k)      = C x(k)                         plant output (true position)
    p(k)      = y(k) + o(k)                    position with the output disturbance o (RRO, NRRO, flutter)
    m(k)      = p(k) + v(k)                    measured position, v = sensor noise
    m_f(k)    = sensor_block(m)(k)             (identity without a sensor block)
    pes(k)    = r(k) - m(k)                    position error signal as measured;  pes_true = r - p
    DVSC (eqs. 2.28, 2.33):
      y_meas  = m_f (tracking loop) or m_f - r (error loop, Figures 4.3 / 5.6)
      x_hat   = xi[:n_x],  d_hat = d_row xi,  S_hat = G (x_d(k) - x_hat)
      u_c     = (G (I - A) x_hat + G (x_d(k+1) - x_d(k)) + K sat(S_hat / phi)) / (G B)
      u_law   = u_c - d_hat (feedforward) or u_c
      xi(k+1) = (Ao - Ho Co) xi + Bo u_obs + Ho y_meas,  u_obs = u (default) or u_law
      current-form observer (eqs. 3.22-3.23): x_est = xi + Mo (y_meas - Co xi) replaces xi in
                x_hat and d_hat, and xi(k+1) = Ao x_est + Bo u_obs (xi, recorded, is the prediction)
      x_d(k+1)= A_ref x_d + B_ref r               (reference model, listings A.1 / C.2)
    linear controller:  e = r - m_f;  z(k+1) = Ak z + Bk e;  u_law = Ck z + Dk e  (y_meas = m_f)
    u(k)      = actuator_block(u_law)(k)       applied plant input (identity without a block)
    x(k+1)    = A x + B (u + d(k))             d = input disturbance (force noise, bias)
              = A x + B u + sum_j B_j d_j(k)   with N sub-samples per period, each held over
                                               ts/N: B_j = Af^(N-1-j) Bf (Plant.multirate)
    s(k)      = G (x_d(k) - x(k))              true sliding variable (when plant and model match)

Output-side sequences given at N times the controller rate are sampled at
the controller instants (every N-th value). All signals are scalars (single
input, single output).

Every state whose magnitude falls below ``flush`` (default 1e-280) is set
to zero after each step. This is far below any physical signal of the thesis
models (positions ~1e-7 in, largest state ~1e10) and keeps regulation runs
out of subnormal arithmetic, which is 10-100x slower on x86 and in which a
decaying state can get stuck at the smallest subnormal instead of reaching 0.
``flush=0`` turns it off.
"""

from __future__ import annotations

from typing import Any, Literal

import numpy as np

from .._validate import as_vector
from ..errors import DimensionError, InputError, SimulationError
from . import engine
from ._prepare import check_loop, check_memory, check_steps, check_ts, initial_controller_state, merge, recording_of
from .assemble import LoopParts, assemble, fused_terms
from .config import DEFAULT_FLUSH, Disturbances, LoopStructure, Recording
from .inputs import Channel, plan_setpoint, plan_signal, seed_plan
from .loop import Observer, as_plant
from .reference import ReferenceSignals, reference_loop
from .results import SimulationResult, _LazyTimes
from .trajectory import ReferenceModel

__all__ = ["simulate_loop", "simulate_obdvsc", "DEFAULT_FLUSH"]


def _setpoint_array(setpoint: Any, N: int) -> np.ndarray:
    r = np.asarray(setpoint)
    if r.ndim == 0:
        as_vector(setpoint, "setpoint")  # text, bool, complex refused
        # a constant set point: a read-only broadcast view (no 8 n bytes to write)
        return np.broadcast_to(np.array(float(r)), (N,))
    r = as_vector(r, "setpoint")
    if r.size != N:
        raise InputError(f"setpoint must be a scalar or have n_steps = {N} entries; got {r.size}")
    return r


def _signals_count(dist: Disturbances) -> int:
    return sum(dist.input_rate if s is dist.input else (dist.output_rate if s is dist.output else 1)
               for s in (dist.input, dist.output, dist.sensor) if s is not None)


def _desired_states(parts: LoopParts, st: LoopStructure, r: np.ndarray, N: int):
    """``(x_d array or None, given?)``: the explicit ``x_d`` (checked) or None."""
    if not parts.dvsc or st.x_d is None:
        return None
    xd = np.asarray(st.x_d, float)
    if xd.shape != (N + 1, parts.controller.n):
        raise DimensionError(f"x_d must be ({N + 1}, {parts.controller.n}) (n_steps + 1 rows); got {xd.shape}")
    if not np.all(np.isfinite(xd)):
        raise InputError("x_d must be finite")
    return xd


def simulate_loop(plant: Any, controller: Any, *, observer: Observer | None = None, n_steps: int,
                  ts: float | None = None, structure: LoopStructure | None = None,
                  disturbances: Disturbances | None = None, recording: Recording | None = None,
                  method: Literal["kernel", "reference"] = "kernel", tpi: float | None = None,
                  memory_limit: float | None = None) -> SimulationResult:
    """Simulate one closed loop with a DVSC law or a linear controller (conventions: module docstring).

    Parameters
    ----------
    plant : Plant, tuple (A, B, C) or discrete control.StateSpace / TransferFunction
        Simulated plant (may differ from the controller's model).
    controller : DvscController or LinearController
    observer : Observer, optional
        Required with a :class:`DvscController`, refused with a :class:`LinearController`.
    n_steps : int
        Number of controller periods.
    ts : float, optional
        Sample time (s); taken from the plant if it carries one (they must agree).
    structure, disturbances, recording : LoopStructure, Disturbances, Recording, optional
        How the loop is wired, what disturbs it, what is kept (defaults: the plain tracking loop,
        no disturbance, every series and the states).
    method : {"kernel", "reference"}
        Compiled kernel (default) or the numpy reference loop (:mod:`dvsc.simulate.reference`).
    tpi : float, optional
        Tracks per inch, for metrics in tracks.
    memory_limit : float, optional
        Bytes (or a fraction of RAM below 1) this call may allocate; default
        :func:`dvsc.simulate.config.memory_limit`.

    Returns
    -------
    SimulationResult

    Raises
    ------
    InputError, DimensionError
        Bad arguments, inconsistent sizes, or a memory estimate above the limit.
    SimulationError
        A state became non-finite (the message names the step).

    Examples
    --------
    >>> import control
    >>> from dvsc.simulate import LinearController, LoopStructure
    >>> P = control.ss([[1.0, 0.01], [0.0, 1.0]], [[5e-5], [0.01]], [[1.0, 0.0]], [[0.0]], 0.01)
    >>> K = LinearController(control.ss([[0.0]], [[1.0]], [[-2000.0]], [[2400.0]], 0.01))  # PD
    >>> r = simulate_loop(P, K, n_steps=300, structure=LoopStructure(setpoint=1.0), method="reference")
    >>> round(float(r.y[-1]), 6), round(abs(float(r.pes[-1])), 6)
    (1.0, 0.0)
    """
    st = LoopStructure() if structure is None else structure
    dist = Disturbances() if disturbances is None else disturbances
    rec = Recording() if recording is None else recording
    for obj, cls, name in ((st, LoopStructure, "structure"), (dist, Disturbances, "disturbances"),
                           (rec, Recording, "recording")):
        if not isinstance(obj, cls):
            raise InputError(f"{name} must be a dvsc.simulate.{cls.__name__}; got {type(obj).__name__}")
    if method not in ("kernel", "reference"):
        raise InputError(f"method must be 'kernel' or 'reference'; got {method!r}")
    P, dt = as_plant(plant, ts=ts)
    ts = check_ts(ts, dt, controller, st)
    N = check_steps(n_steps)
    parts = LoopParts(P, controller, observer, st)
    check_loop(parts, st, dist, N, batch=False)
    names = recording_of(rec, parts.dvsc, P.n, parts.controller.n if parts.dvsc else 0)
    if method == "reference" and (rec.series != "all" or not rec.states):
        raise InputError("record= and record_states=False need method='kernel'")
    c_width = (parts.observer.m + (parts.controller.n if st.reference is not None else 0)) if parts.dvsc \
        else parts.controller.order
    check_memory(T=1, N=N, series=len(names), state_width=P.n + c_width, record_states=rec.states,
                 signals=_signals_count(dist) + 1, limit=memory_limit)
    r = _setpoint_array(st.setpoint, N)
    xd_given = _desired_states(parts, st, r, N)
    if parts.dvsc and st.kind == "tracking" and xd_given is None and st.reference is None and np.any(r != 0):
        raise InputError("a nonzero setpoint needs a reference model (reference=), x_d=, or loop='error'")
    x0 = np.zeros(P.n) if st.x0 is None else as_vector(st.x0, "x0", size=P.n)
    c0 = initial_controller_state(parts, st.xi0)
    xd0 = np.zeros(parts.controller.n if parts.dvsc else 0) if st.xd0 is None else \
        as_vector(st.xd0, "xd0", size=parts.controller.n)
    seeds = seed_plan([dist.seed], 1)
    fuse = method == "kernel"
    d = plan_signal(dist.input, N, ts, 1, seeds, "d", "disturbance", rate=dist.input_rate, fuse=fuse)
    o = plan_signal(dist.output, N, ts, 1, seeds, "o", "output disturbance", decimate=dist.output_rate, fuse=fuse)
    v = plan_signal(dist.sensor, N, ts, 1, seeds, "v", "sensor_noise", fuse=fuse)
    info = {"method": method, "loop": st.kind, "flush": st.flush, "controller": type(controller).__name__}
    if parts.dvsc:
        info.update(observer=parts.observer.kind, switching=parts.controller.switching)
    if method == "reference":
        return _reference(parts, st, d, o, v, r, xd_given, x0, c0, xd0, N, ts, tpi, info)
    return _kernel(parts, st, d, o, v, r, xd_given, x0, c0, xd0, N, ts, tpi, info, names, rec.states,
                   dist.input_rate)


def _zeros_or(ch: Channel, shape: tuple) -> np.ndarray:
    return np.zeros(shape) if ch.shared is None else ch.shared


def _reference(parts, st, d, o, v, r, xd_given, x0, c0, xd0, N, ts, tpi, info) -> SimulationResult:
    rate = parts.plant.rate if d.shared is not None and d.shared.ndim == 2 else 1
    rfull = np.array(r, float)
    if parts.dvsc:
        if st.kind == "error" or (xd_given is None and st.reference is None):
            xd = np.zeros((N + 1, parts.controller.n))
        elif xd_given is not None:
            xd = xd_given
        else:
            xd = st.reference.generate(rfull, N, xd0)
    else:
        xd = None
    sig = ReferenceSignals(_zeros_or(d, (N, rate) if rate > 1 else (N,)), _zeros_or(o, (N,)), _zeros_or(v, (N,)),
                           rfull, xd)
    out, X, Cst = reference_loop(parts, sig, x0, c0, st.flush)
    return _result(parts, st, out, X, Cst, xd, r, N, ts, tpi, info, None)


def _kernel(parts, st, d, o, v, r, xd_given, x0, c0, xd0, N, ts, tpi, info, names, record_states, rate):
    r_plan = plan_setpoint(r, N, 1)
    p = assemble(parts, d, o, v, r_plan, xd_given=xd_given is not None, rate=rate)
    cols = []
    for nm in p.shared_inputs:
        tag, _, j = nm.partition("[")
        j = int(j[:-1]) if j else 0
        if tag in ("d", "o", "v"):
            a = {"d": d, "o": o, "v": v}[tag].shared
            cols.append(a[:, j] if a.ndim == 2 else a)
        elif tag == "xd":
            cols.append(xd_given[:-1, j])
        elif tag == "xdn":
            cols.append(xd_given[1:, j])
        elif tag == "r":
            cols.append(r_plan[1])
    IN = cols[0].reshape(N, 1) if len(cols) == 1 and cols[0].flags.c_contiguous else (
        np.ascontiguousarray(np.stack(cols, axis=1)) if cols else np.zeros((N, 0)))
    fused = fused_terms(d, o, v)
    KEY = np.array([w for f in fused for w in (f.base[0], f.gamma[0])], np.uint64)
    z0 = np.zeros(p.n + p.nc)
    z0[:p.n] = x0
    sl = p.states
    if parts.dvsc:
        z0[p.n + sl["xi"].start:p.n + sl["xi"].stop] = c0
        if "xd" in sl:
            z0[p.n + sl["xd"].start:p.n + sl["xd"].stop] = xd0
    elif "xk" in sl:
        z0[p.n + sl["xk"].start:p.n + sl["xk"].stop] = c0
    for tag, ch in (("d", d), ("o", o), ("v", v)):
        for q, f in enumerate(ch.fused):
            if f.nf:
                s = sl[f"f_{tag}{q}"]
                z0[p.n + s.start:p.n + s.stop] = f.f0[0]
    res = engine.run_single(p, IN, KEY, z0, names, record_states, N, st.flush)
    if res.status >= 0:
        raise SimulationError(f"non-finite state in trajectory 0 at step {res.status}")
    out = {k: res.series.get(k) for k in ("y", "y_meas", "u", "u_c", "d", "d_hat", "s_hat", "s", "pes", "pes_true")}
    info["kernel"] = res.kind
    if record_states:
        X, Cst = res.Z[:, :p.n], res.Z[:, p.n:]
    else:
        X = Cst = None
        zf = res.z_final
        info["x_final"] = zf[:p.n].copy()
        ctl_sl = sl.get("xi", sl.get("xk"))
        info["xi_final"] = zf[p.n + ctl_sl.start:p.n + ctl_sl.stop].copy() if ctl_sl else np.zeros(0)
    xd = None
    if parts.dvsc and record_states:
        if xd_given is not None:
            xd = xd_given
        elif "xd" in sl:
            xd = Cst[:, sl["xd"]]
        else:
            xd = np.zeros((N + 1, parts.controller.n))
    return _result(parts, st, out, X, Cst, xd, r, N, ts, tpi, info, sl)


def _result(parts, st, out, X, Cst, xd, r, N, ts, tpi, info, slices) -> SimulationResult:
    dvsc = parts.dvsc
    if Cst is not None:
        if slices is None:
            xi = Cst
        else:
            s = slices.get("xi", slices.get("xk"))
            xi = Cst[:, s] if s is not None else np.zeros((N + 1, 0))
    else:
        xi = None
    same = dvsc and parts.plant.n == parts.controller.n
    return SimulationResult(
        t=_LazyTimes(N, ts), y=out["y"], y_meas=out["y_meas"], r=r, u=out["u"], u_c=out["u_c"], d=out["d"],
        d_hat=out["d_hat"] if dvsc else None, s_hat=out["s_hat"] if dvsc else None,
        # the true S = G (x_d - x) exists only when the plant has the model's states
        s=out["s"] if same else None, x=X, xi=xi, x_d=xd, n_x=parts.observer.n_x if dvsc else 0,
        phi=parts.controller.phi if dvsc else None, ts=ts, tpi=tpi, feedforward=st.feedforward, info=info,
        pes=out["pes"], pes_true=out["pes_true"])


def simulate_obdvsc(
    plant: Any,
    observer: Observer,
    controller: Any,
    *,
    n_steps: int,
    ts: float | None = None,
    reference: ReferenceModel | None = None,
    setpoint: Any = 0.0,
    x_d: Any = None,
    disturbance: Any = None,
    sensor_noise: Any = None,
    x0: Any = None,
    xi0: Any = None,
    xd0: Any = None,
    feedforward: bool = True,
    seed: Any = None,
    tpi: float | None = None,
    flush: float = DEFAULT_FLUSH,
    loop: Literal["tracking", "error"] = "tracking",
    method: Literal["kernel", "reference"] = "kernel",
    record_states: bool = True,
    record: Any = "all",
    structure: LoopStructure | None = None,
    disturbances: Disturbances | None = None,
    recording: Recording | None = None,
    memory_limit: float | None = None,
) -> SimulationResult:
    """Simulate the observer-based DVSC loop of Figure 2.8 (eqs. 2.28, 2.33).

    The keywords from ``reference`` to ``record`` are shorthands for fields of
    the three option objects (give either, not both): ``loop``,
    ``feedforward``, ``reference``, ``setpoint``, ``x_d``, ``x0``, ``xi0``,
    ``xd0``, ``flush`` -> :class:`~dvsc.simulate.LoopStructure` (``loop`` is
    its ``kind``); ``disturbance``, ``sensor_noise``, ``seed`` ->
    :class:`~dvsc.simulate.Disturbances` (``input``, ``sensor``, ``seed``);
    ``record``, ``record_states`` -> :class:`~dvsc.simulate.Recording`.
    Output disturbances, multirate input samples and fixed blocks are set
    in the option objects. Everything else as :func:`simulate_loop`.

    Parameters
    ----------
    plant
        :class:`Plant`, ``(A, B, C)`` or a discrete ``control.StateSpace``.
    observer
        :class:`Observer` (plant-only, bias estimator eqs. 2.26-2.28, or
        disturbance-state eqs. 2.29-2.32).
    controller
        :class:`DvscController` (design model ``A, B``, hyperplane ``G``, ``K``, ``phi``).
    n_steps, ts, tpi, method, memory_limit
        As :func:`simulate_loop`.
    reference, setpoint, x_d, x0, xi0, xd0, feedforward, flush, loop
        See :class:`LoopStructure`.
    disturbance, sensor_noise, seed
        See :class:`Disturbances` (``input``, ``sensor``, ``seed``).
    record, record_states
        See :class:`Recording` (``series``, ``states``). ``record_states=False``
        stores the final states in ``info["x_final"]``, ``info["xi_final"]``.
    structure, disturbances, recording
        The option objects themselves.

    Random signals: :class:`WhiteNoise` and :class:`ShapedNoise` seeded with
    an int / SeedSequence / :class:`~dvsc.simulate.seeds.Stream` are drawn
    inside the compiled kernel from the counter streams of
    :mod:`dvsc.simulate._rng`; ``method="reference"`` draws the same
    numbers in numpy (``Disturbance.sample``), so both methods see the same
    disturbance.

    Returns
    -------
    SimulationResult

    Raises
    ------
    InputError, DimensionError
        Bad arguments (text or complex numbers, a negative seed, a ``ts``
        contradicting the plant's ``dt``, ...) or a memory estimate above the limit.
    SimulationError
        A state became non-finite (message names the trajectory and step).

    Examples
    --------
    >>> from dvsc.simulate import DvscController, Observer
    >>> A, B, C = [[1.0, 0.01], [0.0, 1.0]], [5e-5, 0.01], [1.0, 0.0]
    >>> ctl = DvscController(A, B, [10.0, 1.0], K=0.025, phi=0.05)
    >>> obs = Observer.plant(A, B, C, [1.0, 20.0])
    >>> r = simulate_obdvsc((A, B, C), obs, ctl, n_steps=500, ts=0.01, setpoint=0.1, loop="error",
    ...                     method="reference")
    >>> round(float(r.y[-1]), 4), r.settling_time() < 1.0
    (0.1, True)
    """
    st = merge(structure, LoopStructure, "structure", {
        "loop": ("kind", loop, "tracking"), "feedforward": ("feedforward", feedforward, True),
        "reference": ("reference", reference, None), "setpoint": ("setpoint", setpoint, 0.0),
        "x_d": ("x_d", x_d, None), "x0": ("x0", x0, None), "xi0": ("xi0", xi0, None), "xd0": ("xd0", xd0, None),
        "flush": ("flush", flush, DEFAULT_FLUSH)})
    dist = merge(disturbances, Disturbances, "disturbances", {
        "disturbance": ("input", disturbance, None), "sensor_noise": ("sensor", sensor_noise, None),
        "seed": ("seed", seed, None)})
    rec = merge(recording, Recording, "recording", {
        "record": ("series", record, "all"), "record_states": ("states", record_states, True)})
    return simulate_loop(plant, controller, observer=observer, n_steps=n_steps, ts=ts, structure=st,
                         disturbances=dist, recording=rec, method=method, tpi=tpi, memory_limit=memory_limit)
