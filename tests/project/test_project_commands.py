"""Every command on every example file, through the CLI, with output checks (issue 7, issue 15.7)."""

from __future__ import annotations

import csv
import json
import math
import re
from pathlib import Path

import numpy as np
import pytest
from typer.testing import CliRunner

from dvsc.project import check_file

EXAMPLES = Path(__file__).resolve().parents[2] / "examples"
EXAMPLE_FILES = ("chapter5.toml", "resonant_actuator.toml", "double_integrator.toml")


def _ok(result):
    assert result.exit_code == 0, result.output + repr(result.exception)
    return result


@pytest.mark.parametrize("ex", EXAMPLE_FILES)
def test_check(cli_app, ex):
    r = _ok(CliRunner().invoke(cli_app, ["check", str(EXAMPLES / ex)]))
    assert ": OK (" in r.output and "discrete zeros:" in r.output
    assert "True" not in r.output and "False" not in r.output  # yes/no, not Python booleans (issue 15.7)
    r = _ok(CliRunner().invoke(cli_app, ["check", str(EXAMPLES / ex), "--json"]))
    doc = json.loads(r.output)
    res = check_file(EXAMPLES / ex)
    assert doc["ok"] is True
    assert doc["parameters"]["gamma"] == res.parameters.gamma
    assert np.array(doc["plant"]["A"]).shape == (res.plant.n, res.plant.n)
    z = np.array(doc["diagnostics"]["zeros"], dtype=float)
    z = z[:, 0] + 1j * z[:, 1] if z.ndim == 2 else z
    assert np.allclose(np.sort_complex(z), np.sort_complex(res.diagnostics.zeros))


def test_check_designs_nothing(tmp_path):
    """``dvsc check`` validates only (issue 15.4): no target filter, no hyperplane, no python-control."""
    import subprocess
    import sys

    code = ("import sys; from dvsc.project import check_file; check_file(sys.argv[1]); "
            "bad = [m for m in ('control', 'numba', 'matplotlib', 'cvxpy', 'scipy.signal', 'dvsc.simulate', "
            "'dvsc.pipeline.target', 'dvsc.pipeline.hyperplanes', 'dvsc.pipeline.autorho') if m in sys.modules]; "
            "print(bad)")
    for ex in EXAMPLE_FILES:
        out = subprocess.run([sys.executable, "-c", code, str(EXAMPLES / ex)], capture_output=True, text=True,
                             timeout=120)
        assert out.returncode == 0, out.stderr
        assert out.stdout.strip() == "[]", (ex, out.stdout)


def _figs_in_html(d):
    html = (d / "index.html").read_text()
    figs = re.findall(r'src="([^"]+\.png)"', html)
    assert figs, "index.html shows no figure"
    for f in figs:
        assert (d / f).is_file() and (d / f).stat().st_size > 2000, f
    return html, figs


@pytest.mark.parametrize("ex", EXAMPLE_FILES)
def test_design(runs, ex):
    r, d = runs[(ex, "design")]
    _ok(r)
    assert "recovery error" in r.output and "stable inside the layer: yes" in r.output
    doc = json.loads((d / "design.json").read_text())
    html, figs = _figs_in_html(d)
    assert {"loops.png", "recovery.png", "sensitivity.png"} <= set(figs)
    assert (d.parent / "index.html").is_file() and 'href="design/index.html"' in (d.parent / "index.html").read_text()
    A = np.array(doc["plant"]["A"])
    B = np.array(doc["plant"]["B"])
    alpha = doc["parameters"]["alpha"]
    assert doc["designs"]
    for des in doc["designs"]:
        F = np.array(des["F"])
        G = np.array(des["G"]).reshape(1, -1)
        # inside the boundary layer the DVSC law is u = -F x with F = G (A - alpha I) / (G B) (eq. 4.2)
        F2 = G @ (A - alpha * np.eye(A.shape[0])) / (G @ B)
        assert np.allclose(F, F2, rtol=1e-6, atol=1e-12 * np.abs(F).max())
        ev = np.array(des["closed_loop_poles"], dtype=float)
        ev = ev[:, 0] + 1j * ev[:, 1] if ev.ndim == 2 else ev
        assert np.min(np.abs(ev - alpha)) < 1e-8  # alpha is a closed-loop eigenvalue (eq. 2.37)
        assert des["closed_loop_stable"] is True
        assert math.isfinite(des["recovery_error_db"])
        assert des["peak_sensitivity"] >= 1.0 - 1e-9
    assert len(doc["loops"]["target_db"]) == len(doc["loops"]["omega"])
    assert doc["cache"]["file_sha256"] and doc["cache"]["hyperplane"]["G"] == doc["designs"][0]["G"]
    if "[family]" in (EXAMPLES / ex).read_text():
        rb = doc["robustness"]
        assert "robustness.png" in figs
        assert rb["worst_member"] in [m["name"] for m in rb["members"]]
        assert "gain_margin_db" in rb["worst"] and "peak_sensitivity_db" in rb["mean"]
        assert "Robustness over the plant family" in html
        assert all(m["name"] in html for m in rb["members"])  # members by name, not #0..#8 (issue 10.5)


