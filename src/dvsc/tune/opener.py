""":func:`open_session`: the tuner session of a design file of either kind (one actuator or two)."""

from __future__ import annotations

from pathlib import Path
from typing import Any

from ..project.api_dual import check_dual_doc
from ..project.schema import read_design_bytes
from ..project.schema_dual import is_dual
from .dual_session import DualTuneSession
from .session import TuneSession

__all__ = ["open_session"]


def open_session(path: str | Path, **kw: Any) -> TuneSession | DualTuneSession:
    """Check ``path`` like ``dvsc check`` and load it for tuning: a :class:`DualTuneSession` for a two-actuator file.

    Parameters
    ----------
    path : str or Path
    **kw
        Passed on: ``baseline``, ``disturbances`` (one actuator); ``choice``, ``design``, ``progress`` (two).

    Returns
    -------
    TuneSession or DualTuneSession

    Raises
    ------
    DesignFileError
        Every problem of the file, as ``dvsc check`` prints them.

    Examples
    --------
    >>> type(open_session("examples/chapter5.toml")).__name__
    'TuneSession'
    >>> from dvsc.tune.dual_session import EXAMPLE_CHOICE
    >>> type(open_session("examples/dual_stage.toml", choice=EXAMPLE_CHOICE)).__name__
    'DualTuneSession'
    """
    name, doc, raw = read_design_bytes(path)
    if is_dual(doc):
        chk, key = check_dual_doc(name, doc, raw)
        return DualTuneSession(chk, key, **kw)
    return TuneSession.load(path, **kw)

