"""What the app's plots and text show, as plain data (no Bokeh): one dict per plot source, HTML for the text.

:func:`plot_data` turns a :class:`~dvsc.tune.view.TuneView` into the
columns of every plot (the app assigns them to its ``ColumnDataSource``
objects by name), :func:`readout_html`, :func:`warnings_html` and
:func:`family_data` make the text panels. Keeping this apart from the Bokeh
glue lets the tests check what a page shows without a browser.
"""

from __future__ import annotations

import html
import math
from typing import Any

import numpy as np

from .view import SlowView, TuneView

__all__ = ["SOURCES", "plot_data", "readout_html", "warnings_html", "family_data", "FAMILY_COLUMNS", "empty_data"]

#: Plot sources and their columns.
SOURCES = {
    "loops": ("omega", "target_db", "recovered_db"),
    "recovery": ("omega", "relative_error_db"),
    "sensitivity": ("omega", "dvsc_db"),
    "baseline_sensitivity": ("omega", "baseline_db"),
    "step": ("t_ms", "position", "reference", "u", "s_over_phi"),
    "pes_spectrum": ("f_hz", "psd"),
    "pes_cumulative": ("f_hz", "cumulative"),
    "baseline_pes_cumulative": ("f_hz", "cumulative"),
}

#: Family table columns: (field, title).
FAMILY_COLUMNS = (("name", "member"), ("stable", "stable"), ("gain_margin", "GM"), ("phase_margin", "PM"),
                  ("peak_sensitivity", "peak |S|"), ("settling", "settling"))


def empty_data(name: str) -> dict:
    """Empty columns of source ``name``.

    Parameters
    ----------
    name : str
        A key of :data:`SOURCES`.

    Returns
    -------
    dict

    Raises
    ------
    KeyError
        Not a source.

    Examples
    --------
    >>> empty_data("recovery")
    {'omega': [], 'relative_error_db': []}
    """
    return {c: [] for c in SOURCES[name]}


def _clean(x: Any) -> np.ndarray:
    a = np.asarray(x, float).copy()
    a[~np.isfinite(a)] = np.nan
    return a


def plot_data(view: TuneView) -> dict[str, dict]:
    """The columns of every plot source for ``view`` (empty columns where the view has nothing).

    Parameters
    ----------
    view : TuneView

    Returns
    -------
    dict
        Source name (:data:`SOURCES`) -> column name -> ndarray.

    Raises
    ------
    Nothing
        Pure formatting.

    Examples
    --------
    >>> from dvsc.tune.settings import TuneSettings
    >>> d = plot_data(TuneView(TuneSettings(-0.9, 1e6, 1e-3), None, "no design"))
    >>> sorted(d) == sorted(SOURCES), d["loops"]["omega"]
    (True, [])
    """
    out = {name: empty_data(name) for name in SOURCES}
    if view.error is not None:
        return out
    w = _clean(view.omega)
    out["loops"] = {"omega": w, "target_db": _clean(view.target_db), "recovered_db": _clean(view.recovered_db)}
    out["recovery"] = {"omega": w, "relative_error_db": _clean(view.relative_error_db)}
    if view.sensitivity_db.size:
        out["sensitivity"] = {"omega": w, "dvsc_db": _clean(view.sensitivity_db)}
    if view.baseline_sensitivity_db.size:
        out["baseline_sensitivity"] = {"omega": w, "baseline_db": _clean(view.baseline_sensitivity_db)}
    if view.t.size:
        out["step"] = {"t_ms": _clean(view.t) * 1e3, "position": _clean(view.position),
                       "reference": _clean(view.reference), "u": _clean(view.u), "s_over_phi": _clean(view.s_over_phi)}
    for key, panel in (("pes", view.pes), ("baseline_pes", view.baseline_pes)):
        if panel is None or panel.three_sigma is None or not panel.freq_hz.size:
            continue
        f = _clean(panel.freq_hz)
        if key == "pes":
            psd = _clean(panel.psd)
            psd[psd <= 0] = np.nan  # a log axis
            out["pes_spectrum"] = {"f_hz": f, "psd": psd}
            out["pes_cumulative"] = {"f_hz": f, "cumulative": _clean(panel.cumulative_three_sigma)}
        else:
            out["baseline_pes_cumulative"] = {"f_hz": f, "cumulative": _clean(panel.cumulative_three_sigma)}
    return out


