"""``dvsc export FILE --format c --out DIR``: the design file's DVSC controller as C99 code.

Only parses its arguments and calls :func:`dvsc.project.api_export.export_file`, or
:func:`dvsc.project.api_dual.export_dual_file` for a two-actuator file (exit status as
:mod:`dvsc.commands.project`: 2 for a problem of the file
or of an argument, before any design work). Imported by ``dvsc --help``:
typer only at the top.
"""

from __future__ import annotations

from pathlib import Path
from typing import Optional

import typer

from .project import DesignOpt, FileArg, OutOpt, QuietOpt, _run


def register(app: typer.Typer) -> None:
    """Add ``export`` to ``app``."""
    app.command("export")(export)


def export(file: Path = FileArg, out: Path = OutOpt, quiet: bool = QuietOpt,
           format: str = typer.Option("c", "--format", "-f", help="Output format: c (a C99 source and header)."),
           prefix: str = typer.Option("dvsc", "--prefix", help="C identifier of the generated functions and types."),
           design_json: Optional[Path] = DesignOpt) -> None:
    """Write the DVSC controller (observer, sliding variable, sat/sgn law, blocks) as C99 code (OUT/export/).

    A two-actuator file: the VCM and PZT commands, one sliding variable and boundary layer per actuator."""
    from ..project.api import _dual  # the command's body: dvsc --help imports none of the library

    if _dual(file):
        from ..project.api_dual import export_dual_file as run
    else:
        from ..project.api_export import export_file as run
    res = _run(lambda say: run(file, out=out, format=format, prefix=prefix, design=design_json, progress=say), quiet)
    if not quiet:
        typer.echo(res.summary())
