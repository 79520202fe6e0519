"""Example 2.1: OBDVSC with a bias estimator vs a disturbance-state observer.

Section 2.5 and listings A.1/A.2 of the thesis. :func:`run_example_2_1`
builds the design (all exact, checked numbers) and runs the simulations of
Section 2.5.3 with :func:`dvsc.simulate.simulate_obdvsc`.

Design (listing A.1)
--------------------
* Plant: the Goh VCM model (eq. 2.51) in ``tf2ss`` form, ZOH-discretized at
  ``ts = 40e-6`` s (eqs. 2.56, 2.57); output = position in **tracks**
  (listing A.1, ``sp = 1``).
* Hyperplane by pole placement: ``F = place(A, B, cpole)``,
  ``lambda = cpole(4)``, ``phi = 0.1``, ``K = phi (1 - lambda)``, ``G`` the
  left eigenvector of ``A - B F`` at ``lambda`` (listing's
  ``null((A - B F - lambda I)')'``; sign: ``G B > 0``, unit 2-norm),
  ``A_eq = A - B G/(G B) (A - (1 - K/phi) I)`` (eq. 2.37). Since
  ``1 - K/phi = lambda`` and ``G (A - lambda I) = (G B) F``, ``A_eq = A - B F``:
  the sliding poles are the placed poles (checked to 1e-8).
* Reference model ``F_d``, ``p_ref`` (listing A.1: ``wb = 366``, ``m = 0.2``,
  ``zeta = 0.96``, ``wn = 4000/(zeta m)``, ``tau1 = tau2 = 1/(10 wn zeta)``;
  ``F_d = acker(A, B, exp(roots(den) ts))``, ``p_ref = C (I - A + B F_d)^-1 B``).
  The simulations are track following (``reg_switch = ON``): ``x_d = 0``.

Observers (choices where the listing is incomplete; see ERRATA.md)
------------------------------------------------------------------
* **Bias estimator** (eqs. 2.26-2.28). Listing A.1 prints the gain ``Hs``
  "for the scaled augmented system" but not ``scale.m``. We interpret
  ``scale(Aaug, Baug, Caug, max)`` as the diagonal change of variables
  ``x_s = x ./ max`` (each augmented state divided by its expected maximum,
  ``As = D^-1 Aaug D``, ``Cs = Caug D``, ``D = diag(max)``), so that in the
  original coordinates ``H = D Hs = max .* Hs``. This interpretation gives a
  stable observer (poles of ``Aaug - H Caug`` of modulus <= 0.50, reported in
  the result); the other reading (``x_s = x .* max``) gives poles of modulus
  1e31 and cannot be what was meant.
* **Disturbance-state observer** (eqs. 2.29-2.32): ``dlqe`` on the 8-state
  augmented model scaled by ``max2`` (same ``x_s = x ./ max2`` reading),
  ``Q = diag([1 1 1 1e1 1e40 1e18 1e20 1e25])``, ``R = 1``, prediction gain
  ``Hs2 = As2 M``, ``H = max2 .* Hs2``. Two repairs:

  - ``Gamma`` is printed 9x9 (``diag([0 0 0 1 1 1 1 1e2 1e2])``) for 8
    states; by default we drop its last entry (``gamma="drop_last"``:
    ``diag([0 0 0 1 1 1 1 1e2])``), ``gamma="drop_first"`` drops the first.
    Both give the same gain to about 1e-11 relative, because ``Q(5) = 1e40``
    dominates (the result records the difference).
  - With weights spanning 1e40 : 1 no double-precision Riccati solver finds
    the stabilizing solution (``dare`` fails). The Kalman gain depends on
    ``Gamma Q Gamma' / R`` only, and it converges as the weights grow: we
    solve with ``Q`` scaled by ``10^-16`` and check it against ``10^-20``
    (relative gain change reported as ``convergence``; about 1e-7). This
    is the listing's filter in the limit that its huge weights express.

Disturbances (Table 2.2) and the amplitudes the thesis leaves unstated
---------------------------------------------------------------------
* Bias ``+0.04 V`` from ``t = 0`` (Table 2.2).
* Vibration: 120 and 240 Hz sinusoids. Table 2.2 says "10 g" without a
  conversion to volts at the plant input. On this plant 1 V of input
  accelerates the head by ``4.3247e15/9.7631e7 = 4.43e7`` tracks/s^2
  = 64 m/s^2 = 6.6 g (1 track = 1/17500 in), so 10 g of vibration would be
  1.5 V per harmonic and would move the head by about 1.2 tracks with this
  controller (over 100 % off-track); the thesis cannot have meant that at
  the plant input. We use **0.02 V per harmonic** (half the bias; the
  default of :func:`dvsc.simulate.signals.thesis_vibration`, so the team
  uses one value), phase 0.
* Model-based disturbance: white noise through the *actual* windage model
  (Table 2.1, nominal), held over each sample (``ShapedNoise(method="zoh")``,
  the Simulink random block of Figure 2.9), scaled so the stationary
  disturbance has **RMS 0.04 V** (the size of the Table 2.2 bias; the thesis
  gives no intensity), started from its stationary distribution.
* The observer's disturbance model is the mismatched one of listing A.2
  (eqs. 2.60-2.62).

Note on the boundary layer: with listing A.1's unit-norm ``G`` (entries
5e-13 ... 1) and ``phi = 0.1``, ``|S_hat| = |G x_hat|`` stays below 1e-15
in every scenario (one track is ``x_4 ~ 2e-16``), so the loop never leaves
the boundary layer and the DVSC law acts as the linear ``u = -F x_hat``
(eq. 4.2); ``fraction_outside`` is reported per run.

Feedforward cases: ``"none"`` uses the bias-estimator observer with the
feedforward switch of Figure 2.8 off (``u = u_c``; the state estimate is
still unbiased); ``"bias"`` and ``"disturbance_state"`` apply ``u = u_c -
d_hat`` with the respective observer.

Metrics: off-track = ``100 max |y|`` (y in tracks, % of the track width)
over the whole run (``off_track_percent``) and over ``[settle, end)``
(``off_track_percent_steady``, default ``settle = 2 ms``). Figure 2.14's
``Error_1 = d - d_hat(bias)`` and ``Error_2 = d - d_hat(disturbance state)``
for the combined disturbance (bias + vibration + model-based), feedforward
on; their RMS over ``[settle, end)`` and the ratio ``Error_2/Error_1``.
"""

