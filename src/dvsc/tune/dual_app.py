"""The Bokeh page of ``dvsc tune`` for a two-actuator (dual-stage) design file.

Thin glue over :mod:`dvsc.tune.dual_session` (the computation) and
:mod:`dvsc.tune.dual_panels` (what each plot and text shows); the update jobs
are :mod:`dvsc.tune.jobs`' (one fast job at a time, the latest settings win;
then the family table).

Models that tests and users address by name: the sliders ``crossover_log10``,
``pzt_noise_log10``, ``pzt_weight_log10``, ``rho_log10``, ``alpha_vcm``,
``alpha_pzt``, ``layer_sigmas``; the selects ``observer``, ``member``; ``save_path``,
``overwrite``, ``save``; the texts ``status`` (tags as :mod:`dvsc.tune.jobs`
says), ``readout``, ``warnings``, ``family_status``, ``save_status``; the
figures ``fig_sensitivity``, ``fig_loops``, ``fig_pes_cumulative``,
``fig_run_pes``, ``fig_run_pzt``; the plot sources ``src_<name>`` of
:data:`dvsc.tune.dual_panels.DUAL_SOURCES`; the table ``family_table``.
"""

from __future__ import annotations

import html
import math
from typing import Any

from .._format import num
from .app import CSS, _bokeh, _shown_path, set_table_data
from .dual_panels import DUAL_FAMILY_COLUMNS, DUAL_SOURCES, dual_empty_data, dual_family_data, dual_readout_html
from .dual_session import DualTuneSession
from .dual_settings import NOMINAL, DualTuneSettings
from .jobs import PageJobs, Workers
from .panels import log_range, warnings_html
from .settings import snap

__all__ = ["DualTunerApp", "make_dual_document"]

PLOT_W, PLOT_H, RUN_H = 430, 245, 200
#: Slider steps of the alphas and the layer; values are rounded so that -0.5 + 0.01 is -0.49, not -0.49000000000000005.
DECIMALS = 6
_COLUMN_WIDTH = {"name": 104, "stable": 40, "pes": 66, "baseline_pes": 62, "gain_margin": 50, "phase_margin": 60,
                 "peak_sensitivity": 54, "stroke": 70}
#: Colours of the two controllers and the PZT path.
DVSC, BASELINE, PZT = "#1f77b4", "#ff7f0e", "#2ca02c"
_CSS = CSS + "p.dvsc-error { color: #b00020; font: 12px sans-serif; }\n"


