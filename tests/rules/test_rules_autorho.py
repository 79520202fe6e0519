"""Issue 11.4: auto-rho that understands a plateau and the family, and names what limits it.

* Family: the demo drive at a fast target (6000 rad/s) with its six members
  (resonances -4 / 0 / +4 %, damping nominal / -20 %). The largest-rho design
  is unstable on a member; auto-rho with the family returns a design stable
  on every member (checked independently on the assembled loops) and names
  the limiting member, which is indeed unstable one decade above the choice.
* Plateau and limits: on the RHP-zero drive the recovery error levels off;
  the smallest rho on the plateau is taken, and the limit names each zero
  outside the unit circle with its kind (ZOH sampling zero, continuous RHP
  zero) and location, and the crossover reached against the target's.
"""

from __future__ import annotations

import math

import numpy as np
import pytest
from rules_helpers import family_designs, rhp_design

from dvsc.analysis.servo import servo_loop
from dvsc.design import lqr_hyperplane
from dvsc.design.implemented import implemented_controller
from dvsc.pipeline.autorho import PLATEAU_DB
from dvsc.pipeline.rules_scale import balance


def _loop_radius(nominal, r, G, plant):
    k = implemented_controller((nominal.A, nominal.B, nominal.C), G, K=r.parameters.K, phi=r.parameters.phi,
                               observer=r.observer.observer, ts=nominal.ts)
    return servo_loop((plant.A, plant.B, plant.C, plant.D), k, ts=plant.ts).spectral_radius


def _G_at(nominal, r, rho_rel):
    bal = balance(nominal)
    pb = bal.plant
    d = lqr_hyperplane(pb.A, pb.B, rho_rel * bal.scales.rho_unit * pb.C.T @ pb.C, r.alpha)
    return bal.row_to_original(d.G)


@pytest.mark.slow
def test_family_limits_rho_and_names_the_member():
    d, fam, free, fam_d = family_designs()
    nominal = d.plant
    # without the family: the design at the top of the scan is unstable on some member
    G_top = _G_at(nominal, free, free.auto_rho.scan[-1].rho / free.auto_rho.rho_scale)
    radii = {m.name: _loop_radius(nominal, free, G_top, m.plant) for m in fam}
    assert max(radii.values()) > 1.0, radii
    # with the family: stable on every member, checked on the assembled loops
    for m in fam:
        assert _loop_radius(nominal, fam_d, fam_d.G, m.plant) < 1.0, m.name
    assert all(ms.stable for ms in fam_d.score.members)
    ar = fam_d.auto_rho
    assert ar.limiting_member in radii and radii[ar.limiting_member] > 1.0
    assert f"member {ar.limiting_member!r}" in ar.message
    # the limiting member is unstable with the next decade's design above the choice
    above = [p for p in ar.scan if p.rho > ar.rho and p.rejected]
    assert above and ar.limiting_member in above[0].rejected
    G_up = _G_at(nominal, fam_d, above[0].rho / ar.rho_scale)
    limiting = next(m for m in fam if m.name == ar.limiting_member)
    assert _loop_radius(nominal, fam_d, G_up, limiting.plant) > 1.0
    assert fam_d.rho < free.rho


@pytest.mark.slow
def test_plateau_takes_the_smallest_rho_and_names_each_limiting_zero():
    _, r = rhp_design()
    ar = r.auto_rho
    assert not ar.reached and ar.plateau is not None
    assert ar.plateau.rho_end / ar.plateau.rho_start >= 100 and ar.rho <= ar.plateau.rho_start
    pts = [p for p in ar.scan if p.admissible]
    level = ar.plateau.level_db
    assert ar.error_db <= level + PLATEAU_DB + 1e-12  # on the plateau ...
    assert all(p.error_db > level + PLATEAU_DB for p in pts if p.rho < ar.rho * (1 - 1e-9) and
               p.rho >= ar.plateau.rho_start / 10)  # ... and the smallest such rho found
    kinds = {z.kind: z for z in ar.zeros}
    assert set(kinds) == {"sampling", "continuous-rhp"}
    rhp = kinds["continuous-rhp"]
    # the sampled zero's s-equivalent lies within 1 % of the continuous zero, which the explanation names exactly
    assert rhp.s.real == pytest.approx(2 * math.pi * 4000.0, rel=0.01) and abs(rhp.s.imag) < 1e-6
    assert rhp.outside_unit_circle and "s = 2.5133e4 rad/s" in rhp.explanation
    assert "right-half-plane zero" in ar.cause and "ZOH sampling zero" in ar.cause
    assert ar.crossover is not None and ar.target_crossover is not None and ar.crossover_ratio < 1.0
    assert "against the target's" in ar.message


def test_relative_rho_scale_is_applied_and_reported():
    """``rho_scale`` = 1e-3 moves the scan by three decades: the same designs, reported absolute and relative."""
    from dvsc.pipeline.autorho import auto_rho
    from dvsc.pipeline.plant import plant_from_modes
    from dvsc.pipeline.target import design_target

    p = plant_from_modes([(1.0, 0.0, 0.0), (0.2, 8.0, 0.05)], ts=0.01)
    t = design_target(p, Q=1.0, R=1e-4)
    a = auto_rho(p, t, -0.5, tolerance_db=-10, rho_min=1e-3, rho_max=1e9, refine=3)
    b = auto_rho(p, t, -0.5, tolerance_db=-10, rho_min=1, rho_max=1e12, refine=3, rho_scale=1e-3)
    assert b.rho == pytest.approx(a.rho, rel=1e-12) and b.rho_relative == pytest.approx(a.rho * 1e3, rel=1e-12)
    assert [q.rho for q in b.scan] == pytest.approx([q.rho for q in a.scan], rel=1e-12)
    assert b.rho_scale == 1e-3 and "relative to the plant's gain scale" in b.message
    assert np.allclose(b.design.G, a.design.G, rtol=1e-9)
