"""The design-file schema: TOML in, a validated :class:`DesignSpec` out.

A design file describes one DVSC design problem (plant, target filter loop,
DVSC parameters, hyperplane method, observer, scenarios, plant family,
sweep). :func:`parse_design` checks the whole file and collects *every*
problem before raising one :class:`~dvsc.errors.DesignFileError`, each
problem naming the file, the key path (``observer.augmentation``), the value
given and what was expected. Unknown keys are rejected with the nearest
valid key suggested (:mod:`difflib`).

The checks here are structural (types, ranges, sizes, which keys go
together). Checks that need the library (the DVSC constraint equations
2.42-2.47, stabilizability of the sampled plant) are in
:mod:`dvsc.project.feasibility`, run by :func:`dvsc.project.load_design`.

The schema is documented key by key in the README section *Design files*
and in :data:`SCHEMA_DOC`.
"""

from __future__ import annotations

import difflib
import itertools
import math
import tomllib
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from ..errors import DesignFileError

__all__ = [
    "DesignSpec",
    "PlantSpec",
    "ModeSpec",
    "TargetSpec",
    "DvscSpec",
    "HyperplaneSpec",
    "AutoRhoSpec",
    "ObserverSpec",
    "DisturbanceModelSpec",
    "ScenarioSpec",
    "SignalSpec",
    "TrajectorySpec",
    "FamilySpec",
    "FamilyMember",
    "SweepSpec",
    "FrequencySpec",
    "parse_design",
    "read_design_text",
    "NAMED_MODELS",
    "DEFAULT_TOLERANCE_DB",
]

#: Named thesis plants a design file may use (``plant.kind = "model"``).
#: name -> (description, number of continuous states)
NAMED_MODELS: dict[str, tuple[str, int]] = {
    "disk-drive": ("symbolic 4th-order disk drive, Chapter 5 (eqs. 5.3-5.6, listing C.1)", 4),
    "goh": ("Goh et al. VCM plant, Example 2.1 (eq. 2.51)", 4),
}

#: Default auto-rho tolerance: the relative recovery error
#: ``sigma_max(E_o) / sigma_max(C Phi H)`` (eq. 4.7) must stay below this many
#: dB at every grid frequency below the target crossover. -20 dB is a 10 %
#: mismatch, which keeps the compensator loop within about +/-0.9 dB of the target.
DEFAULT_TOLERANCE_DB = -20.0

_DVSC_KEYS = ("alpha", "dt", "phi", "K", "gamma", "epsilon")


# ----------------------------------------------------------------------------
# result dataclasses
# ----------------------------------------------------------------------------
@dataclass(frozen=True)
class ModeSpec:
    """One second-order mode ``gain / (s^2 + 2 zeta w s + w^2)``, w = 2 pi f."""

    gain: float
    frequency_hz: float
    damping: float


@dataclass(frozen=True)
class PlantSpec:
    kind: str  # model | tf | ss | modes
    time: str  # continuous | discrete
    ts: float
    input_delay: float = 0.0  # fraction of a sample
    tpi: float | None = None
    output_unit: str | None = None
    model: str | None = None
    parameters: dict = field(default_factory=dict)
    num: tuple | None = None
    den: tuple | None = None
    A: tuple | None = None
    B: tuple | None = None
    C: tuple | None = None
    D: tuple | None = None
    modes: tuple[ModeSpec, ...] = ()

    @property
    def n_continuous(self) -> int:
        """States of the plant as given (before the delay state)."""
        if self.kind == "model":
            return NAMED_MODELS[self.model][1]
        if self.kind == "tf":
            return len(self.den) - 1
        if self.kind == "ss":
            return len(self.A)
        return 2 * len(self.modes)

    @property
    def n_design(self) -> int:
        """States of the sampled design model: one more with an input delay."""
        return self.n_continuous + (1 if self.input_delay > 0 else 0)


@dataclass(frozen=True)
class TargetSpec:
    method: str  # kalman | crossover
    G: Any = "input"  # matrix rows, or "input" (G = B)
    Q: Any = None  # matrix rows / diagonal list / scalar
    R: float = 1.0
    crossover: float | None = None  # rad/s


@dataclass(frozen=True)
class DvscSpec:
    given: dict  # three of alpha, dt, phi, K, gamma, epsilon
    switching: str = "sat"


@dataclass(frozen=True)
class AutoRhoSpec:
    tolerance_db: float = DEFAULT_TOLERANCE_DB
    rho_min: float = 1.0
    rho_max: float = 1e20
    refine: int = 6  # bisection steps (in log10 rho) after the decade scan


@dataclass(frozen=True)
class HyperplaneSpec:
    method: str  # qltr | lqr | placement
    rho: tuple | str | None = None  # tuple of floats or "auto"
    lqr_method: str = "constrained"
    R: float = 1.0
    Qd: Any = None
    poles: tuple | None = None  # complex
    domain: str = "z"
    auto: AutoRhoSpec = AutoRhoSpec()


@dataclass(frozen=True)
class DisturbanceModelSpec:
    kind: str  # windage | tf | ss
    parameters: dict = field(default_factory=dict)
    num: tuple | None = None
    den: tuple | None = None
    A: tuple | None = None
    B: tuple | None = None
    C: tuple | None = None
    D: tuple | None = None
    time: str = "continuous"


@dataclass(frozen=True)
class ObserverSpec:
    form: str = "prediction"
    augmentation: str = "none"
    feedforward: bool = False
    disturbance: DisturbanceModelSpec | None = None
    poles: tuple | None = None
    disturbance_weight: float | None = None


@dataclass(frozen=True)
class SignalSpec:
    kind: str  # bias | sinusoids | noise
    value: float = 0.0
    amplitudes: tuple = ()
    frequencies_hz: tuple = ()
    phases_deg: tuple = ()
    std: float = 0.0
    seed: int = 0
    model: DisturbanceModelSpec | None = None  # shaping filter, None = white


@dataclass(frozen=True)
class TrajectorySpec:
    zeta: float = 0.96
    wn: float = 4000 / (0.96 * 0.4)
    tau: float | None = None  # None: 1/(10 wn zeta) as listing C.2


@dataclass(frozen=True)
class ScenarioSpec:
    name: str
    kind: str  # step | seek | initial
    duration: float
    amplitude: float = 0.0
    initial_state: tuple | None = None
    initial_output: float | None = None
    disturbances: tuple[SignalSpec, ...] = ()
    sensor_noise: SignalSpec | None = None
    trajectory: TrajectorySpec = TrajectorySpec()
    settle_tolerance: float = 0.02


@dataclass(frozen=True)
class FamilyMember:
    name: str
    changes: dict  # key path -> value (absolute or factor)


@dataclass(frozen=True)
class FamilySpec:
    perturb: str  # relative | absolute
    members: tuple[FamilyMember, ...]
    scenarios: tuple[str, ...] | None = None  # None: all


@dataclass(frozen=True)
class SweepSpec:
    alpha: tuple
    rho: tuple
    scenario: str | None = None


@dataclass(frozen=True)
class FrequencySpec:
    w_min: float | None = None
    w_max: float | None = None
    points: int = 600


@dataclass(frozen=True)
class DesignSpec:
    """A validated design file."""

    path: str
    name: str
    description: str
    plant: PlantSpec
    target: TargetSpec
    dvsc: DvscSpec
    hyperplane: HyperplaneSpec
    observer: ObserverSpec
    scenarios: tuple[ScenarioSpec, ...]
    family: FamilySpec | None
    sweep: SweepSpec | None
    frequency: FrequencySpec
    source: dict = field(repr=False, default_factory=dict)

    def scenario(self, name: str) -> ScenarioSpec:
        for s in self.scenarios:
            if s.name == name:
                return s
        raise KeyError(name)

    def to_dict(self) -> dict:
        return {"path": self.path, "name": self.name, "source": self.source}


# ----------------------------------------------------------------------------
# checker
# ----------------------------------------------------------------------------
class _Missing:
    pass


_MISSING = _Missing()


def _show(v: Any) -> str:
    if isinstance(v, str):
        return repr(v)
    if isinstance(v, bool):
        return "true" if v else "false"
    if isinstance(v, dict):
        return "a table {" + ", ".join(list(v)[:6]) + ("..." if len(v) > 6 else "") + "}"
    s = repr(v)
    return s if len(s) <= 80 else s[:77] + "..."


