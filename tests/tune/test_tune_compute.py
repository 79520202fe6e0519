"""The tuner's computation without a browser: numbers against the library, caching, warnings, save (issue 13)."""

from __future__ import annotations

import tomllib

import numpy as np
import pytest
from hypothesis import example, given, settings, strategies as st

from dvsc import pipeline as P
from dvsc._format import num
from dvsc.analysis.pes import pes_analysis
from dvsc.analysis.servo import loop_margins, servo_loop
from dvsc.design.baseline import pid
from dvsc.design.implemented import implemented_controller
from dvsc.errors import DesignFileError, InputError
from dvsc.project.api import design_file
from dvsc.tune.panels import SOURCES, plot_data, readout_html
from dvsc.tune.servo import margin_grid
from dvsc.tune.session import TuneSession, tune_slow, tune_update
from dvsc.tune.settings import TuneSettings
from dvsc.tune.tomlout import toml_text

from tune_helpers import CHAPTER5, NOISY, SERVO, expected_readout, library_design

#: A PID that is stable on the noisy servo (1/s^2 at 1 ms), as a drive engineer's baseline.
BASELINE = dict(kp=20.0, ki=0.0, kd=2.0, ts=1e-3, tau=2e-3)


@pytest.fixture(scope="module")
def ch5():
    s = TuneSession.load(CHAPTER5)
    s.warm_up()
    return s


@pytest.fixture(scope="module")
def noisy():
    b = BASELINE
    s = TuneSession.load(NOISY, baseline=pid(b["kp"], b["ki"], b["kd"], b["ts"], tau=b["tau"]))
    s.warm_up()
    return s


def test_update_matches_the_library_for_a_moved_setting(ch5):
    """alpha and rho moved: F, crossover, recovery error and margins are the pipeline's own (Chapter 5, Fig. 5.3)."""
    s = ch5.initial_settings().replace(alpha=-0.85, rho=3e15)
    v = tune_update(ch5, s)
    assert v.error is None
    target, d, a = library_design(ch5.check, alpha=-0.85, rho=3e15)
    assert np.array_equal(v.analysis.F, a.F) and np.array_equal(v.analysis.G, a.G)
    assert v.analysis.crossover == a.crossover and v.analysis.gain_margin_db == a.gain_margin_db
    ro = dict(v.readout())
    for k, text in expected_readout(target, a).items():
        assert ro[k] == text, k
    assert np.allclose(v.recovered_db, 20 * np.log10(a.recovery.compensator.sigma_loop[:, 0]), rtol=0, atol=1e-9)
    # the step is the pipeline's scenario run with the same design
    run = P.run_scenario(ch5.step, ch5.plant, P.design_observer(ch5.plant, target), d.G,
                         P.dvsc_parameters(alpha=-0.85, dt=4e-5, phi=4e-5))
    assert v.step_metrics["settling_time"] == run.metrics["settling_time"]
    assert np.array_equal(v.u, run.result.u)
    assert "alpha, phi" in ro and ro["alpha, phi"] == "-0.85, 4e-5"


def test_initial_view_is_the_files_design_and_pinned_numbers(ch5):
    v = tune_update(ch5, ch5.initial_settings())
    ro = dict(v.readout())
    # Chapter 5 pinned figures (pipeline docstring: crossover 1119.55, -18.87 dB, GM 23.38 dB, PM 84.32 deg)
    assert ro["recovered crossover"] == "1.12e3 rad/s"
    assert ro["recovery error below crossover"] == "-18.9 dB"
    assert ro["gain margin"].startswith("23.4 dB") and ro["phase margin"].startswith("84.3 deg")
    assert ro["one-track step: settling"] == "3.24 ms"  # Figure 5.9
    # no disturbance models in the file: said, not faked
    assert ro["3-sigma PES"].startswith("not available for this file")
    assert ro["baseline"].startswith("not available for this file")
    assert not plot_data(v)["pes_spectrum"]["f_hz"].__len__()


def test_only_what_changed_is_recomputed(ch5):
    s0 = ch5.initial_settings()
    tune_update(ch5, s0)
    v = tune_update(ch5, s0.replace(phi=8e-5))  # phi moves: no new target, hyperplane or analysis
    assert "hyperplane" not in v.timings and "analysis" not in v.timings
    assert dict(v.readout())["alpha, phi"] == "-0.92, 8e-5"
    v2 = tune_update(ch5, s0.replace(alpha=-0.91))  # alpha moves: a new hyperplane, the same target filter
    assert "hyperplane" in v2.timings and v2.timings["target"] < 0.01


