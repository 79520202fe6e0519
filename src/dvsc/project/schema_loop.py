"""The controller sections: ``[target]``, ``[dvsc]``, ``[hyperplane]``, ``[observer]``, ``[frequency]``.

``target.method``, ``hyperplane.method``, ``observer.augmentation`` and the
disturbance model's ``kind`` pick one model of a discriminated union each.
Checks against the plant's size are in :mod:`dvsc.project.schema_checks`
(they need two sections); the DVSC constraint equations 2.42-2.47 and the
observer's stability in :mod:`dvsc.project.feasibility`.

Wave 2 (issue 10) adds fixed blocks in series with the controller or the
measured output and output-side disturbances; they get their own sections
beside these (``[[blocks]]``, ``[[disturbances]]``) and a ``[baseline]``
controller, each a union picked by ``kind`` built the same way.
"""

from __future__ import annotations

import difflib
from typing import Annotated, Any, Literal, Union

from pydantic import BeforeValidator, Tag
from pydantic_core import PydanticCustomError

from .. import models as _models
from .schema_base import (
    LIMITS, Bool, Checked, Choice, Int, Num, Poles, bad, fld, is_number, matrix, note, read_matrix, read_vector, section, tag_of, vector,
)

__all__ = [
    "DEFAULT_TOLERANCE_DB",
    "DVSC_KEYS",
    "KalmanTarget",
    "CrossoverTarget",
    "DisturbanceTarget",
    "TargetSpec",
    "DvscSpec",
    "AutoRhoSpec",
    "QltrHyperplane",
    "LqrHyperplane",
    "PlacementHyperplane",
    "HyperplaneSpec",
    "WindageModel",
    "TfModel",
    "SsModel",
    "DisturbanceModelSpec",
    "PlainObserver",
    "BiasObserver",
    "DisturbanceStateObserver",
    "ObserverSpec",
    "FrequencySpec",
]

#: Default auto-rho tolerance: the relative recovery error
#: ``sigma_max(E_o) / sigma_max(C Phi H)`` (eq. 4.7) must stay below this many
#: dB at every grid frequency below the target crossover. -20 dB is a 10 %
#: mismatch, which keeps the compensator loop within about +/-0.9 dB of the target.
DEFAULT_TOLERANCE_DB = -20.0

#: The six DVSC quantities of eqs. 2.42-2.47, three of which a file gives.
DVSC_KEYS = ("alpha", "dt", "phi", "K", "gamma", "epsilon")


def _weight(v: Any) -> Any:
    """A weight: a number >= 0 (times I), a diagonal list or a matrix (sizes checked first)."""
    if is_number(v):
        if not v >= 0 or v != v or abs(v) == float("inf"):
            raise PydanticCustomError("dvsc_field", "{suffix}", {"suffix": ": a number >= 0, a diagonal list or a matrix"})
        return float(v)
    if isinstance(v, (list, tuple)) and v and all(is_number(x) for x in v):
        d = read_vector(v, LIMITS["states"])  # the vector checks
        if any(x < 0 for x in d):
            raise PydanticCustomError("dvsc_field", "{suffix}", {"suffix": ": diagonal entries >= 0"})
        return d
    return read_matrix(v)


#: A weight given as a number (times I), a diagonal list or a matrix.
Weight = Annotated[Union[float, tuple[float, ...], tuple[tuple[float, ...], ...]], BeforeValidator(_weight)]


def _noise_input(v: Any) -> Any:
    if v == "input":
        return "input"
    if isinstance(v, str):
        raise PydanticCustomError("dvsc_field", "{suffix}", {"suffix": ""})
    if isinstance(v, (list, tuple)) and v and all(is_number(x) for x in v):
        return read_vector(v, LIMITS["states"])
    return read_matrix(v)


NoiseInput = Annotated[Union[Literal["input"], tuple[float, ...], tuple[tuple[float, ...], ...]],
                       BeforeValidator(_noise_input)]

_G_TEXT = ("the noise input matrix G: 'input' (noise at the plant input, G = B), a diagonal list (one entry per "
           "design state) or a matrix with one row per design state")


