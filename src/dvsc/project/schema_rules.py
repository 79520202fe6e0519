"""Design-file sections of the design rules (issue 11): ``[rules]`` and ``[optimize]``.

``[rules]`` (absent: the file's explicit choices are used as they are)
makes the DVSC design by :func:`dvsc.pipeline.rules_design.auto_design`:
the Kalman target of the ``[[disturbances]]`` statistics, integral action,
auto-rho relative to the plant's own gain with the plateau rule and, with a
``[family]``, only a rho stable with the margin floors on every member, and
``phi = "auto"`` (the boundary layer from the analytic covariance of ``S``).

``[optimize]`` (absent: off) runs the PES-optimal search
(:func:`dvsc.pipeline.optimize.pes_search`) over alpha x rho x target weights
with the margin floors, and compares with the plain LQG controller and the
``[baseline]``.

Both sections validate like the rest of the file (every problem at once,
with its key path); :meth:`RulesSpec.auto_design_kwargs` and
:meth:`OptimizeSpec.pes_search_kwargs` turn them into the keyword arguments of
those functions (plant, disturbances, family, track pitch, blocks and
baseline come from the other sections).
"""

from __future__ import annotations

from typing import Annotated, Any, Literal

from pydantic import Field

from .schema_base import LIMITS, Bool, Checked, Num, bad, fld, section

__all__ = ["RulesSpec", "OptimizeSpec", "RULES_DEFAULTS"]

#: Defaults shared with :mod:`dvsc.pipeline` (kept here as numbers so that the check path imports no numerics;
#: tests/rules check they equal the pipeline's constants).
RULES_DEFAULTS = {
    "alpha": -0.9, "layer_sigmas": 4.0, "integrator_ratio": 5.0, "tolerance_db": -20.0, "rho_min": 1e-8,
    "rho_max": 1e16, "gain_margin_db": 6.0, "phase_margin_deg": 30.0, "peak_sensitivity_db": 6.0,
    "optimize_alpha": (-0.95, -0.9, -0.8, -0.65, -0.5, -0.35, -0.2),
    "optimize_rho": tuple(10.0**k for k in range(0, 13, 2)), "optimize_q_scale": (1.0, 10.0, 100.0, 1000.0),
    "lqg_rho": tuple(10.0**k for k in range(0, 9, 2)),
}

_Alpha = Annotated[float, Field(strict=True, gt=-1.0, lt=0.0, allow_inf_nan=False)]
_Pos = Annotated[float, Field(strict=True, gt=0.0, allow_inf_nan=False)]
_Vec = LIMITS["vector"]


def _floors(s: Any) -> Any:
    from ..pipeline.family import MarginFloors  # design-time only (the check path imports no numerics)

    return MarginFloors(gain_margin_db=s.gain_margin_db, phase_margin_deg=s.phase_margin_deg,
                        peak_sensitivity_db=s.peak_sensitivity_db)


