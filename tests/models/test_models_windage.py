"""Reference tests: the windage disturbance model (eqs. 2.58-2.62, Table 2.1, listing A.2)."""

from __future__ import annotations

import numpy as np
import pytest

from dvsc.errors import InputError
from dvsc.models import (
    WindageParameters,
    windage_model,
    windage_model_discrete,
    windage_transfer_function,
)

# eq. (2.60) with the ERRATA corrections A_ds(4,1) = 1.06e-14 (printed 1.1e-15)
# and A_ds(1,2) = -3.55e3 (printed -3.3e3)
EQ_2_60 = [
    ["9.2e-1", "-3.55e3", "-8.2e5", "-2.9e10"],
    ["3.9e-5", "9.3e-1", "-1.3e1", "-5.8e5"],
    ["7.9e-10", "3.9e-5", "9.9e-1", "-7.9e0"],
    ["1.06e-14", "7.9e-10", "4.0e-5", "9.9e-1"],
]
EQ_2_61 = [["3.9e-5"], ["7.9e-10"], ["1.1e-14"], ["1.1e-19"]]
# eq. (2.62). C_ds(1,4) is printed 7.5e14; the computed 7.446e14 neither rounds
# nor truncates to that (it is 7.45e14 rounded a second time, 0.7 % off): we
# test it to 3 digits, "7.45e14", and report it as a new erratum.
EQ_2_62 = [["0", "5.2e7", "9.5e10", "7.45e14"]]


def test_table_2_1_defaults_and_listing_a2_mismatch():
    p = WindageParameters()
    assert (p.f_p1, p.f_p2, p.zeta_p1, p.zeta_p2, p.f_z1, p.zeta_z1) == (
        600.0, 1200.0, 0.008, 0.006, 750.0, 0.2,
    )
    assert (p.percent_f1, p.percent_f2, p.percent_z) == (1.0, 1.0, 1.0)
    m = WindageParameters.mismatched()
    assert (m.percent_f1, m.percent_f2, m.percent_z) == (0.8, 1.2, 1.2)
    assert m.wp1 == pytest.approx(600 * 2 * np.pi * 0.8)
    assert m.wz1 == pytest.approx(750 * 2 * np.pi * 0.8)
    assert m.wp2 == pytest.approx(1200 * 2 * np.pi * 1.2)
    assert m.zz1 == pytest.approx(0.24) and m.zp1 == pytest.approx(0.0096)


def test_mismatched_discrete_matches_eqs_2_60_to_2_62(printed):
    sys = windage_model_discrete(WindageParameters.mismatched())
    assert sys.dt == pytest.approx(40e-6)
    printed(sys.A, EQ_2_60, "A_ds (eq. 2.60)")
    printed(sys.B, EQ_2_61, "B_ds (eq. 2.61)")
    printed(sys.C, EQ_2_62, "C_ds (eq. 2.62)")
    assert abs(sys.C[0, 3] - 7.5e14) / 7.5e14 < 0.01  # the print, to within 1 %
    np.testing.assert_array_equal(np.asarray(sys.D), [[0]])  # D_ds = 0


def test_printed_errata_entries_really_differ():
    """The two ERRATA entries of eq. (2.60) disagree with the print as printed."""
    A = np.asarray(windage_model_discrete(WindageParameters.mismatched()).A)
    assert A[3, 0] == pytest.approx(1.06e-14, rel=5e-3)  # printed 1.1e-15
    assert A[0, 1] == pytest.approx(-3.55e3, rel=1e-3)  # printed -3.3e3


def test_nominal_is_not_what_eq_2_60_prints():
    """Eqs. 2.60-2.62 are the mismatched model, not the nominal one (ERRATA.md)."""
    A = np.asarray(windage_model_discrete().A)
    assert abs(A[0, 1] - (-3.55e3)) / 3.55e3 > 0.1


@pytest.mark.parametrize("p", [WindageParameters(), WindageParameters.mismatched()])
def test_zero_db_at_low_frequency_eq_2_59(p):
    """Ka = wp1^2 wp2^2 / wz1^2 (listing A.2) gives 0 dB at low frequency."""
    sys = windage_model(p)
    g = np.asarray(sys(1j * 1e-3)).ravel()[0]
    assert 20 * np.log10(abs(g)) == pytest.approx(0.0, abs=1e-9)
    # and the discrete model has unit DC gain too
    sd = windage_model_discrete(p)
    gd = np.asarray(sd(1.0)).ravel()[0]
    assert abs(gd) == pytest.approx(1.0, rel=1e-8)


def test_peaks_at_table_2_1_frequencies():
    num, den = windage_transfer_function(WindageParameters())
    f = np.linspace(400, 1400, 20001)
    s = 2j * np.pi * f
    mag = np.abs(np.polyval(num, s) / np.polyval(den, s))
    lo = f < 900
    assert f[lo][np.argmax(mag[lo])] == pytest.approx(600, abs=1)
    assert f[~lo][np.argmax(mag[~lo])] == pytest.approx(1200, abs=1)


def test_transfer_function_eq_2_58():
    p = WindageParameters()
    num, den = windage_transfer_function(p)
    sys = windage_model(p)
    s = 2j * np.pi * 700
    wz, wp1, wp2 = 2 * np.pi * 750, 2 * np.pi * 600, 2 * np.pi * 1200
    want = (wp1**2 * wp2**2 / wz**2) * (s**2 + 2 * 0.2 * wz * s + wz**2) / (
        (s**2 + 2 * 0.008 * wp1 * s + wp1**2) * (s**2 + 2 * 0.006 * wp2 * s + wp2**2)
    )
    assert np.polyval(num, s) / np.polyval(den, s) == pytest.approx(want, rel=1e-12)
    assert np.asarray(sys(s)).ravel()[0] == pytest.approx(want, rel=1e-9)


@pytest.mark.parametrize(
    "kw,match",
    [
        ({"f_p1": -600.0}, "f_p1 must be > 0"),
        ({"f_z1": 0.0}, "f_z1 must be > 0"),
        ({"zeta_p1": -0.1}, "zeta_p1 must be >= 0"),
        ({"percent_z": 0.0}, "percent_z must be > 0"),
        ({"ts": -4e-5}, "ts must be > 0"),
        ({"f_p2": float("inf")}, "finite"),
    ],
)
def test_bad_windage_parameters(kw, match):
    with pytest.raises(InputError, match=match):
        WindageParameters(**kw)
    with pytest.raises(InputError):
        WindageParameters.mismatched(**kw)
