"""Crash-safe output directories: ``--out`` checks, the lock, atomic replacement (see :mod:`dvsc._fs`)."""


from __future__ import annotations

import ctypes
import errno
import fcntl
import os
import shutil
import stat
import tempfile
from collections.abc import Callable, Iterator
from contextlib import contextmanager
from pathlib import Path
from typing import Any

from .._faults import checkpoint
from ..errors import InputError

__all__ = ["check_out_dir", "replace_dir", "recover", "write_text_atomic", "lock", "make_non_directories",
           "CHECKPOINTS", "LOCK_NAME"]

#: The lock file inside an output directory.
LOCK_NAME = ".dvsc.lock"
#: Checkpoints, in the order a replacement reaches them (``fs.gen-*`` only on the fallback path).
CHECKPOINTS = ("fs.lock", "fs.recover", "fs.stage", "fs.built", "fs.exchange", "fs.exchanged", "fs.cleaned",
               "fs.first", "fs.gen-rename", "fs.gen-link", "fs.gen-switch", "fs.write", "fs.replace")
#: Suffixes of dvsc's own entries beside a result ``<name>`` (``.<name>.<kind>-<id>``).
_OWN = ("partial-", "old-", "gen-", "link-")
_AT_FDCWD = -100
_RENAME_EXCHANGE = 2
_KINDS = ((stat.S_ISREG, "regular file"), (stat.S_ISFIFO, "FIFO (named pipe)"), (stat.S_ISCHR, "character device"),
          (stat.S_ISBLK, "block device"), (stat.S_ISSOCK, "socket"))

_held: dict[tuple[int, int], int] = {}  # (st_dev, st_ino) of a locked directory -> re-entry count


# --------------------------------------------------------------------------
# output paths
# --------------------------------------------------------------------------
def _kind(st: os.stat_result) -> str:
    return next((name for test, name in _KINDS if test(st.st_mode)), "non-directory")


def _as_path(path: Any, what: str) -> Path:
    if not isinstance(path, (str, os.PathLike)) or not os.fspath(path):
        raise InputError(f"{what} must be a directory path; got {path!r}")
    return Path(path)


def check_out_dir(path: Any, *, what: str = "--out") -> Path:
    """Refuse an output path that exists and is not a directory (before any work).

    Parameters
    ----------
    path : str or os.PathLike
        The output directory (need not exist; it is created when written).
    what : str
        How the message names the argument.

    Returns
    -------
    Path
        ``path`` (a symlink to a directory is accepted and kept as given).

    Raises
    ------
    InputError
        One line: the path is a regular file, FIFO, device, socket, symlink
        to a non-directory or dangling symlink, or a parent is not a directory.

    Examples
    --------
    >>> import tempfile
    >>> d = tempfile.mkdtemp()
    >>> check_out_dir(d) == Path(d)
    True
    >>> f = Path(d) / "f.txt"
    >>> _ = f.write_text("data")
    >>> check_out_dir(f)
    Traceback (most recent call last):
    ...
    dvsc.errors.InputError: --out ... is an existing regular file, not a directory; give a directory (created if missing)
    """
    p = _as_path(path, what)
    try:
        lst = os.lstat(p)
    except (FileNotFoundError, NotADirectoryError):  # missing (a non-directory parent is found below)
        lst = None
    if lst is not None:
        if stat.S_ISDIR(lst.st_mode):
            return p
        if stat.S_ISLNK(lst.st_mode):
            try:
                st = os.stat(p)
            except OSError:
                raise InputError(f"{what} {p} is a dangling symlink; give a directory") from None
            if stat.S_ISDIR(st.st_mode):
                return p
            raise InputError(f"{what} {p} is a symlink to a {_kind(st)}, not a directory; give a directory")
        raise InputError(f"{what} {p} is an existing {_kind(lst)}, not a directory; give a directory "
                         "(created if missing)")
    for up in p.absolute().parents:  # the first existing ancestor must be a directory
        if os.path.lexists(up):
            if not up.is_dir():
                raise InputError(f"{what} {p}: {up} is not a directory, so {p} cannot be created")
            break
    return p


