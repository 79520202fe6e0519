"""The result store: a Zarr store (via xarray) written region by region, and the completion markers.

Layout under ``OUT/campaign/``::

    store.zarr/      one variable per metric, dims (member, seed, alpha, rho, phi, scenario),
                     one Zarr chunk per campaign chunk; the design of every grid point
                     (G, K, design_rho, design_ok, linear_stable); attrs: the campaign key
                     (a two-actuator campaign: dims (member, seed, controller), and the
                     linear stability of each controller on each member)
    chunks/<cid>.json  completion marker of chunk cid: the campaign key and the SHA-256 of
                     the region's values, written (atomically) after the region

Crash safety: the store is created in a sibling temporary folder and renamed
into place (a kill leaves no half-made store); a region is written before its
marker, and a marker is trusted only if the region read back has its
checksum (:func:`verified_chunks`), so a kill at any moment loses at most the
chunks in progress, which a restart recomputes. Values are deterministic, so
a region written twice (a worker that outlived a killed client) holds the
same bytes.

Floating-point metrics are ``float64`` (NaN: not a number for this run, e.g.
the settling time of a run without a step); ``stable`` is ``bool``.
"""

from __future__ import annotations

import hashlib
import json
import os
import shutil
from pathlib import Path
from typing import Any

import numpy as np

from .._fs import dump_json, write_text_atomic
from .plan import DIMS, CampaignPlan

__all__ = ["STORE_FORMAT", "campaign_key", "create_store", "store_key", "write_region", "write_marker", "digest",
           "verified_chunks", "open_results", "STORE_NAME", "MARKERS_NAME"]

#: Version of the store layout (part of the campaign key: a new layout never resumes an old store).
STORE_FORMAT = 1
STORE_NAME = "store.zarr"
MARKERS_NAME = "chunks"
_KEY_ATTR = "dvsc_campaign_key"


def campaign_key(file_sha256: str) -> str:
    """The campaign's identity: the design file's bytes, the dvsc version and the store format.

    Parameters
    ----------
    file_sha256 : str

    Returns
    -------
    str
        Hex SHA-256.

    Raises
    ------
    TypeError
        ``file_sha256`` is not text.

    Examples
    --------
    >>> len(campaign_key("0" * 64))
    64
    """
    from .. import __version__

    doc = {"file": file_sha256, "dvsc": __version__, "format": STORE_FORMAT}
    return hashlib.sha256(json.dumps(doc, sort_keys=True).encode()).hexdigest()


def _design_vars(plan: CampaignPlan) -> dict[str, Any]:
    c = plan.common
    shp = c.shape[2:5]
    n = c.plants[0].n
    G = np.full(shp + (n,), np.nan)
    K = np.full(shp, np.nan)
    rho = np.full(shp, np.nan)
    ok = np.zeros(shp, bool)
    for i, d in enumerate(plan.designs):
        ix = np.unravel_index(i, shp)
        rho[ix] = d.design_rho
        if d.ok:
            G[ix] = d.controller.G
            K[ix] = d.controller.K
            ok[ix] = True
    out = {"G": (("alpha", "rho", "phi", "state"), G), "K": (("alpha", "rho", "phi"), K),
           "design_rho": (("alpha", "rho", "phi"), rho), "design_ok": (("alpha", "rho", "phi"), ok)}
    if c.linear_stable is not None:
        out["linear_stable"] = (("alpha", "rho", "phi", "member"), c.linear_stable.reshape(shp + (len(c.plants),)))
    return out


