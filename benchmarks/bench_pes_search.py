"""Benchmark: the PES-optimal search on the resonant demo drive and its family (issue 11.5, "Done when").

Problem (:mod:`dvsc.pipeline.rules_demo`): the demo drive in tracks per
ampere (pivot mode at 90 Hz, six flexible modes 2.8-22 kHz, 25 us sampling,
half-sample input delay; RRO at 120 Hz harmonics, NRRO/flutter, sensor and
force noise) and its family (resonances -4 / 0 / +4 %, damping nominal or
-20 %: six members plus the nominal plant). The search
(:func:`dvsc.pipeline.optimize.pes_search`) minimizes the worst member's
analytic 3-sigma PES over alpha (7 values in (-1, 0)) x rho (7 decades,
relative) x target filter (the disturbance statistics' Kalman weights with
``Q`` x 1, 10, 100, 1000), subject to GM >= 6 dB, PM >= 30 deg and peak
``|S|`` <= 6 dB on every member, with integral action; the plain qLTR design
of the rules (:func:`dvsc.pipeline.rules_design.auto_design`, alpha = -0.9)
is its seed; it compares with the plain LQG controller (prediction and
current forms, same plants, noise and floors) and with a PID + notch
baseline (:func:`dvsc.design.baseline.tune_pid`, 1 kHz crossover, 40 deg,
a 20 dB notch on the 7.3 kHz mode).

CPU time is ``time.process_time`` of the search call (target: 60 CPU s).
The last line printed is one JSON object.

``--over nominal`` scores the nominal plant only (no family);
``--forms prediction,current`` also searches the current-estimator form of
the observer (what the one-sample information delay of the prediction
observer costs). ``--file examples/resonant_drive.toml`` runs the same search on a design
file instead (plant, ``[[disturbances]]`` models, ``[family]``, ``[pes]``
track pitch and ``[baseline]`` through :mod:`dvsc.project`); sample-sequence
disturbances (recorded torque) have no analytic model and are left out of
the PES there, for every controller alike.
"""

from __future__ import annotations

