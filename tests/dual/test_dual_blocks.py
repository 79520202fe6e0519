"""The DVSC controller's blocks, units-invariant weights, loop responses, the whole design and its rebuild (issue 17)."""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest

from dvsc.analysis.mimo import EXOGENOUS, dual_loop, dual_responses
from dvsc.errors import InputError
from dvsc.lti.freqresp import freqresp
from dvsc.models.dual_stage import Actuator, dual_stage_plant, toy_dual_stage
from dvsc.pipeline.dual import channel_gains, design_dual_dvsc, dual_blocks, dual_target, pzt_integrator
from dvsc.pipeline.dual_design import DualSettings, choice_of, dual_stage_design, dual_sweep, redesign

#: freqresp is accurate to ~1e-13 relative on these small loops; 1e-9 leaves room for the block realisations
RESP_RTOL = 1e-9


def test_actuator_inputs_follow_the_blocks_exactly(plant):
    """``input_map`` gives what each actuator gets: the input blocks simulated one by one agree to rounding."""
    v_blocks, p_blocks = dual_blocks(plant)
    q = plant.with_input_blocks(v_blocks, p_blocks)
    assert np.array_equal(q.bare_B[:plant.n], plant.B) and not q.bare_B[plant.n:].any()
    rng = np.random.default_rng(7)
    x = np.zeros(q.n)
    states = {id(b): np.zeros(b.A.shape[0]) for b in (*v_blocks, *p_blocks)}
    for _ in range(60):
        v = rng.standard_normal(2)
        got = q.actuator_inputs(x, v)
        want = []
        for ch, chain in enumerate((v_blocks, p_blocks)):
            w = v[ch]
            for b in reversed(chain):  # v enters the last block; the first block drives the actuator
                xb = states[id(b)]
                y = float((b.C @ xb)[0] + b.D[0, 0] * w)
                states[id(b)] = b.A @ xb + b.B[:, 0] * w
                w = y
            want.append(w)
        assert np.allclose(got, want, rtol=1e-12, atol=1e-14)
        x = q.A @ x + q.B @ v


def test_pzt_integrator_and_blocks():
    ts = 25e-6
    b = pzt_integrator(ts, 50.0)
    a = math.exp(-2 * math.pi * 50.0 * ts)
    z = np.exp(1j * 2 * np.pi * np.array([10.0, 2000.0, 19999.0]) * ts)
    assert np.allclose(b.freqresp(2 * np.pi * np.array([10.0, 2000.0, 19999.0])), (z + 1) / (2 * (z - a)), rtol=1e-12)
    with pytest.raises(InputError, match="corner_hz"):
        pzt_integrator(ts, 30e3)
    p = toy_dual_stage()
    v, q = dual_blocks(p)
    assert [x.name for x in q] == ["PZT integrator", "notch 15000 Hz"] and v == ()
    assert [x.name for x in dual_blocks(p, integrator_hz=None)[1]] == ["Nyquist zero", "notch 15000 Hz"]
    none_v, none_p = dual_blocks(p, notch_depth_db=None)
    assert none_v == () and [x.name for x in none_p] == ["PZT integrator"]


def test_relative_weights_make_the_design_independent_of_the_input_units(setup):
    """The PZT in mV instead of V (its gain x 1e-3): relative weights give the same loop, absolute ones do not."""
    p = toy_dual_stage()
    w = 2 * math.pi * 25e3
    mv = Actuator("pzt", ((0.02e-3 * w * w, 25e3, 0.03),), input_delay=0.25, input_unit="mV")
    q = dual_stage_plant(p.vcm, mv, ts=p.ts, stroke=p.stroke, track_pitch=p.track_pitch, output_unit="um")
    gv, gp = channel_gains(p, 2500.0)
    assert channel_gains(q, 2500.0) == pytest.approx((gv, gp * 1e-3), rel=1e-12)
    out = {}
    for weights in ("relative", "absolute"):
        for name, pl in (("V", p), ("mV", q)):
            t = dual_target(pl, crossover_hz=2500.0, pzt_noise=1.0, weights=weights)
            out[weights, name] = design_dual_dvsc(pl, t, setup=setup, rho=1e6, pzt_weight=0.1, weights=weights)
    for weights, same in (("relative", True), ("absolute", False)):
        a, b = out[weights, "V"].analysis, out[weights, "mV"].analysis
        assert math.isclose(a.three_sigma, b.three_sigma, rel_tol=1e-6) is same
    r, rv = out["relative", "mV"].R, out["relative", "V"].R
    assert r[1] == pytest.approx(rv[1] * 1e-6, rel=1e-9)  # r_p (g_p/g_v)^2 with g_p 1e3 times smaller


