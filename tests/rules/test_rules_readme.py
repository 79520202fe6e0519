"""The README's design-rules example runs and prints what it says (the RHP zero named with its kind)."""

from __future__ import annotations

import contextlib
import io
from pathlib import Path

import pytest

README = Path(__file__).resolve().parents[2] / "README.md"


@pytest.mark.slow
def test_readme_design_rules_example_runs():
    text = README.read_text()
    section = text.split("<!-- BEGIN design-rules -->")[1].split("<!-- END design-rules -->")[0]
    code = section.split("```python\n")[1].split("```")[0]
    out = io.StringIO()
    with contextlib.redirect_stdout(out):
        exec(compile(code, "README design-rules", "exec"), {})
    lines = out.getvalue().splitlines()
    assert "99.994 %" in lines[0] and "meets the floors" in lines[1]
    assert "('continuous-rhp', 2.727)" in lines[2] and "('sampling', 5.662)" in lines[2]
