"""Example 2.1 (Section 2.5, listings A.1/A.2): design checks against the listing and a short seeded run."""

from __future__ import annotations

import numpy as np
import pytest

from dvsc.errors import InputError
from dvsc.examples.example_2_1 import design_example_2_1, figures, run_example_2_1
from dvsc.examples.example_2_1.design import BIAS_HS, BIAS_MAX, CPOLE

SHORT = 0.003  # s (75 samples): the tests keep the runs short


@pytest.fixture(scope="module")
def design():
    return design_example_2_1()


@pytest.fixture(scope="module")
def short_run(design):
    return run_example_2_1(seed=7, duration=SHORT, settle=0.001, design=design)


def test_discrete_plant_matches_eq_2_57(design):
    """eq. (2.57) as printed (4 digits): each B entry within the printed rounding."""
    printed = np.array([3.774e-5, 7.731e-10, 1.042e-14, 1.047e-19])
    np.testing.assert_allclose(design.B.ravel(), printed, rtol=1e-3)


def test_sliding_poles_are_the_placed_poles(design):
    """eq. (2.37): eig(A_eq) = cpole, and A_eq equals listing A.1's A - B G/(G B) (A - (1 - K/phi) I)."""
    ev = np.linalg.eigvals(design.A_eq)
    for p in CPOLE:
        assert np.min(np.abs(ev - p)) / abs(p) < 1e-8
    A, B, G, K, phi = design.A, design.B, design.G, design.K, design.phi
    scale = np.abs(A) + np.abs(B) @ np.abs(design.F)  # entrywise size (entries span 1e-14 .. 1e4)
    listing = A - np.outer(B[:, 0], G) / float(G @ B[:, 0]) @ (A - (1 - K / phi) * np.eye(4))
    assert np.all(np.abs(design.A_eq - listing) <= 1e-12 * scale)
    assert np.all(np.abs(design.A_eq - (A - B @ design.F)) <= 1e-9 * scale)


def test_hyperplane_is_the_left_eigenvector_at_lambda(design):
    A, B, F, G = design.A, design.B, design.F, design.G
    assert design.lam == CPOLE[3].real
    r = G @ (A - B @ F) - design.lam * G
    assert np.linalg.norm(r) <= 1e-9 * np.linalg.norm(G) * np.linalg.norm(A - B @ F)
    assert float(G @ B[:, 0]) > 0  # sign convention
    assert design.K == pytest.approx(0.1 * (1 - 7.709338644383628e-01), rel=1e-15)


def test_reference_model_listing_a1(design):
    """F_d places exp(roots(den) ts) with listing A.1's den (m = 0.2); p_ref = C (I - A + B F_d)^-1 B."""
    zeta, m = 0.96, 0.2
    wn = 4000 / (zeta * m)
    tau = 1 / (10 * wn * zeta)
    den = np.convolve([1, 2 * zeta * wn, wn**2], [tau * tau, 2 * tau, 1])
    want = np.exp(np.roots(den) * design.ts)
    Acl = design.A - design.B @ design.F_d
    ev = np.linalg.eigvals(Acl)
    for p in want:  # the double real pole at exp(-8) is placed as a repeated pole: sqrt(eps) sensitivity
        assert np.min(np.abs(ev - p)) < 1e-6
    pref = (design.C @ np.linalg.solve(np.eye(4) - Acl, design.B))[0, 0]
    assert design.p_ref == pytest.approx(pref, rel=1e-10)


def test_bias_observer_reading_of_scale_m(design):
    """H = max .* Hs gives a stable observer; the other reading (Hs ./ max) is wildly unstable."""
    bo = design.bias_observer
    np.testing.assert_allclose(bo.H, BIAS_MAX * BIAS_HS, rtol=0)
    assert bo.spectral_radius < 0.51
    bad = np.linalg.eigvals(bo.A - np.outer(BIAS_HS / BIAS_MAX, bo.C))
    assert np.max(np.abs(bad)) > 1e6


