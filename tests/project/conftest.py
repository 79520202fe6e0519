"""Shared fixtures: every command run once on every example file (through the CLI).

``runs[(example, command)]`` is ``(result, OUT/<command>)``: each example has one ``--out``
directory shared by its three commands (so ``simulate`` and ``sweep`` reuse the design
``design`` stored in ``OUT/.cache``, as a user's session would).

The runs are the slowest part of this area (each writes its figures), so
``runs`` computes an entry only when a test asks for it, once per test
session: with pytest-xdist the workers share one folder under the session's
base temporary directory, the first worker to ask for an entry computes it
(holding a file lock) and the others read its result from disk instead of
running the same command again.
"""

from __future__ import annotations

import fcntl
import json
from dataclasses import dataclass
from pathlib import Path

import pytest

EXAMPLES = Path(__file__).resolve().parents[2] / "examples"
EXAMPLE_FILES = ("chapter5.toml", "resonant_actuator.toml", "double_integrator.toml")
COMMANDS = ("design", "simulate", "sweep")


@pytest.fixture(scope="session")
def cli_app():
    """A fresh typer app with this area's commands (the lead registers them on ``dvsc``)."""
    import typer

    from dvsc.commands.init import register as register_init
    from dvsc.commands.project import register

    app = typer.Typer()

    @app.callback()
    def _main() -> None:  # keep sub-command names even with one command
        pass

    register(app)
    register_init(app)
    return app


@dataclass(frozen=True)
class CommandResult:
    """What the tests read from a ``CliRunner`` result (it may come from another worker)."""

    exit_code: int
    output: str
    exception: str | None


class _Runs:
    """``runs[(example, command)] -> (CommandResult, out_dir)``, computed on first use."""

    def __init__(self, app, root: Path) -> None:
        self._app = app
        self._root = root
        self._memo: dict[tuple[str, str], tuple[CommandResult, Path]] = {}

    def __getitem__(self, key: tuple[str, str]) -> tuple[CommandResult, Path]:
        if key in self._memo:
            return self._memo[key]
        ex, cmd = key
        if ex not in EXAMPLE_FILES or cmd not in COMMANDS:
            raise KeyError(key)
        stem = f"{Path(ex).stem}-{cmd}"
        d = self._root / Path(ex).stem
        done = self._root / f"{stem}.json"
        with open(self._root / f"{stem}.lock", "w") as lock:
            fcntl.flock(lock, fcntl.LOCK_EX)  # another worker computing it: wait, then reuse
            try:
                if not done.is_file():
                    from typer.testing import CliRunner

                    r = CliRunner().invoke(self._app, [cmd, str(EXAMPLES / ex), "--out", str(d)])
                    rec = {"exit_code": r.exit_code, "output": r.output,
                           "exception": None if r.exception is None else repr(r.exception)}
                    tmp = done.with_suffix(".tmp")
                    tmp.write_text(json.dumps(rec), encoding="utf-8")
                    tmp.replace(done)
                rec = json.loads(done.read_text(encoding="utf-8"))
            finally:
                fcntl.flock(lock, fcntl.LOCK_UN)
        out = (CommandResult(rec["exit_code"], rec["output"], rec["exception"]), d / cmd)
        self._memo[key] = out
        return out


@pytest.fixture(scope="session")
def runs(cli_app, tmp_path_factory, request):
    """``{(example, command): (result, out_dir)}`` for design, simulate and sweep on every example.

    Entries are computed lazily and once per session (shared between xdist
    workers through the session's base temporary directory).
    """
    base = tmp_path_factory.getbasetemp()
    if getattr(request.config, "workerinput", None) is not None:  # an xdist worker: share with the others
        base = base.parent
    root = base / "project-runs"
    root.mkdir(parents=True, exist_ok=True)
    return _Runs(cli_app, root)
