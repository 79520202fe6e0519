"""Shared fixtures of the dual-stage tests: the example plant, its disturbances, a baseline and a DVSC design."""

from __future__ import annotations

import pytest

from dvsc.models.disturbances import force_noise, nrro_psd, rro, sensor_noise
from dvsc.models.dual_stage import example_dual_stage
from dvsc.pipeline.servo_parts import ServoSetup

FLUTTER_HZ = [0, 200, 500, 700, 850, 1100, 1300, 1600, 2000, 4000, 8000, 20000]
FLUTTER_PSD = [2e-10, 2e-10, 3e-10, 1.2e-9, 4e-10, 1e-9, 4e-10, 6e-10, 1.5e-10, 5e-11, 2e-11, 1e-11]


@pytest.fixture(scope="session")
def plant():
    return example_dual_stage()


@pytest.fixture(scope="session")
def setup():
    dist = (rro(125.0, [0.012, 0.006, 0.004, 0.003, 0.002, 0.0015], [0, 40, 80, 120, 160, 200]),
            nrro_psd(FLUTTER_HZ, FLUTTER_PSD, name="disk flutter"), sensor_noise(0.0012), force_noise(1.5e-4))
    return ServoSetup(disturbances=dist, track_pitch=0.1, seed=1, unit="um")


@pytest.fixture(scope="session")
def baseline(plant):
    from dvsc.design.dual_baseline import tune_dual_baseline

    return tune_dual_baseline(plant, vcm_crossover_hz=1000.0, pzt_crossover_hz=3000.0)


@pytest.fixture(scope="session")
def dvsc_design(plant, setup):
    from dvsc.pipeline.dual import design_dual_dvsc, dual_target

    return design_dual_dvsc(plant, dual_target(plant, crossover_hz=2000.0), setup=setup, alphas=(-0.5, -0.6),
                            rho=1e6, pzt_weight=1.0)
