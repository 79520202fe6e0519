"""``[family]`` and ``[sweep]``: the sets of plants and designs a file asks for.

Both are declared here (:class:`FamilyTable`, :class:`SweepTable`) and
expanded by :func:`expand_family` / :func:`expand_sweep` into the validated
:class:`FamilySpec` / :class:`SweepSpec` - but only after their sizes are
known to be within :data:`~dvsc.project.schema_base.LIMITS`: a range's
``num``, the product of a grid's axes and the number of listed members are
counted before any list is built (issue 16.3), so ``num = 1000000000`` is
refused at once instead of filling memory.

Named factors (issue 10.5) in ``[family.factors]``, beside ``grid`` and
``members``: ``loop_gain`` (the plant's whole gain), ``frequency``,
``damping`` and ``mode_gain`` (every flexible mode of a ``modes`` plant
together), ``delay`` (the input delay), and one mode's ``modes[i].frequency``
/ ``.damping`` / ``.gain``; each a list of factors on the nominal value.
Factors and grid axes make one grid (all combinations); listed members are
added to it (``combine = "union"``) or each combined with every grid point
(``combine = "product"``). Issue 12's ``[campaign]`` reuses the same
expansion for its plant axis.
"""

from __future__ import annotations

import itertools
import math
from dataclasses import dataclass
import re
from typing import Annotated, Any, Literal, Union

from pydantic import Discriminator, Tag

from .._result import Result
from .schema_base import LIMITS, Checked, Int, Num, Text, bad, fld, is_number, note, section, vector
from .schema_messages import near
from .schema_plant import check_perturbed_value, perturbable_paths

__all__ = [
    "RangeSpec",
    "FamilyTable",
    "FamilyMember",
    "FamilySpec",
    "SweepTable",
    "SweepSpec",
    "expand_family",
    "expand_sweep",
    "FACTORS",
    "factor_problem",
]

#: Named family factors (``[family.factors]``) and what each multiplies.
FACTORS = {
    "loop_gain": "the plant's gain (its whole output, every kind of plant)",
    "frequency": "every flexible mode's natural frequency (plant.kind = 'modes')",
    "damping": "every flexible mode's damping (plant.kind = 'modes')",
    "mode_gain": "every flexible mode's gain (plant.kind = 'modes')",
    "delay": "the input delay (plant.input_delay)",
}
_MODE_FACTOR = re.compile(r"^modes\[(\d+)\]\.(frequency|damping|gain)$")


@section
class RangeSpec(Checked):
    """``num`` values from ``start`` to ``stop`` (linear for alpha, log spaced for rho)."""

    start: Num = fld(..., "the first value")
    stop: Num = fld(..., "the last value")
    num: Int = fld(..., f"the number of values, an integer from 1 to {LIMITS['range']}", ge=1, le=LIMITS["range"])

    def values(self, *, log: bool) -> tuple[float, ...]:
        """The values (built only here, after ``num`` was checked)."""
        a, b, n = self.start, self.stop, self.num
        if n == 1:
            return (a,)
        if log:
            la, lb = math.log10(a), math.log10(b)
            return tuple(10 ** (la + (lb - la) * i / (n - 1)) for i in range(n))
        return tuple(a + (b - a) * i / (n - 1) for i in range(n))


def _values_tag(v: Any) -> str:
    """A table is a range, anything else a list (the discriminator looks at the type, not at a key)."""
    return "range" if isinstance(v, (dict, RangeSpec)) else "list"


#: A list of values, or a table ``{start, stop, num}``.
Values = Annotated[
    Union[Annotated[RangeSpec, Tag("range")], Annotated[vector(LIMITS["range"]), Tag("list")]],
    Discriminator(_values_tag),
]


