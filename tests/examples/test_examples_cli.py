"""``dvsc reproduce`` on the command line: arguments, --quiet, failures, Ctrl-C at every step, --out checks."""

from __future__ import annotations

import shutil

import pytest
import typer
from typer.testing import CliRunner

from dvsc.commands.reproduce import INTERRUPTED, register
from examples_helpers import claims_by_id, listing, load, run_dvsc, snapshot

#: The one line ``dvsc reproduce`` ends with on Ctrl-C inside the command ...
COMMAND_LINE = INTERRUPTED.strip()
#: ... and the one line of the entry point, before the command runs (dvsc.__main__).
ENTRY_LINE = "dvsc: interrupted"


def _app() -> typer.Typer:
    app = typer.Typer()

    @app.callback()
    def _main() -> None:
        pass

    register(app)
    return app


def test_unknown_example_is_rejected_before_any_work(tmp_path):
    p = run_dvsc("reproduce", "example-9.9", "--out", str(tmp_path))
    assert p.returncode != 0 and "example-9.9" in p.stderr
    assert list(tmp_path.iterdir()) == []


@pytest.mark.parametrize("kind", ["file", "symlink-to-file", "fifo"])
def test_out_that_is_not_a_directory_is_refused_at_once(tmp_path, kind):
    """Issue 15.4 / 16.1: one line, exit 1, before any example is computed, the file untouched."""
    import os
    import time

    target = tmp_path / "data.txt"
    target.write_text("precious")
    out = {"file": target, "symlink-to-file": tmp_path / "link", "fifo": tmp_path / "fifo"}[kind]
    if kind == "symlink-to-file":
        out.symlink_to(target)
    elif kind == "fifo":
        os.mkfifo(out)
    t0 = time.perf_counter()
    p = run_dvsc("reproduce", "all", "--out", str(out))
    assert time.perf_counter() - t0 < 30  # computing everything takes longer; this is the import time only
    assert p.returncode == 1
    lines = [ln for ln in p.stderr.splitlines() if ln.strip()]
    assert len(lines) == 1 and lines[0].startswith(f"dvsc reproduce: failed: InputError: --out {out} "), lines
    assert "not a directory" in lines[0]
    assert target.read_text() == "precious"
    assert sorted(q.name for q in tmp_path.iterdir()) == sorted({"data.txt", out.name})


def test_failure_gives_one_line_reason_and_writes_nothing(tmp_path, monkeypatch):
    import dvsc.examples.run as run

    def boom(key, *, progress=None):
        raise RuntimeError("study exploded\nsecond line")

    monkeypatch.setattr(run, "compute", boom)
    res = CliRunner().invoke(_app(), ["reproduce", "section-2.1", "--out", str(tmp_path / "o"), "--quiet"])
    assert res.exit_code == 1
    assert [ln for ln in res.output.splitlines() if ln.strip()] == ["dvsc reproduce: failed: RuntimeError: study exploded"]
    assert not (tmp_path / "o" / "section-2.1").exists()


def test_quiet_prints_nothing_and_the_summary_is_readable(tmp_path):
    res = CliRunner().invoke(_app(), ["reproduce", "section-2.1", "--out", str(tmp_path / "q"), "--quiet"])
    assert res.exit_code == 0, res.output
    assert res.output == ""
    res = CliRunner().invoke(_app(), ["reproduce", "section-2.1", "--out", str(tmp_path / "v")])
    assert res.exit_code == 0, res.output
    assert "section-2.1: 3 figures, 5 claims (5 agree, 0 differ)" in res.output
    last = res.output.strip().splitlines()[-1]
    assert last.startswith(f"report: {tmp_path / 'v' / 'index.html'}") and last.endswith(" s)")  # "(3.21 s)"


def test_failure_while_writing_figures_leaves_previous_result_intact(tmp_path, monkeypatch):
    out = tmp_path / "o"
    res = CliRunner().invoke(_app(), ["reproduce", "section-2.1", "--out", str(out), "-q"])
    assert res.exit_code == 0, res.output
    before = snapshot(out)

    import dvsc.report.primitives as primitives

    real = primitives.save_figure
    calls = []

    def flaky(fig, path, **kw):
        calls.append(path)
        if len(calls) == 2:
            raise OSError("disk full")
        return real(fig, path, **kw)

    monkeypatch.setattr(primitives, "save_figure", flaky)
    res = CliRunner().invoke(_app(), ["reproduce", "section-2.1", "--out", str(out), "-q"])
    assert res.exit_code == 1 and "disk full" in res.output
    assert snapshot(out) == before  # no partial directory, the old result byte for byte


