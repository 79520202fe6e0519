"""Example 2.1 (Section 2.5, listings A.1/A.2): design checks and a short, seeded study run."""

from __future__ import annotations

import json
import time

import numpy as np
import pytest

from dvsc.errors import InputError
from dvsc.studies.example_2_1 import (
    BIAS_HS,
    BIAS_MAX,
    CPOLE,
    Example21Design,
    design_example_2_1,
    run_example_2_1,
)

SHORT = 0.003  # s (75 samples): the tests keep the runs short


@pytest.fixture(scope="module")
def design() -> Example21Design:
    return design_example_2_1()


@pytest.fixture(scope="module")
def short_run(design):
    return run_example_2_1(seed=7, duration=SHORT, settle=0.001, design=design)


def test_sliding_poles_are_the_placed_poles(design):
    """Example 2.1 / eq. (2.37): eig(A_eq) equals cpole (A_eq = A - B F)."""
    ev = np.linalg.eigvals(design.A_eq)
    for p in CPOLE:
        assert np.min(np.abs(ev - p)) / abs(p) < 1e-8
    assert design.max_pole_error < 1e-8
    # the closed loop A - B F has the same poles, and A_eq == A - B F
    A, B, F = design.A, design.B, design.F
    scale = np.abs(A) + np.abs(B) @ np.abs(F)  # entrywise size (entries span 1e-14 .. 1e4)
    assert np.all(np.abs(design.A_eq - (A - B @ F)) <= 1e-9 * scale)
    # and equals listing A.1's Aeq = A - B*G/(G*B)*(A - (1 - K/phi)*I)
    G, K, phi = design.G, design.K, design.phi
    listing = A - np.outer(B[:, 0], G) / float(G @ B[:, 0]) @ (A - (1 - K / phi) * np.eye(4))
    assert np.all(np.abs(design.A_eq - listing) <= 1e-12 * scale)


def test_hyperplane_is_left_eigenvector(design):
    A, B, F, G = design.A, design.B, design.F, design.G
    lam = design.lam
    assert lam == CPOLE[3].real
    r = G @ (A - B @ F) - lam * G
    assert np.linalg.norm(r) <= 1e-9 * np.linalg.norm(G) * np.linalg.norm(A - B @ F)
    assert float(G @ B[:, 0]) > 0  # sign convention
    assert design.K == pytest.approx(0.1 * (1 - 7.709338644383628e-01), rel=1e-15)
    assert design.phi == 0.1


def test_reference_model_listing_a1(design):
    """F_d places exp(roots(den) ts); p_ref = C (I - A + B F_d)^-1 B."""
    zeta, m = 0.96, 0.2
    wn = 4000 / (zeta * m)
    tau = 1 / (10 * wn * zeta)
    den = np.convolve([1, 2 * zeta * wn, wn**2], [tau * tau, 2 * tau, 1])
    want = np.exp(np.roots(den) * design.ts)
    A, B, C = design.A, design.B, design.C
    Acl = A - B @ design.F_d
    ev = np.linalg.eigvals(Acl)
    for p in want:
        # the double real pole at exp(-8) is placed as a repeated pole: sqrt(eps) sensitivity
        assert np.min(np.abs(ev - p)) < 1e-6
    pref = (C @ np.linalg.solve(np.eye(4) - Acl, B))[0, 0]
    assert design.p_ref == pytest.approx(pref, rel=1e-10)


def test_bias_observer_listing_gain_is_stable(design):
    bo = design.bias_observer
    np.testing.assert_allclose(bo.H, BIAS_MAX * BIAS_HS, rtol=0)
    poles = np.linalg.eigvals(bo.A - np.outer(bo.H, bo.C))
    assert np.max(np.abs(poles)) < 0.51
    assert bo.spectral_radius == pytest.approx(np.max(np.abs(poles)))
    # the other reading of scale.m (x_s = x .* max) would be wildly unstable
    bad = np.linalg.eigvals(bo.A - np.outer(BIAS_HS / BIAS_MAX, bo.C))
    assert np.max(np.abs(bad)) > 1e6


def test_disturbance_state_observer_is_stable_and_converged(design):
    do = design.disturbance_observer
    poles = np.linalg.eigvals(do.A - np.outer(do.H, do.C))
    assert np.max(np.abs(poles)) < 1.0
    assert do.info["convergence"] < 1e-4
    assert do.info["gamma_variant_difference"] < 1e-4
    assert do.info["riccati_residual"] < 1e-10
    # the augmented model is eq. (2.31) with the mismatched windage model (eqs. 2.60-2.62)
    wo = design.windage_observer
    np.testing.assert_array_equal(do.A[4:, 4:], wo["A"])
    np.testing.assert_array_equal(do.A[:4, 4:], design.B @ wo["C"])
    assert wo["parameters"]["percent_f1"] == 0.8


def test_gamma_drop_first_gives_same_gain(design):
    other = design_example_2_1(gamma="drop_first")
    np.testing.assert_allclose(other.disturbance_observer.H, design.disturbance_observer.H, rtol=1e-4)


