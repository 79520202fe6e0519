"""Helpers for the model reference tests: compare with printed thesis numbers.

The thesis prints most matrix entries with 1-4 significant digits; many are
truncated rather than rounded (ERRATA.md). ``printed_check`` accepts a
computed value ``x`` against a printed string ``s`` (e.g. ``"-3.6e3"``) when
it agrees to the printed digits either by rounding (``|x - p| <= ulp/2``) or
by truncation (``|x|`` in ``[|p|, |p| + ulp)``, same sign), where ``ulp`` is
one unit in the last printed digit. A printed ``"0"`` must be exactly zero.
"""

from __future__ import annotations

from decimal import Decimal

import numpy as np
import pytest


def _ulp(s: str) -> float:
    d = Decimal(s)
    return float(Decimal(1).scaleb(d.as_tuple().exponent))


def agrees_to_printed(x: float, s: str) -> bool:
    p = float(s)
    if p == 0.0:
        return x == 0.0
    ulp = _ulp(s)
    if abs(x - p) <= 0.5 * ulp * (1 + 1e-9):
        return True  # rounded
    return np.sign(x) == np.sign(p) and abs(p) <= abs(x) < abs(p) + ulp  # truncated


def check_printed(M, printed, label: str) -> float:
    """Assert every entry of ``M`` agrees with ``printed`` (strings); return the
    max relative deviation |x - p| / |p| over nonzero printed entries."""
    M = np.atleast_2d(np.asarray(M, dtype=float))
    P = np.atleast_2d(np.array(printed, dtype=object))
    assert M.shape == P.shape, f"{label}: shape {M.shape} vs printed {P.shape}"
    bad = []
    worst = 0.0
    for idx in np.ndindex(P.shape):
        s = P[idx]
        x = M[idx]
        if not agrees_to_printed(x, s):
            bad.append(f"{label}{tuple(i + 1 for i in idx)}: computed {x:.6e}, printed {s}")
        p = float(s)
        if p != 0:
            worst = max(worst, abs(x - p) / abs(p))
    assert not bad, "\n".join(bad)
    return worst


@pytest.fixture
def printed():
    return check_printed
