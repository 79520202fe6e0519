"""Gain / phase margins and the exact peak sensitivity (issue 10.4) against python-control and dense grids."""

from __future__ import annotations

import control
import numpy as np
import pytest

from dvsc.analysis import loop_at_a_time_margins, margins, sensitivity_peak
from dvsc.errors import DimensionError, InputError

STABLE = [
    control.tf([4.0], [1.0, 3.0, 3.0, 1.0]),  # 4/(s+1)^3: gm 2, pm ~27 deg
    control.tf([2.0], [1.0, 1.0, 0.0]) * control.tf([1.0], [0.2, 1.0]),
]
UNSTABLE = control.tf([10.0, 10.0], [1.0, 2.0, 0.0, 0.0]) * control.tf([1.0], [0.1, 1.0])


def resonant_loop(zeta_p: float = 0.01, zeta_z: float = 0.5, w0: float = 20.0):
    """1/(s (0.1 s + 1)) times a lightly damped pole pair over a zero pair at w0: three gain crossovers."""
    return control.tf([1.0], [0.1, 1.0, 0.0]) * control.tf([1 / w0**2, 2 * zeta_z / w0, 1], [1 / w0**2, 2 * zeta_p / w0, 1])


@pytest.mark.parametrize("k", range(len(STABLE)))
@pytest.mark.parametrize("discrete", [False, True])
def test_stable_loops_match_python_control(k, discrete):
    L = control.ss(STABLE[k])
    if discrete:
        L = control.c2d(L, 0.05)
    m = margins(L)
    gm, pm, sm, wpc, wgc, _ = control.stability_margins(L, method="frd" if discrete else "best")
    assert m.closed_loop_stable and m.unstable_reason is None
    assert m.gm == pytest.approx(gm, rel=1e-6) and m.wcg == pytest.approx(wpc, rel=1e-6)
    assert m.pm == pytest.approx(pm, rel=1e-6) and m.wcp == pytest.approx(wgc, rel=1e-6)
    # python-control's stability margin sm = min |1 + L| on its grid; ours is the exact one
    assert 1.0 / m.peak_sensitivity == pytest.approx(sm, rel=1e-5)
    assert m.gm_db == pytest.approx(20 * np.log10(m.gm))


def test_third_order_lag_closed_form():
    """L = 4/(s+1)^3: phase crossover at sqrt(3) rad/s, |L| = 4/8 -> gm = 2 exactly."""
    m = margins(control.ss(STABLE[0]))
    assert m.wcg == pytest.approx(np.sqrt(3.0), rel=1e-10)
    assert m.gm == pytest.approx(2.0, rel=1e-10)
    wc = np.sqrt(4.0 ** (2 / 3) - 1)  # |L| = 1
    assert m.wcp == pytest.approx(wc, rel=1e-10)
    assert m.pm == pytest.approx(180 - 3 * np.degrees(np.arctan(wc)), rel=1e-10)


def test_pm_is_at_the_first_gain_crossover_and_every_crossing_is_listed():
    """Issue 10.4: the headline PM is at the lowest crossover, not the smallest over all (1.4 deg here)."""
    L = resonant_loop()
    m = margins(control.ss(L))
    gm, pm, _, wpc, wgc, _ = control.stability_margins(L, returnall=True)
    assert m.closed_loop_stable
    np.testing.assert_allclose([c.omega for c in m.gain_crossings], wgc, rtol=1e-6)
    np.testing.assert_allclose([c.margin for c in m.gain_crossings], pm, rtol=1e-6)
    np.testing.assert_allclose(m.all_pm, pm, rtol=1e-6)
    np.testing.assert_allclose([c.omega for c in m.phase_crossings], wpc, rtol=1e-6)
    np.testing.assert_allclose(m.all_gm, gm, rtol=1e-6)
    assert m.wcp == pytest.approx(min(wgc), rel=1e-9) and m.pm == pytest.approx(pm[np.argmin(wgc)], rel=1e-9)
    assert m.pm > 80 and min(m.all_pm) < 2  # the old rule would have shown 1.4 deg
    assert "3 gain crossovers" in m.summary()


def test_unstable_closed_loop_has_no_margins():
    """Issue 10: 'margins reported 4.7 dB / 30 deg for an unstable loop'. Now: None, and said first."""
    for L in (control.ss(UNSTABLE), control.c2d(control.ss(UNSTABLE), 0.05), control.ss(control.tf([20.0], [1.0, 3.0, 3.0, 1.0]))):
        m = margins(L)
        assert m.closed_loop_stable is False
        assert m.gm is None and m.pm is None and m.peak_sensitivity is None and m.wcp is None
        assert "pole at" in m.unstable_reason
        assert m.summary().startswith("closed loop UNSTABLE (pole at ")
        assert m.gain_crossings  # the crossings of L are still listed
    # the crossings are python-control's
    m = margins(control.ss(UNSTABLE))
    gm, pm, _, wpc, wgc, _ = control.stability_margins(UNSTABLE, returnall=True)
    np.testing.assert_allclose(m.all_gm, gm, rtol=1e-6)
    np.testing.assert_allclose(m.all_pm, pm, rtol=1e-6)


