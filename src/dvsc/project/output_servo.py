"""The servo part of ``OUT/design/index.html``: DVSC next to the baseline, in every table and figure.

Tables (:func:`servo_parts`): the comparison (per controller: stable
members, nominal crossover / PM at the first crossover / GM / peak |S|,
nominal 3-sigma PES analytic and simulated, mean and worst over the family
with the worst member named), every crossing of the nominal loops, each
disturbance's share of the nominal PES, and one row per family member with
both controllers side by side. Figures (:mod:`dvsc.report.draw_project`):
``servo-sensitivity.png`` (S, T, KS), ``servo-pes.png`` (PES spectrum and
cumulative 3-sigma), ``servo-family.png`` (3-sigma PES per member). Numbers
for people via :mod:`dvsc._format`; ``design.json`` keeps full precision.
"""

from __future__ import annotations

from typing import Any, Callable

from .._format import db, deg, num, percent, quantity, settling, yesno
from ..report import html as H

__all__ = ["servo_figures", "servo_parts", "servo_simulation_parts", "SERVO_FIGURES"]

#: The servo figures: file, figure kind of plot_project_servo, caption.
SERVO_FIGURES = (
    ("servo-sensitivity.png", "sensitivity", "|S|, |T| and |KS| of the nominal loops as implemented, DVSC and baseline"),
    ("servo-pes.png", "pes", "PES spectrum and cumulative 3-sigma of the nominal loops (models; the RRO lines in the "
                             "cumulative curve)"),
    ("servo-family.png", "family", "3-sigma PES of every family member, DVSC and baseline"),
)


def servo_figures(run: Any, d: Any, save: Callable[[Any, Any], None]) -> list[tuple[str, str]]:
    """Draw the servo figures into folder ``d``; ``[(file, caption)]``."""
    from ..report.draw_project import plot_project_servo
    from ..report.primitives import new_figure

    out = []
    for fname, kind, cap in SERVO_FIGURES:
        if kind == "family" and len(run.servo.family.members) < 2:
            continue
        if kind == "family":
            fig, ax = new_figure(figsize=(8.0, 5.2))
        else:
            fig, ax = new_figure(2, 1, figsize=(7.5, 6.5), sharex=True)
        plot_project_servo(run, ax=ax, figure=kind)
        save(fig, d / fname)
        out.append((fname, cap))
    return out


def _pes(v: float | None, pitch: float | None, unit: str) -> str:
    if v is None:
        return "-"
    return percent(100.0 * v / pitch) if pitch else quantity(v, unit)


def _m(x: Any, fmt: Callable) -> str:
    return "-" if x is None else fmt(x)


def _worst(w: dict, fmt: Callable) -> str:
    return "-" if not w else f"{fmt(w['value'])} ({w['member']})"


def _gm(e: Any) -> str:
    if not e.stable:
        return "-"
    return "inf (no phase crossover)" if e.gain_margin_db is None else db(e.gain_margin_db)


def _pm(e: Any) -> str:
    if not e.stable:
        return "-"
    return "inf (no gain crossover)" if e.phase_margin_deg is None else deg(e.phase_margin_deg)


