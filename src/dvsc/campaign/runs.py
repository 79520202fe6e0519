"""One chunk of a campaign, as a worker runs it: simulate, reduce every run to its metrics, write, mark.

:func:`run_chunk` is the Dask task (an importable function, so any worker
with dvsc installed runs it): it simulates the chunk's runs in one
:func:`dvsc.simulate.simulate_batch` call (numba kernels, one thread), keeps
per run only the metrics of ``campaign.metrics`` (the kernel's in-loop sums;
the settling time from the recorded ``y``, dropped at once), writes them to
the chunk's region of the Zarr store, and then its completion marker (the
region's SHA-256, :func:`dvsc.campaign.store.write_marker`). It returns a few
numbers, never trajectories.

Every run is independent of the others in the kernel, and its random numbers
come from its coordinates (:func:`dvsc.campaign.scenarios.run_seed`), so a
chunk's values do not depend on how the campaign is cut into chunks, on the
worker or on the order of completion. A batch of one run is simulated as two
identical lanes, so that every run goes through the same (per-plant) kernel.

A run whose state becomes non-finite makes ``simulate_batch`` raise; the
chunk is then split in halves until the failing runs are alone, and those are
stored as NaN, not stable. A design point without a controller stores NaN.
"""

from __future__ import annotations

import dataclasses
import os
import time
from typing import Any

import numpy as np

from .._faults import checkpoint
from ..errors import SimulationError
from ..simulate import Disturbances, LoopStructure, Recording, simulate_batch
from .plan import Common
from .scenarios import realized_lanes, run_seed

__all__ = ["simulate_chunk", "run_chunk", "SUMMARY_OF", "settling_times"]

#: Campaign metric -> (kernel summary key, scaled to the reporting unit).
SUMMARY_OF = {"three_sigma_pes": ("three_sigma_pes", True), "peak_u": ("peak_u", False),
              "fraction_outside": ("fraction_outside", False), "rms_error": ("rms", True),
              "peak_error": ("max_abs_error", True), "rms_u": ("rms_u", False)}


def settling_times(y: np.ndarray, target: float, tol: float, ts: float) -> np.ndarray:
    """Per row of ``y``: the settling time of :meth:`dvsc.simulate.SimulationResult.settling_time` (constant ``r``).

    The band is ``tol |y(0) - target|`` (``tol |target|`` if that is 0); ``inf`` if
    the last sample is outside it; NaN when neither defines a band.

    Parameters
    ----------
    y : (runs, steps) ndarray
    target : float
        The set point.
    tol : float
        Fraction.
    ts : float

    Returns
    -------
    ndarray

    Examples
    --------
    >>> settling_times(np.array([[0.0, 0.9, 1.05, 0.99, 1.0]]), 1.0, 0.02, 0.1).tolist()
    [0.30000000000000004]
    """
    size = np.abs(y[:, 0] - target)
    size = np.where(size == 0, abs(target), size)
    out = np.abs(y - target) > (tol * size)[:, None]
    last = np.where(out.any(axis=1), y.shape[1] - 1 - np.argmax(out[:, ::-1], axis=1), -1)
    k = last + 1
    t = np.where(k >= y.shape[1], np.inf, k * ts)
    return np.where(size == 0, np.nan, t)


def _lanes(common: Common, cid: int) -> tuple:
    reg = common.region(cid)
    members = list(range(reg[0].start, reg[0].stop))
    seeds = list(common.seeds[reg[1]])
    d_index = int(np.ravel_multi_index((reg[2].start, reg[3].start, reg[4].start), common.shape[2:5]))
    return reg, members, seeds, d_index, common.scenarios[reg[5].start]


def _simulate(common: Common, design: Any, sc: Any, lanes: dict, idx: list[int], series: tuple) -> Any:
    """``simulate_batch`` of the lanes ``idx`` (per-lane plants, seeds, x0 and realized disturbances in ``lanes``)."""
    if len(idx) == 1:  # two identical lanes: the same per-plant kernel as in any larger chunk
        idx = idx * 2
    x0 = lanes["x0"]
    x0 = x0 if x0 is None or np.ndim(x0) == 1 else x0[idx]
    dist = sc.disturbances
    if lanes["realized"] is not None:
        r = lanes["realized"]
        dist = Disturbances(**{k: None if r[k] is None else r[k][idx] for k in ("input", "output", "sensor")},
                            input_rate=sc.input_rate)
    if common.structure is not None:  # the controller's own loop (a [rules] DVSC: blocks, observer input)
        st = dataclasses.replace(common.structure, kind=sc.loop, reference=sc.reference, setpoint=sc.setpoint, x0=x0)
    else:
        st = LoopStructure(kind=sc.loop, feedforward=common.feedforward, reference=sc.reference,
                           setpoint=sc.setpoint, x0=x0, actuator_block=common.actuator_block,
                           sensor_block=common.sensor_block)
    return simulate_batch([lanes["plants"][i] for i in idx], common.observer, design.controller, n_steps=sc.n_steps,
                          ts=common.ts, seeds=[lanes["seeds"][i] for i in idx], structure=st, disturbances=dist,
                          recording=Recording(series=series, states=False, metric_start=common.metric_start),
                          threads=1)


