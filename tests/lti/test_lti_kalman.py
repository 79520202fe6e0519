"""Kalman estimators in MATLAB conventions; the Chapter 5 target filter in closed form."""

from __future__ import annotations

import numpy as np
import pytest
from lti_models import TS_DISK, TS_RPV, disk_drive, rpv, rpv_augmented

from dvsc.errors import DimensionError, InputError, RiccatiError
from dvsc.lti import c2d, dlqe, dlqr, lqe, lqed, lqr, van_loan


@pytest.fixture(scope="module")
def chapter5():
    A, B, C = disk_drive()
    Ad, Bd = c2d(A, B, TS_DISK)
    return Ad, Bd, C


def test_chapter5_target_filter_closed_form(chapter5):
    """Listing C.2: [T,P,Z,E] = dlqe(A, diag([.05 0 0 0]), C, diag([1 0 0 0]), 1).

    A's first column is e1 (the continuous A has a zero first column) and C = e1',
    G Q G' = w e1 e1' with w = 0.05^2 = 0.0025. Try P = p e1 e1': A P A' = p e1 e1',
    C P C' = p, A P C' = p e1, so the DARE P = APA' - APC'(CPC'+R)^-1 CPA' + GQG'
    reduces to p = p - p^2/(p + 1) + w, i.e. p^2 - w p - w = 0,
    p = (w + sqrt(w^2 + 4 w)) / 2. Then M = p/(1+p) e1, L = A M = M,
    Z = (I - M C) P = p/(1+p) e1 e1', and A - L C = A (I - p/(1+p) e1 e1') is
    block triangular: poles {1/(1+p)} and eig(A(2:4, 2:4)) (all inside the unit
    circle), so this P is the stabilizing solution.
    """
    A, _, C = chapter5
    np.testing.assert_array_equal(A[:, 0], [1, 0, 0, 0])
    w = 0.05**2
    p = (w + np.sqrt(w * w + 4 * w)) / 2
    res = dlqe(A, np.diag([0.05, 0, 0, 0]), C, np.diag([1.0, 0, 0, 0]), 1.0)
    e1 = np.eye(4)[:, :1]
    P_ex = p * e1 @ e1.T
    m = p / (1 + p)
    # the filter pole at 0.99992 (friction mode) makes this DARE's condition
    # number about 1/(1 - 0.99992^2) ~ 6e3, so 1e-12 is the honest bound
    # (measured: 1.8e-14 relative on P11, entries that vanish exactly are <= 3e-16)
    assert abs(res.P[0, 0] - p) <= 1e-12 * p
    assert np.max(np.abs(res.P - P_ex)) <= 1e-12 * p
    assert np.max(np.abs(res.M - m * e1)) <= 1e-12 * m
    assert np.max(np.abs(res.L - m * e1)) <= 1e-12 * m
    assert np.max(np.abs(res.Z - m * e1 @ e1.T)) <= 1e-12 * m
    poles_ex = np.concatenate([[1 / (1 + p)], np.linalg.eigvals(A[1:, 1:])])
    got = np.sort_complex(res.poles)
    np.testing.assert_allclose(got, np.sort_complex(poles_ex.astype(complex)), rtol=1e-12)
    assert res.residual <= 1e-14
    assert p == pytest.approx(0.05126562, rel=1e-7)


