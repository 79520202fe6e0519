"""Two-actuator (dual-stage) design files (issue 17): TOML in, a validated :class:`DualDesignSpec` out.

A design file with a ``[dual_stage]`` table describes a drive with two actuators moving one head
(a voice-coil motor and a piezoelectric microactuator) and is designed by the multi-input DVSC
of :mod:`dvsc.pipeline.dual_design` beside the decoupled dual-stage baseline. Its sections:

* ``[dual_stage]``: the sample time, the output unit and the two actuators
  ``[dual_stage.vcm]`` / ``[dual_stage.pzt]``, each a sum of modes (``modes``: ``{gain,
  frequency_hz, damping}``) with its own ``gain``, ``input_delay`` (a fraction of a sample) and
  ``input_unit``; the PZT has its ``stroke`` (the end stop: ``|PZT displacement| <= stroke``, output
  units) and no rigid-body mode;
* ``[dvsc]``: the multi-input DVSC's search (target crossover, the PZT's target noise and input
  weight, ``rho``, the alpha pairs), its controller blocks (mode notches, the PZT integrator), the
  boundary layers, the floors and ``stroke_fraction`` (the design keeps the PZT displacement's
  3-sigma below this fraction of the stroke);
* ``[baseline]``: the decoupled dual-stage baseline (``kind = "decoupled"``, its crossover grid);
* ``[family]``: temperature corners (a factor on every mode frequency and one on every damping, of
  both actuators) times PZT gain factors;
* ``[[disturbances]]``, ``[pes]``, ``[meta]``, ``[frequency]`` as in one-actuator files
  (:mod:`dvsc.project.schema_servo`); the force noise acts on the VCM;
* ``[sweep]``: a grid of target crossover x PZT weight (``dvsc sweep``);
* ``[campaign]``: a Monte Carlo campaign over members x disturbance seeds x the two controllers
  (``dvsc campaign``; :mod:`dvsc.project.schema_campaign_dual`).

:func:`parse_dual_design` collects every problem (key path, value, what was expected) before
raising one :class:`~dvsc.errors.DesignFileError`, as :func:`dvsc.project.schema.parse_design`
does for one-actuator files; :func:`is_dual` tells the two apart (``parse_design`` hands a dual file
here). Nothing here imports the numerics.
"""

from __future__ import annotations

import math
import typing
from dataclasses import dataclass, field
from pathlib import Path
from typing import Annotated, Any, Literal

from pydantic import BeforeValidator, Field, TypeAdapter

from .._result import Result
from ..errors import DesignFileError
from .schema import MetaSpec
from .schema_base import LIMITS, Bool, Checked, Num, Text, bad, fld, note, section, vector
from .schema_campaign_dual import DualCampaignTable, check_dual_campaign
from .schema_family import RangeSpec, Values
from .schema_loop import FrequencySpec
from .schema_messages import unknown_key, validate_sections
from .schema_plant import ModeSpec
from .schema_servo import Disturbances, PesSpec

__all__ = ["DUAL_KEY", "is_dual", "ActuatorSpec", "PztSpec", "DualStageTable", "DualDvscSpec", "DualBaselineSpec",
           "TemperatureSpec", "DualFamilySpec", "DualSweepSpec", "DualDesignFile", "DualDesignSpec",
           "parse_dual_design", "SINGLE_ONLY", "refusal"]

