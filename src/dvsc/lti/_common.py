"""Small shared pieces of :mod:`dvsc.lti`: the result check.

:class:`~dvsc.errors.AccuracyWarning` is defined in :mod:`dvsc.errors` and
re-exported here and as ``dvsc.lti.AccuracyWarning``.
"""

from __future__ import annotations

import numpy as np

from ..errors import AccuracyWarning, NumericalError

__all__ = ["AccuracyWarning", "check_finite"]


def check_finite(what: str, *arrays: np.ndarray) -> None:
    """Raise :class:`NumericalError` naming ``what`` if any array has a NaN or infinite entry."""
    for a in arrays:
        if not np.all(np.isfinite(a)):
            raise NumericalError(
                f"{what} is not finite (overflow or an invalid operation); no result is returned"
            )
