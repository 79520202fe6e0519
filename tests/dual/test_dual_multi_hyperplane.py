"""Hyperplanes for m inputs (issue 17, Deliver 2): m = 1 equals the single-input designs; random plants
satisfy the defining identities or raise a typed error; the weight is the nearest one (cvxpy cross-check)."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from dvsc._tol import RICCATI_RESIDUAL_MAX
from dvsc.design import lqr_hyperplane, nearest_weight, placement_hyperplane, qltr_hyperplanes
from dvsc.design.lqr import ALPHA_TOL, STRUCTURE_TOL
from dvsc.design.multi import multi_equivalent_feedback
from dvsc.design.multi_hyperplane import left_surfaces, multi_lqr_hyperplane, multi_qltr_hyperplanes
from dvsc.design.multi_placement import multi_placement_hyperplane
from dvsc.design.multi_weight import CONSTRAINT_RESIDUAL_MAX, _Plant, _constraints, multi_nearest_weight
from dvsc.errors import DvscError, InfeasibleError, InputError
from dvsc.lti import dlqr
from dvsc.models import disk_drive_matrices

#: the general engine on a single-input plant reaches the single-input design to this relative accuracy:
#: both solve the same convex problem in metric bases that differ by an orthogonal factor
GENERAL_M1_RTOL = 1e-7
#: cvxpy (Clarabel) solves the cone program to ~1e-8 relative
CVXPY_RTOL = 1e-5

A4, B4, C4 = disk_drive_matrices(ts=40e-6)[:3]  # the thesis plant (Chapter 5), one input


def test_m1_lqr_hyperplane_equals_tang_design_exactly():
    Qd = 1e10 * C4.T @ C4
    ref = lqr_hyperplane(A4, B4, Qd, -0.92)
    got = multi_lqr_hyperplane(A4, B4, Qd, [-0.92])
    assert np.array_equal(got.F, ref.F) and np.array_equal(got.G[0], ref.G) and np.array_equal(got.Q, ref.Q)
    assert got.single is ref or np.array_equal(got.single.P, ref.P)
    w = multi_nearest_weight(A4, B4, Qd, -0.92)
    assert np.array_equal(w.Q, nearest_weight(A4, B4, Qd, -0.92).Q)


def test_m1_placement_and_qltr_equal_the_single_input_designs():
    poles = [0.9, 0.8, 0.7, -0.5]
    ref = placement_hyperplane(A4, B4, poles, -0.5)
    got = multi_placement_hyperplane(A4, B4, poles, -0.5)
    assert np.array_equal(got.F, ref.F) and np.array_equal(got.G[0], ref.G) and np.array_equal(got.A_eq, ref.A_eq)
    H = np.array([[0.5], [200.0], [1e5], [1e7]])
    qr = qltr_hyperplanes(A4, B4, C4, H, -0.92, [1e8, 1e12], dt=40e-6)
    qm = multi_qltr_hyperplanes(A4, B4, C4, H, -0.92, [1e8, 1e12], dt=40e-6)
    for a, b in zip(qr, qm):
        assert np.array_equal(a.F, b.F) and np.array_equal(a.G, b.G[0])


def test_general_engine_on_one_input_reaches_the_single_input_weight():
    # directions given explicitly: the m-input engine (Gram-factor metric, multi-constraint dual) runs
    A, B = A4, B4
    Qd = 1e8 * C4.T @ C4
    ref = nearest_weight(A, B, Qd, -0.92)
    got = multi_nearest_weight(A, B, Qd, [-0.92], directions=[[1.0]])
    assert got.single is None
    T = _Plant(A, B, np.eye(1), "reachability", 4).T
    Qs_ref, Qs = ref.Q * np.outer(T, T), got.Q * np.outer(T, T)
    assert np.abs(Qs - Qs_ref).max() <= GENERAL_M1_RTOL * np.abs(Qs_ref).max()
    assert got.constraint_residual <= CONSTRAINT_RESIDUAL_MAX


@st.composite
def plants(draw):
    m = draw(st.integers(2, 3))
    n = draw(st.integers(m + 2, 7))
    seed = draw(st.integers(0, 2**31 - 1))
    rng = np.random.default_rng(seed)
    A = rng.standard_normal((n, n))
    A *= draw(st.floats(0.3, 1.3)) / max(np.abs(np.linalg.eigvals(A)).max(), 1e-3)
    B = rng.standard_normal((n, m))
    C = rng.standard_normal((1, n))
    alphas = np.array(draw(st.lists(st.floats(-0.95, -0.05), min_size=m, max_size=m)))
    if draw(st.booleans()):
        alphas[:] = alphas[0]  # a repeated alpha: an eigenvalue of geometric multiplicity m
    rho = 10.0 ** draw(st.floats(-1, 6))
    R = 10.0 ** np.array(draw(st.lists(st.floats(-2, 2), min_size=m, max_size=m)))
    return A, B, C, alphas, rho, R


@settings(max_examples=40, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(plants())
def test_random_plants_satisfy_the_identities_or_raise_a_typed_error(data):
    A, B, C, alphas, rho, R = data
    try:
        d = multi_lqr_hyperplane(A, B, rho * C.T @ C + 1e-3 * np.eye(A.shape[0]), alphas, R=R)
    except DvscError:
        return  # infeasible weight, alpha an eigenvalue of A, no stabilizing DARE, ...: all typed
    # eigenvalues placed (each alpha as often as it is given)
    ev = np.linalg.eigvals(A - B @ d.F)
    for a in np.unique(alphas):
        k = int(np.sum(alphas == a))
        assert np.sort(np.abs(ev - a))[k - 1] <= 1e3 * ALPHA_TOL * abs(a) * max(1.0, np.abs(ev).max())
    # G B invertible, rows are left eigenvectors, F identity (eq. 4.2 generalised)
    assert np.linalg.matrix_rank(d.G @ B) == B.shape[1]
    Acl = A - B @ d.F
    assert np.allclose(d.G @ Acl, np.diag(alphas) @ d.G, atol=1e-6 * np.abs(Acl).max())
    assert d.structure_error <= STRUCTURE_TOL or d.structure_error_scaled <= STRUCTURE_TOL
    F2 = multi_equivalent_feedback(A, B, d.G, alphas)
    assert np.linalg.norm(F2 - d.F) <= 1e-5 * np.linalg.norm(d.F) * max(1.0, d.gb_condition)
    # Riccati residual and the LQR gain of the weight found
    assert d.riccati_residual <= RICCATI_RESIDUAL_MAX
    lq = dlqr(A, B, d.Q, d.R)
    assert np.allclose(lq.K, d.F, rtol=1e-6, atol=1e-9 * np.abs(d.F).max())
    assert d.weight.constraint_residual <= CONSTRAINT_RESIDUAL_MAX
    assert np.linalg.eigvalsh(d.Q).min() >= -1e-8 * np.abs(d.Q).max() * d.weight.metric_condition


def test_the_weight_is_the_nearest_one_cvxpy_cross_check():
    cp = pytest.importorskip("cvxpy")
    rng = np.random.default_rng(1)
    n, m = 6, 2
    A, B, C = rng.standard_normal((n, n)) * 0.4, rng.standard_normal((n, m)), rng.standard_normal((1, n))
    Qd, R = 100 * C.T @ C, np.diag([1.0, 2.0])
    for alphas in ([-0.5, -0.6], [0.3, -0.7]):
        w = multi_nearest_weight(A, B, Qd, alphas, R=[1.0, 2.0])
        pl = _Plant(A, B, R, "reachability", n)
        v, ww, c = _constraints(pl, R, w.directions, [(pl.phi(a, "a"), pl.phi(1 / a, "b")) for a in alphas])
        X = cp.Variable((n, n), PSD=True)
        obj = cp.norm(pl.L_s.T @ (X - Qd * pl.TT) @ pl.L_s, "fro")
        prob = cp.Problem(cp.Minimize(obj), [ww[:, k] @ X @ v[:, k] == c[k] for k in range(v.shape[1])])
        prob.solve(solver="CLARABEL")
        assert w.distance <= prob.value * (1 + CVXPY_RTOL)
        assert abs(w.distance - prob.value) <= CVXPY_RTOL * prob.value


def test_optimal_directions_are_never_farther_than_auto():
    rng = np.random.default_rng(3)
    n, m = 6, 2
    A, B, C = rng.standard_normal((n, n)) * 0.4, rng.standard_normal((n, m)), rng.standard_normal((1, n))
    auto = multi_nearest_weight(A, B, 100 * C.T @ C, [-0.5, -0.6])
    opt = multi_nearest_weight(A, B, 100 * C.T @ C, [-0.5, -0.6], directions="optimal")
    assert opt.distance <= auto.distance and opt.constraint_residual <= CONSTRAINT_RESIDUAL_MAX


def test_the_reachability_metric_makes_the_design_independent_of_units():
    rng = np.random.default_rng(4)
    n, m = 5, 2
    A, B, C = rng.standard_normal((n, n)) * 0.4, rng.standard_normal((n, m)), rng.standard_normal((1, n))
    S = np.diag(10.0 ** rng.uniform(-3, 3, n))  # x = S x': new state units
    D = np.diag([1e-3, 1e2])  # u = D u': new input units, R' = D R D
    d = multi_lqr_hyperplane(A, B, 1e3 * C.T @ C, [-0.5, -0.6], R=[1.0, 4.0])
    Si = np.linalg.inv(S)
    d2 = multi_lqr_hyperplane(Si @ A @ S, Si @ B @ D, 1e3 * (C @ S).T @ (C @ S), [-0.5, -0.6],
                              R=np.diag([1.0, 4.0]) * np.diag(D) ** 2)
    assert np.allclose(np.sort_complex(d.closed_loop_poles), np.sort_complex(d2.closed_loop_poles), atol=1e-9)
    assert np.allclose(D @ d2.F @ Si, d.F, rtol=1e-6, atol=1e-9 * np.abs(d.F).max())


def test_multi_input_placement_places_the_sliding_dynamics():
    A = np.array([[1.0, 0.1, 0.0, 0.0], [0.0, 1.0, 0.1, 0.0], [0.0, 0.0, 0.9, 0.1], [0.0, 0.0, 0.0, 0.8]])
    B = np.array([[0.0, 0.0], [1.0, 0.0], [0.0, 0.0], [0.0, 1.0]])
    d = multi_placement_hyperplane(A, B, [0.6, 0.5, 0.3, -0.4], [0.3, -0.4])
    assert d.max_pole_error < 1e-10
    assert np.allclose(np.sort(d.surface_poles.real), [0.5, 0.6])
    assert np.allclose(d.G @ d.A_eq, np.diag([0.3, -0.4]) @ d.G, atol=1e-12)
    with pytest.raises(InputError, match="among the real requested poles"):
        multi_placement_hyperplane(A, B, [0.6, 0.5, 0.3, -0.4], [0.3, -0.5])


def test_typed_refusals():
    A, B = np.diag([0.5, 0.2]), np.eye(2)
    with pytest.raises(InfeasibleError, match="eigenvalue constraints"):  # 4 equations, 3 unknowns
        multi_lqr_hyperplane(A, B, np.ones((2, 2)), [0.3, 0.1])
    A3, B3 = np.array([[0.5, 1.0, 0.0], [0.0, 0.2, 1.0], [0.0, 0.0, -0.3]]), np.eye(3)[:, 1:]
    with pytest.raises(InputError, match="eigenvalue of A"):
        multi_nearest_weight(A3, B3, np.eye(3), [0.5, -0.6])
    with pytest.raises(InputError, match="alpha must be real"):
        multi_nearest_weight(A3, B3, np.eye(3), [1.5, -0.6])
    with pytest.raises(InputError, match="R must be positive definite"):
        multi_nearest_weight(A3, B3, np.eye(3), [0.1, -0.6], R=[1.0, -1.0])
    with pytest.raises(DvscError, match="not .numerically. controllable"):
        multi_nearest_weight(np.diag([0.5, 0.2, -0.3]), np.eye(3)[:, :2], np.eye(3), [0.1, -0.6])
    with pytest.raises(DvscError):
        left_surfaces(np.diag([0.5, 0.2]), np.eye(2), [0.5, 0.3])
