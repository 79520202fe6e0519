"""Python equivalents of ``dvsc check / design / simulate / sweep``.

Each function takes a design-file path, returns a frozen result object and,
given ``out``, writes its outputs atomically (the directory appears complete
or not at all; :func:`dvsc.reproduce.output.atomic_directory`). The CLI
(:mod:`dvsc.commands.project`) only parses arguments and calls these.
"""

from __future__ import annotations

import csv
import io
import math
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Callable

import numpy as np

from ..errors import DesignFileError, DvscError, InfeasibleError
from .autorho import AutoRhoResult, auto_rho
from .design import (
    HyperplaneAnalysis,
    TargetDesign,
    analyse_hyperplane,
    design_target,
    frequency_grid,
    hyperplane_designs,
    solve_parameters,
)
from .diagnostics import PlantDiagnostics, plant_diagnostics
from .plant import SampledPlant, build_plant, perturb_plant
from .robustness import RobustnessResult, evaluate_family
from .scenarios import ObserverDesign, ScenarioRun, design_observer, run_scenario
from .schema import DesignSpec, parse_design, read_design_text
from .util import fmt, jsonable

__all__ = [
    "CheckResult",
    "DesignRun",
    "SimulationRun",
    "SweepResult",
    "load_design",
    "check_file",
    "design_file",
    "simulate_file",
    "sweep_file",
]

Progress = Callable[[str], None] | None


def _first_line(exc: BaseException) -> str:
    s = str(exc).strip()
    return s.splitlines()[0] if s else type(exc).__name__


def _given_text(given: dict) -> str:
    return ", ".join(f"dvsc.{k} = {v:g}" for k, v in given.items())


# ----------------------------------------------------------------------------
# check
# ----------------------------------------------------------------------------
@dataclass(frozen=True)
class CheckResult:
    """A design file that passed every check, with what the checks computed."""

    spec: DesignSpec
    plant: SampledPlant
    diagnostics: PlantDiagnostics
    parameters: Any  # dvsc.design.DvscParameters
    target: TargetDesign
    observer: ObserverDesign
    omega: np.ndarray = field(repr=False)
    warnings: tuple[str, ...] = ()

    def to_dict(self) -> dict:
        return jsonable({
            "file": self.spec.path, "name": self.spec.name, "ok": True,
            "plant": self.plant.to_dict(), "diagnostics": self.diagnostics.to_dict(),
            "parameters": self.parameters.to_dict(), "target": self.target.to_dict(),
            "observer": self.observer.to_dict(), "warnings": list(self.warnings),
        })

    def summary(self) -> str:
        s = self.spec
        p = self.parameters
        lines = [
            f"{s.path}: OK ({s.name})",
            f"  plant: {s.plant.kind}{' ' + s.plant.model if s.plant.model else ''}, {self.plant.n} design states, ts = {s.plant.ts:g} s"
            + (f", input delay {s.plant.input_delay:g} ts" if s.plant.input_delay else ""),
            f"  DVSC: alpha = {p.alpha:g}, dt = {p.dt:g}, phi = {p.phi:g}, K = {p.K:g}, gamma = {p.gamma:g}, epsilon = {p.epsilon:g}",
            f"  target filter: crossover {fmt(self.target.crossover) if self.target.crossover else 'none'} rad/s, "
            f"observer poles |.| <= {np.max(np.abs(self.target.poles)):.4g}",
            f"  hyperplane: {s.hyperplane.method}"
            + (f", rho = {s.hyperplane.rho if isinstance(s.hyperplane.rho, str) else ', '.join(f'{r:g}' for r in s.hyperplane.rho)}"
               if s.hyperplane.method == "qltr" else ""),
            f"  observer: {s.observer.form}, augmentation {s.observer.augmentation}, feedforward {s.observer.feedforward}",
            f"  {len(s.scenarios)} scenario(s); family: {len(s.family.members) if s.family else 0} member(s); "
            f"sweep: {'%d x %d' % (len(s.sweep.alpha), len(s.sweep.rho)) if s.sweep else 'none'}",
            "  " + "\n  ".join(l for l in self.diagnostics.summary().splitlines() if not l.startswith("WARNING")),
        ]
        lines += [f"  WARNING: {w}" for w in self.warnings]
        return "\n".join(lines)


