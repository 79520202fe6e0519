"""Named tolerances, relative to the data they judge.

Every tolerance in dvsc is either a named constant here (with the reason for
its size next to it) or computed from the data with :func:`spacing_tol`,
following SciPy's habit of comparing against ``np.spacing(norm) * k`` rather
than a literal. Modules keep their own named constants when the reason is
local to one algorithm; what several layers share lives here.
"""

from __future__ import annotations

import math

import numpy as np

__all__ = [
    "EPS",
    "TINY",
    "spacing_tol",
    "rel_close",
    "RICCATI_RESIDUAL_MAX",
    "EIGENVALUE_REL",
    "ACCURACY_WARN",
]

#: Unit round-off of IEEE double (2.2e-16).
EPS: float = float(np.finfo(float).eps)
#: Smallest normal double; floors a scale so that ``spacing(0)`` never gives a subnormal tolerance.
TINY: float = float(np.finfo(float).tiny)

#: Largest accepted relative Riccati residual (the README's formula). Well-posed
#: problems land at 1e-16..1e-14 after scaling; 1e-10 leaves four digits of slack
#: for ill-conditioned ones while still rejecting a solver that lost the solution.
RICCATI_RESIDUAL_MAX: float = 1e-10

#: Relative distance under which a requested eigenvalue counts as achieved
#: (simple eigenvalues land within ~1e-14 of a request; 1e-8 allows conditioning ~1e6).
EIGENVALUE_REL: float = 1e-8

#: A-posteriori error estimate above which a result is flagged rather than returned silently.
ACCURACY_WARN: float = 1e-10


def spacing_tol(scale: float, k: float = 100.0) -> float:
    """``k`` units in the last place of ``scale``: ``k * spacing(max(|scale|, TINY))``.

    Examples
    --------
    >>> spacing_tol(1.0, 1) == EPS
    True
    >>> spacing_tol(1e10, 100) > spacing_tol(1.0, 100)
    True
    """
    s = abs(float(scale))
    if not math.isfinite(s):
        raise ValueError(f"scale must be finite; got {scale!r}")
    return float(k) * float(np.spacing(max(s, TINY)))


def rel_close(a: float, b: float, rtol: float, *, scale: float | None = None) -> bool:
    """``|a - b| <= rtol * max(|a|, |b|, scale)``; ``scale`` guards comparisons near zero.

    Examples
    --------
    >>> rel_close(1.0, 1.0 + 1e-12, 1e-10)
    True
    >>> rel_close(0.0, 1e-20, 1e-10, scale=1.0)
    True
    """
    ref = max(abs(a), abs(b), abs(scale) if scale is not None else 0.0)
    return abs(a - b) <= rtol * ref
