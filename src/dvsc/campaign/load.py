"""Read a design file with a ``[campaign]``: every problem of the file and of the section, in one error.

The section's model is :class:`dvsc.project.schema_campaign.CampaignTable`.
When the root schema declares it (``DesignFile.campaign``), the file is
parsed once by :func:`dvsc.project.schema.parse_design`; until then the
section is validated here, apart from the rest, with the same key-path
messages (:func:`dvsc.project.schema_messages.render_errors`), and both
lists of problems are reported together.
"""

from __future__ import annotations

import dataclasses
import hashlib
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, ClassVar

from .._result import Result
from ..errors import DesignFileError
from ..project.api_dual import check_dual_doc
from ..project.feasibility import feasibility
from ..project.schema import DesignFile, parse_design, read_design_bytes
from ..project.schema_campaign import CampaignFile, CampaignSpec, CampaignTable, check_campaign
from ..project.schema_dual import is_dual
from ..project.schema_messages import render_errors

__all__ = ["CampaignInput", "load_campaign", "DualCampaignInput", "load_dual_campaign"]


@dataclass(frozen=True, repr=False)
class CampaignInput(Result):
    """A design file with a valid ``[campaign]``, checked like ``dvsc check`` does.

    Attributes
    ----------
    spec : DesignSpec
        The file (schema and cross-section checks passed).
    campaign : CampaignSpec
        The ``[campaign]`` section, its family expanded.
    plant : dvsc.pipeline.SampledPlant
        The sampled design model.
    parameters : dvsc.design.DvscParameters
        The file's DVSC quantities.
    servo : ServoSetup or None
        The servo sections (fixed blocks, drive disturbances), when the file has them.
    file_sha256 : str
        Hash of the file's bytes (part of the campaign's identity).

    Examples
    --------
    >>> CampaignInput.__dataclass_fields__["file_sha256"].type
    'str'
    """

    spec: Any = dataclasses.field(metadata={"json": False})
    campaign: CampaignSpec
    plant: Any = dataclasses.field(metadata={"json": False})
    parameters: Any
    servo: Any = dataclasses.field(metadata={"json": False})
    file_sha256: str

    #: The kind of campaign (:class:`DualCampaignInput`: ``"dual"``).
    kind: ClassVar[str] = "single"

    def to_dict(self) -> dict:
        return {"path": self.spec.path, "name": self.spec.name, "campaign": self.campaign.to_dict(),
                "file_sha256": self.file_sha256}


def _scenario_names(doc: dict) -> list[str] | None:
    raw = doc.get("scenarios", [])
    if not isinstance(raw, list):
        return None
    return [x["name"] for x in raw if isinstance(x, dict) and isinstance(x.get("name"), str)]


def _section(doc: dict, path: str) -> tuple[CampaignTable | None, list[str]]:
    from pydantic import TypeAdapter, ValidationError  # pydantic is imported by the schema anyway

    raw = doc.get("campaign")
    if raw is None:
        return None, [f"{path}: campaign: missing; expected a table [campaign] (the members, seeds, design grid, "
                      "scenarios and metrics of the campaign; see the README section 'Campaigns')"]
    try:
        return TypeAdapter(CampaignTable).validate_python(raw), []
    except ValidationError as exc:
        return None, [f"{path}: {m}" for m in render_errors(exc.errors(include_url=False), CampaignFile, doc,
                                                            prefix=("campaign",))]


@dataclass(frozen=True, repr=False)
class DualCampaignInput(Result):
    """A two-actuator design file with a valid ``[campaign]``, checked like ``dvsc check`` does.

    Attributes
    ----------
    check : DualCheckResult
        The file (schema, plant, disturbances, members).
    campaign : DualCampaignSpec
    cache_key : str
        The design-cache key of the file (:func:`dvsc.project.cache.file_hash`).
    file_sha256 : str
        Hash of the file's bytes (part of the campaign's identity).

    Examples
    --------
    >>> DualCampaignInput.kind
    'dual'
    """

    check: Any = field(metadata={"json": False})
    campaign: Any
    cache_key: str
    file_sha256: str

    kind: ClassVar[str] = "dual"

    @property
    def spec(self) -> Any:
        """The file's :class:`~dvsc.project.schema_dual.DualDesignSpec`."""
        return self.check.spec

    def to_dict(self) -> dict:
        return {"path": self.spec.path, "name": self.spec.name, "campaign": self.campaign.to_dict(),
                "file_sha256": self.file_sha256}