#: The top-level table that makes a design file a two-actuator one.
DUAL_KEY = "dual_stage"
#: Sections of one-actuator files that a two-actuator file does not use, and why.
SINGLE_ONLY = {
    "plant": "the actuators are [dual_stage.vcm] and [dual_stage.pzt]",
    "target": "the target filter is designed from [dvsc] (crossover_hz, pzt_noise)",
    "hyperplane": "the hyperplanes are designed from [dvsc] (rho, pzt_weight, alphas)",
    "observer": "the observer is the target filter's (prediction form)",
    "scenarios": "dvsc simulate runs the stroke-limited track following of [pes]",
    "blocks": "the DVSC's blocks are [dvsc] notch_depth_db and integrator_hz",
    "rules": "the design rules of [rules] are for one actuator; [dvsc] layer_sigmas sets the layers",
    "optimize": "[dvsc] is already a search",
}
#: Divisors of the sample rate of the baseline's default crossover grids (VCM, PZT).
BASE_VCM, BASE_PZT = (60, 45, 35, 28), (20, 15, 12, 10)
#: Documented defaults of the temperature corners: (name, factor on every mode frequency, on every damping).
DEFAULT_TEMPERATURES = (("cold", 1.03, 0.8), ("room", 1.0, 1.0), ("hot", 0.97, 1.25))


def is_dual(doc: Any) -> bool:
    """Whether a parsed TOML document is a two-actuator design file (it has a ``[dual_stage]`` table).

    Parameters
    ----------
    doc : object
        The parsed TOML.

    Returns
    -------
    bool

    Examples
    --------
    >>> is_dual({"dual_stage": {}}), is_dual({"plant": {}}), is_dual([])
    (True, False, False)
    """
    return isinstance(doc, dict) and DUAL_KEY in doc


def refusal(path: str, what: str) -> DesignFileError:
    """The one-line refusal of a tool that handles one actuator only, naming what it does not support.

    Parameters
    ----------
    path : str
        The design file.
    what : str
        The tool (``"the one-actuator parser"``, ``"this command"``).

    Returns
    -------
    DesignFileError

    Examples
    --------
    >>> refusal("d.toml", "this command").problems[0][:60]
    'd.toml: dual_stage: a two-actuator (dual-stage) design file;'
    """
    return DesignFileError(path, [f"{path}: {DUAL_KEY}: a two-actuator (dual-stage) design file; {what} handles one "
                                  "actuator only (two actuators: dvsc check, design, simulate, sweep, tune, campaign "
                                  "and export; in Python dvsc.tune.DualTuneSession for the tuner)"])


_Alpha = Annotated[float, Field(strict=True, gt=-1.0, lt=0.0, allow_inf_nan=False)]


@section
class ActuatorSpec(Checked):
    """``[dual_stage.vcm]`` (and the base of the PZT's): a sum of modes with its gain, delay and input unit."""

    modes: tuple[ModeSpec, ...] = fld(..., "a list of modes, each a table {gain, frequency_hz, damping} (frequency_hz "
                                      "= 0: a rigid-body mode gain / s^2)", min_length=1, max_length=LIMITS["modes"])
    gain: Num = fld(1.0, "a factor on every mode's gain (a number, not 0)")
    input_delay: Num = fld(0.0, "the input delay as a fraction of one sample, 0 <= input_delay < 1", unit="samples",
                           ge=0, lt=1)
    input_unit: Text | None = fld(None, "a unit name for the input, e.g. 'A' (default 'A' for the VCM, 'V' for the PZT)")

    def _problems(self) -> list:
        if self.gain == 0.0:
            return [bad(("gain",), 0.0, "a gain that is not 0")]
        return []


@section
class PztSpec(ActuatorSpec):
    """``[dual_stage.pzt]``: the microactuator, with its stroke (the end stop of its displacement)."""

    stroke: Num = fld(..., "the stroke limit |PZT displacement| <= stroke in output units, > 0", unit="output unit",
                      gt=0)

    def _problems(self) -> list:
        out = super()._problems()
        for i, m in enumerate(self.modes):
            if m.frequency_hz == 0:
                out.append(note(("modes", i, "frequency_hz"), "= 0: a microactuator has a finite static gain (its "
                                "stroke maps to a voltage); give its modes with frequencies > 0"))
        return out


