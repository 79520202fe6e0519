"""``dvsc campaign`` on a two-actuator file (issue 17 with issue 12's machinery): members x seeds x controllers.

The file is the reduced example (conftest ``small``) with a tiny ``[campaign]``: the nominal plant and the two
members x 2 seeds x both controllers = 12 stroke-limited runs of 1024 unscored + 512 scored steps, 6 chunks of 2.
The reference is the plain in-process loop (``--no-dask``, which also designs the file and caches the choice in
``OUT/.cache``); the other runs get that cache (as a user's ``dvsc design`` would have left it). Checked: a
LocalCluster of 2 workers gives the same store bit for bit; a run interrupted (Ctrl-C, as in tests/campaign)
between a region and its marker resumes with the same command to the same store; a stored run equals a direct ``simulate_dual`` with the documented seed;
bad ``[campaign]`` keys and an oversized chunk are refused with key paths before any design work.
"""

from __future__ import annotations

import logging
import shutil
import sys
from pathlib import Path

import numpy as np
import pytest

pytest.importorskip("distributed")

from dvsc.campaign import run_campaign  # noqa: E402
from dvsc.errors import DesignFileError  # noqa: E402

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "campaign"))
from campaign_helpers import assert_same_store, store_arrays  # noqa: E402

#: The tiny campaign: 3 members x 2 seeds x 2 controllers, 512 scored steps (12.8 ms at 25 us), chunks of 2 runs.
CAMPAIGN = '\n[campaign]\nmembers = "both"\nseeds = [0, 7]\nseed = 3\nhorizon = 0.0128\nchunk_size = 2\n'
CHUNKS = 6


def _file(small: Path, folder: Path, extra: str = "") -> Path:
    p = folder / "dual_campaign.toml"
    p.write_text(small.read_text(encoding="utf-8") + CAMPAIGN + extra, encoding="utf-8")
    return p


@pytest.fixture(scope="module")
def camp(small, tmp_path_factory) -> Path:
    return _file(small, tmp_path_factory.mktemp("dual-campaign"))


@pytest.fixture(scope="module")
def reference(camp, tmp_path_factory):
    """``(out, result, arrays)`` of the in-process loop (it designs the file and caches the choice)."""
    out = tmp_path_factory.mktemp("dual-campaign-ref")
    res = run_campaign(camp, out, engine="local")
    return out, res, store_arrays(out)


def _with_cache(reference, out: Path) -> Path:
    out.mkdir(parents=True, exist_ok=True)
    shutil.copytree(reference[0] / ".cache", out / ".cache")
    return out


def test_in_process_store_has_named_axes_and_the_documented_runs(reference):
    out, res, arrays = reference
    assert (res.chunks, res.computed, res.kept) == (CHUNKS, CHUNKS, 0)
    assert list(arrays["coord:controller"]) == ["dual-stage DVSC", "dual-stage baseline"]
    assert list(arrays["coord:member"]) == ["nominal", "cold, PZT -5%", "cold, PZT +5%"]
    assert list(arrays["coord:seed"]) == [0, 7]
    pes = arrays["three_sigma_pes"]
    assert pes.shape == (3, 2, 2) and np.all(np.isfinite(pes)) and np.all(arrays["stable"])
    assert np.all(arrays["worst_excursion"] > 0) and np.all((arrays["fraction_at_limit"] >= 0)
                                                           & (arrays["fraction_at_limit"] <= 1))
    assert not np.array_equal(pes[:, 0], pes[:, 1])  # the seeds realize different disturbances
    s = res.summary
    assert s["kind"] == "dual-stage" and s["design"]["source"] == "computed"
    assert [r["value"] for r in s["factors"]["controller"]["three_sigma_pes"]] == list(arrays["coord:controller"])
    assert (out / "campaign" / "index.html").is_file() and (out / "campaign" / "summary.json").is_file()


def test_a_stored_run_equals_a_direct_stroke_limited_simulation(reference):
    from dvsc.campaign.dual_runs import dual_seed
    from dvsc.pipeline.dual_sim import simulate_dual

    _, res, arrays = reference
    c = res.extra["plan"].common
    m, s, k = 1, 1, 0  # member "cold, PZT -5%", seed 7, the DVSC
    r = simulate_dual(c.plants[k][m], c.controllers[k], c.setup, n_steps=512, transient_steps=1024,
                      seed=dual_seed(3, 7))
    assert arrays["three_sigma_pes"][m, s, k] == r.three_sigma
    assert arrays["peak_u_pzt"][m, s, k] == np.max(np.abs(r.u[:, 1]))
    assert arrays["worst_excursion"][m, s, k] == r.worst_excursion


