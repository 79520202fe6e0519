"""``dvsc simulate``'s servo part: track following under the drive's disturbances, DVSC next to the baseline.

* ``kind = "track-following"`` scenarios run every controller (DVSC as
  implemented with its full nonlinear law, and the baseline) on the nominal
  plant under one realization of the file's ``[[disturbances]]``
  (:func:`dvsc.pipeline.servo_sim.realize`: the same samples for both), and
  report the simulated 3-sigma PES next to the analytic one of the same loop;
* ``kind = "step"`` / ``"initial"`` scenarios also run the baseline, with the
  same set point / initial state, so its settling time and peak error stand
  beside the DVSC run's.

The first ``pes.transient_steps`` (or a tenth of a short run) are not scored.

A file with ``[rules]`` (:func:`rules_scenarios`) runs THE rules DVSC - the
controller ``dvsc design`` scores and ``dvsc export`` writes
(:mod:`dvsc.project.rules_cache`), plain or robust - in every scenario it
can: track following beside the baseline, and the step / initial scenarios
in the servo loop as implemented (observer in its own form, the fixed blocks
and notches in the loop; a step is fed to it as the thesis's steps are,
Figures 5.5-5.6: the controller sees ``y - r``, ``x_d = 0``). A seek
scenario needs a reference model (``x_d``) that the rules' controller does
not have: it is not run, and ``design_source`` says so.
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass, field
from typing import Any, Callable

import numpy as np

from .._result import Result

__all__ = ["ServoScenarioRun", "servo_scenarios", "rules_scenarios"]


@dataclass(frozen=True, repr=False)
class ServoScenarioRun(Result):
    """One controller in one scenario of ``dvsc simulate``.

    Attributes
    ----------
    scenario, kind, controller : str
    metrics : dict
        ``three_sigma_pes`` (simulated, output units), ``analytic_three_sigma`` (track following),
        ``percent`` (of the track pitch), ``peak_u``, ``rms_u``, ``fraction_outside`` (DVSC),
        ``settling_time`` / ``peak_error`` (steps), ``scored_from`` (s).
    unit : str
    result : SimulationResult
        (not in ``to_dict()``)

    Examples
    --------
    >>> ServoScenarioRun("tf", "track-following", "PID", {"three_sigma_pes": 0.1}, "um", None).to_dict()["controller"]
    'PID'
    """

    scenario: str
    kind: str
    controller: str
    metrics: dict
    unit: str
    result: Any = field(repr=False, metadata={"json": False})


def _k0(setup: Any, n: int) -> int:
    return min(setup.transient_steps, n // 10)


def _track(chk: Any, s: Any, controllers: dict, nominal: dict) -> list[ServoScenarioRun]:
    from ..pipeline import servo_sim as SS
    from ..simulate import Disturbances, Recording, simulate_loop

    setup, plant = chk.servo, chk.plant
    ts = plant.ts
    n = max(2, int(round(s.duration / ts)))
    rate = SS.input_rate(setup)
    dist = SS.realize(setup, n, ts)
    (sp,) = SS.sim_plants([plant], rate)
    k0 = _k0(setup, n)
    out = []
    for name, k in controllers.items():
        obs, ctl, st = SS.sim_controller(k)
        r = simulate_loop(sp, ctl, observer=obs, n_steps=n, ts=ts, structure=st,
                          disturbances=Disturbances(input=np.ravel(dist["input"]) if rate > 1 else dist["input"],
                                                    output=dist["output"], sensor=dist["sensor"], input_rate=rate),
                          recording=Recording(series=("y", "u", "pes", "pes_true", "s_hat")))
        e = np.asarray(r.pes_true if setup.output == "off_track" else r.pes)[k0:]
        three = float(3.0 * np.std(e))
        an = nominal.get(name)
        m = {"three_sigma_pes": three, "analytic_three_sigma": None if an is None or not an.stable else an.three_sigma,
             "percent": None if setup.track_pitch is None else 100.0 * three / setup.track_pitch,
             "peak_u": float(np.max(np.abs(r.u[k0:]))), "rms_u": float(np.sqrt(np.mean(r.u[k0:] ** 2))),
             "scored_from": k0 * ts, "steps": n}
        if obs is not None:
            m["fraction_outside"] = float(np.mean(np.abs(r.s_hat[k0:]) > k.law.phi))
        out.append(ServoScenarioRun(s.name, s.kind, name, m, setup.unit, r))
    return out


def _inputs(chk: Any, s: Any) -> tuple[Any, int, dict, Any]:
    """``(scenario, steps, loop, disturbances)`` of a step / initial scenario, the same for every controller:
    the set point or initial state, the scenario's input disturbance and sensor noise."""
    from ..pipeline.scenarios import equilibrium_state
    from ..simulate import Disturbances
    from .build import scenario_of

    plant = chk.plant
    sc = scenario_of(s)
    n = max(2, int(round(s.duration / plant.ts)))
    if s.kind == "step":
        loop = {"setpoint": s.amplitude / plant.position_scale}
    else:
        loop = {"x0": np.array(s.initial_state, float) if s.initial_state is not None
                else equilibrium_state(plant.A, plant.B, plant.C, s.initial_output / plant.position_scale)}
    noise = None if sc.sensor_noise is None else sc.sensor_noise.sample(n, plant.ts)
    return sc, n, loop, Disturbances(input=sc.disturbance, sensor=noise)


