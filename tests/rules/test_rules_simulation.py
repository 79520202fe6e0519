"""Issue 11, "Done when" 1: phi = "auto" + integral action + auto-rho, checked against simulation.

On the resonant demo drive (pivot mode at 90 Hz, six flexible modes, RRO,
NRRO, sensor and force noise), on the RHP-zero drive (continuous zero at
+2 pi 4 kHz) and on the servo-loop issue's resonant example
(``examples/resonant_drive.toml``: rigid body + 7 modes, RRO, a flutter PSD
table, sensor and force noise; its recorded torque has no analytic model and
is left out), the rules' design is simulated with the full nonlinear DVSC law
(:func:`dvsc.simulate.simulate_obdvsc`, error loop):

* a one-track (one-pitch) step with a constant force on the plant input
  settles, with zero static error (integral action), where the design without
  integral action keeps a static error (the pivot's spring and the force);
* a long noisy run (2e5 steps, 5 s of the drive) with the disturbance
  models' own sample sequences keeps ``S`` inside the layer for the stated
  fraction of the time (4 sigma: 99.994 %), and the simulated standard
  deviation of ``S`` matches the analytic ``sigma_S`` (discrete Lyapunov).
"""

from __future__ import annotations

import numpy as np
import pytest
from rules_helpers import drive_design, file_design, noise_samples, rhp_design, simulate_design

from dvsc.pipeline.rules import DEFAULT_LAYER_SIGMAS, probability_of_sigmas

#: Steps of the long noisy run, and the transient dropped at its start (the noise models start at rest).
N_LONG = 200_000
SKIP = N_LONG // 10
#: Relative agreement of the simulated std(S) with the analytic sigma_S: 1.8e5 correlated samples
#: estimate a standard deviation to ~0.5 %; 2 % leaves room for the nonlinear law's rare excursions.
SIGMA_RTOL = 0.02
#: Excursions outside a 4-sigma layer come in clusters of a few samples; 1.8e5 samples expect ~11 of them.
#: The simulated outside fraction must stay below this multiple of the predicted one.
OUTSIDE_FACTOR = 4.0
#: Zero static error: below this fraction of the step after the settling window ...
STATIC_TOL = 2e-3
#: ... where the design without integral action keeps more than this.
NO_INTEGRAL_MIN = 1e-2

CASES = {"resonant drive": drive_design, "rhp-zero drive": rhp_design, "resonant_drive.toml": file_design}


def _bias(problem):
    """A constant force: 3 standard deviations of the force noise."""
    s = noise_samples(problem.disturbances, 4000, problem.plant.ts, seed=1)["input"]
    return 3.0 * float(np.std(s))


@pytest.mark.slow
@pytest.mark.parametrize("case", sorted(CASES))
def test_step_settles_with_zero_static_error(case):
    d, r = CASES[case]()
    assert r.parameters.given == ("alpha", "dt", "phi") and r.integral is not None
    n = int(round(0.04 / d.plant.ts))
    sim = simulate_design(d, r, n_steps=n, setpoint=d.track_pitch, bias=_bias(d))
    assert np.isfinite(sim.settling_time())
    tail = np.abs(sim.error[-n // 10:]) / d.track_pitch
    assert float(np.max(tail)) < STATIC_TOL, (case, float(np.max(tail)))


@pytest.mark.slow
def test_without_integral_action_the_pivot_leaves_a_static_error():
    d, r = drive_design(integral=False)
    n = int(round(0.04 / d.plant.ts))
    sim = simulate_design(d, r, n_steps=n, setpoint=d.track_pitch, bias=_bias(d))
    assert abs(float(sim.error[-1])) / d.track_pitch > NO_INTEGRAL_MIN


@pytest.mark.slow
@pytest.mark.parametrize("case", sorted(CASES))
def test_sliding_variable_stays_inside_the_layer_for_the_stated_fraction(case):
    d, r = CASES[case]()
    p_inside = probability_of_sigmas(DEFAULT_LAYER_SIGMAS)
    assert r.phi.check.fraction_inside == pytest.approx(p_inside, abs=1e-9) and r.phi.check.warnings == ()
    sim = simulate_design(d, r, n_steps=N_LONG, noise_seed=5)
    s = sim.s_hat[SKIP:]
    assert np.std(s) == pytest.approx(r.phi.stats.sigma_S, rel=SIGMA_RTOL)
    outside = float(np.mean(np.abs(s) > r.parameters.phi))
    assert outside <= OUTSIDE_FACTOR * (1.0 - r.phi.check.fraction_inside), (case, outside)
    assert r.sigma_S_over_phi == pytest.approx(1.0 / DEFAULT_LAYER_SIGMAS, rel=0.1)  # RRO: a little under 4 sigma


@pytest.mark.slow
def test_the_thesis_layer_is_thinner_than_the_noise_and_says_so():
    """phi = ts (the thesis recipe) on the RHP drive in micrometres: sigma_S / phi > 1, warned, S mostly outside."""
    from dvsc.pipeline.rules import layer_check

    d, r = rhp_design()
    chk = layer_check(d.plant.ts, r.phi.stats)
    assert chk.ratio > 1 and "THINNER THAN THE NOISE" in chk.warnings[0]
    sim = simulate_design(d, r, n_steps=20_000, noise_seed=9, phi=d.plant.ts)
    assert float(np.mean(np.abs(sim.s_hat[2000:]) > d.plant.ts)) > 0.3
