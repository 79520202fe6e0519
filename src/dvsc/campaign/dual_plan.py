"""A two-actuator (dual-stage) campaign, read and planned on the client: members x seeds x controllers.

A design file with a ``[dual_stage]`` table and a ``[campaign]``
(:mod:`dvsc.project.schema_campaign_dual`) runs, for every plant member (the nominal plant and / or
the ``[family]`` members), every disturbance seed and each of the two controllers of the design
``dvsc design`` chooses (the dual-stage DVSC and the decoupled baseline), the stroke-limited track
following of ``dvsc simulate`` (:func:`dvsc.pipeline.dual_sim.simulate_dual`), reduced in the
worker to the metrics kept (:data:`~dvsc.project.schema_campaign_dual.DUAL_METRICS`).

The machinery is that of one-actuator campaigns (:mod:`dvsc.campaign`): the same Zarr store with
named coordinates (axes :data:`DUAL_DIMS`), one region and one completion marker per chunk, the
same engine (Dask or in-process), resume and summaries; only the task data
(:class:`~dvsc.campaign.dual_runs.DualCommon`) and the chunk runner
(:func:`~dvsc.campaign.dual_runs.simulate_dual_chunk`) are the dual-stage ones. A chunk is
``members[i:i+cm] x seeds[j:j+cs]`` for one controller.

The design: the choice of ``dvsc design`` for this very file (its bytes and dvsc version), reused
from ``OUT/.cache`` as ``dvsc simulate`` does (:func:`dvsc.project.api_dual.dual_choice`; computed
and cached there when missing), both controllers rebuilt from it
(:func:`dvsc.pipeline.dual_design.redesign`); the DVSC runs on each member behind its controller's
input blocks, the baseline on the bare member, as in ``dvsc simulate``. ``stable`` is the run
staying finite and the linear loop (the DVSC inside its layers) on that member being stable
(:func:`dvsc.analysis.mimo.dual_loop`).

Memory of one chunk in a worker (:func:`dual_chunk_memory`): the runs of a chunk run one after
another, each holding its disturbance realization and its series over ``transient + scored``
steps (:data:`DUAL_BYTES_PER_STEP`), dropped once reduced; the chunk's metrics are O(runs). A
larger estimate than ``campaign.max_chunk_memory_mb`` is refused before any design work.
"""

from __future__ import annotations

import json
from typing import Any, Callable

import numpy as np

from ..project.api_dual import dual_choice
from ..project.build_dual import member_specs, members_of, settings_of
from ..project.schema_campaign_dual import CONTROLLER_KEYS
from .designs import refuse
from .dual_runs import DUAL_DIMS, DUAL_SEED_RULE, DualCommon
from .load import DualCampaignInput
from .plan import CampaignPlan, chunk_grid, megabytes

__all__ = ["plan_dual_campaign", "dual_chunk_memory", "DUAL_DIMS", "DUAL_BYTES_PER_STEP"]

#: Bytes per simulated step of one run held in a worker: the disturbance realization (input, output, sensor and
#: the PSD sequence's temporaries, ~60 B), the run's series (PES, PZT, its demand, d_out: 32 B; u: 16 B; three
#: flags) - ~200 B/step measured by tracemalloc on examples/dual_stage.toml - with a margin of 2.5.
DUAL_BYTES_PER_STEP = 512
#: Fixed allowance of one chunk (the controllers' closures, the result object, the region's arrays), bytes.
_BASE_BYTES = 1 << 20


def dual_chunk_memory(runs: int, steps: int, metrics: int) -> int:
    """Memory estimate of one chunk of a two-actuator campaign in a worker, bytes (module docstring).

    Parameters
    ----------
    runs : int
        Runs of the chunk (one after another).
    steps : int
        Simulated steps of each (unscored and scored).
    metrics : int
        Metrics kept.

    Returns
    -------
    int

    Examples
    --------
    >>> dual_chunk_memory(16, 3072, 6)
    2622976
    """
    return int(_BASE_BYTES + DUAL_BYTES_PER_STEP * steps + 2 * 8 * runs * metrics)


def _estimates(inp: DualCampaignInput) -> tuple[int, int, int]:
    camp, spec = inp.campaign, inp.spec
    t = camp.table
    M, S, C = camp.shape
    cm, cs = chunk_grid(M, S, t.chunk_size)
    total = camp.n_steps + camp.transient_steps
    chunk = dual_chunk_memory(cm * cs, total, len(t.metrics))
    if chunk > t.max_chunk_memory_mb * 1e6:
        raise refuse(spec.path, "campaign.horizon",
                     f"one chunk needs ~{megabytes(chunk)} in a worker (each run holds {total} steps of series: "
                     f"{camp.transient_steps} unscored + {camp.n_steps} scored); the limit is "
                     f"campaign.max_chunk_memory_mb = {t.max_chunk_memory_mb:g}: a shorter campaign.horizon or "
                     "pes.transient_steps")
    store = camp.runs * sum(1 if m == "stable" else 8 for m in t.metrics)
    return chunk, store, camp.runs * total


