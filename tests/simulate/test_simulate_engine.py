"""Closed-loop engine (issue 5): reference loop vs compiled kernels, observers, disturbances, metrics."""

from __future__ import annotations

import numpy as np
import pytest

from dvsc.errors import InputError, SimulationError
from dvsc.simulate import (
    Bias,
    DvscController,
    Observer,
    Samples,
    ShapedNoise,
    Sinusoids,
    WhiteNoise,
    listing_trajectory_den,
    reference_model,
    sampled_data_response,
    simulate_batch,
    simulate_obdvsc,
)

from _simloops import TS, bias_observer as _bias_observer, close as _close, left_eigenvector, place, toy as _toy

def test_kernel_equals_reference_loop_with_everything_on():
    A, B, C, G, K, phi, H = _toy()
    ctl = DvscController(A, B, G, K, phi)
    obs = _bias_observer(A, B, C)
    Ap = A.copy()
    Ap[0, 1] *= 1.05  # model mismatch in the simulated plant
    ref = reference_model(A, B, C, [1.0, 60.0, 900.0], TS)
    dist = Bias(0.3) + Sinusoids((0.2,), (3.0,)) + WhiteNoise(0.05)
    kw = dict(n_steps=400, ts=TS, reference=ref, setpoint=1.0, disturbance=dist, sensor_noise=WhiteNoise(1e-3),
              x0=[0.2, -0.1], xi0=[0.0, 0.1, 0.0], seed=11)
    r1 = simulate_obdvsc((Ap, B, C), obs, ctl, method="reference", **kw)
    r2 = simulate_obdvsc((Ap, B, C), obs, ctl, method="kernel", **kw)
    assert r1.excursions(), "scenario should leave the boundary layer"
    for k in ("y", "y_meas", "u", "u_c", "d_hat", "s_hat", "s", "x", "xi", "x_d"):
        assert _close(getattr(r1, k), getattr(r2, k)), k


def test_batch_equals_step_by_step_per_trajectory():
    A, B, C, G, K, phi, H = _toy()
    ctl = DvscController(A, B, G, K, phi)
    obs = _bias_observer(A, B, C)
    T = 70  # not a multiple of the block size
    rng = np.random.default_rng(3)
    plants = []
    for _ in range(T):
        Ap = A.copy()
        Ap[0, 1] *= 1 + 0.1 * rng.uniform(-1, 1)
        plants.append((Ap, B * (1 + 0.1 * rng.uniform(-1, 1)), C))
    x0 = rng.normal(size=(T, 2)) * 0.3
    seeds = list(range(100, 100 + T))
    dist = Bias(0.1) + ShapedNoise((np.array([[-20.0]]), np.array([[20.0]]), np.array([[1.0]]), 0.0), rms=0.05)
    ref = reference_model(A, B, C, [1.0, 60.0, 900.0], TS)
    sp = rng.uniform(-1, 1, size=T)
    br = simulate_batch(plants, obs, ctl, n_steps=300, ts=TS, x0=x0, seeds=seeds, disturbance=dist,
                        reference=ref, setpoint=sp, record="states")
    for i in (0, 37, 63, 69):
        r = simulate_obdvsc(plants[i], obs, ctl, n_steps=300, ts=TS, x0=x0[i], seed=seeds[i], disturbance=dist,
                            reference=ref, setpoint=sp[i], method="reference")
        assert _close(br.y[i], r.y) and _close(br.u[i], r.u) and _close(br.s_hat[i], r.s_hat)
        assert _close(br.x[i], r.x) and _close(br.xi[i], r.xi) and _close(br.d_hat[i], r.d_hat)
        assert br.summary["rms"][i] == pytest.approx(r.rms(), rel=1e-10)
        assert br.summary["peak_u"][i] == pytest.approx(r.peak_u(), rel=1e-12)
        assert br.summary["fraction_outside"][i] == pytest.approx(r.fraction_outside(), abs=1e-12)
        assert br.summary["reaching_violations"][i] == r.reaching_violations().size
    assert np.array_equal(br.x_final, br.x[:, -1])


