"""Target filter loops (Sections 3.1.1-3.1.2, 5.2) and LQG/LTR recovery (Sections 3.1-3.2)."""

from __future__ import annotations

import control
import numpy as np
import pytest

from dvsc.analysis import freqresp_batch, recovery_error, singular_values, target_loop
from dvsc.design.ltr import compensator, compensator_matrices, lqg_ltr, recover_target
from dvsc.design.target import (
    chapter5_target_filter,
    target_filter,
    target_noise_input,
)
from dvsc.errors import DesignError, InputError
from dvsc.models import augment_integrators, disk_drive_plant, disk_drive_plant_discrete, rpv_plant


@pytest.fixture(scope="module")
def rpv():
    P = rpv_plant()
    return tuple(np.asarray(M, dtype=float) for M in (P.A, P.B, P.C))


@pytest.mark.parametrize("method", ["athans", "odell"])
@pytest.mark.parametrize("ts", [None, 1e-4])
def test_rpv_target_crossover_near_10_rad_s(rpv, method, ts):
    """Example 3.1: mu = 1/10^2 gives a target crossover near 10 rad/s (Figures 3.4, 3.10)."""
    A, B, C = rpv
    tf = target_filter(A, B, C, method=method, crossover=10.0, ts=ts)
    lr = target_loop(tf.A, tf.C, tf.H, np.logspace(-3, 5, 400), dt=tf.dt)
    assert 8.0 <= lr.crossover_min <= lr.crossover <= 14.0
    assert tf.mu == pytest.approx(0.01)
    assert tf.kalman.residual <= 1e-10
    ev = tf.observer_poles
    assert np.all(np.abs(ev) < 1) if ts else np.all(ev.real < 0)
    assert tf.A.shape == (8, 8) and tf.H.shape == (8, 2)


def test_odell_noise_model_gives_identity_over_s(rpv):
    """Eq. 3.19: with L = [L_low; L_high], C_d (sI - A_d)^-1 L = I/s at every s (exact)."""
    A, B, C = rpv
    L = target_noise_input(A, B, C, method="odell")
    Aa, Ba, Ca = augment_integrators(A, B, C)
    w = np.logspace(-2, 3, 50)
    G = freqresp_batch(Aa, L, Ca, None, w)
    ref = np.eye(2)[None] / (1j * w)[:, None, None]
    assert np.max(np.abs(G - ref) / np.abs(ref[:, :1, :1])) <= 1e-9


@pytest.mark.parametrize("method", ["athans", "odell"])
def test_kalman_frequency_domain_equality(rpv, method):
    """Eq. 3.15: sigma_i(I + G_kf) = sqrt(1 + sigma_i^2(C_d Phi L)/mu) (continuous Kalman filter)."""
    A, B, C = rpv
    tf = target_filter(A, B, C, method=method, crossover=10.0)
    w = np.logspace(-2, 4, 60)
    Gkf = freqresp_batch(tf.A, tf.H, tf.C, None, w)
    GL = freqresp_batch(tf.A, tf.L, tf.C, None, w)
    lhs = singular_values(np.eye(2) + Gkf)
    rhs = np.sqrt(1 + singular_values(GL) ** 2 / tf.mu)
    np.testing.assert_allclose(lhs, rhs, rtol=1e-8)


def test_athans_matches_python_control_lqe(rpv):
    A, B, C = rpv
    tf = target_filter(A, B, C, method="athans", crossover=10.0)
    L = tf.L
    Lpc, _, _ = control.lqe(tf.A, np.eye(8), tf.C, L @ L.T, 0.01 * np.eye(2))
    np.testing.assert_allclose(tf.H, Lpc, rtol=1e-7, atol=1e-7 * np.abs(Lpc).max())
    # eqs. 3.16-3.17
    Ai = np.linalg.inv(A)
    np.testing.assert_allclose(L[:2], -np.linalg.inv(C @ Ai @ B), rtol=1e-12)
    np.testing.assert_allclose(L[2:], C.T @ np.linalg.inv(C @ C.T), rtol=1e-12)


