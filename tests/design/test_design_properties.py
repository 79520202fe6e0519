"""Property tests: random stabilizable single-input systems and random admissible alpha (Section 2.4)."""

import numpy as np
import pytest
from hypothesis import HealthCheck, assume, given, settings
from hypothesis import strategies as st

from dvsc.design import equivalent_feedback, lqr_hyperplane, tang_constraint
from dvsc.errors import DesignError, InfeasibleError

SETTINGS = settings(max_examples=30, deadline=None, suppress_health_check=[HealthCheck.too_slow, HealthCheck.filter_too_much])


def _system(seed, n):
    rng = np.random.default_rng(seed)
    A = rng.standard_normal((n, n)) / np.sqrt(n)
    B = rng.standard_normal((n, 1))
    return rng, A, B


def _admissible(A, B, alpha):
    """Controllable (so stabilizable), alpha and 1/alpha away from eig(A), moderate reachability conditioning."""
    n = A.shape[0]
    ev = np.linalg.eigvals(A)
    Ct = np.column_stack([np.linalg.matrix_power(A, k) @ B[:, 0] for k in range(n)])
    return (
        np.min(np.abs(ev - alpha)) > 1e-2
        and np.min(np.abs(ev - 1 / alpha)) > 1e-2
        and np.linalg.cond(Ct) < 1e5
    )


def _orthogonal(rng, n):
    Q, R = np.linalg.qr(rng.standard_normal((n, n)))
    return Q * np.sign(np.diag(R))


def _check_design(d, A, B):
    assert d.alpha_rel_error < 1e-9
    F_struct = equivalent_feedback(A, B, d.G, d.alpha)
    assert np.linalg.norm(d.F - F_struct) / np.linalg.norm(d.F) < 1e-9  # F = G (A - alpha I)/(GB)
    assert float(d.G @ B[:, 0]) > 0
    # stable closed loop with alpha in it
    assert np.max(np.abs(d.closed_loop_poles)) < 1
    assert abs(d.closed_loop_poles[0] - d.alpha) <= 1e-9 * abs(d.alpha)


alphas = st.floats(0.1, 0.95).flatmap(lambda a: st.sampled_from([a, -a]))


@SETTINGS
@given(seed=st.integers(0, 2**32 - 1), n=st.integers(2, 6), alpha=alphas, rank=st.integers(1, 6))
def test_design_property_constrained(seed, n, alpha, rank):
    rng, A, B = _system(seed, n)
    assume(_admissible(A, B, alpha))
    M = rng.standard_normal((n, min(rank, n)))
    Qd = M @ M.T
    d = lqr_hyperplane(A, B, Qd, alpha, method="constrained")
    _check_design(d, A, B)
    # constrained Q is PSD
    e = np.linalg.eigvalsh(d.Q)
    assert e[0] >= -1e-12 * e[-1]
    # an orthogonal change of state coordinates (Qd transformed alike) leaves the closed loop unchanged
    U = _orthogonal(rng, n)
    d2 = lqr_hyperplane(U.T @ A @ U, U.T @ B, U.T @ Qd @ U, alpha, method="constrained")
    assert np.max(np.abs(np.sort_complex(d.closed_loop_poles) - np.sort_complex(d2.closed_loop_poles))) < 1e-8
    assert np.allclose(U.T @ d.Q @ U, d2.Q, rtol=0, atol=1e-8 * np.max(np.abs(d.Q)))
    assert np.allclose(d2.G, d.G @ U, atol=1e-8)  # same surface, rotated (unit norm, G B > 0 fix the sign)
    # the reachability metric makes the design invariant under *any* similarity, e.g. new units for
    # the rotated state (x = U D x'; rotating *after* a 2^40 scaling would just be ill-conditioned data)
    S = U @ np.diag(2.0 ** rng.integers(-20, 21, n))
    Si = np.linalg.inv(S)
    d3 = lqr_hyperplane(Si @ A @ S, Si @ B, S.T @ Qd @ S, alpha, method="constrained")
    assert np.max(np.abs(np.sort_complex(d.closed_loop_poles) - np.sort_complex(d3.closed_loop_poles))) < 1e-8


