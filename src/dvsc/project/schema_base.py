"""Building blocks of the design-file schema: field types, limits and cross-field checks.

Every section of a design file is a frozen *pydantic dataclass* declared with
:func:`section` (``extra="forbid"``: an unknown key is a problem, reported
with the nearest valid key by :mod:`dvsc.project.schema_messages`). Numbers
are strict (``ts = "0.1"`` and ``ts = true`` are refused, not coerced) and
finite. Each field's ``description`` is the "expected ..." text of its error
message and the meaning column of the README's field reference, and its
``unit`` (``json_schema_extra``) the unit column, so messages, reference and
models cannot drift apart.

Checks that involve several fields of one section are methods of the
section (:class:`Checked`): ``_presence_problems(raw)`` looks only at which
keys are present and runs even when a field is malformed, so that every
problem of a file is reported at once; ``_problems()`` runs on the validated
section. Both return :func:`bad` / :func:`note` items that are merged with
pydantic's own errors into one :class:`pydantic.ValidationError`.

Sizes are bounded (:data:`LIMITS`): every list, matrix and range is checked
against its cap *before* anything is built from it (issue 16.3).
"""

from __future__ import annotations

from typing import Annotated, Any, Callable

from pydantic import AllowInfNan, BeforeValidator, ConfigDict, Discriminator, Field, Strict, ValidationError, model_validator
from pydantic.dataclasses import dataclass
from pydantic_core import InitErrorDetails, PydanticCustomError

__all__ = [
    "LIMITS",
    "section",
    "Checked",
    "Num",
    "Int",
    "Bool",
    "Text",
    "fld",
    "bad",
    "note",
    "vector",
    "matrix",
    "read_vector",
    "read_matrix",
    "Poles",
    "is_number",
    "Choice",
    "tag_of",
]

#: Size caps of design-file inputs (issue 16.3), each checked before anything is built.
#: They bound the work one command can be asked to do: every number below is far above
#: what a real design file uses (the examples use at most 8 states, 4 rho values, 12 members).
LIMITS: dict[str, int] = {
    # 256 KiB: a design file is a few kB; tomllib (pure Python) parses ~1 MB/s, so even a file of
    # numbers at the cap is read and refused well inside the 1 s budget of issue 16.3
    "file_bytes": 256 << 10,
    "depth": 24,  # nesting of tables/arrays; the schema itself needs 5
    "states": 128,  # plant order (A is states x states; designs cost O(states^3) per frequency)
    "modes": 64,  # second-order modes of a modal plant (2 states each)
    "vector": 256,  # entries of any other list (poles, weights, sinusoid harmonics)
    "rho": 64,  # rho values of a qLTR list (each is a full design and analysis)
    "range": 400,  # values of a {start, stop, num} range
    "sweep": 400,  # alpha x rho designs of a sweep
    "members": 400,  # plant-family members (grid product + listed members)
    "scenarios": 64,  # [[scenarios]]
    "disturbances": 32,  # [[scenarios.disturbances]] of one scenario
    "samples": 2_000_000,  # simulation steps of one scenario (duration / ts)
    "simulated_steps": 1_000_000_000,  # simulation steps of one command (scenarios x members or sweep cells)
    "memory_mb": 2048,  # estimated memory of one simulated scenario's recorded signals
    "points": 20000,  # frequency grid points
}

_CONFIG = ConfigDict(extra="forbid")


def section(cls: type) -> type:  # noqa: D401
    """Declare a design-file section: a frozen pydantic dataclass with unknown keys forbidden.

    Parameters
    ----------
    cls : type
        The class body (fields annotated with the types below).

    Returns
    -------
    type
        The pydantic dataclass.
    """
    return dataclass(frozen=True, config=_CONFIG, kw_only=True)(cls)


#: A finite real number; an integer is accepted (``ts = 1``), text and booleans are not.
Num = Annotated[float, Strict(), AllowInfNan(False)]
#: An integer (not a boolean, not a float).
Int = Annotated[int, Strict()]
#: ``true`` or ``false``.
Bool = Annotated[bool, Strict()]
#: Non-empty text.
Text = Annotated[str, Strict(), Field(min_length=1)]


