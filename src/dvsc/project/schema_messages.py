"""Pydantic's error list, rewritten as design-file messages.

One message per problem, each naming the key path the way it is written in
the file (``plant.modes[1].damping``, ``family.grid."plant.num[0]"``), the
value given and what was expected (the field's ``description``), with the
nearest valid key for an unknown key and the nearest choice for a bad
choice. Pydantic's own texts, URLs and "Value error," prefixes never reach
the user.

The key path is found by walking the error's ``loc`` through the schema's
types (:func:`_walk`): a field name of a section, an index into an array, a
key of a table, or the tag that pydantic inserts for a discriminated union
(left out of the path; it tells which variant's keys are valid here).
Errors inside one value (the third entry of a matrix row) are reported once,
at the key that holds the value.
"""

from __future__ import annotations

import dataclasses
import difflib
import re
import sys
import types
import typing
from typing import Any, Literal, Union

from pydantic import Tag, TypeAdapter, ValidationError

from .schema_base import Choice

__all__ = ["render_errors", "validate_sections", "show", "unknown_key", "key_path", "near", "section_fields", "unwrap_type"]

_NONE = object()
_IDENT = re.compile(r"^[A-Za-z_][A-Za-z0-9_]*$")


def show(v: Any) -> str:
    """The value as a message shows it (strings quoted, TOML booleans, tables by their keys, long values cut)."""
    if isinstance(v, str):
        s = repr(v)
        return s if len(s) <= 80 else s[:77] + "...'"
    if isinstance(v, bool):
        return "true" if v else "false"
    if isinstance(v, dict):
        keys = [str(k) for k in list(v)[:6]]
        return "a table {" + ", ".join(keys) + ("..." if len(v) > 6 else "") + "}"
    if isinstance(v, (list, tuple)) and len(v) > 12:
        head = ", ".join(show(x) for x in list(v)[:4])
        return f"[{head}, ...] ({len(v)} entries)"
    try:
        s = repr(v)
    except RecursionError:
        return "a deeply nested value"
    return s if len(s) <= 80 else s[:77] + "..."


def key_path(parent: str, key: Any) -> str:
    """``parent.key`` / ``parent[i]`` / ``parent."dotted.key"`` as written in TOML."""
    if isinstance(key, int):
        return f"{parent}[{key}]"
    k = key if _IDENT.match(str(key)) else f'"{key}"'
    return f"{parent}.{k}" if parent else k


def near(x: Any, options: list[str], cutoff: float = 0.5) -> str:
    """`` (did you mean 'y'?)`` for the option nearest ``x`` (empty when none is near)."""
    if not isinstance(x, str):
        return ""
    m = difflib.get_close_matches(x, options, n=1, cutoff=cutoff)
    return f" (did you mean '{m[0]}'?)" if m else ""


def unknown_key(path: str, key: str, valid: list[str], *, elsewhere: str = "") -> str:
    """``<path>: unknown key (did you mean 'x'?); valid keys here: a, b``."""
    if elsewhere:
        return f"{path}: {elsewhere}; valid keys here: {', '.join(valid)}"
    return f"{path}: unknown key{near(key, valid)}; valid keys here: {', '.join(valid)}"


# ----------------------------------------------------------------------------
# types
# ----------------------------------------------------------------------------
_HINTS: dict[type, dict[str, Any]] = {}


def section_fields(cls: type) -> dict[str, Any]:
    """Field name -> full annotation (``Annotated`` kept) of a section class."""
    if cls not in _HINTS:
        hints = typing.get_type_hints(cls, globalns=vars(sys.modules[cls.__module__]), include_extras=True)
        _HINTS[cls] = {f.name: hints[f.name] for f in dataclasses.fields(cls)}
    return _HINTS[cls]


def _description(cls: type | None, name: str | None) -> str:
    if cls is None or name is None:
        return ""
    info = getattr(cls, "__pydantic_fields__", {}).get(name)
    return (info.description or "") if info is not None else ""


