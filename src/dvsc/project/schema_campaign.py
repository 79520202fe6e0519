"""``[campaign]``: a Monte Carlo campaign over plant members, disturbance seeds, design points and scenarios (issue 12).

The section declares the experiment; :mod:`dvsc.campaign` runs it on Dask.
Its axes (the coordinates of the result store) are

* ``member``: the nominal plant and / or the members of a plant family
  (``members = "both" | "family" | "nominal"``; the family is the file's
  ``[family]``, or ``[campaign.family]`` with the same keys: grid, factors,
  members, combine, perturb);
* ``seed``: disturbance realizations, ``seeds = 8`` (0..7) or a list of
  integers; every run's random numbers derive from ``(campaign.seed, seed,
  scenario)`` (counter-based streams), so a seed gives the same realization to
  every member and design point (common random numbers);
* ``alpha``, ``rho``, ``phi``: the design grid, each ``"as designed"`` (the
  file's value; one point) or a list / ``{start, stop, num}`` range (rho log
  spaced); a rho grid needs ``hyperplane.method = "qltr"``; a file with
  ``[rules]`` runs its one rules controller, and a grid there is refused
  (:func:`dvsc.campaign.load.load_campaign`);
* ``scenario``: names of ``[[scenarios]]`` (default all).

Checked here (no numerics): types, ranges, choices and unknown keys
(pydantic, key-path messages like every other section), then, against the
rest of the file (:func:`check_campaign`), scenario names, the family's key
paths (by :func:`dvsc.project.schema_family.expand_family`), that a grid of
alpha / phi has dvsc.alpha / dvsc.phi among the given DVSC values, the
number of runs and the steps of one run.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Annotated, Any, Literal, Union

from pydantic import AfterValidator, BeforeValidator, Discriminator, Tag

from .._result import Result
from .schema_base import LIMITS, Bool, Checked, Int, Num, Text, fld, note, section
from .schema_base import vector
from .schema_family import FamilySpec, FamilyTable, RangeSpec, expand_family
from .schema_messages import near

__all__ = [
    "CampaignTable",
    "CampaignSpec",
    "CampaignFile",
    "check_campaign",
    "METRICS",
    "DEFAULT_METRICS",
    "CAMPAIGN_LIMITS",
    "AS_DESIGNED",
]

#: The per-run figures a campaign can keep, and what each is.
METRICS = {
    "three_sigma_pes": "3 standard deviations of the measured position error (PES) over the scored steps",
    "settling_time": "time to enter the settling band for good (s; inf if never, nan without a step)",
    "peak_u": "largest |u| (plant input units)",
    "fraction_outside": "fraction of the scored steps with |S_hat| > phi (outside the boundary layer)",
    "stable": "the run stayed finite and the loop inside the boundary layer is stable",
    "rms_error": "RMS of y - r over the scored steps",
    "peak_error": "largest |y - r| over the scored steps",
    "rms_u": "RMS of u over the scored steps",
}
#: The metrics kept when ``campaign.metrics`` is not given (issue 12).
DEFAULT_METRICS = ("three_sigma_pes", "settling_time", "peak_u", "fraction_outside", "stable")
#: The literal that keeps the file's own value of alpha, rho or phi.
AS_DESIGNED = "as designed"

#: Size caps of a campaign, checked before anything is built (issue 16.3). A campaign is meant to be
#: large: the caps bound the result store (runs x metrics x 8 bytes: 1e9 runs x 5 metrics = 40 GB)
#: and the chunk table the client keeps (one entry per chunk), not the compute.
CAMPAIGN_LIMITS: dict[str, int] = {
    "seeds": 1_000_000,  # seeds of one campaign (a count or a list)
    "seed_list": 10_000,  # entries of an explicit seed list (a TOML file of a few hundred kB)
    "runs": 1_000_000_000,  # member x seed x alpha x rho x phi x scenario
    "chunks": 1_000_000,  # chunks of the store (the client tracks each)
    "chunk_size": 1 << 20,  # runs per chunk
    "steps": 100_000_000,  # steps of one run
}


# The validators below raise schema_base's field error (_fail: "expected <description><suffix>"), as
# read_vector does; imported inside because it is private to the schema package's base module.
def _seeds(v: Any) -> Any:
    """``seeds``: a count (int >= 1) or a list of distinct ints >= 0; sizes checked before conversion."""
    from .schema_base import _fail

    if isinstance(v, bool):
        raise _fail()
    if isinstance(v, int):
        if not 1 <= v <= CAMPAIGN_LIMITS["seeds"]:
            raise _fail(f" (a count from 1 to {CAMPAIGN_LIMITS['seeds']}; got {v})")
        return v
    if not isinstance(v, (list, tuple)):
        raise _fail()
    if len(v) > CAMPAIGN_LIMITS["seed_list"]:
        raise _fail(f", at most {CAMPAIGN_LIMITS['seed_list']} entries (got {len(v)}; give a count instead)")
    if not v or not all(isinstance(x, int) and not isinstance(x, bool) and x >= 0 for x in v):
        raise _fail(" (a non-empty list of integers >= 0)")
    if len(set(v)) != len(v):
        dup = sorted({x for x in v if v.count(x) > 1})
        raise _fail(f" (each seed once; repeated: {', '.join(map(str, dup[:5]))})")
    return tuple(int(x) for x in v)


def _as_designed(v: Any) -> str:
    from .schema_base import _fail

    if v != AS_DESIGNED:
        raise _fail(f" (the only text accepted is {AS_DESIGNED!r})")
    return v


def _metrics(v: Any) -> tuple[str, ...]:
    from .schema_base import _fail

    if not isinstance(v, (list, tuple)) or not v or not all(isinstance(x, str) for x in v):
        raise _fail(" (a non-empty list of names)")
    for x in v:
        if x not in METRICS:
            raise _fail(f" ({x!r} is not one{near(x, list(METRICS))})")
    if len(set(v)) != len(v):
        raise _fail(" (each metric once)")
    return tuple(v)


def _grid_check(key: str, lo: float, hi: float, what: str):
    """A validator of one grid axis (runs even when other keys of the section have problems)."""

    def check(v: Any) -> Any:
        from .schema_base import _fail

        if isinstance(v, RangeSpec):
            if key != "alpha" and (v.start <= 0 or v.stop <= 0):
                raise _fail(" (a range with start > 0 and stop > 0)")
            vals = v.values(log=key == "rho")
        elif isinstance(v, tuple):
            vals = v
        else:
            return v
        for x in vals:
            if not (lo < x < hi) or (key == "alpha" and x == 0):
                raise _fail(f" ({what}; {x:g} is not)")
        if len(set(vals)) != len(vals):
            raise _fail(f" (distinct {key} values)")
        return v

    return AfterValidator(check)


def _grid_tag(v: Any) -> str:
    if isinstance(v, str):
        return "designed"
    return "range" if isinstance(v, (dict, RangeSpec)) else "list"


#: ``"as designed"``, a list of values or a table ``{start, stop, num}``.
GridValues = Annotated[
    Union[Annotated[str, BeforeValidator(_as_designed), Tag("designed")], Annotated[RangeSpec, Tag("range")],
          Annotated[vector(LIMITS["range"]), Tag("list")]],
    Discriminator(_grid_tag),
]

#: A list of metric names (each a key of :data:`METRICS`).
Metrics = Annotated[tuple[str, ...], BeforeValidator(_metrics)]


@section
class CampaignTable(Checked):
    """``[campaign]``: the axes of a Monte Carlo campaign, what each run keeps, and how the work is cut.

    Attributes
    ----------
    members, family, seeds, seed, alpha, rho, phi, scenarios, horizon, metric_start, metrics, chunk_size, max_chunk_memory_mb, keep_series
        The keys (each field's description says what it expects).

    Examples
    --------
    >>> t = CampaignTable(seeds=3, rho={"start": 1e2, "stop": 1e6, "num": 3})
    >>> t.seed_values(), t.values("rho"), t.values("alpha")
    ((0, 1, 2), (100.0, 10000.0, 1000000.0), None)
    """

    members: Literal["both", "family", "nominal"] = fld(
        "both", "which plants: 'both' (the nominal plant and the family's members), 'family' (the members only) "
        "or 'nominal'")
    family: FamilyTable | None = fld(
        None, "a plant family for the campaign (the keys of [family]: grid, factors, members, combine, perturb); "
        "default the file's [family]")
    seeds: Annotated[Any, BeforeValidator(_seeds)] = fld(
        4, "the disturbance realizations: a count (seeds 0, 1, ...) or a list of distinct integers >= 0")
    seed: Int = fld(0, "the campaign's base seed, an integer >= 0 (every run's random numbers derive from it, "
                    "the run's seed and its scenario)", ge=0)
    alpha: Annotated[GridValues, _grid_check("alpha", -1.0, 1.0, "alpha inside (-1, 1) and not 0, eq. 2.47")] = fld(
        AS_DESIGNED, "'as designed', a list of alpha values in (-1, 1), not 0, or a table "
                            "{start, stop, num}")
    rho: Annotated[GridValues, _grid_check("rho", 0.0, math.inf, "rho > 0")] = fld(AS_DESIGNED, "'as designed', a list of qLTR weights rho > 0, or a table {start, stop, "
                          "num} (log spaced)")
    phi: Annotated[GridValues, _grid_check("phi", 0.0, math.inf, "phi > 0")] = fld(AS_DESIGNED, "'as designed', a list of boundary-layer widths phi > 0, or a table "
                          "{start, stop, num}")
    scenarios: tuple[Text, ...] | None = fld(None, "the names of the [[scenarios]] each run simulates (default all)",
                                             max_length=LIMITS["scenarios"])
    horizon: Num | None = fld(None, "the simulated time of every run in seconds, > 0 (default each scenario's "
                              "duration)", unit="s", gt=0)
    metric_start: Num = fld(0.0, "the time in seconds from which the metrics are scored, >= 0", unit="s", ge=0)
    metrics: Metrics = fld(DEFAULT_METRICS, "the per-run figures to keep, a list of: " + ", ".join(METRICS))
    chunk_size: Int = fld(256, f"runs per chunk of the store (one task each), 1 to {CAMPAIGN_LIMITS['chunk_size']}",
                          ge=1, le=CAMPAIGN_LIMITS["chunk_size"])
    max_chunk_memory_mb: Num = fld(1024.0, "the most memory one chunk's simulation may use in a worker (MB); a larger "
                                   "estimate is refused", unit="MB", gt=0)
    keep_series: Bool = fld(False, "also store each run's PES trajectory (large: runs x steps x 8 bytes)")

    def _problems(self) -> list:
        out = []
        if self.members == "nominal" and self.family is not None:
            out.append(note(("family",), "is not used with campaign.members = 'nominal'"))
        return out

    def values(self, key: str) -> tuple[float, ...] | None:
        """The grid of ``key`` ("alpha", "rho", "phi"), or None for ``"as designed"``."""
        v = getattr(self, key)
        if isinstance(v, RangeSpec):
            return v.values(log=key == "rho")
        return None if isinstance(v, str) else tuple(v)

    def seed_values(self) -> tuple[int, ...]:
        """The seeds (a count ``n`` is ``0 .. n - 1``)."""
        return tuple(range(self.seeds)) if isinstance(self.seeds, int) else tuple(self.seeds)


@section
class CampaignFile(Checked):
    """A file's ``[campaign]`` alone, for messages while the section is validated apart from the rest.

    Attributes
    ----------
    campaign : CampaignTable

    Examples
    --------
    >>> list(CampaignFile.__pydantic_fields__)
    ['campaign']
    """

    campaign: CampaignTable = fld(..., "the Monte Carlo campaign")


@dataclass(frozen=True, repr=False)
class CampaignSpec(Result):
    """A validated ``[campaign]`` with its family expanded (see the module docstring).

    Attributes
    ----------
    table : CampaignTable
        The section as written (validated).
    family : FamilySpec or None
        The members run beside (or instead of) the nominal plant.
    nominal : bool
        Whether the nominal plant is a member (named ``"nominal"``).
    scenarios : tuple of str
    seeds : tuple of int
    alpha, rho, phi : tuple of float or None
        None: "as designed".

    Examples
    --------
    >>> t = CampaignTable(seeds=3)
    >>> CampaignSpec(t, None, True, ("step",), t.seed_values(), None, None, None).n_members
    1
    """

    table: Any
    family: FamilySpec | None
    nominal: bool
    scenarios: tuple
    seeds: tuple
    alpha: tuple | None
    rho: tuple | None
    phi: tuple | None

    @property
    def n_members(self) -> int:
        """Plants simulated: the nominal one (if kept) and the family's members."""
        return int(self.nominal) + (len(self.family.members) if self.family is not None else 0)

    @property
    def shape(self) -> tuple[int, ...]:
        """Sizes of the axes member, seed, alpha, rho, phi, scenario."""
        return (self.n_members, len(self.seeds), len(self.alpha or (0,)), len(self.rho or (0,)),
                len(self.phi or (0,)), len(self.scenarios))

    @property
    def runs(self) -> int:
        """Number of runs (the product of :attr:`shape`)."""
        return math.prod(self.shape)

    def to_dict(self) -> dict:
        return {"members": self.n_members, "nominal": self.nominal, "seeds": len(self.seeds),
                "alpha": self.alpha, "rho": self.rho, "phi": self.phi, "scenarios": list(self.scenarios),
                "runs": self.runs, "metrics": list(self.table.metrics), "chunk_size": self.table.chunk_size}


def _duration_steps(s: Any, horizon: float | None, ts: float) -> int:
    return max(2, int(round((horizon if horizon is not None else s.duration) / ts)))


def check_campaign(table: CampaignTable, got: dict, scenario_names: list[str] | None,
                   file_family: FamilySpec | None) -> tuple[CampaignSpec | None, list[str]]:
    """Check ``[campaign]`` against the rest of the file (no numerics) and expand its family.

    Parameters
    ----------
    table : CampaignTable
        The validated section.
    got : dict
        Section name -> validated section, for the sections without problems (as
        :func:`dvsc.project.schema_checks.cross_checks` receives them).
    scenario_names : list of str or None
        The file's scenario names (None when ``[[scenarios]]`` has problems).
    file_family : FamilySpec or None
        The file's expanded ``[family]``.

    Returns
    -------
    (CampaignSpec or None, list of str)
        The campaign and no problems, or None and the problems (messages without the file name).

    Raises
    ------
    AttributeError
        ``got`` holds objects that are not validated sections.

    Examples
    --------
    >>> from dvsc.project.schema import parse_design, EXAMPLE_DOC
    >>> spec = parse_design(dict(EXAMPLE_DOC, scenarios=[{"name": "s", "kind": "step", "amplitude": 1.0,
    ...                                                   "duration": 0.01}]), "c.toml")
    >>> got = {"plant": spec.plant, "dvsc": spec.dvsc, "hyperplane": spec.hyperplane, "scenarios": spec.scenarios}
    >>> c, problems = check_campaign(CampaignTable(seeds=2, alpha=(-0.5, -0.7)), got, ["s"], None)
    >>> c.shape, problems
    ((1, 2, 2, 1, 1, 1), [])
    >>> check_campaign(CampaignTable(scenarios=("stp",)), got, ["s"], None)[1]
    ["campaign.scenarios = ['stp']: expected names of [[scenarios]]; 'stp' is not one (did you mean 's'?); scenarios are: s"]
    """
    problems: list[str] = []
    plant, hyper, dv = got.get("plant"), got.get("hyperplane"), got.get("dvsc")
    names = scenario_names
    chosen: tuple = ()
    if names is not None:
        chosen = table.scenarios if table.scenarios is not None else tuple(names)
        for x in chosen:
            if x not in names:
                problems.append(f"campaign.scenarios = {list(chosen)!r}: expected names of [[scenarios]]; {x!r} is not "
                                f"one{near(x, names)}; scenarios are: {', '.join(names) or 'none'}")
                break
        if not chosen:
            problems.append("campaign.scenarios: nothing to simulate: the file has no [[scenarios]] (add one, e.g. "
                            "kind = \"track-following\" or \"step\", or list them in campaign.scenarios)")
        if table.keep_series and table.horizon is None:
            problems.append("campaign.keep_series = true: the stored trajectories need one length: give "
                            "campaign.horizon")
        if len(set(chosen)) != len(chosen):
            problems.append(f"campaign.scenarios = {list(chosen)!r}: expected each scenario once")
    if hyper is not None and table.values("rho") is not None and hyper.method != "qltr":
        problems.append(f"campaign.rho: a rho grid needs hyperplane.method = 'qltr' (this file's is {hyper.method!r}); "
                        "use 'as designed'")
    if dv is not None:
        for key in ("alpha", "phi"):
            if table.values(key) is not None and getattr(dv, key, None) is None:
                problems.append(f"campaign.{key}: a grid of {key} needs dvsc.{key} among the three given DVSC values "
                                f"(given: {', '.join(dv.given)}); the others are kept and the rest re-solved")
    family = None
    if table.members != "nominal":
        if table.family is not None:
            family, fam = expand_family(table.family, plant, names)
            problems += [f"campaign.{k}{' ' if m.startswith('=') else ': '}{m}" for k, m in fam]
        else:
            family = file_family
            if family is None and table.members == "family" and "family" not in got:
                problems.append("campaign.members = 'family': the file has no [family]; give one, or "
                                "[campaign.family], or members = 'both' / 'nominal'")
    if problems:
        return None, problems
    spec = CampaignSpec(table, family, table.members != "family", tuple(chosen), table.seed_values(),
                        table.values("alpha"), table.values("rho"), table.values("phi"))
    if spec.n_members == 0:
        return None, ["campaign.members = 'family': the family has no members"]
    if spec.runs > CAMPAIGN_LIMITS["runs"]:
        dims = " x ".join(f"{n} {k}" for n, k in zip(spec.shape, ("members", "seeds", "alpha", "rho", "phi",
                                                                   "scenarios")))
        return None, [f"campaign: {dims} = {spec.runs:.3g} runs; at most {CAMPAIGN_LIMITS['runs']:.0e} (the store "
                      f"alone would take ~{spec.runs * len(table.metrics) * 8 / 1e9:.3g} GB)"]
    if plant is not None and "scenarios" in got:
        for s in got["scenarios"]:
            if s.name in chosen:
                n = _duration_steps(s, table.horizon, plant.ts)
                if n > CAMPAIGN_LIMITS["steps"]:
                    return None, [f"campaign: scenario {s.name!r} runs {n:.3g} steps of plant.ts = {plant.ts:g} s; at "
                                  f"most {CAMPAIGN_LIMITS['steps']:.0e} steps per run (a shorter campaign.horizon)"]
                if table.metric_start >= n * plant.ts:
                    return None, [f"campaign.metric_start = {table.metric_start!r}: expected a time before the end of "
                                  f"scenario {s.name!r} ({n * plant.ts:g} s)"]
    return spec, []
