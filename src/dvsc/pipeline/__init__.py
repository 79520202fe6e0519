"""Design steps shared by the thesis examples and the design files.

Every step takes plain objects (a :class:`SampledPlant`, arrays, numbers),
not the design-file schema, so :mod:`dvsc.examples` and :mod:`dvsc.project`
run the same code:

==============================  ===============================================  ======================
name                            what                                             thesis
==============================  ===============================================  ======================
``sample_plant`` & co.          exact ZOH sampling with fractional input delay   eqs. 2.56-2.57, 5.7
``plant_diagnostics``           zeros, PBH margins, conditioning                 Section 1.3
``design_target``               target filter loop ``C Phi H`` (dlqe, H = A M)   Section 5.2, C.2
``dvsc_parameters``             all six DVSC quantities from three               eqs. 2.42-2.47
``design_hyperplanes``          qLTR / LQR / placement hyperplanes               Sections 2.4-2.5, 4.5
``analyse_hyperplane``          loops, recovery error, margins                   eqs. 4.2-4.20
``auto_rho``                    qLTR weight from the recovery curve              Conjecture 4.1
``design_observer``             simulated observer (target / augmented)          eqs. 2.26-2.32
``run_scenario``                one simulated scenario                           Figures 5.9-5.10
``evaluate_family``             one design on a plant family                     -
==============================  ===============================================  ======================
"""

from __future__ import annotations

import importlib
from typing import Any

#: name -> submodule. Loaded on first use (PEP 562): `dvsc check` samples plants through
#: dvsc.pipeline.plant without importing python-control, numba or the design code (~1.9 s CPU, measured).
_WHERE = {
    "AutoRhoResult": "autorho",
    "Plateau": "autorho",
    "RhoPoint": "autorho",
    "auto_rho": "autorho",
    "search_rho": "autorho",
    "Evaluation": "criterion",
    "RecoveryCriterion": "criterion",
    "direct_criterion": "criterion",
    "PlantDiagnostics": "diagnostics",
    "plant_diagnostics": "diagnostics",
    "transmission_zeros": "diagnostics",
    "FamilyConstraint": "family",
    "FamilyMember": "family",
    "FamilyResult": "family",
    "LoopCheck": "family",
    "MarginFloors": "family",
    "MemberResult": "family",
    "evaluate_family": "family",
    "inside_layer_loop": "family",
    "member_loop": "family",
    "HyperplaneAnalysis": "hyperplanes",
    "analyse_hyperplane": "hyperplanes",
    "compensator_system": "hyperplanes",
    "design_hyperplanes": "hyperplanes",
    "dvsc_parameters": "hyperplanes",
    "margin_figures": "hyperplanes",
    "Mode": "plant",
    "SampledPlant": "plant",
    "discrete_plant": "plant",
    "modal_realization": "plant",
    "model_plant": "plant",
    "plant_from_modes": "plant",
    "plant_from_tf": "plant",
    "sample_plant": "plant",
    "ObserverDesign": "scenarios",
    "Scenario": "scenarios",
    "ScenarioRun": "scenarios",
    "Trajectory": "scenarios",
    "design_observer": "scenarios",
    "equilibrium_state": "scenarios",
    "run_scenario": "scenarios",
    "seek_polynomial": "scenarios",
    "TargetDesign": "target",
    "design_target": "target",
    "frequency_grid": "target",
    "noise_matrices": "target",
    "auto_design": "rules_design",
    "RulesDesign": "rules_design",
    "auto_phi": "rules",
    "layer_check": "rules",
    "integral_action": "rules_integral",
    "plant_scales": "rules_scale",
    "pes_search": "optimize",
    "PesSearchResult": "optimize_result",
    "lqg_controller": "lqg",
    "LoopEvaluator": "optimize_eval",
}

__all__ = [
    "Mode",
    "SampledPlant",
    "sample_plant",
    "discrete_plant",
    "plant_from_tf",
    "plant_from_modes",
    "model_plant",
    "modal_realization",
    "PlantDiagnostics",
    "plant_diagnostics",
    "transmission_zeros",
    "TargetDesign",
    "design_target",
    "noise_matrices",
    "frequency_grid",
    "dvsc_parameters",
    "design_hyperplanes",
    "compensator_system",
    "margin_figures",
    "HyperplaneAnalysis",
    "analyse_hyperplane",
    "RhoPoint",
    "Plateau",
    "AutoRhoResult",
    "search_rho",
    "auto_rho",
    "Evaluation",
    "RecoveryCriterion",
    "direct_criterion",
    "ObserverDesign",
    "design_observer",
    "Trajectory",
    "Scenario",
    "ScenarioRun",
    "run_scenario",
    "equilibrium_state",
    "seek_polynomial",
    "FamilyMember",
    "LoopCheck",
    "MemberResult",
    "FamilyResult",
    "MarginFloors",
    "FamilyConstraint",
    "inside_layer_loop",
    "member_loop",
    "evaluate_family",
    "auto_design",
    "RulesDesign",
    "auto_phi",
    "layer_check",
    "integral_action",
    "plant_scales",
    "pes_search",
    "PesSearchResult",
    "lqg_controller",
    "LoopEvaluator",
]


def __getattr__(name: str) -> Any:
    if name in _WHERE:
        return getattr(importlib.import_module(f".{_WHERE[name]}", __name__), name)
    raise AttributeError(f"module 'dvsc.pipeline' has no attribute {name!r}")


def __dir__() -> list[str]:
    return sorted(__all__)