def test_given_closed_loop_poles_decide_stability():
    """The implemented loop's poles (e.g. with augmentation) override feedback(L, 1)."""
    L = control.ss(STABLE[0])
    m = margins(L, closed_loop_poles=[-1.0, 0.5 + 1j])
    assert m.closed_loop_stable is False and "right half plane" in m.unstable_reason
    m = margins(control.c2d(L, 0.05), closed_loop_poles=[1.0, 0.5])
    assert m.closed_loop_stable is False and "on the unit circle" in m.unstable_reason


def test_frequency_response_data_input():
    L = control.ss(STABLE[1])
    w = np.logspace(-2, 2, 20000)
    Lw = L(1j * w)
    m = margins(Lw, omega=w)
    ref = margins(L)
    assert m.closed_loop_stable is None and not m.peak_refined
    assert "NOT CHECKED" in m.summary()
    assert m.pm == pytest.approx(ref.pm, rel=1e-5) and m.wcp == pytest.approx(ref.wcp, rel=1e-5)
    assert m.gm == pytest.approx(ref.gm, rel=1e-4)
    m2 = margins(Lw[::-1], omega=w[::-1], closed_loop_poles=ref.closed_loop_poles)  # order does not matter
    assert m2.closed_loop_stable and m2.pm == pytest.approx(m.pm, rel=1e-12)
    with pytest.raises(InputError, match="grid"):
        margins(Lw)
    with pytest.raises(DimensionError):
        margins(Lw, omega=w[:-1])


def sharp_loop(zeta: float = 0.001, theta: float = 0.3, dt: float = 1e-3):
    """A discrete loop whose closed loop has a pole pair of damping zeta at angle theta.

    Built from the sensitivity: S = (z - p)(z - p*) / ((z - lam)(z - lam*)), L = 1/S - 1.
    """
    r = np.exp(-zeta * theta / np.sqrt(1 - zeta**2))
    lam, p = r * np.exp(1j * theta), 0.5 * np.exp(1j * theta)
    num_S = np.real(np.poly([p, np.conj(p)]))
    den_S = np.real(np.poly([lam, np.conj(lam)]))
    L = control.tf(den_S - num_S, num_S, dt)
    return L, num_S, den_S


def test_sharp_peak_missed_by_a_600_point_grid_is_found():
    """Issue 10 Done-when: a closed-loop mode of damping 0.001; no peak missed by more than 0.01 dB."""
    dt, theta = 1e-3, 0.3
    L, num_S, den_S = sharp_loop(0.001, theta, dt)
    # dense independent evaluation: |S| from the polynomials, 2e6 points around the resonance
    x = np.linspace(theta - 0.01, theta + 0.01, 2_000_001)
    z = np.exp(1j * x)
    true_peak_db = 20 * np.log10(np.max(np.abs(np.polyval(num_S, z) / np.polyval(den_S, z))))
    grid = np.logspace(0, np.log10(np.pi / dt), 600)
    zg = np.exp(1j * grid * dt)
    grid_peak_db = 20 * np.log10(np.max(np.abs(np.polyval(num_S, zg) / np.polyval(den_S, zg))))
    assert true_peak_db - grid_peak_db > 3.0  # the fixed grid misses it badly
    m = margins(control.ss(L), omega=grid)
    assert m.closed_loop_stable
    assert abs(m.peak_sensitivity_db - true_peak_db) <= 0.01
    assert m.w_peak_sensitivity == pytest.approx(theta / dt, rel=1e-4)
    pk = sensitivity_peak(control.ss(L), control.ss([], [], [], [[1.0]], dt), omega=grid)
    assert abs(pk.value_db - true_peak_db) <= 0.01


def test_peak_sensitivity_against_a_dense_grid():
    L = control.ss(STABLE[1])
    m = margins(L)
    w = np.logspace(-3, 3, 200000)
    S = 1 / np.abs(1 + L(1j * w))
    assert m.peak_sensitivity >= S.max() * (1 - 1e-12)
    assert m.peak_sensitivity <= S.max() * (1 + 1e-8)


def test_mimo_needs_loop_at_a_time():
    rng = np.random.default_rng(0)
    A = -np.eye(3) + 0.1 * rng.standard_normal((3, 3))
    L = control.ss(A, rng.standard_normal((3, 2)), rng.standard_normal((2, 3)), 0)
    with pytest.raises(InputError, match="SISO"):
        margins(L)
    assert len(loop_at_a_time_margins(L)) == 2
    # diagonal loop: loop-at-a-time margins are the SISO margins
    Ld = control.append(control.ss(STABLE[0]), control.ss(STABLE[1]))
    ms = loop_at_a_time_margins(Ld)
    assert ms[0].gm == pytest.approx(margins(control.ss(STABLE[0])).gm, rel=1e-10)
    assert ms[1].pm == pytest.approx(margins(control.ss(STABLE[1])).pm, rel=1e-10)
