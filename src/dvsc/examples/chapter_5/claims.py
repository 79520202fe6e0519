"""Chapter 5's claims (Sections 5.2-5.4) beside the computed numbers, with verdicts."""

from __future__ import annotations

import math

import numpy as np

from ..._format import db, deg, num, percent, quantity, settling, yesno
from ..core import Claim, claim
from .design import Chapter5Design, recovery_numbers
from .time import Chapter5Time

__all__ = ["claims", "target_closed_form", "high_frequency_fraction"]

#: eq. (5.8) as printed (ERRATA: printed exactly 10x too small).
PRINTED_B = np.array([4.09e-5, 4.07e0, 3.02e5, 1.47e10])
#: "B of eq. 5.8": every entry within 0.5 % (the print keeps 3 digits).
PRINTED_B_RTOL = 5e-3
#: "near X" is tested as within 30 % of X (README, "reproduce").
NEAR = 0.3
#: Figure 5.2 "equivalent": magnitude and phase differences allowed over the design band.
BODE_MAG_DB, BODE_PHASE_DEG = 1.5, 10.0
#: Remark 5.1's values and how closely eq. 5.11 must give them (exact arithmetic up to rounding).
REMARK_5_1 = {"gamma": 3.2e-6, "epsilon": 0.92}
REMARK_RTOL = 1e-6
#: alpha is an eigenvalue of A - BF: to this relative distance (designs reach ~1e-12).
ALPHA_RTOL = 1e-9
#: "Recovered": within 1 dB of the target's singular values below its crossover.
RECOVERED_DB = 1.0
#: "Improves with rho": at least this much smaller relative error at the largest rho (dB).
IMPROVES_DB = 0.1
#: eq. 5.12 "~ 0": sum_i |v_i* H| at most this fraction of |H|.
EQ_5_12_REL = 1e-2
#: The control effort "does not grow with rho": peak |u| at the largest rho at most 10 % above the smallest's.
EFFORT_GROWTH = 1.1
#: Shares of u's energy: "dominated by high frequencies" above half the Nyquist frequency.
HF_SHARE = 0.5
#: The observer's position estimate "does not converge": |y - x_hat_1| at the end at least half a track.
OBSERVER_GAP_TRACKS = 0.5
#: Unchanged loops: the three designs give peak efforts equal to this relative amount.
SAME_EFFORT_RTOL = 1e-6


def target_closed_form(ts: float, g: float) -> dict[str, float]:
    """Closed-form Chapter 5 target filter (ERRATA): ``p``, ``h`` and the loop crossover.

    ``P = p e1 e1'`` with ``p^2 = q (p + 1)``, ``q = g^2``; ``H = p/(1+p) e1``;
    the target loop is ``h/(z - 1)``, crossing 0 dB at ``(2/ts) asin(h/2)``.

    Parameters
    ----------
    ts
        Sampling time (s).
    g
        Listing C.2's noise gain (0.05).

    Returns
    -------
    dict
        ``p``, ``h``, ``crossover`` (rad/s).

    Raises
    ------
    ValueError
        If ``h/2`` is outside [-1, 1] (not for positive ``g``).

    Examples
    --------
    >>> round(target_closed_form(40e-6, 0.05)["crossover"], 2)
    1219.26
    """
    q = g * g
    p = 0.5 * (q + math.sqrt(q * q + 4 * q))
    h = p / (1 + p)
    return {"p": p, "h": h, "crossover": 2.0 / ts * math.asin(h / 2.0)}


def high_frequency_fraction(u, ts: float) -> float:
    """Share of the energy of ``u`` (mean removed) at or above half the Nyquist frequency.

    Parameters
    ----------
    u
        Samples.
    ts
        Sampling time (s).

    Returns
    -------
    float
        In [0, 1].

    Raises
    ------
    ZeroDivisionError
        Never for a non-constant ``u`` (a constant one has no energy: nan is avoided by the caller).

    Examples
    --------
    >>> round(high_frequency_fraction(np.array([1.0, -1.0] * 50), 1e-3), 6)
    1.0
    """
    u = np.asarray(u, dtype=float)
    U = np.fft.rfft(u - u.mean())
    f = np.fft.rfftfreq(u.size, ts)
    E = np.abs(U) ** 2
    return float(E[f >= f[-1] / 2].sum() / E.sum())


