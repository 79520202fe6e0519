"""DVSC law (eq. 2.33), its linear equivalent (eq. 4.2) and the continuous laws of Section 2.1."""

import numpy as np
import pytest

from dvsc.design import (
    dvsc_law,
    equivalent_feedback,
    obvsc_law,
    sat,
    sgn,
    sliding_function,
    sliding_matrix,
    vsc_law_sat,
    vsc_law_sgn,
)
from dvsc.errors import DimensionError, InputError

RNG = np.random.default_rng(7)
N = 4
A = RNG.standard_normal((N, N)) / 2
B = RNG.standard_normal((N, 1))
G = RNG.standard_normal(N)
G = G * np.sign(G @ B[:, 0])
PHI = 0.1
K = PHI * (1 - (-0.6))  # alpha = 1 - K/phi = -0.6


def test_design_sat_third_case_is_below_minus_phi():
    # eqs. 2.11/2.34 print "-1, S < phi"; ERRATA: it is S < -phi
    phi = 0.5
    s = np.array([-2.0, -0.5, -0.25, 0.0, 0.25, 0.5, 2.0])
    assert np.array_equal(sat(s / phi), [-1.0, -1.0, -0.5, 0.0, 0.5, 1.0, 1.0])
    assert sat(0.3 / phi) == pytest.approx(0.6)  # 0 < S < phi is linear, not -1
    assert sgn(0.0) == 0.0 and sgn(-3.0) == -1.0 and sgn(2.0) == 1.0
    assert isinstance(sat(0.1), float)


def test_design_dvsc_law_inside_layer_is_linear_feedback_eq_4_2():
    # inside |S| <= phi with x_d = 0 the law equals -F x_hat, F = G (A - (1 - K/phi) I)/(GB)
    F = equivalent_feedback(A, B, G, 1 - K / PHI)
    X = RNG.standard_normal((200, N))
    X *= (0.9 * PHI / np.abs(X @ G))[:, None] * RNG.uniform(0, 1, (200, 1))
    zero = np.zeros_like(X)
    u = dvsc_law(X, zero, zero, A=A, B=B, G=G, K=K, phi=PHI)
    lin = -(X @ F[0])
    scale = np.abs(X) @ np.abs(F[0]) + np.abs(X @ G) * K / PHI / abs(G @ B[:, 0])
    assert np.max(np.abs(u - lin) / scale) < 1e-14
    # one state, not a batch
    assert dvsc_law(X[0], zero[0], zero[0], A=A, B=B, G=G, K=K, phi=PHI) == pytest.approx(lin[0], rel=1e-12)


def test_design_dvsc_law_sliding_recursion_eq_2_33():
    # nominal plant x+ = A x + B u_c gives S(k+1) = S(k) - K sat(S(k)/phi): inside the layer
    # S(k+1) = (1 - K/phi) S(k) = alpha S(k) (eq. 2.42), outside |S| drops by exactly K
    x = RNG.standard_normal((50, N)) * 3
    xd = RNG.standard_normal((50, N))
    xdn = RNG.standard_normal((50, N))
    for switching in ("sat", "sgn"):
        u = dvsc_law(x, xd, xdn, A=A, B=B, G=G, K=K, phi=PHI, switching=switching)
        S0 = (xd - x) @ G
        x1 = x @ A.T + u[:, None] * B[:, 0]
        S1 = (xdn - x1) @ G
        sw = np.clip(S0 / PHI, -1, 1) if switching == "sat" else np.sign(S0)
        assert np.allclose(S1, S0 - K * sw, rtol=1e-12, atol=1e-12 * np.max(np.abs(S0)))
    s = 0.5 * PHI
    x = -s * G / (G @ G)  # S = G (0 - x) = s
    u = dvsc_law(x, np.zeros(N), np.zeros(N), A=A, B=B, G=G, K=K, phi=PHI)
    x1 = A @ x + B[:, 0] * u
    assert -(G @ x1) == pytest.approx((1 - K / PHI) * s, rel=1e-12)


def test_design_sliding_matrix_eq_2_37_has_alpha():
    alpha = 1 - K / PHI
    Aeq = sliding_matrix(A, B, G, alpha)
    # G A_eq = alpha G: alpha is an eigenvalue with left eigenvector G
    assert np.allclose(G @ Aeq, alpha * G, atol=1e-13)
    F = equivalent_feedback(A, B, G, alpha)
    assert np.allclose(Aeq, A - B @ F, atol=1e-14)