def test_batch_error_loop_and_record_none_agree():
    A, B, C, G, K, phi, H = _toy()
    ctl = DvscController(A, B, G, K, phi)
    obs = Observer.plant(A, B, C, H)
    a = simulate_batch((A, B, C), obs, ctl, n_steps=200, ts=TS, n_traj=9, setpoint=np.linspace(0, 1, 9),
                       loop="error", record="outputs", metric_start=0.5)
    b = simulate_batch((A, B, C), obs, ctl, n_steps=200, ts=TS, n_traj=9, setpoint=np.linspace(0, 1, 9),
                       loop="error", record="none", metric_start=0.5)
    r = simulate_obdvsc((A, B, C), obs, ctl, n_steps=200, ts=TS, setpoint=0.5, loop="error")
    assert _close(a.y[4], r.y)
    assert np.array_equal(a.x_final, b.x_final)
    assert b.summary["rms"][4] == pytest.approx(r.rms(start=0.5), rel=1e-10)


def test_inside_boundary_layer_equals_linear_state_feedback():
    """Eq. (4.2): with x_d = 0 and |S_hat| <= phi the law is u = -F x_hat."""
    A, B, C, G, K, phi, H = _toy()
    ctl = DvscController(A, B, G, K, phi)
    obs = Observer.plant(A, B, C, H)
    x0 = np.array([0.01, 0.0])
    r = simulate_obdvsc((A, B, C), obs, ctl, n_steps=300, ts=TS, x0=x0)
    assert r.inside.all()
    F = ctl.F
    x, xh = x0.copy(), np.zeros(2)
    us = []
    for _ in range(300):
        u = float(-F @ xh)
        y = float(C[0] @ x)
        us.append(u)
        x = A @ x + B[:, 0] * u
        xh = A @ xh + B[:, 0] * u + H[:, 0] * (y - float(C[0] @ xh))
    assert np.allclose(r.u, us, rtol=1e-11, atol=1e-14 * np.max(np.abs(us)))
    assert np.allclose(ctl.F, G @ (A - (1 - K / phi) * np.eye(2)) / (G @ B).item(), rtol=1e-14)


def test_bias_estimator_converges_to_constant_input_bias():
    """Eqs. (2.26-2.28): d(k+1) = d(k) is estimated exactly in steady state."""
    A, B, C, G, K, phi, H = _toy()
    ctl = DvscController(A, B, G, K, phi)
    obs = _bias_observer(A, B, C)
    for ff in (True, False):
        r = simulate_obdvsc((A, B, C), obs, ctl, n_steps=600, ts=TS, disturbance=Bias(0.37), feedforward=ff)
        assert r.d_hat[-1] == pytest.approx(0.37, rel=1e-9)
        assert abs(r.d_hat[5] - 0.37) > 0.01  # it converged, it did not start there
    assert abs(r.y[-1]) > 1e-6  # without feedforward the bias leaves an offset
    r_ff = simulate_obdvsc((A, B, C), obs, ctl, n_steps=600, ts=TS, disturbance=Bias(0.37), feedforward=True)
    assert abs(r_ff.y[-1]) < 1e-9  # with feedforward it is cancelled


