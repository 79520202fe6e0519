"""Chapter 5: qLTR hyperplane design for the disk drive (Figures 5.2, 5.7-5.11).

Frequency domain: :func:`dvsc.studies.chapter_5.run_chapter_5_design` (H4)
- target filter loop of listing C.2, qLTR hyperplanes for rho = 1e14, 1e16,
1e17 with alpha = -0.92, compensator loops, recovery error, eq. (5.12).
Time domain: :mod:`dvsc.studies.chapter_5_time` (H5) - the one-track step
(Figure 5.9) and the two 25-track runs outside the boundary layer (Figures
5.10, 5.11). Figure 5.2 compares the symbolic drive model with the Goh
model from :mod:`dvsc.models` (H2).
"""

from __future__ import annotations

import math

import numpy as np

from ._loops import RHO_STYLES, sigma_curve, sigma_gap_db
from .core import ExampleReport, FigureSpec, Progress, claim

KEY = "chapter-5"
TITLE = "Chapter 5: LTR hyperplane design for the disk drive (Figures 5.2, 5.7-5.11)"
FIGURES = ("5.2", "5.7", "5.8", "5.9", "5.10", "5.11")
DESIGN_ARGS = {"rhos": (1e14, 1e16, 1e17), "alpha": -0.92}
#: eq. (5.8) as printed (ERRATA: printed exactly 10x too small).
PRINTED_B = np.array([4.09e-5, 4.07e0, 3.02e5, 1.47e10])
#: Frequency band of the Figure 5.2 comparison verdict (rad/s): up to and past the
#: resonance (9.88e3 rad/s), a decade above the target crossover.
BODE_BAND = (1e2, 1e4)


def _bode_data():
    from ..models import GohParameters, disk_drive_transfer_function

    w = np.logspace(2, 6, 600)  # listing A.1's bode range
    num, den = disk_drive_transfer_function()
    g = GohParameters()
    h_sym = np.polyval(num, 1j * w) / np.polyval(den, 1j * w)
    h_goh = np.polyval(np.asarray(g.num), 1j * w) / np.polyval(np.asarray(g.den), 1j * w)
    ratio = h_sym / h_goh
    band = (w >= BODE_BAND[0]) & (w <= BODE_BAND[1])
    mag = np.abs(20 * np.log10(np.abs(ratio)))
    ph = np.abs(np.degrees(np.angle(ratio)))
    return {
        "omega": w, "symbolic": h_sym, "goh": h_goh,
        "max_mag_diff_db_band": float(mag[band].max()), "max_phase_diff_deg_band": float(ph[band].max()),
        "max_mag_diff_db_full": float(mag.max()), "max_phase_diff_deg_full": float(ph.max()),
        "band": BODE_BAND,
    }


def _time_domain(progress: Progress) -> dict:
    """H5's time-domain study for every rho (the thesis simulates rho = 1e14; the
    other two test its remark that the control effort does not grow with rho)."""
    from ..studies.chapter_5_time import run_chapter_5_time

    with progress.step(f"{KEY}: one-track step and 25-track runs (simulation)"):
        return {rho: run_chapter_5_time(rho=rho, alpha=DESIGN_ARGS["alpha"]) for rho in DESIGN_ARGS["rhos"]}


