"""Issue 12, Done when: a bad ``[campaign]`` gives key-path errors like the rest of the file; oversized
requests are refused with the estimate, before any design work."""

from __future__ import annotations

import time

import pytest
from campaign_helpers import campaign_text, write_campaign

from dvsc.campaign import run_campaign
from dvsc.campaign.load import load_campaign
from dvsc.errors import DesignFileError


def _problems(path) -> list[str]:
    with pytest.raises(DesignFileError) as ei:
        load_campaign(path)
    return [p.split(": ", 1)[1] for p in ei.value.problems]


def test_structural_problems_each_with_its_key_path(tmp_path):
    f = write_campaign(tmp_path, seeds="[1, 1]", alpha='"designed"', metrics='["3sigma"]', chunk_size="0",
                       horizon="-1.0", colour='"red"', members='"all"')
    got = _problems(f)
    assert "campaign.seeds = [1, 1]: expected the disturbance realizations: a count (seeds 0, 1, ...) or a list of " \
           "distinct integers >= 0 (each seed once; repeated: 1)" in got
    assert any(p.startswith("campaign.alpha = 'designed': expected 'as designed'") for p in got)
    assert any(p.startswith("campaign.metrics = ['3sigma']: expected the per-run figures to keep") and
               "('3sigma' is not one)" in p for p in got)
    assert any(p.startswith("campaign.chunk_size = 0: expected runs per chunk") for p in got)
    assert any(p.startswith("campaign.horizon = -1.0: expected the simulated time") for p in got)
    assert any(p.startswith("campaign.colour: unknown key") for p in got)
    assert any(p.startswith("campaign.members = 'all': expected one of 'both', 'family', 'nominal'") for p in got)
    assert len(got) == 7


def test_campaign_and_file_problems_reported_together(tmp_path):
    text = campaign_text(seeds="0").replace("phi = 1e-3", "phi = -1e-3")
    (tmp_path / "c.toml").write_text(text)
    got = _problems(tmp_path / "c.toml")
    assert any(p.startswith("dvsc.phi") for p in got)
    assert any(p.startswith("campaign.seeds = 0") for p in got)


def test_problems_against_the_rest_of_the_file(tmp_path):
    got = _problems(write_campaign(tmp_path, scenarios='["unit stp"]', rho="[1e2, 1e4]", keep_series="true"))
    assert "campaign.scenarios = ['unit stp']: expected names of [[scenarios]]; 'unit stp' is not one; scenarios " \
           "are: step with force noise, track following" in got
    assert "campaign.keep_series = true: the stored trajectories need one length: give campaign.horizon" in got
    # rho grid with a qLTR file is fine; with a placement hyperplane it is not
    text = campaign_text(rho="[1e2, 1e4]").replace('method = "qltr"\nrho = [1e6]',
                                                     'method = "placement"\npoles = [0.9]')
    (tmp_path / "p.toml").write_text(text)
    assert _problems(tmp_path / "p.toml") == [
        "campaign.rho: a rho grid needs hyperplane.method = 'qltr' (this file's is 'placement'); use 'as designed'"]
    text = campaign_text(phi="[1e-3, 2e-3]").replace("phi = 1e-3\n", "K = 5e-4\n", 1)
    (tmp_path / "k.toml").write_text(text)
    assert _problems(tmp_path / "k.toml") == [
        "campaign.phi: a grid of phi needs dvsc.phi among the three given DVSC values (given: alpha, dt, K); the "
        "others are kept and the rest re-solved"]


def test_campaign_family_key_paths(tmp_path):
    text = campaign_text(members='"both"') + '[campaign.family]\ncombine = "union"\n[[campaign.family.members]]\n' \
        'name = "x"\n"plant.nm[0]" = 1.1\n[campaign.family.factors]\nfrequency = [0.9]\n'
    (tmp_path / "f.toml").write_text(text)
    got = _problems(tmp_path / "f.toml")
    assert any(p.startswith("campaign.family.members[0].\"plant.nm[0]\": 'plant.nm[0]' is not a plant value") and
               "did you mean 'plant.num[0]'" in p for p in got)
    assert any(p.startswith("campaign.family.factors.frequency: is a factor on the flexible modes") for p in got)


def test_no_campaign_section(tmp_path):
    text = campaign_text().split("[campaign]")[0]
    (tmp_path / "n.toml").write_text(text)
    assert _problems(tmp_path / "n.toml")[0].startswith("campaign: missing; expected a table [campaign]")


def test_oversized_chunk_refused_with_the_estimate_before_any_design(tmp_path):
    f = write_campaign(tmp_path, seeds="4096", chunk_size="4096", horizon="100.0")
    t = time.perf_counter()
    with pytest.raises(DesignFileError) as ei:
        run_campaign(f, tmp_path / "out", engine="local")
    # 4096 runs x 1e5 steps with y recorded: 2 x 8 x 4096 x 100001 + 8 x 4096 x 1e5 bytes ~ 9.8 GB
    (msg,) = ei.value.problems
    assert "campaign.chunk_size: one chunk needs ~9.83e3 MB in a worker (scenario 'step with force noise': 4096 " \
           "runs x 100000 steps, y recorded for settling_time); the limit is campaign.max_chunk_memory_mb = 1.02e3" in msg
    assert "drop settling_time" in msg
    assert not (tmp_path / "out" / "campaign" / "store.zarr").exists()
    assert time.perf_counter() - t < 20  # refused from the file alone (no design, no simulation)


def test_too_many_runs_refused(tmp_path):
    f = write_campaign(tmp_path, seeds="1000000", alpha="{start = -0.9, stop = -0.1, num = 400}",
                       phi="{start = 1e-3, stop = 1e-2, num = 400}")
    (msg,) = _problems(f)
    assert msg.startswith("campaign: 3 members x 1000000 seeds x 400 alpha x 1 rho x 400 phi x 2 scenarios = "
                          "9.6e+11 runs; at most 1e+09")
