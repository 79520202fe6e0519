"""The result of issue 17 on the full example, pinned: the dual-stage DVSC beats the decoupled baseline.

``dvsc design examples/dual_stage.toml`` (about 45 CPU s: 18 DVSC grid points with both observers, the
baseline's crossover pairs, 9 members) must choose a DVSC that meets the file's floors on every member
and has a lower worst-member 3-sigma PES than the baseline chosen the same way. The figures measured when
the result was established (README 'Dual-stage actuators') are pinned with a tolerance of 0.05 points of
track pitch (about 1 %): the design is deterministic, so this only absorbs rounding differences between
BLAS builds, far below the 0.33-point margin between the two controllers.
"""

from __future__ import annotations

from pathlib import Path

import pytest

from dvsc.pipeline.dual_search import feasibility
from dvsc.project.api import design_file

EXAMPLE = Path(__file__).resolve().parents[2] / "examples" / "dual_stage.toml"
#: Measured 2026-12-16 (README): mean / worst 3-sigma PES over the 9 members, % of track pitch.
DVSC_PES, BASELINE_PES = (5.390, 5.438), (5.711, 5.773)
TOL = 0.05


@pytest.fixture(scope="module")
def run():
    return design_file(EXAMPLE)


def test_the_dual_stage_dvsc_beats_the_baseline_on_every_member(run):
    d = run.design
    fam = d.family
    dv, bl = "dual-stage DVSC", "dual-stage baseline"
    assert fam.n_stable[dv] == fam.n_stable[bl] == len(fam.members) == 9
    st = d.settings
    assert [r.member for r in fam.rows[dv] if feasibility(r, st.floors, st.stroke_fraction)] == []  # floors held
    assert d.dvsc_search.level == "family" and d.dvsc.observer == "current"
    worst = {c: fam.worst[c]["three_sigma_percent"]["value"] for c in (dv, bl)}
    assert worst[dv] < worst[bl] - 0.25  # the win, with most of its margin
    assert fam.mean[dv]["three_sigma_percent"] == pytest.approx(DVSC_PES[0], abs=TOL)
    assert worst[dv] == pytest.approx(DVSC_PES[1], abs=TOL)
    assert fam.mean[bl]["three_sigma_percent"] == pytest.approx(BASELINE_PES[0], abs=TOL)
    assert worst[bl] == pytest.approx(BASELINE_PES[1], abs=TOL)
    # the stroke-limited runs on the nominal plant agree with the analysis and stay inside the stroke
    for c in (dv, bl):
        sim = d.simulations[c]
        assert sim.max_displacement <= d.plant.stroke and sim.fraction_at_limit == 0.0
        assert sim.three_sigma_percent == pytest.approx(d.nominal[c].three_sigma_percent, rel=0.03)
