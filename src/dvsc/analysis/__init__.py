"""Frequency-domain analysis: loops, singular values, recovery error, margins, sensitivities, zeros.

Nothing here imports matplotlib (``.plot()`` hands the drawing to
:mod:`dvsc.report.draw_analysis` by name) or, for small evaluations, numba.
The batched frequency response itself is :mod:`dvsc.lti.freqresp`.

The names below are loaded on first use (PEP 562): ``dvsc check`` needs only
:mod:`dvsc.analysis.zeros`, and the rest (the crossover and peak searches
bring scipy.optimize, ~0.1 s to import, measured) would double its start-up.
``dvsc.analysis.margins`` is the function, as it always was, even after its
module has been imported (the package's class keeps the name bound to it).
"""

from __future__ import annotations

import importlib
import sys
import types
from typing import Any

#: Public name -> the submodule that defines it.
_EXPORTS = {
    "crossover_frequencies": "crossover",
    "FrequencyResponse": "frequency",
    "LoopResponse": "frequency",
    "ReducedSystems": "frequency",
    "SigmaResponse": "frequency",
    "compensator_loop": "frequency",
    "compensator_loop_batch": "frequency",
    "evaluation_points": "frequency",
    "freqresp": "frequency",
    "freqresp_batch": "frequency",
    "loop_response": "frequency",
    "sigma": "frequency",
    "sigma_batch": "frequency",
    "singular_values": "frequency",
    "target_loop": "frequency",
    "target_loop_batch": "frequency",
    "Crossing": "margins",
    "Margins": "margins",
    "loop_at_a_time_margins": "margins",
    "margins": "margins",
    "ModalResidues": "modal",
    "modal_residues": "modal",
    "RecoveryResult": "recovery",
    "recovery_error": "recovery",
    "Sensitivities": "sensitivity",
    "SensitivityPeak": "sensitivity",
    "sensitivities": "sensitivity",
    "sensitivity_peak": "sensitivity",
    "ZeroInfo": "zeros",
    "classify_zeros": "zeros",
    "transmission_zeros": "zeros",
}

__all__ = list(_EXPORTS)


def __getattr__(name: str) -> Any:
    """Load a public name's submodule on first use (PEP 562)."""
    mod = _EXPORTS.get(name)
    if mod is None:
        raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
    value = getattr(importlib.import_module(f".{mod}", __name__), name)
    globals()[name] = value
    return value


def __dir__() -> list[str]:
    return sorted(set(globals()) | set(_EXPORTS))


class _Package(types.ModuleType):
    """The package's module class: ``margins`` stays the function when the import system binds the submodule."""

    def __setattr__(self, name: str, value: Any) -> None:
        if name == "margins" and isinstance(value, types.ModuleType):
            value = value.margins  # importing dvsc.analysis.margins binds the module here; the name is the function
        super().__setattr__(name, value)


sys.modules[__name__].__class__ = _Package