def test_disturbance_state_observer_tracks_its_own_model():
    """Eqs. (2.29-2.32): a disturbance from the observer's own (Ads, Cds) model is tracked exactly."""
    A, B, C, G, K, phi, H = _toy()
    ctl = DvscController(A, B, G, K, phi)
    w = 2 * np.pi * 2.0 * TS
    Ads = np.array([[np.cos(w), -np.sin(w)], [np.sin(w), np.cos(w)]])  # 2 Hz oscillator
    Cds = np.array([[1.0, 0.0]])
    Aa = np.block([[A, B @ Cds], [np.zeros((2, 2)), Ads]])
    Ca = np.hstack([C, np.zeros((1, 2))])
    Hd = place(Aa.T, Ca.T, [0.5, 0.52, 0.54, 0.56]).T
    obs = Observer.disturbance_state(A, B, C, Ads, Cds, Hd)
    xs = np.array([0.3, 0.1])
    d = []
    for _ in range(800):
        d.append((Cds @ xs).item())
        xs = Ads @ xs
    r = simulate_obdvsc((A, B, C), obs, ctl, n_steps=800, ts=TS, disturbance=Samples(d))
    err = np.abs(r.d_hat - r.d)
    assert err[:20].max() > 0.05
    assert err[-200:].max() < 1e-9 * np.max(np.abs(d))
    assert np.max(np.abs(r.y[-200:])) < 1e-9  # feedforward cancels it


def test_sampled_data_matches_discrete_at_samples_and_is_exact_between():
    from dvsc.lti import c2d

    Ac = np.array([[0.0, 1.0], [-4.0, -0.4]])
    Bc = np.array([[0.0], [4.0]])
    Cc = np.array([[1.0, 0.0]])
    Ad, Bd = c2d(Ac, Bc, TS)
    F = place(Ad, Bd, [0.5, 0.9])
    G = left_eigenvector(Ad - Bd @ F, 0.5, Bd)
    ctl = DvscController(Ad, Bd, G, 0.05 * 0.5, 0.05)
    H = place(Ad.T, Cc.T, [0.6, 0.65]).T
    obs = Observer.plant(Ad, Bd, Cc, H)
    kw = dict(ts=TS, n_steps=200, x0=[0.5, 0.0], disturbance=Sinusoids((0.3,), (5.0,)))
    sd = sampled_data_response((Ac, Bc, Cc), obs, ctl, n_sub=8, **kw)
    dr = simulate_obdvsc((Ad, Bd, Cc), obs, ctl, **kw)
    assert np.array_equal(sd.y_fine[::8], dr.y)
    # the last sub-step propagated by h lands on the next sample (exact ZOH matrices, no integration)
    Ah, Bh = c2d(Ac, Bc, TS / 8)
    X = sd.x_fine.reshape(200, 8, 2)
    w = dr.u + dr.d
    nxt = X[:, -1] @ Ah.T + w[:, None] * Bh[:, 0]
    assert _close(nxt, dr.x[1:], rtol=1e-12)
    assert sd.intersample_ripple() > 0


def test_seeds_are_bit_for_bit_repeatable():
    A, B, C, G, K, phi, H = _toy()
    ctl = DvscController(A, B, G, K, phi)
    obs = Observer.plant(A, B, C, H)
    dist = ShapedNoise((np.array([[-30.0]]), np.array([[30.0]]), np.array([[1.0]]), 0.0), rms=0.1) + Bias(0.05)
    runs = [simulate_obdvsc((A, B, C), obs, ctl, n_steps=300, ts=TS, disturbance=dist,
                            sensor_noise=WhiteNoise(1e-3), seed=s) for s in (7, 7, 8)]
    assert np.array_equal(runs[0].y, runs[1].y) and np.array_equal(runs[0].d, runs[1].d)
    assert not np.array_equal(runs[0].d, runs[2].d)
    b1 = simulate_batch((A, B, C), obs, ctl, n_steps=300, ts=TS, n_traj=20, disturbance=dist, seeds=5)
    b2 = simulate_batch((A, B, C), obs, ctl, n_steps=300, ts=TS, n_traj=20, disturbance=dist, seeds=5)
    assert np.array_equal(b1.y, b2.y)
    assert not np.array_equal(b1.y[0], b1.y[1])
    assert np.array_equal(ShapedNoise(dist.terms[0].system, rms=0.1, seed=3).sample(50, TS),
                          ShapedNoise(dist.terms[0].system, rms=0.1, seed=3).sample(50, TS))


