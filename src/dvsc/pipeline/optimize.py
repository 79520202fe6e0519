"""A hyperplane that minimizes PES (issue 11.5): search alpha, rho and the target weights.

Beyond the thesis's recipe (alpha fixed, rho until the loop is recovered),
:func:`pes_search` looks for the DVSC design of least analytic 3-sigma PES
(:mod:`dvsc.pipeline.optimize_eval`: nominal, worst or mean over a family)
subject to margin floors (default GM >= 6 dB, PM >= 30 deg, peak ``|S|`` <=
6 dB) on the implemented loop, observer and integral action included.

Grid: ``alphas`` x ``rhos`` (relative to the plant's gain scale,
:mod:`dvsc.pipeline.rules_scale`) x target filters (the Kalman weights of
the disturbance statistics scaled by ``q_scales``, or given ``crossovers``).
What is reused across the grid:

* the hyperplane ``G`` depends on ``(alpha, rho)`` only (not on the target):
  each is designed once, warm-started from its neighbour
  (:func:`dvsc.design.lqr_hyperplane` ``start=``: the dual multiplier and
  the Riccati solution of the previous rho, or of the previous alpha's
  first rho), and reused for every target;
* each target filter and its observer (with the integral action of
  :func:`dvsc.pipeline.rules.integral_action`) is designed once and reused
  for every hyperplane;
* the disturbance models are sampled once (their discrete models are cached);
* everything is designed in balanced state coordinates
  (:func:`dvsc.pipeline.rules_scale.balance`), so no unit choice makes a
  Riccati equation uncertifiable; the best design's ``G``/``F`` are mapped
  back to the plant's coordinates.

Every grid point gets its criterion (a Lyapunov solve per plant, ~4 ms on a
32-state loop); margins are **screened lazily** in ascending criterion order
until a design meets the floors on every covered plant, and the choice is
then **verified exactly** (:func:`dvsc.analysis.servo.loop_margins`); a
design that fails the exact check is passed over. ``refine`` rounds then try
the midpoints between the best point and its neighbours in alpha and in
``log rho``. A ``seed`` design (the plain qLTR design of the same target)
is scored as a candidate, so the result is never worse than it.
"""

from __future__ import annotations

import dataclasses
import math
import time
from collections.abc import Sequence
from typing import Any

import numpy as np

from .._validate import as_positive
from ..design import lqr_hyperplane
from ..design.implemented import implemented_controller, kalman_weights
from ..errors import DvscError, InputError
from .family import FamilyMember, MarginFloors
from .lqg import lqg_search
from .optimize_eval import DEFAULT_FLOORS, ControllerScore, LoopEvaluator
from .optimize_result import PesSearchResult, SearchPoint
from .plant import SampledPlant
from .hyperplanes import dvsc_parameters
from .rules import (DEFAULT_INTEGRATOR_RATIO, DEFAULT_LAYER_SIGMAS, PhiChoice, auto_phi, integral_action, layer_check,
                    phi_for_probability, probability_of_sigmas, sliding_statistics)
from .rules_scale import Balanced, balance
from .scenarios import design_observer
from .target import TargetDesign, design_target

__all__ = ["pes_search", "DEFAULT_ALPHAS", "DEFAULT_RHOS", "DEFAULT_LQG_RHOS"]

#: Default alpha grid: the admissible range (-1, 0) of eqs. 2.45-2.46, denser near -1 (the thesis's -0.92).
DEFAULT_ALPHAS = (-0.95, -0.9, -0.8, -0.65, -0.5, -0.35, -0.2)
#: Default relative rho grid: every second decade from 1 (the LQR weight balanced at the plant's gain) to 1e12.
DEFAULT_RHOS = tuple(10.0**k for k in range(0, 13, 2))
#: Default relative LQR weights of the LQG comparison.
DEFAULT_LQG_RHOS = tuple(10.0**k for k in range(0, 9, 2))


