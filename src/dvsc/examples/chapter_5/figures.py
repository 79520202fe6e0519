"""Chapter 5's figures as data: 5.2, 5.7, 5.8 (frequency domain) and 5.9-5.11 (time domain)."""

from __future__ import annotations

import math

import numpy as np

from ..._format import num, quantity, settling
from ...report.figures import FigureSpec, Panel
from ..core import ThesisFigure
from .design import Chapter5Design
from .time import Chapter5Time

__all__ = ["figures", "SLIDING_ZOOM"]

RHO_STYLES = ("--", "-.", ":", (0, (5, 1, 1, 1, 1, 1)))
#: Samples shown in the zoomed panel of Figures 5.10/5.11 (the excursions last 3 samples).
SLIDING_ZOOM = 20
#: Relative slack that keeps the grid point at the Nyquist frequency itself (rounding of pi/ts).
NYQUIST_SLACK = 1e-12


def _sigma(omega, sv, label, w_max, **style) -> dict:
    keep = np.asarray(omega) <= w_max * (1 + NYQUIST_SLACK)
    return {"omega": np.asarray(omega)[keep], "sv": np.asarray(sv)[keep], "label": label, **style}


def _frequency_figures(d: Chapter5Design, bode: dict) -> tuple[ThesisFigure, ...]:
    omega, nyq = d.omega, math.pi / d.ts
    tl = d.target.loop
    wc = float(d.target.crossover)
    with np.errstate(divide="ignore"):
        sdb = np.array([20 * np.log10(a.recovery.compensator.sigma_loop[:, 0]) for a in d.analyses])
    spread = float(np.max(np.abs(sdb - sdb[0])))
    f52 = FigureSpec((Panel("bode", (
        {"omega": bode["omega"], "response": bode["symbolic"], "label": "symbolic model, eq. (5.2)"},
        {"omega": bode["omega"], "response": bode["goh"], "label": "Goh et al., eq. (2.51)", "linestyle": "--"}),
        {"title": "Symbolic 4th-order drive model vs Goh et al."}),), size=(7.0, 6.0), sharex=True)
    f57 = FigureSpec((Panel("sigma", (_sigma(omega, tl.sigma_loop, "target loop C(zI - A)^-1 H", nyq),), {
        "nyquist": nyq, "title": "Frequency response of the target filter loop",
        "marks": ((wc, f"crossover {quantity(wc, 'rad/s')}"),)}),))
    curves = [_sigma(omega, tl.sigma_loop, "target loop", nyq, color="k", linewidth=2.2)]
    curves += [_sigma(omega, a.recovery.compensator.sigma_loop, f"G K, rho = {num(a.rho)}", nyq,
                      linestyle=RHO_STYLES[i % len(RHO_STYLES)], linewidth=1.6) for i, a in enumerate(d.analyses)]
    f58 = FigureSpec((Panel("sigma", tuple(curves), {
        "nyquist": nyq, "title": f"qLTR recovery of the target loop (alpha = {num(d.alpha)}, Qd = rho C'C)",
        "marks": ((wc, f"target crossover {quantity(wc, 'rad/s')}"),)}),))
    rho_txt = ", ".join(num(r) for r in d.rhos)
    return (
        ThesisFigure("5.2", "Bode Diagram Comparison of Symbolic Drive Model to Goh et.al.", f52,
                     "Continuous models (eq. 5.2 with Table 5.1 and the ERRATA c, d; eq. 2.51), rad/s."),
        ThesisFigure("5.7", "Frequency Response of the Target Filter Loop", f57,
                     "dlqe target filter of listing C.2, H = A M; drawn up to Nyquist pi/ts."),
        ThesisFigure("5.8", "Recovery of the Target Filter Loop", f58,
                     f"Target loop and the compensator loop G K (loop broken at the plant output) for rho = {rho_txt}; "
                     f"the G K curves differ from each other by at most {num(spread, 2)} dB."),
    )


