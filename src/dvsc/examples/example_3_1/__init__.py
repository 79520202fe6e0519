"""Example 3.1: LQG/LTR of the remotely piloted vehicle (Section 3.4, Figures 3.4-3.6, 3.9-3.13).

:mod:`.study` computes Athans and O'Dell target filter loops (crossover
requested at 10 rad/s), cheap-control recovery for rho = 1e-1, 1e-5, 1e-10,
1e-15, continuous and discrete (ts = 1e-4 s, ``lqed``/``lqrd`` on the
continuous data, ERRATA), and the model-based compensator step responses for
rho = 1e-10, ref = [-0.1, 0.1]; this module states the claims and figures.
The step figures run as long as the slowest settling time their claims cite.
"""

from __future__ import annotations

import math

import numpy as np

from ..._format import db, num, quantity, settling
from ...report.figures import FigureSpec, Panel
from .._common import sigma_gap_db
from ..core import ExampleReport, NullProgress, Progress, ThesisFigure, claim
from .study import CASES, Example31Case, Example31Result, run_example_3_1

__all__ = ["KEY", "STUDY_ARGS", "Example31Case", "Example31Result", "run_example_3_1", "claims", "figures",
           "step_horizon"]

KEY = "example-3.1"
TITLE = "Example 3.1: LQG/LTR for the remotely piloted vehicle (Figures 3.4-3.6, 3.9-3.13)"
#: Arguments of run_example_3_1 (written out so that the report records them).
STUDY_ARGS = {"rhos": (1e-1, 1e-5, 1e-10, 1e-15), "ts": 1e-4, "crossover": 10.0, "ref": (-0.1, 0.1),
              "step_rho": 1e-10, "t_final": 10.0}
METHOD_LABEL = {"athans": "Athans H (eqs. 3.16-3.17)", "odell": "O'Dell H_o (eq. 3.19)"}
RECOVERY_FIGURE = {"athans/continuous": "3.5", "odell/continuous": "3.6", "athans/discrete": "3.11",
                   "odell/discrete": "3.12"}
RHO_STYLES = ("--", "-.", ":", (0, (5, 1, 1, 1, 1, 1)))
#: "near X" is tested as within 30 % of X (README, "reproduce").
NEAR = 0.3
#: Recovered: within 1 dB of the target's singular values below crossover at the smallest rho.
RECOVERED_DB = 1.0
#: Cheap-control Riccati solutions must be accurate to this relative residual (ERRATA; issue 2).
RICCATI_MAX = 1e-10
#: Zero steady-state error: |r - y(inf)| <= this times |r| (closed-loop DC gain).
SSE_REL = 1e-6
#: Relative slack that keeps the grid point at the Nyquist frequency itself (rounding of pi/ts).
NYQUIST_SLACK = 1e-12


def step_horizon(settling_times, t_final: float) -> float:
    """The time axis of a step figure: long enough to show every settling time a claim cites.

    ``ceil(1.2 t_max)`` seconds for the largest finite settling time
    ``t_max``, at most ``t_final`` (the whole run when a channel does not settle).

    Parameters
    ----------
    settling_times
        Settling times (s; inf when not settled).
    t_final
        Simulated horizon (s).

    Returns
    -------
    float
        Seconds.

    Examples
    --------
    >>> step_horizon([1.31, 4.63, 0.38], 10.0), step_horizon([float("inf")], 10.0)
    (6.0, 10.0)
    """
    ts = np.asarray(settling_times, dtype=float).ravel()
    if not np.all(np.isfinite(ts)):
        return float(t_final)
    return float(min(math.ceil(1.2 * float(ts.max())), t_final))


def _case_results(c: Example31Case, omega) -> dict:
    tl = c.target_loop
    wc = tl.crossover
    designs = [{
        "rho": d.rho, "F": d.F, "riccati_residual": d.riccati_residual, "closed_loop_poles": d.closed_loop_poles,
        "compensator_crossover": r.compensator_crossover,
        "max_relative_error_db_below_crossover": r.max_relative_error_db_below_crossover,
        "max_error_db_below_crossover": r.max_error_db_below_crossover,
        "sigma_gap_db_below_crossover": sigma_gap_db(omega, tl.sigma_loop, r.compensator.sigma_loop, wc),
        "sigma": r.compensator.sigma_loop,
    } for d, r in zip(c.designs, c.recovery)]
    m = c.step.metrics
    return {
        "method": c.method, "discrete": c.discrete, "H": c.target.H, "L": c.target.L, "mu": c.target.mu,
        "target_crossover": wc, "target_crossover_min": tl.crossover_min,
        "target_riccati_residual": float(c.target.kalman.residual), "observer_poles": c.target.observer_poles,
        "target_sigma": tl.sigma_loop, "designs": designs,
        "step": {"rho": c.step_rho, "ref": c.step.ref, "final_value": m.final_value,
                 "steady_state_error": m.steady_state_error, "settling_time_2pct": m.settling_time,
                 "settling_time_5pct": c.settling_5pct, "rise_time": m.rise_time,
                 "overshoot_percent": m.overshoot_percent, "t_final": float(c.step.t[-1])},
    }


