"""The servo loop of issue 10 (items 1, 3): output disturbances, multirate input samples, fixed blocks,
a linear controller, PES; against independent references (python-control / scipy.signal), single and batched."""

from __future__ import annotations

import control
import numpy as np
import pytest
import scipy.linalg as sla
import scipy.signal as ss
from _simloops import TS, close, toy_loop, worst

from dvsc.simulate import (
    Disturbances,
    LinearController,
    LoopStructure,
    LtiBlock,
    Plant,
    Recording,
    Samples,
    ShapedNoise,
    Sinusoids,
    Stream,
    WhiteNoise,
    engine,
    simulate_batch,
    simulate_loop,
)
from dvsc.lti import c2d

# a resonant plant: rigid body + one mode at 12 Hz (damping 0.05), sampled at 100 Hz
W = 2 * np.pi * 12.0
AC = np.array([[0, 1, 0, 0], [0, 0, 0, 0], [0, 0, 0, 1], [0, 0, -W * W, -2 * 0.05 * W]], float)
BC = np.array([[0.0], [1.0], [0.0], [0.3 * W * W / W]])
CC = np.array([[1.0, 0.0, 1.0, 0.0]])
AD, BD = c2d(AC, BC, TS)
PLANT = control.ss(AD, BD, CC, 0.0, TS)
# PD with a filtered derivative (pole 0.5): u = (kp + kd (1 - z^-1)/(1 - 0.5 z^-1)) e
KP, KD = 60.0, 300.0
PD = control.tf([KP + KD, -(0.5 * KP + KD)], [1.0, -0.5], TS)
# a notch at 12 Hz (depth ~20 dB), Tustin-discretized: in series with the controller output
NOTCH = control.c2d(control.tf([1, 2 * 0.05 * W, W * W], [1, 2 * 0.5 * W, W * W]), TS, "tustin")
# a first-order sensor filter (DC gain 1)
SENSOR = control.tf([0.4], [1.0, -0.6], TS)
N = 400


def _closed_loop():
    """The assembled loop by python-control's interconnect: inputs r, d, o, v; outputs y, u, pes, pes_true."""
    P = control.ss(AD, BD, CC, 0.0, TS, inputs="w", outputs="y", name="P")
    K = control.ss(PD, inputs="e", outputs="ul", name="K")
    Nt = control.ss(NOTCH, inputs="ul", outputs="u", name="N")
    S = control.ss(SENSOR, inputs="m", outputs="mf", name="S")
    sw = control.summing_junction(["u", "d"], "w", name="sw")
    sm = control.summing_junction(["y", "o", "v"], "m", name="sm")
    se = control.summing_junction(["r", "-mf"], "e", name="se")
    sp = control.summing_junction(["r", "-m"], "pes", name="sp")
    spt = control.summing_junction(["r", "-y", "-o"], "pes_true", name="spt")
    return control.interconnect([P, K, Nt, S, sw, sm, se, sp, spt], inputs=["r", "d", "o", "v"],
                                outputs=["y", "u", "pes", "pes_true"])


def _signals(rng):
    r = np.where(np.arange(N) >= 20, 1.0, 0.0)
    d = 0.05 * rng.normal(size=N)
    o = 0.02 * np.sin(2 * np.pi * 3.0 * np.arange(N) * TS) + 0.01 * rng.normal(size=N)
    v = 0.003 * rng.normal(size=N)
    return r, d, o, v


@pytest.mark.parametrize("kernel", ["unrolled", "generic", "reference"])
def test_linear_loop_with_notch_sensor_filter_and_output_disturbances_equals_python_control(kernel, monkeypatch):
    rng = np.random.default_rng(1)
    r, d, o, v = _signals(rng)
    ref = control.forced_response(_closed_loop(), T=np.arange(N) * TS, U=np.vstack([r, d, o, v]))
    if kernel == "generic":
        monkeypatch.setattr(engine, "UNROLL_MAX_TERMS", -1)
    res = simulate_loop(PLANT, LinearController(PD), n_steps=N,
                        structure=LoopStructure(setpoint=r, actuator_block=NOTCH, sensor_block=SENSOR),
                        disturbances=Disturbances(input=d, output=o, sensor=v),
                        method="reference" if kernel == "reference" else "kernel")
    if kernel != "reference":
        assert res.info["kernel"] == kernel
    for i, k in enumerate(("y", "u", "pes", "pes_true")):
        assert worst(np.asarray(ref.outputs)[i], getattr(res, k)) <= 1e-11, k
    # the identities of the conventions (closed_loop module docstring)
    assert np.array_equal(res.pes, r - (res.y + o + v)) or close(res.pes, r - (res.y + o + v), 1e-14)
    assert close(res.pes_true, r - (res.y + o), 1e-14)


