"""Section 2.1: reaching, sliding, chattering and the boundary layer (Figures 2.2, 2.3, 2.5).

The thesis's figures are sketches; we compute them on the double integrator
(see :mod:`dvsc.studies.section_2_1`) and check the statements the text
makes about them.
"""

from __future__ import annotations

import math

import numpy as np

from .core import ExampleReport, FigureSpec, Progress, claim

KEY = "section-2.1"
TITLE = "Section 2.1: sliding mode on the double integrator (Figures 2.2, 2.3, 2.5)"
FIGURES = ("2.2", "2.3", "2.5")

#: Parameters of the runs (no randomness in this example).
PARAMS = {"m": 1.0, "x0": (1.0, 0.0), "h": 0.08, "h_ideal": 1e-4, "phi": 0.2, "K": 1.0, "t_final": 6.0}


def build(progress: Progress) -> ExampleReport:
    from ..studies.section_2_1 import run_section_2_1

    with progress.step(f"{KEY}: double-integrator runs (sgn, sampled sgn, sat)"):
        r = run_section_2_1(**PARAMS)
    ideal, chat, bl = r.ideal, r.chattering, r.boundary_layer
    m = r.m

    claims = []
    claims.append(claim(
        "section2_1.finite_time_reaching",
        "Under u = -sgn(S) the trajectory from point 1 reaches S = 0 in finite time (eq. 2.10, Figure 2.2)",
        thesis="reaches S = 0 in finite time",
        value={"sampled": ideal.reach_time, "closed_form": r.analytic_reach_time},
        measured=f"t_r = {ideal.reach_time:.4f} s (closed form {r.analytic_reach_time:.4f} s)",
        holds=math.isfinite(ideal.reach_time) and abs(ideal.reach_time - r.analytic_reach_time) <= 2 * ideal.h,
        criterion="finite, and equal to the closed-form reaching time within 2 periods h_ideal",
        reason_if_differs="the sampled run does not reach the surface when the closed form says it should",
    ))
    claims.append(claim(
        "section2_1.reaching_condition",
        "S dS/dt < 0 along the reaching phase while m|ydot| < 1 (eqs. 2.5-2.7)",
        thesis="S dS/dt < |S|(m|ydot| - 1) < 0",
        value=bool(ideal.reaching_condition_held and bl.reaching_condition_held),
        holds=ideal.reaching_condition_held and bl.reaching_condition_held,
        criterion="S(k)(m ydot(k) + u(k)) < 0 at every sample before reaching, sgn and sat runs",
        reason_if_differs="the reaching condition failed at some sample of the reaching phase",
    ))
    ideal_S_rel = ideal.after_reach_max_abs_S / abs(m * r.x0[0] + r.x0[1])
    claims.append(claim(
        "section2_1.ideal_sliding",
        "Once on the surface the trajectory remains on it and slides to the origin, y = y1 exp(-m t) (Figure 2.2)",
        thesis="ideal sliding along S = 0 to point 2 (the origin)",
        value={"max_abs_S_after_reach": ideal.after_reach_max_abs_S,
               "max_sliding_error": r.ideal_sliding_max_error, "final_norm": ideal.final_norm},
        measured=(f"max|S| after reaching {ideal.after_reach_max_abs_S:.2e}; |y - y1 e^(-m t)| <= "
                  f"{r.ideal_sliding_max_error:.2e}; |x(6 s)| = {ideal.final_norm:.2e}"),
        holds=ideal_S_rel < 1e-3 and r.ideal_sliding_max_error < 1e-3 and ideal.final_norm < 1e-2,
        criterion="max|S| after reaching < 1e-3 |S(0)|, sliding error < 1e-3, |x(6 s)| < 1e-2 (h_ideal = 1e-4 s)",
        reason_if_differs="with a 1e-4 s period the motion after reaching is not ideal sliding",
    ))
    claims.append(claim(
        "section2_1.chattering",
        "With a switch that acts only at samples the trajectory oscillates about S = 0 instead of sliding on it (Figure 2.3)",
        thesis="trajectories oscillate (chatter) about S = 0",
        value={"sign_changes_after_reach": chat.after_reach_sign_changes,
               "max_abs_S_after_reach": chat.after_reach_max_abs_S, "h": chat.h},
        measured=(f"S changes sign {chat.after_reach_sign_changes} times in "
                  f"{(chat.t[-1] - chat.reach_time):.2f} s after reaching; max|S| = {chat.after_reach_max_abs_S:.3f} "
                  f"(h = {chat.h} s)"),
        holds=chat.after_reach_sign_changes >= 10 and chat.after_reach_max_abs_S > 100 * ideal.after_reach_max_abs_S,
        criterion="at least 10 sign changes of S after reaching, amplitude > 100x the ideal run's",
        reason_if_differs="the sampled sgn law did not chatter",
    ))
    claims.append(claim(
        "section2_1.boundary_layer",
        "Replacing sgn by sat(S/phi) (eq. 2.11, law 2.19) keeps the trajectory in the boundary layer without chattering (Figure 2.5)",
        thesis="trajectory enters |S| <= phi and stays; no chattering",
        value={"stayed_in_layer": bl.stayed_in_layer, "sign_changes_after_reach": bl.after_reach_sign_changes,
               "max_abs_S_after_reach": bl.after_reach_max_abs_S, "final_norm": bl.final_norm},
        measured=(f"stays in layer: {'yes' if bl.stayed_in_layer else 'no'}; S changes sign "
                  f"{bl.after_reach_sign_changes} times; |x(6 s)| = {bl.final_norm:.2e}"),
        holds=bl.stayed_in_layer and bl.after_reach_sign_changes <= 1 and bl.final_norm < 0.05,
        criterion="|S| <= phi at every sample after entering, at most 1 sign change of S, |x(6 s)| < 0.05",
        reason_if_differs="the sat law left the layer or chattered at this period",
    ))

    def fig_2_2():
        from ..report.plots import new_figure, phase_plane_plot

        fig, ax = new_figure(figsize=(6.5, 5.0))
        phase_plane_plot(
            [{"y": ideal.x_fine[::20, 0], "ydot": ideal.x_fine[::20, 1],
              "label": f"u = -sgn(S), h = {ideal.h:g} s"}],
            m=m, ax=ax,
            marks=[{"y": r.x0[0], "ydot": r.x0[1], "text": "1"}, {"y": 0.0, "ydot": 0.0, "text": "2"},
                   {"y": r.analytic_reach_state[0], "ydot": r.analytic_reach_state[1], "text": "reaching ends"}],
            title="Reaching and sliding motion in the phase plane",
        )
        return fig

    def fig_2_3():
        from ..report.plots import new_figure, phase_plane_plot, time_plot

        fig, axes = new_figure(1, 2, figsize=(10.5, 4.6))
        phase_plane_plot(
            [{"y": chat.x_fine[:, 0], "ydot": chat.x_fine[:, 1], "label": f"u = -sgn(S) sampled, h = {chat.h:g} s"}],
            m=m, ax=axes[0], marks=[{"y": r.x0[0], "ydot": r.x0[1], "text": "1"}],
            title="Reaching and sliding with chattering",
        )
        Sf = m * chat.x_fine[:, 0] + chat.x_fine[:, 1]
        time_plot([{"t": chat.t_fine, "y": Sf, "label": "S(t) = m y + ydot"}], ax=axes[1], time_scale=1.0,
                  xlabel="Time (s)", ylabel="S", title="Sliding function: chattering about S = 0")
        return fig

    def fig_2_5():
        from ..report.plots import new_figure, phase_plane_plot, sliding_plot

        fig, axes = new_figure(1, 2, figsize=(10.5, 4.6))
        phase_plane_plot(
            [{"y": bl.x_fine[:, 0], "ydot": bl.x_fine[:, 1],
              "label": f"u = -(GAx + K sat(S/phi))/GB, h = {bl.h:g} s"}],
            m=m, phi=bl.phi, ax=axes[0], marks=[{"y": r.x0[0], "ydot": r.x0[1], "text": "1"}],
            title="Sliding surface with boundary layer",
        )
        sliding_plot(bl.t, bl.S, bl.phi, ax=axes[1], time_scale=1.0, xlabel="Time (s)", ylabel="S",
                     title="S(k) enters the layer and decays without chattering")
        return fig

    figures = (
        FigureSpec("2.2", "Reaching and Sliding Motion in Phase Plane", fig_2_2,
                   f"Double integrator, S = {m:g} y + ydot, u = -sgn(S) (eq. 2.3) sampled every {ideal.h:g} s "
                   "(the ideal limit); point 1 = x0, point 2 = origin."),
        FigureSpec("2.3", "Reaching and Sliding Motion in Phase Plane with Chattering", fig_2_3,
                   f"The same law with the switch acting only every h = {chat.h:g} s: chattering about S = 0."),
        FigureSpec("2.5", "Sliding Surface with Boundary Layer", fig_2_5,
                   f"Boundary-layer law eq. 2.19 (K = {bl.K:g}, phi = {bl.phi:g}), same period h = {bl.h:g} s."),
    )
    results = {
        "parameters": PARAMS,
        "double_integrator": {"A": np.array([[0.0, 1.0], [0.0, 0.0]]), "B": np.array([[0.0], [1.0]])},
        "laws_source": r.laws_source,
        "analytic_reach_time": r.analytic_reach_time,
        "analytic_reach_state": r.analytic_reach_state,
        "ideal_sliding_max_error": r.ideal_sliding_max_error,
        "ideal": ideal.to_dict(),
        "chattering": chat.to_dict(),
        "boundary_layer": bl.to_dict(),
    }
    return ExampleReport(
        key=KEY,
        title=TITLE,
        summary=("Double integrator ydot' = u with S = m y + ydot; controls computed at samples and held, "
                 "plant integrated exactly. Laws: " + r.laws_source + "."),
        results=results,
        claims=tuple(claims),
        figures=figures,
        seeds={},
        study=r,
    )
