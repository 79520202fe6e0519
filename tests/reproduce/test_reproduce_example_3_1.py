"""``dvsc reproduce example-3.1``: Figures 3.4-3.6, 3.9-3.13, results.json, claims (Section 3.4)."""

from __future__ import annotations

import json

import pytest

from dvsc.reproduce import jsonable
from dvsc.reproduce.example_3_1 import STUDY_ARGS
from reproduce_helpers import get, load, run_dvsc

FIGS = ("3.4", "3.5", "3.6", "3.9", "3.10", "3.11", "3.12", "3.13")
CASES = ("athans/continuous", "odell/continuous", "athans/discrete", "odell/discrete")


@pytest.fixture(scope="module")
def out(tmp_path_factory):
    d = tmp_path_factory.mktemp("e31")
    p = run_dvsc("reproduce", "example-3.1", "--out", str(d), "--quiet")
    assert p.returncode == 0, p.stderr
    return d


@pytest.fixture(scope="module")
def study():
    from dvsc.studies.example_3_1 import run_example_3_1

    return run_example_3_1(**STUDY_ARGS)


def test_files_keys_claims(out):
    ex = out / "example-3.1"
    for n in FIGS:
        assert (ex / f"figure-{n}.png").read_bytes()[:4] == b"\x89PNG"
    doc = load(out, "example-3.1")
    assert json.loads(json.dumps(doc)) == doc
    res = doc["results"]
    for k in ("A", "B", "ts", "omega", "H", "cases", "rhos"):
        assert k in res, k
    for m in ("athans", "odell"):
        assert set(res["H"][m]) == {"continuous", "discrete"}
    for k in CASES:
        c = res["cases"][k]
        assert len(c["target_sigma"]) == len(res["omega"])
        assert [d["rho"] for d in c["designs"]] == list(STUDY_ARGS["rhos"])
        for d in c["designs"]:
            assert {"F", "riccati_residual", "sigma", "compensator_crossover"} <= set(d)
        assert {"settling_time_2pct", "steady_state_error", "overshoot_percent"} <= set(c["step"])
    ids = {c["id"] for c in doc["claims"]}
    assert {"example3_1.target_crossover", "example3_1.settling.continuous", "example3_1.settling.discrete",
            "example3_1.steady_state_error.continuous", "example3_1.steady_state_error.discrete"} <= ids
    assert all(c["verdict"] in ("agrees", "differs") and (c["verdict"] == "agrees" or c["reason"])
               for c in doc["claims"])


def test_numbers_equal_the_library(out, study):
    doc = load(out, "example-3.1")
    assert get(doc, "omega") == jsonable(study.omega)
    for c in study.cases:
        k = c.key
        assert get(doc, f"H.{c.method}.{'discrete' if c.discrete else 'continuous'}") == jsonable(c.target.H)
        rc = doc["results"]["cases"][k]
        assert rc["target_crossover"] == c.target_loop.crossover
        assert rc["target_sigma"] == jsonable(c.target_loop.sigma_loop)
        for dj, d, rec in zip(rc["designs"], c.designs, c.recovery):
            assert dj["F"] == jsonable(d.F)
            assert dj["riccati_residual"] == d.riccati_residual
            assert dj["sigma"] == jsonable(rec.compensator.sigma_loop)
        assert rc["step"]["settling_time_2pct"] == jsonable(c.step.metrics.settling_time)
    by_id = {c["id"]: c for c in doc["claims"]}
    xo = by_id["example3_1.target_crossover"]
    assert xo["value"]["athans/continuous"] == study.case("athans", False).target_loop.crossover
    assert xo["verdict"] == ("agrees" if all(7 <= v <= 13 for v in xo["value"].values()) else "differs")
