"""``[plant]``: the plant to control, one model per ``kind`` (a discriminated union).

``kind = "model"`` (a named thesis plant), ``"tf"`` (a transfer function),
``"ss"`` (state-space matrices) or ``"modes"`` (a sum of second-order modes).
Every kind shares the sampling keys (``time``, ``ts``, ``input_delay``,
``tpi``, ``output_unit``, ``input_unit``). The checks here need no numerics
(sizes, properness, which keys go together); stabilizability and the
sampled model are checked by :mod:`dvsc.project.feasibility`.

Wave 2 adds kinds here (two actuators, issue 17: a ``"dual-stage"`` kind
with one ``[[plant.actuators]]`` table per actuator); the common keys stay
in :class:`_PlantBase`.
"""

from __future__ import annotations

import dataclasses
import difflib
import math
from typing import Annotated, Any, Literal, Union

from pydantic import Tag

from .. import models as _models
from .schema_base import LIMITS, Checked, Choice, Num, Text, bad, fld, matrix, note, section, tag_of, vector

__all__ = [
    "NAMED_MODELS",
    "ModeSpec",
    "ModelPlant",
    "TfPlant",
    "SsPlant",
    "ModesPlant",
    "PlantSpec",
    "perturbable_paths",
    "check_perturbed_value",
    "model_parameter_defaults",
]

#: Named thesis plants a design file may use (``plant.kind = "model"``):
#: name -> (description, number of continuous states, parameter class in :mod:`dvsc.models`).
NAMED_MODELS: dict[str, tuple[str, int, str]] = {
    "disk-drive": ("symbolic 4th-order disk drive, Chapter 5 (eqs. 5.3-5.6, listing C.1)", 4, "DiskDriveParameters"),
    "goh": ("Goh et al. VCM plant, Example 2.1 (eq. 2.51)", 4, "GohParameters"),
}


def model_parameter_defaults(model: str) -> dict[str, Any]:
    """The named model's parameters and their defaults, without ``ts`` / ``tpi`` (``plant.ts`` / ``plant.tpi`` set those)."""
    cls = getattr(_models, NAMED_MODELS[model][2])
    d = cls()
    return {f.name: getattr(d, f.name) for f in dataclasses.fields(cls) if f.name not in ("ts", "tpi")}


@section
class ModeSpec(Checked):
    """One second-order mode ``gain / (s^2 + 2 damping w s + w^2)``, ``w = 2 pi frequency_hz``."""

    gain: Num = fld(..., "the modal gain (a number, not 0)", unit="output unit / (input unit s^2)")
    frequency_hz: Num = fld(..., "the natural frequency in Hz, >= 0 (0 for a rigid-body mode)", unit="Hz", ge=0)
    damping: Num = fld(0.0, "the damping ratio, >= 0", ge=0)

    def _problems(self) -> list:
        if self.gain == 0.0:
            return [bad(("gain",), 0.0, "a modal gain that is not 0 (a mode with gain 0 cannot be seen or moved by the input)")]
        return []


@section
class _PlantBase(Checked):
    kind: str = fld(..., "the kind of plant")
    time: Literal["continuous", "discrete"] = fld(
        "continuous", "whether the plant is given in continuous time (sampled by exact ZOH at ts) or in z")
    ts: Num = fld(..., "the sampling time in seconds, a number > 0", unit="s", gt=0)
    input_delay: Num = fld(0.0, "the input delay as a fraction of one sample, 0 <= input_delay < 1",
                           unit="samples", ge=0, lt=1)
    tpi: Num | None = fld(None, "tracks per inch (a number > 0), to report position in tracks", unit="tracks/in", gt=0)
    output_unit: Text | None = fld(None, "a unit name for the plant output, e.g. 'in'")
    input_unit: Text | None = fld(None, "a unit name for the plant input (control effort), e.g. 'A'")

    def _problems(self) -> list:
        out = []
        if self.time == "discrete" and self.input_delay > 0:
            out.append(note(("input_delay",), f"= {self.input_delay:g}: a delay is included in the discretization of a "
                            "continuous plant; a discrete plant (plant.time = 'discrete') must already contain it "
                            "(set input_delay = 0 or give the continuous plant)"))
        return out

    @property
    def n_continuous(self) -> int:
        """States of the plant as given (before the delay state)."""
        raise NotImplementedError

    @property
    def n_design(self) -> int:
        """States of the sampled design model: one more with an input delay."""
        return self.n_continuous + (1 if self.input_delay > 0 else 0)

    @property
    def parameters(self) -> dict:
        """Named-model parameters (empty for other kinds)."""
        return {}

    @property
    def modes(self) -> tuple:
        """Modes of a modal plant (empty for other kinds)."""
        return ()

    @property
    def unit(self) -> str:
        """The unit positions are reported in: tracks with ``tpi``, else ``output_unit``."""
        return "tracks" if self.tpi else (self.output_unit or "output units")


