"""The campaign's work, planned on the client: members, design points, scenarios, seeds and the chunk grid.

Axes, in the store's order: ``member, seed, alpha, rho, phi, scenario``
(:data:`DIMS`). A *chunk* is a block ``members[i:i+cm] x seeds[j:j+cs]`` at one
design point and one scenario: one task, one region of the store, one
:func:`dvsc.simulate.simulate_batch` call of ``cm * cs`` trajectories
(member-major). ``cs = min(seeds, chunk_size)`` and ``cm = chunk_size // cs``
(at most the number of members). The design points come from
:mod:`dvsc.campaign.designs`.

Memory of one chunk in a worker (:func:`chunk_memory`, refused above
``campaign.max_chunk_memory_mb`` before any design work): the kernel keeps only
final states and in-kernel sums (summaries are reduced in the worker; no
trajectory leaves it), plus the recorded series a metric needs: ``y`` for the
settling time (step, seek, initial scenarios), the PES with ``keep_series``.
Each recorded series costs ``2 x 8 x 64 ceil(T / 64) x (N + 1)`` bytes
(kernel buffer and its copy, T runs of N steps), the settling time another
``8 T N``, realized drive disturbances ``16 T N (2 + rate)``; the rest is O(T)
and O(N).

Bit-identical results: every run is independent in the kernel and seeded from
its coordinates, so its values do not depend on its chunk - with one caveat
checked here (:attr:`CampaignPlan.warnings`): the kernels skip the zero
entries of the chunk's plant matrices (their union over the chunk) and may
fuse multiply-adds, so members whose matrices have zeros in different places
can change a run's last bits between chunkings.
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass, field
from typing import Any, Callable, ClassVar

import numpy as np

from .._format import num
from .._result import Result
from ..errors import DvscError
from .load import CampaignInput
from .designs import DesignPoint, design_points, first_line, linear_stability, refuse
from .scenarios import RunScenario, fixed_blocks, needs_realize, run_scenarios

__all__ = ["DIMS", "DesignPoint", "ChunkGrid", "Common", "CampaignPlan", "plan_campaign", "chunk_memory", "chunk_grid",
           "megabytes", "scenario_of_chunk", "SEED_RULE"]

#: The axes of the store, in order.
DIMS = ("member", "seed", "alpha", "rho", "phi", "scenario")
#: Trajectories per kernel block (dvsc.simulate's lane width; recorded series are padded to it).
_LANES = 64
#: Fixed allowance for one chunk's small arrays (seeds, keys, summaries), bytes.
_BASE_BYTES = 1 << 20
#: How the runs' seeds derive from their coordinates (written in the store and the summary).
SEED_RULE = ("SeedSequence(campaign.seed, spawn_key=(seed, sha256(scenario name)[:4])): the same realization for "
             "every member and design point")


class ChunkGrid:
    """The chunk grid of a campaign's task data: ``members[i:i+cm] x seeds[j:j+cs]`` at one index of the other axes.

    Mixed into the task data of every kind of campaign (:class:`Common`, and
    :class:`dvsc.campaign.dual_runs.DualCommon`), which have ``shape``, ``chunks``
    (``(cm, cs)``) and ``dims`` (the store's axes, member and seed first).

    Examples
    --------
    >>> from types import SimpleNamespace
    >>> g = SimpleNamespace(shape=(3, 4, 2), chunks=(2, 4))
    >>> ChunkGrid.grid.fget(g), ChunkGrid.region(SimpleNamespace(shape=(3, 4, 2), chunks=(2, 4), grid=(2, 1, 2)), 3)
    ((2, 1, 2), (slice(2, 3, None), slice(0, 4, None), slice(1, 2, None)))
    """

    @property
    def grid(self) -> tuple[int, ...]:
        """Number of chunks along each axis."""
        M, S = self.shape[:2]
        cm, cs = self.chunks
        return (math.ceil(M / cm), math.ceil(S / cs)) + tuple(self.shape[2:])

    @property
    def n_chunks(self) -> int:
        """Number of chunks (tasks)."""
        return math.prod(self.grid)

    def region(self, cid: int) -> tuple[slice, ...]:
        """The store region of chunk ``cid`` (C order over :attr:`grid`), one slice per axis."""
        idx = np.unravel_index(int(cid), self.grid)
        cm, cs = self.chunks
        M, S = self.shape[:2]
        m0, s0 = int(idx[0]) * cm, int(idx[1]) * cs
        return (slice(m0, min(M, m0 + cm)), slice(s0, min(S, s0 + cs))) + tuple(slice(int(i), int(i) + 1)
                                                                               for i in idx[2:])

    def runs_in(self, cid: int) -> int:
        """Runs of chunk ``cid``."""
        r = self.region(cid)
        return (r[0].stop - r[0].start) * (r[1].stop - r[1].start)


@dataclass(frozen=True)
class Common(ChunkGrid):
    """Everything a chunk's task needs, sent once to each worker (scattered).

    Parameters
    ----------
    key : str
        The campaign's identity (:func:`dvsc.campaign.store.campaign_key`).
    store, markers : str
        Paths of the Zarr store and of the completion markers' folder.
    shape, chunks : tuple of int
        Axis sizes (:data:`DIMS`) and ``(cm, cs)``.
    ts, scale : float
        Sample time; output unit -> reporting unit.
    metrics : tuple of str
    keep_series : bool
    metric_start : float
    plants : tuple of dvsc.simulate.Plant
        One per member.
    observer : dvsc.simulate.Observer
    designs : tuple of DesignPoint
        Flattened over (alpha, rho, phi), C order.
    linear_stable : ndarray
        ``(designs, members)``: the loop inside the boundary layer is stable (None with fixed blocks).
    scenarios : tuple of RunScenario
    seeds : tuple of int
    base_seed : int
    feedforward : bool
    actuator_block, sensor_block : LtiBlock or None
    scenario_plants : dict
        Scenario index -> the members as multirate plants, for realized input samples at
        ``input_rate`` samples per period (:func:`dvsc.pipeline.servo_sim.sim_plants`).
    structure : LoopStructure or None
        The controller's own loop (a ``[rules]`` file's DVSC: its blocks, feedforward and observer input,
        :func:`dvsc.pipeline.servo_sim.sim_controller`); each scenario sets its kind, set point and x0.
        None: the loop of ``feedforward`` and the fixed blocks.

    Examples
    --------
    >>> Common.__dataclass_fields__["shape"].type
    'tuple'
    """

    key: str
    store: str
    markers: str
    shape: tuple
    chunks: tuple
    ts: float
    scale: float
    metrics: tuple
    keep_series: bool
    metric_start: float
    plants: tuple
    observer: Any
    designs: tuple
    linear_stable: Any
    scenarios: tuple
    seeds: tuple
    base_seed: int
    feedforward: bool
    actuator_block: Any = None
    sensor_block: Any = None
    scenario_plants: Any = None
    structure: Any = None

    #: The store's axes.
    dims: ClassVar[tuple] = DIMS
    #: The chunk runner (:func:`dvsc.campaign.runs.run_chunk` dispatches on it).
    kind: ClassVar[str] = "single"

    def plants_of(self, k: int) -> tuple:
        """The simulated plants of scenario ``k`` (one per member)."""
        return (self.scenario_plants or {}).get(k, self.plants)


@dataclass(frozen=True, repr=False)
class CampaignPlan(Result):
    """A planned campaign: the common task data, the coordinates and the estimates.

    Attributes
    ----------
    input : CampaignInput
    common : Common
    coords : dict
        Axis name -> coordinate values.
    member_changes : tuple of dict
        What each member changes from the nominal plant.
    designs : tuple of DesignPoint
    units : dict
        Metric -> unit.
    chunk_bytes : int
        Memory estimate of one chunk's simulation (:func:`chunk_memory`).
    store_bytes : int
        Size of the result store (uncompressed).
    steps : int
        Simulated steps of the whole campaign.
    warnings : tuple of str
        What the reader of the results should know (e.g. members of different sparsity).
    variables : dict or None
        The store's variables beside the metrics (name -> (dims, values)); None: the design grid's
        (:func:`dvsc.campaign.store.create_store`).
    attrs : dict
        More attributes of the store.
    seed_rule : str
        How the runs' seeds derive from their coordinates.
    about : dict
        More entries of ``summary.json``.

    Examples
    --------
    >>> CampaignPlan.__dataclass_fields__["steps"].type
    'int'
    """

    input: Any = field(metadata={"json": False})
    common: Any = field(metadata={"json": False})
    coords: dict
    member_changes: tuple
    designs: tuple = field(metadata={"json": False})
    units: dict
    chunk_bytes: int
    store_bytes: int
    steps: int
    warnings: tuple = ()
    variables: Any = field(default=None, metadata={"json": False})
    attrs: dict = field(default_factory=dict)
    seed_rule: str = SEED_RULE
    about: dict = field(default_factory=dict)

    @property
    def runs(self) -> int:
        """Number of runs."""
        return math.prod(self.common.shape)

    def summary(self) -> str:
        """One line: runs, steps, chunks, the memory bound."""
        c = self.common
        return (f"{num(self.runs)} runs ({' x '.join(f'{n} {d}' for n, d in zip(c.shape, c.dims))}), "
                f"{num(float(self.steps))} steps, {c.n_chunks} chunks of up to {c.chunks[0] * c.chunks[1]} runs "
                f"(~{megabytes(self.chunk_bytes)} per task)")


def chunk_grid(M: int, S: int, chunk_size: int) -> tuple[int, int]:
    """``(cm, cs)``: members and seeds per chunk (module docstring).

    Parameters
    ----------
    M, S : int
        Members and seeds.
    chunk_size : int
        Runs per chunk wanted.

    Returns
    -------
    (int, int)

    Raises
    ------
    ZeroDivisionError
        ``S`` or ``chunk_size`` is 0 (the schema allows neither).

    Examples
    --------
    >>> chunk_grid(30, 4, 16), chunk_grid(3, 100, 16)
    ((4, 4), (1, 16))
    """
    cs = min(S, chunk_size)
    return min(M, max(1, chunk_size // cs)), cs


def chunk_memory(runs: int, steps: int, series: int, settling: bool) -> int:
    """Memory estimate of one chunk in a worker, bytes (module docstring).

    Parameters
    ----------
    runs, steps : int
        Trajectories of the chunk and steps of each.
    series : int
        Recorded series (``y`` for the settling time, the PES with ``keep_series``).
    settling : bool
        Whether the settling time is computed.

    Returns
    -------
    int

    Raises
    ------
    TypeError
        Non-numeric arguments.

    Examples
    --------
    >>> chunk_memory(256, 10_000, 0, False) == 1 << 20
    True
    >>> chunk_memory(64, 1000, 1, True)
    2585600
    """
    padded = _LANES * math.ceil(runs / _LANES)
    rec = 2 * 8 * padded * (steps + 1) * series
    return int(_BASE_BYTES + rec + (8 * runs * steps if settling else 0))


def megabytes(n: float) -> str:
    """A size in bytes as megabytes, ``"2.15 MB"`` (:func:`dvsc._format.num`).

    Parameters
    ----------
    n : float
        Bytes.

    Returns
    -------
    str

    Raises
    ------
    TypeError
        ``n`` is not a number.

    Examples
    --------
    >>> megabytes(2152272), megabytes(3.2e10)
    ('2.15 MB', '3.2e4 MB')
    """
    return f"{num(n / 1e6)} MB"


def run_estimates(inp: CampaignInput) -> tuple[int, int, int]:
    """``(chunk_bytes, store_bytes, steps)`` from the file alone; refuses an oversized chunk."""
    camp, spec, ts = inp.campaign, inp.spec, inp.plant.ts
    t = camp.table
    M, S = camp.shape[:2]
    cm, cs = chunk_grid(M, S, t.chunk_size)
    T = cm * cs
    n_points = math.prod(camp.shape[2:5])
    steps, worst, why = 0, 0, ""
    for nm in camp.scenarios:
        s = spec.scenario(nm)
        n = max(2, int(round((t.horizon if t.horizon is not None else s.duration) / ts)))
        steps += n * M * S * n_points
        settle = "settling_time" in t.metrics and s.kind in ("step", "seek", "initial")
        series = int(settle) + int(t.keep_series)
        b = chunk_memory(T, n, series, settle)
        if s.kind == "track-following" and needs_realize(inp.servo):  # per-run arrays: in, out, sensor, and a copy
            rate = max([x.rate for x in inp.servo.samples if x.where == "input"] + [1])
            b += 2 * 8 * T * n * (2 + rate)
        if b > worst:
            worst, why = b, (f"scenario {nm!r}: {T} runs x {n} steps"
                             + (", y recorded for settling_time" if settle else "")
                             + (", the PES kept (keep_series)" if t.keep_series else ""))
    limit = t.max_chunk_memory_mb * 1e6
    if worst > limit:
        raise refuse(spec.path, "campaign.chunk_size",
                      f"one chunk needs ~{megabytes(worst)} in a worker ({why}); the limit is "
                      f"campaign.max_chunk_memory_mb = {num(t.max_chunk_memory_mb)}: lower campaign.chunk_size or "
                      "the horizon" + (", or drop settling_time from campaign.metrics" if "settling_time" in why else ""))
    per_run = sum(1 if m == "stable" else 8 for m in t.metrics)
    store = camp.runs * per_run
    if t.keep_series:
        store += camp.runs * 8 * max(2, int(round(t.horizon / ts)))
    return worst, store, steps


def campaign_members(inp: CampaignInput) -> tuple[list, list, list]:
    from ..project.build import family_members  # design-time only (python-control)

    camp, spec = inp.campaign, inp.spec
    names, plants, changes = [], [], []
    fam = []
    if camp.family is not None and camp.family.members:
        fam = family_members(dataclasses.replace(spec, family=camp.family))
    taken = {m.name for m in fam}
    if camp.nominal:
        nm = "nominal"
        while nm in taken:
            nm = f"{nm} (design model)"
        names.append(nm)
        plants.append(inp.plant)
        changes.append({})
    for m in fam:
        if m.plant.n != inp.plant.n:
            raise refuse(spec.path, "campaign.family", f"member {m.name!r} has {m.plant.n} states; the design "
                          f"model has {inp.plant.n} (a member must have the nominal plant's order)")
        names.append(m.name)
        plants.append(m.plant)
        changes.append(dict(m.changes))
    return names, plants, changes


def pattern_warning(members: list) -> list[str]:
    """Members whose matrices have zeros in other places than the others' (see the module docstring)."""
    pats = {(tuple(map(tuple, m.A != 0)), tuple(np.ravel(m.B != 0)), tuple(np.ravel(m.C != 0))) for m in members}
    if len(pats) == 1:
        return []
    return [f"the members' matrices have {len(pats)} different patterns of zeros: the compiled kernel of a chunk "
            "depends on the zeros of its members, so a run's last bits may change with the chunking (fused "
            "multiply-adds); the results are still deterministic for this campaign file"]


