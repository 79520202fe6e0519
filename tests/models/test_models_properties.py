"""Property tests: the model constructors hold for any valid parameters."""

from __future__ import annotations

import numpy as np
from hypothesis import given, settings
from hypothesis import strategies as st

from dvsc.models import (
    DiskDriveParameters,
    WindageParameters,
    augment_disturbance_state,
    disk_drive_plant,
    disk_drive_transfer_function,
    windage_model,
)

pos = st.floats(min_value=0.2, max_value=5.0)


@settings(max_examples=30, deadline=None)
@given(J=pos, r=pos, Kt=pos, mu=st.floats(min_value=0.0, max_value=5.0), fc=pos, fd=pos)
def test_disk_drive_state_space_equals_eq_5_2(J, r, Kt, mu, fc, fd):
    p = DiskDriveParameters(J=5e-5 * J, r=2.0 * r, Kt=1000.0 * Kt, mu=1e-4 * mu, c=1.0243e-8 * fc, d=1.6349e-5 * fd)
    sys = disk_drive_plant(p)
    num, den = disk_drive_transfer_function(p)
    for w in (30.0, 3e3, 3e4):
        s = 1j * w
        got = np.asarray(sys(s)).ravel()[0]
        want = np.polyval(num, s) / np.polyval(den, s)
        # python-control evaluates C (sI - A)^-1 B by a linear solve on the unscaled A
        # (entries up to 1e9), which costs ~8 digits; this checks structure, not rounding
        assert abs(got - want) <= 1e-6 * abs(want)


@settings(max_examples=30, deadline=None)
@given(f1=st.floats(0.5, 1.5), f2=st.floats(0.5, 1.5), z=st.floats(0.5, 3.0), fz=st.floats(300, 2000))
def test_windage_zero_db_at_low_frequency_for_any_mismatch(f1, f2, z, fz):
    p = WindageParameters(f_z1=fz, percent_f1=f1, percent_f2=f2, percent_z=z)
    g = np.asarray(windage_model(p)(1j * 1e-2)).ravel()[0]
    assert abs(abs(g) - 1.0) < 1e-6


@settings(max_examples=30, deadline=None)
@given(n=st.integers(1, 5), q=st.integers(1, 4), r=st.integers(1, 2), seed=st.integers(0, 2**31 - 1))
def test_disturbance_state_augmentation_shapes_and_dc(n, q, r, seed):
    rng = np.random.default_rng(seed)
    A = 0.5 * rng.standard_normal((n, n)) / np.sqrt(n)
    B = rng.standard_normal((n, 1))
    C = rng.standard_normal((1, n))
    Ads = 0.5 * rng.standard_normal((q, q)) / np.sqrt(q)
    Bds = rng.standard_normal((q, r))
    Cds = rng.standard_normal((1, q))
    Aa, Ba, Ca = augment_disturbance_state(A, B, C, Ads, Bds, Cds)
    assert Aa.shape == (n + q, n + q) and Ba.shape == (n + q, 1 + r) and Ca.shape == (1, n + q)
    # noise-to-output transfer = plant(z) * disturbance model(z) (cascade), at z = 1.3
    z = 1.3
    Ta = Ca @ np.linalg.solve(z * np.eye(n + q) - Aa, Ba[:, 1:])
    Tp = C @ np.linalg.solve(z * np.eye(n) - A, B)
    Td = Cds @ np.linalg.solve(z * np.eye(q) - Ads, Bds)
    np.testing.assert_allclose(Ta, Tp @ Td, rtol=1e-8, atol=1e-12)