def test_non_finite_state_stops_with_trajectory_and_step():
    A, B, C, G, K, phi, H = _toy()
    ctl = DvscController(A, B, G, K, phi)
    obs = Observer.plant(A, B, C, H)
    Abad = np.array([[3.0, 0.0], [0.0, 1.0]])  # unstable simulated plant
    with pytest.raises(SimulationError, match=r"trajectory 0 at step \d+"):
        simulate_obdvsc((Abad, B, C), obs, ctl, n_steps=2000, ts=TS, x0=[1.0, 0.0])
    with pytest.raises(SimulationError, match=r"trajectory 0 at step \d+"):
        simulate_obdvsc((Abad, B, C), obs, ctl, n_steps=2000, ts=TS, x0=[1.0, 0.0], method="reference")
    plants = [(A, B, C)] * 5 + [(Abad, B, C)] + [(A, B, C)] * 4
    with pytest.raises(SimulationError, match=r"trajectory 5 at step (\d+)") as ei:
        simulate_batch(plants, obs, ctl, n_steps=2000, ts=TS, x0=[1.0, 0.0])
    steps = [int(str(ei.value).split("step ")[1].split()[0])]
    for method in ("kernel", "reference"):
        with pytest.raises(SimulationError, match=r"trajectory 0 at step \d+") as e1:
            simulate_obdvsc((Abad, B, C), obs, ctl, n_steps=2000, ts=TS, x0=[1.0, 0.0], method=method)
        steps.append(int(str(e1.value).split("step ")[1].split()[0]))
    # x1(k) = 3^k x1(0) overflows after log(DBL_MAX) / log(3) = 646.07 steps; the observer's larger
    # intermediate terms (gain x innovation) can overflow up to 3 steps earlier, depending on how an
    # implementation groups the same algebra (the folded single kernel vs the plain reference step)
    k_exact = int(np.ceil(np.log(np.finfo(float).max) / np.log(3.0)))
    assert all(k_exact - 3 <= k <= k_exact for k in steps), steps


def test_flush_removes_subnormals_in_regulation():
    A, B, C, G, K, phi, H = _toy()
    ctl = DvscController(A, B, G, K, phi)
    obs = Observer.plant(A, B, C, H)
    on = simulate_obdvsc((A, B, C), obs, ctl, n_steps=8000, ts=TS, x0=[0.01, 0.0], record_states=False)
    off = simulate_obdvsc((A, B, C), obs, ctl, n_steps=8000, ts=TS, x0=[0.01, 0.0], record_states=False, flush=0.0)
    assert np.all(on.info["x_final"] == 0.0) and np.all(on.info["xi_final"] == 0.0)
    tiny = np.abs(np.concatenate([off.info["x_final"], off.info["xi_final"]]))
    # without the flush, 8000 steps later the loop is still stuck in subnormal numbers
    assert np.any((tiny > 0) & (tiny < np.finfo(float).tiny)) and np.all(tiny < np.finfo(float).tiny)


def test_power_of_two_state_scaling_changes_no_bits():
    """Why the kernel does not rescale: an exact diagonal 2^k similarity gives bit-identical scaled results."""
    A, B, C, G, K, phi, H = _toy()
    t = np.array([2.0**-30, 2.0**20])  # x = T x_s
    Ti = 1 / t
    As, Bs, Cs = A * Ti[:, None] * t[None, :], B * Ti[:, None], C * t[None, :]
    ctl = DvscController(A, B, G, K, phi)
    ctls = DvscController(As, Bs, G * t, K, phi)
    obs = Observer.plant(A, B, C, H)
    obss = Observer.plant(As, Bs, Cs, H * Ti[:, None])
    x0 = np.array([0.3, -0.2])
    r = simulate_obdvsc((A, B, C), obs, ctl, n_steps=300, ts=TS, x0=x0)
    rs = simulate_obdvsc((As, Bs, Cs), obss, ctls, n_steps=300, ts=TS, x0=x0 * Ti)
    assert np.array_equal(r.y, rs.y) and np.array_equal(r.u, rs.u)
    assert np.array_equal(r.x, rs.x * t[None, :])


