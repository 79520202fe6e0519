"""The one nearest-weight engine (Section 2.4.2): first-order finish, warm starts, safeguards, feasibility."""

import numpy as np
import pytest

from dvsc.design import engine, nearest_psd_on_hyperplane, nearest_weight, prepare_plant
from dvsc.errors import InfeasibleError, InputError


def _kkt(X, Xd, W, lam, c):
    """Largest violation of X >= 0, S = X - (Xd - lam W) >= 0, <X, S> = 0, <W, X> = c (relative)."""
    S = X - (Xd - lam * W)
    nrm = np.linalg.norm(Xd) + abs(lam) * np.linalg.norm(W) + abs(c)
    return max(-np.linalg.eigvalsh(X)[0] / nrm, -np.linalg.eigvalsh(0.5 * (S + S.T))[0] / nrm,
               abs(np.sum(X * S)) / nrm**2, abs(np.sum(W * X) - c) / (nrm * np.linalg.norm(W)))


def _full_rank_problem(seed, n=6):
    # full-rank Xd, constraint active: the strictly complementary case where the first-order finish applies
    rng = np.random.default_rng(seed)
    M = rng.standard_normal((n, n))
    Xd = M @ M.T / n + 0.1 * np.eye(n)
    a, b = rng.standard_normal(n), rng.standard_normal(n)
    W = 0.5 * (np.outer(a, b) + np.outer(b, a))
    return Xd, W, -float(rng.uniform(1.0, 5.0)) * np.linalg.norm(Xd)


@pytest.mark.parametrize("seed", range(6))
def test_design_engine_first_order_finish_is_exact(seed, monkeypatch):
    # the finish replaces the last eigendecomposition by first-order perturbation only when the
    # neglected terms are below rounding: the answer must equal the one with the finish disabled
    Xd, W, c = _full_rank_problem(seed)
    calls = []
    real = engine._linear_finish

    def spy(*args):
        out = real(*args)
        calls.append(out is not None)
        return out

    monkeypatch.setattr(engine, "_linear_finish", spy)
    fast = nearest_psd_on_hyperplane(Xd, W, c)
    monkeypatch.setattr(engine, "_linear_finish", lambda *args: None)
    slow = nearest_psd_on_hyperplane(Xd, W, c)
    assert np.max(np.abs(fast.X - slow.X)) <= 1e-13 * np.max(np.abs(slow.X))
    assert _kkt(fast.X, Xd, W, fast.multiplier, c) < 1e-13
    if any(calls):  # when it applied it saved one eigendecomposition
        assert fast.iterations == slow.iterations - 1


def test_design_engine_first_order_finish_is_used():
    # on strictly complementary problems the finish applies (it is what makes the engine fast)
    V, P, s = np.eye(2), np.eye(2), np.array([1.0, -1.0])
    assert engine._linear_finish(np.array([-1.0, 0.5]), V, P, s, 1e-9, 1e-15) is not None
    # a near-zero eigenvalue coupled to W (||P_i|| = 1) could change sign over the step: refused
    assert engine._linear_finish(np.array([-1e-17, 0.5]), V, P, s, 1e-9, 1e-15) is None
    # an inert one (P_i = 0: in the common null space of Xd and W, as with a rank-deficient Qd) is left out
    P0 = np.array([[0.0, 0.0], [0.0, 1.0]])
    basis, E = engine._linear_finish(np.array([-1e-17, 0.5]), V, P0, s, 1e-9, 1e-15)
    assert basis.shape == (2, 1) and E.shape == (1, 1)
    # a step too long for first order (step^2 / min|d| above rounding): refused
    assert engine._linear_finish(np.array([-1.0, 0.5]), V, P, s, 1e-4, 1e-15) is None


def test_design_engine_warm_start_rho_grid():
    # Qd = rho Q1: starting each rho from its neighbour's multiplier gives the same Q (to the dual
    # tolerance) and, on these random plants, fewer dual steps overall (493 -> 418 measured); a
    # PreparedPlant gives exactly nearest_weight's answer
    rng = np.random.default_rng(1)
    cold_its = warm_its = 0
    for _ in range(3):
        n = 6
        A = rng.standard_normal((n, n)) / np.sqrt(n)
        B = rng.standard_normal((n, 1))
        M = rng.standard_normal((n, 3))
        prep, prev = prepare_plant(A, B), None
        for rho in np.logspace(-2, 4, 13):
            cold = nearest_weight(A, B, rho * M @ M.T, -0.5)
            same = prep.weight(rho * M @ M.T, -0.5)
            warm = prep.weight(rho * M @ M.T, -0.5, start=prev)
            assert np.array_equal(cold.Q, same.Q)
            # the two stop at different points within the dual tolerance (16 n eps in the metric
            # coordinates z, plus the polish in x mapped back: 1e-12); in x (through L^-1) looser by its condition
            Xc, Xw = (w.L.T @ w.Q @ w.L for w in (cold, warm))
            assert np.max(np.abs(Xc - Xw)) <= 1e-12 * (np.max(np.abs(Xc)) + cold.R)
            assert np.max(np.abs(cold.Q - warm.Q)) <= 1e-13 * cold.metric_condition * np.max(np.abs(cold.Q))
            cold_its += cold.iterations
            warm_its += warm.iterations
            prev = warm
    assert warm_its < cold_its
    assert "PreparedPlant(n=6" in repr(prep)