@pytest.mark.parametrize("ex", EXAMPLE_FILES)
def test_simulate(runs, ex):
    r, d = runs[(ex, "simulate")]
    _ok(r)
    doc = json.loads((d / "metrics.json").read_text())
    html, figs = _figs_in_html(d)
    spec_names = re.findall(r'^name = "([^"]+)"', (EXAMPLES / ex).read_text(), flags=re.M)
    names = [s["name"] for s in doc["scenarios"]]
    assert names == [n for n in spec_names if n in names] and len(names) == len(figs)
    unit = doc["input_unit"]  # the control effort with its unit, SI prefix included (2.80 mA)
    assert unit and re.search(r"peak \|u\| -?[0-9.]+(e-?[0-9]+)? [munkM]?" + re.escape(unit) + ",", r.output), r.output
    text = (EXAMPLES / ex).read_text()
    for s in doc["scenarios"]:
        m = s["metrics"]
        assert m["returned_to_boundary_layer"] is True, s["name"]
        block = text.split(f'name = "{s["name"]}"')[1].split("[[scenarios]]")[0]
        if "disturbances" not in block and "sensor_noise" not in block:  # undisturbed runs settle
            assert m["final_error"] < 0.02 * m["peak_error"], s["name"]
            assert 0 < m["settling_time"] < 0.9 * float(re.search(r"duration = ([0-9.e-]+)", block).group(1))


def test_chapter5_scenarios_match_section_5_4(runs):
    r, d = runs[("chapter5.toml", "simulate")]
    doc = json.loads((d / "metrics.json").read_text())
    m = {s["name"]: s["metrics"] for s in doc["scenarios"]}
    step = m["one-track step"]
    assert 1e-3 < step["settling_time"] < 6e-3  # "settling time of approximately 4.5 ms" (Section 5.3)
    assert step["fraction_outside"] == 0.0  # stays inside the boundary layer
    ic = m["25-track initial condition"]
    assert ic["left_boundary_layer"] and ic["returned_to_boundary_layer"]  # Section 5.4, Figure 5.10
    assert "peak error 1 track," in r.output and "peak error 25 tracks," in r.output  # singular / plural
    assert re.search(r"peak \|u\| [0-9.]+ mA", r.output)  # control effort with its unit (input_unit = "A")


@pytest.mark.parametrize("ex", EXAMPLE_FILES)
def test_sweep(runs, ex):
    r, d = runs[(ex, "sweep")]
    _ok(r)
    doc = json.loads((d / "sweep.json").read_text())
    html, figs = _figs_in_html(d)
    assert len(figs) == 6 and all(f.startswith("heatmap-") for f in figs)
    assert "recovery_error_db" not in html and "Recovery error below the target crossover" in html  # words, not keys
    rows = list(csv.DictReader((d / "sweep.csv").read_text().splitlines()))
    na, nr = len(doc["alpha"]), len(doc["rho"])
    assert len(rows) == na * nr
    t = doc["table"]["recovery_error_db"]
    assert len(t) == na and all(len(row) == nr for row in t)
    failed = {(f["alpha"], f["rho"]) for f in doc["failures"]}
    for i, a in enumerate(doc["alpha"]):
        for j, rho in enumerate(doc["rho"]):
            assert t[i][j] is not None or (a, rho) in failed  # every grid point has a design or a reason
            if t[i][j] is not None:
                assert float(rows[i * nr + j]["recovery_error_db"]) == t[i][j]
    assert sum(v is not None for row in t for v in row) >= na * nr // 2


def test_outputs_are_atomic(cli_app, tmp_path):
    """A failing run leaves an existing result untouched and nothing half-written."""
    bad = tmp_path / "bad.toml"
    bad.write_text((EXAMPLES / "double_integrator.toml").read_text().replace("alpha = -0.5", "alpha = 0.5"))
    out = tmp_path / "out"
    (out / "design").mkdir(parents=True)
    (out / "design" / "keep.txt").write_text("previous result")
    r = CliRunner().invoke(cli_app, ["design", str(bad), "--out", str(out)])
    assert r.exit_code == 2 and "epsilon" in r.output
    assert (out / "design" / "keep.txt").read_text() == "previous result"
    assert sorted(p.name for p in out.iterdir()) == ["design"]


def test_registered_on_the_dvsc_command():
    """The lead registers these commands on ``dvsc`` (src/dvsc/commands/__init__.py)."""
    from dvsc.cli import app

    r = CliRunner().invoke(app, ["check", str(EXAMPLES / "double_integrator.toml")])
    assert r.exit_code == 0, r.output
    assert "double_integrator.toml: OK (double-integrator)" in r.output
    r = CliRunner().invoke(app, ["sweep", "--help"])
    assert r.exit_code == 0 and "alpha x rho" in r.output
