"""Robust design rules: a DVSC design that meets the margin floors on every member of a production family.

The plain rules (:func:`dvsc.pipeline.rules_design.auto_design`) design on
the full resonant model; the observer-based controller then stabilizes the
lightly damped modes above crossover by their **phase**, and a few per cent
of frequency shift across a production family undoes it (on
``examples/resonant_drive.toml`` every member with modes shifted by +-5 % is
unstable, and no rho meets the floors on all 25 plants). :func:`robust_design`
stabilizes those modes by **gain**, as a PID + notch does, with automatic
choices only:

1. **design model**: the plant without its lightly damped modes above
   ``CUTOFF_RATIO`` x the crossover of the disturbance statistics' Kalman
   target (:func:`~dvsc.pipeline.robust_model.reduce_model`); each removed
   mode's frequency band over the family (:func:`~dvsc.pipeline.robust_model.mode_bands`). The lowest
   ``k`` of those modes may stay in the model (``keep_modes``, :data:`KEEP_MODES`: ``k = 0`` and ``1`` in the
   grid), the observer-based law then stabilizing them by phase: on the example drive the 3.1 kHz mode, at
   ~4x crossover, keeps its phase margin over the family's +-5 % and its notch (24-29 dB, 12-16 deg of
   phase at crossover) is saved; whichever the worst member's PES prefers, verified on every plant;
2. **automatic notches** in series with the controller output (the observer
   is fed the law's output, so the controller is exactly notches x law):
   wherever the loop gain at a removed mode's band exceeds the floors' limit
   on some member (:mod:`dvsc.pipeline.robust_notch`), the narrowest notch
   that meets it; sized with the most aggressive candidate of the grid and
   iterated with the design;
3. **the notches' phase lag in the design**: whole samples of extra input
   delay in the design model, ``round(-angle(N(w_c)) / (w_c ts))`` at the
   target crossover ``w_c``, and one sample either side
   (:func:`~dvsc.pipeline.robust_model.with_delays`);
4. **multi-model choice**: target weights (``Q`` of the Kalman weights x
   ``q_scales``), alpha, rho (relative, :mod:`dvsc.pipeline.rules_scale`)
   and the delay, chosen by the **worst member's** analytic 3-sigma PES
   subject to the floors on every plant (nominal and members): every
   candidate is scored first on the plant(s) that were worst for the first
   one (a lower bound of its worst-member PES), the rest lazily in ascending
   order of that bound; margins are screened, the choice verified exactly
   (:class:`~dvsc.pipeline.optimize_eval.LoopEvaluator`). Observers are
   designed once per (target, delay), hyperplanes once per (delay, alpha,
   rho);
5. the integral action (bias observer, :func:`~dvsc.pipeline.rules.integral_action`) on, off, or
   (``integral="auto"``, the default) both in the grid: on the example drive the bias pole's phase lag at
   crossover costs more PES than the integrator removes; ``phi`` from the noise on ``S``
   (:func:`~dvsc.pipeline.rules.phi_for_probability`) for the chosen candidate;
6. the observer form (``forms``) in the grid: the prediction observer (eq. 2.28) or the current
   estimator of the same gain (eq. 3.23, ``x_hat = xi + M (y - C xi)``: the estimate uses the sample
   just read, about one sample less lag at crossover); the notches are sized per form (the current
   form's direct feedthrough raises the controller's gain towards Nyquist). By default both are in the
   grid (:data:`DEFAULT_FORMS`) and the worst-member PES chooses; the simulator runs either form
   (``dvsc.simulate.Observer(form="current", M=...)``); the C export writes the prediction form only.
   On the example drive the current form wins by ~4 % of track of worst-member PES.

The controller is the DVSC law of eq. 2.33 on the design model with the chosen observer form and its
fixed blocks (:func:`dvsc.design.implemented.implemented_controller`, ``form=``,
``observer_input="law"``); in the prediction form, what ``dvsc.simulate`` runs and the C export writes.
"""

from __future__ import annotations

import math
import time
from collections.abc import Sequence
from dataclasses import dataclass, field
from typing import Any, ClassVar

import numpy as np

