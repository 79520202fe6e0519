"""``dvsc tune`` in a real browser: Debian's chromium driven by Playwright (issue 13.4).

One server and one page for the module. The tests move the controls as a
user does (the keyboard on a slider handle, clicks) or through the page's
Bokeh models, check that the plots and the readout change and show the
library's numbers for that setting, save a file and take a screenshot.
Every request of the page goes through a route that lets only 127.0.0.1 /
localhost through and records the rest; none may occur.

Without chromium (or Playwright) the module is skipped with the reason,
unless ``DVSC_REQUIRE_BROWSER=1`` (CI sets it: ``.ci/run`` installs chromium),
then it fails.
"""

from __future__ import annotations

import html
import os
from pathlib import Path

import numpy as np
import pytest

from dvsc.project.api import design_file
from dvsc.tune.panels import FAMILY_COLUMNS, family_data
from dvsc.tune.session import TuneSession, tune_slow, tune_update

from browser_support import WAIT_MS, tuner_page
from tune_helpers import CHAPTER5, expected_readout, library_design


@pytest.fixture(scope="module")
def tuner():
    session = TuneSession.load(CHAPTER5)
    session.warm_up()
    with tuner_page(session) as p:
        yield p


def test_page_shows_the_files_design_and_only_local_requests(tuner):
    ro = tuner.readout()
    target, _, a = library_design(tuner.server.session.check, alpha=-0.92, rho=1e14)
    for k, text in expected_readout(target, a).items():
        assert ro[k] == text, k
    # the readout as rendered (inside Bokeh's shadow DOM), not only the model's text
    shown = tuner.page.locator("table.dvsc-readout").inner_text()
    assert "1.12e3 rad/s" in shown and "84.3 deg" in shown
    assert np.allclose(tuner.column("loops", "recovered_db"), 20 * np.log10(a.recovery.compensator.sigma_loop[:, 0]),
                       rtol=0, atol=1e-9)
    assert tuner.page.locator(".slick-row").count() == 9  # the family table, the slow part
    assert "non-minimum-phase limit reached" in tuner.model("warnings", "text")
    assert tuner.external == []


def test_keyboard_on_the_alpha_slider(tuner):
    init = tuner.server.session.initial_settings()
    handle = tuner.page.locator(".noUi-handle").first  # alpha is the first slider
    handle.focus()
    tuner.page.keyboard.press("ArrowRight")
    tuner.settle({}, init.replace(alpha=-0.91))
    assert tuner.model("alpha", "value") == pytest.approx(-0.91)
    target, _, a = library_design(tuner.server.session.check, alpha=-0.91, rho=1e14)
    ro = tuner.readout()
    assert ro["alpha, phi"] == "-0.91, 4e-5" and ro["gain margin"] == expected_readout(target, a)["gain margin"]


def test_moving_rho_and_alpha_changes_plots_and_readout_to_the_librarys_numbers(tuner):
    before = tuner.column("loops", "recovered_db")
    init = tuner.server.session.initial_settings()
    tuner.settle({"alpha": -0.8, "rho_log10": 12.0}, init.replace(alpha=-0.8, rho=1e12), slow=True)
    # the family table shows this setting's rows (Bokeh 3.9.2 kept a table's first rows, bokeh/bokeh#15328)
    want = family_data(tune_slow(tuner.server.session, init.replace(alpha=-0.8, rho=1e12)))
    shown = [r.split("\n") for r in tuner.page.locator(".slick-row").all_inner_texts()]
    assert shown == [[str(want[k][i]) for k, _ in FAMILY_COLUMNS] for i in range(len(want["name"]))]
    ro = tuner.readout()
    target, _, a = library_design(tuner.server.session.check, alpha=-0.8, rho=1e12)
    for k, text in expected_readout(target, a).items():
        assert ro[k] == text, k
    after = tuner.column("loops", "recovered_db")
    assert np.nanmax(np.abs(after - before)) > 1.0  # the recovered loop moved (dB)
    v = tune_update(tuner.server.session, tuner.server.session.initial_settings().replace(alpha=-0.8, rho=1e12))
    assert np.allclose(after, v.recovered_db, rtol=0, atol=1e-9, equal_nan=True)
    assert np.allclose(tuner.column("step", "u"), v.u, rtol=0, atol=1e-15)
    assert tuner.model("rho_log10", "title").startswith("rho = 1e12")


def test_save_from_the_page_reproduces_the_design(tuner, tmp_path):
    init = tuner.server.session.initial_settings()
    tuner.settle({"alpha": -0.9, "rho_log10": 15.0}, init.replace(alpha=-0.9, rho=1e15))
    out = tmp_path / "tuned.toml"
    tuner.set("save_path", str(out))
    button = tuner.page.get_by_role("button", name="Save design file")
    button.click()
    tuner.page.wait_for_function("() => Bokeh.documents[0].get_model_by_name('save_status').text.length > 0",
                                 timeout=WAIT_MS)
    assert tuner.model("save_status", "text") == f"wrote {out}"
    run = design_file(out, family=False)
    v = tune_update(tuner.server.session, tuner.server.session.initial_settings().replace(alpha=-0.9, rho=1e15))
    assert np.array_equal(run.design.F, v.analysis.F) and run.design.rho == 1e15
    assert run.check.parameters.alpha == -0.9 and run.design.crossover == v.analysis.crossover
    assert tuner.readout()["recovered crossover"] == expected_readout(run.target, run.design)["recovered crossover"]
    # again: refused, the file kept, until 'overwrite' is ticked
    stamp = out.stat().st_mtime_ns
    tuner.set("save_status", "", attr="text")
    button.click()
    tuner.page.wait_for_function("() => Bokeh.documents[0].get_model_by_name('save_status').text.length > 0",
                                 timeout=WAIT_MS)
    assert "exists: tick 'overwrite'" in html.unescape(tuner.model("save_status", "text"))
    assert out.stat().st_mtime_ns == stamp
    tuner.page.locator("#dvsc-overwrite input[type=checkbox]").check()  # a click, as a user ticks it
    tuner.page.wait_for_function("() => Bokeh.documents[0].get_model_by_name('overwrite').active", timeout=WAIT_MS)
    tuner.set("save_status", "", attr="text")
    button.click()
    tuner.page.wait_for_function("() => Bokeh.documents[0].get_model_by_name('save_status').text.startsWith('wrote')",
                                 timeout=WAIT_MS)
    assert tuner.external == []


def test_screenshot_of_the_chapter5_design(tuner, tmp_path):
    init = tuner.server.session.initial_settings()
    tuner.set("save_path", tuner.server.session.default_save_path().name)  # the page's default
    tuner.set("save_status", "", attr="text")
    tuner.settle({"alpha": init.alpha, "rho_log10": 14.0}, init, slow=True)
    shot = tmp_path / "tune-chapter5.png"
    tuner.page.screenshot(path=str(shot))
    data = shot.read_bytes()
    assert data[:8] == b"\x89PNG\r\n\x1a\n" and len(data) > 50_000
    target = os.environ.get("DVSC_TUNE_SCREENSHOT")  # e.g. docs/img/tune-chapter5.png, to refresh the README's
    if target:
        Path(target).write_bytes(data)
    assert tuner.external == []
