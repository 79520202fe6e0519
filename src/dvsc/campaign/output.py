"""The campaign's readable results: ``summary.json``, ``index.html`` and the figures, replaced atomically.

Under ``OUT/campaign/`` beside the store: ``figures/`` (replaced as a whole
by :func:`dvsc._fs.replace_dir`: histograms, box plots per factor), then
``summary.json`` and ``index.html`` (each by :func:`dvsc._fs.write_text_atomic`),
and ``OUT/index.html`` when the design-file index lists campaigns. Numbers
are written by :mod:`dvsc._format` (via :mod:`dvsc.report.html`).
"""

from __future__ import annotations

import math
from pathlib import Path
from typing import Any

from .._format import num, percent, quantity
from .._fs import dump_json, replace_dir, write_text_atomic
from ..report import html as H
from ..report.draw_campaign import CAMPAIGN_MAX_BOXES
from .summary import PERCENTILES

__all__ = ["write_outputs", "FIGURES"]

#: The figures' folder under ``OUT/campaign``.
FIGURES = "figures"


def _value(v: Any, unit: str) -> str:
    if v is None:
        return "-"
    if isinstance(v, float) and math.isinf(v):
        return "never" if unit == "s" else num(v)
    return quantity(v, unit) if unit else num(v)


def _where(at: dict) -> str:
    return ", ".join(f"{k} {num(v) if isinstance(v, float) else v}" for k, v in at.items())


def _metric_rows(doc: dict) -> list:
    rows = []
    for m, d in doc["metrics"].items():
        u = d["unit"]
        w = d["worst"]
        rows.append([m, u or "-", d["runs"], *(_value(d["percentiles"][f"{q:g}"], u) for q in PERCENTILES),
                     _value(w["value"], u) if w else "-", _where(w["at"]) if w else "-",
                     d["undefined"], d["infinite"]])
    return rows


def _figures(doc: dict) -> dict[str, str]:
    """File name -> caption of each figure."""
    out = {"histograms.png": "Distribution of each metric over all runs (vertical lines: 50, 95, 99.9 %)."}
    if doc["factors"] and doc["metrics"]:
        out["factors.png"] = ("Each metric (rows) at each value of every factor (columns): boxes 25-75 %, whiskers "
                              "5-95 %, dot: worst" + (f"; at most {CAMPAIGN_MAX_BOXES} boxes per factor (the largest "
                                                      "95th percentiles)" if any(len(v) > CAMPAIGN_MAX_BOXES for v in
                                                                                  doc["axes"].values()) else "") + ".")
    return out


def _build_figures(doc: dict, files: dict[str, str]):
    from ..report.draw_campaign import plot_campaign_factors, plot_campaign_histograms
    from ..report.primitives import save_figure

    def build(tmp: Path) -> None:
        save_figure(plot_campaign_histograms(doc, pyplot=False), tmp / "histograms.png")
        if "factors.png" in files:
            save_figure(plot_campaign_factors(doc, pyplot=False), tmp / "factors.png")

    return build


def _dual(doc: dict) -> list:
    """A two-actuator campaign: the design its runs use, and the controllers side by side (median / worst)."""
    d = doc["design"]
    c = d["choice"]
    v, b = c["dvsc"], c["baseline"]
    out = [H.paragraph(f"Two actuators: every run is {doc['transient_steps']} unscored and {doc['scored_steps']} scored "
                       "steps of the stroke-limited track following of dvsc simulate (PZT stroke "
                       f"{quantity(doc['stroke'], doc['units'].get('three_sigma_pes') or '')}), for the design of dvsc design ({d['source']}): the dual-stage DVSC at "
                       f"target crossover {quantity(v['crossover_hz'], 'Hz')}, PZT noise {num(v['pzt_noise'])}, PZT "
                       f"weight {num(v['pzt_weight'])}, rho {num(v['rho'])}; the baseline at VCM / PZT crossovers "
                       f"{quantity(b['vcm_crossover_hz'], 'Hz')} / {quantity(b['pzt_crossover_hz'], 'Hz')}.")]
    by = doc["factors"].get("controller")
    if by:
        ms = list(by)
        rows = [[by[ms[0]][i]["value"]] + [f"{_value(by[m][i]['p50'], doc['metrics'][m]['unit'])} / "
                                           f"{_value(by[m][i]['worst'], doc['metrics'][m]['unit'])}" for m in ms]
                for i in range(len(by[ms[0]]))]
        out += [H.heading("Controllers (median / worst over the members and seeds)", 3),
                H.table(["controller"] + ms, rows)]
    return out


