"""Example 3.1 (Section 3.4): LQG/LTR of the RPV, continuous and discrete (ts = 1e-4)."""

from __future__ import annotations

import json

import numpy as np
import pytest

from dvsc.simulate.linear import step_metrics
from dvsc.studies.example_3_1 import FIGURES, run_example_3_1


@pytest.fixture(scope="module")
def ex31():
    return run_example_3_1(n_omega=200)


def test_four_cases(ex31):
    keys = sorted(c.key for c in ex31.cases)
    assert keys == ["athans/continuous", "athans/discrete", "odell/continuous", "odell/discrete"]
    assert ex31.rhos == (1e-1, 1e-5, 1e-10, 1e-15)


def test_target_crossover_near_10_rad_s(ex31):
    """Figures 3.4 / 3.10: mu = 0.01 puts the target crossover near 10 rad/s."""
    for c in ex31.cases:
        assert 8.0 <= c.target_loop.crossover_min <= c.target_loop.crossover <= 14.0, c.key


def test_recovery_improves_as_rho_falls(ex31):
    """Figures 3.5, 3.6, 3.11, 3.12: sigma(G K) approaches sigma(C Phi H) as rho -> 0."""
    for c in ex31.cases:
        errs = [r.max_relative_error_db_below_crossover for r in c.recovery]
        gaps = [abs(np.log(r.compensator_crossover / r.target_crossover)) for r in c.recovery]
        assert all(a > b for a, b in zip(errs, errs[1:])), (c.key, errs)
        assert all(a > b for a, b in zip(gaps, gaps[1:])), (c.key, gaps)
        assert errs[-1] < -18.0, c.key
        assert abs(c.recovery[-1].compensator_crossover / c.recovery[-1].target_crossover - 1) < 0.06


def test_riccati_solutions_accurate_down_to_rho_1e_15(ex31):
    """ERRATA: an unchecked lqr is 5 % wrong at rho = 1e-15; the checked residual must be <= 1e-10."""
    for c in ex31.cases:
        assert c.target.kalman.residual <= 1e-10
        for d in c.designs:
            assert d.riccati_residual <= 1e-10, (c.key, d.rho)
            ev = d.closed_loop_poles
            assert np.all(np.abs(ev) < 1) if c.discrete else np.all(ev.real < 0)


def test_step_responses_rho_1e_10(ex31):
    """Figures 3.9 / 3.13: ref = [-0.1, 0.1], well damped, zero steady-state error.

    Measured: within 10 % of the reference by 0.2-0.65 s in every channel ("settling
    near 0.5 s"); the 2 % settling time is longer (1-5 s) because of a slow
    closed-loop mode from the plant zero at s = -0.024 that rho = 1e-10 does
    not fully recover.
    """
    for c in ex31.cases:
        st = c.step
        assert st is not None and c.step_rho == 1e-10
        np.testing.assert_allclose(st.metrics.final_value, [-0.1, 0.1], rtol=1e-12)
        assert np.all(np.abs(st.metrics.steady_state_error) <= 1e-12)
        t10 = step_metrics(st.t, st.y, st.ref, final_value=st.metrics.final_value, band=0.10).settling_time
        assert np.all(t10 <= 0.8), (c.key, t10)
        assert np.all(st.metrics.overshoot_percent < 15.0)
        for mg in c.step_margins:
            assert mg.closed_loop_stable and mg.pm > 45.0


def test_discrete_steps_follow_continuous(ex31):
    for m in ("athans", "odell"):
        a = ex31.case(m, False).step
        b = ex31.case(m, True).step
        idx = np.searchsorted(b.t, a.t[::50] - 1e-12)
        assert np.max(np.abs(b.y[idx] - a.y[::50])) < 1e-3


def test_figure_data_and_json(ex31):
    for f in FIGURES:
        d = ex31.figure_data(f)
        assert d["figure"] == f
    d = ex31.figure_data("3.5")
    assert set(d["sigma_db"]) == {"target", "rho = 0.1", "rho = 1e-05", "rho = 1e-10", "rho = 1e-15"}
    assert len(d["omega"]) == 200
    s = json.dumps(ex31.to_dict())
    assert "athans/discrete" in s


def test_plot_figures(ex31):
    pytest.importorskip("matplotlib")
    import matplotlib.pyplot as plt

    for f in ("3.4", "3.11", "3.13"):
        ax = ex31.plot(f)
        assert ax.get_title().startswith(f"Figure {f}")
    plt.close("all")