from .._format import num
from .._result import Result
from ..design import lqr_hyperplane
from ..design.implemented import implemented_controller, kalman_weights
from ..errors import DesignError, DvscError, InputError
from ..lti.freqresp import freqresp
from .family import FamilyMember, MarginFloors
from .optimize_eval import DEFAULT_FLOORS, ControllerScore, LoopEvaluator
from .plant import SampledPlant
from .robust_model import RemovedMode, block_phase, mode_bands, reduce_model, with_delays
from .robust_notch import NOTCH_MARGIN_DB, BandResponses, place_notches
from .hyperplanes import dvsc_parameters
from .rules import (DEFAULT_INTEGRATOR_RATIO, DEFAULT_LAYER_SIGMAS, PhiChoice, integral_action, layer_check,
                    phi_for_probability, probability_of_sigmas, sliding_statistics)
from .rules_scale import balance, plant_scales
from .scenarios import design_observer
from .target import design_target

__all__ = ["RobustDesign", "robust_design", "ROBUST_ALPHAS", "ROBUST_Q_SCALES", "ROBUST_RHOS", "ROBUST_FORMS",
           "DEFAULT_FORMS", "CUTOFF_RATIO", "KEEP_MODES", "DELAY_SPAN", "NOTCH_ROUNDS", "SUBSET_MEMBERS"]

#: Alphas of the robust grid: a sliding pole nearer z = 0 keeps the controller's gain flat towards Nyquist
#: (at -0.9 it rises by ~15 dB to Nyquist on the example drive, where the aliased modes sit).
ROBUST_ALPHAS = (-0.5, -0.3, -0.15)
#: Target weights: ``Q`` of the noise statistics x these (the gain-stabilized loop crosses lower than the
#: full-model Kalman filter; crossover grows about as ``q**0.24``).
ROBUST_Q_SCALES = (0.03, 0.06, 0.1, 0.2, 0.3)
#: Relative rhos (``rho_abs = rho_rel / g^2``).
ROBUST_RHOS = (1e4, 1e8)
#: Observer forms the grid can hold: prediction (eq. 2.28) and current estimator (eq. 3.23).
ROBUST_FORMS = ("prediction", "current")
#: The default: both forms, the worst member's PES choosing (module docstring, 6).
DEFAULT_FORMS = ROBUST_FORMS
#: Lightly damped modes above this x the full-model Kalman target's crossover leave the design model.
CUTOFF_RATIO = 1.25
#: Design models of the grid: the lowest this many lightly damped modes above the cutoff kept in the model.
KEEP_MODES = (0, 1)
#: Extra design delays tried: the rule's ``d0`` and this many samples either side.
DELAY_SPAN = 1
#: Notch placement rounds per target (design, check the bands, re-size, design again).
NOTCH_ROUNDS = 3
#: The lower bound of a candidate's worst-member PES is taken over this many plants (those worst for the first
#: candidate scored in full, the nominal one included). The bound only orders and prunes (the choice is the
#: same); on the example drive the worst plant (least gain, lowest modes, longest delay) is the same for
#: every candidate, and one plant prunes as well as four (48 of 332 candidates scored in full either way,
#: 106 against 146 CPU s).
SUBSET_MEMBERS = 1


