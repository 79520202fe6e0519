"""The multi-input DVSC with a current observer (dvsc.pipeline.dual_current): identities, recovery, simulation,
search and the cached choice."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from dvsc.analysis.mimo import dual_loop, mimo_analysis
from dvsc.design.multi_implemented import MultiImplementedController, multi_implemented_controller
from dvsc.errors import InputError
from dvsc.pipeline.dual import design_dual_dvsc, dual_blocks, dual_target
from dvsc.pipeline.dual_current import CurrentDvscController, current_dvsc_controller, loop_view
from dvsc.pipeline.dual_design import DualSettings, redesign
from dvsc.pipeline.dual_search import search_dual_dvsc
from dvsc.pipeline.dual_sim import simulate_dual

ROOT = Path(__file__).resolve().parents[2]
#: analytic vs simulated 3-sigma on 2^15 correlated samples (as tests/dual/test_dual_sim.py: ~1.5 % standard
#: deviation of the estimate, four of them)
SIM_RTOL = 0.06
N_STEPS = 1 << 15
#: both crossovers are read from log grids with interpolation: 0.5 % is a few grid steps
CROSSOVER_RTOL = 5e-3
TARGET_HZ = 3000.0


@pytest.fixture(scope="module")
def blocked(plant):
    return plant.with_input_blocks(*dual_blocks(plant))


@pytest.fixture(scope="module")
def target(blocked):
    return dual_target(blocked, crossover_hz=TARGET_HZ)


@pytest.fixture(scope="module")
def pair(blocked, target, setup):
    kw = dict(setup=setup, alphas=(-0.5, -0.6), rho=1e6, pzt_weight=0.1)
    return (design_dual_dvsc(blocked, target, observer="prediction", **kw),
            design_dual_dvsc(blocked, target, observer="current", **kw))


def test_the_current_form_is_the_law_on_the_filtered_estimate(blocked, target, pair):
    pred, cur = pair
    k = cur.controller
    assert isinstance(k, CurrentDvscController) and cur.observer == "current" and pred.observer == "prediction"
    # the same hyperplane: only the observer differs
    assert np.array_equal(k.law.G, pred.controller.law.G) and np.array_equal(k.law.F, pred.controller.law.F)
    F, G, M, C = k.law.F, k.law.G, k.M, k.model_C
    assert np.allclose(k.D, np.vstack([-F, -G]) @ M @ np.array([[1.0, -1.0]]))
    assert np.allclose(k.H, blocked.A @ M) and np.array_equal(M, target.M)
    # the applied form closed with u_a = u_c is the linear controller
    Aa, Ba, Ca, Da = k.applied_form()
    m = k.m
    assert np.allclose(Aa + Ba[:, 2:] @ Ca[:m], k.A) and np.allclose(Ba[:, :2] + Ba[:, 2:] @ Da[:m, :2], k.B)
    # the twin is the prediction-form controller of the same law and target
    tw = k.model_twin()
    ref = multi_implemented_controller((blocked.A, blocked.B, blocked.head), k.law.G, K=k.law.K, phi=k.law.phi,
                                       H=target.H, ts=blocked.ts, names=("vcm", "pzt"))
    assert isinstance(tw, MultiImplementedController) and np.allclose(tw.A, ref.A) and np.allclose(tw.B, ref.B)
    v = loop_view(k)
    assert type(v) is MultiImplementedController and v.outputs == k.outputs and loop_view(tw) is tw


def test_the_current_form_recovers_the_target_crossover(pair):
    """The prediction form's extra sample holds its loop below the target (module docstring)."""
    pred, cur = pair
    assert abs(cur.analysis.crossover_hz / cur.target_crossover_hz - 1) < CROSSOVER_RTOL  # the target's own crossing
    assert pred.analysis.crossover_hz < 0.9 * pred.target_crossover_hz
    assert cur.analysis.pm_deg > pred.analysis.pm_deg
    assert cur.analysis.peak_sensitivity_db < pred.analysis.peak_sensitivity_db
    assert cur.analysis.three_sigma < pred.analysis.three_sigma