def test_reference_model_tracks_setpoint_and_listing_polynomial():
    A, B, C, *_ = _toy()
    den = listing_trajectory_den(0.4)
    wn = 4000 / (0.96 * 0.4)
    assert np.roots(den)[np.argmax(np.abs(np.roots(den)))].real == pytest.approx(-10 * wn * 0.96, rel=1e-6)
    ref = reference_model(A, B, C, [1.0, 60.0, 900.0], TS)
    xd = ref.generate(2.0, 400)
    assert float(C[0] @ xd[-1]) == pytest.approx(2.0, rel=1e-10)
    assert np.allclose(np.sort(np.abs(np.linalg.eigvals(ref.A_ref))), np.sort(np.abs(np.exp(np.roots([1, 60, 900]) * TS))))
    assert ref.p_ref == pytest.approx((C @ np.linalg.solve(np.eye(2) - A + B @ ref.F_d, B)).item(), rel=1e-14)


def test_shaped_noise_rms_and_discretization_methods():
    sysf = (np.array([[0.0, 1.0], [-(2 * np.pi * 5) ** 2, -2 * 0.3 * 2 * np.pi * 5]]), np.array([[0.0], [1.0]]),
            np.array([[(2 * np.pi * 5) ** 2, 0.0]]), 0.0)
    for method in ("exact", "zoh"):
        sn = ShapedNoise(sysf, rms=0.2, method=method)
        assert sn.discrete(TS).stationary_rms() == pytest.approx(0.2, rel=1e-12)
        d = sn.sample(200_000, TS, seed=1)
        assert np.sqrt(np.mean(d * d)) == pytest.approx(0.2, rel=0.05)
    # with a given intensity both methods agree at low frequency: same stationary variance for ts << 1/f
    e = ShapedNoise(sysf, intensity=1.0, method="exact").discrete(1e-4).stationary_rms()
    z = ShapedNoise(sysf, intensity=1.0, method="zoh").discrete(1e-4).stationary_rms()
    assert e == pytest.approx(z, rel=0.02)


def test_metrics_on_a_known_response():
    A, B, C, G, K, phi, H = _toy()
    ctl = DvscController(A, B, G, K, phi)
    obs = Observer.plant(A, B, C, H)
    r = simulate_obdvsc((A, B, C), obs, ctl, n_steps=500, ts=TS, setpoint=1.0, loop="error", tpi=100.0)
    e = r.y - 1.0
    assert r.rms() == pytest.approx(np.sqrt(np.mean(e**2)))
    assert r.three_sigma(start=1.0) == pytest.approx(3 * np.std(e[100:]))
    assert r.off_track_percent(start=2.0) == pytest.approx(100 * np.max(np.abs(e[200:])) * 100.0)
    ts2 = r.settling_time()
    k = round(ts2 / TS)
    assert np.all(np.abs(e[k:]) <= 0.02) and np.abs(e[k - 1]) > 0.02
    assert r.peak_u() == pytest.approx(np.max(np.abs(r.u)))
    assert 0.0 < r.fraction_outside() < 1.0
    ex = r.excursions()
    assert ex and ex[0][0] == np.flatnonzero(~r.inside)[0]
    viol = r.reaching_violations()
    a = np.abs(r.s_hat)
    assert all(a[k] > phi and a[k + 1] >= a[k] for k in viol)
    assert r.reaching_condition_held() == (viol.size == 0)
    import json

    json_ready = json.loads(json.dumps(r.to_dict()))
    assert json_ready["metrics"]["settling_time"] == pytest.approx(ts2)
    assert len(json_ready["y"]) == 500


