"""Run a design file's ``[[scenarios]]`` with H5's OBDVSC loop (:func:`dvsc.simulate.simulate_obdvsc`).

Scenario kinds (amplitudes in tracks when ``plant.tpi`` is given, else in
plant output units):

* ``step``: a set-point step in the output-error loop of the thesis's
  Figures 5.5-5.6 (Figure 5.9): the observer is driven by ``y - r`` and
  ``x_d = 0``, so inside the boundary layer the loop is ``u = K(z) (r - y)``
  and its speed is set by the loop crossover (for a plant with an
  integrator this is exactly regulation of ``x - x_ss`` from ``-x_ss``);
* ``seek``: ``x_d`` from the shaped reference model of listings A.1/C.2
  (:func:`dvsc.simulate.reference_model`); the listing's 4th-order
  polynomial ``(s^2 + 2 zeta wn s + wn^2)(tau s + 1)^2`` is truncated for
  plants with fewer states and extended by ``(k tau s + 1)``, k = 2, 3, ...
  factors for more;
* ``initial``: regulation (``x_d = 0``) from ``initial_state``, or from the
  equilibrium state with output ``initial_output``.

Disturbances act at the plant input (``bias``, ``sinusoids``, ``noise`` -
white, or through a continuous shaping filter with stationary RMS ``std``);
``sensor_noise`` adds white noise to the measured output. The observer is
the target filter on the design model, or the augmented observer of
``[observer]``; with ``feedforward`` the disturbance estimate is subtracted
(``u = u_c - d_hat``).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from ..errors import InputError
from .plant import SampledPlant
from .schema import DesignSpec, DisturbanceModelSpec, ScenarioSpec, SignalSpec
from .util import jsonable

__all__ = ["ObserverDesign", "ScenarioRun", "design_observer", "run_scenario", "equilibrium_state", "scenario_den"]


@dataclass(frozen=True)
class ObserverDesign:
    """The simulated observer: H5's :class:`~dvsc.simulate.Observer` plus how its gain was found."""

    observer: Any
    H: np.ndarray
    poles: np.ndarray
    method: str

    def to_dict(self) -> dict:
        return jsonable({"kind": self.observer.kind, "H": self.H, "poles": self.poles, "method": self.method,
                         "A": self.observer.A, "C": self.observer.C})


def _disturbance_model_discrete(m: DisturbanceModelSpec, ts: float) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    from .. import models as M
    from ..lti import c2d, tf2ss

    if m.kind == "windage":
        sys = M.windage_model_discrete(M.WindageParameters(**m.parameters), ts=ts)
        return tuple(np.asarray(x, float) for x in (sys.A, sys.B, sys.C, sys.D))
    if m.kind == "tf":
        A, B, C, D = tf2ss(m.num, m.den)
    else:
        A, B, C, D = (np.array(getattr(m, k), float) for k in "ABCD")
    if m.time == "continuous":
        A, B = c2d(A, B, ts)
    return A, B, C, D


def _shaping_system(m: DisturbanceModelSpec):
    from .. import models as M
    from ..lti import tf2ss

    if m.kind == "windage":
        return M.windage_model(M.WindageParameters(**m.parameters))
    if m.time != "continuous":
        raise InputError("a noise shaping filter (model) must be continuous (time = 'continuous')")
    if m.kind == "tf":
        return tuple(tf2ss(m.num, m.den))
    return tuple(np.array(getattr(m, k), float) for k in "ABCD")


def design_observer(spec: DesignSpec, plant: SampledPlant, target) -> ObserverDesign:
    """The observer that runs in simulation (target filter, or the augmented one of ``[observer]``)."""
    from .. import models as M
    from ..lti import dlqe, place
    from ..simulate import Observer

    A, B, C = plant.A, plant.B, plant.C
    o = spec.observer
    if o.augmentation == "none":
        obs = Observer.plant(A, B, C, target.H[:, 0])
        return ObserverDesign(obs, target.H[:, 0], obs.poles, "target filter H = A M")
    if o.augmentation == "bias":
        Aa, Ba, Ca = M.augment_bias(A, B, C)
        q = 1
    else:
        Ads, Bds, Cds, Dds = _disturbance_model_discrete(o.disturbance, plant.ts)
        Aa, Ba, Ca = M.augment_disturbance_state(A, B, C, Ads, Bds, Cds, Dds)
        q = Ads.shape[0]
    n = A.shape[0]
    if o.poles is not None:
        poles = np.array(o.poles)
        if poles.size != n + q:
            raise InputError(f"observer.poles has {poles.size} poles; the augmented observer has {n + q} states "
                             f"({n} plant + {q} disturbance)")
        res = place(Aa.T, Ca.T, poles)
        H = np.asarray(res.F, float).T[:, 0]
        method = "pole placement (dual)"
    else:
        Gt, Qt = target.G, target.Q
        Ga = np.zeros((n + q, Gt.shape[1] + q))
        Ga[:n, : Gt.shape[1]] = Gt
        Ga[n:, Gt.shape[1]:] = np.eye(q)
        Qa = np.zeros((Ga.shape[1], Ga.shape[1]))
        Qa[: Qt.shape[0], : Qt.shape[0]] = Qt
        Qa[Qt.shape[0]:, Qt.shape[0]:] = o.disturbance_weight * np.eye(q)
        res = dlqe(Aa, Ga, Ca, Qa, target.R)
        H = (Aa @ res.M)[:, 0]
        method = f"dlqe on the augmented model, disturbance weight {o.disturbance_weight:g}"
    if o.augmentation == "bias":
        obs = Observer.bias(A, B, C, H)
    else:
        obs = Observer.disturbance_state(A, B, C, Ads, Cds, H)
    return ObserverDesign(obs, H, obs.poles, method)


