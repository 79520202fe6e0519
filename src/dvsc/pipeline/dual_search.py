"""Grid searches of the dual-stage controllers (issue 17): least 3-sigma PES under floors and the stroke.

:func:`search_dual_dvsc` (multi-input qLTR DVSC: target crossover, ``rho``, PZT input weight, alphas;
optionally behind fixed notches, :func:`dvsc.pipeline.dual.mode_notches`) and
:func:`search_dual_baseline` (the decoupled PID+notch structure: a grid of crossover pairs) score
every grid point on the nominal plant (:func:`feasibility`: stable, GM and PM of the loop broken at
the sensor above the floors, peak ``|S|`` below its ceiling, 3-sigma PZT displacement at most
``stroke_fraction`` of the stroke), then take the best ones in order until one passes on every family
member; the reason a better point failed on the family is kept (``family_reason``).
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any, ClassVar, Sequence

import numpy as np

from .._format import num, percent
from .._result import Result
from ..analysis.mimo import MimoAnalysis, dual_loop, mimo_analysis
from ..design.dual_baseline import DualBaseline, tune_dual_baseline
from ..errors import DesignError, DvscError
from .dual import DEFAULT_FLOORS, DEFAULT_STROKE_FRACTION, design_dual_dvsc, dual_target, mode_notches
from .family import MarginFloors
from .servo_parts import ServoSetup

__all__ = ["feasibility", "DualSearch", "search_dual_dvsc", "search_dual_baseline"]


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
        The chosen :class:`DualDvscDesign` or :class:`~dvsc.design.dual_baseline.DualBaseline` (not in ``to_dict``).
    best_analysis : MimoAnalysis
    points : tuple of dict
        Every grid point: its parameters, nominal 3-sigma PES (%), whether feasible and why not.
    family_reason : str or None
        Why better grid points were rejected on the family (the first limiting member), if any.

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

    @property
    def n_feasible(self) -> int:
        """Grid points that passed on the nominal plant."""
        return sum(bool(p["feasible"]) for p in self.points)


def _family_ok(members: Sequence[tuple], ctrl: Any, setup: ServoSetup, floors: MarginFloors,
               stroke_fraction: float | None) -> str | None:
    for mname, mp in members:
        a = mimo_analysis(dual_loop(mp, ctrl, disturbances=setup.disturbances), member=mname,
                          track_pitch=setup.track_pitch)
        why = feasibility(a, floors, stroke_fraction)
        if why is not None:
            return why
    return None


def _choose(cands: list, members: Sequence[tuple], setup: ServoSetup, floors: MarginFloors,
            stroke_fraction: float | None, ctrl_of: Any) -> tuple[Any, str | None]:
    fam_reason = None
    for score, obj in sorted(cands, key=lambda t: t[0]):
        why = _family_ok(members, ctrl_of(obj), setup, floors, stroke_fraction) if members else None
        if why is None:
            return obj, fam_reason
        fam_reason = fam_reason or why
    return None, fam_reason


def search_dual_dvsc(plant: Any, setup: ServoSetup, *, crossovers_hz: Sequence[float] = (1500.0, 2000.0, 2500.0),
                     rhos: Sequence[float] = (1e4, 1e6, 1e8), pzt_weights: Sequence[float] = (1.0, 100.0),
                     alphas: Sequence[Sequence[float]] = ((-0.5, -0.6), (-0.8, -0.7)),
                     members: Sequence[tuple] = (), floors: MarginFloors = DEFAULT_FLOORS,
                     stroke_fraction: float | None = DEFAULT_STROKE_FRACTION, notch_depth_db: float | None = None,
                     progress: Any = None) -> DualSearch:
    """The multi-input DVSC of least nominal 3-sigma PES that meets the floors on the nominal plant and every member.

    With ``notch_depth_db`` the DVSC is designed and scored behind :func:`mode_notches` (fixed blocks of
    the controller at both actuator inputs; the members get the same blocks); ``best.plant`` is then
    the blocked nominal plant.

    Parameters
    ----------
    plant : DualStagePlant
    setup : ServoSetup
    crossovers_hz, rhos, pzt_weights, alphas : sequences
        The grid (:func:`dual_target`, :func:`design_dual_dvsc`).
    members : sequence of (name, DualStagePlant)
        The family (:func:`dual_family`).
    floors : MarginFloors
    stroke_fraction : float, optional
    notch_depth_db : float, optional
        Depth of :func:`mode_notches` (None: no blocks).
    progress : callable, optional
        Called with a short text per target.

    Returns
    -------
    DualSearch

    Raises
    ------
    DesignError
        No grid point passes (the message names the best point's reason).

    Examples
    --------
    >>> from dvsc.models.dual_stage import example_dual_stage
    >>> from dvsc.models.disturbances import force_noise, sensor_noise
    >>> p = example_dual_stage()
    >>> s = ServoSetup(disturbances=(force_noise(1.5e-4), sensor_noise(1.2e-3)), track_pitch=0.1)
    >>> r = search_dual_dvsc(p, s, crossovers_hz=[2000.0], rhos=[1e6], pzt_weights=[1.0], alphas=[(-0.5, -0.6)])
    >>> r.n_feasible, r.best.rho
    (1, 1000000.0)
    """
    say = progress or (lambda s: None)
    if notch_depth_db is not None:
        blocks = mode_notches(plant, depth_db=notch_depth_db)
        plant = plant.with_input_blocks(*blocks)
        members = tuple((n, mp.with_input_blocks(*blocks)) for n, mp in members)
    pts, cands = [], []
    for fc in crossovers_hz:
        say(f"target crossover {num(fc)} Hz")
        try:
            tg = dual_target(plant, crossover_hz=fc)
        except DvscError as exc:
            pts.append({"crossover_hz": fc, "feasible": False, "reason": f"target: {exc}"})
            continue
        for al in alphas:
            for rho in rhos:
                for rp in pzt_weights:
                    pt = {"crossover_hz": float(fc), "alphas": [float(a) for a in al], "rho": float(rho),
                          "pzt_weight": float(rp)}
                    try:
                        d = design_dual_dvsc(plant, tg, setup=setup, alphas=al, rho=rho, pzt_weight=rp)
                    except (DvscError, np.linalg.LinAlgError) as exc:
                        pts.append({**pt, "feasible": False, "reason": str(exc).splitlines()[0][:200]})
                        continue
                    why = feasibility(d.analysis, floors, stroke_fraction)
                    pts.append({**pt, "pes_percent": d.analysis.three_sigma_percent, "feasible": why is None,
                                "reason": why})
                    if why is None:
                        cands.append((d.analysis.three_sigma, d))
    return _finish(pts, cands, members, setup, floors, stroke_fraction, lambda d: d.controller, "DVSC")


def _finish(pts: list, cands: list, members: Sequence[tuple], setup: ServoSetup, floors: MarginFloors,
            stroke_fraction: float | None, ctrl_of: Any, what: str) -> DualSearch:
    if not cands:
        reasons = [p["reason"] for p in pts if p.get("reason")]
        raise DesignError(f"no {what} grid point meets the floors on the nominal plant"
                          + (f" (e.g. {reasons[0]})" if reasons else ""))
    best, fam = _choose(cands, members, setup, floors, stroke_fraction, ctrl_of)
    if best is None:
        raise DesignError(f"no {what} grid point meets the floors on every family member: {fam}")
    return DualSearch(best, best.analysis, tuple(pts), fam)


@dataclass(frozen=True, repr=False)
class _Baseline:
    baseline: DualBaseline
    analysis: MimoAnalysis


def search_dual_baseline(plant: Any, setup: ServoSetup, *, vcm_crossovers_hz: Sequence[float] | None = None,
                         pzt_crossovers_hz: Sequence[float] | None = None, members: Sequence[tuple] = (),
                         floors: MarginFloors = DEFAULT_FLOORS,
                         stroke_fraction: float | None = DEFAULT_STROKE_FRACTION) -> DualSearch:
    """The decoupled baseline of least nominal 3-sigma PES on a grid of crossover pairs (module docstring, step 4).

    Parameters
    ----------
    plant : DualStagePlant
    setup : ServoSetup
    vcm_crossovers_hz, pzt_crossovers_hz : sequence of float, optional
        Default ``fs/60, fs/45, fs/35, fs/28`` and ``fs/20, fs/15, fs/12, fs/10`` (``fs = 1/ts``); a pair
        needs the PZT crossover at least twice the VCM's.
    members, floors, stroke_fraction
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
    fv = tuple(vcm_crossovers_hz) if vcm_crossovers_hz is not None else tuple(fs / k for k in (60, 45, 35, 28))
    fp = tuple(pzt_crossovers_hz) if pzt_crossovers_hz is not None else tuple(fs / k for k in (20, 15, 12, 10))
    pts, cands = [], []
    for a in fv:
        for b in fp:
            if b < 2 * a:
                continue
            pt = {"vcm_crossover_hz": float(a), "pzt_crossover_hz": float(b)}
            try:
                bl = tune_dual_baseline(plant, vcm_crossover_hz=a, pzt_crossover_hz=b)
            except (DvscError, np.linalg.LinAlgError) as exc:
                pts.append({**pt, "feasible": False, "reason": str(exc).splitlines()[0][:200]})
                continue
            an = mimo_analysis(dual_loop(plant, bl, disturbances=setup.disturbances), name=bl.name,
                               track_pitch=setup.track_pitch)
            why = feasibility(an, floors, stroke_fraction)
            pts.append({**pt, "pes_percent": an.three_sigma_percent, "feasible": why is None, "reason": why})
            if why is None:
                cands.append((an.three_sigma, _Baseline(bl, an)))
    r = _finish(pts, cands, members, setup, floors, stroke_fraction, lambda c: c.baseline, "baseline")
    return DualSearch(r.best.baseline, r.best.analysis, r.points, r.family_reason)
