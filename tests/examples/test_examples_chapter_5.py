"""Chapter 5: the qLTR design through dvsc.pipeline and its simulations, against independent references.

The design numbers are pinned (they replace the old pipeline-vs-pipeline bit-equality test): the example and
``examples/chapter5.toml`` run the same pipeline functions with the same settings (checked here from the TOML
file), so pinning the example's numbers pins the design once.
"""

from __future__ import annotations

import math
import tomllib

import numpy as np
import pytest

from dvsc.examples.chapter_5 import run_chapter_5_design, run_chapter_5_time
from dvsc.examples.chapter_5 import design as ch5
from dvsc.pipeline import HyperplaneAnalysis, TargetDesign
from examples_helpers import ROOT

#: Deterministic floating-point results (see test_examples_claims.py): 1e-6 relative, far above rounding.
REL = 1e-6


@pytest.fixture(scope="module")
def d(reports):
    """The design behind ``dvsc reproduce chapter-5`` (run_chapter_5_design() with its defaults)."""
    return reports["chapter-5"].study["design"]


@pytest.fixture(scope="module")
def t(reports):
    """Its time-domain runs at rho = 1e14 (run_chapter_5_time(design))."""
    return reports["chapter-5"].study["time"][0]


def test_the_report_uses_the_default_design():
    d = run_chapter_5_design(rhos=(1e14,), omega=np.logspace(1, 5, 40))
    assert d.rhos == (1e14,) and ch5.RHOS == (1e14, 1e16, 1e17)
    assert run_chapter_5_time(d, n_steps=50, method="reference").one_track.n_steps == 50


def test_the_example_runs_the_design_file_settings():
    """examples/chapter5.toml and the example give the pipeline the same inputs (listing C.2)."""
    spec = tomllib.loads((ROOT / "examples" / "chapter5.toml").read_text(encoding="utf-8"))
    assert spec["plant"]["model"] == "disk-drive" and spec["plant"]["ts"] == ch5.TS and spec["plant"]["tpi"] == ch5.TPI
    tgt = spec["target"]
    assert tgt["method"] == "kalman" and (tgt["G"], tgt["Q"], tgt["R"]) == (
        ch5.TARGET_NOISE["G"], ch5.TARGET_NOISE["Q"], ch5.TARGET_NOISE["R"])
    assert spec["dvsc"] == {"alpha": ch5.ALPHA, "dt": ch5.TS, "phi": ch5.TS}
    assert spec["hyperplane"] == {"method": "qltr", "rho": list(ch5.RHOS)}
    assert spec["frequency"] == ch5.GRID


def test_design_is_made_of_pipeline_results(d):
    assert isinstance(d.target, TargetDesign)
    assert all(isinstance(a, HyperplaneAnalysis) for a in d.analyses)


def test_target_filter_closed_form(d):
    """ERRATA closed form of listing C.2's dlqe: P = p e1 e1', p^2 = q (p + 1), q = 0.05^2, H = A M = p/(1+p) e1."""
    q = 0.05**2
    p = (q + math.sqrt(q * q + 4 * q)) / 2
    np.testing.assert_allclose(d.target.H.ravel(), [p / (1 + p), 0, 0, 0], rtol=1e-12, atol=1e-15)
    assert d.target.P[0, 0] == pytest.approx(p, rel=1e-12)
    assert d.target.crossover == pytest.approx(2 / 40e-6 * math.asin(p / (1 + p) / 2), rel=1e-10)


def test_qltr_hyperplane_rho_1e14_pinned(d):
    """Issue 3 notes (constrained LQR with preset alpha, R = 1): F and G at rho = 1e14, printed to 8-9 digits,
    so pinned at 1e-7 relative; alpha = -0.92 and the other closed-loop poles -0.1154, -0.0898, ~0."""
    a = d.analyses[0]
    np.testing.assert_allclose(a.F.ravel(), [244.14475927, 1.7867426e-2, 6.2880247e-7, 1.4846592e-11], rtol=1e-7)
    np.testing.assert_allclose(a.G.ravel(), [0.99999999863, 5.2350610e-5, 1.1706280e-9, 1.2147751e-14], rtol=1e-7)
    poles = np.sort(a.closed_loop_poles.real)
    np.testing.assert_allclose(poles[:3], [-0.92, -0.1154, -0.0898], rtol=5e-4)  # 3-4 printed digits
    assert abs(poles[3]) < 1e-6
    assert a.riccati_residual < 1e-14


