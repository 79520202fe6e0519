"""The OBDVSC closed loop of Figure 2.8 in discrete time: ``simulate_obdvsc``.

Per step ``k`` (the order the kernel and the reference loop share)::

    y(k)     = Cp x(k),           y_meas(k) = y(k) + v(k)
    x_hat    = xi(k)[:n_x],       d_hat(k)  = d_row xi(k)
    S_hat(k) = G (x_d(k) - x_hat)
    u_c(k)   = (G (I - A) x_hat + G (x_d(k+1) - x_d(k)) + K sat(S_hat/phi)) / (G B)   (eq. 2.33)
    u(k)     = u_c(k) - d_hat(k)  (feedforward on; eq. 2.3.3)   or  u_c(k)
    x(k+1)   = Ap x(k) + Bp (u(k) + d(k))
    xi(k+1)  = (Ao - Ho Co) xi(k) + Bo u(k) + Ho y_meas(k)                           (eq. 2.28)
    x_d(k+1) = A_ref x_d(k) + B_ref r(k)                      (reference model, listings A.1/C.2)

(The compiled single-trajectory kernel evaluates the same step with the
algebra folded for a shorter dependency chain, see
``dvsc.simulate._codegen._body_single``; results agree to rounding.)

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

from .._validate import as_positive, as_scalar, as_vector
from ..errors import DimensionError, InputError, SimulationError
from .loop import DvscController, Observer, Plant, as_plant
from .results import SimulationResult, _LazyTimes
from .signals import Disturbance, effective_seeds
from .trajectory import ReferenceModel

__all__ = ["simulate_obdvsc", "prepare_loop", "LoopArrays", "DEFAULT_FLUSH"]

DEFAULT_FLUSH = 1e-280


class LoopArrays:
    """The loop flattened to float arrays (what the kernels take)."""

    def __init__(self, plant: Plant, observer: Observer, controller: DvscController, *, feedforward: bool):
        nc = controller.n
        if observer.n_x != nc:
            raise DimensionError(
                f"observer estimates {observer.n_x} plant states (n_x) but the controller model has {nc} states")
        self.Ap = np.ascontiguousarray(plant.A)
        self.Bp = np.ascontiguousarray(plant.B)
        self.Cp = np.ascontiguousarray(plant.C)
        self.Aoh = np.ascontiguousarray(observer.A_obs)
        self.Bo = np.ascontiguousarray(observer.B)
        self.Ho = np.ascontiguousarray(observer.H)
        self.d_row = np.ascontiguousarray(observer.d_row if feedforward else np.zeros(observer.m))
        self.d_row_est = np.ascontiguousarray(observer.d_row)
        self.gIA = np.ascontiguousarray(controller.G_IA)
        self.G = np.ascontiguousarray(controller.G)
        self.GB = controller.GB
        self.K = controller.K
        self.phi = controller.phi
        self.sgn = controller.switching == "sgn"
        self.n = plant.n
        self.m = observer.m
        self.nc = nc
        self.n_x = observer.n_x


def prepare_loop(plant: Any, observer: Observer, controller: DvscController, *, feedforward: bool = True):
    p, dt = as_plant(plant)
    if not isinstance(observer, Observer):
        raise InputError(f"observer must be a dvsc.simulate.Observer; got {type(observer).__name__}")
    if not isinstance(controller, DvscController):
        raise InputError(f"controller must be a dvsc.simulate.DvscController; got {type(controller).__name__}")
    return LoopArrays(p, observer, controller, feedforward=bool(feedforward)), dt


def _setpoint(setpoint: Any, n: int) -> np.ndarray:
    r = np.asarray(setpoint, float)
    if r.ndim == 0:
        # a constant set point: a read-only broadcast view (no 8 n bytes to write)
        return np.broadcast_to(np.array(float(r)), (n,))
    r = as_vector(r, "setpoint")
    if r.size != n:
        raise InputError(f"setpoint must be a scalar or have n_steps = {n} entries; got {r.size}")
    return r


def _any_nonzero(r: np.ndarray) -> bool:
    """``np.any(r != 0)``; a constant (zero-stride) set point is checked by its one value."""
    if r.ndim == 1 and r.strides == (0,) and r.size:
        return bool(r[0] != 0)
    return bool(np.any(r != 0))


def _signal(sig: Any, n: int, ts: float, seed: Any, name: str) -> np.ndarray:
    if sig is None:
        return np.zeros(n)
    if isinstance(sig, Disturbance):
        return sig.sample(n, ts, seed)
    v = as_vector(sig, name)
    if v.size != n:
        raise InputError(f"{name} given as an array must have n_steps = {n} entries; got {v.size}")
    return v


_ALL_SERIES = ("y", "y_meas", "u", "u_c", "d", "d_hat", "s_hat", "s")


def _signal_fused(sig: Any, n: int, ts: float, seed: Any, name: str, target: int, fused: list) -> np.ndarray:
    """Like :func:`_signal`, but counter-stream noise terms go to ``fused`` (generated in the kernel);
    returns the materialised rest (same seeds as ``sig.sample(n, ts, seed)``)."""
    if sig is None:
        return None
    if not (isinstance(sig, Disturbance) and sig.random):
        return _signal(sig, n, ts, seed, name)
    from ._rng import stream_keys
    from .batch import _fusable, _fused_term
    from .signals import stream_of

    rest = None
    for term, eff in effective_seeds(sig, seed):
        src = stream_of(eff) if term.random else None
        if term.random and _fusable(term) and src is not None:
            b, g = stream_keys(src[0], np.array([src[1]]))
            fused.append(_fused_term(term, target, ts, np.asarray(b, np.uint64), np.asarray(g, np.uint64)))
            continue
        x = term.sample(n, ts, eff)
        rest = x if rest is None else rest + x
    return rest


def _reference_loop(L: LoopArrays, xd: np.ndarray, d: np.ndarray, v: np.ndarray, x0, xi0, flush):
    """Pure-numpy step-by-step loop (the reference implementation)."""
    N = d.size
    n, m = L.n, L.m
    nx = L.n_x
    out = {k: np.zeros(N) for k in ("y", "y_meas", "u", "u_c", "d_hat", "s_hat", "s")}
    X = np.zeros((N + 1, n))
    XI = np.zeros((N + 1, m))
    x = x0.copy()
    xi = xi0.copy()
    X[0], XI[0] = x, xi
    same = n == L.nc
    for k in range(N):
        y = float(L.Cp @ x)
        ym = y + v[k]
        xh = xi[:nx]
        s_hat = float(L.G @ (xd[k] - xh))
        q = s_hat * (1.0 / L.phi)
        if L.sgn:
            sw = 1.0 if q > 0 else (-1.0 if q < 0 else 0.0)
        else:
            sw = 1.0 if q > 1.0 else (-1.0 if q < -1.0 else q)
        uc = (float(L.gIA @ xh) + float(L.G @ (xd[k + 1] - xd[k])) + L.K * sw) * (1.0 / L.GB)
        dh = float(L.d_row_est @ xi)
        u = uc - float(L.d_row @ xi)
        out["y"][k], out["y_meas"][k], out["u"][k], out["u_c"][k] = y, ym, u, uc
        out["d_hat"][k], out["s_hat"][k] = dh, s_hat
        out["s"][k] = float(L.G @ (xd[k] - x)) if same else np.nan
        x = L.Ap @ x + L.Bp * (u + d[k])
        xi = L.Aoh @ xi + L.Bo * u + L.Ho * ym
        if flush > 0:
            x[np.abs(x) < flush] = 0.0
            xi[np.abs(xi) < flush] = 0.0
        if not (np.all(np.isfinite(x)) and np.all(np.isfinite(xi))):
            raise SimulationError(f"non-finite state in trajectory 0 at step {k + 1} (t = {(k + 1)} samples)")
        X[k + 1], XI[k + 1] = x, xi
    return out, X, XI


def simulate_obdvsc(
    plant: Any,
    observer: Observer,
    controller: DvscController,
    *,
    n_steps: int,
    ts: float | None = None,
    reference: ReferenceModel | None = None,
    setpoint: Any = 0.0,
    x_d: Any = None,
    disturbance: Disturbance | Any = None,
    sensor_noise: Disturbance | Any = None,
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
) -> SimulationResult:
    """Simulate the observer-based DVSC loop of Figure 2.8 (eqs. 2.28, 2.33).

    Parameters
    ----------
    plant
        Simulated plant (may differ from the controller's design model):
        :class:`Plant`, ``(A, B, C)`` or a discrete ``control.StateSpace``.
    observer
        :class:`Observer` (plant-only, bias estimator eqs. 2.26-2.28, or
        disturbance-state eqs. 2.29-2.32).
    controller
        :class:`DvscController` (design model ``A, B``, hyperplane ``G``, ``K``, ``phi``).
    n_steps
        Number of sample periods.
    ts
        Sampling time (s); taken from a ``StateSpace`` plant if not given.
    reference, setpoint, xd0
        Reference model (:func:`reference_model`) generating ``x_d`` from the
        set point ``r(k)`` (scalar or ``n_steps`` values) from ``x_d(0) = xd0``.
        Without a reference model ``x_d = 0`` (regulation) unless ``x_d`` is given.
    x_d
        Explicit desired states, ``n_steps + 1`` rows (overrides ``reference``).
    disturbance, sensor_noise
        :class:`Disturbance` objects (or arrays of ``n_steps`` samples) added
        at the plant input and to the measured output.
    x0, xi0
        Initial plant and observer states (default zeros).
    feedforward
        Apply ``u = u_c - d_hat`` (True) or ``u = u_c`` (False); ``d_hat`` is
        recorded either way.
    seed
        Seeds the random signals: ``SeedSequence(seed).spawn(2)`` gives the
        disturbance's and the sensor noise's seeds. ``None`` leaves each
        signal's own ``seed``.
    tpi
        Tracks per inch, for metrics in tracks.
    flush
        States with ``|x| < flush`` are set to 0 after each step (see module notes).
    loop
        ``"tracking"`` (Figure 2.8: ``x_d`` from the reference model, the
        observer sees ``y``) or ``"error"`` (Figures 4.3 / 5.6: unity
        feedback around the compensator; ``x_d = 0`` and the observer sees
        ``y - r``; ``y_meas`` then records ``y + v - r``).
    method
        ``"kernel"`` (compiled, default) or ``"reference"`` (numpy step loop).
    record_states
        Keep ``x``, ``xi``, ``x_d`` for every step (default). ``False`` (kernel
        only) keeps the outputs and stores the final states in
        ``info["x_final"]``, ``info["xi_final"]`` (long runs).
    record
        ``"all"`` (default) or the names of the series to keep, from
        ``("y", "y_meas", "u", "u_c", "d", "d_hat", "s_hat", "s")``; the others
        are ``None`` in the result (long runs: each series of 2e6 steps is 16 MB
        that has to be written). The metrics need ``y`` (error metrics), ``u``
        (effort) and ``s_hat`` (boundary layer, reaching condition).

    Random signals: :class:`WhiteNoise` and :class:`ShapedNoise` seeded with
    an int / SeedSequence / :class:`~dvsc.simulate.signals.Stream` are drawn
    inside the compiled kernel (``method="kernel"``) from the counter streams
    of :mod:`dvsc.simulate._rng`; ``method="reference"`` draws the same
    numbers in numpy (``Disturbance.sample``), so both methods see the same
    disturbance.

    Returns
    -------
    SimulationResult

    Raises
    ------
    SimulationError
        A state became non-finite (message names the trajectory and step).
    """
    L, dt = prepare_loop(plant, observer, controller, feedforward=feedforward)
    if ts is None:
        if dt is None:
            raise InputError("ts must be given (or pass the plant as a discrete control.StateSpace)")
        ts = dt
    ts = as_positive(ts, "ts")
    if isinstance(n_steps, bool) or not isinstance(n_steps, (int, np.integer)) or n_steps < 1:
        raise InputError(f"n_steps must be a positive int; got {n_steps!r}")
    N = int(n_steps)
    flush = as_scalar(flush, "flush")
    if flush < 0:
        raise InputError(f"flush must be >= 0; got {flush}")
    if method not in ("kernel", "reference"):
        raise InputError(f"method must be 'kernel' or 'reference'; got {method!r}")

    r = _setpoint(setpoint, N)
    if loop not in ("tracking", "error"):
        raise InputError(f"loop must be 'tracking' or 'error'; got {loop!r}")
    if loop == "error":
        if x_d is not None or reference is not None:
            raise InputError("loop='error' uses x_d = 0; do not pass x_d or reference")
        x_d = np.zeros((N + 1, L.nc))
    elif x_d is None and reference is None and _any_nonzero(r):
        raise InputError("a nonzero setpoint needs a reference model (reference=), x_d=, or loop='error'")
    if x_d is not None:
        xd = np.asarray(x_d, float)
        if xd.shape != (N + 1, L.nc):
            raise DimensionError(f"x_d must be ({N + 1}, {L.nc}) (n_steps + 1 rows); got {xd.shape}")
    elif reference is not None:
        if reference.A_ref.shape[0] != L.nc:
            raise DimensionError(f"reference model has {reference.A_ref.shape[0]} states; controller has {L.nc}")
        xd = None
    else:
        xd = np.zeros((N + 1, L.nc))
    xd0v = np.zeros(L.nc) if xd0 is None else as_vector(xd0, "xd0", size=L.nc)

    from .signals import spawn_seed

    sd, sn = spawn_seed(seed, 2)
    if record == "all":
        rec = _ALL_SERIES
    else:
        rec = tuple(record)
        bad = [k for k in rec if k not in _ALL_SERIES]
        if bad:
            raise InputError(f"record must be 'all' or names from {_ALL_SERIES}; got {bad}")
        if method == "reference":
            raise InputError("record= (a selection of series) needs method='kernel'")
    fused: list = []
    if method == "kernel":
        # None: nothing to materialise (no signal, or all of it generated in the kernel)
        d_in = _signal_fused(disturbance, N, ts, sd, "disturbance", 0, fused)
        v_in = _signal_fused(sensor_noise, N, ts, sn, "sensor_noise", 1, fused)
        if loop == "error":
            v_in = (0.0 if v_in is None else v_in) - r
        d = d_in  # None: zeros, built below only if the result records d
        z1 = np.broadcast_to(np.zeros(1), (N,))
        d_in = z1 if d_in is None else d_in
        v_in = z1 if v_in is None else v_in
    else:
        d = _signal(disturbance, N, ts, sd, "disturbance")
        v = _signal(sensor_noise, N, ts, sn, "sensor_noise")
        if loop == "error":
            v = v - r
    x0v = np.zeros(L.n) if x0 is None else as_vector(x0, "x0", size=L.n)
    xi0v = np.zeros(L.m) if xi0 is None else as_vector(xi0, "xi0", size=L.m)

    if method == "reference":
        if not record_states:
            raise InputError("record_states=False needs method='kernel'")
        if xd is None:
            xd = reference.generate(r, N, xd0v)
        out, X, XI = _reference_loop(L, xd, d, v, x0v, xi0v, flush)
    else:
        from ._kernels import run_single

        regulation = x_d is None and reference is None or loop == "error"
        out, X, XI, xd = run_single(L, reference, None if regulation else xd, r, xd0v, d_in, v_in, x0v, xi0v,
                                    flush, record=record_states, fused=fused, outputs=rec)
        if out["d"] is not None:
            d = out["d"]
        elif "d" not in rec:
            d = None
        elif d is None:
            d = np.zeros(N)
        if not record_states:
            out["_xf"], out["_xif"] = X[0].copy(), XI[0].copy()
            X, XI, xd = None, None, None
    info_extra = {}
    if method == "kernel" and not record_states:
        info_extra = {"x_final": out.pop("_xf", None), "xi_final": out.pop("_xif", None)}
    return SimulationResult(
        t=_LazyTimes(N, ts), y=out["y"], y_meas=out["y_meas"], r=r, u=out["u"], u_c=out["u_c"], d=d,
        d_hat=out["d_hat"], s_hat=out["s_hat"],
        # the true S = G (x_d - x) exists only when the plant has the model's states
        s=out["s"] if L.n == L.nc else None, x=X, xi=XI, x_d=xd, n_x=L.n_x, phi=L.phi,
        ts=ts, tpi=tpi, feedforward=bool(feedforward),
        info={"method": method, "loop": loop, "flush": flush, "observer": observer.kind, "switching": controller.switching, **info_extra},
    )