class _Checker:
    """Collects problems; every helper returns a value or _MISSING (problem recorded)."""

    def __init__(self, path: str):
        self.path = path
        self.problems: list[str] = []

    # -- reporting
    def bad(self, key: str, value: Any, expected: str) -> _Missing:
        self.problems.append(f"{self.path}: {key} = {_show(value)}: expected {expected}")
        return _MISSING

    def note(self, key: str, message: str) -> _Missing:
        self.problems.append(f"{self.path}: {key}: {message}")
        return _MISSING

    def missing(self, key: str, expected: str) -> _Missing:
        self.problems.append(f"{self.path}: {key}: missing; expected {expected}")
        return _MISSING

    # -- structure
    def keys(self, table: dict, prefix: str, allowed: list[str]) -> None:
        for k in table:
            if k not in allowed:
                near = difflib.get_close_matches(k, allowed, n=1, cutoff=0.5)
                hint = f" (did you mean '{near[0]}'?)" if near else ""
                where = f"{prefix}.{k}" if prefix else k
                self.problems.append(
                    f"{self.path}: {where}: unknown key{hint}; valid keys here: {', '.join(allowed)}"
                )

    def table(self, parent: dict, key: str, prefix: str, *, required: bool, what: str) -> dict | None | _Missing:
        kp = f"{prefix}.{key}" if prefix else key
        if key not in parent:
            if required:
                return self.missing(kp, f"a table [{kp}] ({what})")
            return None
        v = parent[key]
        if not isinstance(v, dict):
            return self.bad(kp, v, f"a table [{kp}] ({what})")
        return v

    # -- scalars
    def number(
        self,
        t: dict,
        key: str,
        prefix: str,
        *,
        required: bool = False,
        default: Any = None,
        what: str = "a number",
        gt: float | None = None,
        ge: float | None = None,
        lt: float | None = None,
        le: float | None = None,
    ) -> Any:
        kp = f"{prefix}.{key}"
        if key not in t:
            return self.missing(kp, what) if required else default
        v = t[key]
        return self.check_number(kp, v, what=what, gt=gt, ge=ge, lt=lt, le=le)

    def check_number(self, kp, v, *, what="a number", gt=None, ge=None, lt=None, le=None) -> Any:
        if isinstance(v, bool) or not isinstance(v, (int, float)):
            return self.bad(kp, v, what)
        v = float(v)
        if not math.isfinite(v):
            return self.bad(kp, v, f"{what} (finite)")
        if gt is not None and not v > gt:
            return self.bad(kp, v, what)
        if ge is not None and not v >= ge:
            return self.bad(kp, v, what)
        if lt is not None and not v < lt:
            return self.bad(kp, v, what)
        if le is not None and not v <= le:
            return self.bad(kp, v, what)
        return v

    def integer(self, t, key, prefix, *, default=None, what="an integer", ge=None) -> Any:
        kp = f"{prefix}.{key}"
        if key not in t:
            return default
        v = t[key]
        if isinstance(v, bool) or not isinstance(v, int) or (ge is not None and v < ge):
            return self.bad(kp, v, what)
        return int(v)

    def choice(self, t: dict, key: str, prefix: str, options: list[str], *, required=False, default=None, what="") -> Any:
        kp = f"{prefix}.{key}"
        if key not in t:
            if required:
                return self.missing(kp, f"one of {', '.join(repr(o) for o in options)}{what}")
            return default
        v = t[key]
        if v in options and isinstance(v, str):
            return v
        hint = ""
        if isinstance(v, str):
            near = difflib.get_close_matches(v, options, n=1, cutoff=0.5)
            if near:
                hint = f" (did you mean '{near[0]}'?)"
        return self.bad(kp, v, f"one of {', '.join(repr(o) for o in options)}{what}{hint}")

    def string(self, t, key, prefix, *, default=None, required=False, what="a string") -> Any:
        kp = f"{prefix}.{key}"
        if key not in t:
            return self.missing(kp, what) if required else default
        v = t[key]
        if not isinstance(v, str) or not v.strip():
            return self.bad(kp, v, what)
        return v

    def boolean(self, t, key, prefix, *, default=None) -> Any:
        kp = f"{prefix}.{key}"
        if key not in t:
            return default
        v = t[key]
        if not isinstance(v, bool):
            return self.bad(kp, v, "true or false")
        return v

    # -- arrays
    def vector(self, kp: str, v: Any, *, what="a list of numbers", size: int | None = None, min_size: int = 1) -> Any:
        if not isinstance(v, list) or any(isinstance(x, bool) or not isinstance(x, (int, float)) for x in v):
            return self.bad(kp, v, what)
        if not all(math.isfinite(float(x)) for x in v):
            return self.bad(kp, v, f"{what} (finite entries)")
        if size is not None and len(v) != size:
            return self.bad(kp, v, f"{what} with {size} entries (got {len(v)})")
        if len(v) < min_size:
            return self.bad(kp, v, f"{what} with at least {min_size} entr{'y' if min_size == 1 else 'ies'}")
        return tuple(float(x) for x in v)

    def matrix(self, kp: str, v: Any, *, rows: int | None = None, cols: int | None = None, what: str = "a matrix") -> Any:
        """A list of rows (a bare list of numbers is one row)."""
        if isinstance(v, list) and v and all(isinstance(x, (int, float)) and not isinstance(x, bool) for x in v):
            v = [v]
        shape_txt = f"{rows if rows is not None else 'r'}x{cols if cols is not None else 'c'}"
        full = f"{what}, a list of rows ({shape_txt})"
        if not isinstance(v, list) or not v or not all(isinstance(r, list) for r in v):
            return self.bad(kp, v, full)
        out = []
        for i, r in enumerate(v):
            if any(isinstance(x, bool) or not isinstance(x, (int, float)) for x in r):
                return self.bad(f"{kp}[{i}]", r, "a row of numbers")
            if not all(math.isfinite(float(x)) for x in r):
                return self.bad(f"{kp}[{i}]", r, "a row of finite numbers")
            out.append(tuple(float(x) for x in r))
        widths = {len(r) for r in out}
        if len(widths) != 1:
            return self.bad(kp, v, f"{full} with rows of equal length (got lengths {sorted(widths)})")
        if rows is not None and len(out) != rows:
            return self.bad(kp, v, f"{full}: {rows} rows (got {len(out)})")
        if cols is not None and len(out[0]) != cols:
            return self.bad(kp, v, f"{full}: {cols} columns (got {len(out[0])})")
        return tuple(out)

    def complex_list(self, kp: str, v: Any) -> Any:
        what = "a list of poles, each a number or a pair [re, im]"
        if not isinstance(v, list) or not v:
            return self.bad(kp, v, what)
        out = []
        for i, p in enumerate(v):
            if isinstance(p, (int, float)) and not isinstance(p, bool) and math.isfinite(p):
                out.append(complex(float(p), 0.0))
            elif (
                isinstance(p, list)
                and len(p) == 2
                and all(isinstance(x, (int, float)) and not isinstance(x, bool) and math.isfinite(x) for x in p)
            ):
                out.append(complex(float(p[0]), float(p[1])))
            else:
                return self.bad(f"{kp}[{i}]", p, "a number or a pair [re, im]")
        return tuple(out)


# ----------------------------------------------------------------------------
# sections
# ----------------------------------------------------------------------------
_PLANT_KEYS = {
    "model": ["kind", "model", "parameters", "time", "ts", "input_delay", "tpi", "output_unit"],
    "tf": ["kind", "num", "den", "time", "ts", "input_delay", "tpi", "output_unit"],
    "ss": ["kind", "A", "B", "C", "D", "time", "ts", "input_delay", "tpi", "output_unit"],
    "modes": ["kind", "modes", "time", "ts", "input_delay", "tpi", "output_unit"],
}
_ALL_PLANT_KEYS = sorted({k for v in _PLANT_KEYS.values() for k in v})


def _model_parameter_names(model: str) -> list[str] | None:
    """Field names of the named model's parameter dataclass (None if models unavailable)."""
    try:
        import dataclasses

        from .. import models as M

        cls = {"disk-drive": "DiskDriveParameters", "goh": "GohParameters"}[model]
        return [f.name for f in dataclasses.fields(getattr(M, cls))]
    except Exception:
        return None


