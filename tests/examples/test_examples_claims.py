"""Every claim of ``dvsc reproduce all`` pinned by id: its verdict and its key numbers (issue 14.4).

A changed verdict, a claim added or removed, or a key number moved by more
than its tolerance fails here. The numbers are pinned at tolerances stated
per group; where the thesis or a closed form gives the number independently
of dvsc, the test computes it itself.

Tolerances (why these sizes):

* ``EXACT``: counts, sample indices, booleans.
* ``GRID``: times on a sample grid (settling times): half a grid step, so a
  one-sample shift fails.
* ``REL``: deterministic floating-point results, 1e-6 relative. Rounding
  differences between machines and BLAS builds are <= 1e-10 on these
  quantities (Riccati residuals 1e-16; kernel vs numpy reference 1e-15;
  Brent-refined crossovers to 1e-10), while any change of model, grid,
  seed or algorithm moves them by 1e-4 or more.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from examples_helpers import claims_by_id

#: Every claim and its verdict (43 claims: 34 agree, 9 differ). The reasons for "differs" are in the reports.
VERDICTS = {
    "section-2.1": {
        "section2_1.finite_time_reaching": "agrees",
        "section2_1.reaching_condition": "agrees",
        "section2_1.ideal_sliding": "agrees",
        "section2_1.chattering": "agrees",
        "section2_1.boundary_layer": "agrees",
    },
    "example-2.1": {
        "example2_1.discrete_plant": "agrees",
        "example2_1.sliding_poles": "agrees",
        "example2_1.bias_vibration.bias": "agrees",
        "example2_1.bias_vibration.disturbance_state": "agrees",
        "example2_1.bias_vibration.none": "differs",        # 3.35 % vs "nearly 5 %": amplitude unstated
        "example2_1.model_based.disturbance_state": "agrees",
        "example2_1.model_based.bias": "differs",           # 1.98 % vs 3 %: windage intensity unstated
        "example2_1.model_based.none": "differs",           # 2.07 % vs 1.5 %
        "example2_1.model_based.bias_worse_than_none": "differs",
        "example2_1.error_ratio": "agrees",
    },
    "example-3.1": {
        "example3_1.target_crossover": "agrees",
        "example3_1.recovery.athans_continuous": "agrees",
        "example3_1.recovery.odell_continuous": "agrees",
        "example3_1.recovery.athans_discrete": "agrees",
        "example3_1.recovery.odell_discrete": "agrees",
        "example3_1.riccati_rho_1e-15": "agrees",
        "example3_1.settling.continuous": "differs",         # 2 % settling 1.31 .. 4.63 s, not ~0.5 s
        "example3_1.steady_state_error.continuous": "agrees",
        "example3_1.settling.discrete": "differs",
        "example3_1.steady_state_error.discrete": "agrees",
    },
    "chapter-5": {
        "chapter5.discrete_plant_B": "differs",              # eq. 5.8 printed 10x too small (ERRATA)
        "chapter5.figure_5_2_equivalent": "agrees",
        "chapter5.target_crossover": "agrees",
        "chapter5.observer_stable": "agrees",
        "chapter5.constraints": "agrees",
        "chapter5.alpha_eigenvalue": "agrees",
        "chapter5.recovery.rho_1e+14": "agrees",
        "chapter5.recovery.rho_1e+16": "agrees",
        "chapter5.recovery.rho_1e+17": "agrees",
        "chapter5.recovery_improves_with_rho": "differs",    # converged at rho = 1e14
        "chapter5.loop_crossover": "agrees",
        "chapter5.eq_5_12": "differs",                       # each |v_i* H| = |H|
        "chapter5.one_track_settling": "agrees",
        "chapter5.control_effort": "agrees",
        "chapter5.control_high_frequency": "agrees",
        "chapter5.observer_position": "agrees",
        "chapter5.ic_25_leaves_and_returns": "agrees",
        "chapter5.seek_25_leaves_and_returns": "agrees",
    },
}

REL = 1e-6
EXACT = "exact"
#: Grid steps of the sampled times: Example 3.1 continuous step 10 s / 1500, discrete ts = 1e-4 s.
GRID_31_C, GRID_31_D = 10.0 / 1500, 1e-4

#: (example, claim id, path inside the claim's value, pinned number, tolerance): the measured numbers.
PINNED = [
    ("section-2.1", "section2_1.finite_time_reaching", "sampled", 0.7321, ("abs", 0.5e-4)),  # sample grid 1e-4 s
    ("section-2.1", "section2_1.ideal_sliding", "max_abs_S_after_reach", 1.7015999970215745e-4, REL),
    ("section-2.1", "section2_1.ideal_sliding", "max_sliding_error", 2.6856409542808102e-05, REL),
    ("section-2.1", "section2_1.ideal_sliding", "final_norm", 0.005353734903308296, REL),
    ("section-2.1", "section2_1.chattering", "sign_changes_after_reach", 47, EXACT),
    ("section-2.1", "section2_1.chattering", "max_abs_S_after_reach", 0.12, REL),
    ("section-2.1", "section2_1.boundary_layer", "sign_changes_after_reach", 0, EXACT),
    ("section-2.1", "section2_1.boundary_layer", "max_abs_S_after_reach", 0.17737553816894547, REL),
    ("section-2.1", "section2_1.boundary_layer", "final_norm", 0.006285239185984134, REL),
    ("example-2.1", "example2_1.discrete_plant", "max_rel_diff_from_printed", 0.000716841781570758, REL),
    ("example-2.1", "example2_1.bias_vibration.bias", "steady", 0.7566547342182153, REL),
    ("example-2.1", "example2_1.bias_vibration.bias", "whole_run", 1.4691704700213586, REL),
    ("example-2.1", "example2_1.bias_vibration.disturbance_state", "steady", 2.486209266862396, REL),
    ("example-2.1", "example2_1.bias_vibration.none", "steady", 3.3495384030829656, REL),
    ("example-2.1", "example2_1.model_based.disturbance_state", "steady", 0.5169410077985328, REL),
    ("example-2.1", "example2_1.model_based.bias", "steady", 1.9827573608563882, REL),
    ("example-2.1", "example2_1.model_based.none", "steady", 2.0713946241373247, REL),
    ("example-2.1", "example2_1.error_ratio", "ratio", 0.5977035530427731, REL),
    ("example-2.1", "example2_1.error_ratio", "error_1_rms", 0.037016798335492755, REL),
    ("example-3.1", "example3_1.target_crossover", "athans/continuous", 11.888100863572994, REL),
    ("example-3.1", "example3_1.target_crossover", "odell/continuous", 12.645829476189316, REL),
    ("example-3.1", "example3_1.target_crossover", "athans/discrete", 11.881790459393931, REL),
    ("example-3.1", "example3_1.target_crossover", "odell/discrete", 12.63930645375545, REL),
    ("example-3.1", "example3_1.recovery.athans_continuous", "max_relative_error_db_below_crossover",
     [2.2359131321147006, -0.9989437617967494, -9.324585403860354, -21.109044889940513], REL),
    ("example-3.1", "example3_1.recovery.odell_continuous", "max_relative_error_db_below_crossover",
     [1.3667678714455702, -0.8497943097245081, -8.878597763741755, -20.488461994663222], REL),
    ("example-3.1", "example3_1.recovery.athans_discrete", "max_relative_error_db_below_crossover",
     [2.2385131241546627, -0.9990346948573109, -9.31908613751448, -21.05366258871125], REL),
    ("example-3.1", "example3_1.recovery.odell_discrete", "max_relative_error_db_below_crossover",
     [1.3682498127146316, -0.8489616438955637, -8.87284830510176, -20.432844588880982], REL),
    ("example-3.1", "example3_1.recovery.athans_continuous", "sigma_gap_db_below_crossover",
     [61.52319558884317, 19.316348297683227, 2.658225030483859, 0.5792687905319873], REL),
    ("example-3.1", "example3_1.settling.continuous", "settling_time_2pct.athans", [1.3133333333333335, 1.8],
     ("abs", GRID_31_C / 2)),
    ("example-3.1", "example3_1.settling.continuous", "settling_time_2pct.odell", [3.84, 4.633333333333334],
     ("abs", GRID_31_C / 2)),
    ("example-3.1", "example3_1.settling.discrete", "settling_time_2pct.athans", [1.3081, 1.7989],
     ("abs", GRID_31_D / 2)),
    ("example-3.1", "example3_1.settling.discrete", "settling_time_2pct.odell", [3.8421, 4.6318],
     ("abs", GRID_31_D / 2)),
    ("example-3.1", "example3_1.settling.continuous", "settling_time_5pct.odell", [0.38, 0.7266666666666667],
     ("abs", GRID_31_C / 2)),
    ("chapter-5", "chapter5.discrete_plant_B", "ratio_to_printed",
     [10.00419816606806, 9.9955862185143, 9.997704801605547, 10.028454058662788], REL),
    ("chapter-5", "chapter5.figure_5_2_equivalent", "max_mag_diff_db_band", 0.919080091048964, REL),
    ("chapter-5", "chapter5.figure_5_2_equivalent", "max_phase_diff_deg_band", 5.745124033904892, REL),
    ("chapter-5", "chapter5.observer_stable", "", 0.9999200005873399, REL),
    ("chapter-5", "chapter5.recovery.rho_1e+14", "max_relative_error_db_below_crossover", -18.874018013788064, REL),
    ("chapter-5", "chapter5.recovery.rho_1e+14", "sigma_gap_db_below_crossover", 0.742324103822078, REL),
    ("chapter-5", "chapter5.recovery.rho_1e+14", "sigma_gap_db_below_nyquist", 9.037552249094574, REL),
    ("chapter-5", "chapter5.recovery.rho_1e+17", "max_relative_error_db_below_crossover", -18.874017991045847, REL),
    ("chapter-5", "chapter5.loop_crossover", "crossover", [1119.554950601207, 1119.5549503425386, 1119.554950340153],
     REL),
    ("chapter-5", "chapter5.eq_5_12", "abs_sum_rel", 4.0, REL),
    ("chapter-5", "chapter5.eq_5_12", "Cu_rel",
     [0.005773075125805766, 0.04668391085818928, 0.004385967035277808, 0.005642538171764167], REL),
    ("chapter-5", "chapter5.one_track_settling", "", 3.24, ("abs", 0.02)),  # ms, on the 40 us grid: half a sample
    ("chapter-5", "chapter5.control_effort", "peak_u_A.1e+14", 0.002798607739397774, REL),
    ("chapter-5", "chapter5.control_high_frequency", "", 0.9990488601038319, REL),
    ("chapter-5", "chapter5.observer_position", "y_tracks", 1.0, ("abs", 1e-9)),
    ("chapter-5", "chapter5.ic_25_leaves_and_returns", "excursions", [[1, 4]], EXACT),
    ("chapter-5", "chapter5.ic_25_leaves_and_returns", "max_abs_s_hat_over_phi", 1.7416293747332985, REL),
    ("chapter-5", "chapter5.seek_25_leaves_and_returns", "excursions", [[1, 4]], EXACT),
]


def _at(value, path: str):
    for part in filter(None, path.split(".")):
        value = value[part]
    return value


def _check(got, want, tol) -> None:
    if tol == EXACT:
        assert got == want
    elif isinstance(tol, tuple):  # ("abs", size)
        assert np.asarray(got, dtype=float) == pytest.approx(np.asarray(want, dtype=float), abs=tol[1], rel=0)
    else:
        assert np.asarray(got, dtype=float) == pytest.approx(np.asarray(want, dtype=float), rel=tol, abs=0)


def test_every_claim_verdict_is_pinned(docs):
    got = {k: {c["id"]: c["verdict"] for c in d["claims"]} for k, d in docs.items()}
    assert got == VERDICTS
    for d in docs.values():
        for c in d["claims"]:
            assert c["criterion"] and c["measured"] and c["thesis"]
            assert c["verdict"] == "agrees" or c["reason"], c["id"]  # a difference is always explained


@pytest.mark.parametrize("key,cid,path,want,tol", PINNED, ids=[f"{p[1]}:{p[2]}" for p in PINNED])
def test_pinned_numbers(docs, key, cid, path, want, tol):
    _check(_at(claims_by_id(docs[key])[cid]["value"], path), want, tol)


# ------------------------------------------------------------------ independent references
def test_section_2_1_reaching_time_closed_form(docs):
    """Eq. 2.10 from x0 = (1, 0), m = 1, u = -1: S(t) = 1 - t - t^2/2 = 0 -> t_r = sqrt(3) - 1."""
    v = claims_by_id(docs["section-2.1"])["section2_1.finite_time_reaching"]["value"]
    assert v["closed_form"] == pytest.approx(math.sqrt(3.0) - 1.0, rel=1e-14)
    assert 0 <= v["sampled"] - (math.sqrt(3.0) - 1.0) < 1e-4  # the first sample (h_ideal = 1e-4 s) past t_r


def test_chapter_5_target_crossover_closed_form(docs):
    """Section 5.2 (ERRATA closed form): P = p e1 e1', p^2 = q (p + 1), q = 0.05^2; h = p / (1 + p);
    the loop h / (z - 1) crosses 0 dB where |e^(jwT) - 1| = 2 sin(wT/2) = h: w = (2/T) asin(h/2).
    Brent-refined to ~1e-12 (the recorded crossover is refined, not a grid point)."""
    q = 0.05**2
    p = (q + math.sqrt(q * q + 4 * q)) / 2
    h = p / (1 + p)
    wc = 2 / 40e-6 * math.asin(h / 2)
    v = claims_by_id(docs["chapter-5"])["chapter5.target_crossover"]["value"]
    assert v["crossover"] == pytest.approx(wc, rel=1e-10)
    assert wc == pytest.approx(1219.2613971903772, rel=1e-14)
    H = docs["chapter-5"]["results"]["target"]["H"]
    assert [row[0] for row in H] == pytest.approx([h, 0.0, 0.0, 0.0], rel=1e-12, abs=1e-15)


def test_chapter_5_constraints_are_remark_5_1(docs):
    """Remark 5.1 / eq. 5.11 with alpha = -0.92, dt = phi = 40 us: gamma = 3.2e-6, epsilon = 0.92,
    K = phi (1 - alpha) = 7.68e-5 (thesis values, exact up to rounding)."""
    c = docs["chapter-5"]["results"]["constraints"]
    assert c["gamma"] == pytest.approx(3.2e-6, rel=1e-12)
    assert c["epsilon"] == pytest.approx(0.92, rel=1e-12)
    assert c["K"] == pytest.approx(40e-6 * 1.92, rel=1e-12)


def test_chapter_5_B_is_ten_times_eq_5_8(docs):
    """ERRATA: eq. 5.8 is printed 10x too small; each entry is 10x the printed 3-digit value within its rounding."""
    ratio = claims_by_id(docs["chapter-5"])["chapter5.discrete_plant_B"]["value"]["ratio_to_printed"]
    assert np.asarray(ratio) == pytest.approx(10.0, rel=3.5e-3)  # 1.47e10 printed for 1.474e10: 0.29 %


def test_example_2_1_B_is_eq_2_57(docs):
    """eq. 2.57 printed with 4 digits (truncated): within 0.1 %."""
    B = np.asarray(docs["example-2.1"]["results"]["B"]).ravel()
    assert B == pytest.approx([3.774e-5, 7.731e-10, 1.042e-14, 1.047e-19], rel=1e-3)
