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


@settings(max_examples=40, deadline=None)
@given(seed=st.integers(0, 2**31 - 1), n=st.integers(1, 6), m=st.integers(1, 6), ties=st.booleans())
def test_assignment_is_optimal_against_every_permutation(seed, n, m, ties):
    """The Hungarian method that replaced scipy.optimize.linear_sum_assignment (import cost of dvsc check)."""
    import importlib
    import itertools

    Z = importlib.import_module("dvsc.analysis.zeros")
    rng = np.random.default_rng(seed)
    cost = rng.integers(0, 3, (n, m)).astype(float) if ties else rng.random((n, m))
    rows, cols = Z._assignment(cost)
    k = min(n, m)
    assert len(rows) == k and len(set(cols.tolist())) == k and np.all(np.diff(rows) > 0)
    if n <= m:
        best = min(sum(cost[i, p[i]] for i in range(n)) for p in itertools.permutations(range(m), n))
    else:
        best = min(sum(cost[p[j], j] for j in range(m)) for p in itertools.permutations(range(n), m))
    assert cost[rows, cols].sum() == pytest.approx(best, abs=1e-12)


def test_delay_continuation_labels_as_stepping_c2d_delay_does():
    """A resonant drive (rigid body + 3 modes) with 0.4 sample of delay: the semigroup continuation of
    classify_zeros names the zeros as a continuation through c2d_delay at every step does (the old way)."""
    import importlib

    Z = importlib.import_module("dvsc.analysis.zeros")
    modes = ((0.0, 0.0, 1.0), (3200.0, 0.02, 0.3), (7100.0, 0.015, -0.12), (12400.0, 0.01, 0.2))
    k = len(modes)
    A, B, C = np.zeros((2 * k, 2 * k)), np.zeros((2 * k, 1)), np.zeros((1, 2 * k))
    for i, (f, z, kap) in enumerate(modes):
        w = 2 * np.pi * f
        A[2 * i, 2 * i + 1], A[2 * i + 1, 2 * i], A[2 * i + 1, 2 * i + 1] = 1.0, -w * w, -2 * z * w
        B[2 * i + 1, 0], C[0, 2 * i] = kap * 4e8, 1.0
    ts, theta = 25e-6, 0.4
    Ad, Bd = c2d_delay(A, B, ts, theta * ts)
    Cd = np.hstack([C, [[0.0]]])
    got = classify_zeros(control.ss(Ad, Bd, Cd, 0, ts), continuous=control.ss(A, B, C, 0), delay=theta * ts)
    # reference: zeros of c2d_delay at 32 delays, matched step to step by brute force over permutations
    cz = transmission_zeros(A, B, C)
    z0 = transmission_zeros(*c2d(A, B, ts), C)
    kinds = ["sampling"] * z0.size
    for a, b in zip(*Z._match(z0, np.exp(cz * ts))):
        kinds[a] = "continuous-lhp" if cz[b].real < 0 else "continuous-rhp"
    cur, kinds = np.concatenate([z0, [0.0]]), kinds + ["delay"]
    for th in np.linspace(0.0, theta, 33)[1:]:
        nxt = transmission_zeros(*c2d_delay(A, B, ts, th * ts), Cd)
        d = np.abs(cur[:, None] - nxt[None, :])
        j = np.argmin(d, axis=1)  # the steps are small: nearest successors, a bijection here
        assert np.unique(j).size == j.size
        cur = nxt[j]
    assert len(got) == cur.size
    for zi in got:
        i = int(np.argmin(np.abs(cur - zi.z)))
        assert abs(cur[i] - zi.z) <= 1e-8 * max(1.0, abs(zi.z)) and kinds[i] == zi.kind
    assert [zi.kind for zi in got].count("delay") == 1
    assert {zi.kind for zi in got} <= {"sampling", "continuous-lhp", "delay"}
