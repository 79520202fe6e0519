"""Python equivalents of ``dvsc check / design / simulate / sweep``.

Each function takes a design-file path and returns a result object
(:mod:`dvsc.project.results`); given ``out``, it writes its result to
``out/<command>/`` crash-safely (:mod:`dvsc._fs`: built beside, swapped in
atomically, ``out/index.html`` updated) and stores the design it computed
in ``out/.cache/`` for the next ``simulate`` / ``sweep`` of the same file
(:mod:`dvsc.project.cache`). The CLI (:mod:`dvsc.commands.project`) only
parses arguments and calls these.

Order of work, so that a mistake costs nothing: the output path is checked
first (:func:`dvsc._fs.check_out_dir`), then the file (schema, constraints,
plant: :func:`check_file`), then every argument (scenario names, that there
is something to simulate or sweep), and only then the design.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any, Callable

import numpy as np

from .._fs import check_out_dir
from ..errors import DesignFileError, DvscError, InfeasibleError
from . import cache
from .build import family_members, frequency_kwargs, hyperplane_kwargs, observer_kwargs, scenario_of, \
    target_kwargs
from .feasibility import feasibility
from .results import ANALYSIS_FIELDS, SWEEP_FIELDS, CheckResult, DesignRun, SimulationRun, SweepResult
from .schema import DesignSpec, parse_design, read_design_bytes
from .schema_dual import is_dual, parse_dual_design
from .api_dual import check_dual_file, design_dual_file, simulate_dual_file, sweep_dual_file

__all__ = ["load_design", "check_file", "design_file", "simulate_file", "sweep_file", "target_of", "observer_of",
           "CheckResult", "DesignRun", "SimulationRun", "SweepResult"]

Progress = Callable[[str], None] | None


def _first_line(exc: BaseException) -> str:
    s = str(exc).strip()
    return s.splitlines()[0] if s else type(exc).__name__


def load_design(path: str | Path) -> DesignSpec:
    """Read and validate a design file's schema (no numerics).

    Parameters
    ----------
    path : str or Path
        The TOML file.

    Returns
    -------
    DesignSpec

    Raises
    ------
    DesignFileError
        Every problem, each with the file, the key path, the value and what was expected.

    Examples
    --------
    >>> import pathlib, tempfile
    >>> from dvsc.project import write_template
    >>> p = write_template(pathlib.Path(tempfile.mkdtemp()) / "load.toml", plant="tf")
    >>> load_design(p).plant.kind
    'tf'
    """
    p, doc, _ = read_design_bytes(path)
    if is_dual(doc):
        return parse_dual_design(doc, p)
    return parse_design(doc, p)


def _dual(path: str | Path) -> bool:
    """Whether ``path`` is a two-actuator design file (then :mod:`dvsc.project.api_dual` runs the command);
    a file that cannot be read is not: the one-actuator path reports why."""
    try:
        return is_dual(read_design_bytes(path)[1])
    except DesignFileError:
        return False


def _check(path: str | Path) -> tuple[CheckResult, str]:
    p, doc, raw = read_design_bytes(path)
    spec = parse_design(doc, p)
    got, problems = feasibility(spec)
    if problems:
        raise DesignFileError(spec.path, [f"{spec.path}: {x}" for x in problems])
    return (CheckResult(spec, got.plant, got.diagnostics, got.parameters, got.warnings, got.notes, got.servo),
            cache.file_hash(raw))


def check_file(path: str | Path) -> CheckResult:
    """``dvsc check FILE``: the schema, the DVSC constraints and the plant; no design.

    Parameters
    ----------
    path : str or Path
        The TOML file.

    Returns
    -------
    CheckResult

    Raises
    ------
    DesignFileError
        Listing every problem, each with the file, the key path, the value and what was expected
        (or why it is infeasible, in the file's terms).

    Examples
    --------
    >>> import pathlib, tempfile
    >>> from dvsc.project import write_template
    >>> res = check_file(write_template(pathlib.Path(tempfile.mkdtemp()) / "check.toml", plant="modes"))
    >>> res.spec.plant.kind, res.plant.n
    ('modes', 5)
    """
    if _dual(path):
        return check_dual_file(path)
    return _check(path)[0]


# ----------------------------------------------------------------------------
# design
# ----------------------------------------------------------------------------
def _omega(spec: DesignSpec, ts: float) -> np.ndarray:
    from ..pipeline.target import frequency_grid  # design-time only (start-up budget of the check path)

    return frequency_grid(ts, **frequency_kwargs(spec.frequency))


def _target(chk: CheckResult, omega: np.ndarray) -> Any:
    from ..pipeline.target import design_target  # design-time only

    spec = chk.spec
    try:
        if spec.target.method == "disturbances":
            from ..design.implemented import kalman_weights  # design-time only

            p = chk.plant
            w = kalman_weights((p.A, p.B, p.C), chk.servo.disturbances, ts=p.ts)
            return design_target(p, omega=omega, method="kalman", G=w.G, Q=w.Q * spec.target.q_scale,
                                 R=float(w.R[0, 0]))
        return design_target(chk.plant, omega=omega, **target_kwargs(spec.target))
    except (DvscError, np.linalg.LinAlgError) as exc:
        key = "target.crossover" if spec.target.method == "crossover" else "target"
        raise DesignFileError(spec.path, [f"{spec.path}: {key}: the target filter cannot be designed: "
                                          f"{_first_line(exc)}"]) from exc


def _observer(chk: CheckResult, target: Any) -> Any:
    from ..pipeline.scenarios import design_observer  # design-time only

    spec = chk.spec
    o = spec.observer
    try:
        ob = design_observer(chk.plant, target, **observer_kwargs(o, chk.plant.ts))
    except (DvscError, np.linalg.LinAlgError) as exc:
        key = "observer.poles" if o.poles is not None else {
            "bias": "observer.augmentation", "disturbance-state": "observer.disturbance"}.get(o.augmentation, "observer")
        raise DesignFileError(spec.path, [f"{spec.path}: {key}: the observer cannot be designed: {_first_line(exc)}"]) \
            from exc
    if np.max(np.abs(ob.poles)) >= 1:
        raise DesignFileError(spec.path, [f"{spec.path}: observer: the augmented observer is unstable (pole magnitude "
                                          f"{np.max(np.abs(ob.poles)):.4g})"])
    return ob


def target_of(chk: Any, omega: Any) -> Any:
    """The target filter exactly as ``dvsc design`` makes it (for the tuner and campaigns).

    Parameters
    ----------
    chk : CheckResult or an object with ``spec``, ``plant``, ``servo``
    omega : ndarray
        The analysis grid (rad/s).

    Returns
    -------
    dvsc.pipeline.TargetDesign

    Raises
    ------
    DesignFileError
        The target filter cannot be designed (in the file's terms).
    """
    return _target(chk, omega)


def observer_of(chk: Any, target: Any) -> Any:
    """The observer exactly as ``dvsc design`` makes it (for the tuner and campaigns).

    Parameters
    ----------
    chk : CheckResult or an object with ``spec``, ``plant``
    target : dvsc.pipeline.TargetDesign

    Returns
    -------
    dvsc.pipeline.ObserverDesign

    Raises
    ------
    DesignFileError
        The observer cannot be designed or is unstable.
    """
    return _observer(chk, target)


def _hyperplane_error(spec: DesignSpec, alpha: float, rhos: list, exc: BaseException) -> DesignFileError:
    from .._format import num

    h = spec.hyperplane
    if h.method == "qltr":
        what = f"hyperplane.rho = {', '.join(num(r) for r in rhos)} (lqr_method = {h.lqr_method!r})"
    elif h.method == "lqr":
        what = f"hyperplane.Qd with lqr_method = {h.lqr_method!r}"
    else:
        what = "hyperplane.poles"
    return DesignFileError(spec.path, [f"{spec.path}: {what}, dvsc.alpha = {alpha:g}: the hyperplane cannot be "
                                       f"designed: {_first_line(exc)}"])


def _designs(chk: CheckResult, target: Any, omega: np.ndarray, say: Callable, *, chosen_only: bool) -> tuple:
    """``(analyses, auto)``: the hyperplanes of ``[hyperplane]`` analysed (only the first with ``chosen_only``)."""
    from .. import pipeline as P  # design-time only

    spec, plant = chk.spec, chk.plant
    h, alpha = spec.hyperplane, chk.parameters.alpha
    auto = None
    if h.method == "qltr" and h.rho == "auto":
        say("searching rho (auto)")
        a = h.auto
        auto = P.auto_rho(plant, target, alpha, omega=omega, tolerance_db=a.tolerance_db, rho_min=a.rho_min,
                          rho_max=a.rho_max, refine=a.refine, diagnostics=chk.diagnostics, lqr_method=h.lqr_method)
        if auto.rho is None:
            raise InfeasibleError(f"{spec.path}: hyperplane.rho = \"auto\": {auto.message}")
        rhos, designs = [auto.rho], (auto.design,)
    else:
        rhos = list(h.rho) if h.method == "qltr" else [None]
        if chosen_only:
            rhos = rhos[:1]
        say("designing hyperplanes")
        try:
            designs = P.design_hyperplanes(plant, target.H, alpha, **hyperplane_kwargs(h, rhos if h.method == "qltr"
                                                                                        else None))
        except (DvscError, np.linalg.LinAlgError) as exc:
            raise _hyperplane_error(spec, alpha, rhos, exc) from exc
    analyses = tuple(P.analyse_hyperplane(plant, target, d, alpha, omega, rho=r) for d, r in zip(designs, rhos))
    return analyses, auto


def _say(progress: Progress) -> Callable[[str], None]:
    return progress or (lambda s: None)


def design_file(path: str | Path, *, out: str | Path | None = None, family: bool = True,
                progress: Progress = None) -> DesignRun:
    """``dvsc design FILE --out DIR``: target filter, hyperplanes, loops, recovery error, margins, auto-rho, family.

    Parameters
    ----------
    path : str or Path
        The TOML file.
    out : str or Path, optional
        Output directory: the result goes to ``out/design/`` (``design.json``, ``index.html``, figures).
    family : bool
        Evaluate the ``[family]`` (False skips it).
    progress : callable, optional
        Called with a short text at each step.

    Returns
    -------
    DesignRun

    Raises
    ------
    InputError
        ``out`` exists and is not a directory (before any work).
    DesignFileError
        A problem of the file, or a design step that fails in the file's terms.
    InfeasibleError
        ``rho = "auto"`` finds no design.

    Examples
    --------
    >>> import pathlib, tempfile
    >>> from dvsc.project import write_template
    >>> run = design_file(write_template(pathlib.Path(tempfile.mkdtemp()) / "design.toml", plant="tf"))
    >>> run.design.closed_loop_stable, run.design.rho
    (True, 10000.0)
    """
    if out is not None:
        check_out_dir(out)
    if _dual(path):
        return design_dual_file(path, out=out, family=family, progress=progress)
    say = _say(progress)
    chk, key = _check(path)
    return _design(chk, key, out=out, family=family, say=say)


def _design(chk: CheckResult, key: str, *, out: Any, family: bool, say: Callable) -> DesignRun:
    from .. import pipeline as P  # design-time only

    spec = chk.spec
    omega = _omega(spec, chk.plant.ts)
    say("designing the target filter")
    target = _target(chk, omega)
    observer = _observer(chk, target)
    analyses, auto = _designs(chk, target, omega, say, chosen_only=False)
    rob = None
    members = family_members(spec) if family and spec.family is not None else []
    if members:
        say(f"evaluating {len(spec.family.members)} family members")
        a0 = analyses[0]
        names = spec.family.scenarios if spec.family.scenarios is not None else [s.name for s in spec.scenarios]
        names = [n for n in names if spec.scenario(n).kind != "track-following"]
        rob = P.evaluate_family(chk.plant, members, a0.F, a0.G, chk.parameters, observer, omega=omega,
                                scenarios=[scenario_of(spec.scenario(n)) for n in names],
                                feedforward=spec.observer.feedforward, switching=spec.dvsc.switching)
    rules = optimize = None
    if spec.rules is not None or spec.optimize is not None:
        from .rules_run import optimize_design, rules_design  # design-time only
        from .servo_run import _baseline

        rules = rules_design(chk, members, say) if spec.rules is not None else None
        if spec.optimize is not None:
            optimize = optimize_design(chk, members, rules, _baseline(chk)[0] if chk.servo else None, say)
    servo = None
    if spec.servo:
        from .servo_run import servo_design  # design-time only

        servo = servo_design(chk, analyses[0], observer, members=members, say=say, rules=rules)
    run = DesignRun(chk, target, observer, omega, analyses, 0, auto, rob, servo, rules, optimize)
    if out is not None:
        from .output import write_design  # drawing imports matplotlib

        from .rules_cache import design_entry

        block = cache.pack(key, target, run.design.rho, run.design.G, run.design.F, design_entry(run, family=family))
        write_design(run, out, block)
        cache.store(out, key, block)
    return run


# ----------------------------------------------------------------------------
# simulate
# ----------------------------------------------------------------------------
def _reuse(chk: CheckResult, key: str, *, out: Any, design: Any, say: Callable, hyperplane: bool) -> tuple:
    """``(target, rho, G, F, source)``: from the cache / ``--design``, else designed (and stored under ``out``)."""
    block, source = cache.load(key, out=out, design=design, file=chk.spec.path, need_hyperplane=hyperplane)
    omega = _omega(chk.spec, chk.plant.ts)
    if block is not None:
        say(source)
        target, rho, G, F = cache.unpack(block, omega)
        if G is not None or not hyperplane:
            return target, rho, G, F, source
    say("designing the target filter")
    target = _target(chk, omega)
    rho = G = F = None
    if hyperplane:
        (a,), _ = _designs(chk, target, omega, say, chosen_only=True)
        rho, G, F = a.rho, a.G, a.F
    if out is not None:
        cache.store(out, key, cache.pack(key, target, rho, G, F))
    return target, rho, G, F, "computed"


def simulate_file(path: str | Path, *, out: str | Path | None = None, scenarios: list[str] | None = None,
                  design: str | Path | None = None, progress: Progress = None, method: str = "kernel") -> SimulationRun:
    """``dvsc simulate FILE --out DIR``: the file's scenarios under the chosen design.

    The design is reused from ``out/.cache`` (or ``design``) when it was computed for this very file. With
    ``[rules]`` the DVSC is the rules' controller (:func:`dvsc.project.servo_simulate.rules_scenarios`).

    Parameters
    ----------
    path : str or Path
        The TOML file.
    out : str or Path, optional
        Output directory: ``out/simulate/`` gets ``metrics.json``, ``index.html`` and one figure per scenario.
    scenarios : list of str, optional
        Names of the scenarios to run (default all).
    design : str or Path, optional
        A ``design.json`` written by ``dvsc design`` for this file.
    progress : callable, optional
    method : {"kernel", "reference"}
        Simulation engine (:func:`dvsc.simulate.simulate_obdvsc`).

    Returns
    -------
    SimulationRun

    Raises
    ------
    InputError
        ``out`` exists and is not a directory.
    DesignFileError
        A problem of the file, no scenarios, an unknown scenario name (all before any design work),
        or a ``design`` computed for another file.

    Examples
    --------
    >>> import pathlib, tempfile
    >>> from dvsc.project import write_template
    >>> p = write_template(pathlib.Path(tempfile.mkdtemp()) / "sim.toml", plant="tf")
    >>> sim = simulate_file(p, scenarios=["unit step"], method="reference")
    >>> r = sim.runs[0]
    >>> r.scenario.name, r.metrics["returned_to_boundary_layer"]
    ('unit step', True)
    """
    if out is not None:
        check_out_dir(out)
    if _dual(path):
        return simulate_dual_file(path, out=out, scenarios=scenarios, design=design, progress=progress)
    say = _say(progress)
    chk, key = _check(path)
    spec = chk.spec
    if not spec.scenarios:
        raise DesignFileError(spec.path, [f"{spec.path}: scenarios: missing; nothing to simulate: the file has no "
                                          "[[scenarios]] (add one, e.g. kind = \"step\", amplitude = 1, duration = ...)"])
    known = [s.name for s in spec.scenarios]
    names = list(dict.fromkeys(scenarios)) if scenarios else known
    bad = [n for n in names if n not in known]
    if bad:
        from .schema_messages import near

        raise DesignFileError(spec.path, [f"{spec.path}: --scenario {n!r}: not a scenario of the file{near(n, known)}; "
                                          f"scenarios are: {', '.join(known)}" for n in bad])
    if out is not None:
        from .._fs import unique_names

        unique_names(names, ext=".png")  # file names are valid before any work (collisions are only suffixed)
    from .. import pipeline as P  # design-time only
    from .servo_simulate import rules_scenarios, servo_scenarios  # design-time only

    if spec.rules is not None:  # THE DVSC of the file is the [rules] one (dvsc design scores it, export writes it)
        rho, G, runs, servo_runs, source = rules_scenarios(chk, key, names, out=out, design=design, say=say,
                                                           method=method)
    else:
        target, rho, G, _, source = _reuse(chk, key, out=out, design=design, say=say, hyperplane=True)
        observer = _observer(chk, target)
        runs = []
        for nm in names:
            if spec.scenario(nm).kind == "track-following":
                continue
            say(f"simulating {nm}")
            runs.append(P.run_scenario(scenario_of(spec.scenario(nm)), chk.plant, observer, G, chk.parameters,
                                       switching=spec.dvsc.switching, feedforward=spec.observer.feedforward,
                                       method=method))
        servo_runs = servo_scenarios(chk, G, observer, names, say) if chk.servo is not None else ()
    collisions: tuple = ()
    if out is not None:
        from .._fs import unique_names

        collisions = tuple(unique_names(names, ext=".png").collisions)
    res = SimulationRun(spec, rho, G, tuple(runs), source, spec.plant.input_unit, collisions, servo_runs)
    if out is not None:
        from .output import write_simulation  # drawing imports matplotlib

        write_simulation(res, out)
    return res


# ----------------------------------------------------------------------------
# sweep
# ----------------------------------------------------------------------------
def _cell(chk: CheckResult, target: Any, omega: Any, params: Any, rho: float) -> Any:
    from .. import pipeline as P  # design-time only

    (d,) = P.design_hyperplanes(chk.plant, target.H, params.alpha, method="qltr", rhos=[rho],
                                lqr_method=getattr(chk.spec.hyperplane, "lqr_method", "constrained"))
    return P.analyse_hyperplane(chk.plant, target, d, params.alpha, omega, rho=rho)


def _cell_pes(chk: CheckResult, an: Any, params: Any, observer: Any) -> float | None:
    """Analytic 3-sigma PES of the cell's DVSC as implemented on the nominal plant (the disturbance models; None if
    the loop is unstable)."""
    from ..pipeline import servo as SV  # design-time only

    k = SV.dvsc_controller(chk.plant, an.G, params, observer, feedforward=chk.spec.observer.feedforward,
                           switching=chk.spec.dvsc.switching, setup=chk.servo)
    from ..analysis.pes import three_sigma_pes

    loop = SV.loop_of(chk.plant, k, chk.servo)
    if not loop.stable:
        return None
    return three_sigma_pes(loop, output=chk.servo.output, combine=chk.servo.combine)


def sweep_file(path: str | Path, *, out: str | Path | None = None, design: str | Path | None = None,
               progress: Progress = None) -> SweepResult:
    """``dvsc sweep FILE --out DIR``: recovery error, crossover, margins, settling time over the ``[sweep]`` grid.

    Every cell is a qLTR design (``Qd = rho C'C``) for its alpha, the other two given DVSC values kept.

    Parameters
    ----------
    path : str or Path
        The TOML file (with a ``[sweep]``).
    out : str or Path, optional
        Output directory: ``out/sweep/`` gets ``sweep.json``, ``sweep.csv``, ``index.html`` and heat maps.
    design : str or Path, optional
        A ``design.json`` of this file (its target filter is reused).
    progress : callable, optional

    Returns
    -------
    SweepResult

    Raises
    ------
    InputError
        ``out`` exists and is not a directory.
    DesignFileError
        A problem of the file, or no ``[sweep]`` (before any design work).

    Examples
    --------
    >>> import pathlib, tempfile
    >>> from dvsc.project import write_template
    >>> r = sweep_file(write_template(pathlib.Path(tempfile.mkdtemp()) / "sweep.toml", plant="tf", sweep=True))
    >>> len(r.alpha), len(r.rho), r.designs
    (2, 2, 4)
    """
    if out is not None:
        check_out_dir(out)
    if _dual(path):
        return sweep_dual_file(path, out=out, design=design, progress=progress)
    say = _say(progress)
    chk, key = _check(path)
    spec = chk.spec
    if spec.sweep is None:
        raise DesignFileError(spec.path, [f"{spec.path}: sweep: missing; expected a table [sweep] with alpha and rho "
                                          "(lists or {start, stop, num})"])
    from .. import pipeline as P  # design-time only

    sw = spec.sweep
    target = _reuse(chk, key, out=out, design=design, say=say, hyperplane=False)[0]
    omega = target.omega
    scen = scenario_of(spec.scenario(sw.scenario)) if sw.scenario else None
    pes_observer = _observer(chk, target) if chk.servo is not None and chk.servo.disturbances else None
    table: dict = {f: [[None] * len(sw.rho) for _ in sw.alpha] for f in SWEEP_FIELDS}
    failures: dict = {}
    for i, a in enumerate(sw.alpha):
        say(f"alpha = {a:g}")
        try:
            params = P.dvsc_parameters(**dict(spec.dvsc.given, alpha=a))
            observer = _observer(chk, target) if scen is not None else None
        except DvscError as exc:
            failures.update({(i, j): _first_line(exc) for j in range(len(sw.rho))})
            continue
        for j, r in enumerate(sw.rho):
            try:
                an = _cell(chk, target, omega, params, r)
            except (DvscError, np.linalg.LinAlgError) as exc:
                failures[(i, j)] = _first_line(exc)
                continue
            for f in ANALYSIS_FIELDS:
                table[f][i][j] = getattr(an, f)
            if pes_observer is not None:
                table["three_sigma_pes"][i][j] = _cell_pes(chk, an, params, pes_observer)
            if scen is not None:
                try:
                    run = P.run_scenario(scen, chk.plant, observer, an.G, params, switching=spec.dvsc.switching,
                                         feedforward=spec.observer.feedforward)
                    table["settling_time"][i][j] = run.metrics["settling_time"]
                except (DvscError, np.linalg.LinAlgError) as exc:
                    failures[(i, j)] = f"simulation: {_first_line(exc)}"
    res = SweepResult(spec, sw.alpha, sw.rho, table, failures, sw.scenario)
    if out is not None:
        from .output import write_sweep  # drawing imports matplotlib

        write_sweep(res, out)
    return res
