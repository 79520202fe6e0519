"""The design-file field reference, generated from the schema's models.

:func:`field_reference` walks :class:`~dvsc.project.schema.DesignFile` and
lists every key with its type, default, unit and meaning (the field's
``description``, the same text the error messages use). The README's
design-files section holds its output between ``<!-- BEGIN field-reference
-->`` markers and a test compares the two, so the reference cannot drift
from the models.
"""

from __future__ import annotations

import dataclasses
import types
import typing
from typing import Any, Literal

from pydantic_core import PydanticUndefined

from .._format import num
from .schema import LIMITS, DesignFile
from .schema_servo import SERVO_LIMITS
from .schema_messages import section_fields, unwrap_type

__all__ = ["field_reference", "reference_rows", "LIMIT_TEXT", "SERVO_LIMIT_TEXT"]

_NAMES = {"float": "number", "int": "integer", "bool": "true/false", "str": "string"}


def _is_section(tp: Any) -> bool:
    return isinstance(tp, type) and dataclasses.is_dataclass(tp)


def _type_text(tp: Any, name: str) -> str:
    base, choice, tags = unwrap_type(tp)
    if tags is not None:
        members = [unwrap_type(t)[0] for t in tags.values()]
        if all(_is_section(m) for m in members):
            return "table" if choice is None else f"table, by {choice.key}"
        return "list of numbers, or a table {start, stop, num}"
    origin = typing.get_origin(base)
    if origin is Literal:
        return " \\| ".join(f'"{a}"' for a in typing.get_args(base))
    if origin in (typing.Union, types.UnionType):
        args = [a for a in typing.get_args(base) if a is not type(None)]
        if any(typing.get_origin(a) is Literal for a in args):
            return 'list of numbers, or "auto"' if name == "rho" else '"input", a diagonal list or a matrix'
        return "number, diagonal list or matrix"
    if origin is tuple:
        (item, *_) = typing.get_args(base)
        inner = unwrap_type(item)[0]
        if _is_section(inner) or unwrap_type(item)[2] is not None:
            return "array of tables"
        if typing.get_origin(inner) is tuple:
            return "matrix (list of rows)"
        if typing.get_origin(inner) is dict:
            return "array of tables"
        if inner is str:
            return "list of strings"
        return "list of poles (numbers or [re, im])" if inner is complex else "list of numbers"
    if origin is dict:
        val = typing.get_args(base)[1]
        return "table of numbers" if unwrap_type(val)[0] is float else (
            'table of "key path" = [values]' if typing.get_origin(unwrap_type(val)[0]) is tuple else "table")
    if _is_section(base):
        return "table"
    return _NAMES.get(getattr(base, "__name__", str(base)), str(base))


def _default_text(info: Any) -> str:
    if info.is_required():
        return "required"
    if info.default_factory is not None:
        v = info.default_factory()
        return "{}" if v == {} else ("()" if v == () else "see its keys")
    v = info.default
    if v is PydanticUndefined:
        return "required"
    if v is None:
        return "-"
    if isinstance(v, bool):
        return "true" if v else "false"
    if isinstance(v, float):
        return num(v, 4)
    if isinstance(v, str):
        return f'"{v}"'
    if isinstance(v, tuple) and v and isinstance(v[0], tuple):
        return "[[" + "], [".join(", ".join(num(x) for x in r) for r in v) + "]]"
    return "()" if v == () else str(v)


def _unit(info: Any) -> str:
    extra = info.json_schema_extra
    return extra.get("unit", "") if isinstance(extra, dict) else ""


def _rows(cls: type, prefix: str, out: list) -> None:
    """Rows of the fields of section ``cls`` under ``prefix``, then of what they contain."""
    for name, tp in section_fields(cls).items():
        info = cls.__pydantic_fields__[name]
        key = f"{prefix}.{name}" if prefix else name
        out.append((key, _type_text(tp, name), _default_text(info), _unit(info), info.description or "", ""))
        _descend(tp, key, out)


