"""Sliding-mode design core: DVSC constraints, hyperplanes and control laws.

=============================  ==============================================  ===========================
name                           what                                            thesis
=============================  ==============================================  ===========================
``solve_constraints``          any 3 of alpha, dt, phi, K, gamma, epsilon      eqs. 2.42-2.47, 5.11
``placement_hyperplane``       F by placement, G left eigenvector, A_eq        Sec. 2.5, listing A.1
``lqr_hyperplane``             LQR with a preset real eigenvalue (Tang)        Sec. 2.4, eq. 2.50
``qltr_hyperplanes``           Qd = rho C'C for a list of rho                  Sec. 4.5, Conjecture 4.1
``dvsc_law``                   discrete VSC law with sat / sgn                 eq. 2.33
``equivalent_feedback``        F = G (A - alpha I) / (G B)                     eq. 4.2
``sliding_matrix``             A_eq = A - B G (A - alpha I) / (G B)            eq. 2.37
``vsc_law_sgn/sat, obvsc_law`` continuous laws (double integrator)             eqs. 2.3, 2.19, 2.23
=============================  ==============================================  ===========================

``dvsc.design.ltr`` and ``dvsc.design.target`` (LTR, target filters) are
imported by their module names; this package does not import them.
"""

from __future__ import annotations

from .constraints import DETERMINING_TRIPLES, UNDETERMINED_TRIPLES, DvscParameters, solve_constraints
from .control_law import (
    dvsc_law,
    dvsc_law_terms,
    equivalent_feedback,
    obvsc_law,
    sat,
    sgn,
    sliding_function,
    sliding_matrix,
    vsc_law_sat,
    vsc_law_sgn,
)
from .observers import ObserverGain, ScaledModel, prediction_observer_gain, scale_by_max, unscale_gain
from .hyperplane import (
    HyperplaneDesign,
    HyperplaneProjection,
    PlacementHyperplane,
    QLTRDesign,
    TangConstraint,
    WeightProblem,
    WeightSolution,
    lqr_hyperplane,
    nearest_psd_on_hyperplane,
    nearest_symmetric_on_hyperplane,
    nearest_weight,
    placement_hyperplane,
    project_psd,
    qltr_hyperplanes,
    tang_constraint,
    weight_problem,
)

__all__ = [
    "DvscParameters",
    "solve_constraints",
    "DETERMINING_TRIPLES",
    "UNDETERMINED_TRIPLES",
    "PlacementHyperplane",
    "placement_hyperplane",
    "HyperplaneDesign",
    "lqr_hyperplane",
    "QLTRDesign",
    "qltr_hyperplanes",
    "TangConstraint",
    "tang_constraint",
    "WeightSolution",
    "nearest_weight",
    "WeightProblem",
    "weight_problem",
    "HyperplaneProjection",
    "nearest_psd_on_hyperplane",
    "nearest_symmetric_on_hyperplane",
    "project_psd",
    "sat",
    "sgn",
    "sliding_function",
    "dvsc_law",
    "dvsc_law_terms",
    "equivalent_feedback",
    "sliding_matrix",
    "vsc_law_sgn",
    "vsc_law_sat",
    "obvsc_law",
    "ScaledModel",
    "scale_by_max",
    "unscale_gain",
    "ObserverGain",
    "prediction_observer_gain",
]
