"""Linear-systems core of dvsc: what python-control and SciPy lack or get wrong.

Every routine here works in exact power-of-two scaled coordinates
(:mod:`dvsc.lti.scaling`, the one balancing routine of the project) and
checks its result: Riccati solutions carry an upper bound of their residual,
a condition estimate and forward-error bounds; discretizations carry an
a-posteriori error bound (an :class:`AccuracyWarning` when it exceeds
1e-12) and never return NaN or inf; pole placement reports the achieved
poles. See the README section "Numerical notes" for the measured figures.
"""

from __future__ import annotations

from ._common import AccuracyWarning
from .canonical import tf2ss
from .discretize import c2d, c2d_delay, c2d_sys, van_loan
from .expm import expm1_scaled, expm_scaled
from .kalman import DiscreteKalmanResult, KalmanResult, dlqe, lqe, lqed
from .lqr import dlqr, lqr, lqrd
from .place import PlacementResult, left_eigenvector, match_poles, place
from .riccati import LQRResult, RiccatiSolution, care, dare, riccati_residual
from .scaling import Scaling, balance, balance_vector, controllability_margin, observability_margin, state_scaling

__all__ = [
    "c2d",
    "c2d_sys",
    "c2d_delay",
    "van_loan",
    "expm_scaled",
    "expm1_scaled",
    "tf2ss",
    "lqr",
    "dlqr",
    "lqrd",
    "care",
    "dare",
    "riccati_residual",
    "RiccatiSolution",
    "LQRResult",
    "lqe",
    "dlqe",
    "lqed",
    "KalmanResult",
    "DiscreteKalmanResult",
    "place",
    "match_poles",
    "PlacementResult",
    "left_eigenvector",
    "state_scaling",
    "balance",
    "balance_vector",
    "Scaling",
    "controllability_margin",
    "observability_margin",
    "AccuracyWarning",
]