def test_simulation_inside_the_layer_and_against_the_analysis(blocked, setup, pair):
    k = pair[1].controller
    nl = simulate_dual(blocked, k, setup, n_steps=4096, stroke=None)
    short = simulate_dual(blocked, k, setup, n_steps=4096, stroke=None, linear=True)
    assert nl.fraction_outside == 0  # phi = 4 sigma_S: the run stays in the layer
    assert np.allclose(nl.pes, short.pes, rtol=0, atol=1e-12 * np.abs(short.pes).max())
    lin = simulate_dual(blocked, k, setup, n_steps=N_STEPS, stroke=None, linear=True)
    a = mimo_analysis(dual_loop(blocked, loop_view(k), disturbances=setup.disturbances))
    assert abs(lin.three_sigma / a.three_sigma - 1) < SIM_RTOL
    assert abs(lin.pzt_three_sigma / a.pzt_three_sigma - 1) < SIM_RTOL


def test_stroke_limited_run_with_the_anti_windup(blocked, setup, pair):
    k = pair[1].controller
    small = 0.5 * pair[1].analysis.pzt_three_sigma
    r = simulate_dual(blocked, k, setup, n_steps=4096, stroke=small, name="DVSC")
    assert r.max_displacement <= small and r.fraction_at_limit > 0.05 and np.isfinite(r.three_sigma)
    assert r.pes_aw is not None and np.any(r.pes_aw != 0)


def test_search_chooses_the_observer_and_redesign_rebuilds_it(plant, setup):
    s = search_dual_dvsc(plant, setup, crossovers_hz=[TARGET_HZ], observers=("prediction", "current"))
    obs = [p["observer"] for p in s.points]
    assert obs == ["prediction", "current"] and s.best.observer == "current"
    pes = {p["observer"]: p["pes_percent"] for p in s.points}
    assert pes["current"] < pes["prediction"]
    choice = {"dvsc": {k: s.best_point[k] for k in ("crossover_hz", "pzt_noise", "rho", "pzt_weight", "alphas",
                                                     "observer")},
              "baseline": {"vcm_crossover_hz": 800.0, "pzt_crossover_hz": 2500.0}}
    d, _ = redesign(plant, setup, DualSettings(), choice)
    assert d.observer == "current"
    assert np.array_equal(d.controller.A, s.best.controller.A) and np.array_equal(d.controller.D, s.best.controller.D)
    # a choice without the key (files and caches from before) is the prediction form
    old = {**choice, "dvsc": {k: v for k, v in choice["dvsc"].items() if k != "observer"}}
    d0, _ = redesign(plant, setup, DualSettings(), old)
    assert d0.observer == "prediction" and type(d0.controller) is MultiImplementedController


def test_bad_observer_and_controller(blocked, target, setup):
    with pytest.raises(InputError, match="observer"):
        design_dual_dvsc(blocked, target, setup=setup, observer="filter")
    with pytest.raises(InputError, match="one measured output"):
        current_dvsc_controller((np.eye(2), np.eye(2), np.eye(2)), np.eye(2), K=0.5, phi=1.0, M=[[0.1], [0.1]],
                                ts=1e-4)
    with pytest.raises(InputError, match="names"):
        current_dvsc_controller((np.eye(2), np.eye(2), [[1.0, 1.0]]), np.eye(2), K=0.5, phi=1.0, M=[[0.1], [0.1]],
                                ts=1e-4, names=("a",))


def test_design_file_key():
    from dvsc.project.api import check_file
    from dvsc.project.build_dual import settings_of

    from dvsc.project.schema_dual import EXAMPLE_DUAL, parse_dual_design

    assert settings_of(parse_dual_design(EXAMPLE_DUAL, "d.toml")).observers == ("prediction",)  # the default
    new = settings_of(check_file(ROOT / "examples" / "dual_stage.toml").spec)
    assert new.observers == ("current", "prediction") and new.dvsc_kwargs()["observers"] == new.observers
