"""``dvsc check / design / simulate / sweep FILE``: commands on design files.

The commands only parse their arguments and call the Python equivalents in
:mod:`dvsc.project` (``check_file``, ``design_file``, ``simulate_file``,
``sweep_file``). Exit status: 0 done; 2 a problem of the file or of an
argument (one line per problem, with the file and the key path, printed
before any design work); 1 any other failure (one line, no traceback); 130
Ctrl-C (:mod:`dvsc.__main__`).

This module is imported by ``dvsc --help``: it imports only typer at the top.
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


FileArg = typer.Argument(..., help="Design file (TOML); see the README section 'Design files' or `dvsc init`.",
                         show_default=False)
OutOpt = typer.Option(..., "--out", "-o", help="Output directory: the result goes to OUT/<command>/ (replaced "
                      "atomically), with OUT/index.html linking the results.", show_default=False)
QuietOpt = typer.Option(False, "--quiet", "-q", help="Print only errors.")
DesignOpt = typer.Option(None, "--design", help="Reuse the design of a design.json written by `dvsc design` for this "
                         "file (default: reuse OUT/.cache when it matches the file).")


def _run(fn: Callable, quiet: bool):
    from ..errors import DesignFileError, InputError

    say = None if quiet else (lambda s: typer.echo(f"... {s}", err=True))
    try:
        return fn(say)
    except DesignFileError as exc:
        typer.echo(f"{exc.path}: {len(exc.problems)} problem(s)", err=True)
        for p in exc.problems:
            typer.echo(f"  {p}", err=True)
        raise typer.Exit(2)
    except InputError as exc:  # a bad argument (an --out that is a file ...): one line, before any work
        typer.echo(f"error: {(str(exc).strip().splitlines() or [type(exc).__name__])[0]}", err=True)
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
    """Validate a design file (schema, DVSC constraints, plant) without designing anything."""
    from ..project.api import check_file  # the command's body: dvsc --help imports none of the library

    res = _run(lambda say: check_file(file), quiet)
    if as_json:
        from .._fs import dump_json

        typer.echo(dump_json(res.to_dict()), nl=False)
    elif not quiet:
        typer.echo(res.summary())


def design(file: Path = FileArg, out: Path = OutOpt, quiet: bool = QuietOpt,
           no_family: bool = typer.Option(False, "--no-family", help="Skip the plant-family robustness evaluation.")
           ) -> None:
    """Design the hyperplane(s): loops, recovery error, margins, auto-rho, robustness (OUT/design/)."""
    from ..project.api import design_file

    res = _run(lambda say: design_file(file, out=out, family=not no_family, progress=say), quiet)
    if not quiet:
        typer.echo(res.summary())
        typer.echo(f"wrote {out / 'design'}/ (index.html, design.json, figures) and {out / 'index.html'}")


def simulate(file: Path = FileArg, out: Path = OutOpt, quiet: bool = QuietOpt,
             scenario: Optional[list[str]] = typer.Option(None, "--scenario", "-s",
                                                          help="Run only this scenario (repeatable)."),
             design_json: Optional[Path] = DesignOpt) -> None:
    """Simulate the file's scenarios under the design (OUT/simulate/: figures, metrics.json, index.html)."""
    from ..project.api import simulate_file

    res = _run(lambda say: simulate_file(file, out=out, scenarios=scenario or None, design=design_json, progress=say),
               quiet)
    if not quiet:
        typer.echo(res.summary())
        typer.echo(f"wrote {out / 'simulate'}/ (index.html, metrics.json, one figure per scenario)")


def sweep(file: Path = FileArg, out: Path = OutOpt, quiet: bool = QuietOpt,
          design_json: Optional[Path] = DesignOpt) -> None:
    """Sweep the file's alpha x rho grid (its sweep section): recovery error, crossover, margins, settling time."""
    from ..project.api import sweep_file

    res = _run(lambda say: sweep_file(file, out=out, design=design_json, progress=say), quiet)
    if not quiet:
        typer.echo(res.summary())
        typer.echo(f"wrote {out / 'sweep'}/ (index.html, sweep.csv, sweep.json, heat maps)")
