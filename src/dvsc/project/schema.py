"""The design-file schema: TOML in, a validated :class:`DesignSpec` out.

A design file describes one DVSC design problem (plant, target filter loop,
DVSC parameters, hyperplane method, observer, scenarios, plant family,
sweep). The file's structure is declared once, as pydantic models
(:class:`DesignFile` and its sections in ``schema_plant``, ``schema_loop``,
``schema_scenarios``, ``schema_family``; unions picked by ``kind`` /
``method`` / ``augmentation``), and :func:`parse_design` collects *every*
problem before raising one :class:`~dvsc.errors.DesignFileError`, each
naming the file, the key path, the value given and what was expected
(:mod:`dvsc.project.schema_messages`).

Three passes, each reporting all it finds:

1. reading (:func:`read_design_text`): a regular file below
   ``LIMITS["file_bytes"]`` (a FIFO, a device or a directory is refused
   without being read), UTF-8 (a byte-order mark is accepted), TOML, nested
   at most ``LIMITS["depth"]`` deep;
2. structure: each section validated by its model (types, ranges, choices,
   unknown keys, sizes checked before anything is built);
3. cross-section checks without numerics (:mod:`dvsc.project.schema_checks`:
   sizes against the plant's order, scenario names, family key paths, the
   amount of simulation asked for).

Checks that need the library (the constraint equations 2.42-2.47 from the
three given DVSC values, stabilizability, the sampled plant) run after these
in :mod:`dvsc.project.feasibility`.

The servo sections of issue 10 (``[[blocks]]``, ``[baseline]``,
``[[disturbances]]``, ``[pes]``: :mod:`dvsc.project.schema_servo`) are
fields of :class:`DesignFile` like the others; later sections
(``[campaign]``, design rules) are added the same way.
"""

from __future__ import annotations

import os
import stat
import tomllib
import typing
from dataclasses import dataclass, field
from pathlib import Path
from typing import Annotated, Any

from pydantic import Field, TypeAdapter

from .._result import Result
from ..errors import DesignFileError
from .schema_base import LIMITS, Checked, Text, fld, section
from .schema_family import FamilySpec, FamilyTable, SweepSpec, SweepTable
from .schema_loop import (
    DEFAULT_TOLERANCE_DB,
    DisturbanceModelSpec,
    DvscSpec,
    FrequencySpec,
    HyperplaneSpec,
    ObserverSpec,
    PlainObserver,
    TargetSpec,
)
from .schema_messages import unknown_key, validate_sections
from .schema_plant import NAMED_MODELS, ModeSpec, PlantSpec
from .schema_scenarios import ScenarioSpec, SignalSpec
from .schema_campaign import CampaignSpec, CampaignTable
from .schema_rules import OptimizeSpec, RulesSpec
from .schema_servo import BaselineSpec, Blocks, Disturbances, PesSpec

__all__ = [
    "DesignFile",
    "DesignSpec",
    "MetaSpec",
    "parse_design",
    "read_design_text",
    "read_design_bytes",
    "NAMED_MODELS",
    "DEFAULT_TOLERANCE_DB",
    "LIMITS",
    # the section types, also importable from here
    "PlantSpec",
    "ModeSpec",
    "TargetSpec",
    "DvscSpec",
    "HyperplaneSpec",
    "ObserverSpec",
    "DisturbanceModelSpec",
    "ScenarioSpec",
    "SignalSpec",
    "FrequencySpec",
    "FamilySpec",
    "SweepSpec",
    "BaselineSpec",
    "PesSpec",
]


@section
class MetaSpec(Checked):
    """``[meta]``: the design's name and a one-line description."""

    name: Text | None = fld(None, "a name for the design (default: the file name without .toml)")
    description: str = fld("", "a one-line description")


