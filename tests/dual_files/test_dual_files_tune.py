"""``dvsc tune`` on a two-actuator file (issue 17: the example runs through tune): the session, the page, the CLI.

The tuner must show what ``dvsc design`` computes: it starts from the design's choice (read from the
``design.json`` of the shared ``session`` fixture), its DVSC for a setting is the one ``redesign`` (what
``dvsc simulate`` / ``export`` rebuild) makes, bit for bit, its family table is ``dvsc design``'s, and a
saved file designs to exactly the numbers the page showed. The browser test drives Debian's chromium
(tests/browser_support.py; skipped without it unless DVSC_REQUIRE_BROWSER=1).
"""

from __future__ import annotations

import json
import os
import sys
import urllib.request
from pathlib import Path

import numpy as np
import pytest

from dvsc._format import percent, quantity
from dvsc.errors import DesignFileError, InputError
from dvsc.pipeline.dual_search import feasibility
from dvsc.project.api import check_file, design_file
from dvsc.tune.dual_panels import DUAL_FAMILY_COLUMNS, dual_family_data, dual_readout_html
from dvsc.tune.dual_session import DualTuneSession
from dvsc.tune.opener import open_session
from dvsc.tune.session import TuneSession

ROOT = Path(__file__).resolve().parents[2]


@pytest.fixture(scope="module")
def design_json(session) -> Path:
    return session[1] / "design" / "design.json"


@pytest.fixture(scope="module")
def tuner(small, design_json) -> DualTuneSession:
    return DualTuneSession.load(small, design=design_json)


@pytest.fixture(scope="module")
def first(tuner):
    return tuner.update(tuner.initial_settings())


def test_starts_from_the_design_and_shows_its_numbers(tuner, first, design_json):
    doc = json.loads(design_json.read_text())
    assert tuner.choice == doc["choice"] and tuner.choice_source.startswith("design from")
    s = tuner.initial_settings()
    c = doc["choice"]["dvsc"]
    assert (s.crossover_hz, s.pzt_noise, s.pzt_weight, s.rho, [s.alpha_vcm, s.alpha_pzt], s.observer) == (
        c["crossover_hz"], c["pzt_noise"], c["pzt_weight"], c["rho"], c["alphas"], c.get("observer", "prediction"))
    assert s.observer == "current"  # the example searches both observers; the current one wins (issue 17)
    assert first.error is None and first.feasible and first.warnings == ()
    nom = doc["design"]["nominal"]
    a, b = first.analysis, first.baseline_analysis
    assert a.three_sigma == nom["dual-stage DVSC"]["three_sigma"]  # exactly dvsc design's figures
    assert b.three_sigma == nom["dual-stage baseline"]["three_sigma"]
    assert a.crossover_hz == nom["dual-stage DVSC"]["crossover_hz"]
    ro = {r[0]: r[1:3] for r in first.readout()}
    assert ro["3-sigma PES (analytic)"] == (percent(nom["dual-stage DVSC"]["three_sigma_percent"]) + " of track",
                                            percent(nom["dual-stage baseline"]["three_sigma_percent"]) + " of track")
    assert ro["stable"] == ("yes", "yes")
    # the stroke-limited runs honour the stroke (the end stop)
    for sim in (first.simulation, first.baseline_simulation):
        assert sim.max_displacement <= tuner.plant.stroke and np.max(np.abs(sim.pzt)) <= tuner.plant.stroke
    data = first.plot_data()
    assert np.allclose(10 ** (data["sensitivity"]["dvsc_db"] / 20), np.abs(first.responses.S), rtol=1e-12)
    assert data["pes_cumulative"]["cumulative"][-1] == pytest.approx(a.three_sigma, rel=0.02)
    assert data["run"]["t_ms"].size == tuner.sim_steps


