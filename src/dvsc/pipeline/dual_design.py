"""The whole dual-stage design of a plant (issue 17): DVSC and baseline searches, family, loops, stroke runs.

:func:`dual_stage_design` is what ``dvsc design`` runs on a two-actuator file and what the example
study (:mod:`dvsc.pipeline.dual_study`) runs on the example plant:

1. the multi-input DVSC of least nominal 3-sigma PES that meets the floors and the stroke fraction
   on the nominal plant and on every family member
   (:func:`~dvsc.pipeline.dual_search.search_dual_dvsc` over :class:`DualSettings`' grid, behind
   the controller blocks of :func:`~dvsc.pipeline.dual.dual_blocks`; relaxed in the documented
   steps when no point passes);
2. the decoupled baseline chosen the same way (:func:`~dvsc.pipeline.dual_search.search_dual_baseline`);
3. both on every member (:func:`~dvsc.pipeline.dual_family.evaluate_dual_family`; the searches'
   own analyses are reused), nominal analyses with the PES spectrum, the loop's frequency
   responses (:func:`~dvsc.analysis.mimo.dual_responses`) for the drawings;
4. one stroke-limited simulation of each on the nominal plant
   (:func:`~dvsc.pipeline.dual_sim.simulate_dual`: fraction of time at the limit, worst excursion).

:func:`redesign` rebuilds both controllers from the chosen parameters alone (what a cache keeps),
bit for bit, without the searches; :func:`dual_sweep` maps the nominal figures over a grid of
target crossover x PZT weight.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Any, ClassVar, Sequence

import numpy as np

from .._format import db, deg, num, percent, quantity
from .._result import Result
from ..analysis.mimo import dual_loop, dual_responses, mimo_analysis
from ..design.dual_baseline import tune_dual_baseline
from ..errors import DvscError
from .dual import (DEFAULT_FLOORS, DEFAULT_INTEGRATOR_HZ, DEFAULT_LAYER_SIGMAS, DEFAULT_NOTCH_DB,
                   DEFAULT_STROKE_FRACTION, design_dual_dvsc, dual_blocks, dual_target)
from .dual_current import loop_view
from .dual_family import evaluate_dual_family
from .dual_search import feasibility, search_dual_baseline, search_dual_dvsc
from .dual_sim import simulate_dual
from .family import MarginFloors
from .servo_parts import ServoSetup

__all__ = ["DualSettings", "DualStageDesign", "dual_stage_design", "choice_of", "redesign", "redesign_baseline",
           "redesigned", "DualSweep",
           "dual_sweep",
           "CONTROLLERS", "RESPONSE_POINTS"]

#: The two controllers' names in every table and figure.
CONTROLLERS = ("dual-stage DVSC", "dual-stage baseline")
#: Logarithmic points of the frequency responses kept for the drawings (Nyquist / 1e4 to Nyquist)
RESPONSE_POINTS = 800
#: The responses start this fraction of Nyquist (four decades: a servo engineer reads the loop there)
RESPONSE_DECADES = 1e-4


@dataclass(frozen=True, repr=False)
class DualSettings(Result):
    """What :func:`dual_stage_design` searches and how it chooses (module docstring).

    Attributes
    ----------
    crossovers_hz, pzt_noises, pzt_weights, rhos : tuple of float
        The DVSC grid: target crossover, the PZT's relative target noise and input weight, ``rho``.
    alphas : tuple of (float, float)
        Preset eigenvalue pairs (VCM channel, PZT channel).
    layer_sigmas : float
        Boundary layer per channel in standard deviations of its sliding variable.
    switching : str
    notch_depth_db, integrator_hz : float or None
        The DVSC controller's blocks (:func:`~dvsc.pipeline.dual.dual_blocks`).
    weights : str
        ``"relative"`` (units-invariant) or ``"absolute"``.
    floors : MarginFloors
    stroke_fraction : float or None
        Largest 3-sigma PZT displacement over the stroke, for both controllers.
    baseline_vcm_hz, baseline_pzt_hz : tuple of float or None
        The baseline's grid of crossover pairs (None: the defaults of ``search_dual_baseline``).
    baseline_phase_margin_deg : float
    notch_margin_db : float or None
    relax : bool
        Relax the choice when nothing passes on every member (:mod:`dvsc.pipeline.dual_search`).
    observers : tuple of str
        The DVSC's observer forms searched (``"prediction"``, ``"current"``: :mod:`dvsc.pipeline.dual_current`).

    Examples
    --------
    >>> DualSettings().crossovers_hz, DualSettings().integrator_hz
    ((2000.0, 2500.0, 3000.0), 50.0)
    """

    _plot_kind: ClassVar[str | None] = None

    crossovers_hz: tuple = (2000.0, 2500.0, 3000.0)
    pzt_noises: tuple = (1.0,)
    pzt_weights: tuple = (0.1,)
    rhos: tuple = (1e6,)
    alphas: tuple = ((-0.5, -0.6),)
    layer_sigmas: float = DEFAULT_LAYER_SIGMAS
    switching: str = "sat"
    notch_depth_db: float | None = DEFAULT_NOTCH_DB
    integrator_hz: float | None = DEFAULT_INTEGRATOR_HZ
    weights: str = "relative"
    floors: MarginFloors = DEFAULT_FLOORS
    stroke_fraction: float | None = DEFAULT_STROKE_FRACTION
    baseline_vcm_hz: tuple | None = None
    baseline_pzt_hz: tuple | None = None
    baseline_phase_margin_deg: float = 40.0
    notch_margin_db: float | None = None
    relax: bool = True
    observers: tuple = ("prediction",)

    def dvsc_kwargs(self) -> dict:
        """Keyword arguments of :func:`~dvsc.pipeline.dual_search.search_dual_dvsc`."""
        return dict(crossovers_hz=self.crossovers_hz, pzt_noises=self.pzt_noises, pzt_weights=self.pzt_weights,
                    rhos=self.rhos, alphas=self.alphas, layer_sigmas=self.layer_sigmas, switching=self.switching,
                    notch_depth_db=self.notch_depth_db, integrator_hz=self.integrator_hz, weights=self.weights,
                    floors=self.floors, stroke_fraction=self.stroke_fraction, relax=self.relax,
                    observers=self.observers)

    def baseline_kwargs(self) -> dict:
        """Keyword arguments of :func:`~dvsc.pipeline.dual_search.search_dual_baseline`."""
        return dict(vcm_crossovers_hz=self.baseline_vcm_hz, pzt_crossovers_hz=self.baseline_pzt_hz,
                    vcm_phase_margin_deg=self.baseline_phase_margin_deg, notch_margin_db=self.notch_margin_db,
                    floors=self.floors, stroke_fraction=self.stroke_fraction, relax=self.relax)


def _blocked(members: Sequence[tuple], plant: Any) -> tuple:
    return tuple((n, mp.with_input_blocks(*plant.input_blocks)) for n, mp in members) if any(plant.input_blocks) \
        else tuple(members)


def _grid(ts: float) -> np.ndarray:
    nyq = 0.5 / ts
    return np.geomspace(nyq * RESPONSE_DECADES, nyq * (1 - 1e-6), RESPONSE_POINTS)


def _finish(plant: Any, setup: ServoSetup, settings: DualSettings, d: Any, b: Any, members: Sequence[tuple],
            rows: dict, searches: tuple, notes: tuple, simulate_steps: int | None, say: Any,
            freq_hz: Any = None) -> "DualStageDesign":
    ctrls = {CONTROLLERS[0]: (d.plant, d.controller), CONTROLLERS[1]: (plant, b)}
    say("analysing the nominal loops")
    nominal, responses = {}, {}
    for c, (pl, k) in ctrls.items():
        loop = dual_loop(pl, loop_view(k), disturbances=setup.disturbances)
        nominal[c] = mimo_analysis(loop, name=c, track_pitch=setup.track_pitch, output=setup.output,
                                   combine=setup.combine, spectrum=True)
        responses[c] = dual_responses(loop, _grid(plant.ts) if freq_hz is None else freq_hz)
    fam = None
    if members:
        todo = {c: (pl, k) for c, (pl, k) in ctrls.items() if len(rows.get(c, ())) != len(members)}
        for c, (pl, k) in todo.items():
            say(f"evaluating {c} on {len(members)} members")
            mem = _blocked(members, pl)
            rows[c] = evaluate_dual_family(mem, {c: k}, setup).rows[c]
        fam = evaluate_dual_family(members, {}, setup, rows={c: rows[c] for c in CONTROLLERS})
    n = setup.simulate_steps if simulate_steps is None else int(simulate_steps)
    sims = {}
    if n > 0:
        for c, (pl, k) in ctrls.items():
            say(f"simulating {c} with the stroke limit ({n} steps)")
            sims[c] = simulate_dual(pl, k, setup, n_steps=n, transient_steps=setup.transient_steps, name=c)
    return DualStageDesign(settings, plant, d, b, searches[0], searches[1], fam, nominal, responses, sims,
                           tuple(n for n, _ in members), notes)


def dual_stage_design(plant: Any, setup: ServoSetup, settings: DualSettings = DualSettings(), *,
                      members: Sequence[tuple] = (), simulate_steps: int | None = None, freq_hz: Any = None,
                      progress: Any = None) -> "DualStageDesign":
    """Design and score the dual-stage DVSC and the decoupled baseline (module docstring).

    Parameters
    ----------
    plant : DualStagePlant
        The bare nominal plant (with its stroke).
    setup : ServoSetup
        Disturbances, track pitch, output and the stroke-limited run (``simulate_steps``, ``seed``).
    settings : DualSettings
    members : sequence of (name, DualStagePlant)
        The family (bare; :func:`~dvsc.pipeline.dual_family.dual_family`).
    simulate_steps : int, optional
        Scored steps of the stroke-limited runs (default ``setup.simulate_steps``; 0: none).
    freq_hz : array_like, optional
        Grid of the frequency responses (default :data:`RESPONSE_POINTS` log points over four decades
        below Nyquist).
    progress : callable, optional

    Returns
    -------
    DualStageDesign

    Raises
    ------
    DesignError
        A search finds no admissible point on the nominal plant.

    Examples
    --------
    >>> from dvsc.models.dual_stage import toy_dual_stage
    >>> from dvsc.models.disturbances import force_noise, sensor_noise
    >>> p = toy_dual_stage()
    >>> s = ServoSetup(disturbances=(force_noise(1.5e-4), sensor_noise(1.2e-3)), track_pitch=0.1, simulate_steps=256)
    >>> r = dual_stage_design(p, s, DualSettings(crossovers_hz=(2500.0,), baseline_vcm_hz=(800.0,),
    ...                                          baseline_pzt_hz=(2500.0,)))
    >>> sorted(r.nominal), r.simulations["dual-stage DVSC"].max_displacement <= p.stroke
    (['dual-stage DVSC', 'dual-stage baseline'], True)
    """
    say = progress or (lambda s: None)
    say("searching the dual-stage DVSC")
    ds = search_dual_dvsc(plant, setup, members=members, progress=say, **settings.dvsc_kwargs())
    say("searching the dual-stage baseline")
    bs = search_dual_baseline(plant, setup, members=members, **settings.baseline_kwargs())
    rows = {c: s.family_rows for c, s in zip(CONTROLLERS, (ds, bs)) if s.family_rows}
    return _finish(plant, setup, settings, ds.best, bs.best, members, rows, (ds, bs), ds.notes + bs.notes,
                   simulate_steps, say, freq_hz)


def choice_of(design: "DualStageDesign") -> dict:
    """The parameters that :func:`redesign` needs, as plain numbers (what a cache stores).

    Parameters
    ----------
    design : DualStageDesign

    Returns
    -------
    dict
        ``{"dvsc": {crossover_hz, pzt_noise, rho, pzt_weight, alphas[, observer]}, "baseline": {vcm_crossover_hz,
        pzt_crossover_hz}}`` (``observer`` only when it is not the default ``"prediction"``: the choices of
        files without the key stay as they were).
    """
    d, b = design.dvsc_search.best_point, design.baseline_search.best_point
    extra = {"observer": d["observer"]} if d.get("observer", "prediction") != "prediction" else {}
    return {"dvsc": {**{k: d[k] for k in ("crossover_hz", "pzt_noise", "rho", "pzt_weight", "alphas")}, **extra},
            "baseline": {k: b[k] for k in ("vcm_crossover_hz", "pzt_crossover_hz")}}


def redesign(plant: Any, setup: ServoSetup, settings: DualSettings, choice: dict) -> tuple[Any, Any]:
    """``(DualDvscDesign, DualBaseline)`` rebuilt from :func:`choice_of`'s parameters (no search).

    Parameters
    ----------
    plant : DualStagePlant
        The bare nominal plant.
    setup : ServoSetup
    settings : DualSettings
        For the blocks, weights, layer and switching.
    choice : dict
        ``{"dvsc": {crossover_hz, pzt_noise, rho, pzt_weight, alphas[, observer]}, "baseline": {vcm_crossover_hz,
        pzt_crossover_hz}}`` (no ``observer``: ``"prediction"``).

    Returns
    -------
    (DualDvscDesign, DualBaseline)

    Raises
    ------
    DvscError
        The design steps refuse the parameters.

    Examples
    --------
    >>> from dvsc.models.dual_stage import toy_dual_stage
    >>> from dvsc.models.disturbances import sensor_noise, force_noise
    >>> p = toy_dual_stage()
    >>> s = ServoSetup(disturbances=(force_noise(1.5e-4), sensor_noise(1.2e-3)), track_pitch=0.1)
    >>> c = {"dvsc": {"crossover_hz": 2500.0, "pzt_noise": 1.0, "rho": 1e6, "pzt_weight": 0.1,
    ...               "alphas": [-0.5, -0.6]}, "baseline": {"vcm_crossover_hz": 800.0, "pzt_crossover_hz": 2500.0}}
    >>> d, b = redesign(p, s, DualSettings(), c)
    >>> d.analysis.stable, b.parameters["pzt"]["crossover_hz"]
    (True, 2500.0)
    """
    c = choice["dvsc"]
    blocks = dual_blocks(plant, notch_depth_db=settings.notch_depth_db, integrator_hz=settings.integrator_hz)
    pl = plant.with_input_blocks(*blocks) if any(blocks) else plant
    tg = dual_target(pl, crossover_hz=c["crossover_hz"], pzt_noise=c["pzt_noise"], weights=settings.weights)
    d = design_dual_dvsc(pl, tg, setup=setup, alphas=c["alphas"], rho=c["rho"], pzt_weight=c["pzt_weight"],
                         weights=settings.weights, layer_sigmas=settings.layer_sigmas, switching=settings.switching,
                         observer=c.get("observer", "prediction"))
    return d, redesign_baseline(plant, settings, choice)


def redesign_baseline(plant: Any, settings: DualSettings, choice: dict) -> Any:
    """The decoupled baseline of :func:`choice_of`'s ``"baseline"`` crossovers (the half of :func:`redesign` that
    a tuner, which redesigns only the DVSC, needs once).

    Parameters
    ----------
    plant : DualStagePlant
        The bare nominal plant.
    settings : DualSettings
        For the phase margin and the notch margin.
    choice : dict
        With ``{"baseline": {vcm_crossover_hz, pzt_crossover_hz}}``.

    Returns
    -------
    DualBaseline

    Raises
    ------
    DvscError
        The baseline cannot be tuned to those crossovers.
    """
    bc = choice["baseline"]
    extra = {} if settings.notch_margin_db is None else {"margin_db": settings.notch_margin_db}
    return tune_dual_baseline(plant, vcm_crossover_hz=bc["vcm_crossover_hz"], pzt_crossover_hz=bc["pzt_crossover_hz"],
                              vcm_phase_margin_deg=settings.baseline_phase_margin_deg, **extra)


def redesigned(plant: Any, setup: ServoSetup, settings: DualSettings, choice: dict, *, members: Sequence[tuple] = (),
               simulate_steps: int | None = None, freq_hz: Any = None, progress: Any = None) -> "DualStageDesign":
    """A :class:`DualStageDesign` of the controllers :func:`redesign` rebuilds (the searches hold only the choice)."""
    say = progress or (lambda s: None)
    d, b = redesign(plant, setup, settings, choice)
    a_b = mimo_analysis(dual_loop(plant, b, disturbances=setup.disturbances), name=CONTROLLERS[1],
                        track_pitch=setup.track_pitch, output=setup.output, combine=setup.combine)
    pts_d = ({**choice["dvsc"], "pes_percent": d.analysis.three_sigma_percent, "feasible": True, "reason": None},)
    pts_b = ({**choice["baseline"], "pes_percent": a_b.three_sigma_percent, "feasible": True, "reason": None},)
    from .dual_search import DualSearch

    searches = (DualSearch(d, d.analysis, pts_d, None, "reused", (), (), pts_d[0]),
                DualSearch(b, a_b, pts_b, None, "reused", (), (), pts_b[0]))
    return _finish(plant, setup, settings, d, b, members, {}, searches, (), simulate_steps, say, freq_hz)


def _sim_text(sim: Any) -> str:
    pes = percent(sim.three_sigma_percent) if sim.three_sigma_percent is not None else num(sim.three_sigma)
    ex = "-" if sim.worst_excursion is None else percent(100 * sim.worst_excursion)
    return f"{pes}, {percent(100 * sim.fraction_at_limit)} at limit, worst {ex} of stroke"


@dataclass(frozen=True, repr=False)
class DualStageDesign(Result):
    """Both dual-stage controllers, chosen and scored (module docstring).

    Attributes
    ----------
    settings : DualSettings
    plant : DualStagePlant
        The bare nominal plant (the DVSC's design plant, with its blocks, is ``dvsc.plant``).
    dvsc : DualDvscDesign
    baseline : DualBaseline
    dvsc_search, baseline_search : DualSearch
    family : DualFamily or None
    nominal : dict
        Controller -> :class:`~dvsc.analysis.mimo.MimoAnalysis` on the nominal plant (PES spectrum kept).
    responses : dict
        Controller -> :class:`~dvsc.analysis.mimo.DualResponses` (not in ``to_dict``).
    simulations : dict
        Controller -> stroke-limited :class:`~dvsc.pipeline.dual_sim.DualSimulation` (nominal plant).
    members : tuple of str
    notes : tuple of str

    Examples
    --------
    >>> DualStageDesign(DualSettings(), None, None, None, None, None, None, {}, {}, {}, (), ()).members
    ()
    """

    _plot_kind: ClassVar[str | None] = "dual_design"

    settings: DualSettings
    plant: Any = field(repr=False, metadata={"json": False})
    dvsc: Any = field(repr=False)
    baseline: Any = field(repr=False)
    dvsc_search: Any = field(repr=False)
    baseline_search: Any = field(repr=False)
    family: Any
    nominal: dict
    responses: dict = field(repr=False, metadata={"json": False})
    simulations: dict = field(default_factory=dict)
    members: tuple = ()
    notes: tuple = ()

    def controller(self, name: str) -> tuple[Any, Any]:
        """``(plant, controller)`` of ``name`` (:data:`CONTROLLERS`): the DVSC with its blocked design plant."""
        if name == CONTROLLERS[0]:
            return self.dvsc.plant, self.dvsc.controller
        if name == CONTROLLERS[1]:
            return self.plant, self.baseline
        raise KeyError(name)

    def rows(self) -> list[list[str]]:
        """The comparison table's rows (:meth:`table`), one per controller, formatted."""
        out = []
        for c in CONTROLLERS:
            a = self.nominal[c]
            f = self.family
            m = f.mean.get(c, {}) if f is not None else {}
            w = f.worst.get(c, {}) if f is not None else {}
            st = f"{f.n_stable[c]}/{len(f.members)} stable" if f is not None else "nominal only"

            def val(key: str, fmt: Any, default: Any) -> str:
                v = m.get(key, getattr(a, key, None) if f is None else None)
                return fmt(v) if v is not None else default

            pes_m = val("three_sigma_percent", percent, "-")
            pes_w = percent(w["three_sigma_percent"]["value"]) if "three_sigma_percent" in w else pes_m
            xo = " / ".join(quantity(getattr(a, k), "Hz") if getattr(a, k) is not None else "none"
                            for k in ("vcm_crossover_hz", "pzt_crossover_hz", "crossover_hz"))
            marg = (f"{deg(a.pm_deg) if a.pm_deg is not None else '-'} / {db(a.gm_db) if a.gm_db is not None else '-'}"
                    if a.stable else "unstable")
            worst_marg = ""
            if "pm_deg" in w or "gm_db" in w:
                worst_marg = (f" (worst {deg(w['pm_deg']['value']) if 'pm_deg' in w else '-'} / "
                              f"{db(w['gm_db']['value']) if 'gm_db' in w else '-'})")
            pk = w.get("peak_sensitivity_db", {}).get("value", a.peak_sensitivity_db)
            sf = w.get("stroke_fraction", {}).get("value", a.stroke_fraction)
            sim = self.simulations.get(c)
            sm = "-" if sim is None else _sim_text(sim)
            out.append([f"{c} ({st})", f"{pes_m} / {pes_w}", xo, marg + worst_marg,
                        db(pk) if pk is not None else "-", percent(100 * sf) if sf is not None else "-", sm])
        return out

    HEADER: ClassVar[tuple] = ("controller", "3-sigma PES mean / worst (% track)", "crossover VCM / PZT / overall "
                               "(nominal)", "PM / GM overall (nominal; worst member)", "peak abs(S) worst",
                               "PZT 3-sigma / stroke worst", "stroke-limited run: PES, time at limit, worst excursion")

    def table(self) -> str:
        """The comparison as a Markdown table (the note's table)."""
        lines = ["| " + " | ".join(self.HEADER) + " |", "|" + "---|" * len(self.HEADER)]
        lines += ["| " + " | ".join(r) + " |" for r in self.rows()]
        return "\n".join(lines)


@dataclass(frozen=True, repr=False)
class DualSweep(Result):
    """Nominal figures of the dual-stage DVSC over target crossover x PZT weight (:func:`dual_sweep`).

    Attributes
    ----------
    crossover_hz, pzt_weight : tuple of float
        Grid values (rows, columns).
    table : dict
        Field -> rows of values (None where a cell failed): ``pes_percent``, ``three_sigma``,
        ``crossover_hz``, ``pm_deg``, ``gm_db``, ``peak_sensitivity_db``, ``stroke_fraction``, ``stable``,
        ``feasible``.
    failures : dict
        ``"i,j"`` -> why the cell has no design.
    fixed : dict
        The other parameters of every cell.

    Examples
    --------
    >>> DualSweep((2000.0,), (0.1,), {"pes_percent": [[5.0]]}, {}, {}).shape
    (1, 1)
    """

    _plot_kind: ClassVar[str | None] = "dual_sweep"

    crossover_hz: tuple
    pzt_weight: tuple
    table: dict
    failures: dict
    fixed: dict

    FIELDS: ClassVar[tuple] = ("pes_percent", "three_sigma", "crossover_hz", "pm_deg", "gm_db", "peak_sensitivity_db",
                               "stroke_fraction", "stable", "feasible")

    @property
    def shape(self) -> tuple[int, int]:
        """``(len(crossover_hz), len(pzt_weight))``."""
        return len(self.crossover_hz), len(self.pzt_weight)


def dual_sweep(plant: Any, setup: ServoSetup, settings: DualSettings, *, crossovers_hz: Sequence[float],
               pzt_weights: Sequence[float], fixed: dict | None = None, progress: Any = None) -> DualSweep:
    """The dual-stage DVSC on a grid of target crossover x PZT weight, scored on the nominal plant.

    Parameters
    ----------
    plant : DualStagePlant
        The bare nominal plant.
    setup : ServoSetup
    settings : DualSettings
        Blocks, weights, layer, floors and stroke fraction (``feasible``).
    crossovers_hz, pzt_weights : sequence of float
    fixed : dict, optional
        ``pzt_noise``, ``rho``, ``alphas``, ``observer`` of every cell (default the first grid values of
        ``settings``).
    progress : callable, optional

    Returns
    -------
    DualSweep

    Raises
    ------
    InputError
        Bad settings (a failing cell is recorded, not raised).

    Examples
    --------
    >>> from dvsc.models.dual_stage import toy_dual_stage
    >>> from dvsc.models.disturbances import force_noise, sensor_noise
    >>> p = toy_dual_stage()
    >>> s = ServoSetup(disturbances=(force_noise(1.5e-4), sensor_noise(1.2e-3)), track_pitch=0.1)
    >>> r = dual_sweep(p, s, DualSettings(), crossovers_hz=[2500.0], pzt_weights=[0.1])
    >>> r.shape, r.table["stable"]
    ((1, 1), [[True]])
    """
    say = progress or (lambda s: None)
    fx = {"pzt_noise": settings.pzt_noises[0], "rho": settings.rhos[0], "alphas": list(settings.alphas[0])}
    if settings.observers[0] != "prediction":
        fx["observer"] = settings.observers[0]
    fx.update(fixed or {})
    blocks = dual_blocks(plant, notch_depth_db=settings.notch_depth_db, integrator_hz=settings.integrator_hz)
    pl = plant.with_input_blocks(*blocks) if any(blocks) else plant
    fc_s, rw_s = tuple(float(x) for x in crossovers_hz), tuple(float(x) for x in pzt_weights)
    table = {f: [[None] * len(rw_s) for _ in fc_s] for f in DualSweep.FIELDS}
    failures = {}
    for i, fc in enumerate(fc_s):
        say(f"target crossover {num(fc)} Hz")
        try:
            tg = dual_target(pl, crossover_hz=fc, pzt_noise=fx["pzt_noise"], weights=settings.weights)
        except (DvscError, np.linalg.LinAlgError) as exc:
            failures.update({f"{i},{j}": f"target: {str(exc).splitlines()[0]}" for j in range(len(rw_s))})
            continue
        for j, rw in enumerate(rw_s):
            try:
                d = design_dual_dvsc(pl, tg, setup=setup, alphas=fx["alphas"], rho=fx["rho"], pzt_weight=rw,
                                     weights=settings.weights, layer_sigmas=settings.layer_sigmas,
                                     switching=settings.switching, observer=fx.get("observer", "prediction"))
            except (DvscError, np.linalg.LinAlgError) as exc:
                failures[f"{i},{j}"] = str(exc).splitlines()[0]
                continue
            a = d.analysis
            table["stable"][i][j] = a.stable
            table["feasible"][i][j] = feasibility(a, settings.floors, settings.stroke_fraction) is None
            if a.stable:
                for f in DualSweep.FIELDS[:7]:
                    src = "three_sigma_percent" if f == "pes_percent" else f
                    table[f][i][j] = getattr(a, src)
    return DualSweep(fc_s, rw_s, table, failures, fx)
