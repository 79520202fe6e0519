"""What the two-actuator tuner page shows, as plain data (no Bokeh): the views, plot columns, readout and table.

:class:`DualView` is one fast update (the DVSC of the settings and the
baseline, analysed on the member shown, with a short stroke-limited run of
each); :class:`DualSlowView` the family scored as ``dvsc design`` scores it.
:meth:`DualView.plot_data` gives the columns of every plot source
(:data:`DUAL_SOURCES`), :meth:`DualView.readout` the rows of the DVSC-vs-baseline
table (each figure marked when it misses the file's floors), and
:func:`dual_family_data` the family table's columns. The Bokeh page
(:mod:`dvsc.tune.dual_app`) only assigns them.
"""

from __future__ import annotations

import html
import math
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from .._format import db, deg, num, percent, quantity, yesno
from .dual_settings import DualTuneSettings

__all__ = ["DualView", "DualSlowView", "DUAL_SOURCES", "DUAL_FAMILY_COLUMNS", "dual_family_data", "dual_readout_html",
           "dual_empty_data"]

#: Plot sources and their columns.
DUAL_SOURCES = {
    "sensitivity": ("f_hz", "dvsc_db", "baseline_db"),
    "loops": ("f_hz", "loop_db", "vcm_db", "pzt_db", "baseline_db"),
    "pes_cumulative": ("f_hz", "cumulative"),
    "baseline_pes_cumulative": ("f_hz", "cumulative"),
    "run": ("t_ms", "pes", "pzt"),
    "baseline_run": ("t_ms", "pes", "pzt"),
}
#: Family table columns: (field, title).
DUAL_FAMILY_COLUMNS = (("name", "member"), ("stable", "stable"), ("pes", "DVSC PES"), ("baseline_pes", "baseline"),
                       ("gain_margin", "GM"), ("phase_margin", "PM"), ("peak_sensitivity", "peak |S|"),
                       ("stroke", "PZT/stroke"))


def dual_empty_data(name: str) -> dict:
    """Empty columns of source ``name`` (a key of :data:`DUAL_SOURCES`).

    Examples
    --------
    >>> dual_empty_data("run")
    {'t_ms': [], 'pes': [], 'pzt': []}
    """
    return {c: [] for c in DUAL_SOURCES[name]}


def _db(x: Any) -> np.ndarray:
    with np.errstate(divide="ignore", invalid="ignore"):
        out = 20.0 * np.log10(np.abs(np.asarray(x)))
    out[~np.isfinite(out)] = np.nan
    return out


def _pes(a: Any) -> str:
    if a is None or not a.stable:
        return "unstable"
    return percent(a.three_sigma_percent) + " of track" if a.three_sigma_percent is not None else num(a.three_sigma)


def _margins(gm: Any, pm: Any) -> str:
    return f"{'-' if gm is None else db(gm)} / {'-' if pm is None else deg(pm)}"


def _hz(x: Any) -> str:
    return "-" if x is None else quantity(x, "Hz")


def _run(sim: Any) -> str:
    if sim is None:
        return "-"
    return percent(sim.three_sigma_percent) + " of track" if sim.three_sigma_percent is not None else \
        num(sim.three_sigma)