def test_discrete_target_uses_continuous_data_and_prediction_gain(rpv):
    """ERRATA on listing B.2: lqed on continuous data, H = A_d M, augmented plant sampled once."""
    A, B, C = rpv
    tf = target_filter(A, B, C, method="odell", crossover=10.0, ts=1e-4)
    from dvsc.lti import c2d, lqed

    Aa, Ba, Ca = augment_integrators(A, B, C)
    Ad, Bd = c2d(Aa, Ba, 1e-4)
    np.testing.assert_allclose(tf.A, Ad, rtol=1e-14)
    np.testing.assert_allclose(tf.B, Bd, rtol=1e-14)
    k = lqed(Aa, np.eye(8), Ca, tf.L @ tf.L.T, 0.01 * np.eye(2), 1e-4)
    np.testing.assert_allclose(tf.H, Ad @ k.M, rtol=1e-12)
    np.testing.assert_allclose(tf.M, k.M, rtol=1e-12)
    # at ts = 1e-4 the discrete target loop follows the continuous one below ~100 rad/s
    tc = target_filter(A, B, C, method="odell", crossover=10.0)
    w = np.logspace(-2, 2, 40)
    sd = singular_values(freqresp_batch(tf.A, tf.H, tf.C, None, w, dt=1e-4))
    sc = singular_values(freqresp_batch(tc.A, tc.H, tc.C, None, w))
    assert np.max(np.abs(20 * np.log10(sd / sc))) < 0.1


def test_singular_A_is_a_clear_error_and_shift_is_opt_in():
    """Section 3.1.2: A^-1 must exist; 'shifting' is explicit (the disk drive has a pole at 0)."""
    P = disk_drive_plant()
    A, B, C = (np.asarray(M) for M in (P.A, P.B, P.C))
    with pytest.raises(DesignError, match="A is singular.*shift"):
        target_filter(A, B, C, method="odell", crossover=1000.0)
    with pytest.raises(DesignError, match="A is singular"):
        target_noise_input(A, B, C, method="athans")
    Ls = target_noise_input(A, B, C, method="odell", shift=-1.0)
    As = A + np.eye(4)
    np.testing.assert_allclose(Ls[1:], np.linalg.solve(As, B) @ np.linalg.inv(C @ np.linalg.solve(As, B)), rtol=1e-10)
    with pytest.raises(InputError, match="method"):
        target_noise_input(A, B, C, method="kalman")


def test_chapter_5_target_filter_closed_form():
    """ERRATA: P = p e1 e1', p^2 = q (p + 1), H = p/(1+p) e1; crossover (2/ts) asin(h/2)."""
    Pd = disk_drive_plant_discrete()
    A, B, C = (np.asarray(M) for M in (Pd.A, Pd.B, Pd.C))
    tf = chapter5_target_filter(A, C, B=B, ts=Pd.dt)
    q = 0.05**2
    p = (q + np.sqrt(q * q + 4 * q)) / 2
    h = p / (1 + p)
    assert tf.kalman.P[0, 0] == pytest.approx(p, rel=1e-12)
    assert tf.H[0, 0] == pytest.approx(h, rel=1e-12)
    # the other entries vanish relative to each state's scale (B spans 4e-4 .. 1.5e11)
    assert np.all(np.abs(tf.H[1:, 0]) <= 1e-12 * np.abs(B[1:, 0]))
    lr = target_loop(tf.A, tf.C, tf.H, np.logspace(1, 6, 700), dt=tf.dt)
    assert 1000.0 <= lr.crossover <= 1300.0
    assert lr.crossover == pytest.approx(2 / Pd.dt * np.arcsin(h / 2), rel=1e-10)
    assert np.all(np.abs(tf.observer_poles) < 1)  # condition 1 of Conjecture 4.1


def test_rpv_lqr_gain_matches_python_control(rpv):
    A, B, C = rpv
    Aa, Ba, Ca = augment_integrators(A, B, C)
    tf = target_filter(A, B, C, method="athans", crossover=10.0)
    (d,) = lqg_ltr(Aa, Ba, Ca, tf.H, [1e-1])
    K, _, _ = control.lqr(Aa, Ba, Ca.T @ Ca, 0.1 * np.eye(2))
    np.testing.assert_allclose(d.F, K, rtol=1e-8, atol=1e-10 * np.abs(K).max())


@pytest.mark.parametrize("method", ["athans", "odell"])
@pytest.mark.parametrize("ts", [None, 1e-4])
def test_rpv_recovery_approaches_target_as_rho_falls(rpv, method, ts):
    """Figures 3.5-3.6, 3.11-3.12: the compensator loop recovers the target as rho -> 0."""
    A, B, C = rpv
    tf = target_filter(A, B, C, method=method, crossover=10.0, ts=ts)
    rhos = [1e-1, 1e-5, 1e-10, 1e-15]
    ds = recover_target(tf, rhos)
    w = np.logspace(-3, 5, 200)
    recs = [recovery_error(d.A, d.B, d.C, d.F, d.H, w, dt=d.dt) for d in ds]
    wct = recs[0].target_crossover
    gaps = [abs(np.log(r.compensator_crossover / wct)) for r in recs]
    errs = [r.max_relative_error_db_below_crossover for r in recs]
    assert all(a > b for a, b in zip(gaps, gaps[1:]))
    assert all(a > b for a, b in zip(errs, errs[1:]))
    assert errs[-1] < -18.0
    # at rho = 1e-15 the Riccati solution is still accurate (issue "Foundation")
    assert ds[-1].riccati_residual <= 1e-10
    for d in ds:
        ev = d.closed_loop_poles
        assert np.all(np.abs(ev) < 1) if ts else np.all(ev.real < 0)