def test_design_engine_next_multiplier_safeguards():
    # Newton inside the bracket, bisection when Newton leaves it, doubling one-sided steps, and the
    # asymptotic case refused
    assert engine._next_multiplier(0.0, 1.0, -2.0, -np.inf, np.inf, 0.0) == (0.5, 0.0)
    assert engine._next_multiplier(0.0, 1.0, -2.0, -1.0, 0.25, 0.0) == (-0.375, 0.0)
    assert engine._next_multiplier(0.0, 1.0, 0.0, -np.inf, np.inf, 0.0) == (1.0, 1.0)
    assert engine._next_multiplier(1.0, 1.0, 0.0, -np.inf, np.inf, 1.0) == (3.0, 2.0)
    with pytest.raises(InfeasibleError, match="asymptotically"):
        engine._next_multiplier(1e30, 1.0, 0.0, -np.inf, np.inf, 1e30)


def test_design_engine_maxiter_returns_best_iterate():
    Xd, W, c = _full_rank_problem(3)
    one = nearest_psd_on_hyperplane(Xd, W, c, maxiter=1)
    assert one.iterations == 1 and np.linalg.eigvalsh(one.X)[0] >= -1e-14 * np.abs(one.X).max()
    full = nearest_psd_on_hyperplane(Xd, W, c)
    assert one.residual >= full.residual


def test_design_engine_feasibility_edge_closed_form():
    # W = sym(a b') has the eigenvalues (a'b -+ |a||b|)/2 (60-digit mpmath reference), accurate to
    # ~n eps |a||b| absolutely, like eigh of the formed matrix; the feasibility test allows 8 n eps
    import mpmath as mp

    mp.mp.dps = 60
    a = np.array([1.0, 2.0, 3.0])
    for eps in (1e-1, 1e-3, 1e-6, 0.0):
        b = 2 * a + eps * np.array([1.0, -1.0, 0.5])
        lo, hi = engine.sym_rank2_eigenvalues(a, b)
        am, bm = mp.matrix(a.tolist()), mp.matrix(b.tolist())
        ab, nab = (am.T * bm)[0], mp.norm(am) * mp.norm(bm)
        assert abs(lo - float((ab - nab) / 2)) <= 3 * 2.2e-16 * float(nab)
        assert abs(hi - float((ab + nab) / 2)) <= 3 * 2.2e-16 * float(nab)
        assert lo == pytest.approx(np.linalg.eigvalsh(0.5 * (np.outer(a, b) + np.outer(b, a)))[0], abs=1e-14)
    # exactly parallel (b = 2a): positive semidefinite W, infeasible for c < 0
    W = 0.5 * (np.outer(a, 2 * a) + np.outer(2 * a, a))
    with pytest.raises(InfeasibleError, match="W is positive semidefinite"):
        nearest_psd_on_hyperplane(np.eye(3), W, -1.0)
    with pytest.raises(InfeasibleError, match="W is negative semidefinite"):
        nearest_psd_on_hyperplane(np.eye(3), -W, 1.0)


def test_design_engine_rejects_bad_arguments():
    with pytest.raises(InputError, match="maxiter must be a positive integer"):
        nearest_psd_on_hyperplane(np.eye(2), np.diag([1.0, -1.0]), 1.0, maxiter=0)
    with pytest.raises(InputError, match="maxiter must be a positive integer"):
        nearest_psd_on_hyperplane(np.eye(2), np.diag([1.0, -1.0]), 1.0, maxiter=2.5)
    with pytest.raises(InputError, match="start must be a WeightSolution"):
        nearest_weight([[0.5]], [[1.0]], [[1.0]], 0.3, start=0.1)


def test_design_engine_plant_cache_is_exact_and_unshared():
    # nearest_weight reuses the plant work for the same bytes of A, B: bit for bit the fresh answer,
    # results share no arrays with the cached plant, and the cache stays bounded
    import dvsc.design.weight as weight_module

    rng = np.random.default_rng(11)
    n = 5
    A = rng.standard_normal((n, n)) / np.sqrt(n)
    B = rng.standard_normal((n, 1))
    M = rng.standard_normal((n, 2))
    weight_module._PLANTS.clear()
    first = nearest_weight(A, B, M @ M.T, -0.5)
    again = nearest_weight(A, B, 3 * M @ M.T, -0.5)
    fresh = prepare_plant(A, B).weight(3 * M @ M.T, -0.5)
    assert len(weight_module._PLANTS) == 1
    for f in ("Q", "L"):
        assert np.array_equal(getattr(again, f), getattr(fresh, f))
    assert again.metric_condition == fresh.metric_condition and again.iterations == fresh.iterations
    first.constraint.T[:] = 0.0
    first.L[:] = 0.0
    first.Q[:] = 0.0
    third = nearest_weight(A, B, 3 * M @ M.T, -0.5)
    assert np.array_equal(third.Q, fresh.Q) and np.array_equal(third.constraint.T, fresh.constraint.T)
    for i in range(weight_module._PLANTS_MAX + 4):
        nearest_weight(A * (1.0 + 1e-3 * (i + 1)), B, M @ M.T, -0.5)
    assert len(weight_module._PLANTS) <= weight_module._PLANTS_MAX
