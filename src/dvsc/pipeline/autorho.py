"""``rho = "auto"``: choose the qLTR weight from the recovery curve.

Criterion (:mod:`dvsc.pipeline.criterion`): the largest relative recovery
error ``sigma_max(E_o) / sigma_max(C Phi H)`` below the target crossover,
in dB; a rho *passes* when its criterion is at most ``tolerance_db`` (default
-20 dB, a 10 % mismatch) and every constraint accepts its design.

Search: rho = 10^k for every integer k from ``rho_min`` to ``rho_max`` (a
design that fails - no stabilizing Riccati solution, an infeasible nearest
Q - is recorded with its reason), then ``refine`` bisection steps in
``log10 rho`` (6 steps: 1/64 decade). Rules:

Both rules return the smallest passing rho: the scan stops at the first
passing decade and ``refine`` bisection steps between it and the decade
below give the smallest passing rho to that resolution. Where no rho passes
(every decade was then scanned) they differ:

* ``"smallest"`` (default): the best admissible rho is returned with
  ``reached=False`` and the limiting cause;
* ``"plateau"`` (issue 11.4): where the curve is flat - the criterion
  within ``plateau_db`` of its best value over a contiguous run of at least
  ``plateau_decades`` decades - the smallest rho on that plateau (bisected)
  is returned instead, so a flat curve never drives rho to ``rho_max`` for a
  few hundredths of a dB.

Constraints (for families, issue 11.4): callables ``(rho, design) -> None``
(accepted) or a one-line reason naming what rejects it (e.g. the family
member that goes unstable); a rejected rho is not admissible, and the
reasons appear in the limiting cause. See
:class:`dvsc.pipeline.family.FamilyConstraint`.

Where no rho passes, the cause names the limit: zeros of the sampled plant
outside the unit circle (thesis Section 1.3: the hyperplane's poles then go
to the mirror images of those zeros and ``E_o`` cannot vanish), designs
failing above some rho, constraints rejecting it, or a curve that levels off.
"""

from __future__ import annotations

import dataclasses
import math
import re
from collections.abc import Callable, Iterator, Sequence
from dataclasses import dataclass, field
from typing import Any, ClassVar

import numpy as np

from .._format import num, percent
from .._result import Result
from .._validate import as_positive, as_scalar
from ..errors import DvscError, InputError
from ..analysis.loops import compensator_loop
from ._text import cnum, first_line
from .criterion import Evaluation, RecoveryCriterion, direct_criterion
from .diagnostics import PlantDiagnostics, plant_diagnostics
from .plant import SampledPlant
from .target import TargetDesign

__all__ = ["RhoPoint", "Plateau", "AutoRhoResult", "search_rho", "auto_rho", "Constraint",
           "DEFAULT_TOLERANCE_DB", "PLATEAU_DB", "PLATEAU_DECADES", "RULES"]

#: Default tolerance of the criterion (dB): a 10 % relative mismatch below crossover.
DEFAULT_TOLERANCE_DB = -20.0
#: A plateau: the criterion within this many dB of its best value (0.1 dB = 1.2 %, invisible on a sigma plot).
PLATEAU_DB = 0.1
#: ... over at least this many decades of rho.
PLATEAU_DECADES = 2
#: Selection rules of :func:`search_rho`.
RULES = ("smallest", "plateau")
#: Decade exponents are rounded within this (so 1e20 counts as 10^20 despite float rounding of log10).
DECADE_SLACK = 1e-12
#: The curve "levels off" (a stated cause) when the last three decades differ by less than this (dB).
LEVEL_OFF_DB = 0.5

#: How a constraint's reason names a family member (:class:`dvsc.pipeline.family.FamilyConstraint`).
MEMBER_RE = re.compile(r"member '([^']*)'")
#: A constraint on a candidate design: ``(rho, design) -> None`` (accepted) or a one-line reason.
Constraint = Callable[[float, Any], "str | None"]


