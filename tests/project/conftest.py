"""Shared fixtures: every command run once on every example file (through the CLI)."""

from __future__ import annotations

from pathlib import Path

import pytest

EXAMPLES = Path(__file__).resolve().parents[2] / "examples"
EXAMPLE_FILES = ("chapter5.toml", "resonant_actuator.toml", "double_integrator.toml")


@pytest.fixture(scope="session")
def cli_app():
    """A fresh typer app with this area's commands (the lead registers them on ``dvsc``)."""
    import typer

    from dvsc.commands.project import register

    app = typer.Typer()

    @app.callback()
    def _main() -> None:  # keep sub-command names even with one command
        pass

    register(app)
    return app


@pytest.fixture(scope="session")
def runs(cli_app, tmp_path_factory):
    """``{(example, command): (result, out_dir)}`` for design, simulate and sweep on every example."""
    from typer.testing import CliRunner

    runner = CliRunner()
    root = tmp_path_factory.mktemp("project-runs")
    out = {}
    for ex in EXAMPLE_FILES:
        for cmd in ("design", "simulate", "sweep"):
            d = root / f"{Path(ex).stem}-{cmd}"
            r = runner.invoke(cli_app, [cmd, str(EXAMPLES / ex), "--out", str(d)])
            out[(ex, cmd)] = (r, d)
    return out