def campaign_basis(inp: CampaignInput, free_bytes: int | None) -> tuple:
    """What every one-actuator plan starts from, checked before any design work.

    ``(chunk_bytes, store_bytes, steps, names, members, changes, scenarios)``: the size estimates (a store
    larger than ``free_bytes`` is refused), the members (:func:`campaign_members`) and the run scenarios
    (:func:`dvsc.campaign.scenarios.run_scenarios`; a disturbance a campaign cannot simulate is refused
    with its key path).
    """
    spec, camp = inp.spec, inp.campaign
    chunk_bytes, store_bytes, steps = run_estimates(inp)
    if free_bytes is not None and store_bytes > free_bytes:
        raise refuse(spec.path, "campaign", f"the store needs ~{megabytes(store_bytes)} and only "
                      f"{megabytes(free_bytes)} are free there: fewer runs or metrics, or another --out")
    names, members, changes = campaign_members(inp)
    try:
        scen = run_scenarios(spec, camp.scenarios, inp.plant, inp.servo, members, camp.table.horizon)
    except DvscError as exc:
        raise refuse(spec.path, "campaign.scenarios", first_line(exc)) from exc
    return chunk_bytes, store_bytes, steps, names, members, changes, scen


def multirate_plants(scenarios: tuple, members: list) -> dict:
    """Scenario index -> the members as exact sub-sampled plants, for scenarios with input samples at a
    multiple of the control rate (:func:`dvsc.pipeline.servo_sim.sim_plants`)."""
    out = {}
    for k, sc in enumerate(scenarios):
        if sc.input_rate > 1:
            from ..pipeline.servo_sim import sim_plants  # exact sub-sampled plants (fractional delay)

            out[k] = tuple(sim_plants(members, sc.input_rate))
    return out