def equilibrium_state(A: np.ndarray, B: np.ndarray, C: np.ndarray, y: float) -> np.ndarray:
    """The state ``x`` with ``(I - A) x = B u`` and ``C x = y`` (least-norm ``x, u`` if not unique)."""
    n = A.shape[0]
    M = np.block([[np.eye(n) - A, -B], [C, np.zeros((1, 1))]])
    rhs = np.zeros(n + 1)
    rhs[n] = y
    sol = np.linalg.lstsq(M, rhs, rcond=None)[0]
    return sol[:n]


def scenario_den(n: int, s: ScenarioSpec) -> np.ndarray:
    """The seek-shaping polynomial for an ``n``-state design model (see module docstring)."""
    tr = s.trajectory
    z, wn = tr.zeta, tr.wn
    tau = tr.tau if tr.tau is not None else 1.0 / (10 * wn * z)
    den = np.array([1.0, 2 * z * wn, wn * wn])
    if n == 1:
        return np.array([tau, 1.0])
    for k in range(n - 2):
        den = np.convolve(den, [tau * k if k >= 2 else tau, 1.0])
    return den


def _signal(sig: SignalSpec, ts: float):
    from ..simulate import Bias, ShapedNoise, Sinusoids, WhiteNoise

    if sig.kind == "bias":
        return Bias(sig.value)
    if sig.kind == "sinusoids":
        return Sinusoids(sig.amplitudes, sig.frequencies_hz, tuple(math.radians(p) for p in sig.phases_deg))
    if sig.model is None:
        return WhiteNoise(sig.std, seed=sig.seed)
    return ShapedNoise(_shaping_system(sig.model), rms=sig.std, seed=sig.seed)


@dataclass(frozen=True)
class ScenarioRun:
    """One simulated scenario: the spec, H5's SimulationResult and its metrics."""

    scenario: ScenarioSpec
    result: Any = field(repr=False)
    metrics: dict
    scale: float
    unit: str

    def to_dict(self, *, series: bool = False) -> dict:
        d = {"name": self.scenario.name, "kind": self.scenario.kind, "metrics": jsonable(self.metrics), "unit": self.unit}
        if series:
            r = self.result
            d["series"] = jsonable({"t": r.t, "y": r.y * self.scale, "u": r.u, "s_hat": r.s_hat, "r": r.r * self.scale})
        return d


def run_scenario(spec: DesignSpec, s: ScenarioSpec, design_plant: SampledPlant, sim_plant: SampledPlant,
                 observer: ObserverDesign, G: np.ndarray, params, *, method: str = "kernel") -> ScenarioRun:
    """Simulate one scenario: ``sim_plant`` (may differ from the design model) under the design's DVSC law."""
    from ..simulate import DvscController, Plant, reference_model, simulate_obdvsc

    A, B, C = design_plant.A, design_plant.B, design_plant.C
    ts = design_plant.ts
    N = max(2, int(round(s.duration / ts)))
    scale = design_plant.position_scale
    ctrl = DvscController(A, B[:, 0], np.ravel(G), params.K, params.phi, spec.dvsc.switching)
    plant = Plant(sim_plant.A, sim_plant.B[:, 0], sim_plant.C[0])
    kw: dict[str, Any] = {}
    if s.kind == "step":
        # set-point step in the output-error loop of Figures 5.5-5.6: the observer sees y - r, x_d = 0
        r = s.amplitude / scale
        kw["setpoint"] = r
        kw["loop"] = "error"  # H5: x_d = 0, the observer sees y - r
    elif s.kind == "seek":
        r = s.amplitude / scale
        ref = reference_model(A, B, C, scenario_den(A.shape[0], s), ts)
        kw["reference"] = ref
        kw["setpoint"] = r
    else:
        if s.initial_state is not None:
            x0 = np.array(s.initial_state, float)
        else:
            x0 = equilibrium_state(sim_plant.A, sim_plant.B, sim_plant.C, s.initial_output / scale)
        kw["x0"] = x0
    dist = None
    for sig in s.disturbances:
        d = _signal(sig, ts)
        dist = d if dist is None else dist + d
    sn = None
    if s.sensor_noise is not None:
        from ..simulate import WhiteNoise

        sn = WhiteNoise(s.sensor_noise.std, seed=s.sensor_noise.seed).sample(N, ts)
    res = simulate_obdvsc(plant, observer.observer, ctrl, n_steps=N, ts=ts, disturbance=dist, sensor_noise=sn,
                          feedforward=spec.observer.feedforward, tpi=spec.plant.tpi, method=method, **kw)
    m = res.metrics()
    try:
        m["settling_time"] = res.settling_time(s.settle_tolerance)
    except InputError:
        m["settling_time"] = None
    # position figures in the reporting unit (tracks when plant.tpi is given)
    m["rms"] = float(m["rms"] * scale)
    m["three_sigma"] = float(m["three_sigma"] * scale)
    m["peak_error"] = float(np.max(np.abs(res.error)) * scale)
    m["final_error"] = float(abs(res.error[-1]) * scale)
    m["left_boundary_layer"] = bool(m["fraction_outside"] > 0)
    m["returned_to_boundary_layer"] = bool(res.inside[-1])
    m["unit"] = design_plant.unit
    m.pop("excursions", None)
    return ScenarioRun(s, res, m, scale, design_plant.unit)