@section
class DualStageTable(Checked):
    """``[dual_stage]``: two actuators on one measured head position (module docstring)."""

    ts: Num = fld(..., "the sampling time in seconds, a number > 0 (20-40 us for a drive)", unit="s", gt=0)
    output_unit: Text | None = fld(None, "a unit name for the head position, e.g. 'um'")
    vcm: ActuatorSpec = fld(..., "the voice-coil motor: a table [dual_stage.vcm] with its modes")
    pzt: PztSpec = fld(..., "the microactuator: a table [dual_stage.pzt] with its modes and stroke")


def _values(v: Any, log: bool) -> tuple[float, ...]:
    return v.values(log=log) if isinstance(v, RangeSpec) else tuple(v)


def _count(v: Any) -> int:
    return v.num if isinstance(v, RangeSpec) else len(v)


def _positive_values(key: str, v: Any) -> list:
    vals = _values(v, log=True) if not isinstance(v, RangeSpec) or (v.start > 0 and v.stop > 0) else (-1.0,)
    if any(x <= 0 for x in vals):
        shown = list(v) if not isinstance(v, RangeSpec) else {"start": v.start, "stop": v.stop, "num": v.num}
        return [bad((key,), shown, "values > 0 (a list, or a table {start, stop, num}, log spaced)")]
    return []


def _alpha_pairs(v: Any) -> tuple:
    if isinstance(v, (list, tuple)) and len(v) == 2 and all(isinstance(x, (int, float)) and not isinstance(x, bool)
                                                            for x in v):
        return (tuple(v),)  # one pair given bare
    return v


def _one_or_list(v: Any) -> Any:
    return (v,) if isinstance(v, str) else v


@section
class DualDvscSpec(Checked):
    """``[dvsc]``: the multi-input DVSC of a two-actuator file, a search over its grid (module docstring)."""

    crossover_hz: Values = fld(..., "target crossover(s) in Hz below the Nyquist frequency: a list, or a table "
                               "{start, stop, num} (log spaced)", unit="Hz")
    pzt_noise: Values = fld((1.0,), "the PZT's process noise in the target relative to the VCM's, in output terms "
                            "at the crossover (1: equal), values > 0")
    pzt_weight: Values = fld((0.1,), "the PZT's input weight relative to the VCM's, in output terms at the "
                             "crossover (< 1: the PZT is cheaper and takes the high frequencies), values > 0")
    rho: Values = fld((1e6,), "qLTR weights rho > 0 (Qd = rho C'C on the head position)")
    alphas: Annotated[tuple[tuple[_Alpha, _Alpha], ...], BeforeValidator(_alpha_pairs),
                      Field(min_length=1, max_length=LIMITS["vector"])] = fld(
        ((-0.5, -0.6),), "preset sliding eigenvalues [alpha_vcm, alpha_pzt] in (-1, 0), or a list of such pairs")
    weights: Literal["relative", "absolute"] = fld("relative", "pzt_noise and pzt_weight in output terms ('relative', "
                                                   "units-invariant) or as ratios of the input units ('absolute')")
    layer_sigmas: Annotated[float, Field(strict=True, gt=0.0, le=10.0, allow_inf_nan=False)] = fld(
        4.0, "boundary layer of each channel in standard deviations of its sliding variable, 0 < x <= 10")
    switching: Literal["sat", "sgn", "unit"] = fld("sat", "the switching law per channel: 'sat' (boundary layer), "
                                                   "'sgn' or 'unit' (the unit vector)")
    notches: Bool = fld(True, "fixed notches on every flexible mode of both actuators in the DVSC controller")
    notch_depth_db: Num = fld(20.0, "their depth in dB, > 3.0103", unit="dB", gt=3.0103)
    integrator: Bool = fld(True, "a leaky integrator on the PZT channel of the DVSC controller (the target can then "
                           "cross over on the PZT)")
    integrator_hz: Num = fld(50.0, "its corner in Hz, > 0 and below the Nyquist frequency", unit="Hz", gt=0)
    stroke_fraction: Num = fld(0.5, "the largest 3-sigma PZT displacement over the stroke a design may have, > 0 (for "
                               "the DVSC and the baseline)", gt=0)
    gain_margin_db: Num = fld(6.0, "gain-margin floor of the loop broken at the sensor", unit="dB")
    phase_margin_deg: Num = fld(30.0, "phase-margin floor of the loop broken at the sensor", unit="deg")
    peak_sensitivity_db: Num = fld(6.0, "peak |S| ceiling", unit="dB")
    relax: Bool = fld(True, "when no grid point meets the floors on every family member: choose among those stable "
                      "on every member, then on the nominal plant alone, and say so (false: an error)")
    observer: Annotated[tuple[Literal["prediction", "current"], ...], BeforeValidator(_one_or_list),
                        Field(min_length=1, max_length=2)] = fld(
        ("prediction",), "the DVSC's observer: 'prediction' (the law on x_hat(k|k-1)), 'current' (on x_hat(k|k): the "
        "measurement acts in its own sample), or a list of both to search")

    def _problems(self) -> list:
        out = []
        for k in ("pzt_noise", "pzt_weight", "rho"):
            out += _positive_values(k, getattr(self, k))
        if isinstance(self.crossover_hz, RangeSpec) or self.crossover_hz:
            out += _positive_values("crossover_hz", self.crossover_hz)
        n = math.prod(_count(getattr(self, k)) for k in ("crossover_hz", "pzt_noise", "pzt_weight", "rho")) \
            * len(self.alphas) * len(self.observer)
        if n > LIMITS["sweep"]:
            out.append(note((), f"the grid has {n} designs (crossover_hz x pzt_noise x pzt_weight x rho x alphas x "
                            f"observer); at most {LIMITS['sweep']}"))
        return out

    def grid(self) -> dict:
        """The grid values (built only here, after the sizes were checked)."""
        return {"crossovers_hz": _values(self.crossover_hz, True), "pzt_noises": _values(self.pzt_noise, True),
                "pzt_weights": _values(self.pzt_weight, True), "rhos": _values(self.rho, True),
                "alphas": tuple(tuple(float(a) for a in p) for p in self.alphas),
                "observers": tuple(dict.fromkeys(self.observer))}


