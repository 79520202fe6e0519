"""``dvsc init [--plant modes|tf|ss|model] FILE``: write a commented design file that passes ``dvsc check``.

An existing file is never replaced without ``--force``. Exit status 0, or 2
with one line (the file exists, is not a regular file, or the kind is unknown).
"""

from __future__ import annotations

import enum
from pathlib import Path

import typer


class PlantKind(str, enum.Enum):
    modes = "modes"
    tf = "tf"
    ss = "ss"
    model = "model"


def register(app: typer.Typer) -> None:
    """Add ``init`` to ``app``."""
    app.command("init")(init)


def init(
    file: Path = typer.Argument(..., help="The design file to write (TOML).", show_default=False),
    plant: PlantKind = typer.Option(PlantKind.modes, "--plant", help="Kind of plant: a sum of modes, a transfer "
                                    "function, state-space matrices or a named thesis model."),
    force: bool = typer.Option(False, "--force", help="Replace an existing file."),
) -> None:
    """Write a commented design file (a complete small design) to start from; check it with `dvsc check FILE`."""
    from ..errors import InputError
    from ..project.template import write_template  # the command's body: dvsc --help imports none of the library

    try:
        p = write_template(file, plant.value, force=force)
    except InputError as exc:
        typer.echo(f"error: {exc}", err=True)
        raise typer.Exit(2)
    typer.echo(f"wrote {p} (plant kind {plant.value!r}); next: dvsc check {p}")
