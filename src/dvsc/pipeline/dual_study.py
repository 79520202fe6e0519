"""The dual-stage example of issue 17 end to end: plant, disturbances, family, DVSC, baseline, single stage.

:func:`dual_stage_study` runs the steps of :mod:`dvsc.pipeline.dual` and
:mod:`dvsc.pipeline.dual_search` on :func:`dvsc.models.dual_stage.example_dual_stage`
with :func:`example_disturbances` (the resonant-drive statistics of issue 10: RRO at
six spindle harmonics, disk flutter as a PSD table, sensor and force noise) and
scores, on the family over temperature and PZT gain:

* the dual-stage DVSC (multi-input qLTR behind fixed mode notches, PES-optimal on
  a grid under the floors and the stroke, stable with the floors on every member);
* the decoupled dual-stage baseline (PID+notch VCM loop, integral+notch PZT loop);
* the single-stage DVSC on the VCM alone (issue 11's rules,
  :func:`dvsc.pipeline.rules_design.auto_design`, integral action and auto-rho with the
  same disturbances and the same temperature corners), for comparison;

plus one stroke-limited simulation of each dual-stage loop
(:func:`dvsc.pipeline.dual_sim.simulate_dual`). :meth:`DualStudy.table` is the
note's table.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Any, ClassVar, Sequence

import numpy as np

from .._format import db, deg, percent, quantity
from .._result import Result
from ..errors import DesignError
from ..models.disturbances import force_noise, nrro_psd, rro, sensor_noise
from ..models.dual_stage import example_dual_stage
from .dual import dual_family, evaluate_dual_family
from .dual_search import search_dual_baseline, search_dual_dvsc
from .dual_sim import simulate_dual
from .family import FamilyMember, MarginFloors
from .plant import SampledPlant
from .servo_parts import ServoSetup

__all__ = ["example_disturbances", "DualStudy", "dual_stage_study"]

_FLUTTER_HZ = (0, 200, 500, 700, 850, 1100, 1300, 1600, 2000, 4000, 8000, 20000)
_FLUTTER_PSD = (2e-10, 2e-10, 3e-10, 1.2e-9, 4e-10, 1e-9, 4e-10, 6e-10, 1.5e-10, 5e-11, 2e-11, 1e-11)


def example_disturbances() -> tuple:
    """RRO (125 Hz spindle, 6 harmonics), disk flutter (PSD table), sensor noise 1.2 nm, force noise 0.15 mA (um, A).

    Returns
    -------
    tuple
        Models of :mod:`dvsc.models.disturbances`.

    Raises
    ------
    InputError
        Never for these values.

    Examples
    --------
    >>> [d.name for d in example_disturbances()]
    ['RRO', 'disk flutter', 'sensor noise', 'force noise']
    """
    return (rro(125.0, [0.012, 0.006, 0.004, 0.003, 0.002, 0.0015], [0, 40, 80, 120, 160, 200]),
            nrro_psd(list(_FLUTTER_HZ), list(_FLUTTER_PSD), name="disk flutter"), sensor_noise(0.0012),
            force_noise(1.5e-4))


@dataclass(frozen=True, repr=False)
class DualStudy(Result):
    """The study's results (module docstring).

    Attributes
    ----------
    family : DualFamily
        Dual-stage DVSC and baseline on every member.
    single_stage : dict
        Mean and worst 3-sigma PES (%), crossover, PM, GM, peak ``|S|`` of the single-stage DVSC per member.
    dvsc_choice, baseline_choice : dict
        What the searches chose (parameters, grid points tried, feasible count).
    simulations : dict
        Controller -> stroke-limited :class:`~dvsc.pipeline.dual_sim.DualSimulation` on the nominal plant.
    members : tuple of str
    notes : tuple of str
        What the searches could not meet and how the choice was relaxed.
    designs : dict
        The chosen objects (not in ``to_dict``).

    Examples
    --------
    >>> DualStudy(None, {}, {}, {}, {}, ()).members
    ()
    """

    _plot_kind: ClassVar[str | None] = None

    family: Any
    single_stage: dict
    dvsc_choice: dict
    baseline_choice: dict
    simulations: dict
    members: tuple
    notes: tuple = ()
    designs: dict = field(default_factory=dict, repr=False, metadata={"json": False})

    def table(self) -> str:
        """The note's table: 3-sigma PES mean / worst, crossovers, margins, peak |S|, PZT stroke use."""
        f = self.family
        lines = ["| controller | 3-sigma PES mean / worst (% track) | VCM / PZT / overall crossover | PM / GM (overall) "
                 "| peak abs(S) worst | PZT 3-sigma / stroke worst | stroke-limited sim: PES, time at limit |"]
        lines.append("|---|---|---|---|---|---|---|")
        for c in f.controllers:
            m, w = f.mean[c], f.worst[c]
            sim = self.simulations.get(c)
            sm = "" if sim is None else f"{percent(sim.three_sigma_percent)}, {percent(100 * sim.fraction_at_limit)}"

            def hz(k: str) -> str:
                return quantity(m[k], "Hz") if k in m else "none"
            lines.append(
                f"| {c} ({f.n_stable[c]}/{len(f.members)} stable) | {percent(m.get('three_sigma_percent', math.nan))}"
                f" / {percent(w.get('three_sigma_percent', {}).get('value', math.nan))} | {hz('vcm_crossover_hz')} / "
                f"{hz('pzt_crossover_hz')} / {hz('crossover_hz')} | {deg(m.get('pm_deg', math.nan))} / "
                f"{db(m.get('gm_db', math.nan))} | {db(w.get('peak_sensitivity_db', {}).get('value', math.nan))} | "
                f"{percent(100 * w.get('stroke_fraction', {}).get('value', math.nan))} | {sm} |")
        s = self.single_stage
        if s:
            lines.append(f"| single-stage DVSC (VCM only) | {percent(s['mean'])} / {percent(s['worst'])} | "
                         f"{quantity(s['crossover_hz'], 'Hz')} (VCM) | {deg(s['pm_deg'])} / {db(s['gm_db'])} | "
                         f"{db(s['peak_sensitivity_db'])} | n/a | n/a |")
        return "\n".join(lines)


