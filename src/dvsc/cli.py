"""The ``dvsc`` command line: parse, call the library, print or write.

Each command group lives in its own module under ``dvsc.commands`` and is
registered here, so this file stays a list. Importing it must stay cheap
(no numpy, matplotlib or numba): command bodies import the library.
"""

from __future__ import annotations

import sys

import typer

app = typer.Typer(
    name="dvsc",
    help="Discrete sliding-mode control with loop-transfer-recovery hyperplane design.",
    no_args_is_help=True,
    add_completion=False,
    pretty_exceptions_enable=False,
)


def _version(value: bool) -> None:
    if value:
        from . import __version__

        typer.echo(f"dvsc {__version__}")
        raise typer.Exit()


@app.callback()
def _main(
    version: bool = typer.Option(False, "--version", callback=_version, is_eager=True,
                                 help="Print the dvsc version and exit."),
) -> None:
    """dvsc: design, analyse and simulate discrete sliding-mode controllers."""


def _register() -> None:
    from .commands import register_all

    register_all(app)


_register()


def run(argv: list[str] | None = None) -> int:
    """Run the app and return its exit status; Ctrl-C gives one line and 130.

    Click's standalone mode turns ``KeyboardInterrupt`` into "Aborted!" and
    status 1, so the app runs with ``standalone_mode=False`` and this
    function prints usage errors and maps exits itself.
    """
    try:
        rv = app(args=argv, prog_name="dvsc", standalone_mode=False)
    except typer.Exit as exc:
        return int(exc.exit_code)
    except typer.Abort:
        sys.stderr.write("dvsc: interrupted\n")
        return 130
    except typer.TyperException as exc:  # usage errors: typer's own message, without pydantic's prefix
        msg = getattr(exc, "message", None)
        if isinstance(msg, str) and msg.startswith("Value error, "):
            exc.message = msg[len("Value error, "):]
        exc.show()
        return int(getattr(exc, "exit_code", 2))
    return int(rv) if isinstance(rv, int) else 0


if __name__ == "__main__":  # pragma: no cover
    sys.exit(run())
