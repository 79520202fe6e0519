"""What one campaign run simulates: the scenario's loop inputs, its disturbances, the fixed blocks.

Scenario kinds, as ``dvsc simulate`` runs them (:func:`dvsc.pipeline.run_scenario`):

* ``step``: the set point jumps to ``amplitude`` in the output-error loop
  (Figures 5.5-5.6: the observer sees ``y - r``);
* ``seek``: ``x_d`` from the shaped reference model of listings A.1/C.2;
* ``initial``: regulation from ``initial_state`` or from the equilibrium with
  ``initial_output`` (per member: each member has its own equilibrium);
* ``track-following``: regulation (``r = 0``) under the file's
  ``[[disturbances]]`` (drive disturbances). RRO harmonics, white noise,
  continuous shaping filters and sample files at the controller rate are
  signals the kernel draws itself from the run's counter-based stream
  (:func:`drive_disturbances`: no noise array). A file with a PSD table, a
  discrete shaping filter or input samples at a faster rate is *realized*
  instead, per run, exactly as ``dvsc design`` realizes its simulated PES
  (:func:`dvsc.pipeline.servo_sim.realize`, seeded from the run's seed;
  :func:`realized_lanes`): one array of ``steps`` values per entry point and
  run, in the worker.

The disturbances of ``[[scenarios.disturbances]]`` and ``sensor_noise`` are
the scenario's own. In a campaign every random signal draws from the run's
seed (:func:`run_seed`), not from the ``seed`` written beside the signal.
The fixed blocks of ``[[blocks]]`` are part of the controller: every run has
them (the chain of the blocks at the controller output and at its
measurement, :func:`fixed_blocks`).
"""

from __future__ import annotations

import hashlib
import math
from dataclasses import dataclass
from typing import Any

import numpy as np

from ..errors import InputError
from ..simulate import Disturbances, LtiBlock, Samples, ShapedNoise, Sinusoids, WhiteNoise

__all__ = ["RunScenario", "run_scenarios", "drive_disturbances", "fixed_blocks", "run_seed", "stream_id",
           "SETTLING_KINDS", "needs_realize", "realized_lanes"]

#: Scenario kinds with a set-point change or an initial error, for which a settling time is defined.
SETTLING_KINDS = ("step", "seek", "initial")


@dataclass(frozen=True)
class RunScenario:
    """One scenario as every run of it is simulated (module docstring).

    Parameters
    ----------
    name, kind : str
    n_steps : int
    setpoint : float
        ``r`` in plant output units.
    loop : {"tracking", "error"}
    reference : ReferenceModel or None
    x0 : ndarray or None
        ``(n,)`` shared or ``(members, n)`` per member.
    disturbances : Disturbances
        The signals, without a seed (each run passes its own).
    settle_tolerance : float
    stream : int
        The scenario's stream number in the run seeds (:func:`stream_id`).
    realize : ServoSetup or None
        Drive disturbances realized per run (:func:`realized_lanes`) instead of ``disturbances``.
    input_rate : int
        Input samples per controller period of the realized disturbances.

    Examples
    --------
    >>> RunScenario("s", "step", 10, 1.0, "error", None, None, Disturbances(), 0.02, stream_id("s")).settles
    True
    """

    name: str
    kind: str
    n_steps: int
    setpoint: float
    loop: str
    reference: Any
    x0: Any
    disturbances: Any
    settle_tolerance: float
    stream: int
    realize: Any = None
    input_rate: int = 1

    @property
    def settles(self) -> bool:
        """Whether a settling time is defined (a set-point change or an initial condition)."""
        return self.kind in SETTLING_KINDS


def stream_id(name: str) -> int:
    """A scenario's stream number: the first 4 bytes of the SHA-256 of its name (stable across runs and machines).

    Parameters
    ----------
    name : str

    Returns
    -------
    int

    Examples
    --------
    >>> stream_id("unit step") == stream_id("unit step"), stream_id("a") != stream_id("b")
    (True, True)
    """
    return int.from_bytes(hashlib.sha256(name.encode("utf-8")).digest()[:4], "little")


