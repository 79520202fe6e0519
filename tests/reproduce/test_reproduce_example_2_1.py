"""``dvsc reproduce example-2.1``: Figures 2.10-2.14, results.json, claims (Section 2.5.3)."""

from __future__ import annotations

import json

import pytest

from dvsc.reproduce import jsonable
from dvsc.reproduce.example_2_1 import STUDY_ARGS
from reproduce_helpers import get, load, run_dvsc

FIGS = ("2.10", "2.11", "2.12", "2.13", "2.14")
KEYS = ("A", "B", "F", "G", "sliding_poles", "F_d", "p_ref", "windage_actual", "windage_observer",
        "off_track_percent", "off_track_percent_steady", "error_ratio", "bias_observer", "disturbance_observer")


@pytest.fixture(scope="module")
def out(tmp_path_factory):
    d = tmp_path_factory.mktemp("e21")
    p = run_dvsc("reproduce", "example-2.1", "--out", str(d), "--quiet")
    assert p.returncode == 0, p.stderr
    return d


@pytest.fixture(scope="module")
def study():
    from dvsc.studies.example_2_1 import run_example_2_1

    return run_example_2_1(**STUDY_ARGS)


def test_files_keys_claims(out):
    ex = out / "example-2.1"
    for n in FIGS:
        assert (ex / f"figure-{n}.png").read_bytes()[:4] == b"\x89PNG"
    doc = load(out, "example-2.1")
    for k in KEYS:
        assert k in doc["results"], k
    assert json.loads(json.dumps(doc)) == doc
    assert doc["seeds"] == {"model_based_disturbance": STUDY_ARGS["seed"]}
    ids = {c["id"] for c in doc["claims"]}
    for scenario in ("bias_vibration", "model_based"):
        for ff in ("none", "bias", "disturbance_state"):
            assert f"example2_1.{scenario}.{ff}" in ids
    assert "example2_1.error_ratio" in ids
    for c in doc["claims"]:
        assert c["verdict"] in ("agrees", "differs")
        if c["verdict"] == "differs":
            assert c["reason"]
    assert "index.html" in {p.name for p in out.iterdir()}


def test_numbers_equal_the_library(out, study):
    doc = load(out, "example-2.1")
    d = study.design
    assert get(doc, "A") == jsonable(d.A)
    assert get(doc, "B") == jsonable(d.B)
    assert get(doc, "F") == jsonable(d.F)
    assert get(doc, "G") == jsonable(d.G)
    assert get(doc, "sliding_poles") == jsonable(d.sliding_poles)  # complex as [re, im]
    assert get(doc, "F_d") == jsonable(d.F_d)
    assert get(doc, "p_ref") == d.p_ref
    assert get(doc, "windage_observer") == jsonable(d.windage_observer)
    assert get(doc, "off_track_percent") == jsonable(study.off_track)
    assert get(doc, "off_track_percent_steady") == jsonable(study.off_track_steady)
    assert get(doc, "error_ratio") == study.error_ratio
    by_id = {c["id"]: c for c in doc["claims"]}
    steady = study.off_track_steady
    c = by_id["example2_1.bias_vibration.bias"]
    assert c["value"]["steady"] == steady["bias_vibration"]["bias"]
    assert c["verdict"] == ("agrees" if steady["bias_vibration"]["bias"] < 1.0 else "differs")
    c = by_id["example2_1.model_based.disturbance_state"]
    assert c["value"]["steady"] == steady["model_based"]["disturbance_state"]