@section
class DesignFile(Checked):
    """The declaration of a design file: one field per TOML section (the README's field reference is made from it).

    :func:`parse_design` validates each section with its field's type and then
    checks across sections; the result is a :class:`DesignSpec`.

    Attributes
    ----------
    meta : MetaSpec
        ``[meta]``: name and description.
    plant : ModelPlant, TfPlant, SsPlant or ModesPlant
        ``[plant]``, picked by ``kind``.
    target : KalmanTarget or CrossoverTarget
        ``[target]``, picked by ``method``.
    dvsc : DvscSpec
        ``[dvsc]``: three of the six DVSC quantities.
    hyperplane : QltrHyperplane, LqrHyperplane or PlacementHyperplane
        ``[hyperplane]``, picked by ``method``.
    observer : PlainObserver, BiasObserver or DisturbanceStateObserver
        ``[observer]``, picked by ``augmentation`` (default ``"none"``).
    scenarios : tuple
        ``[[scenarios]]``, each picked by ``kind``.
    family : FamilyTable or None
        ``[family]``.
    sweep : SweepTable or None
        ``[sweep]``.
    frequency : FrequencySpec
        ``[frequency]``.
    blocks : tuple
        ``[[blocks]]``: fixed blocks of the DVSC controller, each picked by ``kind``.
    baseline : PidBaseline, LeadLagBaseline, TfBaseline, SsBaseline or None
        ``[baseline]``, picked by ``kind``.
    disturbances : tuple
        ``[[disturbances]]``, each picked by ``kind``.
    pes : PesSpec
        ``[pes]``.
    campaign : CampaignTable or None
        ``[campaign]`` (:mod:`dvsc.project.schema_campaign`).
    rules, optimize : RulesSpec, OptimizeSpec or None
        ``[rules]``, ``[optimize]`` (:mod:`dvsc.project.schema_rules`).

    Examples
    --------
    >>> list(DesignFile.__pydantic_fields__)[:5]
    ['meta', 'plant', 'target', 'dvsc', 'hyperplane']
    >>> DesignFile.__pydantic_fields__["plant"].description
    'the plant to control'
    """

    meta: MetaSpec = fld(MetaSpec, "the design's name and description", factory=True)
    plant: PlantSpec = fld(..., "the plant to control")
    target: TargetSpec = fld(..., "the target filter loop (Kalman weights or a crossover)")
    dvsc: DvscSpec = fld(..., "three of alpha, dt, phi, K, gamma, epsilon")
    hyperplane: HyperplaneSpec = fld(..., "the hyperplane method")
    observer: ObserverSpec = fld(PlainObserver, "observer form and augmentation", factory=True)
    scenarios: Annotated[tuple[ScenarioSpec, ...], Field(max_length=LIMITS["scenarios"])] = fld(
        (), f"an array of tables [[scenarios]] (at most {LIMITS['scenarios']})")
    family: FamilyTable | None = fld(None, "plant perturbations for robustness")
    sweep: SweepTable | None = fld(None, "an alpha x rho grid")
    frequency: FrequencySpec = fld(FrequencySpec, "the frequency grid for loops", factory=True)
    blocks: Blocks = fld((), "an array of tables [[blocks]]: fixed blocks of the DVSC controller (notch, peak, sos, "
                         "tf, ss) at its output or its measurement")
    baseline: BaselineSpec | None = fld(None, "the baseline controller evaluated beside the DVSC design (pid, "
                                        "lead-lag, tf, ss)")
    disturbances: Disturbances = fld((), "an array of tables [[disturbances]]: the drive's disturbances (rro, nrro, "
                                     "psd, sensor, force, samples) for the PES")
    pes: PesSpec = fld(PesSpec, "how the PES is scored (track pitch, output, simulated cross-check)", factory=True)
    campaign: CampaignTable | None = fld(None, "a Monte Carlo campaign over members x seeds x design grid x scenarios "
                                         "(dvsc campaign)")
    rules: RulesSpec | None = fld(None, "design rules of issue 11: noise-weighted target, integral action, "
                                  "units-invariant auto-rho, phi from the noise")
    optimize: OptimizeSpec | None = fld(None, "PES-optimal search over alpha x rho x target weights, vs LQG and the "
                                        "baseline")


