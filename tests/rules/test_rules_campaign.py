"""``dvsc campaign`` of a ``[rules]`` file runs THE rules DVSC (the one ``dvsc design`` scores), from ``OUT/.cache``.

File: ``examples/rhp_zero_rules.toml`` (plain rules) with a track-following and a noise-free initial scenario
added. ``dvsc design --out`` stores the controller; the campaign reuses it without designing again, runs it
over members x seeds x scenarios (one point on the alpha / rho / phi axes: the controller's), and its runs
are those of ``dvsc simulate``: the deterministic step and regulation runs equal simulate's, the
track-following 3-sigma PES agrees with design's analytic figure within the simulated-vs-analytic tolerance
of test_rules_simulate_cache.py. A kill between a region and its marker resumes to the same store; a Dask
LocalCluster gives the same store as the in-process engine; a design grid or a seek scenario is refused
before any work.
"""

from __future__ import annotations

import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
import zarr

from dvsc.campaign import run_campaign
from dvsc.campaign.store import STORE_NAME
from dvsc.errors import DesignFileError
from dvsc.project import api, rules_run

ROOT = Path(__file__).resolve().parents[2]
PLAIN = ROOT / "examples" / "rhp_zero_rules.toml"
TS = 40e-6
#: 2^16 steps: the simulated 3-sigma of a loop is within a few % of its analytic value
#: (the same estimate and tolerance as test_rules_simulate_cache.py).
STEPS = 1 << 16
SIM_REL = 0.05
#: The same deterministic run in simulate_loop and in a campaign's batch kernel (fused multiply-adds aside).
SAME_RUN_REL = 1e-9
SCENARIOS = f"""
[[scenarios]]
name = "tf"
kind = "track-following"
duration = {STEPS * TS!r}

[[scenarios]]
name = "from 0.05"
kind = "initial"
initial_output = 0.05
duration = 0.01
  [[scenarios.disturbances]]
  kind = "bias"
  value = 0.001
"""
CAMPAIGN = """
[campaign]
members = "nominal"
seeds = 2
chunk_size = 1
scenarios = ["tf", "one-track step", "from 0.05"]
"""


def _file(d: Path, extra: str = "", campaign: str = CAMPAIGN) -> Path:
    f = d / "rules_campaign.toml"
    f.write_text(PLAIN.read_text(encoding="utf-8") + SCENARIOS + extra + campaign, encoding="utf-8")
    return f


def _forbid_design(monkeypatch):
    def fail(*a, **k):
        raise AssertionError("the [rules] controller was designed again")

    monkeypatch.setattr(rules_run, "rules_design", fail)


def _store(out: Path) -> dict:
    g = zarr.open_group(str(out / "campaign" / STORE_NAME), mode="r")
    return {k: np.asarray(g[k][...]) for k in g.array_keys()}


@pytest.fixture(scope="module")
def designed(tmp_path_factory):
    """``dvsc design --out`` of the file, ``dvsc simulate`` of it, and the campaign (in-process engine)."""
    d = tmp_path_factory.mktemp("h29-rules-campaign")
    f = _file(d)
    out = d / "out"
    run = api.design_file(f, out=out)
    sim = api.simulate_file(f, out=out, scenarios=["one-track step", "from 0.05"])
    mp = pytest.MonkeyPatch()
    _forbid_design(mp)  # the campaign reuses the stored controller
    try:
        res = run_campaign(f, out, engine="local")
    finally:
        mp.undo()
    return f, out, run, sim, res


def test_the_campaign_runs_the_rules_controller(designed):
    f, out, run, sim, res = designed
    k = run.servo.controllers["DVSC"]
    s = res.summary
    assert "[rules] (issue 11) controller that dvsc design scores" in s["controller"]
    assert "reused from" in s["controller"] and s["controller"] in res.text()
    assert s["controller"] in (out / "campaign" / "index.html").read_text(encoding="utf-8")
    assert not any("[dvsc] / [hyperplane] design (its" in w for w in s["warnings"])
    st = _store(out)
    assert st["alpha"].tolist() == [k.law.alpha] and st["phi"].tolist() == [k.law.phi]
    assert st["rho"].tolist() == [run.rules.rho]
    assert np.array_equal(st["G"][0, 0, 0], k.law.G) and st["K"][0, 0, 0] == k.law.K
    assert st["stable"].all() and st["linear_stable"].all()
    names = [str(x) for x in st["scenario"]]
    tf = st["three_sigma_pes"][0, :, 0, 0, 0, names.index("tf")]
    analytic = run.servo.nominal["DVSC"].three_sigma
    assert tf == pytest.approx(np.full(2, analytic), rel=SIM_REL)  # each seed: the analytic loop of design
    assert tf[0] != tf[1]  # two realizations of the disturbances
    runs = {r.scenario.name: r.metrics for r in sim.runs}
    for nm in ("one-track step", "from 0.05"):  # no random signal: the very run of dvsc simulate, every seed
        j = names.index(nm)
        m = runs[nm]
        for metric, want in (("three_sigma_pes", m["three_sigma"]), ("settling_time", m["settling_time"]),
                             ("peak_u", m["peak_u"]), ("fraction_outside", m["fraction_outside"])):
            got = st[metric][0, :, 0, 0, 0, j]
            assert got == pytest.approx(np.full(2, want), rel=SAME_RUN_REL), (nm, metric)


