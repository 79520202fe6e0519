"""Kernels vs the numpy reference loop over random loop structures (issue 14.4).

Hypothesis draws the structure (controller kind, observer kind, switching,
feedforward, loop kind, reference model / explicit x_d, input / output /
sensor disturbances of every kind incl. in-kernel noise, fixed blocks,
plant != model, record choices) and a seed for the numbers. The reference
(:mod:`dvsc.simulate.reference`) is the plain textbook step; the kernels
run the assembled program, folded (single) or not (batch), generated
(unrolled) or loop-based (generic). Agreement is asked to 1e-9 relative to
each series' largest value: the loops are bounded but may leave the
boundary layer, where sat/sgn can amplify a rounding difference where
S_hat sits on a switching point (inside the layer the engine agrees to
~1e-14, tested in test_simulate_engine.py). Loops whose states grow are
skipped (rounding differences then grow exponentially, as in any unstable
recursion).
"""

from __future__ import annotations

import numpy as np
from _simloops import TS, left_eigenvector, place, worst
from hypothesis import HealthCheck, assume, given, settings
from hypothesis import strategies as st

from dvsc.errors import PlacementError, SimulationError
from dvsc.simulate import engine
from dvsc.simulate import (
    SERIES,
    Bias,
    Disturbances,
    DvscController,
    LinearController,
    LoopStructure,
    LtiBlock,
    Observer,
    Plant,
    Recording,
    Samples,
    ShapedNoise,
    Sinusoids,
    WhiteNoise,
    reference_model,
    simulate_batch,
    simulate_loop,
)

RTOL = 1e-9
N = 80


def _stable(rng, n, radius=0.9):
    A = rng.normal(size=(n, n))
    return A * (radius / max(np.max(np.abs(np.linalg.eigvals(A))), 1e-3))


def _block(rng, order):
    if order == 0:
        return LtiBlock(None, D=[[rng.uniform(0.5, 1.5)]])
    A = _stable(rng, order, 0.6)
    return LtiBlock(A, rng.normal(size=(order, 1)), 0.3 * rng.normal(size=(1, order)), [[1.0]], dt=TS)


def _signal(rng, kind, n):
    return {
        "none": None,
        "bias": Bias(rng.normal()),
        "samples": Samples(0.1 * rng.normal(size=n)),
        "white": WhiteNoise(0.05),
        "shaped": ShapedNoise(([[-20.0]], [[20.0]], [[1.0]], 0.0), rms=0.05, start="stationary"),
        "shaped2": ShapedNoise(([[0.0, 1.0], [-400.0, -8.0]], [[0.0], [1.0]], [[400.0, 0.0]], 0.0), rms=0.02,
                               method="zoh"),
        "sum": Bias(0.1) + WhiteNoise(0.02) + Sinusoids((0.1,), (3.0,)),
        "sines": Sinusoids((0.05, 0.02), (2.0, 7.0), (0.3, 1.0)),
    }[kind]


structures = st.fixed_dictionaries({
    "controller": st.sampled_from(["dvsc", "dvsc", "dvsc", "linear"]),
    "n": st.integers(1, 3),
    "observer": st.sampled_from(["plant", "bias", "disturbance_state"]),
    "switching": st.sampled_from(["sat", "sgn"]),
    "feedforward": st.booleans(),
    "loop": st.sampled_from(["tracking-ref", "tracking-xd", "regulation", "error"]),
    "plant": st.sampled_from(["model", "perturbed", "bigger"]),
    "d": st.sampled_from(["none", "bias", "samples", "white", "shaped", "sum", "shaped2"]),
    "v": st.sampled_from(["none", "white", "samples"]),
    "o": st.sampled_from(["none", "sines", "white", "samples"]),
    "actuator": st.sampled_from([None, None, 0, 1, 2]),
    "sensor": st.sampled_from([None, None, 0, 1]),
    "observer_input": st.sampled_from(["applied", "law"]),
    "record": st.lists(st.sampled_from(SERIES), max_size=4, unique=True),
    "states": st.booleans(),
    "seed": st.integers(0, 2**31 - 1),
})