def _page(doc: dict, files: dict[str, str]) -> str:
    run = doc["run"]
    parts = [H.heading("Campaign"),
             H.paragraph(f"{num(doc['runs'])} runs ({' x '.join(f'{len(v)} {k}' for k, v in doc['axes'].items())}), "
                         f"{num(float(run['steps']))} simulated steps, {run['chunks']} chunks: {run['computed']} "
                         f"computed now, {run['kept']} kept from an earlier run (verified)"
                         + (f", {run['rejected']} rejected and recomputed" if run["rejected"] else "")
                         + f"; {quantity(run['seconds'], 's')} on {run['engine']}."),
             H.paragraph(f"Store: {run['store']} (xarray: dvsc.campaign.open_results). Seeds: {doc['seed_rule']}.",
                         cls="small")]
    if doc.get("controller"):  # which controller ran (a [rules] file: the rules' DVSC)
        parts.append(H.paragraph(doc["controller"]))
    if doc.get("kind") == "dual-stage":
        parts += _dual(doc)
    if doc["design_errors"]:
        parts.append(H.warnings([f"{k}: {v} (its runs are NaN, not stable)" for k, v in doc["design_errors"].items()]))
    parts += [H.warnings(doc.get("warnings", ())), H.heading("Metrics", 3),
              H.table(["metric", "unit", "runs", *(f"{q:g} %" for q in PERCENTILES), "worst", "worst at",
                       "undefined", "infinite"], _metric_rows(doc))]
    un = doc["unstable"]
    if un is not None:
        parts.append(H.paragraph(f"Not stable: {un['runs']} of {num(doc['runs'])} runs ({percent(100 * un['fraction'])})."))
    if doc["worst_members"]:
        head = doc["headline"]
        unit = doc["metrics"][head]["unit"] if head else ""
        hdr = ["member"] + ([f"worst {head}", f"median {head}"] if head else []) + (["not stable"] if un else [])
        rows = []
        for r in doc["worst_members"]:
            row = [r["member"]]
            if head:
                row += [_value(r["worst"], unit), _value(r["median"], unit)]
            if un:
                row.append(percent(100 * r["unstable"]))
            rows.append(row)
        parts += [H.heading("Worst members", 3), H.table(hdr, rows)]
    parts.append(H.heading("Figures", 3))
    for f, cap in files.items():
        parts.append(H.figure(f"{FIGURES}/{f}", cap))
    return H.page(f"dvsc campaign: {doc['name']}", parts, back=("../index.html", "all results"))


def write_outputs(cdir: Path, doc: dict) -> None:
    """Write the figures, ``summary.json`` and ``index.html`` of a campaign into ``cdir`` (module docstring).

    Parameters
    ----------
    cdir : Path
        ``OUT/campaign``.
    doc : dict
        The summary document, with its ``run`` and ``name`` entries.
    """
    files = _figures(doc)
    replace_dir(cdir, FIGURES, _build_figures(doc, files))
    write_text_atomic(cdir / "summary.json", dump_json(doc))
    write_text_atomic(cdir / "index.html", _page(doc, files))
    from ..project import output as PO  # the design-file index lists the results present

    if "campaign" in getattr(PO, "RESULTS", {}):
        PO.write_index(cdir.parent, doc["name"])