def _plant(ck: _Checker, doc: dict) -> PlantSpec | _Missing:
    t = ck.table(doc, "plant", "", required=True, what="the plant to control")
    if not isinstance(t, dict):
        return _MISSING
    p = "plant"
    kind = ck.choice(t, "kind", p, list(_PLANT_KEYS), required=True,
                     what=" (a named thesis model, a transfer function, state-space matrices or a sum of modes)")
    ck.keys(t, p, _PLANT_KEYS[kind] if isinstance(kind, str) else _ALL_PLANT_KEYS)
    time = ck.choice(t, "time", p, ["continuous", "discrete"], default="continuous")
    ts = ck.number(t, "ts", p, required=True, gt=0, what="the sampling time in seconds, a number > 0")
    delay = ck.number(t, "input_delay", p, default=0.0, ge=0, lt=1,
                      what="the input delay as a fraction of one sample, 0 <= input_delay < 1")
    tpi = ck.number(t, "tpi", p, default=None, gt=0, what="tracks per inch (a number > 0), to report position in tracks")
    unit = ck.string(t, "output_unit", p, default=None, what="a unit name for the plant output, e.g. 'in'")
    if time == "discrete" and isinstance(delay, float) and delay > 0:
        ck.note(f"{p}.input_delay", f"= {delay}: a delay is included in the discretization of a continuous plant; "
                "a discrete plant (plant.time = 'discrete') must already contain it (set input_delay = 0 or give the continuous plant)")
    if kind is _MISSING:
        return _MISSING
    kw: dict[str, Any] = {}
    if kind == "model":
        model = ck.choice(t, "model", p, list(NAMED_MODELS), required=True, what=" (a named thesis model)")
        kw["model"] = model
        params = t.get("parameters", {})
        if not isinstance(params, dict):
            ck.bad(f"{p}.parameters", params, "a table of model parameters, e.g. {J = 5e-5}")
            params = {}
        if isinstance(model, str):
            names = _model_parameter_names(model)
            if names is not None:
                names = [x for x in names if x not in ("ts", "tpi")]  # plant.ts / plant.tpi set these
            clean = {}
            for k, v in params.items():
                if names is not None and k not in names:
                    near = difflib.get_close_matches(k, names, n=1, cutoff=0.5)
                    hint = f" (did you mean '{near[0]}'?)" if near else ""
                    ck.note(f"{p}.parameters.{k}", f"unknown parameter of model '{model}'{hint}; valid: {', '.join(names)}")
                    continue
                val = ck.check_number(f"{p}.parameters.{k}", v, what="a number")
                if val is not _MISSING:
                    clean[k] = val
            kw["parameters"] = clean
        if time == "discrete":
            ck.note(f"{p}.time", "= 'discrete': the named thesis models are continuous; use time = 'continuous' (they are sampled at plant.ts)")
    elif kind == "tf":
        num = ck.vector(f"{p}.num", t["num"], what="numerator coefficients, highest power first") if "num" in t else ck.missing(f"{p}.num", "numerator coefficients, highest power first")
        den = ck.vector(f"{p}.den", t["den"], what="denominator coefficients, highest power first", min_size=2) if "den" in t else ck.missing(f"{p}.den", "denominator coefficients, highest power first")
        if isinstance(den, tuple):
            if den[0] == 0:
                ck.bad(f"{p}.den", list(den), "a leading coefficient that is not 0")
                den = _MISSING
        if isinstance(num, tuple) and isinstance(den, tuple):
            nz = list(num)
            while len(nz) > 1 and nz[0] == 0:
                nz.pop(0)
            if all(x == 0 for x in nz):
                ck.bad(f"{p}.num", list(num), "a numerator that is not identically 0")
            elif len(nz) >= len(den):
                ck.note(f"{p}.num", f"has degree {len(nz) - 1} but plant.den has degree {len(den) - 1}: "
                        "the plant must be strictly proper (degree of num < degree of den)")
            num = tuple(nz)
        kw.update(num=num, den=den)
    elif kind == "ss":
        A = ck.matrix(f"{p}.A", t["A"], what="the state matrix") if "A" in t else ck.missing(f"{p}.A", "the state matrix (a list of rows)")
        n = len(A) if isinstance(A, tuple) else None
        if isinstance(A, tuple) and len(A) != len(A[0]):
            ck.bad(f"{p}.A", [list(r) for r in A], f"a square matrix (got {len(A)}x{len(A[0])})")
            A = _MISSING
            n = None
        if "B" in t:
            Bv = t["B"]
            if isinstance(Bv, list) and Bv and all(isinstance(x, (int, float)) and not isinstance(x, bool) for x in Bv):
                Bv = [[x] for x in Bv]  # a bare list is a column
            B = ck.matrix(f"{p}.B", Bv, rows=n, what="the input matrix")
        else:
            B = ck.missing(f"{p}.B", "the input matrix (a column, one entry per state)")
        C = ck.matrix(f"{p}.C", t["C"], cols=n, what="the output matrix") if "C" in t else ck.missing(f"{p}.C", "the output matrix (one row)")
        D = ck.matrix(f"{p}.D", t["D"], rows=1, cols=1, what="the feedthrough") if "D" in t else ((0.0,),)
        if isinstance(B, tuple) and len(B[0]) != 1:
            ck.note(f"{p}.B", f"has {len(B[0])} columns: DVSC as designed here is single-input (one column)")
        if isinstance(C, tuple) and len(C) != 1:
            ck.note(f"{p}.C", f"has {len(C)} rows: the loops and margins here are single-output (one row)")
        if isinstance(D, tuple) and D[0][0] != 0:
            ck.bad(f"{p}.D", [list(r) for r in D], "[[0]]: the plant must be strictly proper")
        kw.update(A=A, B=B, C=C, D=D)
    elif kind == "modes":
        if time == "discrete":
            ck.note(f"{p}.time", "= 'discrete': a sum of modes is given in continuous time (gain, frequency in Hz, damping)")
        modes = t.get("modes", _MISSING)
        out = []
        if modes is _MISSING:
            ck.missing(f"{p}.modes", "a list of modes, each {gain, frequency_hz, damping}")
        elif not isinstance(modes, list) or not modes or not all(isinstance(m, dict) for m in modes):
            ck.bad(f"{p}.modes", modes, "a list of modes, each a table {gain, frequency_hz, damping} ([[plant.modes]])")
        else:
            for i, m in enumerate(modes):
                mp = f"{p}.modes[{i}]"
                ck.keys(m, mp, ["gain", "frequency_hz", "damping"])
                g = ck.number(m, "gain", mp, required=True, what="the modal gain (a number, not 0)")
                if g == 0.0:
                    ck.bad(f"{mp}.gain", 0.0, "a modal gain that is not 0 (a mode with gain 0 cannot be seen or moved by the input)")
                    g = _MISSING
                f = ck.number(m, "frequency_hz", mp, required=True, ge=0, what="the natural frequency in Hz, >= 0 (0 for a rigid-body mode)")
                z = ck.number(m, "damping", mp, default=0.0, ge=0, what="the damping ratio, >= 0")
                if all(isinstance(x, float) for x in (g, f, z)):
                    out.append(ModeSpec(g, f, z))
            if len(out) == len(modes):
                freqs = [round(mm.frequency_hz, 12) for mm in out]
                dups = {x for x in freqs if freqs.count(x) > 1}
                for d in sorted(dups):
                    idx = [i for i, x in enumerate(freqs) if x == d]
                    same_z = {round(out[i].damping, 12) for i in idx}
                    if len(same_z) < len(idx):
                        ck.note(f"{p}.modes", f"modes {idx} have the same frequency {d} Hz and damping: "
                                "the input can move only their sum (uncontrollable); merge them into one mode with the summed gain")
        kw["modes"] = tuple(out) if len(out) == len(modes if isinstance(modes, list) else []) else _MISSING
    if any(v is _MISSING for v in (kind, time, ts, delay, tpi, unit)) or any(v is _MISSING for v in kw.values()):
        return _MISSING
    return PlantSpec(kind=kind, time=time, ts=ts, input_delay=delay, tpi=tpi, output_unit=unit, **kw)


