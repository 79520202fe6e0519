"""The nearest PSD matrix on a hyperplane (the constrained step of Section 2.4.2), cross-checked with cvxpy."""

import warnings

import numpy as np
import pytest

from dvsc.design import nearest_psd_on_hyperplane, nearest_symmetric_on_hyperplane, nearest_weight, project_psd
from dvsc.errors import InfeasibleError

cp = pytest.importorskip("cvxpy")


def _rand_problem(seed, n=5, rank_w=2):
    rng = np.random.default_rng(seed)
    M = rng.standard_normal((n, n))
    Xd = 0.5 * (M + M.T)
    a, b = rng.standard_normal(n), rng.standard_normal(n)
    W = 0.5 * (np.outer(a, b) + np.outer(b, a)) if rank_w == 2 else np.diag(rng.standard_normal(n))
    return Xd, W, float(rng.choice([-1, 1]) * rng.uniform(0.1, 3))


def _kkt(X, Xd, W, lam):
    # X = Proj_PSD(Xd - lam W)  <=>  X >= 0, S = X - (Xd - lam W) >= 0, <X, S> = 0
    S = X - (Xd - lam * W)
    nrm = np.linalg.norm(Xd) + abs(lam) * np.linalg.norm(W)
    return np.linalg.eigvalsh(X)[0] / nrm, np.linalg.eigvalsh(0.5 * (S + S.T))[0] / nrm, abs(np.sum(X * S)) / nrm**2


# Clarabel reaches ~1e-9 relative at 1e-10 tolerances; tighter settings make it fail ("inaccurate")
_TOL = dict(solver="CLARABEL", tol_gap_abs=1e-10, tol_gap_rel=1e-10, tol_feas=1e-10, max_iter=500)


def _cvx(Xd, W, c):
    n = Xd.shape[0]
    X = cp.Variable((n, n), symmetric=True)
    prob = cp.Problem(cp.Minimize(cp.sum_squares(X - Xd)), [X >> 0, cp.trace(W @ X) == c])
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        prob.solve(**_TOL)
    return X.value


@pytest.mark.parametrize("seed", range(8))
def test_design_projection_kkt_and_cvxpy(seed):
    Xd, W, c = _rand_problem(seed)
    sol = nearest_psd_on_hyperplane(Xd, W, c)
    assert sol.residual < 1e-13
    e1, e2, comp = _kkt(sol.X, Xd, W, sol.multiplier)
    assert e1 > -1e-14 and e2 > -1e-13 and comp < 1e-13
    Xc = _cvx(Xd, W, c)
    # loosened to 1e-5: Clarabel stops ~2e-6 short here, while our X meets the KKT conditions
    # above to 1e-13 and has the smaller objective
    assert np.max(np.abs(sol.X - Xc)) / np.max(np.abs(Xc)) < 1e-5
    assert np.linalg.norm(sol.X - Xd) <= np.linalg.norm(Xc - Xd) * (1 + 1e-9)
    assert sol.iterations <= 30


def test_design_projection_monotone_dual_residual():
    # r(lam) = <W, Proj(Xd - lam W)> - c is non-increasing (firm non-expansiveness, module docstring)
    for seed in range(5):
        Xd, W, c = _rand_problem(seed, n=6)
        lams = np.linspace(-20, 20, 801)
        r = np.array([np.sum(W * project_psd(Xd - t * W)) - c for t in lams])
        assert np.all(np.diff(r) <= 1e-12 * (1 + np.abs(r[:-1])))
        # and 1-Lipschitz in units of ||W||^2
        assert np.all(np.abs(np.diff(r)) <= np.sum(W * W) * np.diff(lams) * (1 + 1e-12))


def test_design_projection_feasible_psd_start_returns_least_squares():
    # if the least-squares point is already PSD it is the constrained answer (no iteration)
    rng = np.random.default_rng(1)
    M = rng.standard_normal((4, 4))
    Xd = M @ M.T + 4 * np.eye(4)
    W = np.diag([1.0, -1.0, 0.5, 0.0])
    ls = nearest_symmetric_on_hyperplane(Xd, W, -0.1)
    ps = nearest_psd_on_hyperplane(Xd, W, -0.1)
    assert np.allclose(ls.X, ps.X, rtol=1e-13, atol=1e-13) and ps.iterations == 1


def test_design_projection_infeasible_and_edge_cases():
    W = np.diag([1.0, 2.0, 0.0])  # PSD: <W, X> >= 0 for X >= 0
    with pytest.raises(InfeasibleError, match="W is positive semidefinite"):
        nearest_psd_on_hyperplane(np.eye(3), W, -1.0)
    with pytest.raises(InfeasibleError, match="W is negative semidefinite"):
        nearest_psd_on_hyperplane(np.eye(3), -W, 1.0)
    # c > 0 with an indefinite W, and an all-zero target
    sol = nearest_psd_on_hyperplane(np.zeros((3, 3)), np.diag([1.0, -1.0, 0.0]), 2.0)
    assert np.allclose(sol.X, np.diag([2.0, 0.0, 0.0]), atol=1e-14)
    # c = 0 and Xd = 0: the answer is 0
    z = nearest_psd_on_hyperplane(np.zeros((2, 2)), np.diag([1.0, -1.0]), 0.0)
    assert np.all(z.X == 0)


def test_design_constrained_weight_matches_cvxpy_in_reachability_metric():
    # the full constrained step of lqr_hyperplane against cvxpy on the same problem, built here
    # independently: min ||Ctrb'(Q - Qd)Ctrb||_F  s.t.  Q >= 0, R + Phi(1/alpha)' Q Phi(alpha) = 0
    rng = np.random.default_rng(11)
    n, alpha, R = 4, -0.6, 1.0
    A = rng.standard_normal((n, n)) / 2
    B = rng.standard_normal((n, 1))
    M = rng.standard_normal((n, 2))
    Qd = M @ M.T
    I = np.eye(n)
    v = np.linalg.solve(alpha * I - A, B).ravel()
    w = np.linalg.solve(I / alpha - A, B).ravel()
    Ct = np.column_stack([np.linalg.matrix_power(A, k) @ B[:, 0] for k in range(n)])
    Q = cp.Variable((n, n), symmetric=True)
    prob = cp.Problem(
        cp.Minimize(cp.sum_squares(Ct.T @ (Q - Qd) @ Ct)),
        [Q >> 0, R + w @ Q @ v == 0],
    )
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        prob.solve(**_TOL)
    ws = nearest_weight(A, B, Qd, alpha, R=R, method="constrained")
    assert np.max(np.abs(ws.Q - Q.value)) / np.max(np.abs(Q.value)) < 1e-6
    assert np.linalg.norm(Ct.T @ (ws.Q - Qd) @ Ct) <= np.sqrt(prob.value) * (1 + 1e-9)
