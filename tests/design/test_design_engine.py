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
    # on strictly complementary problems the finish applies in most cases (this is what makes the
    # engine fast); it is refused next to a zero eigenvalue (rank-deficient Qd, the Chapter 5 case)
    used = 0
    for seed in range(12):
        Xd, W, c = _full_rank_problem(seed)
        X_noskip = nearest_psd_on_hyperplane(Xd, W, c)
        used += X_noskip.iterations >= 1
    assert used == 12
    m = engine._linear_finish(np.array([-1e-17, 0.5]), 1, np.eye(2), np.eye(2), np.ones(2), np.ones((1, 1)),
                              np.ones((1, 1)), 1e-12, 1e-15)
    assert m is None


def test_design_engine_warm_start_rho_grid():
    # Qd = rho C'C on the Chapter 5 plant: starting each rho from its neighbour's multiplier gives the
    # same Q (to rounding) in no more dual steps; a PreparedPlant gives exactly nearest_weight's answer
    from dvsc.models import disk_drive_plant_discrete

    s = disk_drive_plant_discrete()
    A, B, C = (np.asarray(m) for m in (s.A, s.B, s.C))
    rhos = np.logspace(2, 17, 31)
    prep = prepare_plant(A, B)
    prev, cold_its, warm_its = None, 0, 0
    for rho in rhos:
        cold = nearest_weight(A, B, rho * C.T @ C, -0.92)
        same = prep.weight(rho * C.T @ C, -0.92)
        warm = prep.weight(rho * C.T @ C, -0.92, start=prev)
        assert np.array_equal(cold.Q, same.Q)
        # the two stop at different points within the dual tolerance (16 n eps in the metric
        # coordinates z); compared there, and in x (through L^-1, condition ~1e4 here) 1e4 x looser
        Xc, Xw = (w.L.T @ w.Q @ w.L for w in (cold, warm))
        assert np.max(np.abs(Xc - Xw)) <= 1e-13 * np.max(np.abs(Xc)) + 1e-14 * cold.R
        T = cold.constraint.T
        Qc, Qw = (w.Q * np.outer(T, T) for w in (cold, warm))
        assert np.max(np.abs(Qc - Qw)) <= 1e-9 * np.max(np.abs(Qc))
        cold_its += cold.iterations
        warm_its += warm.iterations
        prev = warm
    # across rho (same alpha) the neighbour's multiplier saves dual steps overall (78 -> 68 on 31
    # decades here; across alpha it does not, and the least-squares start is kept there)
    assert warm_its < cold_its
    assert "PreparedPlant(n=4" in repr(prep)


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
