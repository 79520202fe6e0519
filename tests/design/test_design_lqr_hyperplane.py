"""LQR hyperplane with a preset real eigenvalue (Section 2.4, eq. 2.50) and qLTR (Section 4.5), Chapter 5."""

import json

import mpmath as mp
import numpy as np
import pytest

from dvsc.design import (
    lqr_hyperplane,
    nearest_weight,
    qltr_hyperplanes,
    solve_constraints,
    tang_constraint,
)
from dvsc.errors import DesignError, DimensionError, InfeasibleError, InputError

RHOS = (1e14, 1e16, 1e17)
ALPHA = -0.92


@pytest.fixture(scope="module")
def plant():
    from dvsc.models import disk_drive_plant_discrete

    s = disk_drive_plant_discrete()
    return np.asarray(s.A), np.asarray(s.B), np.asarray(s.C)


def _mp_check(A, B, F, Q, R, alpha):
    """Independent 60-digit checks: det(alpha I - A + B F) and R + Phi(1/alpha)' Q Phi(alpha)."""
    mp.mp.dps = 60
    n = A.shape[0]
    Am, Bm, Fm, Qm = (mp.matrix(x.tolist()) for x in (A, B, F, Q))
    Acl = Am - Bm * Fm
    # relative size of the characteristic polynomial at alpha: det / prod(|alpha - lam_i|) ~ compare
    # against the perturbation of alpha by 1e-9
    det0 = mp.det(alpha * mp.eye(n) - Acl)
    det1 = mp.det(alpha * (1 + 1e-9) * mp.eye(n) - Acl)
    I = mp.eye(n)
    v = mp.lu_solve(alpha * I - Am, Bm)
    w = mp.lu_solve(I / alpha - Am, Bm)
    rd = R + (w.T * Qm * v)[0]
    mag = R + sum(abs(w[i]) * abs(Qm[i, j]) * abs(v[j]) for i in range(n) for j in range(n))
    return float(abs(det0 / (det1 - det0))), float(abs(rd) / mag)


@pytest.mark.parametrize("method", ["constrained", "least_squares"])
@pytest.mark.parametrize("rho", RHOS)
def test_design_chapter_5_lqr_hyperplane(plant, rho, method, record_property):
    # Section 5.3: Qd = rho C'C, R = 1, alpha = -0.92 (Section 5.2), rho in {1e14, 1e16, 1e17}
    A, B, C = plant
    d = lqr_hyperplane(A, B, rho * C.T @ C, ALPHA, method=method)
    assert d.alpha_rel_error < 1e-9
    assert d.alpha_separation > 1e-3
    assert d.structure_error < 1e-12
    assert d.riccati_residual < 1e-12
    assert d.constraint_residual < 1e-12
    if method == "constrained":
        assert d.q_min_eig > -1e-14
    # independent high-precision check of the claims with the returned F and Q
    ratio, con = _mp_check(A, B, d.F, d.Q, 1.0, ALPHA)
    assert ratio < 1e-2  # det(alpha I - A + BF) is < 1 % of its change for a 1e-9 relative move of alpha
    assert con < 1e-12
    # G: unit norm, G B > 0, and F = G (A - alpha I)/(GB) (eq. 4.2)
    assert np.linalg.norm(d.G) == pytest.approx(1.0, rel=1e-14) and float(d.G @ B[:, 0]) > 0
    rec = {
        "rho": rho,
        "method": method,
        "F": d.F.ravel().tolist(),
        "G": d.G.tolist(),
        **{k: v for k, v in d.summary().items() if isinstance(v, float)},
    }
    record_property("chapter5", json.dumps(rec))
    print("CHAPTER5", json.dumps(rec))


def test_design_chapter_5_methods_and_rhos_agree(plant):
    # at these rho the closed loop is deep in cheap control: both methods give the same F to 1e-6
    A, B, C = plant
    Fs = [lqr_hyperplane(A, B, r * C.T @ C, ALPHA, method=m).F for r in RHOS for m in ("constrained", "least_squares")]
    for F in Fs[1:]:
        assert np.allclose(F, Fs[0], rtol=1e-5, atol=0)


