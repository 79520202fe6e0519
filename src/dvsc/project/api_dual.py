"""``dvsc check / design / simulate / sweep`` on a two-actuator (dual-stage) design file (issue 17).

:mod:`dvsc.project.api` hands a file with a ``[dual_stage]`` table here, so the commands and their
Python equivalents (``check_file``, ``design_file``, ``simulate_file``, ``sweep_file``) take both
kinds of file. The order of work is that of one-actuator files: the output path first, then the
file (schema with key paths, :mod:`dvsc.project.schema_dual`; plant, disturbances and per-channel
constraints, :mod:`dvsc.project.build_dual`), then the arguments, and only then the design.

* ``check``: :class:`~dvsc.project.results_dual.DualCheckResult`;
* ``design``: both controllers searched and scored on the family
  (:func:`dvsc.pipeline.dual_design.dual_stage_design`), ``out/design/`` written, the choice cached
  (:mod:`dvsc.project.dual_cache`);
* ``simulate``: the stroke-limited track following of both controllers on the nominal plant and on
  every member (:func:`dvsc.pipeline.dual_sim.simulate_dual`), the design from the cache when it
  matches the file (else it is designed first);
* ``sweep``: the DVSC over the ``[sweep]`` grid of target crossover x PZT weight, the other values
  those of the cached choice.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any, Callable

import numpy as np

from .._fs import check_out_dir
from ..errors import DesignFileError
from . import cache, dual_cache
from .build import frequency_kwargs
from .build_dual import check_dual, members_of, settings_of
from .results_dual import DualCheckResult, DualDesignRun, DualSimulationRun, DualSweepRun
from .schema import read_design_bytes
from .schema_dual import parse_dual_design

__all__ = ["check_dual_file", "design_dual_file", "simulate_dual_file", "sweep_dual_file"]

Progress = Callable[[str], None] | None


def _say(progress: Progress) -> Callable[[str], None]:
    return progress or (lambda s: None)


def _check(path: str | Path) -> tuple[DualCheckResult, str]:
    p, doc, raw = read_design_bytes(path)
    spec = parse_dual_design(doc, p)
    b = check_dual(spec)
    if b.problems:
        raise DesignFileError(spec.path, [f"{spec.path}: {x}" for x in b.problems])
    return DualCheckResult(spec, b.plant, b.setup, b.members, b.notes), cache.file_hash(raw)


def check_dual_file(path: str | Path) -> DualCheckResult:
    """``dvsc check FILE`` of a two-actuator file: schema, plant, disturbances, constraints; no design.

    Parameters
    ----------
    path : str or Path

    Returns
    -------
    DualCheckResult

    Raises
    ------
    DesignFileError
        Every problem, each with the file, the key path, the value and what was expected.

    Examples
    --------
    >>> r = check_dual_file("examples/dual_stage.toml")
    >>> r.plant.n, len(r.members)
    (22, 9)
    """
    return _check(path)[0]


def _freq_hz(spec: Any, ts: float) -> np.ndarray:
    from ..pipeline.target import frequency_grid  # design-time only (the check path's start-up budget)

    return frequency_grid(ts, **frequency_kwargs(spec.frequency)) / (2 * np.pi)


def design_dual_file(path: str | Path, *, out: str | Path | None = None, family: bool = True,
                     progress: Progress = None) -> DualDesignRun:
    """``dvsc design FILE --out DIR`` of a two-actuator file (module docstring).

    Parameters
    ----------
    path : str or Path
    out : str or Path, optional
        The result goes to ``out/design/`` (``design.json``, ``index.html``, figures).
    family : bool
        Choose and score on the ``[family]`` (False: the nominal plant alone).
    progress : callable, optional

    Returns
    -------
    DualDesignRun

    Raises
    ------
    InputError
        ``out`` exists and is not a directory (before any work).
    DesignFileError
        A problem of the file.
    DesignError
        No grid point meets the floors on the nominal plant.
    """
    if out is not None:
        check_out_dir(out)
    chk, key = _check(path)
    return _design(chk, key, out=out, family=family, say=_say(progress))


def _design(chk: DualCheckResult, key: str, *, out: Any, family: bool, say: Callable) -> DualDesignRun:
    from ..pipeline.dual_design import choice_of, dual_stage_design  # design-time only

    spec = chk.spec
    members = members_of(spec, chk.plant) if family else ()
    design = dual_stage_design(chk.plant, chk.setup, settings_of(spec), members=members,
                               freq_hz=_freq_hz(spec, chk.plant.ts), progress=say)
    run = DualDesignRun(chk, design)
    if out is not None:
        from .output_dual import write_dual_design  # drawing imports matplotlib

        block = dual_cache.pack(key, choice_of(design))
        write_dual_design(run, out, block)
        dual_cache.store(out, key, block)
    return run


def _choice(chk: DualCheckResult, key: str, *, out: Any, design: Any, say: Callable) -> tuple[dict, str]:
    block, source = dual_cache.load(key, out=out, design=design, file=chk.spec.path)
    if block is not None:
        say(source)
        return block["choice"], source
    say("no design of this file cached: designing it first (the searches)")
    from ..pipeline.dual_design import choice_of  # design-time only

    run = _design(chk, key, out=None, family=True, say=say)
    block = dual_cache.pack(key, choice_of(run.design))
    if out is not None:
        dual_cache.store(out, key, block)
    return block["choice"], "computed"


def simulate_dual_file(path: str | Path, *, out: str | Path | None = None, scenarios: list[str] | None = None,
                       design: str | Path | None = None, members: bool = True,
                       progress: Progress = None) -> DualSimulationRun:
    """``dvsc simulate FILE --out DIR`` of a two-actuator file: stroke-limited track following (module docstring).

    Parameters
    ----------
    path : str or Path
    out : str or Path, optional
        ``out/simulate/`` gets ``metrics.json``, ``index.html`` and the figures.
    scenarios : list of str, optional
        Refused: a two-actuator file has no ``[[scenarios]]``.
    design : str or Path, optional
        A ``design.json`` of this file.
    members : bool
        Also run every family member (with the nominal designs).
    progress : callable, optional

    Returns
    -------
    DualSimulationRun

    Raises
    ------
    InputError
        ``out`` exists and is not a directory.
    DesignFileError
        A problem of the file, ``scenarios`` given, ``pes.simulate_steps = 0``, a ``design`` of another file
        (all before any design work).
    """
    if out is not None:
        check_out_dir(out)
    say = _say(progress)
    chk, key = _check(path)
    spec = chk.spec
    if scenarios:
        raise DesignFileError(spec.path, [f"{spec.path}: --scenario {', '.join(map(repr, scenarios))}: a two-actuator "
                                          "file has no [[scenarios]]; dvsc simulate runs the stroke-limited track "
                                          "following of [pes] (simulate_steps, seed)"])
    n = chk.setup.simulate_steps
    if n <= 0:
        raise DesignFileError(spec.path, [f"{spec.path}: pes.simulate_steps = {n}: nothing to simulate; give the "
                                          "number of scored steps of the stroke-limited run (e.g. 16384)"])
    choice, source = _choice(chk, key, out=out, design=design, say=say)
    from ..pipeline.dual_design import CONTROLLERS, redesign  # design-time only
    from ..pipeline.dual_sim import simulate_dual

    d, b = redesign(chk.plant, chk.setup, settings_of(spec), choice)
    plants = [("nominal", chk.plant)] + (list(members_of(spec, chk.plant)) if members else [])
    runs, names = [], []
    for mname, mp in plants:
        for c, pl, k in ((CONTROLLERS[0], mp.with_input_blocks(*d.plant.input_blocks) if any(d.plant.input_blocks)
                          else mp, d.controller), (CONTROLLERS[1], mp, b)):
            say(f"simulating {c} on {mname} ({n} steps, stroke {chk.plant.stroke:g})")
            runs.append(simulate_dual(pl, k, chk.setup, n_steps=n, transient_steps=chk.setup.transient_steps, name=c))
            names.append(mname)
    res = DualSimulationRun(spec, tuple(runs), tuple(names), source, float(chk.plant.stroke))
    if out is not None:
        from .output_dual import write_dual_simulation  # drawing imports matplotlib

        write_dual_simulation(res, out)
    return res


def sweep_dual_file(path: str | Path, *, out: str | Path | None = None, design: str | Path | None = None,
                    progress: Progress = None) -> DualSweepRun:
    """``dvsc sweep FILE --out DIR`` of a two-actuator file: the DVSC over target crossover x PZT weight.

    The other values of every cell (the PZT's target noise, ``rho``, alphas) are those of the cached
    choice when the file was designed (``out/.cache`` or ``design``), else the first of ``[dvsc]``'s grid.

    Parameters
    ----------
    path : str or Path
    out : str or Path, optional
        ``out/sweep/`` gets ``sweep.json``, ``sweep.csv``, ``index.html`` and heat maps.
    design : str or Path, optional
    progress : callable, optional

    Returns
    -------
    DualSweepRun

    Raises
    ------
    InputError
        ``out`` exists and is not a directory.
    DesignFileError
        A problem of the file, or no ``[sweep]`` (before any design work).
    """
    if out is not None:
        check_out_dir(out)
    say = _say(progress)
    chk, key = _check(path)
    spec = chk.spec
    if spec.sweep is None:
        raise DesignFileError(spec.path, [f"{spec.path}: sweep: missing; expected a table [sweep] with crossover_hz "
                                          "(and pzt_weight), lists or {start, stop, num}"])
    from ..pipeline.dual_design import dual_sweep  # design-time only
    from .schema_family import RangeSpec

    block, source = dual_cache.load(key, out=out, design=design, file=spec.path)
    fixed = None
    if block is not None:
        c = block["choice"]["dvsc"]
        fixed = {"pzt_noise": c["pzt_noise"], "rho": c["rho"], "alphas": c["alphas"]}
        say(source)
    sw = spec.sweep

    def vals(v: Any) -> tuple:
        return v.values(log=True) if isinstance(v, RangeSpec) else tuple(v)

    res = DualSweepRun(spec, dual_sweep(chk.plant, chk.setup, settings_of(spec), crossovers_hz=vals(sw.crossover_hz),
                                        pzt_weights=vals(sw.pzt_weight), fixed=fixed, progress=say),
                       source if block is not None else "first values of [dvsc]")
    if out is not None:
        from .output_dual import write_dual_sweep  # drawing imports matplotlib

        write_dual_sweep(res, out)
    return res