@dataclass(frozen=True, repr=False)
class DesignSpec(Result):
    """A validated design file.

    Attributes
    ----------
    path : str
        The file it came from.
    name, description : str
        From ``[meta]`` (the name defaults to the file's stem).
    plant, target, dvsc, hyperplane, observer, frequency
        The sections (models of :mod:`dvsc.project.schema_plant` / ``schema_loop``).
    scenarios : tuple
        The ``[[scenarios]]``.
    family : FamilySpec or None
        The expanded ``[family]``.
    sweep : SweepSpec or None
        The expanded ``[sweep]``.
    blocks, baseline, disturbances, pes
        The servo sections (:mod:`dvsc.project.schema_servo`).
    campaign : CampaignSpec or None
        The expanded ``[campaign]``.
    rules, optimize : RulesSpec, OptimizeSpec or None
        The design-rule sections.
    source : dict
        The parsed TOML.

    Examples
    --------
    >>> spec = parse_design(EXAMPLE_DOC, "ex.toml")
    >>> spec.name, spec.plant.kind, spec.plant.n_design, spec.dvsc.given
    ('ex', 'tf', 2, {'alpha': -0.5, 'dt': 0.001, 'phi': 0.001})
    """

    path: str
    name: str
    description: str
    plant: Any
    target: Any
    dvsc: Any
    hyperplane: Any
    observer: Any
    scenarios: tuple
    family: FamilySpec | None
    sweep: SweepSpec | None
    frequency: Any
    blocks: tuple = ()
    baseline: Any = None
    disturbances: tuple = ()
    pes: Any = None
    campaign: CampaignSpec | None = None
    rules: Any = None
    optimize: Any = None
    source: dict = field(default_factory=dict, metadata={"json": False})

    @property
    def servo(self) -> bool:
        """Whether the file asks for the servo evaluation (a ``[baseline]``, ``[[disturbances]]`` or ``[[blocks]]``)."""
        return bool(self.baseline is not None or self.disturbances or self.blocks)

    def scenario(self, name: str) -> Any:
        """The scenario called ``name`` (KeyError if none is)."""
        for s in self.scenarios:
            if s.name == name:
                return s
        raise KeyError(name)

    def to_dict(self) -> dict:
        """The file's path, name and parsed content."""
        return {"path": self.path, "name": self.name, "source": self.source}


#: A small valid file, for the examples in docstrings.
EXAMPLE_DOC: dict = {
    "plant": {"kind": "tf", "num": [1], "den": [1, 0, 0], "ts": 1e-3},
    "target": {"method": "kalman", "G": "input", "Q": 1.0},
    "dvsc": {"alpha": -0.5, "dt": 1e-3, "phi": 1e-3},
    "hyperplane": {"method": "qltr", "rho": [1e2, 1e4]},
}


# ----------------------------------------------------------------------------
# reading: bounded, before any parsing
# ----------------------------------------------------------------------------
def _problem(path: str, text: str) -> DesignFileError:
    return DesignFileError(path, [f"{path}: {text}"])


def _read_bounded(path: str) -> bytes:
    """The file's bytes if it is a regular file of at most ``LIMITS["file_bytes"]``; never blocks on a FIFO."""
    cap = LIMITS["file_bytes"]
    try:
        fd = os.open(path, os.O_RDONLY | getattr(os, "O_NONBLOCK", 0) | getattr(os, "O_NOCTTY", 0))
    except OSError as exc:
        raise _problem(path, f"cannot read the file ({exc.strerror or exc})") from None
    try:
        st = os.fstat(fd)
        if not stat.S_ISREG(st.st_mode):
            what = ("a directory" if stat.S_ISDIR(st.st_mode) else "a named pipe (FIFO)" if stat.S_ISFIFO(st.st_mode)
                    else "a device" if stat.S_ISCHR(st.st_mode) or stat.S_ISBLK(st.st_mode)
                    else "a socket" if stat.S_ISSOCK(st.st_mode) else "not a regular file")
            raise _problem(path, f"is {what}; a design file must be a regular file (it was not read)")
        if st.st_size > cap:
            raise _problem(path, f"is {st.st_size} bytes; a design file may have at most {cap} bytes (it was not read)")
        chunks = []
        size = 0
        while True:
            b = os.read(fd, 1 << 16)
            if not b:
                break
            size += len(b)
            if size > cap:  # the file grew while being read
                raise _problem(path, f"has more than {cap} bytes; a design file may have at most {cap} bytes")
            chunks.append(b)
        return b"".join(chunks)
    finally:
        os.close(fd)


def _depth(doc: Any) -> int:
    """Nesting depth of tables and arrays (iterative: a deep file cannot exhaust the stack here)."""
    deepest = 0
    stack = [(doc, 1)]
    while stack:
        v, d = stack.pop()
        if d > LIMITS["depth"]:
            return d
        deepest = max(deepest, d)
        items = v.values() if isinstance(v, dict) else v if isinstance(v, list) else ()
        stack.extend((x, d + 1) for x in items if isinstance(x, (dict, list)))  # scalars add no depth
    return deepest


def read_design_bytes(path: str | Path) -> tuple[str, dict, bytes]:
    """As :func:`read_design_text`, also returning the file's bytes (for the design cache's hash)."""
    path = str(path)
    raw = _read_bounded(path)
    return path, _parse(path, raw), raw