def build(progress: Progress) -> ExampleReport:
    from ..design import solve_constraints
    from ..studies.chapter_5 import run_chapter_5_design

    with progress.step(f"{KEY}: target filter, qLTR hyperplanes, loops, recovery error"):
        r = run_chapter_5_design(**DESIGN_ARGS)
        cons = solve_constraints(alpha=DESIGN_ARGS["alpha"], dt=r.ts, phi=r.ts)
        bode = _bode_data()
    s = r.summary()
    omega, nyq = r.omega, math.pi / r.ts
    wc_t = r.target_loop.crossover
    per = []
    for d, rec, rc, lp, mg in zip(r.designs, r.recovery, r.residue_checks, r.loops, r.loop_margins):
        per.append({
            "rho": rc.rho,
            "Q": d.Q, "F": d.F, "G": d.G, "P": d.P,
            "closed_loop_poles": d.closed_loop_poles,
            "riccati_residual": d.riccati_residual,
            "alpha_error": d.alpha_error,
            "structure_error": d.structure_error,
            "method": d.method,
            "q_min_eig": d.q_min_eig,
            "loop_crossover": lp.crossover,
            "max_error_db_below_crossover": rec.max_error_db_below_crossover,
            "max_relative_error_db_below_crossover": rec.max_relative_error_db_below_crossover,
            "max_error_db_below_nyquist": rec.max_error_db_below_nyquist,
            "sigma_gap_db_below_crossover": sigma_gap_db(omega, r.target_loop.sigma_loop, lp.sigma_loop, wc_t),
            "sigma_gap_db_below_nyquist": sigma_gap_db(omega, r.target_loop.sigma_loop, lp.sigma_loop, nyq),
            "eq_5_12": rc.to_dict(),
            "margins": mg.to_dict(),
            "sigma": lp.sigma_loop[:, 0],
        })

    time = _time_domain(progress)

    claims = []
    ratio_B = r.B.ravel() / PRINTED_B
    claims.append(claim(
        "chapter5.discrete_plant_B",
        "The ZOH-discretized symbolic drive model has the B of eq. (5.8)",
        thesis="B = [4.09e-5, 4.07, 3.02e5, 1.47e10]'",
        value={"B": r.B.ravel(), "ratio_to_printed": ratio_B},
        measured="B = [" + ", ".join(f"{b:.3e}" for b in r.B.ravel()) + "]' (" + f"{ratio_B.mean():.3f} x printed)",
        holds=bool(np.all(np.abs(ratio_B - 1) < 5e-3)),
        criterion="every entry within 0.5 % of the printed value",
        reason_if_differs=("eq. (5.8) is printed exactly 10x too small (ERRATA): the listing's Bcont = Kt r/(J c) "
                           "= 3.91e15 (eq. 5.4) discretized gives 10x the printed entries, and only that B makes "
                           "the model match the Goh model (Figure 5.2)"),
    ))
    claims.append(claim(
        "chapter5.figure_5_2_equivalent",
        "The symbolic drive model with Table 5.1's parameters is equivalent to the Goh model (Figure 5.2)",
        thesis="the two models are equivalent for a given frequency spectrum",
        value={k: bode[k] for k in ("max_mag_diff_db_band", "max_phase_diff_deg_band",
                                    "max_mag_diff_db_full", "max_phase_diff_deg_full")},
        measured=(f"over {BODE_BAND[0]:g}-{BODE_BAND[1]:g} rad/s: |dmag| <= {bode['max_mag_diff_db_band']:.2f} dB, "
                  f"|dphase| <= {bode['max_phase_diff_deg_band']:.1f} deg; up to 1e6 rad/s: "
                  f"{bode['max_mag_diff_db_full']:.1f} dB, {bode['max_phase_diff_deg_full']:.1f} deg"),
        holds=bode["max_mag_diff_db_band"] <= 1.5 and bode["max_phase_diff_deg_band"] <= 10.0,
        criterion=(f"magnitude within 1.5 dB and phase within 10 deg over {BODE_BAND[0]:g}-{BODE_BAND[1]:g} rad/s "
                   "(past the crossover and the 9.9e3 rad/s resonance)"),
        reason_if_differs="the two models differ inside the design band",
        note=("above 1e4 rad/s they part: the Goh model has a zero at 9.87e4 rad/s that the symbolic model "
              "(a = b = 0) lacks, and the symbolic model has a friction pole at -2 rad/s instead of a free integrator"),
    ))
    claims.append(claim(
        "chapter5.target_crossover",
        "The target filter loop crosses over near 1000 rad/s (Section 5.2, Figure 5.7)",
        thesis="near 1000 rad/s",
        value={"crossover": wc_t, "closed_form": r.closed_form["crossover"]},
        measured=f"{wc_t:.1f} rad/s (closed form (2/ts) asin(h/2) = {r.closed_form['crossover']:.1f} rad/s)",
        holds=700.0 <= wc_t <= 1300.0,
        criterion="within 30 % of 1000 rad/s (700 .. 1300 rad/s)",
        reason_if_differs="the target loop crosses over outside 700 .. 1300 rad/s",
    ))
    obs_rad = float(np.max(np.abs(r.target.observer_poles)))
    claims.append(claim(
        "chapter5.observer_stable",
        "The observer dynamics A - HC are stable: condition 1 of Conjecture 4.1 (Section 5.2)",
        thesis="|lambda_i(A - HC)| < 1",
        value=obs_rad, measured=f"max |lambda(A - HC)| = {obs_rad:.6f}",
        holds=obs_rad < 1.0, criterion="spectral radius < 1",
        reason_if_differs="the target filter's observer is not stable",
    ))
    claims.append(claim(
        "chapter5.constraints",
        "With alpha = -0.92, dt = phi = ts = 40 us, eq. (5.11) gives gamma = 3.2e-6 and epsilon = 0.92 (Remark 5.1)",
        thesis="gamma = 3.2e-6, epsilon = 0.92",
        value=cons, measured=f"gamma = {cons.gamma:.6g}, epsilon = {cons.epsilon:.6g}, K = {cons.K:.6g}",
        holds=abs(cons.gamma / 3.2e-6 - 1) < 1e-6 and abs(cons.epsilon / 0.92 - 1) < 1e-6,
        criterion="both within 1e-6 relative",
        reason_if_differs="the constraint solution does not match",
    ))
    aerr = [p["alpha_error"] for p in per]
    claims.append(claim(
        "chapter5.alpha_eigenvalue",
        "Each qLTR hyperplane puts alpha = -0.92 among the closed-loop eigenvalues (Section 2.4, eq. 2.50)",
        thesis="alpha is a real eigenvalue of A - BF",
        value={"rho": [p["rho"] for p in per], "alpha_error": aerr},
        measured=", ".join(f"{e:.1e}" for e in aerr),
        holds=all(e <= 1e-9 * abs(DESIGN_ARGS["alpha"]) for e in aerr),
        criterion="|alpha - nearest eigenvalue| <= 1e-9 |alpha| for every rho",
        reason_if_differs="alpha is not an eigenvalue of the designed loop",
    ))
    for p in per:
        claims.append(claim(
            f"chapter5.recovery.rho_{p['rho']:.0e}",
            f"rho = {p['rho']:g}: the compensator loop G K recovers the target loop (Figure 5.8)",
            thesis="target filter loop recovered",
            value={"sigma_gap_db_below_crossover": p["sigma_gap_db_below_crossover"],
                   "max_relative_error_db_below_crossover": p["max_relative_error_db_below_crossover"],
                   "sigma_gap_db_below_nyquist": p["sigma_gap_db_below_nyquist"]},
            measured=(f"sigma within {p['sigma_gap_db_below_crossover']:.2f} dB of the target below its crossover "
                      f"(relative error {p['max_relative_error_db_below_crossover']:+.1f} dB); within "
                      f"{p['sigma_gap_db_below_nyquist']:.1f} dB up to Nyquist"),
            holds=p["sigma_gap_db_below_crossover"] <= 1.0,
            criterion="singular values within 1 dB of the target's for omega <= target crossover",
            reason_if_differs="the loop stays more than 1 dB from the target below crossover",
        ))
    gaps = [p["max_relative_error_db_below_crossover"] for p in per]
    F0, F1 = np.asarray(per[0]["F"], float), np.asarray(per[-1]["F"], float)
    dF = float(np.linalg.norm(F1 - F0) / np.linalg.norm(F0))
    claims.append(claim(
        "chapter5.recovery_improves_with_rho",
        "Conjecture 4.1: as rho grows (1e14 -> 1e16 -> 1e17) the compensator loop approaches the target loop",
        thesis="recovery improves as rho -> infinity",
        value={"max_relative_error_db_below_crossover": gaps, "F_relative_change": dF},
        measured=("relative error " + ", ".join(f"{g:+.4f}" for g in gaps) + " dB; |F(1e17) - F(1e14)|/|F| = "
                  f"{dF:.1e}"),
        holds=gaps[0] - gaps[-1] > 0.1,
        criterion="max relative error below crossover at rho = 1e17 at least 0.1 dB smaller than at rho = 1e14",
        reason_if_differs=(
            "the qLTR design has already converged at rho = 1e14: F changes by "
            f"{dF:.0e} relative up to 1e17 and the loops coincide; the limit is not the target loop (the recovery "
            "error stays at " f"{gaps[-1]:+.1f} dB relative below crossover; Theorem 4.1's exact-recovery "
            f"condition holds: {'yes' if r.residue_checks[-1].exact_recovery else 'no'}), so raising rho beyond "
            "1e14 buys nothing on this plant"),
    ))
    wcs = [p["loop_crossover"] for p in per]
    claims.append(claim(
        "chapter5.loop_crossover",
        "The recovered compensator loop also crosses over near 1000 rad/s (Section 5.3)",
        thesis="near 1000 rad/s", value={"rho": [p["rho"] for p in per], "crossover": wcs},
        measured=", ".join(f"{w:.1f}" for w in wcs) + " rad/s",
        holds=all(700.0 <= w <= 1300.0 for w in wcs), criterion="within 30 % of 1000 rad/s for every rho",
        reason_if_differs="a compensator loop crosses over outside 700 .. 1300 rad/s",
    ))
    rc0 = r.residue_checks[0]
    claims.append(claim(
        "chapter5.eq_5_12",
        "Eq. (5.12): with MATLAB's unit-norm left eigenvectors of A_eq, sum_i v_i^* H ~ 0 (rho = 1e14)",
        thesis="sum_i v_i^* H ~ 0",
        value={"sum_rel": rc0.sum_unit_rel, "max_rel": rc0.max_unit_rel, "vH_unit": rc0.vH_unit,
               "Cu_rel": rc0.Cu_rel, "vH_rel": rc0.vH_rel, "exact_recovery": rc0.exact_recovery},
        measured=(f"|sum v_i^* H| / |H| = {rc0.sum_unit_rel:.3f}; max_i |v_i^* H| / |H| = {rc0.max_unit_rel:.3f}; "
                  f"scale-free |C u_i| = " + ", ".join(f"{x:.3f}" for x in np.asarray(rc0.Cu_rel))),
        holds=rc0.sum_unit_rel <= 1e-2,
        criterion="|sum_i v_i^* H| <= 0.01 |H|",
        reason_if_differs=(
            "each unit-norm left eigenvector has |v_i^* H| of order |H| and the sum is "
            f"{rc0.sum_unit_rel:.2f} |H|, not ~0; what is small is the other factor of each residue, C u_i "
            "(the loop is near, not at, Theorem 4.1's exact recovery)"),
    ))

    # time domain (H5)
    time_results, time_claims, time_figs = _time_parts(time, r)
    claims.extend(time_claims)

    # ------------------------------------------------------------- figures
    with np.errstate(divide="ignore"):
        sdb = np.array([20 * np.log10(lp.sigma_loop[:, 0]) for lp in r.loops])
    loop_spread_db = float(np.max(np.abs(sdb - sdb[0])))

    def fig_5_2():
        from ..report.plots import bode_plot, new_figure

        fig, axes = new_figure(2, 1, sharex=True, figsize=(7.0, 6.0))
        bode_plot([{"omega": bode["omega"], "response": bode["symbolic"], "label": "symbolic model, eq. (5.2)"},
                   {"omega": bode["omega"], "response": bode["goh"], "label": "Goh et al., eq. (2.51)",
                    "linestyle": "--"}], axes=axes, title="Symbolic 4th-order drive model vs Goh et al.")
        return fig

    def fig_5_7():
        from ..report.plots import mark_frequency, new_figure, sigma_plot

        fig, ax = new_figure()
        sigma_plot([sigma_curve(omega, r.target_loop.sigma_loop, "target loop C(zI - A)^-1 H", w_max=nyq)],
                   ax=ax, nyquist=nyq, title="Frequency response of the target filter loop")
        mark_frequency(ax, wc_t, f"crossover {wc_t:.0f} rad/s")
        return fig

    def fig_5_8():
        from ..report.plots import mark_frequency, new_figure, sigma_plot

        curves = [sigma_curve(omega, r.target_loop.sigma_loop, "target loop", w_max=nyq, color="k", linewidth=2.2)]
        for i, (rho, lp) in enumerate(zip(r.rhos, r.loops)):
            curves.append(sigma_curve(omega, lp.sigma_loop, f"G K, rho = {rho:g}", w_max=nyq,
                                      linestyle=RHO_STYLES[i % len(RHO_STYLES)], linewidth=1.6))
        fig, ax = new_figure()
        sigma_plot(curves, ax=ax, nyquist=nyq,
                   title=f"qLTR recovery of the target loop (alpha = {r.alpha:g}, Qd = rho C'C)")
        mark_frequency(ax, wc_t, f"target crossover {wc_t:.0f} rad/s")
        return fig

    figures = (
        FigureSpec("5.2", "Bode Diagram Comparison of Symbolic Drive Model to Goh et.al.", fig_5_2,
                   "Continuous models (eq. 5.2 with Table 5.1 and the ERRATA c, d; eq. 2.51), rad/s."),
        FigureSpec("5.7", "Frequency Response of the Target Filter Loop", fig_5_7,
                   "dlqe target filter of listing C.2, H = A M; drawn up to Nyquist pi/ts."),
        FigureSpec("5.8", "Recovery of the Target Filter Loop", fig_5_8,
                   "Target loop and the compensator loop G K (loop broken at the plant output) for "
                   "rho = 1e14, 1e16, 1e17; the G K curves differ from each other by at most "
                   f"{loop_spread_db:.1e} dB."),
        *time_figs,
    )
    results = {
        "A": r.A, "B": r.B, "C": r.C, "ts": r.ts, "alpha": r.alpha, "rhos": list(r.rhos),
        "constraints": cons,
        "target": {"M": r.target.M, "H": r.target.H, "P": r.target.kalman.P,
                   "crossover": wc_t, "crossover_closed_form": r.closed_form["crossover"],
                   "h_closed_form": r.closed_form["h"], "riccati_residual": float(r.target.kalman.residual),
                   "observer_poles": r.target.observer_poles, "margins": r.target_margins.to_dict(),
                   "sigma": r.target_loop.sigma_loop[:, 0]},
        "omega": omega,
        "designs": per,
        "figure_5_2": {k: bode[k] for k in ("max_mag_diff_db_band", "max_phase_diff_deg_band",
                                            "max_mag_diff_db_full", "max_phase_diff_deg_full", "band")},
        "time_domain": time_results,
        "summary": s,
    }
    return ExampleReport(
        key=KEY,
        title=TITLE,
        summary=("Symbolic 4th-order disk drive (eqs. 5.1-5.10, ts = 40 us), dlqe target filter (listing C.2), "
                 "qLTR hyperplanes by the LQR-with-preset-eigenvalue method (alpha = -0.92, Qd = rho C'C), "
                 "OBDVSC simulations. Studies: dvsc.studies.chapter_5.run_chapter_5_design, "
                 "dvsc.studies.chapter_5_time."),
        results=results,
        claims=tuple(claims),
        figures=figures,
        seeds={},
        study={"design": r, "time": time},
    )


