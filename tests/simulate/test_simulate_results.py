"""Result objects (dvsc._result.Result): short repr, JSON, pyplot-managed plots; kernel choice and caching."""

from __future__ import annotations

import json

import matplotlib.pyplot as plt
import numpy as np
import pytest
from _simloops import TS, toy_loop

from dvsc._result import Result
from dvsc.errors import InputError
from dvsc.lti import c2d
from dvsc.simulate import (
    BatchResult,
    Disturbances,
    LinearController,
    LoopStructure,
    Recording,
    SampledDataResult,
    SimulationResult,
    WhiteNoise,
    _kcache,
    engine,
    sampled_data_response,
    simulate_batch,
    simulate_loop,
    simulate_obdvsc,
)
from dvsc.simulate.linear import StepResponse, step_response

PLANT, OBS, CTL = toy_loop(observer="bias")


def _results():
    r = simulate_obdvsc(PLANT, OBS, CTL, n_steps=120, ts=TS, x0=[0.2, 0.0], tpi=10.0, disturbance=WhiteNoise(0.01),
                        seed=1)
    b = simulate_batch(PLANT, OBS, CTL, n_steps=60, ts=TS, x0=[[0.1, 0.0], [0.3, 0.0]], tpi=10.0)
    Ac, Bc, Cc = [[0.0, 1.0], [0.0, 0.0]], [[0.0], [1.0]], [[1.0, 0.0]]
    sd = sampled_data_response((Ac, Bc, Cc), OBS, CTL, ts=TS, n_steps=40, n_sub=4, x0=[0.1, 0.0])
    gain2 = (np.zeros((0, 0)), np.zeros((0, 1)), np.zeros((1, 0)), [[2.0]])
    st = step_response([[0.0]], [[1.0]], [[1.0]], gain2, [1.0], t_final=2.0, n_points=21, label="k = 2")
    return {"simulation": r, "batch": b, "sampled_data": sd, "step_response": st}


RESULTS = _results()


@pytest.mark.parametrize("kind", sorted(RESULTS))
def test_results_derive_from_result_with_short_repr_json_and_a_pyplot_figure(kind, tmp_path):
    res = RESULTS[kind]
    assert isinstance(res, Result) and type(res)._plot_kind == kind
    text = repr(res)
    assert len(text) < 400 and "array(" in text and "[" not in text.split("(", 1)[1][:40]
    doc = json.loads(json.dumps(res.to_dict()))
    assert doc
    plt.close("all")
    fig = res.plot()
    assert fig is plt.gcf()  # pyplot knows it: plt.savefig writes this figure
    out = tmp_path / f"{kind}.png"
    plt.savefig(out)
    assert out.stat().st_size > 5000
    fig2, ax = plt.subplots()
    if kind in ("simulation",):
        assert res.plot(ax=[ax], what=("position",)) is fig2
    else:
        assert res.plot(ax=ax) is fig2
    plt.close("all")


def test_simulation_result_metrics_json_and_missing_series():
    r = RESULTS["simulation"]
    d = json.loads(json.dumps(r.to_dict()))
    assert d["metrics"]["peak_u"] == pytest.approx(r.peak_u())
    assert len(d["pes"]) == 120 and d["phi"] == CTL.phi
    part = simulate_obdvsc(PLANT, OBS, CTL, n_steps=50, ts=TS, x0=[0.2, 0.0], record=("u",), record_states=False)
    assert set(part.metrics()) == {"peak_u", "rms_u"}
    with pytest.raises(InputError, match="'y' was not recorded"):
        part.rms()
    with pytest.raises(InputError, match="position panel needs"):
        part.plot(what=("position",))
    with pytest.raises(InputError, match="unknown panel"):
        r.plot(what=("bogus",))


def test_batch_summary_has_pes_statistics_and_linear_results_have_no_layer():
    b = simulate_batch(PLANT[0:3], None, LinearController(None, D=[[3.0]]), n_steps=200, ts=TS, n_traj=4,
                       setpoint=0.1, sensor_noise=WhiteNoise(0.01), seeds=2, record="none")
    assert isinstance(b, BatchResult) and b.phi is None
    assert np.all(b.summary["three_sigma_pes"] > 0) and np.all(b.summary["fraction_outside"] == 0)
    r = simulate_loop(PLANT, LinearController(None, D=[[3.0]]), n_steps=50, ts=TS, structure=LoopStructure(setpoint=0.1))
    assert r.s_hat is None and r.d_hat is None and r.phi is None
    with pytest.raises(InputError, match="no boundary layer"):
        r.inside