def _feasibility(spec: DesignSpec) -> tuple[list[str], dict]:
    """Checks that need the library; problems in the file's terms."""
    path = spec.path
    problems: list[str] = []
    got: dict[str, Any] = {}
    # plant
    try:
        plant = build_plant(spec.plant)
        if not np.all(np.isfinite(plant.A)) or not np.all(np.isfinite(plant.B)):
            raise InfeasibleError("the sampled plant has non-finite entries")
        got["plant"] = plant
    except (DvscError, ValueError, TypeError, np.linalg.LinAlgError) as exc:
        where = "plant.parameters" if spec.plant.kind == "model" else "plant"
        problems.append(f"{path}: {where}: the plant cannot be built: {_first_line(exc)}")
        plant = None
    if plant is not None:
        diag = plant_diagnostics(plant)
        got["diagnostics"] = diag
        if not diag.stabilizable:
            problems.append(
                f"{path}: plant: the plant is not stabilizable - a mode with |z| >= 1 cannot be moved by the input "
                f"(PBH margin {diag.stabilizability_margin:.2g}); no sliding hyperplane can stabilize it"
                + _mode_hint(spec, plant, "input")
            )
        if not diag.detectable:
            problems.append(
                f"{path}: plant: the plant is not detectable - a mode with |z| >= 1 does not show in the output "
                f"(PBH margin {diag.detectability_margin:.2g}); no observer (target filter) can estimate it"
                + _mode_hint(spec, plant, "output")
            )
        if spec.hyperplane.method == "placement" and diag.controllability_margin <= 1e-10:
            problems.append(f"{path}: hyperplane.method = 'placement': the plant is not controllable "
                            f"(margin {diag.controllability_margin:.2g}), so its poles cannot all be placed; use 'lqr' or 'qltr'")
    # constraints
    try:
        params = solve_parameters(spec.dvsc.given)
        got["parameters"] = params
    except (DvscError, ValueError) as exc:
        problems.append(f"{path}: dvsc ({_given_text(spec.dvsc.given)}): {_first_line(exc)}")
        params = None
    if spec.sweep is not None and "alpha" in spec.dvsc.given:
        for a in spec.sweep.alpha:
            g = dict(spec.dvsc.given, alpha=a)
            try:
                solve_parameters(g)
            except (DvscError, ValueError) as exc:
                others = ", ".join(f"dvsc.{k} = {v:g}" for k, v in spec.dvsc.given.items() if k != "alpha")
                problems.append(f"{path}: sweep.alpha = {a:g} (with {others}): {_first_line(exc)}")
    if spec.plant.kind == "modes":
        nyq_hz = 0.5 / spec.plant.ts
        for i, m in enumerate(spec.plant.modes):
            if m.frequency_hz > nyq_hz:
                got.setdefault("warnings", []).append(
                    f"plant.modes[{i}].frequency_hz = {m.frequency_hz:g} is above the Nyquist frequency {nyq_hz:g} Hz: "
                    f"after sampling it appears aliased near {abs(m.frequency_hz - round(m.frequency_hz / (2 * nyq_hz)) * 2 * nyq_hz):.4g} Hz "
                    "(the exact ZOH model includes this)")
    if plant is not None and spec.plant.time == "continuous" and params is not None:
        if abs(params.dt - spec.plant.ts) > 1e-12 * spec.plant.ts:
            got.setdefault("warnings", []).append(
                f"dvsc.dt = {params.dt:g} differs from plant.ts = {spec.plant.ts:g}: the constraint equations use dt as the sampling period")
    # target
    omega = None
    if plant is not None and "diagnostics" in got and got["diagnostics"].detectable:
        omega = frequency_grid(spec, plant.ts)
        got["omega"] = omega
        try:
            got["target"] = design_target(spec, plant, omega)
        except (DvscError, ValueError, np.linalg.LinAlgError) as exc:
            hint = ("; the noise must reach every mode on the unit circle (try target.G = \"input\", noise at the plant input)"
                    if ("stabiliz" in str(exc).lower() or "riccati" in type(exc).__name__.lower()) and spec.target.G != "input" else "")
            key = "target.crossover" if spec.target.method == "crossover" else "target"
            problems.append(f"{path}: {key}: the target filter cannot be designed: {_first_line(exc)}{hint}")
    # observer
    if "target" in got:
        try:
            got["observer"] = design_observer(spec, plant, got["target"])
            ob = got["observer"]
            if np.max(np.abs(ob.poles)) >= 1:
                problems.append(f"{path}: observer: the augmented observer is unstable (pole magnitude {np.max(np.abs(ob.poles)):.4g})")
        except (DvscError, ValueError, np.linalg.LinAlgError) as exc:
            key = {"bias": "observer.augmentation", "disturbance-state": "observer.disturbance"}.get(spec.observer.augmentation, "observer")
            if spec.observer.poles is not None:
                key = "observer.poles"
            problems.append(f"{path}: {key} = {spec.observer.augmentation!r}: the observer cannot be designed: {_first_line(exc)}")
    # family members
    if spec.family is not None and plant is not None:
        for i, m in enumerate(spec.family.members):
            try:
                pm = build_plant(perturb_plant(spec.plant, m.changes, spec.family.perturb))
                if pm.n != plant.n:
                    problems.append(f"{path}: family member '{m.name}': has {pm.n} states; the design model has {plant.n}")
            except (DvscError, ValueError, TypeError) as exc:
                problems.append(f"{path}: family member '{m.name}' ({', '.join(f'{k} = {v:g}' for k, v in m.changes.items())}): "
                                f"the plant cannot be built: {_first_line(exc)}")
    return problems, got


