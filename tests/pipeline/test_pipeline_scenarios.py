"""Observers and scenarios (Figures 5.9-5.10), run with the numpy reference loop (no numba compile)."""

from __future__ import annotations

import numpy as np
import pytest

from dvsc import pipeline as P
from dvsc.errors import InputError
from dvsc.simulate import Bias


def test_one_track_step_settles_as_measured(ch5):
    # issue 5 note: the Chapter 5 one-track step settles (2 %) in 3.24 ms (Figure 5.9)
    obs = P.design_observer(ch5["plant"], ch5["target"])
    run = P.run_scenario(P.Scenario("one-track step", "step", 0.01, amplitude=1.0), ch5["plant"], obs,
                         ch5["designs"][0].G, ch5["params"], method="reference")
    assert run.metrics["settling_time"] == pytest.approx(3.24e-3, abs=0.005e-3)
    assert run.unit == "tracks" and run.metrics["final_error"] < 0.02
    assert run.to_dict(series=True)["series"]["y"][-1] == pytest.approx(1.0, abs=0.02)


def test_initial_output_starts_from_equilibrium(ch5):
    obs = P.design_observer(ch5["plant"], ch5["target"])
    s = P.Scenario("25 tracks", "initial", 0.004, initial_output=25.0)
    run = P.run_scenario(s, ch5["plant"], obs, ch5["designs"][0].G, ch5["params"], method="reference")
    assert run.result.y[0] * 17500 == pytest.approx(25.0, rel=1e-12)


def test_bias_observer_estimates_a_constant_input_bias():
    # eqs. 2.26-2.28: the augmented state converges to the bias at the plant input
    p = P.plant_from_modes([(1.0, 0.0, 0.0)], ts=1e-3)
    t = P.design_target(p, G="input", Q=1e4)
    prm = P.dvsc_parameters(alpha=-0.5, dt=1e-3, phi=1e-3)
    (d,) = P.design_hyperplanes(p, t.H, prm.alpha, rhos=[1e2])
    obs = P.design_observer(p, t, augmentation="bias", disturbance_weight=1.0)
    assert obs.observer.m == 3 and "dlqe" in obs.method
    s = P.Scenario("bias", "step", 1.0, amplitude=0.0, disturbance=Bias(0.5))
    run = P.run_scenario(s, p, obs, d.G, prm, feedforward=True, method="reference")
    assert run.result.d_hat[-1] == pytest.approx(0.5, rel=5e-3)


def test_equilibrium_and_seek_polynomial():
    x = P.equilibrium_state([[1.0, 0.1], [0.0, 0.9]], [[0.0], [0.1]], [[1.0, 0.0]], 3.0)
    assert x.tolist() == pytest.approx([3.0, 0.0])
    for n in (1, 2, 4, 7):
        assert len(P.seek_polynomial(n)) == n + 1
    tr = P.Trajectory()
    assert P.seek_polynomial(2, tr).tolist() == pytest.approx([1.0, 2 * tr.zeta * tr.wn, tr.wn**2])


@pytest.mark.parametrize("kw, match", [
    ({"kind": "ramp"}, "kind"), ({"duration": 0}, "duration"), ({"kind": "initial"}, "initial_state"),
])
def test_scenario_validation(kw, match):
    base = {"name": "s", "kind": "step", "duration": 0.01}
    with pytest.raises(InputError, match=match):
        P.Scenario(**{**base, **kw})


def test_observer_errors(ch5):
    with pytest.raises(InputError, match="augmentation"):
        P.design_observer(ch5["plant"], ch5["target"], augmentation="integral")
    with pytest.raises(InputError, match="disturbance model"):
        P.design_observer(ch5["plant"], ch5["target"], augmentation="disturbance-state")
    with pytest.raises(InputError, match="poles"):
        P.design_observer(ch5["plant"], ch5["target"], augmentation="bias", poles=[0.5, 0.5])


def test_placement_observer_poles(ch5):
    poles = [0.5, 0.6, 0.7, 0.8, 0.9]
    o = P.design_observer(ch5["plant"], ch5["target"], augmentation="bias", poles=poles)
    assert np.sort(np.abs(o.poles)) == pytest.approx(poles, rel=1e-6) and "placement" in o.method