from __future__ import annotations

import warnings
from dataclasses import dataclass, field
from typing import Any, Literal

import numpy as np

from .._json import jsonable as _c

from .._validate import as_positive, as_scalar
from ..errors import DesignError, InputError

__all__ = [
    "CPOLE",
    "BIAS_HS",
    "BIAS_MAX",
    "DIST_MAX",
    "DIST_Q",
    "DIST_GAMMA_PRINTED",
    "ObserverDesign",
    "ScenarioRun",
    "Example21Design",
    "Example21Result",
    "design_example_2_1",
    "run_example_2_1",
    "THESIS_CLAIMS",
]

#: Section 2.5.3's claims: (id, scenario, feedforward, relation, thesis value %, text).
THESIS_CLAIMS = (
    ("bv_bias", "bias_vibration", "bias", "<", 1.0, "bias estimator: less than 1 % off-track (bias + vibration)"),
    ("bv_dist", "bias_vibration", "disturbance_state", "<=", 2.8,
     "disturbance-state observer: within 2.8 % (bias + vibration)"),
    ("bv_none", "bias_vibration", "none", "approx", 5.0, "no feedforward: nearly 5 % (bias + vibration)"),
    ("mb_dist", "model_based", "disturbance_state", "<=", 0.7,
     "disturbance-state observer: within 0.7 % (model-based disturbance)"),
    ("mb_bias", "model_based", "bias", "approx", 3.0, "bias estimator: 3 % (model-based disturbance)"),
    ("mb_none", "model_based", "none", "approx", 1.5, "no feedforward: 1.5 % (model-based disturbance)"),
)

