"""The README's tour snippet runs and prints what the README says it prints."""

from __future__ import annotations

import re
import subprocess
import sys

from examples_helpers import ROOT


def _tour() -> tuple[str, str]:
    text = (ROOT / "README.md").read_text(encoding="utf-8")
    section = text.split("<!-- BEGIN tour -->", 1)[1].split("<!-- END tour -->", 1)[0]
    blocks = re.findall(r"```(\w*)\n(.*?)```", section, flags=re.S)
    code = next(b for lang, b in blocks if lang == "python")
    printed = next(b for lang, b in blocks if lang == "")
    return code, printed


def test_tour_snippet_output_matches_readme(tmp_path):
    code, printed = _tour()
    assert len([ln for ln in code.splitlines() if ln.strip()]) <= 20
    p = subprocess.run([sys.executable, "-W", "ignore", "-c", code], capture_output=True, text=True, cwd=tmp_path,
                       timeout=300)
    assert p.returncode == 0, p.stderr
    assert p.stdout.strip() == printed.strip()
