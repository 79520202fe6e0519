"""Margins and peak |S| of the loops that are implemented, against an independent computation (issue 10.4).

The example's plant with the DVSC controller as implemented for each augmentation (none, bias,
disturbance-state) and with the PID + notch baseline: python-control assembles the loop broken at the
plant input and the closed loop; its response on a fine grid (numpy, 60000 points) gives every gain
and phase crossing and the peak of |S|, which dvsc must match (PM at the FIRST gain crossover, GM at
the first phase crossover above it, the peak refined so that the grid can only be below it). Then a
sharp peak (a mode of damping 0.001) that a 600-point grid misses by more than 0.01 dB and dvsc does
not; and the RRO per harmonic against the periodic steady state of the loop simulated in time.
"""

from __future__ import annotations

from pathlib import Path

import control
import numpy as np
import pytest

from dvsc.design.baseline import tune_pid
from dvsc.design.blocks import notch
from dvsc.models.disturbances import rro
from dvsc.pipeline import design_observer, plant_from_modes
from dvsc.pipeline import servo as SV
from dvsc.pipeline.servo_parts import ServoSetup
from dvsc.project import api

EXAMPLE = Path(__file__).resolve().parents[2] / "examples" / "resonant_drive.toml"
FINE = 60_000


@pytest.fixture(scope="module")
def example():
    chk, _ = api._check(EXAMPLE)
    omega = api._omega(chk.spec, chk.plant.ts)
    target = api._target(chk, omega)
    (an,), _ = api._designs(chk, target, omega, lambda s: None, chosen_only=True)
    return chk, target, an


def _controllers(example):
    chk, target, an = example
    p, ts = chk.plant, chk.plant.ts
    out = {}
    for aug, kw in (("none", {}), ("bias", {"disturbance_weight": 1e-12}),
                    ("disturbance-state", {"disturbance": control.ss([[-2 * np.pi * 200.0]], [[1.0]],
                                                                      [[2 * np.pi * 200.0]], [[0.0]]),
                                           "disturbance_weight": 1e-12})):
        ob = design_observer(p, target, augmentation=aug, **kw)
        out[aug] = SV.dvsc_controller(p, an.G, chk.parameters, ob, feedforward=aug != "none")
    out["baseline"] = tune_pid(p.statespace(), 1000.0, 40.0, blocks=[notch(3100, 20, 1500, ts), notch(5200, 15, 1500, ts)])
    return out


def _response(sys: control.StateSpace, w: np.ndarray) -> np.ndarray:
    """``sys(e^{j w ts})`` by batched LU solves of ``(zI - A) x = B`` (not dvsc.lti.freqresp)."""
    A, B, C, D = (np.asarray(m, float) for m in (sys.A, sys.B, sys.C, sys.D))
    z = np.exp(1j * w * sys.dt)
    out = np.empty(w.size, complex)
    n = A.shape[0]
    for i in range(0, w.size, 4000):
        zz = z[i:i + 4000]
        X = np.linalg.solve(zz[:, None, None] * np.eye(n) - A, np.broadcast_to(B, (zz.size, n, 1)))
        out[i:i + 4000] = (C @ X)[:, 0, 0] + D[0, 0]
    return out


def _independent(P: control.StateSpace, k) -> dict:
    """Loop at the plant input, closed-loop poles and crossings from python-control and a fine grid."""
    if isinstance(k, SV.ImplementedController):
        A, B, C, D = k.y_to_u
        K = control.ss(A, B, C, D, P.dt)  # u = K y
        L = -(K * P)
        cl = control.feedback(P, K, sign=+1)
    else:
        K = control.ss(k.A, k.B, k.C, k.D, P.dt)  # u = K (r - y)
        L = K * P
        cl = control.feedback(P * K, 1)
    nyq = np.pi / P.dt
    w = np.geomspace(nyq * 1e-4, nyq, FINE)
    Lw = _response(L, w)
    mag, ph = np.abs(Lw), np.angle(Lw, deg=True)
    gc = np.flatnonzero(np.diff(np.sign(mag - 1.0)))
    gains = []
    for i in gc:  # interpolate log|L| linearly in log w between the grid points
        t = -np.log(mag[i]) / (np.log(mag[i + 1]) - np.log(mag[i]))
        phase = ph[i] + t * (((ph[i + 1] - ph[i] + 180) % 360) - 180)
        gains.append((w[i] * (w[i + 1] / w[i]) ** t, 180.0 + ((phase + 180) % 360 - 180) if phase < 0 else phase - 180))
    im = Lw.imag
    pc = [i for i in np.flatnonzero(np.diff(np.sign(im))) if Lw.real[i] < 0 and Lw.real[i + 1] < 0]
    phases = []
    for i in pc:
        t = im[i] / (im[i] - im[i + 1])
        re = Lw.real[i] + t * (Lw.real[i + 1] - Lw.real[i])
        phases.append((w[i] + t * (w[i + 1] - w[i]), -20 * np.log10(abs(re))))
    S = 1.0 / np.abs(1.0 + Lw)
    return {"poles": control.poles(cl), "gains": gains, "phases": phases, "peak_db": 20 * np.log10(S.max())}


