"""Drawings of the dual-stage results (issue 17): ``plot_dual_<kind>``.

The results are read by their attributes (this layer does not import :mod:`dvsc.pipeline`'s
dual-stage modules' callers): a :class:`~dvsc.pipeline.dual_design.DualStageDesign` (``nominal``
analyses with the PES spectrum, ``responses``, ``family``, ``simulations``), a
:class:`~dvsc.pipeline.dual_sim.DualSimulation` and a :class:`~dvsc.pipeline.dual_design.DualSweep`.
With ``ax=None`` a function draws on a new pyplot figure; with axes it draws there; either way it
returns the figure.

* :func:`plot_dual_pes`: the PES spectrum (random part) of the DVSC and the baseline and their
  cumulative 3-sigma (RRO lines included), in % of the track pitch when it is known;
* :func:`plot_dual_sensitivity`: ``|S|`` (and ``|T|``) of both, and the two paths of the loop broken
  at the sensor, ``|P_v K_v|`` and ``|P_p K_p|``, whose crossing shows where the PZT takes over;
* :func:`plot_dual_stroke`: the PZT displacement of the stroke-limited runs against ``+-stroke``
  (a window of the run, and the distribution of ``|y_p| / stroke`` with the linear model's demand);
* :func:`plot_dual_family`: 3-sigma PES of both on every member;
* :func:`plot_dual_sweep`: a heat map of one figure over target crossover x PZT weight;
* :func:`plot_dual_design` (``DualStageDesign.plot(figure=...)``) and :func:`plot_dual_simulation`
  dispatch to these.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np

from .._format import num, percent, quantity
from ._panels import figure_axes, pes_panels

__all__ = ["plot_dual_pes", "plot_dual_sensitivity", "plot_dual_stroke", "plot_dual_family", "plot_dual_sweep",
           "plot_dual_design", "plot_dual_simulation", "DUAL_COLORS", "DUAL_FIGURES"]

#: DVSC, then the baseline.
DUAL_COLORS = ("#0000cc", "#d95f02", "#1b9e77", "#7570b3")
#: The figures :func:`plot_dual_design` draws.
DUAL_FIGURES = ("pes", "sensitivity", "stroke", "family")
#: |S|, |L| below this level (dB) are not drawn: integrators put them at -200 dB near 0 Hz
FLOOR_DB = -80.0
#: Steps of the stroke-limited run drawn as a time series (~0.1 s at 25 us: a few spindle revolutions)
WINDOW_STEPS = 4000
#: Bins of the displacement histogram
HIST_BINS = 60
GREY, RED = "0.35", "#cc0000"


_axes = figure_axes


def _db(x: Any) -> np.ndarray:
    return 20 * np.log10(np.maximum(np.abs(np.asarray(x)), 1e-300))


def _names(design: Any) -> list[str]:
    return list(design.nominal)


def _scale(design: Any) -> tuple[float, str]:
    """Factor and unit of the PES axes: % of the track pitch when known."""
    a = next(iter(design.nominal.values()))
    pes = getattr(a, "pes", None)
    pitch = getattr(pes, "track_pitch", None)
    if pitch:
        return 100.0 / pitch, "% track"
    unit = getattr(getattr(design, "plant", None), "output_unit", None) or "output units"
    return 1.0, unit


def plot_dual_pes(design: Any, ax: Any = None) -> Any:
    """PES spectrum and cumulative 3-sigma of the dual-stage DVSC and the baseline (nominal plant).

    Parameters
    ----------
    design : DualStageDesign
        ``nominal[c].pes`` with its spectrum.
    ax : array of two Axes, optional

    Returns
    -------
    matplotlib.figure.Figure

    Examples
    --------
    >>> from types import SimpleNamespace as NS
    >>> f = np.geomspace(1.0, 2e4, 50)
    >>> pa = NS(freq_hz=f, psd=1e-6 / (1 + f / 1e3), cumulative_three_sigma=np.linspace(0, 0.05, 50), track_pitch=0.1)
    >>> d = NS(nominal={"DVSC": NS(stable=True, pes=pa, three_sigma_percent=5.0)}, plant=NS(output_unit="um"))
    >>> plot_dual_pes(d).axes[1].get_ylabel()
    'cumulative 3-sigma PES (% track)'
    """
    axes = _axes(ax, nrows=2, figsize=(7.5, 6.5))
    k, unit = _scale(design)
    curves = [(c, DUAL_COLORS[i % len(DUAL_COLORS)], design.nominal[c].pes) for i, c in enumerate(_names(design))
              if design.nominal[c].stable and design.nominal[c].pes is not None
              and np.size(design.nominal[c].pes.freq_hz) > 0]
    pes_panels(axes, curves, k, unit, floor=1e-8)
    axes[1].set_ylabel(f"cumulative 3-sigma PES ({unit})")
    axes[0].set_title("Dual stage, nominal plant: PES spectrum (random part) and cumulative 3-sigma (RRO included)",
                      fontsize=9)
    return axes[0].figure


def plot_dual_sensitivity(design: Any, ax: Any = None) -> Any:
    """``|S|``, ``|T|`` and the loop's two paths ``|P_v K_v|``, ``|P_p K_p|`` of both controllers (nominal).

    Parameters
    ----------
    design : DualStageDesign
        ``responses[c]`` (:class:`~dvsc.analysis.mimo.DualResponses`) and ``nominal[c]`` (crossovers).
    ax : array of two Axes, optional

    Returns
    -------
    matplotlib.figure.Figure

    Examples
    --------
    >>> from types import SimpleNamespace as NS
    >>> f = np.geomspace(10.0, 2e4, 40)
    >>> L = 2e3 / (1j * f)
    >>> r = NS(freq_hz=f, S=1 / (1 + L), T=L / (1 + L), L_vcm=L / 2, L_pzt=L / 2, stable=True)
    >>> d = NS(nominal={"DVSC": NS(stable=True, crossover_hz=2e3, peak_sensitivity_db=1.0)}, responses={"DVSC": r})
    >>> plot_dual_sensitivity(d).axes[0].get_ylabel()
    '|S|, |T| (dB)'
    """
    axes = _axes(ax, nrows=2, figsize=(7.5, 6.5))
    for i, c in enumerate(_names(design)):
        r, a, col = design.responses[c], design.nominal[c], DUAL_COLORS[i % len(DUAL_COLORS)]
        tag = "" if r.stable else " (UNSTABLE)"
        pk = "" if a.peak_sensitivity_db is None else f", peak {num(a.peak_sensitivity_db)} dB"
        axes[0].semilogx(r.freq_hz, _db(r.S), color=col, linewidth=1.4, label=f"|S| {c}{tag}{pk}")
        axes[0].semilogx(r.freq_hz, _db(r.T), color=col, linewidth=0.8, linestyle="--", label=f"|T| {c}")
        axes[1].semilogx(r.freq_hz, _db(r.L_vcm), color=col, linewidth=1.3, label=f"|P_v K_v| {c} (VCM path)")
        axes[1].semilogx(r.freq_hz, _db(r.L_pzt), color=col, linewidth=1.0, linestyle=":",
                         label=f"|P_p K_p| {c} (PZT path)")
        if a.stable and a.crossover_hz:
            axes[0].axvline(a.crossover_hz, color=col, linewidth=0.6, linestyle=":")
    for a in axes:
        a.axhline(0.0, color=GREY, linewidth=0.6)
        a.set_ylim(bottom=max(a.get_ylim()[0], FLOOR_DB))
        a.grid(True, which="both", linewidth=0.3, alpha=0.6)
        a.legend(fontsize=7, ncol=2)
    axes[0].set_ylabel("|S|, |T| (dB)")
    axes[1].set_ylabel("loop paths at the sensor (dB)")
    axes[1].set_xlabel("Frequency (Hz)")
    axes[0].set_title("Dual stage, nominal plant: sensitivity from output disturbance to PES (dotted: crossover)",
                      fontsize=9)
    return axes[0].figure


def _sims(obj: Any) -> dict:
    if isinstance(obj, dict):
        return obj
    if hasattr(obj, "simulations"):
        return dict(obj.simulations)
    if hasattr(obj, "runs"):
        return {f"{r.controller} ({m})": r for m, r in zip(obj.members, obj.runs)}
    return {getattr(obj, "controller", "run"): obj}


def plot_dual_stroke(sims: Any, ax: Any = None, *, ts: float | None = None, window: int = WINDOW_STEPS) -> Any:
    """The PZT displacement of stroke-limited runs against ``+-stroke`` (module docstring).

    Parameters
    ----------
    sims : DualStageDesign, DualSimulationRun, dict of DualSimulation or one DualSimulation
    ax : array of two Axes, optional
    ts : float, optional
        Sample time (s) for a time axis (default: steps).
    window : int
        Steps drawn in the top axes.

    Returns
    -------
    matplotlib.figure.Figure

    Examples
    --------
    >>> from types import SimpleNamespace as NS
    >>> y = 0.05 * np.sin(np.arange(500) / 20)
    >>> s = NS(controller="DVSC", stroke=0.04, pzt=np.clip(y, -0.04, 0.04), pzt_demand=y, fraction_at_limit=0.2,
    ...        worst_excursion=1.25)
    >>> plot_dual_stroke(s).axes[1].get_xlabel()
    'PZT displacement / stroke'
    """
    axes = _axes(ax, nrows=2, figsize=(7.5, 6.5))
    runs = _sims(sims)
    if ts is None and hasattr(sims, "plant") and getattr(sims, "plant", None) is not None:
        ts = getattr(sims.plant, "ts", None)
    stroke = None
    for i, (c, r) in enumerate(runs.items()):
        col = DUAL_COLORS[i % len(DUAL_COLORS)]
        y = np.asarray(r.pzt)
        n = min(int(window), y.size)
        t = np.arange(n) * (ts * 1e3 if ts else 1.0)
        ex = "-" if r.worst_excursion is None else percent(100 * r.worst_excursion)
        axes[0].plot(t, y[:n], color=col, linewidth=0.7,
                     label=f"{c}: {percent(100 * r.fraction_at_limit)} of the time at the limit, worst demand {ex}")
        stroke = r.stroke if r.stroke is not None else stroke
        if r.stroke:
            bins = np.linspace(-1.5, 1.5, HIST_BINS + 1)
            axes[1].hist(np.asarray(r.pzt_demand) / r.stroke, bins=bins, color=col, histtype="step", linestyle=":",
                         linewidth=1.0, density=True, label=f"{c}: the linear model's demand")
            axes[1].hist(y / r.stroke, bins=bins, color=col, histtype="step", linewidth=1.3, density=True,
                         label=f"{c}: displacement (end stop)")
    if stroke:
        for sign in (1.0, -1.0):
            axes[0].axhline(sign * stroke, color=RED, linewidth=0.8)
            axes[1].axvline(sign, color=RED, linewidth=0.8)
    axes[0].set_xlabel("time (ms)" if ts else "step")
    axes[0].set_ylabel("PZT displacement")
    axes[1].set_xlabel("PZT displacement / stroke")
    axes[1].set_ylabel("density")
    axes[0].set_title("Stroke-limited track following: PZT displacement (red: the stroke)", fontsize=9)
    for a in axes:
        a.grid(True, linewidth=0.3, alpha=0.6)
        a.legend(fontsize=7)
    return axes[0].figure


def plot_dual_family(design: Any, ax: Any = None) -> Any:
    """3-sigma PES of both controllers on every family member (unstable members marked).

    Parameters
    ----------
    design : DualStageDesign
        With a ``family``.
    ax : Axes, optional

    Returns
    -------
    matplotlib.figure.Figure

    Examples
    --------
    >>> from types import SimpleNamespace as NS
    >>> rows = (NS(stable=True, three_sigma=0.006), NS(stable=False, three_sigma=math.inf))
    >>> fam = NS(controllers=("DVSC",), members=("a", "b"), rows={"DVSC": rows}, n_stable={"DVSC": 1})
    >>> d = NS(family=fam, nominal={"DVSC": NS(pes=NS(track_pitch=0.1))})
    >>> plot_dual_family(d).axes[0].get_ylabel()
    '3-sigma PES (% track)'
    """
    ax = _axes(ax, figsize=(8.0, 4.8))
    fam = design.family
    k, unit = _scale(design)
    n, m = len(fam.members), len(fam.controllers)
    width = 0.8 / max(m, 1)
    for i, c in enumerate(fam.controllers):
        x = np.arange(n) + (i - (m - 1) / 2) * width
        vals = [r.three_sigma * k if r.stable else 0.0 for r in fam.rows[c]]
        ax.bar(x, vals, width, color=DUAL_COLORS[i % len(DUAL_COLORS)], label=f"{c}: {fam.n_stable[c]}/{n} stable")
        for xi, r in zip(x, fam.rows[c]):
            if not r.stable:
                ax.text(xi, 0, "unstable", rotation=90, ha="center", va="bottom", fontsize=6, color=RED)
    ax.set_xticks(range(n))
    ax.set_xticklabels(fam.members, rotation=60, ha="right", fontsize=7)
    ax.set_ylabel(f"3-sigma PES ({unit})")
    ax.set_title("Analytic 3-sigma PES on every member of the family (the nominal designs)", fontsize=9)
    ax.grid(True, axis="y", linewidth=0.4, alpha=0.6)
    ax.legend(fontsize=7)
    return ax.figure


#: Titles and units of the sweep fields.
SWEEP_TITLES = {"pes_percent": ("3-sigma PES", "% track"), "three_sigma": ("3-sigma PES", "output units"),
                "crossover_hz": ("crossover at the sensor", "Hz"), "pm_deg": ("phase margin", "deg"),
                "gm_db": ("gain margin", "dB"), "peak_sensitivity_db": ("peak |S|", "dB"),
                "stroke_fraction": ("PZT 3-sigma / stroke", "")}


def plot_dual_sweep(sweep: Any, ax: Any = None, *, field: str = "pes_percent") -> Any:
    """One figure of a :class:`~dvsc.pipeline.dual_design.DualSweep` as a heat map (cells labelled).

    Parameters
    ----------
    sweep : DualSweep
    ax : Axes, optional
    field : str
        A key of :data:`SWEEP_TITLES`.

    Returns
    -------
    matplotlib.figure.Figure

    Raises
    ------
    ValueError
        An unknown field.

    Examples
    --------
    >>> from types import SimpleNamespace as NS
    >>> s = NS(crossover_hz=(2e3, 3e3), pzt_weight=(0.1,), table={"pes_percent": [[6.5], [None]],
    ...        "feasible": [[True], [None]]})
    >>> plot_dual_sweep(s).axes[0].get_xlabel()
    'PZT weight (relative)'
    """
    if field not in SWEEP_TITLES:
        raise ValueError(f"field must be one of {', '.join(SWEEP_TITLES)}; got {field!r}")
    ax = _axes(ax, figsize=(6.5, 4.4))
    vals = np.array([[np.nan if v is None else float(v) for v in row] for row in sweep.table[field]], float)
    im = ax.imshow(vals, origin="lower", aspect="auto", cmap="viridis")
    ax.figure.colorbar(im, ax=ax)
    feas = sweep.table.get("feasible")
    for i in range(vals.shape[0]):
        for j in range(vals.shape[1]):
            ok = feas is None or feas[i][j]
            text = "no design" if np.isnan(vals[i, j]) else num(vals[i, j]) + ("" if ok else " *")
            ax.text(j, i, text, ha="center", va="center", fontsize=7, color="white" if np.isnan(vals[i, j]) else "k",
                    bbox={"facecolor": "white", "alpha": 0.6, "linewidth": 0} if not np.isnan(vals[i, j]) else None)
    ax.set_xticks(range(len(sweep.pzt_weight)))
    ax.set_xticklabels([num(x) for x in sweep.pzt_weight])
    ax.set_yticks(range(len(sweep.crossover_hz)))
    ax.set_yticklabels([quantity(x, "Hz") for x in sweep.crossover_hz])
    ax.set_xlabel("PZT weight (relative)")
    ax.set_ylabel("target crossover")
    title, unit = SWEEP_TITLES[field]
    ax.set_title(f"Dual-stage DVSC: {title}" + (f" ({unit})" if unit else "") + "; * misses a floor or the stroke",
                 fontsize=9)
    return ax.figure


def plot_dual_design(design: Any, ax: Any = None, *, figure: str = "pes") -> Any:
    """One figure of a :class:`~dvsc.pipeline.dual_design.DualStageDesign` (:data:`DUAL_FIGURES`).

    Parameters
    ----------
    design : DualStageDesign
    ax : Axes or array of Axes, optional
    figure : {"pes", "sensitivity", "stroke", "family"}

    Returns
    -------
    matplotlib.figure.Figure

    Raises
    ------
    ValueError
        An unknown figure.

    Examples
    --------
    >>> plot_dual_design(None, figure="bode")
    Traceback (most recent call last):
    ...
    ValueError: figure must be one of pes, sensitivity, stroke, family; got 'bode'
    """
    draw = {"pes": plot_dual_pes, "sensitivity": plot_dual_sensitivity, "stroke": plot_dual_stroke,
            "family": plot_dual_family}
    if figure not in draw:
        raise ValueError(f"figure must be one of {', '.join(DUAL_FIGURES)}; got {figure!r}")
    return draw[figure](design, ax=ax)


def plot_dual_simulation(sim: Any, ax: Any = None, **options: Any) -> Any:
    """A stroke-limited run (:class:`~dvsc.pipeline.dual_sim.DualSimulation`): :func:`plot_dual_stroke`.

    Parameters
    ----------
    sim : DualSimulation
    ax : array of two Axes, optional
    **options
        ``ts``, ``window``.

    Returns
    -------
    matplotlib.figure.Figure
    """
    return plot_dual_stroke(sim, ax=ax, **options)
