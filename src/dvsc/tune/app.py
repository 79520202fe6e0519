"""The Bokeh document of ``dvsc tune``: controls, plots and readout, updated from a worker thread.

Thin glue over :mod:`dvsc.tune.session` (the computation) and
:mod:`dvsc.tune.panels` (what each plot and text shows); the update jobs
(one fast job at a time in a worker thread, the latest settings win; then
the slow part: family table, recovery limit) are :mod:`dvsc.tune.jobs`'.
A two-actuator file gets its own page, :mod:`dvsc.tune.dual_app`.

Models that tests and users address by name: the sliders ``alpha``,
``rho_log10``, ``phi_log10``, ``q_log10``, ``crossover_log10``; the selects
``target``, ``hyperplane``, ``augmentation``, ``member``; ``poles``,
``feedforward``, ``save_path``, ``overwrite``, ``save``; the texts
``status`` (its ``tags`` are ``[updates applied, slow parts applied, label of the settings shown,
label of the settings of the slow part shown]``, :meth:`TuneSettings.label`),
``readout``, ``warnings``, ``family_status``, ``save_status``; the plot
sources ``src_<name>`` of :data:`dvsc.tune.panels.SOURCES`.
"""

from __future__ import annotations

import html
import math
import os
from typing import Any

from .._format import num
from .jobs import PageJobs, Workers
from .panels import FAMILY_COLUMNS, SOURCES, empty_data, family_data, log_range, plot_data, readout_html, \
    warnings_html
from .session import TuneSession
from .settings import NOMINAL, TuneSettings, snap
from .view import LAYER_SIGMAS

__all__ = ["TunerApp", "make_document", "Workers", "CSS", "set_table_data"]

#: Styles of the readout and warning panels (inside Bokeh's shadow DOM, so they come with each Div).
CSS = """
table.dvsc-readout { border-collapse: collapse; font: 12px sans-serif; }
table.dvsc-readout th { text-align: left; font-weight: normal; color: #555; padding: 1px 8px 1px 0;
  vertical-align: top; }
table.dvsc-readout td { padding: 1px 0; }
table.dvsc-readout tr.bad td, table.dvsc-readout tr.bad th { color: #b00020; font-weight: bold; }
ul.dvsc-warnings { color: #b00020; font: 12px sans-serif; padding-left: 16px; margin: 4px 0; }
ul.dvsc-notes { color: #555; font: 11px sans-serif; padding-left: 16px; margin: 4px 0; }
"""
PLOT_W, PLOT_H, STEP_H = 410, 235, 190
_COLUMN_WIDTH = {"name": 196, "stable": 40, "gain_margin": 54, "phase_margin": 60, "peak_sensitivity": 50,
                 "settling": 56}
#: The alpha slider moves in steps of 0.01; its value is rounded so that -0.92 + 0.01 is -0.91, not -0.9100000000000001.
ALPHA_DECIMALS = 6


def _bokeh() -> Any:
    # Bokeh is an optional dependency (extra "tune"): imported when a page is built, so that
    # `import dvsc.tune` and the doctest collection work without it.
    import bokeh.layouts as layouts
    import bokeh.models as models
    import bokeh.plotting as plotting

    return models, plotting, layouts


def set_table_data(table: Any, data: dict) -> None:
    """Show ``data`` in a DataTable: a new source each time (Bokeh 3.9.1-3.9.2 do not re-render a table whose
    source's data is replaced, bokeh/bokeh#15328; seen here: the family table kept its first rows)."""
    m, _, _ = _bokeh()
    name = table.source.name
    table.source.name = None  # names stay unique in the document
    table.source = m.ColumnDataSource(data=data, name=name)


def _parse_poles(text: str) -> tuple:
    out = []
    for part in text.replace(";", ",").split(","):
        part = part.strip().replace(" ", "").replace("i", "j")
        if part:
            out.append(complex(part))
    return tuple(out)


