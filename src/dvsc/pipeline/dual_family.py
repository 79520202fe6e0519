"""The plant family of a dual-stage drive and every controller scored on it (issue 17).

:func:`dual_family` perturbs a :class:`~dvsc.models.dual_stage.DualStagePlant`
over temperature (every mode frequency and damping of both actuators:
:data:`TEMPERATURES`) and the PZT gain (+-5 % by default), product of both;
:func:`evaluate_dual_family` scores every controller on every member with
:func:`dvsc.analysis.mimo.mimo_analysis` and summarises each figure of
:data:`FAMILY_FIGURES` by its mean over the stable members and its worst value
(with the member named).
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any, ClassVar, Sequence

from .._format import num
from .._result import Result
from .._validate import as_positive
from ..analysis.mimo import MimoAnalysis, dual_loop, mimo_analysis
from ..errors import InputError
from .dual_current import loop_view
from .servo_parts import ServoSetup, family_figures

__all__ = ["TEMPERATURES", "dual_family", "FAMILY_FIGURES", "DualFamily", "evaluate_dual_family"]

#: Temperature corners: (name, factor on every mode frequency, factor on every damping) of both actuators.
TEMPERATURES = (("cold", 1.03, 0.8), ("room", 1.0, 1.0), ("hot", 0.97, 1.25))


def dual_family(plant: Any, *, temperatures: Sequence[tuple] = TEMPERATURES,
                pzt_gains: Sequence[float] = (0.95, 1.0, 1.05)) -> tuple[tuple[str, Any], ...]:
    """The family over temperature and PZT gain (product), as ``(name, DualStagePlant)`` pairs.

    Parameters
    ----------
    plant : DualStagePlant
        The nominal plant.
    temperatures : sequence of (name, frequency factor, damping factor)
    pzt_gains : sequence of float
        Factors on the PZT gain.

    Returns
    -------
    tuple of (str, DualStagePlant)
        Names such as ``"hot, PZT +5%"``.

    Raises
    ------
    InputError
        Not a dual-stage plant; bad factors.

    Examples
    --------
    >>> from dvsc.models.dual_stage import example_dual_stage
    >>> [n for n, _ in dual_family(example_dual_stage(), pzt_gains=(0.95, 1.05))][:2]
    ['cold, PZT -5%', 'cold, PZT +5%']
    """
    if not hasattr(plant, "perturbed"):
        raise InputError(f"plant must be a DualStagePlant; got {type(plant).__name__}")
    out = []
    for tname, f, z in temperatures:
        for g in pzt_gains:
            gv = as_positive(g, "pzt_gains")
            tag = "nominal" if gv == 1.0 else f"{(gv - 1) * 100:+.0f}%"
            member = plant.perturbed(vcm={"frequency": f, "damping": z}, pzt={"frequency": f, "damping": z, "gain": gv})
            out.append((f"{tname}, PZT {tag}", member))
    return tuple(out)


#: Per-member figures summarised over the family (and whether larger is worse).
FAMILY_FIGURES = {"three_sigma_percent": True, "three_sigma": True, "vcm_crossover_hz": False,
                  "pzt_crossover_hz": False, "crossover_hz": False, "pm_deg": False, "gm_db": False,
                  "peak_sensitivity_db": True, "peak_input_sensitivity_db": True, "stroke_fraction": True}


@dataclass(frozen=True, repr=False)
class DualFamily(Result):
    """Every controller on every member: analyses, mean and worst per figure, the worst member.

    Attributes
    ----------
    controllers, members : tuple of str
    rows : dict
        Controller -> tuple of :class:`~dvsc.analysis.mimo.MimoAnalysis` (members in order).
    mean, worst : dict
        Controller -> figure -> mean over the stable members / ``{"value", "member"}``.
    worst_member : dict
        Controller -> (name, why).
    n_stable : dict

    Examples
    --------
    >>> a = MimoAnalysis("B", "hot", True, None, 0.9, three_sigma=0.1, three_sigma_percent=5.0)
    >>> f = evaluate_dual_family((), {}, ServoSetup(), rows={"B": (a,)})
    >>> f.mean["B"]["three_sigma_percent"], f.worst_member["B"][0]
    (5.0, 'hot')
    """

    _plot_kind: ClassVar[str | None] = None

    controllers: tuple
    members: tuple
    rows: dict = field(metadata={"json": False})
    mean: dict
    worst: dict
    worst_member: dict
    n_stable: dict

    def to_dict(self) -> dict:
        d = super().to_dict()
        d["rows"] = {c: [r.to_dict() for r in rs] for c, rs in self.rows.items()}
        return d


def evaluate_dual_family(members: Sequence[tuple], controllers: dict, setup: ServoSetup, *,
                         rows: dict | None = None) -> DualFamily:
    """Every controller on every member (:func:`~dvsc.analysis.mimo.mimo_analysis`), mean and worst.

    Parameters
    ----------
    members : sequence of (name, DualStagePlant)
    controllers : dict
        Name -> MultiImplementedController, CurrentDvscController or DualBaseline (the nominal designs).
    setup : ServoSetup
    rows : dict, optional
        Precomputed analyses (name -> tuple of MimoAnalysis) instead of computing them.

    Returns
    -------
    DualFamily

    Raises
    ------
    InputError
        Repeated member names.

    Examples
    --------
    >>> from dvsc.models.dual_stage import toy_dual_stage
    >>> from dvsc.design.dual_baseline import tune_dual_baseline
    >>> from dvsc.models.disturbances import sensor_noise
    >>> p = toy_dual_stage()
    >>> b = tune_dual_baseline(p, vcm_crossover_hz=800.0, pzt_crossover_hz=2500.0)
    >>> f = evaluate_dual_family(dual_family(p, temperatures=[("room", 1.0, 1.0)], pzt_gains=[0.95, 1.05]),
    ...                          {"baseline": b}, ServoSetup(disturbances=(sensor_noise(1e-3),), track_pitch=0.1))
    >>> f.members, f.n_stable["baseline"]
    (('room, PZT -5%', 'room, PZT +5%'), 2)
    """
    names = [n for n, _ in members]
    if len(set(names)) != len(names):
        raise InputError(f"member names must be unique; got {names}")
    if rows is None:
        rows = {c: tuple(mimo_analysis(dual_loop(mp, loop_view(k), disturbances=setup.disturbances), name=c, member=mn,
                                       track_pitch=setup.track_pitch) for mn, mp in members)
                for c, k in controllers.items()}
    mean, worst, ns, worst_row = family_figures(rows, FAMILY_FIGURES, "gm_db")
    wm = {c: (b.member, f"closed loop UNSTABLE ({b.unstable_reason})" if not b.stable
              else f"largest 3-sigma PES {num(b.three_sigma)}") for c, b in worst_row.items()}
    mnames = tuple(names) if names else tuple(r.member for r in next(iter(rows.values()), ()))
    return DualFamily(tuple(rows), mnames, dict(rows), mean, worst, wm, ns)