# ----------------------------------------------------------------------------
# [target]
# ----------------------------------------------------------------------------
@section
class KalmanTarget(Checked):
    """Target filter ``dlqe(A, G, C, Q, R)`` with ``H = A M`` (listing C.2)."""

    method: Literal["kalman"] = fld(..., "'kalman': dlqe weights G, Q, R as listing C.2")
    G: NoiseInput = fld("input", _G_TEXT)
    Q: Weight = fld(..., "the process noise weight Q (number, diagonal list or matrix)")
    R: Num = fld(1.0, "the measurement noise weight R, a number > 0", gt=0)

    crossover = None  # for code that reads target.crossover whatever the method


@section
class CrossoverTarget(Checked):
    """Target filter with ``Q`` scaled until the target loop crosses 0 dB at ``crossover``."""

    method: Literal["crossover"] = fld(..., "'crossover': a requested crossover in rad/s")
    crossover: Num = fld(..., "the target loop crossover in rad/s, a number > 0", unit="rad/s", gt=0)
    G: NoiseInput = fld("input", _G_TEXT)

    Q = None  # unit weight, scaled by the crossover search
    R = 1.0


@section
class DisturbanceTarget(Checked):
    """Target filter ``dlqe(A, B, C, Q, R)`` with the weights of the file's ``[[disturbances]]`` (issue 10.1).

    :func:`dvsc.design.implemented.kalman_weights`: ``Q`` is the summed variance of the random input
    (force) disturbances, ``R`` that of the output and sensor ones (white noise of the same variance at
    the controller rate); RRO harmonics and sample files are left out.
    """

    method: Literal["disturbances"] = fld(..., "'disturbances': Kalman weights from the [[disturbances]] statistics")
    q_scale: Num = fld(1.0, "a factor on the process-noise weight Q from the disturbances, > 0 (> 1: a faster "
                       "filter)", gt=0)

    G = "input"
    crossover = None


TargetSpec = Annotated[
    Union[Annotated[KalmanTarget, Tag("kalman")], Annotated[CrossoverTarget, Tag("crossover")],
          Annotated[DisturbanceTarget, Tag("disturbances")]],
    tag_of("method"),
    Choice("method", "'kalman': dlqe weights G, Q, R as listing C.2; 'crossover': a requested crossover in rad/s; "
           "'disturbances': weights from the [[disturbances]]"),
]


# ----------------------------------------------------------------------------
# [dvsc]
# ----------------------------------------------------------------------------
_DVSC_TEXT = {
    "alpha": "the real sliding eigenvalue alpha = 1 - K/phi, inside (-1, 1) and not 0 (eq. 2.47)",
    "dt": "the sampling period dt in seconds, > 0",
    "phi": "the boundary layer thickness phi, > 0",
    "K": "the sliding gain K, > 0",
    "gamma": "the uncertainty bound gamma, > 0 (eq. 2.45)",
    "epsilon": "the design constant epsilon, > 0 (eq. 2.46)",
}


@section
class DvscSpec(Checked):
    """Three of the six DVSC quantities (eqs. 2.42-2.44 fix the other three) and the switching function."""

    alpha: Num | None = fld(None, _DVSC_TEXT["alpha"], gt=-1, lt=1)
    dt: Num | None = fld(None, _DVSC_TEXT["dt"], unit="s", gt=0)
    phi: Num | None = fld(None, _DVSC_TEXT["phi"], unit="sliding-variable units", gt=0)
    K: Num | None = fld(None, _DVSC_TEXT["K"], unit="sliding-variable units", gt=0)
    gamma: Num | None = fld(None, _DVSC_TEXT["gamma"], unit="sliding-variable units", gt=0)
    epsilon: Num | None = fld(None, _DVSC_TEXT["epsilon"], gt=0)
    switching: Literal["sat", "sgn"] = fld("sat", "the switching function, 'sat' (boundary layer) or 'sgn'")

    @classmethod
    def _presence_problems(cls, raw: dict) -> list:
        named = [k for k in DVSC_KEYS if k in raw]
        if len(named) != 3:
            return [note((), f"gives {len(named)} of alpha, dt, phi, K, gamma, epsilon ({', '.join(named) or 'none'}); "
                         "give exactly three (the constraint equations 2.42-2.44 fix the other three), "
                         "e.g. alpha, dt and phi")]
        return []

    def _problems(self) -> list:
        if self.alpha == 0.0:
            return [bad(("alpha",), 0.0, _DVSC_TEXT["alpha"])]
        return []

    @property
    def given(self) -> dict[str, float]:
        """The three given quantities, ``{"alpha": -0.92, "dt": 4e-5, "phi": 4e-5}``."""
        return {k: getattr(self, k) for k in DVSC_KEYS if getattr(self, k) is not None}


