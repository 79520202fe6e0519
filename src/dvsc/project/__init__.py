"""Design files: TOML descriptions of a DVSC design problem and the commands on them.

Python equivalents of the CLI:

=====================  ======================================================
``check_file(path)``   validate (schema, constraints, plant) -> :class:`CheckResult`
``design_file(path)``  design, loops, recovery error, margins, auto-rho,
                       robustness -> :class:`DesignRun` (``out=`` writes them)
``simulate_file``      the file's scenarios -> :class:`SimulationRun`
``sweep_file``         alpha x rho grid -> :class:`SweepResult`
``export_file``        the DVSC controller as C99 code (``dvsc export``)
``write_template``     a commented design file (``dvsc init``)
=====================  ======================================================

Lower level: :func:`load_design` / :func:`parse_design` (schema only) and
the schema's models (:class:`DesignFile` and its sections). A bad file
raises :class:`dvsc.errors.DesignFileError` whose ``problems`` list has one
message per problem (file, key path, value given, what was expected).

Importing this package is cheap: names are loaded on first use (PEP 562),
so that ``dvsc check`` imports the schema and the plant checks only, not the
design, analysis and plotting code (measured: the full API pulls in
python-control and numba, about 1.5 s CPU; the schema and the checks about 0.4 s).
"""

from __future__ import annotations

import importlib
from typing import Any

_WHERE = {
    "CheckResult": "api", "DesignRun": "api", "SimulationRun": "api", "SweepResult": "api",
    "check_file": "api", "design_file": "api", "simulate_file": "api", "sweep_file": "api", "load_design": "api",
    "write_template": "template", "template_text": "template", "field_reference": "reference",
    "parse_design": "schema", "read_design_text": "schema", "DesignSpec": "schema", "DesignFile": "schema",
    "NAMED_MODELS": "schema", "DEFAULT_TOLERANCE_DB": "schema", "LIMITS": "schema",
    "export_file": "api_export", "ExportResult": "api_export",
}

__all__ = list(_WHERE)


def __getattr__(name: str) -> Any:
    if name in _WHERE:
        # lazy on purpose (see the module docstring): importing dvsc.project must not import the design code
        return getattr(importlib.import_module(f".{_WHERE[name]}", __name__), name)
    raise AttributeError(f"module 'dvsc.project' has no attribute {name!r}")


def __dir__() -> list[str]:
    return sorted(__all__)
