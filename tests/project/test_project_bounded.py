"""Bounded inputs (issue 16.3): each oversized or hostile design file is refused within 1 s, with the file named.

The refusals run in a child process (``dvsc check`` through the CLI module) with a timeout, so a
regression that reads ``/dev/zero`` without bound or blocks on a FIFO fails here instead of hanging
the suite; the 1 s budget is the child's own CPU time from start to verdict, measured inside it
(CPU, not wall time: the machine is shared, as for the start-up budget of issue 15.4).
"""

from __future__ import annotations

import json
import os
import subprocess
import sys
import textwrap
from pathlib import Path

import pytest

from dvsc.project.schema import LIMITS

#: The child's budget for refusing one input (issue 16.3: "each oversized input refused within 1 s").
REFUSE_WITHIN_S = 1.0

BASE = textwrap.dedent("""
    [plant]
    kind = "tf"
    num = [1]
    den = [1, 0, 0]
    ts = 1e-3

    [target]
    method = "kalman"
    Q = 1.0

    [dvsc]
    alpha = -0.5
    dt = 1e-3
    phi = 1e-3

    [hyperplane]
    method = "qltr"
    rho = [1e2]
""")

_CHILD = """
import json, sys, time
from dvsc.errors import DesignFileError
from dvsc.project.api import check_file
res = {}
for path in sys.argv[1:]:
    t0 = time.process_time()
    try:
        check_file(path)
        out = {"ok": True}
    except DesignFileError as exc:
        out = {"ok": False, "problems": exc.problems}
    out["seconds"] = time.process_time() - t0
    res[path] = out
print(json.dumps(res))
"""


def _modes_text() -> str:
    modes = "".join(f"[[plant.modes]]\ngain = 1.0\nfrequency_hz = {100 * (k + 1)}\ndamping = 0.01\n" for k in range(63))
    return BASE.replace('kind = "tf"\nnum = [1]\nden = [1, 0, 0]', 'kind = "modes"') + (
        "[[plant.modes]]\ngain = 1.0\nfrequency_hz = 0\n" + modes
        + '[[scenarios]]\nname = "long"\nkind = "step"\namplitude = 1\nduration = 1999.0\n')


