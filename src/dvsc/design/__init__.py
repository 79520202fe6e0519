"""Sliding-mode design core: DVSC constraints, hyperplanes, control laws, target filters and LTR.

=============================  ==============================================  ===========================
name                           what                                            thesis
=============================  ==============================================  ===========================
``solve_constraints``          any 3 of alpha, dt, phi, K, gamma, epsilon      eqs. 2.42-2.47, 5.11
``placement_hyperplane``       F by placement, G left eigenvector, A_eq        Sec. 2.5, listing A.1
``lqr_hyperplane``             LQR with a preset real eigenvalue (Tang)        Sec. 2.4, eq. 2.50
``qltr_hyperplanes``           Qd = rho C'C for a list of rho                  Sec. 4.5, Conjecture 4.1
``nearest_weight``             the Q of the LQR hyperplane (one engine)        Sec. 2.4.2
``dvsc_law``                   discrete VSC law with sat / sgn                 eq. 2.33
``equivalent_feedback``        F = G (A - alpha I) / (G B)                     eq. 4.2
``sliding_matrix``             A_eq = A - B G (A - alpha I) / (G B)            eq. 2.37
``vsc_law_sgn/sat, obvsc_law`` continuous laws (double integrator)             eqs. 2.3, 2.19, 2.23
``target_filter``              Kalman target loop (Athans / O'Dell)            eqs. 3.8-3.19
``chapter5_target_filter``     the Chapter 5 dlqe target                       Sec. 5.2, listing C.2
``lqg_ltr``, ``compensator``   cheap-control recovery, model-based K           Lemma 3.1, eqs. 3.20-3.24
=============================  ==============================================  ===========================

Every function that takes plant matrices also takes a python-control
``StateSpace`` or ``TransferFunction`` in their place (a continuous one
where a discrete one is needed is one clear :class:`dvsc.errors.InputError`).
Results derive from :class:`dvsc._result.Result` (``to_dict``, short
``repr``, ``plot`` drawn by :mod:`dvsc.report.draw_design`).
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
from .lqr import HyperplaneDesign, lqr_hyperplane
from .ltr import LTRDesign, compensator, compensator_matrices, lqg_ltr, recover_target
from .observers import ObserverGain, ScaledModel, prediction_observer_gain, scale_by_max, unscale_gain
from .placement import PlacementHyperplane, placement_hyperplane
from .projection import HyperplaneProjection, nearest_psd_on_hyperplane, nearest_symmetric_on_hyperplane, project_psd
from .qltr import QLTRDesign, qltr_hyperplanes
from .target import TargetFilter, chapter5_target_filter, dlqe_target_filter, target_filter, target_noise_input
from .weight import (
    PreparedPlant,
    TangConstraint,
    WeightProblem,
    WeightSolution,
    nearest_weight,
    prepare_plant,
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
    "PreparedPlant",
    "prepare_plant",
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
    "TargetFilter",
    "target_filter",
    "target_noise_input",
    "dlqe_target_filter",
    "chapter5_target_filter",
    "LTRDesign",
    "lqg_ltr",
    "recover_target",
    "compensator",
    "compensator_matrices",
]