def _within(v: float, x: float) -> bool:
    return (1 - NEAR) * x <= v <= (1 + NEAR) * x


def _design_claims(d: Chapter5Design, bode: dict) -> list[Claim]:
    p, t = d.plant, d.target
    wc_t = float(t.crossover)
    cf = target_closed_form(d.ts, float(np.asarray(t.G).ravel()[0]))
    ratio_B = p.B.ravel() / PRINTED_B
    out = [claim(
        "chapter5.discrete_plant_B", "The ZOH-discretized symbolic drive model has the B of eq. (5.8)",
        thesis="B = [4.09e-5, 4.07, 3.02e5, 1.47e10]'", value={"B": p.B.ravel(), "ratio_to_printed": ratio_B},
        measured="B = [" + ", ".join(num(b, 4) for b in p.B.ravel()) + f"]' ({num(ratio_B.mean(), 5)} x printed)",
        holds=bool(np.all(np.abs(ratio_B - 1) < PRINTED_B_RTOL)), criterion="every entry within 0.5 % of the printed value",
        reason_if_differs=("eq. (5.8) is printed exactly 10x too small (ERRATA): the listing's Bcont = Kt r/(J c) = "
                           "3.91e15 (eq. 5.4) discretized gives 10x the printed entries, and only that B makes the "
                           "model match the Goh model (Figure 5.2)"),
    ), claim(
        "chapter5.figure_5_2_equivalent",
        "The symbolic drive model with Table 5.1's parameters is equivalent to the Goh model (Figure 5.2)",
        thesis="the two models are equivalent for a given frequency spectrum",
        value={k: bode[k] for k in ("max_mag_diff_db_band", "max_phase_diff_deg_band", "max_mag_diff_db_full",
                                    "max_phase_diff_deg_full")},
        measured=(f"over {num(bode['band'][0])}-{num(bode['band'][1])} rad/s: |dmag| <= "
                  f"{num(bode['max_mag_diff_db_band'])} dB, |dphase| <= {deg(bode['max_phase_diff_deg_band'])}; up to "
                  f"1e6 rad/s: {db(bode['max_mag_diff_db_full'])}, {deg(bode['max_phase_diff_deg_full'])}"),
        holds=bode["max_mag_diff_db_band"] <= BODE_MAG_DB and bode["max_phase_diff_deg_band"] <= BODE_PHASE_DEG,
        criterion=(f"magnitude within {num(BODE_MAG_DB)} dB and phase within {num(BODE_PHASE_DEG)} deg over "
                   f"{num(bode['band'][0])}-{num(bode['band'][1])} rad/s (past the crossover and the 9.9e3 rad/s "
                   "resonance)"),
        reason_if_differs="the two models differ inside the design band",
        note=("above 1e4 rad/s they part: the Goh model has a zero at 9.87e4 rad/s that the symbolic model (a = b = 0) "
              "lacks, and the symbolic model has a friction pole at -2 rad/s instead of a free integrator"),
    ), claim(
        "chapter5.target_crossover", "The target filter loop crosses over near 1000 rad/s (Section 5.2, Figure 5.7)",
        thesis="near 1000 rad/s", value={"crossover": wc_t, "closed_form": cf["crossover"]},
        measured=(f"{quantity(wc_t, 'rad/s', 5)} (closed form (2/ts) asin(h/2) = "
                  f"{quantity(cf['crossover'], 'rad/s', 5)})"),
        holds=_within(wc_t, 1000.0), criterion="within 30 % of 1000 rad/s (700 .. 1300 rad/s)",
        reason_if_differs="the target loop crosses over outside 700 .. 1300 rad/s",
    )]
    obs_rad = float(np.max(np.abs(t.poles)))
    out.append(claim(
        "chapter5.observer_stable",
        "The observer dynamics A - HC are stable: condition 1 of Conjecture 4.1 (Section 5.2)",
        thesis="|lambda_i(A - HC)| < 1", value=obs_rad, measured=f"max |lambda(A - HC)| = {num(obs_rad, 6)}",
        holds=obs_rad < 1.0, criterion="spectral radius < 1", reason_if_differs="the target filter's observer is not stable",
    ))
    c = d.parameters
    out.append(claim(
        "chapter5.constraints",
        "With alpha = -0.92, dt = phi = ts = 40 us, eq. (5.11) gives gamma = 3.2e-6 and epsilon = 0.92 (Remark 5.1)",
        thesis="gamma = 3.2e-6, epsilon = 0.92", value=c,
        measured=f"gamma = {num(c.gamma, 6)}, epsilon = {num(c.epsilon, 6)}, K = {num(c.K, 6)}",
        holds=all(abs(getattr(c, k) / v - 1) < REMARK_RTOL for k, v in REMARK_5_1.items()),
        criterion=f"both within {num(REMARK_RTOL)} relative", reason_if_differs="the constraint solution does not match",
    ))
    aerr = [float(a.alpha_error) for a in d.analyses]
    out.append(claim(
        "chapter5.alpha_eigenvalue",
        "Each qLTR hyperplane puts alpha = -0.92 among the closed-loop eigenvalues (Section 2.4, eq. 2.50)",
        thesis="alpha is a real eigenvalue of A - BF", value={"rho": list(d.rhos), "alpha_error": aerr},
        measured=", ".join(num(e, 2) for e in aerr), holds=all(e <= ALPHA_RTOL * abs(d.alpha) for e in aerr),
        criterion=f"|alpha - nearest eigenvalue| <= {num(ALPHA_RTOL)} |alpha| for every rho",
        reason_if_differs="alpha is not an eigenvalue of the designed loop",
    ))
    return out


