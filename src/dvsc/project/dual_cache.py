"""Reuse of a two-actuator design already computed for the same file (the design cache of issue 15.4).

``dvsc design`` stores the choice of its searches - the DVSC's grid point (target crossover, the
PZT's noise and weight, ``rho``, alphas) and the baseline's crossover pair - in
``DIR/.cache/design-<hash>.json`` (the hash and path of :mod:`dvsc.project.cache`: the file's bytes,
the dvsc version and :data:`FORMAT`), and ``design.json`` carries the same block under ``"cache"``.
``simulate`` and ``sweep`` rebuild both controllers from it
(:func:`dvsc.pipeline.dual_design.redesign`: the same steps, so the same numbers bit for bit) without
the searches.
"""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any

from .. import __version__
from .._fs import dump_json, write_text_atomic
from .._json import jsonable
from ..errors import DesignFileError
from .cache import cache_path

__all__ = ["FORMAT", "KIND", "pack", "load", "store"]

#: Version of the cached two-actuator block; bump it when its content or meaning changes.
FORMAT = 1
#: The block's kind (a one-actuator block has none).
KIND = "dual-stage"
#: Largest cache entry read back (bytes): a block is under 1 kB; anything far larger is not ours
_MAX_BYTES = 1 << 20


def pack(key: str, choice: dict) -> dict:
    """The cached block: the file hash and the searches' choice (:func:`dvsc.pipeline.dual_design.choice_of`).

    Parameters
    ----------
    key : str
        :func:`dvsc.project.cache.file_hash` of the design file.
    choice : dict

    Returns
    -------
    dict

    Examples
    --------
    >>> pack("ab" * 32, {"dvsc": {"rho": 1e6}})["kind"]
    'dual-stage'
    """
    return jsonable({"format": FORMAT, "kind": KIND, "file_sha256": key, "dvsc": __version__, "choice": choice})


def _read(path: Path) -> dict | None:
    try:
        if not path.is_file() or path.stat().st_size > _MAX_BYTES:
            return None
        doc = json.loads(path.read_text(encoding="utf-8"))
    except (OSError, ValueError):
        return None
    return doc if isinstance(doc, dict) else None


def _ours(block: Any, key: str) -> bool:
    return isinstance(block, dict) and block.get("kind") == KIND and block.get("format") == FORMAT \
        and block.get("file_sha256") == key and isinstance(block.get("choice"), dict)


def load(key: str, *, out: str | Path | None = None, design: str | Path | None = None,
         file: str = "") -> tuple[dict | None, str]:
    """A cached block for ``key`` and where it came from (``None, "computed"`` when there is none).

    Parameters
    ----------
    key : str
        The design file's hash.
    out : path, optional
        The command's ``--out`` directory (``out/.cache``).
    design : path, optional
        A ``design.json`` written by ``dvsc design`` for this file: it must match.
    file : str
        The design file's name, for messages.

    Returns
    -------
    (dict or None, str)

    Raises
    ------
    DesignFileError
        ``design`` is not a two-actuator ``design.json`` of this file and version.

    Examples
    --------
    >>> load("00" * 32)
    (None, 'computed')
    """
    if design is not None:
        doc = _read(Path(design))
        block = None if doc is None else doc.get("cache", doc)
        if not _ours(block, key):
            raise DesignFileError(str(design), [
                f"{design}: --design: not a design.json written by `dvsc design` for {file} (two actuators) with this "
                f"dvsc version; run `dvsc design` on {file} again"])
        return block, f"design from {design}"
    if out is not None:
        p = cache_path(out, key)
        block = _read(p)
        if _ours(block, key):
            return block, f"design reused from {p}"
    return None, "computed"


def store(out: str | Path, key: str, block: dict) -> Path:
    """Write the block to ``out/.cache/`` atomically.

    Parameters
    ----------
    out : path
    key : str
    block : dict

    Returns
    -------
    Path
    """
    p = cache_path(out, key)
    p.parent.mkdir(parents=True, exist_ok=True)
    write_text_atomic(p, dump_json(block))
    return p
