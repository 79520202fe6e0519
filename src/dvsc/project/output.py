"""Output directories of ``dvsc design / simulate / sweep`` (written atomically).

``design``: ``design.json``, ``index.html``, ``loops.png`` (target and
compensator loops, sigma in dB vs rad/s), ``recovery.png`` (sigma of E_o),
``sensitivity.png``, ``autorho.png`` (with ``rho = "auto"``),
``robustness.png`` (with ``[family]``).
``simulate``: ``metrics.json``, ``index.html``, one ``<scenario>.png`` per
scenario (position, control, sliding function with +/-phi).
``sweep``: ``sweep.json``, ``sweep.csv``, ``index.html``, one heat map
``heatmap-<field>.png`` per field.
"""

from __future__ import annotations

import math
import re
from html import escape
from pathlib import Path

import numpy as np

from .util import dump_json, fmt

__all__ = ["write_design", "write_simulation", "write_sweep", "slug"]

_CSS = """body{font-family:Helvetica,Arial,sans-serif;max-width:1100px;margin:1.5em auto;padding:0 1em;color:#222}
table{border-collapse:collapse;font-size:.9em}th,td{border:1px solid #ccc;padding:3px 6px;text-align:left}
th{background:#f3f3f3}img{max-width:100%;border:1px solid #ddd}.warn{color:#8a1010;font-weight:600}
code{background:#f6f6f6;padding:0 3px}"""


def slug(name: str) -> str:
    s = re.sub(r"[^A-Za-z0-9]+", "-", name).strip("-").lower()
    return s or "scenario"


def _page(title: str, body: str) -> str:
    return (f"<!DOCTYPE html>\n<html lang=\"en\"><head><meta charset=\"utf-8\"><title>{escape(title)}</title>"
            f"<style>{_CSS}</style></head><body>\n{body}\n</body></html>\n")


def _table(header, rows) -> str:
    h = "".join(f"<th>{escape(str(x))}</th>" for x in header)
    r = "".join("<tr>" + "".join(f"<td>{escape(str(x))}</td>" for x in row) + "</tr>" for row in rows)
    return f"<table><tr>{h}</tr>{r}</table>"


def _atomic(out, build) -> Path:
    from ..reproduce.output import atomic_directory

    out = Path(out)
    with atomic_directory(out) as tmp:
        build(Path(tmp))
    return out


def _save(fig, path: Path) -> None:
    from ..report.plots import save_figure

    save_figure(fig, path)


def write_design(run, out) -> Path:
    from ..report.plots import mark_frequency, new_figure, sigma_plot

    c = run.check
    w = c.omega
    nyq = math.pi / c.plant.ts

    def build(d: Path) -> None:
        (d / "design.json").write_text(dump_json(run.to_dict()), encoding="utf-8")
        # loops
        fig, ax = new_figure(title=f"{run.spec.name}: target and compensator loops")
        curves = [{"omega": w, "sv": run.target_loop.sigma_loop, "label": "target C Phi H", "linewidth": 2.2, "color": "k"}]
        for a in run.analyses:
            curves.append({"omega": w, "sv": a.recovery.compensator.sigma_loop,
                           "label": "compensator G K" + ("" if a.rho is None else f", rho = {a.rho:.3g}")})
        sigma_plot(curves, ax=ax, nyquist=nyq if w[-1] >= nyq * 0.999 else None)
        if c.target.crossover:
            mark_frequency(ax, c.target.crossover, f"target crossover {c.target.crossover:.4g} rad/s")
        _save(fig, d / "loops.png")
        fig, ax = new_figure(title="Recovery error E_o = C Phi H - G K (eq. 4.7)")
        sigma_plot([{"omega": w, "sv": a.recovery.sigma_E, "label": "E_o" + ("" if a.rho is None else f", rho = {a.rho:.3g}")}
                    for a in run.analyses], ax=ax)
        _save(fig, d / "recovery.png")
        fig, ax = new_figure(title="Sensitivity S = 1/(1 + G K)")
        sigma_plot([{"omega": w, "sv": a.recovery.compensator.sigma_S, "label": "S" + ("" if a.rho is None else f", rho = {a.rho:.3g}")}
                    for a in run.analyses], ax=ax)
        _save(fig, d / "sensitivity.png")
        figs = ["loops.png", "recovery.png", "sensitivity.png"]
        if run.auto is not None:
            fig, ax = new_figure(title="Auto rho: recovery error vs rho")
            pts = [(r, e) for r, e, f in run.auto.scan if e is not None]
            if pts:
                ax.semilogx([p[0] for p in pts], [p[1] for p in pts], "o-", color="#0000cc")
            ax.axhline(run.auto.tolerance_db, color="#cc0000", linestyle="--", label=f"tolerance {run.auto.tolerance_db:g} dB")
            if math.isfinite(run.auto.rho):
                ax.axvline(run.auto.rho, color="0.3", linestyle=":", label=f"chosen rho = {run.auto.rho:.3g}")
            ax.set_xlabel("rho")
            ax.set_ylabel("relative recovery error below crossover (dB)")
            ax.grid(True, which="both", linewidth=0.4, alpha=0.6)
            ax.legend(fontsize=8)
            _save(fig, d / "autorho.png")
            figs.append("autorho.png")
        if run.robustness is not None:
            fig, ax = new_figure(figsize=(7.5, 4.6))
            run.robustness.plot(ax=ax)
            _save(fig, d / "robustness.png")
            figs.append("robustness.png")
        (d / "index.html").write_text(_design_html(run, figs), encoding="utf-8")

    return _atomic(out, build)