def _robust(common: Common, design: Any, sc: Any, lanes: dict, series: tuple, idx: list[int]) -> dict[int, Any]:
    """Lane -> (summary dict, recorded rows) of the lanes that stayed finite; None for the others."""
    try:
        b = _simulate(common, design, sc, lanes, idx, series)
    except SimulationError:
        if len(idx) == 1:
            return {idx[0]: None}
        h = len(idx) // 2
        return {**_robust(common, design, sc, lanes, series, idx[:h]),
                **_robust(common, design, sc, lanes, series, idx[h:])}
    out = {}
    for j, i in enumerate(idx):
        out[i] = ({k: v[j] for k, v in b.summary.items()}, {nm: getattr(b, nm)[j] for nm in series})
    return out


def simulate_chunk(common: Common, cid: int) -> dict[str, np.ndarray]:
    """The metrics of every run of chunk ``cid``, shaped like its region (no file is written).

    Parameters
    ----------
    common : Common
    cid : int

    Returns
    -------
    dict
        Metric -> array of the region's shape (``pes`` with a last axis of steps
        when ``keep_series``).

    Raises
    ------
    InputError
        What :func:`dvsc.simulate.simulate_batch` refuses (not a diverging run: that is stored as NaN).
    """
    reg, members, seeds, d_index, sc = _lanes(common, cid)
    cm, cs = len(members), len(seeds)
    shape = (cm, cs, 1, 1, 1, 1)
    out: dict[str, np.ndarray] = {m: (np.zeros(shape, bool) if m == "stable" else np.full(shape, np.nan))
                                  for m in common.metrics}
    if common.keep_series:
        out["pes"] = np.full(shape + (sc.n_steps,), np.nan)
    design = common.designs[d_index]
    if not design.ok:
        return out
    settle = "settling_time" in common.metrics and sc.settles
    series = (("y",) if settle else ()) + (("pes",) if common.keep_series else ())
    pl = common.plants_of(reg[5].start)
    lanes = {"plants": [pl[m] for m in members for _ in seeds],
             "seeds": [run_seed(common.base_seed, s, sc.stream) for _ in members for s in seeds],
             "x0": sc.x0, "realized": None}
    if sc.x0 is not None and np.ndim(sc.x0) == 2:  # one equilibrium per member
        lanes["x0"] = np.repeat(sc.x0[members], cs, axis=0)
    if sc.realize is not None:
        lanes["realized"] = realized_lanes(sc.realize, lanes["seeds"], sc.n_steps, common.ts)
    got = _robust(common, design, sc, lanes, series, list(range(cm * cs)))
    finite = np.array([got[i] is not None for i in range(cm * cs)])
    lin = np.ones(cm, bool) if common.linear_stable is None else common.linear_stable[d_index, members]
    for m in common.metrics:
        if m == "stable":
            v = finite & np.repeat(lin, cs)
        elif m == "settling_time":
            v = np.full(cm * cs, np.nan)
            if settle:
                ok = np.flatnonzero(finite)
                if ok.size:
                    y = np.array([got[i][1]["y"] for i in ok])
                    v[ok] = settling_times(y, sc.setpoint, sc.settle_tolerance, common.ts)
        else:
            key, scaled = SUMMARY_OF[m]
            v = np.array([float(got[i][0][key]) if got[i] is not None else np.nan for i in range(cm * cs)])
            if scaled:
                v = v * common.scale
        out[m] = np.reshape(v, shape)
    if common.keep_series:
        rows = np.full((cm * cs, sc.n_steps), np.nan)
        for i in np.flatnonzero(finite):
            rows[i] = got[i][1]["pes"] * common.scale
        out["pes"] = rows.reshape(shape + (sc.n_steps,))
    return out


def _simulator(common: Any) -> Any:
    """The chunk simulation of ``common``'s kind of campaign (one actuator, or two: :mod:`.dual_runs`)."""
    if common.kind == "dual":
        from .dual_runs import simulate_dual_chunk  # only a two-actuator campaign loads the dual-stage simulation

        return simulate_dual_chunk
    return simulate_chunk


def run_chunk(common: Common, cid: int) -> dict[str, Any]:
    """The Dask task: simulate chunk ``cid``, write its region of the store, then its completion marker.

    Parameters
    ----------
    common : Common or DualCommon
        The campaign's task data (scattered to every worker).
    cid : int

    Returns
    -------
    dict
        ``cid``, ``runs``, ``unstable`` (runs not stable, when kept), ``sha256``, ``seconds``, ``pid``.

    Raises
    ------
    InputError
        A run the simulator refuses.
    """
    from .store import digest, write_marker, write_region  # xarray / zarr: loaded with the first task

    t0 = time.perf_counter()
    arrays = _simulator(common)(common, cid)
    reg = common.region(cid)
    write_region(common.store, reg, arrays, common.dims)
    checkpoint("campaign.region")
    h = digest(arrays)
    write_marker(common.markers, cid, common.key, h, common.runs_in(cid))
    checkpoint("campaign.marker")
    unstable = int(np.sum(~arrays["stable"])) if "stable" in arrays else None
    return {"cid": int(cid), "runs": common.runs_in(cid), "unstable": unstable, "sha256": h,
            "seconds": time.perf_counter() - t0, "pid": os.getpid()}
