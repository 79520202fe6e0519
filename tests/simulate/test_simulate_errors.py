"""Typed errors instead of raw exceptions or silent coercion (issue 16.5), bounded memory (16.3), interop (15.1)."""

from __future__ import annotations

import time

import control
import numpy as np
import pytest
from _simloops import TS, toy, toy_loop

from dvsc.design import dvsc_law
from dvsc.errors import DimensionError, InputError
from dvsc.simulate import (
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
    Stream,
    WhiteNoise,
    memory_limit,
    sampled_data_response,
    simulate_batch,
    simulate_loop,
    simulate_obdvsc,
)
from dvsc.simulate.linear import step_response

PLANT, OBS, CTL = toy_loop()
A, B, C, G, K, PHI, H = toy()


def _run(**kw):
    args = dict(n_steps=10, ts=TS)
    args.update(kw)
    return simulate_obdvsc(PLANT, OBS, CTL, **args)


def _gb_tiny():
    """With B = [1e-2, 1]: G B ~ -4.5e-19 against |G| |B| ~ 2e-2, zero to rounding (the issue's case)."""
    return np.array([1.0, -1e-2 - 4.5e-19])  # G @ B rounds to about -4.5e-19 .. 0


DISCRETE_8E5 = control.ss(A, B, C, 0.0, 8e-5)

CASES = [
    # (what, call, error, message fragment)
    ("negative seed", lambda: _run(seed=-1, disturbance=WhiteNoise(0.1)), InputError, "seed must be an int >= 0"),
    ("negative batch seed", lambda: simulate_batch(PLANT, OBS, CTL, n_steps=5, ts=TS, n_traj=2, seeds=-1),
     InputError, "seeds must be an int >= 0"),
    ("negative seed in a list", lambda: simulate_batch(PLANT, OBS, CTL, n_steps=5, ts=TS, n_traj=2, seeds=[1, -2]),
     InputError, "seed must be an int >= 0"),
    ("unstable shaping filter", lambda: ShapedNoise(control.tf([1], [1, -1]), rms=1.0), InputError,
     "no stationary RMS"),
    ("integrator shaping filter", lambda: ShapedNoise(control.tf([1], [1, 0]), intensity=1.0), InputError,
     "no stationary RMS"),
    ("discrete shaping filter", lambda: ShapedNoise(control.tf([1], [1, -0.5], 0.1), rms=1.0), InputError,
     "continuous"),
    ("empty periodic samples", lambda: Samples([], periodic=True), InputError, "at least one sample"),
    ("complex G", lambda: DvscController(A, B, [1 + 1j, 0.5], K, PHI), InputError, "controller G"),
    ("K = 0", lambda: DvscController(A, B, G, 0.0, PHI), InputError, "K must be > 0"),
    ("K < 0", lambda: DvscController(A, B, G, -0.1, PHI), InputError, "K must be > 0"),
    ("G B zero to rounding", lambda: DvscController(A, [1e-2, 1.0], _gb_tiny(), K, PHI), InputError, "G B"),
    ("text ts", lambda: _run(ts="0.1"), InputError, "ts must be a real number"),
    ("text K", lambda: DvscController(A, B, G, "0.5", PHI), InputError, "K must be a real number"),
    ("text G", lambda: DvscController(A, B, ["1", "2"], K, PHI), InputError, "controller G"),
    ("text setpoint", lambda: _run(setpoint="1", loop="error"), InputError, "setpoint"),
    ("text n_steps", lambda: _run(n_steps="10"), InputError, "n_steps"),
    ("fractional n_steps", lambda: _run(n_steps=10.5), InputError, "n_steps"),
    ("bool n_steps", lambda: _run(n_steps=True), InputError, "n_steps"),
    ("text x0", lambda: _run(x0=["a", "b"]), InputError, "x0"),
    ("complex setpoint", lambda: _run(setpoint=1 + 2j, loop="error"), InputError, "setpoint"),
    ("text flush", lambda: _run(flush="0"), InputError, "flush"),
    ("text noise std", lambda: WhiteNoise("0.1"), InputError, "WhiteNoise.std"),
    ("text bias", lambda: Bias("1"), InputError, "Bias.value"),
    ("text sinusoid", lambda: Sinusoids(("a",), (1.0,)), InputError, "Sinusoids.amplitudes"),
    ("dt 8e-5 plant with ts 4e-5", lambda: simulate_obdvsc(DISCRETE_8E5, OBS, CTL, n_steps=5, ts=4e-5), InputError,
     "contradicts"),
    ("dt of a Plant vs ts", lambda: simulate_obdvsc(Plant(A, B, C, dt=8e-5), OBS, CTL, n_steps=5, ts=4e-5),
     InputError, "contradicts"),
    ("continuous plant", lambda: simulate_obdvsc(control.ss(A, B, C, 0.0), OBS, CTL, n_steps=5), InputError,
     "discrete"),
    ("plant with D", lambda: simulate_obdvsc(control.ss(A, B, C, 1.0, TS), OBS, CTL, n_steps=5), InputError, "D = 0"),
    ("unknown series", lambda: _run(record=("y", "bogus")), InputError, "record"),
    ("unknown loop", lambda: _run(loop="bogus"), InputError, "loop"),
    ("unknown method", lambda: _run(method="fast"), InputError, "method"),
    ("negative flush", lambda: _run(flush=-1.0), InputError, "flush"),
    ("setpoint without reference", lambda: _run(setpoint=1.0), InputError, "reference model"),
    ("x_d of the wrong shape", lambda: _run(x_d=np.zeros((3, 2))), DimensionError, "x_d"),
    ("observer of another size", lambda: simulate_obdvsc(PLANT, Observer.plant([[0.5]], [[1.0]], [[1.0]], [0.1]), CTL,
                                                         n_steps=5, ts=TS), DimensionError, "n_x"),
    ("observer with a linear controller",
     lambda: simulate_loop(PLANT, LinearController(None, D=[[1.0]]), observer=OBS, n_steps=5, ts=TS),
     InputError, "no observer"),
    ("keyword and option object", lambda: _run(setpoint=1.0, structure=LoopStructure()), InputError, "not both"),
    ("negative metric_start", lambda: Recording(metric_start=-1.0), InputError, "metric_start"),
    ("zero rate", lambda: Disturbances(input_rate=0), InputError, "input_rate"),
    ("multirate input without a multirate plant",
     lambda: _run(disturbances=Disturbances(input=np.zeros(20), input_rate=2)), InputError, "Plant.multirate"),
    ("plants of different sizes", lambda: simulate_batch([PLANT, (np.eye(3), np.ones(3), np.ones(3))], OBS, CTL,
                                                          n_steps=5, ts=TS), DimensionError, "plant 1"),
    ("stream with a negative seed", lambda: Stream(-3, 0), InputError, "Stream.seed"),
    ("continuous block", lambda: LtiBlock(control.tf([1], [1, 1])), InputError, "discrete"),
    ("memory", lambda: _run(n_steps=int(2e8)), InputError, "would allocate about"),
]


