"""dvsc: discrete variable-structure control with LTR hyperplane design.

Importing dvsc is cheap: it imports neither numpy nor matplotlib until an
attribute needs them (PEP 562 module ``__getattr__``), so that the command
line starts fast and can catch Ctrl-C from its first line. Plotting lives
in :mod:`dvsc.report` and is loaded when a ``.plot()`` is called.
"""

from __future__ import annotations

from typing import Any

__version__ = "0.1.0"

_ERRORS = (
    "DvscError",
    "InputError",
    "DimensionError",
    "NumericalError",
    "RiccatiError",
    "PlacementError",
    "DesignError",
    "InfeasibleError",
    "SimulationError",
    "DesignFileError",
    "AccuracyWarning",
)

__all__ = ["__version__", "errors", *_ERRORS]


def __getattr__(name: str) -> Any:
    if name == "errors" or name in _ERRORS:
        from . import errors

        return errors if name == "errors" else getattr(errors, name)
    raise AttributeError(f"module 'dvsc' has no attribute {name!r}")


def __dir__() -> list[str]:
    return sorted(__all__)
