"""The resonant-drive example through the CLI, once per test session: check, design, simulate, sweep, export.

``example_runs[command]`` is ``(exit code, output, OUT/<command>)``; all commands share one ``--out``
directory (simulate, sweep and export reuse the design stored by design in ``OUT/.cache``).
"""

from __future__ import annotations

import json
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[2]
EXAMPLE = ROOT / "examples" / "resonant_drive.toml"
ORDER = ("check", "design", "simulate", "sweep", "export")


@pytest.fixture(scope="session")
def servo_app():
    import typer

    from dvsc.commands.export import register as register_export
    from dvsc.commands.project import register

    app = typer.Typer()

    @app.callback()
    def _main() -> None:
        pass

    register(app)
    register_export(app)
    return app


class _Runs:
    def __init__(self, app, out: Path):
        self.app, self.out, self.memo = app, out, {}

    def __getitem__(self, cmd: str):
        if cmd not in self.memo:
            from typer.testing import CliRunner

            for c in ORDER[: ORDER.index(cmd) + 1]:  # in order: design first, the others reuse it
                if c in self.memo:
                    continue
                args = [c, str(EXAMPLE)] + ([] if c == "check" else ["--out", str(self.out)])
                r = CliRunner().invoke(self.app, args)
                self.memo[c] = (r.exit_code, r.output, self.out / c)
        return self.memo[cmd]


@pytest.fixture(scope="session")
def example_runs(servo_app, tmp_path_factory):
    return _Runs(servo_app, tmp_path_factory.mktemp("resonant-drive"))


@pytest.fixture(scope="session")
def design_doc(example_runs):
    code, out, d = example_runs["design"]
    assert code == 0, out
    return json.loads((d / "design.json").read_text(encoding="utf-8"))