def test_multirate_input_samples_equal_the_fast_plant_with_u_held():
    """x(k+1) = A x + B u + sum_j B_j d_j, B_j = Af^(N-1-j) Bf, against scipy.signal.dlsim of the fast plant."""
    rate = 5
    Af, Bf = c2d(AC, BC, TS / rate)
    P = Plant.multirate(Af, Bf, CC[0], rate, dt=TS)
    assert np.allclose(P.A, AD, rtol=1e-12, atol=1e-14) and np.allclose(P.B, BD[:, 0], rtol=1e-12)
    rng = np.random.default_rng(2)
    d_fast = 0.1 * rng.normal(size=N * rate)
    x0 = np.array([0.1, 0.0, 0.02, 0.0])
    runs = {}
    for kernel in ("unrolled", "generic", "reference"):
        old = engine.UNROLL_MAX_TERMS
        engine.UNROLL_MAX_TERMS = -1 if kernel == "generic" else old
        try:
            runs[kernel] = simulate_loop(P, LinearController(PD), n_steps=N,
                                         structure=LoopStructure(setpoint=0.5, x0=x0),
                                         disturbances=Disturbances(input=d_fast, input_rate=rate),
                                         method="reference" if kernel == "reference" else "kernel")
        finally:
            engine.UNROLL_MAX_TERMS = old
    u = runs["unrolled"].u
    _, _, xf = ss.dlsim((Af, Bf, np.eye(4), np.zeros((4, 1)), TS / rate), np.repeat(u, rate) + d_fast, x0=x0)
    X = np.vstack([xf[::rate], [Af @ xf[-1] + Bf[:, 0] * (u[-1] + d_fast[-1])]])
    for kernel, r in runs.items():
        assert worst(X, r.x) <= 1e-11, kernel
        assert close(r.d, d_fast[::rate], 0.0), kernel  # d records the sample at the controller instant
    assert worst(runs["reference"].y, runs["generic"].y) <= 1e-12


def test_output_disturbance_given_at_a_higher_rate_is_sampled_at_the_controller_instants():
    rate = 4
    o_fast = Samples(0.01 * np.sin(2 * np.pi * 7.0 * np.arange(N * rate) * TS / rate))
    res = simulate_loop(PLANT, LinearController(PD), n_steps=N, structure=LoopStructure(setpoint=0.2),
                        disturbances=Disturbances(output=o_fast, output_rate=rate))
    o = o_fast.values[::rate]
    assert close(res.pes_true, 0.2 - (res.y + o), 1e-14)
    base = simulate_loop(PLANT, LinearController(PD), n_steps=N, structure=LoopStructure(setpoint=0.2),
                         disturbances=Disturbances(output=o))
    assert np.array_equal(base.y, res.y)


def test_batch_of_plants_and_seeds_with_blocks_and_fused_noise_equals_single_runs():
    """70 trajectories (not a multiple of the 64-lane block): per-trajectory plants, RRO + NRRO + sensor noise,
    notch and sensor filter; trajectory i == simulate_loop(seed=Stream(seed, i)) on plant i."""
    rng = np.random.default_rng(3)
    T = 70
    plants = []
    for _ in range(T):
        w = W * (1 + 0.05 * rng.uniform(-1, 1))
        Ac = AC.copy()
        Ac[3, 2], Ac[3, 3] = -w * w, -2 * 0.05 * w
        Ad, Bd = c2d(Ac, BC * (1 + 0.1 * rng.uniform(-1, 1)), TS)
        plants.append(Plant(Ad, Bd[:, 0], CC[0]))
    dist = Disturbances(input=WhiteNoise(0.02),
                        output=Sinusoids.harmonics(2.0, (0.01, 0.005)) +
                        ShapedNoise(([[-30.0]], [[30.0]], [[1.0]], 0.0), rms=0.004),
                        sensor=WhiteNoise(0.002))
    st = LoopStructure(setpoint=rng.uniform(0, 1, T), actuator_block=NOTCH, sensor_block=SENSOR)
    kw = dict(n_steps=300, structure=st, recording=Recording(series="all", states=True), seeds=11)
    b = simulate_batch(plants, None, LinearController(PD), disturbances=dist, **kw)
    assert b.info["kernel"] == "unrolled"
    for i in (0, 41, 69):
        r = simulate_loop(plants[i], LinearController(PD), n_steps=300,
                          structure=LoopStructure(setpoint=st.setpoint[i], actuator_block=NOTCH, sensor_block=SENSOR),
                          disturbances=Disturbances(dist.input, dist.output, dist.sensor, seed=Stream(11, i)),
                          method="reference")
        for k in ("y", "u", "pes", "pes_true", "d", "y_meas"):
            assert worst(getattr(r, k), getattr(b, k)[i]) <= 1e-11, (i, k)
        assert worst(r.x, b.x[i]) <= 1e-11
        assert b.summary["three_sigma_pes"][i] == pytest.approx(r.three_sigma_pes(), rel=1e-9)
    # the loop-based kernel gives the same batch
    old = engine.UNROLL_MAX_TERMS
    engine.UNROLL_MAX_TERMS = -1
    try:
        g = simulate_batch(plants, None, LinearController(PD), disturbances=dist, **kw)
    finally:
        engine.UNROLL_MAX_TERMS = old
    assert g.info["kernel"] == "generic" and worst(b.pes, g.pes) <= 1e-12


