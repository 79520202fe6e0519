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
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Any, Callable

import numpy as np

from .._result import Result

__all__ = ["ServoScenarioRun", "servo_scenarios"]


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


def _baseline_run(chk: Any, s: Any, name: str, k: Any) -> ServoScenarioRun:
    from ..pipeline import servo_sim as SS
    from ..pipeline.scenarios import equilibrium_state
    from ..simulate import LoopStructure, Recording, simulate_loop

    plant = chk.plant
    ts, scale = plant.ts, plant.position_scale
    n = max(2, int(round(s.duration / ts)))
    _, ctl, _ = SS.sim_controller(k)
    if s.kind == "step":
        st = LoopStructure(setpoint=s.amplitude / scale)
    else:
        x0 = (np.array(s.initial_state, float) if s.initial_state is not None
              else equilibrium_state(plant.A, plant.B, plant.C, s.initial_output / scale))
        st = LoopStructure(x0=x0)
    r = simulate_loop((plant.A, plant.B[:, 0], plant.C[0]), ctl, n_steps=n, ts=ts, structure=st,
                      recording=Recording(series=("y", "u")))
    try:
        settle = r.settling_time(s.settle_tolerance)
    except Exception:  # noqa: BLE001 - a run without a set-point change has no settling time
        settle = None
    err = r.error
    m = {"settling_time": settle, "peak_error": float(np.max(np.abs(err)) * scale),
         "final_error": float(abs(err[-1]) * scale), "peak_u": float(np.max(np.abs(r.u))),
         "rms_u": float(np.sqrt(np.mean(r.u ** 2))), "horizon": float(s.duration)}
    return ServoScenarioRun(s.name, s.kind, name, m, plant.unit, r)


def servo_scenarios(chk: Any, G: Any, observer: Any, names: list[str], say: Callable[[str], None]
                    ) -> tuple[ServoScenarioRun, ...]:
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


def metric_text(m: dict, key: str, fmt: Callable) -> str:
    """``fmt(m[key])`` or ``-``."""
    v = m.get(key)
    return "-" if v is None or (isinstance(v, float) and math.isnan(v)) else fmt(v)
