"""Drawings of a Monte Carlo campaign (issue 12): metric histograms with percentiles, box plots per factor.

They draw the summary document of :func:`dvsc.campaign.summary.summarise`
(``summary.json``: histograms and box statistics are computed there, in the
campaign's reduction), so a figure needs no run data. ``plot_campaign`` is
the ``.plot()`` of :class:`dvsc.campaign.CampaignResult`.

With ``ax=None`` a drawing makes its figure with ``matplotlib.pyplot`` (so
``plt.savefig`` / ``plt.show`` see it), or, with ``pyplot=False``, a figure
on the Agg canvas for :func:`dvsc.report.primitives.save_figure`; with an axis
it draws the first panel there.
"""

from __future__ import annotations

import math
from typing import Any

from .._format import num

__all__ = ["plot_campaign", "plot_campaign_histograms", "plot_campaign_factors"]

#: Most boxes drawn per factor (a member axis of hundreds shows its worst ones, by the 95th percentile).
CAMPAIGN_MAX_BOXES = 30
_LABEL = {"three_sigma_pes": "3-sigma PES", "settling_time": "settling time", "peak_u": "peak |u|",
          "fraction_outside": "fraction outside the layer", "rms_error": "RMS error", "peak_error": "peak |error|",
          "rms_u": "RMS u"}


def _label(metric: str, unit: str) -> str:
    return _LABEL.get(metric, metric) + (f" ({unit})" if unit else "")


def _panels(ax: Any, n: int, *, pyplot: bool, width: float = 3.3, height: float = 2.8) -> tuple[Any, list]:
    if ax is not None:
        return ax.figure, [ax] + [None] * (n - 1)
    cols = min(n, 3)
    rows = math.ceil(n / cols)
    size = (width * cols, height * rows)
    if pyplot:
        import matplotlib.pyplot as plt  # ~0.3 s: only when a figure is drawn

        fig, axes = plt.subplots(rows, cols, figsize=size, squeeze=False, layout="constrained")
        flat = list(axes.ravel())
    else:
        from .primitives import new_figure

        fig, axes = new_figure(rows, cols, figsize=size)
        flat = list(axes.ravel()) if hasattr(axes, "ravel") else [axes]
    for a in flat[n:]:
        a.set_visible(False)
    return fig, flat[:n]


def plot_campaign_histograms(doc: dict, ax: Any = None, *, pyplot: bool = True, **_: Any) -> Any:
    """One histogram per metric with its 50 / 95 / 99.9 % percentiles marked.

    Parameters
    ----------
    doc : dict
        A campaign summary (``summary.json``).
    ax : matplotlib Axes, optional
        Draw the first metric there.
    pyplot : bool
        With ``ax=None``: a pyplot figure (True) or an Agg figure for saving.

    Returns
    -------
    matplotlib.figure.Figure

    Raises
    ------
    KeyError
        ``doc`` is not a campaign summary.

    Examples
    --------
    >>> doc = {"metrics": {"peak_u": {"unit": "A", "histogram": {"edges": [0.0, 1.0, 2.0], "counts": [3, 1],
    ...        "log": False}, "percentiles": {"50": 0.7, "95": 1.8, "99.9": 1.99}, "infinite": 0, "runs": 4}}}
    >>> len(plot_campaign_histograms(doc, pyplot=False).axes)
    1
    """
    metrics = [m for m in doc["metrics"] if doc["metrics"][m]["histogram"]["counts"]]
    fig, axes = _panels(ax, max(1, len(metrics)), pyplot=pyplot)
    for m, a in zip(metrics, axes):
        if a is None:
            continue
        d = doc["metrics"][m]
        h = d["histogram"]
        edges = h["edges"]
        widths = [b - a0 for a0, b in zip(edges[:-1], edges[1:])]
        a.bar(edges[:-1], h["counts"], width=widths, align="edge", color="#7a9cc6", edgecolor="#4a6b94", linewidth=0.4)
        if h["log"]:
            a.set_xscale("log")
        marked = False
        for q, style in (("50", "-"), ("95", "--"), ("99.9", ":")):
            v = d["percentiles"].get(q)
            v = None if v is None else float(v)  # "inf" when read back from summary.json
            if v is not None and math.isfinite(v):
                a.axvline(v, color="#b03030", linestyle=style, linewidth=1.0, label=f"{q} %: {num(v)}")
                marked = True
        title = _label(m, d["unit"])
        if d.get("infinite"):
            title += f"\n{d['infinite']} run(s) infinite, not drawn"
        a.set_title(title, fontsize=9)
        a.set_ylabel("runs", fontsize=8)
        a.tick_params(labelsize=7)
        if marked:
            a.legend(fontsize=6.5, frameon=False)
        a.grid(True, alpha=0.25)
    if not metrics and axes[0] is not None:
        axes[0].text(0.5, 0.5, "no finite values", ha="center", va="center", transform=axes[0].transAxes)
    return fig


