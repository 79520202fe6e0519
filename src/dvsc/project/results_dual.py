"""Result objects of ``dvsc check / design / simulate / sweep`` on a two-actuator file, with readable summaries.

Every number a person reads goes through :mod:`dvsc._format`; ``to_dict`` keeps full precision.
A :class:`DualCheckResult` stands where one-actuator tools expect a
:class:`~dvsc.project.results.CheckResult`: its ``parameters`` and ``diagnostics`` (the single-input
DVSC's) answer with the one-line refusal of :func:`dvsc.project.schema_dual.refusal`, so a tool that
handles one actuator only stops with that message instead of an unrelated error.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any, ClassVar

from .._format import db, deg, num, percent, quantity
from .._result import Result
from .schema_dual import refusal

__all__ = ["DualCheckResult", "DualDesignRun", "DualSimulationRun", "DualSweepRun", "SINGLE_TOOLS"]

#: The tool that designs one actuator only (named in the refusal; ``dvsc campaign`` takes both).
SINGLE_TOOLS = "the one-actuator API (TuneSession, parameters, diagnostics)"


def _actuator_line(a: Any, ts: float, unit: str) -> str:
    flex = [f for _, f, _ in a.modes if f > 0]
    rigid = len(a.modes) - len(flex)
    parts = [f"{len(flex)} flexible mode(s)" + (f" ({quantity(min(flex), 'Hz')} to {quantity(max(flex), 'Hz')})"
                                               if flex else "")]
    if rigid:
        parts.insert(0, "rigid body")
    return (f"  {a.name}: {', '.join(parts)}, input in {a.input_unit}, delay {num(a.input_delay)} sample "
            f"({quantity(a.input_delay * ts, 's')})")


@dataclass(frozen=True, repr=False)
class DualCheckResult(Result):
    """``dvsc check`` of a two-actuator file: the spec, the sampled plant, the disturbances, the members.

    Attributes
    ----------
    spec : DualDesignSpec
    plant : DualStagePlant
    setup : ServoSetup
    members : tuple of str
    notes : tuple of str

    Examples
    --------
    >>> from dvsc.project.schema_dual import EXAMPLE_DUAL, parse_dual_design
    >>> from dvsc.project.build_dual import check_dual
    >>> spec = parse_dual_design(EXAMPLE_DUAL, "d.toml")
    >>> b = check_dual(spec)
    >>> r = DualCheckResult(spec, b.plant, b.setup, b.members, b.notes)
    >>> r.summary().splitlines()[0]
    'd.toml: OK (two actuators: vcm + pzt, 4 states at 25.0 us)'
    >>> r.parameters
    Traceback (most recent call last):
    ...
    dvsc.errors.DesignFileError: d.toml: 1 problem(s)
      - d.toml: dual_stage: a two-actuator (dual-stage) design file; the one-actuator API (TuneSession, parameters, diagnostics) handles one actuator only (two actuators: dvsc check, design, simulate, sweep, tune, campaign and export; in Python dvsc.tune.DualTuneSession for the tuner)
    """

    spec: Any
    plant: Any
    setup: Any
    members: tuple = ()
    notes: tuple = ()
    warnings: tuple = ()

    kind: ClassVar[str] = "dual-stage"

    @property
    def parameters(self) -> Any:
        """The single-input DVSC parameters of one-actuator files: a two-actuator file has none (refused)."""
        raise refusal(self.spec.path, SINGLE_TOOLS)

    @property
    def diagnostics(self) -> Any:
        """The one-actuator plant diagnostics: refused like :attr:`parameters`."""
        raise refusal(self.spec.path, SINGLE_TOOLS)

    def to_dict(self) -> dict:
        """The file, the plant (matrices, actuators, stroke), the disturbances, the members and notes."""
        return {"spec": self.spec.to_dict(), "kind": self.kind, "plant": self.plant.to_dict(),
                "actuators": {a.name: {"modes": [list(m) for m in a.modes], "gain": a.gain,
                                       "input_delay": a.input_delay, "input_unit": a.input_unit}
                              for a in (self.plant.vcm, self.plant.pzt)},
                "setup": self.setup.to_dict(), "members": list(self.members), "notes": list(self.notes)}

    def summary(self) -> str:
        """What was checked, in words."""
        p, s, d = self.plant, self.spec, self.spec.dvsc
        grid = d.grid()
        n = 1
        for k in ("crossovers_hz", "pzt_noises", "pzt_weights", "rhos", "alphas"):
            n *= len(grid[k])
        lines = [f"{s.path}: OK (two actuators: vcm + pzt, {p.n} states at {quantity(p.ts, 's')})",
                 _actuator_line(p.vcm, p.ts, p.output_unit), _actuator_line(p.pzt, p.ts, p.output_unit),
                 f"  PZT stroke {quantity(p.stroke, p.output_unit)}; the design keeps its 3-sigma displacement below "
                 f"{percent(100 * d.stroke_fraction)} of it",
                 f"  disturbances: {', '.join(x.name for x in self.setup.disturbances)}"
                 + (f"; track pitch {quantity(p.track_pitch, p.output_unit)}" if p.track_pitch else ""),
                 f"  DVSC search: {n} design(s) (target crossover {', '.join(quantity(x, 'Hz') for x in grid['crossovers_hz'])})"
                 f"; floors GM {db(d.gain_margin_db)}, PM {deg(d.phase_margin_deg)}, peak |S| {db(d.peak_sensitivity_db)}",
                 f"  baseline: {s.baseline.kind} (PZT integral law + VCM PID fed the PZT estimate, automatic notches)",
                 f"  family: {len(self.members)} member(s)" if self.members else "  family: none"]
        c = getattr(s, "campaign", None)
        if c is not None:
            lines.append(f"  campaign: {num(c.runs)} runs ({c.n_members} member(s) x {len(c.seeds)} seed(s) x "
                         f"{len(c.controllers)} controller(s)), each {c.transient_steps} + {c.n_steps} steps")
        lines += [f"  note: {x}" for x in self.notes]
        return "\n".join(lines)


@dataclass(frozen=True, repr=False)
class DualDesignRun(Result):
    """``dvsc design`` of a two-actuator file: both controllers chosen and scored.

    Attributes
    ----------
    check : DualCheckResult
    design : DualStageDesign
    source : str
        ``"computed"`` (the searches ran) or where the choice was reused from.

    Examples
    --------
    >>> DualDesignRun.__dataclass_fields__["design"].name
    'design'
    """

    check: DualCheckResult
    design: Any
    source: str = "computed"

    @property
    def spec(self) -> Any:
        """The file's spec."""
        return self.check.spec

    def to_dict(self) -> dict:
        """File, check, the whole design (both searches, family, nominal analyses, runs) and the choice."""
        from ..pipeline.dual_design import choice_of  # the result exists only after a design

        return {"spec": self.spec.to_dict(), "kind": "dual-stage", "source": self.source,
                "design": self.design.to_dict(), "choice": choice_of(self.design)}

    def summary(self) -> str:
        """The comparison of the two controllers, one line each, and what could not be met."""
        d = self.design
        ds = d.dvsc_search
        lines = [f"{self.spec.path}: dual-stage DVSC (multi-input qLTR, {ds.n_feasible}/{len(ds.points)} grid points "
                 f"feasible on the nominal plant; chosen: target crossover {quantity(ds.best_point['crossover_hz'], 'Hz')}"
                 f", PZT noise {num(ds.best_point['pzt_noise'])}, PZT weight {num(ds.best_point['pzt_weight'])}, rho "
                 f"{num(ds.best_point['rho'])}) vs the decoupled baseline ({self.source})"]
        for row in d.rows():
            lines.append(f"  {row[0]}: 3-sigma PES {row[1]} (mean / worst); crossover {row[2]}; PM / GM {row[3]}; "
                         f"peak |S| {row[4]}; PZT {row[5]} of stroke; stroke-limited run {row[6]}")
        lines += [f"  note: {x}" for x in d.notes]
        return "\n".join(lines)


