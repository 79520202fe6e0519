"""Shared fixtures of the two-actuator design-file tests: the example file, a reduced copy, one CLI session.

The example (``examples/dual_stage.toml``) designs in about a minute (9 grid points, the baseline's
14 crossover pairs, 9 members); the commands are run on ``small``: the same file with one grid point
per search, two family members and short stroke-limited runs, so that the whole area stays well under
two minutes on one core. ``session`` runs ``dvsc design`` on it once (``OUT`` shared by the tests, as a
user's session would share it).
"""

from __future__ import annotations

from pathlib import Path

import pytest
from typer.testing import CliRunner

EXAMPLE = Path(__file__).resolve().parents[2] / "examples" / "dual_stage.toml"

#: (text of the example, replacement): one grid point per search, two members, short runs, a 2 x 1 sweep
REDUCTIONS = (
    ("crossover_hz = [2000.0, 2500.0, 3000.0]", "crossover_hz = [2000.0]"),
    ("pzt_noise = [0.3, 1.0, 3.0]", "pzt_noise = [0.3]"),
    ('kind = "decoupled"', 'kind = "decoupled"\nvcm_crossover_hz = [888.8888888888889]\n'
                           'pzt_crossover_hz = [3333.3333333333335]'),
    ('''temperatures = [
  { name = "cold", frequency = 1.03, damping = 0.8 },
  { name = "room", frequency = 1.0,  damping = 1.0 },
  { name = "hot",  frequency = 0.97, damping = 1.25 },
]
pzt_gain = [0.95, 1.0, 1.05]''', '''temperatures = [{ name = "cold", frequency = 1.03, damping = 0.8 }]
pzt_gain = [0.95, 1.05]'''),
    ("simulate_steps = 16384", "simulate_steps = 2048\ntransient_steps = 1024"),
    ("crossover_hz = { start = 1500.0, stop = 3500.0, num = 5 }\npzt_weight = [0.03, 0.1, 0.3]",
     "crossover_hz = [2000.0, 3000.0]\npzt_weight = [0.1]"),
)


def reduced(text: str) -> str:
    """The example with :data:`REDUCTIONS` applied (each must apply: the example and the tests move together)."""
    for old, new in REDUCTIONS:
        assert text.count(old) == 1, f"the example no longer contains {old!r}"
        text = text.replace(old, new)
    return text


@pytest.fixture(scope="session")
def small(tmp_path_factory) -> Path:
    p = tmp_path_factory.mktemp("dual") / "dual_small.toml"
    p.write_text(reduced(EXAMPLE.read_text(encoding="utf-8")), encoding="utf-8")
    return p


@pytest.fixture(scope="session")
def app():
    from dvsc.cli import app as dvsc_app

    return dvsc_app


def invoke(app, args: list) -> object:
    return CliRunner().invoke(app, [str(a) for a in args])


@pytest.fixture(scope="session")
def cli(app):
    """``cli(args)``: the dvsc app run in-process on ``args`` (paths as text)."""
    return lambda args: invoke(app, args)


@pytest.fixture(scope="session")
def example() -> Path:
    return EXAMPLE


@pytest.fixture(scope="session")
def session(app, small, tmp_path_factory):
    """``dvsc design small --out OUT`` once: ``(result, OUT)``."""
    out = tmp_path_factory.mktemp("dual_out") / "out"
    r = invoke(app, ["design", small, "--out", out])
    assert r.exit_code == 0, r.output + repr(r.exception)
    return r, out