def _design_html(run, figs) -> str:
    c = run.check
    p = c.parameters
    dg = c.diagnostics
    parts = [f"<h1>dvsc design: {escape(run.spec.name)}</h1>", f"<p>{escape(run.spec.description)}</p>",
             f"<p>File <code>{escape(run.spec.path)}</code>. Numbers in <code>design.json</code>.</p>"]
    for wtxt in c.warnings:
        parts.append(f"<p class=\"warn\">Warning: {escape(wtxt)}</p>")
    parts.append("<h2>Plant</h2>")
    parts.append(_table(["quantity", "value"], [
        ["design states", c.plant.n], ["ts (s)", f"{c.plant.ts:g}"],
        ["discrete zeros", ", ".join(fmt(z) for z in dg.zeros) or "none"],
        ["zeros outside unit circle", ", ".join(fmt(z) for z in dg.zeros_outside) or "none"],
        ["controllability margin", f"{dg.controllability_margin:.3g}"], ["observability margin", f"{dg.observability_margin:.3g}"],
        ["state scaling (decades)", f"{dg.scaling_decades:.1f}"], ["cond(scaled A)", f"{dg.condition_scaled_A:.3g}"],
    ]))
    parts.append("<h2>DVSC parameters (eqs. 2.42-2.47)</h2>")
    parts.append(_table(["alpha", "dt", "phi", "K", "gamma", "epsilon"], [[f"{getattr(p, k):.6g}" for k in ("alpha", "dt", "phi", "K", "gamma", "epsilon")]]))
    parts.append("<h2>Target filter</h2>")
    parts.append(_table(["quantity", "value"], [
        ["H = A M", ", ".join(f"{x:.6g}" for x in c.target.H.ravel())],
        ["crossover (rad/s)", fmt(c.target.crossover) if c.target.crossover else "none"],
        ["Riccati residual", f"{c.target.residual:.2g}"],
    ]))
    parts.append("<h2>Hyperplanes</h2>")
    rows = []
    for a in run.analyses:
        s = a.summary()
        rows.append([("-" if a.rho is None else f"{a.rho:.4g}"), f"{a.recovery_error_db:.2f}", fmt(a.crossover) if a.crossover else "-",
                     fmt(s["gain_margin_db"]), fmt(s["phase_margin_deg"]), f"{20 * math.log10(a.peak_sensitivity):.2f}",
                     "-" if a.riccati_residual is None else f"{a.riccati_residual:.2g}",
                     "-" if a.eigvec_condition is None else f"{a.eigvec_condition:.2g}", a.closed_loop_stable,
                     ", ".join(f"{x:.4g}" for x in a.G.ravel())])
    parts.append(_table(["rho", "recovery error (dB, rel., below crossover)", "crossover (rad/s)", "GM (dB)", "PM (deg)",
                         "max|S| (dB)", "Riccati residual", "cond(eigvecs A - BF)", "stable inside layer", "G"], rows))
    if run.auto is not None:
        parts.append("<h2>Auto rho</h2>")
        parts.append(f"<p>{escape(run.auto.message)}</p>")
    if run.robustness is not None:
        rb = run.robustness
        parts.append("<h2>Robustness over the plant family</h2>")
        parts.append(f"<p>{escape(rb.summary())}</p>")
        parts.append(_table(["#", "member", "stable", "spectral radius", "GM (dB)", "PM (deg)", "max|S| (dB)"],
                            [[i, m.name, m.stable, f"{m.spectral_radius:.5g}", fmt(m.gain_margin_db), fmt(m.phase_margin_deg),
                              fmt(20 * math.log10(m.peak_sensitivity)) if m.peak_sensitivity > 0 else "-"] for i, m in enumerate(rb.members)]))
    for f in figs:
        parts.append(f"<figure><img src=\"{f}\" alt=\"{f}\"><figcaption>{f}</figcaption></figure>")
    return _page(f"dvsc design {run.spec.name}", "\n".join(parts))


