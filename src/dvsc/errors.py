"""Typed errors.

Every error dvsc raises derives from :class:`DvscError`. Bad input is also a
:class:`ValueError`; a numerical failure (no stabilizing Riccati solution, a
pole placement that missed, a residual that is too large) is also a
:class:`numpy.linalg.LinAlgError`, so callers can catch either the dvsc type
or the builtin one.
"""

from __future__ import annotations

import numpy as np

__all__ = [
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
]


class DvscError(Exception):
    """Base class of every error raised by dvsc."""


class InputError(DvscError, ValueError):
    """An argument has the wrong type, value or shape."""


class DimensionError(InputError):
    """Matrices whose shapes do not fit together."""


class NumericalError(DvscError, np.linalg.LinAlgError):
    """A computation failed or could not be verified to the required accuracy."""


class RiccatiError(NumericalError):
    """No stabilizing Riccati solution, or one that fails its residual check."""


class PlacementError(NumericalError):
    """Pole placement did not achieve the requested poles."""


class DesignError(NumericalError):
    """A design's claim (an eigenvalue, a non-defective matrix) does not hold."""


class InfeasibleError(DvscError, ValueError):
    """The request has no solution (for example, constraints that contradict)."""


class SimulationError(NumericalError):
    """A simulation produced non-finite values."""


class DesignFileError(InputError):
    """A design file has one or more problems; ``problems`` lists them all."""

    def __init__(self, path: str, problems: list[str]):
        self.path = path
        self.problems = list(problems)
        head = f"{path}: {len(self.problems)} problem(s)"
        super().__init__("\n".join([head, *("  - " + p for p in self.problems)]))


class AccuracyWarning(UserWarning):
    """A result was returned, but its a-posteriori error estimate exceeds what the routine promises.

    :mod:`dvsc.lti` warns when the estimated norm-wise relative error of a
    discretization exceeds 1e-12 (``dvsc.lti.expm.ACCURACY``, stricter than
    ``dvsc._tol.ACCURACY_WARN``); the message gives the estimate.

    Attributes
    ----------
    args : tuple
        The message, as for every warning.

    Examples
    --------
    >>> import warnings
    >>> issubclass(AccuracyWarning, UserWarning)
    True
    """
