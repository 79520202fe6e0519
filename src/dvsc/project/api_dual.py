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
  those of the cached choice;
* ``export``: the chosen DVSC as C99 code (:mod:`dvsc.export.c_dual`: inputs head position and
  target, outputs the VCM and PZT commands after the controller's input blocks, the per-channel
  boundary-layer law, the PZT command limit ``stroke / |PZT static gain|`` with its anti-windup and
  the ``[pes]`` start-up of ``transient_steps``, all as in ``simulate``) and ``controller.json`` (its
  matrices, :func:`dvsc.export.c_dual.multi_controller_export`), in ``out/export/``.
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

__all__ = ["check_dual_file", "design_dual_file", "simulate_dual_file", "sweep_dual_file", "export_dual_file",
           "check_dual_doc", "dual_choice"]

Progress = Callable[[str], None] | None


def _say(progress: Progress) -> Callable[[str], None]:
    return progress or (lambda s: None)


def _check(path: str | Path) -> tuple[DualCheckResult, str]:
    return check_dual_doc(*read_design_bytes(path))


def check_dual_doc(path: str, doc: dict, raw: bytes) -> tuple[DualCheckResult, str]:
    """``dvsc check`` of a two-actuator file already read (:func:`dvsc.project.schema.read_design_bytes`), and its
    design-cache key.

    Parameters
    ----------
    path : str
        The file name used in the messages.
    doc : dict
        The parsed TOML.
    raw : bytes
        The file's bytes (the cache key: :func:`dvsc.project.cache.file_hash`).

    Returns
    -------
    (DualCheckResult, str)

    Raises
    ------
    DesignFileError
        Every problem of the file, each with its key path.

    Examples
    --------
    >>> from dvsc.project.schema import read_design_bytes
    >>> r, key = check_dual_doc(*read_design_bytes("examples/dual_stage.toml"))
    >>> r.plant.n, len(key)
    (22, 64)
    """
    spec = parse_dual_design(doc, path)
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


def dual_choice(chk: DualCheckResult, key: str, *, out: str | Path | None = None, design: str | Path | None = None,
                progress: Progress = None) -> tuple[dict, str]:
    """The choice of ``dvsc design`` for this file (what ``simulate`` and ``campaign`` rebuild the controllers from).

    Reused from ``out/.cache`` or ``design`` when computed for this very file (its bytes and dvsc version), else the
    searches run now and the choice is cached in ``out/.cache``.

    Parameters
    ----------
    chk : DualCheckResult
        :func:`check_dual_doc`.
    key : str
        Its cache key.
    out : str or Path, optional
        The command's ``--out``.
    design : str or Path, optional
        A ``design.json`` of this file.
    progress : callable, optional

    Returns
    -------
    (dict, str)
        :func:`dvsc.pipeline.dual_design.choice_of`'s parameters and where they came from.

    Raises
    ------
    DesignFileError
        ``design`` is not a ``design.json`` of this file.
    DesignError
        The searches find no admissible point.
    """
    return _choice(chk, key, out=out, design=design, say=_say(progress))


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
        fixed = {"pzt_noise": c["pzt_noise"], "rho": c["rho"], "alphas": c["alphas"],
                 "observer": c.get("observer", "prediction")}  # choices of before the observer key: prediction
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


def export_dual_file(path: str | Path, *, out: str | Path, format: str = "c", prefix: str = "dvsc",
                     design: str | Path | None = None, progress: Progress = None) -> Any:
    """``dvsc export FILE --out DIR`` of a two-actuator file: the chosen DVSC as C99 code (module docstring).

    The design is reused from ``out/.cache`` or ``design`` when it was computed for this very file
    (else the searches run first, as ``dvsc simulate``).

    Parameters
    ----------
    path : str or Path
    out : str or Path
        The files go to ``out/export/``: ``<prefix>.h``, ``<prefix>.c``, ``controller.json``.
    format : {"c"}
    prefix : str
        C identifier of the generated functions and types.
    design : str or Path, optional
        A ``design.json`` of this file.
    progress : callable, optional

    Returns
    -------
    ExportResult
        Of :mod:`dvsc.project.api_export` (``controller`` the MultiImplementedController).

    Raises
    ------
    InputError
        ``out`` is not a directory, an unknown format or a bad prefix (before any work).
    DesignFileError
        A problem of the file, a ``design`` of another file.

    Examples
    --------
    >>> import pathlib, tempfile
    >>> d = pathlib.Path(tempfile.mkdtemp())
    >>> export_dual_file("examples/dual_stage.toml", out=d, format="py")
    Traceback (most recent call last):
    ...
    dvsc.errors.InputError: --format 'py': expected one of c
    """
    from ..errors import InputError
    from ..export.c import _ident
    from .api_export import FORMATS, ExportResult

    check_out_dir(out)
    if format not in FORMATS:
        raise InputError(f"--format {format!r}: expected one of {', '.join(FORMATS)}")
    _ident(prefix)
    say = _say(progress)
    chk, key = _check(path)
    spec = chk.spec
    choice, source = _choice(chk, key, out=out, design=design, say=say)
    from .._fs import dump_json
    from ..export.c_dual import multi_c_code, multi_controller_export
    from ..pipeline.dual_design import redesign  # design-time only
    from .output import _publish

    d, _ = redesign(chk.plant, chk.setup, settings_of(spec), choice)
    pl = chk.plant
    u_max = None if (pl.stroke is None or not np.isfinite(pl.pzt.dc_gain)) else float(pl.stroke / abs(pl.pzt.dc_gain))
    kw = {"u_max": u_max, "limited": 1, "settle_steps": int(chk.setup.transient_steps)}
    k, blocks = d.controller, d.plant.input_blocks
    code = multi_c_code(k, blocks, prefix=prefix, name=f"{spec.name} ({spec.path})", **kw)
    names = [f"{prefix}.h", f"{prefix}.c", "controller.json"]
    doc = {"file": spec.path, "choice": choice, "stroke": pl.stroke,
           "controller": multi_controller_export(k, blocks, **kw)}

    def build(folder: Path) -> None:
        (folder / names[0]).write_text(code.header, encoding="utf-8")
        (folder / names[1]).write_text(code.source, encoding="utf-8")
        (folder / names[2]).write_text(dump_json(doc), encoding="utf-8")

    folder = _publish(out, "export", build, spec.name)
    return ExportResult(spec.path, format, tuple(str(folder / n) for n in names), k, source)