#: Listing A.1 ``cpole`` (the fourth is ``lambda``).
CPOLE = np.array(
    [
        4.611643777792891e-001 + 8.682636351410205e-001j,
        4.611643777792891e-001 - 8.682636351410205e-001j,
        9.016391355195683e-001 + 0j,
        7.709338644383628e-001 + 0j,
    ]
)
#: Listing A.1 bias-estimator gain for the scaled augmented system.
BIAS_HS = np.array(
    [
        3.075526465608720e000,
        1.034766225843390e001,
        1.197031939632046e001,
        1.893023985993461e000,
        3.167896383124237e003,
    ]
)
#: Listing A.1 ``max`` (scaling of the bias-estimator augmented state).
BIAS_MAX = np.array([2e-3, 5e-8, 2e-12, 4e-16, 2e-2])
#: Listing A.1 ``max2`` (scaling of the disturbance-state augmented state).
DIST_MAX = np.array([2e-3, 5e-8, 2e-12, 4e-16, 2e-6, 2e-11, 5e-16, 4e-21])
#: Listing A.1 ``Q`` of the disturbance-state ``dlqe``.
DIST_Q = np.array([1.0, 1.0, 1.0, 1e1, 1e40, 1e18, 1e20, 1e25])
#: Listing A.1 ``Gamma`` diagonal as printed (9 entries for 8 states).
DIST_GAMMA_PRINTED = np.array([0.0, 0.0, 0.0, 1.0, 1.0, 1.0, 1.0, 1e2, 1e2])

_DLQE_SCALES = (1e-16, 1e-20)  # solve at the first, check convergence against the second


# --------------------------------------------------------------------------
# result types
# --------------------------------------------------------------------------


@dataclass(frozen=True)
class ObserverDesign:
    """An augmented prediction observer ``xi(k+1) = A xi + B u + H (y - C xi)``."""

    kind: Literal["bias", "disturbance_state"]
    A: np.ndarray
    B: np.ndarray
    C: np.ndarray
    H: np.ndarray  # original (unscaled) coordinates, 1-D
    H_scaled: np.ndarray  # listing coordinates x_s = x ./ scale
    scale: np.ndarray
    poles: np.ndarray
    method: str
    info: dict = field(default_factory=dict)

    @property
    def spectral_radius(self) -> float:
        return float(np.max(np.abs(self.poles)))

    def to_dict(self) -> dict:
        return {
            "kind": self.kind,
            "A": _c(self.A),
            "B": _c(self.B),
            "C": _c(self.C),
            "H": _c(self.H),
            "H_scaled": _c(self.H_scaled),
            "scale": _c(self.scale),
            "poles": _c(self.poles),
            "spectral_radius": self.spectral_radius,
            "method": self.method,
            "info": _c(self.info),
        }


@dataclass(frozen=True)
class ScenarioRun:
    """One simulated case: a disturbance scenario with one feedforward choice."""

    scenario: str
    feedforward: Literal["none", "bias", "disturbance_state"]
    off_track_percent: float
    off_track_percent_steady: float
    rms_tracks_steady: float
    t: np.ndarray  # s
    y: np.ndarray  # tracks
    d: np.ndarray  # V
    d_hat: np.ndarray  # V
    u: np.ndarray  # V
    s_hat: np.ndarray
    fraction_outside: float

    def to_dict(self, *, series: bool = True) -> dict:
        out = {
            "scenario": self.scenario,
            "feedforward": self.feedforward,
            "off_track_percent": self.off_track_percent,
            "off_track_percent_steady": self.off_track_percent_steady,
            "rms_tracks_steady": self.rms_tracks_steady,
            "fraction_outside": self.fraction_outside,
        }
        if series:
            out.update(t=_c(self.t), y=_c(self.y), d=_c(self.d), d_hat=_c(self.d_hat), u=_c(self.u),
                       s_hat=_c(self.s_hat))
        return out


