"""Example 2.1, design: listing A.1's hyperplane, reference model and the two observers.

* Plant: the Goh VCM model (eq. 2.51) in ``tf2ss`` form, ZOH-discretized at
  ``ts = 40e-6`` s (eqs. 2.56, 2.57); output = position in **tracks**.
* Hyperplane by pole placement: ``F = place(A, B, cpole)``,
  ``lambda = cpole(4)``, ``phi = 0.1``, ``K = phi (1 - lambda)``, ``G`` the
  left eigenvector of ``A - B F`` at ``lambda`` (``G B > 0``, unit norm),
  ``A_eq`` of eq. 2.37. Since ``1 - K/phi = lambda``, ``A_eq = A - B F``:
  the sliding poles are the placed poles.
* Reference model ``F_d``, ``p_ref`` of listing A.1 (``m = 0.2``).
* **Bias estimator** (eqs. 2.26-2.28): listing A.1 prints the gain ``Hs``
  "for the scaled augmented system" but not ``scale.m``; we read
  ``scale(Aaug, Baug, Caug, max)`` as ``x_s = x ./ max``, so ``H = max .* Hs``
  (stable, poles of modulus <= 0.50; the other reading gives poles of modulus 1e31).
* **Disturbance-state observer** (eqs. 2.29-2.32): ``dlqe`` on the 8-state
  augmented model scaled by ``max2``, ``Q = diag([1 1 1 1e1 1e40 1e18 1e20
  1e25])``, ``R = 1``, ``H = max2 .* (As M)``. Listing A.1 prints ``Gamma``
  9x9 for 8 states: by default its last entry is dropped
  (``gamma="drop_last"``); ``"drop_first"`` gives the same gain to ~1e-11.
  With weights spanning 1e40 : 1 no double-precision Riccati solver finds the
  stabilizing solution; the gain depends on ``Gamma Q Gamma' / R`` only and
  converges as the weights grow, so we solve with ``Q`` scaled by 1e-16 and
  check it against 1e-20 (``convergence``, about 1e-7).
"""

from __future__ import annotations

import warnings
from dataclasses import dataclass, field
from typing import Any, Literal

import numpy as np

from ..._result import Result
from ..._validate import as_positive
from ...design import placement_hyperplane
from ...errors import DesignError, InputError
from ...lti import dlqe
from ...models import (
    GohParameters,
    WindageParameters,
    augment_bias,
    augment_disturbance_state,
    goh_plant_discrete,
    windage_model_discrete,
    windage_transfer_function,
)
from ...simulate import listing_trajectory_den, reference_model

__all__ = ["CPOLE", "BIAS_HS", "BIAS_MAX", "DIST_MAX", "DIST_Q", "DIST_GAMMA_PRINTED", "ObserverDesign",
           "Example21Design", "design_example_2_1"]

#: Listing A.1 ``cpole`` (the fourth is ``lambda``).
CPOLE = np.array([4.611643777792891e-001 + 8.682636351410205e-001j, 4.611643777792891e-001 - 8.682636351410205e-001j,
                  9.016391355195683e-001 + 0j, 7.709338644383628e-001 + 0j])
#: Listing A.1 bias-estimator gain for the scaled augmented system.
BIAS_HS = np.array([3.075526465608720e000, 1.034766225843390e001, 1.197031939632046e001, 1.893023985993461e000,
                    3.167896383124237e003])
#: Listing A.1 ``max`` (scaling of the bias-estimator augmented state).
BIAS_MAX = np.array([2e-3, 5e-8, 2e-12, 4e-16, 2e-2])
#: Listing A.1 ``max2`` (scaling of the disturbance-state augmented state).
DIST_MAX = np.array([2e-3, 5e-8, 2e-12, 4e-16, 2e-6, 2e-11, 5e-16, 4e-21])
#: Listing A.1 ``Q`` of the disturbance-state ``dlqe``.
DIST_Q = np.array([1.0, 1.0, 1.0, 1e1, 1e40, 1e18, 1e20, 1e25])
#: Listing A.1 ``Gamma`` diagonal as printed (9 entries for 8 states).
DIST_GAMMA_PRINTED = np.array([0.0, 0.0, 0.0, 1.0, 1.0, 1.0, 1.0, 1e2, 1e2])
#: Solve the dlqe with Q scaled by the first factor; check convergence against the second.
DLQE_SCALES = (1e-16, 1e-20)
#: Largest accepted relative gain change between the two scales (measured ~1e-7).
DLQE_CONVERGENCE_MAX = 1e-4
#: Listing A.2's bode range (rad/s) for Figure 2.10.
BODE_OMEGA = (2.0, 5.0, 400)


