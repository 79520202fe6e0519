"""Crash safety of ``dvsc._fs.replace_dir`` / ``write_text_atomic`` (issue 16 "Done when").

The writer is killed (``DVSC_KILL_AT=<checkpoint>#k``: ``os._exit(137)`` there,
like SIGKILL) or fails (``os.rename`` / ``os.replace`` / the exchange /
``shutil.rmtree`` raising ``OSError`` at their k-th call) at every
filesystem step of a replacement. After each, the result is checked to be
the complete old result or the complete new one (never missing, never
mixed), and after the next run's recovery no stranded entry remains.
Both the ``renameat2(RENAME_EXCHANGE)`` path and the generation-pointer
fallback are driven.
"""

from __future__ import annotations

import os
import shutil
import subprocess
import sys
from pathlib import Path

import pytest

from dvsc import _fs
from dvsc.errors import InputError

FILES = ("a.txt", "sub/b.txt")

WRITER = r"""
import sys
from pathlib import Path
from dvsc import _fs
if sys.argv[3] == "fallback":
    _fs.replace._exchange = lambda a, b: False
def build(tmp):
    (tmp / "sub").mkdir()
    (tmp / "a.txt").write_text(sys.argv[2])
    (tmp / "sub" / "b.txt").write_text(sys.argv[2])
_fs.replace_dir(Path(sys.argv[1]), "result", build)
_fs.write_text_atomic(Path(sys.argv[1]) / "index.html", sys.argv[2])
"""


def _write(tmp: Path, root: Path, text: str, path: str = "exchange", kill: str | None = None) -> int:
    env = {k: v for k, v in os.environ.items() if not k.startswith("DVSC_")}
    if kill:
        env["DVSC_KILL_AT"] = kill
    script = tmp / "writer.py"
    script.write_text(WRITER)
    return subprocess.run([sys.executable, str(script), str(root), text, path], env=env, timeout=60).returncode


def _build(text: str):
    def build(tmp: Path) -> None:
        (tmp / "sub").mkdir()
        for f in FILES:
            (tmp / f).write_text(text)
    return build


def _state(root: Path) -> str:
    """'old' or 'new' (asserting the result is whole and unmixed)."""
    res = root / "result"
    assert res.is_dir(), f"result missing: {sorted(os.listdir(root))}"
    texts = {(res / f).read_text() for f in FILES}
    assert len(texts) == 1, f"mixed result {texts}"
    assert sorted(str(p.relative_to(res)) for p in res.rglob("*") if p.is_file()) == sorted(FILES)
    return texts.pop()


def _strays(root: Path) -> list[str]:
    """dvsc's entries beside the result, except the generation the result points to (fallback path)."""
    current = os.readlink(root / "result") if os.path.islink(root / "result") else None
    return sorted(e for e in os.listdir(root) if (e.startswith(".result.") and e != current)
                  or e.startswith(".index.html."))


def _fresh(root: Path) -> None:
    if root.exists():
        shutil.rmtree(root)
    root.mkdir()
    _fs.replace_dir(root, "result", _build("old"))
    _fs.write_text_atomic(root / "index.html", "old")


#: Steps a replacement of an existing result reaches on each path (recover runs again after the fallback swap).
STEPS = {
    "exchange": ["fs.lock", "fs.recover", "fs.stage", "fs.built", "fs.exchange", "fs.exchanged", "fs.cleaned",
                 "fs.write", "fs.replace"],
    "fallback": ["fs.lock", "fs.recover#1", "fs.stage", "fs.built", "fs.gen-rename", "fs.gen-link",
                 "fs.gen-switch", "fs.recover#2", "fs.write", "fs.replace"],
}


@pytest.mark.parametrize("path", sorted(STEPS))
def test_kill_at_every_step_leaves_old_or_new(tmp_path, path):
    root = tmp_path / "out"
    seen = []
    for step in STEPS[path]:
        _fresh(root)
        rc = _write(tmp_path, root, "new", path, kill=step)
        assert rc == 137, f"{step}: the writer did not reach the checkpoint (rc {rc})"
        state = _state(root)  # a reader right after the kill
        index = (root / "index.html").read_text()
        assert index in ("old", "new")
        seen.append(state)
        assert _write(tmp_path, root, "next", path) == 0  # the next run recovers and replaces
        assert _state(root) == "next" and _strays(root) == [], step
    # the kill points straddle the swap: both outcomes occur
    assert seen[0] == "old" and seen[-1] == "new"


