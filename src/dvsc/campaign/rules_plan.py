"""The campaign of a file with ``[rules]``: members x seeds x scenarios of THE rules DVSC.

The DVSC that ``dvsc design`` scores, ``dvsc simulate`` runs and ``dvsc
export`` writes for such a file is the rules' controller
(:mod:`dvsc.project.rules_cache`: read from ``OUT/.cache``, designed and
stored there when missing). The campaign runs that controller, in the servo
loop as ``dvsc simulate`` does (:func:`dvsc.pipeline.servo_sim.sim_controller`:
its observer in its own form, its fixed blocks and notches, its observer
input), inside the usual chunk / store / resume machinery. The design axes
``alpha``, ``rho``, ``phi`` keep one value each: the controller's ``alpha``
and ``phi`` and the rules' ``rho``; a ``[campaign]`` grid with ``[rules]`` is
refused by :func:`dvsc.campaign.load.load_campaign`.

Scenario kinds, as ``dvsc simulate`` runs the rules DVSC
(:func:`dvsc.project.servo_simulate.rules_scenarios`):

* ``track-following``: regulation under the file's ``[[disturbances]]``;
* ``step`` / ``initial``: the output-error loop (the controller sees
  ``y - r``, ``x_d = 0``), from the set point / the member's initial state;
* ``seek`` is refused (``campaign.scenarios``): the rules' DVSC has no
  reference model for ``x_d`` (``dvsc simulate`` does not run it either).

``stable`` is the simulated run staying finite and the member's loop with
the controller inside the boundary layer being stable (the analytic loop of
``dvsc design``, :func:`dvsc.pipeline.servo.evaluate_loop`).
"""

from __future__ import annotations

import dataclasses
from typing import Any, Callable

import numpy as np

from .._format import num
from .designs import DesignPoint, refuse
from .load import CampaignInput
from .plan import CampaignPlan, Common, campaign_basis, chunk_grid, metric_units, multirate_plants, pattern_warning

__all__ = ["plan_rules_campaign", "controller_statement"]


def controller_statement(rc: Any) -> str:
    """Which controller the campaign ran: the rules' design, where it came from and its numbers.

    Parameters
    ----------
    rc : RulesController
        :func:`dvsc.project.rules_cache.obtain`.

    Returns
    -------
    str

    Examples
    --------
    >>> from types import SimpleNamespace as N
    >>> controller_statement(N(design="[rules] (issue 11)", source="computed", rho=3.1e5,
    ...                        controller=N(law=N(alpha=-0.9, phi=4e-3, K=7.6e-3))))[:60]
    'DVSC: the [rules] (issue 11) controller that dvsc design sco'
    """
    law = rc.controller.law
    return (f"DVSC: the {rc.design} controller that dvsc design scores and dvsc simulate / export run ({rc.source}); "
            f"rho = {num(rc.rho)}, alpha = {num(law.alpha)}, phi = {num(law.phi)}, K = {num(law.K)}; the "
            "[dvsc] / [hyperplane] design is not run")


def _loop_stable(members: list, k: Any, setup: Any) -> np.ndarray:
    """``(1, members)``: the member's loop with ``k`` inside the boundary layer is stable (as dvsc design says)."""
    from ..pipeline.servo import evaluate_loop  # design-time only (python-control)
    from ..pipeline.servo_parts import ServoSetup

    setup = setup or ServoSetup()
    return np.array([[bool(evaluate_loop(m, k, setup, name="DVSC").stable) for m in members]])