def create_store(plan: CampaignPlan, path: str | Path) -> Path:
    """Create the empty store of ``plan`` at ``path`` (built beside it, then renamed into place).

    Parameters
    ----------
    plan : CampaignPlan
    path : str or Path
        Must not exist.

    Returns
    -------
    Path

    Raises
    ------
    OSError
        ``path`` exists, or the folder cannot be written.
    """
    import dask.array as da  # optional dependencies (the campaign extra)
    import xarray as xr

    path = Path(path)
    tmp = path.with_name(f".{path.name}.partial-{os.getpid()}")
    shutil.rmtree(tmp, ignore_errors=True)
    c = plan.common
    dims = c.dims
    ch = (c.chunks[0], c.chunks[1]) + (1,) * (len(dims) - 2)
    coords = {d: (np.array(v, dtype=object) if d in ("member", "scenario", "controller") else np.array(v)) for d, v in
              plan.coords.items()}
    data: dict[str, Any] = {}
    enc: dict[str, dict] = {}
    for m in c.metrics:
        arr = da.zeros(c.shape, dtype=bool, chunks=ch) if m == "stable" else da.full(c.shape, np.nan, chunks=ch)
        data[m] = (dims, arr, {"units": plan.units.get(m, ""), "long_name": m})
        enc[m] = {"chunks": ch}
    if c.keep_series:
        N = c.scenarios[0].n_steps
        data["pes"] = (dims + ("step",), da.full(c.shape + (N,), np.nan, chunks=ch + (N,)),
                       {"units": plan.units["three_sigma_pes"], "long_name": "PES trajectory"})
        enc["pes"] = {"chunks": ch + (N,)}
    data.update(_design_vars(plan) if plan.variables is None else plan.variables)
    inp = plan.input
    attrs = {_KEY_ATTR: c.key, "design_file": str(inp.spec.path), "design_name": inp.spec.name,
             "base_seed": c.base_seed, "chunk_members": c.chunks[0], "chunk_seeds": c.chunks[1],
             "seed_rule": "SeedSequence(campaign.seed, spawn_key=(seed, sha256(scenario)[:4] little-endian))",
             "member_changes": json.dumps([dict(x) for x in plan.member_changes], sort_keys=True),
             "design_errors": json.dumps({f"alpha={d.alpha:g}, rho={d.rho:g}, phi={d.phi:g}": d.error
                                          for d in plan.designs if d.error}, sort_keys=True), **plan.attrs}
    ds = xr.Dataset(data, coords=coords, attrs=attrs)
    ds.to_zarr(tmp, mode="w-", compute=False, encoding=enc, consolidated=False)
    # the small design variables are written by to_zarr even with compute=False (numpy-backed)
    os.rename(tmp, path)
    return path


def store_key(path: str | Path) -> str | None:
    """The campaign key recorded in the store at ``path`` (None if it is not a readable store of ours).

    Parameters
    ----------
    path : str or Path

    Returns
    -------
    str or None

    Raises
    ------
    ImportError
        zarr is not installed (the campaign extra).

    Examples
    --------
    >>> import tempfile
    >>> store_key(tempfile.mkdtemp()) is None
    True
    """
    import zarr

    try:
        g = zarr.open_group(str(path), mode="r")
        return g.attrs.get(_KEY_ATTR)
    except Exception:  # noqa: BLE001 - anything unreadable is "not ours"
        return None


def _region_dict(region: tuple, keep_series: bool, dims: tuple = DIMS) -> dict[str, slice]:
    out = dict(zip(dims, region))
    if keep_series:
        out["step"] = slice(None)
    return out


def write_region(store: str, region: tuple, arrays: dict[str, np.ndarray], dims: tuple = DIMS) -> None:
    """Write one chunk's ``arrays`` to ``region`` of the store (xarray region write).

    Parameters
    ----------
    store : str
    region : tuple of slice
        One per axis of ``dims``.
    arrays : dict
        Variable -> values of the region's shape.
    dims : tuple of str
        The store's axes (default :data:`dvsc.campaign.plan.DIMS`).

    Raises
    ------
    ValueError
        Arrays that do not fit the region or the store.
    """
    import xarray as xr

    data = {k: (dims + (("step",) if v.ndim == len(dims) + 1 else ()), v) for k, v in arrays.items()}
    xr.Dataset(data).to_zarr(store, region=_region_dict(region, "pes" in arrays, dims), mode="r+", consolidated=False)


