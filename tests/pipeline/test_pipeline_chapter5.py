"""The Chapter 5 design through the pipeline: pinned numbers (Sections 5.2-5.3, Figures 5.7-5.8).

Independent references where they exist: the target filter has a closed form
(ERRATA: ``P = p e1 e1'``, ``p^2 = q (p + 1)``, ``q = 0.05^2``, ``H = p/(1+p) e1``,
loop ``h/(z - 1)`` crossing 0 dB at ``(2/ts) asin(h/2)``), and the DVSC
constraints give ``gamma = 3.2e-6``, ``epsilon = 0.92`` (eq. 5.11). The
other figures are the values measured in the previous wave (issue 4 note),
pinned with tolerances well below any change a reader would see and well
above the solvers' rounding (F agrees across the two weight methods to 1e-7).
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from dvsc import pipeline as P

CH5_TS = 40e-6  # as conftest.CH5_TS


def test_target_filter_matches_the_closed_form(ch5):
    q = 0.05**2
    p = 0.5 * (q + math.sqrt(q * q + 4 * q))
    h = p / (1 + p)
    t = ch5["target"]
    assert t.H[:, 0] == pytest.approx([h, 0, 0, 0], abs=1e-14)
    # Figure 5.7: the crossover of h/(z - 1), solved to full precision by the loop evaluation
    assert t.crossover == pytest.approx(2 / CH5_TS * math.asin(h / 2), rel=1e-10)
    assert round(t.crossover, 2) == 1219.26


def test_dvsc_parameters_eq_5_11(ch5):
    prm = ch5["params"]
    assert prm.gamma == pytest.approx(3.2e-6, rel=1e-12) and prm.epsilon == pytest.approx(0.92, rel=1e-12)


def test_hyperplane_gain_rho_1e14(ch5):
    # Section 5.3, rho = 1e14 constrained (issue 3 note); 1e-7 relative: the least-squares and constrained
    # weights give F1 = 244.14478295 vs 244.14475927, so a 1e-7 band still separates the two methods
    F = ch5["analyses"][0].F[0]
    assert F == pytest.approx([244.14475927, 1.7867426e-2, 6.2880247e-7, 1.4846592e-11], rel=1e-7)


@pytest.mark.parametrize("i", [0, 1, 2])
def test_loop_figures(ch5, i):
    # rho = 1e14, 1e16, 1e17 are recovered to the same loop (saturated, identical to 1e-8)
    a = ch5["analyses"][i]
    assert a.crossover == pytest.approx(1119.55, abs=0.005)
    assert a.recovery_error_db == pytest.approx(-18.874, abs=5e-4)
    assert a.gain_margin_db == pytest.approx(23.38, abs=0.005)
    assert a.phase_margin_deg == pytest.approx(84.32, abs=0.005)
    assert a.peak_sensitivity == pytest.approx(1.0946, abs=5e-4)
    assert a.closed_loop_stable and a.margin_note is None
    # alpha is an eigenvalue of the sliding dynamics (eq. 2.37)
    assert np.min(np.abs(a.sliding_poles - (-0.92))) < 1e-9


def test_plant_diagnostics_name_the_sampling_zero(ch5):
    d = P.plant_diagnostics(ch5["plant"])
    # issue 4 note: recovery is limited by the sampling zero at -9.6813
    assert d.zeros_outside.size == 1 and d.zeros_outside[0].real == pytest.approx(-9.6813, abs=5e-5)
    assert not d.minimum_phase and "sampling zero" in d.warnings[0]
    (z,) = [z for z in d.zero_info if z.outside_unit_circle]
    assert z.kind == "sampling"  # relative degree 4 (eq. 5.6): ZOH sampling zeros, not plant zeros


def test_results_serialise_strictly(ch5):
    import json

    from dvsc._fs import dump_json

    for obj in (ch5["plant"], ch5["target"], ch5["analyses"][0], P.plant_diagnostics(ch5["plant"])):
        json.loads(dump_json(obj.to_dict()))
        assert len(repr(obj)) < 400


def test_auto_rho_finds_the_saturation(ch5):
    r = P.auto_rho(ch5["plant"], ch5["target"], -0.92, tolerance_db=-18.85, rho_min=1e4, rho_max=1e16)
    assert r.reached and 1e9 < r.rho < 1e11
    assert r.error_db <= -18.85 and r.design is not None
    # the design reused by the caller is the one the criterion was computed for
    a = P.analyse_hyperplane(ch5["plant"], ch5["target"], r.design, -0.92, rho=r.rho)
    assert a.recovery_error_db == pytest.approx(r.error_db, abs=1e-9)