def test_multirate_batch_of_plants_equals_single_runs():
    rate = 3
    rng = np.random.default_rng(4)
    plants = []
    for _ in range(5):
        Af, Bf = c2d(AC, BC * (1 + 0.1 * rng.uniform(-1, 1)), TS / rate)
        plants.append(Plant.multirate(Af, Bf, CC[0], rate, dt=TS))
    d = 0.05 * rng.normal(size=(5, 200 * rate))
    b = simulate_batch(plants, None, LinearController(PD), n_steps=200, setpoint=0.3,
                       disturbances=Disturbances(input=d, input_rate=rate), record="states")
    for i in (0, 4):
        r = simulate_loop(plants[i], LinearController(PD), n_steps=200, structure=LoopStructure(setpoint=0.3),
                          disturbances=Disturbances(input=d[i], input_rate=rate), method="reference")
        assert worst(r.y, b.y[i]) <= 1e-11 and worst(r.x, b.x[i]) <= 1e-11


def test_dvsc_with_output_disturbance_and_notch_in_the_batched_kernel():
    """The DVSC law with the same servo features: batch == single reference, both observer inputs."""
    plant, obs, ctl = toy_loop(observer="bias")
    notch = LtiBlock(control.c2d(control.tf([1, 0.4, 400.0], [1, 4.0, 400.0]), TS, "tustin"))
    for oi in ("applied", "law"):
        st = LoopStructure(kind="error", setpoint=[0.1, 0.2, 0.3], actuator_block=notch, observer_input=oi)
        dist = Disturbances(input=WhiteNoise(0.02), output=Sinusoids((0.01,), (3.0,)), sensor=WhiteNoise(1e-3))
        b = simulate_batch(plant, obs, ctl, n_steps=300, ts=TS, n_traj=3, structure=st, disturbances=dist, seeds=4,
                           recording=Recording(series="all", states=False))
        for i in range(3):
            r = simulate_loop(
                plant, ctl, observer=obs, n_steps=300, ts=TS,
                structure=LoopStructure(kind="error", setpoint=st.setpoint[i], actuator_block=notch, observer_input=oi),
                disturbances=Disturbances(dist.input, dist.output, dist.sensor, seed=Stream(4, i)), method="reference")
            for k in ("y", "u", "u_c", "s_hat", "d_hat", "pes"):
                assert worst(getattr(r, k), getattr(b, k)[i]) <= 1e-10, (oi, i, k)


def test_three_sigma_pes_from_sensor_noise_matches_the_lyapunov_value():
    """Sensor noise only: var(pes_true) = sigma^2 * sum_k h_k^2 of the closed loop v -> pes_true (discrete
    Lyapunov equation); a long in-kernel-noise run agrees within 2 % (the standard error of 3 sigma over
    1e5 weakly correlated samples is ~0.5 %)."""
    sigma = 0.003
    cl = _closed_loop()
    sub = control.ss(cl.A, cl.B[:, 3:4], cl.C[3:4, :], cl.D[3:4, 3:4], TS)  # v -> pes_true
    Pv = sla.solve_discrete_lyapunov(sub.A, sub.B @ sub.B.T)
    var = float((sub.C @ Pv @ sub.C.T + sub.D @ sub.D.T)[0, 0]) * sigma**2
    res = simulate_loop(PLANT, LinearController(PD), n_steps=100_000,
                        structure=LoopStructure(actuator_block=NOTCH, sensor_block=SENSOR),
                        disturbances=Disturbances(sensor=WhiteNoise(sigma), seed=8),
                        recording=Recording(series=("pes_true", "pes"), states=False))
    assert res.three_sigma_pes(sensor_noise=False) == pytest.approx(3 * np.sqrt(var), rel=0.02)
    assert res.three_sigma_pes() > res.three_sigma_pes(sensor_noise=False)  # the measured PES holds v itself
