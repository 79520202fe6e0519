"""The robust design rules (:mod:`dvsc.pipeline.robust`): gain-stabilized modes, automatic notches, family choice.

Each piece is checked against a figure computed independently: the notch's
attenuation on the band it was sized for, the reduced model against the
plant built without the removed modes, each mode's family band against the
factors the members were built with, and the chosen controller's PES and
margins by a freshly assembled loop (:func:`dvsc.analysis.servo.servo_loop`,
:func:`dvsc.analysis.pes.pes_analysis`, :func:`dvsc.analysis.servo.loop_margins`).
The family design runs on a cheap drive (rigid body + two modes, one of
them above crossover, +-5 % frequency and +-15 % gain).
"""

from __future__ import annotations

import functools
import math

import numpy as np
import pytest

from dvsc.analysis.pes import pes_analysis
from dvsc.analysis.servo import loop_margins, servo_loop
from dvsc.design.blocks import notch
from dvsc.errors import DesignError, InputError
from dvsc.lti.freqresp import freqresp
from dvsc.models.disturbances import force_noise, sensor_noise
from dvsc.pipeline.family import FamilyMember, MarginFloors
from dvsc.pipeline.optimize_eval import DEFAULT_FLOORS
from dvsc.pipeline.plant import plant_from_modes
from dvsc.pipeline.robust import robust_design
from dvsc.pipeline.robust_model import (NOTCH_DEPTH_MAX_DB, NOTCH_WIDTH_MAX, NOTCH_WIDTH_MIN, NOTCH_WIDTH_STEPS,
                                        RemovedMode, mode_bands, notch_for, reduce_model)
from dvsc.pipeline.robust_notch import BandResponses, allowed_gain_db, band_grid, place_notches

TS = 25e-6
RIGID = (1e9, 0.0, 0.0)
#: The cheap drive: a mode near crossover's upper side and one well above it.
MODES = ((2.5e8, 3100.0, 0.02), (1.5e8, 7400.0, 0.015))
DELAY = 0.4
FREQ = (0.95, 1.0, 1.05)
GAIN = (0.85, 1.15)
PITCH = 0.1
#: The test grid of the family design (integral action off: the cheaper structure).
ALPHAS = (-0.3, -0.15)
Q_SCALES = (0.03, 0.1)
#: Relative accuracy of a mode frequency from a discrete pole (eigenvalues of the 7-state plant whose
#: double rigid-body pole at z = 1 limits the Schur form's accuracy; measured 4e-8).
POLE_REL = 1e-7


def _drive(freq: float = 1.0, gain: float = 1.0, *, delay: float = DELAY):
    modes = [(RIGID[0] * gain, 0.0, 0.0)] + [(g * gain, f * freq, z) for g, f, z in MODES]
    return plant_from_modes(modes, ts=TS, input_delay=delay)


def _disturbances():
    return [force_noise(1.5e-4), sensor_noise(1.2e-3)]


def _family() -> list:
    return [FamilyMember(f"f={f}, g={g}", _drive(f, g)) for f in FREQ for g in GAIN]


@functools.lru_cache(maxsize=None)
def _design():
    return robust_design(_drive(), _disturbances(), members=_family(), track_pitch=PITCH, alphas=ALPHAS,
                         q_scales=Q_SCALES, rhos=(1e4,), integral=False)


def _db(x):
    return 20 * np.log10(np.abs(x))


# --------------------------------------------------------------------------- notches
def test_notch_for_meets_its_profile_and_is_the_narrowest_width():
    f = np.linspace(2900.0, 3300.0, 81)
    need = 6.0 + 10.0 * np.exp(-(((f - 3100.0) / 80.0) ** 2))  # a resonance-shaped requirement
    b = notch_for(f, need, TS)
    assert np.all(_db(b.freqresp(2 * np.pi * f)) <= -need)
    c, width = b.parameters["center_hz"], b.parameters["width_hz"]
    assert math.isclose(c, math.sqrt(f.min() * f.max()), rel_tol=1e-12)
    # the previous width of the grid fails even at the deepest notch the sizing may use
    step = (NOTCH_WIDTH_MAX / NOTCH_WIDTH_MIN) ** (1.0 / (NOTCH_WIDTH_STEPS - 1))
    narrower = notch(c, NOTCH_DEPTH_MAX_DB, width / step, TS)
    assert np.any(_db(narrower.freqresp(2 * np.pi * f)) > -need)