def test_loop_figures_pinned(d):
    """Compensator loop G K at rho = 1e14 (loop broken at the plant output): crossover 1119.55 rad/s, relative
    recovery error -18.874 dB below the target crossover, GM 23.4 dB, PM 84.3 deg, |S| peak 1.095 (issue 4 notes;
    margins printed to 3 digits, pinned at half a unit of the last digit)."""
    a = d.analyses[0]
    assert a.crossover == pytest.approx(1119.554950601207, rel=REL)
    assert a.recovery_error_db == pytest.approx(-18.874018013788064, rel=REL)
    assert a.gain_margin_db == pytest.approx(23.4, abs=0.05)
    assert a.phase_margin_deg == pytest.approx(84.3, abs=0.05)
    assert a.peak_sensitivity == pytest.approx(1.095, abs=5e-4)
    assert a.closed_loop_stable


def test_recovery_has_converged_by_rho_1e14(d):
    """Chapter 5's design limit: F changes by ~1e-8 from 1e14 to 1e17 (the loops coincide)."""
    F = [a.F for a in d.analyses]
    assert np.linalg.norm(F[-1] - F[0]) / np.linalg.norm(F[0]) < 1e-7
    errs = [a.recovery_error_db for a in d.analyses]
    assert max(errs) - min(errs) < 1e-6


def test_eq_5_12_terms_are_each_the_size_of_H(d):
    """With unit-norm left eigenvectors every |v_i^* H| is |H| (H = h e1, each v_i dominated by its first entry):
    the sum of eq. 5.12 is 0, 2 or 4 |H| depending on the arbitrary eigenvector signs, never small by design."""
    rc = d.residue_checks[0]
    np.testing.assert_allclose(np.abs(rc.vH_unit), np.linalg.norm(d.target.H), rtol=1e-6)
    assert not rc.exact_recovery


def test_one_track_step_equals_an_independent_linear_simulation(d, t):
    """Inside the boundary layer the DVSC law is u = -F x_hat (eq. 4.2): the loop of Figures 5.5/5.6 is the
    unity-feedback loop of the plant and K(z) = F (zI - A + BF + HC)^-1 H (eq. 4.8). python-control's
    step response of that loop (built here from the matrices, not by dvsc) must give the same positions, and
    the 2 % settling time 3.24 ms (Figure 5.9; the thesis says about 4.5 ms)."""
    import control

    one = t.one_track
    assert not one.excursions()  # inside the layer throughout: the loop is linear
    A, B, C, H = d.plant.A, d.plant.B, d.plant.C, d.target.H
    F = np.atleast_2d(t.F)
    K = control.ss(A - B @ F - H @ C, H, F, np.zeros((1, 1)), d.ts)
    G = control.ss(A, B, C, np.zeros((1, 1)), d.ts)
    n = one.t.size
    resp = control.step_response(control.feedback(G * K, 1), T=np.arange(n) * d.ts)
    y_ref = np.squeeze(resp.outputs) * (1 / t.tpi)  # a one-track step, in inches
    np.testing.assert_allclose(one.y, y_ref, rtol=0, atol=1e-9 / t.tpi)
    e = np.abs(y_ref * t.tpi - 1.0)
    k = int(np.nonzero(e > 0.02)[0][-1]) + 1  # first sample after which |y - r| stays within 2 %
    assert one.settling_time() == pytest.approx(k * d.ts, abs=d.ts / 2)
    assert 1e3 * one.settling_time() == pytest.approx(3.24, abs=0.02)


def test_control_effort_pinned(t):
    """Figure 5.9: peak |u| 2.80 mA, RMS 0.35 mA (issue 5 notes)."""
    assert t.one_track.peak_u() == pytest.approx(0.002798607739397774, rel=REL)
    assert t.one_track.rms_u() == pytest.approx(3.5e-4, rel=0.015)  # printed to 2 digits


def test_25_track_runs_leave_and_return(t):
    """Figures 5.10 / 5.11: S_hat leaves the layer at sample 1 and is back at sample 4; the seek (error loop) is
    the mirror image of the initial-condition run; through the reference model the seek stays inside."""
    assert t.ic_25.excursions() == [(1, 4)] and t.seek_25.excursions() == [(1, 4)]
    np.testing.assert_allclose(t.seek_25.s_hat, -t.ic_25.s_hat, rtol=1e-9, atol=1e-12 * t.phi)
    assert t.ic_25.reaching_condition_held()
    assert np.max(np.abs(t.seek_25_tracking.s_hat)) / t.phi < 1e-9
    assert abs(t.ic_25.y[-1]) * t.tpi < 1e-6