@pytest.mark.parametrize("what,call,err,fragment", CASES, ids=[c[0] for c in CASES])
def test_typed_errors(what, call, err, fragment, monkeypatch):
    monkeypatch.setenv("DVSC_SIM_MEMORY_LIMIT", str(4e9))  # the memory case must not depend on this machine's RAM
    t0 = time.perf_counter()
    with pytest.raises(err, match=fragment):
        call()
    assert time.perf_counter() - t0 < 1.0, f"{what}: the error took more than 1 s"


def test_gb_rule_is_the_design_layers_rule():
    """DvscController refuses exactly what dvsc_law refuses (issue 16.5: the same rule)."""
    Bv = np.array([[1e-2], [1.0]])
    G0 = _gb_tiny()
    with pytest.raises(InputError, match="G B"):
        dvsc_law(np.zeros(2), np.zeros(2), np.zeros(2), A=A, B=Bv, G=G0, K=K, phi=PHI)
    with pytest.raises(InputError, match="G B"):
        DvscController(A, Bv, G0, K, PHI)
    ok = np.array([1.0, 1.0])
    dvsc_law(np.zeros(2), np.zeros(2), np.zeros(2), A=A, B=Bv, G=ok, K=K, phi=PHI)
    assert DvscController(A, Bv, ok, K, PHI).GB == pytest.approx(1.01)


def test_memory_estimate_is_in_the_message_and_the_limit_is_an_option(monkeypatch):
    monkeypatch.delenv("DVSC_SIM_MEMORY_LIMIT", raising=False)
    with pytest.raises(InputError, match=r"about 24 GB .* 200000000 steps.* limit of 0\.01 GB"):
        _run(n_steps=int(2e8), memory_limit=1e7)
    with pytest.raises(InputError, match="limit"):
        simulate_batch(PLANT, OBS, CTL, n_steps=100_000, ts=TS, n_traj=10_000, memory_limit=1e8)
    assert abs(memory_limit(0.5) - 2 * memory_limit(0.25)) <= 2 and memory_limit(1e9) == 10**9
    monkeypatch.setenv("DVSC_SIM_MEMORY_LIMIT", "2e9")
    assert memory_limit() == 2_000_000_000
    monkeypatch.setenv("DVSC_SIM_MEMORY_LIMIT", "lots")
    with pytest.raises(InputError, match="DVSC_SIM_MEMORY_LIMIT"):
        memory_limit()
    monkeypatch.setenv("DVSC_SIM_MEMORY_LIMIT", "2e9")
    r = _run(n_steps=200, record=("y",), record_states=False)  # small runs are untouched
    assert r.y.shape == (200,)


