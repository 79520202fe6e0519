"""dvsc: discrete variable-structure control with LTR hyperplane design.

Importing dvsc never imports matplotlib; plotting lives in ``dvsc.report``
and is loaded when a ``.plot()`` is called.
"""

from __future__ import annotations

from . import errors
from .errors import (
    DesignError,
    DimensionError,
    DvscError,
    InfeasibleError,
    InputError,
    NumericalError,
    PlacementError,
    RiccatiError,
    SimulationError,
)

__version__ = "0.1.0"

__all__ = [
    "__version__",
    "errors",
    "DvscError",
    "InputError",
    "DimensionError",
    "NumericalError",
    "RiccatiError",
    "PlacementError",
    "DesignError",
    "InfeasibleError",
    "SimulationError",
]
