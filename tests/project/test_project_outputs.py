"""Output paths, names, early validation and design reuse of design / simulate / sweep (issues 15.4, 16.1-16.2)."""

from __future__ import annotations

import json
import os
import textwrap
import time

import numpy as np
import pytest
from typer.testing import CliRunner

from dvsc import _fs

SMALL = textwrap.dedent("""
    [plant]
    kind = "tf"
    num = [1]
    den = [1, 0, 0]
    ts = 1e-3
    output_unit = "m"
    input_unit = "N"

    [target]
    method = "kalman"
    Q = 1e4

    [dvsc]
    alpha = -0.5
    dt = 1e-3
    phi = 1e-3

    [hyperplane]
    method = "qltr"
    rho = [1e4]

    [frequency]
    points = 60

    [[scenarios]]
    name = "Unit Step"
    kind = "step"
    amplitude = 1
    duration = 0.05

    [[scenarios]]
    name = "unit-step"
    kind = "step"
    amplitude = 0.5
    duration = 0.05

    [[scenarios]]
    name = "UNIT  step!!"
    kind = "step"
    amplitude = 0.25
    duration = 0.05

    [[scenarios]]
    name = "Sprungantwort über 2 ms"
    kind = "step"
    amplitude = 1
    duration = 0.05

    [sweep]
    alpha = [-0.7, -0.5]
    rho = [1e2, 1e4]
""")

COMMANDS = ("design", "simulate", "sweep")


@pytest.fixture(scope="module")
def small(tmp_path_factory):
    p = tmp_path_factory.mktemp("small") / "small.toml"
    p.write_text(SMALL)
    return p


def _invoke(app, *args):
    return CliRunner().invoke(app, [str(a) for a in args])


@pytest.mark.parametrize("cmd", COMMANDS)
def test_out_that_is_not_a_directory_is_refused_before_any_work(cli_app, small, tmp_path, cmd):
    """A file, a symlink to a file, a dangling symlink, a FIFO (and as root a device): one line, exit 2, untouched."""
    targets = _fs.make_non_directories(tmp_path)
    for kind, path in targets.items():
        before = os.lstat(path)
        t0 = time.perf_counter()
        r = _invoke(cli_app, cmd, small, "--out", path)
        assert r.exit_code == 2, (kind, r.output)
        lines = r.output.strip().splitlines()
        assert len(lines) == 1 and lines[0].startswith("error: ") and "--out" in lines[0], (kind, r.output)
        assert "designing" not in r.output and time.perf_counter() - t0 < 5.0  # refused before any work
        after = os.lstat(path)
        assert (after.st_mode, after.st_ino, after.st_size, after.st_mtime_ns) == \
            (before.st_mode, before.st_ino, before.st_size, before.st_mtime_ns), kind
    if os.geteuid() != 0:
        pytest.skip("a device node needs root (the file, symlink, dangling symlink and FIFO cases ran)")
    assert "device" in targets


@pytest.fixture(scope="module")
def session(cli_app, small, tmp_path_factory):
    """design, then simulate and sweep with the same --out (the design is reused from OUT/.cache)."""
    out = tmp_path_factory.mktemp("session")
    res = {cmd: _invoke(cli_app, cmd, small, "--out", out) for cmd in COMMANDS}
    return out, res


def test_results_and_index(session):
    out, res = session
    for cmd in COMMANDS:
        assert res[cmd].exit_code == 0, res[cmd].output
        assert (out / cmd / "index.html").is_file()
    index = (out / "index.html").read_text()
    assert all(f'href="{cmd}/index.html"' in index for cmd in COMMANDS)
    assert not [p.name for p in out.iterdir() if ".partial" in p.name or ".old" in p.name]


def test_scenario_name_collisions_are_suffixed_and_reported(session):
    out, res = session
    pngs = sorted(p.name for p in (out / "simulate").glob("*.png"))
    assert pngs == ["sprungantwort-über-2-ms.png", "unit-step-2.png", "unit-step-3.png", "unit-step.png"]
    doc = json.loads((out / "simulate" / "metrics.json").read_text())
    assert len(doc["collisions"]) == 2 and "both give 'unit-step.png'" in doc["collisions"][0]
    assert "both give 'unit-step.png'" in res["simulate"].output
    html = (out / "simulate" / "index.html").read_text()
    assert 'src="unit-step-3.png"' in html and "Figure names:" in html