def _square_weight(ck: _Checker, kp: str, v: Any, n: int | None, what: str) -> Any:
    """A weight: scalar (times I), a list (diagonal) or a list of rows."""
    if isinstance(v, (int, float)) and not isinstance(v, bool):
        return ck.check_number(kp, v, ge=0, what=f"{what}: a number >= 0, a diagonal list or a matrix")
    if isinstance(v, list) and v and all(isinstance(x, (int, float)) and not isinstance(x, bool) for x in v):
        d = ck.vector(kp, v, size=n, what=f"{what} (diagonal)")
        if isinstance(d, tuple) and any(x < 0 for x in d):
            return ck.bad(kp, v, f"{what}: diagonal entries >= 0")
        return d
    return ck.matrix(kp, v, rows=n, cols=n, what=what)


def _target(ck: _Checker, doc: dict, plant: PlantSpec | _Missing) -> TargetSpec | _Missing:
    t = ck.table(doc, "target", "", required=True, what="the target filter loop (Kalman weights or a crossover)")
    if not isinstance(t, dict):
        return _MISSING
    p = "target"
    method = ck.choice(t, "method", p, ["kalman", "crossover"], required=True,
                       what=" ('kalman': dlqe weights G, Q, R as listing C.2; 'crossover': a requested crossover in rad/s)")
    allowed = {"kalman": ["method", "G", "Q", "R"], "crossover": ["method", "crossover", "G"]}
    ck.keys(t, p, allowed.get(method, ["method", "G", "Q", "R", "crossover"]))
    n = plant.n_design if isinstance(plant, PlantSpec) else None
    G: Any = "input"
    if "G" in t:
        if t["G"] == "input":
            G = "input"
        elif isinstance(t["G"], list) and t["G"] and all(isinstance(x, (int, float)) and not isinstance(x, bool) for x in t["G"]):
            G = ck.vector(f"{p}.G", t["G"], size=n, what="the noise input matrix G: 'input' (noise at the plant input, G = B), a diagonal list (one entry per design state)")
        else:
            G = ck.matrix(f"{p}.G", t["G"], rows=n, what="the noise input matrix G ('input', a diagonal list or a matrix with one row per design state)")
    R = ck.number(t, "R", p, default=1.0, gt=0, what="the measurement noise weight R, a number > 0")
    Q: Any = None
    cross = None
    if method == "kalman":
        if "Q" not in t:
            Q = ck.missing(f"{p}.Q", "the process noise weight Q (number, diagonal list or matrix)")
        else:
            q = G if isinstance(G, tuple) and G and not isinstance(G[0], tuple) else None
            nq = (len(G) if isinstance(G, tuple) and q is not None else (len(G[0]) if isinstance(G, tuple) else 1))
            Q = _square_weight(ck, f"{p}.Q", t["Q"], nq if not isinstance(t["Q"], (int, float)) else None, "the process noise weight Q")
    elif method == "crossover":
        ts = plant.ts if isinstance(plant, PlantSpec) else None
        cross = ck.number(t, "crossover", p, required=True, gt=0, what="the target loop crossover in rad/s, a number > 0")
        if isinstance(cross, float) and ts and cross >= math.pi / ts:
            ck.bad(f"{p}.crossover", cross, f"a crossover below the Nyquist frequency pi/plant.ts = {math.pi / ts:.6g} rad/s")
            cross = _MISSING
    if any(v is _MISSING for v in (method, G, Q, R, cross)):
        return _MISSING
    return TargetSpec(method=method, G=G, Q=Q, R=R, crossover=cross)


def _dvsc(ck: _Checker, doc: dict) -> DvscSpec | _Missing:
    t = ck.table(doc, "dvsc", "", required=True, what="three of alpha, dt, phi, K, gamma, epsilon")
    if not isinstance(t, dict):
        return _MISSING
    p = "dvsc"
    ck.keys(t, p, [*_DVSC_KEYS, "switching"])
    given: dict[str, float] = {}
    ok = True
    ranges = {
        "alpha": dict(gt=-1, lt=1, what="the real sliding eigenvalue alpha = 1 - K/phi, inside (-1, 1) and not 0 (eq. 2.47)"),
        "dt": dict(gt=0, what="the sampling period dt in seconds, > 0"),
        "phi": dict(gt=0, what="the boundary layer thickness phi, > 0"),
        "K": dict(gt=0, what="the sliding gain K, > 0"),
        "gamma": dict(gt=0, what="the uncertainty bound gamma, > 0 (eq. 2.45)"),
        "epsilon": dict(gt=0, what="the design constant epsilon, > 0 (eq. 2.46)"),
    }
    for k in _DVSC_KEYS:
        if k in t:
            v = ck.number(t, k, p, **ranges[k])
            if k == "alpha" and v == 0.0:
                v = ck.bad(f"{p}.alpha", 0.0, ranges["alpha"]["what"])
            if v is _MISSING:
                ok = False
            else:
                given[k] = v
    switching = ck.choice(t, "switching", p, ["sat", "sgn"], default="sat")
    named = [k for k in _DVSC_KEYS if k in t]
    if len(named) != 3:
        ck.note(p, f"gives {len(named)} of alpha, dt, phi, K, gamma, epsilon ({', '.join(named) or 'none'}); "
                "give exactly three (the constraint equations 2.42-2.44 fix the other three), e.g. alpha, dt and phi")
        ok = False
    if not ok or switching is _MISSING:
        return _MISSING
    return DvscSpec(given=given, switching=switching)


def _hyperplane(ck: _Checker, doc: dict, plant, dvsc) -> HyperplaneSpec | _Missing:
    t = ck.table(doc, "hyperplane", "", required=True, what="the hyperplane method")
    if not isinstance(t, dict):
        return _MISSING
    p = "hyperplane"
    method = ck.choice(t, "method", p, ["qltr", "lqr", "placement"], required=True,
                       what=" (qltr: Qd = rho C'C with Section 4.5's recovery; lqr: a given Qd with preset alpha; placement: closed-loop poles)")
    allowed = {
        "qltr": ["method", "rho", "lqr_method", "auto"],
        "lqr": ["method", "Qd", "R", "lqr_method"],
        "placement": ["method", "poles", "domain"],
    }
    ck.keys(t, p, allowed.get(method, sorted({k for v in allowed.values() for k in v})))
    n = plant.n_design if isinstance(plant, PlantSpec) else None
    kw: dict[str, Any] = {}
    lqm = ck.choice(t, "lqr_method", p, ["constrained", "least_squares"], default="constrained",
                    what=" (the nearest Q >= 0, or the unconstrained least-squares Q)")
    kw["lqr_method"] = lqm
    if method == "qltr":
        if "rho" not in t:
            kw["rho"] = ck.missing(f"{p}.rho", "a list of rho > 0 (Qd = rho C'C) or \"auto\"")
        elif t["rho"] == "auto":
            kw["rho"] = "auto"
        elif isinstance(t["rho"], str):
            kw["rho"] = ck.bad(f"{p}.rho", t["rho"], "a list of rho > 0 or \"auto\"")
        else:
            r = ck.vector(f"{p}.rho", t["rho"], what="a list of rho > 0 or \"auto\"")
            if isinstance(r, tuple) and any(x <= 0 for x in r):
                r = ck.bad(f"{p}.rho", t["rho"], "rho values > 0 (Qd = rho C'C must be >= 0 and not 0)")
            kw["rho"] = r
        a = ck.table(t, "auto", p, required=False, what="auto-rho options")
        if isinstance(a, dict):
            ap = f"{p}.auto"
            ck.keys(a, ap, ["tolerance_db", "rho_min", "rho_max", "refine"])
            tol = ck.number(a, "tolerance_db", ap, default=DEFAULT_TOLERANCE_DB, lt=0,
                            what="the allowed relative recovery error below the target crossover in dB, < 0 (e.g. -20 = 10 %)")
            lo = ck.number(a, "rho_min", ap, default=1.0, gt=0, what="the smallest rho to try, > 0")
            hi = ck.number(a, "rho_max", ap, default=1e20, gt=0, what="the largest rho to try, > 0")
            ref = ck.integer(a, "refine", ap, default=6, ge=0, what="bisection steps after the decade scan, an integer >= 0")
            if isinstance(lo, float) and isinstance(hi, float) and lo >= hi:
                ck.note(ap, f"rho_min = {lo:g} is not below rho_max = {hi:g}")
                lo = _MISSING
            if kw.get("rho") != "auto" and "rho" in t:
                ck.note(ap, "auto-rho options given but hyperplane.rho is not \"auto\"")
            if not any(v is _MISSING for v in (tol, lo, hi, ref)):
                kw["auto"] = AutoRhoSpec(tol, lo, hi, ref)
            else:
                kw["auto"] = _MISSING
        elif a is _MISSING:
            kw["auto"] = _MISSING
    elif method == "lqr":
        kw["Qd"] = _square_weight(ck, f"{p}.Qd", t["Qd"], n if not isinstance(t["Qd"], (int, float)) else None, "the desired state weight Qd") if "Qd" in t else ck.missing(f"{p}.Qd", "the desired state weight Qd (diagonal list or matrix)")
        kw["R"] = ck.number(t, "R", p, default=1.0, gt=0, what="the control weight R, > 0")
    elif method == "placement":
        domain = ck.choice(t, "domain", p, ["z", "s"], default="z", what=" (z: discrete poles; s: continuous poles mapped by exp(s ts))")
        kw["domain"] = domain
        if "poles" not in t:
            kw["poles"] = ck.missing(f"{p}.poles", "the closed-loop poles (numbers or [re, im] pairs)")
        else:
            poles = ck.complex_list(f"{p}.poles", t["poles"])
            if isinstance(poles, tuple) and n is not None and len(poles) not in (n, n - 1):
                poles = ck.bad(f"{p}.poles", t["poles"], f"{n} poles (one per design state; the real one at dvsc.alpha may be left out, then {n - 1})")
            if isinstance(poles, tuple):
                reals = [q for q in poles if q.imag != 0]
                for q in reals:
                    if not any(abs(q.conjugate() - r) <= 1e-12 * max(1, abs(q)) for r in poles):
                        ck.note(f"{p}.poles", f"pole {q} has no complex-conjugate partner; complex poles come in pairs")
                        poles = _MISSING
                        break
            if isinstance(poles, tuple) and domain == "z":
                for q in poles:
                    if abs(q) >= 1:
                        ck.bad(f"{p}.poles", t["poles"], f"discrete poles inside the unit circle (|{q}| = {abs(q):.4g} >= 1)")
                        poles = _MISSING
                        break
            if isinstance(poles, tuple) and domain == "s":
                for q in poles:
                    if q.real >= 0:
                        ck.bad(f"{p}.poles", t["poles"], f"continuous poles in the open left half plane ({q} has real part >= 0)")
                        poles = _MISSING
                        break
            kw["poles"] = poles
    if method is _MISSING or any(v is _MISSING for v in kw.values()):
        return _MISSING
    return HyperplaneSpec(method=method, **kw)


