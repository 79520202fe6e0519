"""The per-user folder of generated kernels, and loading them without a check-then-use gap.

Folder: ``$DVSC_KERNEL_CACHE`` if set, else ``platformdirs.user_cache_dir("dvsc")/kernels``.
It is created with mode 0700 and opened with ``O_NOFOLLOW | O_DIRECTORY``;
the open descriptor must be a directory owned by the current user that no
one else can write (a folder of ours readable by others, e.g. 0755 from an
older dvsc, is tightened to 0700). Otherwise (a symlink, another owner, a
mode others can write) the folder is refused with a warning and a private
``tempfile.mkdtemp`` folder (0700, removed at exit) is used for this
process: kernels then compile again in the next process, but nothing
someone else can write is ever executed.

Loading: the source is generated in memory and named by its SHA-256
(content addressed). If the file of that name is missing or differs, the
source is written to a fresh temporary file in the folder (``O_EXCL``,
0600) and renamed over it (atomic). The module is then compiled from the
*in-memory* source (``compile(source, path)``), never re-read from disk, so
swapping the file after the check changes nothing that runs. numba's
``cache=True`` keeps the machine code in the folder's ``__pycache__``
(inside the same 0700 folder).
"""

from __future__ import annotations

import atexit
import hashlib
import os
import secrets
import shutil
import stat
import sys
import tempfile
import types
import warnings
from pathlib import Path

import platformdirs

__all__ = ["CACHE_ENV", "cache_dir", "load_source", "reset", "CacheRefused"]

CACHE_ENV = "DVSC_KERNEL_CACHE"
#: Bump when the generated code's calling convention changes (old files are then simply not used).
VERSION = "8"

_state: dict = {}
_loaded: dict[str, object] = {}


class CacheRefused(OSError):
    """The cache folder is not safe to execute code from (the message says why)."""


def _current_uid() -> int:
    return os.getuid()


def _open_private(path: Path) -> int:
    """Create ``path`` (0700) if missing and return a descriptor after checking type, owner and mode."""
    path.parent.mkdir(parents=True, exist_ok=True, mode=0o700)
    try:
        os.mkdir(path, 0o700)
    except FileExistsError:
        pass
    flags = os.O_RDONLY | getattr(os, "O_DIRECTORY", 0) | getattr(os, "O_NOFOLLOW", 0)
    try:
        fd = os.open(path, flags)
    except OSError as exc:  # ELOOP: a symlink; ENOTDIR: not a directory
        raise CacheRefused(f"{path} is not a plain directory ({exc.strerror})") from None
    st = os.fstat(fd)
    problem = None
    if not stat.S_ISDIR(st.st_mode):
        problem = "is not a directory"
    elif st.st_uid != _current_uid():
        problem = f"belongs to uid {st.st_uid}, not to this user (uid {_current_uid()})"
    elif st.st_mode & 0o022:
        problem = f"has mode {stat.S_IMODE(st.st_mode):04o}; others could write to it (0700 needed)"
    elif st.st_mode & 0o055:
        # ours and writable only by us (e.g. 0755 from an older dvsc): nothing in it can have been planted
        os.fchmod(fd, 0o700)
    if problem:
        os.close(fd)
        raise CacheRefused(f"{path} {problem}")
    return fd


def _default_dir() -> Path:
    env = os.environ.get(CACHE_ENV)
    if env:
        return Path(env)
    return Path(platformdirs.user_cache_dir("dvsc")) / "kernels"


def cache_dir() -> tuple[Path, int]:
    """``(folder, descriptor)`` of the kernel cache (checked once per process; see the module docstring).

    Returns
    -------
    (Path, int)

    Raises
    ------
    OSError
        Neither the cache folder nor a private temporary folder can be made.
    """
    if "dir" in _state:
        return _state["dir"], _state["fd"]
    want = _default_dir()
    try:
        fd = _open_private(want)
        d = want
    except (CacheRefused, OSError) as exc:
        d = Path(tempfile.mkdtemp(prefix="dvsc-kernels-"))
        atexit.register(shutil.rmtree, d, True)
        fd = _open_private(d)
        warnings.warn(f"dvsc kernel cache refused: {exc}; using the private folder {d} for this process "
                      f"(kernels compile again next time; set {CACHE_ENV} to a folder of yours with mode 0700)",
                      RuntimeWarning, stacklevel=3)
        _state["refused"] = str(exc)
    _state["dir"], _state["fd"] = d, fd
    return d, fd


def reset() -> None:
    """Forget the checked folder and the loaded kernels (tests)."""
    fd = _state.pop("fd", None)
    if fd is not None:
        try:
            os.close(fd)
        except OSError:
            pass
    _state.clear()
    _loaded.clear()


def _read(fd: int, name: str) -> bytes | None:
    try:
        f = os.open(name, os.O_RDONLY | getattr(os, "O_NOFOLLOW", 0), dir_fd=fd)
    except OSError:
        return None
    try:
        chunks = []
        while True:
            b = os.read(f, 1 << 16)
            if not b:
                break
            chunks.append(b)
        return b"".join(chunks)
    finally:
        os.close(f)


def _write_atomic(fd: int, name: str, data: bytes) -> None:
    tmp = f".{name}.{os.getpid()}.{secrets.token_hex(6)}.tmp"
    f = os.open(tmp, os.O_WRONLY | os.O_CREAT | os.O_EXCL | getattr(os, "O_NOFOLLOW", 0), 0o600, dir_fd=fd)
    try:
        view = memoryview(data)
        while view:
            view = view[os.write(f, view):]
    finally:
        os.close(f)
    os.replace(tmp, name, src_dir_fd=fd, dst_dir_fd=fd)


def _salt() -> str:
    """Hash of the compiled modules the generated code calls: numba's cache checks only the caller's file."""
    if "salt" not in _state:
        here = Path(__file__).parent
        h = hashlib.sha256(VERSION.encode())
        for f in ("_rng.py", "_rng_jit.py"):
            h.update((here / f).read_bytes())
        _state["salt"] = h.hexdigest()[:16]
    return _state["salt"]


def load_source(source: str, entry: str = "kernel"):
    """The function ``entry`` of the generated ``source`` (written to the cache, compiled from memory).

    Parameters
    ----------
    source : str
        Python source defining ``entry``.
    entry : str

    Returns
    -------
    callable

    Raises
    ------
    OSError
        The cache folder cannot be written.
    """
    key = hashlib.sha256((_salt() + source).encode()).hexdigest()[:24]
    fn = _loaded.get((key, entry))
    if fn is not None:
        return fn
    d, fd = cache_dir()
    name = f"dvsc_k_{key}.py"
    data = source.encode()
    if _read(fd, name) != data:
        _write_atomic(fd, name, data)
    modname = f"dvsc_generated_{key}"
    mod = sys.modules.get(modname)
    if mod is None:
        mod = types.ModuleType(modname)
        mod.__file__ = str(d / name)
        exec(compile(source, mod.__file__, "exec"), mod.__dict__)  # the verified in-memory source, not the file
        sys.modules[modname] = mod
    fn = getattr(mod, entry)
    _loaded[(key, entry)] = fn
    return fn
