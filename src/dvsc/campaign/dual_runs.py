"""One chunk of a two-actuator campaign, as a worker runs it: stroke-limited runs reduced to their metrics.

:func:`simulate_dual_chunk` is what :func:`dvsc.campaign.runs.run_chunk` (the Dask task, which
writes the region and its marker) calls for a :class:`DualCommon`: every run of the chunk is one
call of the public :func:`dvsc.pipeline.dual_sim.simulate_dual` (the stroke-limited track
following of ``dvsc simulate``: ``transient_steps`` unscored steps with the linear law, then the
scored ones with the full law and the limits), one after another, each reduced at once to the
metrics kept; no series leaves the worker.

Seeds (:func:`dual_seed`): run ``(member, seed, controller)`` realizes the disturbances with
``SeedSequence(campaign.seed, spawn_key=(seed, stream))`` (the counter-based rule of
:func:`dvsc.campaign.scenarios.run_seed`, ``stream`` the :func:`~dvsc.campaign.scenarios.stream_id`
of ``"dual-stage track following"``), whose first 63 bits seed the realization. It depends on the
seed's coordinate only: every member and both controllers see the same realization of a seed
(common random numbers), whatever the chunking, the worker or the order of completion, so the
store is the same bit for bit. A run that diverges (:class:`~dvsc.errors.SimulationError`) is
stored as NaN, not stable.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any, ClassVar

import numpy as np

from ..errors import SimulationError
from ..pipeline.dual_sim import simulate_dual
from .plan import ChunkGrid
from .scenarios import run_seed, stream_id

__all__ = ["DUAL_DIMS", "DUAL_STREAM", "DUAL_SEED_RULE", "DualCommon", "dual_seed", "simulate_dual_chunk",
           "run_metrics"]

#: The axes of a two-actuator campaign's store, in order.
DUAL_DIMS = ("member", "seed", "controller")
#: The stream number of the runs' seeds.
DUAL_STREAM = stream_id("dual-stage track following")
#: How the runs' seeds derive from their coordinates (written in the store and the summary).
DUAL_SEED_RULE = ("SeedSequence(campaign.seed, spawn_key=(seed, sha256('dual-stage track following')[:4])), its first "
                  "63 bits seeding the realization: the same for every member and both controllers")


@dataclass(frozen=True)
class DualCommon(ChunkGrid):
    """Everything a chunk of a two-actuator campaign needs, sent once to each worker (scattered).

    Parameters
    ----------
    key : str
    store, markers : str
    shape, chunks : tuple of int
        Axis sizes (:data:`DUAL_DIMS`) and ``(cm, cs)``.
    metrics : tuple of str
    plants : tuple of tuple
        Per controller, the simulated plant of each member (the DVSC's behind its input blocks).
    controllers : tuple
        MultiImplementedController / DualBaseline, in the order of the ``controller`` axis.
    names : tuple of str
        Their names (the axis' coordinates).
    setup : ServoSetup
        Disturbances and track pitch (its seed is replaced per run).
    n_steps, transient_steps : int
        Scored and unscored steps of every run.
    seeds : tuple of int
    base_seed : int
    linear_stable : ndarray
        ``(controllers, members)``: the linear loop is stable.
    keep_series : bool
        Always False (no trajectory is stored).

    Examples
    --------
    >>> DualCommon.dims, DualCommon.kind
    (('member', 'seed', 'controller'), 'dual')
    """

    key: str
    store: str
    markers: str
    shape: tuple
    chunks: tuple
    metrics: tuple
    plants: tuple
    controllers: tuple
    names: tuple
    setup: Any
    n_steps: int
    transient_steps: int
    seeds: tuple
    base_seed: int
    linear_stable: Any
    keep_series: bool = False

    dims: ClassVar[tuple] = DUAL_DIMS
    kind: ClassVar[str] = "dual"


def dual_seed(base: int, seed: int) -> int:
    """The integer seed of the disturbance realization of every run at coordinate ``seed`` (module docstring).

    Parameters
    ----------
    base : int
        ``campaign.seed``.
    seed : int
        The run's coordinate on the ``seed`` axis.

    Returns
    -------
    int
        0 to 2**63 - 1.

    Examples
    --------
    >>> dual_seed(0, 3) == dual_seed(0, 3), dual_seed(0, 3) != dual_seed(0, 4), dual_seed(1, 3) != dual_seed(0, 3)
    (True, True, True)
    """
    sq = run_seed(base, seed, DUAL_STREAM)
    return int(sq.generate_state(1, np.uint64)[0] >> np.uint64(1))


def run_metrics(r: Any) -> dict[str, float]:
    """The metrics of one :class:`~dvsc.pipeline.dual_sim.DualSimulation` (``stable`` apart).

    Parameters
    ----------
    r : DualSimulation

    Returns
    -------
    dict
        Metric -> value (NaN where the run has none: no stroke, no boundary layer).

    Examples
    --------
    >>> from dvsc.pipeline.dual_sim import DualSimulation
    >>> r = DualSimulation("x", 2, 0.3, None, 0.01, 0.1, 0.5, 0.0, 1.2, 0.1, None, u=np.array([[1.0, -2.0], [-3.0, 0.5]]))
    >>> m = run_metrics(r)
    >>> m["peak_u_vcm"], m["peak_u_pzt"], m["worst_excursion"], math.isnan(m["fraction_outside"])
    (3.0, 2.0, 1.2, True)
    """
    u = np.abs(np.asarray(r.u, float))

    def f(v: Any) -> float:
        return math.nan if v is None else float(v)

    return {"three_sigma_pes": f(r.three_sigma), "pzt_three_sigma": f(r.pzt_three_sigma),
            "fraction_at_limit": f(r.fraction_at_limit), "worst_excursion": f(r.worst_excursion),
            "peak_u_vcm": float(np.max(u[:, 0])), "peak_u_pzt": float(np.max(u[:, 1])),
            "fraction_outside": f(r.fraction_outside)}


def simulate_dual_chunk(common: DualCommon, cid: int) -> dict[str, np.ndarray]:
    """The metrics of every run of chunk ``cid``, shaped like its region (no file is written).

    Parameters
    ----------
    common : DualCommon
    cid : int

    Returns
    -------
    dict
        Metric -> array of the region's shape ``(members, seeds, 1)``.

    Raises
    ------
    InputError
        What :func:`~dvsc.pipeline.dual_sim.simulate_dual` refuses (a diverging run is stored as NaN).
    """
    reg = common.region(cid)
    members = range(reg[0].start, reg[0].stop)
    seeds = common.seeds[reg[1]]
    c = reg[2].start
    shape = (len(members), len(seeds), 1)
    out = {m: (np.zeros(shape, bool) if m == "stable" else np.full(shape, np.nan)) for m in common.metrics}
    ctrl, plants, name = common.controllers[c], common.plants[c], common.names[c]
    for i, m in enumerate(members):
        for j, s in enumerate(seeds):
            try:
                r = simulate_dual(plants[m], ctrl, common.setup, n_steps=common.n_steps,
                                  transient_steps=common.transient_steps, seed=dual_seed(common.base_seed, s),
                                  name=name)
            except SimulationError:
                continue  # NaN, not stable
            vals = run_metrics(r)
            del r  # the run's series: only its metrics stay
            for k in common.metrics:
                out[k][i, j, 0] = bool(common.linear_stable[c, m]) if k == "stable" else vals[k]
    return out
