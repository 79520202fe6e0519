"""Property tests on random stabilizable systems (hypothesis, max_examples <= 40)."""

from __future__ import annotations

import numpy as np
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from dvsc.lti import c2d, c2d_delay, dlqe, dlqr, lqe, lqr, place, match_poles

# derandomize: the same examples on every run (no flaky CI), still 40 distinct systems per property;
# the Riccati invariance properties (three to four checked solves per example) draw 20 to keep the
# area's suite short
SETTINGS = dict(max_examples=40, deadline=None, derandomize=True, suppress_health_check=[HealthCheck.too_slow])
RICCATI_SETTINGS = dict(SETTINGS, max_examples=20)


@st.composite
def systems(draw, discrete=True):
    seed = draw(st.integers(0, 2**32 - 1))
    n = draw(st.integers(2, 5))
    m = draw(st.integers(1, 2))
    p = draw(st.integers(1, 2))
    rng = np.random.default_rng(seed)
    A = rng.standard_normal((n, n))
    radius = draw(st.floats(0.3, 1.5))
    if discrete:
        A *= radius / max(np.max(np.abs(np.linalg.eigvals(A))), 1e-3)
    else:
        A *= radius
    B = rng.standard_normal((n, m))
    C = rng.standard_normal((p, n))
    return A, B, C, rng


def _similarity(rng, n, kind):
    """An invertible T for x = T z.

    "graded": Qo diag(10^u), u in [-6, 6]: a rotation followed by a wild
    diagonal scaling (the thesis' situation; power-of-two scaling undoes it).
    "general": diag(10^u) Qo with u in [-1, 1] (cond(T) <= 100): mixing
    coordinates of different size creates cancellation that no diagonal
    scaling removes, so the attainable accuracy degrades like cond(T)^2 eps.
    """
    Qo, _ = np.linalg.qr(rng.standard_normal((n, n)))
    if kind == "graded":
        return Qo @ np.diag(10.0 ** rng.uniform(-6, 6, n))
    return np.diag(10.0 ** rng.uniform(-1, 1, n)) @ Qo


def _points_off_spectrum(A):
    """Three points on a circle well outside the spectrum (the loop is smooth there)."""
    r = 1.5 * max(1.0, float(np.max(np.abs(np.linalg.eigvals(A)))))
    return [r * np.exp(1j * th) for th in (0.3, 2.0, np.pi)]


def _loop(K, A, B, z):
    n = A.shape[0]
    return K @ np.linalg.solve(z * np.eye(n) - A, B)


def _close(X, Y, rtol):
    return np.linalg.norm(X - Y) <= rtol * max(np.linalg.norm(Y), 1e-300)


@settings(**RICCATI_SETTINGS)
@given(systems(), st.floats(0.01, 100.0))
def test_dlqe_dlqr_duality(sys_, r):
    A, B, C, rng = sys_
    n, p = A.shape[0], C.shape[0]
    G = rng.standard_normal((n, n))
    Q = np.eye(n)
    R = r * np.eye(p)
    k = dlqe(A, G, C, Q, R)
    d = dlqr(A.T, C.T, G @ Q @ G.T, R)
    assert _close(k.L, d.K.T, 1e-9)
    assert _close(k.P, d.P, 1e-9)
    assert np.max(np.abs(k.poles)) < 1


@settings(**RICCATI_SETTINGS)
@given(systems(), st.floats(1e-4, 1e4), st.sampled_from(["graded", "general"]))
def test_dlqr_loop_invariant_under_similarity(sys_, r, kind):
    A, B, C, rng = sys_
    n, m = B.shape
    Q = C.T @ C + 1e-3 * np.eye(n)
    R = r * np.eye(m)
    T = _similarity(rng, n, kind)
    A2 = np.linalg.solve(T, A @ T)
    B2 = np.linalg.solve(T, B)
    Q2 = T.T @ Q @ T
    K1 = dlqr(A, B, Q, R).K
    res2 = dlqr(A2, B2, Q2, R)
    assert res2.residual <= 1e-10
    assert _close(res2.K, K1 @ T, 1e-7)
    for z in _points_off_spectrum(A):
        assert _close(_loop(res2.K, A2, B2, z), _loop(K1, A, B, z), 1e-7)


