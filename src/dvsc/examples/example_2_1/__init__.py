"""Example 2.1: OBDVSC with a bias estimator vs a disturbance-state observer (Section 2.5, Figures 2.10-2.14).

:mod:`.design` builds listing A.1's design, :mod:`.runs` the Section 2.5.3
simulations; this module states the thesis's claims about them and the
figures. Off-track = ``100 max |y|`` with ``y`` in tracks (percent of a track
width). The verdicts use the window after the observers' start-up transient,
``[settle, end) = [2 ms, 10 ms)``, because the thesis judges track following
with converged estimates ("almost an exact disturbance estimate"); the
whole-run figure is shown beside it.
"""

from __future__ import annotations

import numpy as np

from ..._format import num, percent, quantity
from ...report.figures import FigureSpec, Panel
from ..core import ExampleReport, NullProgress, Progress, ThesisFigure, claim
from .design import Example21Design, ObserverDesign, design_example_2_1
from .runs import FEEDFORWARD, Example21Result, ScenarioRun, run_example_2_1

__all__ = ["KEY", "SEED", "Example21Design", "ObserverDesign", "Example21Result", "ScenarioRun",
           "design_example_2_1", "run_example_2_1", "claims", "figures", "build"]

KEY = "example-2.1"
TITLE = "Example 2.1: OBDVSC with bias estimator and disturbance-state observer (Figures 2.10-2.14)"
#: Seed of the model-based (random windage) disturbance; fixed so re-runs are identical.
SEED = 2000
#: eq. (2.57) as printed (truncated digits).
PRINTED_B = np.array([3.774e-5, 7.731e-10, 1.042e-14, 1.047e-19])
#: "Matches the printed B": every entry within 0.1 % (the print keeps 4 digits).
PRINTED_B_RTOL = 1e-3
#: "The sliding poles are the placed poles": relative pole error (placement is accurate to ~1e-15).
POLE_RTOL = 1e-8
#: "near X" / "about X" is tested as within 30 % of X (README, "reproduce").
NEAR = 0.3
FF_LABEL = {"none": "no feedforward", "bias": "bias estimator", "disturbance_state": "disturbance state"}


def _near(v: float, x: float) -> bool:
    return bool((1 - NEAR) * x <= v <= (1 + NEAR) * x)


def _band(x: float) -> str:
    return f"within 30 % of {num(x)} ({num((1 - NEAR) * x)} .. {num((1 + NEAR) * x)})"


