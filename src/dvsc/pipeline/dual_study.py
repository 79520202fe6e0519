"""The dual-stage example of issue 17 end to end: plant, disturbances, family, DVSC, baseline, single stage.

:func:`dual_stage_study` runs the steps of :mod:`dvsc.pipeline.dual` and
:mod:`dvsc.pipeline.dual_search` on :func:`dvsc.models.dual_stage.example_dual_stage`
with :func:`example_disturbances` (the resonant-drive statistics of issue 10: RRO at
six spindle harmonics, disk flutter as a PSD table, sensor and force noise) and
scores, on the family over temperature and PZT gain, by
:func:`dvsc.pipeline.dual_design.dual_stage_design` (the steps ``dvsc design`` runs on
``examples/dual_stage.toml``):

* the dual-stage DVSC (multi-input qLTR behind fixed mode notches and a PZT integrator,
  PES-optimal on a grid under the floors and the stroke, on every member);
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
from ..models.disturbances import force_noise, nrro_psd, rro, sensor_noise
from ..models.dual_stage import example_dual_stage
from .dual_design import DualSettings, dual_stage_design
from .dual_family import dual_family
from .family import FamilyMember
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
    design : DualStageDesign
        Dual-stage DVSC and baseline: searches, family, nominal analyses, stroke-limited runs.
    single_stage : dict
        Mean and worst 3-sigma PES (%), crossover, PM, GM, peak ``|S|`` of the single-stage DVSC per member.
    members : tuple of str
    single_stage_design : RulesDesign or None
        (not in ``to_dict``)

    Examples
    --------
    >>> DualStudy(None, {}, ()).members
    ()
    """

    _plot_kind: ClassVar[str | None] = None

    design: Any
    single_stage: dict
    members: tuple
    single_stage_design: Any = field(default=None, repr=False, metadata={"json": False})

    def table(self) -> str:
        """The note's table: the dual-stage comparison (:meth:`DualStageDesign.table`) and the single stage."""
        lines = [self.design.table()]
        s = self.single_stage
        if s:
            lines.append(f"| single-stage DVSC, VCM only ({s['n_stable']}/{len(s['members'])} stable) | "
                         f"{percent(s['mean'])} / {percent(s['worst'])} | {quantity(s['crossover_hz'], 'Hz')} (VCM) | "
                         f"{deg(s['pm_deg'])} / {db(s['gm_db'])} (mean) | {db(s['peak_sensitivity_db'])} | n/a | n/a |")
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


#: The study's DVSC grid (the example file's, examples/dual_stage.toml).
STUDY_SETTINGS = DualSettings(crossovers_hz=(2000.0, 2500.0, 3000.0), pzt_noises=(0.3, 1.0, 3.0),
                              observers=("current", "prediction"))  # as examples/dual_stage.toml
#: The quick grid (tests): one point of each search.
QUICK_SETTINGS = DualSettings(crossovers_hz=(2000.0,), pzt_noises=(0.3,), baseline_vcm_hz=(800.0,),
                              baseline_pzt_hz=(2500.0,))


def dual_stage_study(*, quick: bool = False, single_stage: bool = True, sim_steps: int = 1 << 14, plant: Any = None,
                     settings: DualSettings | None = None, progress: Any = None) -> DualStudy:
    """Run the example (module docstring).

    Parameters
    ----------
    quick : bool
        A small grid (:data:`QUICK_SETTINGS`) and the three temperature corners at the nominal PZT gain.
    single_stage : bool
        Also design and score the single-stage DVSC (about 10 s).
    sim_steps : int
        Scored steps of each stroke-limited simulation.
    plant : DualStagePlant, optional
        Default :func:`dvsc.models.dual_stage.example_dual_stage`.
    settings : DualSettings, optional
        Default :data:`STUDY_SETTINGS` (or :data:`QUICK_SETTINGS`).
    progress : callable, optional

    Returns
    -------
    DualStudy

    Raises
    ------
    DesignError
        A search finds no admissible design on the nominal plant.

    Examples
    --------
    >>> from dvsc.models.dual_stage import toy_dual_stage
    >>> s = dual_stage_study(quick=True, single_stage=False, sim_steps=256, plant=toy_dual_stage())
    >>> s.design.family.controllers, len(s.members)
    (('dual-stage DVSC', 'dual-stage baseline'), 3)
    """
    say = progress or (lambda s: None)
    plant = example_dual_stage() if plant is None else plant
    setup = ServoSetup(disturbances=example_disturbances(), track_pitch=plant.track_pitch, seed=1, unit="um")
    members = dual_family(plant, pzt_gains=(1.0,) if quick else (0.95, 1.0, 1.05))
    st = settings if settings is not None else (QUICK_SETTINGS if quick else STUDY_SETTINGS)
    design = dual_stage_design(plant, setup, st, members=members, simulate_steps=sim_steps, progress=say)
    ss, rd = ({}, None)
    if single_stage:
        say("single-stage DVSC (rules)")
        ss, rd = _single_stage(plant, members, setup, 900.0)
    return DualStudy(design, ss, tuple(n for n, _ in members), rd)
