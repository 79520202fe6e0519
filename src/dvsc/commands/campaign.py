"""``dvsc campaign FILE --out DIR``: a Monte Carlo campaign on Dask, resumable (issue 12).

The command parses its arguments and calls :func:`dvsc.campaign.run_campaign`,
showing a progress bar (chunks done / total, runs/s, time left) fed by the
completions of the Dask futures. Exit status: 0 done; 2 a problem of the file,
of its ``[campaign]`` or of an argument (one line per problem, before any
work); 1 any other failure (one line); 130 Ctrl-C. Run the same command again
after an interruption: the chunks already done are kept.

This module is imported by ``dvsc --help``: it imports only typer at the top.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any, Optional

import typer

__all__ = ["register", "campaign"]


def register(app: typer.Typer) -> None:
    """Add ``campaign`` to ``app``."""
    app.command("campaign")(campaign)


def _bar(quiet: bool) -> tuple[Any, Any]:
    """A rich progress bar on stderr and the callback that feeds it."""
    if quiet:
        return None, None
    from rich.console import Console
    from rich.progress import BarColumn, Progress, TextColumn

    from .._format import num

    bar = Progress(TextColumn("{task.description}"), BarColumn(), TextColumn("{task.fields[chunks]}"),
                   TextColumn("{task.fields[rate]}"), TextColumn("{task.fields[eta]}"),
                   console=Console(stderr=True), transient=False)
    task = None

    def update(p: Any) -> None:
        nonlocal task
        if task is None:
            bar.start()
            task = bar.add_task("campaign", total=p.total, chunks="", rate="", eta="")
        eta = p.eta
        left = "" if eta is None else (f"{num(eta)} s left" if eta < 120 else f"{num(eta / 60)} min left")
        bar.update(task, completed=p.done, chunks=f"{p.done}/{p.total} chunks",
                   rate=f"{num(p.runs_per_s)} runs/s" if p.new_runs else "", eta=left)

    return bar, update


def campaign(
    file: Path = typer.Argument(..., help="Design file (TOML) with a [campaign] section.", show_default=False),
    out: Path = typer.Option(..., "--out", "-o", help="Output directory: the campaign goes to OUT/campaign/ "
                             "(store.zarr, summary.json, index.html); run again to resume.", show_default=False),
    scheduler: Optional[str] = typer.Option(None, "--scheduler", help="Address of an existing Dask scheduler "
                                            "(tcp://host:port), used unchanged; default: a local cluster."),
    workers: Optional[int] = typer.Option(None, "--workers", min=1, help="Worker processes of the local cluster "
                                          "(default: the usable cores)."),
    restart: bool = typer.Option(False, "--restart", help="Discard the campaign in OUT/campaign and start again."),
    no_dask: bool = typer.Option(False, "--no-dask", help="Run the chunks in this process, one after another."),
    quiet: bool = typer.Option(False, "--quiet", "-q", help="Print only errors."),
) -> None:
    """Run a Monte Carlo campaign: members x seeds x design grid x scenarios (OUT/campaign/); a two-actuator file:
    members x seeds x its two controllers (dual-stage DVSC and baseline)."""
    from ..campaign.api import run_campaign  # the command's body: dvsc --help imports none of the library
    from ..errors import DesignFileError, InputError

    if scheduler is not None and workers is not None:
        typer.echo("error: give --scheduler (an existing cluster) or --workers (a local one), not both", err=True)
        raise typer.Exit(2)
    say = None if quiet else (lambda s: typer.echo(f"... {s}", err=True))
    bar, update = _bar(quiet)
    try:
        res = run_campaign(file, out, scheduler=scheduler, workers=workers, restart=restart,
                           engine="local" if no_dask else "dask", progress=update, say=say)
    except DesignFileError as exc:
        typer.echo(f"{exc.path}: {len(exc.problems)} problem(s)", err=True)
        for p in exc.problems:
            typer.echo(f"  {p}", err=True)
        raise typer.Exit(2)
    except InputError as exc:
        typer.echo(f"error: {(str(exc).strip().splitlines() or [type(exc).__name__])[0]}", err=True)
        raise typer.Exit(2)
    except Exception as exc:  # one-line reason, non-zero exit (no traceback for users)
        head = (str(exc).strip().splitlines() or [type(exc).__name__])[0]
        typer.echo(f"error: {type(exc).__name__}: {head}", err=True)
        raise typer.Exit(1)
    finally:
        if bar is not None:
            bar.stop()
    if not quiet:
        typer.echo(res.text())
        typer.echo(f"results: {res.out / 'index.html'}")
