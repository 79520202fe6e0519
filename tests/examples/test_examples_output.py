"""What ``dvsc reproduce all`` writes: files, results.json keys (README), pages, determinism."""

from __future__ import annotations

import json
import re

import pytest

from dvsc.examples import EXAMPLES, ExampleReport, ThesisFigure, claim, write_report
from dvsc.report.figures import FigureSpec, Panel
from examples_helpers import KEYS, ROOT, listing, snapshot

FIGURES = {
    "section-2.1": ["2.2", "2.3", "2.5"],
    "example-2.1": ["2.10", "2.11", "2.12", "2.13", "2.14"],
    "example-3.1": ["3.4", "3.5", "3.6", "3.9", "3.10", "3.11", "3.12", "3.13"],
    "chapter-5": ["5.2", "5.7", "5.8", "5.9", "5.10", "5.11"],
}
#: results.json keys documented in the README (section "reproduce").
RESULT_KEYS = {
    "section-2.1": {"parameters", "double_integrator", "laws_source", "analytic_reach_time", "analytic_reach_state",
                    "ideal_sliding_max_error", "ideal", "chattering", "boundary_layer"},
    "example-2.1": {"A", "B", "C", "ts", "tpi", "F", "G", "lambda", "phi", "K", "requested_poles", "sliding_poles",
                    "max_pole_error", "A_eq", "F_d", "p_ref", "trajectory_poles", "windage_actual", "windage_observer",
                    "bias_observer", "disturbance_observer", "off_track_percent", "off_track_percent_steady",
                    "error_1_rms", "error_2_rms", "error_ratio", "settings"},
    "example-3.1": {"A", "B", "C", "ts", "A_continuous", "B_continuous", "crossover_request", "rhos", "step_rho", "ref",
                    "omega", "H", "cases"},
    "chapter-5": {"A", "B", "C", "ts", "alpha", "rhos", "constraints", "target", "omega", "designs", "figure_5_2",
                  "time_domain"},
}


def test_files_and_top_level_keys(reproduced, docs):
    assert listing(reproduced) == ["chapter-5", "example-2.1", "example-3.1", "index.html", "section-2.1"]
    for key in KEYS:
        d = reproduced / key
        names = {p.name for p in d.iterdir()}
        assert names == {"results.json", "report.html", *(f"figure-{n}.png" for n in FIGURES[key])}
        for n in FIGURES[key]:
            assert (d / f"figure-{n}.png").read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
        doc = docs[key]
        assert set(doc) == {"schema", "example", "title", "dvsc_version", "seeds", "figures", "claims", "results"}
        assert doc["schema"] == 1 and doc["example"] == key
        assert [f["number"] for f in doc["figures"]] == FIGURES[key]
        assert set(doc["results"]) == RESULT_KEYS[key], key
        for c in doc["claims"]:
            assert set(c) == {"id", "claim", "thesis", "measured", "value", "verdict", "criterion", "reason"}
    assert docs["example-2.1"]["seeds"] == {"model_based_disturbance": 2000}
    assert all(not docs[k]["seeds"] for k in ("section-2.1", "example-3.1", "chapter-5"))


def test_nested_keys_the_readme_promises(docs):
    c5 = docs["chapter-5"]["results"]
    assert {"M", "H", "P", "crossover", "crossover_closed_form", "riccati_residual", "observer_poles", "margins",
            "sigma"} <= set(c5["target"])
    assert set(c5["constraints"]) >= {"alpha", "dt", "phi", "K", "gamma", "epsilon"}
    assert [d["rho"] for d in c5["designs"]] == [1e14, 1e16, 1e17]
    for d in c5["designs"]:
        assert {"Q", "F", "G", "P", "closed_loop_poles", "riccati_residual", "alpha_error", "loop_crossover",
                "max_relative_error_db_below_crossover", "sigma_gap_db_below_crossover", "eq_5_12", "margins",
                "sigma"} <= set(d)
        assert len(d["sigma"]) == len(c5["omega"]) == 700
    td = c5["time_domain"]
    for run in ("one_track", "ic_25", "seek_25", "one_track_tracking", "seek_25_tracking"):
        assert {"settling_time", "peak_u", "rms_u", "final_position_tracks", "excursions", "inside_at_end",
                "reaching_condition_held"} <= set(td[run])
    e31 = docs["example-3.1"]["results"]
    for k in ("athans/continuous", "odell/continuous", "athans/discrete", "odell/discrete"):
        case = e31["cases"][k]
        assert len(case["target_sigma"]) == len(e31["omega"])
        assert [d["rho"] for d in case["designs"]] == [0.1, 1e-5, 1e-10, 1e-15]
        assert {"final_value", "steady_state_error", "settling_time_2pct", "settling_time_5pct"} <= set(case["step"])
    assert set(docs["example-2.1"]["results"]["off_track_percent"]) == {"bias_vibration", "model_based", "combined"}
    s21 = docs["section-2.1"]["results"]
    for run in ("ideal", "chattering", "boundary_layer"):
        assert {"law", "h", "reach_time", "after_reach_sign_changes", "stayed_in_layer", "final_norm"} <= set(s21[run])


