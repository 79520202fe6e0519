"""Gain / phase margins and peak sensitivity against python-control."""

from __future__ import annotations

import control
import numpy as np
import pytest

from dvsc.analysis import loop_at_a_time_margins, margins
from dvsc.errors import InputError


LOOPS = [
    control.tf([4.0], [1.0, 3.0, 3.0, 1.0]),  # (s+1)^-3 * 4: gm 2, pm ~27 deg
    control.tf([10.0, 10.0], [1.0, 2.0, 0.0, 0.0]) * control.tf([1.0], [0.1, 1.0]),
    control.tf([2.0], [1.0, 1.0, 0.0]) * control.tf([1.0], [0.2, 1.0]),
]


@pytest.mark.parametrize("k", range(len(LOOPS)))
@pytest.mark.parametrize("discrete", [False, True])
def test_margins_match_python_control(k, discrete):
    L = control.ss(LOOPS[k])
    if discrete:
        L = control.c2d(L, 0.05)
    m = margins(L)
    gm, pm, sm, wpc, wgc, wms = control.stability_margins(L, method="frd" if discrete else "best")
    if np.isfinite(gm):
        assert m.gm == pytest.approx(gm, rel=1e-6)
        assert m.wcg == pytest.approx(wpc, rel=1e-6)
    else:
        assert not np.isfinite(m.gm)
    assert m.pm == pytest.approx(pm, rel=1e-6, abs=1e-6)
    assert m.wcp == pytest.approx(wgc, rel=1e-6)
    # stability margin sm = min |1 + L| = 1 / peak sensitivity
    assert 1.0 / m.peak_sensitivity == pytest.approx(sm, rel=1e-5)
    assert m.gm_db == pytest.approx(20 * np.log10(m.gm))


def test_third_order_lag_closed_form():
    """L = 4/(s+1)^3: phase crossover at sqrt(3) rad/s, |L| = 4/8 -> gm = 2 exactly."""
    m = margins(control.ss(LOOPS[0]))
    assert m.wcg == pytest.approx(np.sqrt(3.0), rel=1e-10)
    assert m.gm == pytest.approx(2.0, rel=1e-10)
    wc = np.sqrt(4.0 ** (2 / 3) - 1)  # |L| = 1
    assert m.wcp == pytest.approx(wc, rel=1e-10)
    assert m.pm == pytest.approx(180 - 3 * np.degrees(np.arctan(wc)), rel=1e-10)
    assert m.closed_loop_stable


def test_peak_sensitivity_is_a_maximum_of_the_grid():
    L = control.ss(LOOPS[2])
    m = margins(L)
    assert m.closed_loop_stable
    w = np.logspace(-3, 3, 20000)
    S = 1 / np.abs(1 + L(1j * w))
    assert m.peak_sensitivity >= S.max() * (1 - 1e-9)
    assert m.peak_sensitivity <= S.max() * (1 + 1e-4)


def test_unstable_closed_loop_is_flagged():
    m = margins(control.ss(control.tf([20.0], [1.0, 3.0, 3.0, 1.0])))
    assert m.gm < 1 and not m.closed_loop_stable


def test_mimo_needs_loop_at_a_time():
    rng = np.random.default_rng(0)
    A = -np.eye(3) + 0.1 * rng.standard_normal((3, 3))
    L = control.ss(A, rng.standard_normal((3, 2)), rng.standard_normal((2, 3)), 0)
    with pytest.raises(InputError, match="SISO"):
        margins(L)
    ms = loop_at_a_time_margins(L)
    assert len(ms) == 2
    # diagonal loop: loop-at-a-time margins are the SISO margins
    Ld = control.append(control.ss(LOOPS[0]), control.ss(LOOPS[2]))
    ms = loop_at_a_time_margins(Ld)
    assert ms[0].gm == pytest.approx(margins(control.ss(LOOPS[0])).gm, rel=1e-10)
    assert ms[1].pm == pytest.approx(margins(control.ss(LOOPS[2])).pm, rel=1e-10)