def _loop(s):
    """(plant, controller, observer, structure, disturbances, recording) of a drawn structure."""
    rng = np.random.default_rng(s["seed"])
    n = s["n"]
    A = _stable(rng, n, 0.95)
    B = rng.normal(size=(n, 1))
    C = rng.normal(size=(1, n))
    if s["plant"] == "model":
        P = Plant(A, B, C)
    elif s["plant"] == "perturbed":
        P = Plant(A * (1 + 0.02 * rng.normal(size=(n, n))), B * 1.05, C)
    else:  # an extra, unmodelled fast mode: the true S does not exist
        Ap = np.zeros((n + 1, n + 1))
        Ap[:n, :n] = A
        Ap[n, n] = 0.3
        P = Plant(Ap, np.concatenate([B[:, 0], [0.5]]), np.concatenate([C[0], [0.2]]))
    sig = dict(d=_signal(rng, s["d"], N), v=_signal(rng, s["v"], N), o=_signal(rng, s["o"], N))
    if s["v"] == "white":
        sig["v"] = WhiteNoise(0.01)
    blocks = dict(actuator_block=None if s["actuator"] is None else _block(rng, s["actuator"]),
                  sensor_block=None if s["sensor"] is None else _block(rng, s["sensor"]))
    x0 = 0.3 * rng.normal(size=P.n)
    if s["controller"] == "linear":
        k = 2
        # small gains around a stable plant: the loop stays stable
        ctl = LinearController(_stable(rng, k, 0.5), 0.1 * rng.normal(size=(k, 1)), 0.1 * rng.normal(size=(1, k)),
                               [[0.05 * rng.normal()]], dt=TS)
        stc = LoopStructure(setpoint=0.3 if s["loop"] != "regulation" else 0.0, x0=x0, **blocks)
        return P, ctl, None, stc, Disturbances(input=sig["d"], output=sig["o"], sensor=sig["v"], seed=5), s
    # a stable design: hyperplane by placement (eq. 2.37, K = phi (1 - alpha)), observer poles placed
    poles = np.sort(rng.uniform(0.1, 0.7, n))
    poles[0] = alpha = float(rng.uniform(0.1, 0.8))
    poles = poles + 1e-3 * np.arange(n)
    F = place(A, B, poles)
    G = left_eigenvector(A - B @ F, poles[0], B)
    phi = 0.1
    ctl = DvscController(A, B, G, phi * (1 - poles[0]), phi, s["switching"])
    kind = s["observer"]
    if kind == "plant":
        obs = Observer.plant(A, B, C, place(A.T, C.T, rng.uniform(0.2, 0.6, n) + 1e-3 * np.arange(n)).T[:, 0])
    else:
        tmp = Observer.bias(A, B, C, np.zeros(n + 1)) if kind == "bias" else Observer.disturbance_state(
            A, B, C, [[0.95, 0.1], [-0.1, 0.95]], [[1.0, 0.0]], np.zeros(n + 2))
        m = tmp.m
        H = place(tmp.A.T, tmp.C[:, None], rng.uniform(0.2, 0.6, m) + 1e-3 * np.arange(m)).T[:, 0]
        obs = Observer(tmp.A, tmp.B, tmp.C, H, n, tmp.d_row, kind)
    kw: dict = dict(x0=x0, feedforward=s["feedforward"], observer_input=s["observer_input"], **blocks)
    if s["loop"] == "tracking-ref":
        try:
            ref = reference_model(A, B, C, np.poly([-10.0, -25.0, -45.0][:n]), TS)
        except PlacementError:  # a random (A, B) too weakly controllable to place the reference model
            assume(False)
        kw.update(reference=ref, setpoint=0.5)
    elif s["loop"] == "tracking-xd":
        kw.update(x_d=0.1 * np.cumsum(rng.normal(size=(N + 1, n)), axis=0) / 10)
    elif s["loop"] == "error":
        kw.update(kind="error", setpoint=0.4)
    return P, ctl, obs, LoopStructure(**kw), Disturbances(input=sig["d"], output=sig["o"], sensor=sig["v"],
                                                          seed=5), s