def _recovery_claims(d: Chapter5Design, per: list[dict]) -> list[Claim]:
    out = []
    for rho, q in zip(d.rhos, per):
        out.append(claim(
            f"chapter5.recovery.rho_{rho:.0e}",
            f"rho = {num(rho)}: the compensator loop G K recovers the target loop (Figure 5.8)",
            thesis="target filter loop recovered", value=q,
            measured=(f"sigma within {db(q['sigma_gap_db_below_crossover'])} of the target below its crossover "
                      f"(relative error {db(q['max_relative_error_db_below_crossover'])}); within "
                      f"{db(q['sigma_gap_db_below_nyquist'])} up to Nyquist"),
            holds=q["sigma_gap_db_below_crossover"] <= RECOVERED_DB,
            criterion=f"singular values within {num(RECOVERED_DB)} dB of the target's for omega <= target crossover",
            reason_if_differs="the loop stays more than 1 dB from the target below crossover",
        ))
    gaps = [q["max_relative_error_db_below_crossover"] for q in per]
    F0, F1 = d.analyses[0].F, d.analyses[-1].F
    dF = float(np.linalg.norm(F1 - F0) / np.linalg.norm(F0))
    exact = d.residue_checks[-1].exact_recovery
    out.append(claim(
        "chapter5.recovery_improves_with_rho",
        "Conjecture 4.1: as rho grows (1e14 -> 1e16 -> 1e17) the compensator loop approaches the target loop",
        thesis="recovery improves as rho -> infinity",
        value={"max_relative_error_db_below_crossover": gaps, "F_relative_change": dF},
        measured=("relative error " + ", ".join(f"{g:.4f} dB" for g in gaps) + "; |F(1e17) - F(1e14)|/|F| = "
                  + num(dF, 2)),
        holds=gaps[0] - gaps[-1] > IMPROVES_DB,
        criterion=f"max relative error below crossover at rho = 1e17 at least {num(IMPROVES_DB)} dB smaller than at 1e14",
        reason_if_differs=(
            f"the qLTR design has already converged at rho = 1e14: F changes by {num(dF, 2)} relative up to 1e17 and "
            f"the loops coincide; the limit is not the target loop (the recovery error stays at {db(gaps[-1])} "
            f"relative below crossover; Theorem 4.1's exact-recovery condition holds: {yesno(exact)}), so raising "
            "rho beyond 1e14 buys nothing on this plant"),
    ))
    wcs = [float(a.crossover) for a in d.analyses]
    out.append(claim(
        "chapter5.loop_crossover", "The recovered compensator loop also crosses over near 1000 rad/s (Section 5.3)",
        thesis="near 1000 rad/s", value={"rho": list(d.rhos), "crossover": wcs},
        measured=", ".join(quantity(w, "rad/s", 5) for w in wcs), holds=all(_within(w, 1000.0) for w in wcs),
        criterion="within 30 % of 1000 rad/s for every rho",
        reason_if_differs="a compensator loop crosses over outside 700 .. 1300 rad/s",
    ))
    rc = d.residue_checks[0]
    abs_sum = float(np.sum(np.abs(rc.vH_unit)) / np.linalg.norm(d.target.H))
    out.append(claim(
        "chapter5.eq_5_12",
        "Eq. (5.12): with MATLAB's unit-norm left eigenvectors of A_eq, sum_i v_i^* H ~ 0 (rho = 1e14)",
        thesis="sum_i v_i^* H ~ 0",
        value={"sum_rel": rc.sum_unit_rel, "abs_sum_rel": abs_sum, "max_rel": rc.max_unit_rel, "vH_unit": rc.vH_unit,
               "Cu_rel": rc.Cu_rel, "vH_rel": rc.vH_rel, "exact_recovery": rc.exact_recovery},
        measured=(f"sum_i |v_i^* H| / |H| = {num(abs_sum, 4)} (with our eigenvector signs |sum| / |H| = "
                  f"{num(rc.sum_unit_rel, 4)}); max_i |v_i^* H| / |H| = {num(rc.max_unit_rel, 4)}; scale-free "
                  "|C u_i| = " + ", ".join(num(x, 2) for x in np.asarray(rc.Cu_rel))),
        holds=abs_sum <= EQ_5_12_REL,
        criterion=(f"sum_i |v_i^* H| <= {num(EQ_5_12_REL)} |H|: the sign of each unit-norm eigenvector is arbitrary "
                   "(MATLAB's and LAPACK's choice), so the sum is small for every sign choice only if each term is"),
        reason_if_differs=(
            f"each unit-norm left eigenvector has |v_i^* H| = {num(rc.max_unit_rel, 4)} |H| (H = h e1 and each v_i is "
            "dominated by its first entry), so the sum is 0, 2 or 4 |H| depending on the arbitrary signs, never small "
            "by design; what is small is the other factor of each residue, C u_i (the loop is near, not at, "
            "Theorem 4.1's exact recovery)"),
    ))
    return out