def test_kill_before_the_first_result_leaves_none_or_new(tmp_path):
    for step in ("fs.stage", "fs.built", "fs.first"):
        root = tmp_path / step
        root.mkdir()
        assert _write(tmp_path, root, "new", kill=step) == 137
        assert not (root / "result").exists() or _state(root) == "new"
        _fs.recover(root, "result")
        assert _strays(root) == []


class _Failing:
    """Wrap a function so that its k-th call raises OSError (EIO)."""

    def __init__(self, fn, k):
        self.fn, self.k, self.calls = fn, k, 0

    def __call__(self, *a, **kw):
        self.calls += 1
        if self.calls == self.k:
            raise OSError(5, "injected failure")
        return self.fn(*a, **kw)


@pytest.mark.parametrize("path", ["exchange", "fallback"])
@pytest.mark.parametrize("target", ["os.rename", "os.replace", "_exchange", "shutil.rmtree", "os.symlink"])
def test_failing_filesystem_call_leaves_old_or_new(tmp_path, monkeypatch, target, path):
    root = tmp_path / "out"
    for k in range(1, 8):
        _fresh(root)
        mod, name = (os, target[3:]) if target.startswith("os.") else (shutil, "rmtree") if target == "shutil.rmtree" \
            else (_fs.replace, "_exchange")
        real = getattr(mod, name)
        wrapped = _Failing(real, k)
        with monkeypatch.context() as m:
            if path == "fallback":
                m.setattr(_fs.replace, "_exchange", lambda a, b: False)
            if not (path == "fallback" and target == "_exchange"):
                m.setattr(mod, name, wrapped)
            try:
                _fs.replace_dir(root, "result", _build("new"))
                _fs.write_text_atomic(root / "index.html", "new")
                failed = False
            except OSError as exc:
                assert "injected" in str(exc)
                failed = True
        assert _state(root) in ("old", "new")
        assert (root / "index.html").read_text() in ("old", "new")
        _fs.replace_dir(root, "result", _build("next"))
        assert _state(root) == "next" and _strays(root) == []
        if not failed:
            break


@pytest.mark.parametrize("exc", [RuntimeError("build failed"), KeyboardInterrupt()])
def test_failing_build_changes_nothing(tmp_path, exc):
    root = tmp_path / "out"
    _fresh(root)

    def build(tmp: Path) -> None:
        (tmp / "a.txt").write_text("half")
        raise exc

    with pytest.raises(type(exc)):
        _fs.replace_dir(root, "result", build)
    assert _state(root) == "old" and _strays(root) == []


def test_generation_pointer_migrates_and_switches(tmp_path, monkeypatch):
    root = tmp_path / "out"
    _fresh(root)  # a real directory from the exchange path
    monkeypatch.setattr(_fs.replace, "_exchange", lambda a, b: False)
    _fs.replace_dir(root, "result", _build("new"))
    assert (root / "result").is_symlink() and _state(root) == "new"
    _fs.replace_dir(root, "result", _build("next"))
    gens = [e for e in os.listdir(root) if e.startswith(".result.gen-")]
    assert _state(root) == "next" and gens == [os.readlink(root / "result")]


def test_recover_restores_a_stranded_previous_result(tmp_path):
    """The failure of the old two-rename swap: result missing, previous one in .result.old-*."""
    root = tmp_path / "out"
    _fresh(root)
    os.rename(root / "result", root / ".result.old-x1")
    (root / ".result.partial-x2").mkdir()
    _fs.recover(root, "result")
    assert _state(root) == "old" and _strays(root) == []


def test_recover_touches_nothing_else(tmp_path):
    root = tmp_path / "out"
    _fresh(root)
    keep = [".result", ".resultx.old-1", "result.old-1", ".other.partial-1", "notes.txt"]
    for k in keep:
        (root / k).mkdir() if "." not in k[1:] or k.startswith(".") else (root / k).write_text("user")
    _fs.replace_dir(root, "result", _build("new"))
    assert all(os.path.lexists(root / k) for k in keep)


def test_bad_names_and_targets_are_refused(tmp_path):
    for bad in ("", ".", "..", ".hidden", "a/b", 3):
        with pytest.raises(InputError, match="name must be"):
            _fs.replace_dir(tmp_path, bad, _build("x"))
    (tmp_path / "result").write_text("user file")
    with pytest.raises(InputError, match="not a directory"):
        _fs.replace_dir(tmp_path, "result", _build("x"))
    assert (tmp_path / "result").read_text() == "user file"
    os.mkfifo(tmp_path / "index.html")
    with pytest.raises(InputError, match="FIFO"):
        _fs.write_text_atomic(tmp_path / "index.html", "x")
