"""Batched frequency responses and singular values against python-control.

Reference: python-control 0.10 ``frequency_response`` / ``singular_values_response``
(dense solve per frequency) on random systems; relative agreement 1e-10
(normwise per frequency), as issue 4 asks.
"""

from __future__ import annotations

import control
import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from dvsc.analysis import (
    ReducedSystems,
    compensator_loop,
    compensator_loop_batch,
    crossover_frequencies,
    freqresp,
    freqresp_batch,
    loop_response,
    sigma,
    sigma_batch,
    singular_values,
    target_loop,
    target_loop_batch,
)
from dvsc.errors import DimensionError, InputError


def random_system(rng: np.random.Generator, n: int, p: int, m: int, dt: float | None):
    """A random stable system with poles kept away from the evaluation contour."""
    A = rng.standard_normal((n, n))
    if dt is None:
        ev = np.linalg.eigvals(A)
        A = A - (ev.real.max() + 0.1 + rng.uniform(0, 1)) * np.eye(n)
    else:
        A = A / (np.abs(np.linalg.eigvals(A)).max() * rng.uniform(1.05, 2.0))
    B = rng.standard_normal((n, m))
    C = rng.standard_normal((p, n))
    D = rng.standard_normal((p, m)) * rng.integers(0, 2)
    return A, B, C, D


def grid(dt: float | None, nw: int = 200) -> np.ndarray:
    if dt is None:
        return np.logspace(-2, 3, nw)
    return np.logspace(-2, np.log10(0.999 * np.pi / dt), nw)


def pc_response(A, B, C, D, w, dt):
    sys = control.ss(A, B, C, D, dt if dt is not None else 0)
    r = sys.frequency_response(w)
    G = np.asarray(r.complex)
    if G.ndim == 1:  # SISO squeezed
        G = G.reshape(1, 1, -1)
    return np.moveaxis(G, -1, 0)


def normwise_rel(G, R):
    num = np.linalg.norm(G - R, ord=2, axis=(-2, -1))
    den = np.linalg.norm(R, ord=2, axis=(-2, -1))
    return float(np.max(num / den))


@settings(max_examples=40, deadline=None)
@given(
    seed=st.integers(0, 2**31 - 1),
    n=st.integers(1, 14),
    p=st.integers(1, 3),
    m=st.integers(1, 3),
    discrete=st.booleans(),
)
def test_freqresp_matches_python_control(seed, n, p, m, discrete):
    rng = np.random.default_rng(seed)
    dt = 0.01 if discrete else None
    A, B, C, D = random_system(rng, n, p, m, dt)
    w = grid(dt)
    G = freqresp_batch(A, B, C, D, w, dt=dt)
    R = pc_response(A, B, C, D, w, dt)
    assert G.shape == (w.size, p, m)
    assert normwise_rel(G, R) <= 1e-10


@settings(max_examples=25, deadline=None)
@given(seed=st.integers(0, 2**31 - 1), n=st.integers(2, 8), discrete=st.booleans())
def test_sigma_matches_python_control(seed, n, discrete):
    rng = np.random.default_rng(seed)
    dt = 0.05 if discrete else None
    A, B, C, D = random_system(rng, n, 2, 2, dt)
    w = grid(dt, 150)
    s = sigma(control.ss(A, B, C, D, dt if dt else 0), w)
    ref = control.singular_values_response(control.ss(A, B, C, D, dt if dt else 0), w)
    R = np.asarray(ref.magnitude).reshape(2, -1).T
    assert np.max(np.abs(s.sv - R) / R[:, :1]) <= 1e-10


def test_batch_of_designs_equals_single_calls():
    rng = np.random.default_rng(7)
    systems = [random_system(rng, 5, 2, 3, 0.1) for _ in range(6)]
    A = np.stack([s[0] for s in systems])
    B = np.stack([s[1] for s in systems])
    C = np.stack([s[2] for s in systems])
    D = np.stack([s[3] for s in systems])
    w = grid(0.1, 50)
    Gb = freqresp_batch(A, B, C, D, w, dt=0.1)
    assert Gb.shape == (6, 50, 2, 3)
    for k, s in enumerate(systems):
        Gk = freqresp_batch(*s, w, dt=0.1)
        np.testing.assert_allclose(Gb[k], Gk, rtol=1e-13, atol=1e-13 * np.abs(Gk).max())
    # broadcasting: one A and many B
    Gs = freqresp_batch(A[0], B, C[0], None, w, dt=0.1)
    assert Gs.shape == (6, 50, 2, 3)
    np.testing.assert_allclose(Gs[3], freqresp_batch(A[0], B[3], C[0], None, w, dt=0.1), rtol=1e-13)