def unwrap_type(tp: Any) -> tuple[Any, Choice | None, dict[str, Any] | None]:
    """``(base type, Choice metadata, {tag: variant})`` with Annotated and Optional removed."""
    choice = None
    while True:
        if typing.get_origin(tp) is typing.Annotated:
            args = typing.get_args(tp)
            choice = next((m for m in args[1:] if isinstance(m, Choice)), choice)
            tp = args[0]
            continue
        if typing.get_origin(tp) in (Union, types.UnionType):
            args = [a for a in typing.get_args(tp) if a is not type(None)]
            tags = {}
            for a in args:
                if typing.get_origin(a) is typing.Annotated:
                    tag = next((m.tag for m in typing.get_args(a)[1:] if isinstance(m, Tag)), None)
                    if tag is not None:
                        tags[tag] = a
            if tags:
                return tp, choice, tags
            if len(args) == 1:
                tp = args[0]
                continue
        return tp, choice, None


def _literal_values(tp: Any) -> list[str] | None:
    base, _, _ = unwrap_type(tp)
    if typing.get_origin(base) is Literal:
        return [str(a) for a in typing.get_args(base)]
    return None


@dataclasses.dataclass
class _Pos:
    """Where a loc leads: the key path, the raw value there and the field that holds it."""

    path: str = ""
    raw: Any = _NONE
    tp: Any = None
    owner: type | None = None  # class of the field
    name: str | None = None  # field name
    union: tuple | None = None  # (Choice, tags, chosen tag, path of the union) of the nearest union
    unknown: str | None = None  # an unknown key met on the way


def _step_raw(raw: Any, key: Any) -> Any:
    if isinstance(key, int) and isinstance(raw, (list, tuple)) and -len(raw) <= key < len(raw):
        return raw[key]
    if isinstance(key, str) and isinstance(raw, dict):
        return raw.get(key, _NONE)
    return _NONE


def _walk(root: Any, raw: Any, loc: tuple) -> tuple[_Pos, _Pos]:
    """``(report position, end position)`` of ``loc``: the report position is the last field or table key."""
    cur = _Pos(raw=raw, tp=root)
    report = dataclasses.replace(cur)
    for el in loc:
        base, choice, tags = unwrap_type(cur.tp)
        if tags is not None:  # pydantic's tag of a discriminated union: pick the variant, not part of the path
            if el in tags:
                cur.union = (choice, tags, el, cur.path)
                cur.tp = tags[el]
                continue
            break
        if dataclasses.is_dataclass(base) and isinstance(el, str):
            fields = section_fields(base)
            if el not in fields:
                cur.unknown = el
                cur.owner = base
                return report, cur
            cur = _Pos(key_path(cur.path, el), _step_raw(cur.raw, el), fields[el], base, el, cur.union)
            report = dataclasses.replace(cur)
            continue
        origin = typing.get_origin(base)
        if origin in (tuple, list) and isinstance(el, int):
            args = typing.get_args(base)
            cur = dataclasses.replace(cur, path=key_path(cur.path, el), raw=_step_raw(cur.raw, el),
                                      tp=args[0] if args else Any)
            continue
        if origin is dict and isinstance(el, str):
            cur = dataclasses.replace(cur, path=key_path(cur.path, el), raw=_step_raw(cur.raw, el),
                                      tp=typing.get_args(base)[1])
            if report.path and cur.path.startswith(report.path):
                report = dataclasses.replace(cur)
            continue
        break
    return report, cur


# ----------------------------------------------------------------------------
# messages
# ----------------------------------------------------------------------------
_NUMERIC = {"greater_than", "greater_than_equal", "less_than", "less_than_equal", "finite_number", "multiple_of"}


def _value(err: dict, pos: _Pos) -> Any:
    v = pos.raw if pos.raw is not _NONE else err.get("input")
    if err["type"] in _NUMERIC and isinstance(v, int) and not isinstance(v, bool) and unwrap_type(pos.tp)[0] is float:
        return float(v)  # the number as the schema reads it (a float field)
    return v