class _Target:
    """One target filter with its observer and observer form (designed once, reused for every hyperplane)."""

    def __init__(self, label: str, target: TargetDesign, observer: Any, q_scale: float | None, form: str,
                 current_gain: np.ndarray, augmentation: str) -> None:
        self.label, self.target, self.observer, self.q_scale = label, target, observer, q_scale
        self.form, self.current_gain, self.augmentation = form, current_gain, augmentation

    def controller_kwargs(self) -> dict[str, Any]:
        """How :func:`implemented_controller` takes this observer."""
        if self.form == "prediction":
            return {"observer": self.observer.observer}
        return {"H": self.current_gain, "form": "current", "augmentation": self.augmentation}


def _targets(plant: SampledPlant, disturbances: Any, q_scales: Sequence[float] | None, crossovers: Any,
             targets: Any, omega: Any, integral: bool, ratio: float, forms: Sequence[str]) -> list[_Target]:
    out: list[tuple[str, TargetDesign, float | None]] = []
    if targets is not None:
        out += [(f"target {i}", t, None) for i, t in enumerate(targets)]
    if crossovers is not None or q_scales is not None or targets is None:
        w = kalman_weights((plant.A, plant.B, plant.C), disturbances, ts=plant.ts)
        R = float(w.R[0, 0])
        for s in (q_scales if q_scales is not None else ((1.0,) if crossovers is None else ())):
            s = as_positive(s, "q_scale")
            out.append((f"noise weights x {s:g}", design_target(plant, G=w.G, Q=w.Q * s, R=R, omega=omega), s))
        for c in (crossovers or ()):
            t = design_target(plant, method="crossover", crossover=as_positive(c, "crossover"), G=w.G, Q=w.Q, R=R,
                              omega=omega)
            out.append((f"crossover {c:g} rad/s", t, None))
    res = []
    for label, t, s in out:
        if integral:
            ia = integral_action(plant, t, ratio=ratio)
            obs, M, aug = ia.observer, ia.current_gain, "bias"
        else:
            obs, M, aug = design_observer(plant, t), np.ravel(t.M), "none"
        for f in forms:
            res.append(_Target(label if f == "prediction" else f"{label}, current observer", t, obs, s, f, M, aug))
    return res


class _Designs:
    """Hyperplanes by (alpha, rho_rel), warm-started from the nearest one already designed."""

    def __init__(self, plant: SampledPlant, rho_unit: float) -> None:
        self.plant, self.unit = plant, rho_unit
        self.CtC = plant.C.T @ plant.C
        self.done: dict[tuple[float, float], Any] = {}
        self.failed: dict[tuple[float, float], str] = {}

    def __call__(self, alpha: float, rho: float) -> Any:
        key = (float(alpha), float(rho))
        if key in self.done or key in self.failed:
            return self.done.get(key)
        near = min(self.done, key=lambda k: (abs(k[0] - alpha), abs(math.log10(k[1] / rho))), default=None)
        args = (self.plant.A, self.plant.B, rho * self.unit * self.CtC, alpha)
        try:
            try:
                d = lqr_hyperplane(*args, start=self.done[near]) if near is not None else lqr_hyperplane(*args)
            except (DvscError, np.linalg.LinAlgError, ValueError):
                if near is None:
                    raise
                d = lqr_hyperplane(*args)  # a warm start never decides whether a design exists
        except (DvscError, np.linalg.LinAlgError, ValueError) as exc:
            self.failed[key] = f"{type(exc).__name__}: {str(exc).splitlines()[0][:200]}"
            return None
        self.done[key] = d
        return d