@dataclass(frozen=True, repr=False)
class RobustDesign(Result):
    """The robust rules' choice (module docstring).

    Attributes
    ----------
    alpha, rho, rho_relative, q_scale : float
    integral_action : bool
        Whether the chosen candidate has the bias observer (integral action); with ``integral="auto"`` both
        structures are in the grid.
    form : str
        The observer form of the controller that runs: ``"prediction"`` (eq. 2.28) or ``"current"``
        (eq. 3.23, gain ``M`` of the target / bias observer; its prediction gain is ``A M``).
    delays : int
        Extra whole-sample input delays of the design model (the blocks' lag at crossover).
    kept_modes : int
        Lightly damped modes above the rule's cutoff kept in the design model (stabilized by phase).
    cutoff : float
        rad/s; the lightly damped modes above it are out of the design model.
    removed : tuple of RemovedMode
        With their family bands.
    notches : tuple of FixedBlock
        The automatic notches (in ``input_blocks``).
    input_blocks, output_blocks : tuple of FixedBlock
        All the controller's blocks (the user's and the notches).
    model : SampledPlant
        The controller's design model (balanced reduced model with the delays).
    G, F : ndarray
        Hyperplane row and equivalent feedback on ``model``.
    target : TargetDesign
    integral : IntegralAction or None
    observer : ObserverDesign
        The observer's design (prediction form; with ``form = "current"`` the controller runs its current
        estimator).
    hyperplane : HyperplaneDesign
    phi : PhiChoice
    parameters : DvscParameters
        ``alpha, dt, phi, K`` of the law that runs (``phi`` from the noise on ``S``).
    score : ControllerScore
        Exact margins and PES on the nominal plant and every member.
    candidates, evaluated : int
        Grid points designed; those scored on the whole family.
    notes, warnings : tuple of str
    cpu_s : float
    controller : ImplementedController
        What runs: regulation form (input ``y``), ``K`` and ``phi`` of ``parameters``, the blocks (not in
        ``to_dict``). Inside the boundary layer its loop is that of the ``phi = 1`` candidate that was scored.

    Examples
    --------
    >>> import dataclasses
    >>> [f.name for f in dataclasses.fields(RobustDesign)][:5]
    ['alpha', 'rho', 'rho_relative', 'q_scale', 'integral_action']
    """

    _plot_kind: ClassVar[str | None] = None

    alpha: float
    rho: float
    rho_relative: float
    q_scale: float
    integral_action: bool
    form: str
    delays: int
    kept_modes: int
    cutoff: float
    removed: tuple
    notches: tuple
    input_blocks: tuple
    output_blocks: tuple
    model: SampledPlant
    G: np.ndarray
    F: np.ndarray
    target: Any
    integral: Any
    observer: Any
    hyperplane: Any
    phi: Any
    parameters: Any
    score: ControllerScore
    candidates: int
    evaluated: int
    notes: tuple = ()
    warnings: tuple = ()
    cpu_s: float = 0.0
    controller: Any = field(default=None, repr=False, metadata={"json": False})

    def summary(self) -> str:
        """A few lines: the structure, the choice and the score."""
        kept = f", {self.kept_modes} kept" if self.kept_modes else ""
        lines = [f"robust rules: design model of {self.model.n} states{kept} ({len(self.removed)} modes above "
                 f"{num(self.cutoff / (2 * math.pi))} Hz left to gain stabilization), {len(self.notches)} automatic "
                 f"notch(es), {self.delays} extra design delay(s), integral action "
                 f"{'on' if self.integral_action else 'off'}, {self.form} observer; alpha = {num(self.alpha)}, rho "
                 f"relative {num(self.rho_relative)}, Q x {num(self.q_scale)}", self.score.summary()]
        return "\n".join(lines + [f"WARNING: {w}" for w in self.warnings])


