"""dvsc.analysis loads its names on first use (issue 15.4: the `dvsc check` start-up budget)."""

from __future__ import annotations

import subprocess
import sys

import numpy as np

import dvsc.analysis as an


def _run(code: str) -> str:
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    return out.stdout.strip()


def test_the_zero_classification_does_not_load_scipy_optimize_or_the_searches():
    code = (
        "import sys, numpy as np\n"
        "from dvsc.analysis.zeros import classify_zeros\n"
        "from dvsc._validate import SystemData\n"
        "A = np.array([[1.0, 1e-3], [0.0, 1.0]]); B = np.array([[5e-7], [1e-3]]); C = np.array([[1.0, 0.0]])\n"
        "Ac = np.array([[0.0, 1.0], [0.0, 0.0]]); Bc = np.array([[0.0], [1.0]])\n"
        "zi = classify_zeros(SystemData(A, B, C, np.zeros((1, 1)), 1e-3),\n"
        "                    continuous=SystemData(Ac, Bc, C, np.zeros((1, 1)), None))\n"
        "print(zi[0].kind, 'scipy.optimize' in sys.modules, 'dvsc.analysis.crossover' in sys.modules,\n"
        "      'dvsc.analysis.margins' in sys.modules)\n"
    )
    assert _run(code) == "integrator-pair(-1) False False False"


def test_margins_stays_the_function_whatever_is_imported_first():
    code = (
        "from dvsc.analysis.margins import Margins\n"
        "import dvsc.analysis.margins as m\n"
        "from dvsc.analysis import margins\n"
        "import dvsc.analysis as an\n"
        "print(callable(margins), margins is an.margins, m is margins, margins.__module__)\n"
    )
    assert _run(code) == "True True True dvsc.analysis.margins"


def test_every_public_name_resolves():
    for name in an.__all__:
        obj = getattr(an, name)
        assert obj is not None and name in dir(an)
    assert an.transmission_zeros([[0.5]], [[1.0]], [[1.0]], [[1.0]]).round(12).tolist() == [-0.5 + 0j]
    assert callable(an.sigma_batch) and an.Margins.__name__ == "Margins"
