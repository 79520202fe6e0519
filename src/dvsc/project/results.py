"""Result objects of ``dvsc check / design / simulate / sweep`` and their readable summaries.

Every number a person reads goes through :mod:`dvsc._format` (``1e14``,
``2.05e4``, ``3.24 ms``, ``2.80 mA``, ``-18.0 dB``, yes/no, "did not settle
within 8 ms"); the JSON (``to_dict``) keeps full precision.
"""

from __future__ import annotations

import csv
import io
import math
from dataclasses import dataclass, field
from typing import Any, ClassVar

from .._format import db, deg, num, percent, quantity, settling, yesno
from .._json import jsonable
from .._result import Result
from .schema import DesignSpec

__all__ = ["CheckResult", "DesignRun", "SimulationRun", "SweepResult", "SWEEP_FIELDS", "ANALYSIS_FIELDS", "SWEEP_TITLES",
           "position", "effort"]

#: Sweep table columns, in order.
SWEEP_FIELDS = ("recovery_error_db", "crossover", "gain_margin_db", "phase_margin_deg", "peak_sensitivity_db",
                "settling_time", "three_sigma_pes")
#: The sweep columns taken from each cell's hyperplane analysis.
ANALYSIS_FIELDS = SWEEP_FIELDS[:5]
#: Titles in words (figure titles, table headers) and units of the sweep columns.
SWEEP_TITLES = {
    "recovery_error_db": ("Recovery error below the target crossover (relative)", "dB"),
    "crossover": ("Crossover of the compensator loop", "rad/s"),
    "gain_margin_db": ("Gain margin", "dB"),
    "phase_margin_deg": ("Phase margin", "deg"),
    "peak_sensitivity_db": ("Peak sensitivity max|S|", "dB"),
    "settling_time": ("Settling time", "s"),
    "three_sigma_pes": ("3-sigma PES of the DVSC loop as implemented (analytic, nominal plant, disturbance models)",
                        "output unit"),
}


def position(x: float | None, unit: str) -> str:
    """A position in the reporting unit; ``tracks`` is singular for one track (``1 track``, ``25 tracks``).

    Examples
    --------
    >>> position(1.0, "tracks"), position(25.0, "tracks"), position(2e-7, "in")
    ('1 track', '25 tracks', '2e-7 in')
    """
    if x is None:
        return "n/a"
    text = num(x)
    if unit == "tracks":
        return f"{text} track" if text in ("1", "-1") else f"{text} tracks"
    return quantity(x, unit)


def effort(x: float | None, unit: str | None) -> str:
    """A control effort with the plant's ``input_unit`` (``2.80 mA``), or "(input units)" without one."""
    if x is None:
        return "n/a"
    return quantity(x, unit) if unit else f"{num(x)} (input units)"


def _servo_lines(s: Any, setup: Any) -> list[str]:
    """The servo sections in words (check summary)."""
    if setup is None:
        return []
    out = []
    blk = [f"{b.name} ({b.kind}) at the {'plant input' if b in setup.input_blocks else 'measurement'}"
           for b in (*setup.input_blocks, *setup.output_blocks)]
    if blk:
        out.append("  DVSC blocks: " + ", ".join(blk))
    if s.baseline is not None:
        b = s.baseline
        how = (f"tuned by `dvsc design` to a crossover of {quantity(b.crossover_hz, 'Hz')} with "
               f"{deg(b.phase_margin_deg)} phase margin" if getattr(b, "tuned", False) else "given")
        nb = len(b.blocks)
        out.append(f"  baseline: {b.kind} ({how})" + (f", {nb} block(s) after the law" if nb else ""))
    if setup.disturbances or setup.samples:
        items = [f"{d.name} ({d.kind}, {d.where})" for d in setup.disturbances]
        items += [f"{x.name} (samples {x.source}, {x.rate} per period, {x.where})" for x in setup.samples]
        out.append("  disturbances: " + ", ".join(items))
    pitch = "" if setup.track_pitch is None else f", track pitch {num(setup.track_pitch)} {setup.unit}"
    sim = (f"simulated cross-check {setup.simulate_steps} steps" if setup.simulate_steps else "no simulation")
    out.append(f"  PES: 3-sigma of {setup.output} ({setup.combine}){pitch}; {sim}")
    return out


