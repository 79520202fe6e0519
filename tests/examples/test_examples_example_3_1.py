"""Example 3.1 (Section 3.4): LQG/LTR of the RPV, continuous and discrete (ts = 1e-4)."""

from __future__ import annotations

import numpy as np
import pytest

from dvsc.examples.example_3_1 import STUDY_ARGS, claims, figures, step_horizon


@pytest.fixture(scope="module")
def ex31(reports):
    """The study behind ``dvsc reproduce example-3.1`` (run_example_3_1(**STUDY_ARGS))."""
    r = reports["example-3.1"].study
    assert r.rhos == STUDY_ARGS["rhos"] and r.t_final == STUDY_ARGS["t_final"]
    return r


def test_four_cases_and_weights(ex31):
    assert [c.key for c in ex31.cases] == ["athans/continuous", "odell/continuous", "athans/discrete", "odell/discrete"]
    assert ex31.rhos == (1e-1, 1e-5, 1e-10, 1e-15)


def test_targets_are_the_thesis_filters(ex31):
    """eq. 3.18: mu = 1/10^2; the discrete target gain is H = A_d M (ERRATA on listing B.2)."""
    for c in ex31.cases:
        assert c.target.mu == pytest.approx(1e-2, rel=1e-15)
        assert np.all(np.abs(c.target.observer_poles) < 1) if c.discrete else np.all(c.target.observer_poles.real < 0)


def test_recovered_loops_are_stable_and_accurate(ex31):
    """ERRATA: an unchecked lqr is 5 % wrong at rho = 1e-15; every design here has residual <= 1e-10."""
    for c in ex31.cases:
        for d in c.designs:
            assert d.riccati_residual <= 1e-10, (c.key, d.rho)
            ev = d.closed_loop_poles
            assert np.all(np.abs(ev) < 1) if c.discrete else np.all(ev.real < 0)


def test_steady_state_is_the_reference(ex31):
    """Free integrators at both inputs: the closed-loop DC gain is I, so y(inf) = ref exactly (Figures 3.9, 3.13)."""
    for c in ex31.cases:
        np.testing.assert_allclose(c.step.metrics.final_value, [-0.1, 0.1], rtol=1e-12)


def test_discrete_steps_follow_continuous(ex31):
    """At ts = 1e-4 s (1e3 x faster than the 10 rad/s loop) the discrete design tracks the continuous one."""
    for m in ("athans", "odell"):
        a, b = ex31.case(m, False).step, ex31.case(m, True).step
        idx = np.searchsorted(b.t, a.t[::50] - 1e-12)
        assert np.max(np.abs(b.y[idx] - a.y[::50])) < 1e-3


def test_step_figures_show_every_cited_settling_time(ex31):
    """Issue 15.7: Figures 3.9 / 3.13 run to (1.2 x) the slowest 2 % settling time their claims cite (4.63 s),
    and mark each channel's settling time; the old figures stopped at 2 s."""
    figs = {f.number: f for f in figures(ex31)}
    cited = {c.id: c for c in claims(ex31)}
    for base, fig in (("continuous", "3.9"), ("discrete", "3.13")):
        t2 = cited[f"example3_1.settling.{base}"].value["settling_time_2pct"]
        slowest = max(max(v) for v in t2.values())
        assert slowest == pytest.approx(4.63, abs=0.01)
        for j, panel in enumerate(figs[fig].spec.panels):
            assert panel.option("xlim")[1] >= slowest
            marked = sorted(x for x, _ in panel.option("vlines"))
            assert marked == pytest.approx(sorted(v[j] for v in t2.values()))
        assert step_horizon([slowest], ex31.t_final) == 6.0


def test_legends_have_one_precision(ex31):
    figs = {f.number: f for f in figures(ex31)}
    labels = [c["label"] for c in figs["3.5"].spec.panels[0].curves]
    assert labels == ["target loop", "G K, rho = 0.1", "G K, rho = 1e-5", "G K, rho = 1e-10", "G K, rho = 1e-15"]
