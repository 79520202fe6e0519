"""The ``dvsc reproduce`` command: arguments, --quiet, failures."""

from __future__ import annotations

import typer
from typer.testing import CliRunner

from dvsc.commands.reproduce import register
from reproduce_helpers import run_dvsc


def _app() -> typer.Typer:
    app = typer.Typer()

    @app.callback()
    def _main() -> None:
        pass

    register(app)
    return app


def test_unknown_example_is_rejected_with_nonzero_exit(tmp_path):
    p = run_dvsc("reproduce", "example-9.9", "--out", str(tmp_path))
    assert p.returncode != 0
    assert "example-9.9" in p.stderr
    assert list(tmp_path.iterdir()) == []


def test_failure_gives_one_line_reason_and_writes_nothing(tmp_path, monkeypatch):
    import dvsc.reproduce.runner as runner

    def boom(key, *, progress=None):
        raise RuntimeError("study exploded\nsecond line")

    monkeypatch.setattr(runner, "compute", boom)
    res = CliRunner().invoke(_app(), ["reproduce", "section-2.1", "--out", str(tmp_path / "o"), "--quiet"])
    assert res.exit_code == 1
    lines = [ln for ln in res.output.splitlines() if ln.strip()]
    assert lines == ["dvsc reproduce: failed: RuntimeError: study exploded"]
    assert not (tmp_path / "o" / "section-2.1").exists()


def test_interrupt_exits_130(tmp_path, monkeypatch):
    import dvsc.reproduce.runner as runner

    def interrupted(key, *, progress=None):
        raise KeyboardInterrupt

    monkeypatch.setattr(runner, "compute", interrupted)
    res = CliRunner().invoke(_app(), ["reproduce", "section-2.1", "--out", str(tmp_path), "-q"])
    assert res.exit_code == 130 and "interrupted" in res.output
    assert list(tmp_path.iterdir()) == []


def test_quiet_prints_nothing_and_progress_is_shown_otherwise(tmp_path):
    res = CliRunner().invoke(_app(), ["reproduce", "section-2.1", "--out", str(tmp_path / "q"), "--quiet"])
    assert res.exit_code == 0, res.output
    assert res.output == ""
    res = CliRunner().invoke(_app(), ["reproduce", "section-2.1", "--out", str(tmp_path / "v")])
    assert res.exit_code == 0, res.output
    assert "section-2.1: 3 figures" in res.output and "index.html" in res.output


def test_failure_while_writing_figures_leaves_previous_result_intact(tmp_path, monkeypatch):
    out = tmp_path / "o"
    res = CliRunner().invoke(_app(), ["reproduce", "section-2.1", "--out", str(out), "-q"])
    assert res.exit_code == 0, res.output
    before = {p.name: p.read_bytes() for p in (out / "section-2.1").iterdir()}

    import dvsc.report.plots as plots

    real = plots.save_figure
    calls = []

    def flaky(fig, path, **kw):
        calls.append(path)
        if len(calls) == 2:
            raise OSError("disk full")
        return real(fig, path, **kw)

    monkeypatch.setattr(plots, "save_figure", flaky)
    res = CliRunner().invoke(_app(), ["reproduce", "section-2.1", "--out", str(out), "-q"])
    assert res.exit_code == 1 and "disk full" in res.output
    assert {p.name: p.read_bytes() for p in (out / "section-2.1").iterdir()} == before
    assert sorted(p.name for p in out.iterdir()) == ["index.html", "section-2.1"]  # no partial dirs


def test_ctrl_c_in_the_real_command_leaves_nothing_half_written(tmp_path):
    import os
    import signal
    import subprocess
    import time

    from reproduce_helpers import ROOT, dvsc_command

    out = tmp_path / "o"
    p = subprocess.Popen([*dvsc_command(), "reproduce", "example-3.1", "--out", str(out), "-q"], cwd=ROOT,
                         stderr=subprocess.PIPE, text=True, env=dict(os.environ, MPLBACKEND="Agg"))
    time.sleep(4.0)
    p.send_signal(signal.SIGINT)
    err = p.communicate(timeout=300)[1]
    names = sorted(q.name for q in out.iterdir()) if out.exists() else []
    assert not [n for n in names if n.startswith(".")], names  # no temporary directories
    if p.returncode == 130:
        assert err.strip().splitlines()[-1] == "dvsc reproduce: interrupted; nothing half-written was left behind"
        assert "example-3.1" not in names
    else:  # finished before the signal arrived: then it is complete
        assert p.returncode == 0, err
        assert len(list((out / "example-3.1").glob("figure-*.png"))) == 8
