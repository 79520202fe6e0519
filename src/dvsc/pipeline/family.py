"""One design on a plant family: stability, margins and scenarios per member.

The controller (hyperplane ``G``, DVSC gains, observer ``H``) stays the
nominal design; each member is another sampled plant (same order). Per
member:

* **closed-loop stability inside the boundary layer**: the DVSC law is the
  linear feedback ``u = -F x_hat`` there (eq. 4.2; minus ``d_hat`` with
  feedforward), so the loop of the member plant with the nominal observer
  is linear, ``[x; xi](k+1) = A_cl [x; xi](k)``; stable when the spectral
  radius of ``A_cl`` is < 1 (:func:`member_loop`);
* **gain and phase margins and peak sensitivity** of the loop broken at the
  member plant's output, ``L = P_member K``;
* **scenario metrics** of the given scenarios simulated on the member plant
  (model mismatch: the observer and law keep the nominal model).

The summary gives the mean over members (of the values that exist) and the
worst case of each figure (smallest margin - for the gain margin the one
nearest 0 dB, either sign -, largest peak sensitivity / spectral radius /
error / settling time), and names the **worst member**: an unstable member
if there is one (largest spectral radius), else the one with the largest
peak sensitivity.

:class:`FamilyConstraint` turns the cheap per-member loop check into an
auto-rho constraint (issue 11.4): a rho is admissible only when its design
is stable with the margin floors on every member, and the reason names the
limiting member.
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from typing import Any, ClassVar

import control
import numpy as np

from .._format import db, deg
from .._result import Result
from ..errors import DvscError, InputError
from ._text import first_line
from .hyperplanes import margin_figures
from .plant import SampledPlant
from .scenarios import ObserverDesign, Scenario, run_scenario

__all__ = ["FamilyMember", "LoopCheck", "MemberResult", "FamilyResult", "MarginFloors", "FamilyConstraint",
           "inside_layer_loop", "member_loop", "evaluate_family"]

#: Figures where a larger value is worse (the others: smaller is worse).
WORSE_HIGH = frozenset({"spectral_radius", "peak_sensitivity_db", "settling_time", "peak_error", "rms", "three_sigma",
                        "off_track_percent", "peak_u", "rms_u", "fraction_outside", "final_error"})
#: Scenario metrics summarised over the family.
SCENARIO_FIGURES = ("settling_time", "peak_error", "rms", "off_track_percent", "peak_u", "fraction_outside")


@dataclass(frozen=True)
class FamilyMember:
    """One plant of the family.

    Parameters
    ----------
    name : str
    plant : SampledPlant
        Sampled like the nominal plant, same order.
    changes : mapping
        What differs from the nominal (for reports), e.g. ``{"plant.modes[1].frequency_hz": 1.1}``.

    Examples
    --------
    >>> from dvsc.pipeline.plant import discrete_plant
    >>> FamilyMember("nominal", discrete_plant([[1.0]], [[1.0]], [[1.0]], ts=0.1)).changes
    {}
    """

    name: str
    plant: SampledPlant
    changes: Mapping[str, float] = field(default_factory=dict)


def inside_layer_loop(member: SampledPlant, F: Any, observer: ObserverDesign, feedforward: bool = False
                      ) -> tuple[np.ndarray, control.StateSpace]:
    """``(A_cl, K)``: the linear loop inside the boundary layer and the compensator ``y -> -u``.

    Parameters
    ----------
    member : SampledPlant
        The plant the loop is closed around.
    F : array_like
        Nominal equivalent feedback (eq. 4.2), ``n`` entries.
    observer : ObserverDesign
        Nominal observer (possibly augmented).
    feedforward : bool
        Subtract the disturbance estimate.

    Returns
    -------
    (A_cl, K)

    Raises
    ------
    ValueError
        ``F`` with more entries than the observer has plant states.

    Examples
    --------
    >>> from dvsc.pipeline.plant import discrete_plant
    >>> from dvsc.simulate import Observer
    >>> p = discrete_plant([[1.0]], [[1.0]], [[1.0]], ts=0.1)
    >>> o = ObserverDesign(Observer.plant([[1.0]], [[1.0]], [[1.0]], [0.5]), np.array([0.5]), np.array([0.5]), "given")
    >>> Acl, K = inside_layer_loop(p, [0.5], o)
    >>> np.round(np.abs(np.linalg.eigvals(Acl)), 6).tolist()
    [0.5, 0.5]
    """
    o = observer.observer
    Fo = np.zeros(o.m)
    Fo[: o.n_x] = np.ravel(np.asarray(F, float))
    if feedforward:
        Fo = Fo + o.d_row
    Ao, Bo, Co, Ho = o.A, o.B, o.C, o.H
    Am, Bm, Cm = member.A, member.B[:, 0], member.C[0]
    Ak = Ao - np.outer(Ho, Co) - np.outer(Bo, Fo)
    Acl = np.block([[Am, -np.outer(Bm, Fo)], [np.outer(Ho, Cm), Ak]])
    return Acl, control.StateSpace(Ak, Ho[:, None], Fo[None, :], np.zeros((1, 1)), member.ts)


@dataclass(frozen=True, repr=False)
class LoopCheck(Result):
    """Stability and margins of one loop inside the boundary layer.

    Attributes
    ----------
    stable : bool
    spectral_radius : float
    gain_margin_db, phase_margin_deg, peak_sensitivity : float or None
    margin_note : str or None

    Examples
    --------
    >>> LoopCheck(True, 0.9, 12.0, 45.0, 1.5).peak_sensitivity_db > 3
    True
    """

    stable: bool
    spectral_radius: float
    gain_margin_db: float | None
    phase_margin_deg: float | None
    peak_sensitivity: float | None
    margin_note: str | None = None

    @property
    def peak_sensitivity_db(self) -> float | None:
        """``20 log10 max|S|``."""
        ps = self.peak_sensitivity
        return None if ps is None or ps <= 0 else 20 * math.log10(ps)


def member_loop(member: SampledPlant, F: Any, observer: ObserverDesign, *, feedforward: bool = False,
                omega: Any = None) -> LoopCheck:
    """The inside-the-layer loop of the nominal controller around ``member`` (no simulation).

    Parameters
    ----------
    member : SampledPlant
    F, observer, feedforward
        As :func:`inside_layer_loop`.
    omega : array_like, optional
        Margin search grid (rad/s).

    Returns
    -------
    LoopCheck

    Raises
    ------
    InputError
        A member whose order differs from the observer's plant model.

    Examples
    --------
    >>> from dvsc.pipeline.plant import discrete_plant
    >>> from dvsc.simulate import Observer
    >>> p = discrete_plant([[1.0]], [[1.0]], [[1.0]], ts=0.1)
    >>> o = ObserverDesign(Observer.plant([[1.0]], [[1.0]], [[1.0]], [0.5]), np.array([0.5]), np.array([0.5]), "given")
    >>> c = member_loop(p, [0.5], o)
    >>> c.stable, round(c.spectral_radius, 6)
    (True, 0.5)
    """
    n_x = observer.observer.n_x
    if member.n != n_x:
        raise InputError(f"the member has {member.n} states; the design model has {n_x}")
    Acl, K = inside_layer_loop(member, F, observer, feedforward)
    rad = float(np.max(np.abs(np.linalg.eigvals(Acl))))
    mf = margin_figures(member.statespace() * K, None if omega is None else np.asarray(omega, float))
    return LoopCheck(rad < 1.0, rad, mf["gain_margin_db"], mf["phase_margin_deg"], mf["peak_sensitivity"],
                     mf["margin_note"])


@dataclass(frozen=True, repr=False)
class MemberResult(Result):
    """One member's figures (None where a figure could not be computed; ``error`` says why).

    Attributes
    ----------
    name : str
    changes : dict
    stable : bool
    spectral_radius, gain_margin_db, phase_margin_deg, peak_sensitivity : float or None
    scenarios : dict
        Scenario name -> metrics (or ``{"error": ...}``).
    error : str or None

    Examples
    --------
    >>> MemberResult("hot", {}, False, 1.02, None, None, None, {}).peak_sensitivity_db is None
    True
    """

    name: str
    changes: dict
    stable: bool
    spectral_radius: float | None
    gain_margin_db: float | None
    phase_margin_deg: float | None
    peak_sensitivity: float | None
    scenarios: dict
    error: str | None = None

    @property
    def peak_sensitivity_db(self) -> float | None:
        """``20 log10 max|S|``."""
        ps = self.peak_sensitivity
        return None if ps is None or ps <= 0 else 20 * math.log10(ps)


@dataclass(frozen=True, repr=False)
class FamilyResult(Result):
    """Per-member results, mean and worst case of each figure, and the worst member.

    Attributes
    ----------
    members : tuple of MemberResult
    mean : dict
        Figure -> mean over the members where it exists.
    worst : dict
        Figure -> ``{"value": v, "member": name}``.
    worst_member, worst_reason : str
    all_stable : bool

    Examples
    --------
    >>> m = MemberResult("a", {}, True, 0.9, 10.0, 50.0, 1.5, {})
    >>> FamilyResult((m,), {"gain_margin_db": 10.0}, {"gain_margin_db": {"value": 10.0, "member": "a"}}, "a", "x",
    ...              True).summary()
    '1/1 members stable inside the boundary layer; gain margin: mean 10.0 dB, worst 10.0 dB (a); worst member: a (x)'
    """

    _plot_kind: ClassVar[str] = "family"

    members: tuple[MemberResult, ...]
    mean: dict
    worst: dict
    worst_member: str
    worst_reason: str
    all_stable: bool

    def summary(self) -> str:
        """One line: stable count, margins mean/worst, worst member."""
        ns = sum(m.stable for m in self.members)
        parts = [f"{ns}/{len(self.members)} members stable inside the boundary layer"]
        for key, label, fmt in (("gain_margin_db", "gain margin", db), ("phase_margin_deg", "phase margin", deg),
                                ("peak_sensitivity_db", "peak sensitivity", db)):
            if key in self.worst:
                w = self.worst[key]
                parts.append(f"{label}: mean {_level(self.mean[key], fmt)}, worst {fmt(w['value'])} ({w['member']})")
        parts.append(f"worst member: {self.worst_member} ({self.worst_reason})")
        return "; ".join(parts)


def _member(fm: FamilyMember, F: Any, G: Any, params: Any, observer: ObserverDesign, nominal: SampledPlant,
            scenarios: Sequence[Scenario], omega: Any, opts: dict[str, Any]) -> MemberResult:
    try:
        c = member_loop(fm.plant, F, observer, feedforward=opts["feedforward"], omega=omega)
    except (DvscError, ValueError, np.linalg.LinAlgError) as exc:
        return MemberResult(fm.name, dict(fm.changes), False, None, None, None, None, {}, error=first_line(exc))
    sc: dict[str, Any] = {}
    for s in scenarios:
        try:
            sc[s.name] = run_scenario(s, nominal, observer, G, params, sim_plant=fm.plant, **opts).metrics
        except (DvscError, ValueError, np.linalg.LinAlgError) as exc:
            sc[s.name] = {"error": first_line(exc)}
    return MemberResult(fm.name, dict(fm.changes), c.stable, c.spectral_radius, c.gain_margin_db, c.phase_margin_deg,
                        c.peak_sensitivity, sc)


def _figures(members: Sequence[MemberResult]) -> dict[str, list[tuple[float, str]]]:
    figs: dict[str, list[tuple[float, str]]] = {}

    def add(key: str, v: Any, name: str) -> None:
        if v is not None and not isinstance(v, bool) and not (isinstance(v, float) and math.isnan(v)):
            figs.setdefault(key, []).append((float(v), name))

    for m in members:
        for key in ("spectral_radius", "gain_margin_db", "phase_margin_deg", "peak_sensitivity_db"):
            add(key, getattr(m, key), m.name)
        for nm, met in m.scenarios.items():
            for k in SCENARIO_FIGURES:
                if k in met:
                    add(f"{nm}.{k}", math.inf if k == "settling_time" and met[k] is None else met[k], m.name)
    return figs


def _summarise(members: Sequence[MemberResult]) -> tuple[dict, dict]:
    mean, worst = {}, {}
    for key, vals in _figures(members).items():
        base = key.split(".")[-1]
        fin = [v for v, _ in vals if math.isfinite(v)]
        mean[key] = float(np.mean(fin)) if fin else None
        if base == "gain_margin_db":  # distance from 0 dB either way (a conditionally stable loop has gm < 1)
            v, n = min(vals, key=lambda t: abs(t[0]))
        else:
            v, n = max(vals) if base in WORSE_HIGH else min(vals)
        worst[key] = {"value": v, "member": n}
    return mean, worst


def _worst_member(members: Sequence[MemberResult]) -> tuple[str, str]:
    unstable = [m for m in members if not m.stable]
    if unstable:
        wm = max(unstable, key=lambda m: math.inf if m.spectral_radius is None else m.spectral_radius)
        if wm.error is not None:
            return wm.name, f"could not be evaluated: {wm.error}"
        return wm.name, f"unstable inside the boundary layer, spectral radius {wm.spectral_radius:.4g}"
    wm = max(members, key=lambda m: -math.inf if m.peak_sensitivity is None else m.peak_sensitivity)
    return wm.name, ("largest peak sensitivity " + db(wm.peak_sensitivity_db) if wm.peak_sensitivity_db is not None
                     else "no peak sensitivity could be computed")


def evaluate_family(nominal: SampledPlant, members: Sequence[FamilyMember], F: Any, G: Any, params: Any,
                    observer: ObserverDesign, *, omega: Any = None, scenarios: Sequence[Scenario] = (),
                    feedforward: bool = False, switching: str = "sat", method: str = "kernel") -> FamilyResult:
    """Evaluate the nominal design on every family member (module docstring).

    Parameters
    ----------
    nominal : SampledPlant
        The design model (controller and observer model).
    members : sequence of FamilyMember
    F, G : array_like
        Equivalent feedback and hyperplane row of the design.
    params : DvscParameters
    observer : ObserverDesign
    omega : array_like, optional
        Margin search grid (rad/s).
    scenarios : sequence of Scenario
        Simulated on every member.
    feedforward : bool
    switching : {"sat", "sgn"}
    method : {"kernel", "reference"}

    Returns
    -------
    FamilyResult

    Raises
    ------
    InputError
        No members, or two members with one name.

    Examples
    --------
    >>> from dvsc.pipeline.plant import model_plant
    >>> from dvsc.pipeline.target import design_target
    >>> from dvsc.pipeline.hyperplanes import design_hyperplanes, dvsc_parameters
    >>> from dvsc.pipeline.scenarios import design_observer
    >>> p = model_plant("disk-drive", ts=40e-6)
    >>> t = design_target(p, G=[0.05, 0, 0, 0], Q=[1, 0, 0, 0])
    >>> (d,) = design_hyperplanes(p, t.H, -0.92, rhos=[1e14])
    >>> fam = [FamilyMember(f"J x{k}", model_plant("disk-drive", {"J": 5e-5 * k}, ts=40e-6)) for k in (0.8, 1.25)]
    >>> r = evaluate_family(p, fam, d.F, d.G, dvsc_parameters(alpha=-0.92, dt=40e-6, phi=40e-6), design_observer(p, t))
    >>> r.all_stable, len(r.members)
    (True, 2)
    """
    if not members:
        raise InputError("members must contain at least one family member")
    names = [m.name for m in members]
    dup = sorted({n for n in names if names.count(n) > 1})
    if dup:
        raise InputError(f"family member names must be unique; repeated: {', '.join(dup)}")
    opts = {"feedforward": feedforward, "switching": switching, "method": method}
    out = tuple(_member(fm, F, G, params, observer, nominal, scenarios, omega, opts) for fm in members)
    mean, worst = _summarise(out)
    wname, why = _worst_member(out)
    return FamilyResult(out, mean, worst, wname, why, all(m.stable for m in out))


@dataclass(frozen=True)
class MarginFloors:
    """Margin floors a design must meet on every member (None: no floor).

    Parameters
    ----------
    gain_margin_db : float, optional
        Smallest |GM| in dB.
    phase_margin_deg : float, optional
    peak_sensitivity_db : float, optional
        Largest max|S| in dB (a ceiling).

    Examples
    --------
    >>> MarginFloors(gain_margin_db=6.0).phase_margin_deg is None
    True
    """

    gain_margin_db: float | None = None
    phase_margin_deg: float | None = None
    peak_sensitivity_db: float | None = None  # a ceiling


def _level(x: float | None, fmt: Any) -> str:
    return "none" if x is None else fmt(x)


class FamilyConstraint:
    """Auto-rho constraint: the design must be stable, with ``floors``, on every member.

    ``constraint(rho, design)`` returns None when every member accepts the
    design's ``F``, else a reason naming the first limiting member.

    Parameters
    ----------
    members : sequence of FamilyMember
    observer : ObserverDesign
        Nominal observer (it does not depend on rho).
    floors : MarginFloors
    feedforward : bool
    omega : array_like, optional

    Examples
    --------
    >>> from dvsc.pipeline.plant import model_plant
    >>> from dvsc.pipeline.target import design_target
    >>> from dvsc.pipeline.hyperplanes import design_hyperplanes
    >>> from dvsc.pipeline.scenarios import design_observer
    >>> p = model_plant("disk-drive", ts=40e-6)
    >>> t = design_target(p, G=[0.05, 0, 0, 0], Q=[1, 0, 0, 0])
    >>> (d,) = design_hyperplanes(p, t.H, -0.92, rhos=[1e14])
    >>> c = FamilyConstraint([FamilyMember("nominal", p)], design_observer(p, t), MarginFloors(phase_margin_deg=90))
    >>> c(1e14, d)
    "member 'nominal': phase margin 84.3 deg below the floor 90.0 deg"
    """

    def __init__(self, members: Sequence[FamilyMember], observer: ObserverDesign, floors: MarginFloors = MarginFloors(),
                 *, feedforward: bool = False, omega: Any = None) -> None:
        if not members:
            raise InputError("members must contain at least one family member")
        self.members, self.observer, self.floors = tuple(members), observer, floors
        self.feedforward, self.omega = feedforward, omega

    def _reject(self, c: LoopCheck) -> str | None:
        f = self.floors
        if not c.stable:
            return f"unstable inside the boundary layer (spectral radius {c.spectral_radius:.4g})"
        if f.gain_margin_db is not None and (c.gain_margin_db is None or abs(c.gain_margin_db) < f.gain_margin_db):
            return f"gain margin {_level(c.gain_margin_db, db)} below the floor {db(f.gain_margin_db)}"
        if f.phase_margin_deg is not None and (c.phase_margin_deg is None or c.phase_margin_deg < f.phase_margin_deg):
            return f"phase margin {_level(c.phase_margin_deg, deg)} below the floor {deg(f.phase_margin_deg)}"
        ps, top = c.peak_sensitivity_db, f.peak_sensitivity_db
        if top is not None and (ps is None or ps > top):
            return f"peak sensitivity {_level(ps, db)} above the ceiling {db(top)}"
        return None

    def __call__(self, rho: float, design: Any) -> str | None:
        for m in self.members:
            try:
                why = self._reject(member_loop(m.plant, design.F, self.observer, feedforward=self.feedforward,
                                               omega=self.omega))
            except (DvscError, ValueError, np.linalg.LinAlgError) as exc:
                why = f"could not be evaluated: {first_line(exc)}"
            if why:
                return f"member {m.name!r}: {why}"
        return None