def _mode_hint(spec: DesignSpec, plant: SampledPlant, side: str) -> str:
    """Name the offending mode in the file's terms where possible."""
    A = plant.A
    M = plant.B if side == "input" else plant.C.T
    AA = A if side == "input" else A.T
    lam, V = np.linalg.eig(A if side == "input" else A.T)
    worst = None
    for i, l in enumerate(lam):
        if abs(l) < 1 - 1e-12:
            continue
        Mx = np.hstack([AA - l * np.eye(A.shape[0]), M])
        s = np.linalg.svd(Mx, compute_uv=False)[-1] / max(np.linalg.norm(Mx), 1e-300)
        if worst is None or s < worst[0]:
            worst = (s, l)
    if worst is None:
        return ""
    z = worst[1]
    txt = f" (the mode at z = {fmt(z)}"
    if plant.Ac is not None and z != 0:
        s = np.log(complex(z)) / plant.ts
        txt += f", s = {fmt(s)}, {abs(s) / (2 * np.pi):.4g} Hz"
        if spec.plant.kind == "modes":
            for i, m in enumerate(spec.plant.modes):
                if abs(abs(s) / (2 * np.pi) - m.frequency_hz) <= 1e-6 * max(1.0, m.frequency_hz):
                    txt += f": plant.modes[{i}]"
    return txt + ")"


def load_design(path: str | Path) -> DesignSpec:
    """Read and validate a design file (schema only); raises DesignFileError."""
    p, doc = read_design_text(path)
    return parse_design(doc, p)


def check_file(path: str | Path) -> CheckResult:
    """``dvsc check FILE``: validate the file and everything computable before the hyperplane.

    Raises
    ------
    DesignFileError
        Listing every problem, each with the file, the key path, the value
        and what was expected (or why it is infeasible, in the file's terms).
    """
    spec = load_design(path)
    problems, got = _feasibility(spec)
    if problems:
        raise DesignFileError(spec.path, problems)
    warnings = list(got["diagnostics"].warnings) + got.get("warnings", [])
    return CheckResult(spec, got["plant"], got["diagnostics"], got["parameters"], got["target"], got["observer"],
                       got["omega"], tuple(warnings))