def test_a_chunk_stays_within_the_documented_memory_bound(reference):
    import tracemalloc

    from dvsc.campaign.dual_plan import dual_chunk_memory
    from dvsc.campaign.dual_runs import simulate_dual_chunk

    plan = reference[1].extra["plan"]
    c = plan.common
    assert plan.chunk_bytes == dual_chunk_memory(2, 1024 + 512, len(c.metrics))
    tracemalloc.start()
    try:
        got = simulate_dual_chunk(c, 1)  # member 0, both seeds, the baseline
        peak = tracemalloc.get_traced_memory()[1]
    finally:
        tracemalloc.stop()
    assert peak <= plan.chunk_bytes
    assert_same_store({"v": got["three_sigma_pes"]}, {"v": reference[2]["three_sigma_pes"][0:1, :, 1:2]})


def test_another_chunking_gives_the_same_values(reference):
    import dataclasses

    from dvsc.campaign.dual_runs import simulate_dual_chunk

    c = dataclasses.replace(reference[1].extra["plan"].common, chunks=(3, 1))  # 3 members x 1 seed per chunk
    assert c.region(3) == (slice(0, 3), slice(1, 2), slice(1, 2))  # seed 7, the baseline
    got = simulate_dual_chunk(c, 3)
    for k, v in got.items():
        assert_same_store({k: v}, {k: reference[2][k][:, 1:2, 1:2]})


def test_two_workers_equal_the_in_process_loop(camp, reference, tmp_path):
    from distributed import Client, LocalCluster

    out = _with_cache(reference, tmp_path / "out")
    said: list[str] = []
    cl = LocalCluster(n_workers=2, threads_per_worker=1, processes=True, dashboard_address=None,
                      silence_logs=logging.ERROR)
    client = Client(cl)
    try:
        res = run_campaign(camp, out, client=client, say=said.append)
    finally:
        client.close()
        cl.close()
    assert any(x.startswith("design reused from") for x in said), said  # the cached choice, no search
    assert (res.chunks, res.computed) == (CHUNKS, CHUNKS)
    assert len({r["pid"] for r in res.extra["records"]}) == 2  # both workers ran chunks
    assert_same_store(store_arrays(out), reference[2])
    assert res.summary["metrics"] == reference[1].summary["metrics"]


def test_interrupted_between_a_region_and_its_marker_then_the_same_command_resumes(camp, reference, tmp_path,
                                                                                  monkeypatch):
    out = _with_cache(reference, tmp_path / "out")
    monkeypatch.setattr("dvsc._faults._counts", {})  # count this run's checkpoints only
    monkeypatch.setenv("DVSC_SIGINT_AT", "campaign.region#3")  # Ctrl-C after chunk 2's region, before its marker
    with pytest.raises(KeyboardInterrupt):
        run_campaign(camp, out, engine="local")
    monkeypatch.delenv("DVSC_SIGINT_AT")
    assert sorted(int(p.stem) for p in (out / "campaign" / "chunks").glob("*.json")) == [0, 1]
    res = run_campaign(camp, out, engine="local")  # the same command
    assert (res.kept, res.computed, res.rejected) == (2, CHUNKS - 2, 0)
    assert_same_store(store_arrays(out), reference[2])


@pytest.mark.parametrize("extra, expected", [
    ("chunk_sise = 4\n", "campaign.chunk_sise: unknown key (did you mean 'chunk_size'?)"),
    ("controllers = ['dvsc', 'pid']\n", "campaign.controllers = ['dvsc', 'pid']: expected the controllers to run, "
                                         "a list of: dvsc, baseline ('pid' is not one)"),
])
def test_a_bad_campaign_key_is_refused_with_its_key_path(cli, small, tmp_path, extra, expected):
    f = _file(small, tmp_path, extra)
    r = cli(["campaign", f, "--out", tmp_path / "o", "--no-dask"])
    assert r.exit_code == 2, r.output + repr(r.exception)
    assert f"{f}: {expected}" in r.output and "Traceback" not in r.output
    assert not (tmp_path / "o" / "campaign").exists()  # refused before any work


def test_no_campaign_section_and_an_oversized_chunk_are_refused_before_any_design(small, tmp_path):
    with pytest.raises(DesignFileError, match=r"campaign: missing; expected a table \[campaign\]"):
        run_campaign(small, tmp_path / "a", engine="local")
    f = _file(small, tmp_path, "max_chunk_memory_mb = 1.0\n")
    with pytest.raises(DesignFileError, match=r"campaign.horizon: one chunk needs ~1.\d+ MB in a worker \(each run "
                                              r"holds 1536 steps"):
        run_campaign(f, tmp_path / "b", engine="local")
    assert not (tmp_path / "b" / ".cache").exists()  # no design was computed