def test_the_design_of_a_setting_is_what_redesign_rebuilds(tuner):
    """The tuner designs a grid point as dvsc design / simulate / export do (dvsc.pipeline.dual_design.redesign)."""
    from dvsc.pipeline.dual_design import redesign

    s = tuner.initial_settings().replace(crossover_hz=2300.0, pzt_weight=0.2, rho=3e6, alpha_pzt=-0.7)
    d = tuner.design(s)
    choice = {"dvsc": s.point(), "baseline": tuner.choice["baseline"]}
    ref, base = redesign(tuner.plant, tuner.setup, tuner.settings0, choice)
    assert np.array_equal(d.hyperplane.G, ref.hyperplane.G) and np.array_equal(d.parameters.phi, ref.parameters.phi)
    assert d.analysis.three_sigma == ref.analysis.three_sigma and d.analysis.gm_db == ref.analysis.gm_db
    assert base.parameters == tuner.baseline.parameters
    # the other observer (the prediction form of eq. 2.28): a different controller, again redesign's
    p = s.replace(observer="prediction" if s.observer == "current" else "current")
    dp = tuner.design(p)
    ref, _ = redesign(tuner.plant, tuner.setup, tuner.settings0, {"dvsc": p.point(), "baseline": tuner.choice["baseline"]})
    assert type(dp.controller).__name__ != type(d.controller).__name__ and dp.observer == p.observer
    assert dp.analysis.three_sigma == ref.analysis.three_sigma != d.analysis.three_sigma


def test_moving_a_setting_changes_the_figures_and_bad_settings_say_why(tuner, first):
    s0 = tuner.initial_settings()
    v = tuner.update(s0.replace(crossover_hz=2800.0))
    assert v.error is None and v.analysis.crossover_hz > first.analysis.crossover_hz
    assert v.analysis.three_sigma != first.analysis.three_sigma
    assert v.baseline_analysis is first.baseline_analysis  # the baseline does not move with the sliders
    member = next(iter(tuner.members))
    vm = tuner.update(s0.replace(member=member))
    assert vm.analysis.member == member and vm.baseline_analysis.member == member
    assert vm.analysis.three_sigma != first.analysis.three_sigma
    bad = tuner.update(s0.replace(alpha_vcm=0.3))
    assert bad.error.startswith("dvsc.alphas = [[0.3, -0.6]]: expected preset sliding eigenvalues")
    assert bad.readout() == () and dual_readout_html(bad).startswith('<p class="dvsc-error"><b>no design</b>')
    far = tuner.update(s0.replace(crossover_hz=25000.0))
    assert "below the Nyquist frequency" in far.error
    with pytest.raises(InputError, match="unknown family member 'warm'"):
        tuner.member_plant("warm")
    # a setting that misses the floors is shown with the reason and marked in the readout
    low = tuner.update(s0.replace(crossover_hz=8000.0))  # peak |S| above the 6 dB ceiling
    why = feasibility(low.analysis, tuner.settings0.floors, tuner.settings0.stroke_fraction)
    assert low.error is None and why is not None and not low.feasible, why
    assert f"below the file's floors: {why}" in low.warnings and why.startswith("peak |S| ")
    assert "peak |S|" in [r[0] for r in low.readout() if r[3]]  # marked red on the page


def test_family_table_is_dvsc_designs(tuner, design_json):
    doc = json.loads(design_json.read_text())["design"]["family"]
    sv = tuner.slow(tuner.initial_settings())
    fam = sv.family
    assert fam.members == tuple(doc["members"])
    for c in ("dual-stage DVSC", "dual-stage baseline"):
        assert fam.mean[c]["three_sigma_percent"] == doc["mean"][c]["three_sigma_percent"]
        assert fam.worst[c]["three_sigma_percent"]["value"] == doc["worst"][c]["three_sigma_percent"]["value"]
    assert "2/2 stable" in sv.summary() and sv.warnings == ()
    assert tuner.slow(tuner.initial_settings(), stale=lambda: True) is None  # settings moved on: skipped


def test_save_reproduces_the_tuned_design(tuner, small, tmp_path):
    s = tuner.initial_settings().replace(crossover_hz=2200.0, pzt_weight=0.15, layer_sigmas=3.5)
    v = tuner.update(s)
    out = tuner.save(s, tmp_path / "tuned.toml")
    text = out.read_text()
    assert text.startswith("# Tuned with `dvsc tune` from dual_small.toml: target crossover 2.2e3 Hz")
    run = design_file(out)
    a = run.design.nominal["dual-stage DVSC"]
    assert a.three_sigma == v.analysis.three_sigma and a.gm_db == v.analysis.gm_db
    assert np.array_equal(run.design.dvsc.parameters.phi, v.design.parameters.phi)
    assert run.design.nominal["dual-stage baseline"].three_sigma == v.baseline_analysis.three_sigma
    with pytest.raises(InputError, match="exists: tick 'overwrite'"):
        tuner.save(s, out)
    assert tuner.save(s.replace(rho=2e6), out, overwrite=True) == out and "rho = 2e+06" in out.read_text()
    with pytest.raises(InputError, match="is the file being tuned"):
        tuner.save(s, small)
    with pytest.raises(InputError, match="must end in .toml"):
        tuner.save(s, tmp_path / "tuned.txt")


