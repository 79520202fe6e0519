"""``dvsc models``: print the thesis plant models."""

from __future__ import annotations

import typer


def register(app: typer.Typer) -> None:
    app.command("models")(models)


def models() -> None:
    """Show the thesis plant models (continuous and 40 us ZOH discrete)."""
    import numpy as np

    from ..models import catalogue

    np.set_printoptions(precision=6, linewidth=120)
    for name, sys in catalogue().items():
        typer.echo(f"== {name} ==")
        typer.echo(str(sys))
