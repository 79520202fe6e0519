"""The simulated observer and one simulated scenario (:func:`dvsc.simulate.simulate_obdvsc`).

Scenario kinds (amplitudes in the plant's reporting unit: tracks when the
plant has ``tpi``, else its output unit):

* ``step``: a set-point step in the output-error loop of the thesis's
  Figures 5.5-5.6 (Figure 5.9): the observer is driven by ``y - r`` and
  ``x_d = 0``, so inside the boundary layer the loop is ``u = K(z) (r - y)``;
* ``seek``: ``x_d`` from the shaped reference model of listings A.1/C.2
  (:func:`dvsc.simulate.reference_model`); the listing's 4th-order
  polynomial ``(s^2 + 2 zeta wn s + wn^2)(tau s + 1)^2`` is truncated for
  plants with fewer states and extended by ``(k tau s + 1)``, k = 2, 3, ...
  factors for more (:func:`seek_polynomial`);
* ``initial``: regulation (``x_d = 0``) from ``initial_state``, or from the
  equilibrium state with output ``initial_output`` (:func:`equilibrium_state`).

Disturbances are :mod:`dvsc.simulate` signals at the plant input;
``sensor_noise`` is added to the measured output. The observer is the target
filter on the design model, or an augmented one (bias, eqs. 2.26-2.28, or a
disturbance model, eqs. 2.29-2.32) with its gain from ``dlqe`` on the
augmented model or from pole placement (:func:`design_observer`).
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any, ClassVar

import numpy as np

from .. import models
from .._json import jsonable
from .._result import Result
from .._validate import as_positive, as_scalar, as_system
from ..errors import InputError
from ..lti import c2d, dlqe, place
from ..simulate import DvscController, Observer, Plant, reference_model, simulate_obdvsc
from .plant import SampledPlant
from .target import TargetDesign

__all__ = ["ObserverDesign", "design_observer", "Trajectory", "Scenario", "ScenarioRun", "run_scenario",
           "equilibrium_state", "seek_polynomial", "SCENARIO_KINDS", "AUGMENTATIONS"]

SCENARIO_KINDS = ("step", "seek", "initial")
AUGMENTATIONS = ("none", "bias", "disturbance-state")
#: Listing C.2's seek shaping: tau = 1/(TAU_FACTOR wn zeta) when not given.
TAU_FACTOR = 10.0


@dataclass(frozen=True, repr=False)
class ObserverDesign(Result):
    """The simulated observer: a :class:`dvsc.simulate.Observer` and how its gain was found.

    Attributes
    ----------
    observer : Observer
    H : ndarray
    poles : ndarray
    method : str

    Examples
    --------
    >>> from dvsc.pipeline.plant import plant_from_modes
    >>> from dvsc.pipeline.target import design_target
    >>> p = plant_from_modes([(1.0, 0.0, 0.0)], ts=0.1)
    >>> design_observer(p, design_target(p, G="input", Q=1.0)).to_dict()["kind"]
    'plant'
    """

    observer: Any
    H: np.ndarray
    poles: np.ndarray
    method: str

    def to_dict(self) -> dict[str, Any]:
        d = super().to_dict()
        d.update(kind=self.observer.kind, A=self.observer.A.tolist(), C=self.observer.C.tolist())
        d.pop("observer")
        return d


def _augmented_gain(Aa: np.ndarray, Ca: np.ndarray, n: int, q: int, target: TargetDesign, poles: Any,
                    weight: float | None) -> tuple[np.ndarray, str]:
    if poles is not None:
        ps = np.atleast_1d(np.asarray(poles, complex))
        if ps.size != n + q:
            raise InputError(f"poles has {ps.size} poles; the augmented observer has {n + q} states "
                             f"({n} plant + {q} disturbance)")
        ps = np.array([p.real if p.imag == 0 else p for p in ps])
        return np.asarray(place(Aa.T, Ca.T, ps).F, float).T[:, 0], "pole placement (dual)"
    w = 1.0 if weight is None else as_positive(weight, "disturbance_weight")
    Gt, Qt = target.G, target.Q
    Ga = np.zeros((n + q, Gt.shape[1] + q))
    Ga[:n, : Gt.shape[1]] = Gt
    Ga[n:, Gt.shape[1]:] = np.eye(q)
    Qa = np.zeros((Ga.shape[1], Ga.shape[1]))
    Qa[: Qt.shape[0], : Qt.shape[0]] = Qt
    Qa[Qt.shape[0]:, Qt.shape[0]:] = w * np.eye(q)
    res = dlqe(Aa, Ga, Ca, Qa, target.R)
    return (Aa @ res.M)[:, 0], f"dlqe on the augmented model, disturbance weight {w:g}"


def _disturbance_discrete(disturbance: Any, ts: float):
    sysd = as_system(disturbance, name="disturbance", domain="any")
    if sysd.dt is None:
        Ad, Bd = c2d(sysd.A, sysd.B, ts)
        return Ad, Bd, sysd.C, sysd.D
    if abs(sysd.dt - ts) > 1e-12 * ts:
        raise InputError(f"disturbance is sampled at {sysd.dt:g} s; the plant at {ts:g} s")
    return sysd.A, sysd.B, sysd.C, sysd.D


def design_observer(plant: SampledPlant, target: TargetDesign, *, augmentation: str = "none",
                    disturbance: Any = None, poles: Any = None, disturbance_weight: float | None = None
                    ) -> ObserverDesign:
    """The observer that runs in simulation: the target filter, or an augmented one.

    Parameters
    ----------
    plant : SampledPlant
    target : TargetDesign
    augmentation : {"none", "bias", "disturbance-state"}
    disturbance : system, optional
        The disturbance model for ``"disturbance-state"`` (a python-control
        system or ``(A, B, C, D)`` matrices; continuous models are sampled by ZOH).
    poles : sequence of complex, optional
        Augmented observer poles (else ``dlqe`` on the augmented model).
    disturbance_weight : float, optional
        Process-noise weight of the disturbance states for ``dlqe`` (default 1).

    Returns
    -------
    ObserverDesign

    Raises
    ------
    InputError
        Unknown augmentation, a missing disturbance model, a wrong pole count.

    Examples
    --------
    >>> from dvsc.pipeline.plant import plant_from_modes
    >>> from dvsc.pipeline.target import design_target
    >>> p = plant_from_modes([(1.0, 0.0, 0.0)], ts=0.1)  # a double integrator
    >>> o = design_observer(p, design_target(p, G="input", Q=1.0), augmentation="bias")
    >>> o.observer.m, bool(max(abs(o.poles)) < 1)
    (3, True)
    """
    A, B, C = plant.A, plant.B, plant.C
    if augmentation == "none":
        obs = Observer.plant(A, B, C, target.H[:, 0])
        return ObserverDesign(obs, target.H[:, 0], obs.poles, "target filter H = A M")
    if augmentation == "bias":
        Aa, _, Ca = models.augment_bias(A, B, C)
        H, how = _augmented_gain(Aa, Ca, plant.n, 1, target, poles, disturbance_weight)
        obs = Observer.bias(A, B, C, H)
        return ObserverDesign(obs, H, obs.poles, how)
    if augmentation != "disturbance-state":
        raise InputError(f"augmentation must be one of {', '.join(AUGMENTATIONS)}; got {augmentation!r}")
    if disturbance is None:
        raise InputError("augmentation='disturbance-state' needs the disturbance model (disturbance=)")
    Ads, Bds, Cds, Dds = _disturbance_discrete(disturbance, plant.ts)
    Aa, _, Ca = models.augment_disturbance_state(A, B, C, Ads, Bds, Cds, Dds)
    H, how = _augmented_gain(Aa, Ca, plant.n, Ads.shape[0], target, poles, disturbance_weight)
    obs = Observer.disturbance_state(A, B, C, Ads, Cds, H)
    return ObserverDesign(obs, H, obs.poles, how)


def equilibrium_state(A: Any, B: Any, C: Any, y: float) -> np.ndarray:
    """The state ``x`` with ``(I - A) x = B u`` and ``C x = y`` (least-norm ``x, u`` if not unique).

    Parameters
    ----------
    A, B, C : array_like
        Discrete single-input single-output model.
    y : float
        Output of the equilibrium.

    Returns
    -------
    ndarray

    Raises
    ------
    InputError
        A non-numeric ``y``.

    Examples
    --------
    >>> equilibrium_state([[1.0, 0.1], [0.0, 1.0]], [[0.005], [0.1]], [[1.0, 0.0]], 2.0).round(12).tolist()
    [2.0, 0.0]
    """
    A, B, C = (np.atleast_2d(np.asarray(M, float)) for M in (A, B, C))
    n = A.shape[0]
    M = np.block([[np.eye(n) - A, -B], [C, np.zeros((1, 1))]])
    rhs = np.zeros(n + 1)
    rhs[n] = as_scalar(y, "y")
    return np.linalg.lstsq(M, rhs, rcond=None)[0][:n]


@dataclass(frozen=True)
class Trajectory:
    """Seek shaping of listings A.1/C.2: ``(s^2 + 2 zeta wn s + wn^2)`` and ``(tau s + 1)`` factors.

    Parameters
    ----------
    zeta : float
    wn : float
        rad/s.
    tau : float or None
        None: ``1/(10 wn zeta)`` as listing C.2.

    Examples
    --------
    >>> round(Trajectory().wn, 1)
    10416.7
    """

    zeta: float = 0.96
    wn: float = 4000 / (0.96 * 0.4)
    tau: float | None = None  # None: 1/(10 wn zeta) as listing C.2


def seek_polynomial(n: int, trajectory: Trajectory = Trajectory()) -> np.ndarray:
    """The seek-shaping denominator for an ``n``-state design model (module docstring).

    Parameters
    ----------
    n : int
        Design-model order.
    trajectory : Trajectory

    Returns
    -------
    ndarray
        Coefficients, highest power first (degree ``n``).

    Raises
    ------
    InputError
        ``n`` not a positive integer.

    Examples
    --------
    >>> len(seek_polynomial(4)), len(seek_polynomial(1))
    (5, 2)
    """
    if isinstance(n, bool) or not isinstance(n, (int, np.integer)) or n < 1:
        raise InputError(f"n must be a positive integer (the design-model order); got {n!r}")
    z, wn = trajectory.zeta, trajectory.wn
    tau = trajectory.tau if trajectory.tau is not None else 1.0 / (TAU_FACTOR * wn * z)
    if n == 1:
        return np.array([tau, 1.0])
    den = np.array([1.0, 2 * z * wn, wn * wn])
    for k in range(n - 2):
        den = np.convolve(den, [tau * k if k >= 2 else tau, 1.0])
    return den


@dataclass(frozen=True)
class Scenario:
    """One simulation scenario, in plain terms (module docstring).

    Parameters
    ----------
    name : str
    kind : {"step", "seek", "initial"}
    duration : float
        Seconds.
    amplitude : float
        Step / seek size in the reporting unit.
    initial_state : sequence of float, optional
    initial_output : float, optional
        ``initial``: start from the equilibrium with this output (reporting unit).
    disturbance : dvsc.simulate signal, optional
        At the plant input (signals compose with ``+``).
    sensor_noise : dvsc.simulate signal, optional
        Added to the measured output (its ``sample(N, ts)`` is used).
    trajectory : Trajectory
    settle_tolerance : float
        Settling band as a fraction of the step.

    Examples
    --------
    >>> Scenario("one-track step", "step", 0.01, amplitude=1.0).kind
    'step'
    """

    name: str
    kind: str
    duration: float
    amplitude: float = 0.0
    initial_state: tuple | None = None
    initial_output: float | None = None
    disturbance: Any = None
    sensor_noise: Any = None
    trajectory: Trajectory = Trajectory()
    settle_tolerance: float = 0.02

    def __post_init__(self):
        if self.kind not in SCENARIO_KINDS:
            raise InputError(f"scenario {self.name!r}: kind must be one of {', '.join(SCENARIO_KINDS)}; "
                             f"got {self.kind!r}")
        as_positive(self.duration, f"scenario {self.name!r} duration")
        if self.kind == "initial" and self.initial_state is None and self.initial_output is None:
            raise InputError(f"scenario {self.name!r}: kind 'initial' needs initial_state or initial_output")


@dataclass(frozen=True, repr=False)
class ScenarioRun(Result):
    """One simulated scenario: the scenario, the SimulationResult and its metrics (reporting unit).

    Attributes
    ----------
    scenario : Scenario
    result : SimulationResult
    metrics : dict
        ``settling_time`` (s; ``inf`` when it did not settle within ``horizon``, None when undefined), ``rms``, ``three_sigma``, ``peak_error``,
        ``final_error`` (reporting unit), ``peak_u``, ``fraction_outside``, ...
    scale : float
        Output unit -> reporting unit.
    unit : str

    Examples
    --------
    >>> from types import SimpleNamespace
    >>> run = ScenarioRun(Scenario("s", "step", 0.01, amplitude=1.0), SimpleNamespace(), {"rms": 0.1}, 1.0, "tracks")
    >>> run.to_dict()
    {'name': 's', 'kind': 'step', 'metrics': {'rms': 0.1}, 'unit': 'tracks'}
    """

    _plot_kind: ClassVar[str] = "scenario_run"

    scenario: Scenario
    result: Any = field(repr=False, metadata={"json": False})
    metrics: dict
    scale: float
    unit: str

    def to_dict(self, *, series: bool = False) -> dict[str, Any]:
        d = {"name": self.scenario.name, "kind": self.scenario.kind, "metrics": jsonable(self.metrics), "unit": self.unit}
        if series:
            r = self.result
            d["series"] = jsonable({"t": r.t, "y": r.y * self.scale, "u": r.u, "s_hat": r.s_hat, "r": r.r * self.scale})
        return d


def _loop_inputs(s: Scenario, design: SampledPlant, sim: SampledPlant) -> dict[str, Any]:
    scale = design.position_scale
    if s.kind == "step":  # the observer sees y - r, x_d = 0 (Figures 5.5-5.6)
        return {"setpoint": s.amplitude / scale, "loop": "error"}
    if s.kind == "seek":
        ref = reference_model(design.A, design.B, design.C, seek_polynomial(design.n, s.trajectory), design.ts)
        return {"reference": ref, "setpoint": s.amplitude / scale}
    if s.initial_state is not None:
        return {"x0": np.array(s.initial_state, float)}
    return {"x0": equilibrium_state(sim.A, sim.B, sim.C, s.initial_output / scale)}  # type: ignore[operator]


def _metrics(res: Any, s: Scenario, plant: SampledPlant) -> dict[str, Any]:
    scale = plant.position_scale
    m = res.metrics()
    try:
        m["settling_time"] = res.settling_time(s.settle_tolerance)
    except InputError:
        m["settling_time"] = None
    m["rms"] = float(m["rms"] * scale)
    m["three_sigma"] = float(m["three_sigma"] * scale)
    m["peak_error"] = float(np.max(np.abs(res.error)) * scale)
    m["final_error"] = float(abs(res.error[-1]) * scale)
    m["left_boundary_layer"] = bool(m["fraction_outside"] > 0)
    m["returned_to_boundary_layer"] = bool(res.inside[-1])
    m["unit"] = plant.unit
    m["horizon"] = float(s.duration)
    m.pop("excursions", None)
    return m


def run_scenario(scenario: Scenario, design_plant: SampledPlant, observer: ObserverDesign, G: Any, params: Any, *,
                 sim_plant: SampledPlant | None = None, switching: str = "sat", feedforward: bool = False,
                 method: str = "kernel") -> ScenarioRun:
    """Simulate one scenario: ``sim_plant`` (default the design model) under the design's DVSC law.

    Parameters
    ----------
    scenario : Scenario
    design_plant : SampledPlant
        The model of the controller and observer.
    observer : ObserverDesign
    G : array_like
        Sliding hyperplane row.
    params : DvscParameters
        ``K`` and ``phi`` are used.
    sim_plant : SampledPlant, optional
        The simulated plant (a family member; model mismatch).
    switching : {"sat", "sgn"}
    feedforward : bool
        Subtract the observer's disturbance estimate.
    method : {"kernel", "reference"}
        :func:`dvsc.simulate.simulate_obdvsc` engine.

    Returns
    -------
    ScenarioRun

    Raises
    ------
    InputError
        A simulated plant whose order differs from the design model.
    SimulationError
        Non-finite values in the simulation.

    Examples
    --------
    >>> from dvsc.pipeline.plant import model_plant
    >>> from dvsc.pipeline.target import design_target
    >>> from dvsc.pipeline.hyperplanes import design_hyperplanes, dvsc_parameters
    >>> p = model_plant("disk-drive", ts=40e-6, tpi=17500)
    >>> t = design_target(p, G=[0.05, 0, 0, 0], Q=[1, 0, 0, 0])
    >>> (d,) = design_hyperplanes(p, t.H, -0.92, rhos=[1e14])
    >>> prm = dvsc_parameters(alpha=-0.92, dt=40e-6, phi=40e-6)
    >>> run = run_scenario(Scenario("step", "step", 0.01, amplitude=1.0), p, design_observer(p, t), d.G, prm,
    ...                    method="reference")
    >>> round(run.metrics["settling_time"] * 1e3, 2)
    3.24
    """
    sim = design_plant if sim_plant is None else sim_plant
    if sim.n != design_plant.n:
        raise InputError(f"sim_plant has {sim.n} states; the design model has {design_plant.n}")
    ts = design_plant.ts
    n_steps = max(2, int(round(scenario.duration / ts)))
    ctrl = DvscController(design_plant.A, design_plant.B[:, 0], np.ravel(np.asarray(G, float)), params.K, params.phi,
                          switching)
    noise = None if scenario.sensor_noise is None else scenario.sensor_noise.sample(n_steps, ts)
    res = simulate_obdvsc(Plant(sim.A, sim.B[:, 0], sim.C[0]), observer.observer, ctrl, n_steps=n_steps, ts=ts,
                          disturbance=scenario.disturbance, sensor_noise=noise, feedforward=feedforward,
                          tpi=design_plant.tpi, method=method, **_loop_inputs(scenario, design_plant, sim))
    return ScenarioRun(scenario, res, _metrics(res, scenario, design_plant), design_plant.position_scale,
                       design_plant.unit)