@dataclass(frozen=True)
class Example21Design:
    """The design part of Example 2.1 (no simulation)."""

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

    def to_dict(self) -> dict:
        return {
            "ts": self.ts,
            "tpi": self.tpi,
            "A": _c(self.A),
            "B": _c(self.B),
            "C": _c(self.C),
            "requested_poles": _c(self.requested_poles),
            "F": _c(self.F),
            "G": _c(self.G),
            "lambda": self.lam,
            "phi": self.phi,
            "K": self.K,
            "A_eq": _c(self.A_eq),
            "sliding_poles": _c(self.sliding_poles),
            "max_pole_error": self.max_pole_error,
            "F_d": _c(self.F_d),
            "p_ref": self.p_ref,
            "trajectory_poles": _c(self.trajectory_poles),
            "windage_actual": _c(self.windage_actual),
            "windage_observer": _c(self.windage_observer),
            "windage_bode": _c(self.windage_bode),
            "bias_observer": self.bias_observer.to_dict(),
            "disturbance_observer": self.disturbance_observer.to_dict(),
        }


@dataclass(frozen=True)
class Example21Result:
    """Design and simulations of Example 2.1 (Section 2.5.3, Figures 2.10-2.14).

    ``runs[(scenario, feedforward)]`` with scenario ``"bias_vibration"``,
    ``"model_based"`` or ``"combined"`` and feedforward ``"none"``,
    ``"bias"``, ``"disturbance_state"`` (``"combined"`` only has the two
    observers, for Figure 2.14). ``off_track`` summarises the percentages.
    """

    design: Example21Design
    runs: dict
    error_1: np.ndarray  # combined disturbance - bias estimate (Figure 2.14)
    error_2: np.ndarray  # combined disturbance - disturbance-state estimate
    error_t: np.ndarray
    error_1_rms: float
    error_2_rms: float
    error_ratio: float  # error_2_rms / error_1_rms (thesis: about 0.5)
    settings: dict

    # conveniences ---------------------------------------------------------
    def __getattr__(self, name: str) -> Any:
        # design fields (A, B, F, G, sliding_poles, ...) directly on the result
        if name != "design" and "design" in self.__dict__ and hasattr(self.__dict__["design"], name):
            return getattr(self.__dict__["design"], name)
        raise AttributeError(name)

    @property
    def off_track(self) -> dict:
        """``{scenario: {feedforward: off-track %}}`` over the whole run."""
        out: dict = {}
        for (sc, ff), r in self.runs.items():
            out.setdefault(sc, {})[ff] = r.off_track_percent
        return out

    @property
    def off_track_steady(self) -> dict:
        out: dict = {}
        for (sc, ff), r in self.runs.items():
            out.setdefault(sc, {})[ff] = r.off_track_percent_steady
        return out

    def claims(self, *, rel_tol: float = 0.25) -> list[dict]:
        """Section 2.5.3's claims beside our numbers, with a verdict.

        Rule (ours, stated so it can be checked): ``"<"``/``"<="`` claims agree
        when the whole-run off-track % satisfies the bound; ``"approx"``
        claims when it is within ``rel_tol`` (25 %) of the thesis value. Also
        the ordering claim "bias estimator worse than none" (model-based)
        and "Error_2 about half of Error_1" (ratio within ``rel_tol`` of 0.5).
        """
        out = []
        for cid, sc, ff, rel, val, text in THESIS_CLAIMS:
            run = self.runs[(sc, ff)]
            m = run.off_track_percent
            ok = (m < val) if rel == "<" else (m <= val) if rel == "<=" else abs(m - val) <= rel_tol * val
            out.append({"id": cid, "claim": text, "thesis": val, "relation": rel, "measured": m,
                        "measured_steady": run.off_track_percent_steady,
                        "verdict": "agrees" if ok else "differs"})
        b = self.runs[("model_based", "bias")].off_track_percent
        n = self.runs[("model_based", "none")].off_track_percent
        out.append({"id": "mb_order", "claim": "model-based: bias estimator worse than no feedforward (3 % vs 1.5 %)",
                    "thesis": 2.0, "relation": "ratio bias/none", "measured": b / n, "measured_steady":
                    self.runs[("model_based", "bias")].off_track_percent_steady
                    / self.runs[("model_based", "none")].off_track_percent_steady,
                    "verdict": "agrees" if b > n else "differs"})
        out.append({"id": "error_ratio", "claim": "Error_2 is about 50 % of Error_1 (Figure 2.14)", "thesis": 0.5,
                    "relation": "approx", "measured": self.error_ratio, "measured_steady": self.error_ratio,
                    "verdict": "agrees" if abs(self.error_ratio - 0.5) <= rel_tol * 0.5 else "differs"})
        return out

    def to_dict(self, *, series: bool = True) -> dict:
        return {
            "design": self.design.to_dict(),
            "claims": self.claims(),
            "off_track_percent": self.off_track,
            "off_track_percent_steady": self.off_track_steady,
            "runs": {f"{sc}/{ff}": r.to_dict(series=series) for (sc, ff), r in self.runs.items()},
            "error_1_rms": self.error_1_rms,
            "error_2_rms": self.error_2_rms,
            "error_ratio": self.error_ratio,
            **({"error_t": _c(self.error_t), "error_1": _c(self.error_1), "error_2": _c(self.error_2)}
               if series else {}),
            "settings": _c(self.settings),
        }

    def plot(self, ax: Any = None, *, figure: Literal["2.11", "2.12", "2.13", "2.14"] = "2.11"):
        """Quick look at one figure's data (H6's report draws the thesis figures)."""
        import matplotlib.pyplot as plt

        if ax is None:
            _, ax = plt.subplots()
        if figure in ("2.11", "2.12"):
            sc = "bias_vibration" if figure == "2.11" else "model_based"
            for ff in ("none", "bias", "disturbance_state"):
                r = self.runs[(sc, ff)]
                ax.plot(1e3 * r.t, r.y, label=ff)
            ax.set_ylabel("position (tracks)")
        elif figure == "2.13":
            r = self.runs[("model_based", "bias")]
            ax.plot(1e3 * r.t, r.d, "k", label="disturbance")
            ax.plot(1e3 * r.t, r.d_hat, label="bias estimate")
            ax.plot(1e3 * r.t, self.runs[("model_based", "disturbance_state")].d_hat, label="dist. state estimate")
            ax.set_ylabel("V")
        else:
            ax.plot(1e3 * self.error_t, self.error_1, label="Error_1 (bias)")
            ax.plot(1e3 * self.error_t, self.error_2, label="Error_2 (dist. state)")
            ax.set_ylabel("V")
        ax.set_xlabel("time (ms)")
        ax.legend()
        return ax