def load_dual_campaign(path: str, doc: dict, raw: bytes) -> DualCampaignInput:
    """Validate and check a two-actuator file with a ``[campaign]`` (no design work), every problem at once.

    Parameters
    ----------
    path : str
        The file name used in the messages.
    doc : dict
        The parsed TOML (with ``[dual_stage]``).
    raw : bytes
        The file's bytes.

    Returns
    -------
    DualCampaignInput

    Raises
    ------
    DesignFileError
        Every problem of the file and of its ``[campaign]`` (key paths), or no ``[campaign]``.

    Examples
    --------
    >>> from dvsc.project.schema import read_design_bytes
    >>> load_dual_campaign(*read_design_bytes("examples/dual_stage.toml"))
    Traceback (most recent call last):
    ...
    dvsc.errors.DesignFileError: examples/dual_stage.toml: 1 problem(s)
      - examples/dual_stage.toml: campaign: missing; expected a table [campaign] (members, seeds, controllers, horizon and metrics of the campaign of a two-actuator file)
    """
    problems: list[str] = []
    chk = key = None
    try:
        chk, key = check_dual_doc(path, doc, raw)
    except DesignFileError as exc:
        problems += list(exc.problems)
    if "campaign" not in doc:
        problems.append(f"{path}: campaign: missing; expected a table [campaign] (members, seeds, controllers, "
                        "horizon and metrics of the campaign of a two-actuator file)")
    if problems:
        raise DesignFileError(path, problems)
    return DualCampaignInput(chk, chk.spec.campaign, key, hashlib.sha256(raw).hexdigest())


def _grid_with_rules(spec: Any, camp: Any, doc: dict, p: Path) -> list[str]:
    """A ``[rules]`` file's campaign runs its one rules controller: a design grid there is refused, not ignored
    (a silently ignored grid would read as a sweep that did not happen)."""
    if getattr(spec, "rules", None) is None or camp is None:
        return []
    table = doc.get("campaign", {})
    return [f"{p}: campaign.{k} = {table.get(k)!r}: a file with [rules] runs the one [rules] controller that dvsc "
            "design scores (members x seeds x scenarios); drop this key, or drop [rules] to run the [dvsc] / "
            "[hyperplane] grid" for k in ("alpha", "rho", "phi") if getattr(camp, k) is not None]


def load_campaign(path: str | Path) -> CampaignInput:
    """Read, validate and check a design file with a ``[campaign]`` (no design work).

    Parameters
    ----------
    path : str or Path
        The TOML file.

    Returns
    -------
    CampaignInput or DualCampaignInput
        A two-actuator file (``[dual_stage]``) gives a :class:`DualCampaignInput`.

    Raises
    ------
    DesignFileError
        Every problem of the file and of its ``[campaign]``, each with the key path, the
        value given and what was expected; or the file's DVSC constraints / plant that the
        library refuses (as ``dvsc check``).

    Examples
    --------
    >>> import pathlib, tempfile
    >>> p = pathlib.Path(tempfile.mkdtemp()) / "c.toml"
    >>> _ = p.write_text('[plant]\\nkind = "tf"\\nnum = [1]\\nden = [1, 0, 0]\\nts = 1e-3\\n'
    ...                  '[target]\\nmethod = "kalman"\\nG = "input"\\nQ = 1.0\\n'
    ...                  '[dvsc]\\nalpha = -0.5\\ndt = 1e-3\\nphi = 1e-3\\n[hyperplane]\\nmethod = "qltr"\\nrho = [1e4]\\n'
    ...                  '[[scenarios]]\\nname = "s"\\nkind = "step"\\namplitude = 1\\nduration = 0.05\\n'
    ...                  '[campaign]\\nseeds = 2\\nalpha = [-0.5, -0.7]\\nmetrics = ["settlng_time"]\\n')
    >>> load_campaign(p)
    Traceback (most recent call last):
    ...
    dvsc.errors.DesignFileError: ...: 1 problem(s)
      - ...: campaign.metrics = ['settlng_time']: expected the per-run figures to keep, a list of: three_sigma_pes, settling_time, peak_u, fraction_outside, stable, rms_error, peak_error, rms_u ('settlng_time' is not one (did you mean 'settling_time'?))
    """
    p, doc, raw = read_design_bytes(path)
    if is_dual(doc):  # a two-actuator file: its own [campaign] (members x seeds x controllers)
        return load_dual_campaign(p, doc, raw)
    hooked = "campaign" in getattr(DesignFile, "__pydantic_fields__", {})
    problems: list[str] = []
    spec = camp = None
    if hooked:  # the root schema validates [campaign] with the rest (one parse, one list of problems)
        try:
            spec = parse_design(doc, p)
            camp = spec.campaign
        except DesignFileError as exc:
            problems += list(exc.problems)
        if "campaign" not in doc:
            problems += _section(doc, p)[1]
    else:
        try:
            spec = parse_design({k: v for k, v in doc.items() if k != "campaign"}, p)
        except DesignFileError as exc:
            problems += list(exc.problems)
        table, more = _section(doc, p)
        problems += more
        if table is not None and spec is not None:
            got = {k: getattr(spec, k) for k in ("plant", "dvsc", "hyperplane", "scenarios", "observer")}
            if spec.family is not None:
                got["family"] = spec.family
            camp, more = check_campaign(table, got, _scenario_names(doc), spec.family)
            problems += [f"{p}: {m}" for m in more]
    if not problems:
        problems += _grid_with_rules(spec, camp, doc, p)
    if problems:
        raise DesignFileError(p, problems)
    got, more = feasibility(spec)
    if more:
        raise DesignFileError(p, [f"{p}: {x}" for x in more])
    return CampaignInput(spec, camp, got.plant, got.parameters, getattr(got, "servo", None),
                         hashlib.sha256(raw).hexdigest())