def test_record_choices_and_new_designs_reuse_the_compiled_kernel():
    """Issue 15.5: another record= selection (or another design of the same structure) compiles nothing."""
    kw = dict(n_steps=80, ts=TS, x0=[0.2, 0.0], disturbance=WhiteNoise(0.01), seed=3)
    full = simulate_obdvsc(PLANT, OBS, CTL, **kw)
    patterns, loaded = len(engine._patterns), len(_kcache._loaded)
    for rec in (("y",), ("u", "s_hat", "pes"), ()):
        for states in (True, False):
            r = simulate_obdvsc(PLANT, OBS, CTL, record=rec, record_states=states, **kw)
            for k in rec:
                assert np.array_equal(getattr(r, k), getattr(full, k)), k  # the very same kernel: same bits
    A, B, C = PLANT
    from dvsc.simulate import DvscController

    other = DvscController(A, B, CTL.G * 1.5, CTL.K * 0.9, CTL.phi)
    simulate_obdvsc(PLANT, OBS, other, **kw)
    assert (len(engine._patterns), len(_kcache._loaded)) == (patterns, loaded)
    # batches: one kernel for record="none" (no series, 25 % faster) and one for every recording choice
    bkw = dict(n_steps=40, ts=TS, n_traj=3, disturbance=WhiteNoise(0.01))
    simulate_batch(PLANT, OBS, CTL, record="none", **bkw)
    simulate_batch(PLANT, OBS, CTL, record="outputs", **bkw)
    patterns, loaded = len(engine._patterns), len(_kcache._loaded)
    for record in ("none", "outputs", "states"):
        simulate_batch(PLANT, OBS, CTL, record=record, **bkw)
    simulate_batch(PLANT, OBS, CTL, recording=Recording(series=("pes", "y_meas"), states=True), **bkw)
    simulate_batch(PLANT, OBS, CTL, recording=Recording(series=(), states=True), **bkw)
    assert (len(engine._patterns), len(_kcache._loaded)) == (patterns, loaded)


def test_large_loops_run_in_the_loop_based_kernel():
    """Above UNROLL_MAX_TERMS the program runs in the loop-based kernel (compiled once for every size)."""
    rng = np.random.default_rng(0)
    n = 12
    A = np.diag(rng.uniform(0.5, 0.9, n))
    B = rng.normal(size=(n, 1))
    C = rng.normal(size=(1, n))
    K = LinearController(rng.normal(size=(8, 8)) * 0.05, 0.1 * rng.normal(size=(8, 1)), 0.1 * rng.normal(size=(1, 8)),
                         [[0.1]], dt=TS)
    st = LoopStructure(setpoint=1.0)
    r = simulate_loop((A, B, C), K, n_steps=100, ts=TS, structure=st, disturbances=Disturbances(input=WhiteNoise(0.1),
                                                                                                 seed=1))
    ref = simulate_loop((A, B, C), K, n_steps=100, ts=TS, structure=st,
                        disturbances=Disturbances(input=WhiteNoise(0.1), seed=1), method="reference")
    assert r.info["kernel"] == "generic"
    assert np.max(np.abs(r.y - ref.y)) <= 1e-12 * np.max(np.abs(ref.y))


def test_step_response_is_a_result_with_metrics():
    st = RESULTS["step_response"]
    assert isinstance(st, StepResponse)
    assert st.metrics.final_value[0] == pytest.approx(1.0, abs=1e-12)
    # settles when 1 - exp(-2 t) is within 2 %: t = ln(50) / 2 = 1.956 s, the next grid point is 2.0 s
    assert st.metrics.settling_time[0] == pytest.approx(2.0)
    Ad, Bd = c2d([[0.0]], [[1.0]], 0.1)
    d = step_response(Ad, Bd, [[1.0]], ([[1.0]], [[0.1]], [[1.0]], [[0.5]]), [1.0], dt=0.1, t_final=30.0)
    assert d.metrics.steady_state_error[0] == pytest.approx(0.0, abs=1e-12)  # integral action
    assert isinstance(RESULTS["sampled_data"], SampledDataResult)
    assert isinstance(RESULTS["simulation"], SimulationResult)
