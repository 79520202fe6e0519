"""The DVSC's anti-windup for the PZT stroke limit (issue 17 follow-up: the multi-input loop diverged once the
limit acted).

The controller is the example's (``examples/dual_stage.toml`` reduced as in tests/dual_files: the PZT
integrator and the notches in the design model, crossover 2 kHz, PZT noise 0.3, PZT weight 0.1). The
compensator (:func:`dvsc.design.multi_implemented.anti_windup`, model-recovery anti-windup) feeds the
controller ``y - C xi``, ``xi`` the model's response to what the command limit took away ``d = u_clip - u``.
With the design model exact the plant is the unlimited loop plus that response, so the controller sees the
loop it would have had without the limit: its PZT command is the unlimited run's, ``d`` is known from that
run alone, and the limited run's PES is the unlimited one plus ``C xi`` (module docstring of
:mod:`dvsc.pipeline.dual_sim`). The tests check that identity (to rounding) with the command limit alone,
the PES it predicts with the end stop acting too, and that the former loop (back-calculation) diverges on
the same runs.
"""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

from dvsc.analysis.mimo import dual_loop, dual_responses
from dvsc.design.multi_implemented import anti_windup
from dvsc.errors import SimulationError
from dvsc.pipeline.dual import design_dual_dvsc, dual_blocks, dual_target
from dvsc.pipeline.dual_sim import simulate_dual

N_STEPS = 8192
#: The limited and unlimited runs add the same terms in other groupings (the plant state holds both the
#: unlimited loop and ``xi``): they differ by rounding only, grown through the loop and the compensator's
#: slow poles (|z| ~ 0.993): measured 2e-13 (linear layers) and 1e-11 (layers 0.1x, ``C xi`` 5x the PES)
#: of the larger signal. 1e-9 leaves two orders; a controller that saw the limit would miss by ~1 (the size
#: of ``C xi``)
ROUNDING = 1e-9
#: The sensitivity's peak on this grid (4000 points to Nyquist, 5 Hz apart: the peak near 2.6 kHz is
#: ~300 Hz wide, so the grid misses less than 0.1 % of it)
GRID_POINTS = 4000


@pytest.fixture(scope="module")
def example(plant, setup):
    """``(blocked plant, controller, unlimited run)`` of the example's design."""
    blocked = plant.with_input_blocks(*dual_blocks(plant))
    d = design_dual_dvsc(blocked, dual_target(blocked, crossover_hz=2000.0, pzt_noise=0.3), setup=setup, rho=1e6,
                         pzt_weight=0.1)
    free = simulate_dual(blocked, d.controller, setup, n_steps=N_STEPS, stroke=None)
    return blocked, d.controller, free


def _thin(k):
    """Boundary layers 0.1x as wide (the same alphas): the law switches on most steps."""
    return dataclasses.replace(k, law=dataclasses.replace(k.law, phi=0.1 * k.law.phi, K=0.1 * k.law.K))


def _predicted_aw(k, blocked, free, u_max):
    """``C xi`` of the compensator driven by the deficit of the unlimited run's PZT command (its own loop)."""
    aw = anti_windup(k, blocked.input_blocks)
    u = free.u[:, 1]
    deficit = np.clip(u, -u_max, u_max) - u
    xi, out = np.zeros(aw.A.shape[0]), np.empty(len(u))
    for i, d in enumerate(deficit):
        out[i] = aw.C @ xi
        xi = aw.closed @ xi + aw.Bu * d  # A - B F_aw formed once: its own rounding, not the loop's
    return out


def _former_loop_fails(blocked, k, setup, stroke, compensated):
    """The back-calculation loop at the same stroke: it diverges (a typed error) or its PES is over 10x the
    compensated one's (the compensated runs here stay within 3.5x of their unlimited loops; the former loop
    reaches ~2e4x)."""
    try:
        old = simulate_dual(blocked, k, setup, n_steps=N_STEPS, stroke=stroke, anti_windup=False)
    except SimulationError:
        return True
    return old.three_sigma > 10 * compensated.three_sigma