@dataclass(frozen=True, repr=False)
class ObserverDesign(Result):
    """An augmented prediction observer ``xi(k+1) = A xi + B u + H (y - C xi)``.

    Parameters
    ----------
    kind
        ``"bias"`` or ``"disturbance_state"``.
    A, B, C
        Augmented model (B and C 1-D).
    H
        Gain in the original coordinates (1-D).
    H_scaled, scale
        The gain in the listing's coordinates ``x_s = x ./ scale``.
    poles
        Eigenvalues of ``A - H C``.
    method
        How the gain was obtained.
    info
        Solver figures (residual, convergence, ...).

    Examples
    --------
    >>> d = design_example_2_1()
    >>> d.bias_observer.kind, d.bias_observer.spectral_radius < 0.51
    ('bias', True)
    """

    kind: Literal["bias", "disturbance_state"]
    A: np.ndarray
    B: np.ndarray
    C: np.ndarray
    H: np.ndarray
    H_scaled: np.ndarray
    scale: np.ndarray
    poles: np.ndarray
    method: str
    info: dict = field(default_factory=dict)

    @property
    def spectral_radius(self) -> float:
        """max |pole|."""
        return float(np.max(np.abs(self.poles)))

    def to_dict(self) -> dict:
        """Every field plus ``spectral_radius``."""
        return {**super().to_dict(), "spectral_radius": self.spectral_radius}


@dataclass(frozen=True, repr=False)
class Example21Design(Result):
    """The design part of Example 2.1 (listing A.1; no simulation).

    Parameters
    ----------
    ts, tpi
        Sampling time (s) and tracks per inch.
    A, B, C
        Discrete Goh plant (output in tracks).
    requested_poles, F, G, lam, phi, K
        Placement hyperplane (``lam = cpole(4)``, ``K = phi (1 - lam)``).
    A_eq, sliding_poles, max_pole_error
        Sliding dynamics (eq. 2.37) and their distance to the placed poles.
    F_d, p_ref, trajectory_poles
        Reference model of listing A.1.
    windage_actual, windage_observer, windage_bode
        Windage models (Table 2.1; listing A.2's mismatched one) and their Bode data.
    bias_observer, disturbance_observer
        The two observers.

    Examples
    --------
    >>> d = design_example_2_1()
    >>> d.F.shape, round(d.lam, 4)
    ((1, 4), 0.7709)
    """

    ts: float
    tpi: float
    A: np.ndarray
    B: np.ndarray
    C: np.ndarray
    requested_poles: np.ndarray
    F: np.ndarray
    G: np.ndarray
    lam: float
    phi: float
    K: float
    A_eq: np.ndarray
    sliding_poles: np.ndarray
    max_pole_error: float
    F_d: np.ndarray
    p_ref: float
    trajectory_poles: np.ndarray
    windage_actual: dict
    windage_observer: dict
    windage_bode: dict
    bias_observer: ObserverDesign
    disturbance_observer: ObserverDesign


def _bias_observer(A, B, C) -> ObserverDesign:
    Aa, Ba, Ca = augment_bias(A, B, C)
    H = BIAS_MAX * BIAS_HS
    poles = np.linalg.eigvals(Aa - np.outer(H, Ca[0]))
    if np.max(np.abs(poles)) >= 1:
        raise DesignError(f"bias-estimator observer is unstable: poles {poles}")
    return ObserverDesign(kind="bias", A=Aa, B=Ba[:, 0], C=Ca[0], H=H, H_scaled=BIAS_HS.copy(),
                          scale=BIAS_MAX.copy(), poles=poles, method="listing A.1 Hs, x_s = x ./ max, H = max .* Hs")


def _disturbance_observer(A, B, C, wd, gamma: str) -> ObserverDesign:
    Ads, Bds, Cds, Dds = (np.asarray(m, float) for m in (wd.A, wd.B, wd.C, wd.D))
    Aa, Ba, Ca = augment_disturbance_state(A, B, C, Ads, Bds, Cds, Dds)
    D = DIST_MAX
    As = Aa / D[:, None] * D[None, :]
    Cs = Ca * D[None, :]

    def gain(g: np.ndarray, s: float) -> tuple[np.ndarray, float]:
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")  # ill-conditioning notes; the residual is checked and reported
            r = dlqe(As, np.diag(g), Cs, np.diag(DIST_Q * s), 1.0)
        return (As @ np.asarray(r.M)).ravel(), float(r.residual)

    g_main = DIST_GAMMA_PRINTED[:-1] if gamma == "drop_last" else DIST_GAMMA_PRINTED[1:]
    g_other = DIST_GAMMA_PRINTED[1:] if gamma == "drop_last" else DIST_GAMMA_PRINTED[:-1]
    Hs, res = gain(g_main, DLQE_SCALES[0])
    Hs_check, _ = gain(g_main, DLQE_SCALES[1])
    Hs_other, _ = gain(g_other, DLQE_SCALES[0])
    conv = float(np.max(np.abs(Hs - Hs_check) / np.abs(Hs)))
    if conv > DLQE_CONVERGENCE_MAX:
        raise DesignError(f"disturbance-state Kalman gain has not converged in the weight scale (change {conv:.2e})")
    H = D * Hs
    poles = np.linalg.eigvals(Aa - np.outer(H, Ca[0]))
    if np.max(np.abs(poles)) >= 1:
        raise DesignError(f"disturbance-state observer is unstable: poles {poles}")
    return ObserverDesign(
        kind="disturbance_state", A=Aa, B=Ba[:, 0], C=Ca[0], H=H, H_scaled=Hs, scale=D.copy(), poles=poles,
        method=f"dlqe on the max2-scaled model, Gamma {gamma}, Q scaled by {DLQE_SCALES[0]:g}, H = max2 .* (As M)",
        info={"gamma": gamma, "gamma_diagonal": g_main, "Q_diagonal": DIST_Q, "Q_scale": DLQE_SCALES[0],
              "riccati_residual": res, "convergence": conv, "convergence_scale": DLQE_SCALES[1],
              "gamma_variant_difference": float(np.max(np.abs(Hs - Hs_other) / np.abs(Hs))), "Cds": Cds[0]})


