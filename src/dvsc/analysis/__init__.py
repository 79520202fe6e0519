"""Frequency-domain analysis: loops, singular values, recovery error, margins.

Nothing here imports matplotlib at import time; ``.plot()`` methods import
it lazily.
"""

from .frequency import (
    FrequencyResponse,
    LoopResponse,
    ReducedSystems,
    SigmaResponse,
    compensator_loop,
    compensator_loop_batch,
    crossover_frequencies,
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
from .margins import Margins, loop_at_a_time_margins, margins
from .recovery import ModalResidues, RecoveryResult, modal_residues, recovery_error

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
    "Margins",
    "loop_at_a_time_margins",
    "margins",
    "ModalResidues",
    "RecoveryResult",
    "modal_residues",
    "recovery_error",
]
