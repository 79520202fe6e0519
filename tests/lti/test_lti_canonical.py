"""MATLAB controller-canonical tf2ss (eqs. 2.52-2.55)."""

from __future__ import annotations

import numpy as np
import pytest
from lti_models import goh

from dvsc.errors import InputError
from dvsc.lti import tf2ss


def test_goh_plant_eqs_2_52_to_2_55():
    A, B, C, D = goh()
    # eq. 2.52 (printed to 4 digits), exact values from eq. 2.51
    np.testing.assert_array_equal(
        A,
        [[-1.5962e3, -9.7631e7, 0, 0], [1, 0, 0, 0], [0, 1, 0, 0], [0, 0, 1, 0]],
    )
    assert not np.any(np.signbit(A[0, 2:]))  # no -0.0 entries
    np.testing.assert_array_equal(B, [[1], [0], [0], [0]])  # eq. 2.53
    np.testing.assert_array_equal(C, [[0, 0, 4.3817e10, 4.3247e15]])  # eq. 2.54
    np.testing.assert_array_equal(D, [[0]])  # eq. 2.55


def _tf_value(num, den, s):
    return np.polyval(num, s) / np.polyval(den, s)


@pytest.mark.parametrize(
    "num,den",
    [
        ([2.0, 3.0], [4.0, 2.0, 8.0]),  # non-monic den -> normalised
        ([1.0, 2.0, 3.0], [2.0, 1.0, 5.0]),  # proper: D != 0
        ([0.0, 0.0, 5.0], [1.0, 3.0, 2.0]),  # leading zeros in num
        ([7.0], [3.0]),  # static gain
    ],
)
def test_tf2ss_realises_the_transfer_function(num, den):
    A, B, C, D = tf2ss(num, den)
    n = A.shape[0]
    for s in (0.3 + 1j, -2.0 + 0.5j, 10j):
        G = (C @ np.linalg.solve(s * np.eye(n) - A, B) + D)[0, 0] if n else D[0, 0]
        assert G == pytest.approx(_tf_value(num, den, s), rel=1e-13)
    if n:
        dn = np.asarray(den) / den[0]
        np.testing.assert_array_equal(A[0], -dn[1:])
        np.testing.assert_array_equal(A[1:, :-1], np.eye(n - 1))


def test_tf2ss_proper_feedthrough():
    A, B, C, D = tf2ss([1.0, 2.0, 3.0], [2.0, 1.0, 5.0])
    assert D[0, 0] == 0.5
    # num/2 = [0.5, 1, 1.5], den/2 = [1, 0.5, 2.5]: C = num(2:end) - D den(2:end)
    np.testing.assert_array_equal(C, [[1.0 - 0.5 * 0.5, 1.5 - 0.5 * 2.5]])


def test_tf2ss_errors():
    with pytest.raises(InputError, match="num has degree 2 but den has degree 1"):
        tf2ss([1.0, 2.0, 3.0], [1.0, 1.0])
    with pytest.raises(InputError, match="den must have a non-zero coefficient"):
        tf2ss([1.0], [0.0, 0.0])
    with pytest.raises(InputError, match="den must be finite"):
        tf2ss([1.0], [1.0, np.inf])
