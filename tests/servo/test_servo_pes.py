"""Analytic 3-sigma PES (issue 10.3) against simulation, sinusoidal steady state and frequency integration.

The simulations here are this file's own: the closed loop augmented with the
noise shaping states, driven by seeded unit white noise and the RRO sinusoids,
run by modal first-order recursions (servo_helpers.simulate_lti).
"""

from __future__ import annotations

import control
import numpy as np
import pytest
from servo_helpers import TS, dvsc_design, kalman_gain, modal_plant, simulate_lti

from dvsc.analysis.pes import pes_analysis, three_sigma_pes
from dvsc.analysis.servo import EXOGENOUS, servo_loop
from dvsc.design.baseline import pid, tune_pid
from dvsc.design.blocks import notch
from dvsc.design.implemented import augmented_model, implemented_controller, kalman_weights
from dvsc.errors import InputError
from dvsc.models.disturbances import force_noise, nrro, nrro_psd, rro, sensor_noise

A, B, C, D = modal_plant()
P = control.ss(A, B, C, D, TS)
G, ALPHA, _F = dvsc_design(A, B, C)
FLUTTER = control.tf([(2 * np.pi * 1500.0) ** 2], [1.0, 2 * 0.05 * 2 * np.pi * 1500.0, (2 * np.pi * 1500.0) ** 2])
DIST = (
    rro(120.0, [0.04, 0.015, 0.01], [0.0, 40.0, -75.0], orders=[1, 2, 5]),
    nrro(FLUTTER, rms=0.02, name="flutter"),
    nrro(control.tf([2 * np.pi * 300.0], [1.0, 2 * np.pi * 300.0]), rms=0.015, name="NRRO low"),
    sensor_noise(0.008),
    force_noise(2e-3),
)


def dvsc_bias():
    Aa, Ba, Ca, _, _ = augmented_model(A, B, C, "bias")
    n = A.shape[0]
    Gn = np.zeros((n + 1, 2))
    Gn[:n, 0], Gn[n, 1] = B[:, 0], 1.0
    w = kalman_weights(P, DIST)
    H = kalman_gain(Aa, Ca, Gn, np.diag([w.Q[0, 0], 1e-8]), w.R)
    return implemented_controller(P, G, K=1 - ALPHA, phi=1.0, H=H, augmentation="bias")


def pid_notch():
    return tune_pid(P, 800.0, 45.0, blocks=[notch(3200.0, 20.0, 1500.0, TS)])


def simulate(loop, outputs, N, seed):
    """Sample records of ``outputs`` under the loop's disturbances (random part seeded, RRO deterministic)."""
    rng = np.random.default_rng(seed)
    cols = {"input": EXOGENOUS.index("d_in"), "output": EXOGENOUS.index("d_out"), "sensor": EXOGENOUS.index("n")}
    rows = [loop.outputs.index(o) for o in outputs]
    blocksA, blocksB, blocksC, blocksD, drive, W = [loop.A], [], [loop.C[rows]], [], [], []
    n = loop.A.shape[0]
    Aaug, Baug, Caug, Daug = loop.A.copy(), np.zeros((n, 0)), loop.C[rows].copy(), np.zeros((len(rows), 0))
    det = np.zeros((N, len(EXOGENOUS)))
    t = np.arange(N) * TS
    for d in loop.disturbances:
        c = cols[d.where]
        if d.kind == "harmonic":
            det[:, c] += d.sample(N, TS)
            continue
        m = d.discrete(TS)
        q, r = m.A.shape[0], m.B.shape[1]
        nA = Aaug.shape[0]
        Aaug = np.block([[Aaug, np.zeros((nA, q))], [np.zeros((q, nA)), m.A]])
        Aaug[:n, nA:] = loop.B[:, [c]] @ m.C
        Baug = np.block([[Baug, np.vstack([loop.B[:, [c]] @ m.D, np.zeros((nA - n, r))])],
                         [np.zeros((q, Baug.shape[1])), m.B]])
        Caug = np.hstack([Caug, loop.D[rows][:, [c]] @ m.C])
        Daug = np.hstack([Daug, loop.D[rows][:, [c]] @ m.D])
    w = rng.standard_normal((N, Baug.shape[1]))
    # deterministic RRO through the loop's own inputs, appended as extra input columns
    Bfull = np.hstack([Baug, np.vstack([loop.B, np.zeros((Aaug.shape[0] - n, len(EXOGENOUS)))])])
    Dfull = np.hstack([Daug, loop.D[rows]])
    return simulate_lti(Aaug, Bfull, Caug, Dfull, np.hstack([w, det]))


