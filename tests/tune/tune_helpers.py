"""Shared pieces of the tuner tests: the example files and the library's own numbers for a setting."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from dvsc import pipeline as P
from dvsc._format import db, deg, quantity
from dvsc.project.build import frequency_kwargs, target_kwargs

ROOT = Path(__file__).resolve().parents[2]
CHAPTER5 = ROOT / "examples" / "chapter5.toml"
NOISY = Path(__file__).resolve().parent / "noisy_servo.toml"
SERVO = Path(__file__).resolve().parent / "servo_sections.toml"


def library_design(check, *, alpha: float, rho: float, q_scale: float = 1.0):
    """The pipeline's own design and analysis of a qLTR setting, computed without the tuner.

    Parameters
    ----------
    check : CheckResult
        ``dvsc.project.check_file`` of a file with a Kalman target.
    alpha, rho : float
    q_scale : float
        Factor on the file's ``Q``.
    """
    spec = check.spec
    omega = P.frequency_grid(check.plant.ts, **frequency_kwargs(spec.frequency))
    kw = target_kwargs(spec.target)
    Q = kw["Q"]
    kw["Q"] = q_scale * Q if isinstance(Q, float) else [q_scale * float(x) for x in np.ravel(Q)]
    target = P.design_target(check.plant, omega=omega, **kw)
    (d,) = P.design_hyperplanes(check.plant, target.H, alpha, rhos=[rho], lqr_method=spec.hyperplane.lqr_method)
    a = P.analyse_hyperplane(check.plant, target, d, alpha, omega, rho=rho)
    return target, d, a


def expected_readout(target, a) -> dict[str, str]:
    """The readout lines the tuner must show for the library's design ``a`` (formatted by dvsc._format)."""
    m = a.margins
    return {
        "target crossover": quantity(target.crossover, "rad/s"),
        "recovered crossover": quantity(a.crossover, "rad/s"),
        "recovery error below crossover": db(a.recovery_error_db),
        "gain margin": f"{db(m.gm_db)} at {quantity(m.wcg, 'rad/s')}",
        "phase margin": f"{deg(m.pm)} at {quantity(m.wcp, 'rad/s')} (first gain crossover)",
        "peak |S|": f"{db(20 * np.log10(m.peak_sensitivity))} at {quantity(m.w_peak_sensitivity, 'rad/s')}",
    }
