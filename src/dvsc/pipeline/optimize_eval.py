"""Scoring a controller on a plant and its family: analytic 3-sigma PES and margins of the implemented loop.

Every controller - a DVSC :class:`~dvsc.design.implemented.ImplementedController`,
a :class:`~dvsc.design.baseline.BaselineController` (PID + notches), the LQG
controller of :mod:`dvsc.pipeline.lqg` - is closed around each plant with
:func:`dvsc.analysis.servo.servo_loop` and scored on the same figures:

* 3-sigma PES from the disturbance models (:func:`dvsc.analysis.pes.three_sigma_pes`,
  analytic: RRO per harmonic, noise from the Lyapunov equation), in output
  units and in % of the track pitch;
* margins at the first crossover and the peak of ``|S|`` of the loop broken
  at the plant input: **screened** on a fixed log grid
  (:data:`SCREEN_POINTS` points plus points at every lightly damped pole, by
  :func:`dvsc.analysis.margins.margins` on the frequency response), or
  **exact** (:func:`dvsc.analysis.servo.loop_margins`: refined crossings and
  peak). A search screens every candidate and verifies its choice exactly.

The **criterion** is the PES of the nominal plant (``over="nominal"``), the
worst member's (``"worst"``; the nominal is one of the plants) or the mean
(``"mean"``). **Margin floors** (:data:`DEFAULT_FLOORS`: GM >= 6 dB, PM >= 30
deg, peak ``|S|`` <= 6 dB) must hold on every plant the criterion covers.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np

from .._format import db, deg, num, percent
from .._result import Result
from .._validate import as_positive
from ..analysis.closedloop import add_pole_points
from ..analysis.margins import margins
from ..analysis.pes import three_sigma_pes
from ..analysis.servo import ServoLoop, loop_margins, servo_loop
from ..errors import InputError
from ..lti.freqresp import ReducedSystems
from ..models.disturbances import as_disturbances
from .family import FamilyMember, MarginFloors
from .plant import SampledPlant

__all__ = ["MemberScore", "ControllerScore", "LoopEvaluator", "floor_reason", "DEFAULT_FLOORS", "SCREEN_POINTS", "OVER"]

#: Documented default margin floors of the PES search (issue 11.5).
DEFAULT_FLOORS = MarginFloors(gain_margin_db=6.0, phase_margin_deg=30.0, peak_sensitivity_db=6.0)
#: Log-spaced points of the screening grid (4 decades below Nyquist), plus points at every lightly damped pole;
#: on the demo drive the screened GM / PM / peak |S| agree with the exact ones to < 0.01 dB / 0.01 deg.
SCREEN_POINTS = 800
#: Decades below Nyquist spanned by the screening grid.
SCREEN_DECADES = 4.0
#: What the criterion covers.
OVER = ("nominal", "worst", "mean")


@dataclass(frozen=True, repr=False)
class MemberScore(Result):
    """One plant's figures under one controller.

    Attributes
    ----------
    name : str
    stable : bool
    three_sigma : float
        3-sigma PES in output units (``inf`` when unstable).
    three_sigma_percent : float or None
        In % of the track pitch.
    gain_margin_db, phase_margin_deg, peak_sensitivity_db : float or None
        None when not computed or unstable.
    exact : bool
        Margins from :func:`~dvsc.analysis.servo.loop_margins` (else screened on a grid, or not computed).
    spectral_radius : float

    Examples
    --------
    >>> MemberScore("nominal", True, 0.04, 4.0, 10.0, 40.0, 3.0, True, 0.99).margins_known
    True
    """

    name: str
    stable: bool
    three_sigma: float
    three_sigma_percent: float | None
    gain_margin_db: float | None
    phase_margin_deg: float | None
    peak_sensitivity_db: float | None
    exact: bool
    spectral_radius: float

    @property
    def margins_known(self) -> bool:
        """Margins were computed (screened or exact) on a stable loop."""
        return self.stable and self.phase_margin_deg is not None


def floor_reason(m: MemberScore, floors: MarginFloors) -> str | None:
    """Why ``m`` fails the floors (None when it meets them; margins must be known).

    Parameters
    ----------
    m : MemberScore
    floors : MarginFloors

    Returns
    -------
    str or None

    Raises
    ------
    InputError
        Never for valid arguments (kept for the docstring contract).

    Examples
    --------
    >>> floor_reason(MemberScore("a", True, 1.0, None, 4.0, 40.0, 3.0, True, 0.9), DEFAULT_FLOORS)
    "member 'a': gain margin 4.0 dB below the floor 6.0 dB"
    """
    if not m.stable:
        return f"member {m.name!r}: closed loop unstable (spectral radius {m.spectral_radius:.6g})"
    if floors.gain_margin_db is not None and m.gain_margin_db is not None and m.gain_margin_db < floors.gain_margin_db:
        return f"member {m.name!r}: gain margin {db(m.gain_margin_db)} below the floor {db(floors.gain_margin_db)}"
    if (floors.phase_margin_deg is not None and m.phase_margin_deg is not None
            and m.phase_margin_deg < floors.phase_margin_deg):
        return (f"member {m.name!r}: phase margin {deg(m.phase_margin_deg)} below the floor "
                f"{deg(floors.phase_margin_deg)}")
    if (floors.peak_sensitivity_db is not None and m.peak_sensitivity_db is not None
            and m.peak_sensitivity_db > floors.peak_sensitivity_db):
        return (f"member {m.name!r}: peak |S| {db(m.peak_sensitivity_db)} above the ceiling "
                f"{db(floors.peak_sensitivity_db)}")
    return None


@dataclass(frozen=True, repr=False)
class ControllerScore(Result):
    """A controller's figures over the plants, the criterion and whether the floors hold.

    Attributes
    ----------
    name : str
    over : str
    criterion : float
        PES (output units) the search minimizes: nominal, worst or mean.
    members : tuple of MemberScore
        The nominal plant first.
    mean_pes, worst_pes : float
        Over the plants the criterion covers (output units).
    worst_member : str
    feasible : bool
        Stable with the floors on every covered plant.
    reason : str or None
        The first failure (names the member).
    track_pitch : float or None

    Examples
    --------
    >>> m = MemberScore("nominal", True, 0.04, 4.0, 10.0, 40.0, 3.0, True, 0.99)
    >>> s = ControllerScore("x", "nominal", 0.04, (m,), 0.04, 0.04, "nominal", True, None, 1.0)
    >>> s.criterion_percent
    4.0
    """

    name: str
    over: str
    criterion: float
    members: tuple
    mean_pes: float
    worst_pes: float
    worst_member: str
    feasible: bool
    reason: str | None
    track_pitch: float | None

    @property
    def criterion_percent(self) -> float | None:
        """The criterion in % of the track pitch."""
        return None if self.track_pitch is None else 100.0 * self.criterion / self.track_pitch

    def percent(self, x: float) -> float | None:
        """``x`` (output units) in % of the track pitch."""
        return None if self.track_pitch is None else 100.0 * x / self.track_pitch

    def summary(self) -> str:
        """One line: criterion, mean / worst PES and the floors verdict."""
        f = (lambda x: percent(self.percent(x))) if self.track_pitch else num  # noqa: E731
        verdict = "meets the floors" if self.feasible else f"FAILS: {self.reason}"
        return (f"{self.name}: 3-sigma PES {self.over} {f(self.criterion)} (mean {f(self.mean_pes)}, worst "
                f"{f(self.worst_pes)} on {self.worst_member}); {verdict}")


class LoopEvaluator:
    """Closes controllers around the nominal plant and the family and scores them (module docstring).

    Parameters
    ----------
    plant : SampledPlant
        The nominal plant (the design model).
    disturbances : disturbance models
    members : sequence of FamilyMember, optional
        Further plants (the family).
    over : {"nominal", "worst", "mean"}
    floors : MarginFloors
    track_pitch : float, optional
        Output units.
    output : {"pes", "off_track"}
    input_blocks, output_blocks : sequence of FixedBlock
        Blocks of the loop outside the controller.

    Attributes
    ----------
    plants : tuple of (name, SampledPlant)
        Nominal first.
    loops_built : int

    Raises
    ------
    InputError
        Bad ``over`` or a member of another order.

    Examples
    --------
    >>> import control
    >>> from dvsc.design.baseline import pid
    >>> from dvsc.models.disturbances import sensor_noise
    >>> from dvsc.pipeline.plant import discrete_plant
    >>> p = discrete_plant([[0.5]], [[1.0]], [[1.0]], ts=1e-3)
    >>> ev = LoopEvaluator(p, [sensor_noise(0.1)], track_pitch=1.0, floors=MarginFloors())
    >>> round(ev.score(pid(0.25, 0.0, 0.0, 1e-3), "P").criterion, 6)
    0.309839
    """

    def __init__(self, plant: SampledPlant, disturbances: Any, members: Sequence[FamilyMember] = (), *,
                 over: str = "worst", floors: MarginFloors = DEFAULT_FLOORS, track_pitch: float | None = None,
                 output: str = "pes", input_blocks: Sequence[Any] = (), output_blocks: Sequence[Any] = ()) -> None:
        if over not in OVER:
            raise InputError(f"over must be one of {', '.join(OVER)}; got {over!r}")
        for m in members:
            if m.plant.n != plant.n:
                raise InputError(f"family member {m.name!r} has {m.plant.n} states; the plant has {plant.n}")
        self.plant, self.disturbances = plant, as_disturbances(disturbances)
        self.plants = (("nominal", plant),) + tuple((m.name, m.plant) for m in members)
        self.over, self.floors, self.output = over, floors, output
        self.track_pitch = None if track_pitch is None else as_positive(track_pitch, "track_pitch")
        self.input_blocks, self.output_blocks = tuple(input_blocks), tuple(output_blocks)
        nyq = math.pi / plant.ts
        self._grid = np.logspace(math.log10(nyq) - SCREEN_DECADES, math.log10(nyq), SCREEN_POINTS)
        self.loops_built = 0

    @property
    def covered(self) -> tuple:
        """Indices of the plants the criterion and the floors cover."""
        return (0,) if self.over == "nominal" else tuple(range(len(self.plants)))

    def loop(self, controller: Any, i: int) -> ServoLoop:
        """The servo loop of ``controller`` around plant ``i``."""
        p = self.plants[i][1]
        self.loops_built += 1
        return servo_loop((p.A, p.B, p.C, p.D), controller, disturbances=self.disturbances,
                          input_blocks=self.input_blocks, output_blocks=self.output_blocks, ts=p.ts)

    def pes(self, loop: ServoLoop) -> float:
        """3-sigma of the scored output (output units; ``inf`` when unstable)."""
        return three_sigma_pes(loop, output=self.output)  # type: ignore[arg-type]

    def _member(self, name: str, loop: ServoLoop, three: float, how: str | None) -> MemberScore:
        pct = None if self.track_pitch is None else 100.0 * three / self.track_pitch
        rad = loop.spectral_radius
        if how is None or not math.isfinite(three):
            return MemberScore(name, bool(loop.stable), three, pct, None, None, None, False, rad)
        if how == "exact":
            m = loop_margins(loop)
        else:
            w = add_pole_points(self._grid, np.concatenate([loop.poles, np.linalg.eigvals(loop.L[0])]), loop.ts)
            m = margins(ReducedSystems(*loop.L, dt=loop.ts)(w)[:, 0, 0], omega=w, closed_loop_poles=loop.poles,
                        dt=loop.ts)
        return MemberScore(name, bool(m.closed_loop_stable), three, pct, m.gm_db, m.pm, m.peak_sensitivity_db,
                           how == "exact", rad)

    def members(self, controller: Any, *, margins_how: str | None = "screen",
                which: Sequence[int] | None = None) -> tuple[MemberScore, ...]:
        """Scores on the plants ``which`` (default: all); ``margins_how`` in {"screen", "exact", None}."""
        out = []
        for i in (range(len(self.plants)) if which is None else which):
            loop = self.loop(controller, i)
            three = self.pes(loop) if loop.stable else math.inf
            out.append(self._member(self.plants[i][0], loop, three, margins_how))
        return tuple(out)

    def combine(self, name: str, members: Sequence[MemberScore]) -> ControllerScore:
        """The criterion and the floors verdict from member scores (the covered plants)."""
        cov = [members[i] for i in self.covered if i < len(members)]
        vals = [m.three_sigma for m in cov]
        worst = max(cov, key=lambda m: m.three_sigma)
        mean = float(np.mean(vals)) if all(math.isfinite(v) for v in vals) else math.inf
        crit = {"nominal": cov[0].three_sigma, "worst": worst.three_sigma, "mean": mean}[self.over]
        reason = next((r for r in (floor_reason(m, self.floors) for m in cov) if r), None)
        if reason is None and not all(m.margins_known for m in cov):
            reason = "margins not computed"
        return ControllerScore(name, self.over, float(crit), tuple(members), mean, float(worst.three_sigma),
                               worst.name, reason is None, reason, self.track_pitch)

    def score(self, controller: Any, name: str, *, exact: bool = True) -> ControllerScore:
        """Score ``controller`` on every plant (margins exact or screened)."""
        return self.combine(name, self.members(controller, margins_how="exact" if exact else "screen"))
