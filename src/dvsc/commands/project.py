"""``dvsc check / design / simulate / sweep FILE``: commands on design files.

The commands only parse their arguments and call the Python equivalents in
:mod:`dvsc.project` (``check_file``, ``design_file``, ``simulate_file``,
``sweep_file``). A bad design file prints one line per problem and exits
with status 2; any other failure prints a one-line reason and exits with
status 1.
"""

from __future__ import annotations

from pathlib import Path
from typing import Callable, Optional

import typer


def register(app: typer.Typer) -> None:
    """Add ``check``, ``design``, ``simulate`` and ``sweep`` to ``app``."""
    app.command("check")(check)
    app.command("design")(design)
    app.command("simulate")(simulate)
    app.command("sweep")(sweep)


FileArg = typer.Argument(..., help="Design file (TOML); see the README section 'Design files'.")
OutOpt = typer.Option(..., "--out", "-o", help="Output directory (replaced atomically).")
QuietOpt = typer.Option(False, "--quiet", "-q", help="Print only errors.")


def _run(fn: Callable, quiet: bool):
    from ..errors import DesignFileError

    say = None if quiet else (lambda s: typer.echo(f"... {s}", err=True))
    try:
        return fn(say)
    except DesignFileError as exc:
        typer.echo(f"{exc.path}: {len(exc.problems)} problem(s)", err=True)
        for p in exc.problems:
            typer.echo(f"  {p}", err=True)
        raise typer.Exit(2)
    except Exception as exc:  # one-line reason, non-zero exit (no traceback for users)
        head = (str(exc).strip().splitlines() or [type(exc).__name__])[0]
        typer.echo(f"error: {type(exc).__name__}: {head}", err=True)
        raise typer.Exit(1)


def check(
    file: Path = FileArg,
    as_json: bool = typer.Option(False, "--json", help="Print the checked file's data as JSON."),
    quiet: bool = QuietOpt,
) -> None:
    """Validate a design file (schema, constraints, plant, target filter) without designing."""
    from ..project import check_file
    from ..project.util import dump_json

    res = _run(lambda say: check_file(file), quiet)
    if as_json:
        typer.echo(dump_json(res.to_dict()), nl=False)
    elif not quiet:
        typer.echo(res.summary())


def design(file: Path = FileArg, out: Path = OutOpt, quiet: bool = QuietOpt,
           no_family: bool = typer.Option(False, "--no-family", help="Skip the plant-family robustness evaluation.")) -> None:
    """Design the hyperplane(s): loops, recovery error, margins, auto-rho, robustness; writes design.json and index.html."""
    from ..project import design_file

    res = _run(lambda say: design_file(file, out=out, family=not no_family, progress=say), quiet)
    if not quiet:
        typer.echo(res.summary())
        typer.echo(f"wrote {out}/index.html and {out}/design.json")


def simulate(file: Path = FileArg, out: Path = OutOpt, quiet: bool = QuietOpt,
             scenario: Optional[list[str]] = typer.Option(None, "--scenario", "-s", help="Run only this scenario (repeatable).")) -> None:
    """Simulate the file's scenarios under the design; writes figures, metrics.json and index.html."""
    from ..project import simulate_file

    res = _run(lambda say: simulate_file(file, out=out, scenarios=scenario or None, progress=say), quiet)
    if not quiet:
        typer.echo(res.summary())
        typer.echo(f"wrote {out}/index.html and {out}/metrics.json")


def sweep(file: Path = FileArg, out: Path = OutOpt, quiet: bool = QuietOpt) -> None:
    """Sweep the [sweep] alpha x rho grid: recovery error, crossover, margins, settling time (tables + heat maps)."""
    from ..project import sweep_file

    res = _run(lambda say: sweep_file(file, out=out, progress=say), quiet)
    if not quiet:
        typer.echo(res.summary())
        typer.echo(f"wrote {out}/index.html, {out}/sweep.csv and {out}/sweep.json")