def _sliding(sim, title: str) -> FigureSpec:
    n = min(sim.t.size, SLIDING_ZOOM)
    return FigureSpec((
        Panel("sliding", ({"t": sim.t, "S": sim.s_hat, "label": "S_hat(k)"},),
              {"phi": sim.phi, "ylabel": "S_hat = G (x_d - x_hat)", "title": f"{title} ({quantity(sim.t[-1], 's')})"}),
        Panel("sliding", ({"t": sim.t[:n], "S": sim.s_hat[:n], "label": "S_hat(k)"},),
              {"phi": sim.phi, "ylabel": "S_hat", "title": f"first {n} samples"}),
    ), grid=(1, 2), size=(10.5, 4.4))


def _time_figures(times: tuple[Chapter5Time, ...]) -> tuple[ThesisFigure, ...]:
    main = times[0]
    one, ic, seek, tpi = main.one_track, main.ic_25, main.seek_25, main.tpi
    st = one.settling_time()
    marks = ((1e3 * st, f"2 % settled: {settling(st, float(one.t[-1]))}"),) if math.isfinite(st) else ()
    f59 = FigureSpec((
        Panel("time", (
            {"t": one.t, "y": one.y * tpi, "label": "position y"},
            {"t": one.t, "y": one.x_hat[: one.t.size, 0] * tpi, "label": "observer estimate x_hat_1", "linestyle": "--"},
            {"t": one.t, "y": one.r * tpi, "label": "set point (1 track)", "color": "0.4", "linestyle": ":"}),
            {"title": f"One-track step, rho = {num(main.rho)}", "step": True, "xlabel": "", "vlines": marks,
             "band": (0.98, 1.02), "band_label": "+/-2 % of the step"}),
        Panel("time", ({"t": one.t, "y": one.u, "label": "control effort u"},),
              {"ylabel": "Control effort u (A)", "step": True}),
    ), size=(7.5, 7.0), sharex=True)
    seek_t = main.seek_25_tracking
    seek_peak = float(np.max(np.abs(seek_t.s_hat)) / seek_t.phi)
    return (
        ThesisFigure("5.9", "Step Response (one track) and Control Effort", f59,
                     f"Loop of Figures 5.5/5.6 (unity feedback, observer driven by y - r), rho = {num(main.rho)}; "
                     "position in tracks against ms; the dashed line is the observer's position estimate, the "
                     "dash-dotted line the 2 % settling time."),
        ThesisFigure("5.10", "Sliding Surface for Initial Conditions [25/TPI 0 0 0]'",
                     _sliding(ic, "x(0) = [25/TPI 0 0 0]'"),
                     "Regulation from a 25-track initial error, observer at zero; the boundary layer +/-phi shaded."),
        ThesisFigure("5.11", "Sliding Surface for 25 Track Set Point Change", _sliding(seek, "25-track set-point change"),
                     "Loop of Figures 5.5/5.6. Through the reference model of Figure 2.8 instead, the seek stays inside "
                     f"the layer (max |S_hat|/phi = {num(seek_peak, 2)}; see results.json)."),
    )


def figures(d: Chapter5Design, times: tuple[Chapter5Time, ...], bode: dict) -> tuple[ThesisFigure, ...]:
    """Figures 5.2, 5.7-5.11 as data.

    Parameters
    ----------
    d
        The design.
    times
        Time-domain runs (the first is drawn).
    bode
        :func:`~dvsc.examples.chapter_5.design.bode_comparison`.

    Returns
    -------
    tuple of ThesisFigure

    Raises
    ------
    IndexError
        If ``times`` is empty.

    Examples
    --------
    >>> from dvsc.examples.chapter_5 import bode_comparison, run_chapter_5_design, run_chapter_5_time
    >>> d = run_chapter_5_design(rhos=(1e14,), omega=np.logspace(1, 5, 40))
    >>> fs = figures(d, (run_chapter_5_time(d, n_steps=100, method="reference"),), bode_comparison())
    >>> [f.number for f in fs]
    ['5.2', '5.7', '5.8', '5.9', '5.10', '5.11']
    """
    return _frequency_figures(d, bode) + _time_figures(times)