def claims(r: Example21Result) -> tuple:
    """Section 2.5.3's claims beside our numbers, with verdicts.

    Parameters
    ----------
    r
        The simulations (the thesis's values need ``duration = 10 ms``).

    Returns
    -------
    tuple of Claim

    Examples
    --------
    >>> cs = claims(run_example_2_1(duration=0.004, settle=0.002))
    >>> len(cs), cs[0].id
    (10, 'example2_1.discrete_plant')
    """
    d = r.design
    ot, ots = r.off_track, r.off_track_steady
    settle_ms, dur_ms = 1e3 * r.settings["settle"], 1e3 * r.settings["duration"]
    window = f"max |y| over [{num(settle_ms)}, {num(dur_ms)}) ms"
    linear = all(run.fraction_outside == 0.0 for run in r.runs.values())
    scaling = (" (every run stays inside the boundary layer, where the loop is linear)" if linear
               else " (approximately: some runs leave the boundary layer)")
    bv, mb = "bias_vibration", "model_based"

    def pct(sc, ff):
        return f"{percent(ots[sc][ff])} (whole run {percent(ot[sc][ff])})"

    def val(sc, ff):
        return {"steady": ots[sc][ff], "whole_run": ot[sc][ff]}

    rel_B = np.abs(d.B.ravel() - PRINTED_B) / PRINTED_B
    out = [claim(
        "example2_1.discrete_plant", "The ZOH-discretized Goh plant (ts = 40 us) matches eq. (2.57)",
        thesis="B = [3.774e-5, 7.731e-10, 1.042e-14, 1.047e-19]'",
        value={"B": d.B.ravel(), "max_rel_diff_from_printed": float(rel_B.max())},
        measured="B = [" + ", ".join(num(b, 5) for b in d.B.ravel()) + "]'",
        holds=float(rel_B.max()) < PRINTED_B_RTOL, criterion="every entry within 0.1 % of the printed (truncated) value",
        reason_if_differs="the discretization does not reproduce eq. (2.57)",
    ), claim(
        "example2_1.sliding_poles",
        "Inside the boundary layer the sliding dynamics A_eq (eq. 2.37) have the placed poles (listing A.1 cpole)",
        thesis="eig(A_eq) = cpole", value=d.max_pole_error, measured=f"max relative pole error {num(d.max_pole_error)}",
        holds=d.max_pole_error < POLE_RTOL, criterion=f"max |eig(A_eq) - cpole| / |cpole| < {num(POLE_RTOL)}",
        reason_if_differs="the placement hyperplane does not give the requested sliding poles",
    ), claim(
        "example2_1.bias_vibration.bias",
        "Bias + vibration: the bias estimator keeps the off-track error under 1 % (Figure 2.11)",
        thesis="< 1 %", value=val(bv, "bias"), measured=pct(bv, "bias"), holds=ots[bv]["bias"] < 1.0,
        criterion=f"{window} < 1 % of a track",
        reason_if_differs="the bias-estimator loop leaves more than 1 % off-track error",
    ), claim(
        "example2_1.bias_vibration.disturbance_state",
        "Bias + vibration: the disturbance-state observer keeps off-track within 2.8 % (Figure 2.11)",
        thesis="within 2.8 %", value=val(bv, "disturbance_state"), measured=pct(bv, "disturbance_state"),
        holds=ots[bv]["disturbance_state"] <= 2.8, criterion=f"{window} <= 2.8 %",
        reason_if_differs="the disturbance-state loop exceeds 2.8 % off-track",
    ), claim(
        "example2_1.bias_vibration.none",
        "Bias + vibration: without feedforward the OBDVSC alone gives nearly 5 % tracking error (Section 2.5.3)",
        thesis="nearly 5 %", value=val(bv, "none"), measured=pct(bv, "none"), holds=_near(ots[bv]["none"], 5.0),
        criterion=f"{window} {_band(5.0)} %",
        reason_if_differs=(
            "the error without feedforward is proportional to the disturbance amplitude" + scaling + ", which the "
            "thesis does not state in volts (Table 2.2 gives '10 g'); the study uses "
            f"{quantity(r.settings['vibration_amplitude'], 'V')} per harmonic and the "
            f"{quantity(r.settings['bias'], 'V')} bias"),
    ), claim(
        "example2_1.model_based.disturbance_state",
        "Model-based disturbance: the disturbance-state observer is best, within 0.7 % of a track (Figure 2.12)",
        thesis="within 0.7 %", value=val(mb, "disturbance_state"), measured=pct(mb, "disturbance_state"),
        holds=ots[mb]["disturbance_state"] <= 0.7 and ots[mb]["disturbance_state"] < min(ots[mb]["bias"],
                                                                                          ots[mb]["none"]),
        criterion=f"{window} <= 0.7 % and the smallest of the three cases",
        reason_if_differs="the disturbance-state loop is not within 0.7 % or not the best of the three",
    )]
    windage_reason = (
        "the thesis gives no intensity for the windage noise; the study scales it to "
        f"{quantity(r.settings['windage_rms'], 'V')} RMS (seed {r.settings['seed']}), and the off-track figure of a "
        "random run scales with it" + scaling + "; but no single intensity fits both cases: the thesis's bias/none "
        f"ratio is 3/1.5 = 2.0, ours is {num(ots[mb]['bias'] / ots[mb]['none'])}")
    out += [claim(
        "example2_1.model_based.bias", "Model-based disturbance: the bias estimator gives about 3 % off-track (Figure 2.12)",
        thesis="3 %", value=val(mb, "bias"), measured=pct(mb, "bias"), holds=_near(ots[mb]["bias"], 3.0),
        criterion=f"{window} {_band(3.0)} %", reason_if_differs=windage_reason,
    ), claim(
        "example2_1.model_based.none", "Model-based disturbance: without feedforward about 1.5 % off-track (Figure 2.12)",
        thesis="1.5 %", value=val(mb, "none"), measured=pct(mb, "none"), holds=_near(ots[mb]["none"], 1.5),
        criterion=f"{window} {_band(1.5)} %", reason_if_differs=windage_reason,
    )]
    b, n = ots[mb]["bias"], ots[mb]["none"]
    out.append(claim(
        "example2_1.model_based.bias_worse_than_none",
        "Model-based disturbance: the bias estimator is worse than no feedforward (3 % vs 1.5 %), its estimate lags "
        "(Figures 2.12, 2.13)",
        thesis="bias (3 %) > none (1.5 %)", value={"bias": b, "none": n},
        measured=f"bias {percent(b)} vs none {percent(n)}", holds=b > n,
        criterion=f"{window}: bias case > no-feedforward case",
        reason_if_differs=(
            f"in our runs the two cases are within {percent(abs(b - n))} of a track of each other (bias estimator "
            f"{'better' if b < n else 'worse'}), not a factor 2 apart, although the bias estimate does lag the "
            "disturbance (Figure 2.13). The disturbance intensity cannot explain it (both cases scale alike); the "
            "ordering depends on the disturbance spectrum and on the bias observer's gain (listing A.1's Hs, read as "
            "H = max .* Hs)"),
    ))
    out.append(claim(
        "example2_1.error_ratio",
        "Combined disturbance: Error_2 (disturbance state) is about 50 % of Error_1 (bias estimator) (Figure 2.14)",
        thesis="Error_2 / Error_1 = 0.5",
        value={"ratio": r.error_ratio, "error_1_rms": r.error_1_rms, "error_2_rms": r.error_2_rms},
        measured=(f"RMS ratio {num(r.error_ratio)} (Error_1 {quantity(r.error_1_rms, 'V')}, Error_2 "
                  f"{quantity(r.error_2_rms, 'V')} RMS)"),
        holds=_near(r.error_ratio, 0.5),
        criterion=f"RMS over [{num(settle_ms)}, {num(dur_ms)}) ms; ratio {_band(0.5)}",
        reason_if_differs="the disturbance-state estimate is not about twice as accurate as the bias estimate",
    ))
    return tuple(out)


