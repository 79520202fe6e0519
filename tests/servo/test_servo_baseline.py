"""The baseline controller (issue 10.2): discretizations against python-control, and the PID tuning rule."""

from __future__ import annotations

import control
import numpy as np
import pytest
from servo_helpers import TS, modal_plant

from dvsc.design.baseline import baseline_controller, lead_lag, pid, tune_pid
from dvsc.design.blocks import notch
from dvsc.errors import InfeasibleError, InputError

W = np.logspace(1, np.log10(0.99 * np.pi / TS), 60)
s = control.tf("s")


def response(sys, w=W):
    return control.frequency_response(sys, w).complex.ravel()


@pytest.mark.parametrize("prewarp", [None, 800.0])
def test_pid_tustin_equals_python_control_sample_system(prewarp):
    kp, ki, kd, tau = 3.0, 2.0e3, 1.5e-3, 4e-5
    Cs = kp + ki / s + kd * s / (tau * s + 1)
    ref = control.sample_system(Cs, TS, method="tustin", prewarp_frequency=None if prewarp is None else 2 * np.pi * prewarp)
    c = pid(kp, ki, kd, TS, tau=tau, prewarp_hz=prewarp)
    assert np.allclose(c.freqresp(W), response(ref), rtol=1e-9)


def test_pid_backward_difference_and_lead_lag():
    kp, ki, kd, tau = 1.0, 500.0, 1e-4, 0.0
    c = pid(kp, ki, kd, TS, tau=tau, discretization="backward")
    z = control.tf([1.0, 0.0], [1.0], TS)
    sb = (z - 1) / (z * TS)
    assert np.allclose(c.freqresp(W), response(kp + ki / sb + kd * sb), rtol=1e-9)
    wz, wp, wi = 2 * np.pi * 300.0, 2 * np.pi * 3000.0, 2 * np.pi * 50.0
    ll = lead_lag(7.0, 300.0, 3000.0, TS, integral_hz=50.0, lag_zero_hz=100.0, lag_pole_hz=20.0)
    Cs = 7.0 * (1 + s / wz) / (1 + s / wp) * (1 + s / (2 * np.pi * 100.0)) / (1 + s / (2 * np.pi * 20.0)) * (1 + wi / s)
    assert np.allclose(ll.freqresp(W), response(control.sample_system(Cs, TS, method="tustin")), rtol=1e-8)


@pytest.mark.parametrize("fc,pm", [(500.0, 40.0), (800.0, 45.0), (1200.0, 35.0)])
def test_tune_pid_places_the_crossover_and_phase_margin_on_the_discrete_loop(fc, pm):
    A, B, C, D = modal_plant()
    P = control.ss(A, B, C, D, TS)
    notches = [notch(3200.0, 20.0, 1500.0, TS)]
    c = tune_pid(P, fc, pm, blocks=notches)
    z = np.exp(2j * np.pi * fc * TS)
    L = complex(control.evalfr(c.statespace, z) * control.evalfr(P, z))
    assert abs(L) == pytest.approx(1.0, rel=1e-9)
    assert 180.0 + np.angle(L, deg=True) == pytest.approx(pm, abs=1e-7)
    assert c.parameters["integral_hz"] == pytest.approx(fc / 10)
    assert len(c.blocks) == 1 and c.n_core == 2


def test_tune_pid_refuses_what_no_lead_can_do_and_bad_systems():
    A, B, C, D = modal_plant(delay=0.9)
    P = control.ss(A, B, C, D, TS)
    with pytest.raises(InfeasibleError, match="deg of lead at 800 Hz .* max_lead_deg = 10"):
        tune_pid(P, 800.0, 45.0, max_lead_deg=10.0)
    with pytest.raises(InputError, match="below the Nyquist"):
        tune_pid(P, 25000.0, 45.0)
    with pytest.raises(InputError, match="must be a discrete system"):
        tune_pid(control.tf([1.0], [1.0, 0.0, 0.0]), 100.0, 45.0)
    with pytest.raises(InputError, match="improper"):
        baseline_controller(control.tf([1.0, 0.0, 0.0], [1.0, -0.5], TS))
    with pytest.raises(InputError, match="tau > 0"):
        pid(1.0, 0.0, 1e-4, TS, tau=0.0)
    with pytest.raises(InputError, match="discretization must be"):
        pid(1.0, 0.0, 0.0, TS, discretization="zoh")