@SETTINGS
@given(seed=st.integers(0, 2**32 - 1), n=st.integers(2, 6), alpha=alphas, eps=st.floats(1e-4, 1e-2))
def test_design_property_least_squares(seed, n, alpha, eps):
    # Qd near a positive definite point of the constraint hyperplane, so the least-squares Q is
    # positive definite (an indefinite one is refused, Remark 5.2)
    rng, A, B = _system(seed, n)
    assume(_admissible(A, B, alpha))
    c = tang_constraint(A, B, alpha)
    ew, V = np.linalg.eigh(c.W)
    M = rng.standard_normal((n, n))
    Q1 = M @ M.T / n + np.eye(n)
    c1 = np.sum(c.W * Q1)
    a = 1.0 if c1 >= 0 else min(1.0, 0.5 / abs(c1))
    b = (1.0 + a * c1) / abs(ew[0])  # ew[0] < 0 (W = sym(v w') is indefinite for n >= 2 here)
    Qon = a * Q1 + b * np.outer(V[:, 0], V[:, 0])
    assert abs(np.sum(c.W * Qon) + 1) < 1e-9 * (1 + np.abs(c.W).sum() * np.abs(Qon).max())
    E = rng.standard_normal((n, n))
    Qd = Qon + eps * a * (E + E.T) / 2
    try:
        d = lqr_hyperplane(A, B, Qd, alpha, method="least_squares")
    except DesignError as exc:
        assume("indefinite" not in str(exc))
        raise
    _check_design(d, A, B)
    U = _orthogonal(rng, n)
    d2 = lqr_hyperplane(U.T @ A @ U, U.T @ B, U.T @ Qd @ U, alpha, method="least_squares")
    assert np.max(np.abs(np.sort_complex(d.closed_loop_poles) - np.sort_complex(d2.closed_loop_poles))) < 1e-8
    # least squares is no farther from Qd than the constrained answer (a superset of feasible Q)
    dc = lqr_hyperplane(A, B, Qd, alpha, method="constrained")
    # (distances are differences of matrices of size ||L'QdL||: compare at that rounding level)
    assert d.relative_distance <= dc.relative_distance + 1e-12


@SETTINGS
@given(seed=st.integers(0, 2**32 - 1), alpha=alphas)
def test_design_property_scalar_feasibility(seed, alpha):
    # n = 1: alpha is reachable with q >= 0 exactly when a lies between alpha and 1/alpha
    # (the closed-loop pole a r/(r + b^2 p) has the sign of a and modulus <= |a|)
    rng = np.random.default_rng(seed)
    a, b = rng.uniform(-3, 3), rng.uniform(0.2, 3)
    assume(min(abs(a - alpha), abs(a - 1 / alpha)) > 1e-3)
    between = min(alpha, 1 / alpha) < a < max(alpha, 1 / alpha)
    if between:
        d = lqr_hyperplane([[a]], [[b]], [[1.0]], alpha)
        assert d.closed_loop_poles[0].real == pytest.approx(alpha, rel=1e-9)
        assert d.Q[0, 0] >= 0
    else:
        with pytest.raises(InfeasibleError):
            lqr_hyperplane([[a]], [[b]], [[1.0]], alpha)


@SETTINGS
@given(seed=st.integers(0, 2**32 - 1), n=st.integers(1, 8), c=st.floats(-5, 5))
def test_design_property_projection_kkt(seed, n, c):
    from dvsc.design import nearest_psd_on_hyperplane

    rng = np.random.default_rng(seed)
    M = rng.standard_normal((n, n))
    Xd = (M + M.T) / 2
    a, b = rng.standard_normal(n), rng.standard_normal(n)
    W = (np.outer(a, b) + np.outer(b, a)) / 2
    ew = np.linalg.eigvalsh(W)
    if (c < 0 and ew[0] >= -1e-12 * np.abs(ew).max()) or (c > 0 and ew[-1] <= 1e-12 * np.abs(ew).max()):
        with pytest.raises(InfeasibleError):
            nearest_psd_on_hyperplane(Xd, W, c)
        return
    assume(min(-ew[0], ew[-1]) > 1e-6 * np.abs(ew).max() or c == 0)  # away from the feasibility edge
    sol = nearest_psd_on_hyperplane(Xd, W, c)
    S = sol.X - (Xd - sol.multiplier * W)
    nrm = np.linalg.norm(Xd) + abs(sol.multiplier) * np.linalg.norm(W) + abs(c)
    assert np.linalg.eigvalsh(sol.X)[0] >= -1e-13 * nrm
    assert np.linalg.eigvalsh((S + S.T) / 2)[0] >= -1e-12 * nrm
    assert abs(np.sum(sol.X * S)) <= 1e-12 * nrm**2
    assert abs(np.sum(W * sol.X) - c) <= 1e-12 * nrm * np.linalg.norm(W)


@SETTINGS
@given(seed=st.integers(0, 2**32 - 1), n=st.integers(1, 8), alpha=alphas)
def test_design_property_law_inside_layer(seed, n, alpha):
    from dvsc.design import dvsc_law

    rng = np.random.default_rng(seed)
    A = rng.standard_normal((n, n))
    B = rng.standard_normal((n, 1))
    G = rng.standard_normal(n)
    assume(abs(G @ B[:, 0]) > 1e-3 * np.linalg.norm(G) * np.linalg.norm(B))
    phi = float(rng.uniform(0.01, 10))
    K = phi * (1 - alpha)
    x = rng.standard_normal((20, n))
    x *= (phi * rng.uniform(0, 1, 20) / np.maximum(np.abs(x @ G), 1e-300))[:, None]  # |S| <= phi
    z = np.zeros_like(x)
    u = dvsc_law(x, z, z, A=A, B=B, G=G, K=K, phi=phi)
    F = equivalent_feedback(A, B, G, alpha)
    scale = (np.abs(x) @ (np.abs(G) @ (np.abs(A) + np.eye(n))) + np.abs(x @ G) * K / phi) / abs(G @ B[:, 0])
    assert np.all(np.abs(u + x @ F[0]) <= 1e-13 * scale + 1e-300)