def test_bad_settings_get_the_files_words(ch5):
    s0 = ch5.initial_settings()
    v = tune_update(ch5, s0.replace(alpha=0.0))
    assert v.error.startswith("dvsc.alpha = 0") and "eq. 2.47" in v.error
    assert readout_html(v).count("no design") == 1
    assert all(len(c) == 0 for d in plot_data(v).values() for c in d.values())
    v = tune_update(ch5, s0.replace(member="no such member"))
    assert "unknown family member" in v.error


def test_plot_sources_have_the_declared_columns(ch5):
    data = plot_data(tune_update(ch5, ch5.initial_settings()))
    for name, cols in SOURCES.items():
        assert tuple(data[name]) == cols
    assert len(data["loops"]["omega"]) == 700 and np.all(np.abs(data["step"]["s_over_phi"][-50:]) < 1)


def test_slow_part_family_and_non_minimum_phase_limit(ch5):
    sv = tune_slow(ch5, ch5.initial_settings())
    assert len(sv.rows) == 9 and sum("(worst)" in r["name"] for r in sv.rows) == 1
    assert sv.family.all_stable
    # the ZOH sampling zero at z = -9.68 keeps the error at -18.9 dB for rho 1e14 .. 1e18 (Section 5.3)
    assert sv.far_rho == 1e18 and abs(sv.far_error_db - (-18.874)) < 0.01
    w = " ".join(sv.warnings)
    assert "non-minimum-phase limit reached" in w and "z = -9.6813" in w


def test_pes_sigma_s_and_baseline_against_the_servo_core(noisy):
    """3-sigma PES and sigma_S/phi are H7's analytic values for the implemented loop (issue 10.3, 11.1)."""
    s0 = noisy.initial_settings()
    v = tune_update(noisy, s0)
    assert v.error is None and noisy.pes_source == "noisy step"
    p = noisy.plant
    ob = P.design_observer(p, v.target)
    k = implemented_controller((p.A, p.B, p.C), np.ravel(v.analysis.G), K=v.parameters.K, phi=v.parameters.phi,
                               observer=ob.observer, ts=p.ts)
    loop = servo_loop((p.A, p.B, p.C, p.D), k, disturbances=noisy.disturbances, ts=p.ts)
    ref = pes_analysis(loop, spectrum=False)
    assert v.pes.three_sigma == pytest.approx(ref.three_sigma, rel=1e-12)
    assert v.sigma_S_over_phi == pytest.approx(ref.sigma_S / v.parameters.phi, rel=1e-12)
    ro = dict(v.readout())
    assert ro["3-sigma PES"].startswith(num(ref.three_sigma))
    assert ro["sigma_S / phi"] == num(ref.sigma_S / v.parameters.phi)
    # the spectrum's end point is the analytic 3-sigma
    assert v.pes.cumulative_three_sigma[-1] == pytest.approx(ref.three_sigma, rel=0.02)
    # the baseline, on the same plant and disturbances
    b = BASELINE
    bl = servo_loop((p.A, p.B, p.C, p.D), pid(b["kp"], b["ki"], b["kd"], b["ts"], tau=b["tau"]), ts=p.ts)
    bm = loop_margins(bl, omega=margin_grid(noisy.omega, p.ts))
    assert ro["baseline: phase margin"].startswith(f"{bm.pm:.1f} deg")
    assert plot_data(v)["baseline_sensitivity"]["baseline_db"].size == noisy.omega.size
    # the bias is named as left out, not silently dropped
    assert any("bias" in n for n in v.notes)


def test_layer_thinner_than_the_noise_is_warned(noisy):
    s0 = noisy.initial_settings()
    sigma_s = tune_update(noisy, s0).pes.sigma_S
    # inside the layer the loop does not depend on phi (K/phi = 1 - alpha), so sigma_S stays
    v = tune_update(noisy, s0.replace(phi=float(f"{sigma_s / 2:.3g}")))
    assert v.pes.sigma_S == pytest.approx(sigma_s, rel=1e-9)
    assert any("thinner than the noise itself" in w for w in v.warnings)
    v = tune_update(noisy, s0.replace(phi=float(f"{2 * sigma_s:.3g}")))
    assert any("thinner than 4 sigma_S" in w for w in v.warnings)
    assert not tune_update(noisy, s0).warnings


