"""Unique, readable file names from user names (issue 16.2) and the one JSON writer."""

from __future__ import annotations

import json

import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from dvsc import _fs
from dvsc.errors import InputError


def test_the_reported_collision_is_suffixed_and_reported():
    # issue 16: these three all wrote unit-step.png (two figures lost, exit 0)
    u = _fs.unique_names(["Unit Step", "unit-step", "UNIT  step!!"], ext=".png")
    assert list(u.values()) == ["unit-step.png", "unit-step-2.png", "unit-step-3.png"]
    assert len(u.collisions) == 2
    assert "'UNIT  step!!'" in u.collisions[1] and "unit-step-3.png" in u.collisions[1]


def test_non_ascii_names_stay_readable_and_distinct():
    # issue 16: any two non-ASCII names both became scenario.png
    u = _fs.unique_names(["Sprungantwort über 2 ms", "Échelon unité", "ステップ応答", "階段"], ext=".png")
    assert list(u.values()) == ["sprungantwort-über-2-ms.png", "échelon-unité.png", "ステップ応答.png", "階段.png"]
    assert u.collisions == ()


def test_reserved_names_and_case_folding():
    u = _fs.unique_names(["Index", "design"], ext=".html", reserved=["index.html"])
    assert u["Index"] == "index-2.html" and "reserved file 'index.html'" in u.collisions[0]
    assert _fs.unique_names(["A", "a"])["a"] == "a-2"


def test_duplicates_and_non_strings_are_refused():
    with pytest.raises(InputError, match="given twice"):
        _fs.unique_names(["x", "x"])
    with pytest.raises(InputError, match="must be a string"):
        _fs.unique_names([1])


@settings(max_examples=50, deadline=None)
@given(st.lists(st.text(min_size=0, max_size=300), unique=True, max_size=12))
def test_any_names_give_unique_safe_file_names(names):
    u = _fs.unique_names(names, ext=".png")
    files = list(u.values())
    assert len({f.casefold() for f in files}) == len(files)
    for f in files:
        assert "/" not in f and "\0" not in f and not f.startswith((".", "-")) and len(f.encode()) <= 255
    assert len(u.collisions) == sum(1 for n in names if u[n] != _fs.slug(n) + ".png")


def test_dump_json_is_strict_and_sorted():
    import numpy as np

    text = _fs.dump_json({"b": np.array([1.0, np.nan]), "a": 1 + 2j, "c": float("-inf")})
    assert text.endswith("\n")
    assert json.loads(text) == {"a": [1.0, 2.0], "b": [1.0, "nan"], "c": "-inf"}
    assert list(json.loads(text)) == ["a", "b", "c"]
