"""Reference tests: the symbolic 4th-order disk drive of Chapter 5 (eqs. 5.1-5.10)."""

from __future__ import annotations

import numpy as np
import pytest

from dvsc.errors import InputError
from dvsc.models import (
    DiskDriveParameters,
    disk_drive_plant,
    disk_drive_plant_discrete,
    disk_drive_transfer_function,
    goh_plant,
)

# eq. (5.3) with the ERRATA correction A_c(4,3) = -1/c = -9.76e7 (printed -9.76e8)
EQ_5_3 = [
    ["0", "1", "0", "0"],
    ["0", "0", "1", "0"],
    ["0", "0", "0", "1"],
    ["0", "-1.95e8", "-9.76e7", "-1.59e3"],
]
EQ_5_4 = [["0"], ["0"], ["0"], ["3.91e15"]]
# eq. (5.7) with the ERRATA correction A(2,4) = 7.73e-10 (printed 7.73e-9)
EQ_5_7 = [
    ["1", "4.00e-5", "7.90e-10", "1.04e-14"],
    ["0", "1.0e0", "3.90e-5", "7.73e-10"],
    ["0", "-1.51e-1", "9.24e-1", "3.77e-5"],
    ["0", "-7.37e3", "-3.69e3", "8.64e-1"],
]
# eq. (5.8) as printed; ERRATA: printed exactly 10x too small everywhere
EQ_5_8_PRINTED = [4.09e-5, 4.07e0, 3.02e5, 1.47e10]
EQ_5_8_TIMES_10 = [["4.09e-4"], ["4.07e1"], ["3.02e6"], ["1.47e11"]]


def test_table_5_1_defaults_with_errata():
    p = DiskDriveParameters()
    assert p.c == pytest.approx(1.0243e-8, rel=1e-4)  # Table 5.1
    assert p.d == pytest.approx(1.6349e-5, rel=1e-4)  # Table 5.1
    assert p.ts == 40e-6  # ERRATA: not Table 5.1's 50e-6
    assert (p.J, p.r, p.mu, p.Kt, p.tpi) == (5e-5, 2.0, 1e-4, 1000.0, 17500.0)


def test_continuous_matches_eq_5_3_5_4(printed):
    sys = disk_drive_plant()
    printed(sys.A, EQ_5_3, "A_c (eq. 5.3)")
    printed(sys.B, EQ_5_4, "B_c (eq. 5.4)")
    np.testing.assert_array_equal(np.asarray(sys.C), [[1, 0, 0, 0]])  # eq. 5.5
    np.testing.assert_array_equal(np.asarray(sys.D), [[0]])  # eq. 5.6
    # listing C.1 form exactly
    p = DiskDriveParameters()
    assert sys.A[3, 2] == -1.0 / p.c
    assert sys.B[3, 0] == p.Kt * p.r / (p.J * p.c)


def test_discrete_matches_eq_5_7(printed):
    sys = disk_drive_plant_discrete()
    assert sys.dt == pytest.approx(40e-6)
    dev = printed(sys.A, EQ_5_7, "A (eq. 5.7)")
    assert dev < 0.03


def test_discrete_B_is_10x_printed_eq_5_8(printed):
    """eq. (5.8) is printed 10x too small (ERRATA.md): test against 10x the print."""
    B = np.asarray(disk_drive_plant_discrete().B)
    printed(B, EQ_5_8_TIMES_10, "B (10 x eq. 5.8)")
    np.testing.assert_allclose(B.ravel() / np.array(EQ_5_8_PRINTED), 10.0, rtol=6e-3)


def test_transfer_function_eq_5_2():
    p = DiskDriveParameters()
    sys = disk_drive_plant(p)
    num, den = disk_drive_transfer_function(p)
    for w in (10.0, 1e3, 1e4, 1e5):
        s = 1j * w
        want = p.Kt * p.r / (s * (p.J * p.c * s**3 + p.J * p.d * s**2 + p.J * s + p.mu))
        assert np.asarray(sys(s)).ravel()[0] == pytest.approx(want, rel=1e-10)
        assert np.polyval(num, s) / np.polyval(den, s) == pytest.approx(want, rel=1e-12)


def test_resonance_numerator_extension():
    p = DiskDriveParameters(a=1e-9, b=2e-5)
    sys = disk_drive_plant(p)
    num, den = disk_drive_transfer_function(p)
    s = 1j * 3e3
    assert np.asarray(sys(s)).ravel()[0] == pytest.approx(
        np.polyval(num, s) / np.polyval(den, s), rel=1e-10
    )


def test_figure_5_2_symbolic_model_matches_goh_magnitude():
    """Figure 5.2: the symbolic drive matches the Goh model in frequency.

    Magnitudes compared as the thesis plots them (same numerical output
    units) over 1e2 ... 3e4 rad/s, below the Goh zero at 9.9e4 rad/s: within
    1.5 dB. The difference is mostly the gain ratio: Goh's 4.3247e15 against
    ``Kt r/(J c) = 3.905e15`` (0.9 dB).
    """
    p = DiskDriveParameters()
    w = np.logspace(2, np.log10(3e4), 200)
    s = 1j * w
    goh = goh_plant()
    sym = disk_drive_plant(p)
    g_goh = np.array([np.asarray(goh(x)).ravel()[0] for x in s])
    g_sym = np.array([np.asarray(sym(x)).ravel()[0] for x in s])
    diff_db = 20 * np.log10(np.abs(g_sym) / np.abs(g_goh))
    assert np.max(np.abs(diff_db)) < 1.5
    # the resonance peak is at the same frequency (sqrt(1/c) = 9881 rad/s)
    assert w[np.argmax(np.abs(g_goh) * w**2)] == pytest.approx(
        w[np.argmax(np.abs(g_sym) * w**2)], rel=0.03
    )


@pytest.mark.parametrize(
    "field,value,match",
    [
        ("J", -5e-5, "J must be > 0"),
        ("J", 0.0, "J must be > 0"),
        ("r", -2.0, "r must be > 0"),
        ("Kt", 0.0, "Kt must be > 0"),
        ("c", -1e-8, "c must be > 0"),
        ("mu", -1e-4, "mu must be >= 0"),
        ("d", -1.0, "d must be >= 0"),
        ("ts", 0.0, "ts must be > 0"),
        ("tpi", -1.0, "tpi must be > 0"),
        ("J", float("nan"), "finite"),
        ("J", "heavy", "real number"),
    ],
)
def test_bad_parameters_raise(field, value, match):
    with pytest.raises(InputError, match=match):
        DiskDriveParameters(**{field: value})
    with pytest.raises(ValueError):  # InputError is a ValueError
        DiskDriveParameters().replace(**{field: value})
