"""Linear-systems core of dvsc: what python-control and SciPy lack or get wrong.

Every routine here works in exact power-of-two scaled coordinates and checks
its result (Riccati residual and closed-loop stability, achieved poles, ZOH
accuracy). See the README section "Numerical notes" for the measured figures.
"""

from __future__ import annotations

from .canonical import tf2ss
from .discretize import c2d, c2d_delay, c2d_sys, expm1_scaled, expm_scaled, van_loan
from .kalman import DiscreteKalmanResult, KalmanResult, dlqe, lqe, lqed
from .place import PlacementResult, left_eigenvector, match_poles, place
from .riccati import LQRResult, RiccatiSolution, care, dare, dlqr, lqr, lqrd, riccati_residual
from .scaling import controllability_margin, observability_margin, state_scaling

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
    "controllability_margin",
    "observability_margin",
]
