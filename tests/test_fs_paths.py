"""``--out`` handling (issue 16.1): non-directories refused before any work, nothing outside renamed.

``dvsc._fs.make_non_directories`` builds the cases (a regular file, a
symlink to it, a dangling symlink, a FIFO and, as root, a character
device); the per-command CLI tests of H5/H6 use the same helper.
"""

from __future__ import annotations

import os
import stat

import pytest

from dvsc import _fs
from dvsc.errors import InputError


def _snapshot(p):
    st = os.lstat(p)
    return (st.st_ino, st.st_mode, os.readlink(p) if stat.S_ISLNK(st.st_mode) else None,
            p.read_text() if stat.S_ISREG(st.st_mode) else None)


@pytest.mark.parametrize("kind", ["file", "symlink", "dangling", "fifo", "device"])
def test_non_directory_is_refused_in_one_line_and_untouched(tmp_path, kind):
    made = _fs.make_non_directories(tmp_path)
    if kind not in made:
        pytest.skip("a device node needs root")
    p = made[kind]
    before = _snapshot(p)
    with pytest.raises(InputError) as e:
        _fs.check_out_dir(p)
    msg = str(e.value)
    assert "\n" not in msg and str(p) in msg and "directory" in msg
    with pytest.raises(InputError):  # the writers refuse it too, before building anything
        _fs.replace_dir(p, "result", lambda tmp: pytest.fail("build ran"))
    with pytest.raises(InputError):
        with _fs.lock(p):
            pytest.fail("locked a non-directory")
    assert _snapshot(p) == before
    assert sorted(os.listdir(tmp_path)) == sorted(q.name for q in made.values())


def test_messages_name_the_kind(tmp_path):
    made = _fs.make_non_directories(tmp_path)
    expect = {"file": "regular file", "symlink": "symlink to a regular file", "dangling": "dangling symlink",
              "fifo": "FIFO", "device": "character device"}
    for kind, p in made.items():
        with pytest.raises(InputError, match=expect[kind]):
            _fs.check_out_dir(p, what="--out")


def test_below_a_file_is_refused(tmp_path):
    f = tmp_path / "f.txt"
    f.write_text("data")
    with pytest.raises(InputError, match="is not a directory"):
        _fs.check_out_dir(f / "sub" / "dir")
    assert f.read_text() == "data"


def test_directories_and_links_to_them_are_accepted(tmp_path):
    (tmp_path / "d").mkdir()
    os.symlink(tmp_path / "d", tmp_path / "link")
    assert _fs.check_out_dir(tmp_path / "d") == tmp_path / "d"
    assert _fs.check_out_dir(tmp_path / "link") == tmp_path / "link"
    assert _fs.check_out_dir(tmp_path / "new" / "deep") == tmp_path / "new" / "deep"
    assert not (tmp_path / "new").exists()  # checking creates nothing
    _fs.replace_dir(tmp_path / "link", "result", lambda t: (t / "x").write_text("1"))
    assert (tmp_path / "d" / "result" / "x").read_text() == "1" and (tmp_path / "link").is_symlink()


def test_existing_directory_is_updated_not_replaced(tmp_path):
    out = tmp_path / "out"
    out.mkdir()
    (out / "user-notes.txt").write_text("mine")
    _fs.replace_dir(out, "design", lambda t: (t / "design.json").write_text("{}"))
    _fs.replace_dir(out, "simulate", lambda t: (t / "metrics.json").write_text("{}"))
    _fs.write_text_atomic(out / "index.html", "<p>")
    assert sorted(os.listdir(out)) == [".dvsc.lock", "design", "index.html", "simulate", "user-notes.txt"]
    assert (out / "user-notes.txt").read_text() == "mine"


@pytest.mark.parametrize("bad", [None, 3, b"", ""])
def test_non_paths_are_input_errors(bad):
    with pytest.raises(InputError, match="--out must be a directory path"):
        _fs.check_out_dir(bad)
