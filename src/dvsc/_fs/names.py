"""File names from user names, and the one JSON writer (see :mod:`dvsc._fs`)."""

from __future__ import annotations

import json
import unicodedata
from collections.abc import Iterable
from typing import Any

from .._json import jsonable
from ..errors import InputError

__all__ = ["slug", "unique_names", "UniqueNames", "dump_json", "MAX_SLUG_BYTES", "EMPTY_SLUG"]

#: Longest file-name stem derived from a user name, in UTF-8 bytes (file systems allow 255 per name;
#: this leaves room for a suffix and an extension).
MAX_SLUG_BYTES = 96
#: Stem used when a user name has no letter or digit at all.
EMPTY_SLUG = "item"


# --------------------------------------------------------------------------
# names and JSON
# --------------------------------------------------------------------------
def slug(name: Any) -> str:
    """A readable file-name stem: letters (any script) and digits kept, the rest as single dashes.

    Parameters
    ----------
    name : str

    Returns
    -------
    str
        Lower case (``casefold``), NFC, at most :data:`MAX_SLUG_BYTES` UTF-8
        bytes; :data:`EMPTY_SLUG` when nothing is left.

    Raises
    ------
    InputError
        ``name`` is not a string.

    Examples
    --------
    >>> slug("Unit Step"), slug("UNIT  step!!"), slug("Sprungantwort über 2 ms"), slug("***")
    ('unit-step', 'unit-step', 'sprungantwort-über-2-ms', 'item')
    """
    if not isinstance(name, str):
        raise InputError(f"name must be a string; got {name!r}")
    text = unicodedata.normalize("NFC", name).casefold()
    out, dash = [], False
    for ch in text:
        if ch.isalnum() or ch == "_":
            out.append(ch)
            dash = False
        elif not dash and out:
            out.append("-")
            dash = True
    s = "".join(out).strip("-")
    while len(s.encode("utf-8")) > MAX_SLUG_BYTES:
        s = s[:-1]
    return s.rstrip("-") or EMPTY_SLUG


class UniqueNames(dict):
    """``{user name: unique file name}`` with ``collisions``: one message per renamed name."""

    collisions: tuple[str, ...] = ()


def unique_names(names: Iterable[str], *, ext: str = "", reserved: Iterable[str] = ()) -> UniqueNames:
    """Unique file names for user names: collisions detected, suffixed and reported.

    Parameters
    ----------
    names : iterable of str
        User names (each once).
    ext : str
        Extension appended to every file name (``".png"``).
    reserved : iterable of str
        File names already taken in the directory (``"index.html"``).

    Returns
    -------
    UniqueNames
        A dict in the order of ``names``; ``.collisions`` says which names
        were suffixed and why.

    Raises
    ------
    InputError
        A name given twice, or not a string.

    Examples
    --------
    >>> u = unique_names(["Unit Step", "unit-step", "UNIT  step!!"], ext=".png")
    >>> list(u.values())
    ['unit-step.png', 'unit-step-2.png', 'unit-step-3.png']
    >>> u.collisions[0]
    "'unit-step' and 'Unit Step' both give 'unit-step.png'; 'unit-step' is written as 'unit-step-2.png'"
    """
    out = UniqueNames()
    taken = {r.casefold(): f"the reserved file {r!r}" for r in reserved}
    notes = []
    for name in names:
        if name in out:
            raise InputError(f"names must be unique; {name!r} is given twice")
        base = slug(name)
        fname, k = base + ext, 1
        while fname.casefold() in taken:
            k += 1
            fname = f"{base}-{k}{ext}"
        if k > 1:
            first = taken[(base + ext).casefold()]
            notes.append(f"{name!r} and {first} both give {base + ext!r}; {name!r} is written as {fname!r}")
        taken[fname.casefold()] = repr(name)
        out[name] = fname
    out.collisions = tuple(notes)
    return out


def dump_json(doc: Any) -> str:
    """The one JSON writer: strict JSON (via :func:`dvsc._json.jsonable`), sorted keys, indent 1.

    Parameters
    ----------
    doc : object
        Anything :func:`dvsc._json.jsonable` converts.

    Returns
    -------
    str
        Ends with a newline.

    Raises
    ------
    TypeError
        An object that cannot be converted.

    Examples
    --------
    >>> dump_json({"b": float("inf"), "a": 1})
    '{\\n "a": 1,\\n "b": "inf"\\n}\\n'
    """
    return json.dumps(jsonable(doc), indent=1, sort_keys=True, allow_nan=False) + "\n"
