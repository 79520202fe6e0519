"""Drawings of the design-file commands' results (:mod:`dvsc.project`): ``plot_project_<kind>``.

Called through :mod:`dvsc._plotting` by the results' ``.plot()`` and by the
output writers of :mod:`dvsc.project.output`. The results are read by their
attributes (this layer does not import :mod:`dvsc.project`, which sits above
it). With ``ax=None`` a function draws on a new pyplot figure (so
``plt.savefig`` sees it); with an axis (or the axes of a figure made by
:func:`dvsc.report.primitives.new_figure`) it draws there; either way it
returns the figure.

Readable figures (issue 15.7): legends in one precision (:mod:`dvsc._format`),
the control effort with the plant's input unit, plant-family members by name,
and sweep heat maps with titles in words, a perceptual colour scale whose
limits are never stretched over a meaningless range (:data:`MIN_SPAN`), and
cell labels whose colour follows the cell's brightness.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np

from .._format import num, quantity
from ._panels import figure_axes, pes_panels
from .primitives import sigma_plot, sliding_plot, time_plot

__all__ = ["plot_project_design", "plot_project_simulation", "plot_project_sweep", "plot_project_servo",
           "plot_project_servo_runs",
           "heatmap_limits", "text_color", "MIN_SPAN"]

#: Smallest colour-scale span per unit: a sweep whose values differ by 0.03 dB is shown as one colour,
#: not as the full scale. dB and degrees: a few units are the smallest difference a designer acts on;
#: rad/s and s are drawn on a log scale, where 0.1 decade (26 %) is the smallest span.
MIN_SPAN = {"dB": 3.0, "deg": 5.0, "rad/s": 0.1, "s": 0.1}
#: Units whose heat map is on a log10 scale.
LOG_UNITS = ("rad/s", "s")
#: Relative luminance above which a cell's label is black (else white): at L = 0.179 black and
#: white text have equal WCAG contrast, (L + 0.05) / 0.05 = 1.05 / (L + 0.05).
LIGHT_CELL = 0.179
#: Colours: nominal / stable, unstable / failed, reference lines.
BLUE, RED, GREY = "#0000cc", "#cc0000", "0.35"
#: The servo loop figures show frequencies from this fraction of Nyquist (four decades: from ~2 Hz at 40 kHz)
#: and levels above this floor (dB): a servo engineer reads the loop there.
SERVO_DECADES, SERVO_FLOOR_DB = 1e-4, -100.0
#: One colour per controller of the servo figures (DVSC first, then the baseline).
CONTROLLER_COLORS = ("#0000cc", "#d95f02", "#1b9e77", "#7570b3")


def _axes(ax: Any, nrows: int = 1, figsize: tuple[float, float] = (7.0, 4.5)) -> Any:
    return figure_axes(ax, nrows, figsize, sharex=nrows > 1)


def _first(ax: Any) -> Any:
    return ax[0] if isinstance(ax, (list, tuple, np.ndarray)) else ax


# ----------------------------------------------------------------------------
# design
# ----------------------------------------------------------------------------
def _label(a: Any) -> str:
    return "" if a.rho is None else f", rho = {num(a.rho)}"


def plot_project_design(run: Any, ax: Any = None, *, figure: str = "loops") -> Any:
    """One figure of a ``dvsc design`` run.

    Parameters
    ----------
    run : DesignRun
    ax : Axes, optional
    figure : {"loops", "recovery", "sensitivity", "autorho", "robustness"}
        Target and compensator loops, the recovery error E_o (eq. 4.7), the sensitivity
        S = 1/(1 + G K), the auto-rho search, or the plant family's peak sensitivity per member.

    Returns
    -------
    matplotlib.figure.Figure

    Examples
    --------
    >>> from types import SimpleNamespace as NS
    >>> w = np.logspace(0, 3, 30)
    >>> rec = NS(compensator=NS(sigma_loop=100 / w, sigma_S=np.ones(30)), sigma_E=0.1 / w)
    >>> run = NS(omega=w, target=NS(loop=NS(sigma_loop=110 / w), crossover=110.0), check=NS(plant=NS(ts=1e-3)),
    ...          analyses=(NS(rho=1e4, recovery=rec),), spec=NS(name="demo"))
    >>> fig = plot_project_design(run)
    >>> [t.get_text() for t in fig.axes[0].get_legend().get_texts()][:2]
    ['target loop C Phi H', 'compensator loop G K, rho = 1e4']
    """
    ax = _axes(ax)
    w = run.omega
    nyq = math.pi / run.check.plant.ts
    nyq_line = nyq if w[-1] >= 0.999 * nyq else None
    if figure == "loops":
        curves = [{"omega": w, "sv": run.target.loop.sigma_loop, "label": "target loop C Phi H", "linewidth": 2.2,
                   "color": "k"}]
        curves += [{"omega": w, "sv": a.recovery.compensator.sigma_loop, "label": "compensator loop G K" + _label(a)}
                   for a in run.analyses]
        marks = [(run.target.crossover, f"target crossover {quantity(run.target.crossover, 'rad/s')}")] \
            if run.target.crossover else []
        sigma_plot(curves, ax=ax, nyquist=nyq_line, marks=marks, title=f"{run.spec.name}: target and compensator loops")
    elif figure == "recovery":
        sigma_plot([{"omega": w, "sv": a.recovery.sigma_E, "label": "E_o" + _label(a)} for a in run.analyses], ax=ax,
                   nyquist=nyq_line, title="Recovery error E_o = C Phi H - G K (eq. 4.7)")
    elif figure == "sensitivity":
        sigma_plot([{"omega": w, "sv": a.recovery.compensator.sigma_S, "label": "S" + _label(a)} for a in run.analyses],
                   ax=ax, nyquist=nyq_line, title="Sensitivity S = 1/(1 + G K)")
    elif figure == "autorho":
        from .draw_pipeline import plot_auto_rho

        plot_auto_rho(run.auto, ax=ax)
    elif figure == "robustness":
        _family(run.robustness, ax)
    else:
        raise ValueError(f"figure must be loops, recovery, sensitivity, autorho or robustness; got {figure!r}")
    return ax.figure


def _family(f: Any, ax: Any) -> None:
    """Peak sensitivity per member, by name; unstable members in red with their spectral radius."""
    names = [m.name for m in f.members]
    vals = [m.peak_sensitivity_db if (m.stable and m.peak_sensitivity_db is not None) else 0.0 for m in f.members]
    ax.bar(range(len(vals)), vals, color=[BLUE if m.stable else RED for m in f.members])
    for i, m in enumerate(f.members):
        if not m.stable:
            ax.text(i, 0, "unstable", rotation=90, ha="center", va="bottom", fontsize=7, color=RED)
    ax.set_xticks(range(len(vals)))
    ax.set_xticklabels(names, rotation=60 if len(names) > 4 else 0, ha="right" if len(names) > 4 else "center",
                       fontsize=7 if len(names) > 8 else 8)
    ax.set_ylabel("peak sensitivity max|S| (dB)")
    ns = sum(m.stable for m in f.members)
    ax.set_title(f"Plant family: {ns} of {len(names)} members stable; worst: {f.worst_member} ({f.worst_reason})",
                 fontsize=9)
    ax.grid(True, axis="y", linewidth=0.4, alpha=0.6)


# ----------------------------------------------------------------------------
# servo: DVSC next to the baseline
# ----------------------------------------------------------------------------
def plot_project_servo(run: Any, ax: Any = None, *, figure: str = "sensitivity") -> Any:
    """One servo figure of a ``dvsc design`` run: every controller (DVSC and the baseline) on the same axes.

    Parameters
    ----------
    run : DesignRun
        With ``run.servo`` (a ServoDesign).
    ax : Axes or array of two Axes, optional
    figure : {"sensitivity", "pes", "family"}
        ``|S|`` and ``|T|`` (top) and ``|KS|`` (bottom) of the nominal loops; the PES spectrum with its
        cumulative 3-sigma; the 3-sigma PES of every family member (unstable members marked).

    Returns
    -------
    matplotlib.figure.Figure

    Examples
    --------
    >>> from types import SimpleNamespace as NS
    >>> f = np.linspace(1.0, 500.0, 40)
    >>> lf = NS(omega=2 * np.pi * f, S=f / (f + 50j), T=50j / (f + 50j), KS=np.ones(40), stable=True)
    >>> ev = NS(stable=True, three_sigma=0.1, three_sigma_percent=None, crossover_hz=50.0, phase_margin_deg=45.0,
    ...         pes=None, simulated_three_sigma=None, member="nominal")
    >>> sv = NS(names=("DVSC",), functions={"DVSC": lf}, nominal={"DVSC": ev}, setup=NS(unit="um", track_pitch=None),
    ...         plant={"ts": 1e-3})
    >>> fig = plot_project_servo(NS(servo=sv, spec=NS(name="demo")))
    >>> fig.axes[0].get_ylabel()
    '|S|, |T| (dB)'
    """
    sv = run.servo
    if figure == "sensitivity":
        axes = _axes(ax, nrows=2, figsize=(7.5, 6.5))
        for i, c in enumerate(sv.names):
            lf, col = sv.functions[c], CONTROLLER_COLORS[i % len(CONTROLLER_COLORS)]
            f = lf.omega / (2 * math.pi)
            e = sv.nominal[c]
            tag = "" if lf.stable else " (UNSTABLE)"
            axes[0].semilogx(f, _db(lf.S), color=col, linewidth=1.4, label=f"|S| {c}{tag}")
            axes[0].semilogx(f, _db(lf.T), color=col, linewidth=0.9, linestyle="--", label=f"|T| {c}")
            axes[1].semilogx(f, _db(lf.KS), color=col, linewidth=1.2, label=f"|KS| {c}")
            if e.stable and e.crossover_hz:
                axes[0].axvline(e.crossover_hz, color=col, linewidth=0.6, linestyle=":")
        axes[0].axhline(0.0, color=GREY, linewidth=0.6)
        nyq = 0.5 / sv.plant["ts"]
        axes[0].set_xlim(nyq * SERVO_DECADES, nyq)  # integrators put |S| at -300 dB near 0 Hz: not informative
        axes[0].set_ylim(bottom=max(axes[0].get_ylim()[0], SERVO_FLOOR_DB))
        axes[1].set_ylim(bottom=max(axes[1].get_ylim()[0], SERVO_FLOOR_DB))
        axes[0].set_ylabel("|S|, |T| (dB)")
        axes[1].set_ylabel("|KS| (dB, input / output unit)")
        axes[1].set_xlabel("Frequency (Hz)")
        axes[0].set_title(f"{run.spec.name}: nominal loops as implemented (dotted: first gain crossover)", fontsize=9)
        for a in axes:
            a.grid(True, which="both", linewidth=0.3, alpha=0.6)
            a.legend(fontsize=7, ncol=2)
        return axes[0].figure
    if figure == "pes":
        axes = _axes(ax, nrows=2, figsize=(7.5, 6.5))
        scale, unit = _pitch(sv)
        curves = [(c, CONTROLLER_COLORS[i % len(CONTROLLER_COLORS)], sv.nominal[c].pes)
                  for i, c in enumerate(sv.names) if sv.nominal[c].pes is not None and sv.nominal[c].stable
                  and sv.nominal[c].pes.freq_hz.size > 0]
        pes_panels(axes, curves, scale, unit, floor=1e-9, suffix=" (models)")
        axes[1].set_ylabel(f"cumulative 3-sigma ({unit})")
        axes[0].set_title("PES spectrum of the random part and cumulative 3-sigma (RRO lines included)", fontsize=9)
        return axes[0].figure
    if figure == "family":
        ax = _axes(ax, figsize=(8.0, 4.8))
        fam = sv.family
        scale, unit = _pitch(sv)
        n, k = len(fam.members), len(sv.names)
        width = 0.8 / k
        for i, c in enumerate(sv.names):
            rows = fam.rows[c]
            x = np.arange(n) + (i - (k - 1) / 2) * width
            vals = [r.three_sigma * scale if r.stable else 0.0 for r in rows]
            ax.bar(x, vals, width, color=CONTROLLER_COLORS[i % len(CONTROLLER_COLORS)],
                   label=f"{c}: {fam.n_stable[c]}/{n} stable")
            for xi, r in zip(x, rows):
                if not r.stable:
                    ax.text(xi, 0, "unstable", rotation=90, ha="center", va="bottom", fontsize=6, color=RED)
        ax.set_xticks(range(n))
        ax.set_xticklabels(fam.members, rotation=70, ha="right", fontsize=6 if n > 8 else 8)
        ax.set_ylabel(f"analytic 3-sigma PES ({unit})")
        ax.set_title("3-sigma PES of every plant of the family (the controllers are the nominal designs)", fontsize=9)
        ax.grid(True, axis="y", linewidth=0.4, alpha=0.6)
        ax.legend(fontsize=7)
        return ax.figure
    raise ValueError(f"figure must be sensitivity, pes or family; got {figure!r}")


def plot_project_servo_runs(sim: Any, ax: Any = None, *, scenario: str) -> Any:
    """A track-following scenario of ``dvsc simulate``: the PES (top) and the control (bottom) of every controller.

    Parameters
    ----------
    sim : SimulationRun
        With ``servo_runs``.
    ax : array of two Axes, optional
    scenario : str
        The scenario's name.

    Returns
    -------
    matplotlib.figure.Figure

    Examples
    --------
    >>> from types import SimpleNamespace as NS
    >>> t = np.arange(100) * 1e-3
    >>> res = NS(t=t, pes=np.sin(t), u=np.cos(t))
    >>> r = NS(scenario="tf", kind="track-following", controller="PID", metrics={"three_sigma_pes": 2.0}, unit="um",
    ...        result=res)
    >>> fig = plot_project_servo_runs(NS(servo_runs=(r,), input_unit="A"), scenario="tf")
    >>> fig.axes[1].get_ylabel()
    'Control u (A)'
    """
    runs = [r for r in sim.servo_runs if r.scenario == scenario and r.kind == "track-following"]
    axes = _axes(ax, nrows=2, figsize=(7.5, 6.0))
    for i, r in enumerate(runs):
        col = CONTROLLER_COLORS[i % len(CONTROLLER_COLORS)]
        t = np.asarray(r.result.t) * 1e3
        lab = f"{r.controller}: 3-sigma {num(r.metrics['three_sigma_pes'])} {r.unit}"
        axes[0].plot(t, -np.asarray(r.result.pes), color=col, linewidth=0.6, alpha=0.85, label=lab)
        axes[1].plot(t, r.result.u, color=col, linewidth=0.6, alpha=0.85, label=r.controller)
    unit = getattr(sim, "input_unit", None)
    axes[0].set_ylabel(f"PES y_m - r ({runs[0].unit if runs else ''})")
    axes[1].set_ylabel(f"Control u ({unit})" if unit else "Control u (input units)")
    axes[1].set_xlabel("Time (ms)")
    axes[0].set_title(f"{scenario}: the same disturbance samples for every controller", fontsize=9)
    for a in axes:
        a.grid(True, linewidth=0.3, alpha=0.6)
        a.legend(fontsize=7)
    return axes[0].figure


def _db(x: Any) -> np.ndarray:
    return 20 * np.log10(np.maximum(np.abs(np.asarray(x)), 1e-300))


def _pitch(sv: Any) -> tuple[float, str]:
    """Scale and unit of PES figures: % of track pitch when known, else the output unit."""
    p = sv.setup.track_pitch
    return (100.0 / p, "% track") if p else (1.0, sv.setup.unit)


# ----------------------------------------------------------------------------
# simulate
# ----------------------------------------------------------------------------
def plot_project_simulation(sim: Any, ax: Any = None, *, scenario: int | str = 0) -> Any:
    """One scenario: position and set point, control effort (with its unit), sliding function and layer.

    Parameters
    ----------
    sim : SimulationRun
    ax : array of three Axes, optional
    scenario : int or str
        Index or name of the scenario.

    Returns
    -------
    matplotlib.figure.Figure

    Examples
    --------
    >>> from types import SimpleNamespace as NS
    >>> t = np.arange(50) * 1e-3
    >>> res = NS(t=t, y=1 - np.exp(-50 * t), r=np.ones(50), u=np.exp(-50 * t), s_hat=np.zeros(50), phi=1e-3)
    >>> run = NS(result=res, scale=1.0, unit="m", scenario=NS(name="step"), metrics={"settling_time": 0.02})
    >>> fig = plot_project_simulation(NS(runs=(run,), input_unit="N"))
    >>> fig.axes[1].get_ylabel()
    'Control u (N)'
    """
    runs = list(sim.runs)
    r = next(x for x in runs if x.scenario.name == scenario) if isinstance(scenario, str) else runs[scenario]
    axes = _axes(ax, nrows=3, figsize=(7.0, 8.0))
    res, scale = r.result, r.scale
    unit = getattr(sim, "input_unit", None)
    st = r.metrics.get("settling_time") if isinstance(getattr(r, "metrics", None), dict) else None
    vl = [(st * 1e3, f"settled at {quantity(st, 's')}")] if st is not None and math.isfinite(st) else []
    time_plot([{"t": res.t, "y": res.y * scale, "label": "output y"},
               {"t": res.t, "y": res.r * scale, "label": "set point", "linestyle": "--"}],
              ax=axes[0], ylabel=f"Position ({r.unit})", title=r.scenario.name, vlines=vl)
    time_plot([{"t": res.t, "y": res.u, "label": "u"}], ax=axes[1], ylabel=f"Control u ({unit})" if unit else
              "Control u (input units)")
    big = bool(np.max(np.abs(res.s_hat), initial=0.0) > 10 * res.phi)
    sliding_plot(res.t, res.s_hat, res.phi, ax=axes[2], symlog=big)
    for a in axes:
        a.set_xlim(0.0, float(res.t[-1]) * 1e3)  # the whole horizon the metrics are computed on
    return axes[0].figure


# ----------------------------------------------------------------------------
# sweep
# ----------------------------------------------------------------------------
def heatmap_limits(values: Any, unit: str) -> tuple[float, float, bool]:
    """``(low, high, log)`` of a heat map's colour scale: the data range, widened to :data:`MIN_SPAN`.

    Parameters
    ----------
    values : array_like
        The finite cell values.
    unit : str
        Their unit (``dB``, ``deg``, ``rad/s``, ``s``); rad/s and s are on a log10 scale.

    Returns
    -------
    (float, float, bool)
        Limits (in log10 units when ``log``) and whether the scale is logarithmic.

    Examples
    --------
    >>> heatmap_limits([-18.90, -18.87], "dB")
    (-20.385, -17.385, False)
    >>> heatmap_limits([-30.0, -10.0], "dB")
    (-30.0, -10.0, False)
    """
    v = np.asarray(values, float)
    log = unit in LOG_UNITS and v.size > 0 and bool(np.all(v > 0))
    if log:
        v = np.log10(v)
    if v.size == 0:
        return 0.0, 1.0, log
    lo, hi = float(np.min(v)), float(np.max(v))
    span = MIN_SPAN.get(unit, 0.0) if not log else MIN_SPAN.get(unit, 0.1)
    if hi - lo < span:
        mid = 0.5 * (lo + hi)
        lo, hi = round(mid - span / 2, 12), round(mid + span / 2, 12)
    if hi == lo:
        lo, hi = lo - 0.5, hi + 0.5
    return lo, hi, log


def text_color(rgba: Any) -> str:
    """``"black"`` on a light cell, ``"white"`` on a dark one (relative luminance, sRGB).

    Examples
    --------
    >>> text_color((1.0, 1.0, 0.0, 1.0)), text_color((0.1, 0.0, 0.3, 1.0))
    ('black', 'white')
    """
    def lin(c: float) -> float:
        return c / 12.92 if c <= 0.04045 else ((c + 0.055) / 1.055) ** 2.4

    r, g, b = (lin(float(c)) for c in rgba[:3])
    return "black" if 0.2126 * r + 0.7152 * g + 0.0722 * b > LIGHT_CELL else "white"


def _cell_text(v: float, unit: str) -> str:
    if unit == "s":
        return quantity(v, "s")
    return num(v)


def plot_project_sweep(sw: Any, ax: Any = None, *, field: str = "recovery_error_db") -> Any:
    """Heat map of one sweep column over the alpha x rho grid, every cell labelled.

    Parameters
    ----------
    sw : SweepResult
        With ``alpha``, ``rho``, ``table``, ``failures`` and ``titles`` (field -> (title, unit)).
    ax : Axes, optional
    field : str
        The column (``recovery_error_db``, ``crossover``, ``gain_margin_db``, ``phase_margin_deg``,
        ``peak_sensitivity_db``, ``settling_time``).

    Returns
    -------
    matplotlib.figure.Figure

    Examples
    --------
    >>> from types import SimpleNamespace as NS
    >>> sw = NS(alpha=(-0.9, -0.5), rho=(1e2, 1e4), table={"e": [[-18.9, -18.87], [None, -19.0]]},
    ...         failures={(1, 0): "no design"}, titles={"e": ("Recovery error", "dB")})
    >>> fig = plot_project_sweep(sw, field="e")
    >>> fig.axes[0].get_title(), [t.get_text() for t in fig.axes[0].texts]
    ('Recovery error (dB)', ['-18.9', '-18.9', 'no design', '-19'])
    """
    from matplotlib import colormaps  # matplotlib only when something is drawn (see _axes)
    from matplotlib.colors import LogNorm, Normalize
    from matplotlib.ticker import FuncFormatter

    ax = _axes(ax, figsize=(6.5, 4.4))
    title, unit = getattr(sw, "titles", {}).get(field, (field.replace("_", " "), ""))
    Z = np.array([[np.nan if v is None else float(v) for v in row] for row in sw.table[field]], float)
    finite = Z[np.isfinite(Z)]
    lo, hi, log = heatmap_limits(finite, unit)
    shown = np.where(Z > 0, Z, np.nan) if log else Z
    cmap = colormaps["cividis"].with_extremes(bad="0.92")  # perceptual, readable in grey and by colour-blind readers
    norm = LogNorm(10.0**lo, 10.0**hi) if log else Normalize(lo, hi)
    im = ax.imshow(np.ma.masked_invalid(shown), aspect="auto", origin="lower", cmap=cmap, norm=norm)
    big = max(Z.shape) > 8
    for i in range(Z.shape[0]):
        for j in range(Z.shape[1]):
            if (i, j) in sw.failures:
                txt, color = "no design", "black"
            elif not np.isfinite(Z[i, j]):
                txt, color = ("inf" if np.isinf(Z[i, j]) else "-"), "black"
            else:
                txt, color = _cell_text(Z[i, j], unit), text_color(cmap(norm(shown[i, j])))
            ax.text(j, i, txt, ha="center", va="center", fontsize=6 if big else 8, color=color)
    ax.set_xticks(range(len(sw.rho)), [num(r) for r in sw.rho], fontsize=8)
    ax.set_yticks(range(len(sw.alpha)), [num(a) for a in sw.alpha], fontsize=8)
    ax.set_xlabel("rho (Qd = rho C'C)")
    ax.set_ylabel("alpha (sliding eigenvalue)")
    ax.set_title(f"{title} ({unit})" if unit else title, fontsize=10)
    bar = ax.figure.colorbar(im, ax=ax)
    bar.set_label(unit)
    if log:  # a log scale over less than a decade has no decade ticks: five ticks in the unit instead
        bar.set_ticks(np.geomspace(10.0**lo, 10.0**hi, 5))
        bar.ax.yaxis.set_major_formatter(FuncFormatter(lambda v, _: _cell_text(v, unit)))
        bar.ax.yaxis.set_minor_formatter(FuncFormatter(lambda v, _: ""))
    return ax.figure