@pytest.mark.parametrize("case", ["linear layers, stroke 0.5x PZT 3-sigma", "layers 0.1x, file stroke"])
def test_the_controller_sees_the_loop_without_the_limit(example, setup, case):
    """The command limit alone (the end stop out of reach), acting on over 10 % of the steps: the PES less
    ``C xi`` is the unlimited run's, and ``C xi`` the compensator's response to the unlimited run's deficit,
    to rounding, for the linear law and for the switching one (its inputs are the unlimited loop's)."""
    blocked, k, free = example
    if case.startswith("layers"):
        k = _thin(k)
        free = simulate_dual(blocked, k, setup, n_steps=N_STEPS, stroke=None)
        stroke = blocked.stroke
    else:
        stroke = 0.5 * free.pzt_three_sigma
    u_max = stroke / abs(blocked.pzt.dc_gain)
    r = simulate_dual(blocked, k, setup, n_steps=N_STEPS, stroke=stroke, end_stop=False)
    assert r.fraction_command_limited > 0.1
    if case.startswith("layers"):
        assert r.fraction_outside > 0.5  # the switching law acts
    assert np.all(np.abs(r.u[:, 1]) <= u_max * (1 + 1e-15))
    scale = max(np.max(np.abs(free.pes)), np.max(np.abs(r.pes_aw)))
    assert np.max(np.abs(r.pes - r.pes_aw - free.pes)) <= ROUNDING * scale
    assert np.max(np.abs(r.pes_aw - _predicted_aw(k, blocked, free, u_max))) <= ROUNDING * scale
    assert np.max(np.abs(r.pes_aw)) > np.max(np.abs(free.pes))  # the limit changed the PES (the identity is not 0 = 0)


@pytest.mark.parametrize("fraction", [0.5, 0.25])
def test_the_pes_degrades_as_predicted_with_the_end_stop(example, setup, fraction):
    """Stroke 0.5x / 0.25x the unlimited PZT 3-sigma (the limit acts on ~15 % / ~48 % of the steps), end stop and
    command limit: the loop stays bounded, the stroke is honoured, and the 3-sigma PES is the unlimited run's
    plus the compensator's response to its deficit (1.2x / 1.9x the unlimited PES). The prediction leaves out
    the end stop acting beyond the command limit (the PZT's modes overshoot its static gain), an output
    disturbance ``delta = y_p,eff - y_p`` on the head position whose share of the PES is at most
    ``max |S| rms(delta) / sigma`` (the loop's sensitivity ``S``; 2.5 % here): the tolerance."""
    blocked, k, free = example
    stroke = fraction * free.pzt_three_sigma
    u_max = stroke / abs(blocked.pzt.dc_gain)
    r = simulate_dual(blocked, k, setup, n_steps=N_STEPS, stroke=stroke, name="DVSC")
    assert r.fraction_at_limit > 0.1 and np.isfinite(r.three_sigma)
    assert r.max_displacement <= stroke and np.all(np.abs(r.pzt) <= stroke)
    assert np.all(np.abs(r.u[:, 1]) <= u_max * (1 + 1e-15))
    predicted = 3.0 * np.std(free.pes + _predicted_aw(k, blocked, free, u_max))
    f = np.linspace(0.5 / blocked.ts, 0.0, GRID_POINTS, endpoint=False)[::-1]
    s_peak = np.max(np.abs(dual_responses(dual_loop(blocked, k, disturbances=setup.disturbances), f).S))
    delta = r.pzt - r.pzt_demand
    share = s_peak * np.sqrt(np.mean(delta ** 2)) / (predicted / 3.0)
    assert 0 < share < 0.05  # the end stop acts, and the prediction is meaningful
    assert abs(r.three_sigma / predicted - 1) <= share
    assert r.three_sigma > free.three_sigma  # degraded, not improved: the deficit shows in the PES
    assert _former_loop_fails(blocked, k, setup, stroke, r)


def test_thin_layers_stay_bounded_at_the_file_stroke(example, setup):
    """Layers 0.1x as wide with the example's stroke (the switching law's PZT command exceeds it on ~10 % of the
    steps): bounded, the stroke honoured, and the former loop diverges (its PES ~1000x the compensated one's)."""
    blocked, k, _ = example
    k = _thin(k)
    r = simulate_dual(blocked, k, setup, n_steps=N_STEPS, name="DVSC")
    assert r.fraction_at_limit > 0.05 and np.isfinite(r.three_sigma)
    assert r.max_displacement <= blocked.stroke
    assert _former_loop_fails(blocked, k, setup, blocked.stroke, r)