def fld(default: Any = ..., description: str = "", *, unit: str | None = None, factory: bool = False,
        **constraints: Any) -> Any:
    """A field with its "expected" text and unit (``Field(default, description=..., ...)``).

    Parameters
    ----------
    default : Any
        The default; ``...`` for a required key.
    description : str
        What the key expects, as a message finishes "expected <description>".
    unit : str, optional
        The unit of the value, for the field reference.
    factory : bool
        ``default`` is a factory (``dict``, ``tuple``) called for each instance.
    **constraints
        Passed to :func:`pydantic.Field` (``gt``, ``ge``, ``max_length`` ...).

    Returns
    -------
    pydantic.fields.FieldInfo
    """
    extra = {"unit": unit} if unit else None
    if factory:
        return Field(default_factory=default, description=description, json_schema_extra=extra, **constraints)
    return Field(default, description=description, json_schema_extra=extra, **constraints)


class Choice:
    """``Annotated`` metadata of a discriminated union: the key that picks the variant and what the choices mean."""

    def __init__(self, key: str, text: str, default: str | None = None):
        self.key = key
        self.text = text
        self.default = default


def tag_of(key: str, default: str | None = None):
    """The discriminator of a union picked by ``key`` (``default`` when the key is absent)."""

    def pick(v: Any) -> Any:
        if isinstance(v, dict):
            return v.get(key, default)
        return getattr(v, key, None)

    return Discriminator(pick)


# ----------------------------------------------------------------------------
# problems raised by our own checks
# ----------------------------------------------------------------------------
def bad(loc: tuple, value: Any, expected: str) -> InitErrorDetails:
    """A problem "``<key> = <value>: expected <expected>``" at ``loc`` (relative to the section)."""
    return InitErrorDetails(type=PydanticCustomError("dvsc_expected", "{expected}", {"expected": expected}),
                            loc=tuple(loc), input=value)


def note(loc: tuple, text: str) -> InitErrorDetails:
    """A problem "``<key>: <text>``" at ``loc`` (relative to the section)."""
    return InitErrorDetails(type=PydanticCustomError("dvsc_note", "{note}", {"note": text}), loc=tuple(loc), input=None)


def _as_details(err: dict) -> InitErrorDetails:
    d: dict[str, Any] = {"type": err["type"], "loc": err["loc"], "input": err.get("input")}
    if err.get("ctx"):
        d["ctx"] = err["ctx"]
    if err["type"].startswith("dvsc_"):
        key = {"dvsc_expected": "expected", "dvsc_note": "note", "dvsc_field": "suffix"}[err["type"]]
        d["type"] = PydanticCustomError(err["type"], "{" + key + "}", dict(err["ctx"]))
        d.pop("ctx")
    return InitErrorDetails(**d)  # type: ignore[typeddict-item]


@section
class Checked:
    """Base of sections with checks across their fields (see the module docstring)."""

    @classmethod
    def _presence_problems(cls, raw: dict) -> list[InitErrorDetails]:
        """Problems seen from which keys are present (runs even when a field is malformed)."""
        return []

    def _problems(self) -> list[InitErrorDetails]:
        """Problems of the validated section that involve several fields."""
        return []

    @model_validator(mode="wrap")
    @classmethod
    def _dvsc_checks(cls, data: Any, handler: Callable[[Any], Any]) -> Any:
        early = cls._presence_problems(data) if isinstance(data, dict) else []
        try:
            obj = handler(data)
        except ValidationError as exc:
            if not early:
                raise
            raise ValidationError.from_exception_data(
                cls.__name__, [*map(_as_details, exc.errors(include_url=False)), *early]) from None
        late = obj._problems() if isinstance(obj, Checked) else []
        if early or late:
            raise ValidationError.from_exception_data(cls.__name__, [*early, *late])
        return obj


# ----------------------------------------------------------------------------
# arrays: size-checked before they are converted
# ----------------------------------------------------------------------------
def is_number(x: Any) -> bool:
    """A TOML number (int or float, not a boolean)."""
    return isinstance(x, (int, float)) and not isinstance(x, bool)


def _finite(x: Any) -> bool:
    return is_number(x) and abs(float(x)) != float("inf") and float(x) == float(x)