# ----------------------------------------------------------------------------
# design
# ----------------------------------------------------------------------------
@dataclass(frozen=True)
class DesignRun:
    """``dvsc design``: the design(s) with loops, recovery error, margins, auto-rho and robustness.

    ``analyses`` holds one :class:`~dvsc.project.design.HyperplaneAnalysis`
    per rho (one for ``lqr``/``placement``/``rho = "auto"``); ``chosen`` is
    the one simulated and evaluated on the family (the auto-tuned rho, else
    the first listed).
    """

    check: CheckResult
    analyses: tuple[HyperplaneAnalysis, ...]
    chosen: int
    auto: AutoRhoResult | None
    robustness: RobustnessResult | None
    target_loop: Any = field(repr=False)

    @property
    def spec(self) -> DesignSpec:
        return self.check.spec

    @property
    def design(self) -> HyperplaneAnalysis:
        return self.analyses[self.chosen]

    def to_dict(self) -> dict:
        c = self.check
        return jsonable({
            "file": c.spec.path, "name": c.spec.name, "description": c.spec.description,
            "plant": c.plant.to_dict(), "diagnostics": c.diagnostics.to_dict(),
            "parameters": c.parameters.to_dict(),
            "target": dict(c.target.to_dict(), crossover=c.target.crossover),
            "observer": c.observer.to_dict(),
            "hyperplane": {"method": c.spec.hyperplane.method, "lqr_method": c.spec.hyperplane.lqr_method},
            "designs": [a.to_dict() for a in self.analyses],
            "chosen": self.chosen,
            "auto_rho": None if self.auto is None else self.auto.to_dict(),
            "robustness": None if self.robustness is None else self.robustness.to_dict(),
            "warnings": list(c.warnings),
            "loops": {
                "omega": c.omega,
                "target_db": 20 * np.log10(self.target_loop.sigma_loop[:, 0]),
                "compensator_db": [20 * np.log10(a.recovery.compensator.sigma_loop[:, 0]) for a in self.analyses],
                "error_db": [20 * np.log10(a.recovery.sigma_E[:, 0]) for a in self.analyses],
            },
        })

    def summary(self) -> str:
        c = self.check
        lines = [c.summary()]
        for a in self.analyses:
            lines.append(
                f"  design{'' if a.rho is None else f' rho = {a.rho:.4g}'}: recovery error {a.recovery_error_db:.2f} dB "
                f"(relative, below target crossover), crossover {fmt(a.crossover) if a.crossover else 'none'} rad/s, "
                f"GM {fmt(a.summary()['gain_margin_db'])} dB, PM {fmt(a.summary()['phase_margin_deg'])} deg, "
                f"max|S| {20 * math.log10(a.peak_sensitivity):.2f} dB, stable inside layer: {a.closed_loop_stable}"
                + (f", Riccati residual {a.riccati_residual:.1e}" if a.riccati_residual is not None else "")
                + (f", cond(eigenvectors of A - BF) {a.eigvec_condition:.2g}" if a.eigvec_condition is not None else "")
            )
        if self.auto is not None:
            lines.append("  auto rho: " + self.auto.message)
        if self.robustness is not None:
            lines.append("  robustness: " + self.robustness.summary())
        return "\n".join(lines)


def _evaluate_rho(spec, chk: CheckResult):
    """rho -> H4's relative recovery error below the target crossover (dB) for the qLTR design at rho."""
    from ..analysis.recovery import recovery_error

    p = chk.plant

    def ev(rho: float) -> float:
        (d,) = hyperplane_designs(spec, p, chk.target.H, chk.parameters.alpha, [rho])
        rec = recovery_error(p.A, p.B, p.C, np.atleast_2d(d.F), chk.target.H, chk.omega, dt=p.ts, on_defective="skip")
        return float(rec.max_relative_error_db_below_crossover)
    return ev


#: auto-rho results of this process, by file text (the search is deterministic)
_AUTO_CACHE: dict[str, AutoRhoResult] = {}