@dataclass(frozen=True, repr=False)
class RhoPoint(Result):
    """One rho tried: its criterion, or why it has none, or what rejected it.

    Iterates as ``(rho, error_db, failure)`` (the triple of earlier versions).

    Attributes
    ----------
    rho : float
    error_db : float or None
        The criterion (None when the design failed).
    failure : str or None
        Why the design failed.
    rejected : str or None
        The constraint's reason when a constraint rejected the design.

    Examples
    --------
    >>> rho, err, why = RhoPoint(1e4, -18.0)
    >>> rho, err, why, RhoPoint(1e4, -18.0, rejected="member 'hot': unstable").admissible
    (10000.0, -18.0, None, False)
    """

    rho: float
    error_db: float | None
    failure: str | None = None
    rejected: str | None = None

    def __iter__(self) -> Iterator[Any]:
        return iter((self.rho, self.error_db, self.failure))

    @property
    def admissible(self) -> bool:
        """A design exists and every constraint accepted it."""
        return self.error_db is not None and self.rejected is None


@dataclass(frozen=True, repr=False)
class Plateau(Result):
    """Where the recovery curve is flat: within ``spread_db`` of ``level_db`` from ``rho_start`` on.

    Attributes
    ----------
    rho_start, rho_end : float
        First and last scanned rho on the plateau.
    level_db : float
        Best criterion on it.
    spread_db : float
        Largest criterion minus the best on it.

    Examples
    --------
    >>> Plateau(1e5, 1e20, -6.29, 0.02).to_dict()["level_db"]
    -6.29
    """

    rho_start: float
    rho_end: float
    level_db: float
    spread_db: float


@dataclass(frozen=True, repr=False)
class AutoRhoResult(Result):
    """Outcome of the auto-rho search.

    Attributes
    ----------
    reached : bool
        A rho met the tolerance.
    rho : float or None
        The chosen rho (None when no rho gives an admissible design).
    error_db : float or None
        Its criterion.
    tolerance_db : float
    rule : str
    scan : tuple of RhoPoint
        Every rho tried, sorted.
    plateau : Plateau or None
    cause : str or None
        Why the tolerance was not met (None when reached).
    message : str
        One readable sentence.
    design : object
        The hyperplane design at ``rho`` (not in ``to_dict``), reused by the caller.
    evaluations : int
        Designs computed.
    rho_scale : float
        ``rho`` (and the scan) are absolute; the search ran in ``rho / rho_scale``
        (1 unless :func:`auto_rho` was given ``rho_scale``).
    limiting_member : str or None
        The family member (constraint) that rejected the designs above the chosen rho.
    zeros : tuple of ZeroInfo
        The sampled plant's zeros outside the unit circle, each with its kind
        (``"sampling"``, ``"continuous-rhp"``, ...) and location, when they limit recovery.
    crossover, target_crossover : float or None
        Crossover (rad/s) of the recovered loop at ``rho`` and of the target loop.

    Examples
    --------
    >>> r = search_rho(lambda rho: -math.log10(rho), tolerance_db=-3, rho_max=1e6, refine=0)
    >>> r.reached, r.rho, [p.rho for p in r.scan]
    (True, 1000.0, [1.0, 10.0, 100.0, 1000.0])
    """

    _plot_kind: ClassVar[str] = "auto_rho"

    reached: bool
    rho: float | None
    error_db: float | None
    tolerance_db: float
    rule: str
    scan: tuple[RhoPoint, ...]
    plateau: Plateau | None
    cause: str | None
    message: str
    design: Any = field(default=None, repr=False, metadata={"json": False})
    evaluations: int = 0
    rho_scale: float = 1.0
    limiting_member: str | None = None
    zeros: tuple = ()
    crossover: float | None = None
    target_crossover: float | None = None

    @property
    def rho_relative(self) -> float | None:
        """``rho / rho_scale``: the choice relative to the plant's own scale (:mod:`dvsc.pipeline.rules_scale`)."""
        return None if self.rho is None else self.rho / self.rho_scale

    @property
    def crossover_ratio(self) -> float | None:
        """Crossover the recovered loop reaches over the target's (None when either is undefined)."""
        if self.crossover is None or not self.target_crossover:
            return None
        return self.crossover / self.target_crossover


