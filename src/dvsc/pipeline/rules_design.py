"""The design rules in one call: noise-weighted target, integral action, units-invariant auto-rho, phi from the noise.

:func:`auto_design` is the entry point the design files call (``phi =
"auto"``, integral action by default, ``rho = "auto"`` relative to the
plant's scale, family-aware) and what a Python user calls on any plant:

1. **target filter**: the Kalman filter of the disturbance statistics
   (:func:`dvsc.design.implemented.kalman_weights`, ``Q`` scaled by
   ``q_scale``), or the same weights scaled to a requested ``crossover``, or a
   given :class:`~dvsc.pipeline.target.TargetDesign`;
2. **integral action** (default): the bias observer with its slowest pole at
   crossover / ``integrator_ratio`` (:func:`dvsc.pipeline.rules.integral_action`),
   feedforward of the bias estimate;
3. **auto-rho** (:func:`dvsc.pipeline.autorho.auto_rho`, ``rule="plateau"``)
   scanning rho relative to the plant's gain scale
   (:mod:`dvsc.pipeline.rules_scale`: units invariant), each candidate
   admissible only when the implemented loop (observer and integral action
   included) is stable with the margin floors on the nominal plant and on
   every family member (:class:`ServoFloorConstraint`; the reason names the
   member); the result names the limiting member, zeros and crossover;
4. **boundary layer**: ``phi`` holding ``S`` inside with the stated probability
   (default that of a 4-sigma Gaussian layer, 99.994 %) from the analytic
   statistics of ``S`` (:func:`dvsc.pipeline.rules.auto_phi`), or a given
   ``phi`` checked against the noise (:func:`dvsc.pipeline.rules.layer_check`);
   the other DVSC quantities from eqs. 2.42-2.47;
5. **score**: 3-sigma PES (nominal, mean, worst over the family) and exact
   margins of the implemented loop (:class:`~dvsc.pipeline.optimize_eval.LoopEvaluator`).
"""

from __future__ import annotations

import dataclasses
from collections.abc import Sequence
from dataclasses import dataclass, field
from typing import Any, ClassVar

import numpy as np

from .._format import num
from .._result import Result
from .._validate import as_positive
from ..design.implemented import implemented_controller, kalman_weights
from ..errors import DesignError, InputError
from ..simulate import Observer
from .autorho import DEFAULT_TOLERANCE_DB, auto_rho
from .diagnostics import plant_diagnostics
from .family import FamilyMember, MarginFloors
from .hyperplanes import dvsc_parameters
from .optimize_eval import DEFAULT_FLOORS, LoopEvaluator, floor_reason
from .plant import SampledPlant
from .rules import DEFAULT_INTEGRATOR_RATIO, auto_phi, integral_action, layer_check, sliding_statistics
from .rules_scale import Balanced, balance
from .scenarios import ObserverDesign, design_observer
from .target import TargetDesign, design_target

__all__ = ["ServoFloorConstraint", "RulesDesign", "auto_design", "DEFAULT_ALPHA", "AUTO_ALPHAS", "DEFAULT_RHO_RANGE"]

#: First alpha of the rules (the thesis's -0.92 region; the PES search explores the rest).
DEFAULT_ALPHA = -0.9
#: ``alpha = "auto"``: tried in this order until auto-rho finds an admissible design (a slower sliding pole
#: leaves more phase margin to the integral action and the resonances).
AUTO_ALPHAS = (DEFAULT_ALPHA, -0.7, -0.5, -0.3)
#: Default relative rho range of auto-rho: 8 decades below to 16 above the plant's gain balance.
DEFAULT_RHO_RANGE = (1e-8, 1e16)