def design_file(path: str | Path, *, out: str | Path | None = None, family: bool = True,
                progress: Progress = None, analyse: str = "all") -> DesignRun:
    """``dvsc design FILE --out DIR`` (see :class:`DesignRun`); writes ``design.json``, ``index.html`` and figures.

    ``family=False`` skips the robustness evaluation; ``analyse="chosen"``
    designs only the chosen hyperplane (the first rho of a list), as
    :func:`simulate_file` does.
    """
    say = progress or (lambda s: None)
    chk = check_file(path)
    spec = chk.spec
    h = spec.hyperplane
    auto = None
    alpha = chk.parameters.alpha
    if h.method == "qltr" and h.rho == "auto":
        say("searching rho (auto)")
        a = h.auto
        key = Path(spec.path).read_text(encoding="utf-8")
        auto = _AUTO_CACHE.get(key)
        if auto is None:
            auto = auto_rho(_evaluate_rho(spec, chk), tolerance_db=a.tolerance_db, rho_min=a.rho_min, rho_max=a.rho_max,
                            refine=a.refine, diagnostics=chk.diagnostics)
            _AUTO_CACHE[key] = auto
        if not math.isfinite(auto.rho):
            raise InfeasibleError(f"{spec.path}: hyperplane.rho = \"auto\": {auto.message}")
        rhos = [auto.rho]
    elif h.method == "qltr":
        rhos = list(h.rho) if analyse == "all" else list(h.rho)[:1]
    else:
        rhos = [None]
    say("designing hyperplanes")
    try:
        designs = hyperplane_designs(spec, chk.plant, chk.target.H, alpha, [r for r in rhos if r is not None] or None) \
            if h.method == "qltr" else hyperplane_designs(spec, chk.plant, chk.target.H, alpha)
    except (DvscError, ValueError, np.linalg.LinAlgError) as exc:
        if h.method == "qltr":
            what = f"hyperplane.rho = {', '.join(f'{r:g}' for r in rhos)} (lqr_method = {h.lqr_method!r})"
        elif h.method == "lqr":
            what = f"hyperplane.Qd with lqr_method = {h.lqr_method!r}"
        else:
            what = "hyperplane.poles"
        raise DesignFileError(spec.path, [f"{spec.path}: {what}, dvsc.alpha = {alpha:g}: the hyperplane cannot be designed: "
                                          f"{_first_line(exc)}"]) from exc
    analyses = tuple(analyse_hyperplane(chk.plant, chk.target, d, alpha, chk.omega, r) for d, r in zip(designs, rhos))
    from ..analysis.frequency import target_loop

    tl = target_loop(chk.plant.A, chk.plant.C, chk.target.H, chk.omega, dt=chk.plant.ts)
    rob = None
    if family and spec.family is not None:
        say(f"evaluating {len(spec.family.members)} family members")
        a0 = analyses[0]
        rob = evaluate_family(spec, chk.plant, a0.F, a0.G, chk.parameters, chk.observer)
    run = DesignRun(chk, analyses, 0, auto, rob, tl)
    if out is not None:
        from .output import write_design

        write_design(run, out)
    return run


# ----------------------------------------------------------------------------
# simulate
# ----------------------------------------------------------------------------
@dataclass(frozen=True)
class SimulationRun:
    """``dvsc simulate``: every scenario of the file under the chosen design."""

    design: DesignRun
    runs: tuple[ScenarioRun, ...]

    def to_dict(self) -> dict:
        return jsonable({
            "file": self.design.spec.path,
            "rho": self.design.design.rho,
            "scenarios": [r.to_dict() for r in self.runs],
        })

    def summary(self) -> str:
        lines = [f"{self.design.spec.path}: {len(self.runs)} scenario(s), design rho = {self.design.design.rho}"]
        for r in self.runs:
            m = r.metrics
            st = m.get("settling_time")
            lines.append(
                f"  {r.scenario.name}: settling {('%.3g ms' % (st * 1e3)) if st is not None and math.isfinite(st) else 'not settled'}, "
                f"peak error {m['peak_error']:.4g} {r.unit}, peak |u| {m['peak_u']:.4g}, "
                f"outside layer {100 * m['fraction_outside']:.1f} %, back inside at end: {m['returned_to_boundary_layer']}"
            )
        return "\n".join(lines)