def test_the_one_actuator_session_refuses_and_open_session_picks(small, tuner):
    with pytest.raises(DesignFileError, match="TuneSession .use dvsc.tune.DualTuneSession. handles one actuator"):
        TuneSession(check_file(small))
    s = open_session(small, choice=tuner.choice)
    assert isinstance(s, DualTuneSession) and s.choice_source == "given"
    with pytest.raises(DesignFileError, match="--design: not a design.json"):
        DualTuneSession.load(small, design=ROOT / "examples" / "dual_stage.toml")


def test_page_in_a_browser_moves_and_saves(tuner, tmp_path):
    from browser_support import WAIT_MS, tuner_page

    with tuner_page(tuner, viewport=(1700, 1000)) as page:
        ro = page.readout_rows()
        nom = tuner.update(tuner.initial_settings())
        assert ro["3-sigma PES (analytic)"][0] == percent(nom.analysis.three_sigma_percent) + " of track"
        assert page.page.locator(".slick-row").count() == len(tuner.members)  # the family table (slow part)
        before = page.column("sensitivity", "dvsc_db")
        s = tuner.initial_settings().replace(crossover_hz=2800.0)
        page.settle({"crossover_log10": float(np.log10(2800.0))}, s)
        v = tuner.update(s)
        assert page.readout_rows()["crossover at the sensor"][0] == quantity(v.analysis.crossover_hz, "Hz")
        after = page.column("sensitivity", "dvsc_db")
        assert np.nanmax(np.abs(after - before)) > 0.5
        assert np.allclose(after, v.plot_data()["sensitivity"]["dvsc_db"], rtol=0, atol=1e-9, equal_nan=True)
        handle = page.page.locator(".noUi-handle").nth(5)  # alpha PZT, moved from the keyboard
        handle.focus()
        page.page.keyboard.press("ArrowLeft")
        s2 = s.replace(alpha_pzt=round(tuner.initial_settings().alpha_pzt - 0.01, 6))
        page.settle({}, s2, slow=True)
        # the table shows the slow part of the setting now shown (Bokeh 3.9.2 kept a table's first rows: #15328)
        want = dual_family_data(tuner.slow(s2))
        shown = [r.split("\n") for r in page.page.locator(".slick-row").all_inner_texts()]
        assert shown == [[want[k][i] for k, _ in DUAL_FAMILY_COLUMNS] for i in range(len(tuner.members))]
        out = tmp_path / "from-page.toml"
        page.set("save_path", str(out))
        page.page.get_by_role("button", name="Save design file").click()
        page.page.wait_for_function("() => Bokeh.documents[0].get_model_by_name('save_status').text.length > 0",
                                    timeout=WAIT_MS)
        assert page.model("save_status", "text") == f"wrote {out}"
        shot = tmp_path / "tune-dual.png"
        page.page.screenshot(path=str(shot))
        assert shot.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
        target = os.environ.get("DVSC_TUNE_DUAL_SCREENSHOT")  # e.g. docs/img/tune-dual.png for the README
        if target:
            Path(target).write_bytes(shot.read_bytes())
    grid = check_file(out).spec.dvsc.grid()
    assert grid["crossovers_hz"] == (2800.0,) and grid["alphas"] == ((s2.alpha_vcm, s2.alpha_pzt),)


def test_command_serves_the_dual_page_until_ctrl_c(small, design_json):
    """The real command: check, the design's choice from --design, serve on 127.0.0.1, stop on SIGINT."""
    from browser_support import served_command

    def check(url):
        assert "/static/js/bokeh.min.js" in urllib.request.urlopen(url, timeout=60).read().decode()

    lines, rc, err = served_command([sys.executable, "-m", "dvsc", "tune", str(small), "--no-browser", "--port", "0",
                                     "--design", str(design_json)], ROOT, check)
    assert rc == 130, err
    assert lines[0].startswith(f"... loading {small} (two actuators; the choice of {design_json})")
    assert "Traceback" not in "".join(lines) + err


def test_design_option_is_refused_for_one_actuator_files(cli, tmp_path):
    r = cli(["tune", ROOT / "examples" / "chapter5.toml", "--no-browser", "--port", "0", "--design",
             tmp_path / "d.json"])
    assert r.exit_code == 2 and "--design: only for two-actuator files" in r.output
