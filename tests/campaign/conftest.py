"""Shared fixtures of the campaign tests: a tiny campaign file, its in-process result, one Dask cluster.

The campaign is examples/campaign.toml made shorter (campaign_helpers.campaign_text).
The reference store comes from the plain in-process loop (engine="local"); every
Dask run is compared with it bit for bit. The 2-worker LocalCluster
(processes, one thread each) is started once per session and closed at the
end; it is started after the reference, so its workers load the kernels the
reference compiled.
"""

from __future__ import annotations

import logging
from pathlib import Path

import pytest
from campaign_helpers import store_arrays, write_campaign


@pytest.fixture(scope="session")
def campaign_file(tmp_path_factory) -> Path:
    return write_campaign(tmp_path_factory.mktemp("campaign-file"))


@pytest.fixture(scope="session")
def reference(campaign_file, tmp_path_factory):
    """``(out, result, arrays)`` of the plain in-process loop."""
    from dvsc.campaign import run_campaign

    out = tmp_path_factory.mktemp("campaign-ref")
    res = run_campaign(campaign_file, out, engine="local")
    return out, res, store_arrays(out)


@pytest.fixture(scope="session")
def cluster2(reference):
    """A LocalCluster of 2 worker processes (1 thread each) and its client."""
    from distributed import Client, LocalCluster

    cl = LocalCluster(n_workers=2, threads_per_worker=1, processes=True, dashboard_address=":0",
                      silence_logs=logging.ERROR)
    client = Client(cl)
    yield cl, client
    client.close()
    cl.close()



@pytest.fixture(scope="session")
def plan(campaign_file, tmp_path_factory):
    """The planned campaign (designs included) of ``campaign_file``, with a store path in a temporary folder."""
    from dvsc.campaign.load import load_campaign
    from dvsc.campaign.plan import plan_campaign
    from dvsc.campaign.store import campaign_key

    inp = load_campaign(campaign_file)
    d = tmp_path_factory.mktemp("campaign-plan")
    return plan_campaign(inp, key=campaign_key(inp.file_sha256), store=str(d / "store.zarr"),
                         markers=str(d / "chunks"))