class _Scan:
    """Evaluations by rho (each rho once), with constraints applied."""

    def __init__(self, evaluate: Callable[[float], Any], constraints: Sequence[Constraint]) -> None:
        self.evaluate, self.constraints = evaluate, tuple(constraints)
        self.points: dict[float, RhoPoint] = {}
        self.designs: dict[float, Any] = {}

    def __call__(self, rho: float) -> RhoPoint:
        if rho in self.points:
            return self.points[rho]
        try:
            ev = self.evaluate(rho)
            err, design = (ev.error_db, ev.design) if isinstance(ev, Evaluation) else (float(ev), None)
            if not math.isfinite(err):
                raise InputError(f"the recovery criterion is {err}")
        except (DvscError, ValueError, np.linalg.LinAlgError) as exc:
            pt = RhoPoint(rho, None, f"{type(exc).__name__}: {first_line(exc)[:300]}")
        else:
            reasons = [r for r in (c(rho, design) for c in self.constraints) if r]
            pt = RhoPoint(rho, float(err), None, "; ".join(reasons) or None)
            self.designs[rho] = design
        self.points[rho] = pt
        return pt

    def passes(self, rho: float, tol: float) -> bool:
        pt = self(rho)
        return pt.admissible and pt.error_db <= tol  # type: ignore[operator]

    def sorted(self) -> tuple[RhoPoint, ...]:
        return tuple(self.points[r] for r in sorted(self.points))


def _bisect(scan: _Scan, lo: float, hi: float, steps: int, good: Callable[[float], bool]) -> float:
    """Smallest ``10**x`` in ``[lo, hi]`` (exponents; ``good(10**hi)`` holds) with ``good``, to ``2**-steps``."""
    for _ in range(steps):
        mid = 0.5 * (lo + hi)
        if good(10.0**mid):
            hi = mid
        else:
            lo = mid
    return 10.0**hi


def _find_plateau(points: Sequence[RhoPoint], spread: float, decades: int) -> Plateau | None:
    """The contiguous run of admissible points within ``spread`` dB of the best one, if it spans ``decades``."""
    ok = [p for p in points if p.admissible]
    if not ok:
        return None
    level = min(p.error_db for p in ok)  # type: ignore[type-var]
    i = next(k for k, p in enumerate(ok) if p.error_db == level)
    lo = hi = i
    while lo > 0 and ok[lo - 1].error_db - level <= spread:  # type: ignore[operator]
        lo -= 1
    while hi + 1 < len(ok) and ok[hi + 1].error_db - level <= spread:  # type: ignore[operator]
        hi += 1
    if math.log10(ok[hi].rho / ok[lo].rho) + DECADE_SLACK < decades:
        return None
    run = ok[lo:hi + 1]
    return Plateau(run[0].rho, run[-1].rho, float(level), float(max(p.error_db for p in run) - level))  # type: ignore


def _causes(pts: Sequence[RhoPoint], best: RhoPoint, diagnostics: PlantDiagnostics | None, rho_max: float) -> str:
    causes = []
    if diagnostics is not None and diagnostics.zeros_outside.size:
        named = [z.explanation for z in diagnostics.zero_info if z.outside_unit_circle]
        zs = "; ".join(named) or ", ".join(f"{cnum(z)} (|z| = {cnum(abs(z), 3)})" for z in diagnostics.zeros_outside)
        causes.append(
            f"the sampled plant is non-minimum phase: {zs} (thesis Section 1.3: discrete LTR needs a minimum-phase "
            "design plant; as rho grows the hyperplane's poles approach the mirror images 1/z of these zeros, so "
            "M_o and the recovery error E_o cannot vanish)")
    failed = [p for p in pts if p.failure and p.rho > best.rho]
    if failed:
        causes.append(f"the LQR hyperplane design fails for rho >= {num(failed[0].rho)} ({failed[0].failure})")
    rejected = [p for p in pts if p.rejected]
    if rejected:
        causes.append(f"rho = {num(rejected[0].rho)} and {len(rejected) - 1} other(s) rejected: {rejected[0].rejected}")
    errs = [p.error_db for p in pts if p.error_db is not None]
    if len(errs) >= 3 and abs(errs[-1] - errs[-3]) < LEVEL_OFF_DB:
        causes.append(f"the recovery error levels off near {errs[-1]:.2f} dB as rho grows")
    if not causes:
        causes.append(f"rho_max = {num(rho_max)} is too small; raise rho_max")
    return "; ".join(causes)


