"""Monte Carlo campaigns on Dask (issue 12): plant members x disturbance seeds x design grid x scenarios.

``dvsc campaign FILE --out DIR [--scheduler ADDRESS] [--workers N]`` and its
Python equivalent :func:`run_campaign` run the ``[campaign]`` of a design file
(:mod:`dvsc.project.schema_campaign`): every combination of plant member,
disturbance seed, design point (alpha, rho, phi) and scenario is one closed-loop
run of the batched numba kernel (:func:`dvsc.simulate.simulate_batch`), reduced
in the worker to the metrics kept (3-sigma PES, settling time, peak |u|,
fraction of time outside the boundary layer, stable or not).

==========================  ====================================================
module                      what
==========================  ====================================================
:mod:`.load`                the file and its ``[campaign]``, every problem at once
:mod:`.plan`                members, scenarios, chunk grid, memory bound
:mod:`.designs`             the design points of the grid (alpha, rho, phi)
:mod:`.scenarios`           what a run simulates; seeds from coordinates
:mod:`.runs`                one chunk, as a Dask task runs it
:mod:`.store`               the Zarr store (xarray), completion markers, verification
:mod:`.engine`              Dask (LocalCluster or an existing scheduler) or in-process
:mod:`.summary`             percentiles, worst cases, factors, worst members
:mod:`.output`              ``summary.json``, ``index.html``, figures
:mod:`.api`                 :func:`run_campaign`, :class:`CampaignResult`
:mod:`.dual_plan`           a two-actuator file: members x seeds x controllers
:mod:`.dual_runs`           its chunks: stroke-limited runs (``simulate_dual``)
:mod:`.rules_plan`          a ``[rules]`` file: members x seeds x scenarios of its rules DVSC
==========================  ====================================================

A file with ``[rules]`` (issue 11) runs the controller ``dvsc design`` scores
and ``dvsc simulate`` / ``export`` run (:mod:`dvsc.project.rules_cache`, from
``OUT/.cache``), in the servo loop as ``dvsc simulate`` runs it, on one point of
the design axes; a ``[campaign]`` grid or a seek scenario there is refused.

A two-actuator design file (``[dual_stage]``, issue 17) runs the same way: its
``[campaign]`` (:mod:`dvsc.project.schema_campaign_dual`) crosses the members,
the disturbance seeds and the two controllers of the design ``dvsc design``
chooses, each run the stroke-limited track following of
:func:`dvsc.pipeline.dual_sim.simulate_dual`, in the same store, engine and
resume machinery.

Results are deterministic and independent of the cluster: a run's random
numbers derive from its coordinates, every run is independent in the kernel,
and each chunk writes its own region, so the store is the same bit for bit
whatever the workers, the chunking or the order of completion, and a campaign
killed at any moment resumes with the same command.

Importing this package is cheap (names load on first use, PEP 562): ``dask``,
``distributed``, ``xarray`` and ``zarr`` (the ``campaign`` extra) are
imported only when a campaign runs.
"""

from __future__ import annotations

import importlib
from typing import Any

_WHERE = {
    "run_campaign": "api", "CampaignResult": "api", "load_campaign": "load", "CampaignInput": "load",
    "plan_campaign": "plan", "CampaignPlan": "plan", "open_results": "store", "Progress": "engine",
    "local_cluster": "engine", "summarise": "summary",
}

__all__ = list(_WHERE)


def __getattr__(name: str) -> Any:
    if name in _WHERE:
        # lazy on purpose (module docstring): `import dvsc.campaign` must not import Dask, numba or python-control
        return getattr(importlib.import_module(f".{_WHERE[name]}", __name__), name)
    raise AttributeError(f"module 'dvsc.campaign' has no attribute {name!r}")


def __dir__() -> list[str]:
    return sorted(__all__)
