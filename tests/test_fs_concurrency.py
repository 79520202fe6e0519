"""Two writers on one output directory serialize on its lock file, or fail cleanly (issue 16.1).

Two processes replace the same result with slow builds: both succeed, one
after the other (the second sees the first's result when it recovers), the
result is whole and nothing is stranded (the old two-rename swap failed
here with ``OSError: [Errno 39] Directory not empty``). With ``wait=False`` a
second run fails with one line naming the holder's pid.
"""

from __future__ import annotations

import os
import subprocess
import sys
import time
from pathlib import Path

import pytest

from dvsc import _fs
from dvsc.errors import InputError

WRITER = r"""
import sys, time
from pathlib import Path
from dvsc import _fs
def build(tmp):
    for i in range(3):
        (tmp / f"f{i}.txt").write_text(sys.argv[2])
        time.sleep(0.15)
_fs.replace_dir(Path(sys.argv[1]), "result", build)
print("done", sys.argv[2])
"""

HOLDER = r"""
import sys, time
from pathlib import Path
from dvsc import _fs
with _fs.lock(Path(sys.argv[1])):
    Path(sys.argv[2]).write_text("locked")
    time.sleep(30)
"""


def _env():
    return {k: v for k, v in os.environ.items() if not k.startswith("DVSC_")}


def test_two_concurrent_writers_serialize(tmp_path):
    out = tmp_path / "out"
    script = tmp_path / "w.py"
    script.write_text(WRITER)
    procs = [subprocess.Popen([sys.executable, str(script), str(out), tag], env=_env(), stdout=subprocess.PIPE,
                              stderr=subprocess.PIPE, text=True) for tag in ("one", "two")]
    outs = [p.communicate(timeout=60) for p in procs]
    assert [p.returncode for p in procs] == [0, 0], outs
    texts = {(out / "result" / f"f{i}.txt").read_text() for i in range(3)}
    assert len(texts) == 1 and texts <= {"one", "two"}
    assert sorted(os.listdir(out)) == [_fs.LOCK_NAME, "result"]


def test_second_writer_without_wait_fails_cleanly(tmp_path):
    out = tmp_path / "out"
    _fs.replace_dir(out, "result", lambda t: (t / "x.txt").write_text("old"))
    ready = tmp_path / "ready"
    script = tmp_path / "hold.py"
    script.write_text(HOLDER)
    holder = subprocess.Popen([sys.executable, str(script), str(out), str(ready)], env=_env())
    try:
        deadline = time.monotonic() + 30
        while not ready.exists():
            assert holder.poll() is None and time.monotonic() < deadline
            time.sleep(0.02)
        with pytest.raises(InputError) as e:
            _fs.replace_dir(out, "result", lambda t: pytest.fail("built while locked"), wait=False)
        assert f"pid {holder.pid}" in str(e.value) and "\n" not in str(e.value)
    finally:
        holder.kill()
        holder.wait()
    assert (out / "result" / "x.txt").read_text() == "old"
    assert sorted(os.listdir(out)) == [_fs.LOCK_NAME, "result"]
    _fs.replace_dir(out, "result", lambda t: (t / "x.txt").write_text("new"), wait=False)  # the kill freed it
    assert (out / "result" / "x.txt").read_text() == "new"


def test_lock_is_reentrant_and_released(tmp_path):
    with _fs.lock(tmp_path):
        _fs.replace_dir(tmp_path, "a", lambda t: (t / "f").write_text("1"))  # takes the same lock again
        _fs.write_text_atomic(tmp_path / "index.html", "i")
    with _fs.lock(tmp_path, wait=False):
        pass
    assert Path(tmp_path / "a" / "f").read_text() == "1"
