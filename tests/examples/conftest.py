"""Fixtures of the examples tests: one real ``dvsc reproduce all`` run shared by the session."""

from __future__ import annotations

import sys
from pathlib import Path

import pytest

sys.path.insert(0, str(Path(__file__).parent))  # examples_helpers (no __init__.py in tests/)

from examples_helpers import KEYS, load, run_dvsc  # noqa: E402


@pytest.fixture(scope="session")
def reproduced(tmp_path_factory) -> Path:
    """``dvsc reproduce all --out DIR --quiet`` through the console script, once per session."""
    out = tmp_path_factory.mktemp("reproduce") / "results"
    p = run_dvsc("reproduce", "all", "--out", str(out), "--quiet", timeout=600)
    assert p.returncode == 0, p.stderr
    assert p.stdout == "" and p.stderr == ""  # --quiet
    return out


@pytest.fixture(scope="session")
def docs(reproduced) -> dict:
    """``{example key: results.json document}``."""
    return {k: load(reproduced, k) for k in KEYS}


class _Reports(dict):
    """``{key: ExampleReport}`` computed in this process on first use (``dvsc.examples.compute``)."""

    def __missing__(self, key: str):
        from dvsc.examples import compute

        self[key] = compute(key)
        return self[key]


@pytest.fixture(scope="session")
def reports() -> _Reports:
    """The examples computed in-process, shared by the tests that need the study objects."""
    return _Reports()