def test_input_errors_name_the_argument():
    A, B, C, G, K, phi, H = _toy()
    ctl = DvscController(A, B, G, K, phi)
    obs = Observer.plant(A, B, C, H)
    with pytest.raises(InputError, match="setpoint"):
        simulate_obdvsc((A, B, C), obs, ctl, n_steps=10, ts=TS, setpoint=1.0)  # no reference model
    with pytest.raises(InputError, match="n_steps"):
        simulate_obdvsc((A, B, C), obs, ctl, n_steps=0, ts=TS)
    with pytest.raises(InputError, match="ShapedNoise"):
        ShapedNoise((A, B, C, 0.0))
    with pytest.raises(InputError, match="plant B"):
        simulate_obdvsc((A, np.ones(3), C), obs, ctl, n_steps=10, ts=TS)


def test_plot_draws_three_panels():
    A, B, C, G, K, phi, H = _toy()
    ctl = DvscController(A, B, G, K, phi)
    obs = Observer.plant(A, B, C, H)
    r = simulate_obdvsc((A, B, C), obs, ctl, n_steps=50, ts=TS, x0=[0.5, 0], tpi=100.0)
    fig = r.plot()
    assert len(fig.axes) == 3
    import matplotlib.pyplot as plt

    plt.close(fig)


# ---------------------------------------------------------------- in-kernel noise (counter streams)
def test_counter_normals_numpy_equals_compiled_and_is_gaussian():
    """The numpy reference generator and the compiled one give the same bits (slow path included)."""
    from scipy import stats

    from dvsc.simulate import _rng, _rng_jit

    base, gamma = _rng.stream_keys(np.random.SeedSequence(42), np.arange(2))
    c = np.arange(20_000, dtype=np.uint64)
    x = _rng.normals(base[0], gamma[0], c)
    y = np.empty(c.size)
    _rng_jit.normals_compiled(base[0], gamma[0], np.uint64(0), y)
    assert np.array_equal(x, y)
    w = _rng.WI[(_rng.mix64(base[0] + gamma[0] * (c + np.uint64(1))) & np.uint64(255)).astype(int)]
    assert w.size == c.size  # (the slow path is exercised: ~1.5 % of draws)
    z = np.empty(400_000)
    _rng_jit.normals_compiled(base[1], gamma[1], np.uint64(0), z)
    assert abs(z.mean()) < 0.01 and abs(z.std() - 1) < 0.01
    assert stats.kstest(z, "norm").pvalue > 1e-4
    assert np.mean(np.abs(z) > 3) == pytest.approx(2 * stats.norm.sf(3), rel=0.1)  # tails (slow path)
    assert not np.array_equal(x[:100], z[:100])


def test_batch_seeded_noise_is_fused_and_equals_the_reference_stream():
    """Batch seeding: trajectory i of simulate_batch(seeds=s) == simulate_obdvsc(seed=Stream(s, i))."""
    from dvsc.simulate.signals import Stream

    A, B, C, G, K, phi, H = _toy()
    ctl = DvscController(A, B, G, K, phi)
    obs = _bias_observer(A, B, C)
    shp = ShapedNoise((np.array([[0.0, 1.0], [-400.0, -8.0]]), np.array([[0.0], [1.0]]), np.array([[400.0, 0.0]]), 0.0),
                      rms=0.05)
    dist = Bias(0.1) + shp + WhiteNoise(0.02)
    kw = dict(n_steps=250, ts=TS, disturbance=dist, sensor_noise=WhiteNoise(1e-3), x0=[0.1, 0.0])
    br = simulate_batch((A, B, C), obs, ctl, n_traj=70, seeds=5, record="states", **kw)
    for i in (0, 41, 69):
        r = simulate_obdvsc((A, B, C), obs, ctl, seed=Stream(5, i), method="reference", **kw)
        for k in ("y", "u", "s_hat", "d_hat", "d", "x", "xi"):
            assert _close(getattr(br, k)[i], getattr(r, k)), (i, k)
    r0 = simulate_obdvsc((A, B, C), obs, ctl, seed=5, **kw)  # Stream(s, 0) is s
    assert _close(br.y[0], r0.y) and _close(br.d[0], r0.d)
    # one seed per trajectory: trajectory i == simulate_obdvsc(seed=seeds[i]); also fused
    bp = simulate_batch((A, B, C), obs, ctl, n_traj=3, seeds=[9, 10, 11], record="outputs", **kw)
    r = simulate_obdvsc((A, B, C), obs, ctl, seed=10, method="reference", **kw)
    assert _close(bp.y[1], r.y) and _close(bp.d[1], r.d)
    # independent of the thread count, bit for bit
    b1 = simulate_batch((A, B, C), obs, ctl, n_traj=70, seeds=5, record="outputs", threads=1, **kw)
    assert np.array_equal(b1.y, br.y) and np.array_equal(b1.d, br.d)