def test_notch_for_rejects_nothing_to_do():
    with pytest.raises(InputError, match="no frequency needs attenuation"):
        notch_for([3000.0, 3100.0], [-1.0, 0.0], TS)


def test_allowed_gain_is_the_tighter_of_gain_margin_and_sensitivity_ceiling():
    # |S| <= s for every phase iff |L| <= 1 - 1/s; GM >= g iff |L| <= 1/g at a phase crossing
    s_lim = 20 * math.log10(1 - 10 ** (-DEFAULT_FLOORS.peak_sensitivity_db / 20))
    assert math.isclose(allowed_gain_db(DEFAULT_FLOORS, 0.0), min(-DEFAULT_FLOORS.gain_margin_db, s_lim))
    assert allowed_gain_db(MarginFloors(gain_margin_db=12.0), 2.0) == -14.0


def test_place_notches_meets_the_limit_on_every_plant_of_the_band():
    plants = [_drive(f, g) for f in FREQ for g in GAIN]
    (m,) = [x for x in reduce_model(plants[0], 2 * np.pi * 2000.0)[1] if x.frequency_hz > 5000.0]
    (m,) = mode_bands([m], plants)
    br = BandResponses(plants, [m])

    def k(fhz):  # a PD-like controller: rising gain, as an LTR controller above crossover
        s = 1j * 2 * np.pi * np.asarray(fhz)
        return 1e-2 * (1 + s / (2 * np.pi * 300.0)) / (1 + s / (2 * np.pi * 20000.0))

    floors = DEFAULT_FLOORS
    allow = allowed_gain_db(floors)
    before = np.max(_db(k(br.grids[0])[None, :] * br.P[0]))
    assert before > allow  # the test needs a notch
    out, notes = place_notches(k, br, {}, floors)
    assert sorted(out) == [0] and notes[0].startswith("notch")
    f = br.grids[0]
    for p in plants:  # an independent response of each plant on the band grid
        P = freqresp(p.A, p.B, p.C, p.D, 2 * np.pi * f, dt=TS)[:, 0, 0]
        assert np.max(_db(k(f) * out[0].freqresp(2 * np.pi * f) * P)) <= allow + 1e-9
    again, notes2 = place_notches(k, br, out, floors)
    assert again[0] is out[0] and notes2 == []  # met: not re-sized


# --------------------------------------------------------------------------- design model
def test_reduce_model_removes_exactly_the_light_modes_above_the_cutoff():
    modes = [RIGID, (2e8, 800.0, 0.02), (2e8, 3100.0, 0.02), (1e8, 5200.0, 0.5), (1e8, 7400.0, 0.01)]
    p = plant_from_modes(modes, ts=TS)
    red, removed = reduce_model(p, 2 * np.pi * 2000.0)
    assert [round(m.frequency_hz, 6) for m in removed] == [3100.0, 7400.0]
    assert [m.damping for m in removed] == pytest.approx([0.02, 0.01], rel=1e-9)
    assert red.n == p.n - 4
    assert np.any(np.abs(np.linalg.eigvals(red.A) - 1.0) < 1e-9)  # the rigid body stays
    # modal truncation of a parallel sum: the reduced model is the plant built without those modes
    kept = plant_from_modes([m for m in modes if m[1] not in (3100.0, 7400.0)], ts=TS)
    w = 2 * np.pi * np.geomspace(10.0, 19000.0, 200)
    a = freqresp(red.A, red.B, red.C, red.D, w, dt=TS)[:, 0, 0]
    b = freqresp(kept.A, kept.B, kept.C, kept.D, w, dt=TS)[:, 0, 0]
    assert np.max(np.abs(a - b) / np.abs(b)) < 1e-8


def test_reduce_model_keeps_the_delay_states_and_rejects_feedthrough():
    p = _drive()
    red, removed = reduce_model(p, 2 * np.pi * 2000.0)
    assert len(removed) == len(MODES) and red.n == p.n - 2 * len(MODES)
    z = np.linalg.eigvals(p.A)
    assert np.sum(np.abs(np.linalg.eigvals(red.A)) < 1e-9) == np.sum(np.abs(z) < 1e-9) > 0
    with pytest.raises(InputError, match="cutoff"):
        reduce_model(p, 0.0)


