"""Families as named factors, listed members, or their product (issue 10.5), with member names."""

from __future__ import annotations

import numpy as np
import pytest

from dvsc.errors import DesignFileError
from dvsc.project.build import family_members
from dvsc.project.schema import parse_design

DOC = {
    "plant": {"kind": "modes", "ts": 25e-6, "input_delay": 0.4,
              "modes": [{"gain": 1e9, "frequency_hz": 0.0}, {"gain": 2e8, "frequency_hz": 3100.0, "damping": 0.02},
                        {"gain": -1e8, "frequency_hz": 5200.0, "damping": 0.01}]},
    "target": {"method": "kalman", "G": "input", "Q": 1.0},
    "dvsc": {"alpha": -0.5, "dt": 25e-6, "phi": 0.01},
    "hyperplane": {"method": "qltr", "rho": [1e6]},
}


def _spec(family: dict):
    return parse_design(dict(DOC, family=family), "fam.toml")


def test_factor_grid_names_and_plants():
    spec = _spec({"factors": {"loop_gain": [0.8, 1.2], "frequency": [0.9, 1.1], "delay": [0.5, 1.5]}})
    names = [m.name for m in spec.family.members]
    assert len(names) == 8 and names[0] == "loop_gain=0.8, frequency=0.9, delay=0.5"
    mem = family_members(spec)
    nominal = family_members(_spec({"members": [{"name": "n", "plant.input_delay": 1.0}]}))[0].plant
    m0 = mem[0].plant
    # loop gain: the output (discrete and continuous) scaled; frequency: every flexible mode; delay: the fraction
    np.testing.assert_allclose(m0.continuous.C, 0.8 * nominal.continuous.C)
    assert m0.input_delay == pytest.approx(0.2)
    w = np.sort(np.abs(np.linalg.eigvals(m0.continuous.A)))
    w0 = np.sort(np.abs(np.linalg.eigvals(nominal.continuous.A)))
    np.testing.assert_allclose(w[w > 1], 0.9 * w0[w0 > 1], rtol=1e-12)


def test_one_mode_factors():
    spec = _spec({"factors": {"modes[2].frequency": [1.1], "modes[2].damping": [2.0], "modes[1].gain": [0.5]}})
    (m,) = family_members(spec)
    ev = np.linalg.eigvals(m.plant.continuous.A)
    hz = sorted({round(abs(z) / (2 * np.pi), 3) for z in ev if abs(z) > 1})
    assert hz == [3100.0, 5720.0]


def test_product_of_listed_members_and_the_grid():
    spec = _spec({"combine": "product", "factors": {"loop_gain": [0.9, 1.1]},
                  "members": [{"name": "head 0", "plant.modes[1].gain": 1.1}, {"name": "head 1",
                                                                              "plant.modes[1].gain": 0.9}]})
    assert [m.name for m in spec.family.members] == ["head 0, loop_gain=0.9", "head 0, loop_gain=1.1",
                                                     "head 1, loop_gain=0.9", "head 1, loop_gain=1.1"]
    assert spec.family.members[3].changes == {"plant.modes[1].gain": 0.9, "loop_gain": 1.1}
    union = _spec({"factors": {"loop_gain": [0.9, 1.1]}, "members": [{"name": "hot", "plant.modes[1].damping": 0.5}]})
    assert [m.name for m in union.family.members] == ["loop_gain=0.9", "loop_gain=1.1", "hot"]


def test_family_limits_count_the_product_first():
    with pytest.raises(DesignFileError) as ei:
        _spec({"combine": "product", "factors": {"loop_gain": list(np.linspace(0.5, 1.5, 30)),
                                                 "frequency": list(np.linspace(0.9, 1.1, 20))},
               "members": [{"name": f"m{i}", "plant.input_delay": 1.0} for i in range(2)]})
    assert "makes 600 grid combinations x 2 listed members = 1200 members; at most 400" in str(ei.value)


def test_factor_needs_a_modal_plant_and_a_delay():
    doc = dict(DOC, plant={"kind": "tf", "num": [1.0], "den": [1.0, 0.0, 0.0], "ts": 1e-3},
               family={"factors": {"frequency": [0.9], "delay": [1.1]}})
    with pytest.raises(DesignFileError) as ei:
        parse_design(doc, "f.toml")
    msgs = ei.value.problems
    assert any("family.factors.frequency: is a factor on the flexible modes of plant.kind = 'modes'" in m for m in msgs)
    assert any("family.factors.delay: needs plant.input_delay > 0" in m for m in msgs)
