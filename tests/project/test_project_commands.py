"""Every command on every example file, through the CLI, with output checks (issue 7)."""

from __future__ import annotations

import csv
import json
import math
import re

import numpy as np
import pytest
from typer.testing import CliRunner

from dvsc.project import check_file

from pathlib import Path

EXAMPLES = Path(__file__).resolve().parents[2] / "examples"
EXAMPLE_FILES = ("chapter5.toml", "resonant_actuator.toml", "double_integrator.toml")


def _ok(result):
    assert result.exit_code == 0, result.output + repr(result.exception)
    return result


@pytest.mark.parametrize("ex", EXAMPLE_FILES)
def test_check(cli_app, ex):
    r = _ok(CliRunner().invoke(cli_app, ["check", str(EXAMPLES / ex)]))
    assert ": OK (" in r.output and "discrete zeros:" in r.output
    r = _ok(CliRunner().invoke(cli_app, ["check", str(EXAMPLES / ex), "--json"]))
    doc = json.loads(r.output)
    res = check_file(EXAMPLES / ex)
    assert doc["ok"] is True
    assert doc["parameters"]["gamma"] == res.parameters.gamma
    assert np.array(doc["plant"]["A"]).shape == (res.plant.n, res.plant.n)
    z = np.array(doc["diagnostics"]["zeros"], dtype=float)
    z = z[:, 0] + 1j * z[:, 1] if z.ndim == 2 else z
    assert np.allclose(np.sort_complex(z), np.sort_complex(res.diagnostics.zeros))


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
    assert "recovery error" in r.output
    doc = json.loads((d / "design.json").read_text())
    html, figs = _figs_in_html(d)
    assert {"loops.png", "recovery.png", "sensitivity.png"} <= set(figs)
    A = np.array(doc["plant"]["A"])
    B = np.array(doc["plant"]["B"])
    C = np.array(doc["plant"]["C"])
    alpha = doc["parameters"]["alpha"]
    assert doc["designs"]
    for des in doc["designs"]:
        F = np.array(des["F"])
        G = np.array(des["G"]).reshape(1, -1)
        # inside the boundary layer the DVSC law is u = -F x with F = G (A - alpha I) / (G B) (eq. 4.2)
        F2 = G @ (A - alpha * np.eye(A.shape[0])) / (G @ B)
        assert np.allclose(F, F2, rtol=1e-6, atol=1e-12 * np.abs(F).max())
        # alpha is a closed-loop eigenvalue (scaled check: det(A - BF - alpha I) via eigenvalues)
        ev = np.array(des["closed_loop_poles"], dtype=float)
        ev = ev[:, 0] + 1j * ev[:, 1] if ev.ndim == 2 else ev
        assert np.min(np.abs(ev - alpha)) < 1e-8
        assert des["closed_loop_stable"] is True
        assert math.isfinite(des["recovery_error_db"])
        assert des["peak_sensitivity"] >= 1.0 - 1e-9
    assert len(doc["loops"]["target_db"]) == len(doc["loops"]["omega"])
    if "[family]" in (EXAMPLES / ex).read_text():
        rb = doc["robustness"]
        assert "robustness.png" in figs
        assert rb["worst_member"] in [m["name"] for m in rb["members"]]
        assert "gain_margin_db" in rb["worst"] and "peak_sensitivity_db" in rb["mean"]
        assert "Robustness over the plant family" in html


@pytest.mark.parametrize("ex", EXAMPLE_FILES)
def test_simulate(runs, ex):
    r, d = runs[(ex, "simulate")]
    _ok(r)
    doc = json.loads((d / "metrics.json").read_text())
    html, figs = _figs_in_html(d)
    spec_names = re.findall(r'^name = "([^"]+)"', (EXAMPLES / ex).read_text(), flags=re.M)
    names = [s["name"] for s in doc["scenarios"]]
    assert names == [n for n in spec_names if n in names] and len(names) == len(figs)
    text = (EXAMPLES / ex).read_text()
    for s in doc["scenarios"]:
        m = s["metrics"]
        assert m["returned_to_boundary_layer"] is True, s["name"]
        block = text.split(f'name = "{s["name"]}"')[1].split("[[scenarios]]")[0]
        if "disturbances" not in block and "sensor_noise" not in block:  # undisturbed runs settle
            assert m["final_error"] < 0.02 * m["peak_error"], s["name"]
            assert 0 < m["settling_time"] < 0.9 * float(re.search(r"duration = ([0-9.e-]+)", block).group(1))


def test_chapter5_scenarios_match_section_5_4(runs):
    doc = json.loads((runs[("chapter5.toml", "simulate")][1] / "metrics.json").read_text())
    m = {s["name"]: s["metrics"] for s in doc["scenarios"]}
    step = m["one-track step"]
    assert 1e-3 < step["settling_time"] < 6e-3  # "settling time of approximately 4.5 ms" (Section 5.3)
    assert step["fraction_outside"] == 0.0  # stays inside the boundary layer
    ic = m["25-track initial condition"]
    assert ic["left_boundary_layer"] and ic["returned_to_boundary_layer"]  # Section 5.4, Figure 5.10


@pytest.mark.parametrize("ex", EXAMPLE_FILES)
def test_sweep(runs, ex):
    r, d = runs[(ex, "sweep")]
    _ok(r)
    doc = json.loads((d / "sweep.json").read_text())
    html, figs = _figs_in_html(d)
    assert len(figs) == 6 and all(f.startswith("heatmap-") for f in figs)
    rows = list(csv.DictReader((d / "sweep.csv").read_text().splitlines()))
    na, nr = len(doc["alpha"]), len(doc["rho"])
    assert len(rows) == na * nr
    t = doc["table"]["recovery_error_db"]
    assert len(t) == na and all(len(row) == nr for row in t)
    # every grid point has a design or a reason
    failed = {(f["alpha"], f["rho"]) for f in doc["failures"]}
    for i, a in enumerate(doc["alpha"]):
        for j, rho in enumerate(doc["rho"]):
            assert t[i][j] is not None or (a, rho) in failed
            if t[i][j] is not None:
                assert float(rows[i * nr + j]["recovery_error_db"]) == t[i][j]
    assert sum(v is not None for row in t for v in row) >= na * nr // 2


def test_outputs_are_atomic(cli_app, tmp_path):
    """A failing run leaves an existing output directory untouched and no partial one behind."""
    bad = tmp_path / "bad.toml"
    bad.write_text((EXAMPLES / "double_integrator.toml").read_text().replace("alpha = -0.5", "alpha = 0.5"))
    out = tmp_path / "out"
    out.mkdir()
    (out / "keep.txt").write_text("previous result")
    r = CliRunner().invoke(cli_app, ["design", str(bad), "--out", str(out)])
    assert r.exit_code == 2 and "epsilon" in r.output
    assert (out / "keep.txt").read_text() == "previous result"
    assert [p.name for p in tmp_path.iterdir() if p.name.startswith(".")] == []


def test_registered_on_the_dvsc_command():
    """The lead registers these commands on ``dvsc`` (src/dvsc/commands/__init__.py)."""
    from dvsc.cli import app

    r = CliRunner().invoke(app, ["check", str(EXAMPLES / "double_integrator.toml")])
    assert r.exit_code == 0, r.output
    assert "double_integrator.toml: OK (double-integrator)" in r.output
    r = CliRunner().invoke(app, ["sweep", "--help"])
    assert r.exit_code == 0 and "alpha x rho" in r.output