import argparse
import json
import time


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--quick", action="store_true", help="a 2 x 3 x 2 grid (a smoke run)")
    ap.add_argument("--file", help="a design file with [[disturbances]], [family], [pes] and [baseline]")
    ap.add_argument("--over", default="worst", choices=("nominal", "worst", "mean"),
                    help="the criterion (nominal: the family is left out)")
    ap.add_argument("--forms", default="prediction", help="observer forms, comma-separated: prediction,current")
    ap.add_argument("--floors", default="6,30,6", help="GM dB, PM deg, peak |S| dB (default 6,30,6)")
    ap.add_argument("--dvsc-notches", action="store_true",
                    help="give the DVSC controller the baseline's fixed blocks (notches) at its output")
    args = ap.parse_args()
    t_import = time.process_time()
    import control

    from dvsc.design.baseline import tune_pid
    from dvsc.design.blocks import notch
    from dvsc.errors import DesignError
    from dvsc.pipeline.family import MarginFloors
    from dvsc.pipeline.optimize import pes_search
    from dvsc.pipeline.rules_demo import demo_drive, demo_family
    from dvsc.pipeline.rules_design import auto_design

    t_import = time.process_time() - t_import
    if args.file:
        d, fam, pid = _from_file(args.file)
    else:
        d, fam = demo_drive(), demo_family()
        p = d.plant
        pid = tune_pid(control.ss(p.A, p.B, p.C, p.D, p.ts), 1000.0, 40.0,
                       blocks=(notch(7300.0, 20.0, 2500.0, p.ts),), name="PID+notch")
    p = d.plant
    gm, pm, ps = (float(x) for x in args.floors.split(","))
    floors = MarginFloors(gain_margin_db=gm, phase_margin_deg=pm, peak_sensitivity_db=ps)
    if args.over == "nominal":
        fam = ()
    blocks = tuple(getattr(pid, "blocks", ())) if args.dvsc_notches else ()
    t0 = time.process_time()
    try:
        plain = auto_design(p, d.disturbances, track_pitch=d.track_pitch, members=fam, floors=floors,
                            input_blocks=blocks)
        seed_note = "plain qLTR: auto-rho with the floors on every member"
    except DesignError as exc:  # no rho meets the floors on every member: the seed asks stability only
        print("plain qLTR with the floors:", str(exc)[:300])
        plain = auto_design(p, d.disturbances, track_pitch=d.track_pitch, members=fam, floors=MarginFloors(),
                            input_blocks=blocks)
        seed_note = "plain qLTR: no rho meets the floors on every member; auto-rho with stability only"
    t_plain = time.process_time() - t0
    grid = {"alphas": (-0.9, -0.5), "rhos": (1e4, 1e6, 1e8), "q_scales": (1.0, 10.0)} if args.quick else \
        {"q_scales": (1.0, 10.0, 100.0, 1000.0)}
    t0 = time.process_time()
    res = pes_search(p, d.disturbances, members=fam, track_pitch=d.track_pitch, over=args.over,
                     seed=(plain.alpha, plain.rho_relative), baseline=pid, forms=tuple(args.forms.split(",")),
                     floors=floors, input_blocks=blocks, **grid)
    t_search = time.process_time() - t0
    header, rows = res.table()
    widths = [max(len(str(r[i])) for r in [header, *rows]) for i in range(len(header))]
    for r in [header, *rows]:
        print("  ".join(str(c).ljust(w) for c, w in zip(r, widths)))
    print(res.message)
    if res.phi is not None:
        print("boundary layer:", res.phi.summary())

    def pct(s):
        return None if s is None else {"nominal": 100 * s.members[0].three_sigma / d.track_pitch,
                                       "mean": 100 * s.mean_pes / d.track_pitch,
                                       "worst": 100 * s.worst_pes / d.track_pitch, "feasible": s.feasible}

    out = {
        "problem": args.file or "demo drive (dvsc.pipeline.rules_demo)", "over": args.over, "floors": args.floors, "dvsc_notches": args.dvsc_notches,
        "forms": args.forms,
        "best_stable": None if res.best_stable is None else {
            "alpha": res.best_stable.alpha, "rho_relative": res.best_stable.rho_relative,
            "target": res.targets[res.best_stable.target], "worst_percent": 100 * res.best_stable.worst_pes /
            d.track_pitch, "mean_percent": 100 * res.best_stable.mean_pes / d.track_pitch,
            "nominal_percent": 100 * res.best_stable.nominal_pes / d.track_pitch, "reason": res.best_stable.reason},
        "cpu_s": t_search, "target_cpu_s": 60.0, "within_target": t_search <= 60.0, "import_cpu_s": t_import,
        "plain_design_cpu_s": t_plain, "seed": seed_note, "candidates": res.evaluations, "hyperplanes": res.designs,
        "screened": res.screened, "exact_checks": res.exact, "members": len(fam) + 1,
        "best": None if res.best is None else {"alpha": res.best.alpha, "rho_relative": res.best.rho_relative,
                                               "target": res.targets[res.best.target]},
        "pes_percent": {"dvsc_pes_optimal": pct(res.best_score), "dvsc_plain_qltr": pct(res.seed_score),
                        "lqg_prediction": pct(res.lqg[0].score) if res.lqg else None,
                        "lqg_current": pct(res.lqg[1].score) if res.lqg else None,
                        "lqg_unconstrained_worst": [100 * q.unconstrained / d.track_pitch for q in res.lqg],
                        "baseline_pid_notch": pct(res.baseline)},
    }
    print(json.dumps(out, sort_keys=True))


def _from_file(path: str):
    """(problem, members, baseline) of a design file, through dvsc.project."""
    from dvsc.pipeline.rules_demo import DemoProblem
    from dvsc.project.api import check_file
    from dvsc.project.build import family_members
    from dvsc.project.build_servo import tuned_baseline

    chk = check_file(path)
    spec, p, setup = chk.spec, chk.plant, chk.servo
    base = setup.baseline
    if base is None and spec.baseline is not None:
        base = tuned_baseline(spec, p, p.ts)
    fam = tuple(family_members(spec)) if spec.family is not None else ()
    return DemoProblem(p, tuple(setup.disturbances), setup.track_pitch, (), spec.name), fam, base


if __name__ == "__main__":
    main()