class _Search:
    def __init__(self, ev: LoopEvaluator, targets: list[_Target], designs: _Designs, opts: dict[str, Any],
                 model: SampledPlant) -> None:
        self.ev, self.targets, self.designs, self.opts, self.model = ev, targets, designs, opts, model
        self.points: dict[tuple[int, float, float], SearchPoint] = {}
        self.controllers: dict[tuple[int, float, float], Any] = {}
        self.scores: dict[tuple[int, float, float], ControllerScore] = {}

    def controller(self, key: tuple[int, float, float]) -> Any:
        t, a, r = key
        d = self.designs(a, r)
        if d is None:
            return None
        p = self.model
        try:
            return implemented_controller((p.A, p.B, p.C), d.G, K=1.0 - a, phi=1.0, ts=p.ts,
                                          **self.targets[t].controller_kwargs(), **self.opts)
        except (DvscError, ValueError) as exc:
            self.designs.failed[(a, r)] = f"{type(exc).__name__}: {str(exc).splitlines()[0][:200]}"
            return None

    def point(self, key: tuple[int, float, float]) -> SearchPoint:
        if key in self.points:
            return self.points[key]
        t, a, r = key
        k = self.controller(key)
        if k is None:
            pt = SearchPoint(t, a, r, r * self.designs.unit, math.inf, None, None, math.inf, math.inf, math.inf,
                             self.designs.failed.get((a, r)))
        else:
            self.controllers[key] = k
            ms = self.ev.members(k, margins_how=None, which=self.ev.covered)
            s = self.ev.combine("DVSC", ms)
            pt = SearchPoint(t, a, r, r * self.designs.unit, s.criterion, None, None, ms[0].three_sigma,
                             s.worst_pes, s.mean_pes, None)
        self.points[key] = pt
        return pt

    def screen(self, key: tuple[int, float, float]) -> SearchPoint:
        pt = self.point(key)
        if pt.feasible is not None or key not in self.controllers or not math.isfinite(pt.criterion):
            if pt.feasible is None and not math.isfinite(pt.criterion):
                pt = self.points[key] = _with(pt, False, "unstable on a covered plant" if pt.failure is None
                                              else pt.failure)
            return self.points[key]
        s = self.ev.combine("DVSC", self.ev.members(self.controllers[key], margins_how="screen",
                                                     which=self.ev.covered))
        self.points[key] = _with(pt, s.feasible, s.reason)
        return self.points[key]

    def exact(self, key: tuple[int, float, float]) -> ControllerScore:
        if key not in self.scores:
            self.scores[key] = self.ev.score(self.controllers[key], "DVSC (PES-optimal)", exact=True)
        return self.scores[key]

    def screened_best(self, keys: Sequence[tuple[int, float, float]]) -> tuple[int, float, float] | None:
        """The key of least criterion whose screened margins meet the floors (no exact check: the trade-off)."""
        for key in sorted(keys, key=lambda k: self.point(k).criterion):
            if not math.isfinite(self.point(key).criterion):
                break
            if self.screen(key).feasible:
                return key
        return None

    def best(self, keys: Sequence[tuple[int, float, float]]) -> tuple[int, float, float] | None:
        """The key of least criterion that meets the floors, screened then exact."""
        for key in sorted(keys, key=lambda k: self.point(k).criterion):
            if not math.isfinite(self.point(key).criterion):
                break
            if self.screen(key).feasible:
                ex = self.exact(key)
                if ex.feasible:
                    return key
                self.points[key] = _with(self.points[key], False, f"exact check: {ex.reason}")
        return None


def _with(pt: SearchPoint, feasible: bool, reason: str | None) -> SearchPoint:
    return dataclasses.replace(pt, feasible=bool(feasible), reason=reason)


def _refine(search: _Search, best: tuple[int, float, float], alphas: list[float], rhos: list[float],
            rounds: int) -> tuple[int, float, float]:
    for _ in range(rounds):
        t, a, r = best
        ia = sorted(set(alphas) | {a})
        ir = sorted(set(rhos) | {r})
        cand = []
        j = ia.index(a)
        cand += [(t, 0.5 * (a + ia[j - 1]), r)] if j > 0 else []
        cand += [(t, 0.5 * (a + ia[j + 1]), r)] if j + 1 < len(ia) else []
        k = ir.index(r)
        cand += [(t, a, math.sqrt(r * ir[k - 1]))] if k > 0 else []
        cand += [(t, a, math.sqrt(r * ir[k + 1]))] if k + 1 < len(ir) else []
        alphas += [c[1] for c in cand]
        rhos += [c[2] for c in cand]
        new = search.best([best, *cand])
        if new is None or new == best:
            break
        best = new
    return best


