"""Atomic output: a directory or file appears complete or not at all.

:func:`atomic_directory` yields a fresh temporary directory *beside* the
target (same file system, so the final ``rename`` is atomic); when the block
finishes it swaps the temporary directory into place (an existing target is
moved aside first and removed after the swap). If the block raises - an
error, ``KeyboardInterrupt`` (Ctrl-C), ``SystemExit`` - the temporary
directory is removed and the target is left exactly as it was.
:func:`atomic_write_text` does the same for one file with ``os.replace``.

On POSIX the swap of an existing directory is two renames (old aside, new
in), so a reader might see the target missing for an instant, but never a
half-written one.
"""

from __future__ import annotations

import json
import os
import shutil
import tempfile
from collections.abc import Iterator
from contextlib import contextmanager
from pathlib import Path
from typing import Any

__all__ = ["atomic_directory", "atomic_write_text", "write_json", "dump_json"]


@contextmanager
def atomic_directory(target: str | Path) -> Iterator[Path]:
    """Build a directory under a temporary name and rename it to ``target``.

    Parameters
    ----------
    target
        The directory to create or replace. Its parent is created if needed.

    Yields
    ------
    pathlib.Path
        The temporary directory to write into.
    """
    target = Path(target)
    parent = target.parent
    parent.mkdir(parents=True, exist_ok=True)
    tmp = Path(tempfile.mkdtemp(prefix=f".{target.name}.partial-", dir=parent))
    try:
        yield tmp
        os.chmod(tmp, 0o755)
        if target.exists():
            old = Path(tempfile.mkdtemp(prefix=f".{target.name}.old-", dir=parent))
            os.rmdir(old)
            os.rename(target, old)
            try:
                os.rename(tmp, target)
            except BaseException:
                os.rename(old, target)  # put the previous result back
                raise
            shutil.rmtree(old, ignore_errors=True)
        else:
            os.rename(tmp, target)
    except BaseException:
        shutil.rmtree(tmp, ignore_errors=True)
        raise


def atomic_write_text(path: str | Path, text: str) -> Path:
    """Write ``text`` to ``path`` through a temporary file and ``os.replace``."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(prefix=f".{path.name}.", suffix=".partial", dir=path.parent)
    try:
        with os.fdopen(fd, "w", encoding="utf-8") as fh:
            fh.write(text)
        os.chmod(tmp, 0o644)
        os.replace(tmp, path)
    except BaseException:
        try:
            os.unlink(tmp)
        except FileNotFoundError:
            pass
        raise
    return path


def dump_json(doc: Any) -> str:
    """JSON text with sorted keys and full float precision (``repr`` round-trips)."""
    return json.dumps(doc, indent=1, sort_keys=True, allow_nan=False) + "\n"


def write_json(path: str | Path, doc: Any) -> Path:
    """Write ``doc`` (already JSON-ready) to ``path``."""
    path = Path(path)
    path.write_text(dump_json(doc), encoding="utf-8")
    return path
