"""Riccati accuracy evidence (issue 15.8): the reported residual is an upper bound of the true one
(50-digit mpmath), the forward-error bounds hold against a 50-digit Newton reference, refinement is
accepted on the forward error, and the warm start (X0=) converges to the same solution."""

from __future__ import annotations

import numpy as np
import pytest
import scipy.linalg as sla
from lti_are_cases import care_cases
from lti_models import TS_DISK, disk_drive, rpv_augmented
from lti_mp import care_residual_mp, dare_residual_mp, riccati_newton_mp

from dvsc.lti import c2d, care, dare, dlqr, lqr, riccati_residual
from dvsc.lti import _are_solve


@pytest.fixture(scope="module")
def chapter5():
    A, B, C = disk_drive()
    Ad, Bd = c2d(A, B, TS_DISK)
    return Ad, Bd, C


def _problems(chapter5):
    Ad, Bd, C = chapter5
    Aa, Ba, Ca = rpv_augmented()
    a, b, q, r, _ = care_cases()[12]  # carex #13: badly scaled, condition ~1e12
    out = {f"ch5-rho-1e{k}": (Ad, Bd, 10.0**k * C.T @ C, np.eye(1), True) for k in (0, 6, 12, 18)}
    out.update({f"rpv-rho-1e-{k}": (Aa, Ba, Ca.T @ Ca, 10.0**-k * np.eye(2), False) for k in (5, 15)})
    out["carex13"] = (np.asarray(a, float), np.asarray(b, float), np.asarray(q, float), np.eye(1), False)
    return out


NAMES = ["ch5-rho-1e0", "ch5-rho-1e6", "ch5-rho-1e12", "ch5-rho-1e18", "rpv-rho-1e-5", "rpv-rho-1e-15", "carex13"]


@pytest.mark.parametrize("name", NAMES)
def test_reported_residual_is_never_below_the_true_one(chapter5, name):
    A, B, Q, R, disc = _problems(chapter5)[name]
    sol = (dare if disc else care)(A, B, Q, R)
    true = (dare_residual_mp if disc else care_residual_mp)(A, B, Q, R, sol.X)
    assert true <= sol.residual_original <= true * (1 + 1e-8) + 1e-300
    # the scaled residual, against the 50-digit evaluation of the exactly scaled data
    sc = _are_solve.scale_problem(_are_solve.checks.check_problem(A, B, Q, R, None, complex_ok=False))
    X_s = sc.scaling.cost(sol.X) / sc.c  # exact: powers of two
    true_s = (dare_residual_mp if disc else care_residual_mp)(sc.A, sc.B, sc.Q, sc.R, X_s)
    assert true_s <= sol.residual <= true_s * (1 + 1e-8) + 1e-300


def test_riccati_residual_is_an_upper_bound_for_any_X(chapter5):
    """riccati_residual (double-double, with an evaluation bound) against 50 digits, for SciPy's
    solution and for perturbed ones: never below, and equal to 8 digits."""
    Ad, Bd, C = chapter5
    rng = np.random.default_rng(4)
    for k in (0, 9, 18):
        Q = 10.0**k * C.T @ C
        X0 = sla.solve_discrete_are(Ad, Bd, Q, np.eye(1))
        for delta in (0.0, 1e-15, 1e-12):
            E = rng.standard_normal((4, 4))
            X = X0 * (1 + delta * (E + E.T))
            true = dare_residual_mp(Ad, Bd, Q, np.eye(1), X)
            got = riccati_residual(Ad, Bd, Q, 1.0, X, discrete=True)
            assert true <= got <= true * (1 + 1e-8)


@pytest.mark.parametrize("name", NAMES)
def test_forward_error_bounds_hold(chapter5, name):
    A, B, Q, R, disc = _problems(chapter5)[name]
    sol = (dare if disc else care)(A, B, Q, R)
    Xs, Ks = riccati_newton_mp(A, B, Q, R, sol.X, discrete=disc)
    err_x = np.linalg.norm(sol.X - Xs) / np.linalg.norm(Xs)
    err_k = np.linalg.norm(sol.K - Ks) / np.linalg.norm(Ks)
    assert err_x <= sol.forward_error <= 1e-13
    assert err_k <= sol.gain_forward_error <= 1e-12
    # refinement never leaves X or K worse than SciPy's first solve on the same (scaled) data
    s = _are_solve.scale_problem(_are_solve.checks.check_problem(A, B, Q, R, None, complex_ok=False))
    X0 = (sla.solve_discrete_are if disc else sla.solve_continuous_are)(s.A, s.B, s.Q, s.R)
    X0 = s.c * s.scaling.solution(X0)
    assert err_x <= max(np.linalg.norm(X0 - Xs) / np.linalg.norm(Xs), np.finfo(float).eps)