def _bode(p, w: np.ndarray) -> dict:
    num, den = windage_transfer_function(p)
    h = np.polyval(num, 1j * w) / np.polyval(den, 1j * w)
    return {"magnitude_db": 20 * np.log10(np.abs(h)), "phase_deg": np.degrees(np.unwrap(np.angle(h))),
            "response": h}


def design_example_2_1(*, goh: Any = None, windage_actual: Any = None, windage_observer: Any = None,
                       phi: float = 0.1, gamma: Literal["drop_last", "drop_first"] = "drop_last") -> Example21Design:
    """The design of listing A.1 (see the module notes for every choice).

    Parameters
    ----------
    goh
        :class:`dvsc.models.GohParameters` (thesis values by default).
    windage_actual, windage_observer
        :class:`dvsc.models.WindageParameters` of the actual disturbance
        (Table 2.1 by default) and of the observer (listing A.2's
        ``WindageParameters.mismatched()`` by default).
    phi
        Boundary-layer thickness (listing A.1: 0.1); ``K = phi (1 - lambda)``.
    gamma
        How to read listing A.1's 9x9 ``Gamma`` for 8 states.

    Returns
    -------
    Example21Design

    Raises
    ------
    InputError
        For a bad ``gamma``, ``phi`` or parameter object.
    DesignError
        If an observer is unstable or the Kalman gain has not converged.

    Examples
    --------
    >>> d = design_example_2_1()
    >>> bool(d.max_pole_error < 1e-8), d.disturbance_observer.info["gamma"]
    (True, 'drop_last')
    """
    if gamma not in ("drop_last", "drop_first"):
        raise InputError(f"gamma must be 'drop_last' or 'drop_first'; got {gamma!r}")
    phi = as_positive(phi, "phi")
    gp = GohParameters() if goh is None else goh
    wa = WindageParameters() if windage_actual is None else windage_actual
    wo = WindageParameters.mismatched() if windage_observer is None else windage_observer
    for name, v, cls in (("goh", gp, GohParameters), ("windage_actual", wa, WindageParameters),
                         ("windage_observer", wo, WindageParameters)):
        if not isinstance(v, cls):
            raise InputError(f"{name} must be a {cls.__name__}; got {type(v).__name__}")
    plant = goh_plant_discrete(gp)
    A, B, C = (np.asarray(m, float) for m in (plant.A, plant.B, plant.C))
    ts = float(plant.dt)
    lam = float(CPOLE[3].real)
    hp = placement_hyperplane(A, B, CPOLE, lam)
    req = np.asarray(hp.requested_poles, complex)
    got = np.asarray(hp.sliding_poles, complex)
    ref = reference_model(A, B, C, listing_trajectory_den(0.2), ts)
    wd_obs = windage_model_discrete(wo, ts=ts)
    wd_act = windage_model_discrete(wa, ts=ts)
    w = np.logspace(*BODE_OMEGA)

    def wdict(p, sysd) -> dict:
        return {"parameters": p.to_dict(), "A": np.asarray(sysd.A), "B": np.asarray(sysd.B),
                "C": np.asarray(sysd.C), "D": np.asarray(sysd.D), "ts": ts}

    return Example21Design(
        ts=ts, tpi=gp.tpi, A=A, B=B, C=C, requested_poles=req, F=np.asarray(hp.F, float).reshape(1, -1),
        G=np.asarray(hp.G, float).ravel(), lam=lam, phi=phi, K=phi * (1.0 - lam), A_eq=np.asarray(hp.A_eq, float),
        sliding_poles=got, max_pole_error=float(np.max(np.abs(got - req) / np.abs(req))),
        F_d=np.asarray(ref.F_d, float), p_ref=float(ref.p_ref), trajectory_poles=np.asarray(ref.poles),
        windage_actual=wdict(wa, wd_act), windage_observer=wdict(wo, wd_obs),
        windage_bode={"omega": w, "hz": w / (2 * np.pi), "actual": _bode(wa, w), "observer": _bode(wo, w)},
        bias_observer=_bias_observer(A, B, C), disturbance_observer=_disturbance_observer(A, B, C, wd_obs, gamma))
