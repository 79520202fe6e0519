"""One base class for result objects: ``to_dict()``, ``plot()`` and a short ``repr``.

Results are frozen dataclasses deriving from :class:`Result`::

    @dataclass(frozen=True, repr=False)   # repr=False keeps Result's short repr
    class HyperplaneDesign(Result):
        _plot_kind = "hyperplane_design"  # drawn by dvsc.report.plots.plot_hyperplane_design
        F: np.ndarray
        ...

``to_dict()`` gives JSON-ready data through :func:`dvsc._json.jsonable`
(fields whose ``metadata`` has ``{"json": False}`` are left out);
``plot(ax=None, **options)`` hands the drawing to the report layer (see
:mod:`dvsc._plotting`) and returns the figure; ``repr`` shows scalars and
the shapes of arrays, never whole arrays.
"""

from __future__ import annotations

import dataclasses
from typing import Any, ClassVar

import numpy as np

from ._json import jsonable
from .errors import InputError

__all__ = ["Result", "short_repr"]

_MAX_REPR = 200


def short_repr(v: Any) -> str:
    """A one-line description of ``v``: numbers in full, arrays by shape.

    Examples
    --------
    >>> short_repr(np.zeros((4, 4)))
    'array(4x4)'
    >>> short_repr(0.5)
    '0.5'
    """
    if isinstance(v, np.ndarray):
        if v.size == 1:
            return repr(v.reshape(()).item())
        shape = "x".join(str(s) for s in v.shape)
        kind = "complex " if np.iscomplexobj(v) else ""
        return f"{kind}array({shape})"
    if isinstance(v, (tuple, list)):
        if len(v) > 4 or any(isinstance(x, (np.ndarray, Result)) for x in v):
            return f"{type(v).__name__}[{len(v)}]"
    if isinstance(v, dict):
        return f"dict[{len(v)}]"
    if isinstance(v, Result):
        return f"{type(v).__name__}(...)"
    text = repr(v)
    return text if len(text) <= 60 else text[:57] + "..."


class Result:
    """Mixin for frozen result dataclasses (see the module docstring)."""

    #: name of the report-layer drawing (``plot_<kind>``); None: nothing to draw
    _plot_kind: ClassVar[str | None] = None

    def to_dict(self) -> dict[str, Any]:
        """JSON-ready data of every field (complex as ``[re, im]``, arrays as lists)."""
        out = {}
        for f in dataclasses.fields(self):  # type: ignore[arg-type]
            if f.metadata.get("json", True):
                out[f.name] = jsonable(getattr(self, f.name))
        return out

    def plot(self, ax: Any = None, **options: Any) -> Any:
        """Draw this result (on ``ax``, or a new pyplot figure) and return the figure."""
        if self._plot_kind is None:
            raise InputError(f"{type(self).__name__} has nothing to plot")
        from ._plotting import draw

        return draw(self._plot_kind, self, ax=ax, **options)

    def __repr__(self) -> str:
        parts = []
        for f in dataclasses.fields(self):  # type: ignore[arg-type]
            if not f.repr:
                continue
            parts.append(f"{f.name}={short_repr(getattr(self, f.name))}")
            if sum(len(p) + 2 for p in parts) > _MAX_REPR:
                parts.append("...")
                break
        return f"{type(self).__name__}({', '.join(parts)})"