def figures(r: Example21Result) -> tuple[ThesisFigure, ...]:
    """Figures 2.10-2.14 as data.

    Parameters
    ----------
    r
        The simulations.

    Returns
    -------
    tuple of ThesisFigure

    Examples
    --------
    >>> [f.number for f in figures(run_example_2_1(duration=0.002, settle=0.001))]
    ['2.10', '2.11', '2.12', '2.13', '2.14']
    """
    d = r.design
    bv, mb = "bias_vibration", "model_based"
    band = {"band": (-5.0, 5.0), "band_label": "+/-5 % track criterion", "step": True}

    def position(sc, title, **extra):
        curves = tuple({"t": r.runs[(sc, ff)].t, "y": 100 * r.runs[(sc, ff)].y, "label": FF_LABEL[ff]}
                       for ff in FEEDFORWARD)
        return Panel("time", curves, {"ylabel": "Position error (% of track)", "title": title, **band, **extra})

    def estimates(sc, title):
        dist = r.runs[(sc, "bias")]
        return Panel("time", (
            {"t": dist.t, "y": dist.d, "label": "disturbance d", "color": "k"},
            {"t": dist.t, "y": dist.d_hat, "label": "bias estimate"},
            {"t": dist.t, "y": r.runs[(sc, "disturbance_state")].d_hat, "label": "disturbance-state estimate",
             "color": "#cc0000", "linestyle": "--"}), {"ylabel": "Disturbance (V)", "title": title, "step": True})

    wb = d.windage_bode
    f210 = FigureSpec((Panel("bode", (
        {"omega": wb["omega"], "response": wb["actual"]["response"], "label": "actual (Table 2.1)"},
        {"omega": wb["omega"], "response": wb["observer"]["response"], "label": "disturbance state (listing A.2)"}),
        {"title": "Windage disturbance model H(s): actual vs observer design"}),), size=(7.0, 6.0), sharex=True)
    f211 = FigureSpec((position(bv, "Position response, bias + vibration disturbance", xlabel=""),
                       estimates(bv, "Disturbance estimation")), size=(7.5, 7.0), sharex=True)
    f212 = FigureSpec((position(mb, "Position response, model-based (windage) disturbance"),), size=(7.5, 4.6))
    f213 = FigureSpec((estimates(mb, "Disturbance estimates, model-based disturbance"),), size=(7.5, 4.6))
    f214 = FigureSpec((Panel("time", (
        {"t": r.error_t, "y": r.error_1, "label": f"Error_1 = d - bias estimate (RMS {quantity(r.error_1_rms, 'V')})"},
        {"t": r.error_t, "y": r.error_2,
         "label": f"Error_2 = d - dist.-state estimate (RMS {quantity(r.error_2_rms, 'V')})", "color": "#cc0000"}),
        {"ylabel": "Estimate error (V)", "step": True,
         "title": "Estimate errors, bias + vibration + model-based disturbance"}),), size=(7.5, 4.6))
    s = r.settings
    notes = (f"y in % of a track against ms; seed {s['seed']}; vibration {quantity(s['vibration_amplitude'], 'V')} "
             f"per harmonic (120, 240 Hz), bias {quantity(s['bias'], 'V')}, windage {quantity(s['windage_rms'], 'V')} "
             "RMS.")
    return (
        ThesisFigure("2.10", "Magnitude & Phase of the Disturbance Model Transfer Function", f210,
                     "eq. (2.58): Table 2.1 model (actual disturbance) and listing A.2's mismatched model "
                     "(0.8 f1, 1.2 f2, 1.2 damping; the observer's), in rad/s."),
        ThesisFigure("2.11", "Position Response and Disturbance Estimation for Bias plus Vibration Disturbance Input",
                     f211, notes),
        ThesisFigure("2.12", "Position Response for Model Based Disturbance Input", f212, notes),
        ThesisFigure("2.13", "Disturbance Estimates for Model Based Disturbance Input", f213, notes),
        ThesisFigure("2.14", "Estimate Error of Bias Observer and Disturbance State Modelling Observer", f214,
                     "Combined disturbance (bias + vibration + windage), feedforward on. " + notes),
    )


