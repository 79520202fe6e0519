"""The servo loop simulated under the drive's disturbances: the cross-check of the analytic PES (issue 10.3).

One realization of every disturbance of a :class:`~dvsc.pipeline.servo_parts.ServoSetup`
(:func:`realize`) drives every member plant (common random numbers: the
members differ only by their plant), with the controller as it runs
(:func:`dvsc.simulate.simulate_batch`):

* DVSC: the full nonlinear law (eq. 2.33) with its observer, augmentation,
  feedforward and fixed blocks (actuator / sensor blocks of the simulator);
* baseline: its discrete state space from ``e = r - y_m`` to ``u``.

Realizations, at the controller rate ``ts`` (``n`` steps, the first
``transient_steps`` not scored):

* RRO: the harmonics at the sample instants (:meth:`~dvsc.models.disturbances.Harmonics.sample`);
* noise through a shaping filter (and white sensor / force noise): its
  discrete model driven by unit white noise (``scipy.signal.lfilter`` per
  noise input), started well before the run so it is stationary;
* a PSD table: a Gaussian sequence with that one-sided PSD by spectral
  synthesis (``|X_k|^2`` with mean ``S(f_k) M / (2 ts)``, random phase, on
  a grid of ``M >= n`` points: the variance is ``int S df`` on the grid);
* sample files: their values (output: at the controller instants; input:
  each held over ``ts / rate`` through :mod:`dvsc.pipeline.servo_subsample`).

:func:`samples_variances` scores each sample file alone through the loop
as it is inside the boundary layer (linear: the controller's state space
from ``y`` to ``u``), which is its exact contribution to the analytic PES.
"""

from __future__ import annotations

import math
from typing import Any, Sequence

import numpy as np

from ..design.implemented import ImplementedController
from ..errors import InputError
from ..simulate import (
    Disturbances,
    DvscController,
    LinearController,
    LoopStructure,
    LtiBlock,
    Observer,
    Plant,
    Recording,
    simulate_batch,
)
from .plant import SampledPlant
from .servo_parts import JOINT, ServoSetup
from .servo_subsample import subsample_plant

__all__ = ["realize", "simulate_three_sigma", "samples_variances", "JOINT", "input_rate", "sim_controller", "sim_plants",
           "BURN_IN_TIME_CONSTANTS", "BURN_IN_MAX", "PERIODIC_STEPS"]

#: A shaping filter is run this many of its slowest time constants (1 / (1 - |z|max) samples) before the
#: scored run starts, so its output is stationary (its transient is ~e^-30 of the variance).
BURN_IN_TIME_CONSTANTS = 30
#: ... but never more than this many samples (a filter that slow is rejected by the PES as not stationary).
BURN_IN_MAX = 2_000_000
#: Scored steps of the linear response to periodic sample files (and the RRO): 2^14 steps are many periods of
#: any record a drive repeats per revolution (51 revolutions of 320 samples); the variance over whole and
#: partial periods then differs by < 1e-3 relative.
PERIODIC_STEPS = 1 << 14


def input_rate(setup: ServoSetup) -> int:
    """Samples per controller period of the input-side sample files (1 without any).

    Raises :class:`InputError` when two input files have different rates.
    """
    rates = {s.rate for s in setup.samples if s.where == "input"}
    if len(rates) > 1:
        raise InputError(f"input sample files have different rates {sorted(rates)}; give them at one rate")
    return rates.pop() if rates else 1


def _filtered(m: Any, n: int, rng: np.random.Generator) -> np.ndarray:
    """``n`` stationary samples of a :class:`~dvsc.models.disturbances.NoiseModel` (unit white input)."""
    import scipy.signal  # ~0.2 s to import; only a simulation needs it

    A, B, C, D = m.A, m.B, m.C, m.D
    r = B.shape[1] if A.size else D.shape[1]
    if A.shape[0] == 0:
        return rng.standard_normal((n, r)) @ D[0]
    rho = float(np.max(np.abs(np.linalg.eigvals(A))))
    burn = int(min(BURN_IN_MAX, math.ceil(BURN_IN_TIME_CONSTANTS / max(1.0 - rho, 1e-12))))
    w = rng.standard_normal((n + burn, r))
    out = np.zeros(n + burn)
    for j in range(r):
        num, den = scipy.signal.ss2tf(A, B[:, [j]], C, D[:, [j]])
        out += scipy.signal.lfilter(np.ravel(num), np.ravel(den), w[:, j])
    return out[burn:]


