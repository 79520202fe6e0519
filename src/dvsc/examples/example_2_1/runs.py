"""Example 2.1, simulations of Section 2.5.3 (Figures 2.11-2.14).

Disturbances (Table 2.2) and the amplitudes the thesis leaves unstated:

* bias ``+0.04 V`` from ``t = 0`` (Table 2.2);
* vibration at 120 and 240 Hz: Table 2.2 says "10 g" without a conversion to
  volts at the plant input; 1 V accelerates the head by 4.43e7 tracks/s^2
  (6.6 g), so 10 g would be 1.5 V per harmonic and over 100 % off-track. We
  use **0.02 V per harmonic** (half the bias), phase 0;
* model-based: white noise through the *actual* windage model (Table 2.1),
  held over each sample (the Simulink random block of Figure 2.9), scaled to
  **RMS 0.04 V** (the thesis gives no intensity), started stationary.

Feedforward cases: ``"none"`` uses the bias-estimator observer with the
feedforward switch of Figure 2.8 off; ``"bias"`` and ``"disturbance_state"``
apply ``u = u_c - d_hat``. Off-track = ``100 max |y|`` (y in tracks, % of a
track width), over the whole run and over ``[settle, end)``. Figure 2.14's
``Error_1 = d - d_hat(bias)``, ``Error_2 = d - d_hat(disturbance state)`` for
the combined disturbance, feedforward on, RMS over ``[settle, end)``.

With listing A.1's unit-norm ``G`` (entries 5e-13 ... 1) and ``phi = 0.1``,
``|S_hat|`` stays below 1e-15: the loop never leaves the boundary layer and
the DVSC law acts as the linear ``u = -F x_hat`` (eq. 4.2).
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any, Literal

import numpy as np

from ..._result import Result
from ..._validate import as_positive, as_scalar
from ...errors import InputError
from ...models import WindageParameters, windage_model
from ...simulate import Bias, DvscController, Observer, ShapedNoise, Sinusoids, simulate_obdvsc
from .design import Example21Design, design_example_2_1

__all__ = ["ScenarioRun", "Example21Result", "run_example_2_1", "FEEDFORWARD", "SCENARIOS"]

#: Feedforward cases, in report order.
FEEDFORWARD = ("none", "bias", "disturbance_state")
#: Disturbance scenarios (``combined`` has only the two observers, for Figure 2.14).
SCENARIOS = ("bias_vibration", "model_based", "combined")
#: Vibration frequencies (Hz) of Table 2.2.
VIBRATION_HZ = (120.0, 240.0)


@dataclass(frozen=True, repr=False)
class ScenarioRun(Result):
    """One simulated case: a disturbance scenario with one feedforward choice.

    Parameters
    ----------
    scenario, feedforward
        Which case.
    off_track_percent, off_track_percent_steady
        ``100 max |y|`` over the whole run and over ``[settle, end)``.
    rms_tracks_steady
        RMS of y over ``[settle, end)``.
    t, y, d, d_hat, u, s_hat
        The series (s, tracks, V, V, V, -).
    fraction_outside
        Share of samples with ``|S_hat| > phi``.

    Examples
    --------
    >>> r = run_example_2_1(duration=0.002, settle=0.001)
    >>> r.runs[("model_based", "bias")].feedforward
    'bias'
    """

    scenario: str
    feedforward: Literal["none", "bias", "disturbance_state"]
    off_track_percent: float
    off_track_percent_steady: float
    rms_tracks_steady: float
    t: np.ndarray = field(metadata={"json": False})
    y: np.ndarray = field(metadata={"json": False})
    d: np.ndarray = field(metadata={"json": False})
    d_hat: np.ndarray = field(metadata={"json": False})
    u: np.ndarray = field(metadata={"json": False})
    s_hat: np.ndarray = field(metadata={"json": False})
    fraction_outside: float = 0.0


@dataclass(frozen=True, repr=False)
class Example21Result(Result):
    """Design and simulations of Example 2.1 (Section 2.5.3, Figures 2.10-2.14).

    Parameters
    ----------
    design
        :class:`~dvsc.examples.example_2_1.design.Example21Design`.
    runs
        ``{(scenario, feedforward): ScenarioRun}``.
    error_t, error_1, error_2
        Figure 2.14's estimate errors (combined disturbance).
    error_1_rms, error_2_rms, error_ratio
        Their RMS over ``[settle, end)`` and ``error_2_rms / error_1_rms``.
    settings
        Amplitudes, seed, window, engine.

    Examples
    --------
    >>> r = run_example_2_1(duration=0.002, settle=0.001)
    >>> sorted(r.off_track)
    ['bias_vibration', 'combined', 'model_based']
    """

    design: Example21Design
    runs: dict = field(metadata={"json": False})
    error_t: np.ndarray = field(metadata={"json": False})
    error_1: np.ndarray = field(metadata={"json": False})
    error_2: np.ndarray = field(metadata={"json": False})
    error_1_rms: float = 0.0
    error_2_rms: float = 0.0
    error_ratio: float = 0.0
    settings: dict = field(default_factory=dict)

    def _table(self, attr: str) -> dict:
        out: dict = {}
        for (sc, ff), r in self.runs.items():
            out.setdefault(sc, {})[ff] = getattr(r, attr)
        return out

    @property
    def off_track(self) -> dict:
        """``{scenario: {feedforward: off-track %}}`` over the whole run."""
        return self._table("off_track_percent")

    @property
    def off_track_steady(self) -> dict:
        """``{scenario: {feedforward: off-track %}}`` over ``[settle, end)``."""
        return self._table("off_track_percent_steady")


def run_example_2_1(
    *,
    seed: int = 2000,
    duration: float = 0.01,
    settle: float = 0.002,
    bias: float = 0.04,
    vibration_amplitude: float = 0.02,
    windage_rms: float = 0.04,
    method: Literal["reference", "kernel"] = "reference",
    design: Example21Design | None = None,
) -> Example21Result:
    """Run the Section 2.5.3 simulations of Example 2.1.

    Parameters
    ----------
    seed
        Seed of the model-based (random) disturbance; the same realisation is
        used for every feedforward case. Runs are bit-for-bit repeatable.
    duration
        Simulated time (s; listing A.1 ``tstop = 0.01``).
    settle
        Start of the "steady" window (s).
    bias
        Input bias (V; Table 2.2).
    vibration_amplitude
        Volts per harmonic at 120 and 240 Hz (our choice, see the module notes).
    windage_rms
        RMS of the model-based disturbance (V; our choice).
    method
        Engine of :func:`dvsc.simulate.simulate_obdvsc` (``"reference"``, the
        numpy loop, has no JIT start-up; these runs are a few hundred steps).
    design
        A design from :func:`~dvsc.examples.example_2_1.design.design_example_2_1`
        (computed when None).

    Returns
    -------
    Example21Result

    Raises
    ------
    InputError
        For a bad argument.

    Examples
    --------
    >>> r = run_example_2_1(duration=0.002, settle=0.001)
    >>> r.settings["n_steps"], bool(r.error_ratio > 0)
    (50, True)
    """
    duration = as_positive(duration, "duration")
    settle = as_scalar(settle, "settle")
    if not 0 <= settle < duration:
        raise InputError(f"settle must be in [0, duration) = [0, {duration}); got {settle}")
    bias = as_scalar(bias, "bias")
    vib = as_scalar(vibration_amplitude, "vibration_amplitude")
    if vib < 0:
        raise InputError(f"vibration_amplitude must be >= 0; got {vib}")
    wrms = as_positive(windage_rms, "windage_rms")
    if isinstance(seed, bool) or not isinstance(seed, (int, np.integer)):
        raise InputError(f"seed must be an int; got {seed!r}")
    if method not in ("reference", "kernel"):
        raise InputError(f"method must be 'reference' or 'kernel'; got {method!r}")
    d = design_example_2_1() if design is None else design
    if not isinstance(d, Example21Design):
        raise InputError(f"design must be an Example21Design; got {type(d).__name__}")
    ts = d.ts
    n = int(round(duration / ts))
    if n < 2:
        raise InputError(f"duration {duration} s is shorter than two samples of {ts} s")

    ctrl = DvscController(d.A, d.B[:, 0], d.G, d.K, d.phi, "sat")
    obs_bias = Observer.bias(d.A, d.B, d.C, d.bias_observer.H)
    obs_dist = Observer.disturbance_state(d.A, d.B, d.C, d.windage_observer["A"], d.windage_observer["C"],
                                          d.disturbance_observer.H)
    plant = (d.A, d.B[:, 0], d.C[0])
    wa = WindageParameters(**d.windage_actual["parameters"])
    vibration = Sinusoids(amplitudes=(vib, vib), frequencies=VIBRATION_HZ)
    shaped = ShapedNoise(system=windage_model(wa), rms=wrms, method="zoh", start="stationary")
    s_model, s_comb = np.random.SeedSequence(int(seed)).spawn(2)  # one realisation per scenario
    d_bv = Bias(bias).sample(n, ts) + vibration.sample(n, ts)
    d_mb = shaped.sample(n, ts, np.random.Generator(np.random.PCG64(s_model)))
    d_comb = d_bv + shaped.sample(n, ts, np.random.Generator(np.random.PCG64(s_comb)))
    cases = {"none": (obs_bias, False), "bias": (obs_bias, True), "disturbance_state": (obs_dist, True)}
    t = np.arange(n) * ts
    steady = t >= settle
    runs: dict = {}

    def run(scenario: str, ff: str, dist: np.ndarray) -> ScenarioRun:
        obs, on = cases[ff]
        r = simulate_obdvsc(plant, obs, ctrl, n_steps=n, ts=ts, disturbance=dist, feedforward=on, tpi=1.0,
                            method=method)
        y = np.asarray(r.y)  # tracks (the Goh model's output)
        runs[(scenario, ff)] = ScenarioRun(
            scenario=scenario, feedforward=ff, off_track_percent=float(100 * np.max(np.abs(y))),
            off_track_percent_steady=float(100 * np.max(np.abs(y[steady]))),
            rms_tracks_steady=float(np.sqrt(np.mean(y[steady] ** 2))), t=t, y=y, d=np.asarray(r.d),
            d_hat=np.asarray(r.d_hat), u=np.asarray(r.u), s_hat=np.asarray(r.s_hat),
            fraction_outside=float(np.mean(np.abs(r.s_hat) > d.phi)))
        return runs[(scenario, ff)]

    for ff in FEEDFORWARD:
        run("bias_vibration", ff, d_bv)
        run("model_based", ff, d_mb)
    e1 = d_comb - run("combined", "bias", d_comb).d_hat
    e2 = d_comb - run("combined", "disturbance_state", d_comb).d_hat
    e1r = float(np.sqrt(np.mean(e1[steady] ** 2)))
    e2r = float(np.sqrt(np.mean(e2[steady] ** 2)))
    settings: dict[str, Any] = {
        "seed": int(seed), "duration": duration, "settle": settle, "n_steps": n, "bias": bias,
        "vibration_amplitude": vib, "vibration_hz": list(VIBRATION_HZ), "windage_rms": wrms,
        "windage_noise": "ShapedNoise(method='zoh', start='stationary') through the Table 2.1 model",
        "none_case": "bias-estimator observer, feedforward off", "method": method,
        "position_units": "tracks", "phi": d.phi, "gamma": d.disturbance_observer.info["gamma"],
    }
    return Example21Result(design=d, runs=runs, error_t=t, error_1=e1, error_2=e2, error_1_rms=e1r,
                           error_2_rms=e2r, error_ratio=e2r / e1r, settings=settings)