def _unknown(pos: _Pos) -> str:
    valid = list(section_fields(pos.owner)) if pos.owner is not None else []
    path = key_path(pos.path, pos.unknown)
    if pos.union is not None:
        choice, tags, chosen, upath = pos.union
        owners = [t for t, tp in tags.items()
                  if dataclasses.is_dataclass(unwrap_type(tp)[0]) and pos.unknown in section_fields(unwrap_type(tp)[0])]
        if owners and choice is not None:
            key = key_path(upath, choice.key)
            return unknown_key(path, pos.unknown, valid, elsewhere=(
                f"not used with {key} = {chosen!r} (only with {', '.join(repr(o) for o in owners)})"))
    return unknown_key(path, pos.unknown, valid)


def _choice_text(choice: Choice | None) -> str:
    return f" ({choice.text})" if choice is not None and choice.text else ""


def _union_message(err: dict, end: _Pos) -> str:
    base, choice, tags = unwrap_type(end.tp)
    options = list(tags or [])
    key = choice.key if choice is not None else "kind"
    listing = ", ".join(repr(o) for o in options)
    raw = end.raw if end.raw is not _NONE else err.get("input")
    if err["type"] == "union_tag_invalid":
        tag = err.get("ctx", {}).get("tag")
        return (f"{key_path(end.path, key)} = {show(tag)}: expected one of {listing}{_choice_text(choice)}"
                f"{near(tag, options)}")
    if isinstance(raw, dict):
        return f"{key_path(end.path, key)}: missing; expected one of {listing}{_choice_text(choice)}"
    return f"{end.path} = {show(raw)}: expected a table with {key} = one of {listing}"


def _message(err: dict, report: _Pos, end: _Pos) -> tuple[str, str]:
    """``(group key, message)`` of one pydantic error."""
    kind = err["type"]
    ctx = err.get("ctx") or {}
    desc = _description(report.owner, report.name)
    path = report.path
    if kind in ("union_tag_invalid", "union_tag_not_found"):
        return end.path, _union_message(err, end)
    if kind == "dvsc_note":
        note = ctx["note"]
        sep = " " if note.startswith("=") else ": "
        return path + "#note", f"{path}{sep}{note}" if path else note
    if kind in ("missing", "missing_argument", "missing_keyword_argument"):
        return path, f"{path}: missing; expected {desc or 'a value'}"
    value = _value(err, report)
    if kind == "dvsc_expected":
        v = err.get("input", value)
        return path, f"{path} = {show(v)}: expected {ctx['expected']}"
    if kind == "dvsc_field":
        return path, f"{path} = {show(value)}: expected {desc}{ctx.get('suffix', '')}"
    if kind == "literal_error":
        options = _literal_values(report.tp) or []
        listing = ", ".join(repr(o) for o in options)
        extra = f" ({desc})" if desc and not desc.startswith("'") else ""
        return path, f"{path} = {show(value)}: expected one of {listing}{extra}{near(value, options)}"
    if kind in ("dataclass_type", "dataclass_exact_type", "dict_type", "model_type", "model_attributes_type"):
        where = f"[{path}]" if "[" not in path else "a table"
        return path, f"{path} = {show(value)}: expected a table {where}" + (f" ({desc})" if desc else "")
    if kind == "too_long":
        return path, (f"{path} = {show(value)}: expected {desc or 'a list'}, at most {ctx.get('max_length')} "
                      f"entries (got {ctx.get('actual_length')})")
    if kind == "too_short":
        n = ctx.get("min_length", 1)
        return path, f"{path} = {show(value)}: expected {desc or 'a list'} with at least {n} entr{'y' if n == 1 else 'ies'}"
    if kind == "finite_number":
        return path, f"{path} = {show(value)}: expected {desc or 'a number'} (finite)"
    return path, f"{path} = {show(value)}: expected {desc or _GENERIC.get(kind, 'a valid value')}"


_GENERIC = {"float_type": "a number", "int_type": "an integer", "bool_type": "true or false",
            "string_type": "a string", "tuple_type": "a list", "list_type": "a list"}