@pytest.mark.parametrize("which", ["none", "bias", "disturbance-state", "baseline"])
def test_margins_and_peak_match_python_control(example, which):
    chk = example[0]
    k = _controllers(example)[which]
    P = chk.plant.statespace()
    e = SV.evaluate_loop(chk.plant, k, ServoSetup(), name=which)
    ref = _independent(P, k)
    rad = float(np.max(np.abs(ref["poles"])))
    assert e.stable == (rad < 1.0)
    assert e.spectral_radius == pytest.approx(rad, rel=1e-9)
    if not e.stable:
        assert e.phase_margin_deg is None and e.gain_margin_db is None and e.peak_sensitivity_db is None
        return
    assert len(e.gain_crossings) == len(ref["gains"])
    w0, pm0 = ref["gains"][0]
    assert e.crossover_hz == pytest.approx(w0 / (2 * np.pi), rel=1e-4)
    assert e.phase_margin_deg == pytest.approx(pm0, abs=0.02)  # the FIRST gain crossover is the headline
    above = [(w, g) for w, g in ref["phases"] if w > w0]
    assert e.gain_margin_db == pytest.approx(above[0][1], abs=0.02)
    assert [round(h, -1) for h, _ in e.phase_crossings] == [round(w / (2 * np.pi), -1) for w, _ in ref["phases"]]
    # exact peak: never below the fine grid's maximum, and not above it by more than its resolution allows
    assert ref["peak_db"] - 1e-9 <= e.peak_sensitivity_db <= ref["peak_db"] + 0.05


def test_sharp_peak_that_a_fixed_grid_misses():
    """A mode of damping 0.001 above crossover: a 600-point grid misses the |S| peak, dvsc does not."""
    ts = 25e-6
    p = plant_from_modes([(1e9, 0, 0), (-1e7, 2600.0, 0.001)], ts=ts)  # an out-of-phase mode near crossover
    k = tune_pid(plant_from_modes([(1e9, 0, 0)], ts=ts).statespace(), 800.0, 40.0)  # tuned on the rigid body
    e = SV.evaluate_loop(p, k, ServoSetup(), name="PID")
    assert e.stable
    P = p.statespace()
    L = control.ss(k.A, k.B, k.C, k.D, ts) * P
    nyq = np.pi / ts
    coarse = 20 * np.log10(np.max(1 / np.abs(1 + _response(L, np.geomspace(nyq * 1e-4, nyq, 600)))))
    f0 = e.peak_sensitivity_hz
    w = 2 * np.pi * np.linspace(f0 * 0.995, f0 * 1.005, 200_001)  # dense around the peak: a step of 0.3 mHz
    dense = 20 * np.log10(np.max(1 / np.abs(1 + _response(L, w))))
    assert dense - coarse > 0.01  # the fixed grid misses it (here by more than 1 dB) ...
    assert abs(e.peak_sensitivity_db - dense) < 0.01  # ... dvsc finds it
    assert dense - coarse > 5.0


def test_rro_per_harmonic_against_the_periodic_steady_state(example):
    """Each harmonic's amplitude in the PES equals the one of the loop simulated to its periodic steady state."""
    chk = example[0]
    ks = _controllers(example)
    d = rro(125.0, [0.012, 0.006, 0.004, 0.003], [0.0, 40.0, 80.0, 120.0])
    setup = ServoSetup(disturbances=(d,))
    per = 320  # samples per revolution: 125 Hz at 40 kHz
    for which in ("bias", "baseline"):
        k = ks[which]
        e = SV.evaluate_loop(chk.plant, k, setup, name=which)
        loop = SV.loop_of(chk.plant, k, setup)
        A, b, c, dd = loop.channel("d_out", "pes")
        x = np.zeros(A.shape[0])
        n_rev = 400
        seq = d.sample(per * n_rev, chk.plant.ts)
        y = np.empty(seq.size)
        for i, v in enumerate(seq):
            y[i] = c[0] @ x + dd[0, 0] * v
            x = A @ x + b[:, 0] * v
        last = y[-per * 40:]
        X = np.fft.rfft(last) / last.size * 2
        amp = np.abs(X[[40 * h for h in (1, 2, 3, 4)]])
        np.testing.assert_allclose(e.pes.rro_amplitude, amp, rtol=1e-6)
        assert e.rms_rro == pytest.approx(np.sqrt(np.sum(amp ** 2) / 2), rel=1e-6)


def test_exact_subsample_plant_against_fine_steps():
    """Input samples at 2x the rate through a 0.4-sample delay: the model equals stepping the continuous plant."""
    from dvsc.lti import c2d
    from dvsc.pipeline.servo_subsample import subsample_plant

    ts = 1e-3
    p = plant_from_modes([(1.0, 0, 0), (0.4, 150.0, 0.05)], ts=ts, input_delay=0.4)
    s = subsample_plant(p, 2)
    Ac, Bc = p.continuous.A, p.continuous.B
    Phi, Gam = c2d(Ac, Bc, ts / 10)  # the delay (0.4 ts) and the sub-periods (0.5 ts) fall on 0.1 ts steps
    rng = np.random.default_rng(0)
    u, d = rng.standard_normal(30), rng.standard_normal((30, 2))
    x = np.zeros(Ac.shape[0])
    z = np.zeros(s.A.shape[0])
    for k in range(30):
        for j in range(10):  # continuous input on step j: u delayed by 0.4 ts, d_j held on halves, delayed too
            t = j / 10
            uk = u[k - 1] if t < 0.4 else u[k]
            src = t - 0.4
            dk = d[k - 1, int((src + 1) // 0.5)] if src < 0 else d[k, int(src // 0.5 + 1e-9)]
            x = Phi @ x + Gam[:, 0] * (0.0 if k == 0 and t < 0.4 else uk) + Gam[:, 0] * (0.0 if k == 0 and src < 0 else dk)
        z = s.A @ z + s.B[:, 0] * u[k] + s.B_sub.T @ d[k]
        np.testing.assert_allclose(z[:Ac.shape[0]], x, rtol=1e-12, atol=1e-12 * np.max(np.abs(x)))