def _cases() -> dict[str, str]:
    axis = ", ".join("1.0" for _ in range(100))
    scen = "".join(f'[[scenarios]]\nname = "s{k}"\nkind = "step"\namplitude = 1\nduration = 1999.0\n' for k in range(2))
    return {
        "size": BASE + "# " + "x" * LIMITS["file_bytes"] + "\n",
        "range": BASE + "[sweep]\nalpha = {start=-0.9, stop=-0.1, num=1000000000}\nrho = [1.0]\n",
        "grid": BASE + "[sweep]\nalpha = {start=-0.9, stop=-0.1, num=400}\nrho = {start=1, stop=1e8, num=400}\n",
        "members": BASE + f'[family]\n[family.grid]\n"plant.num[0]" = [{axis}]\n"plant.den[0]" = [{axis}]\n'
                          f'"plant.input_delay" = [{", ".join("1.0" for _ in range(20))}]\n',
        "rho": BASE.replace("rho = [1e2]", "rho = [" + ",".join("1" for _ in range(100_000)) + "]"),
        "numbers": BASE + "x = [" + ",".join("1" for _ in range(LIMITS["file_bytes"] // 2 - 400)) + "]\n",
        "deep": BASE + "deep = " + "[" * 5000 + "]" * 5000 + "\n",
        "nested": BASE + "deep = " + "[" * 200 + "]" * 200 + "\n",
        "duration": BASE + '[[scenarios]]\nname = "long"\nkind = "step"\namplitude = 1\nduration = 1e9\n',
        "memory": _modes_text(),
        "work": BASE + scen + '[family]\n[family.grid]\n"plant.num[0]" = ['
                + ", ".join(str(1 + k / 1000) for k in range(400)) + "]\n",
    }


@pytest.fixture(scope="module")
def refusals(tmp_path_factory):
    """``name -> (path, problems)`` for every hostile input, all checked by one child process."""
    d = tmp_path_factory.mktemp("bounded")
    paths = {name: d / f"{name}.toml" for name in _cases()}
    for name, text in _cases().items():
        paths[name].write_text(text)
    paths["fifo"] = d / "pipe.toml"
    os.mkfifo(paths["fifo"])
    paths["device"] = Path("/dev/zero")
    paths["directory"] = d
    (d / "utf16.toml").write_bytes(b"\xff\xfe[plant]")
    (d / "syntax.toml").write_bytes(b"[plant\n")
    paths["utf16"], paths["syntax"] = d / "utf16.toml", d / "syntax.toml"
    proc = subprocess.run([sys.executable, "-c", _CHILD, *map(str, paths.values())], capture_output=True, text=True,
                          timeout=120)
    assert proc.returncode == 0, proc.stderr[-2000:]
    res = json.loads(proc.stdout.strip().splitlines()[-1])
    out = {}
    for name, path in paths.items():
        r = res[str(path)]
        assert r["ok"] is False, (name, r)
        assert r["seconds"] < REFUSE_WITHIN_S, (name, r)
        for p in r["problems"]:
            assert p.startswith(f"{path}: "), p
        out[name] = (path, r["problems"])
    return out


def test_device_is_refused_without_reading(refusals):
    _, (msg,) = refusals["device"]
    assert msg == "/dev/zero: is a device; a design file must be a regular file (it was not read)"


def test_fifo_is_refused_without_blocking(refusals):
    _, (msg,) = refusals["fifo"]
    assert "is a named pipe (FIFO); a design file must be a regular file" in msg


def test_directory_is_refused(refusals):
    _, (msg,) = refusals["directory"]
    assert "is a directory" in msg


def test_file_over_the_size_cap(refusals):
    _, (msg,) = refusals["size"]
    assert f"a design file may have at most {LIMITS['file_bytes']} bytes (it was not read)" in msg


def test_file_of_numbers_at_the_size_cap_is_parsed_and_refused_in_time(refusals):
    p, (msg,) = refusals["numbers"]  # the slowest input below the cap: the 1 s budget holds for it too
    assert p.stat().st_size <= LIMITS["file_bytes"] and msg.startswith(f"{p}: hyperplane.x: unknown key")


def test_huge_sweep_range_is_refused_before_it_is_built(refusals):
    _, (msg,) = refusals["range"]
    assert msg.endswith("sweep.alpha.num = 1000000000: expected the number of values, an integer from 1 to 400")


def test_sweep_grid_product(refusals):
    _, (msg,) = refusals["grid"]
    assert msg.endswith("sweep: 400 alpha x 400 rho = 160000 designs; at most 400")


def test_200k_family_members(refusals):
    _, (msg,) = refusals["members"]
    assert "makes 200000 grid combinations = 200000 members; at most 400" in msg


def test_1e5_rho_values(refusals):
    _, (msg,) = refusals["rho"]
    assert "hyperplane.rho = [1, 1, 1, 1, ...] (100000 entries): expected" in msg
    assert f"at most {LIMITS['rho']} entries (got 100000)" in msg


def test_deep_nesting_names_the_file(refusals):
    p, (msg,) = refusals["deep"]
    assert msg == f"{p}: is nested too deeply (more than {LIMITS['depth']} levels of tables and arrays)"
    _, (msg,) = refusals["nested"]  # deep, but within Python's parser: caught by the depth walk
    assert "nested too deeply" in msg


def test_long_simulation_and_its_memory(refusals):
    _, (msg,) = refusals["duration"]
    assert "scenarios[0].duration = 1000000000.0: expected at most 2e+06 samples" in msg
    _, (msg,) = refusals["memory"]  # 128 states x 2e6 steps: the estimate is in the message
    assert "scenarios[0].duration = 1999.0: the run would record about" in msg and "MB" in msg


def test_total_simulation_work(refusals):
    _, (msg,) = refusals["work"]
    assert "family: 400 members x s0, s1 = 1.6e+09 simulation steps; at most 1e+09" in msg


def test_unreadable_text(refusals):
    assert "not UTF-8 text" in refusals["utf16"][1][0]
    assert "not valid TOML" in refusals["syntax"][1][0]


def test_byte_order_mark_is_accepted(tmp_path):
    from dvsc.project import check_file

    p = tmp_path / "bom.toml"
    p.write_bytes(b"\xef\xbb\xbf" + BASE.encode())
    assert check_file(p).plant.n == 2


def test_cli_exit_status_and_one_line(tmp_path):
    """Through the real entry point: exit 2, the problem on stderr, no traceback."""
    fifo = tmp_path / "pipe.toml"
    os.mkfifo(fifo)
    code = ("import sys, typer; from dvsc.commands.project import register; app = typer.Typer(); "
            "app.callback()(lambda: None); register(app); app(['check', sys.argv[1]])")
    proc = subprocess.run([sys.executable, "-c", code, str(fifo)], capture_output=True, text=True, timeout=60)
    assert proc.returncode == 2 and "Traceback" not in proc.stderr
    assert "named pipe (FIFO)" in proc.stderr
