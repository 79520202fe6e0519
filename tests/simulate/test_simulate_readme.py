"""The README's simulate snippet runs and prints what the README says it prints."""

from __future__ import annotations

import re
import subprocess
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[2]


def test_simulate_snippet_output_matches_readme(tmp_path):
    text = (ROOT / "README.md").read_text(encoding="utf-8")
    section = text.split("<!-- BEGIN simulate -->", 1)[1].split("<!-- END simulate -->", 1)[0]
    blocks = re.findall(r"```(\w*)\n(.*?)```", section, flags=re.S)
    code = next(b for lang, b in blocks if lang == "python")
    printed = next(b for lang, b in blocks if lang == "")
    p = subprocess.run([sys.executable, "-W", "ignore", "-c", code], capture_output=True, text=True, cwd=tmp_path,
                       timeout=300)
    assert p.returncode == 0, p.stderr
    assert p.stdout.strip() == printed.strip()