def test_a_killed_rules_campaign_resumes_to_the_same_store(designed, tmp_path):
    f, out, *_ = designed
    ref = _store(out)
    mine = tmp_path / "out"
    mine.mkdir()
    (mine / ".cache").mkdir()
    for p in (out / ".cache").iterdir():  # the stored controller, as dvsc design left it
        (mine / ".cache" / p.name).write_bytes(p.read_bytes())
    code = f"from dvsc.campaign import run_campaign; run_campaign({str(f)!r}, {str(mine)!r}, engine='local')"
    e = dict(os.environ, DVSC_KILL_AT="campaign.region#3")
    r = subprocess.run([sys.executable, "-c", code], env=e, capture_output=True, text=True, timeout=300)
    assert r.returncode == 137, r.stderr[-2000:]
    said: list[str] = []
    res = run_campaign(f, mine, engine="local", say=said.append)
    assert (res.kept, res.computed, res.rejected) == (2, 4, 0)
    assert any(x.startswith("resuming: 2 of 6 chunks kept") for x in said)
    got = _store(mine)
    for k, v in ref.items():
        assert np.array_equal(got[k], v, equal_nan=v.dtype.kind == "f"), k


def test_a_local_cluster_gives_the_same_store(designed, tmp_path):
    import logging

    from distributed import Client, LocalCluster

    f, out, *_ = designed
    ref = _store(out)
    mine = tmp_path / "out"
    (mine / ".cache").mkdir(parents=True)
    for p in (out / ".cache").iterdir():
        (mine / ".cache" / p.name).write_bytes(p.read_bytes())
    with LocalCluster(n_workers=1, threads_per_worker=1, processes=True, dashboard_address=":0",
                      silence_logs=logging.ERROR) as cl, Client(cl) as client:
        res = run_campaign(f, mine, client=client)
    assert res.computed == 6 and res.summary["run"]["engine"] == "Dask (1 workers)"
    got = _store(mine)
    for k, v in ref.items():
        assert np.array_equal(got[k], v, equal_nan=v.dtype.kind == "f"), k


def test_a_design_grid_with_rules_is_refused_before_any_work(tmp_path, monkeypatch):
    _forbid_design(monkeypatch)
    f = _file(tmp_path, campaign=CAMPAIGN + "alpha = [-0.5, -0.7]\nphi = \"as designed\"\n")
    (tmp_path / "out").mkdir()
    with pytest.raises(DesignFileError, match=r"campaign\.alpha = \[-0\.5, -0\.7\]: a file with \[rules\] runs the "
                                              r"one \[rules\] controller") as e:
        run_campaign(f, tmp_path / "out", engine="local")
    assert len(e.value.problems) == 1  # "as designed" is no grid
    assert not (tmp_path / "out" / "campaign").exists()


def test_a_seek_scenario_is_refused_before_any_work(tmp_path, monkeypatch):
    _forbid_design(monkeypatch)
    seek = '\n[[scenarios]]\nname = "seek"\nkind = "seek"\namplitude = 0.1\nduration = 0.005\n'
    f = _file(tmp_path, seek, CAMPAIGN.replace('"from 0.05"]', '"from 0.05", "seek"]'))
    (tmp_path / "out").mkdir()
    with pytest.raises(DesignFileError, match=r"campaign\.scenarios: 'seek' is a seek scenario: the \[rules\] DVSC"):
        run_campaign(f, tmp_path / "out", engine="local")
    assert not (tmp_path / "out" / "campaign" / STORE_NAME).exists()