# --------------------------------------------------------------------------
# design
# --------------------------------------------------------------------------


def _bias_observer(A, B, C) -> ObserverDesign:
    from ..models import augment_bias

    Aa, Ba, Ca = augment_bias(A, B, C)
    H = BIAS_MAX * BIAS_HS
    poles = np.linalg.eigvals(Aa - np.outer(H, Ca[0]))
    if np.max(np.abs(poles)) >= 1:
        raise DesignError(f"bias-estimator observer is unstable: poles {poles}")
    return ObserverDesign(
        kind="bias", A=Aa, B=Ba[:, 0], C=Ca[0], H=H, H_scaled=BIAS_HS.copy(), scale=BIAS_MAX.copy(),
        poles=poles, method="listing A.1 Hs, x_s = x ./ max, H = max .* Hs",
    )


def _disturbance_observer(A, B, C, wd, gamma: str) -> ObserverDesign:
    from ..lti import dlqe
    from ..models import augment_disturbance_state

    Ads, Bds, Cds, Dds = (np.asarray(m, float) for m in (wd.A, wd.B, wd.C, wd.D))
    Aa, Ba, Ca = augment_disturbance_state(A, B, C, Ads, Bds, Cds, Dds)
    D = DIST_MAX
    As = Aa / D[:, None] * D[None, :]
    Cs = Ca * D[None, :]

    def gain(g: np.ndarray, s: float) -> tuple[np.ndarray, float]:
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")  # SciPy's ill-conditioning notes; the residual is checked
            r = dlqe(As, np.diag(g), Cs, np.diag(DIST_Q * s), 1.0)
        return (As @ np.asarray(r.M)).ravel(), float(r.residual)

    g_main = DIST_GAMMA_PRINTED[:-1] if gamma == "drop_last" else DIST_GAMMA_PRINTED[1:]
    g_other = DIST_GAMMA_PRINTED[1:] if gamma == "drop_last" else DIST_GAMMA_PRINTED[:-1]
    Hs, res = gain(g_main, _DLQE_SCALES[0])
    Hs_check, _ = gain(g_main, _DLQE_SCALES[1])
    Hs_other, _ = gain(g_other, _DLQE_SCALES[0])
    conv = float(np.max(np.abs(Hs - Hs_check) / np.abs(Hs)))
    gamma_diff = float(np.max(np.abs(Hs - Hs_other) / np.abs(Hs)))
    if conv > 1e-4:
        raise DesignError(f"disturbance-state Kalman gain has not converged in the weight scale (change {conv:.2e})")
    H = D * Hs
    poles = np.linalg.eigvals(Aa - np.outer(H, Ca[0]))
    if np.max(np.abs(poles)) >= 1:
        raise DesignError(f"disturbance-state observer is unstable: poles {poles}")
    return ObserverDesign(
        kind="disturbance_state", A=Aa, B=Ba[:, 0], C=Ca[0], H=H, H_scaled=Hs, scale=D.copy(), poles=poles,
        method=f"dlqe on the max2-scaled model, Gamma {gamma}, Q scaled by {_DLQE_SCALES[0]:g}, H = max2 .* (As M)",
        info={
            "gamma": gamma,
            "gamma_diagonal": g_main,
            "Q_diagonal": DIST_Q,
            "Q_scale": _DLQE_SCALES[0],
            "riccati_residual": res,
            "convergence": conv,
            "convergence_scale": _DLQE_SCALES[1],
            "gamma_variant_difference": gamma_diff,
            "Cds": Cds[0],
        },
    )


