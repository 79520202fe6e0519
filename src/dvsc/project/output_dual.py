"""Output directories of ``dvsc design / simulate / sweep`` on a two-actuator file (issue 17).

The layout and the crash safety are those of :mod:`dvsc.project.output` (``OUT/<command>/`` built
beside and swapped in, ``OUT/index.html`` updated under the lock):

* ``OUT/design/``: ``design.json`` (everything at full precision, the cache block under
  ``"cache"``), ``index.html`` (plant, the comparison table of the dual-stage DVSC and the
  decoupled baseline, both searches, the family, notes) and the figures ``dual-pes.png`` (PES
  spectrum and cumulative 3-sigma), ``dual-sensitivity.png`` (``|S|`` and the loop's two paths),
  ``dual-stroke.png`` (the PZT displacement of the stroke-limited runs against the stroke),
  ``dual-family.png`` (with a ``[family]``) - :mod:`dvsc.report.draw_dual`;
* ``OUT/simulate/``: ``metrics.json``, ``index.html`` (one row per member and controller: PES, PZT
  3-sigma, time at the limit, worst excursion) and ``stroke-<member>.png``;
* ``OUT/sweep/``: ``sweep.json``, ``sweep.csv``, ``index.html`` and ``heatmap-<field>.png``.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

from .._format import db, deg, num, percent, quantity, yesno
from .._fs import dump_json, unique_names
from ..report import html as H
from ..report.draw_dual import SWEEP_TITLES, plot_dual_design, plot_dual_stroke, plot_dual_sweep
from ..report.primitives import new_figure
from .output import _publish, _save

__all__ = ["write_dual_design", "write_dual_simulation", "write_dual_sweep", "DESIGN_FIGURES"]

#: The design page's figures: file, kind (:func:`dvsc.report.draw_dual.plot_dual_design`), caption.
DESIGN_FIGURES = (
    ("dual-pes.png", "pes", "PES spectrum of the random part and cumulative 3-sigma PES (RRO lines included), nominal "
                            "plant: dual-stage DVSC vs the decoupled baseline"),
    ("dual-sensitivity.png", "sensitivity", "Sensitivity |S| from output disturbance to PES and |T| (top); the loop "
                                            "broken at the sensor split into its VCM and PZT paths (bottom)"),
    ("dual-stroke.png", "stroke", "PZT displacement of the stroke-limited runs against the stroke (red), and its "
                                  "distribution with the linear model's demand (dotted)"),
    ("dual-family.png", "family", "Analytic 3-sigma PES of both controllers on every member of the family"),
)


def _plant_table(chk: Any) -> Any:
    p = chk.plant
    rows = [["sample time", quantity(p.ts, "s")], ["states (both actuators, delays)", p.n],
            ["PZT stroke", quantity(p.stroke, p.output_unit)],
            ["track pitch", quantity(p.track_pitch, p.output_unit) if p.track_pitch else "not given"]]
    for a in (p.vcm, p.pzt):
        modes = "; ".join(f"{num(g)} at {quantity(f, 'Hz')}, damping {num(z)}" if f > 0 else f"rigid body {num(g)}"
                          for g, f, z in a.modes)
        rows.append([f"{a.name} (input {a.input_unit}, delay {num(a.input_delay)} sample, gain {num(a.gain)})", modes])
    rows.append(["disturbances", ", ".join(d.name for d in chk.setup.disturbances)])
    return H.table(["quantity", "value"], rows)


def _points_table(points: tuple, keys: tuple) -> Any:
    rows = []
    for pt in points:
        vals = [num(pt[k]) if isinstance(pt.get(k), float) else str(pt.get(k, "-")) for k in keys]
        pes = pt.get("pes_percent")
        rows.append(vals + [percent(pes) if pes is not None else "-", yesno(bool(pt.get("feasible"))),
                            pt.get("reason") or ""])
    return H.table([*keys, "3-sigma PES (nominal)", "feasible", "why not"], rows)


def _choice_table(run: Any) -> Any:
    d = run.design
    k = d.dvsc
    pt = d.dvsc_search.best_point
    b = d.baseline.parameters
    rows = [["DVSC: target crossover, PZT noise (relative)", f"{quantity(pt['crossover_hz'], 'Hz')}, "
                                                          f"{num(pt['pzt_noise'])}"],
            ["DVSC: rho, PZT weight (relative), R (absolute)", f"{num(k.rho)}, {num(k.pzt_weight)}, "
                                                             f"{[num(x) for x in k.R]}"],
            ["DVSC: alphas, phi, K per channel (eqs. 2.42-2.47)", f"{[num(x) for x in k.alphas]}, "
                                                                 f"{[num(x) for x in k.parameters.phi]}, "
                                                                 f"{[num(x) for x in k.parameters.K]}"],
            ["DVSC: sigma_S per channel (phi = layer_sigmas sigma_S)", str([num(x) for x in k.sigma_S])],
            ["DVSC: observer", f"{getattr(k, 'observer', 'prediction')} (the law on "
                               + ("x_hat(k|k), the filter form" if getattr(k, "observer", "prediction") == "current"
                                  else "x_hat(k|k-1), the prediction form of eq. 2.28") + ")"],
            ["DVSC: controller blocks", ", ".join(x.name for blocks in k.plant.input_blocks for x in blocks) or "none"],
            ["DVSC: chosen at level", f"{d.dvsc_search.level} ({d.dvsc_search.n_feasible}/{len(d.dvsc_search.points)} "
                                      "nominal grid points feasible)"],
            ["baseline: VCM PID crossover, notches", f"{quantity(b['vcm']['crossover_hz'], 'Hz')}, "
                                                     f"{', '.join(b['vcm']['notches']) or 'none'}"],
            ["baseline: PZT integral crossover, notches", f"{quantity(b['pzt']['crossover_hz'], 'Hz')}, "
                                                          f"{', '.join(b['pzt']['notches']) or 'none'}"],
            ["baseline: chosen at level", f"{d.baseline_search.level} ({d.baseline_search.n_feasible}/"
                                          f"{len(d.baseline_search.points)} nominal grid points feasible)"]]
    return H.table(["", "value"], rows)


def _family_table(design: Any) -> Any:
    fam = design.family
    rows = []
    for i, m in enumerate(fam.members):
        row = [m]
        for c in fam.controllers:
            a = fam.rows[c][i]
            row += ([percent(a.three_sigma_percent) if a.three_sigma_percent is not None else num(a.three_sigma),
                     db(a.gm_db) if a.gm_db is not None else "-", deg(a.pm_deg) if a.pm_deg is not None else "-",
                     db(a.peak_sensitivity_db), percent(100 * a.stroke_fraction) if a.stroke_fraction is not None
                     else "-"] if a.stable else ["UNSTABLE", "", "", "", ""])
        rows.append(row)
    head = ["member"] + [f"{c}: {x}" for c in fam.controllers for x in ("3-sigma PES", "GM", "PM", "peak |S|",
                                                                        "PZT 3-sigma / stroke")]
    return H.table(head, rows)


def write_dual_design(run: Any, out: str | Path, cache_block: dict) -> Path:
    """Write ``out/design/`` of a two-actuator file (module docstring) and update ``out/index.html``.

    Parameters
    ----------
    run : DualDesignRun
    out : path
    cache_block : dict
        Stored under ``"cache"`` in ``design.json`` (for ``--design``).

    Returns
    -------
    Path
        ``out/design``.
    """
    d = run.design

    def build(folder: Path) -> None:
        doc = run.to_dict()
        doc["cache"] = cache_block
        (folder / "design.json").write_text(dump_json(doc), encoding="utf-8")
        figs = [(f, k, cap) for f, k, cap in DESIGN_FIGURES if (k != "family" or d.family is not None)
                and (k != "stroke" or d.simulations)]
        for fname, kind, _ in figs:
            fig, axes = new_figure(*((2, 1) if kind in ("pes", "sensitivity", "stroke") else (1, 1)),
                                   figsize=(7.5, 6.5) if kind != "family" else (8.0, 4.8))
            plot_dual_design(d, ax=axes, figure=kind)
            _save(fig, folder / fname)
        parts = [H.paragraph(run.spec.description), H.paragraph(H.Html(
            f"File {H.code(run.spec.path)} (two actuators); every number at full precision in "
            f"{H.link('design.json', 'design.json')}."))]
        parts += [H.paragraph("Note: " + x, cls="small") for x in run.check.notes]
        if d.notes:
            parts.append(H.warnings(list(d.notes)))
        parts += [H.heading("Plant"), _plant_table(run.check),
                  H.heading("Dual-stage DVSC vs the decoupled baseline"),
                  H.table(list(d.HEADER), d.rows()),
                  H.paragraph("Crossovers: each loop broken at its actuator input with the other closed, and the "
                              "loop broken at the sensor; margins of the loop broken at the sensor. PZT stroke use: "
                              "the analytic 3-sigma of its displacement over the stroke (the design keeps it below "
                              f"{percent(100 * d.settings.stroke_fraction)}); the stroke-limited run clips it at the "
                              "end stop.", cls="small"),
                  H.heading("Chosen designs"), _choice_table(run),
                  H.heading("DVSC search (nominal plant)"),
                  _points_table(d.dvsc_search.points, ("crossover_hz", "pzt_noise", "pzt_weight", "rho", "alphas",
                                                       "observer")),
                  H.heading("Baseline search (nominal plant)"),
                  _points_table(d.baseline_search.points, ("vcm_crossover_hz", "pzt_crossover_hz"))]
        if d.family is not None:
            parts += [H.heading("Family"), _family_table(d)]
        parts += [H.figure(f, cap) for f, _, cap in figs]
        (folder / "index.html").write_text(H.page(f"dvsc design: {run.spec.name} (dual stage)", parts,
                                                  back=("../index.html", "all results")), encoding="utf-8")

    return _publish(out, "design", build, run.spec.name)


def write_dual_simulation(sim: Any, out: str | Path) -> Path:
    """Write ``out/simulate/`` of a two-actuator file (module docstring) and update ``out/index.html``.

    Parameters
    ----------
    sim : DualSimulationRun
    out : path

    Returns
    -------
    Path
        ``out/simulate``.
    """
    members = list(dict.fromkeys(sim.members))
    stem = {m: "stroke-" + m.replace("+", " plus ").replace("-", " minus ") for m in members}  # -5% and +5% differ
    names = unique_names(list(stem.values()), ext=".png", reserved=("index.html", "metrics.json"))
    ts = sim.spec.dual_stage.ts

    def build(folder: Path) -> None:
        (folder / "metrics.json").write_text(dump_json(sim.to_dict()), encoding="utf-8")
        for m in members:
            runs = {r.controller: r for mm, r in zip(sim.members, sim.runs) if mm == m}
            fig, axes = new_figure(2, 1, figsize=(7.5, 6.5))
            plot_dual_stroke(runs, ax=axes, ts=ts)
            _save(fig, folder / names[stem[m]])
        rows = []
        for m, r in zip(sim.members, sim.runs):
            rows.append([m, r.controller, percent(r.three_sigma_percent) if r.three_sigma_percent is not None
                         else num(r.three_sigma), num(r.pzt_three_sigma), percent(100 * r.fraction_at_limit),
                         percent(100 * r.fraction_command_limited),
                         percent(100 * r.worst_excursion) if r.worst_excursion is not None else "-",
                         num(r.max_displacement),
                         percent(100 * r.fraction_outside) if r.fraction_outside is not None else "-"])
        parts = [H.paragraph(f"Stroke-limited track following, {sim.runs[0].steps if sim.runs else 0} scored steps per "
                             f"run, stroke {num(sim.stroke)} ({sim.source}). Metrics at full precision in "
                             "metrics.json."),
                 H.table(["member", "controller", "3-sigma PES", "PZT 3-sigma", "time at the limit",
                          "command limited", "worst demand / stroke", "largest displacement",
                          "time outside the layers"], rows)]
        parts += [H.warning("Figure names: " + c) for c in names.collisions]
        parts += [H.figure(names[stem[m]], f"{m}: PZT displacement against the stroke") for m in members]
        (folder / "index.html").write_text(H.page(f"dvsc simulate: {sim.spec.name} (dual stage)", parts,
                                                  back=("../index.html", "all results")), encoding="utf-8")

    return _publish(out, "simulate", build, sim.spec.name)


def write_dual_sweep(res: Any, out: str | Path) -> Path:
    """Write ``out/sweep/`` of a two-actuator file (module docstring) and update ``out/index.html``.

    Parameters
    ----------
    res : DualSweepRun
    out : path

    Returns
    -------
    Path
        ``out/sweep``.
    """
    sw = res.sweep

    def build(folder: Path) -> None:
        (folder / "sweep.json").write_text(dump_json(res.to_dict()), encoding="utf-8")
        (folder / "sweep.csv").write_text(res.csv(), encoding="utf-8")
        parts = [H.paragraph(res.summary()), H.paragraph(
            f"Every cell: pzt_noise {num(sw.fixed['pzt_noise'])}, rho {num(sw.fixed['rho'])}, alphas "
            f"{[num(a) for a in sw.fixed['alphas']]} ({res.source}); nominal plant. Full precision in sweep.csv and "
            "sweep.json.")]
        for f in SWEEP_TITLES:
            if f == "three_sigma" or all(v is None for row in sw.table[f] for v in row):
                continue
            fig, ax = new_figure(figsize=(6.5, 4.4))
            plot_dual_sweep(sw, ax=ax, field=f)
            name = f"heatmap-{f.replace('_', '-')}.png"
            _save(fig, folder / name)
            title, unit = SWEEP_TITLES[f]
            parts.append(H.figure(name, f"{title}" + (f" ({unit})" if unit else "")))
        if sw.failures:
            parts.append(H.table(["crossover", "PZT weight", "why no design"],
                                 [[quantity(sw.crossover_hz[int(k.split(',')[0])], "Hz"),
                                   num(sw.pzt_weight[int(k.split(',')[1])]), v] for k, v in sorted(sw.failures.items())]))
        (folder / "index.html").write_text(H.page(f"dvsc sweep: {res.spec.name} (dual stage)", parts,
                                                  back=("../index.html", "all results")), encoding="utf-8")

    return _publish(out, "sweep", build, res.spec.name)
