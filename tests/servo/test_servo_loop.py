"""The assembled servo loop (issue 10.4): margins, peak |S| and poles against independent python-control computations.

Independent reference: python-control builds the loop from the controller's own
matrices (``L = -K_yu P`` with ``control.series``; ``S = control.feedback(1, L)``;
the closed loop with ``control.interconnect``), evaluates it on a fine grid with
``control.frequency_response``, and the crossings are interpolated here with
numpy. dvsc's figures come from :func:`dvsc.analysis.servo.loop_margins`.
"""

from __future__ import annotations

import warnings

import control
import numpy as np
import pytest
import scipy.optimize
from hypothesis import HealthCheck, assume, given, settings
from hypothesis import strategies as st
from servo_helpers import TS, dvsc_design, kalman_gain, modal_plant, simulate_lti

from dvsc.analysis.servo import loop_functions, loop_margins, servo_loop
from dvsc.design.baseline import tune_pid
from dvsc.design.blocks import notch
from dvsc.design.implemented import augmented_model, implemented_controller, kalman_weights
from dvsc.design.ltr import compensator
from dvsc.errors import InfeasibleError
from dvsc.models.disturbances import force_noise, sensor_noise

A, B, C, D = modal_plant()
P = control.ss(A, B, C, D, TS)
G, ALPHA, F = dvsc_design(A, B, C)
N_X = A.shape[0]
DIST = (np.array([[0.95]]), np.array([[1.0]]), np.array([[2e-3]]))
WEIGHTS = kalman_weights(P, [force_noise(1e-3), sensor_noise(0.01)])


def dvsc_controller(aug: str, *, plant=(A, B, C), design=(G, ALPHA)):
    Ad, Bd, Cd = plant
    g, alpha = design
    Aa, Ba, Ca, _, _ = augmented_model(Ad, Bd, Cd, aug, DIST if aug == "disturbance-state" else None)
    na, n = Aa.shape[0], Ad.shape[0]
    Gn = np.zeros((na, 1 + na - n))
    Gn[:n, 0] = Bd[:, 0]
    Gn[n:, 1:] = np.eye(na - n)
    q = np.diag([WEIGHTS.Q[0, 0]] + [1e-8] * (na - n))
    H = kalman_gain(Aa, Ca, Gn, q, WEIGHTS.R)
    return implemented_controller((Ad, Bd, Cd), g, K=1 - alpha, phi=1.0, H=H, augmentation=aug, ts=TS,
                                  disturbance_model=DIST if aug == "disturbance-state" else None)


def pid_notch():
    return tune_pid(P, 800.0, 45.0, blocks=[notch(3200.0, 20.0, 1500.0, TS), notch(12400.0, 10.0, 2500.0, TS)])


def reference_loop(controller):
    """(L, S) built by python-control from the controller's matrices."""
    if hasattr(controller, "law"):
        K = control.ss(controller.A, controller.B[:, :1], controller.C[:1], controller.D[:1, :1], TS)
        L = control.series(P, -K)  # u = K y: negative-feedback loop -K P
    else:
        L = control.series(P, controller.statespace)  # u = K e, e = -y
    one = control.ss(np.zeros((0, 0)), np.zeros((0, 1)), np.zeros((1, 0)), [[1.0]], TS)
    return L, control.feedback(one, L)


def interpolated_margins(w, Lw):
    """First gain crossover (PM there), first phase crossover above it (GM there), by interpolation in log w."""
    lw, mag = np.log(w), np.log(np.abs(Lw))
    k = np.flatnonzero(np.sign(mag[:-1]) != np.sign(mag[1:]))[0]
    t = mag[k] / (mag[k] - mag[k + 1])
    wc = np.exp(lw[k] + t * (lw[k + 1] - lw[k]))
    ph = np.unwrap(np.angle(Lw))
    pm = np.degrees(np.remainder(ph[k] + t * (ph[k + 1] - ph[k]), 2 * np.pi)) - 180.0
    im = Lw.imag
    j = [i for i in np.flatnonzero(np.sign(im[:-1]) != np.sign(im[1:])) if w[i] > wc and Lw[i].real < 0][0]
    s = im[j] / (im[j] - im[j + 1])
    re = Lw[j].real + s * (Lw[j + 1].real - Lw[j].real)
    return wc, pm, -20 * np.log10(abs(re))


