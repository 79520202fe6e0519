"""Issue 11.1: the boundary layer from the noise (closed forms and the constraint equations).

The fraction of time ``|S| > phi`` is checked against closed forms: Gaussian
``S`` (``erfc(phi / (sigma sqrt 2))``) and a pure sinusoid of amplitude ``a``
(``1 - (2/pi) asin(phi/a)``); ``phi = "auto"`` meets eqs. 2.42-2.44 to
rounding and is independent of the ``phi`` the statistics were computed with.
"""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from dvsc.analysis.servo import servo_loop
from dvsc.design.implemented import implemented_controller
from dvsc.errors import InfeasibleError, InputError
from dvsc.models.disturbances import rro, sensor_noise
from dvsc.pipeline.plant import discrete_plant
from dvsc.pipeline.rules import (SlidingStatistics, auto_phi, fraction_outside, layer_check, probability_of_sigmas,
                                 sliding_statistics)

TS = 1e-4
A, B, C = [[1.0, TS], [0.0, 1.0]], [[0.5 * TS * TS], [TS]], [[1.0, 0.0]]


class _Obs:
    """A plain prediction observer (attributes as dvsc.simulate.Observer)."""

    A, B, C, H, n_x, d_row = np.array(A), np.array(B), np.array(C), [0.5, 2e3], 2, [0.0, 0.0]


def _plant():
    return discrete_plant(A, B, C, ts=TS)


@settings(max_examples=30, deadline=None)
@given(st.floats(0.3, 6.0))
def test_gaussian_fraction_outside_is_the_two_sided_tail(n):
    stats = SlidingStatistics(1.0, 1.0, 0.0, np.zeros(0), np.zeros(0))
    assert fraction_outside(n, stats) == pytest.approx(math.erfc(n / math.sqrt(2)), rel=1e-12)
    assert 1 - probability_of_sigmas(n) == pytest.approx(fraction_outside(n, stats), abs=1e-15)  # 1 - erf cancels


@settings(max_examples=30, deadline=None)
@given(st.floats(0.05, 0.95))
def test_sinusoid_fraction_outside_is_the_arcsine_law(ratio):
    """|a sin(w t)| > phi for a fraction 1 - (2/pi) asin(phi/a) of the period (no random part)."""
    t = np.arange(4096) / 4096
    stats = SlidingStatistics(1 / math.sqrt(2), 0.0, 1 / math.sqrt(2), np.sin(2 * np.pi * t), t)
    want = 1 - 2 / math.pi * math.asin(ratio)
    assert fraction_outside(ratio, stats) == pytest.approx(want, abs=2.0 / 4096)


def test_rro_waveform_through_the_loop_matches_its_rms():
    d = [rro(50.0, [1e-3, 5e-4], [0.0, 30.0]), sensor_noise(1e-5)]
    k = implemented_controller((A, B, C), [1e4, 1.0], K=1.5, phi=1.0, H=[0.5, 2e3], ts=TS)
    stt = sliding_statistics(servo_loop((A, B, C), k, disturbances=d, ts=TS))
    assert stt.rms_rro**2 == pytest.approx(stt.shares["RRO"], rel=1e-9)  # waveform mean square = sum |T_k a_k|^2 / 2
    assert stt.sigma_S**2 == pytest.approx(stt.rms_rro**2 + stt.sigma_random**2, rel=1e-9)


def test_auto_phi_meets_the_constraints_and_does_not_depend_on_phi():
    d = [rro(50.0, [1e-3]), sensor_noise(1e-5)]
    c = auto_phi(_plant(), [1e4, 1.0], -0.5, _Obs(), d, layer_sigmas=4.0)
    p = c.parameters
    assert c.phi == pytest.approx(4.0 * c.stats.sigma_S, rel=1e-12) and c.rule == "sigmas"
    dflt = auto_phi(_plant(), [1e4, 1.0], -0.5, _Obs(), d)  # default: the probability of a 4-sigma Gaussian layer
    assert dflt.rule == "probability" and 1 - fraction_outside(dflt.phi, dflt.stats) == pytest.approx(
        probability_of_sigmas(4.0), abs=1e-12)
    assert dflt.phi < c.phi  # the RRO part of S has lighter tails than a Gaussian of the same variance
    assert max(p.residuals().values()) < 1e-14  # eqs. 2.42-2.44
    assert p.gamma > 0 and p.epsilon > 0 and p.K == pytest.approx(p.phi * 1.5)  # eqs. 2.45-2.46, K = phi (1 - alpha)
    c2 = auto_phi(_plant(), [1e4, 1.0], -0.5, _Obs(), d, probability=0.99)
    assert 1 - fraction_outside(c2.phi, c2.stats) == pytest.approx(0.99, abs=1e-9)
    assert c2.stats.sigma_S == pytest.approx(c.stats.sigma_S, rel=1e-9)  # the loop inside the layer: no phi in it


def test_auto_phi_refuses_what_the_constraints_refuse():
    with pytest.raises(InfeasibleError):
        auto_phi(_plant(), [1e4, 1.0], 0.5, _Obs(), [sensor_noise(1e-5)])  # alpha > 0: epsilon < 0 (eq. 2.46)
    with pytest.raises(InputError, match="not both"):
        auto_phi(_plant(), [1e4, 1.0], -0.5, _Obs(), [sensor_noise(1e-5)], layer_sigmas=3, probability=0.9)


def test_layer_check_warns_clearly_when_thinner_than_the_noise():
    stats = SlidingStatistics(2.0, 2.0, 0.0, np.zeros(0), np.zeros(0))
    thin = layer_check(0.08, stats)  # the 0.04 sigma layer
    assert thin.ratio == pytest.approx(25.0)
    assert "THINNER THAN THE NOISE" in thin.warnings[0] and "does not describe the loop" in thin.warnings[0]
    mid = layer_check(4.0, stats)  # 2 sigma: inside 95.4 %, below the default 4-sigma probability
    assert len(mid.warnings) == 1 and "THINNER" not in mid.warnings[0]
    assert layer_check(8.0, stats).warnings == ()
