"""Issue 11.3: integral action (bias augmentation) as the default, its margins from the implemented loop.

Static error is computed exactly from the assembled closed loop (its DC gain
``C (I - A)^-1 B + D`` from a constant force ``d_in`` and from the target
``r`` to the PES), on the demo drive whose 90 Hz pivot mode makes a constant
force leave a static error without integral action.
"""

from __future__ import annotations

import numpy as np
import pytest
from rules_helpers import drive_design

from dvsc.analysis.servo import loop_margins, servo_loop
from dvsc.design.implemented import implemented_controller
from dvsc.pipeline.rules import integral_action

#: Integral action: the DC gain from a constant force to the PES vanishes to rounding (relative to the
#: open-loop plant's DC gain, 1 / pivot stiffness).
ZERO_DC = 1e-9


def _dc(loop, inp, out):
    A, B, C, D = loop.channel(inp, out)
    return float((C @ np.linalg.solve(np.eye(A.shape[0]) - A, B) + D)[0, 0])


def _plant_dc(p):
    return float((p.C @ np.linalg.solve(np.eye(p.n) - p.A, p.B) + p.D)[0, 0])


def test_integral_action_puts_the_bias_pole_at_crossover_over_ratio():
    _, r = drive_design()
    ia = r.integral
    assert ia.ratio == 5.0 and ia.pole_rad_s == pytest.approx(ia.crossover / 5.0, rel=0.01)
    assert ia.observer.observer.kind == "bias" and r.controller.feedforward


@pytest.mark.parametrize("integral", [True, False])
def test_static_error_is_zero_with_integral_action_only(integral):
    d, r = drive_design(integral=integral)
    p = d.plant
    loop = servo_loop((p.A, p.B, p.C, p.D), r.controller, ts=p.ts)
    g_force, g_ref = _dc(loop, "d_in", "pes"), _dc(loop, "r", "pes")
    scale = abs(_plant_dc(p))  # tracks per ampere at DC: 1 / (pivot stiffness)
    if integral:
        assert abs(g_force) < ZERO_DC * scale and abs(g_ref) < ZERO_DC
    else:
        assert abs(g_force) > 1e-3 * scale  # the pivot's spring and the force: a static error


def test_margins_are_those_of_the_augmented_loop_that_runs():
    """The reported margins are the implemented loop's (bias observer + feedforward), not the plain observer's."""
    d, r = drive_design()
    p = d.plant
    exact = loop_margins(servo_loop((p.A, p.B, p.C, p.D), r.controller, ts=p.ts))
    m = r.score.members[0]
    assert m.exact and m.phase_margin_deg == pytest.approx(exact.pm, abs=1e-9)
    assert m.gain_margin_db == pytest.approx(exact.gm_db, abs=1e-9)
    assert m.peak_sensitivity_db == pytest.approx(exact.peak_sensitivity_db, abs=1e-9)
    from dvsc.pipeline.scenarios import design_observer

    plain = design_observer(p, r.target)  # the same hyperplane and target filter without the bias state
    k0 = implemented_controller((p.A, p.B, p.C), r.G, K=r.parameters.K, phi=r.parameters.phi,
                                observer=plain.observer, ts=p.ts)
    m0 = loop_margins(servo_loop((p.A, p.B, p.C, p.D), k0, ts=p.ts))
    assert m0.pm - exact.pm > 1.0  # the integral action costs phase margin, and the report shows it


def test_integral_action_refuses_a_ratio_below_one():
    d, r = drive_design()
    with pytest.raises(ValueError, match="ratio must be > 1"):
        integral_action(d.plant, r.target, ratio=0.5)
