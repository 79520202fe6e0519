"""Where ``.plot()`` methods hand their drawing: the report layer, loaded by name.

Result objects live in low layers (design, analysis, simulate) but all
drawing lives in :mod:`dvsc.report`, above them. As in pandas' plotting
backend (``pandas.plotting._core._load_backend``), the low layers name the
backend module instead of importing it, so the layer contract holds (no
back edge in the import graph) and matplotlib is imported only when
something is drawn.

A backend is a module with functions ``plot_<kind>(obj, ax=None, **options)``
returning the matplotlib ``Figure`` they drew on. With ``ax=None`` the
figure is made through :mod:`matplotlib.pyplot`, so ``plt.savefig`` and
``plt.show`` see it.
"""

from __future__ import annotations

import importlib
from typing import Any

from .errors import InputError

__all__ = ["BACKEND", "draw"]

#: Module that draws for every ``.plot()``; change it to plug in another renderer.
BACKEND = "dvsc.report.plots"


def draw(kind: str, obj: Any, ax: Any = None, **options: Any) -> Any:
    """Draw ``obj`` with the backend's ``plot_<kind>`` and return the figure.

    Raises
    ------
    InputError
        If the backend has no drawing for ``kind``.
    """
    backend = importlib.import_module(BACKEND)
    fn = getattr(backend, f"plot_{kind}", None)
    if fn is None:
        raise InputError(f"{type(obj).__name__} has no drawing: {BACKEND} lacks plot_{kind}")
    return fn(obj, ax=ax, **options)
