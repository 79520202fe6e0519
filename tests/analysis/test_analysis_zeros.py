"""Transmission zeros and their kinds (issues 11.4, 15.7): sampling, continuous rhp/lhp, delay, the -1 pair."""

from __future__ import annotations

import control
import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from dvsc.analysis import classify_zeros, transmission_zeros
from dvsc.lti import c2d, c2d_delay
from dvsc.models import disk_drive_plant, disk_drive_plant_discrete


def integrators(k: int):
    """1/s^k as a continuous state space (a chain of k integrators)."""
    return control.ss(control.tf([1.0], [1.0] + [0.0] * k))


def test_double_integrator_zero_at_minus_one_is_expected_not_a_warning():
    """Issue 15.7: ZOH of 1/s^2 has its zero at exactly z = -1 for every ts; it is explained, not flagged."""
    for ts in (1e-4, 4e-5, 0.1):
        P = integrators(2)
        (zi,) = classify_zeros(control.c2d(P, ts), continuous=P)
        assert zi.kind == "integrator-pair(-1)" and not zi.outside_unit_circle
        assert zi.z == pytest.approx(-1.0, abs=1e-12)
        assert "expected" in zi.explanation and zi.s.imag == pytest.approx(np.pi / ts, rel=1e-9)
        (zi,) = classify_zeros(control.c2d(P, ts))  # named without the continuous model, too
        assert zi.kind == "integrator-pair(-1)"


def test_triple_integrator_sampling_zeros_are_euler_frobenius_roots():
    """Astrom-Hagander-Sternby: ZOH of 1/s^3 has zeros -2 +- sqrt(3) (roots of z^2 + 4z + 1), one outside."""
    P = integrators(3)
    zs = classify_zeros(control.c2d(P, 0.01), continuous=P)
    assert [z.kind for z in zs] == ["sampling", "sampling"]
    np.testing.assert_allclose([z.z.real for z in zs], [-2 - np.sqrt(3), -2 + np.sqrt(3)], rtol=1e-10)
    assert [z.outside_unit_circle for z in zs] == [True, False]
    assert "limits loop recovery" in zs[0].explanation and "relative degree 3" in zs[0].explanation


def test_continuous_rhp_zero_is_named_as_such_with_its_location():
    """Issue 11: 'the warning blamed sampling zeros where the zeros were genuine right-half-plane zeros'."""
    P = control.ss(control.tf([1.0, -2.0], [1.0, 4.0, 6.0, 4.0, 1.0]))  # (s - 2)/(s + 1)^4
    ts = 0.01
    zs = classify_zeros(control.c2d(P, ts), continuous=P)
    kinds = sorted(z.kind for z in zs)
    assert kinds == ["continuous-rhp", "sampling", "sampling"]
    rhp = next(z for z in zs if z.kind == "continuous-rhp")
    assert rhp.z.real == pytest.approx(np.exp(2 * ts), rel=1e-4) and rhp.outside_unit_circle
    assert "s = 2 rad/s" in rhp.explanation and "non-minimum-phase" in rhp.explanation
    lhp = control.ss(control.tf([1.0, 3.0], [1.0, 3.0, 2.0]))  # (s + 3)/((s + 1)(s + 2))
    (z,) = classify_zeros(control.c2d(lhp, ts), continuous=lhp)
    assert z.kind == "continuous-lhp" and z.z.real == pytest.approx(np.exp(-3 * ts), rel=1e-4)


def test_fractional_delay_zero_is_tracked_from_zero_delay():
    """Double integrator, input delay 0.4 sample: zeros -4 (the sampling zero moved out from -1) and -1/9 (the delay's)."""
    A, B, C = np.array([[0.0, 1.0], [0.0, 0.0]]), np.array([[0.0], [1.0]]), np.array([[1.0, 0.0]])
    ts, theta = 1e-3, 0.4
    Ad, Bd = c2d_delay(A, B, ts, theta * ts)
    Pd = control.ss(Ad, Bd, np.hstack([C, [[0.0]]]), 0, ts)
    zs = classify_zeros(Pd, continuous=control.ss(A, B, C, 0), delay=theta * ts)
    by = {z.kind: z for z in zs}
    # closed form: (1-t)^2 z^2 + (1 + 2t - 2t^2) z + t^2 = 0 for delay t samples
    roots = np.sort(np.roots([(1 - theta) ** 2, 1 + 2 * theta - 2 * theta**2, theta**2]).real)
    assert by["sampling"].z.real == pytest.approx(roots[0], rel=1e-10) and by["sampling"].outside_unit_circle
    assert by["delay"].z.real == pytest.approx(roots[1], rel=1e-10) and "0.4 sample" in by["delay"].explanation


def test_chapter5_drive_sampling_zero_limits_recovery():
    """Chapter 5 drive (eqs. 5.7-5.10, relative degree 4): the sampling zero at -9.68 is what limits recovery."""
    zs = classify_zeros(disk_drive_plant_discrete(), continuous=disk_drive_plant())
    assert [z.kind for z in zs] == ["sampling"] * 3
    assert zs[0].z.real == pytest.approx(-9.6813, abs=1e-4) and zs[0].outside_unit_circle
    assert not zs[1].outside_unit_circle and not zs[2].outside_unit_circle
    assert "relative degree 4" in zs[0].explanation


@settings(max_examples=30, deadline=None)
@given(seed=st.integers(0, 2**31 - 1), n=st.integers(2, 6), m=st.integers(0, 3))
def test_transmission_zeros_are_the_numerator_roots(seed, n, m):
    """SISO: the zeros are the roots of the transfer function's numerator (independent polynomial route)."""
    m = min(m, n - 1)
    rng = np.random.default_rng(seed)
    zeros = rng.uniform(-3, 3, m)
    poles = -rng.uniform(0.5, 5, n)
    tf = control.tf(np.poly(zeros) if m else [1.0], np.poly(poles))
    z = transmission_zeros(control.ss(tf))
    np.testing.assert_allclose(np.sort(z.real), np.sort(zeros), rtol=1e-7, atol=1e-7)
    assert np.all(np.abs(z.imag) <= 1e-7)