def render_errors(errors: list[dict], root: type, raw: dict, *, prefix: tuple = ()) -> list[str]:
    """Messages (without the file name) for pydantic ``errors`` of one section of a file.

    Parameters
    ----------
    errors : list of dict
        ``ValidationError.errors()`` of the section.
    root : type
        The file's top-level class (the section is one of its fields).
    raw : dict
        The whole parsed file (for the values shown).
    prefix : tuple
        ``loc`` of the section in the file (``("plant",)``), prepended to every error's ``loc``.

    Returns
    -------
    list of str
        One message per problem, in the order pydantic found them.
    """
    out: dict[str, str] = {}
    locs = [tuple(prefix) + tuple(e["loc"]) for e in errors]
    for err, loc in zip(errors, locs):
        if err["type"] == "too_short" and any(l2 != loc and l2[: len(loc)] == loc for l2 in locs):
            continue  # pydantic's follow-on error of a list whose entries failed
        report, end = _walk(root, raw, loc)
        if end.unknown is not None:
            key, msg = key_path(end.path, end.unknown) + "#unknown", _unknown(end)
        else:
            key, msg = _message(err, report, end)
        out.setdefault(key, msg)
        if err["type"] == "union_tag_invalid" and isinstance(end.raw, dict):
            for k, m in _common_fields(root, raw, loc, end):
                out.setdefault(k, m)
    return list(out.values())



def validate_sections(doc: dict, sections: dict[str, Any], root: type, adapters: dict[str, TypeAdapter], *,
                      array: str) -> tuple[dict[str, Any], list[str]]:
    """``(values, problems)``: each of ``sections`` (name -> type) of a file's ``doc`` validated.

    A missing section takes its default, or is a problem when ``root`` (the file class) requires it;
    ``array`` names the section that is an array of tables; ``adapters`` caches one ``TypeAdapter`` a name.
    """
    got: dict[str, Any] = {}
    problems: list[str] = []
    for name, tp in sections.items():
        info = root.__pydantic_fields__[name]
        if name not in doc:
            if info.is_required():
                what = "an array of tables" if name == array else f"a table [{name}]"
                problems.append(f"{name}: missing; expected {what} ({info.description})")
            else:
                got[name] = info.get_default(call_default_factory=True)
            continue
        if name not in adapters:
            adapters[name] = TypeAdapter(tp)
        try:
            got[name] = adapters[name].validate_python(doc[name])
        except ValidationError as exc:
            problems += render_errors(exc.errors(include_url=False), root, doc, prefix=(name,))
    return got, problems


_COMMON: dict[tuple, Any] = {}


def _common_fields(root: type, raw: dict, loc: tuple, end: _Pos) -> list[tuple[str, str]]:
    """Problems of the keys every variant shares, when the variant itself is unknown (a bad ``kind``).

    So ``kind = "stp", duration = -1`` reports the duration too, as it would with a valid kind.
    """
    from pydantic import TypeAdapter, ValidationError

    _, choice, tags = unwrap_type(end.tp)
    variants = [unwrap_type(t)[0] for t in (tags or {}).values()]
    if not variants or not all(dataclasses.is_dataclass(v) for v in variants):
        return []
    first = variants[0]
    shared = [k for k in section_fields(first) if all(k in section_fields(v) for v in variants) and k != getattr(choice, "key", "")]
    out = []
    for k in shared:
        if k not in end.raw:
            continue
        key = (first, k)
        if key not in _COMMON:
            info = first.__pydantic_fields__[k]
            _COMMON[key] = TypeAdapter(typing.Annotated[section_fields(first)[k], info])
        try:
            _COMMON[key].validate_python(end.raw[k])
        except ValidationError as exc:
            tag = next(iter(tags))
            for e in exc.errors(include_url=False):
                rep, fin = _walk(root, raw, (*loc, tag, k, *e["loc"]))
                out.append(_message(e, rep, fin))
    return out
