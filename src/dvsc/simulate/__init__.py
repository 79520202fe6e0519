"""Closed-loop simulation of observer-based DVSC (Figure 2.8), linear controllers, disturbances, metrics.

Public API
----------
* :func:`simulate_obdvsc` -- one DVSC run, step by step (compiled or numpy reference).
* :func:`simulate_loop` -- one run with a :class:`DvscController` or a :class:`LinearController`.
* :func:`simulate_batch` -- many runs at once (compiled, parallel over trajectories).
* :func:`sampled_data_response` -- the discrete loop driving the continuous plant
  through a ZOH, with exact intersample output.
* :class:`Plant`, :class:`Observer`, :class:`DvscController`, :class:`LinearController`,
  :class:`LtiBlock` -- the loop's parts; :class:`LoopStructure`, :class:`Disturbances`,
  :class:`Recording` -- the options, grouped.
* :func:`reference_model`, :class:`ReferenceModel`, :class:`TrajectoryGenerator`,
  :func:`listing_trajectory_den` -- the x_d generator of listings A.1/C.2.
* Disturbances: :class:`Bias`, :class:`Sinusoids`, :class:`WhiteNoise`,
  :class:`ShapedNoise`, :class:`Samples`, :class:`Zero` (compose with ``+``).
* :class:`SimulationResult`, :class:`BatchResult`, :class:`SampledDataResult` with metrics and ``.plot()``.

Signal and sign conventions: :mod:`dvsc.simulate.closed_loop`.
``dvsc.simulate.linear`` holds the linear compensator step responses.
"""

from __future__ import annotations

from . import linear
from .batch import simulate_batch
from .closed_loop import simulate_loop, simulate_obdvsc
from .config import DEFAULT_FLUSH, SERIES, Disturbances, LoopStructure, Recording, memory_limit
from .loop import DvscController, LinearController, LtiBlock, Observer, Plant
from .results import BatchResult, SimulationResult
from .sampled import SampledDataResult, sampled_data_response
from .seeds import Stream
from .signals import (
    THESIS_BIAS,
    THESIS_VIBRATION_HZ,
    Bias,
    Disturbance,
    Samples,
    ShapedNoise,
    Sinusoids,
    SumDisturbance,
    WhiteNoise,
    Zero,
    thesis_vibration,
)
from .trajectory import ReferenceModel, TrajectoryGenerator, listing_trajectory_den, reference_model

__all__ = [
    "simulate_obdvsc",
    "simulate_loop",
    "simulate_batch",
    "sampled_data_response",
    "SampledDataResult",
    "DEFAULT_FLUSH",
    "SERIES",
    "Plant",
    "Observer",
    "DvscController",
    "LinearController",
    "LtiBlock",
    "LoopStructure",
    "Disturbances",
    "Recording",
    "memory_limit",
    "SimulationResult",
    "BatchResult",
    "Disturbance",
    "Zero",
    "Bias",
    "Sinusoids",
    "WhiteNoise",
    "ShapedNoise",
    "Samples",
    "SumDisturbance",
    "Stream",
    "THESIS_BIAS",
    "THESIS_VIBRATION_HZ",
    "thesis_vibration",
    "ReferenceModel",
    "TrajectoryGenerator",
    "listing_trajectory_den",
    "reference_model",
    "linear",
]