def _model_table(ck: _Checker, m: Any, kp: str, *, allow_windage: bool) -> DisturbanceModelSpec | _Missing:
    kinds = ["windage", "tf", "ss"] if allow_windage else ["tf", "ss"]
    if not isinstance(m, dict):
        return ck.bad(kp, m, f"a table with kind = {' | '.join(repr(k) for k in kinds)}")
    kind = ck.choice(m, "kind", kp, kinds, required=True, what=" (the disturbance model)")
    allowed = {"windage": ["kind", "parameters"], "tf": ["kind", "num", "den", "time"], "ss": ["kind", "A", "B", "C", "D", "time"]}
    ck.keys(m, kp, allowed.get(kind, sorted({k for v in allowed.values() for k in v})))
    time = ck.choice(m, "time", kp, ["continuous", "discrete"], default="continuous")
    if kind == "windage":
        params = m.get("parameters", {})
        names = None
        try:
            import dataclasses

            from .. import models as M

            names = [f.name for f in dataclasses.fields(M.WindageParameters)]
        except Exception:
            pass
        clean = {}
        if not isinstance(params, dict):
            ck.bad(f"{kp}.parameters", params, "a table of windage parameters (Table 2.1, mismatch factors f1, f2, z)")
        else:
            for k, v in params.items():
                if names is not None and k not in names:
                    near = difflib.get_close_matches(k, names, n=1, cutoff=0.5)
                    hint = f" (did you mean '{near[0]}'?)" if near else ""
                    ck.note(f"{kp}.parameters.{k}", f"unknown windage parameter{hint}; valid: {', '.join(names)}")
                    continue
                val = ck.check_number(f"{kp}.parameters.{k}", v)
                if val is not _MISSING:
                    clean[k] = val
        return DisturbanceModelSpec(kind="windage", parameters=clean)
    if kind == "tf":
        num = ck.vector(f"{kp}.num", m["num"]) if "num" in m else ck.missing(f"{kp}.num", "numerator coefficients")
        den = ck.vector(f"{kp}.den", m["den"], min_size=2) if "den" in m else ck.missing(f"{kp}.den", "denominator coefficients (degree >= 1)")
        if isinstance(num, tuple) and isinstance(den, tuple):
            if den[0] == 0:
                den = ck.bad(f"{kp}.den", list(den), "a leading coefficient that is not 0")
            elif len(num) > len(den):
                num = ck.note(f"{kp}.num", "has a higher degree than den: the disturbance model must be proper")
        if any(v is _MISSING for v in (num, den, time)):
            return _MISSING
        return DisturbanceModelSpec(kind="tf", num=num, den=den, time=time)
    if kind == "ss":
        A = ck.matrix(f"{kp}.A", m["A"]) if "A" in m else ck.missing(f"{kp}.A", "the state matrix")
        n = len(A) if isinstance(A, tuple) else None
        if isinstance(A, tuple) and len(A) != len(A[0]):
            A = ck.bad(f"{kp}.A", m["A"], "a square matrix")
        Bv = m.get("B", _MISSING)
        if isinstance(Bv, list) and Bv and all(isinstance(x, (int, float)) and not isinstance(x, bool) for x in Bv):
            Bv = [[x] for x in Bv]
        B = ck.matrix(f"{kp}.B", Bv, rows=n, cols=1) if Bv is not _MISSING else ck.missing(f"{kp}.B", "the noise input column")
        C = ck.matrix(f"{kp}.C", m["C"], rows=1, cols=n) if "C" in m else ck.missing(f"{kp}.C", "the output row")
        D = ck.matrix(f"{kp}.D", m["D"], rows=1, cols=1) if "D" in m else ((0.0,),)
        if any(v is _MISSING for v in (A, B, C, D, time)):
            return _MISSING
        return DisturbanceModelSpec(kind="ss", A=A, B=B, C=C, D=D, time=time)
    return _MISSING


def _observer(ck: _Checker, doc: dict, plant) -> ObserverSpec | _Missing:
    t = ck.table(doc, "observer", "", required=False, what="observer form and augmentation")
    if t is None:
        return ObserverSpec()
    if not isinstance(t, dict):
        return _MISSING
    p = "observer"
    ck.keys(t, p, ["form", "augmentation", "feedforward", "disturbance", "poles", "disturbance_weight"])
    form = ck.choice(t, "form", p, ["prediction"], default="prediction",
                     what=" (the qLTR hyperplane uses the prediction observer, Section 1.3)")
    aug = ck.choice(t, "augmentation", p, ["none", "bias", "disturbance-state"], default="none",
                    what=" (none; bias: eqs. 2.26-2.27; disturbance-state: eqs. 2.31-2.32 with observer.disturbance)")
    ff = ck.boolean(t, "feedforward", p, default=aug not in ("none", _MISSING))
    dist = None
    if aug == "disturbance-state":
        if "disturbance" not in t:
            dist = ck.missing(f"{p}.disturbance", "the disturbance model table (kind = 'windage', 'tf' or 'ss') for augmentation 'disturbance-state'")
        else:
            dist = _model_table(ck, t["disturbance"], f"{p}.disturbance", allow_windage=True)
    elif "disturbance" in t and aug is not _MISSING:
        ck.note(f"{p}.disturbance", f"a disturbance model is only used with observer.augmentation = 'disturbance-state' (got {aug!r})")
    poles = None
    weight = None
    if aug in ("bias", "disturbance-state"):
        if "poles" in t:
            poles = ck.complex_list(f"{p}.poles", t["poles"])
            if isinstance(poles, tuple) and any(abs(q) >= 1 for q in poles):
                poles = ck.bad(f"{p}.poles", t["poles"], "discrete observer poles inside the unit circle")
        if "disturbance_weight" in t:
            weight = ck.number(t, "disturbance_weight", p, gt=0, what="the process-noise weight of the disturbance states, > 0")
        if "poles" in t and "disturbance_weight" in t:
            ck.note(p, "give observer.poles or observer.disturbance_weight, not both")
        if "poles" not in t and "disturbance_weight" not in t:
            ck.missing(f"{p}.poles", f"the augmented observer's poles (observer.poles, one per augmented state) or observer.disturbance_weight "
                       f"(Kalman weight of the disturbance states) for augmentation {aug!r}")
            weight = _MISSING
    else:
        for k in ("poles", "disturbance_weight"):
            if k in t and aug is not _MISSING:
                ck.note(f"{p}.{k}", "only used with observer.augmentation = 'bias' or 'disturbance-state' "
                        "(without augmentation the observer gain is the target filter's H)")
        if ff is True:
            ck.note(f"{p}.feedforward", "= true needs a disturbance estimate: set observer.augmentation to 'bias' or 'disturbance-state'")
    if any(v is _MISSING for v in (form, aug, ff, dist, poles, weight)):
        return _MISSING
    return ObserverSpec(form=form, augmentation=aug, feedforward=ff, disturbance=dist, poles=poles, disturbance_weight=weight)