def test_dlqr_discretization_option(rpv):
    A, B, C = rpv
    tf = target_filter(A, B, C, method="odell", crossover=10.0, ts=1e-4)
    (d1,) = recover_target(tf, [1e-5], discretization="lqrd")
    (d2,) = recover_target(tf, [1e-5], discretization="dlqr")
    assert d1.discretization == "lqrd" and d2.discretization == "dlqr"
    np.testing.assert_allclose(d1.A, d2.A)
    # different costs (continuous vs discrete), but at ts = 1e-4 the ratio Q/R is nearly
    # the same (Qd ~ Q ts, Rd ~ R ts), so the gains differ only slightly
    rel = np.abs(d1.F - d2.F).max() / np.abs(d1.F).max()
    assert 0 < rel < 1e-2
    with pytest.raises(InputError, match="discretization"):
        recover_target(tf, [1e-5], discretization="tustin")


def _simulate_observer(A, B, C, F, Hgain, ys, form):
    """Time-domain observer recursions of eqs. 3.20-3.24; returns u(k)."""
    n = A.shape[0]
    x = np.zeros(n)
    us = []
    for y in ys:
        if form == "prediction":
            u = -F @ x
            x = A @ x + B @ u + Hgain @ (y - C @ x)
        elif form == "current":
            xf = x + Hgain @ (y - C @ x)  # eq. 3.23
            u = -F @ xf  # eq. 3.24
            x = A @ x + B @ u + A @ Hgain @ (y - C @ x)  # eq. 3.22
        else:  # predicting version of the current observer: eq. 3.22 alone with u = -F x(k|k-1)
            u = -F @ x
            x = A @ x + B @ u + A @ Hgain @ (y - C @ x)
        us.append(u)
    return np.array(us)


@pytest.mark.parametrize("form", ["prediction", "current", "predicting_current"])
def test_compensator_forms_match_the_observer_recursions(form):
    """K(z) for each observer form (eqs. 3.20-3.24) reproduces u = -K y of the recursions."""
    rng = np.random.default_rng(4)
    n, m, p = 4, 1, 2
    A = rng.standard_normal((n, n)) * 0.4
    B = rng.standard_normal((n, m))
    C = rng.standard_normal((p, n))
    F = rng.standard_normal((m, n)) * 0.3
    Hg = rng.standard_normal((n, p)) * 0.2
    ys = rng.standard_normal((40, p))
    u_ref = _simulate_observer(A, B, C, F, Hg, ys, form)
    Ak, Bk, Ck, Dk = compensator_matrices(A, B, C, F, Hg, form=form, discrete=True)
    xi = np.zeros(n)
    u = []
    for y in ys:
        u.append(-(Ck @ xi + Dk @ y))
        xi = Ak @ xi + Bk @ y
    np.testing.assert_allclose(np.array(u), u_ref, rtol=1e-11, atol=1e-12)
    K = compensator(A, B, C, F, Hg, form=form, dt=0.1)
    assert K.dt == 0.1 and K.nstates == n


def test_continuous_compensator_and_form_checks(rpv):
    A, B, C = rpv
    F = np.ones((2, 6))
    H = np.ones((6, 2))
    K = compensator(A, B, C, F, H)
    np.testing.assert_allclose(K.A, A - B @ F - H @ C)
    np.testing.assert_allclose(K.B, H)
    np.testing.assert_allclose(K.C, F)
    with pytest.raises(InputError, match="discrete"):
        compensator(A, B, C, F, H, form="current")
    with pytest.raises(InputError, match="form"):
        compensator(A, B, C, F, H, form="filter", dt=0.1)


def test_statespace_input_and_json(rpv):
    import json

    tf = target_filter(rpv_plant(), method="athans", crossover=10.0)
    A, B, C = rpv
    tf2 = target_filter(A, B, C, method="athans", crossover=10.0)
    np.testing.assert_allclose(tf.H, tf2.H, rtol=1e-14)
    (d,) = recover_target(tf, [1e-5])
    s = json.dumps({"target": tf.to_dict(), "design": d.to_dict()})
    assert "riccati_residual" in s
    with pytest.raises(InputError, match="continuous"):
        target_filter(control.c2d(rpv_plant(), 0.01), method="athans", crossover=10.0)