def run_seed(base: int, seed: int, stream: int) -> np.random.SeedSequence:
    """The seed of every run at coordinates ``seed`` and scenario ``stream``: ``SeedSequence(base, (seed, stream))``.

    It does not depend on the member or the design point (common random numbers:
    every design sees the same realization of a seed), on the chunking, on the
    worker or on the order of completion.

    Parameters
    ----------
    base : int
        ``campaign.seed``.
    seed : int
        The run's coordinate on the ``seed`` axis.
    stream : int
        :func:`stream_id` of the scenario.

    Returns
    -------
    numpy.random.SeedSequence

    Examples
    --------
    >>> run_seed(0, 3, 7).spawn_key
    (3, 7)
    """
    return np.random.SeedSequence(int(base), spawn_key=(int(seed), int(stream)))


def _signal(model: Any, ts: float) -> Any:
    """A drive disturbance model (:mod:`dvsc.models.disturbances`) as a :mod:`dvsc.simulate` signal."""
    kind = getattr(model, "kind", None)
    if kind == "harmonic":
        model.check_rate(ts)
        return Sinusoids(tuple(model.amplitudes), tuple(model.frequencies_hz), tuple(np.deg2rad(model.phases_deg)))
    if kind == "white":
        return WhiteNoise(math.sqrt(model.discrete(ts).variance()))
    if kind == "filtered" and model.dt is None:
        return ShapedNoise((model.A, model.B, model.C, np.zeros((1, 1))), rms=model.rms, intensity=model.intensity,
                           method=model.method)
    what = "a PSD table" if kind == "psd" else "a discrete shaping filter"
    raise InputError(f"disturbance {getattr(model, 'name', '?')!r} is {what}: campaigns simulate RRO harmonics, "
                     "white noise and continuous shaping filters (give the filter as a continuous model)")


def drive_disturbances(setup: Any, ts: float, n_steps: int) -> Disturbances:
    """The file's ``[[disturbances]]`` as the signals of a track-following run (sums per entry point).

    Parameters
    ----------
    setup : ServoSetup or None
        :attr:`dvsc.campaign.load.CampaignInput.servo`.
    ts : float
    n_steps : int
        Steps of the run (sample files are cut or repeated to it).

    Returns
    -------
    Disturbances

    Raises
    ------
    InputError
        A disturbance a campaign cannot simulate (a PSD table, a discrete shaping
        filter, a sample file at a faster input rate).

    Examples
    --------
    >>> drive_disturbances(None, 1e-3, 10).input is None
    True
    """
    parts: dict[str, Any] = {"input": None, "output": None, "sensor": None}

    def add(where: str, sig: Any) -> None:
        parts[where] = sig if parts[where] is None else parts[where] + sig

    if setup is None:
        return Disturbances()
    for m in setup.disturbances:
        add(m.where, _signal(m, ts))
    for s in setup.samples:
        if s.where == "input" and s.rate != 1:
            raise InputError(f"sample file {s.name!r} is at {s.rate} samples per controller period at the plant input: "
                             "campaigns inject input sequences at the controller rate only")
        add(s.where, Samples(s.at_instants(n_steps) if s.where == "output" else s.stream(n_steps)))
    return Disturbances(**parts)


def fixed_blocks(setup: Any, ts: float) -> tuple[Any, Any]:
    """``(actuator_block, sensor_block)``: the chained ``[[blocks]]`` at the controller output and measurement.

    Parameters
    ----------
    setup : ServoSetup or None
    ts : float

    Returns
    -------
    (LtiBlock or None, LtiBlock or None)

    Examples
    --------
    >>> fixed_blocks(None, 1e-3)
    (None, None)
    """
    if setup is None:
        return None, None
    from ..design.blocks import chain  # python-control, only for files with blocks

    out = []
    for blocks, name in ((setup.input_blocks, "actuator blocks"), (setup.output_blocks, "sensor blocks")):
        out.append(LtiBlock(chain(blocks, ts), dt=ts, name=name) if blocks else None)
    return out[0], out[1]


def needs_realize(setup: Any) -> bool:
    """Whether the drive disturbances need the per-run realization (module docstring).

    Parameters
    ----------
    setup : ServoSetup or None

    Returns
    -------
    bool

    Raises
    ------
    AttributeError
        ``setup`` is not a ServoSetup.

    Examples
    --------
    >>> needs_realize(None)
    False
    """
    if setup is None:
        return False
    bad = [m for m in setup.disturbances if getattr(m, "kind", None) == "psd"
           or (getattr(m, "kind", None) == "filtered" and getattr(m, "dt", None) is not None)]
    return bool(bad) or any(s.where == "input" and s.rate != 1 for s in setup.samples)


