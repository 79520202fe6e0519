"""Example 2.1: OBDVSC with a bias estimator vs a disturbance-state observer
(Section 2.5, Figures 2.10-2.14).

Runs :func:`dvsc.studies.example_2_1.run_example_2_1` (H2) and checks the
off-track percentages and the Error_2/Error_1 ratio that Section 2.5.3
states. Off-track = ``100 max |y|`` with ``y`` in tracks (percent of a
track width). The verdicts use the window after the observers' start-up
transient, ``[settle, end) = [2 ms, 10 ms)``, because the thesis judges
track following with converged estimates ("almost an exact disturbance
estimate"); the whole-run figure is shown beside it.
"""

from __future__ import annotations

import numpy as np

from .core import ExampleReport, FigureSpec, Progress, claim

KEY = "example-2.1"
TITLE = "Example 2.1: OBDVSC with bias estimator and disturbance-state observer (Figures 2.10-2.14)"
FIGURES = ("2.10", "2.11", "2.12", "2.13", "2.14")

#: Seed of the model-based (random windage) disturbance; fixed so re-runs are identical.
SEED = 2000
#: Arguments passed to run_example_2_1 (everything else at the study's documented defaults).
STUDY_ARGS = {"seed": SEED}

#: eq. (2.57) as printed (truncated digits).
PRINTED_B = np.array([3.774e-5, 7.731e-10, 1.042e-14, 1.047e-19])

FF_LABEL = {"none": "no feedforward", "bias": "bias estimator", "disturbance_state": "disturbance state"}


def _within(v: float, lo: float, hi: float) -> bool:
    return bool(lo <= v <= hi)