def _boxes(rows: list) -> list:
    """The rows to draw: all, or the :data:`CAMPAIGN_MAX_BOXES` with the largest 95th percentile."""
    rows = [r for r in rows if r["n"]]
    if len(rows) <= CAMPAIGN_MAX_BOXES:
        return rows
    key = [(-(float(r["p95"]) if r["p95"] is not None else -math.inf), i) for i, r in enumerate(rows)]
    keep = sorted(i for _, i in sorted(key)[:CAMPAIGN_MAX_BOXES])
    return [rows[i] for i in keep]


def _box_panel(a: Any, doc: dict, metric: str, factor: str) -> None:
    rows = _boxes(doc["factors"][factor][metric])
    stats = []
    for r in rows:
        vals = [r[k] for k in ("p5", "p25", "p50", "p75", "p95")]
        if any(v is None for v in vals):
            continue
        cap = [float(v) if math.isfinite(float(v)) else float("nan") for v in vals]  # float(): "inf" from JSON
        worst = None if r["worst"] is None else float(r["worst"])
        stats.append({"whislo": cap[0], "q1": cap[1], "med": cap[2], "q3": cap[3], "whishi": cap[4],
                      "fliers": [worst] if worst is not None and math.isfinite(worst) else [],
                      "label": num(r["value"]) if isinstance(r["value"], float) else str(r["value"])})
    if stats:
        a.bxp(stats, showfliers=True, flierprops={"markersize": 3})
    a.set_title(f"{_label(metric, doc['metrics'][metric]['unit'])} vs {factor}", fontsize=8)
    a.tick_params(axis="x", labelrotation=60 if len(stats) > 6 or factor == "member" else 0, labelsize=6.5)
    a.tick_params(axis="y", labelsize=6.5)
    a.grid(True, axis="y", alpha=0.25)


def plot_campaign_factors(doc: dict, metrics: Any = None, ax: Any = None, *, pyplot: bool = True, **_: Any) -> Any:
    """Box plots of each metric (rows) at each value of every factor with more than one value (columns).

    Boxes span 25-75 %, whiskers 5-95 %, the dot is the worst value.

    Parameters
    ----------
    doc : dict
        A campaign summary.
    metrics : str or sequence of str, optional
        Metrics of ``doc["metrics"]`` (default all).
    ax : matplotlib Axes, optional
        Draw the first panel there.
    pyplot : bool

    Returns
    -------
    matplotlib.figure.Figure

    Raises
    ------
    KeyError
        A metric that is not in the summary.

    Examples
    --------
    >>> row = {"p5": 1.0, "p25": 2.0, "p50": 3.0, "p75": 4.0, "p95": 5.0, "n": 9, "worst": 6.0}
    >>> doc = {"metrics": {"peak_u": {"unit": "A"}},
    ...        "factors": {"seed": {"peak_u": [dict(row, value=0), dict(row, value=1)]}}}
    >>> len(plot_campaign_factors(doc, pyplot=False).axes)
    1
    """
    ms = list(doc["metrics"]) if metrics is None else ([metrics] if isinstance(metrics, str) else list(metrics))
    for m in ms:
        doc["metrics"][m]  # noqa: B018 - KeyError for an unknown metric
    factors = [f for f in doc["factors"] if any(m in doc["factors"][f] for m in ms)]
    if ax is not None or not factors:
        fig, axes = _panels(ax, 1, pyplot=pyplot, width=4.2)
        if factors and axes[0] is not None:
            _box_panel(axes[0], doc, ms[0], factors[0])
        elif axes[0] is not None:
            axes[0].text(0.5, 0.5, "every factor has a single value", ha="center", va="center",
                         transform=axes[0].transAxes)
        return fig
    nr, nc = len(ms), len(factors)
    size = (3.2 * nc, 2.6 * nr)
    if pyplot:
        import matplotlib.pyplot as plt  # ~0.3 s: only when a figure is drawn

        fig, axes = plt.subplots(nr, nc, figsize=size, squeeze=False)
    else:
        import numpy as np

        from .primitives import new_figure

        fig, axes = new_figure(nr, nc, figsize=size)
        axes = np.asarray(axes, dtype=object).reshape(nr, nc)
    # fixed margins: a constrained layout of a metrics x factors grid costs seconds (measured 2.7 s vs 1.1 s)
    fig.set_layout_engine(None)
    fig.subplots_adjust(left=0.6 / size[0], right=1 - 0.15 / size[0], bottom=1.0 / size[1], top=1 - 0.35 / size[1],
                        hspace=0.75, wspace=0.3)
    for i, m in enumerate(ms):
        for j, f in enumerate(factors):
            _box_panel(axes[i][j], doc, m, f)
    return fig


def plot_campaign(res: Any, ax: Any = None, **options: Any) -> Any:
    """``CampaignResult.plot()``: the histograms of its summary (:func:`plot_campaign_histograms`).

    Parameters
    ----------
    res : CampaignResult
    ax : matplotlib Axes, optional
    **options
        Passed on.

    Returns
    -------
    matplotlib.figure.Figure

    Raises
    ------
    KeyError
        ``res.summary`` is not a campaign summary.

    Examples
    --------
    >>> from types import SimpleNamespace
    >>> doc = {"metrics": {}}
    >>> type(plot_campaign(SimpleNamespace(summary=doc), pyplot=False)).__name__
    'Figure'
    """
    return plot_campaign_histograms(res.summary, ax, **options)