@dataclass(frozen=True, repr=False)
class DualView:
    """One fast update of the two-actuator tuner (module docstring).

    Attributes
    ----------
    settings : DualTuneSettings
    error : str or None
        Why the setting has no design (then nothing else is set).
    design : DualDvscDesign
    analysis, baseline_analysis : MimoAnalysis
        On the member shown.
    responses, baseline_responses : DualResponses
    simulation, baseline_simulation : DualSimulation or None
        The short stroke-limited runs (None: unstable, or the file asks for none).
    feasible : bool
        The DVSC meets the file's floors and stroke fraction on the member shown.
    warnings, notes : tuple of str
    timings : dict
        Seconds per part.
    stroke : float
    unit : str
    floors : MarginFloors
    stroke_fraction : float or None

    Examples
    --------
    >>> v = DualView(DualTuneSettings(2000.0, 1.0, 0.1, 1e6, -0.5, -0.6, 4.0), "no design")
    >>> v.readout(), v.plot_data()["run"]
    ((), {'t_ms': [], 'pes': [], 'pzt': []})
    """

    settings: DualTuneSettings
    error: str | None = None
    design: Any = None
    analysis: Any = None
    responses: Any = None
    baseline_analysis: Any = None
    baseline_responses: Any = None
    simulation: Any = None
    baseline_simulation: Any = None
    feasible: bool = False
    warnings: tuple = ()
    notes: tuple = ()
    timings: dict = field(default_factory=dict)
    stroke: float = math.nan
    unit: str = ""
    floors: Any = None
    stroke_fraction: float | None = None

    @property
    def member(self) -> str:
        """The member shown."""
        return self.settings.member

    def readout(self) -> tuple:
        """Rows ``(figure, DVSC, baseline, DVSC misses a floor, baseline misses it)`` (empty without a design)."""
        if self.error is not None or self.analysis is None:
            return ()
        a, b, f = self.analysis, self.baseline_analysis, self.floors
        gm_f, pm_f, s_f = (f.gain_margin_db, f.phase_margin_deg, f.peak_sensitivity_db) if f is not None else \
            (None, None, None)

        def low_gm(x: Any) -> bool:
            return x is not None and gm_f is not None and abs(x) < gm_f

        def low_pm(x: Any) -> bool:
            return x is not None and pm_f is not None and x < pm_f

        def bad_margin(r: Any) -> bool:
            return r is not None and r.stable and (low_gm(r.gm_db) or low_pm(r.pm_deg))

        def bad_peak(r: Any) -> bool:
            return r is not None and r.stable and r.peak_sensitivity_db is not None and s_f is not None \
                and r.peak_sensitivity_db > s_f

        def bad_stroke(r: Any) -> bool:
            return r is not None and r.stable and r.stroke_fraction is not None and self.stroke_fraction is not None \
                and r.stroke_fraction > self.stroke_fraction

        def peak(r: Any) -> str:
            return "-" if r is None or r.peak_sensitivity_db is None else \
                f"{db(r.peak_sensitivity_db)} at {quantity(r.peak_sensitivity_hz, 'Hz')}"

        def stroke(r: Any) -> str:
            return "-" if r is None or r.stroke_fraction is None else percent(100 * r.stroke_fraction)

        def limit(sim: Any) -> str:
            if sim is None or sim.worst_excursion is None:
                return "-"
            return f"{percent(100 * sim.fraction_at_limit)} / {percent(100 * sim.worst_excursion)} of stroke"

        sims = (self.simulation, self.baseline_simulation)
        steps = next((x.steps for x in sims if x is not None), 0)
        rows = [
            ("stable", yesno(a.stable), yesno(b.stable) if b is not None else "-", not a.stable,
             b is not None and not b.stable),
            ("3-sigma PES (analytic)", _pes(a), _pes(b), False, False),
            (f"3-sigma PES (stroke-limited run, {steps} steps)", _run(sims[0]), _run(sims[1]), False, False),
            ("crossover at the sensor", _hz(a.crossover_hz), _hz(getattr(b, "crossover_hz", None)), False, False),
            ("crossover VCM / PZT loop", f"{_hz(a.vcm_crossover_hz)} / {_hz(a.pzt_crossover_hz)}",
             f"{_hz(getattr(b, 'vcm_crossover_hz', None))} / {_hz(getattr(b, 'pzt_crossover_hz', None))}",
             False, False),
            ("GM / PM at the sensor", _margins(a.gm_db, a.pm_deg),
             _margins(getattr(b, "gm_db", None), getattr(b, "pm_deg", None)), bad_margin(a), bad_margin(b)),
            ("VCM loop GM / PM (PZT loop closed)", _margins(a.vcm_gm_db, a.vcm_pm_deg),
             _margins(getattr(b, "vcm_gm_db", None), getattr(b, "vcm_pm_deg", None)), False, False),
            ("PZT loop GM / PM (VCM loop closed)", _margins(a.pzt_gm_db, a.pzt_pm_deg),
             _margins(getattr(b, "pzt_gm_db", None), getattr(b, "pzt_pm_deg", None)), False, False),
            ("peak |S|", peak(a), peak(b), bad_peak(a), bad_peak(b)),
            ("PZT 3-sigma / stroke", stroke(a), stroke(b), bad_stroke(a), bad_stroke(b)),
            ("run: at the limit / worst excursion", limit(sims[0]), limit(sims[1]), False, False),
        ]
        if sims[0] is not None and sims[0].fraction_outside is not None:
            rows.append(("run: S outside the boundary layer", percent(100 * sims[0].fraction_outside), "-",
                         False, False))
        return tuple(rows)

    def plot_data(self) -> dict[str, dict]:
        """The columns of every source of :data:`DUAL_SOURCES` (empty ones where there is nothing to draw)."""
        out = {k: dual_empty_data(k) for k in DUAL_SOURCES}
        r, br = self.responses, self.baseline_responses
        if r is not None:
            f = np.asarray(r.freq_hz, float)
            bS = _db(br.S) if br is not None else np.full(f.size, np.nan)
            bL = _db(br.L) if br is not None else np.full(f.size, np.nan)
            out["sensitivity"] = {"f_hz": f, "dvsc_db": _db(r.S), "baseline_db": bS}
            out["loops"] = {"f_hz": f, "loop_db": _db(r.L), "vcm_db": _db(r.L_vcm), "pzt_db": _db(r.L_pzt),
                            "baseline_db": bL}
        for key, a in (("pes_cumulative", self.analysis), ("baseline_pes_cumulative", self.baseline_analysis)):
            pa = getattr(a, "pes", None) if a is not None and a.stable else None
            if pa is not None and np.size(pa.freq_hz):
                out[key] = {"f_hz": np.asarray(pa.freq_hz, float), "cumulative": np.asarray(pa.cumulative_three_sigma)}
        for key, sim in (("run", self.simulation), ("baseline_run", self.baseline_simulation)):
            if sim is not None and sim.pes is not None:
                n = np.asarray(sim.pes).size
                ts = self.design.plant.ts if self.design is not None else math.nan
                out[key] = {"t_ms": np.arange(n) * ts * 1e3, "pes": np.asarray(sim.pes, float),
                            "pzt": np.asarray(sim.pzt, float)}
        return out