def test_mode_bands_follow_the_members_frequency_factors():
    plants = [_drive(f, g) for f in FREQ for g in GAIN]
    removed = reduce_model(_drive(), 2 * np.pi * 2000.0)[1]
    for m, (_, f0, _) in zip(mode_bands(removed, plants), MODES):
        assert m.band_hz == pytest.approx((min(FREQ) * f0, max(FREQ) * f0), rel=POLE_REL)
        assert m.spread == pytest.approx(max(1 - min(FREQ), max(FREQ) - 1), abs=2 * POLE_REL)
        g = band_grid(m, TS)
        assert g[0] < m.band_hz[0] and g[-1] > m.band_hz[1]


# --------------------------------------------------------------------------- the family design
def test_robust_design_meets_the_floors_on_every_member_checked_independently():
    r = _design()
    assert r.score.feasible and len(r.score.members) == 1 + len(_family())
    assert len(r.removed) >= 1 and r.model.n < _drive().n
    plants = [_drive()] + [m.plant for m in _family()]
    worst = 0.0
    for p, ms in zip(plants, r.score.members):
        loop = servo_loop((p.A, p.B, p.C, p.D), r.controller, disturbances=_disturbances(), ts=TS)
        assert loop.stable
        m = loop_margins(loop)
        assert m.gm_db >= DEFAULT_FLOORS.gain_margin_db
        assert m.pm >= DEFAULT_FLOORS.phase_margin_deg
        assert m.peak_sensitivity_db <= DEFAULT_FLOORS.peak_sensitivity_db
        pa = pes_analysis(loop, track_pitch=PITCH, spectrum=False)
        # the controller that runs (phi from the noise) has the scored candidate's loop inside the layer
        assert pa.three_sigma == pytest.approx(ms.three_sigma, rel=1e-9)
        worst = max(worst, pa.three_sigma)
    assert r.score.worst_pes == pytest.approx(worst, rel=1e-9)
    assert r.parameters.phi == pytest.approx(r.phi.phi) and r.controller.law.phi == pytest.approx(r.phi.phi)
    assert r.controller.law.K == pytest.approx((1 - r.alpha) * r.phi.phi)  # alpha = 1 - K / phi


def test_robust_design_has_the_least_worst_pes_of_the_feasible_grid_points():
    r = _design()
    for a in ALPHAS:
        for q in Q_SCALES:
            try:
                one = robust_design(_drive(), _disturbances(), members=_family(), track_pitch=PITCH, alphas=(a,),
                                    q_scales=(q,), rhos=(1e4,), integral=False)
            except DesignError:
                continue
            assert one.score.worst_pes >= r.score.worst_pes * (1 - 1e-12)


def test_integral_auto_takes_the_better_structure():
    # a grid point where both structures meet the floors (the bias observer's lag fails them at Q x 0.03)
    kw = dict(members=_family(), track_pitch=PITCH, alphas=(-0.15,), q_scales=(0.01,), rhos=(1e4,))
    auto = robust_design(_drive(), _disturbances(), integral="auto", **kw)
    each = {ia: robust_design(_drive(), _disturbances(), integral=ia, **kw) for ia in (True, False)}
    assert auto.integral_action is min(each, key=lambda ia: each[ia].score.worst_pes)
    assert auto.score.worst_pes == pytest.approx(min(e.score.worst_pes for e in each.values()), rel=1e-12)
    assert (auto.integral is not None) is auto.integral_action


def test_forms_take_the_observer_form_of_least_worst_member_pes():
    # both forms meet the floors at this grid point; the current estimator (eq. 3.23) has ~1 sample less lag
    kw = dict(members=_family(), track_pitch=PITCH, alphas=(-0.15,), q_scales=(0.03,), rhos=(1e4,), integral=False)
    auto = robust_design(_drive(), _disturbances(), forms=("prediction", "current"), **kw)
    each = {f: robust_design(_drive(), _disturbances(), forms=(f,), **kw) for f in ("prediction", "current")}
    assert all(e.score.feasible and e.form == f for f, e in each.items())
    assert auto.form == min(each, key=lambda f: each[f].score.worst_pes)
    assert auto.score.worst_pes == pytest.approx(min(e.score.worst_pes for e in each.values()), rel=1e-12)
    assert auto.controller.observer.form == auto.form  # the controller that runs is that form