# ----------------------------------------------------------------------------
# [hyperplane]
# ----------------------------------------------------------------------------
@section
class AutoRhoSpec(Checked):
    """Options of the ``rho = "auto"`` search."""

    tolerance_db: Num = fld(DEFAULT_TOLERANCE_DB, "the allowed relative recovery error below the target crossover "
                            "in dB, < 0 (e.g. -20 = 10 %)", unit="dB", lt=0)
    rho_min: Num = fld(1.0, "the smallest rho to try, > 0", gt=0)
    rho_max: Num = fld(1e20, "the largest rho to try, > 0", gt=0)
    refine: Int = fld(6, "bisection steps after the decade scan, an integer >= 0", ge=0, le=30)

    def _problems(self) -> list:
        if self.rho_min >= self.rho_max:
            return [note((), f"rho_min = {self.rho_min:g} is not below rho_max = {self.rho_max:g}")]
        if (self.rho_max / self.rho_min) > 1e60:
            return [note((), "rho_max / rho_min spans more than 60 decades; narrow the range")]
        return []


def _rho(v: Any) -> Any:
    if v == "auto":
        return "auto"
    if isinstance(v, str) or not isinstance(v, (list, tuple)):
        raise PydanticCustomError("dvsc_expected", "{expected}", {"expected": 'a list of rho > 0 or "auto"'})
    r = read_vector(v, LIMITS["rho"])
    if any(x <= 0 for x in r):
        raise PydanticCustomError("dvsc_expected", "{expected}",
                                  {"expected": "rho values > 0 (Qd = rho C'C must be >= 0 and not 0)"})
    return r


_LQR_METHOD = "the nearest Q >= 0 ('constrained') or the unconstrained least-squares Q ('least_squares')"


@section
class QltrHyperplane(Checked):
    """qLTR: ``Qd = rho C'C``, the LQR hyperplane with preset alpha recovering the target loop (Section 4.5)."""

    method: Literal["qltr"] = fld(..., "'qltr': Qd = rho C'C with Section 4.5's recovery")
    rho: Annotated[Union[Literal["auto"], tuple[float, ...]], BeforeValidator(_rho)] = fld(
        ..., 'a list of rho > 0 (Qd = rho C\'C) or "auto"')
    lqr_method: Literal["constrained", "least_squares"] = fld("constrained", _LQR_METHOD)
    auto: AutoRhoSpec = fld(AutoRhoSpec, "auto-rho options", factory=True)

    @classmethod
    def _presence_problems(cls, raw: dict) -> list:
        if "auto" in raw and "rho" in raw and raw["rho"] != "auto":
            return [note(("auto",), 'auto-rho options given but hyperplane.rho is not "auto"')]
        return []


@section
class LqrHyperplane(Checked):
    """LQR hyperplane with preset alpha for a given state weight ``Qd`` (Section 2.4)."""

    method: Literal["lqr"] = fld(..., "'lqr': a given Qd with preset alpha")
    Qd: Weight = fld(..., "the desired state weight Qd (diagonal list or matrix)")
    R: Num = fld(1.0, "the control weight R, > 0", gt=0)
    lqr_method: Literal["constrained", "least_squares"] = fld("constrained", _LQR_METHOD)


@section
class PlacementHyperplane(Checked):
    """Pole placement of ``A - B F`` with the real pole at alpha (Section 2.5)."""

    method: Literal["placement"] = fld(..., "'placement': closed-loop poles")
    poles: Poles = fld(..., "the closed-loop poles (numbers or [re, im] pairs)")
    domain: Literal["z", "s"] = fld("z", "z: discrete poles; s: continuous poles mapped by exp(s ts)")

    def _problems(self) -> list:
        raw = [[q.real, q.imag] if q.imag else q.real for q in self.poles]
        for q in self.poles:
            if q.imag != 0 and not any(abs(q.conjugate() - r) <= 1e-12 * max(1, abs(q)) for r in self.poles):
                return [note(("poles",), f"pole {q} has no complex-conjugate partner; complex poles come in pairs")]
        for q in self.poles:
            if self.domain == "z" and abs(q) >= 1:
                return [bad(("poles",), raw, f"discrete poles inside the unit circle (|{q}| = {abs(q):.4g} >= 1)")]
            if self.domain == "s" and q.real >= 0:
                return [bad(("poles",), raw, f"continuous poles in the open left half plane ({q} has real part >= 0)")]
        return []


