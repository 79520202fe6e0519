"""Step responses of model-based compensator loops (dvsc.simulate.linear)."""

from __future__ import annotations

import control
import numpy as np
import pytest

from dvsc.errors import InputError
from dvsc.simulate.linear import servo_closed_loop, step_metrics, step_response


def test_step_metrics_first_order_closed_form():
    """y = 1 - exp(-t/tau): 2 % settling at tau ln 50, 10-90 % rise tau ln 9, no overshoot."""
    tau = 0.1
    t = np.linspace(0, 2, 200001)
    y = 1 - np.exp(-t / tau)
    m = step_metrics(t, y, [1.0], final_value=[1.0])
    assert m.settling_time[0] == pytest.approx(tau * np.log(50), abs=2e-5)
    assert m.rise_time[0] == pytest.approx(tau * np.log(9), abs=2e-5)
    assert m.overshoot_percent[0] == 0.0
    assert m.steady_state_error[0] == 0.0


def _siso_loop():
    G = control.ss(control.tf([1.0], [1.0, 1.0, 0.0]))
    K = control.ss(control.tf([4.0, 2.0], [0.05, 1.0]))
    return G, K


def test_continuous_step_matches_python_control_feedback():
    G, K = _siso_loop()
    r = step_response(G.A, G.B, G.C, K, [2.0], t_final=8.0, n_points=801)
    T = control.feedback(G * K, 1)
    ref = control.step_response(T * 2.0, T=r.t)
    np.testing.assert_allclose(r.y[:, 0], np.asarray(ref.outputs).ravel(), atol=1e-9)
    assert r.metrics.final_value[0] == pytest.approx(2.0, rel=1e-12)  # integrator: type 1
    assert abs(r.metrics.steady_state_error[0]) < 1e-12


def test_discrete_step_matches_python_control_and_u_is_consistent():
    G, K = _siso_loop()
    dt = 0.02
    Gd = control.c2d(G, dt)
    Kd = control.c2d(K, dt, method="tustin")
    r = step_response(Gd.A, Gd.B, Gd.C, Kd, [1.0], dt=dt, t_final=5.0)
    T = control.feedback(Gd * Kd, 1)
    ref = control.forced_response(T, T=r.t, U=np.ones_like(r.t))
    np.testing.assert_allclose(r.y[:, 0], np.asarray(ref.outputs).ravel(), atol=1e-10)
    # u = K (r - y): replay the compensator on the error sequence
    e = 1.0 - r.y[:, 0]
    ur = control.forced_response(Kd, T=r.t, U=e)
    np.testing.assert_allclose(r.u[:, 0], np.asarray(ur.outputs).ravel(), atol=1e-9)
    assert r.t[1] - r.t[0] == pytest.approx(dt)


def test_closed_loop_dimensions_and_errors():
    G, K = _siso_loop()
    Acl, Bcl, Ccl, Cu, Du = servo_closed_loop(G.A, G.B, G.C, K)
    assert Acl.shape == (3, 3) and Bcl.shape == (3, 1) and Ccl.shape == (1, 3)
    with pytest.raises(InputError, match="dt"):
        servo_closed_loop(G.A, G.B, G.C, control.c2d(K, 0.1))
    with pytest.raises(InputError, match="ref"):
        step_response(G.A, G.B, G.C, K, [1.0, 2.0])