@section
class DualBaselineSpec(Checked):
    """``[baseline]``: the decoupled dual-stage baseline (PZT integral law + VCM PID fed the PZT's estimate)."""

    kind: Literal["decoupled"] = fld("decoupled", "'decoupled': a PZT loop and a VCM loop fed the PZT's estimated "
                                     "displacement, each with automatic notches")
    vcm_crossover_hz: Values | None = fld(None, "VCM-loop crossovers in Hz to search (default fs/60, fs/45, fs/35, "
                                          "fs/28)", unit="Hz")
    pzt_crossover_hz: Values | None = fld(None, "PZT-loop crossovers in Hz to search, at least twice a VCM one "
                                          "(default fs/20, fs/15, fs/12, fs/10)", unit="Hz")
    vcm_phase_margin_deg: Num = fld(40.0, "phase margin of the VCM loop alone, in (0, 90)", unit="deg", gt=0, lt=90)
    notch_margin_db: Num = fld(8.0, "a mode's loop peak above crossover is notched this far below 0 dB, > 0",
                               unit="dB", gt=0)

    def _problems(self) -> list:
        out = []
        for k in ("vcm_crossover_hz", "pzt_crossover_hz"):
            v = getattr(self, k)
            if v is not None:
                out += _positive_values(k, v)
        if out or self.vcm_crossover_hz is None or self.pzt_crossover_hz is None:
            return out
        a, b = _values(self.vcm_crossover_hz, True), _values(self.pzt_crossover_hz, True)
        if not any(y >= 2 * x for x in a for y in b):
            out.append(note(("pzt_crossover_hz",), "no PZT crossover is at least twice a VCM crossover (the PZT loop "
                            "must cross over well above the VCM loop)"))
        return out


