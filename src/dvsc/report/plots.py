"""The plotting backend named by :data:`dvsc._plotting.BACKEND`.

It gathers the drawing primitives (:mod:`dvsc.report.primitives`: sigma and
Bode plots, time responses, sliding function, phase planes) and every
``plot_<kind>`` function of the per-layer drawing modules
(``dvsc.report.draw_*``, found by name so that a new drawing module needs
no edit here), so a result's ``.plot()`` finds its drawing here by name.
Importing it does not import matplotlib; each function does, when it draws.
"""

from __future__ import annotations

import importlib
import pkgutil
from pathlib import Path

from . import primitives
from .primitives import *  # noqa: F401,F403

__all__ = list(primitives.__all__)

#: The drawing modules gathered here, in name order (``draw_analysis``, ``draw_campaign``, ...).
DRAW_MODULES: tuple[str, ...] = tuple(
    sorted(m.name for m in pkgutil.iter_modules([str(Path(__file__).parent)]) if m.name.startswith("draw_"))
)



def _gather() -> None:
    for name in DRAW_MODULES:
        mod = importlib.import_module(f"{__package__}.{name}")
        for fn in mod.__all__:
            if fn in globals() and globals()[fn] is not getattr(mod, fn):
                raise ImportError(f"dvsc.report.plots: {fn} is defined by two drawing modules ({name} and another)")
            globals()[fn] = getattr(mod, fn)
            __all__.append(fn)


_gather()