@section
class ModelPlant(_PlantBase):
    """A named thesis plant (:data:`NAMED_MODELS`) with optional parameter changes."""

    kind: Literal["model"] = fld(..., "'model': a named thesis plant")
    model: Literal["disk-drive", "goh"] = fld(..., "a named thesis model")
    parameters: dict[str, Num] = fld(dict, "a table of model parameters, e.g. {J = 5e-5}", factory=True)

    def _problems(self) -> list:
        out = super()._problems()
        names = list(model_parameter_defaults(self.model))
        for k in self.parameters:
            if k not in names:
                near = difflib.get_close_matches(k, names, n=1, cutoff=0.5)
                hint = f" (did you mean '{near[0]}'?)" if near else ""
                out.append(note(("parameters", k), f"unknown parameter of model '{self.model}'{hint}; valid: {', '.join(names)}"))
        if self.time == "discrete":
            out.append(note(("time",), "= 'discrete': the named thesis models are continuous; use time = 'continuous' "
                            "(they are sampled at plant.ts)"))
        return out

    @property
    def n_continuous(self) -> int:
        return NAMED_MODELS[self.model][1]


@section
class TfPlant(_PlantBase):
    """A transfer function ``num(s) / den(s)`` (or in z with ``time = "discrete"``)."""

    kind: Literal["tf"] = fld(..., "'tf': a transfer function")
    num: vector(LIMITS["states"] + 1) = fld(..., "numerator coefficients, highest power first")
    den: vector(LIMITS["states"] + 1, min_size=2) = fld(..., "denominator coefficients, highest power first")

    def __post_init__(self) -> None:
        nz = list(self.num)
        while len(nz) > 1 and nz[0] == 0:
            nz.pop(0)
        object.__setattr__(self, "num", tuple(nz))

    def _problems(self) -> list:
        out = super()._problems()
        if self.den[0] == 0:
            return out + [bad(("den",), list(self.den), "a leading coefficient that is not 0")]
        if all(x == 0 for x in self.num):
            out.append(bad(("num",), list(self.num), "a numerator that is not identically 0"))
        elif len(self.num) >= len(self.den):
            out.append(note(("num",), f"has degree {len(self.num) - 1} but plant.den has degree {len(self.den) - 1}: "
                            "the plant must be strictly proper (degree of num < degree of den)"))
        return out

    @property
    def n_continuous(self) -> int:
        return len(self.den) - 1


@section
class SsPlant(_PlantBase):
    """State-space matrices ``x' = A x + B u, y = C x`` (single input, single output)."""

    kind: Literal["ss"] = fld(..., "'ss': state-space matrices")
    A: matrix() = fld(..., "the state matrix")
    B: matrix(bare="column") = fld(..., "the input matrix (a column, one entry per state)")
    C: matrix() = fld(..., "the output matrix (one row)")
    D: matrix() = fld(((0.0,),), "the feedthrough, [[0]] (the plant must be strictly proper)")

    def _problems(self) -> list:
        out = super()._problems()
        A, B, C, D = self.A, self.B, self.C, self.D
        n = len(A)
        if len(A[0]) != n:
            return out + [bad(("A",), [list(r) for r in A], f"a square matrix (got {n}x{len(A[0])})")]
        if len(B) != n:
            out.append(bad(("B",), [list(r) for r in B], f"the input matrix, a list of rows: {n} rows (got {len(B)})"))
        elif len(B[0]) != 1:
            out.append(note(("B",), f"has {len(B[0])} columns: DVSC as designed here is single-input (one column)"))
        if len(C[0]) != n:
            out.append(bad(("C",), [list(r) for r in C], f"the output matrix, a list of rows: {n} columns (got {len(C[0])})"))
        elif len(C) != 1:
            out.append(note(("C",), f"has {len(C)} rows: the loops and margins here are single-output (one row)"))
        if len(D) != 1 or len(D[0]) != 1 or D[0][0] != 0:
            out.append(bad(("D",), [list(r) for r in D], "[[0]]: the plant must be strictly proper"))
        return out

    @property
    def n_continuous(self) -> int:
        return len(self.A)


