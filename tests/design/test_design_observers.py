"""Prediction observers for the augmented models (Section 2.3, listing A.1, listing C.2)."""

import numpy as np
import pytest

from dvsc.design import prediction_observer_gain, scale_by_max, unscale_gain
from dvsc.errors import InputError


def test_design_bias_observer_listing_a1():
    # listing A.1 bias estimator: augmented Goh plant (eq. 2.26), scaled by max = [2e-3 5e-8 2e-12 4e-16 2e-2]'
    # (scale.m equivalent: x = diag(max) x_s), printed scaled-coordinate gain Hs
    from dvsc.models import augment_bias, goh_plant_discrete

    s = goh_plant_discrete()
    A, B, C = (np.asarray(m) for m in (s.A, s.B, s.C))
    Aa, Ba, Ca = augment_bias(A, B, C)
    xmax = [2e-3, 5e-8, 2e-12, 4e-16, 2e-2]
    Hs = np.array([3.075526465608720, 10.34766225843390, 11.97031939632046, 1.893023985993461, 3167.896383124237])
    sm = scale_by_max(Aa, Ba, Ca, xmax)
    assert np.allclose(sm.M @ sm.Minv, np.eye(5))
    assert np.allclose(sm.As, sm.Minv @ Aa @ sm.M, rtol=1e-14, atol=0)
    p_scaled = np.linalg.eigvals(sm.As - Hs[:, None] @ sm.Cs)
    assert np.max(np.abs(p_scaled)) < 1  # the printed gain gives a stable observer
    H = unscale_gain(Hs, xmax)
    # same poles in the original coordinates: A - H C = M (A_s - H_s C_s) M^-1
    p_orig = np.linalg.eigvals(Aa - H @ Ca)
    assert np.allclose(np.sort_complex(p_orig), np.sort_complex(p_scaled), atol=1e-9)
    # placing those poles in the xmax coordinates gives back the printed gain
    og = prediction_observer_gain(Aa, Ca, method="place", poles=p_scaled, xmax=xmax)
    assert np.allclose(og.Hs[:, 0], Hs, rtol=1e-9)
    assert np.allclose(og.H, H, rtol=1e-9)
    # and the default exact power-of-two scaling gives the same gain in original coordinates
    og2 = prediction_observer_gain(Aa, Ca, method="place", poles=p_scaled)
    assert np.allclose(og2.H, H, rtol=1e-8)


def test_design_dlqe_observer_chapter_5():
    # listing C.2: [T,P,Z,E] = dlqe(A, diag([.5e-1 0 0 0]), C, diag([1 0 0 0]), 1); H = A T
    from dvsc.lti import dlqe
    from dvsc.models import disk_drive_plant_discrete

    s = disk_drive_plant_discrete()
    A, C = np.asarray(s.A), np.asarray(s.C)
    G = np.diag([0.05, 0, 0, 0])
    og = prediction_observer_gain(A, C, method="dlqe", G=G, Qn=np.diag([1.0, 0, 0, 0]), Rn=1.0)
    ref = dlqe(A, G, C, np.diag([1.0, 0, 0, 0]), 1.0)
    # exact: A's first column is e1 and C = e1', so M = [m 0 0 0]' and H = A M = [m 0 0 0]' (ERRATA);
    # the other entries are rounding, compared in the exact power-of-two scaled coordinates
    from dvsc.lti import state_scaling

    T = state_scaling(A, None, C)
    Hs, Hr = og.H[:, 0] / T, (A @ ref.M)[:, 0] / T
    assert og.H[0, 0] == pytest.approx(Hr[0] * T[0], rel=1e-10)
    assert np.max(np.abs(Hs[1:])) <= 1e-10 * abs(Hs[0]) and np.max(np.abs(Hr[1:])) <= 1e-10 * abs(Hr[0])
    assert np.max(np.abs(og.poles)) < 1


def test_design_observer_errors():
    A, C = np.diag([0.5, 0.2]), np.array([[1.0, 1.0]])
    with pytest.raises(InputError, match="needs poles"):
        prediction_observer_gain(A, C, method="place")
    with pytest.raises(InputError, match="needs Qn and Rn"):
        prediction_observer_gain(A, C, method="dlqe")
    with pytest.raises(InputError, match="method"):
        prediction_observer_gain(A, C, method="kalman", poles=[0.1, 0.2])
    with pytest.raises(InputError, match="xmax must be positive"):
        scale_by_max(A, np.ones((2, 1)), C, [1.0, -1.0])
