"""Design steps for dual-stage drives (issue 17): family, target, DVSC design, searches, family scores."""

from __future__ import annotations

import numpy as np
import pytest

from dvsc.errors import DesignError
from dvsc.pipeline.dual import design_dual_dvsc, dual_family, dual_target, evaluate_dual_family
from dvsc.pipeline.dual_search import feasibility, search_dual_baseline, search_dual_dvsc
from dvsc.pipeline.family import MarginFloors


def test_family_over_temperature_and_pzt_gain(plant):
    fam = dual_family(plant)
    assert len(fam) == 9 and fam[4][0] == "room, PZT nominal"
    hot = dict(fam)["hot, PZT +5%"]
    assert abs(hot.pzt.dc_gain / plant.pzt.dc_gain - 1.05) < 1e-12
    assert abs(hot.vcm.modes[1][1] / plant.vcm.modes[1][1] - 0.97) < 1e-12


def test_target_crossover_and_dvsc_design(plant, setup, dvsc_design):
    t = dual_target(plant, crossover_hz=1800.0)
    assert abs(t.crossover / (2 * np.pi) - 1800.0) < 1e-3
    d = dvsc_design
    assert d.analysis.stable
    # the boundary layers come from the noise: phi_i = 4 sigma_{S_i}; K_i = phi_i (1 - alpha_i) (eq. 2.42)
    assert np.allclose(d.parameters.phi, 4.0 * d.sigma_S) and np.allclose(d.parameters.K, d.parameters.phi * 1.5,
                                                                          rtol=0.1)
    assert np.allclose(d.controller.law.alpha, d.alphas)
    assert d.hyperplane.riccati_residual < 1e-10 and d.hyperplane.structure_error < 1e-6


def test_searches_respect_floors_and_stroke(plant, setup):
    r = search_dual_dvsc(plant, setup, crossovers_hz=[2000.0], rhos=[1e4, 1e6])
    assert r.n_feasible >= 1 and feasibility(r.best_analysis) is None
    best = min(p["pes_percent"] for p in r.points if p["feasible"])
    assert r.best_analysis.three_sigma_percent == pytest.approx(best, rel=1e-12)
    assert r.best_point["pes_percent"] == r.best_analysis.three_sigma_percent
    # the DVSC is designed behind its blocks: mode notches on both actuators, the PZT integrator
    names = [b.name for b in r.best.plant.input_blocks[1]]
    assert names[0] == "PZT integrator" and "Nyquist zero" not in names
    with pytest.raises(DesignError, match="of stroke"):
        search_dual_dvsc(plant, setup, crossovers_hz=[2000.0], stroke_fraction=1e-6)
    b = search_dual_baseline(plant, setup, vcm_crossovers_hz=[800.0, 1000.0], pzt_crossovers_hz=[3000.0])
    assert b.best.parameters["pzt"]["crossover_hz"] == 3000.0 and b.n_feasible >= 1


def test_search_relaxes_in_documented_steps(plant, setup):
    fam = dual_family(plant, temperatures=[("cold", 1.03, 0.8)], pzt_gains=[0.95])
    # a floor no design meets on the member: the choice falls back to the designs stable on every member
    nominal = search_dual_dvsc(plant, setup, crossovers_hz=[2000.0], floors=MarginFloors())
    ceiling = nominal.best_analysis.peak_sensitivity_db + 1e-6  # passes on the nominal plant only
    floors = MarginFloors(peak_sensitivity_db=ceiling)
    with pytest.raises(DesignError, match="every family member"):
        search_dual_dvsc(plant, setup, crossovers_hz=[2000.0], floors=floors, members=fam)
    r = search_dual_dvsc(plant, setup, crossovers_hz=[2000.0], floors=floors, members=fam, relax=True)
    assert r.level == "family-stable" and "stable on every member" in r.notes[0]
    assert len(r.family_rows) == 1 and r.family_rows[0].stable and r.family_reason.startswith("peak |S|")


