"""Issue 11.2: every automatic choice is units invariant (property test, output scaled by 1e-6 .. 1e6).

The RHP-zero drive is rebuilt with its output in another unit (``y -> c y``,
disturbances and track pitch follow) and its input in another unit
(``u -> u / b``, the force noise follows), and designed by the rules
(:func:`dvsc.pipeline.rules_design.auto_design`: Kalman weights from the
noise statistics, integral action, auto-rho relative to the plant's gain,
``phi = "auto"``). The closed loop must be the same: the same closed-loop
poles, the same 3-sigma PES in % of the track pitch, the same margins; and
the choices must agree: the same relative rho, the same bias-pole frequency,
the same sliding-variable statistics relative to ``phi``.
"""

from __future__ import annotations

import functools
import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from dvsc.pipeline.rules_demo import demo_rhp_drive
from dvsc.pipeline.rules_design import auto_design
from dvsc.pipeline.rules_scale import absolute_rho, plant_scales, relative_rho
from dvsc.pipeline.target import design_target

#: Relative agreement of invariant figures: the designs solve the same problems in other units (Riccati
#: solutions to ~1e-12; the crossover bisection stops at 1e-9 decades of the Q scale).
RTOL = 1e-6
#: Absolute agreement of margins (dB, deg) and of closed-loop poles (|z| <= 1).
ATOL = 1e-6
RANGE = (1e-2, 1e10)


def _design(c: float, b: float):
    d = demo_rhp_drive(output_scale=c, input_scale=b)
    return d, auto_design(d.plant, d.disturbances, track_pitch=d.track_pitch, rho_range=RANGE, refine=2)


@functools.lru_cache(maxsize=None)
def _reference():
    return _design(1.0, 1.0)


def _loop_poles(d, r) -> np.ndarray:
    from dvsc.analysis.servo import servo_loop

    p = d.plant
    ev = np.linalg.eigvals(servo_loop((p.A, p.B, p.C, p.D), r.controller, ts=p.ts).A)
    return ev[np.lexsort((np.round(ev.imag, 9), np.round(ev.real, 9)))]


@settings(max_examples=6, deadline=None)
@given(st.floats(-6.0, 6.0), st.floats(-3.0, 3.0))
def test_rules_design_is_units_invariant(log_c, log_b):
    c, b = 10.0**log_c, 10.0**log_b
    d0, r0 = _reference()
    d1, r1 = _design(c, b)
    # the choices
    assert r1.rho_relative == pytest.approx(r0.rho_relative, rel=RTOL)
    assert r1.rho == pytest.approx(r0.rho / (c * b) ** 2, rel=RTOL)
    assert r1.integral.pole_rad_s == pytest.approx(r0.integral.pole_rad_s, rel=RTOL)
    assert r1.target.crossover == pytest.approx(r0.target.crossover, rel=RTOL)
    for k, v in r0.phi.stats.shares.items():  # S / phi has the same distribution, source by source
        assert r1.phi.stats.shares[k] / r1.parameters.phi**2 == pytest.approx(v / r0.parameters.phi**2, rel=RTOL)
    assert r1.phi.check.fraction_inside == pytest.approx(r0.phi.check.fraction_inside, rel=RTOL)
    # the closed loop
    assert np.allclose(_loop_poles(d1, r1), _loop_poles(d0, r0), rtol=0.0, atol=ATOL)
    m0, m1 = r0.score.members[0], r1.score.members[0]
    assert m1.three_sigma_percent == pytest.approx(m0.three_sigma_percent, rel=RTOL)
    for key in ("gain_margin_db", "phase_margin_deg", "peak_sensitivity_db"):
        assert getattr(m1, key) == pytest.approx(getattr(m0, key), abs=ATOL), key


@settings(max_examples=3, deadline=None)
@given(st.floats(-6.0, 6.0))
def test_crossover_target_is_units_invariant(log_c):
    """A crossover-specified target (Q scaled by bisection) gives the same observer poles in any output unit."""
    c = 10.0**log_c
    from dvsc.design.implemented import kalman_weights

    def poles(scale):
        d = demo_rhp_drive(output_scale=scale)
        w = kalman_weights((d.plant.A, d.plant.B, d.plant.C), d.disturbances, ts=d.plant.ts)
        t = design_target(d.plant, method="crossover", crossover=3000.0, G=w.G, Q=w.Q, R=float(w.R[0, 0]))
        return np.sort_complex(t.poles.astype(complex)), t.crossover

    (p0, w0), (p1, w1) = _target_reference(), poles(c)
    assert w1 == pytest.approx(w0, rel=RTOL)
    assert np.allclose(p1, p0, rtol=0.0, atol=ATOL)


@functools.lru_cache(maxsize=None)
def _target_reference():
    from dvsc.design.implemented import kalman_weights

    d = demo_rhp_drive()
    w = kalman_weights((d.plant.A, d.plant.B, d.plant.C), d.disturbances, ts=d.plant.ts)
    t = design_target(d.plant, method="crossover", crossover=3000.0, G=w.G, Q=w.Q, R=float(w.R[0, 0]))
    return np.sort_complex(t.poles.astype(complex)), t.crossover


def test_plant_scale_follows_the_units_exactly():
    g0 = plant_scales(demo_rhp_drive().plant).gain
    for c, b in ((1e-6, 1.0), (1e6, 1e-3), (25.4e-6, 7.0)):
        g = plant_scales(demo_rhp_drive(output_scale=c, input_scale=b).plant).gain
        assert g == pytest.approx(g0 * c * b, rel=1e-12)
    sc = plant_scales(demo_rhp_drive().plant)
    assert relative_rho(absolute_rho(1e5, sc), sc) == pytest.approx(1e5, rel=1e-15)
    assert math.isclose(sc.rho_unit * sc.gain**2, 1.0, rel_tol=1e-15)
