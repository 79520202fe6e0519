"""The result of the PES search: every grid point, the choice, the trade-off and the comparisons.

:class:`PesSearchResult` keeps the criterion of every grid point
(``criterion[t, i, j]`` for target ``t``, ``alphas[i]``, ``rhos[j]``), the
floors verdict where it was screened, the PES-optimal design with its exact
score and boundary layer, the plain qLTR seed's score, the LQG designs and
the baseline: :meth:`PesSearchResult.table` is the comparison a drive
engineer reads, :meth:`~PesSearchResult.tradeoff_table` the trade-off as a
table, :meth:`~PesSearchResult.versus_alpha` / :meth:`~PesSearchResult.versus_rho`
its curves (``.plot()``,
:func:`dvsc.report.draw_rules.plot_rules_pes_search`).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Any, ClassVar

import numpy as np

from .._format import db, deg, num, percent
from .._result import Result

__all__ = ["SearchPoint", "PesSearchResult", "floors_text"]


@dataclass(frozen=True, repr=False)
class SearchPoint(Result):
    """One candidate: target index, alpha, rho and its figures.

    Attributes
    ----------
    target : int
    alpha, rho_relative, rho : float
    criterion : float
        Output units (``inf``: unstable on a covered plant, or no design).
    feasible : bool or None
        Screened floors verdict (None: not screened).
    reason : str or None
        Why it fails the floors (names the member).
    nominal_pes, worst_pes, mean_pes : float
    failure : str or None
        Why no hyperplane exists.

    Examples
    --------
    >>> SearchPoint(0, -0.5, 1e4, 2e3, 0.04, True, None, 0.04, 0.04, 0.04, None).feasible
    True
    """

    target: int
    alpha: float
    rho_relative: float
    rho: float
    criterion: float
    feasible: bool | None
    reason: str | None
    nominal_pes: float
    worst_pes: float
    mean_pes: float
    failure: str | None = None


def floors_text(floors: Any) -> str:
    """``"GM >= 6.0 dB, PM >= 30.0 deg, peak |S| <= 6.0 dB"`` (the floors that are set).

    Parameters
    ----------
    floors : MarginFloors

    Returns
    -------
    str

    Raises
    ------
    AttributeError
        ``floors`` without the three floor attributes.

    Examples
    --------
    >>> from dvsc.pipeline.family import MarginFloors
    >>> floors_text(MarginFloors(phase_margin_deg=30.0))
    'PM >= 30.0 deg'
    """
    parts = []
    if floors.gain_margin_db is not None:
        parts.append(f"GM >= {db(floors.gain_margin_db)}")
    if floors.phase_margin_deg is not None:
        parts.append(f"PM >= {deg(floors.phase_margin_deg)}")
    if floors.peak_sensitivity_db is not None:
        parts.append(f"peak |S| <= {db(floors.peak_sensitivity_db)}")
    return ", ".join(parts) or "no floors"


def _pct(x: float | None, pitch: float | None) -> str:
    if x is None:
        return "-"
    if not math.isfinite(x):
        return "unstable"
    return percent(100.0 * x / pitch) if pitch else num(x)


@dataclass(frozen=True, repr=False)
class PesSearchResult(Result):
    """The PES search (module docstring).

    Attributes
    ----------
    alphas, rhos : ndarray
        The grid (rhos relative to the plant's gain scale).
    targets : tuple of str
        Target filter labels.
    criterion : ndarray
        ``(len(targets), len(alphas), len(rhos))`` (output units).
    feasible : ndarray of int
        Same shape: 1 meets the floors (screened), 0 fails, -1 not screened.
    points : tuple of SearchPoint
        Every candidate scored (grid, seed and refinement points).
    best : SearchPoint or None
    best_score : ControllerScore or None
        Its exact score on every plant.
    phi : PhiChoice or None
        Its boundary layer from the noise.
    seed : SearchPoint or None
    seed_score : ControllerScore or None
        The seed design (the plain qLTR design) scored alike.
    lqg : tuple of LqgSearch
        Prediction and current forms.
    baseline : ControllerScore or None
    over : str
    floors : MarginFloors
    track_pitch : float or None
    rho_unit : float
        ``rho = rho_rel * rho_unit``.
    evaluations, designs, screened, exact : int
        Candidates scored, hyperplanes designed, margin screens and exact checks.
    cpu_seconds : float
    message : str
    best_stable : SearchPoint or None
        The least criterion of a design stable on every covered plant, floors or not
        (screened: ``reason`` says which floor it misses).
    form_best : tuple of (str, SearchPoint, ControllerScore)
        With several observer forms searched: the best design of each form.
    best_design : dict
        The choice (not in ``to_dict``): ``G``, ``F`` in the plant's coordinates; ``controller``
        (the implemented DVSC controller, its model in balanced coordinates: the same loop);
        ``hyperplane_balanced``, ``target_balanced``, ``observer_balanced``, ``state_scaling``.

    Examples
    --------
    >>> from dvsc.pipeline.family import MarginFloors
    >>> pt = SearchPoint(0, -0.5, 1e4, 2e3, 0.04, True, None, 0.04, 0.04, 0.04)
    >>> r = PesSearchResult(np.array([-0.5]), np.array([1e4]), ("t",), np.array([[[0.04]]]), np.array([[[1]]]),
    ...                     (pt,), pt, None, None, None, None, (), None, "worst", MarginFloors(), 1.0, 1.0,
    ...                     1, 1, 1, 0, 0.1, "x")
    >>> r.versus_alpha()[1].tolist()
    [0.04]
    """

    _plot_kind: ClassVar[str] = "rules_pes_search"

    alphas: np.ndarray
    rhos: np.ndarray
    targets: tuple
    criterion: np.ndarray
    feasible: np.ndarray
    points: tuple
    best: SearchPoint | None
    best_score: Any
    phi: Any
    seed: SearchPoint | None
    seed_score: Any
    lqg: tuple
    baseline: Any
    over: str
    floors: Any
    track_pitch: float | None
    rho_unit: float
    evaluations: int
    designs: int
    screened: int
    exact: int
    cpu_seconds: float
    message: str
    best_design: dict = field(default_factory=dict, repr=False, metadata={"json": False})
    best_stable: SearchPoint | None = None
    form_best: tuple = ()

    def _masked(self) -> np.ndarray:
        return np.where(self.feasible == 1, self.criterion, np.inf)

    def versus_alpha(self) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """``(alphas, best screened-feasible criterion per alpha, best criterion per alpha regardless of floors)``."""
        return self.alphas, np.min(self._masked(), axis=(0, 2)), np.min(self.criterion, axis=(0, 2))

    def versus_rho(self) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """``(rhos, best feasible criterion per rho, best criterion per rho regardless of floors)``."""
        return self.rhos, np.min(self._masked(), axis=(0, 1)), np.min(self.criterion, axis=(0, 1))

    def tradeoff_table(self) -> tuple[list[str], list[list[str]]]:
        """The trade-off as rows: per alpha, then per rho, the best criterion meeting the floors and regardless."""
        header = ["axis", "value", "best meeting the floors", "best, floors ignored"]
        rows = []
        for axis, (xs, feas, free) in (("alpha", self.versus_alpha()), ("rho_rel", self.versus_rho())):
            for x, f, g in zip(xs, feas, free):
                rows.append([axis, num(float(x)), _pct(float(f), self.track_pitch) if math.isfinite(f) else "none",
                             _pct(float(g), self.track_pitch)])
        return header, rows

    def table(self) -> tuple[list[str], list[list[str]]]:
        """The comparison: each controller's 3-sigma PES (nominal, mean, worst), worst margins, floors."""
        header = ["controller", "nominal", "mean", "worst", "worst member", "GM", "PM", "peak |S|", "floors"]
        rows = []

        def add(label: str, s: Any) -> None:
            if s is None:
                return
            cov = s.members
            gm = [m.gain_margin_db for m in cov if m.gain_margin_db is not None]
            pm = [m.phase_margin_deg for m in cov if m.phase_margin_deg is not None]
            ps = [m.peak_sensitivity_db for m in cov if m.peak_sensitivity_db is not None]
            rows.append([label, _pct(cov[0].three_sigma, self.track_pitch), _pct(s.mean_pes, self.track_pitch),
                         _pct(s.worst_pes, self.track_pitch), s.worst_member, db(min(gm)) if gm else "-",
                         deg(min(pm)) if pm else "-", db(max(ps)) if ps else "-",
                         "met" if s.feasible else f"FAILED ({s.reason})"])

        if self.best is not None:
            b = self.best
            add(f"DVSC PES-optimal (alpha {num(b.alpha)}, rho_rel {num(b.rho_relative)}, {self.targets[b.target]})",
                self.best_score)
        elif self.best_stable is not None:
            b = self.best_stable
            rows.append([f"DVSC least PES, stable (alpha {num(b.alpha)}, rho_rel {num(b.rho_relative)}, "
                         f"{self.targets[b.target]})", _pct(b.nominal_pes, self.track_pitch),
                         _pct(b.mean_pes, self.track_pitch), _pct(b.worst_pes, self.track_pitch), "-", "-", "-", "-",
                         f"FAILED ({b.reason})"])
        for form, pt, sc in self.form_best:
            add(f"DVSC best, {form} observer (alpha {num(pt.alpha)}, rho_rel {num(pt.rho_relative)})", sc)
        if self.seed is not None:
            add(f"DVSC plain qLTR (alpha {num(self.seed.alpha)}, rho_rel {num(self.seed.rho_relative)})",
                self.seed_score)
        for q in self.lqg:
            add(f"LQG {q.form} form" + ("" if q.best is None else f" (rho_rel {num(q.best.rho_relative)})"), q.score)
        if self.baseline is not None:
            add(f"baseline {self.baseline.name}", self.baseline)
        return header, rows

    def summary(self) -> str:
        """One line: the choice and its score, or why there is none."""
        return self.message

    @classmethod
    def build(cls, search: Any, grid: list, alphas: list, rhos: list, targets: list, best: Any, seed_key: Any,
              seed_score: Any, phi: Any, lqg: tuple, baseline: Any, ev: Any, bal: Any, cpu: float,
              stable: Any = None, per_form: tuple = ()) -> "PesSearchResult":
        """Assemble from the search state (:func:`dvsc.pipeline.optimize.pes_search`)."""
        nt, na, nr = len(targets), len(alphas), len(rhos)
        crit = np.full((nt, na, nr), np.inf)
        feas = np.full((nt, na, nr), -1, dtype=int)
        for t, a, r in grid:
            pt = search.points[(t, a, r)]
            i, j = alphas.index(a), rhos.index(r)
            crit[t, i, j] = pt.criterion
            feas[t, i, j] = -1 if pt.feasible is None else int(pt.feasible)
        pts = tuple(search.points.values())
        bp = None if best is None else search.points[best]
        bs = None if best is None else search.exact(best)
        design: dict = {}
        if best is not None:
            d = search.designs(best[1], best[2])
            tg = search.targets[best[0]]
            design = {"G": bal.row_to_original(d.G), "F": bal.row_to_original(d.F), "hyperplane_balanced": d,
                      "state_scaling": bal.T, "target_balanced": tg.target, "observer_balanced": tg.observer,
                      "controller": search.controllers[best]}
        pitch = ev.track_pitch
        sp = None if stable is None else search.points[stable]
        if bp is None:
            msg = (f"no design on the grid meets the floors ({floors_text(ev.floors)}) on the "
                   f"{'nominal plant' if ev.over == 'nominal' else 'family'}")
            if sp is not None:
                msg += (f"; the least PES of a design stable on every covered plant is {_pct(sp.criterion, pitch)} "
                        f"(alpha = {num(sp.alpha)}, rho_rel = {num(sp.rho_relative)}, {targets[sp.target].label}: "
                        f"{sp.reason})")
            if baseline is not None:
                msg += f"; baseline {_pct(baseline.criterion, pitch)}"
        else:
            msg = (f"PES-optimal DVSC: alpha = {num(bp.alpha)}, rho_rel = {num(bp.rho_relative)}, "
                   f"{targets[bp.target].label}: 3-sigma PES {ev.over} {_pct(bs.criterion, pitch)} "
                   f"(nominal {_pct(bs.members[0].three_sigma, pitch)}, worst {_pct(bs.worst_pes, pitch)} on "
                   f"{bs.worst_member})")
            if seed_score is not None:
                msg += f"; plain qLTR {_pct(seed_score.criterion, pitch)}"
            for q in lqg:
                if q.score is not None:
                    msg += f"; LQG {q.form} {_pct(q.score.criterion, pitch)}"
            if baseline is not None:
                msg += f"; baseline {_pct(baseline.criterion, pitch)}"
        screened = sum(1 for p in pts if p.feasible is not None)
        return cls(np.asarray(alphas), np.asarray(rhos), tuple(t.label for t in targets), crit, feas, pts, bp, bs,
                   phi, None if seed_key is None else search.points[seed_key], seed_score, tuple(lqg), baseline,
                   ev.over, ev.floors, pitch, bal.scales.rho_unit, len(pts), len(search.designs.done), screened,
                   len(search.scores), float(cpu), msg, design, sp, per_form)