def _vcm_only(plant: Any) -> SampledPlant:
    A, B, C, D = plant.block("vcm")
    return SampledPlant(A, B, C, D, plant.ts, output_unit=plant.output_unit)


def _single_stage(plant: Any, members: Sequence[tuple], setup: ServoSetup, crossover_hz: float) -> tuple[dict, Any]:
    from .rules_design import auto_design  # the rules' search costs ~10 s; only the study needs it
    from .servo import evaluate_loop

    corners = [(n, mp) for n, mp in members if "nominal" in n]  # the PZT gain does not matter without a PZT
    fm = [FamilyMember(n, _vcm_only(mp)) for n, mp in corners]
    r = auto_design(_vcm_only(plant), setup.disturbances, members=fm, track_pitch=setup.track_pitch,
                    crossover=2 * math.pi * crossover_hz)
    evs = [evaluate_loop(m.plant, r.controller, setup, name="single-stage DVSC", member=m.name) for m in fm]
    ok = [e for e in evs if e.stable]
    pct = [e.three_sigma_percent for e in ok]
    worst = max(ok, key=lambda e: e.three_sigma) if ok else None
    out = {"mean": float(np.mean(pct)) if pct else math.inf, "worst": max(pct) if pct else math.inf,
           "n_stable": len(ok), "members": [e.member for e in evs],
           "crossover_hz": float(np.mean([e.crossover_hz for e in ok if e.crossover_hz is not None])),
           "pm_deg": float(np.mean([e.phase_margin_deg for e in ok if e.phase_margin_deg is not None])),
           "gm_db": float(np.mean([e.gain_margin_db for e in ok if e.gain_margin_db is not None])),
           "peak_sensitivity_db": max(e.peak_sensitivity_db for e in ok) if ok else math.inf,
           "worst_member": None if worst is None else worst.member, "rho": r.rho, "alpha": r.alpha}
    return out, r