def plan_rules_campaign(inp: CampaignInput, *, out: Any, key: str, store: str, markers: str,
                        say: Callable[[str], None] | None = None, free_bytes: int | None = None) -> CampaignPlan:
    """Plan the campaign of a ``[rules]`` file (module docstring): one design point, the rules' controller.

    Parameters
    ----------
    inp : CampaignInput
        :func:`dvsc.campaign.load.load_campaign` of a file with ``[rules]``.
    out : path
        The command's ``--out``: the controller is reused from (or stored in) ``out/.cache``.
    key, store, markers, say, free_bytes
        As :func:`dvsc.campaign.plan.plan_campaign`.

    Returns
    -------
    CampaignPlan
        ``about["controller"]`` says which controller ran.

    Raises
    ------
    DesignFileError
        A seek scenario, a chunk over the memory limit, a store larger than ``free_bytes``, a member of
        another order, a disturbance a campaign cannot simulate; what the rules design refuses.
    """
    from ..pipeline.servo_sim import sim_controller
    from ..project import api as PA
    from ..project.rules_cache import obtain
    from ..simulate import Plant

    say = say or (lambda s: None)
    spec, camp, plant = inp.spec, inp.campaign, inp.plant
    t = camp.table
    seek = [nm for nm in camp.scenarios if spec.scenario(nm).kind == "seek"]
    if seek:
        raise refuse(spec.path, "campaign.scenarios", f"{', '.join(map(repr, seek))} is a seek scenario: the [rules] "
                     "DVSC sees y - r with x_d = 0 and has no reference model for the trajectory (dvsc simulate does "
                     "not run it either); leave it out of campaign.scenarios")
    chunk_bytes, store_bytes, steps, names, members, changes, scen = campaign_basis(inp, free_bytes)
    # steps and regulation as dvsc simulate runs the rules DVSC: the output-error loop
    scen = tuple(dataclasses.replace(s, loop="error") if s.kind in ("step", "initial") else s for s in scen)
    chk, file_key = PA._check(spec.path)  # the cache key of dvsc design / simulate for this very file
    rc = obtain(chk, file_key, out=out, say=say)
    k = rc.controller
    obs, ctl, st = sim_controller(k)
    law = k.law
    point = DesignPoint(float(law.alpha), float(rc.rho), float(law.phi), float(rc.rho), ctl, np.ravel(law.F))
    say("checking each member's loop with the [rules] controller")
    stable = _loop_stable(members, k, inp.servo)
    multirate = multirate_plants(scen, members)
    cm, cs = chunk_grid(len(names), len(camp.seeds), t.chunk_size)
    shape = (len(names), len(camp.seeds), 1, 1, 1, len(scen))
    common = Common(key=key, store=store, markers=markers, shape=shape, chunks=(cm, cs), ts=plant.ts,
                    scale=plant.position_scale, metrics=tuple(t.metrics), keep_series=bool(t.keep_series),
                    metric_start=float(t.metric_start),
                    plants=tuple(Plant(m.A, m.B[:, 0], m.C[0], dt=m.ts) for m in members),
                    observer=obs, designs=(point,), linear_stable=stable, scenarios=scen,
                    seeds=tuple(camp.seeds), base_seed=int(t.seed), feedforward=bool(st.feedforward),
                    actuator_block=st.actuator_block, sensor_block=st.sensor_block,
                    scenario_plants=multirate or None, structure=st)
    coords = {"member": list(names), "seed": list(camp.seeds), "alpha": [point.alpha], "rho": [point.rho],
              "phi": [point.phi], "scenario": [s.name for s in scen]}
    units = metric_units(inp)
    one = ("alpha", "rho", "phi")
    # the law's own row (a robust design's reduced model has fewer states than the plant)
    variables = {"G": (one + ("law_state",), np.reshape(np.asarray(law.G, float), (1, 1, 1, -1))),
                 "K": (one, np.full((1, 1, 1), float(law.K))), "design_rho": (one, np.full((1, 1, 1), rc.rho)),
                 "design_ok": (one, np.ones((1, 1, 1), bool)),
                 "linear_stable": (one + ("member",), stable.reshape(1, 1, 1, -1))}
    statement = controller_statement(rc)
    say(statement)
    return CampaignPlan(inp, common, coords, tuple(changes), (point,), units, chunk_bytes, store_bytes, steps,
                        tuple(pattern_warning(members)) + tuple(f"note: {n}" for n in rc.notes),
                        variables=variables, attrs={"dvsc_controller": statement},
                        about={"controller": statement, "rules": {"design": rc.design, "source": rc.source,
                                                                   "rho": rc.rho, "alpha": float(law.alpha),
                                                                   "phi": float(law.phi), "K": float(law.K)}})