class _Grid:
    """Design models, observers and hyperplanes of the grid, each designed once."""

    def __init__(self, reduced: SampledPlant, plant: SampledPlant, disturbances: Any, integral: bool, ratio: float,
                 omega: Any) -> None:
        self.reduced, self.integral, self.ratio, self.omega = reduced, integral, ratio, omega
        w = kalman_weights((plant.A, plant.B, plant.C), disturbances, ts=plant.ts)
        self.Q, self.R = w.Q, float(w.R[0, 0])
        self.rho_unit = plant_scales(plant).rho_unit
        self.models: dict[int, Any] = {}
        self.observers: dict[tuple[float, int], Any] = {}
        self.hyper: dict[tuple[int, float, float], Any] = {}

    def model(self, d: int) -> tuple[SampledPlant, np.ndarray]:
        """``(balanced design model with d extra delays, its process-noise column)``."""
        if d not in self.models:
            m = with_delays(self.reduced, d)
            g = np.zeros((m.n, 1))
            g[:self.reduced.n] = self.reduced.B
            bal = balance(m)
            self.models[d] = (bal.plant, g / bal.T[:, None])
        return self.models[d]

    def observer(self, q: float, d: int) -> tuple[Any, Any, Any]:
        """``(target, integral action or None, observer design)`` for target ``q`` on model ``d``."""
        if (q, d) not in self.observers:
            m, g = self.model(d)
            tg = design_target(m, G=g, Q=self.Q * q, R=self.R, omega=self.omega)
            ia = integral_action(m, tg, ratio=self.ratio) if self.integral else None
            self.observers[(q, d)] = (tg, ia, ia.observer if ia is not None else design_observer(m, tg))
        return self.observers[(q, d)]

    def hyperplane(self, d: int, a: float, r: float) -> Any:
        key = (d, a, r)
        if key not in self.hyper:
            m, _ = self.model(d)
            try:
                self.hyper[key] = lqr_hyperplane(m.A, m.B, r * self.rho_unit * (m.C.T @ m.C), a)
            except (DvscError, np.linalg.LinAlgError, ValueError):
                self.hyper[key] = None
        return self.hyper[key]

    def observer_kwargs(self, q: float, d: int, form: str) -> dict[str, Any]:
        """How :func:`implemented_controller` takes the observer of ``(q, d)`` in ``form``."""
        tg, ia, od = self.observer(q, d)
        if form == "prediction":
            return {"observer": od.observer}
        if ia is not None:
            return {"H": ia.current_gain, "form": "current", "augmentation": "bias"}
        return {"H": np.ravel(tg.M), "form": "current", "augmentation": "none"}

    def controller(self, q: float, d: int, a: float, r: float, blocks: tuple, out_blocks: tuple,
                   form: str = "prediction") -> Any:
        hd = self.hyperplane(d, a, r)
        if hd is None:
            return None
        m, _ = self.model(d)
        try:
            return implemented_controller((m.A, m.B, m.C), hd.G, K=1.0 - a, phi=1.0, ts=m.ts, input_blocks=blocks,
                                          output_blocks=out_blocks, observer_input="law",
                                          **self.observer_kwargs(q, d, form))
        except (DvscError, np.linalg.LinAlgError, ValueError):
            return None


def _response_of(controller: Any) -> Any:
    A, B, C, D = controller.y_to_u
    ts = controller.ts
    return lambda f: freqresp(A, B, C, D, 2 * math.pi * np.asarray(f, float), dt=ts)[:, 0, 0]


def _delay_rule(blocks: Sequence[Any], wc: float, ts: float) -> int:
    return max(0, int(round(-block_phase(blocks, wc) / (wc * ts))))


def _structure(grid: _Grid, bands: BandResponses | None, q: float, a: float, r: float, wc: float, user_in: tuple,
               user_out: tuple, floors: MarginFloors, margin_db: float, form: str) -> tuple[tuple, int]:
    """``(automatic notches, extra delays)`` of one candidate: design, check the bands, re-size, design again."""
    ts = grid.reduced.ts
    notch_set: dict[int, Any] = {}
    d0 = _delay_rule(user_in, wc, ts)
    for _ in range(NOTCH_ROUNDS):
        k = grid.controller(q, d0, a, r, user_in, user_out, form)
        if k is None or bands is None:
            break
        new, _ = place_notches(_response_of(k), bands, notch_set, floors, margin_db=margin_db)
        if new.keys() == notch_set.keys() and all(new[i] is notch_set[i] for i in new):
            break
        notch_set = new
        d0 = _delay_rule(user_in + tuple(notch_set.values()), wc, ts)
    return tuple(notch_set[i] for i in sorted(notch_set)), d0


def _check_grid(alphas: Sequence[float], q_scales: Sequence[float], rhos: Sequence[float],
                integral: bool | str, forms: Sequence[str]) -> tuple[list, list, list, tuple, tuple]:
    al, qs, rs = [float(a) for a in alphas], [float(q) for q in q_scales], [float(r) for r in rhos]
    if not (al and qs and rs):
        raise InputError("alphas, q_scales and rhos must each hold at least one value")
    bad = [a for a in al if not -1.0 < a < 0.0]
    if bad:
        raise InputError(f"alphas must lie in (-1, 0) (eqs. 2.45-2.46); got {bad}")
    if any(not q > 0 for q in qs) or any(not r > 0 for r in rs):
        raise InputError("q_scales and rhos must be > 0")
    if integral == "auto":
        ias: tuple = (True, False)
    elif isinstance(integral, (bool, np.bool_)):
        ias = (bool(integral),)
    else:
        raise InputError(f"integral must be True, False or 'auto'; got {integral!r}")
    fs = (forms,) if isinstance(forms, str) else tuple(dict.fromkeys(forms))
    if not fs or any(f not in ROBUST_FORMS for f in fs):
        raise InputError(f"forms must be a non-empty sequence of 'prediction' / 'current'; got {forms!r}")
    return al, qs, rs, ias, fs