HyperplaneSpec = Annotated[
    Union[Annotated[QltrHyperplane, Tag("qltr")], Annotated[LqrHyperplane, Tag("lqr")],
          Annotated[PlacementHyperplane, Tag("placement")]],
    tag_of("method"),
    Choice("method", "qltr: Qd = rho C'C with Section 4.5's recovery; lqr: a given Qd with preset alpha; "
           "placement: closed-loop poles"),
]


# ----------------------------------------------------------------------------
# disturbance models (observer.disturbance, noise shaping filters)
# ----------------------------------------------------------------------------
def _windage_names() -> list[str]:
    import dataclasses

    return [f.name for f in dataclasses.fields(_models.WindageParameters)]


@section
class WindageModel(Checked):
    """The windage model of Table 2.1 (listing A.2 mismatch factors in ``parameters``)."""

    kind: Literal["windage"] = fld(..., "'windage': Table 2.1's windage model")
    parameters: dict[str, Num] = fld(dict, "a table of windage parameters (Table 2.1, mismatch factors f1, f2, z)",
                                     factory=True)

    def _problems(self) -> list:
        names = _windage_names()
        out = []
        for k in self.parameters:
            if k not in names:
                near = difflib.get_close_matches(k, names, n=1, cutoff=0.5)
                hint = f" (did you mean '{near[0]}'?)" if near else ""
                out.append(note(("parameters", k), f"unknown windage parameter{hint}; valid: {', '.join(names)}"))
        return out

    time = "continuous"


@section
class TfModel(Checked):
    """A disturbance model given as a transfer function."""

    kind: Literal["tf"] = fld(..., "'tf': a transfer function")
    num: vector(LIMITS["states"] + 1) = fld(..., "numerator coefficients")
    den: vector(LIMITS["states"] + 1, min_size=2) = fld(..., "denominator coefficients (degree >= 1)")
    time: Literal["continuous", "discrete"] = fld("continuous", "whether the model is continuous or in z")

    def _problems(self) -> list:
        if self.den[0] == 0:
            return [bad(("den",), list(self.den), "a leading coefficient that is not 0")]
        if len(self.num) > len(self.den):
            return [note(("num",), "has a higher degree than den: the disturbance model must be proper")]
        return []


@section
class SsModel(Checked):
    """A disturbance model given as state-space matrices (one noise input, one output)."""

    kind: Literal["ss"] = fld(..., "'ss': state-space matrices")
    A: matrix() = fld(..., "the state matrix")
    B: matrix(bare="column") = fld(..., "the noise input column")
    C: matrix() = fld(..., "the output row")
    D: matrix() = fld(((0.0,),), "the feedthrough (1x1)")
    time: Literal["continuous", "discrete"] = fld("continuous", "whether the model is continuous or in z")

    def _problems(self) -> list:
        n = len(self.A)
        out = []
        if len(self.A[0]) != n:
            return [bad(("A",), [list(r) for r in self.A], "a square matrix")]
        if len(self.B) != n or len(self.B[0]) != 1:
            out.append(bad(("B",), [list(r) for r in self.B], f"the noise input column: {n} rows, 1 column"))
        if len(self.C) != 1 or len(self.C[0]) != n:
            out.append(bad(("C",), [list(r) for r in self.C], f"the output row: 1 row, {n} columns"))
        if len(self.D) != 1 or len(self.D[0]) != 1:
            out.append(bad(("D",), [list(r) for r in self.D], "the feedthrough, 1x1"))
        return out


DisturbanceModelSpec = Annotated[
    Union[Annotated[WindageModel, Tag("windage")], Annotated[TfModel, Tag("tf")], Annotated[SsModel, Tag("ss")]],
    tag_of("kind"),
    Choice("kind", "the disturbance model"),
]


# ----------------------------------------------------------------------------
# [observer]
# ----------------------------------------------------------------------------
_FORM = "the observer form; the qLTR hyperplane uses the prediction observer (Section 1.3)"