def _psd_sequence(d: Any, n: int, ts: float, rng: np.random.Generator) -> np.ndarray:
    """A Gaussian sequence of ``n`` samples with the one-sided PSD table ``d`` (module docstring)."""
    M = 1 << max(1, math.ceil(math.log2(max(n, 2))))
    f = np.fft.rfftfreq(M, ts)
    S = d.psd_at(f)
    S[0] = 0.0  # no mean
    if M % 2 == 0:
        S[-1] = 0.0  # the Nyquist bin is real; leave it out (its weight is 1/M of the band)
    amp = np.sqrt(S * M / (2.0 * ts))
    X = amp * (rng.standard_normal(f.size) + 1j * rng.standard_normal(f.size)) / math.sqrt(2.0)
    return np.fft.irfft(X, M)[:n]


def realize(setup: ServoSetup, n: int, ts: float, *, models: bool = True, samples: bool | str = True
            ) -> dict[str, np.ndarray]:
    """One realization of the setup's disturbances over ``n`` controller steps (module docstring).

    Parameters
    ----------
    setup : ServoSetup
    n : int
        Controller steps.
    ts : float
    models : bool
        Include the disturbance models.
    samples : bool or str
        Include the sample files (a name: only that one).

    Returns
    -------
    dict
        ``input`` ((n,) or (n, rate) with sub-sampled input files), ``output`` and ``sensor`` ((n,)).

    Raises
    ------
    InputError
        Input files at different rates; a file too short for ``n``.

    Examples
    --------
    >>> from dvsc.models.disturbances import rro, sensor_noise
    >>> r = realize(ServoSetup(disturbances=(rro(100.0, [1.0]), sensor_noise(0.1))), 4, 1e-3)
    >>> r["output"].round(6).tolist(), r["input"].shape
    ([0.0, 0.587785, 0.951057, 0.951057], (4,))
    """
    rate = input_rate(setup)
    out = {"input": np.zeros(n), "output": np.zeros(n), "sensor": np.zeros(n)}
    seeds = np.random.SeedSequence(setup.seed).spawn(len(setup.disturbances))
    if models:
        for d, sq in zip(setup.disturbances, seeds):
            rng = np.random.default_rng(sq)
            key = {"input": "input", "output": "output", "sensor": "sensor"}[d.where]
            if d.kind == "harmonic":
                out[key] = out[key] + d.sample(n, ts)
            elif d.kind == "psd":
                out[key] = out[key] + _psd_sequence(d, n, ts, rng)
            else:
                out[key] = out[key] + _filtered(d.discrete(ts), n, rng)
    if rate > 1:
        out["input"] = np.repeat(out["input"][:, None], rate, axis=1)
    for s in setup.samples:
        if samples is False or (isinstance(samples, str) and s.name != samples):
            continue
        if s.where == "output":
            out["output"] = out["output"] + s.at_instants(n)
        elif rate > 1:
            out["input"] = out["input"] + s.per_period(n)
        else:
            out["input"] = out["input"] + s.at_instants(n)
    return out


def sim_plants(plants: Sequence[SampledPlant], rate: int) -> list[Plant]:
    """The simulator's plants: the design models, or their sub-sampled models (:func:`subsample_plant`).

    Parameters
    ----------
    plants : sequence of SampledPlant
    rate : int
        Input-disturbance samples per controller period.

    Returns
    -------
    list of dvsc.simulate.Plant
    """
    out = []
    for p in plants:
        if rate == 1:
            out.append(Plant(p.A, p.B[:, 0], p.C[0], dt=p.ts))
        else:
            s = subsample_plant(p, rate)  # x(k+1) = A x + B u + sum_j B_sub[j] d_j (exact, delay included)
            out.append(Plant(s.A, s.B[:, 0], s.C[0], B_sub=s.B_sub, dt=p.ts))
    return out


def _chain(blocks: tuple, ts: float) -> LtiBlock | None:
    if not blocks:
        return None
    from ..design.blocks import series_matrices

    A, B, C, D = series_matrices(*((b.A, b.B, b.C, b.D) for b in blocks))
    return LtiBlock(A if A.size else None, B, C, D, dt=ts) if A.size else LtiBlock(None, D=D, dt=ts)


def sim_controller(controller: Any, *, linear: bool = False) -> tuple[Any, Any, LoopStructure]:
    """``(observer or None, controller, structure)`` of the simulator for a servo controller.

    Parameters
    ----------
    controller : ImplementedController or BaselineController
    linear : bool
        For a DVSC controller: its linear part inside the boundary layer (a
        :class:`~dvsc.simulate.LinearController` from ``y``, blocks included)
        instead of the full law.

    Returns
    -------
    tuple

    The observer runs in its own form: prediction (eq. 2.28) or current estimator (eqs. 3.22-3.23, gain
    ``observer.M``).
    """
    if isinstance(controller, ImplementedController):
        k = controller
        if linear:
            A, B, C, D = k.y_to_u
            return None, LinearController(A, -B, C, -D, dt=k.ts, name=k.name), LoopStructure()
        o, law = k.observer, k.law
        obs = Observer(o.A, o.B[:, 0], o.C[0], o.H, o.n_x, o.d_row, o.augmentation, o.form,
                       None if o.form == "prediction" else o.M)
        ctl = DvscController(law.A, law.B[:, 0], law.G, law.K, law.phi, law.switching)
        st = LoopStructure(feedforward=k.feedforward, actuator_block=_chain(k.input_blocks, k.ts),
                           sensor_block=_chain(k.output_blocks, k.ts),
                           observer_input="applied" if k.observer_input == "plant" else "law")
        return obs, ctl, st
    c = controller
    return None, LinearController(c.A, c.B, c.C, c.D, dt=c.ts, name=c.name), LoopStructure()