def test_design_chapter_5_qltr(plant):
    from dvsc.lti import dlqe

    A, B, C = plant
    kal = dlqe(A, np.diag([0.05, 0, 0, 0]), C, np.diag([1.0, 0, 0, 0]), 1.0)  # listing C.2
    H = A @ kal.M
    q = qltr_hyperplanes(A, B, C, H, ALPHA, RHOS)
    assert len(q) == 3 and q.rhos == RHOS and np.array_equal(q.H, H)
    for rho, d in zip(RHOS, q):
        assert np.allclose(d.Qd, rho * C.T @ C)
        assert d.alpha_rel_error < 1e-9
    assert q.gains().shape == (3, 4) and q.surfaces().shape == (3, 4)
    # alpha from the thesis constraint set is admissible here
    p = solve_constraints(alpha=ALPHA, dt=40e-6, phi=40e-6)
    assert q.alpha == p.alpha
    json.dumps(q.to_dict())
    with pytest.raises(InputError, match="rho must be finite and > 0"):
        qltr_hyperplanes(A, B, C, H, ALPHA, [1e14, -1.0])
    with pytest.raises(DimensionError, match="H"):
        qltr_hyperplanes(A, B, C, H[:3], ALPHA, RHOS)


def test_design_chapter_5_units_do_not_change_the_design(plant):
    # reachability metric: a change of units (x' = S x, e.g. inches -> micro-inches, seconds -> ms)
    # gives the same closed loop, the same sliding surface up to the change of coordinates
    A, B, C = plant
    S = np.diag([1e6, 1e3, 1.0, 1e-3]) * 0.0254
    Si = np.linalg.inv(S)
    # (constrained only: the least-squares Q is indefinite by a hair, -6e-14 relative in the plant's
    # scaled coordinates but -1.5e-8 in these units, and dlqr's PSD tolerance is not unit free)
    for method in ("constrained",):
        d = lqr_hyperplane(A, B, 1e16 * C.T @ C, ALPHA, method=method)
        d2 = lqr_hyperplane(S @ A @ Si, S @ B, Si.T @ (1e16 * C.T @ C) @ Si, ALPHA, method=method)
        p1, p2 = (np.sort_complex(x.closed_loop_poles) for x in (d, d2))
        assert np.max(np.abs(p1 - p2)) < 1e-9
        assert np.allclose(d2.F @ S, d.F, rtol=1e-8, atol=0)


# ---------------------------------------------------------------- errors


@pytest.mark.parametrize("alpha", [0.0, 1.0, -1.0, 1.5, -3.0])
def test_design_lqr_hyperplane_alpha_out_of_range(plant, alpha):
    A, B, C = plant
    with pytest.raises(InputError, match=r"0 < \|alpha\| < 1"):
        lqr_hyperplane(A, B, C.T @ C, alpha)


def test_design_lqr_hyperplane_alpha_eigenvalue_of_A():
    A = np.diag([0.5, -0.3])
    B = np.array([[1.0], [1.0]])
    with pytest.raises(InputError, match=r"alpha = 0.5 is an eigenvalue of A"):
        lqr_hyperplane(A, B, np.eye(2), 0.5)
    A2 = np.diag([2.0, -0.3])  # 1/alpha = 2
    with pytest.raises(InputError, match=r"1/alpha = 2 is an eigenvalue of A"):
        lqr_hyperplane(A2, B, np.eye(2), 0.5)


def test_design_lqr_hyperplane_infeasible():
    # scalar plant a = 0.5: the LQR closed-loop pole a r/(r + b^2 p) lies in (0, 0.5]; -0.9 is
    # unreachable with q >= 0 (Phi(1/alpha) is a positive multiple of Phi(alpha))
    A, B = np.array([[0.5]]), np.array([[1.0]])
    with pytest.raises(InfeasibleError, match="no positive semidefinite Q"):
        lqr_hyperplane(A, B, np.eye(1), -0.9)
    # least squares "succeeds" with a negative weight, which dlqr refuses (Remark 5.2)
    with pytest.raises(DesignError, match="Remark 5.2"):
        lqr_hyperplane(A, B, np.eye(1), -0.9, method="least_squares")
    # but alpha = 0.3 is reachable: q = r (a/alpha - 1)(1/(alpha a) - 1)... check the eigenvalue
    d = lqr_hyperplane(A, B, np.eye(1), 0.3)
    assert d.closed_loop_poles[0].real == pytest.approx(0.3, rel=1e-12)