def _time_claims(times: tuple[Chapter5Time, ...]) -> list[Claim]:
    main = times[0]
    one, tpi, ts = main.one_track, main.tpi, main.ts
    horizon = float(one.t[-1])
    st = one.settling_time()
    out = [claim(
        "chapter5.one_track_settling",
        f"rho = {num(main.rho)}: a one-track step (1/17500 in) settles in about 4.5 ms (Section 5.3, Figure 5.9)",
        thesis="about 4.5 ms", value=1e3 * st, measured=f"{settling(st, horizon)} (2 % band)",
        holds=math.isfinite(st) and _within(1e3 * st, 4.5),
        criterion="2 % settling time within 30 % of 4.5 ms (3.15 .. 5.85 ms), loop of Figures 5.5/5.6",
        reason_if_differs="the computed one-track step settles outside 3.15 .. 5.85 ms",
    )]
    pk = {f"{t.rho:g}": t.one_track.peak_u() for t in times}
    pv = list(pk.values())
    same = abs(pv[-1] / pv[0] - 1) < SAME_EFFORT_RTOL
    out.append(claim(
        "chapter5.control_effort",
        "The control effort stays small although rho is large, unlike traditional LTR where effort grows with "
        "recovery (Section 5.3)",
        thesis="control effort relatively small; does not grow with rho", value={"peak_u_A": pk},
        measured="peak |u| = " + ", ".join(f"{quantity(v, 'A')} (rho = {num(t.rho)})" for v, t in zip(pv, times)),
        holds=pv[-1] <= EFFORT_GROWTH * pv[0],
        criterion="one-track peak |u| at rho = 1e17 no more than 10 % above that at rho = 1e14",
        reason_if_differs="the control effort grows with rho",
        note=("holds trivially here: the qLTR design has converged by rho = 1e14 (see "
              "chapter5.recovery_improves_with_rho), so the three loops are the same" if same else ""),
    ))
    hf = high_frequency_fraction(one.u, ts)
    out.append(claim(
        "chapter5.control_high_frequency", "A high-frequency component is evident in the control effort (Figure 5.9)",
        thesis="high-frequency component in u", value=hf,
        measured=f"{percent(100 * hf)} of the energy of u at >= {quantity(0.25 / ts, 'Hz')} (half Nyquist)",
        holds=hf > HF_SHARE, criterion="more than half of the energy of u (mean removed) above half the Nyquist frequency",
        reason_if_differs="the control effort is not dominated by high frequencies",
        note="it is the alpha = -0.92 mode: a real eigenvalue near -1 alternates sign every sample",
    ))
    yend = float(one.y[-1] * tpi)
    xend = float(one.x_hat[one.t.size - 1, 0] * tpi)
    out.append(claim(
        "chapter5.observer_position",
        "The observer's estimate of position does not converge to the actual position (Section 5.3)",
        thesis="x_hat_1 does not converge to y", value={"y_tracks": yend, "x_hat_1_tracks": xend},
        measured=f"at {quantity(horizon, 's')}: y = {num(yend, 7)} tracks, x_hat_1 = {num(xend)} tracks",
        holds=abs(yend - xend) >= OBSERVER_GAP_TRACKS, criterion="|y - x_hat_1| at the end >= half a track (the step size)",
        reason_if_differs="the estimate converges to the position",
        note=("in the unity-feedback loop of Figures 5.5/5.6 the observer is driven by y - r, so x_hat estimates the "
              "error state: x_hat_1 -> 0 while y -> r"),
    ))
    for key, sim, fig, text in (("ic_25", main.ic_25, "5.10", "initial condition [25/TPI 0 0 0]"),
                                ("seek_25", main.seek_25, "5.11", "25-track set-point change")):
        ex = sim.excursions()
        peak = float(np.max(np.abs(sim.s_hat)) / sim.phi)
        back = bool(ex) and ex[-1][1] is not None and bool(sim.inside[-1])
        held = sim.reaching_condition_held()
        out.append(claim(
            f"chapter5.{key}_leaves_and_returns",
            f"{text.capitalize()}: the trajectory leaves the boundary layer and returns inside it (Section 5.4, "
            f"Figure {fig})",
            thesis="leaves |S| <= phi and re-enters",
            value={"max_abs_s_hat_over_phi": peak, "excursions": ex, "reaching_condition_held": held},
            measured=(f"max |S_hat|/phi = {num(peak)}; outside at samples "
                      + ", ".join(f"{a}..{'end' if b is None else b - 1}" for a, b in ex)
                      + f" (ts = {quantity(ts, 's')}); inside from then on: {yesno(back)}; |S(k+1)| < |S(k)| outside: "
                      + yesno(held)),
            holds=peak > 1.0 and back, criterion="max |S_hat| > phi, and |S_hat| <= phi again before the end and at the end",
            reason_if_differs="the trajectory does not leave the layer, or does not come back",
        ))
    return out


def claims(d: Chapter5Design, times: tuple[Chapter5Time, ...], bode: dict) -> tuple[Claim, ...]:
    """Chapter 5's claims (design, recovery, time domain), with verdicts.

    Parameters
    ----------
    d
        The design (:func:`~dvsc.examples.chapter_5.design.run_chapter_5_design`).
    times
        Time-domain runs, one per design weight (the first is the thesis's rho = 1e14).
    bode
        :func:`~dvsc.examples.chapter_5.design.bode_comparison`.

    Returns
    -------
    tuple of Claim

    Raises
    ------
    IndexError
        If ``times`` is empty.

    Examples
    --------
    >>> from dvsc.examples.chapter_5 import bode_comparison, run_chapter_5_design, run_chapter_5_time
    >>> d = run_chapter_5_design(rhos=(1e14,), omega=np.logspace(1, 5, 60))
    >>> cs = claims(d, (run_chapter_5_time(d, n_steps=150, method="reference"),), bode_comparison())
    >>> {c.id: c.verdict for c in cs}["chapter5.target_crossover"]
    'agrees'
    """
    return tuple(_design_claims(d, bode) + _recovery_claims(d, recovery_numbers(d)) + _time_claims(times))
