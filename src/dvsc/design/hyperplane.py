"""Sliding hyperplanes: the overview, and the names of the former single module.

The design of the sliding surface ``S = G x`` lives in small modules:

=============================  ===================================================  ======================
module                         what                                                 thesis
=============================  ===================================================  ======================
:mod:`dvsc.design.placement`   ``F`` by pole placement, ``G`` a left eigenvector     Sec. 2.5, listing A.1
:mod:`dvsc.design.weight`      the ``Q`` nearest ``Qd`` with ``alpha`` in the loop   Sec. 2.4.2, eq. 2.50
:mod:`dvsc.design.engine`      its one (dual Newton) engine                          Sec. 2.4.2
:mod:`dvsc.design.projection`  nearest symmetric / PSD matrix on a hyperplane        Sec. 2.4.2
:mod:`dvsc.design.lqr`         LQR hyperplane with a preset eigenvalue (Tang)        Sec. 2.4, eq. 4.2
:mod:`dvsc.design.qltr`        ``Qd = rho C'C`` families                             Sec. 4.5
=============================  ===================================================  ======================

Every name the former ``dvsc.design.hyperplane`` module exported is
importable from here (and from :mod:`dvsc.design`).
"""

from __future__ import annotations

from .lqr import HyperplaneDesign, lqr_hyperplane
from .placement import PlacementHyperplane, placement_hyperplane
from .projection import HyperplaneProjection, nearest_psd_on_hyperplane, nearest_symmetric_on_hyperplane, project_psd
from .qltr import QLTRDesign, qltr_hyperplanes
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
    "PlacementHyperplane",
    "placement_hyperplane",
    "TangConstraint",
    "tang_constraint",
    "HyperplaneProjection",
    "project_psd",
    "nearest_psd_on_hyperplane",
    "nearest_symmetric_on_hyperplane",
    "WeightSolution",
    "nearest_weight",
    "WeightProblem",
    "weight_problem",
    "PreparedPlant",
    "prepare_plant",
    "HyperplaneDesign",
    "lqr_hyperplane",
    "QLTRDesign",
    "qltr_hyperplanes",
]
