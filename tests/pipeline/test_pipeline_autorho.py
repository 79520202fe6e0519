"""``search_rho`` / ``auto_rho``: the search rules on closed-form criteria, and the resonant example.

Synthetic criteria are closed forms of rho, so the expected choice is known
exactly: a rho passes when ``criterion(rho) <= tolerance``; the smallest
passing rho is found to ``1/2**refine`` decade (bisection in log10 rho).
"""

from __future__ import annotations

import math

import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from dvsc import pipeline as P
from dvsc.errors import InputError, RiccatiError


def _line(slope: float, offset: float = 0.0):
    return lambda rho: offset - slope * math.log10(rho)


@settings(max_examples=50, deadline=None)
@given(st.floats(0.5, 19.5), st.integers(1, 8))
def test_smallest_passing_rho_to_the_bisection_resolution(threshold, refine):
    # criterion -log10(rho): passes from rho = 10**threshold on
    r = P.search_rho(_line(1.0), tolerance_db=-threshold, rho_min=1, rho_max=1e20, refine=refine)
    assert r.reached
    k = math.log10(r.rho)
    assert threshold - 1e-9 <= k <= threshold + 2.0**-refine + 1e-9
    assert r.error_db <= -threshold
    # every decade up to the first passing one, then the bisection steps
    assert r.evaluations == math.ceil(threshold) + 1 + refine


def test_first_decade_passing_needs_no_bisection():
    r = P.search_rho(lambda rho: -30.0, tolerance_db=-20, rho_min=10, rho_max=1e5)
    assert r.reached and r.rho == 10 and r.evaluations == 1


def test_failures_are_recorded_and_skipped():
    def ev(rho):
        if rho < 1e3:
            raise RiccatiError("no stabilizing solution")
        return -math.log10(rho) * 5

    r = P.search_rho(ev, tolerance_db=-20, rho_min=1, rho_max=1e8, refine=2)
    assert r.reached and 1e4 <= r.rho <= 10**4.25
    failed = [p for p in r.scan if p.failure]
    assert [p.rho for p in failed] == [1.0, 10.0, 100.0] and "RiccatiError" in failed[0].failure
    rho, err, why = r.scan[0]  # a RhoPoint iterates as the triple of earlier versions
    assert (rho, err) == (1.0, None) and why.startswith("RiccatiError")


def test_not_reached_names_the_cause_and_keeps_the_best():
    r = P.search_rho(lambda rho: -6.0 - 1e-3 * math.log10(rho), tolerance_db=-20, rho_min=1, rho_max=1e20)
    assert not r.reached and r.rho == 1e20  # "smallest" rule: the best point, however flat the curve
    assert "levels off" in r.cause and "-20 dB" in r.message


def test_plateau_rule_takes_the_smallest_rho_on_a_flat_curve():
    # issue 11.4: flat from 1e5 on (-6.27 .. -6.29 dB), steep below: the best point is 1e20 for 0.02 dB
    def ev(rho):
        k = math.log10(rho)
        return -6.27 - 0.02 * (k - 5) / 15 if k >= 5 else -6.27 + 3.0 * (5 - k)

    r = P.search_rho(ev, tolerance_db=-20, rho_min=1, rho_max=1e20, rule="plateau", refine=6)
    assert not r.reached and r.plateau is not None
    assert r.plateau.rho_end == 1e20 and r.plateau.spread_db == pytest.approx(0.02)
    # the smallest rho within plateau_db (0.1 dB) of the best level -6.29: -6.27 + 3 (5 - k) <= -6.19
    k_edge = 5 - 0.08 / 3
    assert k_edge <= math.log10(r.rho) <= k_edge + 2**-6 + 1e-9
    assert "flat within 0.1 dB" in r.message


def test_plateau_needs_decades():
    # improving by 1 dB per decade: no plateau, the plateau rule falls back to the best point
    r = P.search_rho(_line(1.0), tolerance_db=-100, rho_min=1, rho_max=1e10, rule="plateau")
    assert r.plateau is None and r.rho == 1e10


def test_constraint_rejects_large_rho_and_says_why():
    # issue 11.4: the largest-rho designs are unstable on a family member
    def member(rho, design):
        return None if rho <= 1e5 else f"member 'hot': unstable at rho = {rho:g}"

    r = P.search_rho(_line(2.0), tolerance_db=-30, rho_min=1, rho_max=1e20, constraints=[member])
    assert not r.reached and r.rho == 1e5  # the best admissible
    assert "member 'hot'" in r.cause
    assert all(p.rejected for p in r.scan if p.rho > 1e5)


def test_no_admissible_design():
    def ev(rho):
        raise RiccatiError("never")

    r = P.search_rho(ev, rho_min=1, rho_max=100)
    assert not r.reached and r.rho is None and r.error_db is None and "never" in r.message
    r.to_dict()


@pytest.mark.parametrize("kw, match", [
    ({"rho_min": 0}, "rho_min"), ({"rho_max": -1}, "rho_max"), ({"rho_min": 1e5, "rho_max": 1e3}, "rho_min"),
    ({"rho_min": 2, "rho_max": 5}, "no power of ten"), ({"refine": -1}, "refine"), ({"refine": 2.5}, "refine"),
    ({"rule": "biggest"}, "rule"), ({"tolerance_db": "low"}, "tolerance_db"),
])
def test_bad_settings_name_the_argument(kw, match):
    with pytest.raises(InputError, match=match):
        P.search_rho(_line(1.0), **kw)


def test_resonant_example_auto_rho(resonant):
    # examples/resonant_actuator.toml (issue 7 note): rho = 2.054e4 reaching -18.00 dB
    r = P.auto_rho(resonant["plant"], resonant["target"], resonant["alpha"], tolerance_db=-18, rho_min=1,
                   rho_max=1e20, refine=6, diagnostics=resonant["diagnostics"])
    assert r.reached and r.rho == pytest.approx(2.0535e4, rel=1e-4) and r.error_db == pytest.approx(-18.0009, abs=1e-3)
    assert r.evaluations == 12  # 5 decades + 6 bisection steps + the passing decade


def test_resonant_default_tolerance_is_not_reachable(resonant):
    # -20 dB is not reachable: the curve levels off at -18.65 dB; the sampling zero at -3.03 is named
    r = P.auto_rho(resonant["plant"], resonant["target"], resonant["alpha"], diagnostics=resonant["diagnostics"])
    assert not r.reached and r.error_db == pytest.approx(-18.655, abs=2e-3)
    assert "z = -3.03" in r.cause and "levels off" in r.cause and "sampling zero" in r.cause
    p = P.auto_rho(resonant["plant"], resonant["target"], resonant["alpha"], diagnostics=resonant["diagnostics"],
                   rule="plateau")
    assert p.rho < 1e7 and p.plateau is not None and p.error_db <= p.plateau.level_db + 0.1