@section
class TemperatureSpec(Checked):
    """One temperature corner of ``[family]``: factors on every mode frequency and damping of both actuators."""

    name: Text = fld(..., "a name for tables (unique)")
    frequency: Num = fld(1.0, "the factor on every mode frequency, > 0", gt=0)
    damping: Num = fld(1.0, "the factor on every damping, > 0", gt=0)


@section
class DualFamilySpec(Checked):
    """``[family]``: temperature corners x PZT gain factors (each corner with each gain)."""

    temperatures: Annotated[tuple[TemperatureSpec, ...], Field(min_length=1, max_length=LIMITS["members"])] = fld(
        tuple(TemperatureSpec(name=n, frequency=f, damping=z) for n, f, z in DEFAULT_TEMPERATURES),
        "a list of tables {name, frequency, damping} (default cold 1.03/0.8, room, hot 0.97/1.25)")
    pzt_gain: vector(LIMITS["members"]) = fld((0.95, 1.0, 1.05), "factors > 0 on the PZT's gain (default 0.95, 1, "
                                              "1.05)")

    def _problems(self) -> list:
        out = []
        names = [t.name for t in self.temperatures]
        for n in sorted({x for x in names if names.count(x) > 1}):
            out.append(note(("temperatures",), f"the name {n!r} is used twice; corner names must be unique"))
        if any(g <= 0 for g in self.pzt_gain):
            out.append(bad(("pzt_gain",), list(self.pzt_gain), "factors > 0"))
        if len(set(self.pzt_gain)) < len(self.pzt_gain):
            out.append(note(("pzt_gain",), "a factor is given twice"))
        k = len(self.temperatures) * len(self.pzt_gain)
        if k > LIMITS["members"]:
            out.append(note((), f"{k} members; at most {LIMITS['members']}"))
        return out

    def corners(self) -> tuple:
        """``(name, frequency factor, damping factor)`` per temperature."""
        return tuple((t.name, t.frequency, t.damping) for t in self.temperatures)


@section
class DualSweepSpec(Checked):
    """``[sweep]``: the dual-stage DVSC over target crossover x PZT weight (the other values: the [dvsc] choice)."""

    crossover_hz: Values = fld(..., "target crossovers in Hz below the Nyquist frequency: a list or {start, stop, num}",
                               unit="Hz")
    pzt_weight: Values = fld((0.1,), "relative PZT input weights > 0: a list or {start, stop, num} (log spaced)")

    def _problems(self) -> list:
        out = _positive_values("crossover_hz", self.crossover_hz) + _positive_values("pzt_weight", self.pzt_weight)
        n = _count(self.crossover_hz) * _count(self.pzt_weight)
        if n > LIMITS["sweep"]:
            out.append(note((), f"{n} designs; at most {LIMITS['sweep']}"))
        return out


@section
class DualDesignFile(Checked):
    """The declaration of a two-actuator design file: one field per TOML section (module docstring).

    Examples
    --------
    >>> list(DualDesignFile.__pydantic_fields__)[:4]
    ['meta', 'dual_stage', 'dvsc', 'baseline']
    """

    meta: MetaSpec = fld(MetaSpec, "the design's name and description", factory=True)
    dual_stage: DualStageTable = fld(..., "the two actuators and the sample time")
    dvsc: DualDvscSpec = fld(..., "the multi-input DVSC search")
    baseline: DualBaselineSpec = fld(DualBaselineSpec, "the decoupled dual-stage baseline", factory=True)
    family: DualFamilySpec | None = fld(None, "temperature corners x PZT gain factors")
    disturbances: Disturbances = fld(..., "an array of tables [[disturbances]]: the drive's disturbances (rro, nrro, "
                                     "psd, sensor, force) for the PES")
    pes: PesSpec = fld(PesSpec, "how the PES is scored and the stroke-limited run", factory=True)
    frequency: FrequencySpec = fld(FrequencySpec, "the frequency grid of the drawings", factory=True)
    sweep: DualSweepSpec | None = fld(None, "a target crossover x PZT weight grid (dvsc sweep)")
    campaign: DualCampaignTable | None = fld(None, "a Monte Carlo campaign over members x seeds x controllers "
                                             "(dvsc campaign)")


