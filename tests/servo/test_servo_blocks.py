"""Fixed blocks (issue 10.1): exact notch depth and -3 dB width, peak filters, biquads, chains, and refusals."""

from __future__ import annotations

import control
import numpy as np
import pytest
import scipy.optimize

from dvsc.design.blocks import chain, discrete_block, notch, peak_filter, second_order_section
from dvsc.errors import InputError

TS = 25e-6


def mag_poly(blk, f):
    """|H| from the transfer-function coefficients alone (np.polyval), independent of the realisation."""
    z = np.exp(2j * np.pi * np.asarray(f, float) * blk.ts)
    return np.abs(np.polyval(blk.num, z) / np.polyval(blk.den, z))


def crossings(blk, level, lo, hi, f0):
    """The two frequencies around f0 where |H| = level, found by Brent on the polynomial response."""
    g = lambda f: float(mag_poly(blk, f)) - level  # noqa: E731
    return (scipy.optimize.brentq(g, lo, f0, xtol=1e-12, rtol=1e-15),
            scipy.optimize.brentq(g, f0, hi, xtol=1e-12, rtol=1e-15))


@pytest.mark.parametrize("f0,depth,width", [(3200.0, 20.0, 1500.0), (12400.0, 30.0, 800.0), (150.0, 6.0, 40.0),
                                            (18000.0, 12.0, 2500.0)])
def test_notch_depth_and_width_are_exact(f0, depth, width):
    b = notch(f0, depth, width, TS)
    assert 20 * np.log10(mag_poly(b, f0)) == pytest.approx(-depth, abs=1e-9)
    f1, f2 = crossings(b, 1 / np.sqrt(2), 1e-3, 0.5 / TS * (1 - 1e-12), f0)
    assert f2 - f1 == pytest.approx(width, rel=1e-9)
    assert (f1, f2) == pytest.approx((b.parameters["f_low_hz"], b.parameters["f_high_hz"]), rel=1e-9)
    # stable, unity DC gain, and the realisation agrees with the polynomials
    assert mag_poly(b, 0.0) == pytest.approx(1.0, abs=1e-12)  # unity DC gain
    assert np.all(np.abs(b.poles) < 1)
    w = np.sort(2 * np.pi * np.array([10.0, f0, f1, 0.49 / TS]))
    assert np.allclose(np.abs(b.freqresp(w)), mag_poly(b, w / (2 * np.pi)), rtol=1e-10)
    H = control.frequency_response(b.statespace, w).complex.ravel()
    assert np.allclose(H, b.freqresp(w), rtol=1e-9)


def test_peak_filter_gain_and_width_are_exact():
    b = peak_filter(240.0, 18.0, 30.0, TS)
    assert 20 * np.log10(mag_poly(b, 240.0)) == pytest.approx(18.0, abs=1e-9)
    f1, f2 = crossings(b, np.sqrt(2), 1.0, 2000.0, 240.0)
    assert f2 - f1 == pytest.approx(30.0, rel=1e-9)


def test_second_order_section_and_discrete_block_match_python_control():
    b, a = [0.2, 0.1, 0.05], [1.0, -1.2, 0.5]
    sos = second_order_section(b, a, TS)
    ref = control.tf(b, a, TS)  # same coefficients in z (degree 2 each)
    w = np.linspace(10.0, np.pi / TS * 0.99, 37)
    assert np.allclose(sos.freqresp(w), control.frequency_response(ref, w).complex.ravel(), rtol=1e-10)
    blk = discrete_block(control.ss(ref), name="lp")
    assert np.allclose(blk.freqresp(w), sos.freqresp(w), rtol=1e-9)
    blk2 = discrete_block(([0.2, 0.1, 0.05], [1.0, -1.2, 0.5]), TS)
    assert np.allclose(blk2.freqresp(w), sos.freqresp(w), rtol=1e-12)


def test_chain_is_the_series_connection():
    n1, n2 = notch(3200.0, 20.0, 1500.0, TS), notch(7100.0, 12.0, 900.0, TS)
    c = chain([n1, n2])
    ref = control.series(n1.statespace, n2.statespace)
    w = np.logspace(1, np.log10(np.pi / TS), 50)
    assert np.allclose(control.frequency_response(c, w).complex.ravel(),
                       control.frequency_response(ref, w).complex.ravel(), rtol=1e-9)
    assert chain([], ts=TS).nstates == 0


@pytest.mark.parametrize("call,match", [
    (lambda: notch(20000.0, 20.0, 100.0, TS), "at or above the Nyquist"),
    (lambda: notch(25000.0, 20.0, 100.0, TS), "at or above the Nyquist"),
    (lambda: notch(3000.0, -20.0, 100.0, TS), "depth_db must be > 3.0103"),
    (lambda: notch(3000.0, 2.0, 100.0, TS), "depth_db must be > 3.0103"),
    (lambda: notch(3000.0, 20.0, 0.0, TS), "width_hz must be > 0"),
    (lambda: notch(3000.0, 20.0, -5.0, TS), "width_hz must be > 0"),
    (lambda: notch(19000.0, 20.0, 20000.0, TS), "does not fit below the Nyquist"),
    (lambda: peak_filter(300.0, -6.0, 10.0, TS), "gain_db must be > 3.0103"),
    (lambda: second_order_section([1, 0, 0], [1.0, -2.1, 1.2], TS), "not strictly stable"),
    (lambda: second_order_section([1, 0, 0], [0.0, 1.0, 0.2], TS), "non-causal"),
    (lambda: discrete_block(([1.0, 0.0, 0.0], [1.0, 0.5]), TS), "improper"),
    (lambda: discrete_block(control.tf([1.0, 2.0, 0.0], [1.0, -0.5], TS)), "improper"),
    (lambda: discrete_block(control.tf([1.0], [1.0, 1.0])), "must be discrete"),
    (lambda: discrete_block(control.ss([[1.0]], [[1.0]], [[1.0]], [[0.0]], TS)), "not strictly stable"),
    (lambda: discrete_block(control.tf([1.0], [1.0, -0.5], 1e-4), ts=TS), "contradicts"),
    (lambda: chain([notch(3000.0, 20.0, 100.0, TS), notch(3000.0, 20.0, 100.0, 2 * TS)]), "share one sample time"),
])
def test_bad_blocks_are_refused_with_clear_errors(call, match):
    with pytest.raises(InputError, match=match):
        call()
