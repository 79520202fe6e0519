"""The dual-stage plant, the decoupled baseline and the MIMO loop analysis (issue 17, Deliver 3-4)."""

from __future__ import annotations

import math

import numpy as np
import pytest

from dvsc.analysis.mimo import dual_loop, mimo_analysis
from dvsc.design.dual_baseline import aliased_hz, decoupled_baseline, tune_pzt
from dvsc.errors import InputError
from dvsc.lti.freqresp import freqresp
from dvsc.models.dual_stage import Actuator, dual_stage_plant, example_pzt, example_vcm

#: identities that hold to rounding on these responses (|values| up to ~1e3)
RESPONSE_RTOL = 1e-9


def test_plant_blocks_are_the_actuators_sampled_with_their_delays(plant):
    assert len(plant.vcm.modes) >= 7 and len(plant.pzt.modes) >= 3  # rigid body + 6 modes; 3 PZT modes
    assert 20e-6 <= plant.ts <= 40e-6
    Av, Bv, Cv, _ = plant.block("vcm")
    Ap, Bp, Cp, _ = plant.block("pzt")
    assert Av.shape == (15, 15) and Ap.shape == (7, 7)
    w = 2 * np.pi * np.array([50.0, 500.0, 5000.0])
    Pv = freqresp(Av, Bv, Cv, None, w, dt=plant.ts)[:, 0, 0]
    Pp = freqresp(Ap, Bp, Cp, None, w, dt=plant.ts)[:, 0, 0]
    P = freqresp(plant.A, plant.B, plant.C, plant.D, w, dt=plant.ts)
    assert np.allclose(P[:, 0, 0], Pv, rtol=RESPONSE_RTOL) and np.allclose(P[:, 0, 1], Pp, rtol=RESPONSE_RTOL)
    assert np.allclose(P[:, 1, 1], Pp, rtol=RESPONSE_RTOL) and np.all(P[:, 1, 0] == 0)  # the PZT row
    # the PZT's static gain (20 nm/V), and its low-frequency response with the ZOH
    assert math.isclose(plant.pzt.dc_gain, 0.02, rel_tol=1e-12)
    assert abs(abs(Pp[0]) / 0.02 - 1) < 1e-3
    assert math.isinf(plant.vcm.dc_gain)


def test_family_perturbations_scale_every_mode():
    v = example_vcm()
    h = v.perturbed(frequency=0.97, damping=1.25, gain=1.1)
    for (g0, f0, z0), (g1, f1, z1) in zip(v.modes, h.modes):
        assert math.isclose(f1, 0.97 * f0) and math.isclose(z1, 1.25 * z0)
    assert h.gain == 1.1 and h.rigid
    p = example_pzt()
    assert math.isclose(p.perturbed(frequency=1.03, gain=1.05).dc_gain, 1.05 * p.dc_gain, rel_tol=1e-12)
    with pytest.raises(InputError, match="input_delay"):
        Actuator("x", ((1.0, 0.0, 0.0),), input_delay=1.0)
    with pytest.raises(InputError, match="at least one mode"):
        Actuator("x", ())
    with pytest.raises(InputError, match="pzt must be an Actuator"):
        dual_stage_plant(v, "pzt", ts=25e-6)


def test_decoupled_baseline_factors_the_sensitivity(plant, baseline):
    """S = S_v S_p with S_v = 1/(1 + P_v C_v), S_p = 1/(1 + P_p C_p) (dvsc.design.dual_baseline)."""
    loop = dual_loop(plant, baseline)
    assert loop.stable
    w = 2 * np.pi * np.array([30.0, 300.0, 1000.0, 3000.0, 9000.0])
    S = loop.servo_view().freqresp("d_out", "pes", w)
    Pv = freqresp(*plant.block("vcm"), w, dt=plant.ts)[:, 0, 0]
    Pp = freqresp(*plant.block("pzt"), w, dt=plant.ts)[:, 0, 0]
    Sv = 1 / (1 + Pv * baseline.vcm.freqresp(w))
    Sp = 1 / (1 + Pp * baseline.pzt.freqresp(w))
    assert np.allclose(S, Sv * Sp, rtol=1e-8)
    # each law meets its own crossover exactly
    wc = 2 * np.pi * np.array([3000.0])
    Lp = freqresp(*plant.block("pzt"), wc, dt=plant.ts)[:, 0, 0] * baseline.pzt.freqresp(wc)
    assert abs(abs(Lp[0]) - 1) < 1e-9
    assert baseline.vcm.blocks and any("notch" in b.name for b in baseline.pzt.blocks)


def test_pzt_law_and_aliasing():
    assert aliased_hz(21000.0, 25e-6) == 19000.0 and aliased_hz(46000.0, 25e-6) == 6000.0
    with pytest.raises(InputError, match="Nyquist"):
        tune_pzt(([[0.5]], [[1.0]], [[1.0]], [[0.0]]), 25000.0, ts=25e-6)
    with pytest.raises(InputError, match="BaselineController"):
        decoupled_baseline("pid", "pid", ([[0.0]], [[1.0]], [[1.0]], [[0.0]]))


def test_loop_assembly_against_python_control(plant, baseline, dvsc_design):
    control = pytest.importorskip("control")
    P = control.ss(plant.A, plant.B, plant.head, np.zeros((1, 2)), plant.ts)
    for ctrl in (baseline, dvsc_design.controller):
        loop = dual_loop(plant, ctrl)
        Ak, Bk, Ck, Dk = loop.controller_io
        K = control.ss(Ak, Bk[:, :1], Ck[:2], Dk[:2, :1], plant.ts)  # y_m -> u
        cl = control.feedback(P, K, sign=1)
        ref = np.sort_complex(np.linalg.eigvals(cl.A))
        got = np.sort_complex(loop.poles)
        assert np.allclose(got, ref, atol=1e-9)


def test_mimo_analysis_reads_the_loop(plant, setup, baseline, dvsc_design):
    a = mimo_analysis(dual_loop(plant, baseline, disturbances=setup.disturbances), name="baseline")
    assert a.stable and a.crossover_hz > a.vcm_crossover_hz  # the PZT lifts the overall crossover
    assert 0 < a.stroke_fraction < 1 and a.three_sigma_percent > 0
    assert abs(sum(s["fraction"] for s in a.shares) - 1) < 1e-12
    # peak |S| against a dense grid (the refined peak is at least the grid's maximum, and close to it)
    loop = dual_loop(plant, baseline, disturbances=setup.disturbances)
    w = np.linspace(1.0, np.pi / plant.ts, 200001)
    grid = 20 * np.log10(np.abs(loop.servo_view().freqresp("d_out", "pes", w)).max())
    assert a.peak_sensitivity_db >= grid - 1e-9 and a.peak_sensitivity_db - grid < 0.05
    d = dvsc_design.analysis
    assert d.stable and d.pzt_three_sigma > 0
    with pytest.raises(InputError, match="DualLoop"):
        mimo_analysis("loop")
    with pytest.raises(InputError, match="outputs"):
        loop.servo_view("nothing")
    with pytest.raises(InputError, match="two inputs|inputs \\[u_vcm"):
        dual_loop((plant.A, plant.B[:, :1], plant.C), baseline, ts=plant.ts)
