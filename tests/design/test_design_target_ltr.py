"""Target filters (Sections 3.1.1-3.1.2, 5.2) and LQG/LTR designs (Lemma 3.1) at the design layer.

The loop / recovery analysis of these designs is tested with dvsc.analysis
(tests/analysis); here: the design objects, the crossover search on
``dvsc.lti.freqresp``, conversions and errors.
"""

import json
import math

import numpy as np
import pytest

from dvsc.design import (
    chapter5_target_filter,
    compensator,
    dlqe_target_filter,
    lqg_ltr,
    recover_target,
    target_filter,
)
from dvsc.errors import DesignError, InputError


@pytest.fixture(scope="module")
def ch5():
    from dvsc.models import disk_drive_plant_discrete

    s = disk_drive_plant_discrete()
    return np.asarray(s.A), np.asarray(s.B), np.asarray(s.C), float(s.dt)


def test_design_chapter_5_target_closed_form(ch5):
    # Section 5.2 / listing C.2 (ERRATA): P = p e1 e1', p^2 = q (p + 1), q = 0.05^2, H = p/(1+p) e1, and the
    # target loop h/(z - 1) crosses 0 dB at w_c = (2/ts) asin(h/2) (1219 rad/s at ts = 40 us)
    A, B, C, ts = ch5
    tf = chapter5_target_filter(A, C, B=B, ts=ts)
    q = 0.05**2
    p = (q + math.sqrt(q * q + 4 * q)) / 2
    h = p / (1 + p)
    assert tf.H[0, 0] == pytest.approx(h, rel=1e-12)
    assert np.max(np.abs(tf.H[1:, 0] / np.asarray([4e-5, 1.0, 1e4]))) < 1e-10  # zero to rounding (scaled)
    wc = 2 / ts * math.asin(h / 2)
    assert wc == pytest.approx(1219.26, rel=1e-5)
    # Brent refinement on the exact response: the closed form to 1e-10 (its tolerance is 1e-12)
    assert tf.crossover() == pytest.approx(wc, rel=1e-10)
    assert tf.crossover(np.logspace(2, 4, 30)) == pytest.approx(wc, rel=1e-10)
    sv = tf.sigma([wc])
    assert sv.shape == (1, 1) and sv[0, 0] == pytest.approx(1.0, rel=1e-10)
    assert np.max(np.abs(tf.observer_poles)) < 1
    d = json.loads(json.dumps(tf.to_dict()))
    assert d["method"] == "dlqe" and d["riccati_residual"] < 1e-12 and "kalman" not in d


def test_design_target_crossover_not_on_grid_is_an_error(ch5):
    A, B, C, ts = ch5
    tf = chapter5_target_filter(A, C, B=B, ts=ts)
    with pytest.raises(DesignError, match="does not cross 1"):
        tf.crossover(np.logspace(4, 4.5, 20))


def test_design_target_filter_athans_crossover():
    # eqs. 3.16-3.18 on x' = -x + u, y = x with an integrator: the target loop behaves as w_c/s near
    # crossover, so the 0 dB crossing lands at the requested w_c (to ~1 %, set by the plant pole)
    tf = target_filter([[-1.0]], [[1.0]], [[1.0]], method="athans", crossover=10.0)
    assert not tf.discrete and tf.A.shape == (2, 2) and tf.mu == pytest.approx(0.01)
    assert tf.crossover() == pytest.approx(10.0, rel=1e-2)
    tfd = target_filter([[-1.0]], [[1.0]], [[1.0]], method="odell", crossover=10.0, ts=1e-3)
    assert tfd.discrete and tfd.A_c.shape == (2, 2)
    assert tfd.crossover() == pytest.approx(tf.crossover(), rel=1e-2)  # sampled 600x faster than w_c
    with pytest.raises(DesignError, match="A is singular"):
        target_filter([[0.0]], [[1.0]], [[1.0]], method="athans", crossover=10.0)
    shifted = target_filter([[0.0]], [[1.0]], [[1.0]], method="athans", crossover=10.0, shift=-1.0)
    assert shifted.shift == -1.0


def test_design_lqg_ltr_discretizations_and_compensators():
    A, B, C = np.array([[-1.0]]), np.array([[1.0]]), np.array([[1.0]])
    H = np.array([[2.0]])
    cont, = lqg_ltr(A, B, C, H, [1e-2])
    lqrd, = lqg_ltr(A, B, C, H, [1e-2], ts=1e-2)
    dlqr, = lqg_ltr(A, B, C, H, [1e-2], ts=1e-2, discretization="dlqr")
    assert (cont.discretization, lqrd.discretization, dlqr.discretization) == ("continuous", "lqrd", "dlqr")
    # continuous cheap-control gain in closed form: K = -a/b + sqrt(a^2 + q/r) / b
    assert cont.F[0, 0] == pytest.approx(-1.0 + math.sqrt(1.0 + 100.0), rel=1e-12)
    assert lqrd.F[0, 0] == pytest.approx(cont.F[0, 0], rel=0.1)  # sampled 1000x faster than the pole
    assert cont.riccati_residual < 1e-12 and "lqr" not in cont.to_dict()
    K = lqrd.compensator()
    assert K.dt == 1e-2 and np.allclose(K.A, lqrd.A - lqrd.B @ lqrd.F - H @ C)
    Kc = lqrd.compensator("current", H_f=[[0.5]])
    assert Kc.D[0, 0] == pytest.approx(lqrd.F[0, 0] * 0.5)
    with pytest.raises(InputError, match="needs the current-estimator gain"):
        lqrd.compensator("current")
    with pytest.raises(InputError, match="discrete-time observer"):
        compensator(A, B, C, cont.F, H, form="current")


def test_design_recover_target_needs_the_continuous_plant():
    tfd = dlqe_target_filter([[1.0]], [[1.0]], [[1.0]], [[0.05]], [[1.0]], 1.0, ts=1e-3)
    with pytest.raises(InputError, match="no continuous plant"):
        recover_target(tfd, [1e-2])
    tf = target_filter([[-1.0]], [[1.0]], [[1.0]], method="athans", crossover=10.0, ts=1e-3)
    ds = recover_target(tf, [1e-2, 1e-4])
    assert [d.discretization for d in ds] == ["lqrd", "lqrd"] and ds[0].dt == 1e-3
