"""``dvsc models``: print the thesis plant models.

Prints plain matrices (python-control is not imported: its import alone
costs ~1.3 s CPU, and the command must start in well under a second).
"""

from __future__ import annotations

import typer


def register(app: typer.Typer) -> None:
    app.command("models")(models)


def _format_system(name: str, A, B, C, D, dt) -> str:
    import numpy as np  # the command's body, not the CLI's import path

    kind = "continuous" if dt is None else f"discrete, dt = {dt:g} s (ZOH)"
    n, m, p = A.shape[0], B.shape[1], C.shape[0]
    lines = [f"== {name} ==", f"{kind}; {n} states, {m} input(s), {p} output(s)"]
    with np.printoptions(precision=6, linewidth=120):
        for label, M in (("A", A), ("B", B), ("C", C), ("D", D)):
            lines.append(f"{label} =")
            lines.extend("  " + row for row in str(np.asarray(M)).splitlines())
    return "\n".join(lines)


def models() -> None:
    """Show the thesis plant models (continuous and 40 us ZOH discrete)."""
    from ..models import catalogue_matrices

    for name, (A, B, C, D, dt) in catalogue_matrices().items():
        typer.echo(_format_system(name, A, B, C, D, dt))
