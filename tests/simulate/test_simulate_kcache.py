"""The kernel cache (issue 14.6): a private per-user folder, and no check-then-use gap when loading."""

from __future__ import annotations

import os
import stat
import warnings

import pytest

from dvsc.simulate import _kcache

SOURCE = "MARK = []\n\ndef kernel():\n    return 42\n"


@pytest.fixture
def cache(tmp_path, monkeypatch):
    """A fresh cache state pointing at ``tmp_path / "k"``; restored afterwards."""
    saved = dict(_kcache._state), dict(_kcache._loaded)
    _kcache._state.clear()
    _kcache._loaded.clear()
    d = tmp_path / "k"
    monkeypatch.setenv(_kcache.CACHE_ENV, str(d))
    yield d
    fd = _kcache._state.get("fd")
    if fd is not None:
        os.close(fd)
    _kcache._state.clear()
    _kcache._loaded.clear()
    _kcache._state.update(saved[0])
    _kcache._loaded.update(saved[1])


def _mode(p) -> int:
    return stat.S_IMODE(os.lstat(p).st_mode)


def test_created_private_and_loaded_from_memory(cache):
    fn = _kcache.load_source(SOURCE)
    assert fn() == 42
    d, _ = _kcache.cache_dir()
    assert d == cache and _mode(d) == 0o700 and os.lstat(d).st_uid == os.getuid()
    files = [f for f in os.listdir(d) if f.endswith(".py")]
    assert len(files) == 1 and (d / files[0]).read_text() == SOURCE
    assert _mode(d / files[0]) == 0o600
    assert not [f for f in os.listdir(d) if f.endswith(".tmp")]  # the temporary file was renamed


def test_a_swapped_file_is_rewritten_and_never_executed(cache):
    _kcache.load_source(SOURCE)
    d, _ = _kcache.cache_dir()
    (name,) = [f for f in os.listdir(d) if f.endswith(".py")]
    evil = "import os\nos.environ['DVSC_PWNED'] = '1'\ndef kernel():\n    return -1\n"
    (d / name).write_text(evil)  # someone swaps the content-addressed file after it was written
    _kcache._loaded.clear()
    fn = _kcache.load_source(SOURCE)
    assert fn() == 42 and "DVSC_PWNED" not in os.environ
    assert (d / name).read_text() == SOURCE  # the wrong content was replaced (atomically)


def test_folder_readable_by_others_is_tightened(cache):
    cache.mkdir(mode=0o755)
    os.chmod(cache, 0o755)
    d, _ = _kcache.cache_dir()
    assert d == cache and _mode(cache) == 0o700


@pytest.mark.parametrize("setup,why", [
    (lambda d, t: (d.mkdir(), os.chmod(d, 0o777)), "others could write"),
    (lambda d, t: (d.mkdir(), os.chmod(d, 0o770)), "others could write"),
    (lambda d, t: ((t / "real").mkdir(mode=0o700), os.symlink(t / "real", d)), "not a plain directory"),
    (lambda d, t: d.write_text("not a folder"), "not a plain directory"),
])
def test_unsafe_folders_are_refused_for_a_private_one(cache, tmp_path, setup, why):
    setup(cache, tmp_path)
    with pytest.warns(RuntimeWarning, match=why):
        d, _ = _kcache.cache_dir()
    assert d != cache and _mode(d) == 0o700 and os.lstat(d).st_uid == os.getuid()
    assert _kcache.load_source(SOURCE)() == 42
    assert not any(p.suffix == ".py" for p in (tmp_path / "real").glob("*")) if (tmp_path / "real").exists() else True


def test_folder_of_another_user_is_refused(cache, monkeypatch):
    cache.mkdir(mode=0o700)
    calls = []

    def uid():  # the folder as another user sees it on the first check; the private fallback is really ours
        calls.append(1)
        return os.getuid() + 1 if len(calls) <= 2 else os.getuid()

    monkeypatch.setattr(_kcache, "_current_uid", uid)
    with pytest.warns(RuntimeWarning, match="belongs to uid"):
        d, _ = _kcache.cache_dir()
    assert d != cache and _mode(d) == 0o700


def test_refusal_warns_once_per_process(cache):
    cache.mkdir()
    os.chmod(cache, 0o777)
    with pytest.warns(RuntimeWarning):
        _kcache.cache_dir()
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        _kcache.cache_dir()  # checked once; no second warning
