"""Analytic and simulated 3-sigma PES agree (issue 10.3), disturbance by disturbance and all together.

A drive-like loop (rigid body + one mode, 0.4-sample delay, 25 us) with a tuned PID + notch and the
DVSC design of the same plant; each disturbance kind alone and all of them together, simulated for
2^17 scored steps (DVSC with its full nonlinear law), must agree with the analytic 3-sigma within 2 %.
"""

from __future__ import annotations

import dataclasses

import control
import numpy as np
import pytest

from dvsc.design.baseline import tune_pid
from dvsc.design.blocks import notch
from dvsc.models.disturbances import force_noise, nrro, nrro_psd, rro, sensor_noise
from dvsc.pipeline import design_observer, design_target, dvsc_parameters, design_hyperplanes, plant_from_modes
from dvsc.pipeline import servo as SV
from dvsc.pipeline.servo_parts import SampleSeries, ServoSetup

TS = 25e-6
AGREEMENT = 0.02
STEPS = 1 << 17


@pytest.fixture(scope="module")
def loop_parts():
    p = plant_from_modes([(1e9, 0, 0), (2e8, 3100, 0.02)], ts=TS, input_delay=0.4)
    t = design_target(p, G="input", Q=4e-8, R=4e-6)
    prm = dvsc_parameters(alpha=-0.5, dt=TS, phi=1.0)
    (d,) = design_hyperplanes(p, t.H, prm.alpha, rhos=[1e6])
    ob = design_observer(p, t, augmentation="bias", disturbance_weight=1e-12)
    base = tune_pid(p.statespace(), 800.0, 40.0, blocks=[notch(3100.0, 20.0, 1500.0, TS)])
    return p, d, prm, ob, base


def _rng_record(n: int, seed: int) -> np.ndarray:
    return np.random.default_rng(seed).standard_normal(n)


KINDS = {
    "rro": lambda: dict(disturbances=(rro(125.0, [0.01, 0.005, 0.003], [0.0, 30.0, 60.0]),)),
    "psd": lambda: dict(disturbances=(nrro_psd([0.0, 500.0, 800.0, 1200.0, 20000.0],
                                               [1e-9, 1e-9, 8e-9, 1e-9, 1e-10]),)),
    "nrro filter": lambda: dict(disturbances=(nrro(control.tf([(2 * np.pi * 900) ** 2],
                                                             [1, 2 * 0.05 * 2 * np.pi * 900, (2 * np.pi * 900) ** 2]),
                                                   rms=0.004),)),
    "sensor": lambda: dict(disturbances=(sensor_noise(0.002),)),
    "force": lambda: dict(disturbances=(force_noise(2e-4),)),
    "shaped force": lambda: dict(disturbances=(force_noise(filter=control.tf([1.0], [1 / 3000.0, 1.0]), rms=3e-4),)),
    "output samples x2": lambda: dict(samples=(SampleSeries("rec", 0.003 * _rng_record(2 * (STEPS + 4096), 1), 2,
                                                            "output"),)),
    "input samples x3 periodic": lambda: dict(samples=(SampleSeries(
        "torque", 2e-4 * np.sin(2 * np.pi * np.arange(960) / 960 * 3) + 1e-4 * _rng_record(960, 2), 3, "input",
        True),)),
}


@pytest.mark.parametrize("kind", list(KINDS))
def test_analytic_and_simulated_three_sigma_agree(loop_parts, kind):
    p, d, prm, ob, base = loop_parts
    setup = ServoSetup(**KINDS[kind](), track_pitch=0.1, simulate_steps=STEPS, transient_steps=4096, seed=3)
    k = SV.dvsc_controller(p, d.G, prm, ob, feedforward=True, setup=setup)
    fam = SV.evaluate_family([("nominal", p)], {"DVSC": k, "PID": base}, setup)
    for c in ("DVSC", "PID"):
        e = fam.row(c, "nominal")
        assert e.stable and e.three_sigma > 0
        assert abs(e.agreement) < AGREEMENT, (kind, c, e.three_sigma, e.simulated_three_sigma)
    if kind in ("sensor", "force"):  # white noise: the simulation sees exactly the variance of the model
        assert fam.row("DVSC", "nominal").fraction_outside == 0.0


def test_everything_together_and_coherent_records(loop_parts):
    """RRO and a periodic record at the same spindle harmonics add coherently: the joint variance is used."""
    p, d, prm, ob, base = loop_parts
    per = 320  # 125 Hz spindle at 40 kHz
    rec = 2e-4 * np.sin(2 * np.pi * np.arange(2 * per) / (2 * per) + 0.3)  # the first harmonic, at the input
    setup = ServoSetup(disturbances=(rro(125.0, [0.01, 0.004]), nrro_psd([0.0, 2000.0, 20000.0], [2e-10, 2e-10, 0.0]),
                                     sensor_noise(0.0015), force_noise(1.5e-4)),
                       samples=(SampleSeries("torque", rec, 2, "input", True),), track_pitch=0.1,
                       simulate_steps=STEPS, transient_steps=4096, seed=5)
    k = SV.dvsc_controller(p, d.G, prm, ob, feedforward=True, setup=setup)
    fam = SV.evaluate_family([("nominal", p)], {"DVSC": k, "PID": base}, setup)
    for c in ("DVSC", "PID"):
        e = fam.row(c, "nominal")
        assert abs(e.agreement) < AGREEMENT, (c, e.three_sigma, e.simulated_three_sigma)
        rro_alone = next(s["variance"] for s in e.shares if s["name"] == "RRO")
        rec_alone = next(s["variance"] for s in e.shares if s["name"] == "torque")
        assert abs(e.rms_recorded ** 2 - (rro_alone + rec_alone)) > 1e-3 * e.rms_recorded ** 2  # coherent, not summed
    naive = dataclasses.replace(fam.row("PID", "nominal"))
    assert naive.three_sigma_percent == pytest.approx(100 * naive.three_sigma / 0.1)