def test_badly_scaled_disk_drive_plant_keeps_its_digits():
    """Chapter 5 plant (entries 1e-14 .. 1e11): 50-digit reference, eq. (5.7)-(5.10)."""
    mp = pytest.importorskip("mpmath")
    from dvsc.models import disk_drive_plant_discrete

    P = disk_drive_plant_discrete()
    A, B, C, dt = np.asarray(P.A), np.asarray(P.B), np.asarray(P.C), P.dt
    w = np.array([10.0, 1e3, 3e4, 7.8e4])
    G = freqresp_batch(A, B, C, None, w, dt=dt)[:, 0, 0]
    mp.mp.dps = 50
    Am, Bm, Cm = (mp.matrix(x.tolist()) for x in (A, B, C))
    for k, wk in enumerate(w):
        z = mp.exp(mp.mpc(0, wk * dt))
        ref = complex((Cm * mp.inverse(z * mp.eye(4) - Am) * Bm)[0, 0])
        assert abs(G[k] - ref) / abs(ref) <= 1e-11


@settings(max_examples=20, deadline=None)
@given(seed=st.integers(0, 2**31 - 1))
def test_similarity_transform_does_not_change_the_loops(seed):
    rng = np.random.default_rng(seed)
    A, B, C, _ = random_system(rng, 5, 2, 2, 0.1)
    F = rng.standard_normal((2, 5)) * 0.1
    H = rng.standard_normal((5, 2)) * 0.1
    T = rng.standard_normal((5, 5)) + 3 * np.eye(5)
    Ti = np.linalg.inv(T)
    w = grid(0.1, 60)
    L1 = compensator_loop_batch(A, B, C, F, H, w, dt=0.1)
    L2 = compensator_loop_batch(Ti @ A @ T, Ti @ B, C @ T, F @ T, Ti @ H, w, dt=0.1)
    assert normwise_rel(L2, L1) <= 1e-9
    T1 = target_loop_batch(A, C, H, w, dt=0.1)
    T2 = target_loop_batch(Ti @ A @ T, C @ T, Ti @ H, w, dt=0.1)
    assert normwise_rel(T2, T1) <= 1e-9


@settings(max_examples=30, deadline=None)
@given(seed=st.integers(0, 2**31 - 1), equal=st.booleans())
def test_closed_form_2x2_singular_values(seed, equal):
    rng = np.random.default_rng(seed)
    G = rng.standard_normal((200, 2, 2)) + 1j * rng.standard_normal((200, 2, 2))
    if equal:  # scaled unitary matrices: both singular values equal (O'Dell loops)
        Q, _ = np.linalg.qr(G)
        G = Q * rng.uniform(0.1, 10, (200, 1, 1))
    G *= 10.0 ** rng.uniform(-8, 8, (200, 1, 1))
    ref = np.linalg.svd(G, compute_uv=False)
    sv = singular_values(G)
    assert np.max(np.abs(sv - ref) / ref[:, :1]) <= 1e-14


def test_compensator_loop_is_G_times_K():
    """Lemma 3.1: K(s) = F (sI - A + BF + HC)^-1 H, loop G K (python-control product)."""
    rng = np.random.default_rng(3)
    for dt in (None, 0.02):
        A, B, C, _ = random_system(rng, 4, 2, 2, dt)
        F = rng.standard_normal((2, 4))
        H = rng.standard_normal((4, 2))
        w = grid(dt, 80)
        lr = compensator_loop(A, B, C, F, H, w, dt=dt)
        G = control.ss(A, B, C, 0, dt if dt else 0)
        K = control.ss(A - B @ F - H @ C, H, F, 0, dt if dt else 0)
        R = pc_response(*(lambda s: (s.A, s.B, s.C, s.D))(G * K), w, dt)
        assert normwise_rel(lr.loop, R) <= 1e-9
        lr2 = loop_response(G, K, w)
        assert normwise_rel(lr2.loop, R) <= 1e-9
        # S + T = I
        np.testing.assert_allclose(lr.sensitivity + lr.complementary_sensitivity, np.broadcast_to(np.eye(2), lr.loop.shape), atol=1e-9)


def test_discrete_integrator_crossover_is_exact():
    """Target loop h/(z - 1): |e^{jw ts} - 1| = h at w = (2/ts) asin(h/2) (ERRATA, Chapter 5)."""
    ts, h = 40e-6, 0.048765622559356396
    A = np.array([[1.0]])
    lr = target_loop(A, np.array([[1.0]]), np.array([[h]]), np.logspace(1, 6, 700), dt=ts)
    assert lr.crossover == pytest.approx(2 / ts * np.arcsin(h / 2), rel=1e-12)


def test_crossover_interpolation_and_directions():
    w = np.logspace(-1, 2, 31)
    g = 10.0 / w  # crosses at 10
    assert crossover_frequencies(w, g)[0] == pytest.approx(10.0, rel=1e-12)
    assert crossover_frequencies(w, 1 / g).size == 0
    assert crossover_frequencies(w, 1 / g, direction="up")[0] == pytest.approx(10.0, rel=1e-12)