def _rho_text(h: Any) -> str:
    if h.method != "qltr":
        return h.method
    if h.rho == "auto":
        a = h.auto
        return f"qltr, rho = auto (tolerance {db(a.tolerance_db)}, rho {num(a.rho_min)} .. {num(a.rho_max)})"
    return "qltr, rho = " + ", ".join(num(r) for r in h.rho)


@dataclass(frozen=True, repr=False)
class CheckResult(Result):
    """A design file that passed every check of ``dvsc check``, with what the checks computed.

    Attributes
    ----------
    spec : DesignSpec
        The validated file.
    plant : dvsc.pipeline.SampledPlant
        The sampled design model.
    diagnostics : dvsc.pipeline.PlantDiagnostics
        Zeros, PBH margins, conditioning.
    parameters : dvsc.design.DvscParameters
        All six DVSC quantities (eqs. 2.42-2.47).
    warnings, notes : tuple of str
        What limits the design; expected facts explained once.
    servo : dvsc.pipeline.servo_parts.ServoSetup or None
        The servo sections as built (blocks, baseline, disturbances, sample files).

    Examples
    --------
    >>> import pathlib, tempfile
    >>> from dvsc.project import check_file, write_template
    >>> res = check_file(write_template(pathlib.Path(tempfile.mkdtemp()) / "d.toml", plant="ss"))
    >>> res.plant.n, res.parameters.K, len(res.notes)  # the ZOH zero at -1 of a double integrator: a note
    (2, 0.0015, 1)
    """

    spec: DesignSpec = field(metadata={"json": False})
    plant: Any
    diagnostics: Any
    parameters: Any
    warnings: tuple = ()
    notes: tuple = ()
    servo: Any = field(default=None, metadata={"json": False})

    def to_dict(self) -> dict:
        """The checked file's data: plant, diagnostics, parameters, warnings."""
        return jsonable({"file": self.spec.path, "name": self.spec.name, "ok": True, **super().to_dict()})

    def summary(self) -> str:
        """Readable lines: what the file describes and what the checks found."""
        s, p, pl = self.spec, self.parameters, self.plant
        plant = s.plant
        kind = f"{plant.kind} {plant.model}" if plant.kind == "model" else plant.kind
        t = s.target
        target = (f"kalman (dlqe), G = {'B (noise at the plant input)' if t.G == 'input' else 'given'}"
                  if t.method == "kalman" else f"crossover {quantity(t.crossover, 'rad/s')} requested"
                  if t.method == "crossover" else "kalman (dlqe) with Q, R from the [[disturbances]] statistics")
        fam = f"{len(s.family.members)} member(s)" if s.family else "none"
        sweep = f"{len(s.sweep.alpha)} alpha x {len(s.sweep.rho)} rho" if s.sweep else "none"
        lines = [
            f"{s.path}: OK ({s.name})",
            f"  plant: {kind}, {pl.n} design states, ts = {quantity(plant.ts, 's')}"
            + (f", input delay {num(plant.input_delay)} sample" if plant.input_delay else ""),
            "  DVSC: " + ", ".join(f"{k} = {num(getattr(p, k))}" for k in ("alpha", "dt", "phi", "K", "gamma", "epsilon")),
            f"  target filter: {target} (designed by `dvsc design`, not by check)",
            f"  hyperplane: {_rho_text(s.hyperplane)}",
            f"  observer: {s.observer.form}, augmentation {s.observer.augmentation}, "
            f"feedforward {yesno(s.observer.feedforward)}",
            f"  {len(s.scenarios)} scenario(s); family: {fam}; sweep: {sweep}",
        ]
        lines += _servo_lines(s, self.servo)
        lines += ["  " + x for x in self.diagnostics.summary().splitlines() if not x.startswith(("WARNING", "note"))]
        lines += [f"  note: {x}" for x in self.notes]
        lines += [f"  WARNING: {w}" for w in self.warnings]
        return "\n".join(lines)


