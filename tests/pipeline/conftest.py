"""Shared designs of the pipeline tests (computed once per session)."""

from __future__ import annotations

import pytest

from dvsc import pipeline as P

#: Chapter 5 (Section 5.2, listing C.2): ts = 40 us, dlqe(A, diag([.05 0 0 0]), C, diag([1 0 0 0]), 1), H = A M,
#: w = logspace(1, 6, 700), alpha = -0.92, phi = dt = ts.
CH5_TS = 40e-6
CH5_ALPHA = -0.92
CH5_RHOS = (1e14, 1e16, 1e17)

#: The resonant example of examples/resonant_actuator.toml: rigid body + 3.2, 6.8, 15.5 kHz modes,
#: ts = 40 us, input delay 0.4 sample, target by crossover 1500 rad/s with noise at the input.
RESONANT_MODES = ((4.0e7, 0.0, 0.0), (1.2e7, 3200.0, 0.03), (0.8e7, 6800.0, 0.02), (1.0e7, 15500.0, 0.015))


@pytest.fixture(scope="session")
def ch5():
    plant = P.model_plant("disk-drive", ts=CH5_TS, tpi=17500, output_unit="in")
    omega = P.frequency_grid(CH5_TS, w_min=10, w_max=1e6, points=700)
    target = P.design_target(plant, G=[0.05, 0, 0, 0], Q=[1, 0, 0, 0], R=1, omega=omega)
    params = P.dvsc_parameters(alpha=CH5_ALPHA, dt=CH5_TS, phi=CH5_TS)
    designs = P.design_hyperplanes(plant, target.H, params.alpha, rhos=list(CH5_RHOS))
    analyses = tuple(P.analyse_hyperplane(plant, target, d, params.alpha, rho=r) for d, r in zip(designs, CH5_RHOS))
    return {"plant": plant, "omega": omega, "target": target, "params": params, "designs": designs,
            "analyses": analyses}


@pytest.fixture(scope="session")
def resonant():
    plant = P.plant_from_modes(RESONANT_MODES, ts=40e-6, input_delay=0.4, tpi=17500, output_unit="in")
    target = P.design_target(plant, method="crossover", crossover=1500.0, G="input")
    return {"plant": plant, "target": target, "diagnostics": P.plant_diagnostics(plant), "alpha": -0.9}