@dataclass(frozen=True, repr=False)
class DualSimulationRun(Result):
    """``dvsc simulate`` of a two-actuator file: stroke-limited track following of both controllers.

    Attributes
    ----------
    spec : DualDesignSpec
    runs : tuple of DualSimulation
        Per member (nominal first) and controller.
    members : tuple of str
        The member of each run.
    source : str
        Where the design came from.
    stroke : float

    Examples
    --------
    >>> DualSimulationRun(None, (), (), "computed", 0.1).runs
    ()
    """

    spec: Any
    runs: tuple
    members: tuple
    source: str
    stroke: float
    collisions: tuple = ()

    def to_dict(self) -> dict:
        """Every run's figures (not the series) with its member."""
        return {"spec": None if self.spec is None else self.spec.to_dict(), "source": self.source,
                "stroke": self.stroke,
                "runs": [{"member": m, **r.to_dict()} for m, r in zip(self.members, self.runs)]}

    def summary(self) -> str:
        """One line per run."""
        lines = [f"{self.spec.path}: stroke-limited track following ({self.source}), stroke "
                 f"{quantity(self.stroke, self.spec.dual_stage.output_unit or 'output units')}"]
        lines += [f"  {m}: {r.summary()}" for m, r in zip(self.members, self.runs)]
        return "\n".join(lines)


