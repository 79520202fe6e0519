"""``dvsc tune FILE [--port P] [--no-browser] [--design J]``: the interactive tuner in the browser (issues 13, 17).

Order of work, so that a mistake costs nothing: the file is checked exactly
as ``dvsc check`` checks it (same messages, exit 2) and the port is tried
(one line naming it, exit 1) before anything is designed or served; then
the file's own design is computed once (this compiles the simulation
kernel), and the server starts on 127.0.0.1. Ctrl-C stops it (exit 130,
:mod:`dvsc.__main__`).

A two-actuator file (``[dual_stage]``) opens the dual-stage page
(:mod:`dvsc.tune.dual_app`): it starts from the choice of ``dvsc design``,
read from ``--design`` (a ``design.json`` of this file) or found by the
same searches first (about a minute on examples/dual_stage.toml).

This module is imported by ``dvsc --help``: it imports only typer at the top.
"""

from __future__ import annotations

import os
from pathlib import Path

import typer

#: Default port (Bokeh's).
DEFAULT_PORT = 5006


def register(app: typer.Typer) -> None:
    """Add ``tune`` to ``app``."""
    app.command("tune")(tune)


def _single_blas_thread() -> None:
    # The tuner solves many small problems (4- to 30-state Riccati equations, 700-point responses): with
    # OpenBLAS's default thread pool on this 2-core machine one update took 600 ms instead of 100 ms
    # (measured, benchmarks/bench_tune.py). The variable only acts before numpy is first imported.
    for var in ("OPENBLAS_NUM_THREADS", "OMP_NUM_THREADS", "MKL_NUM_THREADS"):
        os.environ.setdefault(var, "1")


def tune(
    file: Path = typer.Argument(..., help="Design file (TOML); see the README section 'Design files'.",
                                show_default=False),
    port: int = typer.Option(DEFAULT_PORT, "--port", "-p", help="Port on 127.0.0.1 (0: any free port)."),
    no_browser: bool = typer.Option(False, "--no-browser", help="Do not open a browser; print the URL only."),
    design: Path = typer.Option(None, "--design", help="Two-actuator files: a design.json that `dvsc design` wrote "
                                "for this file (start from its choice instead of searching again).",
                                show_default=False),
) -> None:
    """Tune alpha, rho, phi, the target filter and the observer in the browser, with live loops, step and readout."""
    _single_blas_thread()
    from ..project.api import check_file  # the command's body: dvsc --help imports none of the library
    from .project import _run  # the same messages and exit status as `dvsc check`

    chk = _run(lambda say: check_file(file), True)
    dual = getattr(chk, "kind", None) == "dual-stage"
    if design is not None and not dual:
        typer.echo(f"error: --design: only for two-actuator files ({file} has one actuator; its design takes "
                   "seconds)", err=True)
        raise typer.Exit(2)
    import importlib.util

    if importlib.util.find_spec("bokeh") is None:  # the optional extra "tune"
        typer.echo("error: dvsc tune needs Bokeh; install it: pip install 'dvsc[tune]'", err=True)
        raise typer.Exit(1)
    from ..tune.server import check_port, serve

    port = _run(lambda say: check_port(port), True)
    echo = lambda s: typer.echo(s, err=True)  # noqa: E731

    def start(say: object) -> None:
        if dual:
            from ..tune.dual_session import DualTuneSession  # the two-actuator page only for such a file

            echo(f"... loading {file} (two actuators; " + ("the choice of " + str(design) if design is not None
                                                          else "the searches of dvsc design first") + ")")
            session = DualTuneSession.load(file, design=design, progress=lambda x: echo(f"... {x}"))
            session.update(session.initial_settings())
        else:
            from ..tune.session import TuneSession  # the one-actuator page

            echo(f"... designing {file} once (compiles the simulation kernel)")
            session = TuneSession(chk)  # type: ignore[assignment]
            session.warm_up()
        serve(session, port=port, open_browser=not no_browser, say=echo)

    _run(start, True)
