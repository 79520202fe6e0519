"""Write a parsed design-file document back as TOML (the tuner's Save).

The standard library reads TOML (:mod:`tomllib`) but does not write it, and
a design file needs only a small part of the language: tables, arrays of
tables, strings, booleans, integers, floats and arrays of those. Floats are
written with :func:`repr` (shortest text that reads back to the same
double), so a saved file reproduces every number bit for bit;
:func:`toml_text` checks that by reading its own output back.
"""

from __future__ import annotations

import json
import math
import re
import tomllib
from typing import Any

from ..errors import InputError

__all__ = ["toml_text", "toml_value"]

_BARE = re.compile(r"[A-Za-z0-9_-]+")


def _key(k: str) -> str:
    if not isinstance(k, str):
        raise InputError(f"TOML keys are strings; got {k!r}")
    return k if _BARE.fullmatch(k) else _string(k)


def _string(s: str) -> str:
    # JSON escapes quotes, backslashes and control characters below U+0020 as TOML does;
    # DEL (U+007F) is a control character for TOML too
    return json.dumps(s, ensure_ascii=False).replace("\x7f", "\\u007f")


def toml_value(v: Any) -> str:
    """One value as inline TOML (numbers, strings, booleans, arrays, inline tables).

    Parameters
    ----------
    v : bool, int, float, str, list, tuple or dict

    Returns
    -------
    str

    Raises
    ------
    InputError
        A value TOML or this writer cannot express (None, dates, other objects).

    Examples
    --------
    >>> toml_value(1e14), toml_value(4e-05), toml_value([[0.9, 0.1], -0.5]), toml_value("a \\"b\\"")
    ('100000000000000.0', '4e-05', '[[0.9, 0.1], -0.5]', '"a \\\\"b\\\\""')
    >>> toml_value(float("inf")), toml_value({"start": 1e4, "num": 4})
    ('inf', '{ start = 10000.0, num = 4 }')
    """
    if isinstance(v, bool):
        return "true" if v else "false"
    if isinstance(v, int):
        return str(v)
    if isinstance(v, float):
        if math.isnan(v):
            return "nan"
        return repr(v)
    if isinstance(v, str):
        return _string(v)
    if isinstance(v, (list, tuple)):
        return "[" + ", ".join(toml_value(x) for x in v) + "]"
    if isinstance(v, dict):
        if not v:
            return "{}"
        return "{ " + ", ".join(f"{_key(k)} = {toml_value(x)}" for k, x in v.items()) + " }"
    raise InputError(f"cannot write {type(v).__name__} {v!r} as TOML")


def _is_table_array(v: Any) -> bool:
    return isinstance(v, (list, tuple)) and len(v) > 0 and all(isinstance(x, dict) for x in v)


def _table(path: list[str], table: dict, out: list[str]) -> None:
    plain = [(k, v) for k, v in table.items() if not isinstance(v, dict) and not _is_table_array(v)]
    subs = [(k, v) for k, v in table.items() if isinstance(v, dict)]
    arrays = [(k, v) for k, v in table.items() if _is_table_array(v)]
    for k, v in plain:
        out.append(f"{_key(k)} = {toml_value(v)}")
    for k, v in subs:
        head = ".".join(_key(p) for p in [*path, k])
        out.extend(["", f"[{head}]"])
        _table([*path, k], v, out)
    for k, items in arrays:
        head = ".".join(_key(p) for p in [*path, k])
        for item in items:
            out.extend(["", f"[[{head}]]"])
            _table([*path, k], item, out)


def toml_text(doc: dict, *, header: str = "") -> str:
    """The document as TOML text, checked by reading it back.

    Parameters
    ----------
    doc : dict
        Parsed-TOML form (tables as dicts, arrays of tables as lists of dicts).
    header : str
        Comment lines put first (each prefixed with ``# ``).

    Returns
    -------
    str

    Raises
    ------
    InputError
        A value that cannot be written, or text that does not read back to ``doc``.

    Examples
    --------
    >>> doc = {"meta": {"name": "x"}, "dvsc": {"alpha": -0.92, "phi": 4e-05},
    ...        "scenarios": [{"name": "step", "kind": "step", "disturbances": [{"kind": "bias", "value": 1e-7}]}]}
    >>> print(toml_text(doc, header="tuned"))
    # tuned
    <BLANKLINE>
    [meta]
    name = "x"
    <BLANKLINE>
    [dvsc]
    alpha = -0.92
    phi = 4e-05
    <BLANKLINE>
    [[scenarios]]
    name = "step"
    kind = "step"
    <BLANKLINE>
    [[scenarios.disturbances]]
    kind = "bias"
    value = 1e-07
    <BLANKLINE>
    """
    if not isinstance(doc, dict):
        raise InputError(f"a TOML document is a table; got {type(doc).__name__}")
    out: list[str] = [f"# {line}".rstrip() for line in header.splitlines()] if header else []
    top = [(k, v) for k, v in doc.items() if not isinstance(v, dict) and not _is_table_array(v)]
    for k, v in top:
        out.append(f"{_key(k)} = {toml_value(v)}")
    _table([], {k: v for k, v in doc.items() if isinstance(v, dict) or _is_table_array(v)}, out)
    text = "\n".join(out).lstrip("\n") + "\n"
    back = tomllib.loads(text)
    if not _same(back, doc):
        raise InputError("internal error: the TOML written does not read back to the same document")
    return text


def _same(a: Any, b: Any) -> bool:
    if isinstance(a, dict) and isinstance(b, dict):
        return a.keys() == b.keys() and all(_same(a[k], b[k]) for k in a)
    if isinstance(a, (list, tuple)) and isinstance(b, (list, tuple)):
        return len(a) == len(b) and all(_same(x, y) for x, y in zip(a, b))
    if isinstance(a, float) and isinstance(b, float) and math.isnan(a) and math.isnan(b):
        return True
    return type(a) is type(b) and a == b