def make_non_directories(where: Any) -> dict[str, Path]:
    """Create one of each non-directory in ``where``, for tests of every command's ``--out`` handling.

    Parameters
    ----------
    where : path
        An existing directory (a test's ``tmp_path``).

    Returns
    -------
    dict
        ``"file"``, ``"symlink"`` (to the file), ``"dangling"``, ``"fifo"`` and,
        as root only, ``"device"`` (a null character device made with ``mknod``).

    Examples
    --------
    >>> import tempfile
    >>> sorted(k for k in make_non_directories(tempfile.mkdtemp()) if k != "device")
    ['dangling', 'fifo', 'file', 'symlink']
    """
    w = Path(where)
    made = {"file": w / "existing.txt", "symlink": w / "link-to-file", "dangling": w / "dangling-link",
            "fifo": w / "fifo"}
    made["file"].write_text("user data\n", encoding="utf-8")
    os.symlink(made["file"], made["symlink"])
    os.symlink(w / "does-not-exist", made["dangling"])
    os.mkfifo(made["fifo"])
    if os.geteuid() == 0:
        made["device"] = w / "null-device"
        os.mknod(made["device"], stat.S_IFCHR | 0o600, os.makedev(1, 3))
    return made


# --------------------------------------------------------------------------
# locking
# --------------------------------------------------------------------------
@contextmanager
def lock(out_dir: Any, *, wait: bool = True) -> Iterator[Path]:
    """Hold the output directory's lock file (``DIR/.dvsc.lock``, ``fcntl.flock``); re-entrant.

    Parameters
    ----------
    out_dir : path
        The output directory (created if missing; :func:`check_out_dir` first).
    wait : bool
        Wait for another process holding it (default), or fail at once.

    Yields
    ------
    Path
        ``out_dir``.

    Raises
    ------
    InputError
        ``out_dir`` is not a directory, or ``wait=False`` and another process holds it.

    Examples
    --------
    >>> import tempfile
    >>> d = tempfile.mkdtemp()
    >>> with lock(d), lock(d):  # re-entrant in one process
    ...     (Path(d) / LOCK_NAME).exists()
    True
    """
    d = check_out_dir(out_dir)
    os.makedirs(d, exist_ok=True)
    st = os.stat(d)
    key = (st.st_dev, st.st_ino)
    if key in _held:
        _held[key] += 1
        try:
            yield d
        finally:
            _held[key] -= 1
        return
    try:
        fd = os.open(d / LOCK_NAME, os.O_RDWR | os.O_CREAT | os.O_CLOEXEC | os.O_NOFOLLOW, 0o644)
    except OSError as exc:
        raise InputError(f"{d}: cannot open the lock file {LOCK_NAME}: {exc.strerror}") from None
    try:
        try:
            fcntl.flock(fd, fcntl.LOCK_EX | (0 if wait else fcntl.LOCK_NB))
        except BlockingIOError:
            holder = os.pread(fd, 32, 0).decode("ascii", "replace").strip() or "another process"
            raise InputError(f"{d} is being written by another dvsc run (pid {holder}); wait for it to finish "
                             "or choose another output directory") from None
        os.ftruncate(fd, 0)
        os.pwrite(fd, f"{os.getpid()}\n".encode(), 0)
        checkpoint("fs.lock")
        _held[key] = 1
        try:
            yield d
        finally:
            del _held[key]
    finally:
        os.close(fd)  # closing releases the flock


# --------------------------------------------------------------------------
# crash-safe replacement
# --------------------------------------------------------------------------
def _exchange(a: Path, b: Path) -> bool:
    """Atomically swap two paths (``renameat2(RENAME_EXCHANGE)``); False where not supported."""
    fn = getattr(ctypes.CDLL(None, use_errno=True), "renameat2", None)
    if fn is None:
        return False
    if fn(_AT_FDCWD, os.fsencode(a), _AT_FDCWD, os.fsencode(b), _RENAME_EXCHANGE) == 0:
        return True
    err = ctypes.get_errno()
    if err in (errno.EINVAL, errno.ENOSYS, errno.ENOTSUP, errno.EOPNOTSUPP):
        return False
    raise OSError(err, os.strerror(err), str(a), None, str(b))


def _fsync_dir(d: Path) -> None:
    fd = os.open(d, os.O_RDONLY | os.O_DIRECTORY)
    try:
        os.fsync(fd)
    finally:
        os.close(fd)


