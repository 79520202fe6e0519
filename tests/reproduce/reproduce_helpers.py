"""Helpers for the reproduce tests: run the real ``dvsc reproduce`` command."""

from __future__ import annotations

import json
import os
import subprocess
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[2]
VENV_DVSC = Path(sys.executable).with_name("dvsc")

# When the lead has not registered the command yet, run it through a typer app
# built the same way cli.py builds its own (register(app) on a fresh Typer).
_FALLBACK = (
    "import sys, typer\n"
    "from dvsc.commands.reproduce import register\n"
    "app = typer.Typer(add_completion=False)\n"
    "@app.callback()\n"
    "def _main():\n    pass\n"
    "register(app)\n"
    "app(sys.argv[1:], prog_name='dvsc')\n"
)


def reproduce_registered() -> bool:
    """True when ``dvsc.commands.register_all`` adds ``reproduce`` to the real CLI."""
    import typer

    from dvsc.commands import register_all

    app = typer.Typer()
    register_all(app)
    return any((c.name or getattr(c.callback, "__name__", "")) == "reproduce" for c in app.registered_commands)


def dvsc_command() -> list[str]:
    """argv prefix that runs ``dvsc`` (the console script when reproduce is registered)."""
    if reproduce_registered() and VENV_DVSC.exists():
        return [str(VENV_DVSC)]
    return [sys.executable, "-c", _FALLBACK]


def run_dvsc(*args: str, timeout: float = 300) -> subprocess.CompletedProcess:
    env = dict(os.environ, MPLBACKEND="Agg")
    return subprocess.run(
        [*dvsc_command(), *args], capture_output=True, text=True, timeout=timeout, env=env, cwd=ROOT
    )


def load(out: Path, key: str) -> dict:
    return json.loads((out / key / "results.json").read_text(encoding="utf-8"))


def get(doc: dict, dotted: str):
    """doc['results'] looked up by a dotted key path ('designs.0.F')."""
    cur = doc["results"]
    for part in dotted.split("."):
        cur = cur[int(part)] if isinstance(cur, list) else cur[part]
    return cur