def test_dlqe_matlab_conventions_and_duality():
    rng = np.random.default_rng(7)
    n, p, q = 4, 2, 3
    A = rng.standard_normal((n, n)) * 0.6
    G = rng.standard_normal((n, q))
    C = rng.standard_normal((p, n))
    Q = np.diag([1.0, 0.5, 2.0])
    R = np.array([[1.0, 0.2], [0.2, 0.5]])
    k = dlqe(A, G, C, Q, R)
    # P solves the filter DARE
    S = C @ k.P @ C.T + R
    P_next = A @ k.P @ A.T - A @ k.P @ C.T @ np.linalg.solve(S, C @ k.P @ A.T) + G @ Q @ G.T
    np.testing.assert_allclose(P_next, k.P, rtol=1e-12, atol=1e-13)
    np.testing.assert_allclose(k.M, k.P @ C.T @ np.linalg.inv(S), rtol=1e-12)
    np.testing.assert_allclose(k.L, A @ k.M, rtol=1e-12)
    np.testing.assert_allclose(k.Z, (np.eye(n) - k.M @ C) @ k.P, rtol=1e-11, atol=1e-13)
    np.testing.assert_allclose(
        np.sort_complex(k.poles), np.sort_complex(np.linalg.eigvals(A - k.L @ C)), rtol=1e-10
    )
    # duality with dlqr(A', C', GQG', R)
    d = dlqr(A.T, C.T, G @ Q @ G.T, R)
    np.testing.assert_allclose(k.L, d.K.T, rtol=1e-12)
    np.testing.assert_allclose(k.P, d.P, rtol=1e-12)


def test_lqe_duality_and_equation():
    A, B, C = rpv()
    G = np.eye(6)
    Q = np.eye(6)
    R = 0.01 * np.eye(2)
    k = lqe(A, G, C, Q, R)
    Res = A @ k.P + k.P @ A.T - k.P @ C.T @ np.linalg.solve(R, C @ k.P) + Q
    assert np.linalg.norm(Res) <= 1e-11 * np.linalg.norm(A @ k.P)
    np.testing.assert_allclose(k.L, k.P @ C.T @ np.linalg.inv(R), rtol=1e-10)
    assert np.max(np.real(k.poles)) < 0
    d = lqr(A.T, C.T, Q, R)
    np.testing.assert_allclose(k.L, d.K.T, rtol=1e-12)


def test_lqe_cross_covariance():
    A, B, C = rpv()
    G = B
    Q = np.eye(2)
    R = np.eye(2)
    N = 0.1 * np.eye(2)
    k = lqe(A, G, C, Q, R, N)
    L_def = (k.P @ C.T + G @ N) @ np.linalg.inv(R)
    np.testing.assert_allclose(k.L, L_def, rtol=1e-10, atol=1e-14)


def test_lqed_matlab_semantics_rpv_target_filter():
    """Listing B.2 as intended (ERRATA): lqed(Aaug, I, Caug, L L', mu I, ts) on continuous data."""
    Ap, Bp, Cp = rpv()
    A, B, C = rpv_augmented()
    Llow = -np.linalg.inv(Cp @ np.linalg.solve(Ap, Bp))
    Lhigh = np.linalg.solve(Ap, Bp) @ np.linalg.inv(Cp @ np.linalg.solve(Ap, Bp))  # O'Dell, eq. 3.19
    L = np.vstack([Llow, Lhigh])
    mu = 0.01
    k = lqed(A, np.eye(8), C, L @ L.T, mu * np.eye(2), TS_RPV)
    Ad, _ = c2d(A, np.zeros((8, 1)), TS_RPV)
    np.testing.assert_array_equal(k.Ad, Ad)
    np.testing.assert_allclose(k.Qd, van_loan(A, None, L @ L.T, TS_RPV), rtol=0, atol=0)
    np.testing.assert_array_equal(k.Rd, mu * np.eye(2) / TS_RPV)
    direct = dlqe(Ad, np.eye(8), C, k.Qd, k.Rd)
    np.testing.assert_allclose(k.M, direct.M, rtol=1e-12, atol=1e-15)
    np.testing.assert_allclose(k.L, Ad @ k.M, rtol=1e-12, atol=1e-15)
    assert k.residual <= 1e-10
    assert np.max(np.abs(k.poles)) < 1