def dual_stage_study(*, quick: bool = False, single_stage: bool = True, sim_steps: int = 1 << 14,
                     progress: Any = None) -> DualStudy:
    """Run the example (module docstring).

    Parameters
    ----------
    quick : bool
        A small grid (for tests): one target crossover, one ``rho``, the 3 temperature corners only.
    single_stage : bool
        Also design and score the single-stage DVSC (about 10 s).
    sim_steps : int
        Scored steps of each stroke-limited simulation.
    progress : callable, optional

    Returns
    -------
    DualStudy

    Raises
    ------
    DesignError
        A search finds no admissible design.

    Examples
    --------
    >>> s = dual_stage_study(quick=True, single_stage=False, sim_steps=256)  # doctest: +SKIP
    >>> s.family.controllers  # doctest: +SKIP
    ('dual-stage DVSC', 'dual-stage baseline')
    """
    say = progress or (lambda s: None)
    plant = example_dual_stage()
    setup = ServoSetup(disturbances=example_disturbances(), track_pitch=plant.track_pitch, seed=1, unit="um")
    members = dual_family(plant, pzt_gains=(1.0,) if quick else (0.95, 1.0, 1.05))
    say("dual-stage DVSC search")
    grid = dict(crossovers_hz=(1500.0,), rhos=(1e6,), pzt_weights=(1.0,), alphas=((-0.5, -0.6),)) if quick else \
        dict(crossovers_hz=(1200.0, 1500.0, 2000.0, 2500.0), rhos=(1e4, 1e6), pzt_weights=(1.0,),
             alphas=((-0.5, -0.6), (-0.8, -0.7)))
    notes = []
    try:
        ds = search_dual_dvsc(plant, setup, members=members, notch_depth_db=20.0, **grid)
    except DesignError as exc:  # no grid point meets the floors on every member: say so, relax in two steps
        notes.append(f"DVSC: {exc}")
        try:
            ds = search_dual_dvsc(plant, setup, members=members, notch_depth_db=20.0, floors=MarginFloors(),
                                  stroke_fraction=None, **grid)
            notes.append("DVSC: chosen among the grid points stable on every member (floors on the nominal plant only)")
        except DesignError as exc2:
            notes.append(f"DVSC: {exc2}; chosen on the nominal plant alone")
            ds = search_dual_dvsc(plant, setup, notch_depth_db=20.0, **grid)
    say("dual-stage baseline search")
    bs = search_dual_baseline(plant, setup, members=members,
                              **({"vcm_crossovers_hz": (800.0,), "pzt_crossovers_hz": (2500.0,)} if quick else {}))
    d = ds.best
    blocked = [(n, mp.with_input_blocks(*d.plant.input_blocks)) for n, mp in members]
    fd = evaluate_dual_family(blocked, {"dual-stage DVSC": d.controller}, setup)
    fb = evaluate_dual_family(members, {"dual-stage baseline": bs.best}, setup)
    fam = evaluate_dual_family(members, {}, setup, rows={**fd.rows, **fb.rows})
    sims = {"dual-stage DVSC": simulate_dual(d.plant, d.controller, setup, n_steps=sim_steps, name="dual-stage DVSC"),
            "dual-stage baseline": simulate_dual(plant, bs.best, setup, n_steps=sim_steps, name="dual-stage baseline")}
    ss, rd = ({}, None)
    if single_stage:
        say("single-stage DVSC (rules)")
        ss, rd = _single_stage(plant, members, setup, 900.0)
    dchoice = {"target_crossover_hz": d.target_crossover_hz, "rho": d.rho, "pzt_weight": d.pzt_weight,
               "alphas": d.alphas.tolist(), "phi": d.parameters.phi.tolist(), "K": d.parameters.K.tolist(),
               "points": len(ds.points), "feasible": ds.n_feasible, "family_reason": ds.family_reason}
    bchoice = {**bs.best.parameters, "points": len(bs.points), "feasible": bs.n_feasible,
               "family_reason": bs.family_reason}
    return DualStudy(fam, ss, dchoice, bchoice, sims, tuple(n for n, _ in members), tuple(notes),
                     {"dvsc": d, "baseline": bs.best, "single_stage": rd, "plant": plant, "setup": setup})