@dataclass(frozen=True, repr=False)
class DualDesignSpec(Result):
    """A validated two-actuator design file.

    Attributes
    ----------
    path, name, description : str
    dual_stage, dvsc, baseline, disturbances, pes, frequency
        The sections.
    family : DualFamilySpec or None
    sweep : DualSweepSpec or None
    campaign : DualCampaignSpec or None
        The validated ``[campaign]``.
    source : dict
        The parsed TOML.

    Examples
    --------
    >>> s = parse_dual_design(EXAMPLE_DUAL, "d.toml")
    >>> s.name, s.kind, s.dual_stage.pzt.stroke, s.dvsc.grid()["crossovers_hz"]
    ('d', 'dual-stage', 0.1, (2000.0,))
    """

    path: str
    name: str
    description: str
    dual_stage: Any
    dvsc: Any
    baseline: Any
    family: Any
    disturbances: tuple
    pes: Any
    frequency: Any
    sweep: Any = None
    source: dict = field(default_factory=dict, metadata={"json": False})
    campaign: Any = None

    kind = "dual-stage"

    def to_dict(self) -> dict:
        """The file's path, name, kind and parsed content."""
        return {"path": self.path, "name": self.name, "kind": self.kind, "source": self.source}


#: A small valid two-actuator file, for the examples in docstrings.
EXAMPLE_DUAL: dict = {
    "dual_stage": {"ts": 25e-6, "vcm": {"modes": [{"gain": 1e9, "frequency_hz": 0.0}]},
                   "pzt": {"stroke": 0.1, "modes": [{"gain": 3.2e8, "frequency_hz": 2e4, "damping": 0.03}]}},
    "dvsc": {"crossover_hz": [2000.0]},
    "disturbances": [{"kind": "sensor", "std": 0.001}, {"kind": "force", "std": 1e-4}],
}

_ADAPTERS: dict[str, TypeAdapter] = {}


def _sections() -> dict[str, Any]:
    hints = typing.get_type_hints(DualDesignFile, include_extras=True)
    return {name: hints[name] for name in DualDesignFile.__pydantic_fields__}


def _nyquist_problems(got: dict) -> list[str]:
    ds = got.get("dual_stage")
    if ds is None:
        return []
    nyq = 0.5 / ds.ts
    out = []
    checks = [("dvsc.crossover_hz", getattr(got.get("dvsc"), "crossover_hz", None)),
              ("baseline.vcm_crossover_hz", getattr(got.get("baseline"), "vcm_crossover_hz", None)),
              ("baseline.pzt_crossover_hz", getattr(got.get("baseline"), "pzt_crossover_hz", None)),
              ("sweep.crossover_hz", getattr(got.get("sweep"), "crossover_hz", None))]
    for key, v in checks:
        if v is None:
            continue
        vals = _values(v, True)
        if any(x >= nyq for x in vals):
            out.append(f"{key} = {list(vals) if len(vals) < 8 else '...'}: expected crossovers below the Nyquist "
                       f"frequency {nyq:g} Hz (dual_stage.ts = {ds.ts:g} s)")
    b = got.get("baseline")
    if b is not None and not any("baseline" in x for x in out):
        fs = 1.0 / ds.ts  # the defaults of dvsc.pipeline.dual_search.search_dual_baseline
        a = _values(b.vcm_crossover_hz, True) if b.vcm_crossover_hz is not None else tuple(fs / k for k in BASE_VCM)
        c = _values(b.pzt_crossover_hz, True) if b.pzt_crossover_hz is not None else tuple(fs / k for k in BASE_PZT)
        if (b.vcm_crossover_hz is None or b.pzt_crossover_hz is None) and not any(y >= 2 * x for x in a for y in c):
            out.append("baseline: no PZT crossover is at least twice a VCM crossover (with the default grid "
                       f"{'vcm' if b.vcm_crossover_hz is None else 'pzt'}_crossover_hz = fs / "
                       f"{BASE_VCM if b.vcm_crossover_hz is None else BASE_PZT}); give both grids")
    d = got.get("dvsc")
    if d is not None and d.integrator and d.integrator_hz >= nyq:
        out.append(f"dvsc.integrator_hz = {d.integrator_hz:g}: expected a corner below the Nyquist frequency {nyq:g} Hz")
    return out