def _fail(suffix: str = "") -> PydanticCustomError:
    """An error whose message is the field's description followed by ``suffix``."""
    return PydanticCustomError("dvsc_field", "{suffix}", {"suffix": suffix})


def read_vector(v: Any, cap: int = LIMITS["vector"], min_size: int = 1) -> tuple[float, ...]:
    """``v`` as a tuple of finite floats, its length checked before conversion (raises a field error)."""
    if not isinstance(v, (list, tuple)):
        raise _fail()
    if len(v) > cap:
        raise _fail(f", at most {cap} entries (got {len(v)})")
    if not all(is_number(x) for x in v):
        raise _fail()
    if not all(_finite(x) for x in v):
        raise _fail(" (finite entries)")
    if len(v) < min_size:
        raise _fail(f" with at least {min_size} {'entry' if min_size == 1 else 'entries'}")
    return tuple(float(x) for x in v)


def vector(cap: int = LIMITS["vector"], min_size: int = 1) -> Any:
    """The type of a list of finite numbers whose length is checked (``cap``, ``min_size``) before conversion.

    Parameters
    ----------
    cap : int
        Most entries.
    min_size : int
        Fewest entries.

    Returns
    -------
    typing.Annotated
        ``tuple[float, ...]`` with the checking validator.
    """
    return Annotated[tuple[float, ...], BeforeValidator(lambda v: read_vector(v, cap, min_size))]


def read_matrix(v: Any, bare: str = "row", cap: int = LIMITS["states"]) -> tuple[tuple[float, ...], ...]:
    """``v`` as a matrix (a list of rows; a flat list is one ``bare``), sizes checked before conversion."""
    if isinstance(v, (list, tuple)) and v and all(is_number(x) for x in v):
        if len(v) > cap:
            raise _fail(f", a list of rows, at most {cap} entries (got {len(v)})")
        v = [v] if bare == "row" else [[x] for x in v]
    if not isinstance(v, (list, tuple)) or not v or not all(isinstance(r, (list, tuple)) for r in v):
        raise _fail(", a list of rows")
    if len(v) > cap or any(len(r) > cap for r in v):
        raise _fail(f", a list of rows, at most {cap} rows and columns")
    if not all(_finite(x) for r in v for x in r):
        raise _fail(", a list of rows of finite numbers")
    widths = sorted({len(r) for r in v})
    if len(widths) != 1 or widths[0] == 0:
        raise _fail(f", a list of rows with rows of equal length (got lengths {widths})")
    return tuple(tuple(float(x) for x in r) for r in v)


def matrix(bare: str = "row", cap: int = LIMITS["states"]) -> Any:
    """The type of a matrix (a list of rows); a bare list of numbers is one ``bare`` ("row" or "column").

    Parameters
    ----------
    bare : {"row", "column"}
        How a flat list of numbers is read.
    cap : int
        Most rows and most columns, checked before conversion.

    Returns
    -------
    typing.Annotated
        ``tuple[tuple[float, ...], ...]`` with the checking validator.
    """
    return Annotated[tuple[tuple[float, ...], ...], BeforeValidator(lambda v: read_matrix(v, bare, cap))]


def _poles(v: Any) -> tuple[complex, ...]:
    if not isinstance(v, (list, tuple)) or not v:
        raise _fail()
    if len(v) > LIMITS["states"]:
        raise _fail(f", at most {LIMITS['states']} poles (got {len(v)})")
    out = []
    for p in v:
        if _finite(p):
            out.append(complex(float(p), 0.0))
        elif isinstance(p, (list, tuple)) and len(p) == 2 and all(_finite(x) for x in p):
            out.append(complex(float(p[0]), float(p[1])))
        elif isinstance(p, complex):
            out.append(p)
        else:
            raise _fail(f" ({_short(p)} is neither a number nor a pair [re, im])")
    return tuple(out)


#: Poles: numbers or ``[re, im]`` pairs (the length is checked first).
Poles = Annotated[tuple[complex, ...], BeforeValidator(_poles)]


def _short(x: Any) -> str:
    s = repr(x)
    return s if len(s) <= 40 else s[:37] + "..."