def test_design_continuous_laws_section_2_1():
    # double integrator (eq. 2.12), S = m y + y' (eq. 2.2), u = -sgn(S) (eq. 2.3)
    Adi = np.array([[0.0, 1.0], [0.0, 0.0]])
    Bdi = np.array([[0.0], [1.0]])
    m = 1.5
    Gdi = np.array([m, 1.0])
    X = RNG.standard_normal((100, 2))
    assert np.array_equal(vsc_law_sgn(X, Gdi), -np.sign(m * X[:, 0] + X[:, 1]))
    # eq. 2.19 gives S S' = -K S sat(S/phi) (eq. 2.20) for x' = A x + B u, x_d' = A x_d + B u_d
    Kc, phic = 0.7, 0.2
    Xd = RNG.standard_normal((100, 2))
    ud = RNG.standard_normal(100)
    u = vsc_law_sat(X, A=Adi, B=Bdi, G=Gdi, K=Kc, phi=phic, x_d=Xd, u_d=ud)
    S = (X - Xd) @ Gdi
    Sdot = (X @ Adi.T + u[:, None] * Bdi[:, 0] - Xd @ Adi.T - ud[:, None] * Bdi[:, 0]) @ Gdi
    assert np.allclose(S * Sdot, -Kc * S * np.clip(S / phic, -1, 1), rtol=1e-12, atol=1e-12)
    # eq. 2.23 is eq. 2.19 evaluated at the estimate
    Xh = X + 0.01 * RNG.standard_normal(X.shape)
    assert np.array_equal(
        obvsc_law(Xh, A=Adi, B=Bdi, G=Gdi, K=Kc, phi=phic, x_d=Xd, u_d=ud),
        vsc_law_sat(Xh, A=Adi, B=Bdi, G=Gdi, K=Kc, phi=phic, x_d=Xd, u_d=ud),
    )
    usgn = vsc_law_sat(X, A=Adi, B=Bdi, G=Gdi, K=Kc, phi=phic, switching="sgn")
    assert np.allclose(usgn, -(X @ (Gdi @ Adi) + Kc * np.sign(X @ Gdi)))
    assert sliding_function(X, Gdi, x_d=Xd, form="continuous") == pytest.approx(S)
    assert sliding_function(X, Gdi, x_d=Xd) == pytest.approx(-S)


def test_design_control_law_errors():
    z = np.zeros(N)
    with pytest.raises(InputError, match="switching"):
        dvsc_law(z, z, z, A=A, B=B, G=G, K=K, phi=PHI, switching="tanh")
    with pytest.raises(InputError, match="G B must be nonzero"):
        Gp = np.linalg.svd(B.T)[2][1]  # orthogonal to B
        dvsc_law(z, z, z, A=A, B=B, G=Gp, K=K, phi=PHI)
    with pytest.raises(DimensionError, match="x_hat"):
        dvsc_law(np.zeros(N + 1), z, z, A=A, B=B, G=G, K=K, phi=PHI)
    with pytest.raises(DimensionError, match="G must have"):
        dvsc_law(z, z, z, A=A, B=B, G=G[:-1], K=K, phi=PHI)
    with pytest.raises(InputError, match="phi must be > 0"):
        dvsc_law(z, z, z, A=A, B=B, G=G, K=K, phi=0.0)
    with pytest.raises(DimensionError, match="single column"):
        dvsc_law(z, z, z, A=A, B=np.hstack([B, B]), G=G, K=K, phi=PHI)
    with pytest.raises(InputError, match="form"):
        sliding_function(z, G, form="other")


def test_design_equivalent_feedback_several_inputs_issue_17():
    # issue 17 form: G (m x n), F = (G B)^-1 (G A - Lambda G); then G A_eq = Lambda G, i.e. each
    # sliding row is a left eigenvector of A - B F with its own alpha; m = 1 is eq. 4.2
    rng = np.random.default_rng(17)
    n, m = 5, 2
    A_ = rng.standard_normal((n, n))
    B_ = rng.standard_normal((n, m))
    G_ = rng.standard_normal((m, n))
    alphas = np.array([-0.5, -0.8])
    F = equivalent_feedback(A_, B_, G_, alphas)
    assert F.shape == (m, n)
    Aeq = sliding_matrix(A_, B_, G_, alphas)
    assert np.allclose(G_ @ Aeq, alphas[:, None] * G_, atol=1e-12 * np.abs(G_ @ A_).max())
    assert np.allclose(equivalent_feedback(A, B, G.reshape(1, -1), -0.6), equivalent_feedback(A, B, G, -0.6))
    with pytest.raises(DimensionError):
        equivalent_feedback(A_, B_, G_[:1], alphas)
    with pytest.raises(InputError, match="G B must be nonzero"):
        equivalent_feedback(A_, B_, np.vstack([G_[0], G_[0]]), alphas)