def _descend(tp: Any, key: str, out: list) -> None:
    base, choice, tags = unwrap_type(tp)
    if tags is not None:
        variants = {t: unwrap_type(v)[0] for t, v in tags.items()}
        if not all(_is_section(v) for v in variants.values()):  # a list or a {start, stop, num} range
            for v in variants.values():
                if _is_section(v):
                    _rows(v, key, out)
            return
        disc = choice.key if choice is not None else "kind"
        options = " \\| ".join(f'"{t}"' for t in variants)
        default = f'"{choice.default}"' if choice is not None and choice.default else "required"
        out.append((f"{key}.{disc}", options, default, "", choice.text if choice else "", ""))
        merged: dict[str, list[str]] = {}
        first: dict[str, type] = {}
        for t, v in variants.items():
            for name in section_fields(v):
                if name != disc:
                    merged.setdefault(name, []).append(t)
                    first.setdefault(name, v)
        for name, having in merged.items():
            only = "" if len(having) == len(variants) else (
                f"{key}.{disc} = " + " or ".join(f'"{t}"' for t in having))
            v = first[name]
            info = v.__pydantic_fields__[name]
            k = f"{key}.{name}"
            ftp = section_fields(v)[name]
            out.append((k, _type_text(ftp, name), _default_text(info), _unit(info), info.description or "", only))
            _descend(ftp, k, out)
        return
    origin = typing.get_origin(base)
    if origin is tuple:
        item = typing.get_args(base)[0]
        if _is_section(unwrap_type(item)[0]) or unwrap_type(item)[2] is not None:
            _descend(item, f"{key}[]", out)
        return
    if _is_section(base):
        _rows(base, key, out)


def reference_rows() -> list[tuple[str, str, str, str, str, str]]:
    """``(key, type, default, unit, meaning, only when)`` for every key of a design file.

    Returns
    -------
    list of tuple

    Examples
    --------
    >>> rows = {r[0]: r for r in reference_rows()}
    >>> rows["plant.ts"][1:4]
    ('number', 'required', 's')
    """
    out: list = []
    _rows(DesignFile, "", out)
    return out


def field_reference() -> str:
    """The README's field reference: a Markdown table of every key (see the module docstring).

    Returns
    -------
    str

    Examples
    --------
    >>> field_reference().splitlines()[0]
    '| key | type | default | unit | meaning |'
    """
    lines = ["| key | type | default | unit | meaning |", "|---|---|---|---|---|"]
    for key, tp, default, unit, meaning, when in reference_rows():
        text = (meaning + (f"; only with {when}" if when else "")).replace("|", "\\|")
        lines.append(f"| `{key}` | {tp} | {default} | {unit} | {text} |")
    lines += ["", "Limits (checked before anything is built; a file over a limit gets one message naming it):", "",
              "| limit | value | what it bounds |", "|---|---|---|"]
    lines += [f"| `{k}` | {v} | {LIMIT_TEXT[k]} |" for k, v in LIMITS.items()]
    lines += [f"| `{k}` | {v} | {SERVO_LIMIT_TEXT[k]} |" for k, v in SERVO_LIMITS.items()]
    return "\n".join(lines) + "\n"


#: What each of :data:`~dvsc.project.schema_base.LIMITS` bounds (README wording).
LIMIT_TEXT = {
    "file_bytes": "size of a design file in bytes (it must also be a regular file: no FIFO, device or directory)",
    "depth": "nesting of tables and arrays",
    "states": "plant order (matrix rows and columns, transfer-function degree + 1, poles)",
    "modes": "modes of a `kind = \"modes\"` plant",
    "vector": "entries of other lists (weights, sinusoid harmonics, initial states)",
    "rho": "entries of a `hyperplane.rho` list",
    "range": "values of a `{start, stop, num}` range (`num`)",
    "sweep": "designs of a sweep (alpha values x rho values)",
    "members": "plant-family members (grid combinations + listed members)",
    "scenarios": "`[[scenarios]]`",
    "disturbances": "disturbances of one scenario",
    "samples": "simulation steps of one scenario (duration / ts)",
    "simulated_steps": "simulation steps of one command (family members x their scenarios, or sweep cells x the scenario)",
    "memory_mb": "estimated memory (MB) of one simulated scenario's recorded signals",
    "points": "frequency grid points",
}

#: What each of :data:`~dvsc.project.schema_servo.SERVO_LIMITS` bounds (README wording).
SERVO_LIMIT_TEXT = {
    "blocks": "`[[blocks]]` of the DVSC controller, and `[[baseline.blocks]]`",
    "disturbances": "`[[disturbances]]`",
    "rate": "samples per controller period of a sample file (`rate`)",
    "sample_values": "values of one sample file",
    "sample_file_bytes": "size of one sample file in bytes",
    "pes_steps": "steps of the PES simulation of one loop (`pes.simulate_steps`, `pes.transient_steps`)",
}
