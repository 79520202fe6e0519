"""Save: the tuned settings as a design file that ``dvsc design`` reproduces exactly.

The document is the one the tuner designed from (:meth:`TuneSession.document
<dvsc.tune.session.TuneSession.document>`), validated by the schema again
under its new name, written as TOML (:func:`dvsc.tune.tomlout.toml_text`:
every float bit for bit) through :func:`dvsc._fs.write_text_atomic`. An
existing file is refused unless ``overwrite`` says so, and the file being
tuned is never replaced.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

from .._fs import write_text_atomic
from ..errors import InputError
from ..project.schema import parse_design
from .tomlout import toml_text

__all__ = ["save_design", "resolve_save_path", "write_design"]


def resolve_save_path(original: str | Path, path: str | Path) -> Path:
    """Where ``path`` points: relative paths are next to the ``original`` file.

    Parameters
    ----------
    original : str or Path
        The file being tuned.
    path : str or Path

    Returns
    -------
    Path

    Raises
    ------
    InputError
        Not a ``.toml`` name, or the original file itself.

    Examples
    --------
    >>> resolve_save_path("/data/ch5.toml", "ch5-tuned.toml").as_posix()
    '/data/ch5-tuned.toml'
    >>> resolve_save_path("/data/ch5.toml", "/data/ch5.toml")
    Traceback (most recent call last):
    ...
    dvsc.errors.InputError: /data/ch5.toml is the file being tuned: save under another name
    """
    text = str(path).strip()
    if not text:
        raise InputError("give a file name to save to")
    p = Path(text).expanduser()
    if not p.is_absolute():
        p = Path(original).resolve().parent / p
    if p.suffix != ".toml":
        raise InputError(f"{p}: a design file name must end in .toml")
    if p.resolve() == Path(original).resolve():
        raise InputError(f"{p} is the file being tuned: save under another name")
    return p


def save_design(session: Any, s: Any, path: str | Path, *, overwrite: bool = False) -> Path:
    """Write settings ``s`` of ``session`` as a design file that ``dvsc design`` reproduces exactly.

    Parameters
    ----------
    session : TuneSession
    s : TuneSettings
    path : str or Path
        The new file (relative paths: next to the original file).
    overwrite : bool
        Replace an existing file (else an existing path is refused).

    Returns
    -------
    Path
        The file written (atomically).

    Raises
    ------
    InputError
        ``path`` exists and ``overwrite`` is False, is the original file, or is not a ``.toml`` path.
    DesignFileError
        The settings are not a valid design file (the schema's messages).

    Examples
    --------
    >>> import tempfile
    >>> from dvsc.tune.session import TuneSession
    >>> ses = TuneSession.load("examples/chapter5.toml")
    >>> out = save_design(ses, ses.initial_settings().replace(rho=2e15), Path(tempfile.mkdtemp()) / "t.toml")
    >>> out.read_text().splitlines()[0]
    '# Tuned with `dvsc tune` from chapter5.toml: alpha = -0.92, rho = 2e+15, phi = 4e-05.'
    """
    header = (f"alpha = {s.alpha:g}, " + (f"rho = {s.rho:g}, " if s.hyperplane != "placement" else "")
              + f"phi = {s.phi:g}.")
    return write_design(session.path, path, session.document(s), header, parse_design, overwrite=overwrite)


def write_design(original: str | Path, path: str | Path, doc: dict, settings_text: str, validate: Any, *,
                 overwrite: bool = False) -> Path:
    """Validate ``doc`` under its new name and write it atomically, with a header naming the tuned settings.

    Parameters
    ----------
    original : str or Path
        The file being tuned (never replaced; relative ``path`` is next to it).
    path : str or Path
    doc : dict
        The design-file document.
    settings_text : str
        The settings in words, for the header's first line.
    validate : callable
        ``validate(doc, name)`` raises the schema's :class:`~dvsc.errors.DesignFileError`
        (:func:`dvsc.project.parse_design`, :func:`dvsc.project.schema_dual.parse_dual_design`).
    overwrite : bool

    Returns
    -------
    Path

    Raises
    ------
    InputError
        ``path`` exists and ``overwrite`` is False, is the original file, or is not a ``.toml`` path.
    DesignFileError
        ``doc`` is not a valid design file.
    """
    p = resolve_save_path(original, path)
    if (p.exists() or p.is_symlink()) and not overwrite:
        raise InputError(f"{p} exists: tick 'overwrite' to replace it")
    validate(doc, str(p))
    header = (f"Tuned with `dvsc tune` from {Path(original).name}: {settings_text}\n"
              "`dvsc design` on this file reproduces the tuned design.")
    return write_text_atomic(p, toml_text(doc, header=header))