def _cutoff(plant: SampledPlant, disturbances: Any, omega: Any) -> float:
    """:data:`CUTOFF_RATIO` x the crossover of the full model's Kalman target of the disturbance statistics."""
    w = kalman_weights((plant.A, plant.B, plant.C), disturbances, ts=plant.ts)
    bal = balance(plant)
    full = design_target(bal.plant, G=w.G / bal.T[:, None], Q=w.Q, R=float(w.R[0, 0]), omega=omega)
    if full.crossover is None:
        raise DesignError("the disturbance statistics' target loop has no crossover: give cutoff=")
    return CUTOFF_RATIO * float(full.crossover)


def _design_models(plant: SampledPlant, cutoff: float, keeps: Sequence[int], plants: list) -> dict[int, tuple]:
    """``{kept: (cutoff, design model, removed modes with bands, BandResponses or None)}`` (module docstring, 1).

    ``kept`` of the lowest modes above ``cutoff`` stay in the model: the cutoff moves to the geometric middle
    of the last one kept and the next (a count that would keep every mode is left out).
    """
    out: dict[int, tuple] = {}
    removed0 = reduce_model(plant, cutoff)[1]
    for k in keeps:
        if k and k >= len(removed0):
            continue
        c = cutoff if k == 0 else 2 * math.pi * math.sqrt(removed0[k - 1].frequency_hz * removed0[k].frequency_hz)
        red, removed = reduce_model(plant, c)
        removed = mode_bands(removed, plants)
        out[k] = (c, red, removed, BandResponses(plants, removed) if removed else None)
    return out


