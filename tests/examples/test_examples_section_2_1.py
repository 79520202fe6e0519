"""Section 2.1 (Figures 2.2, 2.3, 2.5): the double-integrator runs against closed forms."""

from __future__ import annotations

import math

import numpy as np
import pytest

from dvsc.errors import InputError
from dvsc.examples.section_2_1 import PARAMS, figures, run_section_2_1


@pytest.fixture(scope="module")
def r():
    return run_section_2_1(**PARAMS)


def test_reaching_time_and_point_equal_the_closed_form(r):
    """Eq. 2.10 / Figure 2.2 with u = -1 from x0 = (1, 0), m = 1: S(t) = 1 - t - t^2/2 = 0 at t = sqrt(3) - 1,
    where y = 1 - t^2/2 and ydot = -t. Independent of the code: solved by hand here."""
    t = math.sqrt(3.0) - 1.0
    assert r.analytic_reach_time == pytest.approx(t, rel=1e-14)
    np.testing.assert_allclose(r.analytic_reach_state, [1 - t * t / 2, -t], rtol=1e-14)
    # the sampled run (h_ideal = 1e-4 s) switches at the first sample past t_r: within one period
    assert 0.0 <= r.ideal.reach_time - t < r.ideal.h


def test_sliding_follows_the_exponential_of_the_sliding_line(r):
    """On S = m y + ydot = 0 the motion is y' = -m y: y(t) = y1 exp(-m (t - t1)) (Figure 2.2).
    The sampled sgn law (h = 1e-4 s) chatters at O(h): error measured 2.7e-5."""
    i = r.ideal.reach_index
    t1, y1 = r.ideal.t[i], r.ideal.x[i, 0]
    y = y1 * np.exp(-r.m * (r.ideal.t[i:] - t1))
    assert np.max(np.abs(r.ideal.x[i:, 0] - y)) < 1e-4
    assert r.ideal_sliding_max_error == pytest.approx(2.69e-5, rel=0.01)  # O(h): 1 % of the measured value


def test_sampled_switch_chatters_and_the_boundary_layer_does_not(r):
    """Figure 2.3 vs 2.5 at the same period h = 0.08 s: 47 sign changes of S vs none (exact counts)."""
    assert r.chattering.after_reach_sign_changes == 47
    assert r.boundary_layer.after_reach_sign_changes == 0
    assert r.boundary_layer.stayed_in_layer and not r.chattering.stayed_in_layer
    # inside the layer eq. 2.19 makes S' = -(K/phi) S: S decays by exp(-K h / phi) per period (exact ZOH of the
    # law computed at the samples is not exactly that, but it is monotone and one-signed)
    s = r.boundary_layer.S[r.boundary_layer.reach_index:]
    assert np.all(np.diff(np.abs(s)) <= 0) and np.all(np.sign(s) == np.sign(s[0]))


def test_exact_zoh_integration_of_the_double_integrator(r):
    """Between samples the plant is integrated exactly: x(k+1) = [[1, h], [0, 1]] x(k) + [h^2/2, h] u(k)."""
    run = r.chattering
    h = run.h
    pred = run.x[:-1] @ np.array([[1.0, 0.0], [h, 1.0]]) + np.outer(run.u[:-1], [h * h / 2, h])
    np.testing.assert_allclose(run.x[1:], pred, rtol=1e-13, atol=1e-15)


def test_figures_show_the_whole_runs(r):
    fs = {f.number: f for f in figures(r)}
    assert list(fs) == ["2.2", "2.3", "2.5"]
    t_curve = fs["2.3"].spec.panels[1].curves[0]["t"]
    assert t_curve[-1] == pytest.approx(PARAMS["t_final"])  # the chattering is shown to the end
    assert fs["2.5"].spec.panels[1].option("phi") == PARAMS["phi"]


@pytest.mark.parametrize("kw", [{"m": 0.0}, {"h": -1.0}, {"phi": 0.0}, {"t_final": 0.0}])
def test_bad_parameters(kw):
    with pytest.raises(InputError, match="positive"):
        run_section_2_1(**kw)