def claims(r: Example31Result) -> tuple:
    """Section 3.4's claims beside our numbers, with verdicts.

    Parameters
    ----------
    r
        The study.

    Returns
    -------
    tuple of Claim

    Examples
    --------
    >>> cs = claims(run_example_3_1(rhos=(1e-5, 1e-10), step_rho=1e-5, n_omega=30, t_final=1.0))
    >>> [c.id for c in cs][:2]
    ['example3_1.target_crossover', 'example3_1.recovery.athans_continuous']
    """
    cases = {c.key: _case_results(c, r.omega) for c in r.cases}
    xo = {k: cases[k]["target_crossover"] for k in CASES}
    lo, hi = (1 - NEAR) * r.crossover_request, (1 + NEAR) * r.crossover_request
    out = [claim(
        "example3_1.target_crossover",
        "The target filter loops cross over near 10 rad/s (mu = 1/10^2, eq. 3.18; Figures 3.4, 3.10)",
        thesis="crossover near 10 rad/s", value=xo,
        measured=", ".join(f"{k}: {quantity(v, 'rad/s')}" for k, v in xo.items()) + " (largest singular value)",
        holds=all(lo <= v <= hi for v in xo.values()),
        criterion=f"0 dB crossing of sigma_max within 30 % of 10 rad/s ({num(lo)} .. {num(hi)} rad/s) in all four designs",
        reason_if_differs=f"a target loop crosses over outside {num(lo)} .. {num(hi)} rad/s",
    )]
    for k in CASES:
        ds = cases[k]["designs"]
        errs = [d["max_relative_error_db_below_crossover"] for d in ds]
        gaps = [d["sigma_gap_db_below_crossover"] for d in ds]
        out.append(claim(
            f"example3_1.recovery.{k.replace('/', '_')}",
            f"{k}: the compensator loop recovers the target loop as rho -> 0 (Lemma 3.2, Figure {RECOVERY_FIGURE[k]})",
            thesis="recovered loop approaches the target as rho falls",
            value={"rho": [d["rho"] for d in ds], "max_relative_error_db_below_crossover": errs,
                   "sigma_gap_db_below_crossover": gaps},
            measured=("relative error below crossover " + ", ".join(db(e) for e in errs) + "; sigma gap "
                      + ", ".join(db(g) for g in gaps) + " for rho = " + ", ".join(num(d["rho"]) for d in ds)),
            holds=all(a > b for a, b in zip(errs, errs[1:])) and gaps[-1] <= RECOVERED_DB,
            criterion=("max relative recovery error below the target crossover falls strictly as rho falls, and at "
                       f"the smallest rho the singular values are within {num(RECOVERED_DB)} dB of the target's "
                       "below crossover"),
            reason_if_differs="the recovery does not improve monotonically or stays more than 1 dB away",
        ))
    res = {k: cases[k]["designs"][-1]["riccati_residual"] for k in CASES}
    out.append(claim(
        f"example3_1.riccati_rho_{num(r.rhos[-1])}",
        f"At rho = {num(r.rhos[-1])} the cheap-control Riccati solutions are accurate (ERRATA: an unchecked lqr is "
        "5 % wrong)",
        thesis=f"(not stated; ERRATA / issue 2: relative residual <= {num(RICCATI_MAX)})", value=res,
        measured=", ".join(f"{k}: {num(v)}" for k, v in res.items()), holds=all(v <= RICCATI_MAX for v in res.values()),
        criterion=f"relative Riccati residual <= {num(RICCATI_MAX)} in all four designs",
        reason_if_differs=f"a Riccati solution has a residual above {num(RICCATI_MAX)}",
    ))
    slo, shi = 0.5 * (1 - NEAR), 0.5 * (1 + NEAR)
    for base, fig in (("continuous", "3.9"), ("discrete", "3.13")):
        st = {m: cases[f"{m}/{base}"]["step"] for m in ("athans", "odell")}
        ts2 = {m: [float(x) for x in np.asarray(s["settling_time_2pct"])] for m, s in st.items()}
        ts5 = {m: [float(x) for x in np.asarray(s["settling_time_5pct"])] for m, s in st.items()}
        flat2 = [x for v in ts2.values() for x in v]
        horizon = r.t_final

        def fmt(v):  # one unit for the whole list: seconds, three digits
            return f"{num(v)} s" if math.isfinite(v) else settling(v, horizon)

        out.append(claim(
            f"example3_1.settling.{base}",
            f"{base.capitalize()} MBC step responses (rho = {num(r.step_rho)}, ref = [-0.1, 0.1]) settle near 0.5 s "
            f"in both channels (Figure {fig})",
            thesis="settling time near 0.5 s, both channels, H and H_o",
            value={"settling_time_2pct": ts2, "settling_time_5pct": ts5},
            measured="; ".join(f"{m}: 2 % [{', '.join(fmt(x) for x in ts2[m])}], 5 % [{', '.join(fmt(x) for x in ts5[m])}]"
                               for m in ts2),
            holds=all(math.isfinite(x) and slo <= x <= shi for x in flat2),
            criterion=f"2 % settling time of every channel within 30 % of 0.5 s ({num(slo)} .. {num(shi)} s)",
            reason_if_differs=(
                "the computed responses are slower: the largest 2 % settling time is "
                + (f"beyond the end of the {quantity(horizon, 's')} run" if any(math.isinf(x) for x in flat2)
                   else quantity(max(flat2), "s")) +
                f", from slow tails visible in Figure {fig} (drawn to "
                f"{quantity(step_horizon(flat2, horizon), 's')}); the 5 % settling times are in the measured column"),
        ))
        sse = {m: [float(abs(x)) for x in np.asarray(s["steady_state_error"])] for m, s in st.items()}
        out.append(claim(
            f"example3_1.steady_state_error.{base}",
            f"{base.capitalize()} MBC: zero steady-state error to the step commands in both channels (Figure {fig})",
            thesis="zero steady-state error", value=sse,
            measured=", ".join(f"{m}: max |e_ss| = {num(max(v))}" for m, v in sse.items()),
            holds=all(x <= SSE_REL * abs(rj) for v in sse.values() for x, rj in zip(v, r.ref)),
            criterion=f"|r - y_ss| <= {num(SSE_REL)} |r| in both channels (y_ss from the closed-loop DC gain)",
            reason_if_differs="a steady-state error remains",
        ))
    return tuple(out)


