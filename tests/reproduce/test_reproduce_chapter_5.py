"""``dvsc reproduce chapter-5``: Figures 5.2, 5.7-5.11, results.json, claims (Chapter 5)."""

from __future__ import annotations

import json

import numpy as np
import pytest

from dvsc.reproduce import jsonable
from dvsc.reproduce.chapter_5 import DESIGN_ARGS
from reproduce_helpers import get, load, run_dvsc

FIGS = ("5.2", "5.7", "5.8", "5.9", "5.10", "5.11")


@pytest.fixture(scope="module")
def out(tmp_path_factory):
    d = tmp_path_factory.mktemp("ch5")
    p = run_dvsc("reproduce", "chapter-5", "--out", str(d), "--quiet")
    assert p.returncode == 0, p.stderr
    return d


@pytest.fixture(scope="module")
def design():
    from dvsc.studies.chapter_5 import run_chapter_5_design

    return run_chapter_5_design(**DESIGN_ARGS)


@pytest.fixture(scope="module")
def time_study():
    from dvsc.studies.chapter_5_time import run_chapter_5_time

    return run_chapter_5_time(rho=DESIGN_ARGS["rhos"][0], alpha=DESIGN_ARGS["alpha"])


def test_files_keys_claims(out):
    ex = out / "chapter-5"
    for n in FIGS:
        assert (ex / f"figure-{n}.png").read_bytes()[:4] == b"\x89PNG"
    doc = load(out, "chapter-5")
    assert json.loads(json.dumps(doc)) == doc
    res = doc["results"]
    for k in ("A", "B", "target", "constraints", "designs", "time_domain", "omega"):
        assert k in res, k
    assert {"M", "H", "crossover"} <= set(res["target"])
    assert set(res["constraints"]) >= {"alpha", "dt", "phi", "K", "gamma", "epsilon"}
    assert [d["rho"] for d in res["designs"]] == list(DESIGN_ARGS["rhos"])
    for d in res["designs"]:
        assert {"Q", "F", "G", "closed_loop_poles", "riccati_residual", "loop_crossover",
                "max_relative_error_db_below_crossover"} <= set(d)
    td = res["time_domain"]
    assert {"one_track", "ic_25", "seek_25"} <= set(td)
    assert {"settling_time", "peak_u"} <= set(td["one_track"])
    ids = {c["id"] for c in doc["claims"]}
    assert {"chapter5.target_crossover", "chapter5.one_track_settling", "chapter5.control_effort",
            "chapter5.eq_5_12", "chapter5.ic_25_leaves_and_returns", "chapter5.seek_25_leaves_and_returns",
            "chapter5.recovery.rho_1e+14", "chapter5.recovery.rho_1e+16", "chapter5.recovery.rho_1e+17"} <= ids
    for c in doc["claims"]:
        assert c["verdict"] in ("agrees", "differs")
        if c["verdict"] == "differs":
            assert c["reason"]


def test_numbers_equal_the_library(out, design, time_study):
    doc = load(out, "chapter-5")
    assert get(doc, "A") == jsonable(design.A) and get(doc, "B") == jsonable(design.B)
    assert get(doc, "target.M") == jsonable(design.target.M)
    assert get(doc, "target.H") == jsonable(design.target.H)
    assert get(doc, "target.crossover") == design.target_loop.crossover
    for dj, d, lp in zip(doc["results"]["designs"], design.designs, design.loops):
        assert dj["Q"] == jsonable(d.Q) and dj["F"] == jsonable(d.F) and dj["G"] == jsonable(d.G)
        assert dj["closed_loop_poles"] == jsonable(d.closed_loop_poles)  # complex as [re, im]
        assert dj["riccati_residual"] == d.riccati_residual
        assert dj["loop_crossover"] == lp.crossover
    one = time_study.one_track
    assert get(doc, "time_domain.one_track.settling_time") == one.settling_time()
    assert get(doc, "time_domain.one_track.peak_u") == one.peak_u()
    assert get(doc, "time_domain.ic_25.excursions") == jsonable(time_study.ic_25.excursions())
    by_id = {c["id"]: c for c in doc["claims"]}
    c = by_id["chapter5.one_track_settling"]
    assert c["value"] == pytest.approx(1e3 * one.settling_time(), rel=1e-15)
    assert c["verdict"] == ("agrees" if 3.15 <= c["value"] <= 5.85 else "differs")
    c = by_id["chapter5.target_crossover"]
    assert c["value"]["crossover"] == design.target_loop.crossover


def test_constraints_match_remark_5_1(out):
    cons = load(out, "chapter-5")["results"]["constraints"]
    assert cons["gamma"] == pytest.approx(3.2e-6, rel=1e-9)
    assert cons["epsilon"] == pytest.approx(0.92, rel=1e-9)
    assert cons["K"] == pytest.approx(40e-6 * 1.92, rel=1e-12)
    assert np.isfinite(cons["alpha"])