def _signal(ck: _Checker, d: Any, kp: str, *, sensor: bool = False) -> SignalSpec | _Missing:
    kinds = ["noise"] if sensor else ["bias", "sinusoids", "noise"]
    if not isinstance(d, dict):
        return ck.bad(kp, d, f"a table with kind = {' | '.join(repr(k) for k in kinds)}" if not sensor else "a table {std, seed}")
    if sensor:
        ck.keys(d, kp, ["std", "seed"])
        std = ck.number(d, "std", kp, required=True, ge=0, what="the sensor noise standard deviation (plant output units), >= 0")
        seed = ck.integer(d, "seed", kp, default=0, ge=0, what="a seed, an integer >= 0")
        if std is _MISSING or seed is _MISSING:
            return _MISSING
        return SignalSpec(kind="noise", std=std, seed=seed)
    kind = ck.choice(d, "kind", kp, kinds, required=True, what=" (an input disturbance)")
    allowed = {
        "bias": ["kind", "value"],
        "sinusoids": ["kind", "amplitudes", "frequencies_hz", "phases_deg"],
        "noise": ["kind", "std", "seed", "model"],
    }
    ck.keys(d, kp, allowed.get(kind, sorted({k for v in allowed.values() for k in v})))
    if kind == "bias":
        v = ck.number(d, "value", kp, required=True, what="the constant input bias (plant input units)")
        return _MISSING if v is _MISSING else SignalSpec(kind="bias", value=v)
    if kind == "sinusoids":
        amp = ck.vector(f"{kp}.amplitudes", d["amplitudes"]) if "amplitudes" in d else ck.missing(f"{kp}.amplitudes", "a list of amplitudes")
        fr = ck.vector(f"{kp}.frequencies_hz", d["frequencies_hz"]) if "frequencies_hz" in d else ck.missing(f"{kp}.frequencies_hz", "a list of frequencies in Hz")
        ph = ck.vector(f"{kp}.phases_deg", d["phases_deg"]) if "phases_deg" in d else None
        if isinstance(amp, tuple) and isinstance(fr, tuple) and len(amp) != len(fr):
            ck.note(kp, f"amplitudes has {len(amp)} entries but frequencies_hz has {len(fr)}; give one amplitude per frequency")
            amp = _MISSING
        if isinstance(ph, tuple) and isinstance(fr, tuple) and len(ph) != len(fr):
            ck.note(f"{kp}.phases_deg", f"has {len(ph)} entries; give one phase per frequency ({len(fr)})")
            ph = _MISSING
        if isinstance(fr, tuple) and any(f < 0 for f in fr):
            fr = ck.bad(f"{kp}.frequencies_hz", list(fr), "frequencies >= 0")
        if any(v is _MISSING for v in (amp, fr, ph)):
            return _MISSING
        return SignalSpec(kind="sinusoids", amplitudes=amp, frequencies_hz=fr, phases_deg=ph or tuple(0.0 for _ in fr))
    if kind == "noise":
        std = ck.number(d, "std", kp, required=True, ge=0, what="the white-noise standard deviation, >= 0")
        seed = ck.integer(d, "seed", kp, default=None, ge=0, what="a seed, an integer >= 0")
        if "seed" not in d:
            ck.missing(f"{kp}.seed", "a seed (an integer >= 0) so that runs repeat bit for bit")
            seed = _MISSING
        model = None
        if "model" in d:
            model = _model_table(ck, d["model"], f"{kp}.model", allow_windage=True)
        if any(v is _MISSING for v in (std, seed, model)):
            return _MISSING
        return SignalSpec(kind="noise", std=std, seed=seed, model=model)
    return _MISSING


def _scenarios(ck: _Checker, doc: dict, plant) -> tuple | _Missing:
    if "scenarios" not in doc:
        return ()
    lst = doc["scenarios"]
    if not isinstance(lst, list) or not all(isinstance(s, dict) for s in lst):
        ck.bad("scenarios", lst, "an array of tables [[scenarios]]")
        return _MISSING
    out = []
    names: set[str] = set()
    ok = True
    n = plant.n_design if isinstance(plant, PlantSpec) else None
    for i, s in enumerate(lst):
        kp = f"scenarios[{i}]"
        kind = ck.choice(s, "kind", kp, ["step", "seek", "initial"], required=True,
                         what=" (step: set-point jump; seek: shaped trajectory; initial: regulation from an initial condition)")
        allowed = ["name", "kind", "duration", "disturbances", "sensor_noise", "settle_tolerance", "observer_initial_state"]
        allowed += {"step": ["amplitude"], "seek": ["amplitude", "trajectory"], "initial": ["initial_state", "initial_output"]}.get(kind, ["amplitude", "trajectory", "initial_state", "initial_output"])
        ck.keys(s, kp, allowed)
        name = ck.string(s, "name", kp, required=True, what="a scenario name (a non-empty string)")
        if isinstance(name, str):
            if name in names:
                ck.bad(f"{kp}.name", name, "a name not used by another scenario")
                name = _MISSING
            names.add(name if isinstance(name, str) else "")
        dur = ck.number(s, "duration", kp, required=True, gt=0, what="the simulated time in seconds, > 0")
        if isinstance(dur, float) and isinstance(plant, PlantSpec) and dur / plant.ts > 2e6:
            dur = ck.bad(f"{kp}.duration", dur, f"at most 2e6 samples ({2e6 * plant.ts:g} s at plant.ts = {plant.ts:g})")
        if isinstance(dur, float) and isinstance(plant, PlantSpec) and dur < 2 * plant.ts:
            dur = ck.bad(f"{kp}.duration", dur, f"at least two samples ({2 * plant.ts:g} s)")
        tol = ck.number(s, "settle_tolerance", kp, default=0.02, gt=0, lt=1, what="the settling band as a fraction, in (0, 1)")
        kw: dict[str, Any] = {}
        unit = "tracks" if isinstance(plant, PlantSpec) and plant.tpi else "plant output units"
        if kind in ("step", "seek"):
            kw["amplitude"] = ck.number(s, "amplitude", kp, required=True, what=f"the set-point change in {unit}, not 0")
            if kw["amplitude"] == 0.0:
                kw["amplitude"] = ck.bad(f"{kp}.amplitude", 0.0, f"a set-point change in {unit} that is not 0")
        if kind == "seek":
            tr = s.get("trajectory", {})
            tp = f"{kp}.trajectory"
            if not isinstance(tr, dict):
                kw["trajectory"] = ck.bad(tp, tr, "a table {zeta, wn, tau}")
            else:
                ck.keys(tr, tp, ["zeta", "wn", "tau"])
                z = ck.number(tr, "zeta", tp, default=0.96, gt=0, what="the trajectory damping ratio, > 0")
                wn = ck.number(tr, "wn", tp, default=4000 / (0.96 * 0.4), gt=0, what="the trajectory natural frequency in rad/s, > 0")
                tau = ck.number(tr, "tau", tp, default=None, gt=0, what="the trajectory filter time constant in s, > 0")
                kw["trajectory"] = _MISSING if _MISSING in (z, wn, tau) else TrajectorySpec(z, wn, tau)
        if kind == "initial":
            if ("initial_state" in s) == ("initial_output" in s):
                ck.note(kp, "an 'initial' scenario needs exactly one of initial_state (one entry per design state) "
                        f"or initial_output (in {unit})")
                ok = False
            if "initial_state" in s:
                kw["initial_state"] = ck.vector(f"{kp}.initial_state", s["initial_state"], size=n,
                                                what="the initial plant state (one entry per design state)")
            if "initial_output" in s:
                kw["initial_output"] = ck.number(s, "initial_output", kp, what=f"the initial output in {unit}")
        dl = s.get("disturbances", [])
        sigs = []
        if not isinstance(dl, list):
            ck.bad(f"{kp}.disturbances", dl, "an array of tables [[scenarios.disturbances]]")
            ok = False
        else:
            for j, d in enumerate(dl):
                sg = _signal(ck, d, f"{kp}.disturbances[{j}]")
                if sg is _MISSING:
                    ok = False
                else:
                    sigs.append(sg)
        sn = None
        if "sensor_noise" in s:
            sn = _signal(ck, s["sensor_noise"], f"{kp}.sensor_noise", sensor=True)
        if "observer_initial_state" in s:
            ck.vector(f"{kp}.observer_initial_state", s["observer_initial_state"])
        if any(v is _MISSING for v in (kind, name, dur, tol, sn, *kw.values())):
            ok = False
            continue
        out.append(ScenarioSpec(name=name, kind=kind, duration=dur, disturbances=tuple(sigs), sensor_noise=sn,
                                settle_tolerance=tol, **kw))
    return tuple(out) if ok else _MISSING


