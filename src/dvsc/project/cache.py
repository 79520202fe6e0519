"""Reuse of a design already computed for the same file (issue 15.4).

``dvsc design`` (and any command that had to design) stores what
``simulate`` and ``sweep`` need - the target filter and the chosen
hyperplane - in ``DIR/.cache/design-<hash>.json``, where ``<hash>`` is the
SHA-256 of the design file's bytes (so any edit of the file, even a
comment, makes a new entry) together with the dvsc version and
:data:`FORMAT`. ``design.json`` carries the same block under ``"cache"``, so
``--design design.json`` reuses a design written elsewhere; its hash must
match the file's.

Floats are stored with ``repr`` precision, so a reused design is bit for bit
the computed one (tested: the same simulation either way).

A file with ``[rules]`` adds the field ``"rules"``: its implemented DVSC
controller (:mod:`dvsc.project.rules_cache`), written by ``dvsc design`` and
by the first ``simulate`` / ``export`` that had to design it. Blocks without
it (older caches) still load; a block that holds only it has ``"target":
null``.
"""

from __future__ import annotations

import hashlib
import json
from pathlib import Path
from typing import Any

import numpy as np

from .. import __version__
from .._fs import dump_json, write_text_atomic
from .._json import jsonable
from ..errors import DesignFileError

__all__ = ["FORMAT", "file_hash", "cache_path", "pack", "unpack", "load", "store", "load_rules", "store_rules"]

#: Version of the cached block; bump it when its content or meaning changes.
FORMAT = 1
#: Directory of cache entries inside ``--out``.
CACHE_DIR = ".cache"


def file_hash(data: bytes) -> str:
    """The cache key of a design file's bytes (with the dvsc version and :data:`FORMAT`)."""
    return hashlib.sha256(f"dvsc {__version__} cache {FORMAT}\n".encode() + data).hexdigest()


def cache_path(out: str | Path, key: str) -> Path:
    """``out/.cache/design-<first 16 hex digits>.json``."""
    return Path(out) / CACHE_DIR / f"design-{key[:16]}.json"


def pack(key: str, target: Any, rho: float | None, G: Any, F: Any, rules: dict | None = None) -> dict:
    """The cached block: the file hash, the target filter, the chosen hyperplane (and the ``[rules]`` entry)."""
    fields = ("H", "M", "P", "poles", "residual", "G", "Q", "R", "crossover", "requested_crossover", "q_scale")
    block = {"format": FORMAT, "file_sha256": key, "dvsc": __version__,
             "target": {k: getattr(target, k) for k in fields},
             "hyperplane": None if G is None else {"rho": rho, "G": G, "F": F}}
    if rules is not None:
        block["rules"] = rules
    return jsonable(block)


def unpack(block: dict, omega: Any) -> tuple[Any, float | None, Any, Any]:
    """``(TargetDesign, rho, G, F)`` from a cached block (``G``, ``F`` None when only the target was cached).

    Parameters
    ----------
    block : dict
        As written by :func:`pack`.
    omega : ndarray
        The analysis grid of the file (the target's loop is not stored).

    Returns
    -------
    tuple
    """
    from ..pipeline.target import TargetDesign  # design-time only (start-up budget of the check path)

    t = block["target"]
    poles = np.array(t["poles"], float)
    poles = poles[:, 0] + 1j * poles[:, 1] if poles.ndim == 2 else poles
    target = TargetDesign(np.array(t["H"], float), np.array(t["M"], float), np.array(t["P"], float), poles,
                          float(t["residual"]), np.array(t["G"], float), np.array(t["Q"], float), float(t["R"]),
                          t["crossover"], t["requested_crossover"], float(t["q_scale"]), omega=omega)
    h = block.get("hyperplane")
    if h is None:
        return target, None, None, None
    return target, h["rho"], np.array(h["G"], float), np.array(h["F"], float)


def _read(path: Path) -> dict | None:
    try:
        if not path.is_file() or path.stat().st_size > (64 << 20):
            return None
        doc = json.loads(path.read_text(encoding="utf-8"))
    except (OSError, ValueError):
        return None
    return doc if isinstance(doc, dict) else None