def simulate_file(path: str | Path, *, out: str | Path | None = None, scenarios: list[str] | None = None,
                  progress: Progress = None) -> SimulationRun:
    """``dvsc simulate FILE --out DIR``: scenarios, figures (``<scenario>.png``) and ``metrics.json``."""
    say = progress or (lambda s: None)
    d = design_file(path, family=False, progress=progress, analyse="chosen")
    spec = d.spec
    chosen = d.design
    names = scenarios or [s.name for s in spec.scenarios]
    runs = []
    for nm in names:
        try:
            s = spec.scenario(nm)
        except KeyError:
            raise DesignFileError(spec.path, [f"{spec.path}: scenario '{nm}' is not in the file; scenarios are: "
                                              f"{', '.join(x.name for x in spec.scenarios) or 'none'}"]) from None
        say(f"simulating {nm}")
        runs.append(run_scenario(spec, s, d.check.plant, d.check.plant, d.check.observer, chosen.G, d.check.parameters))
    res = SimulationRun(d, tuple(runs))
    if out is not None:
        from .output import write_simulation

        write_simulation(res, out)
    return res


# ----------------------------------------------------------------------------
# sweep
# ----------------------------------------------------------------------------
SWEEP_FIELDS = ("recovery_error_db", "crossover", "gain_margin_db", "phase_margin_deg", "peak_sensitivity_db", "settling_time")
SWEEP_LABELS = {
    "recovery_error_db": "relative recovery error below target crossover (dB)",
    "crossover": "compensator loop crossover (rad/s)",
    "gain_margin_db": "gain margin (dB)",
    "phase_margin_deg": "phase margin (deg)",
    "peak_sensitivity_db": "peak sensitivity max|S| (dB)",
    "settling_time": "settling time (s)",
}


@dataclass(frozen=True)
class SweepResult:
    """``dvsc sweep``: an alpha x rho grid. ``table[field][i][j]`` is for ``alpha[i]``, ``rho[j]``;
    ``failures[(i, j)]`` says why a cell has no design."""

    spec: DesignSpec
    alpha: tuple
    rho: tuple
    table: dict
    failures: dict
    scenario: str | None

    def to_dict(self) -> dict:
        return jsonable({
            "file": self.spec.path, "alpha": self.alpha, "rho": self.rho, "scenario": self.scenario,
            "table": self.table,
            "failures": [{"alpha": self.alpha[i], "rho": self.rho[j], "reason": r} for (i, j), r in sorted(self.failures.items())],
        })

    def csv(self) -> str:
        buf = io.StringIO()
        w = csv.writer(buf, lineterminator="\n")
        w.writerow(["alpha", "rho", *SWEEP_FIELDS, "failure"])
        for i, a in enumerate(self.alpha):
            for j, r in enumerate(self.rho):
                w.writerow([repr(a), repr(r), *[_cell(self.table[f][i][j]) for f in SWEEP_FIELDS], self.failures.get((i, j), "")])
        return buf.getvalue()

    def summary(self) -> str:
        ok = sum(1 for i in range(len(self.alpha)) for j in range(len(self.rho)) if (i, j) not in self.failures)
        best = None
        for i in range(len(self.alpha)):
            for j in range(len(self.rho)):
                e = self.table["recovery_error_db"][i][j]
                if e is not None and math.isfinite(e) and (best is None or e < best[0]):
                    best = (e, self.alpha[i], self.rho[j])
        s = f"{self.spec.path}: sweep {len(self.alpha)} alpha x {len(self.rho)} rho, {ok} designs"
        if best:
            s += f"; smallest recovery error {best[0]:.2f} dB at alpha = {best[1]:g}, rho = {best[2]:g}"
        return s

    def plot(self, field_name: str = "recovery_error_db", ax: Any = None):
        """Heat map of one field over the grid (alpha rows, log10 rho columns)."""
        from ..report.plots import new_figure

        if ax is None:
            fig, ax = new_figure(figsize=(6.5, 4.2))
        Z = np.array([[np.nan if v is None else float(v) for v in row] for row in self.table[field_name]], float)
        im = ax.imshow(Z, aspect="auto", origin="lower", cmap="viridis")
        ax.set_xticks(range(len(self.rho)))
        ax.set_xticklabels([f"{math.log10(r):.3g}" for r in self.rho], fontsize=7)
        ax.set_yticks(range(len(self.alpha)))
        ax.set_yticklabels([f"{a:g}" for a in self.alpha], fontsize=7)
        ax.set_xlabel("log10 rho")
        ax.set_ylabel("alpha")
        ax.set_title(SWEEP_LABELS.get(field_name, field_name), fontsize=10)
        for i in range(Z.shape[0]):
            for j in range(Z.shape[1]):
                txt = "x" if (i, j) in self.failures else ("-" if not np.isfinite(Z[i, j]) else f"{Z[i, j]:.3g}")
                ax.text(j, i, txt, ha="center", va="center", fontsize=6, color="w")
        ax.figure.colorbar(im, ax=ax)
        return ax