def test_disturbance_state_observer_is_stable_and_converged(design):
    do = design.disturbance_observer
    assert np.max(np.abs(np.linalg.eigvals(do.A - np.outer(do.H, do.C)))) < 1.0
    assert do.info["convergence"] < 1e-4 and do.info["gamma_variant_difference"] < 1e-4
    wo = design.windage_observer
    np.testing.assert_array_equal(do.A[4:, 4:], wo["A"])  # eq. (2.31) with the mismatched model (2.60-2.62)
    np.testing.assert_array_equal(do.A[:4, 4:], design.B @ wo["C"])
    assert wo["parameters"]["percent_f1"] == 0.8


def test_windage_bode_peaks_figure_2_10(design):
    """Table 2.1 modes at 600 / 1200 Hz; listing A.2's observer model at 0.8 f1 / 1.2 f2."""
    b = design.windage_bode
    hz = b["hz"]
    for key, (f1, f2) in {"actual": (600, 1200), "observer": (480, 1440)}.items():
        mag = b[key]["magnitude_db"]
        assert abs(mag[0]) < 0.1
        lo = hz < 900
        assert hz[lo][np.argmax(mag[lo])] == pytest.approx(f1, rel=0.03)
        assert hz[~lo][np.argmax(mag[~lo])] == pytest.approx(f2, rel=0.03)


def test_bias_only_offset_equals_the_linear_loop(design):
    """Independent reference: with a constant bias and no feedforward the head settles at the DC offset
    C (I - A + B F)^-1 B * bias of the linear loop u = -F x_hat (inside the layer, eq. 4.2); the bias
    estimator removes it."""
    r = run_example_2_1(seed=1, duration=0.01, vibration_amplitude=0.0, design=design)
    A, B, C, F = design.A, design.B, design.C, design.F
    dc = (C @ np.linalg.solve(np.eye(4) - A + B @ F, B))[0, 0] * 0.04
    assert r.runs[("bias_vibration", "none")].y[-1] == pytest.approx(dc, rel=1e-3)
    assert abs(r.runs[("bias_vibration", "bias")].y[-1]) < 1e-3 * abs(dc)
    assert r.runs[("bias_vibration", "bias")].d_hat[-1] == pytest.approx(0.04, rel=1e-3)


def test_runs_are_seeded_and_repeatable(short_run, design):
    again = run_example_2_1(seed=7, duration=SHORT, settle=0.001, design=design)
    for key, r in short_run.runs.items():
        np.testing.assert_array_equal(r.y, again.runs[key].y)
    other = run_example_2_1(seed=8, duration=SHORT, settle=0.001, design=design)
    assert not np.array_equal(other.runs[("model_based", "none")].d, short_run.runs[("model_based", "none")].d)
    np.testing.assert_array_equal(other.runs[("bias_vibration", "bias")].y, short_run.runs[("bias_vibration", "bias")].y)


def test_loop_stays_inside_the_boundary_layer(short_run):
    """With listing A.1's unit-norm G and phi = 0.1, |S_hat| ~ 1e-16: the loop is linear (documented)."""
    for r in short_run.runs.values():
        assert r.fraction_outside == 0.0 and np.max(np.abs(r.s_hat)) < 1e-3 * short_run.design.phi


def test_figures_cover_the_run(short_run):
    fs = {f.number: f for f in figures(short_run)}
    assert list(fs) == ["2.10", "2.11", "2.12", "2.13", "2.14"]
    t = fs["2.12"].spec.panels[0].curves[0]["t"]
    assert t[-1] == pytest.approx(SHORT - 40e-6)


@pytest.mark.parametrize("kw,match", [
    ({"duration": -1.0}, "duration"), ({"duration": 1e-5, "settle": 0.0}, "shorter than two samples"),
    ({"settle": 0.5}, "settle"), ({"windage_rms": 0.0}, "windage_rms"),
    ({"vibration_amplitude": -0.1}, "vibration_amplitude"), ({"seed": "x"}, "seed"), ({"method": "fast"}, "method"),
])
def test_bad_arguments(kw, match):
    with pytest.raises(InputError, match=match):
        run_example_2_1(**kw)


def test_bad_gamma():
    with pytest.raises(InputError, match="gamma"):
        design_example_2_1(gamma="middle")