@pytest.mark.parametrize("which", ["dvsc-bias", "pid+notch"])
def test_analytic_three_sigma_matches_a_long_simulation_within_2_percent(which):
    ctrl = dvsc_bias() if which == "dvsc-bias" else pid_notch()
    loop = servo_loop(P, ctrl, disturbances=DIST)
    res = pes_analysis(loop, track_pitch=1.0, spectrum=False)
    outs = ["pes", "off_track"] + (["S"] if "S" in loop.outputs else [])
    N, skip = 2**20, 20000
    y = simulate(loop, outs, N + skip, seed=11)[skip:]
    assert 3 * np.std(y[:, 0]) == pytest.approx(res.three_sigma, rel=0.02)
    assert 3 * np.std(y[:, 1]) == pytest.approx(three_sigma_pes(loop, output="off_track"), rel=0.02)
    if "S" in loop.outputs:
        assert np.std(y[:, 2]) == pytest.approx(res.sigma_S, rel=0.02)
    assert res.three_sigma_percent == pytest.approx(100 * res.three_sigma)
    assert sum(s.fraction for s in res.shares) == pytest.approx(1.0)


def test_rro_through_the_loop_equals_the_sinusoidal_steady_state():
    loop = servo_loop(P, dvsc_bias(), disturbances=DIST[:1])
    res = pes_analysis(loop, spectrum=False)
    N = 60000
    y = simulate(loop, ["pes"], N, seed=0)[:, 0]
    t = np.arange(N) * TS
    tail = slice(N - 20000, N)
    cols = []
    for f in DIST[0].frequencies_hz:
        cols += [np.sin(2 * np.pi * f * t[tail]), np.cos(2 * np.pi * f * t[tail])]
    coef, *_ = np.linalg.lstsq(np.column_stack(cols), y[tail], rcond=None)
    amp = np.hypot(coef[0::2], coef[1::2])
    phase = np.degrees(np.arctan2(coef[1::2], coef[0::2]))
    assert np.allclose(amp, res.rro_amplitude, rtol=1e-6)
    assert np.allclose(np.remainder(phase - res.rro_phase_deg + 180, 360) - 180, 0.0, atol=1e-4)
    assert res.rms_rro == pytest.approx(np.sqrt(np.sum(amp**2) / 2), rel=1e-6)


def test_psd_table_integration_equals_the_lyapunov_value():
    loop = servo_loop(P, pid_notch())
    flutter = DIST[1]
    f = np.linspace(0.0, 0.5 / TS, 20001)
    table = nrro_psd(f, flutter.discrete(TS).psd(f), name="flutter table")
    exact = pes_analysis(loop, [flutter], spectrum=False).three_sigma
    integ = pes_analysis(loop, [table], spectrum=False).three_sigma
    assert integ == pytest.approx(exact, rel=2e-3)


def test_spectrum_and_cumulative_three_sigma_end_at_the_analytic_value():
    loop = servo_loop(P, dvsc_bias(), disturbances=DIST)
    res = pes_analysis(loop, tpi=1.0)
    assert res.spectrum_ratio == pytest.approx(1.0, abs=2e-3)
    assert res.cumulative_three_sigma[-1] == pytest.approx(res.three_sigma, rel=1e-3)
    assert np.all(np.diff(res.cumulative_three_sigma) >= 0)
    assert res.psd.shape == res.freq_hz.shape and np.all(res.psd >= 0)
    assert sorted(res.psd_by_source) == sorted(d.name for d in DIST if d.random)
    lin = pes_analysis(loop, combine="linear", spectrum=False)
    assert lin.three_sigma == pytest.approx(3 * (res.rms_rro + res.sigma_nrro))
    assert "3-sigma pes" in res.summary()


def test_unstable_loop_has_no_pes_and_says_so():
    loop = servo_loop(P, pid(-5.0, 0.0, 0.0, TS), disturbances=[sensor_noise(0.01)])
    res = pes_analysis(loop)
    assert not res.stable and res.three_sigma == float("inf")
    assert res.summary().startswith("closed loop UNSTABLE")


def test_bad_pes_requests_are_refused():
    loop = servo_loop(P, pid_notch())
    with pytest.raises(InputError, match="at or above the Nyquist"):
        pes_analysis(loop, [rro(120.0, [0.1], orders=[170])])
    with pytest.raises(InputError, match="output must be 'pes' or 'off_track'"):
        pes_analysis(loop, [sensor_noise(0.01)], output="position")
    with pytest.raises(InputError, match="give track_pitch or tpi"):
        pes_analysis(loop, [sensor_noise(0.01)], track_pitch=1.0, tpi=2.0)
    with pytest.raises(InputError, match="must be a ServoLoop"):
        pes_analysis(P, [sensor_noise(0.01)])