def _sim_dict(sim, tpi: float) -> dict:
    """Scalar figures of one SimulationResult (the series stay in the figures)."""
    ex = sim.excursions()
    return {
        "n_steps": int(sim.n_steps),
        "settling_time": sim.settling_time(),
        "peak_u": sim.peak_u(),
        "rms_u": sim.rms_u(),
        "final_position_tracks": float(sim.y[-1] * tpi),
        "final_estimate_tracks": float(sim.x_hat[sim.t.size - 1, 0] * tpi),  # same instant as y[-1]
        "setpoint_tracks": float(sim.r[-1] * tpi),
        "max_abs_s_hat_over_phi": float(np.max(np.abs(sim.s_hat)) / sim.phi),
        "excursions": ex,
        "inside_at_end": bool(sim.inside[-1]),
        "fraction_outside": sim.fraction_outside(),
        "reaching_condition_held": sim.reaching_condition_held(),
    }


def _hf_fraction(u: np.ndarray, ts: float) -> float:
    """Share of the energy of u (mean removed) at or above half the Nyquist frequency."""
    U = np.fft.rfft(u - u.mean())
    f = np.fft.rfftfreq(u.size, ts)
    E = np.abs(U) ** 2
    return float(E[f >= f[-1] / 2].sum() / E.sum())