def _sigma(omega, sv, label, w_max=None, **style) -> dict:
    omega, sv = np.asarray(omega), np.asarray(sv)
    if w_max is not None:
        keep = omega <= w_max * (1 + NYQUIST_SLACK)
        omega, sv = omega[keep], sv[keep]
    return {"omega": omega, "sv": sv, "label": label, **style}


def figures(r: Example31Result) -> tuple[ThesisFigure, ...]:
    """Figures 3.4-3.6 and 3.9-3.13 as data.

    Parameters
    ----------
    r
        The study.

    Returns
    -------
    tuple of ThesisFigure

    Examples
    --------
    >>> fs = figures(run_example_3_1(rhos=(1e-5,), step_rho=1e-5, n_omega=30, t_final=1.0))
    >>> [f.number for f in fs]
    ['3.4', '3.5', '3.6', '3.9', '3.10', '3.11', '3.12', '3.13']
    """
    omega = r.omega

    def target(base):
        wmax = math.pi / r.ts if base == "discrete" else None
        curves = tuple(_sigma(omega, r.case(m, base == "discrete").target_loop.sigma_loop, METHOD_LABEL[m], wmax,
                              linestyle=ls) for m, ls in (("athans", "-"), ("odell", "--")))
        var = "z" if base == "discrete" else "s"
        return FigureSpec((Panel("sigma", curves, {"nyquist": wmax, "title": (
            f"{base.capitalize()} target filter loops C({var}I - A)^-1 H (crossover requested "
            f"{quantity(r.crossover_request, 'rad/s')})")}),))

    def recovery(method, base):
        c = r.case(method, base == "discrete")
        wmax = math.pi / r.ts if base == "discrete" else None
        curves = [_sigma(omega, c.target_loop.sigma_loop, "target loop", wmax, color="k", linewidth=2.0)]
        curves += [_sigma(omega, rec.compensator.sigma_loop, f"G K, rho = {num(d.rho)}", wmax,
                          linestyle=RHO_STYLES[i % len(RHO_STYLES)]) for i, (d, rec) in enumerate(zip(c.designs, c.recovery))]
        return FigureSpec((Panel("sigma", tuple(curves), {"nyquist": wmax, "title": (
            f"{base.capitalize()} LTR of the target loop using {METHOD_LABEL[method]}")}),))

    def step(base):
        cs = {m: r.case(m, base == "discrete") for m in ("athans", "odell")}
        t2 = np.concatenate([np.asarray(c.step.metrics.settling_time, dtype=float) for c in cs.values()])
        horizon = step_horizon(t2, r.t_final)
        panels = []
        for j, rj in enumerate(r.ref):
            curves = tuple({"t": c.step.t, "y": c.step.y[:, j], "label": METHOD_LABEL[m], "linestyle": ls}
                           for (m, c), ls in zip(cs.items(), ("-", "--")))
            marks = tuple((float(c.step.metrics.settling_time[j]),
                           f"2 % settled, {m}: {settling(c.step.metrics.settling_time[j], r.t_final)}")
                          for m, c in cs.items() if math.isfinite(c.step.metrics.settling_time[j]))
            half = 0.02 * abs(rj)
            panels.append(Panel("time", curves, {
                "time_scale": 1.0, "xlabel": "Time (sec)", "ylabel": f"output y{j + 1}", "xlim": (0.0, horizon),
                "title": f"channel {j + 1}, ref = {num(rj)}", "band": (rj - half, rj + half),
                "band_label": "+/-2 % of the step", "hlines": ((rj, None),), "vlines": marks}))
        return FigureSpec(tuple(panels), grid=(1, 2), size=(11.0, 4.6), suptitle=(
            f"{base.capitalize()} MBC step responses, rho = {num(r.step_rho)} (first {quantity(horizon, 's')} of "
            f"{quantity(r.t_final, 's')})"))

    rho_txt = ", ".join(num(x) for x in r.rhos)
    d_note = "lqed / lqrd on the continuous data (ERRATA on listing B.2)."
    s_note = (f"rho = {num(r.step_rho)}, ref = [-0.1, 0.1], time in seconds; dash-dotted lines mark each channel's 2 % "
              "settling time, the grey band is +/-2 % of the step.")
    return (
        ThesisFigure("3.4", "Singular Value Plots of Target Filter Design", target("continuous"),
                     "Both singular values of each 2x2 target loop (dB vs rad/s)."),
        ThesisFigure("3.5", "Loop Transfer Recovery of Target Filter Loop Using H", recovery("athans", "continuous"),
                     f"Target loop (black) and G K for rho = {rho_txt}."),
        ThesisFigure("3.6", "Loop Transfer Recovery of Target Filter Loop Using H_o", recovery("odell", "continuous"),
                     f"Target loop (black) and G K for rho = {rho_txt}."),
        ThesisFigure("3.9", "Step Response of MBC using H and H_o TFL Designs", step("continuous"), s_note),
        ThesisFigure("3.10", "Singular Value Plots of Discrete Target Filter Design", target("discrete"),
                     f"ts = {quantity(r.ts, 's')}; drawn up to the Nyquist frequency pi/ts."),
        ThesisFigure("3.11", "Discrete Loop Transfer Recovery of Target Filter Loop Using H",
                     recovery("athans", "discrete"), d_note),
        ThesisFigure("3.12", "Discrete Loop Transfer Recovery of Target Filter Loop Using H_o",
                     recovery("odell", "discrete"), d_note),
        ThesisFigure("3.13", "Step Response for Model Based Compensator using H and H_o Discrete Target Filter Loop "
                     "Designs", step("discrete"), s_note + f" ts = {quantity(r.ts, 's')}."),
    )


