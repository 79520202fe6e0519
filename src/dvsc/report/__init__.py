"""The report layer: every drawing and every HTML page of dvsc.

* :mod:`dvsc.report.primitives` - thesis-style drawing primitives (sigma and
  Bode plots, time responses, sliding function, phase plane);
* :mod:`dvsc.report.figures` - figures as data (:class:`Panel`,
  :class:`FigureSpec`), drawn by :func:`render` / written by :func:`save`;
* :mod:`dvsc.report.html` - the one HTML writer (pages, tables, figures,
  claims tables, warnings) and its stylesheet;
* :mod:`dvsc.report.plots` - the plotting backend of every result's
  ``.plot()`` (:mod:`dvsc._plotting`), aggregating the per-layer
  ``draw_*`` modules.

Importing :mod:`dvsc.report` imports neither its submodules nor matplotlib;
drawing functions import matplotlib when they draw.
"""

from __future__ import annotations

import importlib
from typing import Any

__all__ = ["plots", "primitives", "figures", "html", "Panel", "FigureSpec", "render", "save"]

_SUBMODULES = ("plots", "primitives", "figures", "html", "draw_examples")
_FROM_FIGURES = ("Panel", "FigureSpec", "render", "save")


def __getattr__(name: str) -> Any:  # lazy: ``dvsc.report.plots`` loads when first used
    if name in _SUBMODULES:
        return importlib.import_module(f"{__name__}.{name}")
    if name in _FROM_FIGURES:
        return getattr(importlib.import_module(f"{__name__}.figures"), name)
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