def metric_units(inp: CampaignInput) -> dict:
    """The unit of each one-actuator metric (output and input units of the plant)."""
    u_out, u_in = inp.plant.unit, inp.spec.plant.input_unit or "input units"
    return {"three_sigma_pes": u_out, "settling_time": "s", "peak_u": u_in, "fraction_outside": "", "stable": "",
            "rms_error": u_out, "peak_error": u_out, "rms_u": u_in}


def plan_campaign(inp: CampaignInput, *, key: str, store: str, markers: str,
                  say: Callable[[str], None] | None = None, free_bytes: int | None = None) -> CampaignPlan:
    r"""Plan a campaign (module docstring): estimates first, then members, designs and scenarios.

    Parameters
    ----------
    inp : CampaignInput
        :func:`dvsc.campaign.load.load_campaign`.
    key : str
        The campaign's identity.
    store, markers : str
        Paths of the store and of the markers' folder (as the workers see them).
    say : callable, optional
        Progress messages.
    free_bytes : int, optional
        Free space where the store goes: a larger store is refused (with the estimate).

    Returns
    -------
    CampaignPlan

    Raises
    ------
    DesignFileError
        A chunk over the memory limit (with the estimate), a store larger than
        ``free_bytes``, a member of another order, a target filter or observer that
        cannot be designed, a disturbance a campaign cannot simulate.

    Examples
    --------
    >>> import pathlib, tempfile
    >>> from dvsc.campaign.load import load_campaign
    >>> d = pathlib.Path(tempfile.mkdtemp())
    >>> _ = (d / "c.toml").write_text('[plant]\nkind = "tf"\nnum = [1]\nden = [1, 0, 0]\nts = 1e-3\n'
    ...     '[target]\nmethod = "kalman"\nG = "input"\nQ = 1.0\n[dvsc]\nalpha = -0.5\ndt = 1e-3\nphi = 1e-3\n'
    ...     '[hyperplane]\nmethod = "qltr"\nrho = [1e4]\n[[scenarios]]\nname = "s"\nkind = "step"\n'
    ...     'amplitude = 1\nduration = 1.0\n[campaign]\nseeds = 64\nchunk_size = 64\nhorizon = 100.0\n'
    ...     'max_chunk_memory_mb = 10\n')
    >>> plan_campaign(load_campaign(d / "c.toml"), key="k", store=str(d / "s"), markers=str(d / "m"))
    Traceback (most recent call last):
    ...
    dvsc.errors.DesignFileError: ...: 1 problem(s)
      - ...: campaign.chunk_size: one chunk needs ~155 MB in a worker (scenario 's': 64 runs x 100000 steps, y recorded for settling_time); the limit is campaign.max_chunk_memory_mb = 10: lower campaign.chunk_size or the horizon, or drop settling_time from campaign.metrics
    """
    from ..simulate import Plant

    say = say or (lambda s: None)
    spec, camp, plant = inp.spec, inp.campaign, inp.plant
    t = camp.table
    b = campaign_basis(inp, free_bytes)
    chunk_bytes, store_bytes, steps, names, members, changes, scen = b
    try:
        act, sen = fixed_blocks(inp.servo, plant.ts)
    except DvscError as exc:
        raise refuse(spec.path, "campaign.scenarios", first_line(exc)) from exc
    points, observer, (alphas, rhos, phis) = design_points(inp, say)
    feedforward = bool(spec.observer.feedforward)
    stable = None if (act is not None or sen is not None) else linear_stability(points, members, observer,
                                                                                  feedforward)
    multirate = multirate_plants(scen, members)
    cm, cs = chunk_grid(len(names), len(camp.seeds), t.chunk_size)
    shape = (len(names), len(camp.seeds), len(alphas), len(rhos), len(phis), len(scen))
    common = Common(key=key, store=store, markers=markers, shape=shape, chunks=(cm, cs), ts=plant.ts,
                    scale=plant.position_scale, metrics=tuple(t.metrics), keep_series=bool(t.keep_series),
                    metric_start=float(t.metric_start),
                    plants=tuple(Plant(m.A, m.B[:, 0], m.C[0], dt=m.ts) for m in members),
                    observer=observer.observer, designs=points, linear_stable=stable, scenarios=scen,
                    seeds=tuple(camp.seeds), base_seed=int(t.seed), feedforward=feedforward,
                    actuator_block=act, sensor_block=sen, scenario_plants=multirate or None)
    coords = {"member": list(names), "seed": list(camp.seeds), "alpha": list(alphas), "rho": list(rhos), "phi": list(phis),
              "scenario": [s.name for s in scen]}
    units = metric_units(inp)
    warnings = list(pattern_warning(members))
    return CampaignPlan(inp, common, coords, tuple(changes), points, units, chunk_bytes, store_bytes, steps,
                        tuple(warnings))


def scenario_of_chunk(common: Common, cid: int) -> RunScenario:
    """The scenario of chunk ``cid``.

    Parameters
    ----------
    common : Common
    cid : int

    Returns
    -------
    RunScenario

    Raises
    ------
    ValueError
        ``cid`` outside the chunk grid.
    """
    return common.scenarios[common.region(cid)[5].start]