@dataclass(frozen=True, repr=False)
class DesignRun(Result):
    """``dvsc design``: the hyperplane design(s) with loops, recovery error, margins, auto-rho and robustness.

    Attributes
    ----------
    check : CheckResult
        The checks, plant and parameters.
    target : dvsc.pipeline.TargetDesign
        The target filter loop.
    observer : dvsc.pipeline.ObserverDesign
        The observer that runs in simulation.
    omega : ndarray
        The analysis grid (rad/s).
    analyses : tuple of dvsc.pipeline.HyperplaneAnalysis
        One per designed hyperplane (per rho for a qLTR list).
    chosen : int
        Index of the design that ``simulate`` uses.
    auto : dvsc.pipeline.AutoRhoResult or None
        The ``rho = "auto"`` search.
    robustness : dvsc.pipeline.FamilyResult or None
        The ``[family]`` evaluation.
    servo : dvsc.project.servo_run.ServoDesign or None
        DVSC as implemented beside the baseline: margins, peak |S|, 3-sigma PES on every plant.
    rules, optimize : RulesDesign, PesSearchResult or None
        The design rules of issue 11 (``[rules]``, ``[optimize]``).

    Examples
    --------
    >>> import pathlib, tempfile
    >>> from dvsc.project import design_file, write_template
    >>> run = design_file(write_template(pathlib.Path(tempfile.mkdtemp()) / "d.toml", plant="tf"))
    >>> run.design.closed_loop_stable, len(run.analyses), run.summary().splitlines()[-1][:24]
    (True, 1, '  design rho = 1e4: reco')
    """

    _plot_kind: ClassVar[str] = "project_design"

    check: CheckResult
    target: Any
    observer: Any
    omega: Any = field(repr=False)
    analyses: tuple = ()
    chosen: int = 0
    auto: Any = None
    robustness: Any = None
    servo: Any = None
    rules: Any = None
    optimize: Any = None

    @property
    def spec(self) -> DesignSpec:
        """The validated file."""
        return self.check.spec

    @property
    def design(self) -> Any:
        """The chosen hyperplane analysis."""
        return self.analyses[self.chosen]

    def to_dict(self) -> dict:
        """Everything ``design.json`` holds (full precision)."""
        c = self.check
        return jsonable({
            "file": c.spec.path, "name": c.spec.name, "description": c.spec.description,
            "plant": c.plant.to_dict(), "diagnostics": c.diagnostics.to_dict(), "parameters": c.parameters.to_dict(),
            "target": self.target.to_dict(), "observer": self.observer.to_dict(),
            "hyperplane": {"method": c.spec.hyperplane.method,
                           "lqr_method": getattr(c.spec.hyperplane, "lqr_method", None)},
            "designs": [a.to_dict() for a in self.analyses], "chosen": self.chosen,
            "auto_rho": None if self.auto is None else self.auto.to_dict(),
            "robustness": None if self.robustness is None else self.robustness.to_dict(),
            "servo": None if self.servo is None else self.servo.to_dict(),
            "rules": None if self.rules is None else self.rules.to_dict(),
            "optimize": None if self.optimize is None else self.optimize.to_dict(),
            "warnings": list(c.warnings), "notes": list(c.notes),
            "loops": {
                "omega": self.omega,
                "target_db": [20 * math.log10(v) for v in self.target.loop.sigma_loop[:, 0]],
                "compensator_db": [[20 * math.log10(v) for v in a.recovery.compensator.sigma_loop[:, 0]]
                                   for a in self.analyses],
                "error_db": [[20 * math.log10(v) for v in a.recovery.sigma_E[:, 0]] for a in self.analyses],
            },
        })

    def summary(self) -> str:
        """Readable lines: the checks, then one line per design, auto-rho and robustness."""
        lines = [self.check.summary()]
        t = self.target
        lines.append(f"  target loop: crossover {quantity(t.crossover, 'rad/s') if t.crossover else 'none on the grid'}"
                     + (f" (requested {quantity(t.requested_crossover, 'rad/s')})" if t.requested_crossover else ""))
        for a in self.analyses:
            head = "design" if a.rho is None else f"design rho = {num(a.rho)}"
            margins = (f"GM {db(a.gain_margin_db)}, PM {deg(a.phase_margin_deg)}" if a.gain_margin_db is not None
                       or a.phase_margin_deg is not None else (a.margin_note or "margins not available"))
            lines.append(
                f"  {head}: recovery error {db(a.recovery_error_db)} (relative, below the target crossover), "
                f"crossover {quantity(a.crossover, 'rad/s') if a.crossover else 'none'}, {margins}, "
                f"max|S| {db(a.peak_sensitivity_db) if a.peak_sensitivity_db is not None else 'n/a'}, "
                f"stable inside the layer: {yesno(a.closed_loop_stable)}"
                + (f", Riccati residual {num(a.riccati_residual, 2)}" if a.riccati_residual is not None else ""))
        if self.auto is not None:
            lines.append("  auto rho: " + self.auto.message)
        if self.robustness is not None:
            lines.append("  robustness: " + self.robustness.summary())
        if self.rules is not None:
            lines += ["  rules: " + x for x in self.rules.summary().splitlines()]
        if self.optimize is not None:
            lines += ["  optimize: " + x for x in self.optimize.summary().splitlines()]
        if self.servo is not None:
            lines += ["  servo: " + x for x in self.servo.summary().splitlines()]
        return "\n".join(lines)


