"""The two-actuator example through dvsc check / design / simulate / sweep, and the refusal of the one-actuator
Python API (issue 17, Done when: the example runs through the commands; export: test_dual_files_export.py;
campaign: test_dual_files_campaign.py; tune: test_dual_files_tune.py)."""

from __future__ import annotations

import json
import re
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from dvsc.errors import DesignFileError
from dvsc.project import check_file, design_file, simulate_file, sweep_file
from dvsc.project.schema_dual import DualDesignSpec

EXAMPLE = Path(__file__).resolve().parents[2] / "examples" / "dual_stage.toml"

#: ``dvsc check`` budget (issue 16.3 / 17): CPU seconds of the whole process, interpreter start included
CHECK_CPU_S = 1.0
REFUSAL = "dual_stage: a two-actuator (dual-stage) design file; {what} handles one actuator only (two actuators: " \
    "dvsc check, design, simulate, sweep, tune, campaign and export"


def _ok(r):
    assert r.exit_code == 0, r.output + repr(r.exception)
    return r


def test_example_checks_under_a_second_without_the_design_code():
    code = ("import resource, sys; from dvsc.cli import run; rc = run(['check', '-q', sys.argv[1]]); "
            "bad = [m for m in ('control', 'numba', 'matplotlib', 'cvxpy', 'scipy.signal', 'dvsc.simulate', "
            "'dvsc.pipeline.dual', 'dvsc.design.multi', 'dvsc.analysis.mimo') if m in sys.modules]; "
            "u = resource.getrusage(resource.RUSAGE_SELF); print(rc, bad, u.ru_utime + u.ru_stime)")
    out = subprocess.run([sys.executable, "-c", code, str(EXAMPLE)], capture_output=True, text=True, timeout=120,
                         env={"OPENBLAS_NUM_THREADS": "1", "PATH": ""})
    assert out.returncode == 0, out.stderr
    rc, bad, cpu = out.stdout.strip().split(" ", 1)[0], *out.stdout.strip().split(" ", 1)[1].rsplit(" ", 1)
    assert rc == "0" and bad == "[]", out.stdout
    assert float(cpu) < CHECK_CPU_S, f"dvsc check took {cpu} s CPU"


def test_example_is_the_study_plant_and_disturbances():
    from dvsc.models.dual_stage import example_dual_stage
    from dvsc.pipeline.dual_study import example_disturbances

    r = check_file(EXAMPLE)
    assert isinstance(r.spec, DualDesignSpec) and r.kind == "dual-stage"
    p = example_dual_stage()
    for k in "ABCD":
        assert np.array_equal(getattr(r.plant, k), getattr(p, k)), k
    assert (r.plant.stroke, r.plant.track_pitch, r.plant.ts) == (p.stroke, p.track_pitch, p.ts)
    assert [d.name for d in r.setup.disturbances] == [d.name for d in example_disturbances()]
    assert r.setup.disturbances[1].variance(p.ts) == example_disturbances()[1].variance(p.ts)
    assert len(r.members) == 9 and r.members[0] == "cold, PZT -5%" and "room, PZT nominal" in r.members
    assert len(r.plant.vcm.modes) == 7 and len(r.plant.pzt.modes) == 3 and 20e-6 <= r.plant.ts <= 40e-6


def test_check_cli_text_and_json(cli):
    r = _ok(cli(["check", EXAMPLE]))
    assert "OK (two actuators: vcm + pzt, 22 states at 25.0 us)" in r.output and "PZT stroke 0.12 um" in r.output
    assert "True" not in r.output and "False" not in r.output
    doc = json.loads(_ok(cli(["check", EXAMPLE, "--json"])).output)
    assert doc["kind"] == "dual-stage" and np.array(doc["plant"]["A"]).shape == (22, 22)
    assert doc["actuators"]["pzt"]["input_unit"] == "V" and len(doc["members"]) == 9


def _figures(folder):
    html = (folder / "index.html").read_text(encoding="utf-8")
    figs = re.findall(r'src="([^"]+\.png)"', html)
    assert figs and all((folder / f).is_file() for f in figs)
    return html, figs