class ServoFloorConstraint:
    """Auto-rho constraint on the implemented loop: stable with the floors on the nominal plant and every member.

    ``constraint(rho, design)`` builds the DVSC controller of the design's
    ``G`` (with ``alpha`` and the observer, integral action included), closes
    it around each plant (:func:`dvsc.analysis.servo.servo_loop`) and returns
    None, or a one-line reason ``"member 'name': ..."`` naming the first plant
    that is unstable or below a floor (margins screened on a grid,
    :class:`~dvsc.pipeline.optimize_eval.LoopEvaluator`).

    Parameters
    ----------
    evaluator : LoopEvaluator
        Plants and floors (its ``over="worst"`` covers all of them).
    alpha : float
    observer : ObserverDesign or dvsc.simulate.Observer
    model : SampledPlant, optional
        The controller's model (default the evaluator's nominal plant; the rules pass the balanced one).
    input_blocks, output_blocks : sequence of FixedBlock
        The controller's blocks.

    Attributes
    ----------
    calls : int

    Examples
    --------
    >>> from types import SimpleNamespace
    >>> from dvsc.models.disturbances import sensor_noise
    >>> from dvsc.pipeline.plant import discrete_plant
    >>> p = discrete_plant([[1.0, 1e-4], [0.0, 1.0]], [[5e-9], [1e-4]], [[1.0, 0.0]], ts=1e-4)
    >>> obs = SimpleNamespace(A=p.A, B=p.B, C=p.C, H=[0.5, 2e3], n_x=2, d_row=[0.0, 0.0])
    >>> c = ServoFloorConstraint(LoopEvaluator(p, [sensor_noise(1e-4)], floors=MarginFloors()), -0.5, obs)
    >>> c(1.0, SimpleNamespace(G=np.array([1e4, 1.0]))) is None
    True
    """

    def __init__(self, evaluator: LoopEvaluator, alpha: float, observer: Any, *, model: SampledPlant | None = None,
                 input_blocks: Sequence[Any] = (), output_blocks: Sequence[Any] = ()) -> None:
        self.ev, self.alpha = evaluator, float(alpha)
        self.model = evaluator.plant if model is None else model
        self.observer = getattr(observer, "observer", observer)
        self.opts = {"input_blocks": tuple(input_blocks), "output_blocks": tuple(output_blocks)}
        self.calls = 0

    def __call__(self, rho: float, design: Any) -> str | None:
        self.calls += 1
        p = self.model
        k = implemented_controller((p.A, p.B, p.C), design.G, K=1.0 - self.alpha, phi=1.0, observer=self.observer,
                                   ts=p.ts, **self.opts)
        for i in range(len(self.ev.plants)):
            (m,) = self.ev.members(k, margins_how="screen" if _has_floors(self.ev.floors) else None, which=[i])
            why = floor_reason(m, self.ev.floors)
            if why:
                return why
        return None


def _has_floors(f: MarginFloors) -> bool:
    return any(x is not None for x in (f.gain_margin_db, f.phase_margin_deg, f.peak_sensitivity_db))


@dataclass(frozen=True, repr=False)
class RulesDesign(Result):
    """A DVSC design made by the rules (module docstring).

    Attributes
    ----------
    alpha : float
    G, F : ndarray
        Hyperplane row and equivalent feedback (eq. 4.2).
    rho, rho_relative : float
    target : TargetDesign
    integral : IntegralAction or None
    auto_rho : AutoRhoResult
    phi : PhiChoice or LayerCheck
        The boundary layer from the noise, or the check of a given ``phi``.
    parameters : DvscParameters
        ``alpha, dt, phi, K, gamma, epsilon`` (eqs. 2.42-2.47).
    sigma_S_over_phi : float
        Reported for every design.
    score : ControllerScore
        3-sigma PES and exact margins, nominal and family.
    warnings, notes : tuple of str
    observer : ObserverDesign
        The implemented observer (not in ``to_dict``).
    controller : ImplementedController
        The DVSC controller inside the layer, track following: it sees ``y - r``
        (``reference="error"``, Figures 4.3 / 5.6) (not in ``to_dict``).
    hyperplane : HyperplaneDesign
        As designed, in the balanced coordinates ``x_s = x / state_scaling`` (not in ``to_dict``;
        ``auto_rho.design`` is the same). ``G``, ``F``, ``target``, ``observer`` and
        ``controller`` are in the plant's own coordinates.
    state_scaling : ndarray
        ``T`` of :func:`dvsc.pipeline.rules_scale.balance` (powers of two).

    Examples
    --------
    >>> import dataclasses
    >>> [f.name for f in dataclasses.fields(RulesDesign)][:5]
    ['alpha', 'G', 'F', 'rho', 'rho_relative']
    """

    _plot_kind: ClassVar[str | None] = None

    alpha: float
    G: np.ndarray
    F: np.ndarray
    rho: float
    rho_relative: float
    target: TargetDesign
    integral: Any
    auto_rho: Any
    phi: Any
    parameters: Any
    sigma_S_over_phi: float
    score: Any
    warnings: tuple = ()
    notes: tuple = ()
    observer: Any = field(default=None, repr=False, metadata={"json": False})
    controller: Any = field(default=None, repr=False, metadata={"json": False})
    hyperplane: Any = field(default=None, repr=False, metadata={"json": False})
    state_scaling: np.ndarray = field(default_factory=lambda: np.zeros(0), repr=False)

    def summary(self) -> str:
        """A few lines: the choices, the score and the warnings."""
        lines = [f"alpha = {num(self.alpha)}, rho = {num(self.rho)} (relative {num(self.rho_relative)}), "
                 f"phi = {num(self.parameters.phi)}, K = {num(self.parameters.K)}; "
                 f"sigma_S / phi = {num(self.sigma_S_over_phi)}", self.auto_rho.message, self.score.summary()]
        return "\n".join(lines + [f"WARNING: {w}" for w in self.warnings])


