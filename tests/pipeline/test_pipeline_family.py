"""Family evaluation and the family constraint of auto-rho (issue 11.4 API)."""

from __future__ import annotations

import numpy as np
import pytest

from dvsc import pipeline as P
from dvsc.errors import InputError


@pytest.fixture(scope="module")
def ch5_family(ch5):
    J = 5e-5  # Table 5.1
    members = [P.FamilyMember(f"J x{k:g}", P.model_plant("disk-drive", {"J": J * k}, ts=40e-6), {"plant.parameters.J": k})
               for k in (0.8, 1.0, 1.25)]
    observer = P.design_observer(ch5["plant"], ch5["target"])
    return members, observer


def test_nominal_member_reproduces_the_nominal_loop(ch5, ch5_family):
    members, observer = ch5_family
    a = ch5["analyses"][0]
    c = P.member_loop(members[1].plant, a.F, observer, omega=ch5["omega"])
    # the same loop as analyse_hyperplane's: same margins to the refinement precision
    assert c.stable and c.gain_margin_db == pytest.approx(a.gain_margin_db, abs=1e-6)
    assert c.phase_margin_deg == pytest.approx(a.phase_margin_deg, abs=1e-6)


def test_family_summary(ch5, ch5_family):
    members, observer = ch5_family
    a = ch5["analyses"][0]
    r = P.evaluate_family(ch5["plant"], members, a.F, a.G, ch5["params"], observer, omega=ch5["omega"])
    assert r.all_stable and [m.name for m in r.members] == ["J x0.8", "J x1", "J x1.25"]
    gm = [m.gain_margin_db for m in r.members]
    assert r.worst["gain_margin_db"]["value"] == min(gm, key=abs)
    assert r.mean["phase_margin_deg"] == pytest.approx(np.mean([m.phase_margin_deg for m in r.members]))
    assert r.worst_member == max(r.members, key=lambda m: m.peak_sensitivity).name
    assert "3/3 members stable" in r.summary()
    r.to_dict()


def test_unstable_member_is_the_worst(ch5, ch5_family):
    members, observer = ch5_family
    a = ch5["analyses"][0]
    bad = P.FamilyMember("gain x40", P.model_plant("disk-drive", {"Kt": 1000 * 40}, ts=40e-6))
    r = P.evaluate_family(ch5["plant"], [*members, bad], a.F, a.G, ch5["params"], observer)
    assert not r.all_stable and r.worst_member == "gain x40" and "unstable" in r.worst_reason


def test_family_constraint_names_the_limiting_member(ch5, ch5_family):
    members, observer = ch5_family
    d = ch5["designs"][0]
    ok = P.FamilyConstraint(members, observer, P.MarginFloors(gain_margin_db=6, phase_margin_deg=30))
    assert ok(1e14, d) is None
    strict = P.FamilyConstraint(members, observer, P.MarginFloors(phase_margin_deg=84.32))
    why = strict(1e14, d)
    assert why.startswith("member 'J x") and "phase margin" in why


def test_member_of_another_order_is_refused(ch5, ch5_family):
    _, observer = ch5_family
    other = P.plant_from_modes([(1.0, 0.0, 0.0)], ts=40e-6)
    with pytest.raises(InputError, match="states"):
        P.member_loop(other, [1.0, 1.0], observer)
    with pytest.raises(InputError, match="unique"):
        P.evaluate_family(ch5["plant"], [P.FamilyMember("a", ch5["plant"])] * 2, ch5["designs"][0].F,
                          ch5["designs"][0].G, ch5["params"], observer)