def _plant_paths(plant: PlantSpec) -> dict[str, float]:
    """Every perturbable plant value by key path -> nominal value."""
    out: dict[str, float] = {"plant.input_delay": plant.input_delay}
    if plant.kind == "model":
        try:
            import dataclasses

            from .. import models as M

            cls = {"disk-drive": M.DiskDriveParameters, "goh": M.GohParameters}[plant.model]
            d = cls()
            for f in dataclasses.fields(cls):
                if f.name in ("ts", "tpi"):
                    continue
                v = getattr(d, f.name)
                if isinstance(v, (int, float)) and not isinstance(v, bool):
                    out[f"plant.parameters.{f.name}"] = float(plant.parameters.get(f.name, v))
        except Exception:
            for k, v in plant.parameters.items():
                out[f"plant.parameters.{k}"] = v
    elif plant.kind == "tf":
        for i, v in enumerate(plant.num):
            out[f"plant.num[{i}]"] = v
        for i, v in enumerate(plant.den):
            out[f"plant.den[{i}]"] = v
    elif plant.kind == "ss":
        for name in "ABC":
            M_ = getattr(plant, name)
            for i, r in enumerate(M_):
                for j, v in enumerate(r):
                    out[f"plant.{name}[{i}][{j}]"] = v
    elif plant.kind == "modes":
        for i, m in enumerate(plant.modes):
            out[f"plant.modes[{i}].gain"] = m.gain
            out[f"plant.modes[{i}].frequency_hz"] = m.frequency_hz
            out[f"plant.modes[{i}].damping"] = m.damping
    return out


def _family(ck: _Checker, doc: dict, plant, scenarios) -> FamilySpec | None | _Missing:
    t = ck.table(doc, "family", "", required=False, what="plant perturbations for robustness")
    if t is None:
        return None
    if not isinstance(t, dict):
        return _MISSING
    p = "family"
    ck.keys(t, p, ["perturb", "grid", "members", "scenarios"])
    perturb = ck.choice(t, "perturb", p, ["relative", "absolute"], default="relative",
                        what=" (relative: values multiply the nominal value; absolute: values replace it)")
    paths = _plant_paths(plant) if isinstance(plant, PlantSpec) else None
    ok = True

    def check_path(kp: str, path: str) -> bool:
        if paths is None:
            return False
        if path not in paths:
            near = difflib.get_close_matches(path, list(paths), n=1, cutoff=0.6)
            hint = f" (did you mean '{near[0]}'?)" if near else ""
            ck.note(kp, f"'{path}' is not a plant value that can be perturbed{hint}; "
                    f"e.g. {', '.join(list(paths)[:4])}")
            return False
        return True

    def check_value(kp: str, path: str, v: Any) -> Any:
        if isinstance(v, bool) or not isinstance(v, (int, float)) or not math.isfinite(v):
            return ck.bad(kp, v, "a number" + (" (a factor on the nominal value)" if perturb == "relative" else ""))
        v = float(v)
        nominal = paths[path]
        actual = nominal * v if perturb == "relative" else v
        if path == "plant.input_delay" and not (0 <= actual < 1):
            return ck.bad(kp, v, f"an input delay fraction in [0, 1) (this gives {actual:g})")
        if path.endswith(".frequency_hz") and actual < 0:
            return ck.bad(kp, v, "a frequency >= 0")
        if path.endswith(".damping") and actual < 0:
            return ck.bad(kp, v, "a damping ratio >= 0")
        if path.endswith(".gain") and actual == 0:
            return ck.bad(kp, v, "a modal gain that is not 0")
        if path == "plant.input_delay" and isinstance(plant, PlantSpec) and (plant.input_delay > 0) != (actual > 0):
            return ck.bad(kp, v, "a delay that keeps the design model's size: nonzero if plant.input_delay is, zero if it is zero")
        return v

    members: list[FamilyMember] = []
    grid = t.get("grid")
    if grid is not None:
        if not isinstance(grid, dict) or not grid:
            ck.bad(f"{p}.grid", grid, 'a table of "key path" = [values], e.g. "plant.modes[1].frequency_hz" = [0.9, 1.1]')
            ok = False
        else:
            axes = []
            for path, vals in grid.items():
                kp = f'{p}.grid."{path}"'
                if not check_path(kp, path):
                    ok = False
                    continue
                if not isinstance(vals, list) or not vals:
                    ck.bad(kp, vals, "a non-empty list of values")
                    ok = False
                    continue
                cv = [check_value(f"{kp}[{i}]", path, v) for i, v in enumerate(vals)]
                if _MISSING in cv:
                    ok = False
                    continue
                axes.append((path, cv))
            if ok:
                count = math.prod(len(v) for _, v in axes)
                if count > 400:
                    ck.note(f"{p}.grid", f"makes {count} members; at most 400 (use fewer values or family.members)")
                    ok = False
                else:
                    for combo in itertools.product(*[v for _, v in axes]):
                        ch = {path: val for (path, _), val in zip(axes, combo)}
                        label = ", ".join(f"{k.removeprefix('plant.')}={v:g}" for k, v in ch.items())
                        members.append(FamilyMember(name=label, changes=ch))
    ml = t.get("members")
    if ml is not None:
        if not isinstance(ml, list) or not all(isinstance(m, dict) for m in ml):
            ck.bad(f"{p}.members", ml, "an array of tables [[family.members]], each with a name and \"key path\" = value")
            ok = False
        else:
            for i, m in enumerate(ml):
                kp = f"{p}.members[{i}]"
                name = m.get("name", f"member {i}")
                if not isinstance(name, str):
                    ck.bad(f"{kp}.name", name, "a string")
                    ok = False
                ch = {}
                for path, v in m.items():
                    if path == "name":
                        continue
                    if not check_path(f'{kp}."{path}"', path):
                        ok = False
                        continue
                    cv = check_value(f'{kp}."{path}"', path, v)
                    if cv is _MISSING:
                        ok = False
                    else:
                        ch[path] = cv
                if not ch and ok:
                    ck.note(kp, "changes nothing; give at least one \"key path\" = value")
                    ok = False
                members.append(FamilyMember(name=str(name), changes=ch))
    if grid is None and ml is None:
        ck.missing(f"{p}.grid", "family.grid (a grid of perturbations) or family.members (a list)")
        ok = False
    sc = None
    if "scenarios" in t:
        v = t["scenarios"]
        if not isinstance(v, list) or not all(isinstance(x, str) for x in v):
            ck.bad(f"{p}.scenarios", v, "a list of scenario names")
            ok = False
        elif scenarios is not None:
            known = list(scenarios)
            for x in v:
                if x not in known:
                    near = difflib.get_close_matches(x, known, n=1, cutoff=0.5)
                    hint = f" (did you mean '{near[0]}'?)" if near else ""
                    ck.note(f"{p}.scenarios", f"'{x}' is not a scenario name{hint}; scenarios are: {', '.join(known) or 'none'}")
                    ok = False
            sc = tuple(v)
    if not ok or perturb is _MISSING:
        return _MISSING
    return FamilySpec(perturb=perturb, members=tuple(members), scenarios=sc)


