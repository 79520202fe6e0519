"""Reports: thesis-style figures (:mod:`dvsc.report.plots`) and HTML pages
(:mod:`dvsc.report.html`).

Importing :mod:`dvsc.report` does not import matplotlib; the plotting module
imports it inside each function, with the non-interactive Agg canvas for
files.
"""

from __future__ import annotations

__all__ = ["plots", "html"]


def __getattr__(name: str):  # lazy submodules: ``dvsc.report.plots``
    if name in __all__:
        import importlib

        return importlib.import_module(f"{__name__}.{name}")
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
