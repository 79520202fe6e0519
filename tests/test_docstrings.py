"""Every exported function and class is documented in numpydoc form (issue 14.5).

For each public package, every name in ``__all__`` that is a function or a
class must have an Examples section with a doctest (``>>>``; pytest runs
them with ``--doctest-modules``); functions that take arguments also need
Parameters and Raises sections, and functions a Returns section (or Yields).
Classes need Parameters or Attributes. Constants are exempt.
"""

from __future__ import annotations

import importlib
import inspect

import pytest

PACKAGES = [
    "dvsc.lti",
    "dvsc.models",
    "dvsc.design",
    "dvsc.analysis",
    "dvsc.simulate",
    "dvsc.pipeline",
    "dvsc.report",
    "dvsc.examples",
    "dvsc.project",
    "dvsc.campaign",
    "dvsc.tune",
]


def _exported():
    for pkg in PACKAGES:
        mod = importlib.import_module(pkg)
        for name in getattr(mod, "__all__", []):
            obj = getattr(mod, name, None)
            if inspect.isfunction(obj) or inspect.isclass(obj):
                yield pytest.param(pkg, name, obj, id=f"{pkg}.{name}")


def _sections(doc: str) -> set[str]:
    lines = doc.splitlines()
    out = set()
    for a, b in zip(lines, lines[1:]):
        if b.strip() and set(b.strip()) == {"-"} and len(b.strip()) >= 3:
            out.add(a.strip())
    return out


def _has_params(fn) -> bool:
    try:
        sig = inspect.signature(fn)
    except (TypeError, ValueError):
        return False
    return any(p.name not in ("self", "cls") for p in sig.parameters.values())


@pytest.mark.parametrize("pkg,name,obj", list(_exported()))
def test_numpydoc_sections(pkg, name, obj):
    doc = inspect.getdoc(obj) or ""
    assert doc, f"{pkg}.{name} has no docstring"
    sec = _sections(doc)
    missing = []
    if "Examples" not in sec or ">>>" not in doc:
        missing.append("Examples (with a doctest)")
    if inspect.isfunction(obj):
        if _has_params(obj):
            missing += [s for s in ("Parameters", "Raises") if s not in sec]
        if not ({"Returns", "Yields"} & sec):
            missing.append("Returns")
    elif not ({"Parameters", "Attributes"} & sec):
        missing.append("Parameters or Attributes")
    assert not missing, f"{pkg}.{name}: docstring lacks {', '.join(missing)}"
