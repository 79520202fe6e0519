"""Grid searches of the dual-stage controllers (issue 17): least 3-sigma PES under floors and the stroke.

:func:`search_dual_dvsc` (multi-input qLTR DVSC behind the controller blocks of
:func:`dvsc.pipeline.dual.dual_blocks`: target crossover, the PZT's target noise, ``rho``, the PZT's
input weight, alphas, and the observer form of :mod:`dvsc.pipeline.dual_current`) and
:func:`search_dual_baseline` (the decoupled PID+notch structure: a grid of
crossover pairs) score every grid point on the nominal plant (:func:`feasibility`: stable, GM and
PM of the loop broken at the sensor above the floors, peak ``|S|`` below its ceiling, 3-sigma PZT
displacement at most ``stroke_fraction`` of the stroke), then take the feasible points in order of
nominal 3-sigma PES until one passes on every family member.

When none does, the choice is relaxed in two documented steps (``relax=True``), each said in
:attr:`DualSearch.notes` and :attr:`DualSearch.level`:

1. ``"family"``: the floors and the stroke on the nominal plant and on every member;
2. ``"family-stable"``: the floors on the nominal plant, stability on every member;
3. ``"nominal"``: the floors on the nominal plant alone.

The reason the best nominal point failed on the family is kept (``family_reason``), and the
analyses of the chosen point on every member are returned (``family_rows``), so the family is not
analysed twice.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from itertools import product
from typing import Any, Callable, ClassVar, Sequence

import numpy as np

from .._format import num, percent
from .._result import Result
from ..analysis.mimo import MimoAnalysis, dual_loop, mimo_analysis
from ..design.dual_baseline import DualBaseline, tune_dual_baseline
from ..errors import DesignError, DvscError
from .dual import (DEFAULT_FLOORS, DEFAULT_INTEGRATOR_HZ, DEFAULT_LAYER_SIGMAS, DEFAULT_NOTCH_DB,
                   DEFAULT_STROKE_FRACTION, design_dual_dvsc, dual_blocks, dual_target)
from .dual_current import loop_view
from .family import MarginFloors
from .servo_parts import ServoSetup

__all__ = ["feasibility", "DualSearch", "search_dual_dvsc", "search_dual_baseline", "LEVELS", "DEFAULT_VCM_DIVISORS",
           "DEFAULT_PZT_DIVISORS"]

#: The levels of the choice (module docstring), strictest first.
LEVELS = ("family", "family-stable", "nominal")
#: The baseline's default crossover grids: the sample rate divided by these (VCM loop, PZT loop).
DEFAULT_VCM_DIVISORS, DEFAULT_PZT_DIVISORS = (60, 45, 35, 28), (20, 15, 12, 10)


def feasibility(a: MimoAnalysis, floors: MarginFloors = DEFAULT_FLOORS,
                stroke_fraction: float | None = DEFAULT_STROKE_FRACTION) -> str | None:
    """Why an analysed loop fails the floors or the stroke (None: it passes).

    Parameters
    ----------
    a : MimoAnalysis
    floors : MarginFloors
        On the loop broken at the sensor, and the ceiling on peak ``|S|``.
    stroke_fraction : float, optional
        Largest 3-sigma PZT displacement over the stroke.

    Returns
    -------
    str or None

    Raises
    ------
    AttributeError
        ``a`` is not an analysis.

    Examples
    --------
    >>> feasibility(MimoAnalysis("x", "nominal", False, "pole at z = 1.1", 1.1))
    'unstable on nominal (pole at z = 1.1)'
    """
    if not a.stable:
        return f"unstable on {a.member} ({a.unstable_reason})"
    f = floors
    if f.gain_margin_db is not None and a.gm_db is not None and abs(a.gm_db) < f.gain_margin_db:
        return f"GM {num(a.gm_db)} dB < {num(f.gain_margin_db)} dB on {a.member}"
    if f.phase_margin_deg is not None and a.pm_deg is not None and a.pm_deg < f.phase_margin_deg:
        return f"PM {num(a.pm_deg)} deg < {num(f.phase_margin_deg)} deg on {a.member}"
    if f.peak_sensitivity_db is not None and a.peak_sensitivity_db is not None \
            and a.peak_sensitivity_db > f.peak_sensitivity_db:
        return f"peak |S| {num(a.peak_sensitivity_db)} dB > {num(f.peak_sensitivity_db)} dB on {a.member}"
    if stroke_fraction is not None and a.stroke_fraction is not None and a.stroke_fraction > stroke_fraction:
        return (f"PZT 3-sigma {percent(100 * a.stroke_fraction)} of stroke > {percent(100 * stroke_fraction)} "
                f"on {a.member}")
    return None


@dataclass(frozen=True, repr=False)
class DualSearch(Result):
    """A grid search for the dual-stage controller of least 3-sigma PES under the floors.

    Attributes
    ----------
    best : object
        The chosen :class:`~dvsc.pipeline.dual.DualDvscDesign` or
        :class:`~dvsc.design.dual_baseline.DualBaseline` (not in ``to_dict``).
    best_analysis : MimoAnalysis
        On the nominal plant.
    points : tuple of dict
        Every grid point: its parameters, nominal 3-sigma PES (%), whether feasible and why not.
    family_reason : str or None
        Why better grid points were rejected on the family (the first limiting member), if any.
    level : str
        How the choice was made (:data:`LEVELS`).
    notes : tuple of str
        What could not be met, in words.
    family_rows : tuple of MimoAnalysis
        The chosen point on every member (members in order; empty without members or at "nominal").
    best_point : dict or None
        The chosen grid point (its entry of ``points``).

    Examples
    --------
    >>> DualSearch(None, None, ({"pes_percent": 5.0, "feasible": True, "reason": None},), None).n_feasible
    1
    """

    _plot_kind: ClassVar[str | None] = None

    best: Any = field(repr=False, metadata={"json": False})
    best_analysis: Any
    points: tuple
    family_reason: str | None = None
    level: str = "family"
    notes: tuple = ()
    family_rows: tuple = field(default=(), repr=False, metadata={"json": False})
    best_point: dict | None = None

    @property
    def n_feasible(self) -> int:
        """Grid points that passed on the nominal plant."""
        return sum(bool(p["feasible"]) for p in self.points)


def _members_rows(obj: Any, ctrl: Any, members: Sequence[tuple], setup: ServoSetup, floors: MarginFloors,
                  stroke_fraction: float | None, cache: dict) -> tuple[str | None, tuple]:
    rows = []
    for mname, mp in members:
        key = (id(obj), mname)
        if key not in cache:
            cache[key] = mimo_analysis(dual_loop(mp, loop_view(ctrl), disturbances=setup.disturbances), name=getattr(
                ctrl, "name", "controller"), member=mname, track_pitch=setup.track_pitch, output=setup.output,
                combine=setup.combine)
        a = cache[key]
        rows.append(a)
        why = feasibility(a, floors, stroke_fraction)
        if why is not None:
            return why, tuple(rows)
    return None, tuple(rows)


def _finish(pts: list, cands: list, members: Sequence[tuple], setup: ServoSetup, floors: MarginFloors,
            stroke_fraction: float | None, ctrl_of: Callable, what: str, relax: bool) -> DualSearch:
    if not cands:
        reasons = [p["reason"] for p in pts if p.get("reason")]
        raise DesignError(f"no {what} grid point meets the floors on the nominal plant"
                          + (f" (e.g. {reasons[0]})" if reasons else ""))
    ranked = sorted(cands, key=lambda t: t[0])
    order = [obj for _, obj, _ in ranked]
    point = {id(obj): pt for _, obj, pt in ranked}
    if not members:
        return DualSearch(order[0], order[0].analysis, tuple(pts), None, "nominal",
                          ("no family given: chosen on the nominal plant",), (), point[id(order[0])])
    cache: dict = {}
    levels = [("family", floors, stroke_fraction), ("family-stable", MarginFloors(), None)]
    first = None
    notes: list[str] = []
    for level, fl, sf in levels[:2 if relax else 1]:
        for obj in order:
            why, rows = _members_rows(obj, ctrl_of(obj), members, setup, fl, sf, cache)
            if why is None:
                if level != "family":
                    notes.append(f"{what}: no grid point meets the floors on every member ({first}); chosen "
                                 "among those stable on every member (floors on the nominal plant only)")
                return DualSearch(obj, obj.analysis, tuple(pts), first, level, tuple(notes), rows, point[id(obj)])
            first = first or why
    if not relax:
        raise DesignError(f"no {what} grid point meets the floors on every family member: {first}")
    notes.append(f"{what}: no grid point is stable on every member ({first}); chosen on the nominal plant alone")
    return DualSearch(order[0], order[0].analysis, tuple(pts), first, "nominal", tuple(notes), (), point[id(order[0])])


def search_dual_dvsc(plant: Any, setup: ServoSetup, *, crossovers_hz: Sequence[float] = (2000.0, 2500.0, 3000.0),
                     pzt_noises: Sequence[float] = (1.0,), rhos: Sequence[float] = (1e6,),
                     pzt_weights: Sequence[float] = (0.1,), alphas: Sequence[Sequence[float]] = ((-0.5, -0.6),),
                     members: Sequence[tuple] = (), floors: MarginFloors = DEFAULT_FLOORS,
                     stroke_fraction: float | None = DEFAULT_STROKE_FRACTION,
                     notch_depth_db: float | None = DEFAULT_NOTCH_DB,
                     integrator_hz: float | None = DEFAULT_INTEGRATOR_HZ, weights: str = "relative",
                     layer_sigmas: float = DEFAULT_LAYER_SIGMAS, switching: str = "sat", relax: bool = False,
                     progress: Any = None, observers: Sequence[str] = ("prediction",)) -> DualSearch:
    """The multi-input DVSC of least nominal 3-sigma PES that meets the floors on the nominal plant and every member.

    The DVSC is designed and scored behind :func:`~dvsc.pipeline.dual.dual_blocks` (fixed blocks of
    the controller at both actuator inputs; the members get the same blocks); ``best.plant`` is the
    blocked nominal plant.

    Parameters
    ----------
    plant : DualStagePlant
        The bare nominal plant.
    setup : ServoSetup
    crossovers_hz, pzt_noises : sequences of float
        Target crossover and the PZT's relative process noise (:func:`~dvsc.pipeline.dual.dual_target`).
    rhos, pzt_weights, alphas : sequences
        The hyperplane grid (:func:`~dvsc.pipeline.dual.design_dual_dvsc`).
    members : sequence of (name, DualStagePlant)
        The family (:func:`~dvsc.pipeline.dual_family.dual_family`), bare.
    floors : MarginFloors
    stroke_fraction : float, optional
    notch_depth_db, integrator_hz : float, optional
        The controller blocks (None: without).
    weights : {"relative", "absolute"}
    layer_sigmas : float
    switching : {"sat", "sgn", "unit"}
    relax : bool
        Relax the choice as the module docstring says instead of raising.
    progress : callable, optional
        Called with a short text per target.
    observers : sequence of {"prediction", "current"}
        The observer forms searched (:func:`~dvsc.pipeline.dual.design_dual_dvsc`); each point records its
        ``observer``.

    Returns
    -------
    DualSearch

    Raises
    ------
    DesignError
        No grid point passes on the nominal plant; without ``relax``, none on every member.

    Examples
    --------
    >>> from dvsc.models.dual_stage import toy_dual_stage
    >>> from dvsc.models.disturbances import force_noise, sensor_noise
    >>> p = toy_dual_stage()
    >>> s = ServoSetup(disturbances=(force_noise(1.5e-4), sensor_noise(1.2e-3)), track_pitch=0.1)
    >>> r = search_dual_dvsc(p, s, crossovers_hz=[2500.0])
    >>> r.n_feasible, r.best.rho, r.level
    (1, 1000000.0, 'nominal')
    """
    say = progress or (lambda s: None)
    blocks = dual_blocks(plant, notch_depth_db=notch_depth_db, integrator_hz=integrator_hz)
    if any(blocks):
        plant = plant.with_input_blocks(*blocks)
        members = tuple((n, mp.with_input_blocks(*blocks)) for n, mp in members)
    pts, cands = [], []
    for fc in crossovers_hz:
        for qn in pzt_noises:
            say(f"target crossover {num(fc)} Hz, PZT noise {num(qn)}")
            head = {"crossover_hz": float(fc), "pzt_noise": float(qn)}
            try:
                tg = dual_target(plant, crossover_hz=fc, pzt_noise=qn, weights=weights)
            except (DvscError, np.linalg.LinAlgError) as exc:
                pts.append({**head, "feasible": False, "reason": f"target: {str(exc).splitlines()[0][:200]}"})
                continue
            for al, rho, rp, ob in product(alphas, rhos, pzt_weights, observers):
                pt = {**head, "alphas": [float(a) for a in al], "rho": float(rho), "pzt_weight": float(rp),
                      "observer": str(ob)}
                try:
                    d = design_dual_dvsc(plant, tg, setup=setup, alphas=al, rho=rho, pzt_weight=rp,
                                         weights=weights, layer_sigmas=layer_sigmas, switching=switching,
                                         observer=ob)
                except (DvscError, np.linalg.LinAlgError) as exc:
                    pts.append({**pt, "feasible": False, "reason": str(exc).splitlines()[0][:200]})
                    continue
                why = feasibility(d.analysis, floors, stroke_fraction)
                pts.append({**pt, "pes_percent": d.analysis.three_sigma_percent, "stable": d.analysis.stable,
                            "feasible": why is None, "reason": why})
                if why is None:
                    cands.append((d.analysis.three_sigma, d, pts[-1]))
    return _finish(pts, cands, members, setup, floors, stroke_fraction, lambda d: d.controller, "DVSC", relax)


@dataclass(frozen=True, repr=False)
class _Baseline:
    baseline: DualBaseline
    analysis: MimoAnalysis


def search_dual_baseline(plant: Any, setup: ServoSetup, *, vcm_crossovers_hz: Sequence[float] | None = None,
                         pzt_crossovers_hz: Sequence[float] | None = None, vcm_phase_margin_deg: float = 40.0,
                         notch_margin_db: float | None = None, members: Sequence[tuple] = (),
                         floors: MarginFloors = DEFAULT_FLOORS,
                         stroke_fraction: float | None = DEFAULT_STROKE_FRACTION, relax: bool = False) -> DualSearch:
    """The decoupled baseline of least nominal 3-sigma PES on a grid of crossover pairs (module docstring).

    Parameters
    ----------
    plant : DualStagePlant
    setup : ServoSetup
    vcm_crossovers_hz, pzt_crossovers_hz : sequence of float, optional
        Default ``fs/60, fs/45, fs/35, fs/28`` and ``fs/20, fs/15, fs/12, fs/10`` (``fs = 1/ts``); a pair
        needs the PZT crossover at least twice the VCM's.
    vcm_phase_margin_deg : float
        Of the VCM law alone (:func:`~dvsc.design.dual_baseline.tune_vcm`).
    notch_margin_db : float, optional
        The notch rule (default :data:`~dvsc.design.dual_baseline.NOTCH_MARGIN_DB`).
    members, floors, stroke_fraction, relax
        As :func:`search_dual_dvsc`.

    Returns
    -------
    DualSearch
        ``best`` is the :class:`~dvsc.design.dual_baseline.DualBaseline`.

    Raises
    ------
    DesignError
        No pair passes.

    Examples
    --------
    >>> from dvsc.models.dual_stage import example_dual_stage
    >>> from dvsc.models.disturbances import sensor_noise
    >>> p = example_dual_stage()
    >>> r = search_dual_baseline(p, ServoSetup(disturbances=(sensor_noise(1e-3),)), vcm_crossovers_hz=[800.0],
    ...                          pzt_crossovers_hz=[2500.0])
    >>> r.best.parameters["vcm"]["crossover_hz"], r.n_feasible
    (800.0, 1)
    """
    fs = 1.0 / plant.ts
    fv = tuple(vcm_crossovers_hz) if vcm_crossovers_hz is not None else tuple(fs / k for k in DEFAULT_VCM_DIVISORS)
    fp = tuple(pzt_crossovers_hz) if pzt_crossovers_hz is not None else tuple(fs / k for k in DEFAULT_PZT_DIVISORS)
    extra = {} if notch_margin_db is None else {"margin_db": notch_margin_db}
    pts, cands = [], []
    for a in fv:
        for b in fp:
            if b < 2 * a:
                continue
            pt = {"vcm_crossover_hz": float(a), "pzt_crossover_hz": float(b)}
            try:
                bl = tune_dual_baseline(plant, vcm_crossover_hz=a, pzt_crossover_hz=b,
                                        vcm_phase_margin_deg=vcm_phase_margin_deg, **extra)
            except (DvscError, np.linalg.LinAlgError) as exc:
                pts.append({**pt, "feasible": False, "reason": str(exc).splitlines()[0][:200]})
                continue
            an = mimo_analysis(dual_loop(plant, bl, disturbances=setup.disturbances), name=bl.name,
                               track_pitch=setup.track_pitch, output=setup.output, combine=setup.combine)
            why = feasibility(an, floors, stroke_fraction)
            pts.append({**pt, "pes_percent": an.three_sigma_percent, "stable": an.stable, "feasible": why is None,
                        "reason": why})
            if why is None:
                cands.append((an.three_sigma, _Baseline(bl, an), pts[-1]))
    r = _finish(pts, cands, members, setup, floors, stroke_fraction, lambda c: c.baseline, "baseline", relax)
    return DualSearch(r.best.baseline, r.best.analysis, r.points, r.family_reason, r.level, r.notes, r.family_rows,
                      r.best_point)
