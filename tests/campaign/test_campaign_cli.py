"""Issue 12, items 1 and 4: ``dvsc campaign FILE --out DIR [--scheduler] [--workers]``, the progress bar,
``summary.json`` and the HTML page (percentiles, worst case and its coordinates, fraction unstable, factors,
worst members), checked against the store's own values."""

from __future__ import annotations

import json

import numpy as np
import pytest
import typer
from campaign_helpers import assert_same_store, store_arrays, write_campaign
from typer.testing import CliRunner

from dvsc.campaign.plan import DIMS
from dvsc.campaign.summary import percentile
from dvsc.commands.campaign import register


@pytest.fixture(scope="module")
def app():
    a = typer.Typer()
    a.callback()(lambda: None)
    register(a)
    return a


def test_bad_file_exit_2_with_key_paths(app, tmp_path):
    f = write_campaign(tmp_path, seeds="-3", alpha="[-0.5, 1.5]")
    r = CliRunner().invoke(app, ["campaign", str(f), "--out", str(tmp_path / "o")])
    assert r.exit_code == 2
    assert "campaign.seeds = -3: expected the disturbance realizations" in r.output
    assert "campaign.alpha = [-0.5, 1.5]: expected 'as designed', a list of alpha values in (-1, 1), not 0, or a table {start, stop, num} (alpha inside (-1, 1) and not 0, eq. 2.47; 1.5 is not)" \
        in r.output
    assert not (tmp_path / "o").exists()


def test_scheduler_and_workers_exclusive(app, campaign_file, tmp_path):
    r = CliRunner().invoke(app, ["campaign", str(campaign_file), "--out", str(tmp_path), "--workers", "2",
                                 "--scheduler", "tcp://127.0.0.1:1"])
    assert r.exit_code == 2 and "not both" in r.output


def test_out_is_a_file(app, campaign_file, tmp_path):
    (tmp_path / "f").write_text("x")
    r = CliRunner().invoke(app, ["campaign", str(campaign_file), "--out", str(tmp_path / "f")])
    assert r.exit_code == 2 and r.output.startswith("error: ") and (tmp_path / "f").read_text() == "x"


def test_one_worker_local_cluster_progress_and_summary(app, campaign_file, reference, tmp_path):
    """The default engine (an in-process LocalCluster), here of 1 worker: equal to the in-process loop."""
    r = CliRunner().invoke(app, ["campaign", str(campaign_file), "--out", str(tmp_path), "--workers", "1"])
    assert r.exit_code == 0, r.output
    assert "starting a local Dask cluster" in r.output and "Dask dashboard: http://" in r.output
    assert "12/12 chunks" in r.output and "runs/s" in r.output
    assert "48 runs in 12 chunks (12 run now, 0 kept)" in r.output
    assert_same_store(store_arrays(tmp_path), reference[2])
    doc = json.loads((tmp_path / "campaign" / "summary.json").read_text())
    arrays = reference[2]
    coords = {k: doc["axes"][k] for k in DIMS}  # (JSON keys are sorted)
    for m in ("three_sigma_pes", "peak_u", "fraction_outside", "settling_time"):
        v = arrays[m]
        s = np.sort(v[~np.isnan(v)])
        d = doc["metrics"][m]
        for q in ("50", "95", "99.9"):
            got = float(d["percentiles"][q])  # JSON writes inf as "inf"
            e = np.percentile(np.where(np.isinf(s), 1e300, s), float(q))  # numpy: next to an inf is nan
            assert got == (np.inf if e > 1e299 else pytest.approx(e, rel=1e-12))
            assert got == percentile(s, float(q))
        flat = int(np.nanargmax(v))
        ix = np.unravel_index(flat, v.shape)
        assert float(d["worst"]["value"]) == v[ix]
        assert d["worst"]["at"] == {k: coords[k][i] for k, i in zip(coords, ix)}
        assert d["runs"] == s.size
    assert doc["metrics"]["settling_time"]["undefined"] == 24  # the track-following runs have no step
    assert doc["unstable"]["fraction"] == float(np.mean(~arrays["stable"]))
    assert set(doc["factors"]) == {"member", "seed", "alpha", "scenario"}  # axes with more than one value
    box = doc["factors"]["alpha"]["peak_u"][1]
    v = np.sort(arrays["peak_u"][:, :, 1].ravel())
    assert box["value"] == -0.7 and box["p50"] == percentile(v, 50.0) and box["worst"] == v[-1]
    assert doc["metrics"]["settling_time"]["infinite"] == int(np.isinf(arrays["settling_time"]).sum()) > 0
    head = doc["headline"]
    assert head == "three_sigma_pes"
    worst = [r["member"] for r in doc["worst_members"]]
    per = [np.max(arrays[head][k]) for k in range(3)]
    assert worst == [coords["member"][k] for k in np.argsort(per)[::-1]]
    page = (tmp_path / "campaign" / "index.html").read_text()
    for text in ("Worst members", "99.9 %", "worst at", "figures/histograms.png", "figures/factors.png",
                 "gain -30 %"):
        assert text in page
    assert (tmp_path / "campaign" / "figures" / "factors.png").stat().st_size > 1000