class DualTunerApp(PageJobs):
    """One browser page for a two-actuator file: its widgets, plots and the jobs that update them.

    Parameters
    ----------
    session : DualTuneSession
    doc : bokeh.document.Document
    workers : Workers
    start : bool

    Examples
    --------
    >>> from bokeh.document import Document
    >>> from dvsc.tune.dual_session import EXAMPLE_CHOICE
    >>> s = DualTuneSession.load("examples/dual_stage.toml", choice=EXAMPLE_CHOICE)
    >>> w = Workers()
    >>> app = DualTunerApp(s, Document(), w, start=False)
    >>> app.settings().crossover_hz, app.model("alpha_pzt").value
    (2500.0, -0.6)
    >>> w.shutdown()
    """

    def _build(self) -> None:
        m, plotting, layouts = _bokeh()
        s: DualTuneSession = self.session
        init = s.initial_settings()
        nyq = 0.5 / s.plant.ts
        sty = [m.InlineStyleSheet(css=_CSS)]
        w: dict[str, Any] = {}

        def log_slider(name: str, x: float, below: float, above: float, hi: float = math.inf) -> Any:
            lo_, hi_ = log_range(x, below, above, hi=hi)
            return m.Slider(start=lo_, end=hi_, step=0.01, value=math.log10(x), name=name, width=280, title="",
                            show_value=False)

        w["crossover_log10"] = log_slider("crossover_log10", init.crossover_hz, 1, 1, hi=math.log10(nyq) - 1e-3)
        w["pzt_noise_log10"] = log_slider("pzt_noise_log10", init.pzt_noise, 3, 3)
        w["pzt_weight_log10"] = log_slider("pzt_weight_log10", init.pzt_weight, 3, 3)
        w["rho_log10"] = log_slider("rho_log10", init.rho, 6, 6)
        w["alpha_vcm"] = m.Slider(start=-0.99, end=-0.01, step=0.01, value=init.alpha_vcm, name="alpha_vcm", width=280,
                                  title="alpha VCM channel (preset sliding eigenvalue)")
        w["alpha_pzt"] = m.Slider(start=-0.99, end=-0.01, step=0.01, value=init.alpha_pzt, name="alpha_pzt", width=280,
                                  title="alpha PZT channel")
        w["layer_sigmas"] = m.Slider(start=0.5, end=10.0, step=0.1, value=init.layer_sigmas, name="layer_sigmas",
                                     width=280, title="boundary layer per channel (sigmas of its S)")
        w["observer"] = m.Select(title="observer: law on x_hat(k|k-1) or x_hat(k|k)",
                                 value=init.observer, options=["prediction", "current"], name="observer", width=280)
        w["member"] = m.Select(title="plant (family member)", value=NOMINAL, options=[NOMINAL, *s.members],
                               name="member", width=280)
        w["save_path"] = m.TextInput(title="save as (a relative path is next to the file)",
                                     value=s.default_save_path().name, name="save_path", width=280)
        w["overwrite"] = m.Checkbox(label="overwrite an existing file", active=False, name="overwrite")
        w["save"] = m.Button(label="Save design file", button_type="primary", name="save", width=280)
        w["save_status"] = m.Div(text="", name="save_status", width=280, stylesheets=sty)
        self.w = w
        # log sliders at their start stand for the exact values of the design (not 3 digits)
        self._exact = {k: (w[k].value, x) for k, x in (("crossover_log10", init.crossover_hz),
                                                       ("pzt_noise_log10", init.pzt_noise),
                                                       ("pzt_weight_log10", init.pzt_weight),
                                                       ("rho_log10", init.rho))}
        self._titles()
        for k in ("crossover_log10", "pzt_noise_log10", "pzt_weight_log10", "rho_log10", "alpha_vcm", "alpha_pzt",
                  "layer_sigmas", "observer", "member"):
            w[k].on_change("value", self._changed)
        w["save"].on_click(self._save)

        self.src = {k: m.ColumnDataSource(data=dual_empty_data(k), name=f"src_{k}") for k in DUAL_SOURCES}
        tools = "pan,wheel_zoom,box_zoom,reset,save"
        unit = s.plant.output_unit or "output units"
        f_s = plotting.figure(width=PLOT_W, height=PLOT_H, x_axis_type="log", tools=tools, name="fig_sensitivity",
                              title="|S| from output disturbance to PES", x_axis_label="Hz", y_axis_label="dB")
        f_s.line("f_hz", "dvsc_db", source=self.src["sensitivity"], color=DVSC, legend_label="DVSC", line_width=2)
        f_s.line("f_hz", "baseline_db", source=self.src["sensitivity"], color=BASELINE, legend_label="baseline",
                 line_width=2)
        f_s.add_layout(m.Span(location=0.0, dimension="width", line_color="#888888"))
        f_l = plotting.figure(width=PLOT_W, height=PLOT_H, x_axis_type="log", tools=tools, name="fig_loops",
                              title="loop at the sensor |L| and its two paths (DVSC)", x_axis_label="Hz",
                              y_axis_label="dB", x_range=f_s.x_range)
        f_l.line("f_hz", "loop_db", source=self.src["loops"], color=DVSC, legend_label="DVSC L", line_width=2)
        f_l.line("f_hz", "vcm_db", source=self.src["loops"], color="#9467bd", legend_label="VCM path", line_width=1)
        f_l.line("f_hz", "pzt_db", source=self.src["loops"], color=PZT, legend_label="PZT path", line_width=1)
        f_l.line("f_hz", "baseline_db", source=self.src["loops"], color=BASELINE, line_dash="dashed",
                 legend_label="baseline L", line_width=1)
        f_l.add_layout(m.Span(location=0.0, dimension="width", line_color="#888888"))
        f_c = plotting.figure(width=PLOT_W, height=PLOT_H, x_axis_type="log", tools=tools, name="fig_pes_cumulative",
                              title=f"cumulative 3-sigma PES ({unit})", x_axis_label="Hz")
        f_c.line("f_hz", "cumulative", source=self.src["pes_cumulative"], color=DVSC, legend_label="DVSC",
                 line_width=2)
        f_c.line("f_hz", "cumulative", source=self.src["baseline_pes_cumulative"], color=BASELINE,
                 legend_label="baseline", line_width=2)
        f_p = plotting.figure(width=PLOT_W, height=RUN_H, tools=tools, name="fig_run_pes", x_axis_label="ms",
                              title=f"stroke-limited run: PES ({unit})")
        f_p.line("t_ms", "pes", source=self.src["baseline_run"], color=BASELINE, line_width=1, legend_label="baseline")
        f_p.line("t_ms", "pes", source=self.src["run"], color=DVSC, line_width=1, legend_label="DVSC")
        f_z = plotting.figure(width=PLOT_W, height=RUN_H, tools=tools, name="fig_run_pzt", x_axis_label="ms",
                              x_range=f_p.x_range, title=f"PZT displacement ({unit}); the stroke is +-{num(s.plant.stroke)}")
        f_z.line("t_ms", "pzt", source=self.src["baseline_run"], color=BASELINE, line_width=1, legend_label="baseline")
        f_z.line("t_ms", "pzt", source=self.src["run"], color=DVSC, line_width=1, legend_label="DVSC")
        for y in (-s.plant.stroke, s.plant.stroke):
            f_z.add_layout(m.Span(location=y, dimension="width", line_dash="dashed", line_color="#b00020"))
        f_z.scatter([0.0, 0.0], [-1.1 * s.plant.stroke, 1.1 * s.plant.stroke], alpha=0.0)  # the stroke stays in view
        for f in (f_s, f_l, f_c, f_p, f_z):
            f.legend.location = "bottom_left" if f in (f_s, f_l) else "top_left"
            f.legend.background_fill_alpha = 0.6
        self.figs = {"sensitivity": f_s, "loops": f_l, "pes_cumulative": f_c, "run_pes": f_p, "run_pzt": f_z}

        self.status = m.Div(text="starting ...", name="status", width=460, tags=[0, 0, "", ""])
        self.readout = m.Div(text="", name="readout", width=460, stylesheets=sty)
        self.warn = m.Div(text="", name="warnings", width=460, stylesheets=sty)
        self.family_status = m.Div(text="" if s.members else "family: the file has no [family]",
                                   name="family_status", width=460)
        self.family_src = m.ColumnDataSource(data=dual_family_data(None), name="src_family")
        self.family = m.DataTable(source=self.family_src, name="family_table", width=520, height=260,
                                  index_position=None, visible=bool(s.members),
                                  columns=[m.TableColumn(field=k, title=t, width=_COLUMN_WIDTH[k])
                                           for k, t in DUAL_FAMILY_COLUMNS])
        b = s.choice["baseline"]
        src = {"computed": "the searches of dvsc design (run now)", "given": "the given choice"}.get(
            s.choice_source, s.choice_source)
        title = m.Div(width=1500, text=(
            f"<b>dvsc tune</b>: {html.escape(s.spec.name)} &mdash; {html.escape(_shown_path(s.path))} (two actuators, "
            f"{s.plant.n} states, ts = {s.plant.ts:g} s). Start: {html.escape(src)}; the baseline (crossovers VCM "
            f"{num(b['vcm_crossover_hz'])} Hz, PZT {num(b['pzt_crossover_hz'])} Hz) stays as chosen."))
        controls = layouts.column(w["crossover_log10"], w["pzt_noise_log10"], w["pzt_weight_log10"], w["rho_log10"],
                                  w["alpha_vcm"], w["alpha_pzt"], w["layer_sigmas"], w["observer"], w["member"],
                                  m.Div(text="<hr>", width=280), w["save_path"], w["overwrite"], w["save"],
                                  w["save_status"], width=300)
        plots = layouts.column(layouts.row(f_s, f_l), layouts.row(f_c, f_p), layouts.row(m.Div(width=PLOT_W), f_z))
        side = layouts.column(self.status, self.readout, self.warn, self.family_status, self.family, width=530)
        self.doc.add_root(layouts.column(title, layouts.row(controls, plots, side)))
        self.doc.title = f"dvsc tune: {s.spec.name} (two actuators)"

    def _log(self, name: str) -> float:
        v = self.w[name].value
        start = self._exact.get(name)
        return start[1] if start is not None and v == start[0] else snap(10 ** v)

    def _titles(self) -> None:
        w = self.w
        w["crossover_log10"].title = f"target crossover = {num(self._log('crossover_log10'))} Hz"
        w["pzt_noise_log10"].title = f"PZT process noise = {num(self._log('pzt_noise_log10'))} (relative to the VCM's)"
        w["pzt_weight_log10"].title = f"PZT input weight = {num(self._log('pzt_weight_log10'))} (relative to the VCM's)"
        w["rho_log10"].title = f"rho = {num(self._log('rho_log10'))} (Qd = rho C_h'C_h)"

    def settings(self) -> DualTuneSettings:
        """The settings the controls show now."""
        w = self.w
        return DualTuneSettings(
            crossover_hz=self._log("crossover_log10"), pzt_noise=self._log("pzt_noise_log10"),
            pzt_weight=self._log("pzt_weight_log10"), rho=self._log("rho_log10"),
            alpha_vcm=round(float(w["alpha_vcm"].value), DECIMALS), alpha_pzt=round(float(w["alpha_pzt"].value), DECIMALS),
            layer_sigmas=round(float(w["layer_sigmas"].value), DECIMALS), observer=w["observer"].value,
            member=w["member"].value)

    def _changed(self, attr: str, old: Any, new: Any) -> None:
        self._titles()
        self.request_update()

    def _apply(self, view: Any) -> None:
        self._view = view
        for k, data in view.plot_data().items():
            self.src[k].data = data
        self.readout.text = dual_readout_html(view)
        self.warn.text = warnings_html(view)
        self.figs["sensitivity"].title.text = f"|S| from output disturbance to PES ({view.member})"

    def _apply_slow(self, view: Any, slow: Any) -> None:
        set_table_data(self.family, dual_family_data(slow))
        self.family_status.text = f"family ({slow.seconds:.2f} s): {html.escape(slow.summary())}"
        self.warn.text = warnings_html(view, slow)


def make_dual_document(session: DualTuneSession, workers: Workers) -> Any:
    """A Bokeh application handler body: ``doc -> None`` building one :class:`DualTunerApp` per page.

    Examples
    --------
    >>> callable(make_dual_document(None, None))
    True
    """
    def modify(doc: Any) -> None:
        DualTunerApp(session, doc, workers)

    return modify