def _fsync_tree(root: Path) -> None:
    for dirpath, _, files in os.walk(root):
        for f in files:
            p = os.path.join(dirpath, f)
            if not os.path.islink(p):
                fd = os.open(p, os.O_RDONLY)
                try:
                    os.fsync(fd)
                finally:
                    os.close(fd)
        _fsync_dir(Path(dirpath))


def _remove(p: Path) -> None:
    if os.path.islink(p) or not os.path.isdir(p):
        os.unlink(p)
    else:
        shutil.rmtree(p)


def _check_name(name: Any) -> str:
    if (not isinstance(name, str) or not name or name in (".", "..") or name.startswith(".")
            or "/" in name or "\0" in name):
        raise InputError(f"name must be one visible path component (no '/', not starting with '.'); got {name!r}")
    return name


def _own(parent: Path, name: str) -> dict[str, list[Path]]:
    """dvsc's own entries beside ``parent/name``, by kind, oldest first."""
    out: dict[str, list[Path]] = {k: [] for k in _OWN}
    head = f".{name}."
    for entry in sorted(os.listdir(parent)):
        if entry.startswith(head):
            rest = entry[len(head):]
            kind = next((k for k in _OWN if rest.startswith(k)), None)
            if kind is not None:
                out[kind].append(parent / entry)
    for kind in out:
        out[kind].sort(key=lambda p: os.lstat(p).st_mtime_ns)
    return out


def recover(parent: Any, name: str) -> Path:
    """Restore ``parent/name`` if a crash left it missing, then remove dvsc's stranded entries.

    A missing result is restored from a complete generation pointer
    (``.link-*``) or the previous result (``.old-*``); ``.partial-*``
    (incomplete builds, or an old result after a swap), other ``.old-*``,
    ``.link-*`` and every ``.gen-*`` but the current one are removed. Nothing
    else is touched. Call it holding :func:`lock` (:func:`replace_dir` does).

    Parameters
    ----------
    parent : path
        The output directory.
    name : str
        The result's name.

    Returns
    -------
    Path
        ``parent/name``.

    Raises
    ------
    InputError
        A bad ``name``.

    Examples
    --------
    >>> import tempfile
    >>> d = Path(tempfile.mkdtemp())
    >>> (d / ".r.partial-abc").mkdir()
    >>> recover(d, "r").exists(), sorted(os.listdir(d))
    (False, [])
    """
    parent, name = Path(parent), _check_name(name)
    target = parent / name
    own = _own(parent, name)
    checkpoint("fs.recover")
    if not os.path.lexists(target):
        links = [p for p in own["link-"] if os.path.isdir(p)]
        if links:
            os.replace(links[-1], target)
        elif own["old-"]:
            os.rename(own["old-"][-1], target)
        own = _own(parent, name)
    keep = parent / os.readlink(target) if os.path.islink(target) else None
    for kind in _OWN:
        for p in own[kind]:
            if keep is None or p.name != keep.name:
                _remove(p)
    return target


def _swap_generation(parent: Path, name: str, stage: Path) -> None:
    """Fallback without RENAME_EXCHANGE: ``parent/name`` is a symlink switched atomically."""
    target = parent / name
    tag = stage.name.rsplit("-", 1)[-1]
    gen = parent / f".{name}.gen-{tag}"
    os.rename(stage, gen)
    checkpoint("fs.gen-rename")
    link = parent / f".{name}.link-{tag}"
    os.symlink(gen.name, link)
    checkpoint("fs.gen-link")
    if os.path.isdir(target) and not os.path.islink(target):  # migrate a real directory once
        os.rename(target, parent / f".{name}.old-{tag}")
    os.replace(link, target)
    checkpoint("fs.gen-switch")


def _publish(d: Path, name: str, stage: Path) -> None:
    """Put the complete ``stage`` in place of ``d/name`` in one atomic step."""
    target = d / name
    if not os.path.lexists(target):
        os.rename(stage, target)
        checkpoint("fs.first")
        return
    if not os.path.islink(target):
        checkpoint("fs.exchange")
        if _exchange(stage, target):
            checkpoint("fs.exchanged")  # stage now holds the previous result
            shutil.rmtree(stage)
            checkpoint("fs.cleaned")
            return
    _swap_generation(d, name, stage)
    recover(d, name)