def robust_design(plant: SampledPlant, disturbances: Any, *, members: Sequence[FamilyMember] = (),
                  track_pitch: float | None = None, floors: MarginFloors = DEFAULT_FLOORS,
                  alphas: Sequence[float] = ROBUST_ALPHAS, q_scales: Sequence[float] = ROBUST_Q_SCALES,
                  rhos: Sequence[float] = ROBUST_RHOS, forms: Sequence[str] = DEFAULT_FORMS,
                  cutoff: float | None = None, keep_modes: Sequence[int] = KEEP_MODES, integral: bool | str = "auto",
                  integrator_ratio: float = DEFAULT_INTEGRATOR_RATIO, notch_margin_db: float = NOTCH_MARGIN_DB,
                  input_blocks: Sequence[Any] = (), output_blocks: Sequence[Any] = (), omega: Any = None
                  ) -> RobustDesign:
    """The gain-stabilizing DVSC design of least worst-member 3-sigma PES under the floors (module docstring).

    Parameters
    ----------
    plant : SampledPlant
        The nominal plant (SISO, strictly proper).
    disturbances : disturbance models
        At least one random input and one random output/sensor disturbance.
    members : sequence of FamilyMember
        The family; the nominal plant is always scored.
    track_pitch : float, optional
    floors : MarginFloors
        On every plant (default GM >= 6 dB, PM >= 30 deg, peak ``|S|`` <= 6 dB).
    alphas, q_scales, rhos : sequence of float
        The grid (:data:`ROBUST_ALPHAS`, :data:`ROBUST_Q_SCALES`, :data:`ROBUST_RHOS`).
    forms : sequence of {"prediction", "current"}
        Observer forms of the grid (default :data:`DEFAULT_FORMS`: both, the worst-member PES choosing;
        ``("prediction",)`` for the form the C export writes).
    cutoff : float, optional
        rad/s (default :data:`CUTOFF_RATIO` x the full-model Kalman target's crossover).
    keep_modes : sequence of int
        Design models of the grid: the lowest this many lightly damped modes above ``cutoff`` kept in the
        model (:data:`KEEP_MODES`; module docstring, 1).
    integral : bool or "auto"
        Integral action (bias observer); ``"auto"`` puts both structures in the grid and lets the
        worst-member PES choose.
    integrator_ratio : float
    notch_margin_db : float
        Below the floors' loop-gain limit at a removed mode.
    input_blocks, output_blocks : sequence of FixedBlock
        The user's controller blocks (kept; the notches follow the input blocks).
    omega : array_like, optional
        Target-filter analysis grid.

    Returns
    -------
    RobustDesign

    Raises
    ------
    InputError
        Empty grids, alphas outside (-1, 0), a bad ``integral``, ``forms`` or ``keep_modes``, bad disturbances.
    DesignError
        No candidate is stable with the floors on every plant (the message gives the best one's figures).

    Examples
    --------
    >>> from dvsc.models.disturbances import force_noise, sensor_noise
    >>> from dvsc.pipeline.plant import plant_from_modes
    >>> p = plant_from_modes([(1e9, 0.0, 0.0), (2e8, 6000.0, 0.02)], ts=25e-6, input_delay=0.3)
    >>> r = robust_design(p, [force_noise(1e-4), sensor_noise(1e-3)], alphas=[-0.3], q_scales=[0.1],
    ...                   rhos=[1e4], integral=False, forms=["current"])
    >>> r.model.n < p.n, r.score.feasible, len(r.removed), r.controller.observer.form
    (True, True, 1, 'current')
    """
    t0 = time.process_time()
    al, qs, rs, ias, fs = _check_grid(alphas, q_scales, rhos, integral, forms)
    keeps = sorted({int(k) for k in keep_modes})
    if not keeps or keeps[0] < 0 or any(int(k) != k for k in keep_modes):
        raise InputError(f"keep_modes must be a non-empty sequence of integers >= 0; got {list(keep_modes)!r}")
    ev = LoopEvaluator(plant, disturbances, members, over="worst", floors=floors, track_pitch=track_pitch)
    ts = plant.ts
    notes: list[str] = []
    cutoff = _cutoff(plant, ev.disturbances, omega) if cutoff is None else float(cutoff)
    plants = [p for _, p in ev.plants]
    models = _design_models(plant, cutoff, keeps, plants)
    grids = {(kk, ia): _Grid(red, plant, ev.disturbances, ia, integrator_ratio, omega)
             for kk, (_, red, _, _) in models.items() for ia in ias}
    user_in, user_out = tuple(input_blocks), tuple(output_blocks)
    structures: dict[tuple, tuple[tuple, int]] = {}
    for (kk, ia), grid in grids.items():
        bands = models[kk][3]
        for q in qs:
            tg0 = grid.observer(q, 0)[0]
            if tg0.crossover is None:
                continue
            wc = float(tg0.crossover)
            for f in fs:
                for a in al:
                    for r in rs:
                        structures[(kk, ia, f, q, a, r)] = _structure(grid, bands, q, a, r, wc, user_in, user_out,
                                                                      floors, notch_margin_db, f)
    if not structures:
        raise DesignError("robust rules: no target weight gives a target loop with a crossover")
    ctrl: dict[tuple, Any] = {}
    for (kk, ia, f, q, a, r), (nb, d0) in structures.items():
        for d in range(max(0, d0 - DELAY_SPAN), d0 + DELAY_SPAN + 1):
            k = grids[(kk, ia)].controller(q, d, a, r, user_in + nb, user_out, f)
            if k is not None:
                ctrl[(kk, ia, f, q, d, a, r)] = k
    if not ctrl:
        raise DesignError("robust rules: no candidate of the grid could be designed")
    best, full_pes, tried = _choose(ev, ctrl)
    if best is None:
        near = min(tried, key=lambda t: t[1].worst_pes, default=None)
        why = "" if near is None else (
            f"; the least worst-member PES screened ({num(near[1].worst_pes)}, {near[0][0]} mode(s) kept, integral "
            f"{'on' if near[0][1] else 'off'}, {near[0][2]} observer, q x {num(near[0][3])}, {near[0][4]} delay(s), "
            f"alpha {num(near[0][5])}, rho {num(near[0][6])}) fails: {near[1].reason}")
        raise DesignError(f"robust rules: no candidate of {len(ctrl)} meets the floors on every plant "
                          f"({len(ev.plants)} plants){why}")
    key, best_score = best
    kk, ia, form, q, d, a, r = key
    grid = grids[(kk, ia)]
    notches = structures[(kk, ia, form, q, a, r)][0]
    cutoff, red, removed, _ = models[kk]
    notes.append(f"design model: {red.n} of {plant.n} states"
                 + (f" ({kk} lightly damped mode(s) above the rule's cutoff kept, stabilized by phase)" if kk else "")
                 + f"; {len(removed)} lightly damped mode(s) above {num(cutoff / (2 * math.pi))} Hz left to gain "
                 "stabilization" + (": " if removed else "")
                 + ", ".join(f"{m.frequency_hz:.0f} Hz (family {m.band_hz[0]:.0f}-{m.band_hz[1]:.0f})"
                             for m in removed))
    m, _ = grid.model(d)
    tg, iad, od = grid.observer(q, d)
    hd = grid.hyperplane(d, a, r)
    st = sliding_statistics(ev.loop(ctrl[key], 0))
    req = probability_of_sigmas(DEFAULT_LAYER_SIGMAS)
    phi = phi_for_probability(req, st)
    params = dvsc_parameters(alpha=a, dt=ts, phi=phi)
    pc = PhiChoice(phi, params, st, layer_check(phi, st, required=req), "probability", phi / st.sigma_S)
    k = implemented_controller((m.A, m.B, m.C), hd.G, K=params.K, phi=params.phi, ts=m.ts,
                               input_blocks=user_in + notches, output_blocks=user_out, observer_input="law",
                               name="DVSC (robust rules)", **grid.observer_kwargs(q, d, form))
    notes += [f"notch: {b.name} at {b.parameters['center_hz']:.0f} Hz, {b.parameters['depth_db']:.1f} dB, "
              f"{b.parameters['width_hz']:.0f} Hz wide" for b in notches]
    notes.append(f"{len(ctrl)} candidates, {len(full_pes)} scored on all {len(ev.plants)} plants, "
                 f"{len(tried)} screened")
    return RobustDesign(a, r * grid.rho_unit, r, q, ia, form, d, kk, cutoff, removed, notches, user_in + notches,
                        user_out, m, np.ravel(hd.G), np.ravel(hd.F)[None, :], tg, iad, od, hd, pc, params, best_score,
                        len(ctrl), len(full_pes), tuple(notes), tuple(pc.check.warnings), time.process_time() - t0, k)


