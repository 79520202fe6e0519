"""``dvsc reproduce section-2.1``: Figures 2.2, 2.3, 2.5 on the double integrator."""

from __future__ import annotations

import json

import numpy as np
import pytest

from dvsc.reproduce import jsonable
from dvsc.reproduce.section_2_1 import PARAMS
from dvsc.studies.section_2_1 import run_section_2_1
from reproduce_helpers import get, load, run_dvsc

FIGS = ("2.2", "2.3", "2.5")


@pytest.fixture(scope="module")
def out(tmp_path_factory):
    d = tmp_path_factory.mktemp("s21")
    p = run_dvsc("reproduce", "section-2.1", "--out", str(d), "--quiet")
    assert p.returncode == 0, p.stderr
    assert p.stdout == "" and p.stderr == ""
    return d


def test_files_figures_and_claims(out):
    ex = out / "section-2.1"
    for n in FIGS:
        assert (ex / f"figure-{n}.png").read_bytes()[:4] == b"\x89PNG"
    assert (out / "index.html").is_file() and (ex / "report.html").is_file()
    doc = load(out, "section-2.1")
    assert [f["number"] for f in doc["figures"]] == list(FIGS)
    assert doc["claims"] and all(c["verdict"] in ("agrees", "differs") for c in doc["claims"])
    assert all(c["reason"] for c in doc["claims"] if c["verdict"] == "differs")
    assert json.loads(json.dumps(doc)) == doc
    page = (ex / "report.html").read_text()
    for c in doc["claims"]:
        assert f'id="{c["id"]}"' in page


def test_numbers_equal_the_library(out):
    doc = load(out, "section-2.1")
    r = run_section_2_1(**PARAMS)
    assert get(doc, "analytic_reach_time") == r.analytic_reach_time
    assert get(doc, "ideal") == jsonable(r.ideal.to_dict())
    assert get(doc, "chattering") == jsonable(r.chattering.to_dict())
    assert get(doc, "boundary_layer") == jsonable(r.boundary_layer.to_dict())
    assert get(doc, "laws_source") == r.laws_source


def test_physics_of_the_three_runs():
    r = run_section_2_1(**PARAMS)
    # Figure 2.2: reaching time equals the closed form (m = 1, x0 = (1, 0): sqrt(3) - 1)
    assert r.analytic_reach_time == pytest.approx(np.sqrt(3) - 1, rel=1e-12)
    assert abs(r.ideal.reach_time - r.analytic_reach_time) <= 2 * r.ideal.h
    # Figure 2.3 chatters, Figure 2.5 does not
    assert r.chattering.after_reach_sign_changes > 20
    assert r.boundary_layer.after_reach_sign_changes <= 1 and r.boundary_layer.stayed_in_layer


def test_rerun_is_byte_identical(out, tmp_path):
    p = run_dvsc("reproduce", "section-2.1", "--out", str(tmp_path), "--quiet")
    assert p.returncode == 0, p.stderr
    for name in ["results.json", "report.html", *(f"figure-{n}.png" for n in FIGS)]:
        assert (tmp_path / "section-2.1" / name).read_bytes() == (out / "section-2.1" / name).read_bytes(), name
