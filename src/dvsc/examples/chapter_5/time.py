"""Chapter 5, time domain: Figures 5.9-5.11 (Sections 5.3, 5.4).

The loop is built from the pipeline design of :mod:`.design` (plant, target
gain ``H``, hyperplane ``G``) with ``phi = ts`` and ``K = phi (1 - alpha)``
(eq. 5.11):

* ``one_track``: a step of one track (``1/TPI`` in), Figure 5.9;
* ``ic_25``: regulation from ``x(0) = [25/TPI 0 0 0]`` with the observer at
  zero, Figure 5.10;
* ``seek_25``: a 25-track step, Figure 5.11.

The thesis simulates these in the compensator loop of Figures 5.5/5.6 (unity
feedback around compensator and plant): ``loop="error"`` here, ``x_d = 0``
and the observer driven by ``y - r``. The set-point steps are also run through
the reference model of listing C.2 (``loop="tracking"``, Figure 2.8,
``m = 0.4``): with the exact model and no disturbance ``S_hat`` then stays at
rounding level, so a tracking seek never leaves the boundary layer.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from ..._result import Result
from ...simulate import (
    DvscController,
    Observer,
    SimulationResult,
    listing_trajectory_den,
    reference_model,
    simulate_obdvsc,
)
from .design import Chapter5Design

__all__ = ["N_STEPS", "Chapter5Time", "run_chapter_5_time"]

#: Samples simulated (500 x 40 us = 20 ms).
N_STEPS = 500
#: Listing C.2's seek shaping (reference model ``m``).
REFERENCE_M = 0.4


@dataclass(frozen=True, repr=False)
class Chapter5Time(Result):
    """The Chapter 5 time-domain runs of one design.

    Parameters
    ----------
    rho, alpha
        The design's weight and preset eigenvalue.
    G, F, K, phi, H
        Sliding row, equivalent feedback, gain, layer width, observer gain.
    observer_poles, closed_loop_poles
        ``eig(A - H C)`` and ``eig(A - B F)``.
    tpi, ts
        Tracks per inch and sampling time.
    one_track, ic_25, seek_25
        The runs of Figures 5.9-5.11 (error loop).
    one_track_tracking, seek_25_tracking
        The set-point runs through the reference model instead.

    Examples
    --------
    >>> from dvsc.examples.chapter_5.design import run_chapter_5_design
    >>> t = run_chapter_5_time(run_chapter_5_design(rhos=(1e14,), omega=np.logspace(1, 5, 40)), n_steps=150,
    ...                        method="reference")
    >>> round(1e3 * t.one_track.settling_time(), 2)
    3.24
    """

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
    ts: float
    one_track: SimulationResult = field(metadata={"json": False})
    ic_25: SimulationResult = field(metadata={"json": False})
    seek_25: SimulationResult = field(metadata={"json": False})
    one_track_tracking: SimulationResult = field(metadata={"json": False})
    seek_25_tracking: SimulationResult = field(metadata={"json": False})


def run_chapter_5_time(design: Chapter5Design, *, index: int = 0, n_steps: int = N_STEPS,
                       method: str = "kernel") -> Chapter5Time:
    """Simulate Figures 5.9-5.11 with one hyperplane of ``design``.

    Parameters
    ----------
    design
        From :func:`~dvsc.examples.chapter_5.design.run_chapter_5_design`.
    index
        Which of its hyperplanes (``design.rhos[index]``; the thesis simulates rho = 1e14).
    n_steps
        Samples of ``ts`` (500 = 20 ms).
    method
        Engine of :func:`dvsc.simulate.simulate_obdvsc`: ``"kernel"`` (compiled)
        or ``"reference"`` (the numpy loop; no compilation, same numbers to rounding).

    Returns
    -------
    Chapter5Time

    Raises
    ------
    IndexError
        If ``index`` is not one of the design's hyperplanes.
    SimulationError
        From :func:`dvsc.simulate.simulate_obdvsc`.

    Examples
    --------
    >>> from dvsc.examples.chapter_5.design import run_chapter_5_design
    >>> t = run_chapter_5_time(run_chapter_5_design(rhos=(1e14,), omega=np.logspace(1, 5, 40)), n_steps=150,
    ...                        method="reference")
    >>> t.ic_25.excursions()
    [(1, 4)]
    """
    p = design.plant
    a = design.analyses[index]
    A, B, C, ts = p.A, p.B, p.C, float(p.ts)
    tpi = float(p.tpi)
    prm = design.parameters
    H = design.target.H
    ctl = DvscController(A, B, np.asarray(a.G, float).ravel(), prm.K, prm.phi)
    obs = Observer.plant(A, B, C, H)
    plant = (A, B, C)
    common = dict(n_steps=int(n_steps), ts=ts, tpi=tpi, method=method)
    ref = reference_model(A, B, C, listing_trajectory_den(REFERENCE_M), ts)
    return Chapter5Time(
        rho=float(design.rhos[index]), alpha=design.alpha, G=np.asarray(a.G, float).ravel(), F=ctl.F, K=ctl.K,
        phi=ctl.phi, H=obs.H, observer_poles=obs.poles, closed_loop_poles=np.asarray(a.closed_loop_poles),
        tpi=tpi, ts=ts,
        one_track=simulate_obdvsc(plant, obs, ctl, setpoint=1.0 / tpi, loop="error", **common),
        ic_25=simulate_obdvsc(plant, obs, ctl, x0=[25.0 / tpi, 0.0, 0.0, 0.0], **common),
        seek_25=simulate_obdvsc(plant, obs, ctl, setpoint=25.0 / tpi, loop="error", **common),
        one_track_tracking=simulate_obdvsc(plant, obs, ctl, setpoint=1.0 / tpi, reference=ref, **common),
        seek_25_tracking=simulate_obdvsc(plant, obs, ctl, setpoint=25.0 / tpi, reference=ref, **common))