@section
class RulesSpec(Checked):
    """``[rules]``: the DVSC design by the rules of issue 11 (module docstring).

    Attributes
    ----------
    alpha : float
    phi : "auto" or float
    layer_sigmas, layer_probability : float
    integral : bool
    integrator_ratio : float
    crossover, q_scale : float
    tolerance_db : float
    rule : str
    rho_min, rho_max : float
    refine : int
    family, robust : bool
    gain_margin_db, phase_margin_deg, peak_sensitivity_db : float

    Examples
    --------
    >>> RulesSpec().auto_design_kwargs()["rho_range"]
    (1e-08, 1e+16)
    >>> RulesSpec(phi=2e-3).auto_design_kwargs()["phi"]
    0.002
    """

    alpha: Literal["auto"] | _Alpha = fld("auto", "'auto' (-0.9, -0.7, -0.5, -0.3 in turn until one is admissible) "
                                          "or the preset sliding eigenvalue, -1 < alpha < 0 (eqs. 2.45-2.46)")
    phi: Literal["auto"] | _Pos = fld("auto", "'auto' (the boundary layer from the noise on S) or a boundary "
                                      "layer > 0, then checked against the noise", unit="sliding-variable unit")
    layer_sigmas: Annotated[float, Field(strict=True, gt=0.0, le=10.0, allow_inf_nan=False)] | None = fld(
        None, "instead of layer_probability: phi = layer_sigmas x sigma_S, 0 < layer_sigmas <= 10")
    layer_probability: Annotated[float, Field(strict=True, gt=0.5, lt=1.0)] | None = fld(
        None, "the fraction of time S stays inside the layer, 0.5 < p < 1 (default: that of a 4-sigma Gaussian "
        "layer, 99.994 %)")
    integral: Bool = fld(True, "integral action: the bias augmentation with feedforward (zero static error "
                         "against constant forces)")
    integrator_ratio: Annotated[float, Field(strict=True, gt=1.0, allow_inf_nan=False)] = fld(
        RULES_DEFAULTS["integrator_ratio"], "the bias pole at target crossover / integrator_ratio, > 1")
    crossover: _Pos | None = fld(None, "target crossover (default: the Kalman filter of the disturbance "
                                 "statistics as it is)", unit="rad/s")
    q_scale: _Pos = fld(1.0, "factor on the process noise of the disturbance statistics' Kalman weights, > 0")
    tolerance_db: Num = fld(RULES_DEFAULTS["tolerance_db"], "auto-rho tolerance on the relative recovery error",
                            unit="dB")
    rule: Literal["plateau", "smallest"] = fld("plateau", "'plateau': where no rho reaches the tolerance, the "
                                               "smallest rho where the recovery error stops improving; 'smallest'")
    rho_min: _Pos = fld(RULES_DEFAULTS["rho_min"], "smallest rho scanned, relative to the plant's gain scale")
    rho_max: _Pos = fld(RULES_DEFAULTS["rho_max"], "largest rho scanned, relative to the plant's gain scale")
    refine: Annotated[int, Field(strict=True, ge=0, le=52)] = fld(6, "bisection steps between decades, 0..52")
    family: Bool = fld(True, "with a [family]: admit only a rho stable with the floors on every member")
    robust: Bool = fld(False, "stabilize the modes above crossover by gain (a reduced design model, automatic "
                       "notches sized over the family) and choose by the worst member's PES with the floors on "
                       "every plant (dvsc.pipeline.robust); integral action is then chosen too unless given")
    gain_margin_db: Num = fld(RULES_DEFAULTS["gain_margin_db"], "gain-margin floor of the implemented loop",
                              unit="dB")
    phase_margin_deg: Num = fld(RULES_DEFAULTS["phase_margin_deg"], "phase-margin floor", unit="deg")
    peak_sensitivity_db: Num = fld(RULES_DEFAULTS["peak_sensitivity_db"], "peak |S| ceiling", unit="dB")

    @classmethod
    def _presence_problems(cls, raw: dict) -> list:
        if "layer_sigmas" in raw and "layer_probability" in raw:
            return [bad(("layer_probability",), raw["layer_probability"], "layer_sigmas or layer_probability, "
                        "not both")]
        return []

    def _problems(self) -> list:
        if self.rho_min > self.rho_max:
            return [bad(("rho_max",), self.rho_max, f"rho_max >= rho_min = {self.rho_min:g}")]
        return []

    def auto_design_kwargs(self) -> dict:
        """Keyword arguments of :func:`dvsc.pipeline.rules_design.auto_design` (the other sections add the rest)."""
        kw: dict[str, Any] = {
            "alpha": self.alpha, "phi": None if self.phi == "auto" else float(self.phi),
            "integral": self.integral, "integrator_ratio": self.integrator_ratio, "crossover": self.crossover,
            "q_scale": self.q_scale, "tolerance_db": self.tolerance_db, "rule": self.rule,
            "rho_range": (self.rho_min, self.rho_max), "refine": self.refine, "floors": _floors(self)}
        if self.layer_probability is not None:
            kw["probability"] = self.layer_probability
        elif self.layer_sigmas is not None:
            kw["layer_sigmas"] = self.layer_sigmas
        return kw