class TunerApp(PageJobs):
    """One browser page: its widgets, plots and the jobs that update them.

    Parameters
    ----------
    session : TuneSession
    doc : bokeh.document.Document
    workers : Workers

    Examples
    --------
    >>> import pathlib, tempfile
    >>> from bokeh.document import Document
    >>> from dvsc.project import write_template
    >>> s = TuneSession.load(write_template(pathlib.Path(tempfile.mkdtemp()) / "t.toml", plant="tf"))
    >>> w = Workers()
    >>> app = TunerApp(s, Document(), w, start=False)
    >>> app.settings().alpha, app.model("rho_log10").title == "rho = 1e4 (Qd = rho C'C)"
    (-0.5, True)
    >>> w.shutdown()
    """

    def _build(self) -> None:
        m, plotting, layouts = _bokeh()
        s = self.session
        init = s.initial_settings()
        self._nyquist = math.pi / s.plant.ts
        lr = log_range(init.rho, 10, 6)
        lp = log_range(init.phi, 3, 3)
        wc = init.crossover or 1.0
        lw = log_range(wc, 1.5, 1.5, hi=math.log10(self._nyquist))
        sty = [m.InlineStyleSheet(css=CSS)]
        w: dict[str, Any] = {}
        w["alpha"] = m.Slider(start=-0.99, end=0.99, step=0.01, value=init.alpha, name="alpha", width=280,
                              title="alpha (sliding eigenvalue, eq. 2.47)")
        w["rho_log10"] = m.Slider(start=lr[0], end=lr[1], step=0.05, value=math.log10(init.rho), name="rho_log10",
                                  width=280, title="", show_value=False)
        w["phi_log10"] = m.Slider(start=lp[0], end=lp[1], step=0.05, value=math.log10(init.phi), name="phi_log10",
                                  width=280, title="", show_value=False)
        w["phi_from_noise"] = m.Button(label=f"phi = {LAYER_SIGMAS:g} sigma_S (from the noise)", name="phi_from_noise",
                                       width=280, visible=bool(s.disturbances))
        targets = ["kalman", "crossover"] + (["disturbances"] if s.setup is not None and s.setup.disturbances else [])
        w["target"] = m.Select(title="target filter", value=init.target, options=targets, name="target", width=280)
        w["q_log10"] = m.Slider(start=-6, end=6, step=0.05, value=math.log10(init.q_scale), name="q_log10",
                                width=280, title="", show_value=False)
        w["crossover_log10"] = m.Slider(start=lw[0], end=lw[1], step=0.01, value=math.log10(wc),
                                        name="crossover_log10", width=280, title="", show_value=False)
        w["hyperplane"] = m.Select(title="hyperplane method", value=init.hyperplane,
                                   options=["qltr", "lqr", "placement"], name="hyperplane", width=280)
        w["poles"] = m.TextInput(title="placement poles (z, comma separated; alpha is added)", name="poles",
                                 value=", ".join(_pole_text(p) for p in init.poles), width=280)
        augs = ["none", "bias"] + (["disturbance-state"] if s.spec.observer.augmentation == "disturbance-state" else [])
        w["augmentation"] = m.Select(title="observer augmentation (prediction form)", value=init.augmentation,
                                     options=augs, name="augmentation", width=280)
        w["feedforward"] = m.Checkbox(label="feedforward of the disturbance estimate", active=init.feedforward,
                                      name="feedforward")
        w["member"] = m.Select(title="plant (family member)", value=NOMINAL, options=[NOMINAL, *s.members],
                               name="member", width=280)
        w["save_path"] = m.TextInput(title=f"save as (a relative path is next to {os.path.basename(s.path)})",
                                     value=s.default_save_path().name, name="save_path", width=280)
        w["overwrite"] = m.Checkbox(label="overwrite an existing file", active=False, name="overwrite",
                                    html_id="dvsc-overwrite")
        w["save"] = m.Button(label="Save design file", button_type="primary", name="save", width=280)
        w["save_status"] = m.Div(text="", name="save_status", width=280, stylesheets=sty)
        self.w = w
        # log sliders at their start stand for the file's exact values (an auto-rho result is not 3 digits)
        self._exact = {"rho_log10": (w["rho_log10"].value, init.rho), "phi_log10": (w["phi_log10"].value, init.phi),
                       "crossover_log10": (w["crossover_log10"].value, init.crossover or wc),
                       "q_log10": (w["q_log10"].value, init.q_scale)}
        self._titles()
        for k in ("alpha", "rho_log10", "phi_log10", "q_log10", "crossover_log10", "target", "hyperplane",
                  "augmentation", "member", "poles"):
            w[k].on_change("value", self._changed)
        w["feedforward"].on_change("active", self._changed)
        w["save"].on_click(self._save)
        w["phi_from_noise"].on_click(self._phi_from_noise)

        self.src = {k: m.ColumnDataSource(data=empty_data(k), name=f"src_{k}") for k in SOURCES}
        tools = "pan,wheel_zoom,box_zoom,reset,save"
        f_loop = plotting.figure(width=PLOT_W, height=PLOT_H, x_axis_type="log", tools=tools, name="fig_loops",
                                 title="loops: target C Phi H vs recovered (sigma_max)", x_axis_label="rad/s",
                                 y_axis_label="dB")
        f_loop.line("omega", "target_db", source=self.src["loops"], color="#555555", line_dash="dashed",
                    legend_label="target", line_width=2)
        f_loop.line("omega", "recovered_db", source=self.src["loops"], color="#1f77b4", legend_label="recovered",
                    line_width=2)
        f_rec = plotting.figure(width=PLOT_W, height=PLOT_H, x_axis_type="log", tools=tools, name="fig_recovery",
                                title="relative recovery error sigma(E)/sigma(C Phi H) (eq. 4.7)",
                                x_axis_label="rad/s", y_axis_label="dB", x_range=f_loop.x_range)
        f_rec.line("omega", "relative_error_db", source=self.src["recovery"], color="#d62728", line_width=2)
        self.tol_span = m.Span(location=s.tolerance_db, dimension="width", line_dash="dotted", line_color="#888888")
        self.wc_spans = [m.Span(location=1.0, dimension="height", line_dash="dotted", line_color="#888888",
                                visible=False) for _ in range(2)]
        f_rec.add_layout(self.tol_span)
        f_rec.add_layout(self.wc_spans[0])
        f_loop.add_layout(self.wc_spans[1])
        f_s = plotting.figure(width=PLOT_W, height=PLOT_H, x_axis_type="log", tools=tools, name="fig_sensitivity",
                              title="sensitivity |S| of the implemented loop", x_axis_label="rad/s",
                              y_axis_label="dB", x_range=f_loop.x_range)
        f_s.line("omega", "dvsc_db", source=self.src["sensitivity"], color="#1f77b4", legend_label="DVSC",
                 line_width=2)
        if s.baseline is not None:
            f_s.line("omega", "baseline_db", source=self.src["baseline_sensitivity"], color="#ff7f0e",
                     legend_label="baseline", line_width=2)
        f_s.add_layout(m.Span(location=0.0, dimension="width", line_color="#888888"))
        pes_note = f" (disturbances of '{s.pes_source}')" if s.pes_source else ""
        f_pes = plotting.figure(width=PLOT_W, height=PLOT_H, x_axis_type="log", y_axis_type="log", tools=tools,
                                name="fig_pes", x_axis_label="Hz",
                                title=f"PES spectrum ({s.plant.output_unit or 'units'}^2/Hz)" + pes_note)
        f_pes.line("f_hz", "psd", source=self.src["pes_spectrum"], color="#2ca02c", line_width=2)
        f_cum = plotting.figure(width=PLOT_W, height=PLOT_H, x_axis_type="log", tools=tools, name="fig_pes_cumulative",
                                title=f"cumulative 3-sigma PES ({s.plant.output_unit or 'units'})", x_axis_label="Hz",
                                x_range=f_pes.x_range)
        f_cum.line("f_hz", "cumulative", source=self.src["pes_cumulative"], color="#2ca02c", legend_label="DVSC",
                   line_width=2)
        if s.baseline is not None:
            f_cum.line("f_hz", "cumulative", source=self.src["baseline_pes_cumulative"], color="#ff7f0e",
                       legend_label="baseline", line_width=2)
        unit = s.plant.unit or "output"
        f_y = plotting.figure(width=PLOT_W, height=STEP_H, tools=tools, name="fig_position",
                              title=f"{s.step.name}: position ({unit})", x_axis_label="ms")
        f_y.line("t_ms", "reference", source=self.src["step"], color="#555555", line_dash="dashed")
        f_y.line("t_ms", "position", source=self.src["step"], color="#1f77b4", line_width=2)
        f_u = plotting.figure(width=PLOT_W, height=STEP_H, tools=tools, name="fig_control", x_range=f_y.x_range,
                              title=f"control u ({s.plant.input_unit or 'input'})", x_axis_label="ms")
        f_u.line("t_ms", "u", source=self.src["step"], color="#9467bd", line_width=2)
        f_sp = plotting.figure(width=PLOT_W, height=STEP_H, tools=tools, name="fig_s_over_phi", x_range=f_y.x_range,
                               title="S/phi (observer's S; the layer is +-1)", x_axis_label="ms")
        f_sp.line("t_ms", "s_over_phi", source=self.src["step"], color="#8c564b", line_width=2)
        for y in (-1.0, 1.0):
            f_sp.add_layout(m.Span(location=y, dimension="width", line_dash="dashed", line_color="#b00020"))
        f_sp.scatter([0.0, 0.0], [-1.2, 1.2], alpha=0.0)  # keeps the layer edges +-1 inside the auto range
        for f in (f_loop, f_s, f_cum):
            if f.legend:
                f.legend.location = "bottom_left"
                f.legend.background_fill_alpha = 0.6
        self.figs = {"loops": f_loop, "recovery": f_rec, "sensitivity": f_s, "pes": f_pes, "pes_cumulative": f_cum}

        self.status = m.Div(text="starting ...", name="status", width=440, tags=[0, 0, "", ""])
        self.readout = m.Div(text="", name="readout", width=440, stylesheets=sty)
        self.warn = m.Div(text="", name="warnings", width=440, stylesheets=sty)
        self.family_status = m.Div(text="" if s.members else "family: the file has no [family]",
                                   name="family_status", width=440)
        self.family_src = m.ColumnDataSource(data=family_data(None), name="src_family")
        self.family = m.DataTable(source=self.family_src, name="family_table", width=460, height=250,
                                  index_position=None, visible=bool(s.members),
                                  columns=[m.TableColumn(field=k, title=t, width=_COLUMN_WIDTH[k])
                                           for k, t in FAMILY_COLUMNS])
        title = m.Div(text=f"<b>dvsc tune</b>: {html.escape(s.spec.name)} &mdash; {html.escape(_shown_path(s.path))} "
                      f"({s.plant.n} states, ts = {s.plant.ts:g} s)", width=1500)
        controls = layouts.column(w["alpha"], w["rho_log10"], w["phi_log10"], w["phi_from_noise"], w["target"],
                                  w["q_log10"],
                                  w["crossover_log10"], w["hyperplane"], w["poles"], w["augmentation"],
                                  w["feedforward"], w["member"], m.Div(text="<hr>", width=280), w["save_path"],
                                  w["overwrite"], w["save"], w["save_status"], width=300)
        if s.disturbances:
            pes_a, pes_b = f_pes, f_cum
        else:  # no empty axes: say why there is no PES panel
            pes_a = m.Div(name="pes_note", width=PLOT_W, stylesheets=sty, text=(
                "<p><b>PES spectrum and cumulative 3-sigma, 3-sigma PES, sigma_S / phi</b>: not available for this "
                "file: no disturbance models (give <code>[[disturbances]]</code>, or a scenario's "
                "<code>sensor_noise</code>, <code>noise</code> or <code>sinusoids</code>).</p>"))
            pes_b = m.Div(width=PLOT_W)
        plots = layouts.column(layouts.row(f_loop, f_rec), layouts.row(f_s, pes_a), layouts.row(f_y, f_u),
                               layouts.row(f_sp, pes_b))
        side = layouts.column(self.status, self.readout, self.warn, self.family_status, self.family, width=465)
        self.doc.add_root(layouts.column(title, layouts.row(controls, plots, side)))
        self.doc.title = f"dvsc tune: {s.spec.name}"

    def _titles(self) -> None:
        w = self.w
        rho = self._log("rho_log10")
        what = "Qd = rho C'C" if w["hyperplane"].value == "qltr" else "factor on Qd"
        w["rho_log10"].title = f"rho = {num(rho)} ({what})"
        w["rho_log10"].disabled = w["hyperplane"].value == "placement"
        w["phi_log10"].title = f"phi = {num(self._log('phi_log10'))} (boundary layer)"
        src = "Q0" if w["target"].value == "kalman" else "Q of the [[disturbances]]"
        w["q_log10"].title = f"Q scale = {num(self._log('q_log10'))} (Kalman Q = scale {src})"
        w["crossover_log10"].title = f"target crossover = {num(self._log('crossover_log10'))} rad/s"
        kal = w["target"].value in ("kalman", "disturbances")
        w["q_log10"].visible, w["crossover_log10"].visible = kal, not kal
        w["poles"].visible = w["hyperplane"].value == "placement"
        w["feedforward"].disabled = w["augmentation"].value == "none"

    def _log(self, name: str) -> float:
        v = self.w[name].value
        start = self._exact.get(name)
        return start[1] if start is not None and v == start[0] else snap(10 ** v)

    def settings(self) -> TuneSettings:
        """The settings the controls show now."""
        w = self.w
        aug = w["augmentation"].value
        return TuneSettings(
            alpha=round(float(w["alpha"].value), ALPHA_DECIMALS), rho=self._log("rho_log10"),
            phi=self._log("phi_log10"),
            target=w["target"].value, q_scale=self._log("q_log10"),
            crossover=self._log("crossover_log10"), hyperplane=w["hyperplane"].value,
            poles=_parse_poles(w["poles"].value) if w["hyperplane"].value == "placement" else (),
            augmentation=aug, feedforward=bool(w["feedforward"].active) and aug != "none", member=w["member"].value)

    # ------------------------------------------------------------------
    def _changed(self, attr: str, old: Any, new: Any) -> None:
        if self.w["hyperplane"].value == "placement" and not self.w["poles"].value.strip() and self._view is not None:
            self.w["poles"].value = ", ".join(_pole_text(p) for p in self.session.default_poles(self._view))
        self._titles()
        self.request_update()

    def _apply(self, view: Any) -> None:
        self._view = view
        for k, data in plot_data(view).items():
            self.src[k].data = data
        self.readout.text = readout_html(view)
        self.warn.text = warnings_html(view)
        tc = view.target.crossover if view.target is not None else None
        for sp in self.wc_spans:
            sp.visible = tc is not None
            if tc is not None:
                sp.location = tc
        self.figs["sensitivity"].title.text = f"sensitivity |S| of the implemented loop ({view.member})"

    def _apply_slow(self, view: Any, slow: Any) -> None:
        set_table_data(self.family, family_data(slow))
        fam = slow.family
        self.family_status.text = (f"family ({slow.seconds:.2f} s): {html.escape(fam.summary())}" if fam is not None
                                   else "family: the file has no [family]")
        self.warn.text = warnings_html(view, slow)

    def _phi_from_noise(self) -> None:
        """Set phi to LAYER_SIGMAS sigma_S of the loop shown (issue 11.1's rule: S inside the layer ~always)."""
        v = self._view
        sig = None if v is None or v.pes is None else v.pes.sigma_S
        if not sig:
            self.w["save_status"].text = "phi from the noise: no sigma_S for this setting (no disturbance models)"
            return
        x = math.log10(snap(LAYER_SIGMAS * sig, up=True))
        sl = self.w["phi_log10"]
        sl.start, sl.end = min(sl.start, math.floor(x)), max(sl.end, math.ceil(x))
        sl.value = x


def _shown_path(path: str) -> str:
    rel = os.path.relpath(os.path.abspath(path))
    return path if rel.startswith("..") else rel


def _pole_text(p: complex) -> str:
    c = complex(p)
    return f"{c.real:.6g}" if c.imag == 0 else f"{c.real:.6g}{c.imag:+.6g}j"


def make_document(session: TuneSession, workers: Workers) -> Any:
    """A Bokeh application handler body: ``doc -> None`` building one :class:`TunerApp` per page.

    Parameters
    ----------
    session : TuneSession
    workers : Workers

    Returns
    -------
    callable

    Raises
    ------
    Nothing
        The page is built when Bokeh calls the function.

    Examples
    --------
    >>> callable(make_document(None, None))
    True
    """
    def modify(doc: Any) -> None:
        TunerApp(session, doc, workers)

    return modify