def test_keep_modes_takes_the_design_model_of_least_worst_member_pes():
    kw = dict(members=_family(), track_pitch=PITCH, alphas=(-0.3,), q_scales=(0.1,), rhos=(1e4,), integral=False,
              forms=("current",))
    auto = robust_design(_drive(), _disturbances(), keep_modes=(0, 1), **kw)
    each = {k: robust_design(_drive(), _disturbances(), keep_modes=(k,), **kw) for k in (0, 1)}
    assert all(e.score.feasible and e.kept_modes == k for k, e in each.items())
    assert auto.kept_modes == min(each, key=lambda k: each[k].score.worst_pes)
    assert auto.score.worst_pes == pytest.approx(min(e.score.worst_pes for e in each.values()), rel=1e-12)
    # keeping the lowest mode: it is in the design model (two more states), neither removed nor notched
    k0, k1 = each[0], each[1]
    assert k1.model.n - k1.delays == k0.model.n - k0.delays + 2  # the models carry their extra design delays
    assert [round(m.frequency_hz) for m in k0.removed] == [3100, 7400]
    assert [round(m.frequency_hz) for m in k1.removed] == [7400]
    assert all(abs(b.parameters["center_hz"] / 3100.0 - 1) > 0.2 for b in k1.notches)
    assert k0.cutoff < 2 * np.pi * 3100.0 < k1.cutoff < 2 * np.pi * 7400.0


def _loop_response(A, B, C, D, w):
    return freqresp(A, B, C, D, w, dt=TS)[:, 0, 0]


def test_current_form_controller_is_eq_3_23_and_its_pes_is_reevaluated_independently():
    r = robust_design(_drive(), _disturbances(), members=_family(), track_pitch=PITCH, alphas=(-0.15,),
                      q_scales=(0.03,), rhos=(1e4,), integral=False, forms=("current",))
    assert r.form == "current" and r.controller.observer.form == "current" and r.integral is None
    # eq. 3.23 assembled by hand on the design model: x_est = xi + M (y - C xi), u_l = -F x_est,
    # xi(k+1) = A x_est + B u_l (the observer is fed the law's output), u = notches(u_l)
    m, M, F = r.model, np.ravel(r.target.M)[:, None], np.atleast_2d(r.F)
    E = np.eye(m.n) - M @ m.C
    Acl = m.A - m.B @ F
    w = 2 * np.pi * np.geomspace(20.0, 19000.0, 300)
    k_law = _loop_response(Acl @ E, Acl @ M, -F @ E, -F @ M, w)
    blocks = np.prod([b.freqresp(w) for b in r.input_blocks], axis=0)
    k_run = _loop_response(*r.controller.y_to_u, w)
    assert np.max(np.abs(k_run - k_law * blocks) / np.abs(k_law * blocks)) < 1e-8
    assert abs(float(np.ravel(r.controller.y_to_u[3])[0])) > 0  # reads y in the same sample: feedthrough
    plants = [_drive()] + [mb.plant for mb in _family()]
    for p, ms in zip(plants, r.score.members):
        loop = servo_loop((p.A, p.B, p.C, p.D), r.controller, disturbances=_disturbances(), ts=TS)
        pa = pes_analysis(loop, track_pitch=PITCH, spectrum=False)
        assert loop.stable and pa.three_sigma == pytest.approx(ms.three_sigma, rel=1e-9)
        mg = loop_margins(loop)
        assert mg.gm_db >= DEFAULT_FLOORS.gain_margin_db and mg.pm >= DEFAULT_FLOORS.phase_margin_deg
        assert mg.peak_sensitivity_db <= DEFAULT_FLOORS.peak_sensitivity_db


def test_robust_design_without_a_feasible_candidate_is_a_design_error():
    floors = MarginFloors(gain_margin_db=6.0, phase_margin_deg=80.0, peak_sensitivity_db=6.0)
    with pytest.raises(DesignError, match=r"no candidate of \d+ meets the floors on every plant .*phase margin"):
        robust_design(_drive(), _disturbances(), members=_family()[:2], alphas=(-0.5,), q_scales=(0.1,),
                      rhos=(1e4,), integral=False, floors=floors)


@pytest.mark.parametrize("kw, msg", [({"alphas": (0.5,)}, "alphas must lie"), ({"rhos": ()}, "at least one"),
                                     ({"integral": "yes"}, "integral must be"), ({"forms": ()}, "forms must be"),
                                     ({"forms": ("filter",)}, "forms must be"),
                                     ({"keep_modes": (-1,)}, "keep_modes must be")])
def test_robust_design_rejects_bad_grids(kw, msg):
    with pytest.raises(InputError, match=msg):
        robust_design(_drive(), _disturbances(), **kw)


def test_removed_mode_spread():
    assert RemovedMode(3000.0, 0.02, (2850.0, 3300.0)).spread == pytest.approx(0.1)
    assert RemovedMode(3000.0, 0.02).spread == 0.0