# ------------------------------------------------------------------ interop (issue 15.1)
SYS = control.ss(A, B, C, 0.0, TS)
TF = control.ss2tf(SYS)


def _matrix_run(**kw):
    return simulate_obdvsc(PLANT, OBS, CTL, n_steps=60, ts=TS, x0=[0.1, 0.0], method="reference", **kw)


INTEROP = [
    ("simulate_obdvsc with a StateSpace plant",
     lambda: simulate_obdvsc(SYS, OBS, CTL, n_steps=60, x0=[0.1, 0.0], method="reference").y,
     lambda: _matrix_run().y),
    ("simulate_obdvsc with Plant.from_system",
     lambda: simulate_obdvsc(Plant.from_system(SYS), OBS, CTL, n_steps=60, x0=[0.1, 0.0], method="reference").y,
     lambda: _matrix_run().y),
    ("Observer.plant(sys, H)",
     lambda: simulate_obdvsc(PLANT, Observer.plant(SYS, H[:, 0]), CTL, n_steps=60, ts=TS, x0=[0.1, 0.0],
                             method="reference").y,
     lambda: _matrix_run().y),
    ("Observer.bias(sys, H)",
     lambda: Observer.bias(SYS, np.ones(3) * 0.1).A,
     lambda: Observer.bias(A, B, C, np.ones(3) * 0.1).A),
    ("simulate_batch with a StateSpace plant",
     lambda: simulate_batch(SYS, OBS, CTL, n_steps=60, x0=[0.1, 0.0], n_traj=2, method="reference").y[1],
     lambda: _matrix_run().y),
    ("simulate_loop with a TransferFunction plant (same input-output map)",
     lambda: simulate_loop(TF, LinearController(control.tf([2000.0, -1600.0], [1.0, 0.0], TS)), n_steps=60,
                           structure=LoopStructure(setpoint=1.0), method="reference").y,
     lambda: simulate_loop(SYS, LinearController(control.ss([[0.0]], [[1.0]], [[-1600.0]], [[2000.0]], TS)),
                           n_steps=60, structure=LoopStructure(setpoint=1.0), method="reference").y),
    ("LtiBlock from a TransferFunction", lambda: LtiBlock(control.tf([1.0], [1.0, -0.5], TS)).dc_gain(),
     lambda: 2.0),
    ("ShapedNoise from a TransferFunction",
     lambda: ShapedNoise(control.tf([20.0], [1.0, 20.0]), rms=0.05).discrete(TS).Ad,
     lambda: ShapedNoise(([[-20.0]], [[20.0]], [[1.0]], 0.0), rms=0.05).discrete(TS).Ad),
    ("sampled_data_response with a continuous StateSpace",
     lambda: sampled_data_response(control.ss([[0.0, 1.0], [0.0, 0.0]], [[0.0], [1.0]], [[1.0, 0.0]], 0.0), OBS, CTL,
                                   ts=TS, n_steps=30, n_sub=3, x0=[0.1, 0.0], method="reference").y_fine[::3],
     lambda: simulate_obdvsc(PLANT, OBS, CTL, n_steps=30, ts=TS, x0=[0.1, 0.0], method="reference").y),
    ("step_response with a StateSpace plant",
     lambda: step_response(SYS, None, None, control.ss([[0.0]], [[1.0]], [[-1600.0]], [[2000.0]], TS), [1.0],
                           t_final=0.5).y,
     lambda: step_response(A, B, C, control.ss([[0.0]], [[1.0]], [[-1600.0]], [[2000.0]], TS), [1.0], dt=TS,
                           t_final=0.5).y),
]


@pytest.mark.parametrize("what,got,want", INTEROP, ids=[c[0] for c in INTEROP])
def test_python_control_systems_are_accepted(what, got, want):
    a, b = np.asarray(got(), float), np.asarray(want(), float)
    assert a.shape == b.shape
    assert np.allclose(a, b, rtol=1e-9, atol=1e-12 * max(np.max(np.abs(b)), 1.0)), what
