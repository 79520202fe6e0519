"""Disturbance models (issue 10.1): exact sampling, PSD convention, PSD-table validation, Kalman weights."""

from __future__ import annotations

import control
import numpy as np
import pytest

from dvsc.design.implemented import kalman_weights
from dvsc.errors import InputError
from dvsc.models.disturbances import (
    as_disturbances,
    force_noise,
    nrro,
    nrro_psd,
    rro,
    sensor_noise,
    stationary_covariance,
)

TS = 25e-6


def test_exact_sampling_keeps_the_continuous_variance_and_correlation():
    # first-order filter 1/(tau s + 1) driven by white noise of intensity q: stationary
    # variance q / (2 tau), autocorrelation exp(-|t| / tau) -- the sampled sequence must keep both
    tau, q = 3e-4, 2.5e-3
    d = nrro(control.tf([1.0], [tau, 1.0]), intensity=q)
    m = d.discrete(TS)
    assert m.variance() == pytest.approx(q / (2 * tau), rel=1e-12)
    assert m.A[0, 0] == pytest.approx(np.exp(-TS / tau), rel=1e-14)
    # second order (a flutter mode): variance q / (4 zeta w^3) for 1/(s^2 + 2 zeta w s + w^2)
    w, z = 2 * np.pi * 1500.0, 0.05
    d2 = nrro(control.tf([1.0], [1.0, 2 * z * w, w * w]), intensity=q)
    assert d2.variance(TS) == pytest.approx(q / (4 * z * w**3), rel=1e-10)


def test_psd_convention_one_sided_and_zoh_low_frequency_level():
    q = 1e-6
    d = nrro(control.tf([1.0], [1e-3, 1.0]), intensity=q, method="zoh")
    m = d.discrete(TS)
    # held white sequence of variance q/ts: the low-frequency one-sided PSD is 2 q
    assert m.psd([0.0])[0] == pytest.approx(2 * q, rel=1e-9)
    f = np.linspace(0.0, 0.5 / TS, 200001)
    assert np.trapezoid(m.psd(f), f) == pytest.approx(m.variance(), rel=1e-6)
    # white sensor noise: flat 2 ts sigma^2
    s = sensor_noise(0.02).discrete(TS)
    assert np.allclose(s.psd([0.0, 1e3, 1.9e4]), 2 * TS * 0.02**2)


def test_rms_scaling_is_exact_and_discrete_filters_must_run_at_the_controller_rate():
    d = nrro(control.tf([2 * np.pi * 800.0], [1.0, 2 * np.pi * 800.0]), rms=0.037)
    assert np.sqrt(d.variance(TS)) == pytest.approx(0.037, rel=1e-12)
    dd = nrro(control.tf([0.3], [1.0, -0.7], TS), rms=0.01)
    assert np.sqrt(dd.variance(TS)) == pytest.approx(0.01, rel=1e-12)
    with pytest.raises(InputError, match="controller runs at ts"):
        dd.discrete(2 * TS)


def test_harmonics_and_their_nyquist_check():
    d = rro(120.0, [0.1, 0.05], [10.0, -30.0], orders=[1, 4])
    assert d.variance() == pytest.approx((0.1**2 + 0.05**2) / 2)
    x = d.sample(20000, TS)
    assert np.sqrt(np.mean(x**2)) == pytest.approx(d.rms, rel=2e-3)
    with pytest.raises(InputError, match="harmonic 200 at 24000 Hz is at or above the Nyquist"):
        rro(120.0, [0.1], orders=[200]).check_rate(TS)