def build(progress: Progress | None = None) -> ExampleReport:
    """Run Example 3.1 with :data:`STUDY_ARGS` and return its report (nothing written; ~10 s)."""
    progress = progress or NullProgress()
    with progress.step(f"{KEY}: targets, recovery (4 rho x 4 cases), step responses"):
        r = run_example_3_1(**STUDY_ARGS)
    cases = {c.key: _case_results(c, r.omega) for c in r.cases}
    ct, dt_ = r.case("athans", False).target, r.case("athans", True).target
    results = {
        "A": dt_.A, "B": dt_.B, "C": dt_.C, "ts": r.ts, "A_continuous": ct.A, "B_continuous": ct.B,
        "crossover_request": r.crossover_request, "rhos": list(r.rhos), "step_rho": r.step_rho, "ref": r.ref,
        "omega": r.omega,
        "H": {m: {b: cases[f"{m}/{b}"]["H"] for b in ("continuous", "discrete")} for m in ("athans", "odell")},
        "cases": cases,
    }
    return ExampleReport(
        key=KEY, title=TITLE,
        summary=("RPV (Section 3.4.1) with free integrators at both inputs; target loops by Athans and O'Dell, "
                 "cheap-control recovery, continuous and discrete (ts = 1e-4 s)."),
        results=results, claims=claims(r), figures=figures(r), seeds={}, study=r)