def _decades(rho_min: float, rho_max: float) -> range:
    return range(math.ceil(math.log10(rho_min) - DECADE_SLACK), math.floor(math.log10(rho_max) + DECADE_SLACK) + 1)


def _limiting_member(points: Sequence[RhoPoint], rho: float | None) -> str | None:
    """The member named by the first rejection above ``rho`` (any rejection when there is no ``rho``)."""
    for p in points:
        if p.rejected and (rho is None or p.rho > rho):
            m = MEMBER_RE.search(p.rejected)
            return m.group(1) if m else None
    return None


def _result(scan: _Scan, rule: str, tol: float, rho: float | None, reached: bool, plateau: Plateau | None,
            cause: str | None, message: str) -> AutoRhoResult:
    pt = None if rho is None else scan.points[rho]
    pts = scan.sorted()
    return AutoRhoResult(reached, rho, None if pt is None else pt.error_db, tol, rule, pts, plateau,
                         cause, message, None if rho is None else scan.designs.get(rho), len(scan.points),
                         limiting_member=_limiting_member(pts, rho))


def _check_search(tolerance_db: Any, rho_min: Any, rho_max: Any, refine: Any, rule: str) -> tuple[float, float, float]:
    tol = as_scalar(tolerance_db, "tolerance_db")
    lo, hi = as_positive(rho_min, "rho_min"), as_positive(rho_max, "rho_max")
    if not lo <= hi:
        raise InputError(f"rho_min = {num(lo)} must not exceed rho_max = {num(hi)}")
    if not _decades(lo, hi):
        raise InputError(f"[rho_min, rho_max] = [{num(lo)}, {num(hi)}] contains no power of ten to scan")
    if isinstance(refine, bool) or not isinstance(refine, (int, np.integer)) or not 0 <= refine <= 52:
        raise InputError(f"refine must be an integer number of bisection steps, 0..52; got {refine!r}")
    if rule not in RULES:
        raise InputError(f"rule must be one of {', '.join(RULES)}; got {rule!r}")
    return tol, lo, hi


def search_rho(evaluate: Callable[[float], Any], *, tolerance_db: float = DEFAULT_TOLERANCE_DB, rho_min: float = 1.0,
               rho_max: float = 1e20, refine: int = 6, rule: str = "smallest", plateau_db: float = PLATEAU_DB,
               plateau_decades: int = PLATEAU_DECADES, constraints: Sequence[Constraint] = (),
               diagnostics: PlantDiagnostics | None = None) -> AutoRhoResult:
    """Search rho for any criterion (module docstring).

    Parameters
    ----------
    evaluate : callable
        ``rho -> Evaluation`` or ``rho -> float`` (the criterion in dB); raises a dvsc error when no design exists.
    tolerance_db, rho_min, rho_max, refine, rule
        See the module docstring.
    plateau_db, plateau_decades
        Plateau definition (``rule="plateau"``).
    constraints : sequence of callables
        ``(rho, design) -> None or reason``.
    diagnostics : PlantDiagnostics, optional
        Used to name the limiting zeros.

    Returns
    -------
    AutoRhoResult

    Raises
    ------
    InputError
        Bad tolerance, range, refine or rule.

    Examples
    --------
    >>> r = search_rho(lambda rho: -10.0 * math.log10(rho), tolerance_db=-35, rho_min=1, rho_max=1e6, refine=4)
    >>> r.reached, round(r.rho, 1), r.evaluations
    (True, 3162.3, 9)
    """
    tol, lo_r, hi_r = _check_search(tolerance_db, rho_min, rho_max, refine, rule)
    scan = _Scan(evaluate, constraints)
    ks = _decades(lo_r, hi_r)
    first = next((k for k in ks if scan.passes(10.0**k, tol)), None)  # no pass: every decade was scanned
    span = f"[{num(lo_r)}, {num(hi_r)}]"
    if first is not None:
        rho = 10.0**first if first == ks[0] else _bisect(scan, first - 1, first, refine, lambda r: scan.passes(r, tol))
        return _result(scan, rule, tol, rho, True, None, None,
                       f"rho = {num(rho)} is the smallest rho (to 1/{2 ** refine} decade) whose relative recovery "
                       f"error below the target crossover, {scan.points[rho].error_db:.2f} dB, is within the "
                       f"tolerance {tol:g} dB")
    ok = [p for p in scan.sorted() if p.admissible]
    if not ok:
        why = next((p.failure or p.rejected for p in scan.sorted()), "no rho in range")
        return _result(scan, rule, tol, None, False, None, f"no admissible design: {why}",
                       f"no rho in {span} gives an admissible design; {why}")
    plateau = _find_plateau(scan.sorted(), plateau_db, plateau_decades) if rule == "plateau" else None
    if plateau is None:
        rho = min(ok, key=lambda p: p.error_db).rho  # type: ignore[arg-type, return-value]
        head = f"no rho in {span} reaches the tolerance {tol:g} dB; best rho = {num(rho)}"
    else:
        rho = _plateau_start(scan, ok, plateau, plateau_db, refine)
        head = (f"no rho in {span} reaches the tolerance {tol:g} dB; the recovery error is flat within "
                f"{plateau_db:g} dB at {plateau.level_db:.2f} dB from rho = {num(plateau.rho_start)} to "
                f"{num(plateau.rho_end)}, so rho = {num(rho)}, the smallest rho on it, is taken")
    cause = _causes(scan.sorted(), scan.points[rho], diagnostics, hi_r)
    return _result(scan, rule, tol, rho, False, plateau, cause,
                   f"{head} with {scan.points[rho].error_db:.2f} dB; limiting cause: {cause}")