def realized_lanes(setup: Any, seeds: list, n: int, ts: float) -> dict[str, np.ndarray | None]:
    """Per run, a realization of the drive disturbances (:func:`dvsc.pipeline.servo_sim.realize`).

    Run ``i`` is realized with ``setup.seed`` = the first 63 bits of ``seeds[i]``'s state.

    Parameters
    ----------
    setup : ServoSetup
    seeds : list of numpy.random.SeedSequence
        One per run (:func:`run_seed`).
    n : int
        Steps.
    ts : float

    Returns
    -------
    dict
        ``input`` ``(runs, n * rate)``, ``output`` and ``sensor`` ``(runs, n)``; None where every value is 0.

    Raises
    ------
    InputError
        What :func:`~dvsc.pipeline.servo_sim.realize` refuses.

    Examples
    --------
    >>> from dvsc.models.disturbances import sensor_noise
    >>> from dvsc.pipeline.servo_parts import ServoSetup
    >>> r = realized_lanes(ServoSetup(disturbances=(sensor_noise(0.1),)), [run_seed(0, s, 1) for s in (0, 1)], 5, 1e-3)
    >>> r["sensor"].shape, r["input"], bool(r["sensor"][0, 0] != r["sensor"][1, 0])
    ((2, 5), None, True)
    """
    import dataclasses

    from ..pipeline.servo_sim import realize  # scipy.signal: only for files that need it

    rows: dict[str, list] = {"input": [], "output": [], "sensor": []}
    for sq in seeds:
        seed = int(sq.generate_state(1, np.uint64)[0] >> np.uint64(1))
        got = realize(dataclasses.replace(setup, seed=seed), n, ts)
        for k in rows:
            rows[k].append(np.ravel(got[k]))
    out: dict[str, np.ndarray | None] = {}
    for k, v in rows.items():
        a = np.array(v)
        out[k] = a if np.any(a) else None
    return out


def _steps(duration: float, horizon: float | None, ts: float) -> int:
    return max(2, int(round((horizon if horizon is not None else duration) / ts)))


def run_scenarios(spec: Any, names: tuple, plant: Any, servo: Any, members: list, horizon: float | None
                  ) -> tuple[RunScenario, ...]:
    """The campaign's scenarios, prepared (module docstring).

    Parameters
    ----------
    spec : DesignSpec
    names : tuple of str
        ``campaign.scenarios``.
    plant : SampledPlant
        The design model (units, reference model).
    servo : ServoSetup or None
    members : list of SampledPlant
        The simulated plants (equilibria of ``initial_output``).
    horizon : float or None
        ``campaign.horizon`` (s).

    Returns
    -------
    tuple of RunScenario

    Raises
    ------
    InputError
        A disturbance a campaign cannot simulate.
    """
    from ..pipeline.scenarios import equilibrium_state, seek_polynomial
    from ..project.build import scenario_of
    from ..simulate import reference_model

    ts, scale = plant.ts, plant.position_scale
    out = []
    for nm in names:
        s = spec.scenario(nm)
        n = _steps(s.duration, horizon, ts)
        ref, x0, r, loop = None, None, 0.0, "tracking"
        realize, rate = None, 1
        if s.kind == "track-following" and needs_realize(servo):
            from ..pipeline.servo_sim import input_rate  # design-time only

            dist, realize, rate = Disturbances(), servo, input_rate(servo)
        elif s.kind == "track-following":
            dist = drive_disturbances(servo, ts, n)
        else:
            sc = scenario_of(s)
            dist = Disturbances(input=sc.disturbance, sensor=sc.sensor_noise)
            if s.kind == "step":
                r, loop = sc.amplitude / scale, "error"
            elif s.kind == "seek":
                ref = reference_model(plant.A, plant.B, plant.C, seek_polynomial(plant.n, sc.trajectory), ts)
                r = sc.amplitude / scale
            elif sc.initial_state is not None:
                x0 = np.array(sc.initial_state, float)
            else:
                x0 = np.array([equilibrium_state(m.A, m.B, m.C, sc.initial_output / scale) for m in members])
        out.append(RunScenario(nm, s.kind, n, float(r), loop, ref, x0, dist, float(s.settle_tolerance), stream_id(nm),
                               realize, rate))
    return tuple(out)
