"""``dvsc export FILE --format c --out DIR``: the file's DVSC controller as code for drive firmware.

The design is reused from ``DIR/.cache`` when ``dvsc design`` computed it
for this very file (else designed, no family); the controller is the
chosen design as implemented (:func:`dvsc.pipeline.servo.dvsc_controller`:
observer, augmentation, feedforward, the file's ``[[blocks]]``). Written
crash-safely to ``DIR/export/`` (:func:`dvsc._fs.replace_dir`):
``<prefix>.h``, ``<prefix>.c`` (:mod:`dvsc.export.c`) and
``controller.json`` (the same controller's matrices and law parameters,
:func:`dvsc.pipeline.servo.controller_export`).
"""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from .._fs import check_out_dir, dump_json
from .._result import Result
from ..errors import InputError

__all__ = ["ExportResult", "export_file", "FORMATS"]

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

    def summary(self) -> str:
        """One line: what was written."""
        return (f"{self.file}: exported the DVSC controller as {self.format} ({self.design_source} design): "
                f"{', '.join(self.files)}")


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
        A ``design.json`` of this file (its design is reused).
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
    target, rho, G, _, source = api._reuse(chk, key, out=out, design=design, say=say, hyperplane=True)
    observer = api._observer(chk, target)
    spec = chk.spec
    k = dvsc_controller(chk.plant, G, chk.parameters, observer, feedforward=spec.observer.feedforward,
                        switching=spec.dvsc.switching, setup=chk.servo or ServoSetup(), name="DVSC")
    from ..export.c import c_code
    from .output import _publish

    code = c_code(k, prefix=prefix, name=f"{spec.name} ({spec.path})")
    names = [f"{prefix}.h", f"{prefix}.c", "controller.json"]

    def build(d: Path) -> None:
        (d / names[0]).write_text(code.header, encoding="utf-8")
        (d / names[1]).write_text(code.source, encoding="utf-8")
        (d / names[2]).write_text(dump_json({"file": spec.path, "rho": rho, "controller": controller_export(k)}),
                                  encoding="utf-8")

    folder = _publish(out, "export", build, spec.name)
    return ExportResult(spec.path, format, tuple(str(folder / n) for n in names), k, source)