def test_input_errors_name_the_argument():
    A = np.eye(3) * 0.5
    with pytest.raises(DimensionError, match="B has 2 rows"):
        freqresp_batch(A, np.ones((2, 1)), np.ones((1, 3)), None, [1.0])
    with pytest.raises(InputError, match="omega"):
        freqresp_batch(A, np.ones((3, 1)), np.ones((1, 3)), None, [-1.0])
    with pytest.raises(InputError, match="dt"):
        freqresp_batch(A, np.ones((3, 1)), np.ones((1, 3)), None, [1.0], dt=-1)
    with pytest.raises(DimensionError, match="H must be"):
        target_loop(A, np.ones((1, 3)), np.ones((2, 1)), [1.0], dt=None)


def test_sigma_plot_draws(tmp_path):
    pytest.importorskip("matplotlib")
    rng = np.random.default_rng(0)
    A, B, C, D = random_system(rng, 3, 2, 2, None)
    s = sigma(control.ss(A, B, C, D), np.logspace(-1, 2, 50), label="G")
    import matplotlib.pyplot as plt

    fig = s.plot()
    assert fig.number in plt.get_fignums()  # pyplot-managed (issue 15.3): plt.savefig sees it
    ax = fig.axes[0]
    assert ax.get_xscale() == "log"
    assert len(ax.get_lines()) >= 2
    d = s.to_dict()
    assert len(d["sigma_db"]) == 50 and d["label"] == "G"
    plt.close("all")


def test_batched_sigma_shape():
    rng = np.random.default_rng(1)
    A = np.stack([random_system(rng, 4, 1, 1, 0.1)[0] for _ in range(3)])
    sv = sigma_batch(A, np.ones((4, 1)), np.ones((1, 4)), None, grid(0.1, 20), dt=0.1)
    assert sv.shape == (3, 20, 1)
    assert np.all(sv > 0)


def test_freqresp_of_statespace():
    sys = control.ss([[-1.0]], [[1.0]], [[1.0]], [[0.0]])
    fr = freqresp(sys, [0.0, 1.0])
    np.testing.assert_allclose(fr.response[:, 0, 0], [1.0, 1 / (1j + 1)], rtol=1e-15)


def test_compensator_loop_batch_over_designs():
    """Many (F, H) designs in one call equal the single-design loops (both evaluation routes)."""
    rng = np.random.default_rng(9)
    A, B, C, _ = random_system(rng, 5, 2, 2, 0.05)
    Fs = rng.standard_normal((7, 2, 5)) * 0.2
    Hs = rng.standard_normal((7, 5, 2)) * 0.2
    w = grid(0.05, 40)
    for method in ("auto", "product"):
        Lb = compensator_loop_batch(A, B, C, Fs, Hs, w, dt=0.05, method=method)
        assert Lb.shape == (7, 40, 2, 2)
        for k in (0, 3, 6):
            Lk = compensator_loop(A, B, C, Fs[k], Hs[k], w, dt=0.05).loop
            assert normwise_rel(Lb[k], Lk) <= 1e-10


def test_reduced_systems_equal_freqresp_batch_bit_for_bit():
    """The once-reduced evaluator (used for the crossover refinement) gives exactly freqresp_batch's numbers."""
    rng = np.random.default_rng(11)
    for dt in (None, 0.01):
        A, B, C, D = random_system(rng, 6, 2, 3, dt)
        w = grid(dt, 57)
        red = ReducedSystems(A, B, C, D, dt=dt)
        assert np.array_equal(red(w), freqresp_batch(A, B, C, D, w, dt=dt))
        for x in w[::7]:  # one frequency at a time, as Brent's method calls it
            assert np.array_equal(red(np.array([x])), freqresp_batch(A, B, C, D, np.array([x]), dt=dt))
        stack = np.stack([A, 0.5 * A])
        assert np.array_equal(ReducedSystems(stack, B, C, None, dt=dt)(w), freqresp_batch(stack, B, C, None, w, dt=dt))
    # the refined crossovers of the loop objects are those of a fresh evaluation at each Brent step
    A, B, C = np.diag([0.999, 0.5]), np.array([[1.0], [1.0]]), np.array([[1.0, 0.5]])
    F, H = np.array([[0.05, 0.01]]), np.array([[0.05], [0.02]])
    w = grid(0.02, 300)
    for lr, ev in (
        (target_loop(A, C, H, w, dt=0.02), lambda x: freqresp_batch(A, H, C, None, x, dt=0.02)),
        (compensator_loop(A, B, C, F, H, w, dt=0.02), lambda x: compensator_loop_batch(A, B, C, F, H, x, dt=0.02)),
    ):
        ref = crossover_frequencies(w, singular_values(ev(w))[:, 0],
                                    refine=lambda x: float(singular_values(ev(np.array([x])))[0, 0]))
        assert ref.size and lr.crossover == ref[0]  # both loops cross 0 dB (about 2.5 and 1.2 rad/s)
    with pytest.raises(DimensionError):
        ReducedSystems(np.eye(3), np.ones((2, 1)), np.ones((1, 3)))