def _range_or_list(ck: _Checker, kp: str, v: Any, *, log: bool, what: str) -> Any:
    if isinstance(v, dict):
        ck.keys(v, kp, ["start", "stop", "num"])
        a = ck.number(v, "start", kp, required=True, gt=0 if log else None, what="the first value" + (" (> 0)" if log else ""))
        b = ck.number(v, "stop", kp, required=True, gt=0 if log else None, what="the last value" + (" (> 0)" if log else ""))
        n = ck.integer(v, "num", kp, default=None, ge=1, what="the number of values, an integer >= 1")
        if "num" not in v:
            n = ck.missing(f"{kp}.num", "the number of values, an integer >= 1")
        if _MISSING in (a, b, n):
            return _MISSING
        if n == 1:
            return (a,)
        if log:
            la, lb = math.log10(a), math.log10(b)
            return tuple(10 ** (la + (lb - la) * i / (n - 1)) for i in range(n))
        return tuple(a + (b - a) * i / (n - 1) for i in range(n))
    return ck.vector(kp, v, what=what + " (a list, or a table {start, stop, num})")


def _sweep(ck: _Checker, doc: dict, dvsc, hyper, scenarios) -> SweepSpec | None | _Missing:
    t = ck.table(doc, "sweep", "", required=False, what="an alpha x rho grid")
    if t is None:
        return None
    if not isinstance(t, dict):
        return _MISSING
    p = "sweep"
    ck.keys(t, p, ["alpha", "rho", "scenario"])
    alpha = _range_or_list(ck, f"{p}.alpha", t["alpha"], log=False, what="alpha values") if "alpha" in t else ck.missing(f"{p}.alpha", "a list of alpha values in (-1, 1), not 0")
    if isinstance(alpha, tuple):
        for a in alpha:
            if not (-1 < a < 1) or a == 0:
                alpha = ck.bad(f"{p}.alpha", list(alpha), f"alpha values inside (-1, 1) and not 0 (eq. 2.47); {a:g} is not")
                break
    rho = _range_or_list(ck, f"{p}.rho", t["rho"], log=True, what="rho values > 0") if "rho" in t else ck.missing(f"{p}.rho", "a list of rho values > 0")
    if isinstance(rho, tuple) and any(r <= 0 for r in rho):
        rho = ck.bad(f"{p}.rho", list(rho), "rho values > 0")
    if isinstance(alpha, tuple) and isinstance(rho, tuple) and len(alpha) * len(rho) > 400:
        ck.note(p, f"{len(alpha)} alpha x {len(rho)} rho = {len(alpha) * len(rho)} designs; at most 400")
        alpha = _MISSING
    if isinstance(dvsc, DvscSpec) and "alpha" not in dvsc.given:
        ck.note(p, f"sweeping alpha needs dvsc.alpha among the three given DVSC parameters (given: {', '.join(dvsc.given)}); "
                "the other two are kept and the rest re-solved for each alpha")
    sc = None
    if "scenario" in t:
        sc = ck.string(t, "scenario", p, what="a scenario name (for the settling time)")
        if isinstance(sc, str) and scenarios is not None:
            known = list(scenarios)
            if sc not in known:
                near = difflib.get_close_matches(sc, known, n=1, cutoff=0.5)
                hint = f" (did you mean '{near[0]}'?)" if near else ""
                sc = ck.bad(f"{p}.scenario", sc, f"one of the scenario names{hint}: {', '.join(known) or 'none defined'}")
    if any(v is _MISSING for v in (alpha, rho, sc)):
        return _MISSING
    return SweepSpec(alpha=alpha, rho=rho, scenario=sc)


def _frequency(ck: _Checker, doc: dict, plant) -> FrequencySpec | _Missing:
    t = ck.table(doc, "frequency", "", required=False, what="the frequency grid for loops")
    if t is None:
        return FrequencySpec()
    if not isinstance(t, dict):
        return _MISSING
    p = "frequency"
    ck.keys(t, p, ["w_min", "w_max", "points"])
    a = ck.number(t, "w_min", p, default=None, gt=0, what="the lowest frequency in rad/s, > 0")
    b = ck.number(t, "w_max", p, default=None, gt=0, what="the highest frequency in rad/s, > 0")
    n = ck.integer(t, "points", p, default=600, ge=10, what="the number of frequencies, an integer >= 10")
    if isinstance(n, int) and n > 20000:
        n = ck.bad(f"{p}.points", n, "at most 20000 frequencies")
    if isinstance(a, float) and isinstance(b, float) and a >= b:
        ck.note(p, f"w_min = {a:g} is not below w_max = {b:g}")
        a = _MISSING
    if _MISSING in (a, b, n):
        return _MISSING
    return FrequencySpec(a, b, n)


_TOP_KEYS = ["meta", "plant", "target", "dvsc", "hyperplane", "observer", "scenarios", "family", "sweep", "frequency"]


def read_design_text(path: str | Path) -> tuple[str, dict]:
    """Read and TOML-parse a file; a syntax error becomes a DesignFileError."""
    path = str(path)
    try:
        raw = Path(path).read_bytes()
    except OSError as exc:
        raise DesignFileError(path, [f"{path}: cannot read the file ({exc.strerror or exc})"]) from None
    try:
        text = raw.decode("utf-8")
    except UnicodeDecodeError as exc:
        raise DesignFileError(path, [f"{path}: not UTF-8 text ({exc})"]) from None
    try:
        doc = tomllib.loads(text)
    except tomllib.TOMLDecodeError as exc:
        raise DesignFileError(path, [f"{path}: not valid TOML: {exc}"]) from None
    return path, doc


def parse_design(doc: dict, path: str = "<design>") -> DesignSpec:
    """Validate a parsed design-file dictionary; raise DesignFileError listing every problem."""
    ck = _Checker(path)
    if not isinstance(doc, dict):
        raise DesignFileError(path, [f"{path}: expected a TOML document (a table at top level)"])
    ck.keys(doc, "", _TOP_KEYS)
    meta = doc.get("meta", {})
    name = Path(path).stem
    description = ""
    if not isinstance(meta, dict):
        ck.bad("meta", meta, "a table {name, description}")
    else:
        ck.keys(meta, "meta", ["name", "description"])
        nm = ck.string(meta, "name", "meta", default=name)
        ds = meta.get("description", "")
        if not isinstance(ds, str):
            ck.bad("meta.description", ds, "a string")
        name = nm if isinstance(nm, str) else name
        description = ds if isinstance(ds, str) else ""
    plant = _plant(ck, doc)
    target = _target(ck, doc, plant)
    dvsc = _dvsc(ck, doc)
    hyper = _hyperplane(ck, doc, plant, dvsc)
    if isinstance(hyper, HyperplaneSpec) and hyper.method == "placement" and isinstance(dvsc, DvscSpec) and "alpha" in dvsc.given:
        a = dvsc.given["alpha"]
        poles = hyper.poles
        if isinstance(plant, PlantSpec):
            zp = [complex(math.exp(q.real * plant.ts) * math.cos(q.imag * plant.ts),
                          math.exp(q.real * plant.ts) * math.sin(q.imag * plant.ts)) if hyper.domain == "s" else q for q in poles]
            if len(poles) == plant.n_design and not any(abs(q - a) <= 1e-9 * max(1.0, abs(a)) and abs(q.imag) == 0 for q in zp):
                ck.note("hyperplane.poles", f"none of the {len(poles)} poles is the real sliding eigenvalue dvsc.alpha = {a:g} "
                        "(placement makes alpha a closed-loop pole, eq. 2.37); include it, or give one pole fewer and it is added")
    observer = _observer(ck, doc, plant)
    scenarios = _scenarios(ck, doc, plant)
    raw = doc.get("scenarios")
    names = ([x.get("name") for x in raw if isinstance(x, dict) and isinstance(x.get("name"), str)]
             if isinstance(raw, list) else [])
    family = _family(ck, doc, plant, names)
    sweep = _sweep(ck, doc, dvsc, hyper, names)
    freq = _frequency(ck, doc, plant)
    if ck.problems:
        raise DesignFileError(path, ck.problems)
    return DesignSpec(
        path=path, name=name, description=description, plant=plant, target=target, dvsc=dvsc,
        hyperplane=hyper, observer=observer, scenarios=scenarios, family=family, sweep=sweep,
        frequency=freq, source=doc,
    )
