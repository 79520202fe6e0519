"""Plant diagnostics: discrete zeros, controllability/observability margins, conditioning.

The thesis's recovery argument assumes a minimum-phase design plant
(Section 1.3; Chapter 4): the qLTR hyperplane makes ``A - B F`` place
eigenvalues at the plant's transmission zeros as rho grows, and a zero
outside the unit circle cannot be cancelled by a stable loop. Sampling a
continuous plant of relative degree >= 3 by a zero-order hold creates
"sampling zeros", one of which lies outside the unit circle for small ``ts``
(Astrom, Hagander & Sternby 1984) - the disk-drive plants of the thesis are
such plants. A sampled double integrator has its zero at exactly ``-1``:
expected, explained once in ``notes``, not warned.

The zeros and their kinds come from :mod:`dvsc.analysis.zeros`
(:func:`~dvsc.analysis.zeros.classify_zeros`: sampling, continuous
right/left half plane, delay, the double integrator's -1), so the warnings
name what limits recovery and where.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any, ClassVar

import numpy as np

from .._result import Result
from .._tol import EPS
from ..analysis.zeros import OUTSIDE_TOL, ZeroInfo, classify_zeros, transmission_zeros
from ..lti import controllability_margin, observability_margin, state_scaling
from ._text import cnum, cnums
from .plant import SampledPlant

__all__ = ["PlantDiagnostics", "plant_diagnostics", "transmission_zeros", "ZERO_TOL"]

#: A zero counts as outside the unit circle when ``|z| > 1 + ZERO_TOL`` (the rule of dvsc.analysis.zeros).
ZERO_TOL = OUTSIDE_TOL
#: Zeros with ``NEAR_CIRCLE < |z| <= 1 + ZERO_TOL`` are lightly damped: recovery there needs very large rho.
NEAR_CIRCLE = 0.98
#: Margins (scaled PBH tests, ~1 for a good plant) at or below this are reported as lost.
MARGIN_LOST = 1e-10
#: Margins below this are warned about as nearly lost.
MARGIN_WEAK = 1e-8


@dataclass(frozen=True, repr=False)
class PlantDiagnostics(Result):
    """Diagnostics of a sampled design model.

    Attributes
    ----------
    poles, zeros : ndarray
        Discrete poles and finite transmission zeros (z-plane).
    zeros_outside : ndarray
        Zeros with ``|z| > 1 + ZERO_TOL`` (non-minimum phase after sampling).
    zero_info : tuple of ZeroInfo
        Each zero named (sampling, continuous-rhp/lhp, delay, integrator-pair(-1)) and explained.
    minimum_phase : bool
    controllability_margin, observability_margin : float
        Scaled PBH margins over all modes (0 = lost, ~1 = good).
    stabilizability_margin, detectability_margin : float
        The same over the modes with ``|z| >= 1``.
    stabilizable, detectable : bool
    scaling_decades : float
        ``log10(max T / min T)`` of the power-of-two state scaling.
    condition_scaled_A : float
        2-norm condition number of the scaled ``A``.
    warnings : tuple of str
        What limits the design (zeros outside, lost margins).
    notes : tuple of str
        Expected facts explained once (the zero at -1 of a double integrator).

    Examples
    --------
    >>> from dvsc.pipeline.plant import model_plant
    >>> d = plant_diagnostics(model_plant("disk-drive", ts=40e-6))
    >>> d.minimum_phase, round(float(d.zeros_outside[0].real), 3)
    (False, -9.681)
    """

    _plot_kind: ClassVar[str] = "plant_diagnostics"

    poles: np.ndarray
    zeros: np.ndarray
    zeros_outside: np.ndarray
    minimum_phase: bool
    controllability_margin: float
    observability_margin: float
    stabilizability_margin: float
    detectability_margin: float
    stabilizable: bool
    detectable: bool
    scaling_decades: float
    condition_scaled_A: float
    warnings: tuple[str, ...]
    notes: tuple[str, ...] = ()
    zero_info: tuple[ZeroInfo, ...] = ()

    def summary(self) -> str:
        """A few readable lines (zeros, margins, scaling, warnings)."""
        cond = self.condition_scaled_A
        lines = [
            f"discrete zeros: {cnums(self.zeros)}",
            f"controllability margin {cnum(self.controllability_margin, 3)}, "
            f"observability margin {cnum(self.observability_margin, 3)}",
            f"state scaling spans {self.scaling_decades:.1f} decades; cond(scaled A) = "
            + (cnum(cond, 3) if math.isfinite(cond) and cond < 1 / EPS
               else "inf (A is singular: a pole at z = 0, e.g. a delay state)"),
        ]
        lines += [f"note: {t}" for t in self.notes]
        lines += [f"WARNING: {w}" for w in self.warnings]
        return "\n".join(lines)


def _zero_texts(info: tuple[ZeroInfo, ...]) -> tuple[list[str], list[str]]:
    warnings: list[str] = []
    notes: list[str] = []
    outside = [z for z in info if z.outside_unit_circle]
    if outside:
        warnings.append("the sampled plant is non-minimum phase; the qLTR hyperplane cannot recover the target loop "
                        "exactly (thesis Section 1.3, Theorem 4.1): " + "; ".join(z.explanation for z in outside))
    notes += [z.explanation for z in info if z.kind == "integrator-pair(-1)"]
    near = [z.z for z in info if not z.outside_unit_circle and abs(z.z) > NEAR_CIRCLE and z.kind != "integrator-pair(-1)"]
    if near:
        warnings.append(f"zero(s) on or close to the unit circle: {cnums(near)} "
                        "(lightly damped, recovery there needs very large rho)")
    return warnings, notes


def _margin_texts(cm: float, om: float, sm: float, dm: float) -> list[str]:
    out = []
    if sm <= MARGIN_LOST:
        out.append("the plant is not stabilizable: an unstable mode cannot be moved by the input")
    elif cm <= MARGIN_WEAK:
        out.append(f"controllability margin {cnum(cm, 2)} (scaled PBH test): a mode is nearly uncontrollable from "
                   "the input, or two modes nearly coincide")
    if dm <= MARGIN_LOST:
        out.append("the plant is not detectable: an unstable mode does not show in the output")
    elif om <= MARGIN_WEAK:
        out.append(f"observability margin {cnum(om, 2)} (scaled PBH test): a mode is nearly unobservable from the "
                   "output, or two modes nearly coincide")
    return out


def plant_diagnostics(plant: SampledPlant) -> PlantDiagnostics:
    """Zeros, margins and conditioning of the sampled design model (module docstring).

    Parameters
    ----------
    plant : SampledPlant

    Returns
    -------
    PlantDiagnostics

    Raises
    ------
    DvscError
        What the margin computations of :mod:`dvsc.lti` raise on non-finite data.

    Examples
    --------
    >>> from dvsc.pipeline.plant import sample_plant
    >>> p = sample_plant([[0.0, 1.0], [0.0, 0.0]], [[0.0], [1.0]], [[1.0, 0.0]], ts=0.1)
    >>> d = plant_diagnostics(p)
    >>> d.minimum_phase, d.warnings, len(d.notes)
    (True, (), 1)
    """
    A, B, C = plant.A, plant.B, plant.C
    info = classify_zeros(plant.system, continuous=plant.continuous, delay=plant.input_delay * plant.ts)
    zeros = np.array([z.z for z in info], complex)
    outside = zeros[np.abs(zeros) > 1 + ZERO_TOL]
    cm, om = controllability_margin(A, B), observability_margin(A, C)
    sm = controllability_margin(A, B, modes="unstable_discrete")
    dm = observability_margin(A, C, modes="unstable_discrete")
    T = state_scaling(A, B, C)
    cond = float(np.linalg.cond(A * (1 / T)[:, None] * T[None, :]))
    warnings, notes = _zero_texts(info)
    warnings += _margin_texts(cm, om, sm, dm)
    return PlantDiagnostics(
        poles=np.linalg.eigvals(A), zeros=zeros, zeros_outside=outside, minimum_phase=outside.size == 0,
        controllability_margin=float(cm), observability_margin=float(om),
        stabilizability_margin=float(sm), detectability_margin=float(dm),
        stabilizable=bool(sm > MARGIN_LOST), detectable=bool(dm > MARGIN_LOST),
        scaling_decades=float(math.log10(np.max(T) / np.min(T))), condition_scaled_A=cond,
        warnings=tuple(warnings), notes=tuple(notes), zero_info=info,
    )