@section
class FamilyTable(Checked):
    """``[family]``: perturbed plants on which the nominal design is evaluated."""

    perturb: Literal["relative", "absolute"] = fld(
        "relative", "relative: grid and member values multiply the nominal value; absolute: they replace it")
    grid: dict[str, vector(LIMITS["members"])] | None = fld(
        None, 'a table of "key path" = [values], e.g. "plant.modes[1].frequency_hz" = [0.9, 1.1]; all combinations')
    factors: dict[str, vector(LIMITS["members"])] | None = fld(
        None, "a table of named factors = [values] (loop_gain, frequency, damping, mode_gain, delay, "
        "modes[i].frequency/.damping/.gain), each multiplying the nominal; all combinations with the grid")
    combine: Literal["union", "product"] = fld(
        "union", "listed members beside the grid ('union') or each combined with every grid point ('product')")
    members: tuple[dict[str, Any], ...] | None = fld(
        None, 'an array of tables [[family.members]], each with a name and "key path" = value',
        max_length=LIMITS["members"])
    scenarios: tuple[Text, ...] | None = fld(None, "the scenarios run on every member (default all)",
                                             max_length=LIMITS["scenarios"])

    @classmethod
    def _presence_problems(cls, raw: dict) -> list:
        if "grid" not in raw and "members" not in raw and "factors" not in raw:
            return [note(("grid",), "missing; expected family.grid (a grid of perturbations), family.factors (named "
                         "factors) or family.members (a list)")]
        if raw.get("combine") == "product" and ("members" not in raw or ("grid" not in raw and "factors" not in raw)):
            return [note(("combine",), "= 'product' combines family.members with the grid / factors: give both")]
        return []


@dataclass(frozen=True, repr=False)
class FamilyMember(Result):
    """One member of a plant family.

    Attributes
    ----------
    name : str
        Its name in tables and figures.
    changes : dict
        Key path -> value (a factor with ``perturb = "relative"``).

    Examples
    --------
    >>> FamilyMember("gain +30 %", {"plant.num[0]": 1.3}).changes
    {'plant.num[0]': 1.3}
    """

    name: str
    changes: dict


@dataclass(frozen=True, repr=False)
class FamilySpec(Result):
    """A validated ``[family]``: every member, grid combinations first.

    Attributes
    ----------
    perturb : {"relative", "absolute"}
        How member values apply.
    members : tuple of FamilyMember
        Grid combinations, then listed members.
    scenarios : tuple of str or None
        Scenarios run on each member (None: all).

    Examples
    --------
    >>> FamilySpec("relative", (FamilyMember("x", {"plant.input_delay": 1.2}),), None).members[0].name
    'x'
    """

    perturb: str
    members: tuple
    scenarios: tuple | None = None


@section
class SweepTable(Checked):
    """``[sweep]``: qLTR designs over an alpha x rho grid."""

    alpha: Values = fld(..., "a list of alpha values in (-1, 1), not 0, or a table {start, stop, num}")
    rho: Values = fld(..., "a list of rho values > 0, or a table {start, stop, num} (log spaced)")
    scenario: Text | None = fld(None, "a scenario name (for the settling time)")

    def _problems(self) -> list:
        out = []
        na = self.alpha.num if isinstance(self.alpha, RangeSpec) else len(self.alpha)
        nr = self.rho.num if isinstance(self.rho, RangeSpec) else len(self.rho)
        if na * nr > LIMITS["sweep"]:
                return [note((), f"{na} alpha x {nr} rho = {na * nr} designs; at most {LIMITS['sweep']}")]
        alpha = self.alpha.values(log=False) if isinstance(self.alpha, RangeSpec) else self.alpha
        for a in alpha:
            if not (-1 < a < 1) or a == 0:
                out.append(bad(("alpha",), list(alpha), f"alpha values inside (-1, 1) and not 0 (eq. 2.47); {a:g} is not"))
                break
        if isinstance(self.rho, RangeSpec):
            if self.rho.start <= 0 or self.rho.stop <= 0:
                out.append(bad(("rho",), {"start": self.rho.start, "stop": self.rho.stop, "num": self.rho.num},
                               "a log-spaced range with start > 0 and stop > 0"))
        elif any(r <= 0 for r in self.rho):
            out.append(bad(("rho",), list(self.rho), "rho values > 0"))
        return out


@dataclass(frozen=True, repr=False)
class SweepSpec(Result):
    """A validated ``[sweep]``: the alpha and rho values and the scenario timed in each cell.

    Attributes
    ----------
    alpha, rho : tuple of float
        Grid values.
    scenario : str or None
        Scenario whose settling time each cell reports.

    Examples
    --------
    >>> SweepSpec((-0.9, -0.5), (1e2, 1e4), None).alpha
    (-0.9, -0.5)
    """

    alpha: tuple
    rho: tuple
    scenario: str | None = None


