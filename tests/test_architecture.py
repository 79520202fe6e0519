"""Architecture checks (issue 14): the layer contract holds and modules stay small.

The layer order is declared in pyproject.toml ([tool.importlinter]); a back
edge (a low layer importing a higher one) fails here, in the README's test
command, not only in a separate CI step.
"""

from __future__ import annotations

import shutil
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
SRC = ROOT / "src" / "dvsc"
#: "No module over ~600 lines" (issue 14); generated or data modules get no exemption.
MAX_LINES = 600


def test_import_layers_hold():
    exe = shutil.which("lint-imports") or str(Path(sys.executable).with_name("lint-imports"))
    if not Path(exe).exists():
        pytest.fail("lint-imports (import-linter) is not installed; it is in the [test] extra")
    proc = subprocess.run([exe, "--no-cache"], cwd=ROOT, capture_output=True, text=True, timeout=300)
    assert proc.returncode == 0, proc.stdout[-4000:] + proc.stderr[-2000:]


def test_no_module_over_600_lines():
    big = {}
    for p in sorted(SRC.rglob("*.py")):
        n = sum(1 for _ in p.open(encoding="utf-8"))
        if n > MAX_LINES:
            big[str(p.relative_to(ROOT))] = n
    assert not big, f"modules over {MAX_LINES} lines: {big}"