def pes_search(plant: SampledPlant, disturbances: Any, *, members: Sequence[FamilyMember] = (),
               alphas: Sequence[float] = DEFAULT_ALPHAS, rhos: Sequence[float] = DEFAULT_RHOS,
               q_scales: Sequence[float] | None = None, crossovers: Sequence[float] | None = None,
               targets: Sequence[TargetDesign] | None = None, over: str = "worst",
               floors: MarginFloors = DEFAULT_FLOORS, track_pitch: float | None = None, output: str = "pes",
               integral: bool = True, integrator_ratio: float = DEFAULT_INTEGRATOR_RATIO,
               input_blocks: Sequence[Any] = (), output_blocks: Sequence[Any] = (), loop_input_blocks: Any = (),
               loop_output_blocks: Any = (), seed: tuple[float, float] | None = None, refine: int = 2,
               baseline: Any = None, lqg: bool = True, lqg_rhos: Sequence[float] = DEFAULT_LQG_RHOS,
               forms: Sequence[str] = ("prediction",), omega: Any = None) -> PesSearchResult:
    """Search alpha, rho and the target weights for the least analytic 3-sigma PES (module docstring).

    Parameters
    ----------
    plant : SampledPlant
        The design model (SISO).
    disturbances : disturbance models
        RRO, NRRO, sensor and force noise (:mod:`dvsc.models.disturbances`).
    members : sequence of FamilyMember
        The family (the nominal plant is always scored as ``"nominal"``).
    alphas : sequence of float
        In (-1, 0).
    rhos : sequence of float
        qLTR weights relative to the plant's gain scale (``Qd = rho_rel C'C / g^2``).
    q_scales : sequence of float, optional
        Target filters: the Kalman weights of the disturbances with ``Q`` scaled (default ``(1,)``).
    crossovers : sequence of float, optional
        Target filters of these crossovers (rad/s; slower: a bisection each).
    targets : sequence of TargetDesign, optional
        Given target filters.
    over : {"nominal", "worst", "mean"}
    floors : MarginFloors
        Default :data:`~dvsc.pipeline.optimize_eval.DEFAULT_FLOORS`.
    track_pitch : float, optional
        Output units (PES is then also in % of track pitch).
    output : {"pes", "off_track"}
    integral : bool
        Integral action (bias observer, :func:`~dvsc.pipeline.rules.integral_action`; default on).
    integrator_ratio : float
    input_blocks, output_blocks : sequence of FixedBlock
        Blocks of the DVSC controller.
    loop_input_blocks, loop_output_blocks : sequence of FixedBlock
        Blocks of the loop outside the controller.
    seed : (alpha, rho_rel), optional
        A design scored as a candidate with the first target (e.g. the plain qLTR design).
    refine : int
        Refinement rounds around the best grid point.
    baseline : controller, optional
        Scored alike for comparison (e.g. the PID + notch of the drive).
    lqg : bool
        Compare with the plain LQG controller (:mod:`dvsc.pipeline.lqg`, both forms).
    lqg_rhos : sequence of float
        Its relative weights (with every ``q_scale``).
    forms : sequence of {"prediction", "current"}
        Observer forms searched: the prediction observer of eq. 2.28 (what
        :mod:`dvsc.simulate` runs; default) and/or the current estimator of
        eq. 3.23 (the same filter using ``y(k)`` at once: one sample less of
        information delay). Each form is a further "target" of the grid.
    omega : array_like, optional
        Target-filter analysis grid.

    Returns
    -------
    PesSearchResult

    Raises
    ------
    InputError
        Empty grids, alphas outside (-1, 0), a bad ``over``, no random disturbance.

    Examples
    --------
    >>> from dvsc.models.disturbances import force_noise, sensor_noise
    >>> from dvsc.pipeline.plant import plant_from_modes
    >>> p = plant_from_modes([(1.0, 0.0, 0.0)], ts=0.01, input_delay=0.2)
    >>> r = pes_search(p, [force_noise(1.0), sensor_noise(1e-2)], alphas=[-0.8, -0.5], rhos=[1e2, 1e4],
    ...                refine=0, lqg=False)
    >>> r.best.alpha in (-0.8, -0.5), bool(r.best_score.feasible)
    (True, True)
    """
    t0 = time.process_time()
    al = [float(a) for a in alphas]
    rs = [as_positive(r, "rho") for r in rhos]
    if not al or not rs:
        raise InputError("alphas and rhos must each hold at least one value")
    bad = [a for a in al if not -1.0 < a < 0.0]
    if bad:
        raise InputError(f"alphas must lie in (-1, 0) (eqs. 2.45-2.46: gamma > 0 and epsilon > 0); got {bad}")
    ev = LoopEvaluator(plant, disturbances, members, over=over, floors=floors, track_pitch=track_pitch,
                       output=output, input_blocks=loop_input_blocks, output_blocks=loop_output_blocks)
    bal = balance(plant)  # designs in balanced coordinates (rules_scale); the loops close around the plants as given
    scales = bal.scales
    given = None if targets is None else [_to_balanced(t, bal) for t in targets]
    bad_f = [f for f in forms if f not in ("prediction", "current")]
    if bad_f or not forms:
        raise InputError(f"forms must be a non-empty sequence of 'prediction' / 'current'; got {list(forms)!r}")
    tg = _targets(bal.plant, ev.disturbances, q_scales, crossovers, given, omega, integral, integrator_ratio,
                  tuple(forms))
    search = _Search(ev, tg, _Designs(bal.plant, scales.rho_unit),
                     {"input_blocks": tuple(input_blocks), "output_blocks": tuple(output_blocks)}, bal.plant)
    grid = [(t, a, r) for t in range(len(tg)) for a in al for r in rs]
    for key in grid:
        search.point(key)
    keys = list(grid)
    seed_key = None
    if seed is not None:
        seed_key = (0, float(seed[0]), float(seed[1]))
        search.point(seed_key)
        keys.append(seed_key)
    best = search.best(keys)
    if best is not None and refine:
        best = _refine(search, best, list(al), list(rs), int(refine))
    seed_score = search.exact(seed_key) if seed_key is not None and seed_key in search.controllers else None
    for a in al:  # the trade-off curves: the best screened-feasible point of every alpha and of every rho
        search.screened_best([k for k in grid if k[1] == a])
    for r in rs:
        search.screened_best([k for k in grid if k[2] == r])
    per_form = []
    if len(forms) > 1:  # the best of each observer form: what the prediction observer's information delay costs
        for f in forms:
            k = search.best([q for q in search.points if tg[q[0]].form == f])
            if k is not None:
                per_form.append((f, search.points[k], search.exact(k)))
    stable = min((k for k, q in search.points.items() if math.isfinite(q.criterion)),
                 key=lambda k: search.points[k].criterion, default=None)
    if stable is not None:
        search.screen(stable)
    phi = None
    if best is not None:
        d = search.designs(best[1], best[2])
        try:
            if tg[best[0]].form == "prediction":
                phi = auto_phi(bal.plant, d.G, best[1], tg[best[0]].observer, ev.disturbances,
                               input_blocks=input_blocks, output_blocks=output_blocks)
            else:
                phi = _phi_of(search.controllers[best], ev, best[1])
        except DvscError:
            phi = None
    lq = ()
    if lqg:
        qs = [t.q_scale for t in tg if t.q_scale is not None] or [1.0]
        lq = tuple(lqg_search(ev, ev.disturbances, lqg_rhos, form=f, q_scales=qs) for f in ("prediction", "current"))
    base = None if baseline is None else ev.score(baseline, getattr(baseline, "name", "baseline"), exact=True)
    return PesSearchResult.build(search, grid, al, rs, tg, best, seed_key, seed_score, phi, lq, base, ev, bal,
                                 time.process_time() - t0, stable, tuple(per_form))


def _phi_of(controller: Any, ev: LoopEvaluator, alpha: float) -> Any:
    """``phi`` for the default probability, any implemented controller (its loop inside the layer has no phi)."""
    st = sliding_statistics(ev.loop(controller, 0))
    req = probability_of_sigmas(DEFAULT_LAYER_SIGMAS)
    phi = phi_for_probability(req, st)
    chk = layer_check(phi, st, required=req)
    return PhiChoice(phi, dvsc_parameters(alpha=alpha, dt=ev.plant.ts, phi=phi), st, chk, "probability",
                     phi / st.sigma_S)


def _to_balanced(t: TargetDesign, bal: Balanced) -> TargetDesign:
    k = 1.0 / bal.T
    return dataclasses.replace(t, H=t.H * k[:, None], M=np.asarray(t.M) * k[:, None],
                               P=np.asarray(t.P) * k[:, None] * k[None, :], G=t.G * k[:, None])