def _plateau_start(scan: _Scan, ok: Sequence[RhoPoint], plateau: Plateau, spread: float, refine: int) -> float:
    """The smallest rho within ``spread`` of the plateau level, bisected below the first plateau decade."""
    edge = plateau.level_db + spread
    below = [p.rho for p in ok if p.rho < plateau.rho_start]
    if not below:
        return plateau.rho_start

    def on(r: float) -> bool:
        pt = scan(r)
        return pt.admissible and pt.error_db <= edge  # type: ignore[operator]

    return _bisect(scan, math.log10(max(below)), math.log10(plateau.rho_start), refine, on)


def auto_rho(plant: SampledPlant, target: TargetDesign, alpha: float, *, omega: Any = None,
             tolerance_db: float = DEFAULT_TOLERANCE_DB, rho_min: float = 1.0, rho_max: float = 1e20,
             refine: int = 6, rule: str = "smallest", plateau_db: float = PLATEAU_DB,
             plateau_decades: int = PLATEAU_DECADES, constraints: Sequence[Constraint] = (),
             diagnostics: PlantDiagnostics | None = None, lqr_method: str = "constrained",
             metric: str = "reachability", R: float = 1.0, reuse: bool = True,
             rho_scale: float = 1.0) -> AutoRhoResult:
    """Choose the qLTR weight rho of ``plant`` for ``alpha`` (module docstring).

    The result also says what limits the choice (issue 11.4): the family
    member a constraint named (``limiting_member``), the sampled plant's zeros
    outside the unit circle with their kind and location (``zeros``, computed
    with :func:`~dvsc.pipeline.diagnostics.plant_diagnostics` when not given
    and the tolerance is not reached), and the crossover the recovered loop
    reaches against the target's (``crossover``, ``target_crossover``).

    Parameters
    ----------
    plant : SampledPlant
    target : TargetDesign
    alpha : float
    omega : array_like, optional
        Analysis grid (default ``target.omega``).
    tolerance_db, rho_min, rho_max, refine, rule, plateau_db, plateau_decades, constraints, diagnostics
        As :func:`search_rho`.
    lqr_method, metric, R
        As :func:`dvsc.design.lqr_hyperplane`.
    reuse : bool
        Use :class:`~dvsc.pipeline.criterion.RecoveryCriterion` (default);
        False runs the full design and :func:`~dvsc.analysis.recovery.recovery_error`
        per rho (the reference, for benchmarks and tests).
    rho_scale : float
        Search ``rho_rel`` in ``[rho_min, rho_max]`` with ``rho = rho_rel * rho_scale``
        (``rho_scale = 1 / gain^2`` of :func:`dvsc.pipeline.rules_scale.plant_scales`
        makes the choice units invariant). The result's ``rho`` and scan are absolute.

    Returns
    -------
    AutoRhoResult
        ``design`` holds the hyperplane at the chosen rho.

    Raises
    ------
    InputError
        Bad search settings, or a target loop without crossover on the grid.

    Examples
    --------
    >>> from dvsc.pipeline.plant import model_plant
    >>> from dvsc.pipeline.target import design_target, frequency_grid
    >>> p = model_plant("disk-drive", ts=40e-6)
    >>> t = design_target(p, G=[0.05, 0, 0, 0], Q=[1, 0, 0, 0], omega=frequency_grid(p.ts, w_min=10, w_max=1e6, points=700))
    >>> r = auto_rho(p, t, -0.92, tolerance_db=-18.86, rho_min=1e9, rho_max=1e11, refine=1)
    >>> r.reached, num(r.rho), round(r.error_db, 2), r.evaluations
    (True, '1e10', -18.87, 3)
    """
    kw = {"omega": omega, "lqr_method": lqr_method, "metric": metric, "R": R}
    ev = RecoveryCriterion(plant, target, alpha, **kw) if reuse else direct_criterion(plant, target, alpha, **kw)
    scale = as_positive(rho_scale, "rho_scale")
    cons = tuple(constraints)
    if scale != 1.0:
        ev_abs = ev
        ev = lambda r: ev_abs(r * scale)  # noqa: E731
        cons = tuple((lambda c: (lambda r, d: c(r * scale, d)))(c) for c in cons)
    res = search_rho(ev, tolerance_db=tolerance_db, rho_min=rho_min, rho_max=rho_max, refine=refine, rule=rule,
                     plateau_db=plateau_db, plateau_decades=plateau_decades, constraints=cons, diagnostics=diagnostics)
    return _limits(res, plant, target, omega, diagnostics, scale, rho_max)