def _disturbance_problems(items: tuple) -> list[str]:
    out = []
    for i, d in enumerate(items):
        if d.kind == "samples":
            out.append(f"disturbances[{i}] (samples): sample files are not supported with two actuators yet; give the "
                       "disturbance as a model (rro, nrro, psd, sensor, force)")
    if items and not any(d.kind != "rro" for d in items):
        out.append("disturbances: only RRO is given; the boundary layers and the PES need a random disturbance (nrro, "
                   "psd, sensor or force)")
    return out


def parse_dual_design(doc: dict, path: str = "<design>") -> DualDesignSpec:
    """Validate a parsed two-actuator design file; raise one DesignFileError listing every problem.

    Parameters
    ----------
    doc : dict
        The parsed TOML (with a ``[dual_stage]`` table).
    path : str
        The file name used in the messages.

    Returns
    -------
    DualDesignSpec

    Raises
    ------
    DesignFileError
        One message per problem: ``<file>: <key path> = <value>: expected <what>``, or ``<file>: <key path>:
        <why>``.

    Examples
    --------
    >>> bad = dict(EXAMPLE_DUAL, dvsc={"crossover_hz": [2000.0], "alphas": [[-0.5, 0.2]]}, target={})
    >>> parse_dual_design(bad, "bad.toml")
    Traceback (most recent call last):
    ...
    dvsc.errors.DesignFileError: bad.toml: 2 problem(s)
      - bad.toml: target: not used in a two-actuator design file (the target filter is designed from [dvsc] (crossover_hz, pzt_noise))
      - bad.toml: dvsc.alphas = [[-0.5, 0.2]]: expected preset sliding eigenvalues [alpha_vcm, alpha_pzt] in (-1, 0), or a list of such pairs
    """
    if not isinstance(doc, dict):
        raise DesignFileError(path, [f"{path}: expected a TOML document (a table at top level)"])
    sections = _sections()
    problems = []
    for k in doc:
        if k in sections:
            continue
        if k in SINGLE_ONLY:
            problems.append(f"{k}: not used in a two-actuator design file ({SINGLE_ONLY[k]})")
        else:
            problems.append(unknown_key(k, k, list(sections)))
    got, more = validate_sections(doc, sections, DualDesignFile, _ADAPTERS, array="disturbances")
    problems += more
    problems += _nyquist_problems(got)
    if "disturbances" in got:
        problems += _disturbance_problems(got["disturbances"])
    campaign = None
    if got.get("campaign") is not None:
        campaign, more = check_dual_campaign(got["campaign"], got)
        problems += more
    if problems:
        raise DesignFileError(path, [f"{path}: {p}" for p in problems])
    meta = got["meta"]
    return DualDesignSpec(path=path, name=meta.name or Path(path).stem, description=meta.description,
                          dual_stage=got["dual_stage"], dvsc=got["dvsc"], baseline=got["baseline"], family=got["family"],
                          disturbances=tuple(got["disturbances"]), pes=got["pes"], frequency=got["frequency"],
                          sweep=got["sweep"], source=doc, campaign=campaign)