def _qltr(spec, chk, alpha, rho):
    """A qLTR design (Qd = rho C'C) whatever hyperplane.method says: the sweep explores qLTR."""
    from .. import design as D

    p = chk.plant
    return tuple(D.qltr_hyperplanes(p.A, p.B, p.C, chk.target.H, alpha, [rho], method=spec.hyperplane.lqr_method).designs)


def _cell(v):
    if v is None:
        return ""
    return repr(float(v))


def sweep_file(path: str | Path, *, out: str | Path | None = None, progress: Progress = None) -> SweepResult:
    """``dvsc sweep FILE --out DIR``: recovery error, crossover, margins, settling time over alpha x rho."""
    say = progress or (lambda s: None)
    chk = check_file(path)
    spec = chk.spec
    if spec.sweep is None:
        raise DesignFileError(spec.path, [f"{spec.path}: sweep: missing; expected a table [sweep] with alpha and rho lists"])
    sw = spec.sweep
    scen = spec.scenario(sw.scenario) if sw.scenario else None
    table = {f: [[None] * len(sw.rho) for _ in sw.alpha] for f in SWEEP_FIELDS}
    failures: dict = {}
    for i, a in enumerate(sw.alpha):
        say(f"alpha = {a:g}")
        try:
            params = solve_parameters(dict(spec.dvsc.given, alpha=a))
        except (DvscError, ValueError) as exc:
            for j in range(len(sw.rho)):
                failures[(i, j)] = _first_line(exc)
            continue
        for j, r in enumerate(sw.rho):
            try:
                (d,) = _qltr(spec, chk, params.alpha, r)
                an = analyse_hyperplane(chk.plant, chk.target, d, params.alpha, chk.omega, r)
            except (DvscError, ValueError, np.linalg.LinAlgError) as exc:
                failures[(i, j)] = _first_line(exc)
                continue
            s = an.summary()
            table["recovery_error_db"][i][j] = an.recovery_error_db
            table["crossover"][i][j] = an.crossover
            table["gain_margin_db"][i][j] = s["gain_margin_db"] if isinstance(s["gain_margin_db"], float) else float("inf")
            table["phase_margin_deg"][i][j] = s["phase_margin_deg"] if isinstance(s["phase_margin_deg"], float) else None
            table["peak_sensitivity_db"][i][j] = 20 * math.log10(an.peak_sensitivity)
            if scen is not None:
                try:
                    run = run_scenario(spec, scen, chk.plant, chk.plant, chk.observer, an.G, params)
                    st = run.metrics["settling_time"]
                    table["settling_time"][i][j] = float("nan") if st is None else st
                except (DvscError, ValueError, np.linalg.LinAlgError) as exc:
                    table["settling_time"][i][j] = None
                    failures.setdefault((i, j), f"simulation: {_first_line(exc)}")
    res = SweepResult(spec, sw.alpha, sw.rho, table, failures, sw.scenario)
    if out is not None:
        from .output import write_sweep

        write_sweep(res, out)
    return res