@section
class ModesPlant(_PlantBase):
    """A sum of second-order modes ``sum gain / (s^2 + 2 damping w s + w^2)`` (continuous)."""

    kind: Literal["modes"] = fld(..., "'modes': a sum of second-order modes")
    modes: tuple[ModeSpec, ...] = fld(
        ..., "a list of modes, each a table {gain, frequency_hz, damping} ([[plant.modes]])",
        min_length=1, max_length=LIMITS["modes"])

    def _problems(self) -> list:
        out = super()._problems()
        if self.time == "discrete":
            out.append(note(("time",), "= 'discrete': a sum of modes is given in continuous time "
                            "(gain, frequency in Hz, damping)"))
        freqs = [round(m.frequency_hz, 12) for m in self.modes]
        for d in sorted({x for x in freqs if freqs.count(x) > 1}):
            idx = [i for i, x in enumerate(freqs) if x == d]
            if len({round(self.modes[i].damping, 12) for i in idx}) < len(idx):
                out.append(note(("modes",), f"modes {idx} have the same frequency {d} Hz and damping: the input can move "
                                "only their sum (uncontrollable); merge them into one mode with the summed gain"))
        return out

    @property
    def n_continuous(self) -> int:
        return 2 * len(self.modes)

    @property
    def nyquist_aliases(self) -> list[tuple[int, float, float]]:
        """``(index, frequency, alias)`` of modes above the Nyquist frequency (they alias after sampling)."""
        nyq = 0.5 / self.ts
        return [(i, m.frequency_hz, abs(m.frequency_hz - round(m.frequency_hz / (2 * nyq)) * 2 * nyq))
                for i, m in enumerate(self.modes) if m.frequency_hz > nyq]


#: ``[plant]``: one of the four kinds, picked by ``plant.kind``.
PlantSpec = Annotated[
    Union[
        Annotated[ModelPlant, Tag("model")],
        Annotated[TfPlant, Tag("tf")],
        Annotated[SsPlant, Tag("ss")],
        Annotated[ModesPlant, Tag("modes")],
    ],
    tag_of("kind"),
    Choice("kind", "a named thesis model, a transfer function, state-space matrices or a sum of modes"),
]


def perturbable_paths(plant: Any) -> dict[str, float]:
    """Every plant value a ``[family]`` may change, by key path -> nominal value.

    Parameters
    ----------
    plant : ModelPlant, TfPlant, SsPlant or ModesPlant
        The nominal plant.

    Returns
    -------
    dict
        ``"plant.modes[1].frequency_hz" -> 3200.0`` and so on.
    """
    out: dict[str, float] = {"plant.input_delay": plant.input_delay}
    if plant.kind == "model":
        for k, v in model_parameter_defaults(plant.model).items():
            if isinstance(v, (int, float)) and not isinstance(v, bool):
                out[f"plant.parameters.{k}"] = float(plant.parameters.get(k, v))
    elif plant.kind == "tf":
        out.update({f"plant.num[{i}]": v for i, v in enumerate(plant.num)})
        out.update({f"plant.den[{i}]": v for i, v in enumerate(plant.den)})
    elif plant.kind == "ss":
        for name in "ABC":
            for i, r in enumerate(getattr(plant, name)):
                out.update({f"plant.{name}[{i}][{j}]": v for j, v in enumerate(r)})
    else:
        for i, m in enumerate(plant.modes):
            out.update({f"plant.modes[{i}].gain": m.gain, f"plant.modes[{i}].frequency_hz": m.frequency_hz,
                        f"plant.modes[{i}].damping": m.damping})
    return out


def check_perturbed_value(plant: Any, path: str, value: float, perturb: str) -> str | None:
    """Why ``value`` at ``path`` makes no valid member plant (None if it does).

    Parameters
    ----------
    plant : PlantSpec
        The nominal plant.
    path : str
        A key of :func:`perturbable_paths`.
    value : float
        The factor (``perturb = "relative"``) or the new value (``"absolute"``).
    perturb : {"relative", "absolute"}
        How ``value`` applies.

    Returns
    -------
    str or None
        The "expected ..." text of the problem.
    """
    nominal = perturbable_paths(plant)[path]
    actual = nominal * value if perturb == "relative" else value
    if not math.isfinite(actual):
        return "a finite value"
    if path == "plant.input_delay":
        if not 0 <= actual < 1:
            return f"an input delay fraction in [0, 1) (this gives {actual:g})"
        if (plant.input_delay > 0) != (actual > 0):
            return "a delay that keeps the design model's size: nonzero if plant.input_delay is, zero if it is zero"
    if path.endswith(".frequency_hz") and actual < 0:
        return "a frequency >= 0"
    if path.endswith(".damping") and actual < 0:
        return "a damping ratio >= 0"
    if path.endswith(".gain") and actual == 0:
        return "a modal gain that is not 0"
    return None
