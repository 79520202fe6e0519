"""Small pieces both tuner sessions share: the design caches and the one-line reason of a failed setting."""

from __future__ import annotations

from collections import OrderedDict
from typing import Any, Callable

from ..errors import DesignFileError

__all__ = ["LruCache", "CACHE_SIZE", "first_line"]

#: Designs kept per cache (targets, hyperplanes, observers, analyses): a slider dragged back and forth hits them.
CACHE_SIZE = 64


class LruCache:
    """``get(key, make)``: the value made once per key, the least recently used dropped beyond ``size``.

    Examples
    --------
    >>> c = LruCache(1)
    >>> c.get("a", lambda: 1), c.get("a", lambda: 2), c.get("b", lambda: 3), c.get("a", lambda: 4)
    (1, 1, 3, 4)
    """

    def __init__(self, size: int = CACHE_SIZE) -> None:
        self._d: OrderedDict = OrderedDict()
        self._size = size

    def get(self, key: Any, make: Callable[[], Any]) -> Any:
        """The value of ``key``, made by ``make()`` when not kept."""
        if key in self._d:
            self._d.move_to_end(key)
            return self._d[key]
        v = make()
        self._d[key] = v
        if len(self._d) > self._size:
            self._d.popitem(last=False)
        return v


def first_line(exc: BaseException) -> str:
    """Why a setting has no design, in one line: a design file's problems without the file name, else the first line.

    Examples
    --------
    >>> first_line(DesignFileError("t.toml", ["t.toml: dvsc.alpha = 2: expected (-1, 1)"]))
    'dvsc.alpha = 2: expected (-1, 1)'
    >>> first_line(ValueError("first\\nsecond"))
    'first'
    """
    if isinstance(exc, DesignFileError) and exc.problems:
        return "; ".join(p.split(": ", 1)[1] if p.startswith(f"{exc.path}: ") else p for p in exc.problems)
    s = str(exc).strip()
    return s.splitlines()[0] if s else type(exc).__name__