def write_simulation(sim, out) -> Path:
    from ..report.plots import new_figure, sliding_plot, time_plot

    def build(d: Path) -> None:
        (d / "metrics.json").write_text(dump_json(sim.to_dict()), encoding="utf-8")
        figs = []
        for r in sim.runs:
            res = r.result
            fig, axes = new_figure(3, 1, figsize=(7.0, 8.0), sharex=True, title=r.scenario.name)
            time_plot([{"t": res.t, "y": res.y * r.scale, "label": "y"}, {"t": res.t, "y": res.r * r.scale, "label": "set point", "linestyle": "--"}],
                      ax=axes[0], ylabel=f"Position ({r.unit})")
            time_plot([{"t": res.t, "y": res.u, "label": "u"}], ax=axes[1], ylabel="Control u")
            sliding_plot(res.t, res.s_hat, res.phi, ax=axes[2], symlog=bool(np.max(np.abs(res.s_hat)) > 10 * res.phi))
            name = f"{slug(r.scenario.name)}.png"
            _save(fig, d / name)
            figs.append((r, name))
        body = [f"<h1>dvsc simulate: {escape(sim.design.spec.name)}</h1>",
                f"<p>Design rho = {sim.design.design.rho}. Metrics in <code>metrics.json</code>.</p>"]
        rows = []
        for r, _ in figs:
            m = r.metrics
            st = m.get("settling_time")
            rows.append([r.scenario.name, r.scenario.kind, "-" if st is None or not math.isfinite(st) else f"{st * 1e3:.3g}",
                         f"{m['peak_error']:.4g}", f"{m['rms']:.4g}", f"{m['peak_u']:.4g}", f"{100 * m['fraction_outside']:.1f}",
                         m["returned_to_boundary_layer"], m["reaching_condition_held"]])
        body.append(_table(["scenario", "kind", "settling (ms)", f"peak error", "rms error", "peak |u|", "% outside layer",
                            "inside at end", "reaching condition held"], rows))
        for r, name in figs:
            body.append(f"<figure><img src=\"{name}\" alt=\"{escape(name)}\"><figcaption>{escape(r.scenario.name)}</figcaption></figure>")
        (d / "index.html").write_text(_page(f"dvsc simulate {sim.design.spec.name}", "\n".join(body)), encoding="utf-8")

    return _atomic(out, build)


def write_sweep(sw, out) -> Path:
    from ..report.plots import new_figure

    from .api import SWEEP_FIELDS

    def build(d: Path) -> None:
        (d / "sweep.json").write_text(dump_json(sw.to_dict()), encoding="utf-8")
        (d / "sweep.csv").write_text(sw.csv(), encoding="utf-8")
        body = [f"<h1>dvsc sweep: {escape(sw.spec.name)}</h1>", f"<p>{escape(sw.summary())}</p>",
                "<p>Tables in <code>sweep.csv</code> / <code>sweep.json</code>; x marks a grid point with no design.</p>"]
        for f in SWEEP_FIELDS:
            fig, ax = new_figure(figsize=(6.5, 4.2))
            sw.plot(f, ax=ax)
            name = f"heatmap-{f.replace('_', '-')}.png"
            _save(fig, d / name)
            body.append(f"<figure><img src=\"{name}\" alt=\"{name}\"><figcaption>{escape(f)}</figcaption></figure>")
        if sw.failures:
            body.append(_table(["alpha", "rho", "why no design"], [[f"{sw.alpha[i]:g}", f"{sw.rho[j]:g}", r] for (i, j), r in sorted(sw.failures.items())]))
        (d / "index.html").write_text(_page(f"dvsc sweep {sw.spec.name}", "\n".join(body)), encoding="utf-8")

    return _atomic(out, build)
