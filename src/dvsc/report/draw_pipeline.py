"""Drawings of :mod:`dvsc.pipeline` results: ``plot_<kind>(obj, ax=None, **options) -> Figure``.

Called through :mod:`dvsc._plotting` by the results' ``.plot()``. With
``ax=None`` each function makes its figure with pyplot (so ``plt.savefig``
sees it); with an axis it draws there and returns ``ax.figure``.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np

from .._format import db, num, quantity
from ..lti.freqresp import sigma
from ._panels import figure_axes
from .primitives import sigma_plot, sliding_plot, time_plot

__all__ = [
    "plot_sampled_plant",
    "plot_plant_diagnostics",
    "plot_target_design",
    "plot_hyperplane_analysis",
    "plot_auto_rho",
    "plot_family",
    "plot_scenario_run",
]

#: Colours: nominal / chosen, failed / unstable, reference lines.
BLUE, RED, GREY = "#0000cc", "#cc0000", "0.35"
#: Points of the default plant frequency grid (5 decades below Nyquist).
PLANT_POINTS = 600


def _axes(ax: Any, nrows: int = 1, figsize: tuple[float, float] = (7.0, 4.5)) -> Any:
    return figure_axes(ax, nrows, figsize, sharex=nrows > 1)


def _nyquist(ts: float | None) -> float | None:
    return None if ts is None else math.pi / ts


def plot_sampled_plant(plant: Any, ax: Any = None, *, omega: Any = None) -> Any:
    """Singular values of the sampled plant (and of the continuous one it came from).

    Examples
    --------
    >>> from dvsc.pipeline import model_plant
    >>> fig = plot_sampled_plant(model_plant("disk-drive", ts=40e-6))
    >>> len(fig.axes[0].get_lines()) >= 2
    True
    """
    nyq = math.pi / plant.ts
    w = np.logspace(math.log10(nyq) - 5, math.log10(nyq), PLANT_POINTS) if omega is None else np.asarray(omega, float)
    curves = [{"omega": w, "sv": sigma(plant.A, plant.B, plant.C, plant.D, w, dt=plant.ts), "label": "sampled (ZOH)"}]
    c = plant.continuous
    if c is not None:
        curves.append({"omega": w, "sv": sigma(c.A, c.B, c.C, c.D, w), "label": "continuous", "linestyle": "--"})
    ax = sigma_plot(curves, ax=_axes(ax), nyquist=nyq, title=f"Plant ({plant.n} design states, ts = {quantity(plant.ts, 's')})")
    return ax.figure


def plot_plant_diagnostics(diag: Any, ax: Any = None) -> Any:
    """Poles (x) and zeros (o) in the z-plane with the unit circle; zeros outside it in red.

    Examples
    --------
    >>> from dvsc.pipeline import model_plant, plant_diagnostics
    >>> fig = plot_plant_diagnostics(plant_diagnostics(model_plant("disk-drive", ts=40e-6)))
    >>> fig.axes[0].get_aspect()
    1.0
    """
    ax = _axes(ax, figsize=(5.5, 5.0))
    th = np.linspace(0, 2 * np.pi, 361)
    ax.plot(np.cos(th), np.sin(th), color=GREY, linewidth=0.8, label="unit circle")
    p, z = np.asarray(diag.poles), np.asarray(diag.zeros)
    ax.plot(p.real, p.imag, "x", color=BLUE, markersize=8, label="poles")
    inside = np.abs(z) <= 1
    ax.plot(z[inside].real, z[inside].imag, "o", mfc="none", color=BLUE, markersize=8, label="zeros")
    if np.any(~inside):
        ax.plot(z[~inside].real, z[~inside].imag, "o", mfc="none", color=RED, markersize=9,
                label="zeros outside (limit recovery)")
    ax.set_aspect("equal")
    ax.set_xlabel("Re z")
    ax.set_ylabel("Im z")
    ax.grid(True, linewidth=0.4, alpha=0.6)
    ax.legend(fontsize=8)
    ax.set_title("Sampled plant: poles and zeros", fontsize=10)
    return ax.figure


def plot_target_design(target: Any, ax: Any = None) -> Any:
    """The target filter loop ``C Phi H`` with its crossover (and the request, if any).

    Examples
    --------
    >>> from dvsc.pipeline import model_plant, design_target
    >>> fig = plot_target_design(design_target(model_plant("disk-drive", ts=40e-6), G=[0.05, 0, 0, 0], Q=[1, 0, 0, 0]))
    >>> "crossover" in " ".join(t.get_text() for t in fig.axes[0].texts)
    True
    """
    lp = target.loop
    marks = []
    if target.crossover:
        marks.append((target.crossover, f"crossover {quantity(target.crossover, 'rad/s')}"))
    if target.requested_crossover:
        marks.append((target.requested_crossover, f"requested {quantity(target.requested_crossover, 'rad/s')}"))
    ax = sigma_plot([{"omega": lp.omega, "sv": lp.sigma_loop, "label": "target C Phi H", "color": "k"}], ax=_axes(ax),
                    nyquist=_nyquist(lp.dt), marks=marks, title="Target filter loop")
    return ax.figure


def plot_hyperplane_analysis(a: Any, ax: Any = None) -> Any:
    """Target loop, compensator loop ``G K`` and recovery error ``E_o`` (eq. 4.7).

    Examples
    --------
    >>> from dvsc.pipeline import model_plant, design_target, design_hyperplanes, analyse_hyperplane
    >>> p = model_plant("disk-drive", ts=40e-6)
    >>> t = design_target(p, G=[0.05, 0, 0, 0], Q=[1, 0, 0, 0])
    >>> fig = plot_hyperplane_analysis(analyse_hyperplane(p, t, design_hyperplanes(p, t.H, -0.92, rhos=[1e14])[0], -0.92))
    >>> len(fig.axes[0].get_legend().get_texts()) >= 3
    True
    """
    rec = a.recovery
    tag = "" if a.rho is None else f", rho = {num(a.rho)}"
    curves = [{"omega": rec.omega, "sv": rec.target.sigma_loop, "label": "target C Phi H", "color": "k", "linewidth": 2.0},
              {"omega": rec.omega, "sv": rec.compensator.sigma_loop, "label": "compensator G K" + tag, "color": BLUE},
              {"omega": rec.omega, "sv": rec.sigma_E, "label": "recovery error E_o" + tag, "color": RED,
               "linestyle": "--"}]
    marks = [] if a.crossover is None else [(a.crossover, f"crossover {quantity(a.crossover, 'rad/s')}")]
    ax = sigma_plot(curves, ax=_axes(ax), nyquist=_nyquist(rec.dt), marks=marks,
                    title="Recovery: " + ("no target crossover on the grid" if a.recovery_error_db is None
                                          else f"{db(a.recovery_error_db)} relative below the target crossover"))
    return ax.figure


def plot_auto_rho(r: Any, ax: Any = None) -> Any:
    """The auto-rho search: criterion against rho, the tolerance, failures, plateau and the choice.

    Examples
    --------
    >>> import math
    >>> from dvsc.pipeline import search_rho
    >>> fig = plot_auto_rho(search_rho(lambda rho: -10 * math.log10(rho), tolerance_db=-35, rho_max=1e6))
    >>> fig.axes[0].get_xscale()
    'log'
    """
    ax = _axes(ax)
    ok = [(p.rho, p.error_db) for p in r.scan if p.error_db is not None and p.rejected is None]
    rej = [(p.rho, p.error_db) for p in r.scan if p.error_db is not None and p.rejected is not None]
    bad = [p.rho for p in r.scan if p.error_db is None]
    if ok:
        ax.semilogx(*zip(*ok), "o-", color=BLUE, markersize=4, label="recovery error (admissible)")
    if rej:
        ax.semilogx(*zip(*rej), "s", color=RED, mfc="none", label="rejected by a constraint")
    ax.set_xscale("log")
    if bad:
        top = max([e for _, e in ok + rej], default=r.tolerance_db)
        ax.plot(bad, [top] * len(bad), "x", color=RED, label="no design")
    ax.axhline(r.tolerance_db, color=RED, linestyle="--", linewidth=1.0, label=f"tolerance {db(r.tolerance_db)}")
    if r.plateau is not None:
        ax.axvspan(r.plateau.rho_start, r.plateau.rho_end, color="0.85", alpha=0.6,
                   label=f"plateau at {db(r.plateau.level_db)}")
    if r.rho is not None:
        ax.axvline(r.rho, color=GREY, linestyle=":", label=f"chosen rho = {num(r.rho)}")
    ax.set_xlabel("rho (Qd = rho C'C)")
    ax.set_ylabel("relative recovery error below crossover (dB)")
    ax.grid(True, which="both", linewidth=0.4, alpha=0.6)
    ax.legend(fontsize=8)
    ax.set_title("Auto rho: " + ("tolerance reached" if r.reached else "tolerance not reached"), fontsize=10)
    return ax.figure


def plot_family(f: Any, ax: Any = None) -> Any:
    """Peak sensitivity (dB) per family member; unstable members in red.

    Examples
    --------
    >>> from dvsc.pipeline.family import FamilyResult, MemberResult
    >>> m = [MemberResult("a", {}, True, 0.9, 10.0, 50.0, 1.5, {}), MemberResult("b", {}, False, 1.1, None, None, None, {})]
    >>> fig = plot_family(FamilyResult(tuple(m), {}, {}, "b", "unstable", False))
    >>> len(fig.axes[0].patches)
    2
    """
    ax = _axes(ax, figsize=(7.5, 4.2))
    vals = [m.peak_sensitivity_db if m.peak_sensitivity_db is not None else 0.0 for m in f.members]
    colors = [BLUE if m.stable else RED for m in f.members]
    ax.bar(range(len(vals)), vals, color=colors)
    ax.set_xticks(range(len(vals)))
    ax.set_xticklabels([f"#{i}" for i in range(len(vals))], fontsize=7)
    ax.set_xlabel("family member (see the table for its changes)")
    ax.set_ylabel("peak sensitivity max|S| (dB)")
    k = next((i for i, m in enumerate(f.members) if m.name == f.worst_member), 0)
    ax.set_title(f"Plant family ({len(vals)} members; red = unstable): worst #{k}, {f.worst_reason}", fontsize=9)
    ax.grid(True, axis="y", linewidth=0.4, alpha=0.6)
    return ax.figure


def plot_scenario_run(run: Any, ax: Any = None) -> Any:
    """Position and set point, control and sliding function (three panels; position only on a given axis).

    Examples
    --------
    >>> from types import SimpleNamespace
    >>> t = np.arange(5) * 1e-3
    >>> res = SimpleNamespace(t=t, y=np.ones(5), r=np.ones(5), u=np.zeros(5), s_hat=np.zeros(5), phi=1.0)
    >>> run = SimpleNamespace(result=res, scale=1.0, unit="tracks", scenario=SimpleNamespace(name="step"))
    >>> len(plot_scenario_run(run).axes)
    3
    """
    res, scale = run.result, run.scale
    pos = [{"t": res.t, "y": res.y * scale, "label": "y"},
           {"t": res.t, "y": res.r * scale, "label": "set point", "linestyle": "--"}]
    if ax is not None:
        return time_plot(pos, ax=ax, ylabel=f"Position ({run.unit})", title=run.scenario.name).figure
    axes = _axes(None, nrows=3, figsize=(7.0, 8.0))
    time_plot(pos, ax=axes[0], ylabel=f"Position ({run.unit})", title=run.scenario.name)
    time_plot([{"t": res.t, "y": res.u, "label": "u"}], ax=axes[1], ylabel="Control u")
    big = bool(np.max(np.abs(res.s_hat), initial=0.0) > 10 * res.phi)
    sliding_plot(res.t, res.s_hat, res.phi, ax=axes[2], symlog=big)
    mark = getattr(run, "metrics", {}).get("settling_time") if hasattr(run, "metrics") else None
    if mark is not None and math.isfinite(mark):
        axes[0].axvline(mark * 1e3, color=GREY, linestyle=":", linewidth=0.8)
    return axes[0].figure
