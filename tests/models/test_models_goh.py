"""Reference tests: the Goh VCM plant of Example 2.1 (eqs. 2.51-2.57)."""

from __future__ import annotations

import numpy as np
import pytest

from dvsc.errors import InputError
from dvsc.models import GohParameters, goh_plant, goh_plant_discrete

# eq. (2.56), printed (most entries truncated, some rounded: ERRATA.md)
EQ_2_56 = [
    ["8.6e-1", "-3.6e3", "0", "0"],
    ["3.7e-5", "9.2e-1", "0", "0"],
    ["7.7e-10", "3.8e-5", "1", "0"],
    ["1.0e-14", "7.8e-10", "4e-5", "1"],
]
# eq. (2.57)
EQ_2_57 = [["3.774e-5"], ["7.731e-10"], ["1.042e-14"], ["1.047e-19"]]


def test_goh_continuous_is_tf2ss_form_eqs_2_52_to_2_55():
    sys = goh_plant()
    A, B, C, D = (np.asarray(m) for m in (sys.A, sys.B, sys.C, sys.D))
    np.testing.assert_array_equal(
        A,
        [[-1.5962e3, -9.7631e7, 0, 0], [1, 0, 0, 0], [0, 1, 0, 0], [0, 0, 1, 0]],
    )
    np.testing.assert_array_equal(B.ravel(), [1, 0, 0, 0])
    np.testing.assert_array_equal(C.ravel(), [0, 0, 4.3817e10, 4.3247e15])
    np.testing.assert_array_equal(D, [[0]])
    assert sys.isctime()


def test_goh_discrete_matches_eq_2_56_2_57(printed):
    sys = goh_plant_discrete()
    assert sys.dt == pytest.approx(40e-6)
    dev_a = printed(sys.A, EQ_2_56, "A (eq. 2.56)")
    dev_b = printed(sys.B, EQ_2_57, "B (eq. 2.57)")
    # the printed digits are coarse (2 significant digits in A)
    assert dev_a < 0.05 and dev_b < 1e-3
    # exact structural entries
    A = np.asarray(sys.A)
    assert A[2, 2] == 1.0 and A[3, 3] == 1.0
    assert A[3, 2] == pytest.approx(40e-6, rel=1e-12)


def test_goh_transfer_function_eq_2_51():
    sys = goh_plant()
    s = 2j * np.pi * 1000.0
    want = (4.3817e10 * s + 4.3247e15) / (s**2 * (s**2 + 1.5962e3 * s + 9.7631e7))
    got = sys(s)
    assert np.asarray(got).ravel()[0] == pytest.approx(want, rel=1e-12)


def test_goh_parameters_vary_and_validate():
    p = GohParameters().replace(ts=20e-6)
    assert goh_plant_discrete(p).dt == pytest.approx(20e-6)
    with pytest.raises(InputError, match="leading coefficient"):
        GohParameters(den=(0.0, 1.0, 2.0))
    with pytest.raises(InputError, match="proper"):
        GohParameters(num=(1.0, 2.0, 3.0), den=(1.0, 2.0))
    with pytest.raises(InputError, match="ts must be > 0"):
        GohParameters(ts=-1e-6)
    with pytest.raises(InputError, match="finite"):
        GohParameters(num=(np.nan, 1.0))
    with pytest.raises(InputError, match="GohParameters"):
        goh_plant("not parameters")
