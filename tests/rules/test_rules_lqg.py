"""The plain LQG comparison controller is the H2 optimum it claims to be (separation principle).

With white force noise, white sensor noise and NRRO through a first-order
filter (modelled exactly by the filter), the prediction-form LQG for weight
``rho`` minimizes ``J = rho E[e^2] + E[u^2]`` (``e = y + d_out``, the true
off-track error) over every observer-based controller of the same
information. Competitors that must not beat it: the LQG gains of other
weights (another ``K``) and filters with mis-scaled process noise (another
``L``). ``J`` is computed from the assembled loop's stationary covariance.
"""

from __future__ import annotations

import functools
import math

import numpy as np
import pytest

from dvsc.analysis.servo import EXOGENOUS, servo_loop
from dvsc.models.disturbances import force_noise, nrro, sensor_noise, stationary_covariance
from dvsc.pipeline.lqg import lqg_controller
from dvsc.pipeline.plant import plant_from_modes
from dvsc.pipeline.rules_scale import absolute_rho, plant_scales


@functools.lru_cache(maxsize=None)
def _problem():
    import control

    p = plant_from_modes([(1.0e3, 0.0, 0.0), (2.0e2, 40.0, 0.05)], ts=1e-3, input_delay=0.3)
    w = 2 * math.pi * 15.0
    d = (force_noise(0.02), sensor_noise(1e-4), nrro(control.ss([[-w]], [[w]], [[1.0]], [[0.0]]), rms=5e-4))
    return p, d


def _cost(p, d, ctrl, rho):
    """``rho Var(off_track) + Var(u)`` of the loop, noise models augmented (as dvsc.analysis.pes does)."""
    loop = servo_loop((p.A, p.B, p.C, p.D), ctrl.controller, ts=p.ts)
    assert loop.stable
    rows = [loop.outputs.index("off_track"), loop.outputs.index("u")]
    total = np.zeros(2)
    for dist in d:
        m = dist.discrete(p.ts)
        col = EXOGENOUS.index({"input": "d_in", "output": "d_out", "sensor": "n"}[dist.where])
        A, b, c, dd = loop.A, loop.B[:, [col]], loop.C[rows], loop.D[rows][:, [col]]
        n, q = A.shape[0], m.A.shape[0]
        Aa = np.block([[A, b @ m.C], [np.zeros((q, n)), m.A]])
        Ba = np.vstack([b @ m.D, m.B])
        Ca = np.hstack([c, dd @ m.C])
        P, _ = stationary_covariance(Aa, Ba @ Ba.T)
        total += np.diag(Ca @ P @ Ca.T + (dd @ m.D) @ (dd @ m.D).T)
    return rho * total[0] + total[1]


@pytest.mark.parametrize("rho_rel", [1e2, 1e4])
def test_lqg_is_the_h2_optimum_among_its_neighbours(rho_rel):
    p, d = _problem()
    rho = absolute_rho(rho_rel, plant_scales(p))
    best = _cost(p, d, lqg_controller(p, d, rho_relative=rho_rel, output="off_track"), rho)
    for other in (rho_rel / 3, rho_rel * 3):  # another state feedback
        assert _cost(p, d, lqg_controller(p, d, rho_relative=other, output="off_track"), rho) > best
    for q in (0.3, 3.0):  # another filter
        assert _cost(p, d, lqg_controller(p, d, rho_relative=rho_rel, output="off_track", q_scale=q), rho) > best


def test_current_form_uses_the_latest_measurement_and_does_better():
    p, d = _problem()
    rho = absolute_rho(1e4, plant_scales(p))
    pred = lqg_controller(p, d, rho_relative=1e4, output="off_track")
    cur = lqg_controller(p, d, rho_relative=1e4, output="off_track", form="current")
    assert pred.D[0, 0] == 0.0 and cur.D[0, 0] != 0.0
    assert _cost(p, d, cur, rho) < _cost(p, d, pred, rho)
    assert pred.noise_states == 1 and pred.left_out == ()


def test_lqg_needs_measurement_noise():
    p, d = _problem()
    with pytest.raises(ValueError, match="measurement noise"):
        lqg_controller(p, [d[0]], rho_relative=1e4)
