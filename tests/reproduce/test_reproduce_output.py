"""Atomic outputs, JSON encoding and claims of dvsc.reproduce."""

from __future__ import annotations

import json

import control
import numpy as np
import pytest

from dvsc.reproduce import ExampleReport, FigureSpec, claim, jsonable, write_report
from dvsc.reproduce.output import atomic_directory, atomic_write_text, dump_json


def test_jsonable_complex_matrices_and_nonfinite():
    doc = jsonable({
        "M": np.array([[1.0, 2.0], [3.0, 4.0]]),
        "poles": np.array([0.5 + 0.25j, 0.5 - 0.25j]),
        "z": 1 - 2j,
        "n": np.int64(3),
        "ok": np.bool_(True),
        "inf": np.inf,
        "sys": control.ss([[0.0]], [[1.0]], [[1.0]], [[0.0]], 1e-3),
    })
    assert doc["M"] == [[1.0, 2.0], [3.0, 4.0]]
    assert doc["poles"] == [[0.5, 0.25], [0.5, -0.25]]
    assert doc["z"] == [1.0, -2.0] and doc["n"] == 3 and doc["ok"] is True and doc["inf"] == "inf"
    assert doc["sys"]["dt"] == 1e-3 and doc["sys"]["A"] == [[0.0]]
    assert json.loads(dump_json(doc)) == doc  # round-trips exactly
    x = float(np.pi) * 1e-17
    assert json.loads(dump_json(jsonable({"x": x})))["x"] == x  # full precision


def test_jsonable_rejects_unknown_objects():
    with pytest.raises(TypeError):
        jsonable(object())


def test_claim_verdict_follows_the_comparison_and_needs_a_reason():
    c = claim("x", "t", thesis="1", value=2.0, holds=False, criterion="== 1", reason_if_differs="because")
    assert c.verdict == "differs" and c.reason == "because"
    assert claim("y", "t", thesis="1", value=1.0, holds=True, criterion="== 1").verdict == "agrees"
    with pytest.raises(ValueError):
        claim("z", "t", thesis="1", value=2.0, holds=False, criterion="== 1")


def test_atomic_directory_leaves_nothing_on_error_and_keeps_old_result(tmp_path):
    target = tmp_path / "ex"
    with atomic_directory(target) as d:
        (d / "a.txt").write_text("old")
    assert (target / "a.txt").read_text() == "old"
    for exc in (RuntimeError("boom"), KeyboardInterrupt()):
        with pytest.raises(type(exc)):
            with atomic_directory(target) as d:
                (d / "a.txt").write_text("new, half written")
                raise exc
        assert (target / "a.txt").read_text() == "old"
        assert sorted(p.name for p in tmp_path.iterdir()) == ["ex"]  # no temp dirs left
    with atomic_directory(target) as d:
        (d / "b.txt").write_text("new")
    assert sorted(p.name for p in target.iterdir()) == ["b.txt"]
    assert sorted(p.name for p in tmp_path.iterdir()) == ["ex"]


def test_atomic_write_text(tmp_path):
    p = atomic_write_text(tmp_path / "f.html", "x")
    assert p.read_text() == "x" and sorted(q.name for q in tmp_path.iterdir()) == ["f.html"]


def _report(draw_fail_at: int | None, exc: BaseException = RuntimeError("figure failed")) -> ExampleReport:
    def make(i):
        def draw():
            if draw_fail_at == i:
                raise exc
            from dvsc.report.plots import new_figure

            fig, ax = new_figure()
            ax.plot([0, 1], [0, i])
            return fig

        return draw

    figs = tuple(FigureSpec(f"9.{i}", f"fig {i}", make(i)) for i in range(3))
    c = claim("k", "text", thesis="1", value=1.0, holds=True, criterion="c")
    return ExampleReport(key="example-3.1", title="T", summary="", results={"A": np.eye(2)},
                         claims=(c,), figures=figs)


@pytest.mark.parametrize("exc", [RuntimeError("figure failed"), KeyboardInterrupt()])
def test_write_report_failure_midway_leaves_no_half_written_example(tmp_path, exc):
    with pytest.raises(type(exc)):
        write_report(_report(draw_fail_at=2, exc=exc), tmp_path)
    assert list(tmp_path.iterdir()) == []  # neither the example dir nor a temp dir
    target = write_report(_report(None), tmp_path)
    before = {p.name: p.read_bytes() for p in target.iterdir()}
    assert set(before) == {"figure-9.0.png", "figure-9.1.png", "figure-9.2.png", "results.json", "report.html"}
    with pytest.raises(type(exc)):
        write_report(_report(draw_fail_at=1, exc=exc), tmp_path)
    after = {p.name: p.read_bytes() for p in target.iterdir()}
    assert after == before  # the previous complete result is untouched
    assert sorted(p.name for p in tmp_path.iterdir()) == ["example-3.1", "index.html"]