def test_unstable_implemented_loop_shows_no_margins(noisy):
    """A member whose loop is unstable gets UNSTABLE and why, never margins (issue 10.4)."""
    s = noisy.initial_settings().replace(member="gain x 100")
    v = tune_update(noisy, s)
    lp = v.implemented_margins
    if lp.unstable_reason is None:  # the design must destabilize this member for the test to mean anything
        pytest.fail(f"setting is stable on 'gain x 100': {lp.summary()}")
    ro = v.readout_text()
    assert "UNSTABLE" in ro and "implemented loop (gain x 100" in ro
    line = [t for k, t in v.readout() if k.startswith("implemented loop")]
    assert line == [f"closed loop UNSTABLE ({lp.unstable_reason}): no margins"]
    assert any("UNSTABLE" in w for w in v.warnings)
    assert not any("UNSTABLE" in t for k, t in v.readout() if k in ("gain margin", "phase margin"))  # nominal: fine
    sv = tune_slow(noisy, noisy.initial_settings())
    assert [r["stable"] for r in sv.rows] == ["yes", "yes", "no"] and sv.rows[2]["gain_margin"] == "UNSTABLE"
    assert any("UNSTABLE on 1 of 3 family members (gain x 100)" in w for w in sv.warnings)


def test_observer_and_hyperplane_methods(noisy):
    s0 = noisy.initial_settings()
    v = tune_update(noisy, s0.replace(augmentation="bias", feedforward=True))
    assert v.error is None and not v.implemented_is_design
    assert v.document["observer"] == {"augmentation": "bias", "disturbance_weight": 1.0, "feedforward": True}
    v = tune_update(noisy, s0.replace(hyperplane="placement", poles=(0.9,)))
    assert v.error is None and sorted(np.round(v.analysis.closed_loop_poles.real, 9)) == [-0.5, 0.9]
    v_lqr = tune_update(noisy, s0.replace(hyperplane="lqr", rho=1e4))
    v_q = tune_update(noisy, s0.replace(rho=1e4))
    assert np.allclose(v_lqr.analysis.F, v_q.analysis.F, rtol=1e-9)  # Qd = rho C'C either way
    v = tune_update(noisy, s0.replace(target="crossover", crossover=20.0))
    assert abs(v.target.crossover - 20.0) < 1e-6


def _compare_saved(path, view):
    run = design_file(path, family=False)
    d = run.design
    assert np.array_equal(d.F, view.analysis.F) and np.array_equal(d.G, view.analysis.G)
    assert d.rho == view.analysis.rho and run.check.parameters.alpha == view.parameters.alpha
    assert d.crossover == view.analysis.crossover and run.target.crossover == view.target.crossover
    assert run.check.parameters.phi == view.parameters.phi


def test_saved_file_reproduces_the_tuned_design(ch5, tmp_path):
    s = ch5.initial_settings().replace(alpha=-0.88, rho=5e15, phi=6e-5, q_scale=3.0)
    v = tune_update(ch5, s)
    out = ch5.save(s, tmp_path / "ch5-tuned.toml")
    text = out.read_text()
    assert text.startswith("# Tuned with `dvsc tune` from chapter5.toml")
    doc = tomllib.loads(text)
    assert doc["family"] == ch5.spec.source["family"] and doc["scenarios"] == ch5.spec.source["scenarios"]
    _compare_saved(out, v)


def test_saved_placement_with_bias_observer(noisy, tmp_path):
    s = noisy.initial_settings().replace(hyperplane="placement", poles=(0.95,), augmentation="bias",
                                          feedforward=True, target="crossover", crossover=18.0)
    v = tune_update(noisy, s)
    out = noisy.save(s, tmp_path / "placed.toml")
    run = design_file(out, family=False)
    assert np.array_equal(run.design.F, v.analysis.F) and run.target.crossover == v.target.crossover
    assert run.spec.observer.augmentation == "bias" and run.spec.observer.feedforward


def test_save_never_overwrites_silently(ch5, tmp_path):
    s = ch5.initial_settings()
    p = tmp_path / "x.toml"
    p.write_text("keep me")
    with pytest.raises(InputError, match="exists: tick 'overwrite'"):
        ch5.save(s, p)
    assert p.read_text() == "keep me"
    ch5.save(s, p, overwrite=True)
    assert tomllib.loads(p.read_text())["dvsc"]["alpha"] == -0.92
    with pytest.raises(InputError, match="is the file being tuned"):
        ch5.save(s, CHAPTER5, overwrite=True)
    with pytest.raises(InputError, match=r"\.toml"):
        ch5.save(s, tmp_path / "x.txt")
    with pytest.raises(DesignFileError, match="dvsc.alpha"):
        ch5.save(s.replace(alpha=1.5), tmp_path / "bad.toml")
    assert not (tmp_path / "bad.toml").exists()