def test_design_lqr_hyperplane_alpha_not_simple():
    # Qd >= 0 on both f(alpha) = 0 and f'(alpha) = 0, f(z) = R + Phi(1/z)' Q Phi(z): the LQR
    # closed loop then has alpha as a double eigenvalue (a Jordan block), and the nearest Q is Qd
    cp = pytest.importorskip("cvxpy")
    rng = np.random.default_rng(0)
    n, alpha = 3, -0.5
    A = rng.standard_normal((n, n)) / np.sqrt(n)
    B = rng.standard_normal((n, 1))
    I = np.eye(n)

    def sym(a, b):
        return 0.5 * (np.outer(a, b) + np.outer(b, a))

    def Phi(z):
        return np.linalg.solve(z * I - A, B).ravel()

    def dPhi(z):
        return -np.linalg.solve(z * I - A, np.linalg.solve(z * I - A, B)).ravel()

    W1 = sym(Phi(1 / alpha), Phi(alpha))
    W2 = sym(Phi(1 / alpha), dPhi(alpha)) - alpha**-2 * sym(dPhi(1 / alpha), Phi(alpha))
    basis = []
    for i in range(n):
        for j in range(i, n):
            E = np.zeros((n, n))
            E[i, j] = E[j, i] = 1
            basis.append(E)
    M = np.array([[np.sum(W * E) for E in basis] for W in (W1, W2)])
    q0 = np.linalg.lstsq(M, np.array([-1.0, 0.0]), rcond=None)[0]
    N = np.linalg.svd(M)[2][2:].T
    t, s = cp.Variable(N.shape[1]), cp.Variable()
    Qv = sum((q0[k] + N[k] @ t) * basis[k] for k in range(len(basis)))
    cp.Problem(cp.Maximize(s), [Qv - s * I >> 0, cp.norm(t) <= 1e3]).solve(solver="CLARABEL")
    assert s.value > 1e-3
    Qd = sum((q0[k] + N[k] @ t.value) * basis[k] for k in range(len(basis)))  # exactly on both planes
    with pytest.raises(DesignError, match="not a simple eigenvalue"):
        lqr_hyperplane(A, B, Qd, alpha)


def test_design_lqr_hyperplane_input_errors(plant):
    A, B, C = plant
    with pytest.raises(InputError, match="Qd must be symmetric"):
        lqr_hyperplane(A, B, np.triu(np.ones((4, 4))), ALPHA)
    with pytest.raises(DimensionError, match="single column"):
        lqr_hyperplane(A, np.hstack([B, B]), C.T @ C, ALPHA)
    with pytest.raises(DimensionError, match="Qd"):
        lqr_hyperplane(A, B, np.eye(3), ALPHA)
    with pytest.raises(InputError, match="method"):
        lqr_hyperplane(A, B, C.T @ C, ALPHA, method="lmi")
    with pytest.raises(InputError, match="metric"):
        lqr_hyperplane(A, B, C.T @ C, ALPHA, metric="scaled")
    with pytest.raises(InputError, match="R must be > 0"):
        lqr_hyperplane(A, B, C.T @ C, ALPHA, R=0.0)


def test_design_lqr_hyperplane_uncontrollable_reachability_metric():
    A = np.diag([0.5, 0.2])
    B = np.array([[1.0], [0.0]])  # mode 0.2 uncontrollable
    with pytest.raises(DesignError, match="not \\(numerically\\) controllable"):
        lqr_hyperplane(A, B, np.eye(2), 0.3)
    # the given-coordinates metric does not need controllability
    d = lqr_hyperplane(A, B, np.eye(2), 0.3, metric="given")
    assert d.alpha_rel_error < 1e-9


