"""The ``dvsc`` command line: parse, call the library, print or write.

Each command group lives in its own module under ``dvsc.commands`` and is
registered here, so this file stays a list.
"""

from __future__ import annotations

import typer

app = typer.Typer(
    name="dvsc",
    help="Discrete sliding-mode control with loop-transfer-recovery hyperplane design.",
    no_args_is_help=True,
    add_completion=False,
)


@app.callback()
def _main() -> None:
    """dvsc: design, analyse and simulate discrete sliding-mode controllers."""


def _register() -> None:
    from .commands import register_all

    register_all(app)


_register()

if __name__ == "__main__":  # pragma: no cover
    app()
