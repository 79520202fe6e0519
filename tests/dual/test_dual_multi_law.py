"""Multi-input DVSC law and constraints (issue 17, Deliver 1): m = 1 is the thesis law, inside the layer it is -F x."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from dvsc.design import dvsc_law, equivalent_feedback, sliding_matrix, solve_constraints
from dvsc.design.multi import (
    MultiDvscLaw,
    multi_dvsc_law,
    multi_equivalent_feedback,
    multi_sliding_function,
    multi_sliding_matrix,
    solve_multi_constraints,
)
from dvsc.errors import DimensionError, InfeasibleError, InputError

#: identities that hold to rounding: a few hundred ulps of the data's size
IDENTITY_RTOL = 1e-9

A1 = np.array([[1.0, 1e-4, 0.0], [0.0, 1.0, 2e-4], [0.0, -0.3, 0.9]])
B1 = np.array([[5e-9], [1e-4], [0.02]])
G1 = np.array([1e4, 3.0, 0.5])


def test_m1_law_equals_single_input_law_bit_for_bit():
    rng = np.random.default_rng(0)
    x = rng.standard_normal((7, 3)) * [1e-4, 1e-1, 1.0]
    xd = rng.standard_normal((7, 3)) * 1e-5
    xdn = rng.standard_normal((7, 3)) * 1e-5
    for sw in ("sat", "sgn"):
        ref = dvsc_law(x, xd, xdn, A=A1, B=B1, G=G1, K=0.3, phi=0.5, switching=sw)
        got = multi_dvsc_law(x, xd, xdn, A=A1, B=B1, G=G1.reshape(1, -1), K=0.3, phi=0.5, switching=sw)
        assert got.shape == (7, 1)
        assert np.array_equal(got[:, 0], ref)
    # the unit vector of a single channel is the saturation (eq. 2.33)
    got = multi_dvsc_law(x, xd, xdn, A=A1, B=B1, G=G1, K=0.3, phi=0.5, switching="unit")
    assert np.array_equal(got[:, 0], dvsc_law(x, xd, xdn, A=A1, B=B1, G=G1, K=0.3, phi=0.5))


def test_m1_feedback_and_sliding_matrix_equal_eq_4_2_and_2_37():
    assert np.array_equal(multi_equivalent_feedback(A1, B1, G1, -0.7), equivalent_feedback(A1, B1, G1, -0.7))
    assert np.array_equal(multi_sliding_matrix(A1, B1, [G1], [-0.7]), sliding_matrix(A1, B1, G1, -0.7))


def test_m1_constraints_equal_eqs_2_42_to_2_47():
    ref = solve_constraints(alpha=-0.92, dt=40e-6, phi=40e-6)  # Section 5.2
    got = solve_multi_constraints(alpha=[-0.92], dt=40e-6, phi=[40e-6])
    assert got.channels[0] == ref
    assert (got.K[0], got.gamma[0], got.epsilon[0]) == (ref.K, ref.gamma, ref.epsilon)


def test_constraints_per_channel_and_their_errors_name_the_channel():
    p = solve_multi_constraints(alpha=[-0.5, -0.8], dt=25e-6, phi=[1.0, 2.0])
    assert np.allclose(p.alpha, 1 - p.K / p.phi)  # eq. 2.42 per channel
    assert max(p.residuals().values()) < 1e-15
    with pytest.raises(InfeasibleError, match="channel 1"):
        solve_multi_constraints(alpha=[-0.5, 0.3], dt=25e-6, phi=1.0)  # epsilon < 0 (eq. 2.46)
    with pytest.raises(InputError, match="one length"):
        solve_multi_constraints(alpha=[-0.5, -0.3], dt=25e-6, phi=[1.0, 2.0, 3.0])


def _system(draw, n, m):
    A = np.array(draw(st.lists(st.floats(-1.2, 1.2), min_size=n * n, max_size=n * n))).reshape(n, n)
    B = np.array(draw(st.lists(st.floats(-2.0, 2.0), min_size=n * m, max_size=n * m))).reshape(n, m)
    G = np.array(draw(st.lists(st.floats(-2.0, 2.0), min_size=n * m, max_size=n * m))).reshape(m, n)
    return A, B, G


@st.composite
def laws(draw):
    m = draw(st.integers(2, 3))
    n = draw(st.integers(m + 1, 6))
    A, B, G = _system(draw, n, m)
    K = np.array(draw(st.lists(st.floats(0.05, 1.9), min_size=m, max_size=m)))
    phi = np.array(draw(st.lists(st.floats(0.1, 3.0), min_size=m, max_size=m)))
    return A, B, G, K, phi


@settings(max_examples=50, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(laws(), st.integers(0, 2**31 - 1))
def test_inside_the_layer_the_law_is_the_linear_feedback(data, seed):
    A, B, G, K, phi = data
    try:
        law = MultiDvscLaw.make(A, B, G, K=K, phi=phi, switching="sat")
    except InputError:  # G B singular: a typed refusal
        assert np.linalg.cond(G @ B) > 1e10
        return
    rng = np.random.default_rng(seed)
    # states whose sliding vector lies inside the layer: S = -G x with |S_i| <= phi_i
    S = rng.uniform(-1.0, 1.0, size=(20, law.m)) * phi
    x = np.linalg.lstsq(-G, S.T, rcond=None)[0].T
    assert np.all(law.inside(multi_sliding_function(x, G)))
    u = law.u(x)
    assert np.allclose(u, -x @ law.F.T, rtol=IDENTITY_RTOL, atol=IDENTITY_RTOL * np.abs(u).max())
    for sw in ("unit",):
        lu = MultiDvscLaw.make(A, B, G, K=K, phi=phi, switching=sw)
        inside = lu.inside(multi_sliding_function(x, G))
        assert np.allclose(lu.u(x[inside]), -x[inside] @ lu.F.T, rtol=IDENTITY_RTOL,
                           atol=IDENTITY_RTOL * max(np.abs(u).max(), 1e-300))
    # the F identity G (A - B F) = Lambda G, and the per-channel reaching law S(k+1) = S(k) - K sw(S(k))
    assert np.allclose(G @ (A - B @ law.F), np.diag(law.alpha) @ G, atol=IDENTITY_RTOL * (1 + np.abs(G).max()) *
                       max(1.0, law.gb_condition))
    xo = rng.standard_normal((5, A.shape[0])) * 10.0
    S0 = multi_sliding_function(xo, G)
    S1 = multi_sliding_function(xo @ A.T + law.u(xo) @ B.T, G)
    scale = 1 + np.abs(S0).max() + np.abs(xo).max() * np.abs(G @ A).max()
    assert np.allclose(S1, S0 - K * np.clip(S0 / phi, -1, 1), atol=1e-8 * scale * max(1.0, law.gb_condition))


def test_unit_vector_outside_the_layer_points_along_the_scaled_sliding_vector():
    A, B, G = np.eye(2), np.eye(2), np.eye(2)
    law = MultiDvscLaw.make(A, B, G, K=[1.0, 2.0], phi=[1.0, 1.0], switching="unit")
    x = np.array([-3.0, -4.0])  # S = (3, 4): |Phi^-1 S| = 5, outside
    sw = law.u(x) - (G - G @ A) @ x  # G B = I: u = G (I - A) x + K sw
    assert np.allclose(sw, [1.0 * 0.6, 2.0 * 0.8])


def test_typed_errors_name_the_argument():
    with pytest.raises(InputError, match="G B must be invertible"):
        MultiDvscLaw.make(np.eye(2), np.eye(2), [[1.0, 1.0], [1.0, 1.0]], K=1.0, phi=1.0)
    with pytest.raises(DimensionError, match="G must have 2 rows"):
        multi_equivalent_feedback(np.eye(3), np.ones((3, 2)), np.ones((1, 3)), -0.5)
    with pytest.raises(InputError, match="phi must be > 0"):
        MultiDvscLaw.make(np.eye(2), np.eye(2), np.eye(2), K=1.0, phi=[1.0, -1.0])
    with pytest.raises(InputError, match="switching"):
        MultiDvscLaw.make(np.eye(2), np.eye(2), np.eye(2), K=1.0, phi=1.0, switching="tanh")
    with pytest.raises(DimensionError, match="x_hat"):
        MultiDvscLaw.make(np.eye(2), np.eye(2), np.eye(2), K=1.0, phi=1.0).u(np.ones(3))
