"""``dvsc export FILE --format c --out DIR``: the file's DVSC controller as code for drive firmware.

The design is reused from ``DIR/.cache`` when ``dvsc design`` computed it
for this very file (else designed, no family); the controller is the
chosen design as implemented (:func:`dvsc.pipeline.servo.dvsc_controller`:
observer, augmentation, feedforward, the file's ``[[blocks]]``). Written
crash-safely to ``DIR/export/`` (:func:`dvsc._fs.replace_dir`):
``<prefix>.h``, ``<prefix>.c`` (:mod:`dvsc.export.c`) and
``controller.json`` (the same controller's matrices and law parameters,
:func:`dvsc.pipeline.servo.controller_export`).

A file with ``[rules]`` exports the controller ``dvsc design`` scores and
recommends for it instead, built as :func:`dvsc.project.servo_run.servo_design`
builds it: :func:`dvsc.project.rules_run.rules_design` (on the file's
``[family]`` members, as ``dvsc design`` without ``--no-family``), then the
plain rules design as implemented, or with ``[rules] robust = true`` the
robust design's controller (reduced design model, automatic notches, possibly
the current estimator of eq. 3.23). That controller is reused from
``DIR/.cache`` (or ``--design design.json``) when ``dvsc design`` or an earlier
``simulate`` / ``export`` stored it for this very file, else designed (about a
minute for a robust example) and stored (:mod:`dvsc.project.rules_cache`);
``controller.json`` says which design was exported (``"design"``).
"""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from .._fs import check_out_dir, dump_json
from .._result import Result
from ..errors import InputError
from .rules_cache import ROBUST_RULES, RULES

__all__ = ["ExportResult", "export_file", "FORMATS", "RULES", "ROBUST_RULES"]

#: Export formats.
FORMATS = ("c",)


@dataclass(frozen=True, repr=False)
class ExportResult(Result):
    """What ``dvsc export`` wrote.

    Attributes
    ----------
    file : str
        The design file.
    format : str
    files : tuple of str
        The files written (in ``out/export/``).
    controller : ImplementedController
        (not in ``to_dict()``)
    design_source : str
        ``computed`` or the cache it was read from.
    design : str
        Empty for the file's ``[dvsc]`` / ``[hyperplane]`` / ``[observer]`` design, else
        :data:`RULES` or :data:`ROBUST_RULES`.
    notes : tuple of str
        Why a stored ``[rules]`` controller was not used.

    Examples
    --------
    >>> ExportResult("d.toml", "c", ("out/export/dvsc.c",), None, "computed").summary()
    'd.toml: exported the DVSC controller as c (computed design): out/export/dvsc.c'
    """

    file: str
    format: str
    files: tuple
    controller: Any = field(repr=False, metadata={"json": False})
    design_source: str = "computed"
    design: str = ""
    notes: tuple = ()

    def summary(self) -> str:
        """One line: what was written (and a line per note)."""
        of = f" of {self.design}" if self.design else ""
        return "\n".join([f"{self.file}: exported the DVSC controller{of} as {self.format} ({self.design_source} "
                          f"design): {', '.join(self.files)}"] + [f"note: {n}" for n in self.notes])


def export_file(path: str | Path, *, out: str | Path, format: str = "c", prefix: str = "dvsc",
                design: str | Path | None = None, progress: Any = None) -> ExportResult:
    """Export the DVSC controller of a design file (module docstring).

    Parameters
    ----------
    path : str or Path
        The TOML file.
    out : str or Path
        Output directory: the files go to ``out/export/``.
    format : {"c"}
    prefix : str
        C identifier of the generated functions and types.
    design : str or Path, optional
        A ``design.json`` of this file (its design is reused, with ``[rules]`` its rules controller).
    progress : callable, optional

    Returns
    -------
    ExportResult

    Raises
    ------
    InputError
        ``out`` is not a directory, an unknown format or a bad prefix (before any work).
    DesignFileError
        A problem of the file.

    Examples
    --------
    >>> import pathlib, tempfile
    >>> from dvsc.project import write_template
    >>> d = pathlib.Path(tempfile.mkdtemp())
    >>> r = export_file(write_template(d / "x.toml", plant="tf"), out=d / "out")
    >>> [pathlib.Path(f).name for f in r.files]
    ['dvsc.h', 'dvsc.c', 'controller.json']
    """
    from ..export.c import _ident

    from . import api

    if api._dual(path):  # a two-actuator file: its own exporter (the multi-input law per channel)
        from .api_dual import export_dual_file

        return export_dual_file(path, out=out, format=format, prefix=prefix, design=design, progress=progress)
    check_out_dir(out)
    if format not in FORMATS:
        raise InputError(f"--format {format!r}: expected one of {', '.join(FORMATS)}")
    _ident(prefix)
    from ..pipeline.servo import controller_export, dvsc_controller
    from ..pipeline.servo_parts import ServoSetup

    say = progress or (lambda s: None)
    chk, key = api._check(path)
    spec = chk.spec
    which, notes = "", ()
    if spec.rules is not None:  # THE DVSC design of the file is the rules' one (as dvsc design scores it)
        from .rules_cache import obtain

        k, rho, which, source, notes = obtain(chk, key, out=out, design=design, say=say)
    else:
        target, rho, G, _, source = api._reuse(chk, key, out=out, design=design, say=say, hyperplane=True)
        observer = api._observer(chk, target)
        k = dvsc_controller(chk.plant, G, chk.parameters, observer, feedforward=spec.observer.feedforward,
                            switching=spec.dvsc.switching, setup=chk.servo or ServoSetup(), name="DVSC")
    from ..export.c import c_code
    from .output import _publish

    code = c_code(k, prefix=prefix, name=f"{spec.name} ({spec.path})" + (f", design of {which}" if which else ""))
    names = [f"{prefix}.h", f"{prefix}.c", "controller.json"]
    doc = {"file": spec.path, "rho": rho, "controller": controller_export(k)}
    if which:  # files without [rules]: controller.json as before
        doc["design"] = which

    def build(d: Path) -> None:
        (d / names[0]).write_text(code.header, encoding="utf-8")
        (d / names[1]).write_text(code.source, encoding="utf-8")
        (d / names[2]).write_text(dump_json(doc), encoding="utf-8")

    folder = _publish(out, "export", build, spec.name)
    return ExportResult(spec.path, format, tuple(str(folder / n) for n in names), k, source, which, notes)