def _bode(p, w: np.ndarray) -> dict:
    from ..models import windage_transfer_function

    num, den = windage_transfer_function(p)
    h = np.polyval(num, 1j * w) / np.polyval(den, 1j * w)
    return {"magnitude_db": 20 * np.log10(np.abs(h)), "phase_deg": np.degrees(np.unwrap(np.angle(h)))}


def design_example_2_1(
    *,
    goh: Any = None,
    windage_actual: Any = None,
    windage_observer: Any = None,
    phi: float = 0.1,
    gamma: Literal["drop_last", "drop_first"] = "drop_last",
) -> Example21Design:
    """The design of listing A.1 (see the module notes for every choice).

    Parameters
    ----------
    goh
        :class:`dvsc.models.GohParameters` (thesis values by default).
    windage_actual, windage_observer
        :class:`dvsc.models.WindageParameters` for the actual disturbance
        (Table 2.1 by default) and for the observer (listing A.2's
        ``WindageParameters.mismatched()`` by default).
    phi
        Boundary-layer thickness (listing A.1: 0.1); ``K = phi (1 - lambda)``.
    gamma
        How to read listing A.1's 9x9 ``Gamma`` for 8 states.

    Returns
    -------
    Example21Design
    """
    from ..design import placement_hyperplane
    from ..models import GohParameters, WindageParameters, goh_plant_discrete, windage_model_discrete
    from ..simulate import reference_model
    from ..simulate.trajectory import listing_trajectory_den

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
    F = np.asarray(hp.F, float).reshape(1, -1)
    G = np.asarray(hp.G, float).ravel()
    K = phi * (1.0 - lam)
    # eq. (2.37): H3 computes A_eq = A - B G (A - lam I)/(G B); since K = phi (1 - lam),
    # lam = 1 - K/phi is exactly the listing's alpha.
    A_eq = np.asarray(hp.A_eq, float)
    got = np.asarray(hp.sliding_poles, complex)
    max_err = float(np.max(np.abs(got - np.asarray(hp.requested_poles)) / np.abs(hp.requested_poles)))

    ref = reference_model(A, B, C, listing_trajectory_den(0.2), ts)

    wd_obs = windage_model_discrete(wo, ts=ts)
    wd_act = windage_model_discrete(wa, ts=ts)
    w = np.logspace(2, 5, 400)  # rad/s, listing A.2's bode range
    bode = {"omega": w, "hz": w / (2 * np.pi), "actual": _bode(wa, w), "observer": _bode(wo, w)}

    def wdict(p, sysd) -> dict:
        return {"parameters": p.to_dict(), "A": np.asarray(sysd.A), "B": np.asarray(sysd.B),
                "C": np.asarray(sysd.C), "D": np.asarray(sysd.D), "ts": ts}

    return Example21Design(
        ts=ts, tpi=gp.tpi, A=A, B=B, C=C, requested_poles=np.asarray(hp.requested_poles, complex), F=F, G=G, lam=lam, phi=phi, K=K,
        A_eq=A_eq, sliding_poles=got, max_pole_error=max_err, F_d=np.asarray(ref.F_d, float),
        p_ref=float(ref.p_ref), trajectory_poles=np.asarray(ref.poles),
        windage_actual=wdict(wa, wd_act), windage_observer=wdict(wo, wd_obs), windage_bode=bode,
        bias_observer=_bias_observer(A, B, C),
        disturbance_observer=_disturbance_observer(A, B, C, wd_obs, gamma),
    )


