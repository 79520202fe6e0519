"""Closed-loop simulation of observer-based DVSC (Figure 2.8), disturbances, metrics.

Public API
----------
* :func:`simulate_obdvsc` -- one run, step by step (compiled or numpy reference).
* :func:`simulate_batch` -- many runs at once (numba, parallel).
* :func:`sampled_data_response` -- the discrete loop driving the continuous plant
  through a ZOH, with exact intersample output.
* :class:`Plant`, :class:`Observer`, :class:`DvscController` -- the loop's parts.
* :func:`reference_model`, :class:`ReferenceModel`, :class:`TrajectoryGenerator`,
  :func:`listing_trajectory_den` -- the x_d generator of listings A.1/C.2.
* Disturbances: :class:`Bias`, :class:`Sinusoids`, :class:`WhiteNoise`,
  :class:`ShapedNoise`, :class:`Samples`, :class:`Zero` (compose with ``+``).
* :class:`SimulationResult`, :class:`BatchResult` with metrics and ``.plot()``.

``dvsc.simulate.linear`` (H4) holds the linear compensator step responses.
"""

from __future__ import annotations

from .closed_loop import DEFAULT_FLUSH, simulate_obdvsc
from .loop import DvscController, Observer, Plant
from .results import BatchResult, SimulationResult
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
    "simulate_batch",
    "sampled_data_response",
    "SampledDataResult",
    "DEFAULT_FLUSH",
    "Plant",
    "Observer",
    "DvscController",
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
    "THESIS_BIAS",
    "THESIS_VIBRATION_HZ",
    "thesis_vibration",
    "ReferenceModel",
    "TrajectoryGenerator",
    "listing_trajectory_den",
    "reference_model",
]


def __getattr__(name):  # lazy: batch/sampled modules and H4's linear module
    if name == "simulate_batch":
        from .batch import simulate_batch

        return simulate_batch
    if name in ("sampled_data_response", "SampledDataResult"):
        from . import sampled

        return getattr(sampled, name)
    if name == "linear":
        import importlib

        return importlib.import_module(".linear", __name__)
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