def digest(arrays: dict[str, np.ndarray]) -> str:
    """SHA-256 of a region's values (names, dtypes, shapes and bytes, in name order).

    Parameters
    ----------
    arrays : dict

    Returns
    -------
    str

    Raises
    ------
    TypeError
        A value that is not an array.

    Examples
    --------
    >>> digest({"a": np.zeros(2)}) == digest({"a": np.zeros(2)}), digest({"a": np.zeros(2)}) == digest({"a": np.ones(2)})
    (True, False)
    """
    h = hashlib.sha256()
    for k in sorted(arrays):
        a = np.ascontiguousarray(arrays[k])
        h.update(f"{k}|{a.dtype.str}|{a.shape}|".encode())
        h.update(a.tobytes())
    return h.hexdigest()


def write_marker(markers: str, cid: int, key: str, sha256: str, runs: int) -> None:
    """Write the completion marker of chunk ``cid`` (atomically, after its region).

    Parameters
    ----------
    markers : str
        The markers' folder.
    cid : int
    key : str
        The campaign key.
    sha256 : str
        :func:`digest` of the region.
    runs : int

    Raises
    ------
    OSError
        The folder cannot be written.
    """
    write_text_atomic(Path(markers) / f"{int(cid)}.json",
                      dump_json({"chunk": int(cid), "key": key, "sha256": sha256, "runs": int(runs)}))


def verified_chunks(plan: CampaignPlan) -> tuple[set[int], list[int]]:
    """The chunks whose marker matches the store (kept), and those whose marker did not (removed).

    A marker is kept if it names this campaign's key and the region read back has
    its checksum; any other marker file is removed, so its chunk is recomputed.

    Parameters
    ----------
    plan : CampaignPlan

    Returns
    -------
    (set of int, list of int)
        Verified chunk ids; ids whose marker was rejected.

    Raises
    ------
    OSError
        The store cannot be read.
    """
    import zarr

    c = plan.common
    mdir = Path(c.markers)
    if not mdir.is_dir():
        return set(), []
    g = zarr.open_group(c.store, mode="r")
    names = list(c.metrics) + (["pes"] if c.keep_series else [])
    arrays = {k: g[k] for k in names}
    ok: set[int] = set()
    rejected: list[int] = []
    for f in mdir.iterdir():
        if f.name.startswith(".") or not f.name.endswith(".json"):
            continue
        try:
            doc = json.loads(f.read_text())
            cid = int(doc["chunk"])
            good = (doc.get("key") == c.key and 0 <= cid < c.n_chunks and f.name == f"{cid}.json")
            if good:
                reg = c.region(cid)
                vals = {k: np.asarray(a[reg + ((slice(None),) if k == "pes" else ())]) for k, a in arrays.items()}
                good = digest(vals) == doc.get("sha256")
        except (ValueError, KeyError, TypeError, OSError):
            good, cid = False, -1
        if good:
            ok.add(cid)
        else:
            rejected.append(cid)
            f.unlink(missing_ok=True)
    return ok, rejected


def open_results(path: str | Path) -> Any:
    """The store at ``path`` as an :class:`xarray.Dataset` (lazy, dask-backed).

    Parameters
    ----------
    path : str or Path
        ``OUT/campaign/store.zarr``.

    Returns
    -------
    xarray.Dataset

    Raises
    ------
    FileNotFoundError
        No store there.

    Examples
    --------
    >>> import tempfile, numpy as np, xarray as xr
    >>> p = tempfile.mkdtemp() + "/s.zarr"
    >>> xr.Dataset({"peak_u": (("member",), np.ones(2))}).to_zarr(p, consolidated=False) is not None
    True
    >>> open_results(p).peak_u.values.tolist()
    [1.0, 1.0]
    """
    import xarray as xr

    return xr.open_zarr(str(path), consolidated=False)