def test_single_kernel_fused_noise_equals_reference_and_record_selection():
    A, B, C, G, K, phi, H = _toy()
    ctl = DvscController(A, B, G, K, phi)
    obs = _bias_observer(A, B, C)
    ref = reference_model(A, B, C, [1.0, 60.0, 900.0], TS)
    shp = ShapedNoise((np.array([[-20.0]]), np.array([[20.0]]), np.array([[1.0]]), 0.0), rms=0.05, method="exact")
    kw = dict(n_steps=400, ts=TS, reference=ref, setpoint=0.5, disturbance=shp + Sinusoids((0.1,), (2.0,)),
              sensor_noise=WhiteNoise(1e-3), seed=3)
    r1 = simulate_obdvsc((A, B, C), obs, ctl, method="reference", **kw)
    r2 = simulate_obdvsc((A, B, C), obs, ctl, **kw)
    for k in ("y", "y_meas", "u", "u_c", "d", "d_hat", "s_hat", "s", "x", "xi", "x_d"):
        assert _close(getattr(r1, k), getattr(r2, k)), k
    r3 = simulate_obdvsc((A, B, C), obs, ctl, record=("y", "u"), record_states=False, **kw)
    # (another compiled kernel: multiply-add contraction may round differently, so to 1e-12, not bits)
    assert _close(r3.y, r2.y) and _close(r3.u, r2.u)
    assert r3.s_hat is None and r3.d is None and r3.x is None
    assert _close(r3.info["x_final"], r2.x[-1])
    r4 = simulate_obdvsc((A, B, C), obs, ctl, record=("y", "u"), record_states=False, **kw)
    assert np.array_equal(r3.y, r4.y)  # the same call repeats bit for bit
    # a numpy Generator still draws rng.standard_normal (materialised, not fused)
    g = simulate_obdvsc((A, B, C), obs, ctl, n_steps=50, ts=TS, disturbance=WhiteNoise(0.1),
                        seed=np.random.default_rng(4))
    assert np.array_equal(g.d, 0.1 * np.random.default_rng(4).standard_normal(50))
    with pytest.raises(InputError, match="record"):
        simulate_obdvsc((A, B, C), obs, ctl, record=("y", "bogus"), **kw)


def test_time_vector_is_built_lazily_with_the_same_values():
    """``t`` is built on first access (long runs); values, ``n_steps``, pickling and copies as if eager."""
    import copy
    import dataclasses
    import pickle

    A, B, C, G, K, phi, H = _toy()
    ctl = DvscController(A, B, G, K, phi)
    obs = Observer.plant(A, B, C, H)
    for method in ("kernel", "reference"):
        r = simulate_obdvsc((A, B, C), obs, ctl, n_steps=37, ts=TS, x0=[0.01, 0.0], method=method)
        assert r.n_steps == 37
        for q in (r, pickle.loads(pickle.dumps(r)), copy.deepcopy(r), dataclasses.replace(r, tpi=1.0)):
            t = np.arange(37, dtype=float)
            t *= TS
            assert q.t.dtype == float and np.array_equal(q.t, t)
            assert q.n_steps == 37
        assert r.t is r.t  # built once
        with pytest.raises(dataclasses.FrozenInstanceError):
            r.t = np.zeros(37)