@dataclass(frozen=True, repr=False)
class DualSlowView:
    """The slow part: both controllers on every family member (``family`` None: the file has no [family]).

    Attributes
    ----------
    settings : DualTuneSettings
    family : DualFamily or None
        :func:`dvsc.pipeline.dual_family.evaluate_dual_family` of the DVSC and the baseline.
    warnings, notes : tuple of str
    seconds : float

    Examples
    --------
    >>> DualSlowView(DualTuneSettings(2000.0, 1.0, 0.1, 1e6, -0.5, -0.6, 4.0), None).summary()
    'the file has no [family]'
    """

    settings: DualTuneSettings
    family: Any
    warnings: tuple = ()
    notes: tuple = ()
    seconds: float = 0.0

    def summary(self) -> str:
        """Mean / worst 3-sigma PES and the stable count of each controller."""
        fam = self.family
        if fam is None:
            return "; ".join(self.notes) or "the file has no [family]"
        parts = []
        for c in fam.controllers:
            m = fam.mean[c].get("three_sigma_percent")
            w = fam.worst[c].get("three_sigma_percent", {}).get("value")
            pes = "-" if m is None or w is None else f"{percent(m)} / {percent(w)}"
            parts.append(f"{c}: {fam.n_stable[c]}/{len(fam.members)} stable, 3-sigma PES mean / worst {pes}")
        return "; ".join(parts)


def dual_family_data(slow: DualSlowView | None) -> dict:
    """Columns of the family table (empty without a family).

    Examples
    --------
    >>> dual_family_data(None)["pes"]
    []
    """
    cols: dict = {k: [] for k, _ in DUAL_FAMILY_COLUMNS}
    fam = None if slow is None else slow.family
    if fam is None:
        return cols
    dv, bl = (fam.rows[c] for c in fam.controllers[:2])
    for a, b in zip(dv, bl):
        cols["name"].append(a.member)
        cols["stable"].append(yesno(a.stable))
        cols["pes"].append(_pes(a).replace(" of track", ""))
        cols["baseline_pes"].append(_pes(b).replace(" of track", ""))
        cols["gain_margin"].append("-" if not a.stable or a.gm_db is None else db(a.gm_db))
        cols["phase_margin"].append("-" if not a.stable or a.pm_deg is None else deg(a.pm_deg))
        cols["peak_sensitivity"].append("-" if not a.stable or a.peak_sensitivity_db is None
                                        else db(a.peak_sensitivity_db))
        cols["stroke"].append("-" if not a.stable or a.stroke_fraction is None else percent(100 * a.stroke_fraction))
    return cols


def dual_readout_html(view: DualView) -> str:
    """The readout table (DVSC beside the baseline), figures that miss the file's floors in red.

    Examples
    --------
    >>> dual_readout_html(DualView(DualTuneSettings(2000.0, 1.0, 0.1, 1e6, -0.5, -0.6, 4.0), "alpha: bad"))
    '<p class="dvsc-error"><b>no design</b>: alpha: bad</p>'
    """
    if view.error is not None:
        return f'<p class="dvsc-error"><b>no design</b>: {html.escape(view.error)}</p>'
    out = ['<table class="dvsc-readout"><tr><th></th><th><b>dual-stage DVSC</b></th><th><b>baseline</b></th></tr>']
    for name, a, b, bad_a, bad_b in view.readout():
        ca = ' class="bad"' if bad_a else ""
        cb = ' class="bad"' if bad_b else ""
        out.append(f"<tr><th>{html.escape(name)}</th><td{ca}>{html.escape(a)}</td><td{cb}>{html.escape(b)}</td></tr>")
    out.append("</table>")
    return "".join(out)