@section
class OptimizeSpec(Checked):
    """``[optimize]``: the PES-optimal search over alpha, rho and the target weights (module docstring).

    Attributes
    ----------
    alpha, rho, q_scale, crossover : tuple of float
    over : str
    forms : tuple of str
    refine : int
    lqg : bool
    lqg_rho : tuple of float
    gain_margin_db, phase_margin_deg, peak_sensitivity_db : float

    Examples
    --------
    >>> kw = OptimizeSpec(alpha=(-0.9, -0.5)).pes_search_kwargs()
    >>> kw["alphas"], kw["over"], len(kw["rhos"])
    ((-0.9, -0.5), 'worst', 7)
    """

    alpha: Annotated[tuple[_Alpha, ...], Field(min_length=1, max_length=_Vec)] = fld(
        RULES_DEFAULTS["optimize_alpha"], "alphas searched, each -1 < alpha < 0")
    rho: Annotated[tuple[_Pos, ...], Field(min_length=1, max_length=_Vec)] = fld(
        RULES_DEFAULTS["optimize_rho"], "rhos searched, relative to the plant's gain scale, each > 0")
    q_scale: Annotated[tuple[_Pos, ...], Field(max_length=_Vec)] = fld(
        RULES_DEFAULTS["optimize_q_scale"], "target filters: the disturbance statistics' Kalman weights with Q "
        "scaled by each factor")
    crossover: Annotated[tuple[_Pos, ...], Field(max_length=_Vec)] = fld(
        (), "further target filters of these crossovers", unit="rad/s")
    over: Literal["nominal", "worst", "mean"] = fld("worst", "the PES minimized: the nominal plant's, the worst "
                                                    "family member's, or the mean")
    forms: Annotated[tuple[Literal["prediction", "current"], ...], Field(min_length=1, max_length=2)] = fld(
        ("prediction",), "observer forms searched: 'prediction' (eq. 2.28) and/or 'current' (eq. 3.23)")
    refine: Annotated[int, Field(strict=True, ge=0, le=8)] = fld(2, "refinement rounds around the best grid "
                                                                 "point, 0..8")
    lqg: Bool = fld(True, "compare with the plain LQG controller of the same plant and noise")
    lqg_rho: Annotated[tuple[_Pos, ...], Field(min_length=1, max_length=_Vec)] = fld(
        RULES_DEFAULTS["lqg_rho"], "relative LQR weights of the LQG comparison")
    gain_margin_db: Num = fld(RULES_DEFAULTS["gain_margin_db"], "gain-margin floor", unit="dB")
    phase_margin_deg: Num = fld(RULES_DEFAULTS["phase_margin_deg"], "phase-margin floor", unit="deg")
    peak_sensitivity_db: Num = fld(RULES_DEFAULTS["peak_sensitivity_db"], "peak |S| ceiling", unit="dB")

    def _problems(self) -> list:
        n = len(self.alpha) * len(self.rho) * (len(self.q_scale) + len(self.crossover)) * len(self.forms)
        out = []
        if not self.q_scale and not self.crossover:
            out.append(bad(("q_scale",), self.q_scale, "at least one target filter (q_scale or crossover)"))
        if n > 2 * LIMITS["sweep"]:
            out.append(bad(("alpha",), len(self.alpha), f"at most {2 * LIMITS['sweep']} candidates (alpha x rho x "
                           f"targets x forms); this grid has {n}"))
        return out

    def pes_search_kwargs(self) -> dict:
        """Keyword arguments of :func:`dvsc.pipeline.optimize.pes_search` (the other sections add the rest)."""
        return {"alphas": tuple(self.alpha), "rhos": tuple(self.rho), "q_scales": tuple(self.q_scale) or None,
                "crossovers": tuple(self.crossover) or None, "over": self.over, "forms": tuple(self.forms),
                "refine": self.refine, "lqg": self.lqg, "lqg_rhos": tuple(self.lqg_rho), "floors": _floors(self)}