def test_pages_show_every_claim_and_figure_with_readable_numbers(reproduced, docs):
    index = (reproduced / "index.html").read_text(encoding="utf-8")
    assert "<th>Total</th><th></th><th>43</th><th>34</th><th>9</th>" in index
    for key in KEYS:
        page = (reproduced / key / "report.html").read_text(encoding="utf-8")
        assert f'href="{key}/report.html"' in index
        for c in docs[key]["claims"]:
            assert f'<tr id="{c["id"]}">' in page
        for f in docs[key]["figures"]:
            assert f'<img src="{f["file"]}"' in page
        # issue 15.7: no Python reprs of booleans, no 15-digit floats, no bare inf in what people read
        text = re.sub(r"<[^>]+>", " ", page)
        assert not re.search(r"\b(True|False)\b", text), key
        assert not re.search(r"\d\.\d{8,}", text), key
        assert not re.search(r"\binf\b", text), key


def test_people_readable_measured_text(docs):
    c = {c["id"]: c for d in docs.values() for c in d["claims"]}
    assert c["chapter5.one_track_settling"]["measured"] == "3.24 ms (2 % band)"
    assert "2.80 mA" in c["chapter5.control_effort"]["measured"]
    assert c["chapter5.target_crossover"]["measured"].startswith("1.2193e3 rad/s")
    assert "1.3 s" in c["example3_1.settling.continuous"]["measured"] or "1.31 s" in c["example3_1.settling.continuous"]["measured"]
    assert "yes" in c["section2_1.boundary_layer"]["measured"]


def test_rerun_is_byte_identical(reproduced, reports, tmp_path):
    """Determinism (README): a second run, here in this process (the first ran in a subprocess), writes the
    same bytes into a fresh directory: every results.json, page and PNG."""
    out = tmp_path / "again"
    for key in KEYS:
        write_report(reports[key], out)
    a, b = snapshot(reproduced), snapshot(out)
    assert sorted(a) == sorted(b)
    assert [k for k in a if a[k] != b[k]] == []


def _report(draw_fail_at: int | None) -> ExampleReport:
    def spec(i: int) -> FigureSpec:
        if draw_fail_at == i:
            return FigureSpec((Panel("time", ({"t": [0.0, 1.0], "y": ["not a number", 1.0]},)),))
        return FigureSpec((Panel("time", ({"t": [0.0, 1.0], "y": [0.0, float(i)]},)),), size=(2, 2))

    figs = tuple(ThesisFigure(f"9.{i}", f"fig {i}", spec(i)) for i in range(3))
    c = claim("k", "text", thesis="1", value=1.0, holds=True, criterion="c")
    return ExampleReport(key="example-3.1", title="T", summary="", results={"x": 1.0}, claims=(c,), figures=figs)


def test_write_report_failure_midway_leaves_no_half_written_example(tmp_path):
    with pytest.raises(ValueError):
        write_report(_report(draw_fail_at=2), tmp_path)
    assert listing(tmp_path) == []  # neither the example dir nor a temporary one
    target = write_report(_report(None), tmp_path)
    before = snapshot(target)
    assert set(before) == {"figure-9.0.png", "figure-9.1.png", "figure-9.2.png", "results.json", "report.html"}
    with pytest.raises(ValueError):
        write_report(_report(draw_fail_at=1), tmp_path)
    assert snapshot(target) == before
    assert listing(tmp_path) == ["example-3.1", "index.html"]


def test_results_json_is_strict_and_rejects_what_json_cannot_hold(tmp_path):
    rep = ExampleReport(key="section-2.1", title="T", summary="", results={"x": float("nan"), "z": 1 - 2j},
                        claims=(), figures=())
    doc = json.loads((write_report(rep, tmp_path) / "results.json").read_text())
    assert doc["results"] == {"x": "nan", "z": [1.0, -2.0]}
    bad = ExampleReport(key="section-2.1", title="T", summary="", results={"x": object()}, claims=(), figures=())
    with pytest.raises(TypeError):
        write_report(bad, tmp_path)


def test_readme_reproduce_section_names_every_example_and_key():
    text = (ROOT / "README.md").read_text(encoding="utf-8")
    section = text.split("<!-- BEGIN reproduce -->", 1)[1].split("<!-- END reproduce -->", 1)[0]
    for key in EXAMPLES:
        assert f"`{key}`" in section
    assert "dvsc reproduce all --out results" in section
    for key, names in RESULT_KEYS.items():
        for name in names:
            assert f"`{name}`" in section, (key, name)
