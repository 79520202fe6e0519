"""Example 3.1: LQG/LTR of the remotely piloted vehicle (Section 3.4, Figures 3.4-3.6, 3.9-3.13).

Runs :func:`dvsc.studies.example_3_1.run_example_3_1` (H4): Athans and
O'Dell target filter loops (crossover requested at 10 rad/s), cheap-control
recovery for rho = 1e-1, 1e-5, 1e-10, 1e-15, continuous and discrete
(ts = 1e-4 s, ``lqed``/``lqrd`` on the continuous data, ERRATA), and the
model-based compensator step responses for rho = 1e-10, ref = [-0.1, 0.1].
"""

from __future__ import annotations

import math

import numpy as np

from ._loops import RHO_STYLES, sigma_curve, sigma_gap_db
from .core import ExampleReport, FigureSpec, Progress, claim

KEY = "example-3.1"
TITLE = "Example 3.1: LQG/LTR for the remotely piloted vehicle (Figures 3.4-3.6, 3.9-3.13)"
FIGURES = ("3.4", "3.5", "3.6", "3.9", "3.10", "3.11", "3.12", "3.13")
#: Arguments of run_example_3_1 (the study's defaults, written out so the report records them).
STUDY_ARGS = {"rhos": (1e-1, 1e-5, 1e-10, 1e-15), "ts": 1e-4, "crossover": 10.0, "ref": (-0.1, 0.1),
              "step_rho": 1e-10, "t_final": 10.0}
#: Figures 3.9 / 3.13 show the first seconds; the metrics use the whole
#: 10 s horizon so that every channel's 2 % settling time is measured
#: (the slow plant zero at s = -0.024 gives tails longer than 4 s).
STEP_FIGURE_SECONDS = 2.0
METHOD_LABEL = {"athans": "Athans H (eqs. 3.16-3.17)", "odell": "O'Dell H_o (eq. 3.19)"}


def _case_results(c, omega) -> dict:
    tl = c.target_loop
    wc = tl.crossover
    designs = []
    for d, r in zip(c.designs, c.recovery):
        designs.append({
            "rho": d.rho,
            "F": d.F,
            "riccati_residual": d.riccati_residual,
            "closed_loop_poles": d.closed_loop_poles,
            "compensator_crossover": r.compensator_crossover,
            "max_relative_error_db_below_crossover": r.max_relative_error_db_below_crossover,
            "max_error_db_below_crossover": r.max_error_db_below_crossover,
            "sigma_gap_db_below_crossover": sigma_gap_db(omega, tl.sigma_loop, r.compensator.sigma_loop, wc),
            "sigma": r.compensator.sigma_loop,
        })
    out = {
        "method": c.method,
        "discrete": c.discrete,
        "H": c.target.H,
        "L": c.target.L,
        "mu": c.target.mu,
        "target_crossover": wc,
        "target_crossover_min": tl.crossover_min,
        "target_riccati_residual": float(c.target.kalman.residual),
        "observer_poles": c.target.observer_poles,
        "target_sigma": tl.sigma_loop,
        "designs": designs,
    }
    if c.step is not None:
        m = c.step.metrics
        out["step"] = {
            "rho": c.step_rho,
            "ref": c.step.ref,
            "final_value": m.final_value,
            "steady_state_error": m.steady_state_error,
            "settling_time_2pct": m.settling_time,
            "settling_time_5pct": c._settling(0.05),
            "rise_time": m.rise_time,
            "overshoot_percent": m.overshoot_percent,
            "t_final": float(c.step.t[-1]),
        }
    return out