def _baseline_run(chk: Any, s: Any, name: str, k: Any) -> ServoScenarioRun:
    from ..pipeline import servo_sim as SS
    from ..simulate import LoopStructure, Recording, simulate_loop

    plant = chk.plant
    ts, scale = plant.ts, plant.position_scale
    _, n, loop, dist = _inputs(chk, s)
    _, ctl, _ = SS.sim_controller(k)
    r = simulate_loop((plant.A, plant.B[:, 0], plant.C[0]), ctl, n_steps=n, ts=ts, structure=LoopStructure(**loop),
                      disturbances=dist, recording=Recording(series=("y", "u")))
    try:
        settle = r.settling_time(s.settle_tolerance)
    except Exception:  # noqa: BLE001 - a run without a set-point change has no settling time
        settle = None
    err = r.error
    m = {"settling_time": settle, "peak_error": float(np.max(np.abs(err)) * scale),
         "final_error": float(abs(err[-1]) * scale), "peak_u": float(np.max(np.abs(r.u))),
         "rms_u": float(np.sqrt(np.mean(r.u ** 2))), "horizon": float(s.duration)}
    return ServoScenarioRun(s.name, s.kind, name, m, plant.unit, r)


def servo_scenarios(chk: Any, G: Any, observer: Any, names: list[str], say: Callable[[str], None], *,
                    dvsc: Any = None) -> tuple[ServoScenarioRun, ...]:
    """The servo runs of ``dvsc simulate`` for the scenarios ``names`` (module docstring).

    Parameters
    ----------
    chk : CheckResult
        With its servo setup.
    G : array_like
        The chosen hyperplane.
    observer : dvsc.pipeline.ObserverDesign
    names : list of str
        Scenario names to run.
    say : callable
    dvsc : ImplementedController, optional
        The DVSC that runs (``[rules]``); default the one of ``G`` and ``observer`` with the file's ``[dvsc]``.

    Returns
    -------
    tuple of ServoScenarioRun
    """
    from ..pipeline import servo as SV
    from .servo_run import _baseline

    spec, setup = chk.spec, chk.servo
    if setup is None:
        return ()
    baseline, _ = _baseline(chk)
    if dvsc is None:
        dvsc = SV.dvsc_controller(chk.plant, G, chk.parameters, observer, feedforward=spec.observer.feedforward,
                                  switching=spec.dvsc.switching, setup=setup, name="DVSC")
    controllers: dict = {"DVSC": dvsc}
    if baseline is not None:
        controllers[baseline.name if baseline.name != "DVSC" else "baseline"] = baseline
    out: list[ServoScenarioRun] = []
    nominal: dict = {}
    for nm in names:
        s = spec.scenario(nm)
        if s.kind == "track-following":
            if not nominal:
                from ..pipeline.servo_sim import samples_variances

                for c, k in controllers.items():
                    e = SV.evaluate_loop(chk.plant, k, setup, name=c)
                    if e.stable and setup.samples:
                        e = SV.with_samples(e, setup, samples_variances([chk.plant], k, setup)[0])
                    nominal[c] = e
            say(f"simulating {nm} ({', '.join(controllers)})")
            out += _track(chk, s, controllers, nominal)
        elif s.kind in ("step", "initial") and baseline is not None:
            bname = next(c for c in controllers if c != "DVSC")
            say(f"simulating {nm} with {bname}")
            out.append(_baseline_run(chk, s, bname, baseline))
    return tuple(out)


