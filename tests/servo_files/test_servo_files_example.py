"""examples/resonant_drive.toml through dvsc check / design / simulate / sweep / export (issue 10, Done when).

Its design.json holds, for DVSC and the baseline, every member's analytic and simulated 3-sigma PES,
the margins at the first crossover and the peak |S|; the analytic and simulated 3-sigma agree within
2 % on every stable member (65536 scored steps, one realization of every disturbance).
"""

from __future__ import annotations

import json
import math

from dvsc.project import check_file, load_design

from pathlib import Path

EXAMPLE = Path(__file__).resolve().parents[2] / "examples" / "resonant_drive.toml"

#: Analytic and simulated 3-sigma PES agree within this (issue 10.3: 2 % on a long run).
AGREEMENT = 0.02


def test_example_is_what_the_issue_asks_for():
    spec = load_design(EXAMPLE)
    p = spec.plant
    flex = [m.frequency_hz for m in p.modes if m.frequency_hz > 0]
    assert any(m.frequency_hz == 0 for m in p.modes) and len(flex) >= 6 and min(flex) >= 2e3 and max(flex) <= 25e3
    assert p.input_delay > 0 and 20e-6 <= p.ts <= 40e-6
    kinds = {d.kind for d in spec.disturbances}
    assert {"rro", "psd", "sensor", "force", "samples"} <= kinds
    assert spec.baseline.kind == "pid" and spec.baseline.tuned and [b.kind for b in spec.baseline.blocks] == ["notch"] * 2
    assert len(spec.family.members) >= 20


def test_check(example_runs):
    code, out, _ = example_runs["check"]
    assert code == 0, out
    assert "baseline: pid (tuned by `dvsc design` to a crossover of 1.00 kHz" in out
    assert "torque record (samples resonant_drive_torque.txt, 2 per period, input)" in out
    res = check_file(EXAMPLE)
    assert res.servo is not None and len(res.servo.samples) == 1 and res.servo.samples[0].values.size == 640


def test_design_json_per_member_pes_margins_and_peak(design_doc):
    sv = design_doc["servo"]
    fam = sv["family"]
    assert fam["controllers"] == ["DVSC", "PID+notch"]
    assert fam["members"][0] == "nominal" and len(fam["members"]) == 25
    for c in fam["controllers"]:
        rows = fam["rows"][c]
        assert [r["member"] for r in rows] == fam["members"]
        for r in rows:
            if not r["stable"]:
                assert r["phase_margin_deg"] is None and r["gain_margin_db"] is None and r["peak_sensitivity_db"] is None
                assert r["unstable_reason"].startswith("pole at z")
                continue
            for k in ("three_sigma", "three_sigma_percent", "simulated_three_sigma", "crossover_hz",
                      "phase_margin_deg", "peak_sensitivity_db"):
                assert r[k] is not None and math.isfinite(r[k]), (c, r["member"], k)
            assert r["gain_crossings"][0][0] == r["crossover_hz"] and r["gain_crossings"][0][1] == r["phase_margin_deg"]
            assert abs(r["simulated_three_sigma"] / r["three_sigma"] - 1) < AGREEMENT, (c, r["member"])
    assert fam["n_stable"]["PID+notch"] == 25
    # the implemented controllers with their conventions
    k = sv["controllers"]["DVSC"]
    assert k["inputs"] == ["y"] and k["outputs"] == ["u", "S", "d_hat"] and k["observer"]["augmentation"] == "bias"
    assert "u = blocks(u_c - d_hat)" in k["conventions"]
    assert sv["controllers"]["PID+notch"]["inputs"] == ["e"] and len(sv["controllers"]["PID+notch"]["blocks"]) == 2


def test_design_page_shows_dvsc_next_to_the_baseline(example_runs):
    code, out, d = example_runs["design"]
    assert code == 0, out
    page = (d / "index.html").read_text(encoding="utf-8")
    assert "DVSC next to the baseline" in page and "PID+notch" in page and "worst member" in page
    for f in ("servo-sensitivity.png", "servo-pes.png", "servo-family.png"):
        assert (d / f).stat().st_size > 10_000 and f in page
    assert "servo: DVSC on nominal: crossover" in out and "servo: PID+notch on nominal" in out


def test_simulate_track_following_both_controllers(example_runs):
    code, out, d = example_runs["simulate"]
    assert code == 0, out
    doc = json.loads((d / "metrics.json").read_text(encoding="utf-8"))
    runs = {(r["scenario"], r["controller"]): r["metrics"] for r in doc["servo_runs"]}
    for c in ("DVSC", "PID+notch"):
        m = runs[("track following", c)]
        assert abs(m["three_sigma_pes"] / m["analytic_three_sigma"] - 1) < 0.05  # a 0.4 s run: one realization
    assert ("one-track step", "PID+notch") in runs
    assert (d / "track-following.png").is_file()


def test_sweep_has_the_pes_column(example_runs):
    code, out, d = example_runs["sweep"]
    assert code == 0, out
    doc = json.loads((d / "sweep.json").read_text(encoding="utf-8"))
    vals = [v for row in doc["table"]["three_sigma_pes"] for v in row]
    assert len(vals) == 6 and all(v is not None and 0 < v < 1 for v in vals)
    assert (d / "heatmap-three-sigma-pes.png").is_file()


def test_export_writes_c_and_json(example_runs):
    code, out, d = example_runs["export"]
    assert code == 0, out
    assert sorted(p.name for p in d.iterdir()) == ["controller.json", "dvsc.c", "dvsc.h"]
    assert "design reused from" in out  # the design stored by `dvsc design` in OUT/.cache
    h = (d / "dvsc.h").read_text(encoding="utf-8")
    assert "double dvsc_step(dvsc_state *st, double y, dvsc_outputs *out);" in h