def plan_dual_campaign(inp: DualCampaignInput, *, key: str, store: str, markers: str, out: Any = None,
                       say: Callable[[str], None] | None = None, free_bytes: int | None = None) -> CampaignPlan:
    """Plan a two-actuator campaign (module docstring): estimates first, then the design, members and stability.

    Parameters
    ----------
    inp : DualCampaignInput
    key : str
        The campaign's identity.
    store, markers : str
        Paths of the store and of the markers' folder (as the workers see them).
    out : str or Path, optional
        The command's ``--out``: the design is reused from (or cached in) ``out/.cache``.
    say : callable, optional
    free_bytes : int, optional
        Free space where the store goes: a larger store is refused.

    Returns
    -------
    CampaignPlan
        ``common`` a :class:`~dvsc.campaign.dual_runs.DualCommon`.

    Raises
    ------
    DesignFileError
        A chunk over the memory limit, a store larger than ``free_bytes`` (with the estimates).
    DesignError
        The searches find no admissible point (when the design is not cached).
    """
    from ..analysis.mimo import dual_loop  # design time only (the worker needs none of it)
    from ..pipeline.dual_design import redesign

    say = say or (lambda s: None)
    camp, chk = inp.campaign, inp.check
    spec, plant, setup = chk.spec, chk.plant, chk.setup
    chunk_bytes, store_bytes, steps = _estimates(inp)
    if free_bytes is not None and store_bytes > free_bytes:
        raise refuse(spec.path, "campaign", f"the store needs ~{megabytes(store_bytes)} and only "
                     f"{megabytes(free_bytes)} are free there: fewer runs or metrics, or another --out")
    choice, source = dual_choice(chk, inp.cache_key, out=out, progress=say)
    say("rebuilding both controllers from the design's choice")
    d, b = redesign(plant, setup, settings_of(spec), choice)
    members = ([("nominal", plant)] if camp.nominal else []) + (list(members_of(spec, plant)) if camp.family else [])
    changes = ([{}] if camp.nominal else []) + ([{"frequency": f, "damping": z, "pzt_gain": g}
                                                 for _, f, z, g in member_specs(spec)] if camp.family else [])
    blocks = d.plant.input_blocks
    by_key = {"dvsc": (d.controller, tuple(mp.with_input_blocks(*blocks) if any(blocks) else mp for _, mp in members)),
              "baseline": (b, tuple(mp for _, mp in members))}
    ctrls = tuple(by_key[c][0] for c in camp.controllers)
    plants = tuple(by_key[c][1] for c in camp.controllers)
    names = tuple(CONTROLLER_KEYS[c] for c in camp.controllers)
    say("checking the linear loops on every member")
    stable = np.array([[bool(dual_loop(pl, k).stable) for pl in pls] for k, pls in zip(ctrls, plants)])
    cm, cs = chunk_grid(len(members), len(camp.seeds), camp.table.chunk_size)
    shape = (len(members), len(camp.seeds), len(names))
    common = DualCommon(key=key, store=store, markers=markers, shape=shape, chunks=(cm, cs),
                        metrics=tuple(camp.table.metrics), plants=plants, controllers=ctrls, names=names, setup=setup,
                        n_steps=camp.n_steps, transient_steps=camp.transient_steps, seeds=tuple(camp.seeds),
                        base_seed=int(camp.table.seed), linear_stable=stable)
    coords = {"member": [n for n, _ in members], "seed": list(camp.seeds), "controller": list(names)}
    out_u = plant.output_unit
    units = {"three_sigma_pes": out_u, "pzt_three_sigma": out_u, "fraction_at_limit": "", "worst_excursion": "",
             "peak_u_vcm": plant.vcm.input_unit, "peak_u_pzt": plant.pzt.input_unit, "fraction_outside": "",
             "stable": ""}
    variables = {"linear_stable": (("controller", "member"), stable)}
    attrs = {"seed_rule": DUAL_SEED_RULE, "kind": "dual-stage", "design_source": source,
             "design_choice": json.dumps(choice, sort_keys=True), "stroke": float(plant.stroke),
             "scored_steps": int(camp.n_steps), "transient_steps": int(camp.transient_steps)}
    pitch = setup.track_pitch
    about = {"kind": "dual-stage", "design": {"source": source, "choice": choice}, "stroke": float(plant.stroke),
             "track_pitch": None if pitch is None else float(pitch), "scored_steps": int(camp.n_steps),
             "transient_steps": int(camp.transient_steps), "dims": list(DUAL_DIMS)}
    warnings = tuple(f"the linear loop of the {n} on {m} is not stable (its runs are not stable)" for i, n in enumerate(names)
                     for j, (m, _) in enumerate(members) if not stable[i, j])
    return CampaignPlan(inp, common, coords, tuple(changes), (), units, chunk_bytes, store_bytes, steps, warnings,
                        variables=variables, attrs=attrs, seed_rule=DUAL_SEED_RULE, about=about)