def build(progress: Progress) -> ExampleReport:
    from ..studies.example_2_1 import run_example_2_1

    with progress.step(f"{KEY}: design and 8 closed-loop simulations"):
        r = run_example_2_1(**STUDY_ARGS)
    d = r.design
    ot, ots = r.off_track, r.off_track_steady
    settle_ms = 1e3 * r.settings["settle"]
    dur_ms = 1e3 * r.settings["duration"]

    linear = all(run.fraction_outside == 0.0 for run in r.runs.values())
    scaling = (" (every run stays inside the boundary layer, where the loop is linear)" if linear
               else " (approximately: some runs leave the boundary layer)")

    def pct(sc, ff):
        return f"{ots[sc][ff]:.2f} % (whole run {ot[sc][ff]:.2f} %)"

    claims = []
    rel_B = np.abs(d.B.ravel() - PRINTED_B) / PRINTED_B
    claims.append(claim(
        "example2_1.discrete_plant",
        "The ZOH-discretized Goh plant (ts = 40 us) matches eq. (2.57)",
        thesis="B = [3.774e-5, 7.731e-10, 1.042e-14, 1.047e-19]'",
        value={"B": d.B.ravel(), "max_rel_diff_from_printed": float(rel_B.max())},
        measured="B = [" + ", ".join(f"{b:.4e}" for b in d.B.ravel()) + "]'",
        holds=float(rel_B.max()) < 1e-3,
        criterion="every entry within 0.1 % of the printed (truncated) value",
        reason_if_differs="the discretization does not reproduce eq. (2.57)",
    ))
    claims.append(claim(
        "example2_1.sliding_poles",
        "Inside the boundary layer the sliding dynamics A_eq (eq. 2.37) have the placed poles (listing A.1 cpole)",
        thesis="eig(A_eq) = cpole",
        value=d.max_pole_error,
        measured=f"max relative pole error {d.max_pole_error:.1e}",
        holds=d.max_pole_error < 1e-8,
        criterion="max |eig(A_eq) - cpole| / |cpole| < 1e-8",
        reason_if_differs="the placement hyperplane does not give the requested sliding poles",
    ))
    window = f"max |y| over [{settle_ms:g}, {dur_ms:g}) ms"
    bv, mb = "bias_vibration", "model_based"
    claims.append(claim(
        "example2_1.bias_vibration.bias",
        "Bias + vibration: the bias estimator keeps the off-track error under 1 % (Figure 2.11)",
        thesis="< 1 %", value={"steady": ots[bv]["bias"], "whole_run": ot[bv]["bias"]}, measured=pct(bv, "bias"),
        holds=ots[bv]["bias"] < 1.0, criterion=f"{window} < 1 % of a track",
        reason_if_differs="the bias-estimator loop leaves more than 1 % off-track error",
    ))
    claims.append(claim(
        "example2_1.bias_vibration.disturbance_state",
        "Bias + vibration: the disturbance-state observer keeps off-track within 2.8 % (Figure 2.11)",
        thesis="within 2.8 %", value={"steady": ots[bv]["disturbance_state"], "whole_run": ot[bv]["disturbance_state"]},
        measured=pct(bv, "disturbance_state"),
        holds=ots[bv]["disturbance_state"] <= 2.8, criterion=f"{window} <= 2.8 %",
        reason_if_differs="the disturbance-state loop exceeds 2.8 % off-track",
    ))
    claims.append(claim(
        "example2_1.bias_vibration.none",
        "Bias + vibration: without feedforward the OBDVSC alone gives nearly 5 % tracking error (Section 2.5.3)",
        thesis="nearly 5 %", value={"steady": ots[bv]["none"], "whole_run": ot[bv]["none"]}, measured=pct(bv, "none"),
        holds=_within(ots[bv]["none"], 3.5, 6.5), criterion=f"{window} within 30 % of 5 % (3.5 .. 6.5 %)",
        reason_if_differs=(
            "the error without feedforward is proportional to the disturbance amplitude" + scaling + ", which the thesis "
            "does not state in volts (Table 2.2 gives '10 g'); the study uses 0.02 V per harmonic "
            f"(vibration_amplitude = {r.settings['vibration_amplitude']:g} V) and the +0.04 V bias"),
    ))
    claims.append(claim(
        "example2_1.model_based.disturbance_state",
        "Model-based disturbance: the disturbance-state observer is best, within 0.7 % of a track (Figure 2.12)",
        thesis="within 0.7 %", value={"steady": ots[mb]["disturbance_state"], "whole_run": ot[mb]["disturbance_state"]},
        measured=pct(mb, "disturbance_state"),
        holds=ots[mb]["disturbance_state"] <= 0.7 and ots[mb]["disturbance_state"] < min(ots[mb]["bias"], ots[mb]["none"]),
        criterion=f"{window} <= 0.7 % and the smallest of the three cases",
        reason_if_differs="the disturbance-state loop is not within 0.7 % or not the best of the three",
    ))
    windage_reason = (
        "the thesis gives no intensity for the windage noise; the study scales it to "
        f"{r.settings['windage_rms']:g} V RMS (seed {SEED}), and the off-track figure of a random run scales with it"
        + scaling + "; but no single intensity fits both cases: the thesis's bias/none ratio is 3/1.5 = 2.0, ours is "
        f"{ots[mb]['bias'] / ots[mb]['none']:.2f}")
    claims.append(claim(
        "example2_1.model_based.bias",
        "Model-based disturbance: the bias estimator gives about 3 % off-track (Figure 2.12)",
        thesis="3 %", value={"steady": ots[mb]["bias"], "whole_run": ot[mb]["bias"]}, measured=pct(mb, "bias"),
        holds=_within(ots[mb]["bias"], 2.1, 3.9), criterion=f"{window} within 30 % of 3 % (2.1 .. 3.9 %)",
        reason_if_differs=windage_reason,
    ))
    claims.append(claim(
        "example2_1.model_based.none",
        "Model-based disturbance: without feedforward about 1.5 % off-track (Figure 2.12)",
        thesis="1.5 %", value={"steady": ots[mb]["none"], "whole_run": ot[mb]["none"]}, measured=pct(mb, "none"),
        holds=_within(ots[mb]["none"], 1.05, 1.95), criterion=f"{window} within 30 % of 1.5 % (1.05 .. 1.95 %)",
        reason_if_differs=windage_reason,
    ))
    claims.append(claim(
        "example2_1.model_based.bias_worse_than_none",
        "Model-based disturbance: the bias estimator is worse than no feedforward (3 % vs 1.5 %), its estimate lags (Figures 2.12, 2.13)",
        thesis="bias (3 %) > none (1.5 %)",
        value={"bias": ots[mb]["bias"], "none": ots[mb]["none"]},
        measured=f"bias {ots[mb]['bias']:.2f} % vs none {ots[mb]['none']:.2f} %",
        holds=ots[mb]["bias"] > ots[mb]["none"], criterion=f"{window}: bias case > no-feedforward case",
        reason_if_differs=(
            f"in our runs the two cases are within {abs(ots[mb]['bias'] - ots[mb]['none']):.2f} % of a track of "
            f"each other (bias estimator {'better' if ots[mb]['bias'] < ots[mb]['none'] else 'worse'}), not a "
            "factor 2 apart, although the bias estimate does lag the disturbance (Figure 2.13). The disturbance "
            "intensity cannot explain it (both cases scale alike); the ordering depends on the disturbance "
            "spectrum and on the bias observer's gain (listing A.1's Hs, read as H = max .* Hs)"),
    ))
    claims.append(claim(
        "example2_1.error_ratio",
        "Combined disturbance: Error_2 (disturbance state) is about 50 % of Error_1 (bias estimator) (Figure 2.14)",
        thesis="Error_2 / Error_1 = 0.5",
        value={"ratio": r.error_ratio, "error_1_rms": r.error_1_rms, "error_2_rms": r.error_2_rms},
        measured=f"RMS ratio {r.error_ratio:.2f} (Error_1 {r.error_1_rms:.4f} V, Error_2 {r.error_2_rms:.4f} V RMS)",
        holds=_within(r.error_ratio, 0.35, 0.65),
        criterion=f"RMS over [{settle_ms:g}, {dur_ms:g}) ms; ratio within 30 % of 0.5 (0.35 .. 0.65)",
        reason_if_differs="the disturbance-state estimate is not about twice as accurate as the bias estimate",
    ))

    # ------------------------------------------------------------- figures
    def band(ax):
        ax.axhspan(-5, 5, color="0.92", linewidth=0, label="+/-5 % track criterion", zorder=0)

    def position_axes(ax, sc, title):
        from ..report.plots import time_plot

        curves = [{"t": r.runs[(sc, ff)].t, "y": 100 * r.runs[(sc, ff)].y, "label": FF_LABEL[ff]}
                  for ff in ("none", "bias", "disturbance_state")]
        band(ax)
        time_plot(curves, ax=ax, ylabel="Position error (% of track)", title=title, step=True)

    def fig_2_10():
        from ..report.plots import bode_plot, new_figure

        wb = d.windage_bode
        fig, axes = new_figure(2, 1, sharex=True, figsize=(7.0, 6.0))
        curves = []
        for key, label in (("actual", "actual (Table 2.1)"), ("observer", "disturbance state (listing A.2)")):
            mag, ph = np.asarray(wb[key]["magnitude_db"]), np.asarray(wb[key]["phase_deg"])
            curves.append({"omega": wb["omega"], "response": 10 ** (mag / 20) * np.exp(1j * np.radians(ph)),
                           "label": label})
        bode_plot(curves, axes=axes, title="Windage disturbance model H(s): actual vs observer design")
        return fig

    def fig_2_11():
        from ..report.plots import new_figure, time_plot

        fig, axes = new_figure(2, 1, sharex=True, figsize=(7.5, 7.0))
        position_axes(axes[0], bv, "Position response, bias + vibration disturbance")
        axes[0].set_xlabel("")
        dist = r.runs[(bv, "bias")]
        time_plot([
            {"t": dist.t, "y": dist.d, "label": "disturbance d", "color": "k"},
            {"t": dist.t, "y": dist.d_hat, "label": "bias estimate"},
            {"t": dist.t, "y": r.runs[(bv, "disturbance_state")].d_hat, "label": "disturbance-state estimate",
             "color": "#cc0000", "linestyle": "--"},
        ], ax=axes[1], ylabel="Disturbance (V)", title="Disturbance estimation", step=True)
        return fig

    def fig_2_12():
        from ..report.plots import new_figure

        fig, ax = new_figure(figsize=(7.5, 4.6))
        position_axes(ax, mb, "Position response, model-based (windage) disturbance")
        return fig

    def fig_2_13():
        from ..report.plots import new_figure, time_plot

        fig, ax = new_figure(figsize=(7.5, 4.6))
        dist = r.runs[(mb, "bias")]
        time_plot([
            {"t": dist.t, "y": dist.d, "label": "disturbance d", "color": "k"},
            {"t": dist.t, "y": dist.d_hat, "label": "bias estimate"},
            {"t": dist.t, "y": r.runs[(mb, "disturbance_state")].d_hat, "label": "disturbance-state estimate",
             "color": "#cc0000", "linestyle": "--"},
        ], ax=ax, ylabel="Disturbance (V)", title="Disturbance estimates, model-based disturbance", step=True)
        return fig

    def fig_2_14():
        from ..report.plots import new_figure, time_plot

        fig, ax = new_figure(figsize=(7.5, 4.6))
        time_plot([
            {"t": r.error_t, "y": r.error_1, "label": f"Error_1 = d - bias estimate (RMS {r.error_1_rms:.3g} V)"},
            {"t": r.error_t, "y": r.error_2, "label": f"Error_2 = d - dist.-state estimate (RMS {r.error_2_rms:.3g} V)",
             "color": "#cc0000"},
        ], ax=ax, ylabel="Estimate error (V)", step=True,
            title="Estimate errors, bias + vibration + model-based disturbance")
        return fig

    notes_sim = (f"y in % of a track against ms; seed {SEED}; vibration {r.settings['vibration_amplitude']:g} V per "
                 f"harmonic (120, 240 Hz), bias {r.settings['bias']:g} V, windage {r.settings['windage_rms']:g} V RMS.")
    figures = (
        FigureSpec("2.10", "Magnitude & Phase of the Disturbance Model Transfer Function", fig_2_10,
                   "eq. (2.58): Table 2.1 model (actual disturbance) and listing A.2's mismatched model "
                   "(0.8 f1, 1.2 f2, 1.2 damping; the observer's), in rad/s."),
        FigureSpec("2.11", "Position Response and Disturbance Estimation for Bias plus Vibration Disturbance Input",
                   fig_2_11, notes_sim),
        FigureSpec("2.12", "Position Response for Model Based Disturbance Input", fig_2_12, notes_sim),
        FigureSpec("2.13", "Disturbance Estimates for Model Based Disturbance Input", fig_2_13, notes_sim),
        FigureSpec("2.14", "Estimate Error of Bias Observer and Disturbance State Modelling Observer", fig_2_14,
                   "Combined disturbance (bias + vibration + windage), feedforward on. " + notes_sim),
    )

    results = {
        "A": d.A, "B": d.B, "C": d.C, "ts": d.ts, "tpi": d.tpi,
        "F": d.F, "G": d.G, "lambda": d.lam, "phi": d.phi, "K": d.K,
        "requested_poles": d.requested_poles, "sliding_poles": d.sliding_poles, "max_pole_error": d.max_pole_error,
        "A_eq": d.A_eq, "F_d": d.F_d, "p_ref": d.p_ref, "trajectory_poles": d.trajectory_poles,
        "windage_actual": d.windage_actual, "windage_observer": d.windage_observer,
        "bias_observer": d.bias_observer.to_dict(), "disturbance_observer": d.disturbance_observer.to_dict(),
        "off_track_percent": ot, "off_track_percent_steady": ots,
        "error_1_rms": r.error_1_rms, "error_2_rms": r.error_2_rms, "error_ratio": r.error_ratio,
        "settings": r.settings,
    }
    return ExampleReport(
        key=KEY,
        title=TITLE,
        summary=("Goh VCM plant (eq. 2.51) at ts = 40 us, hyperplane by pole placement (listing A.1), bias "
                 "estimator and disturbance-state observer (mismatched windage model of listing A.2); "
                 "off-track error in % of a track width. Study: dvsc.studies.example_2_1.run_example_2_1."),
        results=results,
        claims=tuple(claims),
        figures=figures,
        seeds={"model_based_disturbance": SEED},
        study=r,
    )