@dataclass(frozen=True, repr=False)
class SimulationRun(Result):
    """``dvsc simulate``: the file's scenarios under the chosen design.

    Attributes
    ----------
    spec : DesignSpec
    rho : float or None
        The chosen design's qLTR weight.
    G : ndarray
        Its sliding hyperplane row.
    runs : tuple of dvsc.pipeline.ScenarioRun
    design_source : str
        Where the design came from: ``computed``, or the cache / ``--design`` file it was read from.
    input_unit : str or None
        Unit of the control effort.
    collisions : tuple of str
        Scenario names whose figure file names collided (and how they were written).
    servo_runs : tuple of ServoScenarioRun
        Track following of every controller, and the baseline in step / initial scenarios
        (:mod:`dvsc.project.servo_simulate`).

    Examples
    --------
    >>> import pathlib, tempfile
    >>> from dvsc.project import simulate_file, write_template
    >>> p = write_template(pathlib.Path(tempfile.mkdtemp()) / "s.toml", plant="tf")
    >>> sim = simulate_file(p, method="reference")
    >>> [r.scenario.name for r in sim.runs], sim.input_unit
    (['unit step'], 'N')
    """

    _plot_kind: ClassVar[str] = "project_simulation"

    spec: DesignSpec = field(metadata={"json": False})
    rho: float | None
    G: Any
    runs: tuple = field(default=(), metadata={"json": False})
    design_source: str = "computed"
    input_unit: str | None = None
    collisions: tuple = ()
    servo_runs: tuple = field(default=(), metadata={"json": False})

    def to_dict(self) -> dict:
        """``metrics.json``: per scenario its name, kind, unit and metrics (and the servo runs)."""
        return jsonable({"file": self.spec.path, "rho": self.rho, "G": self.G, "design_source": self.design_source,
                         "input_unit": self.input_unit, "collisions": list(self.collisions),
                         "scenarios": [r.to_dict() for r in self.runs],
                         "servo_runs": [r.to_dict() for r in self.servo_runs]})

    def servo_line(self, r: Any) -> str:
        """One servo run's metrics in words."""
        m = r.metrics
        if r.kind == "track-following":
            pct = "" if m.get("percent") is None else f" = {percent(m['percent'])} of track"
            an = "" if m.get("analytic_three_sigma") is None else f" (analytic {num(m['analytic_three_sigma'])})"
            out = "" if m.get("fraction_outside") is None else \
                f", outside the layer {percent(100 * m['fraction_outside'])} of the time"
            return (f"{r.scenario} [{r.controller}]: simulated 3-sigma PES {num(m['three_sigma_pes'])} {r.unit}{pct}"
                    f"{an}, peak |u| {effort(m['peak_u'], self.input_unit)}{out}")
        st = m.get("settling_time")
        settle = "settling undefined" if st is None else (
            f"settled in {settling(st)}" if math.isfinite(st) else settling(st, m.get("horizon")))
        return (f"{r.scenario} [{r.controller}]: {settle}, peak error {position(m['peak_error'], r.unit)}, "
                f"peak |u| {effort(m['peak_u'], self.input_unit)}")

    def scenario_line(self, r: Any) -> str:
        """One scenario's metrics in words."""
        m = r.metrics
        st = m.get("settling_time")
        settle = "settling undefined" if st is None else (
            f"settled in {settling(st)}" if math.isfinite(st) else settling(st, m.get("horizon")))
        return (f"{r.scenario.name}: {settle}, peak error {position(m['peak_error'], r.unit)}, "
                f"peak |u| {effort(m['peak_u'], self.input_unit)}, outside the layer {percent(100 * m['fraction_outside'])}"
                f" of the time, inside at the end: {yesno(m['returned_to_boundary_layer'])}")

    def summary(self) -> str:
        """Readable lines: one per scenario."""
        rho = "" if self.rho is None else f", design rho = {num(self.rho)}"
        n = len({r.scenario.name for r in self.runs} | {r.scenario for r in self.servo_runs})
        lines = [f"{self.spec.path}: {n} scenario(s){rho} ({self.design_source})"]
        lines += ["  " + self.scenario_line(r) for r in self.runs]
        lines += ["  " + self.servo_line(r) for r in self.servo_runs]
        lines += [f"  note: figure names: {c}" for c in self.collisions]
        return "\n".join(lines)


