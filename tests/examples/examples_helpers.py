"""Helpers for the examples tests: run the real ``dvsc`` command and read its output."""

from __future__ import annotations

import json
import os
import subprocess
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[2]
#: The console script of this environment (``dvsc``), the entry point users run.
DVSC = Path(sys.executable).with_name("dvsc")
KEYS = ("section-2.1", "example-2.1", "example-3.1", "chapter-5")


def run_dvsc(*args: str, env: dict | None = None, timeout: float = 300, module: bool = False) -> subprocess.CompletedProcess:
    """Run ``dvsc <args>`` (or ``python -m dvsc <args>``) in a subprocess."""
    cmd = [sys.executable, "-m", "dvsc"] if module else [str(DVSC)]
    e = dict(os.environ, MPLBACKEND="Agg")
    e.pop("DVSC_SIGINT_AT", None)
    e.pop("DVSC_KILL_AT", None)
    e.update(env or {})
    return subprocess.run([*cmd, *args], capture_output=True, text=True, timeout=timeout, env=e, cwd=ROOT)


def load(out: Path, key: str) -> dict:
    """The ``results.json`` document of one example."""
    return json.loads((out / key / "results.json").read_text(encoding="utf-8"))


def claims_by_id(doc: dict) -> dict:
    """``{claim id: claim dict}`` of one document."""
    return {c["id"]: c for c in doc["claims"]}


#: The output directory's lock file (dvsc._fs.lock): present after any run, never a result.
LOCK = ".dvsc.lock"


def snapshot(d: Path) -> dict:
    """Every file under ``d`` (relative path -> bytes), hidden ones included, except the lock file."""
    return {str(p.relative_to(d)): p.read_bytes() for p in sorted(d.rglob("*")) if p.is_file() and p.name != LOCK}


def listing(d: Path) -> list[str]:
    """Names in ``d`` (sorted), without the lock file."""
    return sorted(p.name for p in d.iterdir() if p.name != LOCK)