def build(progress: Progress | None = None) -> ExampleReport:
    """Run Example 2.1 (seed :data:`SEED`) and return its report (nothing written).

    Parameters
    ----------
    progress
        Progress display (none by default).

    Returns
    -------
    ExampleReport

    Examples
    --------
    >>> rep = build()
    >>> rep.key, rep.seeds
    ('example-2.1', {'model_based_disturbance': 2000})
    """
    progress = progress or NullProgress()
    with progress.step(f"{KEY}: design and 8 closed-loop simulations"):
        r = run_example_2_1(seed=SEED)
    d = r.design
    results = {
        "A": d.A, "B": d.B, "C": d.C, "ts": d.ts, "tpi": d.tpi, "F": d.F, "G": d.G, "lambda": d.lam, "phi": d.phi,
        "K": d.K, "requested_poles": d.requested_poles, "sliding_poles": d.sliding_poles,
        "max_pole_error": d.max_pole_error, "A_eq": d.A_eq, "F_d": d.F_d, "p_ref": d.p_ref,
        "trajectory_poles": d.trajectory_poles, "windage_actual": d.windage_actual,
        "windage_observer": d.windage_observer, "bias_observer": d.bias_observer.to_dict(),
        "disturbance_observer": d.disturbance_observer.to_dict(), "off_track_percent": r.off_track,
        "off_track_percent_steady": r.off_track_steady, "error_1_rms": r.error_1_rms, "error_2_rms": r.error_2_rms,
        "error_ratio": r.error_ratio, "settings": r.settings,
    }
    return ExampleReport(
        key=KEY, title=TITLE,
        summary=("Goh VCM plant (eq. 2.51) at ts = 40 us, hyperplane by pole placement (listing A.1), bias "
                 "estimator and disturbance-state observer (mismatched windage model of listing A.2); off-track "
                 "error in % of a track width."),
        results=results, claims=claims(r), figures=figures(r), seeds={"model_based_disturbance": SEED}, study=r)