def _compare(ref, res, names, states):
    for k in names:
        a, b = getattr(ref, k), getattr(res, k)
        assert (a is None) == (b is None), k
        if a is not None:
            assert worst(a, b) <= RTOL, (k, worst(a, b))
    if states:
        for k in ("x", "xi"):
            assert worst(getattr(ref, k), getattr(res, k)) <= RTOL, k


def _check_single(s):
    P, ctl, obs, stc, dist, s = _loop(s)
    try:
        ref = simulate_loop(P, ctl, observer=obs, n_steps=N, ts=TS, structure=stc, disturbances=dist,
                            method="reference")
    except SimulationError:
        assume(False)
    assume(np.max(np.abs(ref.x)) < 1e3 * (1 + np.max(np.abs(stc.x0))))
    rec = Recording(series=tuple(s["record"]) or "all", states=s["states"])
    res = simulate_loop(P, ctl, observer=obs, n_steps=N, ts=TS, structure=stc, disturbances=dist, recording=rec)
    names = [k for k in rec.names if getattr(ref, k) is not None]
    _compare(ref, res, names, s["states"])
    for k in set(SERIES) - set(rec.names):
        assert getattr(res, k) is None, k
    if not s["states"]:
        assert worst(ref.x[-1], res.info["x_final"]) <= RTOL
    return P, ctl, obs, stc, dist, s, ref


def _check_batch(P, ctl, obs, stc, dist, s):
    """Three trajectories (different x0), batch-seeded: kernel vs the reference run per trajectory."""
    if stc.x_d is not None:
        return
    x0 = np.stack([stc.x0, 0.5 * stc.x0, -stc.x0])
    stb = LoopStructure(stc.kind, stc.feedforward, stc.reference, stc.setpoint, None, x0, None, None,
                        stc.actuator_block, stc.sensor_block, stc.observer_input, stc.flush)
    kw = dict(n_steps=N, ts=TS, structure=stb, disturbances=dist, recording=Recording(series="all", states=True))
    ref = simulate_batch(P, obs, ctl, method="reference", **kw)
    res = simulate_batch(P, obs, ctl, **kw)
    assume(np.max(np.abs(ref.x)) < 1e3 * (1 + np.max(np.abs(x0))))
    for k in SERIES:
        a, b = getattr(ref, k, None), getattr(res, k, None)
        if a is not None:
            assert worst(a, b) <= RTOL, k
    for k in ("rms", "max_abs_error", "rms_u", "peak_u", "three_sigma_pes"):
        assert np.allclose(res.summary[k], ref.summary[k], rtol=1e-8, atol=0), k
    assert np.array_equal(res.summary["reaching_violations"], ref.summary["reaching_violations"]) or \
        s["switching"] == "sgn"


@settings(max_examples=40, deadline=None, suppress_health_check=[HealthCheck.filter_too_much, HealthCheck.too_slow])
@given(s=structures)
def test_generic_kernels_equal_the_reference_on_random_loops(s):
    """The loop-based kernels (any size; compiled once) on random structures, single and batched."""
    old = engine.UNROLL_MAX_TERMS
    engine.UNROLL_MAX_TERMS = -1  # every program to the loop-based kernels
    try:
        _check_batch(*_check_single(s)[:6])
    finally:
        engine.UNROLL_MAX_TERMS = old


# derandomized: the same structures every run, so numba's cache makes later runs cheap
@settings(max_examples=3, deadline=None, derandomize=True,
          suppress_health_check=[HealthCheck.filter_too_much, HealthCheck.too_slow])
@given(s=structures)
def test_unrolled_kernels_equal_the_reference_on_random_loops(s):
    """The generated kernels (one compile per structure, hence fewer examples), single and batched."""
    P, ctl, obs, stc, dist, s, ref = _check_single(s)
    _check_batch(P, ctl, obs, stc, dist, s)