# ------------------------------------------------------------------ Ctrl-C, deterministically
@pytest.fixture(scope="module")
def previous(tmp_path_factory):
    """A complete earlier section-2.1 result that an interrupted run must leave as it was."""
    out = tmp_path_factory.mktemp("prev") / "o"
    p = run_dvsc("reproduce", "section-2.1", "--out", str(out), "-q")
    assert p.returncode == 0, p.stderr
    return out


@pytest.mark.parametrize("where,line,module", [
    ("start", ENTRY_LINE, False),                # dvsc.__main__, before anything is imported
    ("start", ENTRY_LINE, True),                 # the same through python -m dvsc
    ("imports", ENTRY_LINE, False),              # typer, rich and the command modules imported
    ("imports", ENTRY_LINE, True),
    ("reproduce.compute", COMMAND_LINE, False),  # before the example is computed
    ("reproduce.figure#2", COMMAND_LINE, False), # while the figures are written
    ("reproduce.rename", COMMAND_LINE, True),    # everything written, before the swap
    ("reproduce.index", COMMAND_LINE, False),    # new result in place, before the index
])
def test_ctrl_c_anywhere_gives_one_line_130_and_whole_outputs(tmp_path, previous, where, line, module):
    """Issue 15.2, deterministic: SIGINT at named points (dvsc._faults), not after a sleep.

    Before the swap the previous result must be untouched; after it the new
    one is complete, and since runs are byte-identical both look the same.
    """
    out = tmp_path / "o"
    shutil.copytree(previous, out)
    before = snapshot(out)
    p = run_dvsc("reproduce", "section-2.1", "--out", str(out), "-q", env={"DVSC_SIGINT_AT": where}, module=module)
    assert p.returncode == 130, p.stderr
    assert [ln for ln in p.stderr.splitlines() if ln.strip()] == [line]  # one line, no traceback
    after = snapshot(out)
    assert not [n for n in after if n.startswith(".") or "/." in n]  # no temporary directory left
    assert after == before


def test_ctrl_c_between_examples_keeps_the_finished_one(tmp_path):
    out = tmp_path / "o"
    p = run_dvsc("reproduce", "all", "--out", str(out), "-q", env={"DVSC_SIGINT_AT": "reproduce.compute#2"})
    assert p.returncode == 130 and p.stderr.strip() == COMMAND_LINE
    assert listing(out) == ["index.html", "section-2.1"]
    assert len(list((out / "section-2.1").glob("figure-*.png"))) == 3
    assert 'href="section-2.1/report.html"' in (out / "index.html").read_text()
    assert claims_by_id(load(out, "section-2.1"))


def test_ctrl_c_after_the_last_example_still_exits_130(tmp_path):
    out = tmp_path / "o"
    p = run_dvsc("reproduce", "section-2.1", "--out", str(out), "-q", env={"DVSC_SIGINT_AT": "reproduce.between"})
    assert p.returncode == 130 and p.stderr.strip() == COMMAND_LINE
    assert listing(out) == ["index.html", "section-2.1"]


def test_kill_before_the_swap_keeps_the_old_result_and_the_next_run_recovers(tmp_path, previous):
    """Issue 16.1: a SIGKILL-like exit (no cleanup) with every new file written: the old result stays whole,
    the stranded build directory is removed by the next run, whose result is complete."""
    out = tmp_path / "o"
    shutil.copytree(previous, out)
    before = snapshot(out)
    p = run_dvsc("reproduce", "section-2.1", "--out", str(out), "-q", env={"DVSC_KILL_AT": "reproduce.rename"})
    assert p.returncode == 137
    visible = {k: v for k, v in snapshot(out).items() if not (k.startswith(".") or "/." in k)}
    assert visible == before
    assert [n for n in listing(out) if n.startswith(".section-2.1.partial-")]  # stranded, as a kill leaves it
    p = run_dvsc("reproduce", "section-2.1", "--out", str(out), "-q")
    assert p.returncode == 0, p.stderr
    assert listing(out) == ["index.html", "section-2.1"] and snapshot(out) == before


def test_an_interrupt_python_drops_in_a_destructor_is_not_lost_and_not_printed(capsys):
    """A KeyboardInterrupt raised inside __del__ is 'unraisable': Python prints "Exception ignored in ..." and
    goes on. The command's guard keeps that off stderr and re-raises at the next progress step."""
    import gc

    from dvsc.commands.reproduce import _InterruptGuard, _QuietProgress

    class Bomb:
        def __del__(self):
            raise KeyboardInterrupt

    guard = _InterruptGuard()
    with guard:
        Bomb()
        gc.collect()
        assert guard.interrupted
        with pytest.raises(KeyboardInterrupt):
            with guard.wrap(_QuietProgress()).step("next"):
                pass
    assert "Exception ignored" not in capsys.readouterr().err