def _target(plant: SampledPlant, disturbances: Any, target: Any, crossover: Any, q_scale: float, omega: Any):
    if target is not None:
        if crossover is not None:
            raise InputError("give target= or crossover=, not both")
        return target
    w = kalman_weights((plant.A, plant.B, plant.C), disturbances, ts=plant.ts)
    R = float(w.R[0, 0])
    if crossover is not None:
        return design_target(plant, method="crossover", crossover=crossover, G=w.G, Q=w.Q, R=R, omega=omega)
    return design_target(plant, G=w.G, Q=w.Q * as_positive(q_scale, "q_scale"), R=R, omega=omega)


def _map_target(t: TargetDesign, k: np.ndarray) -> TargetDesign:
    """The target filter in coordinates ``x' = k x`` (``k`` diagonal)."""
    return dataclasses.replace(t, H=t.H * k[:, None], M=np.asarray(t.M) * k[:, None],
                               P=np.asarray(t.P) * k[:, None] * k[None, :], G=t.G * k[:, None])


def _map_observer(od: Any, plant: SampledPlant, bal: Balanced) -> Any:
    """The observer designed on ``bal.plant`` as the same observer on ``plant`` (exact: powers of two)."""
    o = od.observer
    extra = o.m - plant.n
    H = bal.column_to_original(o.H, extra)
    if o.kind == "plant":
        obs = Observer.plant(plant.A, plant.B, plant.C, H)
    elif o.kind == "bias":
        obs = Observer.bias(plant.A, plant.B, plant.C, H)
    else:
        raise InputError(f"observer kind {o.kind!r} is not supported by the rules (plant or bias)")
    return ObserverDesign(obs, H, obs.poles, od.method)


