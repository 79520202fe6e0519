"""Output safety: how every command writes its results (issue 16, items 1-2).

Rules, the same for every command:

* ``--out DIR`` is a directory. A missing one is created; an existing one is
  updated; an existing non-directory (regular file, FIFO, device, socket,
  symlink to a non-directory, dangling symlink) is refused with one line by
  :func:`check_out_dir`, before any work. Nothing outside ``DIR`` is ever
  renamed or removed.
* A result is a subdirectory ``DIR/<name>``, replaced by :func:`replace_dir`
  crash-safely: the new result is built in ``DIR/.<name>.partial-<id>``,
  then swapped in with one atomic ``renameat2(RENAME_EXCHANGE)`` (Linux,
  through ctypes), so after a kill at any point ``DIR/<name>`` is the old
  result or the new one, never missing and never mixed. Where the exchange
  is not available (another OS, a file system without it), ``DIR/<name>`` is
  a *generation pointer*: a symlink to ``.<name>.gen-<id>``, switched with
  one atomic ``rename`` of a new symlink over it (a result directory left by
  an earlier version is migrated once). Stranded ``.partial-*``, ``.old-*``,
  ``.gen-*`` and ``.link-*`` entries of ``<name>`` are recovered at the next
  start (:func:`recover`): a missing result is restored, the rest removed.
* Single files (an index) are replaced with :func:`write_text_atomic`
  (temporary file, ``fsync``, ``os.replace``); an index written after
  :func:`replace_dir` returns never links a missing directory.
* Concurrent runs on one ``DIR`` serialize on ``DIR/.dvsc.lock``
  (``fcntl.flock``, :func:`lock`; re-entrant in one process); with
  ``wait=False`` a second run fails cleanly, stranding nothing.
* File names derived from user names go through :func:`unique_names`:
  collisions are detected, suffixed (``-2``, ``-3``) and reported; non-ASCII
  letters are kept (``Sprungantwort über 2 ms`` -> ``sprungantwort-über-2-ms``).
* :func:`dump_json` is the one JSON writer (sorted keys, strict JSON).

Every filesystem step calls :func:`dvsc._faults.checkpoint` (names in
:data:`CHECKPOINTS`), so tests kill the writer at each step
(``DVSC_KILL_AT=fs.exchange#1``) and check old-or-new.
"""

from __future__ import annotations

from .names import EMPTY_SLUG, MAX_SLUG_BYTES, UniqueNames, dump_json, slug, unique_names
from .replace import (
    CHECKPOINTS,
    LOCK_NAME,
    check_out_dir,
    lock,
    make_non_directories,
    recover,
    replace_dir,
    write_text_atomic,
)

__all__ = [
    "check_out_dir",
    "replace_dir",
    "recover",
    "write_text_atomic",
    "lock",
    "slug",
    "unique_names",
    "UniqueNames",
    "dump_json",
    "make_non_directories",
    "CHECKPOINTS",
    "LOCK_NAME",
    "MAX_SLUG_BYTES",
    "EMPTY_SLUG",
]
