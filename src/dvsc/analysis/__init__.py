"""Frequency-domain analysis: loops, singular values, recovery error, margins, sensitivities, zeros.

Nothing here imports matplotlib (``.plot()`` hands the drawing to
:mod:`dvsc.report.draw_analysis` by name) or, for small evaluations, numba.
The batched frequency response itself is :mod:`dvsc.lti.freqresp`.
"""

from .crossover import crossover_frequencies
from .frequency import (
    FrequencyResponse,
    LoopResponse,
    ReducedSystems,
    SigmaResponse,
    compensator_loop,
    compensator_loop_batch,
    evaluation_points,
    freqresp,
    freqresp_batch,
    loop_response,
    sigma,
    sigma_batch,
    singular_values,
    target_loop,
    target_loop_batch,
)
from .margins import Crossing, Margins, loop_at_a_time_margins, margins
from .modal import ModalResidues, modal_residues
from .recovery import RecoveryResult, recovery_error
from .sensitivity import Sensitivities, SensitivityPeak, sensitivities, sensitivity_peak
from .zeros import ZeroInfo, classify_zeros, transmission_zeros

__all__ = [
    "FrequencyResponse",
    "LoopResponse",
    "ReducedSystems",
    "SigmaResponse",
    "compensator_loop",
    "compensator_loop_batch",
    "crossover_frequencies",
    "evaluation_points",
    "freqresp",
    "freqresp_batch",
    "loop_response",
    "sigma",
    "sigma_batch",
    "singular_values",
    "target_loop",
    "target_loop_batch",
    "Crossing",
    "Margins",
    "loop_at_a_time_margins",
    "margins",
    "ModalResidues",
    "RecoveryResult",
    "modal_residues",
    "recovery_error",
    "Sensitivities",
    "SensitivityPeak",
    "sensitivities",
    "sensitivity_peak",
    "ZeroInfo",
    "classify_zeros",
    "transmission_zeros",
]
