"""Issue 12, item 3: nothing lost. A campaign killed at any moment resumes with the same command.

Kills are deterministic (``DVSC_KILL_AT=<checkpoint>#k``: ``os._exit(137)``
there, like SIGKILL, no cleanup; ``DVSC_SIGINT_AT``: Ctrl-C): the client after its k-th collected chunk
(``dvsc campaign --scheduler`` in a subprocess, resumed with the same
arguments through :func:`run_campaign`); one Dask worker between
writing a region and its marker (the scheduler runs the lost task again on a
restarted worker); the in-process loop between a region and its marker.
Every restarted run ends with a store equal, bit for bit, to the
uninterrupted one. A marker whose region does not verify, or that belongs to
another campaign, is rejected and its chunk recomputed; a store of another
campaign is refused unless --restart.
"""

from __future__ import annotations

import json
import os
import re
import shutil
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
import zarr
from campaign_helpers import assert_same_store, scheduler_address, store_arrays, write_campaign

from dvsc.campaign import run_campaign
from dvsc.errors import InputError

CLI = ("import sys, typer; from dvsc.commands.campaign import register; app = typer.Typer(); "
       "app.callback()(lambda: None); register(app); sys.exit(app())")


def _cli(args: list[str], env: dict | None = None, timeout: float = 300) -> subprocess.CompletedProcess:
    e = {k: v for k, v in os.environ.items() if not k.startswith("DVSC_KILL") and not k.startswith("DVSC_SIGINT")}
    e.update(env or {})
    return subprocess.run([sys.executable, "-c", CLI, "campaign", *args], env=e, capture_output=True, text=True,
                          timeout=timeout)


def _arm(at: str) -> None:
    """Run on one worker: make it die at checkpoint ``at``."""
    os.environ["DVSC_KILL_AT"] = at


def _markers(out: Path) -> list[int]:
    return sorted(int(p.stem) for p in (out / "campaign" / "chunks").glob("*.json"))


def test_client_sigkill_then_the_same_command_resumes(campaign_file, reference, cluster2, tmp_path):
    _, client = cluster2
    args = [str(campaign_file), "--out", str(tmp_path), "--scheduler", scheduler_address(client)]
    killed = _cli(args, {"DVSC_KILL_AT": "campaign.collected#4"})
    assert killed.returncode == 137, killed.stderr[-2000:]
    done = _markers(tmp_path)
    assert 4 <= len(done) < 12  # the client died after 4 completions; tasks it had started may have finished
    said: list[str] = []
    res = run_campaign(campaign_file, tmp_path, scheduler=scheduler_address(client), say=said.append)  # the same run
    assert res.kept >= len(done) and res.kept + res.computed == 12  # tasks of the dead client may have finished since
    assert any(re.match(rf"resuming: {res.kept} of 12 chunks kept", s) for s in said)
    assert_same_store(store_arrays(tmp_path), reference[2])
    assert (tmp_path / "campaign" / "index.html").is_file()


def test_worker_killed_mid_run_loses_nothing(campaign_file, reference, cluster2, tmp_path):
    _, client = cluster2
    client.wait_for_workers(2)
    victim = sorted(client.scheduler_info(n_workers=-1)["workers"])[0]
    # only this worker process dies, after writing its 2nd region and before that region's marker
    client.run(_arm, "campaign.region#2", workers=[victim])
    res = run_campaign(campaign_file, tmp_path, client=client)
    assert res.computed == 12 and res.kept == 0
    client.wait_for_workers(2)
    assert victim not in client.scheduler_info(n_workers=-1)["workers"]  # it was killed (and replaced)
    assert_same_store(store_arrays(tmp_path), reference[2])


def test_in_process_kill_between_region_and_marker(campaign_file, reference, tmp_path):
    code = (f"from dvsc.campaign import run_campaign; run_campaign({str(campaign_file)!r}, {str(tmp_path)!r}, "
            "engine='local')")
    e = dict(os.environ, DVSC_KILL_AT="campaign.region#5")
    r = subprocess.run([sys.executable, "-c", code], env=e, capture_output=True, text=True, timeout=300)
    assert r.returncode == 137, r.stderr[-2000:]
    assert _markers(tmp_path) == [0, 1, 2, 3]  # chunk 4's region was written, its marker not
    res = run_campaign(campaign_file, tmp_path, engine="local")
    assert (res.kept, res.computed, res.rejected) == (4, 8, 0)
    assert_same_store(store_arrays(tmp_path), reference[2])


def test_bad_markers_are_rejected_and_recomputed(campaign_file, reference, tmp_path):
    shutil.copytree(reference[0] / "campaign", tmp_path / "campaign", ignore=shutil.ignore_patterns(".dvsc.lock"))
    g = zarr.open_group(str(tmp_path / "campaign" / "store.zarr"), mode="r+")
    a = g["peak_u"]
    a[0, 0, 0, 0, 0, 0] = a[0, 0, 0, 0, 0, 0] * (1 + 1e-15) + 1e-300  # one bit of chunk 0 changed
    mk = tmp_path / "campaign" / "chunks" / "3.json"
    doc = json.loads(mk.read_text())
    mk.write_text(json.dumps(dict(doc, key="0" * 64)))  # a marker of another campaign
    (tmp_path / "campaign" / "chunks" / "junk.json").write_text("{")
    res = run_campaign(campaign_file, tmp_path, engine="local")
    assert (res.kept, res.computed, res.rejected) == (10, 2, 3)
    assert_same_store(store_arrays(tmp_path), reference[2])


def test_another_campaign_in_out_is_refused(reference, tmp_path):
    shutil.copytree(reference[0] / "campaign", tmp_path / "campaign", ignore=shutil.ignore_patterns(".dvsc.lock"))
    other = write_campaign(tmp_path, "other.toml", chunk_size="6")
    with pytest.raises(InputError, match="holds another campaign.*--restart"):
        run_campaign(other, tmp_path, engine="local")
    assert np.array_equal(store_arrays(tmp_path)["peak_u"], reference[2]["peak_u"])  # untouched


def test_ctrl_c_stops_cleanly_and_resumes(campaign_file, reference, cluster2, tmp_path, monkeypatch):
    _, client = cluster2
    monkeypatch.setenv("DVSC_SIGINT_AT", "campaign.collected#2")  # SIGINT to this process after 2 completions
    with pytest.raises(KeyboardInterrupt):
        run_campaign(campaign_file, tmp_path, client=client)
    monkeypatch.delenv("DVSC_SIGINT_AT")
    res = run_campaign(campaign_file, tmp_path, client=client)
    assert res.kept >= 2 and res.kept + res.computed == 12
    assert_same_store(store_arrays(tmp_path), reference[2])