def readout_html(view: TuneView) -> str:
    """The readout as an HTML table (escaped), unstable lines marked.

    Parameters
    ----------
    view : TuneView

    Returns
    -------
    str

    Raises
    ------
    Nothing
        Pure formatting.

    Examples
    --------
    >>> from dvsc.tune.settings import TuneSettings
    >>> readout_html(TuneView(TuneSettings(-0.9, 1e6, 1e-3), None, "alpha < 0 & > -1"))
    '<table class="dvsc-readout"><tr class="bad"><th>no design</th><td>alpha &lt; 0 &amp; &gt; -1</td></tr></table>'
    """
    rows = []
    for k, v in view.readout():
        cls = ' class="bad"' if "UNSTABLE" in v or k == "no design" else ""
        rows.append(f"<tr{cls}><th>{html.escape(k)}</th><td>{html.escape(v)}</td></tr>")
    return '<table class="dvsc-readout">' + "".join(rows) + "</table>"


def warnings_html(view: TuneView, slow: SlowView | None = None) -> str:
    """Warnings (plain words, first) and notes of the fast and slow parts as HTML lists.

    Parameters
    ----------
    view : TuneView
    slow : SlowView, optional
        The slow part's result for the same settings.

    Returns
    -------
    str
        Empty when there is nothing to say.

    Raises
    ------
    Nothing
        Pure formatting.

    Examples
    --------
    >>> from dvsc.tune.settings import TuneSettings
    >>> v = TuneView(TuneSettings(-0.9, 1e6, 1e-3), None, None, warnings=("closed loop UNSTABLE",))
    >>> warnings_html(v)
    '<ul class="dvsc-warnings"><li>closed loop UNSTABLE</li></ul>'
    """
    warn = list(view.warnings) + (list(slow.warnings) if slow is not None else [])
    notes = list(view.notes) + (list(slow.notes) if slow is not None else [])
    parts = []
    if warn:
        parts.append('<ul class="dvsc-warnings">' + "".join(f"<li>{html.escape(w)}</li>" for w in warn) + "</ul>")
    if notes:
        parts.append('<ul class="dvsc-notes">' + "".join(f"<li>{html.escape(n)}</li>" for n in notes) + "</ul>")
    return "".join(parts)


def family_data(slow: SlowView | None) -> dict:
    """Columns of the family table (empty without a family).

    Parameters
    ----------
    slow : SlowView or None

    Returns
    -------
    dict

    Raises
    ------
    Nothing
        Pure formatting.

    Examples
    --------
    >>> family_data(None)["name"]
    []
    """
    cols: dict = {k: [] for k, _ in FAMILY_COLUMNS}
    for r in (slow.rows if slow is not None else ()):
        for k, _ in FAMILY_COLUMNS:
            cols[k].append(r[k])
    return cols


def log_range(x: float, below: float, above: float, *, lo: float = -math.inf, hi: float = math.inf
              ) -> tuple[float, float]:
    """A log10 slider range around ``x``: ``(log10 x - below, log10 x + above)`` clipped to ``[lo, hi]``.

    Parameters
    ----------
    x : float
        > 0.
    below, above : float
        Decades below and above (rounded outwards to whole decades).
    lo, hi : float
        Bounds on log10.

    Returns
    -------
    (float, float)

    Raises
    ------
    ValueError
        ``x <= 0``.

    Examples
    --------
    >>> log_range(1e14, 10, 6)
    (4.0, 20.0)
    """
    c = math.log10(x)
    return float(max(math.floor(c - below), lo)), float(min(math.ceil(c + above), hi))