def servo_parts(run: Any) -> list:
    """The HTML parts of the servo section (module docstring)."""
    sv = run.servo
    s, fam = sv.setup, sv.family
    pitch, unit = s.track_pitch, s.unit
    pes_unit = "% of track pitch" if pitch else unit
    nom = fam.members[0]
    parts = [H.heading("DVSC next to the baseline"),
             H.paragraph(f"Both controllers as implemented, on the same {len(fam.members)} plant(s) (the nominal plant "
                         f"and the family), under the same disturbances, scored by the 3-sigma of the {s.output} "
                         f"({s.combine}) in {pes_unit}. Margins are those of the loop broken at the plant input: PM at "
                         "the first gain crossover, GM at the first phase crossover above it, peak |S| refined at every "
                         "lightly damped closed-loop pole; an unstable loop has no margins.")]
    rows = []
    for c in sv.names:
        e = fam.row(c, nom)
        m, w = fam.mean[c], fam.worst[c]
        status = "UNSTABLE: " + (e.unstable_reason or "") if not e.stable else "stable"
        rows.append([c, f"{fam.n_stable[c]}/{len(fam.members)}", status,
                     _m(e.crossover_hz, lambda v: quantity(v, "Hz")) if e.stable else "-", _pm(e), _gm(e),
                     _m(e.peak_sensitivity_db, db) if e.stable else "-",
                     _pes(e.three_sigma if e.stable else None, pitch, unit), _pes(e.simulated_three_sigma, pitch, unit),
                     _pes(m.get("three_sigma"), pitch, unit),
                     _worst(w.get("three_sigma", {}), lambda v: _pes(v, pitch, unit)),
                     _worst(w.get("phase_margin_deg", {}), deg), _worst(w.get("gain_margin_db", {}), db),
                     _worst(w.get("peak_sensitivity_db", {}), db), f"{fam.worst_member[c][0]} ({fam.worst_member[c][1]})"])
    parts.append(H.table(["controller", "stable members", "nominal loop", "crossover", "PM (first crossover)", "GM",
                          "peak |S|", "3-sigma PES (analytic)", "3-sigma PES (simulated)", "mean 3-sigma (stable members)",
                          "worst 3-sigma", "worst PM", "worst GM", "worst peak |S|", "worst member"], rows))
    parts += [H.paragraph("Note: " + n, cls="small") for n in sv.notes]
    parts.append(H.heading("Every crossing of the nominal loops", level=3))
    xr = []
    for c in sv.names:
        e = fam.row(c, nom)
        if not e.stable:
            xr.append([c, f"closed loop UNSTABLE ({e.unstable_reason}): no margins", "-"])
            continue
        xr.append([c, ", ".join(f"{quantity(h, 'Hz')}: PM {deg(v)}" for h, v in e.gain_crossings) or "none",
                   ", ".join(f"{quantity(h, 'Hz')}: GM {db(v)}" for h, v in e.phase_crossings) or "none"])
    parts.append(H.table(["controller", "gain crossovers", "phase crossovers"], xr))
    parts.append(H.heading("Each disturbance's share of the nominal PES", level=3))
    sr = []
    for c in sv.names:
        e = fam.row(c, nom)
        for sh in e.shares if e.stable else ():
            sr.append([c, sh["name"], sh["kind"], sh["where"], _pes(sh["three_sigma"], pitch, unit),
                       percent(100.0 * sh["fraction"])])
        if e.stable:
            sr.append([c, "total", f"RRO and records together (coherent): rms {num(e.rms_recorded)}; random: sigma "
                       f"{num(e.sigma_nrro)}", "", _pes(e.three_sigma, pitch, unit), "100 %"])
    parts.append(H.table(["controller", "disturbance", "kind", "enters at", "3-sigma alone", "share of the variance"],
                         sr))
    if len(fam.members) > 1:
        parts.append(H.heading("Every plant of the family", level=3))
        head = ["member"]
        for c in sv.names:
            head += [f"{c}: stable", f"{c}: crossover", f"{c}: PM", f"{c}: GM", f"{c}: peak |S|",
                     f"{c}: 3-sigma (analytic)", f"{c}: 3-sigma (simulated)"]
        mr = []
        for name in fam.members:
            row = [name]
            for c in sv.names:
                e = fam.row(c, name)
                row += [yesno(e.stable) if e.stable else "UNSTABLE", _m(e.crossover_hz, lambda v: quantity(v, "Hz"))
                        if e.stable else "-", _pm(e), _gm(e), _m(e.peak_sensitivity_db, db) if e.stable else "-",
                        _pes(e.three_sigma if e.stable else None, pitch, unit),
                        _pes(e.simulated_three_sigma, pitch, unit)]
            mr.append(row)
        parts.append(H.table(head, mr))
    return parts


def servo_simulation_parts(sim: Any) -> list:
    """The servo runs of ``dvsc simulate``: track following of every controller, the baseline in the steps."""
    from .results import effort, position

    tr = [r for r in sim.servo_runs if r.kind == "track-following"]
    parts: list = []
    if tr:
        parts.append(H.heading("Track following: DVSC next to the baseline"))
        parts.append(H.paragraph("Every controller under the same samples of the file's disturbances (DVSC with its "
                                 "full nonlinear law); the first steps are not scored (the loop settles from rest)."))
        rows = []
        for r in tr:
            m = r.metrics
            rows.append([r.scenario, r.controller, quantity(m["three_sigma_pes"], r.unit),
                         "-" if m.get("percent") is None else percent(m["percent"]),
                         "-" if m.get("analytic_three_sigma") is None else quantity(m["analytic_three_sigma"], r.unit),
                         effort(m["peak_u"], sim.input_unit), effort(m["rms_u"], sim.input_unit),
                         "-" if m.get("fraction_outside") is None else percent(100 * m["fraction_outside"]),
                         quantity(m["scored_from"], "s")])
        parts.append(H.table(["scenario", "controller", "3-sigma PES (simulated)", "% of track", "3-sigma (analytic)",
                              "peak |u|", "rms u", "time outside the layer", "scored from"], rows))
    st = [r for r in sim.servo_runs if r.kind != "track-following"]
    if st:
        parts.append(H.heading("The baseline in the step and regulation scenarios", level=3))
        rows = []
        for r in st:
            m = r.metrics
            s = m.get("settling_time")
            rows.append([r.scenario, r.controller, "undefined" if s is None else settling(s, m.get("horizon")),
                         position(m["peak_error"], r.unit), position(m["final_error"], r.unit),
                         effort(m["peak_u"], sim.input_unit)])
        parts.append(H.table(["scenario", "controller", "settling", "peak error", "final error", "peak |u|"], rows))
    return parts
