"""Chapter 5: qLTR hyperplane design for the disk drive (Figures 5.2, 5.7-5.11).

:mod:`.design` computes the design through :mod:`dvsc.pipeline` (the steps
the design file ``examples/chapter5.toml`` takes), :mod:`.time` the
simulations of Figures 5.9-5.11; this module states the thesis's claims
(:mod:`.claims`) and draws nothing: its figures are data (:mod:`.figures`).
"""

from __future__ import annotations

import numpy as np

from ..core import ExampleReport, NullProgress, Progress
from .claims import claims, high_frequency_fraction, target_closed_form
from .design import ALPHA, RHOS, Chapter5Design, ResidueCheck, bode_comparison, recovery_numbers, run_chapter_5_design
from .figures import figures
from .time import Chapter5Time, run_chapter_5_time

__all__ = ["KEY", "ALPHA", "RHOS", "Chapter5Design", "Chapter5Time", "ResidueCheck", "run_chapter_5_design",
           "run_chapter_5_time", "bode_comparison", "target_closed_form", "high_frequency_fraction",
           "recovery_numbers", "claims", "figures"]

KEY = "chapter-5"
TITLE = "Chapter 5: LTR hyperplane design for the disk drive (Figures 5.2, 5.7-5.11)"


def _sim_dict(sim, tpi: float) -> dict:
    """Scalar figures of one SimulationResult (the series stay in the figures)."""
    return {
        "n_steps": int(sim.n_steps), "settling_time": sim.settling_time(), "peak_u": sim.peak_u(),
        "rms_u": sim.rms_u(), "final_position_tracks": float(sim.y[-1] * tpi),
        "final_estimate_tracks": float(sim.x_hat[sim.t.size - 1, 0] * tpi),  # same instant as y[-1]
        "setpoint_tracks": float(sim.r[-1] * tpi), "max_abs_s_hat_over_phi": float(np.max(np.abs(sim.s_hat)) / sim.phi),
        "excursions": sim.excursions(), "inside_at_end": bool(sim.inside[-1]),
        "fraction_outside": sim.fraction_outside(), "reaching_condition_held": sim.reaching_condition_held(),
    }


def _results(d: Chapter5Design, times: tuple[Chapter5Time, ...]) -> dict:
    omega = d.omega
    tl = d.target.loop
    cf = target_closed_form(d.ts, float(np.asarray(d.target.G).ravel()[0]))
    per = []
    for a, rc, q in zip(d.analyses, d.residue_checks, recovery_numbers(d)):
        hd = a.design
        lp = a.recovery.compensator
        per.append({**q, 
            "rho": a.rho, "Q": hd.Q, "F": a.F, "G": a.G, "P": hd.P, "closed_loop_poles": a.closed_loop_poles,
            "riccati_residual": a.riccati_residual, "alpha_error": a.alpha_error, "structure_error": a.structure_error,
            "method": hd.method, "q_min_eig": hd.q_min_eig, "loop_crossover": a.crossover,
            "max_error_db_below_crossover": a.error_db_below_crossover,
            "max_error_db_below_nyquist": a.recovery.max_error_db_below_nyquist,
            "eq_5_12": rc.to_dict(),
            "margins": {"gain_margin_db": a.gain_margin_db, "phase_margin_deg": a.phase_margin_deg,
                        "peak_sensitivity": a.peak_sensitivity, "peak_sensitivity_db": a.peak_sensitivity_db,
                        "note": a.margin_note},
            "closed_loop_stable": a.closed_loop_stable, "sigma": lp.sigma_loop[:, 0],
        })
    tm = d.target_margins
    bode = bode_comparison()
    main = times[0]
    td = {k: getattr(main, k) for k in ("rho", "alpha", "G", "F", "K", "phi", "H", "observer_poles",
                                         "closed_loop_poles", "tpi", "ts")}
    for k in ("one_track", "ic_25", "seek_25", "one_track_tracking", "seek_25_tracking"):
        td[k] = _sim_dict(getattr(main, k), main.tpi)
    td["one_track_peak_u_per_rho"] = {f"{t.rho:g}": t.one_track.peak_u() for t in times}
    td["one_track_u_high_frequency_fraction"] = high_frequency_fraction(main.one_track.u, main.ts)
    p = d.plant
    return {
        "A": p.A, "B": p.B, "C": p.C, "ts": d.ts, "alpha": d.alpha, "rhos": list(d.rhos),
        "constraints": d.parameters,
        "target": {"M": d.target.M, "H": d.target.H, "P": d.target.P, "crossover": d.target.crossover,
                   "crossover_closed_form": cf["crossover"], "h_closed_form": cf["h"],
                   "riccati_residual": d.target.residual, "observer_poles": d.target.poles,
                   "margins": {k: tm[k] for k in ("gain_margin_db", "phase_margin_deg", "peak_sensitivity",
                                                   "margin_note")},
                   "sigma": tl.sigma_loop[:, 0]},
        "omega": omega, "designs": per,
        "figure_5_2": {k: bode[k] for k in ("max_mag_diff_db_band", "max_phase_diff_deg_band",
                                            "max_mag_diff_db_full", "max_phase_diff_deg_full", "band")},
        "time_domain": td,
    }


def build(progress: Progress | None = None) -> ExampleReport:
    """Run Chapter 5 (design for every rho, simulations) and return its report (nothing written).

    The thesis simulates rho = 1e14; the other two weights are simulated too,
    to test its remark that the control effort does not grow with rho.
    """
    progress = progress or NullProgress()
    with progress.step(f"{KEY}: target filter, qLTR hyperplanes, loops, recovery error (dvsc.pipeline)"):
        d = run_chapter_5_design()
        bode = bode_comparison()
    with progress.step(f"{KEY}: one-track step and 25-track runs (simulation)"):
        times = tuple(run_chapter_5_time(d, index=i) for i in range(len(d.rhos)))
    results = _results(d, times)
    return ExampleReport(
        key=KEY, title=TITLE,
        summary=("Symbolic 4th-order disk drive (eqs. 5.1-5.10, ts = 40 us), dlqe target filter (listing C.2), "
                 "qLTR hyperplanes by the LQR-with-preset-eigenvalue method (alpha = -0.92, Qd = rho C'C), "
                 "OBDVSC simulations. The design runs through dvsc.pipeline, the steps of "
                 "examples/chapter5.toml."),
        results=results, claims=claims(d, times, bode), figures=figures(d, times, bode), seeds={},
        study={"design": d, "time": times})