def test_kalman_errors():
    A = np.diag([1.5, 0.5])
    C = np.array([[0.0, 1.0]])
    with pytest.raises(RiccatiError, match=r"\(A, C\) is not detectable: the mode lambda = 1\.5"):
        dlqe(A, np.eye(2), C, np.eye(2), 1.0)
    with pytest.raises(RiccatiError, match=r"\(A, C\) is not detectable"):
        lqe(np.diag([1.0, -1.0]), np.eye(2), C, np.eye(2), 1.0)
    with pytest.raises(DimensionError, match=r"Q is 3x3; G has 2 column\(s\), so Q must be 2x2"):
        dlqe(A, np.eye(2), C, np.eye(3), 1.0)
    with pytest.raises(DimensionError, match=r"R is 2x2; C has 1 row\(s\), so R must be 1x1"):
        dlqe(A, np.eye(2), C, np.eye(2), np.eye(2))
    with pytest.raises(DimensionError, match="C has 3 columns; A is 2x2, so C needs 2 columns"):
        dlqe(A, np.eye(2), np.ones((1, 3)), np.eye(2), 1.0)
    with pytest.raises(InputError, match="R must be positive definite"):
        lqe(np.diag([0.5, 0.2]), np.eye(2), C, np.eye(2), 0.0)
    with pytest.raises(InputError, match="ts must be > 0"):
        lqed(A, np.eye(2), C, np.eye(2), 1.0, 0.0)


def test_noise_covariance_checks():
    A = np.diag([0.5, 0.2])
    C = np.array([[1.0, 1.0]])
    with pytest.raises(InputError, match=r"Q \(process noise covariance\) must be symmetric"):
        dlqe(A, np.eye(2), C, np.array([[1.0, 0.5], [0.0, 1.0]]), 1.0)
    with pytest.raises(InputError, match=r"Q \(process noise covariance\) must be positive semi-definite"):
        lqe(-np.eye(2), np.eye(2), C, np.diag([1.0, -2.0]), 1.0)
    with pytest.raises(InputError, match="R must be positive semi-definite; its smallest eigenvalue is -1"):
        dlqe(A, np.eye(2), C, np.eye(2), -1.0)


def test_dlqe_perfect_measurement():
    """R = 0 (a noise-free measurement) is allowed in dlqe when C P C' + R > 0: the filter then
    trusts the measurement completely, M C = I on the measured direction."""
    A = np.diag([0.5, 0.2])
    C = np.array([[0.0, 1.0]])
    k = dlqe(A, np.eye(2), C, np.eye(2), 0.0)
    np.testing.assert_allclose(C @ k.M, [[1.0]], rtol=1e-14)
    S = C @ k.P @ C.T
    P_next = A @ k.P @ A.T - A @ k.P @ C.T @ np.linalg.solve(S, C @ k.P @ A.T) + np.eye(2)
    np.testing.assert_allclose(P_next, k.P, rtol=1e-14, atol=1e-15)


def test_agrees_with_python_control_where_it_is_right():
    """control.dlqe returns only the prediction gain L = A M (not MATLAB's M); control.lqe matches lqe."""
    import control

    rng = np.random.default_rng(2)
    A = 0.5 * rng.standard_normal((4, 4))
    G = rng.standard_normal((4, 2))
    C = rng.standard_normal((1, 4))
    Q, R = np.eye(2), 0.3 * np.eye(1)
    L_c, P_c, _ = control.dlqe(A, G, C, Q, R)
    k = dlqe(A, G, C, Q, R)
    np.testing.assert_allclose(k.L, L_c, rtol=1e-10)
    np.testing.assert_allclose(k.P, P_c, rtol=1e-10)
    assert np.max(np.abs(k.M - L_c)) > 1e-2  # M differs from control's L: the thesis needs M
    L_c, P_c, _ = control.lqe(A - np.eye(4), G, C, Q, R)
    kc = lqe(A - np.eye(4), G, C, Q, R)
    np.testing.assert_allclose(kc.L, L_c, rtol=1e-10)
    np.testing.assert_allclose(kc.P, P_c, rtol=1e-10)