def _limits(res: AutoRhoResult, plant: SampledPlant, target: TargetDesign, omega: Any,
            diagnostics: PlantDiagnostics | None, scale: float, rho_max: float) -> AutoRhoResult:
    """Absolute rho, the limiting zeros and the crossover reached vs the target (issue 11.4)."""
    up = lambda p: dataclasses.replace(p, rho=p.rho * scale)  # noqa: E731
    scan = tuple(up(p) for p in res.scan) if scale != 1.0 else res.scan
    plateau = res.plateau if res.plateau is None or scale == 1.0 else dataclasses.replace(
        res.plateau, rho_start=res.plateau.rho_start * scale, rho_end=res.plateau.rho_end * scale)
    rho = None if res.rho is None else res.rho * scale
    cause, message = res.cause, res.message
    zeros: tuple = ()
    if not res.reached:
        try:
            diag = diagnostics if diagnostics is not None else plant_diagnostics(plant)
        except (DvscError, ValueError, np.linalg.LinAlgError):  # the zeros are a report: never fail the search on them
            diag = None
        zeros = () if diag is None else tuple(z for z in diag.zero_info if z.outside_unit_circle)
        if diagnostics is None and diag is not None and res.rho is not None and cause is not None:
            best = next(p for p in res.scan if p.rho == res.rho)
            new = _causes(res.scan, best, diag, rho_max)
            message = message.replace(f"limiting cause: {cause}", f"limiting cause: {new}")
            cause = new
    wc = None
    wt = target.crossover
    if res.design is not None:
        w = target.omega if omega is None else np.asarray(omega, float)
        wc = compensator_loop(plant.A, plant.B, plant.C, np.atleast_2d(res.design.F), target.H, w,
                              dt=plant.ts).crossover
        if wt:
            reach = (f"the recovered loop crosses over at {num(wc)} rad/s against the target's {num(wt)} rad/s "
                     f"({percent(100.0 * (wc / wt - 1.0))})" if wc is not None
                     else f"the recovered loop does not cross 0 dB on the grid (target {num(wt)} rad/s)")
            message = f"{message}; {reach}"
            if cause is not None:
                cause = f"{cause}; {reach}"
    if scale != 1.0 and rho is not None:
        message = (f"{message} (rho relative to the plant's gain scale; absolute rho = {num(rho)} "
                   f"= {num(res.rho)} x {num(scale)})")
    return dataclasses.replace(res, rho=rho, scan=scan, plateau=plateau, cause=cause, message=message,
                               rho_scale=scale, zeros=zeros, crossover=wc, target_crossover=wt)
