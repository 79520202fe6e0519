"""Augmentations: integrators (eqs. 3.8-3.9), bias (2.26-2.27), disturbance state (2.31-2.32)."""

from __future__ import annotations

import numpy as np
import pytest

from dvsc.errors import DimensionError, InputError
from dvsc.models import (
    WindageParameters,
    augment_bias,
    augment_disturbance_state,
    augment_integrators,
    goh_plant_discrete,
    rpv_plant,
    windage_model_discrete,
)


def _tf(A, B, C, z):
    return C @ np.linalg.solve(z * np.eye(A.shape[0]) - A, B)


def test_integrators_eqs_3_8_3_9_listing_b1():
    sys = rpv_plant()
    A, B, C = (np.asarray(m) for m in (sys.A, sys.B, sys.C))
    Aa, Ba, Ca = augment_integrators(A, B, C)
    assert Aa.shape == (8, 8) and Ba.shape == (8, 2) and Ca.shape == (2, 8)
    np.testing.assert_array_equal(Aa, np.vstack([np.zeros((2, 8)), np.hstack([B, A])]))
    np.testing.assert_array_equal(Ba, np.vstack([np.eye(2), np.zeros((6, 2))]))
    np.testing.assert_array_equal(Ca, np.hstack([np.zeros((2, 2)), C]))
    # transfer function: G(s) / s
    s = 0.7j
    np.testing.assert_allclose(_tf(Aa, Ba, Ca, s), _tf(A, B, C, s) / s, rtol=1e-10)


def test_bias_eqs_2_26_2_27():
    sys = goh_plant_discrete()
    A, B, C = (np.asarray(m) for m in (sys.A, sys.B, sys.C))
    Aa, Ba, Ca = augment_bias(A, B, C)
    np.testing.assert_array_equal(Aa[:4, :4], A)
    np.testing.assert_array_equal(Aa[:4, 4:], B)
    np.testing.assert_array_equal(Aa[4:], [[0, 0, 0, 0, 1]])
    np.testing.assert_array_equal(Ba.ravel(), np.r_[B.ravel(), 0])
    np.testing.assert_array_equal(Ca.ravel(), np.r_[C.ravel(), 0])
    # a constant bias state acts as an input: simulate
    xi = np.r_[np.zeros(4), 0.04]
    x = np.zeros(4)
    for _ in range(20):
        xi = Aa @ xi + Ba.ravel() * 0.01
        x = A @ x + B.ravel() * (0.01 + 0.04)
    np.testing.assert_allclose(xi[:4], x, rtol=1e-12)
    Ac, _, _ = augment_bias(A, B, C, discrete=False)
    assert Ac[4, 4] == 0.0


def test_disturbance_state_eqs_2_31_2_32_column_order():
    sys = goh_plant_discrete()
    A, B, C = (np.asarray(m) for m in (sys.A, sys.B, sys.C))
    w = windage_model_discrete(WindageParameters.mismatched())
    Ads, Bds, Cds, Dds = (np.asarray(m) for m in (w.A, w.B, w.C, w.D))
    Aa, Ba, Ca = augment_disturbance_state(A, B, C, Ads, Bds, Cds, Dds)
    assert Aa.shape == (8, 8) and Ba.shape == (8, 2) and Ca.shape == (1, 8)
    np.testing.assert_array_equal(Aa[:4, 4:], B @ Cds)
    np.testing.assert_array_equal(Aa[4:, 4:], Ads)
    np.testing.assert_array_equal(Aa[4:, :4], 0)
    np.testing.assert_array_equal(Ba[:, 0], np.r_[B.ravel(), np.zeros(4)])  # u column first
    np.testing.assert_array_equal(Ba[:, 1], np.r_[B.ravel() * Dds[0, 0], Bds.ravel()])  # w_ds
    # augmented model == plant driven by u + d, d from the shaping filter
    rng = np.random.default_rng(0)
    xa = np.zeros(8)
    x = np.zeros(4)
    xd = np.zeros(4)
    for _ in range(50):
        u, wk = rng.standard_normal(2)
        d = Cds @ xd + Dds.ravel() * wk
        x = A @ x + B.ravel() * (u + d[0])
        xd = Ads @ xd + Bds.ravel() * wk
        xa = Aa @ xa + Ba @ np.array([u, wk])
    np.testing.assert_allclose(xa, np.r_[x, xd], rtol=1e-9, atol=1e-300)
    # Dds defaults to zero
    Aa2, Ba2, _ = augment_disturbance_state(A, B, C, Ads, Bds, Cds)
    np.testing.assert_array_equal(Ba2, Ba)


def test_augment_errors():
    A = np.eye(3)
    B = np.ones((3, 1))
    C = np.ones((1, 3))
    with pytest.raises(DimensionError, match="B"):
        augment_bias(A, np.ones((2, 1)), C)
    with pytest.raises(DimensionError, match="C"):
        augment_integrators(A, B, np.ones((1, 2)))
    with pytest.raises(DimensionError, match="Cds"):
        augment_disturbance_state(A, B, C, np.eye(2), np.ones((2, 1)), np.ones((1, 3)))
    with pytest.raises(DimensionError, match="Bds"):
        augment_disturbance_state(A, B, C, np.eye(2), np.ones((3, 1)), np.ones((1, 2)))
    with pytest.raises(DimensionError, match="Dds"):
        augment_disturbance_state(A, B, C, np.eye(2), np.ones((2, 1)), np.ones((1, 2)), np.ones((2, 2)))
    with pytest.raises(InputError, match="finite"):
        augment_integrators(np.full((2, 2), np.inf), np.ones((2, 1)), np.ones((1, 2)))
