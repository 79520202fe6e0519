"""Issue 11.5: the PES-optimal hyperplane, at least as good as the plain qLTR design on PES, checked independently.

The search runs on the demo drive (nominal plant; a reduced grid keeps the
test short) with the plain qLTR design of the rules (auto-rho at alpha =
-0.9 with the noise-weighted target and integral action) as its seed. The
choice is re-scored from scratch: its PES by :func:`dvsc.analysis.pes.pes_analysis`
on a freshly assembled loop, its floors by :func:`dvsc.analysis.servo.loop_margins`.
"""

from __future__ import annotations

import functools
import math

import numpy as np
import pytest
from rules_helpers import drive_design

from dvsc.analysis.pes import pes_analysis
from dvsc.analysis.servo import loop_margins, servo_loop
from dvsc.design.baseline import tune_pid
from dvsc.design.blocks import notch
from dvsc.pipeline.optimize import pes_search
from dvsc.pipeline.optimize_eval import DEFAULT_FLOORS


@functools.lru_cache(maxsize=None)
def _search():
    import control

    d, r = drive_design()
    p = d.plant
    pid = tune_pid(control.ss(p.A, p.B, p.C, p.D, p.ts), 1000.0, 40.0, blocks=(notch(7300.0, 20.0, 2500.0, p.ts),),
                   name="PID+notch")
    res = pes_search(p, d.disturbances, alphas=(-0.9, -0.5), rhos=(1e4, 1e6, 1e8), q_scales=(1.0, 10.0),
                     track_pitch=d.track_pitch, over="nominal", seed=(r.alpha, r.rho_relative), baseline=pid,
                     lqg_rhos=(1e2, 1e4), refine=1)
    return d, r, res


@pytest.mark.slow
def test_pes_optimal_is_at_least_as_good_as_plain_qltr():
    d, r, res = _search()
    assert res.best is not None and res.best_score.feasible
    qltr = r.score.criterion  # the rules' own design, scored by auto_design
    assert res.seed_score.criterion == pytest.approx(qltr, rel=1e-9)  # the seed is that design
    assert res.best_score.criterion <= qltr * (1 + 1e-12)


@pytest.mark.slow
def test_the_choice_is_verified_independently():
    d, _, res = _search()
    p = d.plant
    loop = servo_loop((p.A, p.B, p.C, p.D), res.best_design["controller"], disturbances=d.disturbances, ts=p.ts)
    pa = pes_analysis(loop, track_pitch=d.track_pitch, spectrum=False)
    assert pa.three_sigma == pytest.approx(res.best_score.criterion, rel=1e-9)
    m = loop_margins(loop)
    assert m.gm_db >= DEFAULT_FLOORS.gain_margin_db and m.pm >= DEFAULT_FLOORS.phase_margin_deg
    assert m.peak_sensitivity_db <= DEFAULT_FLOORS.peak_sensitivity_db
    # every candidate with a smaller criterion was screened and found to fail the floors
    lower = [q for q in res.points if q.criterion < res.best.criterion * (1 - 1e-12)]
    assert all(q.feasible is False for q in lower), [(q.alpha, q.rho_relative, q.feasible) for q in lower]
    # and the G reported is the controller's, in the plant's coordinates
    G = res.best_design["G"]
    x = np.random.default_rng(0).standard_normal(p.n)
    Gb = np.ravel(res.best_design["hyperplane_balanced"].G)
    assert G @ x == pytest.approx(Gb @ (x / res.best_design["state_scaling"]), rel=1e-12)


@pytest.mark.slow
def test_trade_off_table_and_figure():
    d, _, res = _search()
    assert res.criterion.shape == (2, 2, 3) and res.feasible.shape == (2, 2, 3)
    a, feas, free = res.versus_alpha()
    assert a.tolist() == [-0.9, -0.5] and np.all(free <= feas)
    rr, feas_r, free_r = res.versus_rho()
    assert np.min(feas_r) >= res.best.criterion * (1 - 1e-12)  # refinement points only improve on the grid
    header, rows = res.table()
    labels = [row[0] for row in rows]
    assert labels[0].startswith("DVSC PES-optimal") and labels[1].startswith("DVSC plain qLTR")
    assert any(lab.startswith("LQG prediction") for lab in labels) and labels[-1] == "baseline PID+notch"
    assert all(len(row) == len(header) for row in rows)
    th, trows = res.tradeoff_table()
    assert [r[0] for r in trows] == ["alpha"] * 2 + ["rho_rel"] * 3 and all(len(r) == len(th) for r in trows)
    from dvsc.pipeline.rules import probability_of_sigmas

    assert res.phi is not None and res.phi.check.fraction_inside == pytest.approx(probability_of_sigmas(4.0), abs=1e-9)
    fig = res.plot()
    assert len(fig.axes) == 2 and fig.axes[1].get_xscale() == "log"
    assert math.isfinite(res.cpu_seconds) and res.designs >= 6