def load(key: str, *, out: str | Path | None = None, design: str | Path | None = None,
         file: str = "", need_hyperplane: bool = True) -> tuple[dict | None, str]:
    """A cached block for ``key`` and where it came from (``None, "computed"`` when there is none).

    ``design`` (a ``design.json``) must match the file, else the mismatch is a
    :class:`~dvsc.errors.DesignFileError`; a stale entry under ``out`` is ignored.

    Parameters
    ----------
    key : str
        :func:`file_hash` of the design file.
    out : path, optional
        The command's ``--out`` directory.
    design : path, optional
        An explicit ``--design design.json``.
    file : str
        The design file's name, for messages.
    need_hyperplane : bool
        Ignore entries that hold only the target filter.

    Returns
    -------
    (dict or None, str)
    """
    if design is not None:
        doc = _read(Path(design))
        block = None if doc is None else doc.get("cache", doc)
        if not isinstance(block, dict) or "target" not in block:
            raise DesignFileError(str(design), [f"{design}: --design: not a design.json written by `dvsc design`"])
        if block.get("file_sha256") != key or block.get("format") != FORMAT:
            raise DesignFileError(str(design), [
                f"{design}: --design: computed for a different file or dvsc version (its hash "
                f"{str(block.get('file_sha256'))[:16]} is not {file}'s {key[:16]}); run `dvsc design` on {file} again"])
        return block, f"design from {design}"
    if out is not None:
        p = cache_path(out, key)
        block = _read(p)
        if block and block.get("file_sha256") == key and block.get("format") == FORMAT and block.get("target"):
            if block.get("hyperplane") is not None or not need_hyperplane:
                return block, f"design reused from {p}"
    return None, "computed"


def store(out: str | Path, key: str, block: dict) -> Path:
    """Write the block to ``out/.cache/`` atomically; what the entry there holds and the block lacks is kept
    (a hyperplane is not downgraded to a target alone, a ``[rules]`` controller not dropped)."""
    p = cache_path(out, key)
    old = _read(p)
    if old and old.get("file_sha256") == key and old.get("format") == FORMAT:
        new = dict(block)
        if new.get("hyperplane") is None and old.get("hyperplane") is not None:
            new["target"], new["hyperplane"] = old.get("target"), old["hyperplane"]
        for f in ("target", "rules"):
            if new.get(f) is None and old.get(f) is not None:
                new[f] = old[f]
        if new == old:
            return p
        block = new
    p.parent.mkdir(parents=True, exist_ok=True)
    write_text_atomic(p, dump_json(block))
    return p


def load_rules(key: str, *, out: str | Path | None = None, design: str | Path | None = None,
               file: str = "") -> tuple[Any, str, str]:
    """``(entry, source, problem)``: the stored ``"rules"`` entry for ``key`` (None when there is none).

    ``design`` must match the file (else a :class:`~dvsc.errors.DesignFileError`, as :func:`load`);
    ``problem`` says why an entry under ``out`` could not be read (empty when there was none or it was read).
    """
    if design is not None:
        block, source = load(key, design=design, file=file, need_hyperplane=False)
        entry = (block or {}).get("rules")
        return entry, source, "" if entry is not None else (
            f"{design} holds no [rules] controller (an older dvsc design, or --no-family): designed again")
    if out is not None:
        p = cache_path(out, key)
        block = _read(p)
        if block is None:
            return None, "computed", f"{p} is not a readable design cache: ignored" if p.exists() else ""
        if block.get("file_sha256") == key and block.get("format") == FORMAT and block.get("rules") is not None:
            return block["rules"], f"reused from {p}", ""
    return None, "computed", ""


def store_rules(out: str | Path, key: str, entry: dict) -> Path:
    """Add the ``[rules]`` entry to the block of ``key`` under ``out`` (a block of its own if there is none)."""
    return store(out, key, jsonable({"format": FORMAT, "file_sha256": key, "dvsc": __version__, "target": None,
                                     "hyperplane": None, "rules": entry}))