def _run(plants: Sequence[SampledPlant], controller: Any, setup: ServoSetup, dist: dict, *, linear: bool,
         n: int) -> list[dict]:
    rate = input_rate(setup)
    ts = plants[0].ts
    obs, ctl, st = sim_controller(controller, linear=linear)
    inp = dist["input"]
    D = Disturbances(input=np.ravel(inp) if rate > 1 else inp, output=dist["output"], sensor=dist["sensor"],
                     input_rate=rate)
    k0 = setup.transient_steps
    off = setup.output == "off_track"
    rec = Recording(series=("pes_true",) if off else (), metric_start=k0 * ts)
    b = simulate_batch(sim_plants(plants, rate), obs, ctl, n_steps=n, ts=ts, structure=st, disturbances=D,
                       recording=rec)
    if off:
        e = np.asarray(b.pes_true)[:, k0:]
        three = 3.0 * np.std(e, axis=1)
    else:
        three = b.summary["three_sigma_pes"]
    frac = b.summary["fraction_outside"] if obs is not None else [None] * len(plants)
    return [{"three_sigma": float(t), "fraction_outside": None if f is None else float(f)} for t, f in zip(three, frac)]


def simulate_three_sigma(plants: Sequence[SampledPlant], controller: Any, setup: ServoSetup) -> list[dict]:
    """Simulated 3-sigma of the scored output of ``controller`` around each plant (module docstring).

    Parameters
    ----------
    plants : sequence of SampledPlant
        Equal size (members of one family).
    controller : ImplementedController or BaselineController
    setup : ServoSetup
        ``transient_steps + simulate_steps`` steps are run, the last ``simulate_steps`` scored.

    Returns
    -------
    list of dict
        Per plant: ``three_sigma`` (output units) and ``fraction_outside`` (DVSC: share of steps with
        ``|S| > phi``; None for a linear controller).

    Raises
    ------
    SimulationError
        A loop diverged (an unstable member).
    """
    n = setup.transient_steps + setup.simulate_steps
    dist = realize(setup, n, plants[0].ts)
    return _run(plants, controller, setup, dist, linear=False, n=n)


def samples_variances(plants: Sequence[SampledPlant], controller: Any, setup: ServoSetup) -> list[dict]:
    """Variance of the scored output due to each sample file, and to all of them with the RRO harmonics.

    Through the loop inside the boundary layer (linear: the controller's state space from ``y``), over
    :data:`PERIODIC_STEPS` scored steps when every file is periodic (the response is then periodic), else
    over the simulation's ``simulate_steps``.
    A periodic record and the RRO are both repeatable: where they share harmonics of the spindle
    they add coherently, so the deterministic part's variance is not the sum of its parts. The key
    ``"__joint__"`` holds the variance of every file and every harmonic model together (what the
    total uses); the file names hold each file alone (its share).

    Parameters
    ----------
    plants : sequence of SampledPlant
    controller : ImplementedController or BaselineController
    setup : ServoSetup

    Returns
    -------
    list of dict
        Per plant: sample-file name (and ``"__joint__"``) -> variance (output units squared) over the
        scored steps; ``inf`` for a plant whose loop diverges.
    """
    from dataclasses import replace

    from ..errors import SimulationError

    periodic = all(s.periodic for s in setup.samples)
    n = setup.transient_steps + (PERIODIC_STEPS if periodic else max(setup.simulate_steps, PERIODIC_STEPS))
    ts = plants[0].ts
    out: list[dict] = [{} for _ in plants]
    runs = [(s.name, realize(setup, n, ts, models=False, samples=s.name)) for s in setup.samples]
    harmonic = replace(setup, disturbances=tuple(d for d in setup.disturbances if d.kind == "harmonic"))
    runs.append((JOINT, realize(harmonic, n, ts, models=True, samples=True)))
    for key, dist in runs:
        try:
            res = _run(plants, controller, setup, dist, linear=True, n=n)
            for o, r in zip(out, res):
                o[key] = (r["three_sigma"] / 3.0) ** 2
        except SimulationError:
            for o in out:
                o[key] = math.inf
    return out