def expand_family(t: FamilyTable, plant: Any, scenario_names: list[str] | None, *, cap: int = LIMITS["members"]
                  ) -> tuple[FamilySpec | None, list]:
    """The members of ``t`` on ``plant``, or the problems (``(key path, expected-or-note, value)``).

    Parameters
    ----------
    t : FamilyTable
        The structurally valid table.
    plant : PlantSpec or None
        The nominal plant (None when it is invalid: only size checks run).
    scenario_names : list of str or None
        The file's scenario names (None when the scenarios are invalid).
    cap : int
        Most members (``LIMITS["members"]`` for ``dvsc design``; a campaign may allow more).

    Returns
    -------
    (FamilySpec or None, list)
        The family and an empty list, or None and the problems as ``(key, message)`` pairs, the
        message starting with ``=`` (a value and what was expected) or not (a note).
    """
    problems: list[tuple[str, str]] = []
    n_grid = math.prod(len(v) for v in [*(t.grid or {}).values(), *(t.factors or {}).values()]) \
        if (t.grid or t.factors) else 0
    n_list = len(t.members) if t.members else 0
    total = n_grid * n_list if (t.combine == "product" and n_grid and n_list) else n_grid + n_list
    if total > cap:
        what = f"{n_grid} grid combinations" + (f" {'x' if t.combine == 'product' else '+'} {n_list} listed members"
                                                if n_list else "")
        return None, [("family.grid" if t.grid else "family.factors" if t.factors else "family.members",
                       f"makes {what} = {total} members; at most {cap} "
                       "(use fewer values or list the members you need)")]
    if t.scenarios is not None and scenario_names is not None:
        for x in t.scenarios:
            if x not in scenario_names:
                problems.append(("family.scenarios", f"'{x}' is not a scenario name{near(x, scenario_names)}; "
                                 f"scenarios are: {', '.join(scenario_names) or 'none'}"))
    if plant is None:
        return None, problems
    paths = perturbable_paths(plant)

    def known(key: str, path: str) -> bool:
        if path not in paths:
            problems.append((key, f"'{path}' is not a plant value that can be perturbed{near(path, list(paths), 0.6)}; "
                             f"e.g. {', '.join(list(paths)[:4])}"))
        return path in paths

    def value(key: str, path: str, v: Any) -> float | None:
        if not is_number(v) or not math.isfinite(v):
            rel = " (a factor on the nominal value)" if t.perturb == "relative" else ""
            problems.append((key, f"= {v!r}: expected a number{rel}"))
            return None
        why = check_perturbed_value(plant, path, float(v), t.perturb)
        if why:
            problems.append((key, f"= {float(v)!r}: expected {why}"))
            return None
        return float(v)

    axes = []
    for path, vals in (t.grid or {}).items():
        if known(f'family.grid."{path}"', path):
            axes.append((path, [value(f'family.grid."{path}"[{i}]', path, v) for i, v in enumerate(vals)]))
    for name, vals in (t.factors or {}).items():
        key = f"family.factors.{name}" if re.match(r"^[A-Za-z_]\w*$", name) else f'family.factors."{name}"'
        why = factor_problem(plant, name, None)
        if why:
            problems.append((key, why))
            continue
        vs = []
        for i, v in enumerate(vals):
            why = factor_problem(plant, name, float(v))
            if why:
                problems.append((f"{key}[{i}]", f"= {float(v)!r}: expected {why}"))
            vs.append(float(v))
        axes.append((name, vs))
    grid: list[dict] = []
    if not problems and axes:
        for combo in itertools.product(*[v for _, v in axes]):
            grid.append({path: val for (path, _), val in zip(axes, combo)})
    listed: list[tuple[str, dict]] = []
    for i, m in enumerate(t.members or ()):
        name = m.get("name", f"member {i}")
        if not isinstance(name, str) or not name.strip():
            problems.append((f"family.members[{i}].name", f"= {name!r}: expected a name (a non-empty string)"))
        ch = {}
        for path, v in m.items():
            if path != "name" and known(f'family.members[{i}]."{path}"', path):
                got = value(f'family.members[{i}]."{path}"', path, v)
                if got is not None:
                    ch[path] = got
        if len(m) == (1 if "name" in m else 0):
            problems.append((f"family.members[{i}]", 'changes nothing; give at least one "key path" = value'))
        listed.append((str(name), ch))
    if problems:
        return None, problems
    members = []
    if t.combine == "product" and grid and listed:
        for nm, ch in listed:
            for g in grid:
                clash = sorted(set(ch) & set(g))
                if clash:
                    return None, [("family.combine", f"= 'product': member {nm!r} and the grid both change "
                                   f"{', '.join(clash)}; change each value in one of them only")]
                members.append(FamilyMember(f"{nm}, {_grid_name(g)}", {**ch, **g}))
    else:
        members = [FamilyMember(_grid_name(g), g) for g in grid] + [FamilyMember(nm, ch) for nm, ch in listed]
    names = [m.name for m in members]
    dup = sorted({x for x in names if names.count(x) > 1})
    if dup:
        return None, [("family.members", f"member names must be unique; repeated: {', '.join(dup)}")]
    return FamilySpec(t.perturb, tuple(members), t.scenarios), []


