"""From a two-actuator design file to the objects of the dual-stage pipeline (issue 17), on the check path.

:func:`check_dual` builds what ``dvsc check`` checks of a :class:`~dvsc.project.schema_dual.DualDesignSpec`
with numerics, every problem with its key path and before any design work: the sampled
dual-stage plant (:func:`dvsc.models.dual_stage.dual_stage_plant`: both actuators with their
delays), the disturbance models (:func:`dvsc.project.build_servo.disturbance_of`), the family's
member names, the DVSC constraints per channel (eqs. 2.42-2.47 with ``phi = 1``: each alpha pair
and ``ts``), and notes (modes that alias, the static PZT command at the stroke). It stays under
the start-up budget: numpy, pydantic and the models only (no python-control, numba or matplotlib).

:func:`settings_of`, :func:`members_of` and :func:`setup_of` turn the sections into
:class:`dvsc.pipeline.dual_design.DualSettings`, the family's plants and the
:class:`~dvsc.pipeline.servo_parts.ServoSetup` (design time).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import numpy as np

from .._format import num, quantity
from ..errors import DvscError
from ..models.dual_stage import Actuator, DualStagePlant, dual_stage_plant
from ..pipeline.servo_parts import ServoSetup
from .build_servo import disturbance_of
from .schema_servo import disturbance_names

__all__ = ["DualBuild", "check_dual", "actuator_of", "plant_of", "member_specs", "members_of", "setup_of",
           "settings_of"]


@dataclass
class DualBuild:
    """What :func:`check_dual` built: the plant, the setup, the member names, notes and problems."""

    plant: DualStagePlant | None
    setup: ServoSetup | None
    members: tuple
    notes: tuple
    problems: list


def _first_line(exc: BaseException) -> str:
    s = str(exc).strip()
    return s.splitlines()[0] if s else type(exc).__name__


def actuator_of(a: Any, name: str, unit: str) -> Actuator:
    """An ``[dual_stage.vcm]`` / ``[dual_stage.pzt]`` section as an :class:`~dvsc.models.dual_stage.Actuator`.

    Parameters
    ----------
    a : ActuatorSpec or PztSpec
    name : str
        ``"vcm"`` or ``"pzt"``.
    unit : str
        The input unit when the section gives none.

    Returns
    -------
    Actuator

    Raises
    ------
    InputError
        What the model refuses.
    """
    return Actuator(name, tuple((m.gain, m.frequency_hz, m.damping) for m in a.modes), gain=a.gain,
                    input_delay=a.input_delay, input_unit=a.input_unit or unit)


def plant_of(spec: Any) -> DualStagePlant:
    """The sampled nominal plant of a :class:`~dvsc.project.schema_dual.DualDesignSpec` (stroke and track pitch set).

    Parameters
    ----------
    spec : DualDesignSpec

    Returns
    -------
    DualStagePlant

    Raises
    ------
    DvscError
        The actuators cannot be sampled.
    """
    ds = spec.dual_stage
    return dual_stage_plant(actuator_of(ds.vcm, "vcm", "A"), actuator_of(ds.pzt, "pzt", "V"), ts=ds.ts,
                            stroke=ds.pzt.stroke, track_pitch=spec.pes.track_pitch,
                            output_unit=ds.output_unit or "output units")


def member_specs(spec: Any) -> tuple:
    """``(name, frequency factor, damping factor, PZT gain factor)`` of every ``[family]`` member (none without one).

    Parameters
    ----------
    spec : DualDesignSpec

    Returns
    -------
    tuple of tuple
        Names as ``"cold, PZT -5%"`` (``"room, PZT nominal"`` for a factor 1).
    """
    f = spec.family
    if f is None:
        return ()
    out = []
    for name, fr, z in f.corners():
        for g in f.pzt_gain:
            tag = "nominal" if g == 1.0 else f"{(g - 1) * 100:+.3g}%"
            out.append((f"{name}, PZT {tag}", fr, z, float(g)))
    return tuple(out)


def members_of(spec: Any, plant: DualStagePlant) -> tuple:
    """The family's plants, ``(name, DualStagePlant)`` (bare, sampled like the nominal plant).

    Parameters
    ----------
    spec : DualDesignSpec
    plant : DualStagePlant
        The nominal plant (:func:`plant_of`).

    Returns
    -------
    tuple of (str, DualStagePlant)
    """
    return tuple((n, plant.perturbed(vcm={"frequency": fr, "damping": z}, pzt={"frequency": fr, "damping": z,
                                                                                "gain": g}))
                 for n, fr, z, g in member_specs(spec))


def setup_of(spec: Any) -> tuple[ServoSetup | None, list[str]]:
    """``(ServoSetup, problems)`` of ``[[disturbances]]`` and ``[pes]`` (models only; force noise on the VCM)."""
    ts = spec.dual_stage.ts
    models, problems = [], []
    for i, (d, nm) in enumerate(zip(spec.disturbances, disturbance_names(spec.disturbances))):
        try:
            models.append(disturbance_of(d, nm, ts))
        except (DvscError, ValueError, np.linalg.LinAlgError) as exc:
            problems.append(f"disturbances[{i}] ({d.kind}): {_first_line(exc)}")
    if problems:
        return None, problems
    p = spec.pes
    return ServoSetup(disturbances=tuple(models), track_pitch=p.track_pitch, output=p.output, combine=p.combine,
                      simulate_steps=p.simulate_steps, transient_steps=p.transient_steps, seed=p.seed,
                      unit=spec.dual_stage.output_unit or "output units"), []


def _constraint_problems(spec: Any) -> list[str]:
    """eqs. 2.42-2.47 per channel from (alpha_i, ts, phi = 1): what the DVSC of each alpha pair needs."""
    from ..design.constraints import solve_constraints  # ~5 ms; keeps the design package's other imports away

    out = []
    for k, pair in enumerate(spec.dvsc.alphas):
        for ch, a in zip(("VCM", "PZT"), pair):
            try:
                solve_constraints(alpha=float(a), dt=spec.dual_stage.ts, phi=1.0)
            except (DvscError, ValueError) as exc:
                out.append(f"dvsc.alphas[{k}] ({ch} channel, alpha = {num(a)}): {_first_line(exc)}")
    return out


def _notes(plant: DualStagePlant, spec: Any) -> list[str]:
    nyq = 0.5 / plant.ts
    out = []
    for act in (plant.vcm, plant.pzt):
        high = [f for _, f, _ in act.modes if f > nyq]
        if high:
            out.append(f"{act.name}: mode(s) at {', '.join(quantity(f, 'Hz') for f in high)} above the Nyquist "
                       f"frequency {quantity(nyq, 'Hz')} alias after sampling (the notches go to the aliases)")
    u = plant.stroke / abs(plant.pzt.dc_gain)
    out.append(f"the stroke {quantity(plant.stroke, plant.output_unit)} is the PZT's static response to "
               f"{quantity(u, plant.pzt.input_unit)} (the simulation's command limit)")
    if spec.family is None:
        out.append("no [family]: the design is chosen and scored on the nominal plant alone")
    return out


def check_dual(spec: Any) -> DualBuild:
    """Build and check a two-actuator file's plant, disturbances and family (module docstring).

    Parameters
    ----------
    spec : DualDesignSpec

    Returns
    -------
    DualBuild
        ``problems`` lists each with its key path (empty: the file is fine).
    """
    problems: list[str] = []
    plant = None
    try:
        plant = plant_of(spec)
    except (DvscError, ValueError, np.linalg.LinAlgError) as exc:
        problems.append(f"dual_stage: the plant cannot be sampled: {_first_line(exc)}")
    setup, more = setup_of(spec)
    problems += more
    problems += _constraint_problems(spec)
    if plant is not None and not math.isfinite(plant.pzt.dc_gain):
        problems.append("dual_stage.pzt.modes: the PZT has no finite static gain")
    names = tuple(n for n, *_ in member_specs(spec))
    notes = tuple(_notes(plant, spec)) if plant is not None and not problems else ()
    return DualBuild(plant, setup, names, notes, problems)


def settings_of(spec: Any) -> Any:
    """The :class:`~dvsc.pipeline.dual_design.DualSettings` of ``[dvsc]`` and ``[baseline]`` (design time).

    Parameters
    ----------
    spec : DualDesignSpec

    Returns
    -------
    DualSettings
    """
    # the design pipeline (~0.5 s of imports) is loaded when something is designed, not by `dvsc check`
    from ..pipeline.dual_design import DualSettings
    from ..pipeline.family import MarginFloors

    d, b = spec.dvsc, spec.baseline

    def vals(v: Any) -> tuple | None:
        from .schema_family import RangeSpec

        if v is None:
            return None
        return v.values(log=True) if isinstance(v, RangeSpec) else tuple(float(x) for x in v)

    return DualSettings(**d.grid(), layer_sigmas=float(d.layer_sigmas), switching=d.switching,
                        notch_depth_db=float(d.notch_depth_db) if d.notches else None,
                        integrator_hz=float(d.integrator_hz) if d.integrator else None, weights=d.weights,
                        floors=MarginFloors(gain_margin_db=d.gain_margin_db, phase_margin_deg=d.phase_margin_deg,
                                            peak_sensitivity_db=d.peak_sensitivity_db),
                        stroke_fraction=float(d.stroke_fraction), baseline_vcm_hz=vals(b.vcm_crossover_hz),
                        baseline_pzt_hz=vals(b.pzt_crossover_hz), baseline_phase_margin_deg=b.vcm_phase_margin_deg,
                        notch_margin_db=b.notch_margin_db, relax=d.relax)
