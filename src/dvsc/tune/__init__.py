"""``dvsc tune``: an interactive tuner in the browser for a design file (issue 13).

The computation is plain Python, testable without a browser:
:class:`TuneSession` loads a design file (checked like ``dvsc check``),
:func:`tune_update` computes one update of every fast plot and the readout
for a :class:`TuneSettings` (a :class:`TuneView`), :func:`tune_slow` the
family table and the recovery limit (a :class:`SlowView`), and
:meth:`TuneSession.save` writes the tuned design as a design file that
``dvsc design`` reproduces. The Bokeh app (:mod:`dvsc.tune.app`) and the
server (:func:`start_server`) are a thin layer on top; Bokeh is an optional
dependency (extra ``tune``) imported only by them.

A two-actuator (dual-stage) file has its own session and page:
:class:`DualTuneSession` (the multi-input DVSC beside the decoupled
baseline, :class:`DualTuneSettings`, :class:`DualView`, :class:`DualSlowView`)
and :mod:`dvsc.tune.dual_app`; :func:`open_session` loads either kind.

Names are loaded on first use (PEP 562), like :mod:`dvsc.project`.
"""

from __future__ import annotations

import importlib
from typing import Any

_WHERE = {
    "TuneSettings": "settings", "settings_document": "settings", "NOMINAL": "settings",
    "TuneSession": "session", "tune_update": "session", "tune_slow": "session",
    "TuneView": "view", "SlowView": "view",
    "toml_text": "tomlout", "save_design": "savefile",
    "start_server": "server", "TuneServer": "server", "serve": "server",
    "DualTuneSession": "dual_session", "DualTuneSettings": "dual_settings", "DualView": "dual_panels",
    "DualSlowView": "dual_panels", "open_session": "opener",
}

__all__ = list(_WHERE)


def __getattr__(name: str) -> Any:
    if name in _WHERE:
        # lazy on purpose: `import dvsc.tune` must not import the design code or Bokeh
        return getattr(importlib.import_module(f".{_WHERE[name]}", __name__), name)
    raise AttributeError(f"module 'dvsc.tune' has no attribute {name!r}")


def __dir__() -> list[str]:
    return sorted(__all__)