def _choose(ev: LoopEvaluator, ctrl: dict) -> tuple[Any, dict, list]:
    """The candidate of least worst-member PES meeting the floors (exactly) on every plant (module docstring, 4).

    Returns ``((key, exact score) or None, fully scored PES by key, screened (key, score))``.
    """
    full_pes: dict[tuple, tuple] = {}

    def full(key: tuple) -> tuple:
        if key not in full_pes:
            full_pes[key] = ev.members(ctrl[key], margins_how=None)
        return full_pes[key]

    ms0 = full(next(iter(ctrl)))
    order = np.argsort([-m.three_sigma if math.isfinite(m.three_sigma) else -math.inf for m in ms0])
    subset = tuple(int(i) for i in order[:max(1, SUBSET_MEMBERS)])
    bound = {}
    for key, k in ctrl.items():
        ms = full_pes[key] if key in full_pes else ev.members(k, margins_how=None, which=subset)
        bound[key] = max(m.three_sigma for m in ms)
    best, best_val, tried = None, math.inf, []
    for key in sorted(bound, key=lambda kk: bound[kk]):
        # the bound never exceeds the worst-member PES: past best_val no candidate can win
        if not math.isfinite(bound[key]) or bound[key] >= best_val:
            break
        worst = max(m.three_sigma for m in full(key))
        if not math.isfinite(worst) or worst >= best_val:
            continue
        s = ev.combine("DVSC (robust rules)", ev.members(ctrl[key], margins_how="screen"))
        tried.append((key, s))
        if not s.feasible:
            continue
        ex = ev.score(ctrl[key], "DVSC (robust rules)", exact=True)
        if ex.feasible:
            best, best_val = (key, ex), worst
    return best, full_pes, tried
