"""Helpers of the campaign tests: the tiny campaign file, store comparison (imported by conftest and the tests).

The campaign is examples/campaign.toml made shorter: 3 members x 4 seeds x 2
alphas x 2 scenarios = 48 runs of 150 steps, 12 chunks of 4 runs.
"""

from __future__ import annotations

import re
from pathlib import Path

import numpy as np

EXAMPLE = Path(__file__).resolve().parents[2] / "examples" / "campaign.toml"


def campaign_text(**changes: str) -> str:
    """examples/campaign.toml with shorter runs and smaller chunks; ``changes`` replace ``[campaign]`` keys."""
    text = EXAMPLE.read_text()
    text = text.replace("duration = 0.3", "duration = 0.15")
    keys = {"chunk_size": "4", **changes}
    head, _, camp = text.partition("[campaign]")
    lines = [ln for ln in camp.splitlines() if ln.strip() and ln.split("=")[0].strip() not in keys]
    lines += [f"{k} = {v}" for k, v in keys.items()]
    return head + "[campaign]\n" + "\n".join(lines) + "\n"


def write_campaign(folder: Path, name: str = "camp.toml", **changes: str) -> Path:
    """Write :func:`campaign_text` to ``folder/name``."""
    p = folder / name
    p.write_text(campaign_text(**changes))
    return p


def store_arrays(out: Path) -> dict:
    """Every variable and coordinate of ``out/campaign/store.zarr`` as numpy arrays."""
    from dvsc.campaign import open_results

    ds = open_results(out / "campaign" / "store.zarr").load()
    got = {k: ds[k].values for k in ds.data_vars}
    got.update({f"coord:{k}": ds[k].values for k in ds.coords})
    return got


def assert_same_store(a: dict, b: dict) -> None:
    """Bit for bit (NaN where NaN), every variable and coordinate."""
    assert sorted(a) == sorted(b)
    for k in a:
        x, y = a[k], b[k]
        assert x.dtype == y.dtype and x.shape == y.shape, k
        if x.dtype.kind == "f":
            assert np.array_equal(x.view(np.uint64), y.view(np.uint64)), k  # the very bits
        else:
            assert np.array_equal(x, y), k


def scheduler_address(client) -> str:
    """The ``tcp://host:port`` of ``client``'s scheduler."""
    addr = client.scheduler.address
    assert re.match(r"^tcp://", addr)
    return addr