def test_windage_bode_figure_2_10(design):
    b = design.windage_bode
    hz = b["hz"]
    for key, (f1, f2) in {"actual": (600, 1200), "observer": (480, 1440)}.items():
        mag = b[key]["magnitude_db"]
        assert abs(mag[0]) < 0.1  # 0 dB at low frequency (100 rad/s)
        lo = hz < 900
        assert hz[lo][np.argmax(mag[lo])] == pytest.approx(f1, rel=0.03)
        assert hz[~lo][np.argmax(mag[~lo])] == pytest.approx(f2, rel=0.03)


def test_run_is_deterministic_and_json(short_run, design):
    again = run_example_2_1(seed=7, duration=SHORT, settle=0.001, design=design)
    for key, r in short_run.runs.items():
        np.testing.assert_array_equal(r.y, again.runs[key].y)
        np.testing.assert_array_equal(r.d_hat, again.runs[key].d_hat)
    other = run_example_2_1(seed=8, duration=SHORT, settle=0.001, design=design)
    assert not np.array_equal(other.runs[("model_based", "none")].d, short_run.runs[("model_based", "none")].d)
    # bias+vibration has no randomness
    np.testing.assert_array_equal(other.runs[("bias_vibration", "bias")].y, short_run.runs[("bias_vibration", "bias")].y)
    d = json.loads(json.dumps(short_run.to_dict()))
    assert set(d["off_track_percent"]) == {"bias_vibration", "model_based", "combined"}
    assert set(d["off_track_percent"]["bias_vibration"]) == {"none", "bias", "disturbance_state"}
    assert len(d["runs"]["model_based/bias"]["y"]) == round(SHORT / 40e-6)
    assert isinstance(d["design"]["sliding_poles"][0], list) and len(d["design"]["sliding_poles"][0]) == 2
    assert d["error_ratio"] == pytest.approx(short_run.error_2_rms / short_run.error_1_rms)


def test_study_is_fast(design):
    t0 = time.perf_counter()
    run_example_2_1(seed=1, duration=0.01, design=design)  # the full 10 ms study
    assert time.perf_counter() - t0 < 5.0


def test_bias_only_offsets_match_the_linear_loop(design):
    """Sanity: with a constant bias and no feedforward the head settles at the
    linear loop's DC offset C (I - A + B F)^-1 B * bias (inside the boundary layer
    the DVSC law is u = -F x_hat, eq. 4.2); the bias estimator removes it."""
    r = run_example_2_1(seed=1, duration=0.01, vibration_amplitude=0.0, design=design)
    A, B, C, F = design.A, design.B, design.C, design.F
    dc = (C @ np.linalg.solve(np.eye(4) - A + B @ F, B))[0, 0] * 0.04
    assert r.runs[("bias_vibration", "none")].y[-1] == pytest.approx(dc, rel=1e-3)
    assert abs(r.runs[("bias_vibration", "bias")].y[-1]) < 1e-3 * abs(dc)
    assert r.runs[("bias_vibration", "bias")].d_hat[-1] == pytest.approx(0.04, rel=1e-3)


def test_loop_stays_inside_the_boundary_layer(short_run):
    """With the unit-norm G of listing A.1 and phi = 0.1, |S_hat| ~ 1e-16 (documented)."""
    for r in short_run.runs.values():
        assert r.fraction_outside == 0.0
        assert np.max(np.abs(r.s_hat)) < 1e-3 * short_run.design.phi


def test_result_exposes_design_fields(short_run):
    assert short_run.F.shape == (1, 4)
    assert short_run.sliding_poles.shape == (4,)
    assert short_run.off_track["model_based"]["disturbance_state"] >= 0


@pytest.mark.parametrize(
    "kw,match",
    [
        ({"duration": -1.0}, "duration"),
        ({"duration": 1e-5, "settle": 0.0}, "shorter than two samples"),
        ({"settle": 0.5}, "settle"),
        ({"windage_rms": 0.0}, "windage_rms"),
        ({"vibration_amplitude": -0.1}, "vibration_amplitude"),
        ({"seed": "x"}, "seed"),
        ({"method": "fast"}, "method"),
        ({"gamma": "middle"}, "gamma"),
    ],
)
def test_bad_arguments(kw, match):
    with pytest.raises(InputError, match=match):
        run_example_2_1(**kw)


def test_claims_table(short_run):
    claims = short_run.claims()
    assert {c["id"] for c in claims} == {"bv_bias", "bv_dist", "bv_none", "mb_dist", "mb_bias", "mb_none",
                                         "mb_order", "error_ratio"}
    for c in claims:
        assert c["verdict"] in ("agrees", "differs")
        assert np.isfinite(c["measured"])
    bv = next(c for c in claims if c["id"] == "bv_bias")
    assert bv["measured"] == short_run.runs[("bias_vibration", "bias")].off_track_percent
    assert bv["verdict"] == ("agrees" if bv["measured"] < 1.0 else "differs")