def test_a_step_that_raises_the_forward_error_is_rejected(chapter5, monkeypatch):
    """The refinement keeps a Newton step only if the next correction (the forward-error estimate) is
    smaller. A corrupted correction (10x too long) must therefore be refused, the start kept."""
    Ad, Bd, C = chapter5
    s = _are_solve.scale_problem(_are_solve.checks.check_problem(Ad, Bd, 1e6 * C.T @ C, np.eye(1), None,
                                                                 complex_ok=False))
    X0 = sla.solve_discrete_are(s.A, s.B, s.Q, s.R)
    honest = _are_solve.refine(s, X0, discrete=True, method="scipy")
    assert honest.steps >= 1
    real = _are_solve._correction

    def corrupted(s_, ev, discrete):
        op, dX, dK = real(s_, ev, discrete)
        return op, 10.0 * dX, 10.0 * dK

    monkeypatch.setattr(_are_solve, "_correction", corrupted)
    cand = _are_solve.refine(s, X0, discrete=True, method="scipy")
    assert cand.steps == 0 and np.array_equal(cand.X, 0.5 * (X0 + X0.T))


def test_warm_start_reaches_the_same_solution(chapter5):
    Ad, Bd, C = chapter5
    Q1, Q2 = 1e8 * C.T @ C, 3e8 * C.T @ C
    first = dlqr(Ad, Bd, Q1, 1.0)
    cold = dlqr(Ad, Bd, Q2, 1.0)
    warm = dlqr(Ad, Bd, Q2, 1.0, X0=first.P)
    assert warm.method == "warm" and cold.method == "scipy"
    assert np.linalg.norm(warm.P - cold.P) <= (warm.forward_error + cold.forward_error) * np.linalg.norm(cold.P)
    assert warm.residual <= 1e-15
    # a start whose closed loop is unstable is not used: the usual solve runs instead
    A = np.array([[1.2, 1.0], [0.0, 0.5]])
    B = np.array([[0.0], [1.0]])
    res = dlqr(A, B, np.eye(2), 1.0, X0=np.zeros((2, 2)))
    assert res.method == "scipy" and np.max(np.abs(res.poles)) < 1


def test_warm_start_continuous():
    Aa, Ba, Ca = rpv_augmented()
    Q = Ca.T @ Ca
    first = lqr(Aa, Ba, Q, 1e-4 * np.eye(2))
    warm = lqr(Aa, Ba, Q, 3e-5 * np.eye(2), X0=first.P)
    cold = lqr(Aa, Ba, Q, 3e-5 * np.eye(2))
    assert warm.method == "warm"
    np.testing.assert_allclose(warm.K, cold.K, rtol=1e-12, atol=1e-12 * np.abs(cold.K).max())


@pytest.mark.parametrize("name", ["ch5-rho-1e6", "ch5-rho-1e18", "rpv-rho-1e-15", "carex13"])
def test_original_residual_is_the_exact_image_of_the_scaled_evaluation(chapter5, name, monkeypatch):
    """residual_original comes from the scaled evaluation mapped back by powers of two (no second
    double-double evaluation); it equals a direct evaluation in the original units, and the direct
    evaluation is still what runs when the scaled data are not an exact image (forced here)."""
    from dvsc.lti import riccati as ric

    A, B, Q, R, disc = _problems(chapter5)[name]
    p = ric.checks.check_problem(A, B, Q, R, None, complex_ok=False)
    assert ric._exact_image(p, _are_solve.scale_problem(p))
    sol = (dare if disc else care)(A, B, Q, R)
    direct = riccati_residual(A, B, Q, R, sol.X, discrete=disc)
    assert sol.residual_original == pytest.approx(direct, rel=1e-10)
    true = (dare_residual_mp if disc else care_residual_mp)(A, B, Q, R, sol.X)
    assert true <= sol.residual_original
    monkeypatch.setattr(ric, "_exact_image", lambda p, s: False)
    again = (dare if disc else care)(A, B, Q, R)
    assert again.residual_original == direct


def test_contraction_probe_is_skipped_only_where_its_bound_is_far_below_the_limit(chapter5, monkeypatch):
    """The certified Chapter 5 solve skips the second correction (its a-priori bound is tiny); with the
    bound forced large the probe runs, measures a ratio below the limit, and the solution is the same."""
    from dvsc.lti import _are_certify as cert

    Ad, Bd, C = chapter5
    Q = 1e12 * C.T @ C
    s = _are_solve.scale_problem(_are_solve.checks.check_problem(Ad, Bd, Q, np.eye(1), None, complex_ok=False))
    cand = _are_solve.refine(s, sla.solve_discrete_are(s.A, s.B, s.Q, s.R), discrete=True, method="scipy")
    skipped = cert._contraction(s, cand, True)
    assert skipped.q * cert.PROBE_SAFETY <= cert.CONTRACTION_MAX
    fast = dlqr(Ad, Bd, Q, 1.0)
    monkeypatch.setattr(cert, "_contraction_bound", lambda *a: np.inf)
    probed = cert._contraction(s, cand, True)
    assert probed.q <= skipped.q  # the bound is an upper bound of the measured ratio
    assert np.array_equal(probed.dX, skipped.dX)
    slow = dlqr(Ad, Bd, Q, 1.0)
    assert np.array_equal(slow.P, fast.P) and slow.forward_error == fast.forward_error