def auto_design(plant: SampledPlant, disturbances: Any, *, alpha: float | str = "auto",
                members: Sequence[FamilyMember] = (), track_pitch: float | None = None,
                target: TargetDesign | None = None, crossover: float | None = None, q_scale: float = 1.0,
                integral: bool = True, integrator_ratio: float = DEFAULT_INTEGRATOR_RATIO,
                phi: float | None = None, layer_sigmas: float | None = None, probability: float | None = None,
                floors: MarginFloors = DEFAULT_FLOORS, tolerance_db: float = DEFAULT_TOLERANCE_DB,
                rule: str = "plateau", rho_range: tuple[float, float] = DEFAULT_RHO_RANGE, refine: int = 6,
                input_blocks: Sequence[Any] = (), output_blocks: Sequence[Any] = (), omega: Any = None,
                dt: float | None = None) -> RulesDesign:
    """Design a DVSC controller by the rules of issue 11 (module docstring).

    Parameters
    ----------
    plant : SampledPlant
        SISO design model.
    disturbances : disturbance models
        :mod:`dvsc.models.disturbances` (at least one random input and one random output/sensor disturbance).
    alpha : float or "auto"
        In (-1, 0); ``"auto"`` (default) tries :data:`AUTO_ALPHAS` in order (the
        thesis's -0.9 first) and takes the first with an admissible rho (stable
        with the floors on every plant); the others tried are in ``warnings``.
    members : sequence of FamilyMember
        The family: auto-rho admits only a rho stable with the floors on every member.
    track_pitch : float, optional
        Output units.
    target : TargetDesign, optional
    crossover : float, optional
        Target crossover (rad/s) instead of the noise statistics' own.
    q_scale : float
        Factor on the noise-derived ``Q``.
    integral : bool
        Integral action (bias augmentation); default on.
    integrator_ratio : float
    phi : float, optional
        A given boundary layer (then only checked); default ``"auto"``.
    layer_sigmas, probability : float, optional
        :func:`~dvsc.pipeline.rules.auto_phi` (default: the probability of a 4-sigma Gaussian layer).
    floors : MarginFloors
        Default GM >= 6 dB, PM >= 30 deg, peak ``|S|`` <= 6 dB; ``MarginFloors()`` asks stability only.
    tolerance_db, rule, refine
        As :func:`~dvsc.pipeline.autorho.auto_rho` (rule default ``"plateau"``).
    rho_range : (float, float)
        Relative ``(rho_min, rho_max)``.
    input_blocks, output_blocks : sequence of FixedBlock
        The controller's blocks.
    omega : array_like, optional
        Analysis grid of the target loop.
    dt : float, optional
        DVSC ``dt`` (default the sample time).

    Returns
    -------
    RulesDesign

    Raises
    ------
    InputError
        Bad arguments (both target and crossover, ...).
    InfeasibleError
        ``alpha`` outside (-1, 0).
    DesignError
        No rho gives an admissible design (the message names the limit).

    Examples
    --------
    >>> from dvsc.models.disturbances import force_noise, sensor_noise
    >>> from dvsc.pipeline.plant import plant_from_modes
    >>> p = plant_from_modes([(1.0, 0.0, 0.0)], ts=0.01)  # a double integrator
    >>> r = auto_design(p, [force_noise(1.0), sensor_noise(1e-2)], rho_range=(1e-2, 1e4), refine=1)
    >>> bool(r.score.feasible), round(r.phi.layer_sigmas, 9), r.integral.observer.observer.kind
    (True, 4.0, 'bias')
    """
    alphas = AUTO_ALPHAS if isinstance(alpha, str) and alpha == "auto" else (alpha,)
    if isinstance(alpha, str) and alpha != "auto":
        raise InputError(f"alpha must be a number in (-1, 0) or 'auto'; got {alpha!r}")
    for a in alphas:
        dvsc_parameters(alpha=a, dt=plant.ts if dt is None else dt, phi=1.0)  # alpha in (-1, 0) first
    bal = balance(plant)  # design in balanced coordinates (rules_scale); map back exactly at the end
    pb = bal.plant
    tg_b = _target(pb, disturbances, None if target is None else _map_target(target, 1.0 / bal.T), crossover,
                   q_scale, omega)
    ia_b = integral_action(pb, tg_b, ratio=integrator_ratio) if integral else None
    obs_b = ia_b.observer if ia_b is not None else design_observer(pb, tg_b)
    ev = LoopEvaluator(plant, disturbances, members, over="worst", floors=floors, track_pitch=track_pitch)
    blocks = {"input_blocks": tuple(input_blocks), "output_blocks": tuple(output_blocks)}
    diag = plant_diagnostics(plant)
    tried = []
    for alpha in alphas:
        cons = ServoFloorConstraint(ev, alpha, obs_b, model=pb, **blocks)
        ar = auto_rho(pb, tg_b, alpha, omega=omega, tolerance_db=tolerance_db, rho_min=rho_range[0],
                      rho_max=rho_range[1], refine=refine, rule=rule, constraints=[cons], diagnostics=diag,
                      rho_scale=bal.scales.rho_unit)
        if ar.rho is not None and ar.design is not None:
            break
        tried.append(f"alpha = {num(alpha)}: {ar.message}")
    else:
        raise DesignError("auto-rho found no admissible design: " + "; ".join(tried))
    hd = ar.design
    G, F = bal.row_to_original(hd.G), bal.row_to_original(hd.F)[None, :]
    tg = _map_target(tg_b, bal.T)
    obs = _map_observer(obs_b, plant, bal)
    ia = None if ia_b is None else dataclasses.replace(ia_b, observer=obs,
                                                       current_gain=bal.column_to_original(ia_b.current_gain, 1))
    if phi is None:
        pc = auto_phi(plant, G, alpha, obs, disturbances, dt=dt, layer_sigmas=layer_sigmas,
                      probability=probability, **blocks)
        params, chk, layer = pc.parameters, pc.check, pc
    else:
        params = dvsc_parameters(alpha=alpha, dt=plant.ts if dt is None else dt, phi=phi)
        k1 = implemented_controller((plant.A, plant.B, plant.C), G, K=params.K, phi=params.phi,
                                    observer=obs.observer, ts=plant.ts, **blocks)
        st = sliding_statistics(ev.loop(k1, 0))
        chk = layer = layer_check(params.phi, st)
    k = implemented_controller((plant.A, plant.B, plant.C), G, K=params.K, phi=params.phi, observer=obs.observer,
                               ts=plant.ts, reference="error", **blocks)
    score = ev.score(k, "DVSC (rules)", exact=True)
    warns = list(chk.warnings)
    if not ar.reached:
        warns.append(f"auto-rho: {ar.message}")
    if not score.feasible:
        warns.append(f"the design fails the margin floors on the exact check: {score.reason}")
    if tried:
        warns.append(f"alpha = \"auto\" took alpha = {num(alpha)}: no admissible rho for " + "; ".join(tried))
    notes = tuple(diag.notes) + ((f"integral action: bias pole at {num(ia.pole_rad_s)} rad/s (target crossover "
                                  f"{num(ia.crossover)} rad/s / {num(ia.ratio)})",) if ia is not None else ())
    return RulesDesign(float(alpha), G, F, float(ar.rho), float(ar.rho_relative), tg, ia, ar, layer, params,
                       float(chk.ratio), score, tuple(warns), notes, obs, k, hd, bal.T)