def _grid_name(ch: dict) -> str:
    return ", ".join(f"{k.removeprefix('plant.')}={v:g}" for k, v in ch.items())


def factor_problem(plant: Any, name: str, value: float | None) -> str | None:
    """Why the named factor ``name`` (at ``value``, or at all when None) makes no valid member (None if it does).

    Parameters
    ----------
    plant : PlantSpec
        The nominal plant.
    name : str
        A key of :data:`FACTORS` or ``modes[i].frequency`` / ``.damping`` / ``.gain``.
    value : float or None
        The factor; None checks the name only.

    Returns
    -------
    str or None
        A note (name) or the "expected ..." text (value).

    Examples
    --------
    >>> from dvsc.project.schema_plant import TfPlant
    >>> p = TfPlant(kind="tf", num=(1.0,), den=(1.0, 0.0, 0.0), ts=1e-3)
    >>> factor_problem(p, "frequency", None)
    "is a factor on the flexible modes of plant.kind = 'modes' (this plant is 'tf')"
    """
    m = _MODE_FACTOR.match(name)
    if name not in FACTORS and m is None:
        return (f"unknown factor{near(name, list(FACTORS), 0.6)}; factors are: {', '.join(FACTORS)}, "
                "modes[i].frequency / .damping / .gain")
    modal = name in ("frequency", "damping", "mode_gain") or m is not None
    if modal and plant.kind != "modes":
        return f"is a factor on the flexible modes of plant.kind = 'modes' (this plant is {plant.kind!r})"
    if m is not None and int(m.group(1)) >= len(plant.modes):
        return f"names mode {m.group(1)}; the plant has modes 0 to {len(plant.modes) - 1}"
    if name in ("frequency", "damping", "mode_gain") and not any(x.frequency_hz > 0 for x in plant.modes):
        return "needs a flexible mode (frequency_hz > 0); the plant has only rigid-body modes"
    if name == "delay" and plant.input_delay == 0:
        return "needs plant.input_delay > 0 (a factor on a zero delay changes nothing)"
    if value is None:
        return None
    if not math.isfinite(value) or value <= 0:
        return "a factor > 0 on the nominal value"
    if name == "delay" and not plant.input_delay * value < 1:
        return f"an input delay fraction below 1 (this gives {plant.input_delay * value:g})"
    if m is not None and m.group(2) == "frequency" and plant.modes[int(m.group(1))].frequency_hz == 0:
        return "a factor on a flexible mode (this mode is a rigid body, frequency 0)"
    return None


def expand_sweep(t: SweepTable) -> SweepSpec:
    """The alpha and rho values of a valid ``[sweep]`` (sizes were checked by :class:`SweepTable`).

    Parameters
    ----------
    t : SweepTable
        The validated table.

    Returns
    -------
    SweepSpec
    """
    alpha = t.alpha.values(log=False) if isinstance(t.alpha, RangeSpec) else tuple(t.alpha)
    rho = t.rho.values(log=True) if isinstance(t.rho, RangeSpec) else tuple(t.rho)
    return SweepSpec(alpha, rho, t.scenario)