def _cell(v: Any) -> str:
    return "" if v is None else repr(float(v))


@dataclass(frozen=True, repr=False)
class SweepResult(Result):
    """``dvsc sweep``: an alpha x rho grid of qLTR designs.

    ``table[field][i][j]`` is for ``alpha[i]``, ``rho[j]``; ``failures[(i, j)]`` says why a cell has no design.

    Attributes
    ----------
    spec : DesignSpec
    alpha, rho : tuple of float
    table : dict
        Field (:data:`SWEEP_FIELDS`) -> rows of values (None: no value).
    failures : dict
        ``(i, j)`` -> reason.
    scenario : str or None
        The scenario whose settling time is tabulated.

    Examples
    --------
    >>> r = SweepResult(None, (-0.5,), (1e2,), {f: [[None]] for f in SWEEP_FIELDS}, {(0, 0): "no design"}, None)
    >>> r.designs
    0
    """

    _plot_kind: ClassVar[str] = "project_sweep"

    spec: Any = field(metadata={"json": False})
    alpha: tuple = ()
    rho: tuple = ()
    table: dict = field(default_factory=dict)
    failures: dict = field(default_factory=dict, metadata={"json": False})
    scenario: str | None = None

    @property
    def titles(self) -> dict:
        """Field -> (title in words, unit), for figures and tables."""
        return SWEEP_TITLES

    @property
    def designs(self) -> int:
        """Grid points with a design."""
        return sum(1 for i in range(len(self.alpha)) for j in range(len(self.rho)) if (i, j) not in self.failures)

    def to_dict(self) -> dict:
        """``sweep.json``: the grid, the table and the failures."""
        d = super().to_dict()
        d["file"] = None if self.spec is None else self.spec.path
        d["failures"] = [{"alpha": self.alpha[i], "rho": self.rho[j], "reason": r}
                         for (i, j), r in sorted(self.failures.items())]
        return jsonable(d)

    def csv(self) -> str:
        """``sweep.csv``: one row per grid point, full precision."""
        buf = io.StringIO()
        w = csv.writer(buf, lineterminator="\n")
        w.writerow(["alpha", "rho", *SWEEP_FIELDS, "failure"])
        for i, a in enumerate(self.alpha):
            for j, r in enumerate(self.rho):
                w.writerow([repr(a), repr(r), *[_cell(self.table[f][i][j]) for f in SWEEP_FIELDS],
                            self.failures.get((i, j), "")])
        return buf.getvalue()

    def best(self) -> tuple[float, float, float] | None:
        """``(error_db, alpha, rho)`` of the smallest recovery error."""
        cells = [(self.table["recovery_error_db"][i][j], a, r) for i, a in enumerate(self.alpha)
                 for j, r in enumerate(self.rho) if self.table["recovery_error_db"][i][j] is not None]
        cells = [c for c in cells if math.isfinite(c[0])]
        return min(cells) if cells else None

    def summary(self) -> str:
        """One line: grid size, designs, the best cell."""
        s = (f"{'' if self.spec is None else self.spec.path + ': '}sweep {len(self.alpha)} alpha x {len(self.rho)} rho, "
             f"{self.designs} design(s)")
        b = self.best()
        if b:
            s += f"; smallest recovery error {db(b[0])} at alpha = {num(b[1])}, rho = {num(b[2])}"
        return s
