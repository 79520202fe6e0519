"""The stroke-limited simulation (issue 17, Done when: the stroke limit is honoured in simulation; inside the
layer the nonlinear law equals the linear feedback; analytic and simulated 3-sigma agree)."""

from __future__ import annotations

import numpy as np
import pytest

from dvsc.analysis.mimo import dual_loop, mimo_analysis
from dvsc.errors import InputError, SimulationError
from dvsc.pipeline.dual import design_dual_dvsc, dual_target
from dvsc.pipeline.dual_sim import simulate_dual

#: analytic vs simulated 3-sigma on 2^15 correlated samples: the standard deviation of the estimate is
#: ~1.5 %; 6 % leaves four of those (fixed seed, so the test is deterministic)
SIM_RTOL = 0.06
N_STEPS = 1 << 15


def test_analytic_and_simulated_three_sigma_agree_without_a_stroke(plant, setup, baseline):
    a = mimo_analysis(dual_loop(plant, baseline, disturbances=setup.disturbances))
    r = simulate_dual(plant, baseline, setup, n_steps=N_STEPS, stroke=None, name="baseline")
    assert abs(r.three_sigma / a.three_sigma - 1) < SIM_RTOL
    assert abs(r.pzt_three_sigma / a.pzt_three_sigma - 1) < SIM_RTOL
    assert r.fraction_at_limit == 0 and r.worst_excursion is None


def test_the_stroke_limit_is_honoured(plant, setup, baseline):
    small = 0.4 * mimo_analysis(dual_loop(plant, baseline, disturbances=setup.disturbances)).pzt_three_sigma
    r = simulate_dual(plant, baseline, setup, n_steps=4096, stroke=small)
    assert r.max_displacement <= small  # the head never sees more than the stroke
    assert np.all(np.abs(r.pzt) <= small)
    assert 0 < r.fraction_at_limit < 1 and r.worst_excursion > 1
    u_max = small / plant.pzt.dc_gain
    assert np.all(np.abs(r.u[:, 1]) <= u_max * (1 + 1e-15)) and r.fraction_command_limited > 0
    # a stroke the loop never reaches changes nothing
    big = simulate_dual(plant, baseline, setup, n_steps=4096, stroke=1e3)
    free = simulate_dual(plant, baseline, setup, n_steps=4096, stroke=None)
    assert big.fraction_at_limit == 0 and np.array_equal(big.pes, free.pes)


def test_inside_the_layer_the_nonlinear_law_is_the_linear_loop(plant, setup, dvsc_design):
    k = dvsc_design.controller
    nl = simulate_dual(plant, k, setup, n_steps=4096, stroke=None)
    lin = simulate_dual(plant, k, setup, n_steps=4096, stroke=None, linear=True)
    assert nl.fraction_outside == 0  # phi = 4 sigma_S: the run stays in the layer
    assert np.allclose(nl.pes, lin.pes, rtol=0, atol=1e-12 * np.abs(lin.pes).max())
    # a layer far thinner than the noise: the switching acts and the loops differ
    thin = design_dual_dvsc(plant, dvsc_design.target, setup=setup, alphas=dvsc_design.alphas, rho=dvsc_design.rho,
                            phi=1e-3 * dvsc_design.parameters.phi)
    r = simulate_dual(plant, thin.controller, setup, n_steps=2048, stroke=None)
    assert r.fraction_outside > 0.5
    assert not np.allclose(r.pes, simulate_dual(plant, thin.controller, setup, n_steps=2048, stroke=None,
                                                linear=True).pes)


def test_dvsc_with_the_stroke_limit(plant, setup, dvsc_design):
    """A stroke of half the PZT's 3-sigma: the loop pushes against it 15 % of the time."""
    k = dvsc_design.controller
    small = 0.5 * dvsc_design.analysis.pzt_three_sigma
    # the linear part of the law (inside the layers), the PZT voltage clipped behind the anti-windup
    r = simulate_dual(plant, k, setup, n_steps=4096, stroke=small, linear=True, name="DVSC")
    assert r.max_displacement <= small and r.fraction_at_limit > 0.05 and r.fraction_command_limited > 0
    assert np.all(np.abs(r.u[:, 1]) <= small / plant.pzt.dc_gain * (1 + 1e-15))
    assert np.isfinite(r.three_sigma) and "stroke limit" in r.summary()
    # the full law recovers with the anti-windup (tests/dual/test_dual_windup.py); without it (the PZT command
    # back-calculated into the observer) it does not: with the PZT held, the VCM row of the law alone leaves the
    # loop unstable, and the run says so (a typed error) instead of returning NaN. With the relative weights the
    # PZT carries the loop above ~400 Hz; H13's absolute weights (the VCM carries it) survive the same stroke.
    full = simulate_dual(plant, k, setup, n_steps=4096, stroke=small, name="DVSC")
    assert full.fraction_at_limit > 0.05 and full.max_displacement <= small and np.isfinite(full.three_sigma)
    with pytest.raises(SimulationError, match="diverged"):
        simulate_dual(plant, k, setup, n_steps=4096, stroke=small, anti_windup=False, name="DVSC")
    vcm_heavy = design_dual_dvsc(plant, dvsc_design.target, setup=setup, rho=1e6, pzt_weight=1.0, weights="absolute")
    small = 0.5 * vcm_heavy.analysis.pzt_three_sigma
    r = simulate_dual(plant, vcm_heavy.controller, setup, n_steps=4096, stroke=small, name="DVSC")
    assert r.max_displacement <= small and r.fraction_at_limit > 0.05 and np.isfinite(r.three_sigma)


def test_the_command_limit_acts_on_the_pzt_voltage_behind_the_blocks(plant, setup):
    """With controller blocks (the PZT integrator) the limit clips the PZT's voltage, not the block input."""
    from dvsc.pipeline.dual import dual_blocks

    blocked = plant.with_input_blocks(*dual_blocks(plant))
    d = design_dual_dvsc(blocked, dual_target(blocked, crossover_hz=2000.0, pzt_noise=0.3), setup=setup, rho=1e6,
                         pzt_weight=0.1)
    small = 0.5 * d.analysis.pzt_three_sigma
    r = simulate_dual(blocked, d.controller, setup, n_steps=2048, stroke=small, linear=True)
    u_max = small / plant.pzt.dc_gain
    assert r.fraction_command_limited > 0 and np.all(np.abs(r.u[:, 1]) <= u_max * (1 + 1e-12))
    assert r.max_displacement <= small
    # the recorded inputs are what the actuators got: the block input v through the blocks (input_map)
    free = simulate_dual(blocked, d.controller, setup, n_steps=512, stroke=None, linear=True)
    assert np.abs(free.u[:, 1]).max() > 0 and free.fraction_command_limited == 0


def test_bad_arguments():
    with pytest.raises(InputError, match="DualStagePlant"):
        simulate_dual("plant", None, None)
