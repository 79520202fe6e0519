"""Small shared pieces of :mod:`dvsc.lti`: the accuracy warning, result checks, system detection.

:class:`AccuracyWarning` lives here (not in :mod:`dvsc.errors`, which the
lead owns) until it is moved there; it is re-exported as
``dvsc.lti.AccuracyWarning``.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from ..errors import NumericalError

__all__ = ["AccuracyWarning", "check_finite", "is_system"]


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


def check_finite(what: str, *arrays: np.ndarray) -> None:
    """Raise :class:`NumericalError` naming ``what`` if any array has a NaN or infinite entry."""
    for a in arrays:
        if not np.all(np.isfinite(a)):
            raise NumericalError(
                f"{what} is not finite (overflow or an invalid operation); no result is returned"
            )


def is_system(x: Any) -> bool:
    """Whether ``x`` is a python-control ``StateSpace`` / ``TransferFunction`` (duck-typed: no import)."""
    mod = type(x).__module__ or ""
    return mod.startswith("control") and type(x).__name__ in ("StateSpace", "TransferFunction")
