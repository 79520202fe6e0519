"""Output directories of ``dvsc design / simulate / sweep``.

``--out DIR`` is a container (the layout of every dvsc command, :mod:`dvsc._fs`):

* ``DIR/design/``: ``design.json``, ``index.html``, ``loops.png`` (target and
  compensator loops), ``recovery.png`` (E_o, eq. 4.7), ``sensitivity.png``,
  ``autorho.png`` (with ``rho = "auto"``), ``robustness.png`` (with ``[family]``), and with the servo
  sections (``[baseline]``, ``[[disturbances]]``, ``[[blocks]]``) the comparison of DVSC and the
  baseline (:mod:`dvsc.project.output_servo`: ``servo-sensitivity.png``, ``servo-pes.png``,
  ``servo-family.png``);
* ``DIR/simulate/``: ``metrics.json``, ``index.html``, one ``<scenario>.png``
  per scenario (names from :func:`dvsc._fs.unique_names`: collisions are
  suffixed and reported on the page and in ``metrics.json``);
* ``DIR/sweep/``: ``sweep.json``, ``sweep.csv``, ``index.html``, one heat map
  ``heatmap-<field>.png`` per column;
* ``DIR/index.html`` links the results present; ``DIR/.cache/`` holds the
  reusable design (:mod:`dvsc.project.cache`).

Each result directory is built beside and swapped in atomically
(:func:`dvsc._fs.replace_dir`), so a crash leaves the old result or the new
one. Pages are built with :mod:`dvsc.report.html` (the one HTML writer) and
figures with :mod:`dvsc.report.draw_project`.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

from .._faults import checkpoint
from .._format import db, deg, num, percent, quantity, settling, yesno
from .._fs import dump_json, lock, replace_dir, unique_names, write_text_atomic
from ..report import html as H
from ..report.draw_project import plot_project_design, plot_project_servo_runs, plot_project_simulation, \
    plot_project_sweep
from ..report.primitives import new_figure, save_figure
from .output_servo import servo_figures, servo_parts, servo_simulation_parts
from .results import SWEEP_FIELDS, SWEEP_TITLES, effort, position

__all__ = ["write_design", "write_simulation", "write_sweep", "write_index", "RESULTS"]

#: The result subdirectories of ``--out`` and what the index calls them.
RESULTS = {"design": "Design: loops, recovery error, margins", "simulate": "Simulation of the scenarios",
           "sweep": "Sweep over alpha x rho", "export": "The DVSC controller as C99 code (dvsc export)",
           "campaign": "Monte Carlo campaign"}


def _save(fig: Any, path: Path) -> None:
    save_figure(fig, path)
    checkpoint("project.figure")


def write_index(out: str | Path, name: str) -> Path:
    """``out/index.html``: links to the results present (written atomically, after they are in place)."""
    out = Path(out)
    rows = [[H.link(f"{k}/index.html", k), v] for k, v in RESULTS.items() if (out / k / "index.html").is_file()]
    page = H.page(f"dvsc: {name}", [H.table(["result", "what"], rows)])
    return write_text_atomic(out / "index.html", page)


def _publish(out: str | Path, key: str, build: Any, name: str) -> Path:
    with lock(out):  # the result and the index change together for other readers of out
        d = replace_dir(out, key, build)
        write_index(out, name)
    return d


def _warnings(c: Any) -> list:
    return [H.warnings(c.warnings)] + ([H.paragraph("Note: " + n, cls="small") for n in c.notes])


def _plant_table(run: Any) -> Any:
    c = run.check
    dg = c.diagnostics
    return H.table(["quantity", "value"], [
        ["design states", c.plant.n], ["sample time", quantity(c.plant.ts, "s")],
        ["discrete zeros", list(dg.zeros) or "none"],
        ["zeros outside the unit circle", list(dg.zeros_outside) or "none"],
        ["controllability margin (scaled PBH)", dg.controllability_margin],
        ["observability margin (scaled PBH)", dg.observability_margin],
        ["state scaling (decades)", dg.scaling_decades]])


def _design_rows(run: Any) -> list:
    rows = []
    for a in run.analyses:
        rows.append(["-" if a.rho is None else num(a.rho), db(a.recovery_error_db),
                     quantity(a.crossover, "rad/s") if a.crossover else "none",
                     db(a.gain_margin_db) if a.gain_margin_db is not None else (a.margin_note or "-"),
                     deg(a.phase_margin_deg) if a.phase_margin_deg is not None else "-",
                     db(a.peak_sensitivity_db) if a.peak_sensitivity_db is not None else "-",
                     a.riccati_residual, yesno(a.closed_loop_stable), list(a.G.ravel())])
    return rows


def _family_table(rb: Any) -> Any:
    rows = [[m.name, ", ".join(f"{k.removeprefix('plant.')} x {num(v)}" for k, v in m.changes.items()) or "nominal",
             yesno(m.stable), m.spectral_radius, db(m.gain_margin_db) if m.gain_margin_db is not None else "-",
             deg(m.phase_margin_deg) if m.phase_margin_deg is not None else "-",
             db(m.peak_sensitivity_db) if m.peak_sensitivity_db is not None else "-"] for m in rb.members]
    return H.table(["member", "changes", "stable", "spectral radius", "GM", "PM", "max|S|"], rows)


def write_design(run: Any, out: str | Path, cache_block: dict) -> Path:
    """Write ``out/design/`` (see the module docstring) and update ``out/index.html``.

    Parameters
    ----------
    run : DesignRun
    out : path
        The ``--out`` directory.
    cache_block : dict
        The reusable design, stored under ``"cache"`` in ``design.json`` (for ``--design``).

    Returns
    -------
    Path
        ``out/design``.
    """
    c, p = run.check, run.check.parameters

    def build(d: Path) -> None:
        doc = run.to_dict()
        doc["cache"] = cache_block
        (d / "design.json").write_text(dump_json(doc), encoding="utf-8")
        figs = [("loops.png", "loops", "Target loop and compensator loop(s) (singular values)"),
                ("recovery.png", "recovery", "Recovery error E_o = C Phi H - G K (eq. 4.7)"),
                ("sensitivity.png", "sensitivity", "Sensitivity S = 1/(1 + G K) at the plant output")]
        if run.auto is not None:
            figs.append(("autorho.png", "autorho", "Auto rho: recovery error against rho"))
        if run.robustness is not None:
            figs.append(("robustness.png", "robustness", "Peak sensitivity of every family member"))
        for fname, kind, _ in figs:
            fig, ax = new_figure(figsize=(7.5, 4.6) if kind == "robustness" else (7.0, 4.6))
            plot_project_design(run, ax=ax, figure=kind)
            _save(fig, d / fname)
        servo_figs = servo_figures(run, d, _save) if run.servo is not None else []
        parts = [H.paragraph(run.spec.description), H.paragraph(H.Html(
            f"File {H.code(run.spec.path)}; every number at full precision in {H.link('design.json', 'design.json')}."))]
        parts += _warnings(c)
        parts += [H.heading("Plant"), _plant_table(run), H.heading("DVSC parameters (eqs. 2.42-2.47)"),
                  H.table(["alpha", "dt", "phi", "K", "gamma", "epsilon"],
                          [[getattr(p, k) for k in ("alpha", "dt", "phi", "K", "gamma", "epsilon")]]),
                  H.heading("Target filter"),
                  H.table(["quantity", "value"], [
                      ["H = A M", list(run.target.H.ravel())],
                      ["crossover", quantity(run.target.crossover, "rad/s") if run.target.crossover else "none"],
                      ["Riccati residual", run.target.residual]]),
                  H.heading("Hyperplanes"),
                  H.table(["rho", "recovery error (relative, below crossover)", "crossover", "GM", "PM", "max|S|",
                           "Riccati residual", "stable inside the layer", "G"], _design_rows(run))]
        if run.auto is not None:
            parts += [H.heading("Auto rho"), H.paragraph(run.auto.message)]
        if run.rules is not None:
            parts += [H.heading("Design rules (issue 11)")] + [H.paragraph(x) for x in run.rules.summary().splitlines()]
        if run.optimize is not None:
            head, rows = run.optimize.table()
            parts += [H.heading("PES-optimal search (issue 11)"), H.paragraph(run.optimize.summary()),
                      H.table(head, rows)]
        if run.servo is not None:
            parts += servo_parts(run)
            parts += [H.figure(f, cap) for f, cap in servo_figs]
        if run.robustness is not None:
            parts += [H.heading("Robustness over the plant family (design loop inside the boundary layer)"),
                      H.paragraph(run.robustness.summary()), _family_table(run.robustness)]
        parts += [H.figure(f, cap) for f, _, cap in figs]
        (d / "index.html").write_text(H.page(f"dvsc design: {run.spec.name}", parts, back=("../index.html", "all results")),
                                      encoding="utf-8")

    return _publish(out, "design", build, run.spec.name)


def write_simulation(sim: Any, out: str | Path) -> Path:
    """Write ``out/simulate/`` (one figure per scenario, unique file names) and update ``out/index.html``.

    Parameters
    ----------
    sim : SimulationRun
    out : path

    Returns
    -------
    Path
        ``out/simulate``.
    """
    track = list(dict.fromkeys(r.scenario for r in sim.servo_runs if r.kind == "track-following"))
    names = unique_names([r.scenario.name for r in sim.runs] + track, ext=".png",
                         reserved=("index.html", "metrics.json"))

    def build(d: Path) -> None:
        (d / "metrics.json").write_text(dump_json(sim.to_dict()), encoding="utf-8")
        for k, r in enumerate(sim.runs):
            fig, axes = new_figure(3, 1, figsize=(7.0, 8.0), sharex=True)
            plot_project_simulation(sim, ax=axes, scenario=k)
            _save(fig, d / names[r.scenario.name])
        for nm in track:
            fig, axes = new_figure(2, 1, figsize=(7.5, 6.0), sharex=True)
            plot_project_servo_runs(sim, ax=axes, scenario=nm)
            _save(fig, d / names[nm])
        rows = []
        for r in sim.runs:
            m = r.metrics
            st = m.get("settling_time")
            rows.append([r.scenario.name, r.scenario.kind, "undefined" if st is None else settling(st, m.get("horizon")),
                         position(m["peak_error"], r.unit), position(m["rms"], r.unit),
                         effort(m["peak_u"], sim.input_unit), percent(100 * m["fraction_outside"]),
                         yesno(m["returned_to_boundary_layer"]), yesno(m.get("reaching_condition_held"))])
        rho = "" if sim.rho is None else f" rho = {num(sim.rho)}"
        parts = [H.paragraph(f"Design{rho} ({sim.design_source}). Metrics at full precision in metrics.json.")]
        parts += [H.warning("Figure names: " + c) for c in names.collisions]
        parts.append(H.table(["scenario", "kind", "settling", "peak error", "rms error", "peak |u|",
                              "time outside the layer", "inside at the end", "reaching condition held"], rows))
        if sim.servo_runs:
            parts += servo_simulation_parts(sim)
        parts += [H.figure(names[r.scenario.name], r.scenario.name) for r in sim.runs]
        parts += [H.figure(names[nm], f"{nm}: PES and control of every controller (same disturbance samples)")
                  for nm in track]
        (d / "index.html").write_text(H.page(f"dvsc simulate: {sim.spec.name}", parts, back=("../index.html", "all results")),
                                      encoding="utf-8")

    return _publish(out, "simulate", build, sim.spec.name)


def write_sweep(sw: Any, out: str | Path) -> Path:
    """Write ``out/sweep/`` (tables and one heat map per column) and update ``out/index.html``.

    Parameters
    ----------
    sw : SweepResult
    out : path

    Returns
    -------
    Path
        ``out/sweep``.
    """

    def build(d: Path) -> None:
        (d / "sweep.json").write_text(dump_json(sw.to_dict()), encoding="utf-8")
        (d / "sweep.csv").write_text(sw.csv(), encoding="utf-8")
        parts = [H.paragraph(sw.summary()),
                 H.paragraph("Tables at full precision in sweep.csv and sweep.json; \"no design\" marks a grid point "
                             "where the design failed (reasons below).")]
        for f in SWEEP_FIELDS:
            if f == "settling_time" and sw.scenario is None:
                continue
            if f == "three_sigma_pes" and all(v is None for row in sw.table.get(f, []) for v in row):
                continue
            fig, ax = new_figure(figsize=(6.5, 4.4))
            plot_project_sweep(sw, ax=ax, field=f)
            name = f"heatmap-{f.replace('_', '-')}.png"
            _save(fig, d / name)
            title, unit = SWEEP_TITLES[f]
            parts.append(H.figure(name, f"{title} ({unit})" + (f", scenario {sw.scenario!r}" if f == "settling_time"
                                                                  else "")))
        if sw.failures:
            parts.append(H.table(["alpha", "rho", "why no design"],
                                 [[sw.alpha[i], sw.rho[j], r] for (i, j), r in sorted(sw.failures.items())]))
        (d / "index.html").write_text(H.page(f"dvsc sweep: {sw.spec.name}", parts, back=("../index.html", "all results")),
                                      encoding="utf-8")

    return _publish(out, "sweep", build, sw.spec.name)