def build(progress: Progress) -> ExampleReport:
    from ..studies.example_3_1 import run_example_3_1

    with progress.step(f"{KEY}: targets, recovery (4 rho x 4 cases), step responses"):
        r = run_example_3_1(**STUDY_ARGS)
    omega = r.omega
    cases = {c.key: _case_results(c, omega) for c in r.cases}
    keys = ("athans/continuous", "odell/continuous", "athans/discrete", "odell/discrete")

    claims = []
    xo = {k: cases[k]["target_crossover"] for k in keys}
    claims.append(claim(
        "example3_1.target_crossover",
        "The target filter loops cross over near 10 rad/s (mu = 1/10^2, eq. 3.18; Figures 3.4, 3.10)",
        thesis="crossover near 10 rad/s",
        value=xo,
        measured=", ".join(f"{k}: {v:.2f} rad/s" for k, v in xo.items()) + " (largest singular value)",
        holds=all(7.0 <= v <= 13.0 for v in xo.values()),
        criterion="0 dB crossing of sigma_max within 30 % of 10 rad/s (7 .. 13 rad/s) in all four designs",
        reason_if_differs="a target loop crosses over outside 7 .. 13 rad/s",
    ))
    for k in keys:
        ds = cases[k]["designs"]
        errs = [d["max_relative_error_db_below_crossover"] for d in ds]
        gaps = [d["sigma_gap_db_below_crossover"] for d in ds]
        mono = all(a > b for a, b in zip(errs, errs[1:]))
        fig = {"athans/continuous": "3.5", "odell/continuous": "3.6",
               "athans/discrete": "3.11", "odell/discrete": "3.12"}[k]
        claims.append(claim(
            f"example3_1.recovery.{k.replace('/', '_')}",
            f"{k}: the compensator loop recovers the target loop as rho -> 0 (Lemma 3.2, Figure {fig})",
            thesis="recovered loop approaches the target as rho falls",
            value={"rho": [d["rho"] for d in ds], "max_relative_error_db_below_crossover": errs,
                   "sigma_gap_db_below_crossover": gaps},
            measured=("relative error below crossover " + ", ".join(f"{e:+.1f}" for e in errs)
                      + " dB; sigma gap " + ", ".join(f"{g:.2f}" for g in gaps) + " dB for rho = "
                      + ", ".join(f"{d['rho']:g}" for d in ds)),
            holds=mono and gaps[-1] <= 1.0,
            criterion=("max relative recovery error below the target crossover falls strictly as rho falls, and at "
                       "the smallest rho the singular values are within 1 dB of the target's below crossover"),
            reason_if_differs="the recovery does not improve monotonically or stays more than 1 dB away",
        ))
    res15 = {k: cases[k]["designs"][-1]["riccati_residual"] for k in keys}
    claims.append(claim(
        "example3_1.riccati_rho_1e-15",
        "At rho = 1e-15 the cheap-control Riccati solutions are accurate (ERRATA: an unchecked lqr is 5 % wrong)",
        thesis="(not stated; ERRATA / issue 2: relative residual <= 1e-10)",
        value=res15, measured=", ".join(f"{k}: {v:.1e}" for k, v in res15.items()),
        holds=all(v <= 1e-10 for v in res15.values()),
        criterion="relative Riccati residual <= 1e-10 in all four designs",
        reason_if_differs="a Riccati solution at rho = 1e-15 has a residual above 1e-10",
    ))
    for base, fig in (("continuous", "3.9"), ("discrete", "3.13")):
        st = {m: cases[f"{m}/{base}"]["step"] for m in ("athans", "odell")}
        ts2 = {m: [float(x) for x in np.asarray(s["settling_time_2pct"])] for m, s in st.items()}
        ts5 = {m: [float(x) for x in np.asarray(s["settling_time_5pct"])] for m, s in st.items()}
        flat2 = [x for v in ts2.values() for x in v]

        def fmt(v):
            return "not settled by %.1f s" % st["athans"]["t_final"] if math.isinf(v) else f"{v:.2f} s"

        claims.append(claim(
            f"example3_1.settling.{base}",
            f"{base.capitalize()} MBC step responses (rho = 1e-10, ref = [-0.1, 0.1]) settle near 0.5 s in both channels (Figure {fig})",
            thesis="settling time near 0.5 s, both channels, H and H_o",
            value={"settling_time_2pct": ts2, "settling_time_5pct": ts5},
            measured="; ".join(f"{m}: 2 % [{', '.join(fmt(x) for x in ts2[m])}], 5 % [{', '.join(fmt(x) for x in ts5[m])}]"
                               for m in ts2),
            holds=all(math.isfinite(x) and 0.35 <= x <= 0.65 for x in flat2),
            criterion="2 % settling time of every channel within 30 % of 0.5 s (0.35 .. 0.65 s)",
            reason_if_differs=(
                "the computed responses are slower: the largest 2 % settling time is "
                + ("beyond the end of the run" if any(math.isinf(x) for x in flat2)
                   else f"{max(flat2):.2f} s") +
                f", from slow tails visible in Figure {fig}; the 5 % settling times are in the measured column"),
        ))
        sse = {m: [float(abs(x)) for x in np.asarray(s["steady_state_error"])] for m, s in st.items()}
        claims.append(claim(
            f"example3_1.steady_state_error.{base}",
            f"{base.capitalize()} MBC: zero steady-state error to the step commands in both channels (Figure {fig})",
            thesis="zero steady-state error",
            value=sse, measured=", ".join(f"{m}: max |e_ss| = {max(v):.1e}" for m, v in sse.items()),
            holds=all(x <= 1e-6 * 0.1 for v in sse.values() for x in v),
            criterion="|r - y(inf)| <= 1e-6 |r| in both channels (closed-loop DC gain)",
            reason_if_differs="a steady-state error remains",
        ))

    # ------------------------------------------------------------- figures
    def target_fig(base):
        def draw():
            from ..report.plots import new_figure, sigma_plot

            fig, ax = new_figure()
            wmax = math.pi / r.ts if base == "discrete" else None
            curves = [sigma_curve(omega, r.case(m, base == "discrete").target_loop.sigma_loop, METHOD_LABEL[m],
                                  w_max=wmax, linestyle=ls)
                      for m, ls in (("athans", "-"), ("odell", "--"))]
            sigma_plot(curves, ax=ax, nyquist=wmax,
                       title=(f"{base.capitalize()} target filter loops C({'z' if base == 'discrete' else 's'}I - A)^-1 H "
                              "(crossover requested 10 rad/s)"))
            return fig
        return draw

    def recovery_fig(method, base):
        def draw():
            from ..report.plots import new_figure, sigma_plot

            c = r.case(method, base == "discrete")
            wmax = math.pi / r.ts if base == "discrete" else None
            curves = [sigma_curve(omega, c.target_loop.sigma_loop, "target loop", w_max=wmax, color="k", linewidth=2.0)]
            for i, (d, rec) in enumerate(zip(c.designs, c.recovery)):
                curves.append(sigma_curve(omega, rec.compensator.sigma_loop, f"G K, rho = {d.rho:g}", w_max=wmax,
                                          linestyle=RHO_STYLES[i % len(RHO_STYLES)]))
            fig, ax = new_figure()
            sigma_plot(curves, ax=ax, nyquist=wmax,
                       title=f"{base.capitalize()} LTR of the target loop using {METHOD_LABEL[method]}")
            return fig
        return draw

    def step_fig(base):
        def draw():
            from ..report.plots import new_figure, time_plot

            fig, axes = new_figure(1, 2, figsize=(10.5, 4.4))
            for j, ax in enumerate(axes):
                curves = []
                for m, ls in (("athans", "-"), ("odell", "--")):
                    st = r.case(m, base == "discrete").step
                    curves.append({"t": st.t, "y": st.y[:, j], "label": f"{METHOD_LABEL[m]}", "linestyle": ls})
                time_plot(curves, ax=ax, time_scale=1.0, xlabel="Time (sec)", ylabel=f"output y{j + 1}",
                          title=f"channel {j + 1}, ref = {r.ref[j]:g}")
                ax.axhline(r.ref[j], color="0.5", linewidth=0.8, linestyle=":")
                ax.set_xlim(0.0, STEP_FIGURE_SECONDS)
            fig.suptitle(f"{base.capitalize()} MBC step responses, rho = {r.step_rho:g}", fontsize=11)
            return fig
        return draw

    rho_txt = ", ".join(f"{x:g}" for x in r.rhos)
    figures = (
        FigureSpec("3.4", "Singular Value Plots of Target Filter Design", target_fig("continuous"),
                   "Both singular values of each 2x2 target loop (dB vs rad/s)."),
        FigureSpec("3.5", "Loop Transfer Recovery of Target Filter Loop Using H", recovery_fig("athans", "continuous"),
                   f"Target loop (black) and G K for rho = {rho_txt}."),
        FigureSpec("3.6", "Loop Transfer Recovery of Target Filter Loop Using H_o", recovery_fig("odell", "continuous"),
                   f"Target loop (black) and G K for rho = {rho_txt}."),
        FigureSpec("3.9", "Step Response of MBC using H and H_o TFL Designs", step_fig("continuous"),
                   "rho = 1e-10, ref = [-0.1, 0.1], time in seconds."),
        FigureSpec("3.10", "Singular Value Plots of Discrete Target Filter Design", target_fig("discrete"),
                   f"ts = {r.ts:g} s; drawn up to the Nyquist frequency pi/ts."),
        FigureSpec("3.11", "Discrete Loop Transfer Recovery of Target Filter Loop Using H",
                   recovery_fig("athans", "discrete"), "lqed / lqrd on the continuous data (ERRATA on listing B.2)."),
        FigureSpec("3.12", "Discrete Loop Transfer Recovery of Target Filter Loop Using H_o",
                   recovery_fig("odell", "discrete"), "lqed / lqrd on the continuous data (ERRATA on listing B.2)."),
        FigureSpec("3.13", "Step Response for Model Based Compensator using H and H_o Discrete Target Filter Loop Designs",
                   step_fig("discrete"), "rho = 1e-10, ref = [-0.1, 0.1], ts = 1e-4 s."),
    )
    ct = r.case("athans", False).target
    dt_ = r.case("athans", True).target
    results = {
        "A": dt_.A, "B": dt_.B, "C": dt_.C, "ts": r.ts,
        "A_continuous": ct.A, "B_continuous": ct.B,
        "crossover_request": r.crossover_request, "rhos": list(r.rhos), "step_rho": r.step_rho, "ref": r.ref,
        "omega": omega,
        "H": {"athans": {"continuous": cases["athans/continuous"]["H"], "discrete": cases["athans/discrete"]["H"]},
              "odell": {"continuous": cases["odell/continuous"]["H"], "discrete": cases["odell/discrete"]["H"]}},
        "cases": cases,
    }
    return ExampleReport(
        key=KEY,
        title=TITLE,
        summary=("RPV (Section 3.4.1) with free integrators at both inputs; target loops by Athans and O'Dell, "
                 "cheap-control recovery, continuous and discrete (ts = 1e-4 s). "
                 "Study: dvsc.studies.example_3_1.run_example_3_1."),
        results=results,
        claims=tuple(claims),
        figures=figures,
        seeds={},
        study=r,
    )