def test_family_scores_name_the_worst_member(plant, setup, baseline, dvsc_design):
    fam = dual_family(plant, temperatures=[("cold", 1.03, 0.8), ("room", 1.0, 1.0)], pzt_gains=[1.05])
    f = evaluate_dual_family(fam, {"baseline": baseline, "DVSC": dvsc_design.controller}, setup)
    assert f.members == ("cold, PZT +5%", "room, PZT +5%")
    rows = f.rows["baseline"]
    assert all(r.stable for r in rows) and f.n_stable["baseline"] == 2
    worst = max(rows, key=lambda r: r.three_sigma)
    assert f.worst["baseline"]["three_sigma_percent"] == {"value": worst.three_sigma_percent, "member": worst.member}
    assert f.worst_member["baseline"][0] == worst.member
    assert f.mean["baseline"]["three_sigma_percent"] == pytest.approx(np.mean([r.three_sigma_percent for r in rows]))
    # the relative (units-invariant) weights let the cheap PZT take the high frequencies, so the VCM path rolls off
    # before its modes: without notches the DVSC stays stable on the cold corner (3 % higher, 20 % less damped)
    assert all(r.stable for r in f.rows["DVSC"])
    # H13's absolute weights R = diag(1, 1) (A^2 vs V^2) left the loop to the VCM, whose compensator cancels its
    # modes: the cold corner destabilises it, and the summary names that member first
    tg = dvsc_design.target
    old = design_dual_dvsc(plant, tg, setup=setup, alphas=(-0.5, -0.6), rho=1e6, pzt_weight=1.0, weights="absolute")
    f2 = evaluate_dual_family(fam, {"DVSC": old.controller}, setup)
    d = f2.rows["DVSC"]
    assert d[1].stable and not d[0].stable
    assert f2.worst_member["DVSC"] == ("cold, PZT +5%", f"closed loop UNSTABLE ({d[0].unstable_reason})")
    assert "rows" in f.to_dict()


def test_input_blocks_reduced_models_and_notches(plant):
    from dvsc.lti.freqresp import freqresp
    from dvsc.pipeline.dual import mode_notches

    v, p = mode_notches(plant)
    assert len(v) == 6 and p[0].name == "Nyquist zero"
    blocked = plant.with_input_blocks(v, p)
    w = 2 * np.pi * np.array([100.0, 2900.0, 7000.0])
    P = freqresp(plant.A, plant.B, plant.C, plant.D, w, dt=plant.ts)
    Pb = freqresp(blocked.A, blocked.B, blocked.C, blocked.D, w, dt=plant.ts)
    Nv = np.prod([b.freqresp(w) for b in v], axis=0)
    Np = np.prod([b.freqresp(w) for b in p], axis=0)
    assert np.allclose(Pb[:, :, 0], P[:, :, 0] * Nv[:, None], rtol=1e-9)
    assert np.allclose(Pb[:, :, 1], P[:, :, 1] * Np[:, None], rtol=1e-9)
    # a family member keeps the blocks; a reduced model keeps the PZT's static gain
    member = blocked.perturbed(vcm={"frequency": 1.03})
    assert member.A.shape == blocked.A.shape and member.input_blocks == blocked.input_blocks
    red = plant.reduced(1, 1)
    assert red.n == 2 + 1 + 2 + 1 and abs(red.pzt.dc_gain - plant.pzt.dc_gain) < 1e-15


def test_study_quick_runs_end_to_end():
    from dvsc.models.dual_stage import toy_dual_stage
    from dvsc.pipeline.dual_study import dual_stage_study

    s = dual_stage_study(quick=True, single_stage=False, sim_steps=256, plant=toy_dual_stage())
    assert s.design.family.controllers == ("dual-stage DVSC", "dual-stage baseline")
    assert len(s.members) == 3 and "| dual-stage baseline" in s.table()
    for sim in s.design.simulations.values():
        assert sim.max_displacement <= sim.stroke and np.isfinite(sim.three_sigma)