def test_design_writes_the_comparison(session, small):
    r, out = session
    assert "dual-stage DVSC (2/2 stable)" in r.output and "dual-stage baseline (2/2 stable)" in r.output
    html, figs = _figures(out / "design")
    assert set(figs) == {"dual-pes.png", "dual-sensitivity.png", "dual-stroke.png", "dual-family.png"}
    assert "Dual-stage DVSC vs the decoupled baseline" in html and "PZT 3-sigma / stroke" in html
    doc = json.loads((out / "design" / "design.json").read_text())
    assert doc["cache"]["kind"] == "dual-stage" and doc["choice"] == doc["cache"]["choice"]
    d = doc["design"]
    assert set(d["nominal"]) == {"dual-stage DVSC", "dual-stage baseline"}
    for c, a in d["nominal"].items():
        assert a["stable"] and a["stroke_fraction"] <= 0.5  # the design's stroke constraint
        sim = d["simulations"][c]
        assert sim["max_displacement"] <= sim["stroke"]
    assert "design" in (out / "index.html").read_text()
    # the Python equivalent gives the same numbers
    run = design_file(small)
    a = run.design.nominal["dual-stage DVSC"]
    assert a.three_sigma == d["nominal"]["dual-stage DVSC"]["three_sigma"]


def test_simulate_reuses_the_design_and_honours_the_stroke(cli, session, small):
    _, out = session
    r = _ok(cli(["simulate", small, "--out", out]))
    assert "design reused from" in r.output
    doc = json.loads((out / "simulate" / "metrics.json").read_text())
    runs = doc["runs"]
    assert [x["member"] for x in runs] == ["nominal"] * 2 + ["cold, PZT -5%"] * 2 + ["cold, PZT +5%"] * 2
    for x in runs:
        assert x["max_displacement"] <= doc["stroke"] and 0 <= x["fraction_at_limit"] <= 1
    html, figs = _figures(out / "simulate")
    assert len(figs) == 3 and len(set(figs)) == 3  # one per member; "-5%" and "+5%" get distinct names
    # --design: the design.json of this file; another file's is refused before any work
    sim = simulate_file(small, design=out / "design" / "design.json")
    assert sim.source.startswith("design from") and sim.runs[0].three_sigma == runs[0]["three_sigma"]
    other = out.parent / "other.json"
    other.write_text(json.dumps({"cache": {"kind": "dual-stage", "format": 1, "file_sha256": "0" * 64, "choice": {}}}))
    r = cli(["simulate", small, "--out", out, "--design", other])
    assert r.exit_code == 2 and "--design: not a design.json written by `dvsc design`" in r.output


def test_sweep_over_crossover_and_pzt_weight(cli, session, small):
    _, out = session
    r = _ok(cli(["sweep", small, "--out", out]))
    assert "2 crossover(s) x 1 PZT weight(s)" in r.output
    rows = (out / "sweep" / "sweep.csv").read_text().splitlines()
    assert rows[0].startswith("crossover_hz,pzt_weight,pes_percent") and len(rows) == 3
    html, figs = _figures(out / "sweep")
    assert "heatmap-pes-percent.png" in figs
    doc = json.loads((out / "sweep" / "sweep.json").read_text())
    # the cached choice fixes the other values; its cell is the designed DVSC
    design = json.loads((out / "design" / "design.json").read_text())
    assert doc["sweep"]["fixed"]["pzt_noise"] == design["choice"]["dvsc"]["pzt_noise"]
    assert doc["sweep"]["table"]["pes_percent"][0][0] == design["design"]["nominal"]["dual-stage DVSC"][
        "three_sigma_percent"]


def test_arguments_a_two_actuator_file_cannot_take(small, tmp_path):
    with pytest.raises(DesignFileError, match=r"--scenario 'step': a two-actuator file has no \[\[scenarios\]\]"):
        simulate_file(small, scenarios=["step"])
    text = small.read_text()
    nosweep = tmp_path / "nosweep.toml"
    nosweep.write_text(text[:text.index("[sweep]")])
    with pytest.raises(DesignFileError, match=r"sweep: missing; expected a table \[sweep\]"):
        sweep_file(nosweep)
    zero = tmp_path / "zero.toml"
    zero.write_text(text.replace("simulate_steps = 2048", "simulate_steps = 0"))
    with pytest.raises(DesignFileError, match="pes.simulate_steps = 0: nothing to simulate"):
        simulate_file(zero)


def test_one_actuator_python_api_refuses(small):
    from dvsc.project.schema import parse_design, read_design_text
    from dvsc.tune.session import TuneSession

    def refused(what: str):
        return pytest.raises(DesignFileError, match=re.escape(REFUSAL.format(what=what)))

    with refused("parse_design (the one-actuator schema)"):
        parse_design(read_design_text(small)[1], str(small))
    with refused("TuneSession (use dvsc.tune.DualTuneSession)"):
        TuneSession(check_file(small))
    with refused("the one-actuator API (TuneSession, parameters, diagnostics)"):
        check_file(small).parameters