_scalar = st.one_of(st.booleans(), st.integers(-2**63, 2**63 - 1), st.text(max_size=12),
                    st.floats(allow_nan=False) | st.just(float("inf")))
_key = st.text(min_size=1, max_size=8)
_value = st.recursive(_scalar, lambda inner: st.lists(inner, max_size=4), max_leaves=8)


@settings(max_examples=50, deadline=None)
@given(st.dictionaries(_key, st.one_of(st.dictionaries(_key, _value, max_size=4), st.lists(
    st.dictionaries(_key, _value, min_size=1, max_size=3), min_size=1, max_size=3)), max_size=4))
@example({"0\n": {"a\n": 1.0}, "b": [{"0": []}]})  # a key ending in a newline is quoted, not bare
def test_toml_writer_round_trips_bit_for_bit(doc):
    text = toml_text(doc)
    back = tomllib.loads(text)
    assert back == doc
    assert _bits(back) == _bits(doc)  # -0.0 stays -0.0: every float bit for bit


def _bits(x):
    if isinstance(x, dict):
        return {k: _bits(v) for k, v in x.items()}
    if isinstance(x, list):
        return [_bits(v) for v in x]
    return x.hex() if isinstance(x, float) else x


def test_app_sets_phi_from_the_noise_and_shows_pes(noisy):
    """The page's 'phi = 4 sigma_S' button (issue 11.1's rule) and the PES sources, without a browser."""
    from bokeh.document import Document

    from dvsc.tune.app import TunerApp, Workers
    from dvsc.tune.settings import snap

    w = Workers()
    try:
        app = TunerApp(noisy, Document(), w, start=False)
        v = tune_update(noisy, app.settings())
        app._apply(v)
        assert app.model("phi_from_noise").visible and app.model("fig_pes") is not None
        cum = app.model("src_pes_cumulative").data["cumulative"]
        assert cum[-1] == pytest.approx(v.pes.three_sigma, rel=0.02)
        app._phi_from_noise()
        assert app.settings().phi == snap(4 * v.pes.sigma_S, up=True) >= 4 * v.pes.sigma_S
        assert not tune_update(noisy, app.settings()).warnings  # 4 sigma_S: no layer warning
    finally:
        w.shutdown()


def test_disturbance_models_given_in_python(noisy):
    """The Python API takes H7's disturbance models directly (what a wave-2 [[disturbances]] section will give)."""
    from dvsc.models.disturbances import rro, sensor_noise

    s = TuneSession(noisy.check, disturbances=[sensor_noise(1e-4), rro(30.0, [1e-3], where="output")])
    v = tune_update(s, s.initial_settings())
    assert s.pes_source == "given" and v.pes.three_sigma > 0
    assert v.pes.analysis.rms_rro > 0 and {sh.name for sh in v.pes.analysis.shares} == {"sensor noise", "RRO"}
    assert dict(v.readout())["3-sigma PES"].endswith("(disturbances of 'given')")


def test_servo_sections_are_the_panels_and_match_dvsc_design():
    """[[disturbances]], [pes], [baseline] and [[blocks]] of a file: the numbers `dvsc design` reports (issue 10)."""
    s = TuneSession.load(SERVO)
    assert s.pes_source == "[[disturbances]]" and s.baseline is not None and len(s.input_blocks) == 1
    v = tune_update(s, s.initial_settings())
    assert v.error is None and not v.implemented_is_design  # the notch is part of the implemented controller
    run = design_file(SERVO, family=False)
    ro = dict(v.readout())
    dv, bl = run.servo.nominal["DVSC"], run.servo.nominal["PID"]
    where = "implemented loop (nominal, observer none)"
    assert ro[f"{where}: phase margin"].startswith(f"{dv.phase_margin_deg:.1f} deg")
    assert ro[f"{where}: gain margin"].startswith(f"{dv.gain_margin_db:.1f} dB")
    assert v.pes.three_sigma == pytest.approx(dv.three_sigma, rel=1e-9)
    assert ro["3-sigma PES"].startswith(f"{num(dv.three_sigma)} = {num(dv.three_sigma_percent)} % of track pitch")
    assert v.baseline_pes.three_sigma == pytest.approx(bl.three_sigma, rel=1e-9)
    assert ro["baseline: phase margin"].startswith(f"{bl.phase_margin_deg:.1f} deg")
    assert any("without the fixed [[blocks]]" in n for n in v.notes)