def test_psd_table_variance_and_refusals():
    t = nrro_psd([0.0, 1000.0, 3000.0, 30000.0], [1e-6, 2e-6, 0.0, 0.0])
    assert t.variance(TS) == pytest.approx(1e-3 * 1.5 + 2e-6 * 2000 / 2)
    with pytest.raises(InputError, match="strictly increasing; entry 2 \\(1000 Hz\\) follows 2000 Hz"):
        nrro_psd([0.0, 2000.0, 1000.0], [1.0, 1.0, 1.0])
    with pytest.raises(InputError, match="strictly increasing"):
        nrro_psd([0.0, 10.0, 10.0], [1.0, 1.0, 1.0])
    with pytest.raises(InputError, match="PSD values must be >= 0 .* entry 1 at 10 Hz is -1"):
        nrro_psd([0.0, 10.0], [1.0, -1.0])
    with pytest.raises(InputError, match="must be >= 0 Hz"):
        nrro_psd([-1.0, 10.0], [1.0, 1.0])
    with pytest.raises(InputError, match="at least two points"):
        nrro_psd([10.0], [1.0])
    with pytest.raises(InputError, match="zero everywhere"):
        nrro_psd([0.0, 10.0], [0.0, 0.0])
    with pytest.raises(InputError, match="psd must have 2 entries"):
        nrro_psd([0.0, 10.0], [1.0, 1.0, 1.0])
    with pytest.raises(InputError, match="at or above the Nyquist"):
        nrro_psd([21000.0, 30000.0], [1.0, 1.0]).variance(TS)


@pytest.mark.parametrize("call,match", [
    (lambda: nrro(control.tf([1.0], [1.0, -1.0]), rms=1.0), "strictly stable"),
    (lambda: nrro(control.tf([1.0], [1.0, 0.0]), rms=1.0), "strictly stable"),
    (lambda: nrro(control.tf([1.0, 1.0], [1.0, 2.0]), rms=1.0), "strictly proper"),
    (lambda: nrro(control.tf([1.0], [1.0, 2.0]), rms=1.0, intensity=1.0), "exactly one of"),
    (lambda: nrro(control.tf([1.0], [1.0, 1.2], TS), rms=1.0), "strictly stable"),
    (lambda: nrro(control.tf([1.0], [1.0, 2.0]), rms=1.0, where="head"), "where must be one of"),
    (lambda: force_noise(), "give std= \\(white\\) or filter="),
    (lambda: sensor_noise(-1.0), "std must be > 0"),
    (lambda: rro(120.0, [-0.1]), "amplitudes must be >= 0"),
    (lambda: rro(120.0, [0.1, 0.2], orders=[1, 1]), "distinct integers"),
    (lambda: as_disturbances([sensor_noise(0.1), sensor_noise(0.2)]), "used twice"),
    (lambda: as_disturbances([3.0]), "must be a disturbance model"),
])
def test_bad_disturbances_are_refused(call, match):
    with pytest.raises(InputError, match=match):
        call()


def test_stationary_covariance_matches_the_series_and_checks_its_residual():
    rng = np.random.default_rng(3)
    A = rng.standard_normal((6, 6))
    A *= 0.95 / np.max(np.abs(np.linalg.eigvals(A)))
    B = rng.standard_normal((6, 2))
    P, res = stationary_covariance(A, B @ B.T)
    S, Ak = np.zeros((6, 6)), np.eye(6)
    for _ in range(3000):
        S += Ak @ B @ B.T @ Ak.T
        Ak = A @ Ak
    assert np.allclose(P, S, rtol=1e-9, atol=1e-12) and res < 1e-13
    with pytest.raises(InputError, match="strictly stable"):
        stationary_covariance([[1.0]], [[1.0]])


def test_kalman_weights_from_the_disturbance_statistics():
    A, B, C = np.array([[1.0, TS], [0.0, 1.0]]), np.array([[0.5 * TS**2], [TS]]), np.array([[1.0, 0.0]])
    flutter = nrro(control.tf([1.0], [1e-4, 1.0]), rms=0.02)
    shaped_force = force_noise(filter=control.tf([1.0], [1e-3, 1.0]), rms=2e-3, name="windage")
    G, Q, R = kalman_weights((A, B, C), [force_noise(1e-3), shaped_force, sensor_noise(0.01), flutter,
                                         rro(120.0, [0.1])], ts=TS)
    assert np.array_equal(G, B)
    assert Q[0, 0] == pytest.approx(1e-6 + 4e-6, rel=1e-12)
    assert R[0, 0] == pytest.approx(1e-4 + 4e-4, rel=1e-12)
    with pytest.raises(InputError, match="no random input disturbance"):
        kalman_weights((A, B, C), [sensor_noise(0.01)], ts=TS)
    with pytest.raises(InputError, match="no random output or sensor disturbance"):
        kalman_weights((A, B, C), [force_noise(0.01)], ts=TS)
