"""Chapter 5 in the time domain: Figures 5.9-5.11 (Sections 5.3, 5.4).

Design (Appendix C): the 40 us ZOH disk-drive model (eqs. 5.7-5.10, with the
ERRATA's exact B), the target-filter prediction observer ``H = A M`` from
``dlqe(A, diag([0.05 0 0 0]), C, diag([1 0 0 0]), 1)``, the qLTR hyperplane
(``Qd = rho C'C``, ``rho = 1e14``, ``alpha = -0.92``, H3's
:func:`dvsc.design.qltr_hyperplanes`), ``phi = ts`` and ``K = phi (1 - alpha)``.

Scenarios:

* ``one_track``: a step of one track (``1/TPI`` in) (Figure 5.9);
* ``ic_25``: regulation from ``x(0) = [25/TPI 0 0 0]`` with the observer at
  zero (Figure 5.10);
* ``seek_25``: a 25-track step (Figure 5.11).

The thesis simulates these in the compensator loop of Figures 5.5/5.6 (the
LTR loop of Figure 4.3: unity feedback around compensator and plant), which
is ``loop="error"`` here: ``x_d = 0`` and the observer is driven by
``y - r``. We also run the set-point steps through the reference model of
listing C.2 (``loop="tracking"``, Figure 2.8, ``m = 0.4``). With the exact
model and no disturbance the tracking loop's ``S_hat`` then stays at
rounding level: ``S_hat(k+1) = (1 - K/phi) S_hat(k) - G H (y - C x_hat)``
inside the layer, and the innovation is zero when the observer starts
right, so a tracking seek never leaves the boundary layer; a seek leaves
it only in the error loop, where the step enters through the innovation.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

import numpy as np

from .._json import jsonable as _jsonable

from ..simulate import DvscController, Observer, SimulationResult, listing_trajectory_den, reference_model, simulate_obdvsc

__all__ = ["Chapter5Time", "run_chapter_5_time", "chapter_5_loop"]


def chapter_5_loop(*, rho: float = 1e14, alpha: float = -0.92):
    """``(A, B, C, observer, controller, design, ts, tpi)`` of the Chapter 5 design."""
    from ..design import qltr_hyperplanes
    from ..lti import dlqe
    from ..models import DiskDriveParameters, disk_drive_plant_discrete

    p = DiskDriveParameters()
    sysd = disk_drive_plant_discrete(p)
    A, B, C = (np.asarray(m, float) for m in (sysd.A, sysd.B, sysd.C))
    ts = float(sysd.dt)
    kf = dlqe(A, np.diag([0.05, 0.0, 0.0, 0.0]), C, np.diag([1.0, 0.0, 0.0, 0.0]), 1.0)
    H = A @ kf.M
    q = qltr_hyperplanes(A, B, C, H, alpha, [rho])
    design = q.designs[0]
    phi = ts
    K = phi * (1.0 - alpha)
    ctl = DvscController(A, B, np.asarray(design.G, float).ravel(), K, phi)
    obs = Observer.plant(A, B, C, H)
    return A, B, C, obs, ctl, design, ts, float(p.tpi)


@dataclass(frozen=True)
class Chapter5Time:
    """The three Chapter 5 time-domain scenarios and their measured figures."""

    one_track: SimulationResult
    ic_25: SimulationResult
    seek_25: SimulationResult
    one_track_tracking: SimulationResult
    seek_25_tracking: SimulationResult
    rho: float
    alpha: float
    G: np.ndarray
    F: np.ndarray
    K: float
    phi: float
    H: np.ndarray
    observer_poles: np.ndarray
    closed_loop_poles: np.ndarray
    tpi: float
    figures: dict = field(default_factory=dict)

    def to_dict(self) -> dict:
        d = {k: _jsonable(getattr(self, k)) for k in ("rho", "alpha", "G", "F", "K", "phi", "H",
                                                       "observer_poles", "closed_loop_poles", "tpi", "figures")}
        return d

    def plot(self, ax: Any = None):
        """Figures 5.9 (position and control), 5.10 and 5.11 (sliding function with +/-phi)."""
        from ..simulate._plot import plot_chapter_5

        return plot_chapter_5(self, ax=ax)


def _excursion_figures(r: SimulationResult) -> dict:
    ex = r.excursions()
    return {
        "excursions": ex,
        "left_at_step": ex[0][0] if ex else None,
        "returned_at_step": ex[0][1] if ex else None,
        "max_abs_s_over_phi": float(np.max(np.abs(r.s_hat)) / r.phi),
        "reaching_condition_held": r.reaching_condition_held(),
        "settling_time_ms": 1e3 * r.settling_time(),
        "peak_u": r.peak_u(),
    }


def run_chapter_5_time(*, rho: float = 1e14, alpha: float = -0.92, n_steps: int = 500) -> Chapter5Time:
    """Simulate Figures 5.9-5.11 (``n_steps`` samples of 40 us; 500 = 20 ms)."""
    A, B, C, obs, ctl, design, ts, tpi = chapter_5_loop(rho=rho, alpha=alpha)
    plant = (A, B, C)
    common = dict(n_steps=n_steps, ts=ts, tpi=tpi)
    one = simulate_obdvsc(plant, obs, ctl, setpoint=1.0 / tpi, loop="error", **common)
    ic = simulate_obdvsc(plant, obs, ctl, x0=[25.0 / tpi, 0.0, 0.0, 0.0], **common)
    seek = simulate_obdvsc(plant, obs, ctl, setpoint=25.0 / tpi, loop="error", **common)
    ref = reference_model(A, B, C, listing_trajectory_den(0.4), ts)
    one_t = simulate_obdvsc(plant, obs, ctl, setpoint=1.0 / tpi, reference=ref, **common)
    seek_t = simulate_obdvsc(plant, obs, ctl, setpoint=25.0 / tpi, reference=ref, **common)
    figures = {
        "one_track": {
            "settling_time_ms": 1e3 * one.settling_time(),
            "peak_u": one.peak_u(),
            "rms_u": one.rms_u(),
            "overshoot_tracks": float((np.max(one.y) - 1.0 / tpi) * tpi),
            "final_tracks": float(one.y[-1] * tpi),
            "inside_boundary_layer_throughout": not one.excursions(),
        },
        "ic_25": _excursion_figures(ic),
        "seek_25": _excursion_figures(seek),
        "one_track_tracking": {"settling_time_ms": 1e3 * one_t.settling_time(), "peak_u": one_t.peak_u(),
                               "max_abs_s_over_phi": float(np.max(np.abs(one_t.s_hat)) / one_t.phi)},
        "seek_25_tracking": {"settling_time_ms": 1e3 * seek_t.settling_time(), "peak_u": seek_t.peak_u(),
                             "max_abs_s_over_phi": float(np.max(np.abs(seek_t.s_hat)) / seek_t.phi)},
        "thesis": {"one_track_settling_ms": 4.5},
    }
    return Chapter5Time(
        one_track=one, ic_25=ic, seek_25=seek, one_track_tracking=one_t, seek_25_tracking=seek_t,
        rho=float(rho), alpha=float(alpha), G=np.asarray(design.G, float).ravel(), F=ctl.F, K=ctl.K,
        phi=ctl.phi, H=obs.H, observer_poles=obs.poles, closed_loop_poles=np.asarray(design.closed_loop_poles),
        tpi=tpi, figures=figures,
    )