def _rules_run(chk: Any, s: Any, k: Any, method: str) -> Any:
    """A step / initial scenario with the rules' controller ``k`` in the servo loop (module docstring)."""
    from ..pipeline import servo_sim as SS
    from ..pipeline.scenarios import ScenarioRun, _metrics
    from ..simulate import simulate_loop

    plant = chk.plant
    sc, n, loop, dist = _inputs(chk, s)
    obs, ctl, st = SS.sim_controller(k)  # its observer form, blocks and notches
    r = simulate_loop((plant.A, plant.B[:, 0], plant.C[0]), ctl, observer=obs, n_steps=n, ts=plant.ts,
                      structure=dataclasses.replace(st, kind="error", **loop), disturbances=dist, method=method,
                      tpi=plant.tpi)
    return ScenarioRun(sc, r, _metrics(r, sc, plant), plant.position_scale, plant.unit)


def rules_scenarios(chk: Any, key: str, names: list[str], *, out: Any, design: Any, say: Callable[[str], None],
                    method: str = "kernel") -> tuple[float, Any, list, tuple, str]:
    """``dvsc simulate`` of a file with ``[rules]``: its scenarios with THE rules DVSC (module docstring).

    Parameters
    ----------
    chk : CheckResult
    key : str
        The file's cache key.
    names : list of str
    out, design : path or None
        Where the controller may be stored (:func:`dvsc.project.rules_cache.obtain`).
    say : callable
    method : {"kernel", "reference"}

    Returns
    -------
    (rho, G, runs, servo_runs, design_source)
        ``runs``: the DVSC's step / initial scenarios (:class:`dvsc.pipeline.ScenarioRun`); ``servo_runs``:
        track following of every controller and the baseline's steps; ``G``: the law's hyperplane row.
    """
    from .rules_cache import obtain

    rc = obtain(chk, key, out=out, design=design, say=say)
    k = rc.controller
    seek = [nm for nm in names if chk.spec.scenario(nm).kind == "seek"]
    runs = []
    for nm in names:
        s = chk.spec.scenario(nm)
        if s.kind in ("step", "initial"):
            say(f"simulating {nm}")
            runs.append(_rules_run(chk, s, k, method))
    servo = servo_scenarios(chk, None, None, [nm for nm in names if nm not in seek], say, dvsc=k)
    source = f"{rc.source}; DVSC: the {rc.design} controller that dvsc design scores and dvsc export writes"
    if seek:
        source += (f"; not simulated: {', '.join(seek)} (seek: the [rules] DVSC sees y - r with x_d = 0 and has no "
                   "reference model for the trajectory)")
    source += "".join(f"; note: {x}" for x in rc.notes)
    return rc.rho, k.law.G, runs, servo, source


def metric_text(m: dict, key: str, fmt: Callable) -> str:
    """``fmt(m[key])`` or ``-``."""
    v = m.get(key)
    return "-" if v is None or (isinstance(v, float) and math.isnan(v)) else fmt(v)
