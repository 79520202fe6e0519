"""Accuracy of :mod:`dvsc.lti.freqresp` against 50-digit arithmetic (issue 15.8).

References are computed with mpmath from the same double-precision matrices
(taken as exact data), so every digit lost is lost by the evaluation.
"""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from dvsc.lti import c2d
from dvsc.lti.freqresp import SMALL_POINTS, ReducedSystems, freqresp, sigma
from dvsc.models import augment_integrators, disk_drive_plant_discrete, rpv_plant

#: Issue 15.8 asks for 1e-12 relative near z = 1; measured worst case 1e-14.
REL = 1e-12


def rpv_discrete(ts: float = 1e-4):
    """The integrator-augmented RPV of Example 3.1 (eqs. 3.8-3.9), ZOH-sampled at ts = 1e-4 s."""
    P = rpv_plant()
    Aa, Ba, Ca = augment_integrators(P.A, P.B, P.C)
    Ad, Bd = c2d(Aa, Ba, ts)
    return Ad, Bd, Ca, ts


def test_rpv_discrete_singular_values_match_50_digits(mp_sigma):
    """Issue 15.8 Done-when: RPV discrete sigma to 1e-12 at 1e-3 ... 1e5 rad/s (Example 3.1, Fig. 3.10 grid)."""
    A, B, C, ts = rpv_discrete()
    w = np.logspace(-3, 5, 81)
    ref = mp_sigma(A, B, C, w, ts)
    for sv in (sigma(A, B, C, None, w, dt=ts),  # one batch (compiled kernel)
               np.concatenate([sigma(A, B, C, None, w[k:k + 1], dt=ts) for k in range(w.size)])):  # numpy path
        rel = np.abs(sv - ref) / ref  # every singular value relative to itself
        assert rel.max() <= REL, f"worst {rel.max():.2e} at w = {w[np.argmax(rel.max(axis=1))]:.3g} rad/s"


def test_rpv_points_near_z_equal_1_are_refined():
    """The two integrators put a double pole at z = 1: |z - 1| = 1e-7 at 1e-3 rad/s."""
    A, B, C, ts = rpv_discrete()
    w = np.logspace(-3, 5, 81)
    _, flags = ReducedSystems(A, B, C, dt=ts).evaluate(w)
    assert flags[0] == 1 and np.all(flags < 2)


def test_chapter5_plant_and_target_loop_match_50_digits(mp_response):
    """Chapter 5 drive (eqs. 5.7-5.10, ts = 40 us, double integrator at z = 1) on listing C.2's grid."""
    P = disk_drive_plant_discrete()
    A, B, C, ts = np.asarray(P.A), np.asarray(P.B), np.asarray(P.C), float(P.dt)
    w = np.logspace(1, 6, 700)
    # target filter gain H = h e1 (Section 5.2): p = (g + sqrt(g^2 + 4g))/2, g = 0.05^2, h = p/(1 + p)
    g = 0.05**2
    p = (g + np.sqrt(g * g + 4 * g)) / 2
    H = np.zeros((4, 1))
    H[0, 0] = p / (1 + p)
    for Bx in (B, H):
        G = freqresp(A, Bx, C, None, w, dt=ts)
        R = mp_response(A, Bx, C, w, ts)
        rel = np.abs(G - R) / np.abs(R)
        assert rel.max() <= REL, f"worst {rel.max():.2e} at w = {w[np.argmax(rel.reshape(w.size, -1).max(1))]:.3g}"


@settings(max_examples=25, deadline=None)
@given(seed=st.integers(0, 2**31 - 1), n=st.integers(1, 6), log_ts=st.floats(-5, -2), integrators=st.integers(0, 2))
def test_fast_sampled_random_plants_match_30_digits(mp_response, seed, n, log_ts, integrators):
    """Random stable continuous plants (plus free integrators), ZOH-sampled fast: poles crowd z = 1."""
    rng = np.random.default_rng(seed)
    A = rng.standard_normal((n, n))
    A -= (np.linalg.eigvals(A).real.max() + rng.uniform(0.05, 2)) * np.eye(n)
    B = rng.standard_normal((n, 1))
    C = rng.standard_normal((1, n))
    if integrators:
        for _ in range(integrators):
            A, B, C = augment_integrators(A, B, C)
    ts = 10.0**log_ts
    Ad, Bd = c2d(A, B, ts)
    w = np.logspace(-3, np.log10(0.99 * np.pi / ts), 40)
    G = freqresp(Ad, Bd, C, None, w, dt=ts)
    R = mp_response(Ad, Bd, C, w, ts, dps=30)
    rel = np.abs(G - R) / np.abs(R)
    assert rel.max() <= REL


@settings(max_examples=20, deadline=None)
@given(seed=st.integers(0, 2**31 - 1), n=st.integers(1, 9), discrete=st.booleans())
def test_compiled_batch_and_numpy_path_agree(seed, n, discrete):
    """Batches above SMALL_POINTS run in the compiled kernel, single frequencies in numpy: same numbers."""
    rng = np.random.default_rng(seed)
    dt = 0.01 if discrete else None
    A = rng.standard_normal((n, n))
    A = A / (np.abs(np.linalg.eigvals(A)).max() * 1.1) if discrete else A - (np.linalg.eigvals(A).real.max() + 0.5) * np.eye(n)
    B, C = rng.standard_normal((n, 2)), rng.standard_normal((2, n))
    w = np.logspace(-2, np.log10(0.99 * np.pi / 0.01), 2 * SMALL_POINTS)
    red = ReducedSystems(A, B, C, dt=dt)
    batch = red(w)
    single = np.concatenate([red(w[k:k + 1]) for k in range(w.size)])
    scale = np.linalg.norm(batch, ord=2, axis=(1, 2))
    assert np.max(np.linalg.norm(batch - single, ord=2, axis=(1, 2)) / scale) <= 1e-12


def test_well_conditioned_batches_are_not_refined():
    """The refinement is only paid where needed: a random stable system (as in bench_frequency.py) needs none."""
    rng = np.random.default_rng(2000)
    A = rng.standard_normal((14, 14))
    A /= np.abs(np.linalg.eigvals(A)).max() * 1.3
    B, C = rng.standard_normal((14, 2)), rng.standard_normal((2, 14))
    _, flags = ReducedSystems(A, B, C, dt=1e-3).evaluate(np.logspace(-1, np.log10(0.999 * np.pi / 1e-3), 700))
    assert np.mean(flags == 1) <= 0.01


@pytest.mark.parametrize("npts", [1, 200])  # numpy path and compiled kernel
def test_frequency_on_a_pole_gives_inf(npts):
    """w = 0 with an integrator (z = 1 a pole): inf entries and inf singular values, no exception."""
    w = np.concatenate([[0.0], np.logspace(-1, 2, npts - 1)]) if npts > 1 else np.array([0.0])
    for dt in (None, 0.01):
        A = np.array([[1.0 if dt else 0.0, 0.0], [1.0, 0.5 if dt else -1.0]])
        B, C = np.array([[1.0], [0.0]]), np.array([[0.0, 1.0]])
        G = freqresp(A, B, C, None, w, dt=dt)
        assert np.all(np.isinf(G[0])) and np.all(np.isfinite(G[1:]))
        sv = sigma(A, B, C, None, w, dt=dt)
        assert np.isinf(sv[0, 0]) and np.all(np.isfinite(sv[1:]))