@settings(**RICCATI_SETTINGS)
@given(systems(), st.floats(1e-3, 1e3), st.sampled_from(["graded", "general"]))
def test_dlqe_loop_invariant_under_similarity(sys_, r, kind):
    A, B, C, rng = sys_
    n, p = A.shape[0], C.shape[0]
    G = B
    Q = np.eye(B.shape[1])
    R = r * np.eye(p)
    T = _similarity(rng, n, kind)
    A2 = np.linalg.solve(T, A @ T)
    G2 = np.linalg.solve(T, G)
    C2 = C @ T
    # detectability / stabilizability of (A, G) on the unit circle hold generically
    k1 = dlqe(A, G, C, Q, R)
    k2 = dlqe(A2, G2, C2, Q, R)
    assert _close(k2.L, np.linalg.solve(T, k1.L), 1e-7)
    assert _close(k2.M, np.linalg.solve(T, k1.M), 1e-7)
    for z in _points_off_spectrum(A):
        Lz1 = C @ np.linalg.solve(z * np.eye(n) - A, k1.L)
        Lz2 = C2 @ np.linalg.solve(z * np.eye(n) - A2, k2.L)
        assert _close(Lz2, Lz1, 1e-7)


@settings(**RICCATI_SETTINGS)
@given(systems(discrete=False), st.floats(1e-3, 1e3))
def test_lqr_lqe_continuous_duality_and_invariance(sys_, r):
    A, B, C, rng = sys_
    n, m = B.shape
    p = C.shape[0]
    Q = C.T @ C + 1e-3 * np.eye(n)
    R = r * np.eye(m)
    T = _similarity(rng, n, "graded")
    res1 = lqr(A, B, Q, R)
    res2 = lqr(np.linalg.solve(T, A @ T), np.linalg.solve(T, B), T.T @ Q @ T, R)
    assert res1.residual <= 1e-10 and res2.residual <= 1e-10
    assert _close(res2.K, res1.K @ T, 1e-7)
    assert np.max(np.real(res1.poles)) < 0
    k = lqe(A, np.eye(n), C, np.eye(n), r * np.eye(p))
    d = lqr(A.T, C.T, np.eye(n), r * np.eye(p))
    assert _close(k.L, d.K.T, 1e-9)


@settings(**SETTINGS)
@given(systems(), st.floats(0.3, 0.95))
def test_dlqr_prescribed_degree_of_stability(sys_, alpha):
    """dlqr on (A/alpha, B/alpha) puts every closed-loop pole of (A, B) inside |z| < alpha."""
    A, B, C, rng = sys_
    n, m = B.shape
    res = dlqr(A / alpha, B / alpha, np.eye(n), np.eye(m))
    assert np.max(np.abs(np.linalg.eigvals(A - B @ res.K))) < alpha * (1 + 1e-9)


@settings(**SETTINGS)
@given(systems(discrete=False), st.floats(1e-3, 1.0))
def test_c2d_semigroup(sys_, ts):
    A, B, _, _ = sys_
    Ad, Bd = c2d(A, B, ts)
    Ad2, Bd2 = c2d(A, B, 2 * ts)
    assert _close(Ad2, Ad @ Ad, 1e-12)
    assert _close(Bd2, Ad @ Bd + Bd, 1e-12)
    # a delay tau splits the input matrix: B0 + B1 = Bd
    Aa, Ba = c2d_delay(A, B, ts, 0.4 * ts)
    n = A.shape[0]
    assert _close(Ba[:n] + Aa[:n, n:], Bd, 1e-12)
    assert _close(Aa[:n, :n], Ad, 1e-12)


@settings(**SETTINGS)
@given(systems(), st.integers(0, 2**32 - 1))
def test_place_random(sys_, seed):
    A, B, _, _ = sys_
    n = A.shape[0]
    rng = np.random.default_rng(seed)
    p = rng.uniform(-0.9, 0.9, n).astype(complex)
    if n >= 3:
        p[0], p[1] = complex(p[0].real, 0.25), complex(p[0].real, -0.25)
    res = place(A, B[:, :1], p)
    _, err = match_poles(p, np.linalg.eigvals(A - B[:, :1] @ res.F))
    assert res.max_rel_error <= 1e-8 and np.max(err) <= 1e-6
