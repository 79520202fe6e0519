"""Named checkpoints where tests inject an interrupt or a crash, deterministically.

Timing-based interrupt tests fail on a loaded machine (issue 15). Instead,
code that writes files calls :func:`checkpoint` at each step; a test sets

- ``DVSC_SIGINT_AT=<name>``: the process sends itself SIGINT there (Ctrl-C);
- ``DVSC_KILL_AT=<name>``: the process dies there at once (``os._exit(137)``,
  like SIGKILL: no cleanup, no ``finally``).

A name may carry a count, ``<name>#<k>``: act at the k-th time (1-based) the
checkpoint is reached. Without the variables a checkpoint costs one dict lookup.
"""

from __future__ import annotations

import os
import signal

__all__ = ["checkpoint"]

_counts: dict[str, int] = {}


def _hit(var: str, name: str) -> bool:
    want = os.environ.get(var)
    if not want:
        return False
    target, _, k = want.partition("#")
    if target != name:
        return False
    n = _counts.get(var + name, 0) + 1
    _counts[var + name] = n
    return n == (int(k) if k else 1)


def checkpoint(name: str) -> None:
    """Act on ``DVSC_SIGINT_AT`` / ``DVSC_KILL_AT`` if they name this checkpoint."""
    if _hit("DVSC_KILL_AT", name):
        os._exit(137)
    if _hit("DVSC_SIGINT_AT", name):
        os.kill(os.getpid(), signal.SIGINT)