@dataclass(frozen=True, repr=False)
class DualSweepRun(Result):
    """``dvsc sweep`` of a two-actuator file: the DVSC over target crossover x PZT weight.

    Attributes
    ----------
    spec : DualDesignSpec
    sweep : DualSweep
    source : str

    Examples
    --------
    >>> DualSweepRun.__dataclass_fields__["sweep"].name
    'sweep'
    """

    spec: Any
    sweep: Any
    source: str = "computed"

    def to_dict(self) -> dict:
        """The grid, every field per cell, the failures."""
        return {"spec": self.spec.to_dict(), "source": self.source, "sweep": self.sweep.to_dict()}

    def csv(self) -> str:
        """One row per cell: crossover, PZT weight and every field."""
        sw = self.sweep
        head = ["crossover_hz", "pzt_weight", *sw.FIELDS]
        rows = [",".join(head)]
        for i, fc in enumerate(sw.crossover_hz):
            for j, rw in enumerate(sw.pzt_weight):
                vals = [sw.table[f][i][j] for f in sw.FIELDS]
                rows.append(",".join([repr(fc), repr(rw)] + ["" if v is None else repr(v) for v in vals]))
        return "\n".join(rows) + "\n"

    def summary(self) -> str:
        """The best feasible cell and the count of cells."""
        sw = self.sweep
        cells = [(sw.table["pes_percent"][i][j], i, j) for i in range(len(sw.crossover_hz))
                 for j in range(len(sw.pzt_weight)) if sw.table["feasible"][i][j]]
        n = len(sw.crossover_hz) * len(sw.pzt_weight)
        head = f"{self.spec.path}: dual-stage DVSC sweep, {len(sw.crossover_hz)} crossover(s) x {len(sw.pzt_weight)} PZT weight(s)"
        if not cells:
            return f"{head}: no cell meets the floors and the stroke on the nominal plant ({len(sw.failures)} failed)"
        v, i, j = min(cells, key=lambda t: t[0] if t[0] is not None else float("inf"))
        return (f"{head}: {len(cells)}/{n} feasible; least 3-sigma PES {percent(v) if v is not None else '-'} at "
                f"{quantity(sw.crossover_hz[i], 'Hz')}, PZT weight {num(sw.pzt_weight[j])}")
