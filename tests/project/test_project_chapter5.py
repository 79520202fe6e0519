"""``examples/chapter5.toml`` computes the thesis's Chapter 5 design (listing C.2), pinned number by number.

``dvsc design`` on the file and ``dvsc reproduce chapter-5`` run the same :mod:`dvsc.pipeline`
steps, so the design exists once and no test compares the two any more. Here the design file's
numbers are pinned against independent references where one exists (closed forms of the target
filter), else against the values the first implementation measured and documented (issue 4-5
notes), with tolerances set by the digits those values were recorded with.
"""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest

from dvsc.project import design_file

EXAMPLE = Path(__file__).resolve().parents[2] / "examples" / "chapter5.toml"


@pytest.fixture(scope="module")
def run():
    return design_file(EXAMPLE, family=False)


def test_dvsc_parameters_eq_5_11(run):
    # Section 5.2: alpha = -0.92, phi = dt = ts = 40 us give gamma = 3.2e-6, epsilon = 0.92 (eq. 5.11);
    # both are rational in the given values, so only rounding (a few ulps) separates them
    p = run.check.parameters
    assert p.alpha == -0.92
    assert p.gamma == pytest.approx(3.2e-6, rel=1e-12) and p.epsilon == pytest.approx(0.92, rel=1e-12)


def test_target_filter_closed_form(run):
    """dlqe with noise on the position only: P = p e1 e1', p = (w + sqrt(w^2 + 4w))/2, w = G Q G' = 0.05^2.

    The position state of the sampled drive is a pure integrator (A e1 = e1, C e1 = 1), so
    ``H = A M = p/(1 + p) e1`` and the target loop is ``h/(z - 1)``: it crosses 0 dB where
    ``|e^{j w ts} - 1| = h``, at ``w = (2/ts) asin(h/2)``. The Riccati solution is accurate to ~1e-14
    (residual 1e-16), the crossover is refined to full precision on the listing's 700-point grid.
    """
    w = 0.05**2
    p = (w + math.sqrt(w * w + 4 * w)) / 2
    h = p / (1 + p)
    H = run.target.H.ravel()
    assert H[0] == pytest.approx(h, rel=1e-12)
    assert np.max(np.abs(H[1:])) <= 1e-12 * h
    ts = 40e-6
    assert run.target.crossover == pytest.approx((2 / ts) * math.asin(h / 2), rel=1e-9)


def test_qltr_hyperplanes_pinned(run):
    """qLTR for rho = 1e14, 1e16, 1e17 (Section 5.3).

    Pinned values from the issue 3-4 notes: F at rho = 1e14 recorded with 8-11 significant digits
    (relative 3e-8 is half a unit in the 8th digit of 1.7867426e-2, the fewest recorded; the design's
    Riccati residual is ~1e-17, so the computation itself is good to ~1e-12); crossover 1119.55 rad/s (recorded to 0.01), relative
    recovery error -18.87 dB below crossover (to 0.01 dB); GM 23.38 dB and PM 84.32 deg (to 0.01);
    recovery saturated for all three rho (identical to 1e-8 in the notes).
    """
    assert tuple(a.rho for a in run.analyses) == (1e14, 1e16, 1e17)
    a = run.analyses[0]
    F = a.F.ravel()
    assert F == pytest.approx([244.14475927, 1.7867426e-2, 6.2880247e-7, 1.4846592e-11], rel=3e-8)
    assert a.riccati_residual < 1e-15
    ev = np.sort_complex(a.closed_loop_poles)
    assert np.min(np.abs(ev + 0.92)) < 1e-9  # alpha is a closed-loop pole (eq. 2.37)
    for b in run.analyses:
        assert b.crossover == pytest.approx(1119.55, abs=0.01)
        assert b.recovery_error_db == pytest.approx(-18.87, abs=0.01)
        assert b.gain_margin_db == pytest.approx(23.38, abs=0.01)
        assert b.phase_margin_deg == pytest.approx(84.32, abs=0.01)
        assert b.closed_loop_stable


def test_recovery_limited_by_the_sampling_zero(run):
    """The sampled drive has the ZOH sampling zero at -9.68 (outside the unit circle): recovery saturates."""
    z = run.check.diagnostics.zeros_outside
    assert z.size == 1 and z[0].real == pytest.approx(-9.681315688608684, rel=1e-8)
    errs = [a.recovery_error_db for a in run.analyses]
    assert max(errs) - min(errs) < 0.01  # rho 1e14 .. 1e17 give the same recovery