@pytest.mark.parametrize("which", ["none", "bias", "disturbance-state", "pid+notch"])
def test_margins_and_peak_sensitivity_match_python_control(which):
    ctrl = pid_notch() if which == "pid+notch" else dvsc_controller(which)
    loop = servo_loop(P, ctrl)
    m = loop_margins(loop)
    assert m.stable and loop.stable
    L, S = reference_loop(ctrl)
    w = np.logspace(2.5, np.log10(np.pi / TS), 30000)
    Lw = control.frequency_response(L, w).complex.ravel()
    wc, pm, gm = interpolated_margins(w, Lw)
    assert m.wcp == pytest.approx(wc, rel=1e-6)
    assert m.pm == pytest.approx(pm, abs=1e-3)
    assert m.gm_db == pytest.approx(gm, abs=1e-3)
    # peak |S|: python-control's feedback(1, L) on the grid, then a fine local grid around its maximum
    Sw = np.abs(control.frequency_response(S, w).complex.ravel())
    i = int(np.argmax(Sw))
    wf = np.linspace(w[i - 2], w[i + 2], 4001)
    peak = np.max(np.abs(control.frequency_response(S, wf).complex.ravel()))
    assert 20 * np.log10(m.peak_sensitivity) == pytest.approx(20 * np.log10(peak), abs=0.01)
    assert m.peak_sensitivity >= peak * (1 - 1e-9)
    # the loop functions agree with python-control's S and with S (1 + L) = 1
    lf = loop_functions(loop, omega=w[::997])
    assert np.allclose(lf.S, control.frequency_response(S, w[::997]).complex.ravel(), rtol=1e-8)
    assert np.allclose(lf.L, Lw[::997], rtol=1e-8)


def test_sharp_peak_missed_by_a_600_point_grid_is_found():
    """A mode of damping 0.001: the closed-loop resonance is narrower than a 600-point grid's spacing."""
    Ad, Bd, Cd, Dd = modal_plant(modes=((3200.0, 0.02, 0.30), (5500.0, 0.001, 0.05)))
    Pd = control.ss(Ad, Bd, Cd, Dd, TS)
    ctrl = tune_pid(Pd, 700.0, 45.0, blocks=[notch(3200.0, 20.0, 1500.0, TS)])
    loop = servo_loop(Pd, ctrl)
    m = loop_margins(loop)
    one = control.ss(np.zeros((0, 0)), np.zeros((0, 1)), np.zeros((1, 0)), [[1.0]], TS)
    S = control.feedback(one, control.series(Pd, ctrl.statespace))
    coarse = np.max(np.abs(control.frequency_response(S, np.logspace(1, np.log10(np.pi / TS), 600)).complex))
    wf = np.linspace(2 * np.pi * 5450.0, 2 * np.pi * 5550.0, 20001)  # 0.005 Hz apart; the resonance is ~5 Hz wide
    fine = np.max(np.abs(control.frequency_response(S, wf).complex))
    assert 20 * np.log10(fine / coarse) > 0.5  # the fixed grid misses the peak ...
    assert 20 * np.log10(m.peak_sensitivity) == pytest.approx(20 * np.log10(fine), abs=0.01)  # ... dvsc does not
    assert abs(m.w_peak_sensitivity / (2 * np.pi) - 5500.0) < 50.0


def test_the_analysed_loop_is_the_simulated_loop_with_bias_feedforward():
    """Issue 10.4's bug: with augmentation = bias the old margins described the plant-only loop.

    dvsc.simulate's reference loop (bias observer, feedforward u = u_c - d_hat, eq. 2.33 inside the
    layer) and the assembled loop give the same output to rounding; the plant-only compensator
    F (zI - A + BF + HC)^-1 H that the old design margins used is a different loop.
    """
    from dvsc.simulate import DvscController, Observer, simulate_obdvsc

    ctrl = dvsc_controller("bias")
    loop = servo_loop(P, ctrl)
    rng = np.random.default_rng(5)
    N = 3000
    d, v = rng.standard_normal(N) * 1e-3, rng.standard_normal(N) * 1e-2
    sim = simulate_obdvsc((A, B[:, 0], C[0]), Observer.bias(A, B, C, ctrl.observer.H),
                          DvscController(A, B[:, 0], G, 1e6 * (1 - ALPHA), 1e6), n_steps=N, ts=TS,
                          disturbance=d, sensor_noise=v, feedforward=True, method="reference")
    i_y = loop.outputs.index("position")
    w = np.column_stack([np.zeros(N), d, np.zeros(N), v])
    y = simulate_lti(loop.A, loop.B, loop.C[[i_y]], loop.D[[i_y]], w)[:, 0]
    assert np.max(np.abs(y - sim.y)) <= 1e-9 * np.max(np.abs(sim.y))
    # the plant-only loop of the old design margins: same F, the target filter's plant-only gain
    H_plant = kalman_gain(A, C, WEIGHTS.G, WEIGHTS.Q, WEIGHTS.R)
    old = loop_margins(servo_loop(P, compensator(A, B, C, F, H_plant[:, None], dt=TS)))  # u = -K y: a baseline
    new = loop_margins(loop)
    assert abs(old.pm - new.pm) > 1.0 or abs(old.gm_db - new.gm_db) > 0.5