def read_design_text(path: str | Path) -> tuple[str, dict]:
    """Read and TOML-parse a design file, bounded (see the module docstring).

    Parameters
    ----------
    path : str or Path
        The file.

    Returns
    -------
    (str, dict)
        The path as text and the parsed document.

    Raises
    ------
    DesignFileError
        Not a regular file, too large, not UTF-8, not TOML or nested too deep (one message, naming the file).

    Examples
    --------
    >>> read_design_text("/dev/null")
    Traceback (most recent call last):
    ...
    dvsc.errors.DesignFileError: /dev/null: 1 problem(s)
      - /dev/null: is a device; a design file must be a regular file (it was not read)
    """
    p, doc, _ = read_design_bytes(path)
    return p, doc


def _parse(path: str, raw: bytes) -> dict:
    try:
        text = raw.decode("utf-8")
    except UnicodeDecodeError as exc:
        raise _problem(path, f"not UTF-8 text ({exc})") from None
    text = text.removeprefix("\ufeff")  # a byte-order mark (some Windows editors write one) is not TOML
    try:
        doc = tomllib.loads(text)
    except tomllib.TOMLDecodeError as exc:
        raise _problem(path, f"not valid TOML: {exc}") from None
    except RecursionError:
        raise _problem(path, f"is nested too deeply (more than {LIMITS['depth']} levels of tables and arrays)") from None
    if _depth(doc) > LIMITS["depth"]:
        raise _problem(path, f"is nested too deeply (more than {LIMITS['depth']} levels of tables and arrays)")
    return doc


# ----------------------------------------------------------------------------
# validation
# ----------------------------------------------------------------------------
_ADAPTERS: dict[str, TypeAdapter] = {}


def _sections() -> dict[str, Any]:
    """Section name -> annotation of :class:`DesignFile`."""
    hints = typing.get_type_hints(DesignFile, include_extras=True)
    return {name: hints[name] for name in DesignFile.__pydantic_fields__}


def parse_design(doc: dict, path: str = "<design>") -> DesignSpec:
    """Validate a parsed design file; raise one DesignFileError listing every problem.

    Parameters
    ----------
    doc : dict
        The parsed TOML (:func:`read_design_text`).
    path : str
        The file name used in the messages.

    Returns
    -------
    DesignSpec

    Raises
    ------
    DesignFileError
        One message per problem: ``<file>: <key path> = <value>: expected <what>``, or
        ``<file>: <key path>: <why>``.

    Examples
    --------
    >>> spec = parse_design(EXAMPLE_DOC, "ex.toml")
    >>> spec.hyperplane.rho
    (100.0, 10000.0)
    >>> bad = dict(EXAMPLE_DOC, observer={"augmentaton": "bias"})
    >>> parse_design(bad, "bad.toml")
    Traceback (most recent call last):
    ...
    dvsc.errors.DesignFileError: bad.toml: 1 problem(s)
      - bad.toml: observer.augmentaton: unknown key (did you mean 'augmentation'?); valid keys here: form, augmentation, feedforward
    """
    from .schema_checks import cross_checks

    if not isinstance(doc, dict):
        raise _problem(path, "expected a TOML document (a table at top level)")
    if "dual_stage" in doc:  # a two-actuator file: dvsc.project.api_dual designs it; one-actuator tools refuse it
        from .schema_dual import refusal  # schema_dual imports this module (MetaSpec)

        raise refusal(path, "parse_design (the one-actuator schema)")
    sections = _sections()
    problems = [unknown_key(k, k, list(sections)) for k in doc if k not in sections]
    got, more = validate_sections(doc, sections, DesignFile, _ADAPTERS, array="scenarios")
    problems += more
    spec_parts, more = cross_checks(got, doc)
    problems += more
    if problems:
        raise DesignFileError(path, [f"{path}: {p}" for p in problems])
    meta = got["meta"]
    return DesignSpec(
        path=path, name=meta.name or Path(path).stem, description=meta.description, plant=got["plant"],
        target=got["target"], dvsc=got["dvsc"], hyperplane=got["hyperplane"], observer=got["observer"],
        scenarios=tuple(got["scenarios"]), family=spec_parts["family"], sweep=spec_parts["sweep"],
        frequency=got["frequency"], blocks=tuple(got["blocks"]), baseline=got["baseline"],
        disturbances=tuple(got["disturbances"]), pes=got["pes"], campaign=spec_parts.get("campaign"),
        rules=got["rules"], optimize=got["optimize"], source=doc,
    )