def test_simulate_and_sweep_reuse_the_design(session, small, tmp_path):
    from dvsc.project import simulate_file

    out, res = session
    assert "design reused from" in res["simulate"].output and "designing" not in res["simulate"].output
    assert "design reused from" in res["sweep"].output  # the target filter
    fresh = simulate_file(small)  # designed from scratch
    doc = json.loads((out / "simulate" / "metrics.json").read_text())
    assert doc["G"] == fresh.G.tolist()
    for a, b in zip(doc["scenarios"], fresh.runs):
        assert a["metrics"]["peak_error"] == b.metrics["peak_error"]  # bit for bit: JSON keeps repr precision
    # --design: the design.json of `dvsc design`, for this file only
    again = simulate_file(small, design=out / "design" / "design.json", scenarios=["unit-step"])
    assert again.design_source.startswith("design from") and np.array_equal(again.G, fresh.G)
    other = tmp_path / "other.toml"
    other.write_text(SMALL.replace("rho = [1e4]", "rho = [1e5]"))
    from dvsc.errors import DesignFileError

    with pytest.raises(DesignFileError, match="computed for a different file"):
        simulate_file(other, design=out / "design" / "design.json")


def test_a_changed_file_is_designed_again(cli_app, small, tmp_path):
    out = tmp_path / "out"
    assert _invoke(cli_app, "design", small, "--out", out).exit_code == 0
    edited = tmp_path / "small.toml"
    edited.write_text(SMALL.replace("Q = 1e4", "Q = 1e5"))
    r = _invoke(cli_app, "simulate", edited, "--out", out, "-s", "unit-step")
    assert r.exit_code == 0 and "designing the target filter" in r.output and "reused" not in r.output


def test_unknown_scenario_is_refused_before_any_design(cli_app, small, tmp_path):
    t0 = time.perf_counter()
    r = _invoke(cli_app, "simulate", small, "--out", tmp_path / "o", "-s", "unit stp", "-s", "nope")
    assert r.exit_code == 2 and "designing" not in r.output, r.output
    assert "--scenario 'unit stp': not a scenario of the file (did you mean 'unit-step'?)" in r.output
    assert "--scenario 'nope'" in r.output and time.perf_counter() - t0 < 5.0
    assert not (tmp_path / "o").exists()


def test_nothing_to_simulate(cli_app, small, tmp_path):
    p = tmp_path / "none.toml"
    p.write_text(SMALL.split("[[scenarios]]")[0])
    r = _invoke(cli_app, "simulate", p, "--out", tmp_path / "o")
    assert r.exit_code == 2, r.output
    assert "scenarios: missing; nothing to simulate: the file has no [[scenarios]]" in r.output
    r = _invoke(cli_app, "sweep", tmp_path / "none.toml", "--out", tmp_path / "o")
    assert r.exit_code == 2 and "sweep: missing; expected a table [sweep]" in r.output


def test_check_reports_what_it_does_not_do(cli_app, small):
    r = _invoke(cli_app, "check", small)
    assert r.exit_code == 0 and "designed by `dvsc design`, not by check" in r.output


@pytest.mark.parametrize("how", ["DVSC_KILL_AT", "DVSC_SIGINT_AT"])
def test_killed_or_interrupted_design_keeps_the_previous_result(small, tmp_path, how):
    """A kill (or Ctrl-C) while the figures are written leaves the previous OUT/design whole (issue 16.1)."""
    import subprocess
    import sys

    out = tmp_path / "out"
    (out / "design").mkdir(parents=True)
    (out / "design" / "design.json").write_text('{"previous": true}')
    env = dict(os.environ, **{how: "project.figure#2"})
    proc = subprocess.run([sys.executable, "-m", "dvsc", "design", str(small), "--out", str(out), "-q"],
                          capture_output=True, text=True, env=env, timeout=300)
    assert proc.returncode == (137 if how == "DVSC_KILL_AT" else 130), proc.stderr[-2000:]
    assert "Traceback" not in proc.stderr
    assert json.loads((out / "design" / "design.json").read_text()) == {"previous": True}
    proc = subprocess.run([sys.executable, "-m", "dvsc", "design", str(small), "--out", str(out), "-q"],
                          capture_output=True, text=True, timeout=300)
    assert proc.returncode == 0, proc.stderr[-2000:]
    assert "designs" in json.loads((out / "design" / "design.json").read_text())
    assert not [p.name for p in out.iterdir() if ".partial" in p.name or ".old" in p.name]


def test_results_plot_on_pyplot_figures(small):
    """``.plot()`` of every result draws on a pyplot-managed figure and returns it (issue 15.3)."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from dvsc.project import design_file, simulate_file, sweep_file

    run = design_file(small)
    for kind in ("loops", "recovery", "sensitivity"):
        fig = run.plot(figure=kind)
        assert fig is plt.gcf() and fig.axes[0].get_legend() is not None
    sim = simulate_file(small, scenarios=["unit-step"], method="reference")
    fig = sim.plot()
    assert fig is plt.gcf() and len(fig.axes) == 3 and fig.axes[1].get_ylabel() == "Control u (N)"
    sw = sweep_file(small)
    fig = sw.plot(field="gain_margin_db")
    assert fig is plt.gcf() and fig.axes[0].get_title() == "Gain margin (dB)"
    assert all(t.get_text() for t in fig.axes[0].texts) and len(fig.axes[0].texts) == 4
    plt.close("all")