def test_responses_are_the_loops_transfer_functions(plant, baseline, dvsc_design):
    f = np.array([30.0, 700.0, 2900.0, 9000.0])
    for pl, k in ((plant, baseline), (plant, dvsc_design.controller)):
        loop = dual_loop(pl, k)
        r = dual_responses(loop, f)
        iS, iD = loop.outputs.index("pes"), EXOGENOUS.index("d_out")
        S = freqresp(loop.A, loop.B[:, [iD]], loop.C[[iS]], loop.D[[iS]][:, [iD]], 2 * np.pi * f, dt=loop.ts)[:, 0, 0]
        assert np.allclose(r.S, S, rtol=RESP_RTOL) and np.allclose(r.L, r.L_vcm + r.L_pzt, rtol=RESP_RTOL)
        Lo = freqresp(*loop.output_loop(), 2 * np.pi * f, dt=loop.ts)[:, 0, 0]
        assert np.allclose(r.L, Lo, rtol=RESP_RTOL)


def test_force_noise_acts_on_the_vcm_not_through_the_blocks(plant):
    v_blocks, p_blocks = dual_blocks(plant)
    q = plant.with_input_blocks(v_blocks, p_blocks)
    from dvsc.design.dual_baseline import tune_dual_baseline

    k = tune_dual_baseline(plant, vcm_crossover_hz=800.0, pzt_crossover_hz=2500.0)
    # the same baseline on the plant with (inert, unity) blocks: the force-noise column is the bare VCM's
    unity = dataclasses.replace(v_blocks[0], A=np.zeros((1, 1)), B=np.zeros((1, 1)), C=np.zeros((1, 1)),
                                D=np.ones((1, 1)))
    qu = plant.with_input_blocks((unity,), ())
    a, b = dual_loop(plant, k), dual_loop(qu, k)
    iD = EXOGENOUS.index("d_in")
    assert np.array_equal(b.B[:plant.n, iD], a.B[:plant.n, iD]) and not b.B[plant.n:qu.n, iD].any()
    assert not dual_loop(q, k).B[plant.n:q.n, iD].any()


def test_design_rebuild_and_sweep(setup):
    """The whole design; the cache's choice rebuilds both controllers bit for bit; a sweep cell is that design."""
    p = toy_dual_stage()
    st = DualSettings(crossovers_hz=(2000.0, 2500.0), baseline_vcm_hz=(800.0,), baseline_pzt_hz=(2500.0,))
    s = dataclasses.replace(setup, simulate_steps=256, transient_steps=256)
    d = dual_stage_design(p, s, st, members=(("cold", p.perturbed(vcm={"frequency": 1.03}, pzt={"frequency": 1.03})),))
    assert d.family.members == ("cold",) and set(d.nominal) == set(d.responses) == set(d.simulations)
    c = choice_of(d)
    k, b = redesign(p, s, st, c)
    assert np.array_equal(k.controller.A, d.dvsc.controller.A) and np.array_equal(k.controller.law.F,
                                                                                  d.dvsc.controller.law.F)
    assert np.array_equal(b.A, d.baseline.A) and np.array_equal(b.C, d.baseline.C)
    sw = dual_sweep(p, s, st, crossovers_hz=[c["dvsc"]["crossover_hz"]], pzt_weights=[c["dvsc"]["pzt_weight"]],
                    fixed={k2: c["dvsc"][k2] for k2 in ("pzt_noise", "rho", "alphas")})
    assert sw.table["pes_percent"][0][0] == d.nominal["dual-stage DVSC"].three_sigma_percent
    assert "| dual-stage DVSC (1/1 stable)" in d.table() and len(d.rows()) == 2
