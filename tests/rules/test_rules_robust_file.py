"""``[rules] robust = true`` in a design file: ``dvsc design`` runs :func:`dvsc.pipeline.robust.robust_design`
and scores THAT controller next to the baseline (README "design rules").

The file (``robust_small.toml`` beside this test) is the cheap drive of test_rules_robust.py (rigid body +
modes at 3.1 and 7.4 kHz, +-5 % frequency x +-15 % gain: 5 plants); one design, ~15 CPU s.
"""

from __future__ import annotations

import json
from pathlib import Path

import pytest

from dvsc.cli import run

FILE = Path(__file__).with_name("robust_small.toml")


@pytest.fixture(scope="module")
def design(tmp_path_factory):
    out = tmp_path_factory.mktemp("robust") / "out"
    rc = run(["design", str(FILE), "--out", str(out), "-q"])
    assert rc == 0
    return json.loads((out / "design" / "design.json").read_text())


def test_robust_rules_are_the_dvsc_that_runs(design):
    r = design["rules"]
    assert r["removed"] and r["notches"]  # the modes above crossover are gain-stabilized by automatic notches
    assert r["score"]["feasible"]
    fam = design["servo"]["family"]
    assert fam["n_stable"]["DVSC"] == len(fam["members"]) == 5
    # the servo evaluation of the controller that runs equals the design's own score, member by member
    # (the same loop assembled twice: rounding only; the file has no sample-file disturbances)
    score = {m["name"]: m["three_sigma"] for m in r["score"]["members"]}
    rows = {row["member"]: row for row in fam["rows"]["DVSC"]}
    for name, row in rows.items():
        key = "nominal" if name.startswith("nominal") else name
        assert row["three_sigma"] == pytest.approx(score[key], rel=1e-9), name
    # the floors (GM 6 dB, PM 30 deg, peak |S| 6 dB, the rules' defaults) hold on every plant
    for row in rows.values():
        assert row["gain_margin_db"] >= 6.0 and row["phase_margin_deg"] >= 30.0 and row["peak_sensitivity_db"] <= 6.0
    assert any("robust = true" in n for n in design["servo"]["notes"])


def test_the_chosen_observer_form_is_simulated(design):
    # both forms are in the default grid (eq. 2.28 prediction, eq. 3.23 current estimator); whichever the
    # worst-member PES chose, the servo simulation ran that controller and agrees with its analytic PES
    # (65536 steps of noise: a few % of sampling error on a 3-sigma estimate)
    assert design["rules"]["form"] in ("prediction", "current")
    for row in design["servo"]["family"]["rows"]["DVSC"]:
        assert row["simulated_three_sigma"] == pytest.approx(row["three_sigma"], rel=0.05), row["member"]


def test_integral_given_in_the_file_is_kept(design):
    assert design["rules"]["integral_action"] is False  # the file says integral = false: not searched


def test_resonant_drive_robust_example_beats_the_pid_on_every_member(tmp_path):
    """examples/resonant_drive_robust.toml (README "design rules"): the robust rules' DVSC is stable with the
    floors on all 25 plants and its worst-member 3-sigma PES (servo evaluation, torque record included) is
    below the PID + notch's. Measured 2026-12-16: DVSC 15.0 / 15.3 % (mean / worst) vs 22.0 / 22.3 %;
    the margin of 7 points is far above the analytic PES's rounding (1e-9) and the choice's grid effects."""
    ex = Path(__file__).resolve().parents[2] / "examples" / "resonant_drive_robust.toml"
    out = tmp_path / "out"
    assert run(["design", str(ex), "--out", str(out), "-q"]) == 0
    d = json.loads((out / "design" / "design.json").read_text())
    fam = d["servo"]["family"]
    assert fam["n_stable"] == {"DVSC": 25, "PID+notch": 25}
    rows = fam["rows"]["DVSC"]
    assert all(r["gain_margin_db"] >= 6.0 and r["phase_margin_deg"] >= 30.0 and r["peak_sensitivity_db"] <= 6.0
               for r in rows)
    worst = {c: max(r["three_sigma"] for r in fam["rows"][c]) for c in ("DVSC", "PID+notch")}
    assert worst["DVSC"] < worst["PID+notch"]
    for r in rows:  # the simulated loop (nonlinear law, 65536 steps) agrees with the analytic PES
        assert r["simulated_three_sigma"] == pytest.approx(r["three_sigma"], rel=0.05), r["member"]


def test_simulate_runs_the_rules_design_and_says_so():
    """``dvsc simulate`` on a [rules] file runs the controller ``dvsc design`` scores (tests/rules/test_rules_h28_*)."""
    from dvsc.project.api import simulate_file

    r = simulate_file(Path(__file__).resolve().parents[2] / "examples" / "rhp_zero_rules.toml")
    assert "[rules] (issue 11) controller that dvsc design scores and dvsc export writes" in r.design_source
    assert "[dvsc] / [hyperplane] design" not in r.summary().splitlines()[0]


def test_campaign_says_it_runs_the_rules_controller(tmp_path):
    """``dvsc campaign`` on a [rules] file runs the [rules] controller (designed and stored in OUT/.cache when
    missing), not the [dvsc] / [hyperplane] grid: the summary and page say which controller ran
    (tests/rules/test_rules_campaign.py compares its runs with dvsc design / simulate)."""
    from dvsc.campaign.api import run_campaign
    from dvsc.project.rules_cache import RULES

    f = tmp_path / "rules_campaign.toml"
    src = (Path(__file__).resolve().parents[2] / "examples" / "rhp_zero_rules.toml").read_text(encoding="utf-8")
    f.write_text(src + '\n[campaign]\nmembers = "nominal"\nseeds = 1\n', encoding="utf-8")
    r = run_campaign(f, tmp_path / "out", engine="local")
    want = f"DVSC: the {RULES} controller that dvsc design scores and dvsc simulate / export run (computed)"
    assert r.summary["controller"].startswith(want) and want in r.text()
    assert want in (tmp_path / "out" / "campaign" / "index.html").read_text(encoding="utf-8")
    assert not any("[dvsc] / [hyperplane] design (its" in w for w in r.summary["warnings"])
    assert list((tmp_path / "out" / ".cache").glob("design-*.json"))  # stored for dvsc simulate / export