def _time_parts(time: dict, r):
    """Results, claims and figures of the time-domain study (Figures 5.9-5.11)."""
    rhos = list(time)
    main = time[rhos[0]]
    tpi, ts = main.tpi, float(main.one_track.ts)
    one, ic, seek = main.one_track, main.ic_25, main.seek_25
    results = {
        "rho": main.rho, "alpha": main.alpha, "G": main.G, "F": main.F, "K": main.K, "phi": main.phi,
        "H": main.H, "observer_poles": main.observer_poles, "closed_loop_poles": main.closed_loop_poles,
        "tpi": tpi, "ts": ts,
        "one_track": _sim_dict(one, tpi),
        "ic_25": _sim_dict(ic, tpi),
        "seek_25": _sim_dict(seek, tpi),
        "one_track_tracking": _sim_dict(main.one_track_tracking, tpi),
        "seek_25_tracking": _sim_dict(main.seek_25_tracking, tpi),
        "one_track_peak_u_per_rho": {f"{rho:g}": time[rho].one_track.peak_u() for rho in rhos},
        "one_track_u_high_frequency_fraction": _hf_fraction(one.u, ts),
        "study_figures": main.figures,
    }
    claims = []
    st = 1e3 * one.settling_time()
    claims.append(claim(
        "chapter5.one_track_settling",
        "rho = 1e14: a one-track step (1/17500 in) settles in about 4.5 ms (Section 5.3, Figure 5.9)",
        thesis="about 4.5 ms", value=st, measured=f"{st:.2f} ms (2 % band)",
        holds=math.isfinite(st) and 0.7 * 4.5 <= st <= 1.3 * 4.5,
        criterion="2 % settling time within 30 % of 4.5 ms (3.15 .. 5.85 ms), loop of Figures 5.5/5.6",
        reason_if_differs="the computed one-track step settles outside 3.15 .. 5.85 ms",
    ))
    pk = results["one_track_peak_u_per_rho"]
    pk_vals = list(pk.values())
    claims.append(claim(
        "chapter5.control_effort",
        "The control effort stays small although rho is large, unlike traditional LTR where effort grows with recovery (Section 5.3)",
        thesis="control effort relatively small; does not grow with rho",
        value={"peak_u_A": pk},
        measured="peak |u| = " + ", ".join(f"{v * 1e3:.3f} mA (rho = {k})" for k, v in pk.items()),
        holds=pk_vals[-1] <= 1.1 * pk_vals[0],
        criterion="one-track peak |u| at rho = 1e17 no more than 10 % above that at rho = 1e14",
        reason_if_differs="the control effort grows with rho",
        note=("holds trivially here: the qLTR design has converged by rho = 1e14 (see "
              "chapter5.recovery_improves_with_rho), so the three loops are the same"
              if abs(pk_vals[-1] / pk_vals[0] - 1) < 1e-6 else ""),
    ))
    hf = results["one_track_u_high_frequency_fraction"]
    claims.append(claim(
        "chapter5.control_high_frequency",
        "A high-frequency component is evident in the control effort (Figure 5.9)",
        thesis="high-frequency component in u", value=hf,
        measured=f"{100 * hf:.1f} % of the energy of u at >= {0.25 / ts:.0f} Hz (half Nyquist)",
        holds=hf > 0.5, criterion="more than half of the energy of u (mean removed) above half the Nyquist frequency",
        reason_if_differs="the control effort is not dominated by high frequencies",
        note="it is the alpha = -0.92 mode: a real eigenvalue near -1 alternates sign every sample",
    ))
    yend, xend = results["one_track"]["final_position_tracks"], results["one_track"]["final_estimate_tracks"]
    claims.append(claim(
        "chapter5.observer_position",
        "The observer's estimate of position does not converge to the actual position (Section 5.3)",
        thesis="x_hat_1 does not converge to y", value={"y_tracks": yend, "x_hat_1_tracks": xend},
        measured=f"at 20 ms: y = {yend:.6f} tracks, x_hat_1 = {xend:.2e} tracks",
        holds=abs(yend - xend) >= 0.5, criterion="|y - x_hat_1| at the end >= half a track (the step size)",
        reason_if_differs="the estimate converges to the position",
        note=("in the unity-feedback loop of Figures 5.5/5.6 the observer is driven by y - r, so x_hat estimates "
              "the error state: x_hat_1 -> 0 while y -> r"),
    ))
    for key, sim, fig, text in (("ic_25", ic, "5.10", "initial condition [25/TPI 0 0 0]"),
                                ("seek_25", seek, "5.11", "25-track set-point change")):
        d = results[key]
        ex = d["excursions"]
        left = d["max_abs_s_hat_over_phi"] > 1.0
        back = bool(ex) and ex[-1][1] is not None and d["inside_at_end"]
        claims.append(claim(
            f"chapter5.{key}_leaves_and_returns",
            f"{text.capitalize()}: the trajectory leaves the boundary layer and returns inside it (Section 5.4, Figure {fig})",
            thesis="leaves |S| <= phi and re-enters",
            value={"max_abs_s_hat_over_phi": d["max_abs_s_hat_over_phi"], "excursions": ex,
                   "reaching_condition_held": d["reaching_condition_held"]},
            measured=(f"max |S_hat|/phi = {d['max_abs_s_hat_over_phi']:.2f}; outside at samples "
                      + ", ".join(f"{a}..{'end' if b is None else b - 1}" for a, b in ex)
                      + f" (ts = {1e3 * ts:.2f} ms); inside from then on: {'yes' if back else 'no'}; "
                      f"|S(k+1)| < |S(k)| outside: {'yes' if d['reaching_condition_held'] else 'no'}"),
            holds=left and back,
            criterion="max |S_hat| > phi, and |S_hat| <= phi again before the end and at the end",
            reason_if_differs="the trajectory does not leave the layer, or does not come back",
        ))

    def fig_5_9():
        from ..report.plots import new_figure, time_plot

        fig, axes = new_figure(2, 1, sharex=True, figsize=(7.5, 7.0))
        time_plot([
            {"t": one.t, "y": one.y * tpi, "label": "position y"},
            {"t": one.t, "y": one.x_hat[: one.t.size, 0] * tpi, "label": "observer estimate x_hat_1",
             "linestyle": "--"},
            {"t": one.t, "y": one.r * tpi, "label": "set point (1 track)", "color": "0.4", "linestyle": ":"},
        ], ax=axes[0], title=f"One-track step, rho = {main.rho:g} (settling {st:.2f} ms)", step=True)
        time_plot([{"t": one.t, "y": one.u, "label": "control effort u"}], ax=axes[1],
                  ylabel="Control effort u (A)", step=True)
        axes[0].set_xlabel("")
        return fig

    def sliding_fig(sim, title):
        def draw():
            from ..report.plots import new_figure, sliding_plot

            fig, axes = new_figure(1, 2, figsize=(10.5, 4.4))
            sliding_plot(sim.t, sim.s_hat, sim.phi, ax=axes[0], ylabel="S_hat = G (x_d - x_hat)", label="S_hat(k)",
                         title=title + f" ({1e3 * sim.t[-1]:.0f} ms)")
            n = min(sim.t.size, 20)
            sliding_plot(sim.t[:n], sim.s_hat[:n], sim.phi, ax=axes[1], ylabel="S_hat", label="S_hat(k)",
                         title=f"first {n} samples")
            return fig
        return draw

    figs = (
        FigureSpec("5.9", "Step Response (one track) and Control Effort", fig_5_9,
                   "Loop of Figures 5.5/5.6 (unity feedback, observer driven by y - r), rho = 1e14; position in "
                   "tracks against ms; the dashed line is the observer's position estimate."),
        FigureSpec("5.10", "Sliding Surface for Initial Conditions [25/TPI 0 0 0]'", sliding_fig(ic, "x(0) = [25/TPI 0 0 0]'"),
                   "Regulation from a 25-track initial error, observer at zero; the boundary layer +/-phi shaded."),
        FigureSpec("5.11", "Sliding Surface for 25 Track Set Point Change", sliding_fig(seek, "25-track set-point change"),
                   "Loop of Figures 5.5/5.6. Through the reference model of Figure 2.8 instead, the seek stays "
                   "inside the layer (max |S_hat|/phi = "
                   f"{results['seek_25_tracking']['max_abs_s_hat_over_phi']:.1e}; see results.json)."),
    )
    return results, claims, figs