def _ic_poles(plant, ctrl):
    """Closed-loop poles from python-control's interconnect of named blocks (independent wiring)."""
    Ps = control.ss(*plant, TS, inputs=["up"], outputs=["y"], name="P")
    sum_u = control.summing_junction(inputs=["u", "d_in"], output="up", name="su")
    sum_y = control.summing_junction(inputs=["y", "d_out", "n"], output="ym", name="sy")
    if hasattr(ctrl, "law"):
        names = ["ym", "r"][: ctrl.B.shape[1]]
        Ks = control.ss(ctrl.A, ctrl.B, ctrl.C, ctrl.D, TS, inputs=names, outputs=list(ctrl.outputs), name="K")
        parts = [Ps, Ks, sum_u, sum_y]
    else:
        Ks = control.ss(ctrl.A, ctrl.B, ctrl.C, ctrl.D, TS, inputs=["e"], outputs=["u"], name="K")
        parts = [Ps, Ks, sum_u, sum_y, control.summing_junction(inputs=["r", "-ym"], output="e", name="se")]
    uses_r = not hasattr(ctrl, "law") or ctrl.B.shape[1] > 1
    with warnings.catch_warnings():  # the S / d_hat outputs are not wired anywhere: python-control says so
        warnings.simplefilter("ignore", UserWarning)
        cl = control.interconnect(parts, inputs=(["r"] if uses_r else []) + ["d_in", "d_out", "n"],
                                  outputs=["y", "u"])
    A_ic = np.asarray(cl.A)
    return np.linalg.eigvals(A_ic), A_ic


gain_st = st.one_of(st.floats(-0.3, -0.02), st.floats(0.02, 0.3))  # a mode of gain 0 is uncontrollable
modes_st = st.lists(st.tuples(st.floats(2000.0, 25000.0), st.floats(0.005, 0.05), gain_st), min_size=0, max_size=3)


@settings(max_examples=40, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(modes=modes_st, delay=st.one_of(st.just(0.0), st.floats(0.01, 0.9)), kind=st.sampled_from(["pid", "none", "bias", "disturbance-state"]),
       fc=st.floats(300.0, 1500.0), alpha=st.floats(-0.8, 0.8))
def test_assembled_poles_equal_an_independent_interconnection(modes, delay, kind, fc, alpha):
    Ad, Bd, Cd, Dd = modal_plant(modes=tuple(modes), delay=delay)
    if kind == "pid":
        try:
            ctrl = tune_pid(control.ss(Ad, Bd, Cd, Dd, TS), fc, 40.0)
        except InfeasibleError:
            assume(False)
    else:
        g, a, _ = dvsc_design(Ad, Bd, Cd, rho=1e4, alpha=alpha)
        ctrl = dvsc_controller(kind, plant=(Ad, Bd, Cd), design=(g, a))
    loop = servo_loop((Ad, Bd, Cd, Dd), ctrl, ts=TS)
    got, (want, A_ic) = loop.poles, _ic_poles((Ad, Bd, Cd, Dd), ctrl)
    assert got.size == want.size
    cost = np.abs(got[:, None] - want[None, :])
    r, c = scipy.optimize.linear_sum_assignment(cost)
    # eigenvalues of a (near) multiple pole split like eps^(1/k): match loosely, then check each pole
    # of one loop is an eigenvalue of the other's state matrix to rounding (backward error)
    assert np.max(cost[r, c]) < 1e-5
    for lam, M in [(x, A_ic) for x in got] + [(x, loop.A) for x in want]:
        smin = np.linalg.svd(M - lam * np.eye(M.shape[0]), compute_uv=False)[-1]
        assert smin <= 1e-10 * np.linalg.norm(M, 2)


def test_bias_feedforward_is_integral_action_and_outside_blocks_equal_inside_ones():
    """Issue 11.3: the bias estimator with feedforward rejects a constant input disturbance (zero static PES)."""
    for aug, integral in (("none", False), ("bias", True)):
        g = np.abs(servo_loop(P, dvsc_controller(aug)).freqresp("d_in", "pes", [0.0, 1.0]))
        if integral:  # static gain 0 and a zero at z = 1: |T| grows like w
            assert g[0] < 1e-12 * g[1] and 0 < g[1] < 1e-2
        else:
            assert g[0] == pytest.approx(g[1], rel=1e-6) and g[0] > 1.0
    notches = [notch(3200.0, 20.0, 1500.0, TS)]
    inside = servo_loop(P, tune_pid(P, 800.0, 45.0, blocks=notches))
    core = tune_pid(P, 800.0, 45.0, blocks=notches)
    from dvsc.design.baseline import pid

    bare = pid(core.parameters["kp"], core.parameters["ki"], core.parameters["kd"], TS, tau=core.parameters["tau"],
               prewarp_hz=core.parameters["prewarp_hz"])
    outside = servo_loop(P, bare, input_blocks=notches)
    wgrid = np.logspace(2, 5, 50)
    assert np.allclose(inside.freqresp("d_out", "pes", wgrid), outside.freqresp("d_out", "pes", wgrid), rtol=1e-9)
    assert loop_margins(inside).pm == pytest.approx(loop_margins(outside).pm, abs=1e-9)