# --------------------------------------------------------------------------
# simulations
# --------------------------------------------------------------------------


def run_example_2_1(
    *,
    seed: int = 2000,
    duration: float = 0.01,
    settle: float = 0.002,
    bias: float = 0.04,
    vibration_amplitude: float = 0.02,
    windage_rms: float = 0.04,
    phi: float = 0.1,
    gamma: Literal["drop_last", "drop_first"] = "drop_last",
    method: Literal["reference", "kernel"] = "reference",
    design: Example21Design | None = None,
) -> Example21Result:
    """Run Example 2.1: design (listing A.1) and the Section 2.5.3 simulations.

    Parameters
    ----------
    seed
        Seed of the model-based (random) disturbance; the same realisation
        is used for every feedforward case. Runs are bit-for-bit repeatable.
    duration
        Simulated time in seconds (listing A.1 ``tstop = 0.01``).
    settle
        Start of the "steady" window for ``off_track_percent_steady`` and
        the Error_1/Error_2 RMS (s).
    bias
        Input bias in volts (Table 2.2: +/-0.04).
    vibration_amplitude
        Volts per harmonic at 120 and 240 Hz (our choice, see module notes).
    windage_rms
        RMS of the model-based disturbance in volts (our choice).
    phi, gamma
        Passed to :func:`design_example_2_1` (ignored when ``design`` is given).
    method
        Simulation engine of :func:`dvsc.simulate.simulate_obdvsc`
        (``"reference"``: the numpy step loop, no JIT start-up; these runs are
        a few hundred steps).
    design
        Reuse a design from :func:`design_example_2_1`.

    Returns
    -------
    Example21Result
    """
    from ..models import WindageParameters, windage_model
    from ..simulate import DvscController, Observer, simulate_obdvsc
    from ..simulate.signals import Bias, ShapedNoise, Sinusoids

    duration = as_positive(duration, "duration")
    settle = as_scalar(settle, "settle")
    if not 0 <= settle < duration:
        raise InputError(f"settle must be in [0, duration) = [0, {duration}); got {settle}")
    bias = as_scalar(bias, "bias")
    vib = as_scalar(vibration_amplitude, "vibration_amplitude")
    if vib < 0:
        raise InputError(f"vibration_amplitude must be >= 0; got {vib}")
    wrms = as_positive(windage_rms, "windage_rms")
    if isinstance(seed, bool) or not isinstance(seed, (int, np.integer)):
        raise InputError(f"seed must be an int; got {seed!r}")
    if method not in ("reference", "kernel"):
        raise InputError(f"method must be 'reference' or 'kernel'; got {method!r}")

    d = design_example_2_1(phi=phi, gamma=gamma) if design is None else design
    if not isinstance(d, Example21Design):
        raise InputError(f"design must be an Example21Design; got {type(d).__name__}")
    ts = d.ts
    n = int(round(duration / ts))
    if n < 2:
        raise InputError(f"duration {duration} s is shorter than two samples of {ts} s")

    ctrl = DvscController(d.A, d.B[:, 0], d.G, d.K, d.phi, "sat")
    bo, do = d.bias_observer, d.disturbance_observer
    obs_bias = Observer.bias(d.A, d.B, d.C, bo.H)
    obs_dist = Observer.disturbance_state(d.A, d.B, d.C, d.windage_observer["A"],
                                          d.windage_observer["C"], do.H)
    plant = (d.A, d.B[:, 0], d.C[0])

    wa = WindageParameters(**d.windage_actual["parameters"])
    vibration = Sinusoids(amplitudes=(vib, vib), frequencies=(120.0, 240.0))
    shaped = ShapedNoise(system=windage_model(wa), rms=wrms, method="zoh", start="stationary")
    # one realisation per scenario, reused by every feedforward case
    rng_seed = np.random.SeedSequence(int(seed))
    s_model, s_comb = rng_seed.spawn(2)
    d_bv = Bias(bias).sample(n, ts) + vibration.sample(n, ts)
    d_mb = shaped.sample(n, ts, np.random.Generator(np.random.PCG64(s_model)))
    d_comb = d_bv + shaped.sample(n, ts, np.random.Generator(np.random.PCG64(s_comb)))

    cases = {
        "none": (obs_bias, False),
        "bias": (obs_bias, True),
        "disturbance_state": (obs_dist, True),
    }
    runs: dict = {}
    t = np.arange(n) * ts
    steady = t >= settle

    def run(scenario: str, ff: str, dist: np.ndarray):
        obs, on = cases[ff]
        r = simulate_obdvsc(plant, obs, ctrl, n_steps=n, ts=ts, disturbance=dist, feedforward=on,
                            tpi=1.0, method=method)
        y = np.asarray(r.y)  # tracks (the Goh model's output)
        runs[(scenario, ff)] = ScenarioRun(
            scenario=scenario, feedforward=ff,
            off_track_percent=float(100 * np.max(np.abs(y))),
            off_track_percent_steady=float(100 * np.max(np.abs(y[steady]))),
            rms_tracks_steady=float(np.sqrt(np.mean(y[steady] ** 2))),
            t=t, y=y, d=np.asarray(r.d), d_hat=np.asarray(r.d_hat), u=np.asarray(r.u),
            s_hat=np.asarray(r.s_hat), fraction_outside=float(np.mean(np.abs(r.s_hat) > d.phi)),
        )
        return runs[(scenario, ff)]

    for ff in cases:
        run("bias_vibration", ff, d_bv)
        run("model_based", ff, d_mb)
    rb = run("combined", "bias", d_comb)
    rd = run("combined", "disturbance_state", d_comb)
    e1 = d_comb - rb.d_hat
    e2 = d_comb - rd.d_hat
    e1r = float(np.sqrt(np.mean(e1[steady] ** 2)))
    e2r = float(np.sqrt(np.mean(e2[steady] ** 2)))

    settings = {
        "seed": int(seed), "duration": duration, "settle": settle, "n_steps": n, "bias": bias,
        "vibration_amplitude": vib, "vibration_hz": [120.0, 240.0], "windage_rms": wrms,
        "windage_noise": "ShapedNoise(method='zoh', start='stationary') through the Table 2.1 model",
        "none_case": "bias-estimator observer, feedforward off", "method": method,
        "position_units": "tracks", "phi": d.phi, "gamma": d.disturbance_observer.info["gamma"],
    }
    return Example21Result(
        design=d, runs=runs, error_1=e1, error_2=e2, error_t=t, error_1_rms=e1r, error_2_rms=e2r,
        error_ratio=e2r / e1r, settings=settings,
    )
