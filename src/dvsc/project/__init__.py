"""Design files: TOML descriptions of a DVSC design problem and the commands on them.

Python equivalents of the CLI:

=====================  ======================================================
``check_file(path)``   validate (schema + feasibility) -> :class:`CheckResult`
``design_file(path)``  design, loops, recovery error, margins, auto-rho,
                       robustness -> :class:`DesignRun` (``out=`` writes them)
``simulate_file``      the file's scenarios -> :class:`SimulationRun`
``sweep_file``         alpha x rho grid -> :class:`SweepResult`
=====================  ======================================================

Lower level: :func:`load_design` / :func:`parse_design` (schema only),
:func:`build_plant`, :func:`plant_diagnostics`, :func:`auto_rho`,
:func:`evaluate_family`. A bad file raises
:class:`dvsc.errors.DesignFileError` whose ``problems`` list has one message
per problem (file, key path, value given, what was expected).
"""

from __future__ import annotations

from .api import (
    CheckResult,
    DesignRun,
    SimulationRun,
    SweepResult,
    check_file,
    design_file,
    load_design,
    simulate_file,
    sweep_file,
)
from .autorho import AutoRhoResult, auto_rho
from .diagnostics import PlantDiagnostics, plant_diagnostics, transmission_zeros
from .plant import SampledPlant, build_plant, modal_realization, perturb_plant
from .robustness import MemberResult, RobustnessResult, evaluate_family
from .schema import DEFAULT_TOLERANCE_DB, NAMED_MODELS, DesignSpec, parse_design, read_design_text

__all__ = [
    "CheckResult", "DesignRun", "SimulationRun", "SweepResult",
    "check_file", "design_file", "simulate_file", "sweep_file", "load_design",
    "parse_design", "read_design_text", "DesignSpec", "NAMED_MODELS", "DEFAULT_TOLERANCE_DB",
    "AutoRhoResult", "auto_rho", "PlantDiagnostics", "plant_diagnostics", "transmission_zeros",
    "SampledPlant", "build_plant", "modal_realization", "perturb_plant",
    "MemberResult", "RobustnessResult", "evaluate_family",
]