@section
class PlainObserver(Checked):
    """The target filter itself as the observer (no augmentation)."""

    form: Literal["prediction"] = fld("prediction", _FORM)
    augmentation: Literal["none"] = fld("none", "'none': the observer is the target filter (gain H)")
    feedforward: Bool = fld(False, "subtract the disturbance estimate from the control (u = u_c - d_hat)")

    def _problems(self) -> list:
        if self.feedforward:
            return [note(("feedforward",), "= true needs a disturbance estimate: set observer.augmentation to "
                         "'bias' or 'disturbance-state'")]
        return []

    disturbance = None
    poles = None
    disturbance_weight = None


class _AugmentedChecks:
    @classmethod
    def _presence_problems(cls, raw: dict) -> list:
        aug = raw.get("augmentation")
        if "poles" in raw and "disturbance_weight" in raw:
            return [note((), "give observer.poles or observer.disturbance_weight, not both")]
        if "poles" not in raw and "disturbance_weight" not in raw:
            return [note(("poles",), "missing; expected the augmented observer's poles (observer.poles, one per "
                         "augmented state) or observer.disturbance_weight (Kalman weight of the disturbance states) "
                         f"for augmentation {aug!r}")]
        return []

    def _problems(self) -> list:
        if self.poles is not None and any(abs(q) >= 1 for q in self.poles):
            return [bad(("poles",), [[q.real, q.imag] if q.imag else q.real for q in self.poles],
                        "discrete observer poles inside the unit circle")]
        return []


@section
class BiasObserver(_AugmentedChecks, Checked):
    """The bias-augmented observer of eqs. 2.26-2.27 (``d(k+1) = d(k)``)."""

    form: Literal["prediction"] = fld("prediction", _FORM)
    augmentation: Literal["bias"] = fld(..., "'bias': eqs. 2.26-2.27")
    feedforward: Bool = fld(True, "subtract the disturbance estimate from the control (u = u_c - d_hat)")
    poles: Poles | None = fld(None, "the augmented observer's poles, one per augmented state")
    disturbance_weight: Num | None = fld(None, "the process-noise weight of the disturbance states, > 0", gt=0)

    disturbance = None


@section
class DisturbanceStateObserver(_AugmentedChecks, Checked):
    """The disturbance-state observer of eqs. 2.31-2.32 with the model ``[observer.disturbance]``."""

    form: Literal["prediction"] = fld("prediction", _FORM)
    augmentation: Literal["disturbance-state"] = fld(..., "'disturbance-state': eqs. 2.31-2.32 with observer.disturbance")
    feedforward: Bool = fld(True, "subtract the disturbance estimate from the control (u = u_c - d_hat)")
    disturbance: DisturbanceModelSpec = fld(..., "the disturbance model table (kind = 'windage', 'tf' or 'ss') "
                                            "for augmentation 'disturbance-state'")
    poles: Poles | None = fld(None, "the augmented observer's poles, one per augmented state")
    disturbance_weight: Num | None = fld(None, "the process-noise weight of the disturbance states, > 0", gt=0)


ObserverSpec = Annotated[
    Union[Annotated[PlainObserver, Tag("none")], Annotated[BiasObserver, Tag("bias")],
          Annotated[DisturbanceStateObserver, Tag("disturbance-state")]],
    tag_of("augmentation", "none"),
    Choice("augmentation", "none; bias: eqs. 2.26-2.27; disturbance-state: eqs. 2.31-2.32 with observer.disturbance",
           default="none"),
]


# ----------------------------------------------------------------------------
# [frequency]
# ----------------------------------------------------------------------------
@section
class FrequencySpec(Checked):
    """The analysis frequency grid (log spaced)."""

    w_min: Num | None = fld(None, "the lowest frequency in rad/s, > 0 (default Nyquist / 1e5)", unit="rad/s", gt=0)
    w_max: Num | None = fld(None, "the highest frequency in rad/s, > 0 (default Nyquist)", unit="rad/s", gt=0)
    points: Int = fld(600, f"the number of frequencies, an integer from 10 to {LIMITS['points']}",
                      ge=10, le=LIMITS["points"])

    def _problems(self) -> list:
        if self.w_min is not None and self.w_max is not None and self.w_min >= self.w_max:
            return [note((), f"w_min = {self.w_min:g} is not below w_max = {self.w_max:g}")]
        return []
