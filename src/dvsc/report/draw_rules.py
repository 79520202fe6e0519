"""Drawings of the design rules (:mod:`dvsc.pipeline.rules`, :mod:`dvsc.pipeline.optimize`).

``plot_<kind>(obj, ax=None, **options) -> Figure``, called through
:mod:`dvsc._plotting` by the results' ``.plot()``: the PES trade-off of the
PES search (3-sigma PES against alpha and against rho, best over the other
axes, with and without the margin floors, the comparison controllers as
horizontal lines) and the boundary layer against the sliding variable's
distribution. With ``ax=None`` the figure is made with pyplot; with an axis
(one axis, or a pair for the trade-off) it draws there.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np

from .._format import num, percent

__all__ = ["plot_rules_pes_search", "plot_rules_layer"]

#: Colours: DVSC, its unconstrained envelope, comparison controllers.
BLUE, LIGHT, COMPARE = "#0000cc", "#8080e0", ("#cc0000", "#008000", "#a000a0", "#a08000")


def _axes(ax: Any, ncols: int = 1, figsize: tuple[float, float] = (9.0, 4.2)) -> Any:
    if ax is not None:
        return ax
    import matplotlib.pyplot as plt  # ~0.3 s to import: only when something is drawn

    _, new = plt.subplots(1, ncols, figsize=figsize, squeeze=True, layout="constrained")
    return new


def _scale(r: Any) -> tuple[float, str]:
    return (100.0 / r.track_pitch, "% of track pitch") if r.track_pitch else (1.0, "output units")


def _finite(x: np.ndarray) -> np.ndarray:
    return np.where(np.isfinite(x), x, np.nan)


def plot_rules_pes_search(r: Any, ax: Any = None) -> Any:
    """3-sigma PES against alpha and against rho (a :class:`~dvsc.pipeline.optimize_result.PesSearchResult`).

    Parameters
    ----------
    r : PesSearchResult
    ax : pair of Axes, optional

    Returns
    -------
    matplotlib.figure.Figure

    Raises
    ------
    TypeError
        Fewer than two axes given.

    Examples
    --------
    >>> from dvsc.pipeline.family import MarginFloors
    >>> from dvsc.pipeline.optimize_result import PesSearchResult, SearchPoint
    >>> pt = SearchPoint(0, -0.5, 1e4, 2e3, 0.04, True, None, 0.04, 0.04, 0.04)
    >>> r = PesSearchResult(np.array([-0.9, -0.5]), np.array([1e2, 1e4]), ("t",), np.full((1, 2, 2), 0.04),
    ...                     np.ones((1, 2, 2), int), (pt,), pt, None, None, None, None, (), None, "worst",
    ...                     MarginFloors(), 1.0, 1.0, 4, 4, 1, 0, 0.1, "x")
    >>> len(plot_rules_pes_search(r).axes)
    2
    """
    axs = _axes(ax, 2)
    k, unit = _scale(r)
    comps = []
    for q in r.lqg:
        if q.score is not None:
            comps.append((f"LQG {q.form} form", q.score.criterion))
    if r.seed_score is not None:
        comps.append(("plain qLTR", r.seed_score.criterion))
    if r.baseline is not None:
        comps.append((f"baseline {r.baseline.name}", r.baseline.criterion))
    for a, (x, feas, free, xlabel, log) in zip(axs, (
            (*r.versus_alpha(), "alpha (preset sliding eigenvalue)", False),
            (*r.versus_rho(), "rho relative to the plant's gain scale", True))):
        a.plot(x, k * _finite(free), "o--", color=LIGHT, markersize=4, label="best, floors ignored")
        a.plot(x, k * _finite(feas), "o-", color=BLUE, markersize=5, label="best meeting the floors")
        for i, (label, v) in enumerate(comps):
            if math.isfinite(v):
                a.axhline(k * v, color=COMPARE[i % len(COMPARE)], linestyle=":", linewidth=1.2,
                          label=f"{label} {percent(k * v) if r.track_pitch else num(v)}")
        if r.best is not None and r.best_score is not None:
            bx = r.best.alpha if not log else r.best.rho_relative
            a.plot([bx], [k * r.best_score.criterion], "*", color="k", markersize=11, label="PES-optimal")
        if log:
            a.set_xscale("log")
        a.set_xlabel(xlabel)
        a.set_ylabel(f"3-sigma PES, {r.over} ({unit})")
        a.grid(True, which="both", linewidth=0.4, alpha=0.6)
    axs[0].legend(fontsize=7)
    axs[0].figure.suptitle(f"PES trade-off ({r.evaluations} designs scored, {num(r.cpu_seconds)} CPU s)", fontsize=10)
    return axs[0].figure


def plot_rules_layer(choice: Any, ax: Any = None) -> Any:
    """The boundary layer ``+/- phi`` on the predicted distribution of ``S`` (a :class:`~dvsc.pipeline.rules.PhiChoice`).

    Parameters
    ----------
    choice : PhiChoice
    ax : Axes, optional

    Returns
    -------
    matplotlib.figure.Figure

    Raises
    ------
    AttributeError
        ``choice`` is not a PhiChoice (no ``stats``).

    Examples
    --------
    >>> from dvsc.pipeline.hyperplanes import dvsc_parameters
    >>> from dvsc.pipeline.rules import PhiChoice, SlidingStatistics, layer_check
    >>> st = SlidingStatistics(1.0, 1.0, 0.0, np.zeros(0), np.zeros(0))
    >>> c = PhiChoice(4.0, dvsc_parameters(alpha=-0.5, dt=1e-4, phi=4.0), st, layer_check(4.0, st), "sigmas", 4.0)
    >>> len(plot_rules_layer(c).axes[0].get_lines()) >= 1
    True
    """
    a = _axes(ax, 1, (7.0, 4.0))
    st = choice.stats
    s, r = st.sigma_random, st.rro_waveform if st.rro_waveform.size else np.zeros(1)
    top = max(1.5 * choice.phi, float(np.max(np.abs(r))) + 5.0 * s)
    x = np.linspace(-top, top, 801)
    if s > 0:
        dens = np.mean(np.exp(-0.5 * ((x[:, None] - r[None, :]) / s) ** 2), axis=1) / (s * math.sqrt(2 * math.pi))
        a.plot(x, dens, color=BLUE, label=f"predicted density of S (sigma_S = {num(st.sigma_S)})")
    else:
        a.hist(r, bins=60, density=True, color=BLUE, alpha=0.6, label="RRO part of S")
    a.axvspan(-choice.phi, choice.phi, color="0.85", alpha=0.6,
              label=f"boundary layer +/- phi = {num(choice.phi)} ({num(choice.layer_sigmas)} sigma_S)")
    a.set_xlabel("sliding variable S")
    a.set_ylabel("probability density")
    a.set_title(f"Boundary layer from the noise: S inside {percent(100.0 * choice.check.fraction_inside, 5)} "
                "of the time", fontsize=10)
    a.legend(fontsize=8)
    a.grid(True, linewidth=0.4, alpha=0.6)
    return a.figure