def test_design_lqr_hyperplane_given_metric_is_plain_frobenius():
    # metric="given" on well-scaled data equals the textbook closed form of the least-squares problem
    rng = np.random.default_rng(3)
    A = rng.standard_normal((3, 3)) / 2
    B = rng.standard_normal((3, 1))
    Qd = np.eye(3) * 5
    c = tang_constraint(A, B, -0.4)
    ws = nearest_weight(A, B, Qd, -0.4, method="least_squares", metric="given")
    Q = Qd - (np.sum(c.W * Qd) + 1.0) / np.sum(c.W * c.W) * c.W
    assert np.allclose(ws.Q, Q, rtol=1e-12, atol=1e-12)


def test_design_lqr_hyperplane_result_dict_and_plot(plant):
    A, B, C = plant
    d = lqr_hyperplane(A, B, 1e14 * C.T @ C, ALPHA)
    js = json.loads(json.dumps(d.to_dict()))
    assert js["method"] == "constrained" and len(js["closed_loop_poles"]) == 4
    assert len(js["closed_loop_poles"][0]) == 2  # complex as [re, im]
    fig = d.plot()
    assert fig.axes[0].get_title().startswith("LQR hyperplane")


# Chapter 5 numbers of the previous wave's note (issue 3), printed there to 8-9 significant digits:
# pinned at 3e-8 relative (half a unit in the 8th printed digit of 1.7867427e-2 is 2.8e-8), so that any
# change of the design beyond the printing fails.
CH5_PINNED = {
    (1e14, "constrained"): [244.14475927, 1.7867426e-2, 6.2880247e-7, 1.4846592e-11],
    (1e14, "least_squares"): [244.14478295, 1.7867427e-2, 6.2880249e-7, 1.4846593e-11],
}
CH5_G_1E14 = [0.99999999863, 5.2350610e-5, 1.1706280e-9, 1.2147751e-14]
CH5_F1 = {1e16: 244.14475718, 1e17: 244.14475716}


@pytest.mark.parametrize("rho,method", sorted(CH5_PINNED))
def test_design_chapter_5_pinned_gains(plant, rho, method):
    A, B, C = plant
    d = lqr_hyperplane(A, B, rho * C.T @ C, ALPHA, method=method)
    assert d.F[0] == pytest.approx(CH5_PINNED[rho, method], rel=3e-8)
    if method == "constrained":
        assert d.G == pytest.approx(CH5_G_1E14, rel=3e-8)
    # closed-loop poles -0.92, -0.1154, -0.0898 and one near 0 (-5.9e-8 at rho = 1e14)
    assert np.sort(d.closed_loop_poles.real) == pytest.approx([-0.92, -0.1154, -0.0898, -5.9e-8], rel=2e-2)


@pytest.mark.parametrize("rho", sorted(CH5_F1))
def test_design_chapter_5_pinned_f1(plant, rho):
    A, B, C = plant
    assert lqr_hyperplane(A, B, rho * C.T @ C, ALPHA).F[0, 0] == pytest.approx(CH5_F1[rho], rel=2e-10)


def test_design_chapter_5_rho_family_warm_starts_agree(plant):
    # qltr_hyperplanes starts each rho from its neighbour (dual multiplier and rescaled Riccati
    # solution): the same designs as separate cold calls, to rounding, on an 8-point family
    from dvsc.lti import dlqe

    A, B, C = plant
    H = A @ dlqe(A, np.diag([0.05, 0, 0, 0]), C, np.diag([1.0, 0, 0, 0]), 1.0).M
    rhos = np.logspace(6, 17, 8)
    fam = qltr_hyperplanes(A, B, C, H, ALPHA, rhos)
    for rho, d in zip(rhos, fam):
        cold = lqr_hyperplane(A, B, rho * C.T @ C, ALPHA)
        assert np.max(np.abs(d.F - cold.F) / np.abs(cold.F)) < 1e-9
        assert d.riccati_residual < 1e-14
    one = lqr_hyperplane(A, B, 1e15 * C.T @ C, ALPHA, start=fam[-3])
    assert np.max(np.abs(one.F - lqr_hyperplane(A, B, 1e15 * C.T @ C, ALPHA).F) / np.abs(one.F)) < 1e-9
