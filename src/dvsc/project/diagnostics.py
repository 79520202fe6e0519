"""Plant diagnostics: discrete zeros, controllability/observability margins, conditioning.

The thesis's recovery argument assumes a minimum-phase design plant
(Section 1.3; Chapter 4): the qLTR hyperplane makes ``A - B F`` place
eigenvalues at the plant's transmission zeros as rho grows, and a zero
outside the unit circle cannot be cancelled by a stable loop. Sampling a
continuous plant of relative degree >= 3 by a zero-order hold creates
"sampling zeros", one of which lies outside the unit circle for small ``ts``
(Astrom, Hagander & Sternby 1984) - the disk-drive plants of the thesis are
such plants. :func:`plant_diagnostics` finds the zeros and says so.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
import scipy.linalg as sla

from .plant import SampledPlant
from .util import fmt, jsonable

__all__ = ["PlantDiagnostics", "plant_diagnostics", "transmission_zeros"]

#: A zero counts as outside the unit circle when |z| > 1 + ZERO_TOL.
ZERO_TOL = 1e-9


def transmission_zeros(A: np.ndarray, B: np.ndarray, C: np.ndarray, D: np.ndarray) -> np.ndarray:
    """Finite invariant zeros of a square system (Rosenbrock pencil), in exact power-of-two scaled coordinates."""
    from ..lti import state_scaling

    A = np.asarray(A, float)
    B = np.asarray(B, float)
    C = np.asarray(C, float)
    D = np.asarray(D, float)
    n, m = B.shape
    p = C.shape[0]
    T = state_scaling(A, B, C)
    As = A * (1 / T)[:, None] * T[None, :]
    Bs = B / T[:, None]
    Cs = C * T[None, :]
    bs = np.linalg.norm(Bs) or 1.0
    cs = np.linalg.norm(Cs) or 1.0
    Bs = Bs / bs
    Cs = Cs / cs
    Ds = D / (bs * cs)
    M = np.block([[As, Bs], [Cs, Ds]])
    N = np.zeros_like(M)
    N[:n, :n] = np.eye(n)
    alpha, beta = sla.eigvals(M, N, homogeneous_eigvals=True)
    scale = max(np.linalg.norm(M, 1), 1.0)
    finite = np.abs(beta) > 1e-10 * np.abs(alpha) + 1e-13 * scale
    z = alpha[finite] / beta[finite]
    z = z[np.isfinite(z)]
    order = np.argsort(-np.abs(z))
    return z[order]


@dataclass(frozen=True)
class PlantDiagnostics:
    """Diagnostics of a sampled design model.

    Attributes
    ----------
    poles, zeros : discrete poles and finite transmission zeros (z-plane)
    zeros_outside : zeros with |z| > 1 (non-minimum phase after sampling)
    minimum_phase : no zero outside the unit circle
    controllability_margin, observability_margin : scaled PBH margins (0 = lost, ~1 = good), all modes
    stabilizable, detectable : margins over the unstable (|z| >= 1) modes are > 0
    scaling_decades : log10(max T / min T) of the power-of-two state scaling (how badly scaled the plant is)
    condition_scaled_A : 2-norm condition number of the scaled A
    warnings : human-readable warnings
    """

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

    def to_dict(self) -> dict:
        return jsonable({k: getattr(self, k) for k in self.__dataclass_fields__})

    def summary(self) -> str:
        zs = ", ".join(fmt(z) for z in self.zeros) or "none"
        lines = [
            f"discrete zeros: {zs}",
            f"controllability margin {self.controllability_margin:.3g}, observability margin {self.observability_margin:.3g}",
            f"state scaling spans {self.scaling_decades:.1f} decades; cond(scaled A) = "
            + (f"{self.condition_scaled_A:.3g}" if math.isfinite(self.condition_scaled_A) and self.condition_scaled_A < 1e15
               else "inf (A is singular: a pole at z = 0, e.g. a delay state)"),
        ]
        lines += [f"WARNING: {w}" for w in self.warnings]
        return "\n".join(lines)


# margins below this are reported as lost (the PBH test is scaled to ~1)
_MARGIN_LOST = 1e-10


def plant_diagnostics(plant: SampledPlant) -> PlantDiagnostics:
    """Zeros, margins and conditioning of the sampled design model (see module docstring)."""
    from ..lti import controllability_margin, observability_margin, state_scaling

    A, B, C, D = plant.A, plant.B, plant.C, plant.D
    poles = np.linalg.eigvals(A)
    zeros = transmission_zeros(A, B, C, D)
    out = zeros[np.abs(zeros) > 1 + ZERO_TOL]
    cm = controllability_margin(A, B)
    om = observability_margin(A, C)
    sm = controllability_margin(A, B, modes="unstable_discrete")
    dm = observability_margin(A, C, modes="unstable_discrete")
    T = state_scaling(A, B, C)
    As = A * (1 / T)[:, None] * T[None, :]
    cond = float(np.linalg.cond(As))
    warnings = []
    if out.size:
        warnings.append(
            "the sampled plant is non-minimum phase: zero(s) outside the unit circle at "
            + ", ".join(f"{fmt(z)} (|z| = {abs(z):.4g})" for z in out)
            + "; the qLTR hyperplane cannot recover the target loop exactly (thesis Section 1.3, Theorem 4.1)"
            + (" - for a continuous plant of relative degree >= 3 these are ZOH sampling zeros" if plant.Ac is not None else "")
        )
    near = zeros[(np.abs(zeros) <= 1 + ZERO_TOL) & (np.abs(zeros) > 0.98)]
    if near.size:
        warnings.append("zero(s) on or close to the unit circle: " + ", ".join(fmt(z) for z in near)
                        + " (lightly damped, recovery there needs very large rho)")
    if sm <= _MARGIN_LOST:
        warnings.append("the plant is not stabilizable: an unstable mode cannot be moved by the input")
    elif cm <= 1e-8:
        warnings.append(f"controllability margin {cm:.2g} (scaled PBH test): a mode is nearly uncontrollable from the input, "
                        "or two modes nearly coincide")
    if dm <= _MARGIN_LOST:
        warnings.append("the plant is not detectable: an unstable mode does not show in the output")
    elif om <= 1e-8:
        warnings.append(f"observability margin {om:.2g} (scaled PBH test): a mode is nearly unobservable from the output, "
                        "or two modes nearly coincide")
    decades = float(math.log10(np.max(T) / np.min(T)))
    return PlantDiagnostics(
        poles=poles, zeros=zeros, zeros_outside=out, minimum_phase=out.size == 0,
        controllability_margin=float(cm), observability_margin=float(om),
        stabilizability_margin=float(sm), detectability_margin=float(dm),
        stabilizable=bool(sm > _MARGIN_LOST), detectable=bool(dm > _MARGIN_LOST),
        scaling_decades=decades, condition_scaled_A=cond, warnings=tuple(warnings),
    )