def replace_dir(parent: Any, name: str, build: Callable[[Path], None], *, wait: bool = True) -> Path:
    """Build ``parent/name`` anew and swap it in crash-safely (module docstring).

    Parameters
    ----------
    parent : path
        The output directory (``--out``); created if missing.
    name : str
        The result's name (one visible path component).
    build : callable
        ``build(tmp_dir)`` writes the result into the empty ``tmp_dir``. If it
        raises (including ``KeyboardInterrupt``) nothing is changed.
    wait : bool
        As :func:`lock`.

    Returns
    -------
    Path
        ``parent/name``.

    Raises
    ------
    InputError
        ``parent`` not a directory, a bad ``name``, ``parent/name`` an existing
        non-directory, or (``wait=False``) another run holding the lock.

    Examples
    --------
    >>> import tempfile
    >>> d = Path(tempfile.mkdtemp())
    >>> for text in ("old", "new"):
    ...     _ = replace_dir(d, "result", lambda tmp: (tmp / "a.txt").write_text(text))
    >>> (d / "result" / "a.txt").read_text(), sorted(os.listdir(d))
    ('new', ['.dvsc.lock', 'result'])
    """
    name = _check_name(name)
    with lock(parent, wait=wait) as d:
        target = recover(d, name)
        if os.path.lexists(target) and not os.path.isdir(target):
            raise InputError(f"{target} exists and is not a directory; remove it or choose another output directory")
        stage = Path(tempfile.mkdtemp(prefix=f".{name}.partial-", dir=d))
        checkpoint("fs.stage")
        try:
            build(stage)
            os.chmod(stage, 0o755)
            _fsync_tree(stage)
        except BaseException:
            shutil.rmtree(stage, ignore_errors=True)
            raise
        checkpoint("fs.built")
        try:
            _publish(d, name, stage)
        except BaseException:
            if os.path.isdir(stage):  # not swapped in (or it holds the previous result after the swap)
                shutil.rmtree(stage, ignore_errors=True)
            try:
                recover(d, name)  # a fallback swap cut short: restore the result now, not at the next run
            except OSError:
                pass  # the next run's recover() repairs it
            raise
        _fsync_dir(d)
    return target


def write_text_atomic(path: Any, text: str, *, encoding: str = "utf-8") -> Path:
    """Write ``text`` to ``path`` through a temporary file, ``fsync`` and ``os.replace``.

    Holds :func:`lock` on the file's directory (re-entrant), so concurrent
    writers of one index serialize and stale temporary files are removed.

    Parameters
    ----------
    path : path
        The file (its directory is created if missing).
    text : str
    encoding : str

    Returns
    -------
    Path

    Raises
    ------
    InputError
        ``path`` exists and is not a regular file or a symlink (a directory, FIFO, device ...).

    Examples
    --------
    >>> import tempfile
    >>> p = write_text_atomic(Path(tempfile.mkdtemp()) / "index.html", "<p>hi</p>")
    >>> p.read_text()
    '<p>hi</p>'
    """
    p = _as_path(path, "path")
    try:
        st = os.lstat(p)
    except FileNotFoundError:
        st = None
    if st is not None and not (stat.S_ISREG(st.st_mode) or stat.S_ISLNK(st.st_mode)):
        raise InputError(f"{p} exists and is a {_kind(st) if not stat.S_ISDIR(st.st_mode) else 'directory'}, "
                         "not a file; remove it or choose another output directory")
    with lock(p.parent):  # one writer at a time; temporary files of killed runs can then go
        for stale in p.parent.glob(f".{p.name}.*.partial"):
            stale.unlink(missing_ok=True)
        fd, tmp = tempfile.mkstemp(prefix=f".{p.name}.", suffix=".partial", dir=p.parent)
        try:
            with os.fdopen(fd, "w", encoding=encoding) as fh:
                fh.write(text)
                fh.flush()
                os.fsync(fh.fileno())
            os.chmod(tmp, 0o644)
            checkpoint("fs.write")
            os.replace(tmp, p)
            checkpoint("fs.replace")
        except BaseException:
            Path(tmp).unlink(missing_ok=True)
            raise
    _fsync_dir(p.parent)
    return p
