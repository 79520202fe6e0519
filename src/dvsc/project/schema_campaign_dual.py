"""``[campaign]`` of a two-actuator (dual-stage) design file: Monte Carlo over members x seeds x controllers.

The campaign of a dual-stage file (:mod:`dvsc.project.schema_dual`) runs the stroke-limited
track following of ``dvsc simulate`` (:func:`dvsc.pipeline.dual_sim.simulate_dual`) for the
design ``dvsc design`` chooses (the dual-stage DVSC and the decoupled baseline), over the axes

* ``member``: the nominal plant and / or the members of the file's ``[family]``
  (``members = "both" | "family" | "nominal"``);
* ``seed``: disturbance realizations, ``seeds = 8`` (0..7) or a list of integers; every run's
  random numbers derive from ``(campaign.seed, seed)`` (counter-based), so a seed gives the
  same realization to every member and to both controllers (common random numbers);
* ``controller``: ``controllers = ["dvsc", "baseline"]`` (default both).

There is no design grid (the design is the one chosen by the searches of ``[dvsc]`` and
``[baseline]``) and no ``[[scenarios]]``: each run is ``pes.transient_steps`` unscored steps then
the scored ones (``campaign.horizon`` seconds, default ``pes.simulate_steps``). The metrics are
those of :data:`DUAL_METRICS`. Checked here (no numerics): types, ranges, choices and unknown keys
(key-path messages like every other section), then, against the rest of the file
(:func:`check_dual_campaign`), the family, the number of runs and the steps of one run.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Annotated, Any, Literal

from pydantic import BeforeValidator

from .._result import Result
from .schema_base import Checked, Int, Num, fld, section
from .schema_campaign import CAMPAIGN_LIMITS, _seeds
from .schema_messages import near

__all__ = ["DUAL_METRICS", "DUAL_DEFAULT_METRICS", "CONTROLLER_KEYS", "DualCampaignTable", "DualCampaignSpec",
           "check_dual_campaign"]

#: The per-run figures a dual-stage campaign can keep, and what each is.
DUAL_METRICS = {
    "three_sigma_pes": "3 standard deviations of the measured position error (PES) over the scored steps",
    "fraction_at_limit": "fraction of the scored steps with the PZT end stop or its command limit active",
    "worst_excursion": "largest |PZT displacement| the linear model asked for, over the stroke",
    "peak_u_vcm": "largest |u| of the VCM (its input unit)",
    "peak_u_pzt": "largest |u| of the PZT (its input unit)",
    "stable": "the run stayed finite and the linear loop (the DVSC inside its layers) is stable",
    "pzt_three_sigma": "3 standard deviations of the PZT displacement",
    "fraction_outside": "DVSC: fraction of the scored steps with a sliding variable outside its layer (NaN: baseline)",
}
#: The metrics kept when ``campaign.metrics`` is not given (issue 17).
DUAL_DEFAULT_METRICS = ("three_sigma_pes", "fraction_at_limit", "worst_excursion", "peak_u_vcm", "peak_u_pzt",
                        "stable")
#: ``campaign.controllers`` values -> the controllers' names in the design tables.
CONTROLLER_KEYS = {"dvsc": "dual-stage DVSC", "baseline": "dual-stage baseline"}


def _names(options: dict, what: str):
    """A validator of a non-empty list of distinct names among ``options``."""

    def check(v: Any) -> tuple[str, ...]:
        from .schema_base import _fail  # the schema package's field error (as schema_campaign)

        if not isinstance(v, (list, tuple)) or not v or not all(isinstance(x, str) for x in v):
            raise _fail(" (a non-empty list of names)")
        for x in v:
            if x not in options:
                raise _fail(f" ({x!r} is not one{near(x, list(options))})")
        if len(set(v)) != len(v):
            raise _fail(f" (each {what} once)")
        return tuple(v)

    return BeforeValidator(check)


@section
class DualCampaignTable(Checked):
    """``[campaign]`` of a two-actuator file: members x seeds x controllers, the metrics, how the work is cut.

    Attributes
    ----------
    members, seeds, seed, controllers, horizon, metrics, chunk_size, max_chunk_memory_mb
        The keys (each field's description says what it expects).

    Examples
    --------
    >>> t = DualCampaignTable(seeds=3, controllers=["baseline"])
    >>> t.seed_values(), t.controllers, t.metrics[0]
    ((0, 1, 2), ('baseline',), 'three_sigma_pes')
    """

    members: Literal["both", "family", "nominal"] = fld(
        "both", "which plants: 'both' (the nominal plant and the [family] members), 'family' (the members only) or "
        "'nominal'")
    seeds: Annotated[Any, BeforeValidator(_seeds)] = fld(
        4, "the disturbance realizations: a count (seeds 0, 1, ...) or a list of distinct integers >= 0")
    seed: Int = fld(0, "the campaign's base seed, an integer >= 0 (every run's random numbers derive from it and the "
                    "run's seed)", ge=0)
    controllers: Annotated[tuple[str, ...], _names(CONTROLLER_KEYS, "controller")] = fld(
        tuple(CONTROLLER_KEYS), "the controllers to run, a list of: " + ", ".join(CONTROLLER_KEYS))
    horizon: Num | None = fld(None, "the scored time of every run in seconds, > 0 (default pes.simulate_steps steps; "
                              "pes.transient_steps unscored steps run first)", unit="s", gt=0)
    metrics: Annotated[tuple[str, ...], _names(DUAL_METRICS, "metric")] = fld(
        DUAL_DEFAULT_METRICS, "the per-run figures to keep, a list of: " + ", ".join(DUAL_METRICS))
    chunk_size: Int = fld(16, f"runs per chunk of the store (one task each), 1 to {CAMPAIGN_LIMITS['chunk_size']}",
                          ge=1, le=CAMPAIGN_LIMITS["chunk_size"])
    max_chunk_memory_mb: Num = fld(1024.0, "the most memory one chunk's simulation may use in a worker (MB); a "
                                   "larger estimate is refused", unit="MB", gt=0)

    def seed_values(self) -> tuple[int, ...]:
        """The seeds (a count ``n`` is ``0 .. n - 1``)."""
        return tuple(range(self.seeds)) if isinstance(self.seeds, int) else tuple(self.seeds)


@dataclass(frozen=True, repr=False)
class DualCampaignSpec(Result):
    """A validated two-actuator ``[campaign]`` (module docstring).

    Attributes
    ----------
    table : DualCampaignTable
    nominal, family : bool
        Whether the nominal plant / the ``[family]`` members are members of the campaign.
    seeds : tuple of int
    controllers : tuple of str
        Keys of :data:`CONTROLLER_KEYS`.
    n_members : int
    n_steps, transient_steps : int
        Scored and unscored steps of every run.

    Examples
    --------
    >>> t = DualCampaignTable(seeds=2)
    >>> DualCampaignSpec(t, True, False, (0, 1), ("dvsc", "baseline"), 1, 256, 64).shape
    (1, 2, 2)
    """

    table: Any
    nominal: bool
    family: bool
    seeds: tuple
    controllers: tuple
    n_members: int
    n_steps: int
    transient_steps: int

    @property
    def shape(self) -> tuple[int, int, int]:
        """Sizes of the axes member, seed, controller."""
        return (self.n_members, len(self.seeds), len(self.controllers))

    @property
    def runs(self) -> int:
        """Number of runs."""
        return math.prod(self.shape)

    def to_dict(self) -> dict:
        return {"members": self.n_members, "nominal": self.nominal, "seeds": len(self.seeds),
                "controllers": list(self.controllers), "runs": self.runs, "steps": self.n_steps,
                "transient_steps": self.transient_steps, "metrics": list(self.table.metrics),
                "chunk_size": self.table.chunk_size}


def check_dual_campaign(table: DualCampaignTable, got: dict) -> tuple[DualCampaignSpec | None, list[str]]:
    """Check a two-actuator ``[campaign]`` against the rest of the file (no numerics).

    Parameters
    ----------
    table : DualCampaignTable
    got : dict
        Section name -> validated section of the file (``dual_stage``, ``family``, ``pes``: those
        without problems).

    Returns
    -------
    (DualCampaignSpec or None, list of str)
        The campaign and no problems, or None and the problems (messages without the file name).

    Raises
    ------
    AttributeError
        ``got`` holds objects that are not validated sections.

    Examples
    --------
    >>> from dvsc.project.schema_dual import EXAMPLE_DUAL, parse_dual_design
    >>> s = parse_dual_design(EXAMPLE_DUAL, "d.toml")
    >>> got = {"dual_stage": s.dual_stage, "family": s.family, "pes": s.pes}
    >>> check_dual_campaign(DualCampaignTable(seeds=2, horizon=0.01), got)[0].shape
    (1, 2, 2)
    >>> check_dual_campaign(DualCampaignTable(members="family"), got)[1]
    ["campaign.members = 'family': the file has no [family]; give one, or members = 'both' / 'nominal'"]
    """
    problems: list[str] = []
    ds, pes = got.get("dual_stage"), got.get("pes")
    fam = got.get("family")
    if table.members == "family" and fam is None and "family" in got:
        problems.append("campaign.members = 'family': the file has no [family]; give one, or members = 'both' / "
                        "'nominal'")
    if problems or ds is None or pes is None:
        return None, problems
    n_fam = 0 if (fam is None or table.members == "nominal") else len(fam.temperatures) * len(fam.pzt_gain)
    n = pes.simulate_steps if table.horizon is None else max(2, int(round(table.horizon / ds.ts)))
    if n < 2:
        return None, [f"campaign: pes.simulate_steps = {n}: nothing to score; give campaign.horizon (s) or "
                      "pes.simulate_steps"]
    spec = DualCampaignSpec(table, table.members != "family", n_fam > 0, table.seed_values(), table.controllers,
                            int(table.members != "family") + n_fam, int(n), int(pes.transient_steps))
    if spec.runs > CAMPAIGN_LIMITS["runs"]:
        return None, [f"campaign: {' x '.join(map(str, spec.shape))} (members x seeds x controllers) = "
                      f"{spec.runs:.3g} runs; at most {CAMPAIGN_LIMITS['runs']:.0e}"]
    if n + spec.transient_steps > CAMPAIGN_LIMITS["steps"]:
        return None, [f"campaign.horizon: {n + spec.transient_steps:.3g} steps of dual_stage.ts = {ds.ts:g} s per run; "
                      f"at most {CAMPAIGN_LIMITS['steps']:.0e} (a shorter campaign.horizon)"]
    return spec, []
