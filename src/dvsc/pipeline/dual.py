"""Design steps for dual-stage drives (issue 17): controller blocks, target filter, multi-input qLTR DVSC.

The steps the example (:mod:`dvsc.pipeline.dual_study`) and the design files
(:mod:`dvsc.project.api_dual`) share:

1. **plant and family**: :func:`dvsc.pipeline.dual_family.dual_family` (temperature corners x PZT gain);
2. **controller blocks**: :func:`dual_blocks`, fixed blocks of the DVSC controller at both actuator
   inputs, and the plant seen behind them
   (:meth:`~dvsc.models.dual_stage.DualStagePlant.with_input_blocks`): 20 dB notches on every
   flexible mode (:func:`mode_notches`, at its aliased frequency; gain stabilisation of what moves
   with temperature) and a leaky trapezoidal **integrator on the PZT channel** (:func:`pzt_integrator`).
   The integrator is what lets one Kalman target express the dual-stage loop: with noise at both
   inputs the target's return difference is ``|1 + L|^2 = 1 + (Q_v |P_v|^2 + Q_p |P_p|^2) / R``, so a
   bare PZT (a static gain) only adds a constant below 0 dB, while a PZT behind an integrator adds a
   ``-20 dB/decade`` branch that takes the crossover from the ``-40 dB/decade`` VCM branch (the
   decoupled design's ``S = S_v S_p`` shape: VCM at low frequency, PZT at crossover);
3. **target filter**: :func:`dual_target`, the Kalman filter of the two-input plant with noise at both
   inputs, ``Q`` scaled so the target loop crosses 0 dB at the requested frequency
   (:func:`dvsc.pipeline.target.design_target`, method "crossover");
4. **multi-input DVSC**: :func:`design_dual_dvsc`, qLTR with ``Qd = rho C_h'C_h`` and
   ``R = diag(1, r_p)`` (:func:`dvsc.design.multi_hyperplane.multi_lqr_hyperplane`), the boundary
   layer of each channel from the noise, ``phi_i = layer_sigmas sigma_{S_i}`` (the analytic
   covariance of ``S`` in the implemented loop; issue 11's rule per channel), ``K_i``, ``gamma_i``,
   ``epsilon_i`` from eqs. 2.42-2.47 per channel. ``observer="current"`` implements the same law on
   the current (filter-form) estimate ``x_hat(k|k)`` (:mod:`dvsc.pipeline.dual_current`): the
   prediction observer's extra sample is what held the recovered loop below its target on the example.

**Units-invariant weights** (``weights="relative"``, the default): the PZT's process noise in the
target and its input weight in the LQR are given relative to the VCM's in output terms, with
``g_v, g_p`` the gains of the two channels of the design plant (its blocks included) to the head
position at the target crossover (:func:`channel_gains`)::

    Q = diag(1, pzt_noise (g_v / g_p)^2),     R = diag(1, pzt_weight (g_p / g_v)^2),

so ``pzt_noise = pzt_weight = 1`` mean "a unit of head motion from either actuator counts the same",
whatever the input units (A and V) and the actuators' gains. Through the PZT weight the VCM's
share of the high-frequency loop is set: a cheap PZT (``pzt_weight`` ~ 0.1) lets the VCM path
roll off before its flexible modes, which is what keeps the design stable with the margins on
the temperature corners; the target (crossover, ``pzt_noise``) sets the recovered loop and so
the PES.

The grid searches over these are in :mod:`dvsc.pipeline.dual_search`, the stroke-limited simulation in
:mod:`dvsc.pipeline.dual_sim`, the whole design of a file in :mod:`dvsc.pipeline.dual_design`.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Any, ClassVar, Literal

import numpy as np

from .._result import Result
from .._validate import as_positive
from ..analysis.mimo import MimoAnalysis, dual_loop, mimo_analysis
from ..analysis.pes import pes_analysis
from ..design.blocks import FixedBlock, discrete_block, notch
from ..design.dual_baseline import aliased_hz
from ..design.multi import solve_multi_constraints
from ..design.multi_hyperplane import MultiHyperplaneDesign, multi_lqr_hyperplane
from ..design.multi_implemented import MultiImplementedController, multi_implemented_controller
from ..errors import InputError
from ..lti.freqresp import freqresp
from .dual_current import OBSERVERS, current_dvsc_controller, loop_view
from .dual_family import FAMILY_FIGURES, TEMPERATURES, DualFamily, dual_family, evaluate_dual_family
from .family import MarginFloors
from .plant import SampledPlant
from .servo_parts import ServoSetup
from .target import TargetDesign, design_target

__all__ = ["mode_notches", "pzt_integrator", "dual_blocks", "channel_gains", "TEMPERATURES", "DEFAULT_FLOORS",
           "DEFAULT_STROKE_FRACTION", "DEFAULT_LAYER_SIGMAS", "DEFAULT_NOTCH_DB", "DEFAULT_INTEGRATOR_HZ",
           "WEIGHTS", "dual_family", "dual_target", "DualDvscDesign", "design_dual_dvsc", "DualFamily",
           "evaluate_dual_family", "FAMILY_FIGURES", "OBSERVERS"]

#: Floors on the loop broken at the sensor and the ceiling on peak |S| (issue 11's documented defaults).
DEFAULT_FLOORS = MarginFloors(gain_margin_db=6.0, phase_margin_deg=30.0, peak_sensitivity_db=6.0)
#: Largest accepted 3-sigma PZT displacement as a fraction of the stroke (the limit is then reached in
#: about 0.3 % of the samples of a Gaussian displacement at 1.0; 0.5 keeps it to ~1e-9)
DEFAULT_STROKE_FRACTION = 0.5
#: Boundary layer per channel in standard deviations of that sliding variable (issue 11's default)
DEFAULT_LAYER_SIGMAS = 4.0
#: Depth of the mode notches of :func:`dual_blocks` (dB): with it the temperature corners keep the
#: margins; 10 dB and 30 dB gave the same PES and margins on the example to 0.1 dB, none lost ~2 dB of GM
DEFAULT_NOTCH_DB = 20.0
#: Corner of the PZT channel's leaky integrator (Hz): low enough to act as an integrator from a tenth of
#: the crossover up (the PES of the example changed by < 0.01 % of track between 50 and 150 Hz), high
#: enough to stay distinct from the VCM's rigid-body poles at z = 1 (one output cannot observe two
#: independent modes at one eigenvalue)
DEFAULT_INTEGRATOR_HZ = 50.0
#: How the PZT's noise and input weight are given (module docstring).
WEIGHTS = ("relative", "absolute")


def mode_notches(plant: Any, *, depth_db: float = 20.0, width_fraction: float = 0.3,
                 nyquist_fraction: float = 0.9) -> tuple[tuple, tuple]:
    """Fixed notches on every flexible mode of both actuators (at its aliased frequency), and a Nyquist zero on the PZT.

    The DVSC is designed on the plant behind these blocks
    (:meth:`~dvsc.models.dual_stage.DualStagePlant.with_input_blocks`): the model-based compensator
    then does not rely on cancelling lightly damped modes that move with temperature.

    Parameters
    ----------
    plant : DualStagePlant
        The bare plant.
    depth_db, width_fraction : float
        Notch depth, and width as a fraction of the centre frequency.
    nyquist_fraction : float
        Modes aliasing above this fraction of Nyquist get no notch (the Nyquist zero takes them).

    Returns
    -------
    (tuple of FixedBlock, tuple of FixedBlock)
        VCM blocks, PZT blocks.

    Raises
    ------
    InputError
        Bad depth or width (:func:`dvsc.design.blocks.notch`).

    Examples
    --------
    >>> from dvsc.models.dual_stage import example_dual_stage
    >>> v, p = mode_notches(example_dual_stage())
    >>> len(v), [b.name for b in p]
    (6, ['Nyquist zero', 'notch 9000 Hz', 'notch 6000 Hz'])
    """
    ts = plant.ts
    nyq = 0.5 / ts

    def notches(act: Any) -> list:
        out = []
        for _, f, _ in act.modes:
            fa = aliased_hz(f, ts)
            if f > 0 and fa < nyquist_fraction * nyq:
                out.append(notch(fa, depth_db, width_fraction * fa, ts, name=f"notch {fa:.0f} Hz"))
        return out

    return tuple(notches(plant.vcm)), (discrete_block(([0.5, 0.5], [1.0, 0.0]), ts, name="Nyquist zero"),
                                       *notches(plant.pzt))


def pzt_integrator(ts: float, corner_hz: float = DEFAULT_INTEGRATOR_HZ, *, name: str = "PZT integrator") -> FixedBlock:
    """A leaky trapezoidal integrator ``(z + 1) / (2 (z - a))``, ``a = exp(-2 pi corner_hz ts)`` (module docstring).

    Its zero at ``z = -1`` takes the place of the Nyquist zero of :func:`mode_notches` (the PZT's main
    mode aliases near Nyquist); its realisation (feedthrough ``1/2``) is what the anti-windup uses to
    place the PZT's applied voltage in the design model (:func:`dvsc.design.multi_implemented.anti_windup`).
    The pole stays inside the unit circle: the trapezoid's feedthrough and a pole at ``z = 1`` beside
    the VCM's rigid body would make a mode at ``z = 1`` that one measured output cannot observe.

    Parameters
    ----------
    ts : float
        Sample time (s).
    corner_hz : float
        Where the integral action stops (Hz, > 0, below Nyquist).
    name : str

    Returns
    -------
    FixedBlock

    Raises
    ------
    InputError
        A non-positive ``ts`` or a corner at or above Nyquist.

    Examples
    --------
    >>> b = pzt_integrator(25e-6, 50.0)
    >>> round(float(abs(b.freqresp([2 * np.pi * 2000.0])[0])), 3), b.D.tolist()
    (3.168, [[0.5]])
    """
    step, fc = as_positive(ts, "ts"), as_positive(corner_hz, "corner_hz")
    if fc >= 0.5 / step:
        raise InputError(f"corner_hz = {fc:g} must be below the Nyquist frequency {0.5 / step:g} Hz")
    a = math.exp(-2 * math.pi * fc * step)
    # x(k+1) = a x + v,  u = (1 + a)/2 x + v/2:  u/v = (z + 1) / (2 (z - a))
    return FixedBlock(np.array([[a]]), np.array([[1.0]]), np.array([[0.5 * (1 + a)]]), np.array([[0.5]]), step,
                      np.array([0.5, 0.5]), np.array([1.0, -a]), "discrete", str(name),
                      {"corner_hz": fc, "pole": a})


def dual_blocks(plant: Any, *, notch_depth_db: float | None = DEFAULT_NOTCH_DB,
                integrator_hz: float | None = DEFAULT_INTEGRATOR_HZ) -> tuple[tuple, tuple]:
    """The DVSC controller's fixed blocks at both actuator inputs (module docstring, step 2).

    Parameters
    ----------
    plant : DualStagePlant
        The bare plant.
    notch_depth_db : float, optional
        Depth of :func:`mode_notches` (None: no notches, and the Nyquist zero only without an integrator).
    integrator_hz : float, optional
        Corner of :func:`pzt_integrator` on the PZT channel (None: no integrator).

    Returns
    -------
    (tuple of FixedBlock, tuple of FixedBlock)
        VCM blocks, PZT blocks (in :meth:`~dvsc.models.dual_stage.DualStagePlant.with_input_blocks` order:
        the first block is next to the actuator).

    Raises
    ------
    InputError
        Bad depth or corner.

    Examples
    --------
    >>> from dvsc.models.dual_stage import example_dual_stage
    >>> v, p = dual_blocks(example_dual_stage())
    >>> len(v), [b.name for b in p]
    (6, ['PZT integrator', 'notch 9000 Hz', 'notch 6000 Hz'])
    """
    if notch_depth_db is None:
        vb: tuple = ()
        pb: tuple = () if integrator_hz is not None else (discrete_block(([0.5, 0.5], [1.0, 0.0]), plant.ts,
                                                                          name="Nyquist zero"),)
    else:
        vb, pb = mode_notches(plant, depth_db=notch_depth_db)
        if integrator_hz is not None:
            pb = pb[1:]  # the trapezoid's zero at -1 replaces the Nyquist zero
    if integrator_hz is not None:
        pb = (pzt_integrator(plant.ts, integrator_hz),) + tuple(pb)
    return tuple(vb), tuple(pb)


def channel_gains(plant: Any, f_hz: float) -> tuple[float, float]:
    """``(g_vcm, g_pzt)``: the gains from each input of ``plant`` (its input blocks included) to the head position.

    Parameters
    ----------
    plant : DualStagePlant
    f_hz : float
        Frequency (Hz, > 0).

    Returns
    -------
    (float, float)
        Output units per input unit.

    Raises
    ------
    InputError
        A non-positive frequency, or a channel with no gain there.

    Examples
    --------
    >>> from dvsc.models.dual_stage import example_dual_stage
    >>> gv, gp = channel_gains(example_dual_stage(), 100.0)
    >>> round(gp, 4), gv > 1000  # the PZT's static gain; the VCM's rigid body 1e9 / (2 pi 100)^2
    (0.02, True)
    """
    f = as_positive(f_hz, "f_hz")
    P = freqresp(plant.A, plant.B, plant.head, np.zeros((1, 2)), np.array([2 * math.pi * f]), dt=plant.ts)[0, 0]
    g = np.abs(P)
    if not np.all(g > 0) or not np.all(np.isfinite(g)):
        raise InputError(f"a channel of the plant has no finite nonzero gain at {f:g} Hz: {g.tolist()}")
    return float(g[0]), float(g[1])


def _weights(weights: str) -> str:
    if weights not in WEIGHTS:
        raise InputError(f"weights must be one of {', '.join(WEIGHTS)}; got {weights!r}")
    return weights


def _view(plant: Any) -> SampledPlant:
    """The two-input design model with the head position as its one output (for the target filter)."""
    return SampledPlant(plant.A, plant.B, plant.head, np.zeros((1, 2)), plant.ts, output_unit=plant.output_unit)


def dual_target(plant: Any, *, crossover_hz: float, pzt_noise: float = 1.0,
                weights: Literal["relative", "absolute"] = "relative", omega: Any = None) -> TargetDesign:
    """Target filter of the two-input plant: Kalman filter with noise at both inputs, scaled to a crossover.

    Parameters
    ----------
    plant : DualStagePlant
        The design plant (with its controller blocks, :func:`dual_blocks`).
    crossover_hz : float
        Where the target loop ``C_h Phi H`` crosses 0 dB.
    pzt_noise : float
        Process noise at the PZT input relative to the VCM's (> 0): in output terms at the crossover
        (``weights="relative"``, module docstring) or as the ratio of the two input variances.
    weights : {"relative", "absolute"}
    omega : array_like, optional
        Analysis grid (rad/s).

    Returns
    -------
    TargetDesign
        ``Q`` is the scaled ``diag(1, q_p)``.

    Raises
    ------
    InputError
        Bad values.
    InfeasibleError
        No scale reaches the crossover.

    Examples
    --------
    >>> from dvsc.models.dual_stage import toy_dual_stage
    >>> t = dual_target(toy_dual_stage(), crossover_hz=2000.0)
    >>> round(t.crossover / (2 * np.pi), 3), t.H.shape
    (2000.0, (6, 1))
    """
    fc = as_positive(crossover_hz, "crossover_hz")
    q = as_positive(pzt_noise, "pzt_noise")
    if _weights(weights) == "relative":
        gv, gp = channel_gains(plant, fc)
        q *= (gv / gp) ** 2
    return design_target(_view(plant), method="crossover", G="input", Q=[1.0, q], R=1.0, crossover=2 * math.pi * fc,
                         omega=omega)


@dataclass(frozen=True, repr=False)
class DualDvscDesign(Result):
    """A multi-input DVSC design for a dual-stage plant (module docstring, step 4).

    Attributes
    ----------
    alphas : (2,) ndarray
        Achieved preset eigenvalues (VCM channel, PZT channel).
    rho, pzt_weight : float
        As given (``pzt_weight`` relative or absolute, ``weights``).
    R : (2,) ndarray
        The LQR input weight used (absolute).
    weights : str
    target_crossover_hz : float or None
    layer_sigmas : float
    sigma_S : (2,) ndarray
        Standard deviation of each sliding variable in the implemented loop (from the models).
    parameters : MultiDvscParameters
        ``phi, K, gamma, epsilon`` per channel.
    analysis : MimoAnalysis
        On the nominal plant.
    hyperplane : MultiHyperplaneDesign
        (not in ``to_dict``)
    controller : MultiImplementedController or CurrentDvscController
        (not in ``to_dict``)
    target : TargetDesign
        (not in ``to_dict``)
    plant : DualStagePlant
        The design plant (with its input blocks, if any; not in ``to_dict``).
    observer : str
        ``"prediction"`` or ``"current"`` (:data:`OBSERVERS`).

    Examples
    --------
    >>> from dvsc.models.dual_stage import toy_dual_stage
    >>> from dvsc.models.disturbances import force_noise, sensor_noise
    >>> p = toy_dual_stage()
    >>> s = ServoSetup(disturbances=(force_noise(1.5e-4), sensor_noise(1.2e-3)), track_pitch=0.1)
    >>> d = design_dual_dvsc(p, dual_target(p, crossover_hz=2000.0), setup=s, alphas=[-0.5, -0.6], rho=1e6)
    >>> d.analysis.stable, d.parameters.m
    (True, 2)
    """

    _plot_kind: ClassVar[str | None] = None

    alphas: np.ndarray
    rho: float
    pzt_weight: float
    R: np.ndarray
    weights: str
    target_crossover_hz: float | None
    layer_sigmas: float
    sigma_S: np.ndarray
    parameters: Any
    analysis: MimoAnalysis
    hyperplane: MultiHyperplaneDesign = field(repr=False, metadata={"json": False})
    controller: MultiImplementedController = field(repr=False, metadata={"json": False})
    target: TargetDesign = field(repr=False, metadata={"json": False})
    plant: Any = field(default=None, repr=False, metadata={"json": False})
    observer: str = "prediction"


def _sigma_S(loop: Any) -> np.ndarray:
    out = []
    for name in ("S_vcm", "S_pzt"):
        out.append(pes_analysis(loop.servo_view(name), spectrum=False).three_sigma / 3.0)
    return np.array(out)


def _input_weight(plant: Any, target: TargetDesign, pzt_weight: float, weights: str) -> np.ndarray:
    r = as_positive(pzt_weight, "pzt_weight")
    if _weights(weights) == "relative":
        w = target.requested_crossover if target.requested_crossover is not None else target.crossover
        if w is None:
            raise InputError("weights='relative' needs the target's crossover (a target made with a crossover)")
        gv, gp = channel_gains(plant, w / (2 * math.pi))
        r *= (gp / gv) ** 2
    return np.array([1.0, r])


def design_dual_dvsc(plant: Any, target: TargetDesign, *, setup: ServoSetup, alphas: Any = (-0.5, -0.6),
                     rho: float = 1e6, pzt_weight: float = 1.0, weights: Literal["relative", "absolute"] = "relative",
                     layer_sigmas: float = DEFAULT_LAYER_SIGMAS, phi: Any = None, switching: str = "sat",
                     directions: Any = "auto", metric: str = "reachability", evaluate_on: Any = None,
                     spectrum: bool = False, name: str = "dual-stage DVSC",
                     observer: str = "prediction") -> DualDvscDesign:
    """The multi-input qLTR DVSC design (module docstring, step 4) with its nominal analysis.

    Parameters
    ----------
    plant : DualStagePlant
        The design plant (with the controller's blocks, :func:`dual_blocks`).
    target : TargetDesign
        :func:`dual_target`.
    setup : ServoSetup
        Disturbances and track pitch (the boundary layers come from the noise).
    alphas : (2,) array_like
        One per channel, in (-1, 0).
    rho : float
        ``Qd = rho C_h'C_h``.
    pzt_weight : float
        The PZT's input weight (module docstring; ``R = diag(1, r_p)``).
    weights : {"relative", "absolute"}
    layer_sigmas : float
        ``phi_i = layer_sigmas sigma_{S_i}`` (unless ``phi`` is given).
    phi : float or (2,) array_like, optional
    switching : {"sat", "sgn", "unit"}
    directions : "auto", "optimal" or (2, 2) array_like
    metric : {"reachability", "given"}
        Of the nearest-weight problem (:func:`~dvsc.design.multi_weight.multi_nearest_weight`).
    evaluate_on : DualStagePlant, optional
        The plant the boundary layers and the analysis are computed on (default ``plant``): the full plant
        when ``plant`` is a reduced design model (:meth:`~dvsc.models.dual_stage.DualStagePlant.reduced`).
    spectrum : bool
        Keep the PES spectrum in ``analysis.pes``.
    name : str
    observer : {"prediction", "current"}
        The law on the predicted estimate ``x_hat(k|k-1)`` with ``H = target.H``
        (:func:`~dvsc.design.multi_implemented.multi_implemented_controller`) or on the current one
        ``x_hat(k|k)`` with ``M = target.M`` (:func:`~dvsc.pipeline.dual_current.current_dvsc_controller`).

    Returns
    -------
    DualDvscDesign

    Raises
    ------
    InputError, InfeasibleError, DesignError, RiccatiError
        From the hyperplane design or the constraints.

    Examples
    --------
    >>> from dvsc.models.dual_stage import toy_dual_stage
    >>> from dvsc.models.disturbances import force_noise, sensor_noise
    >>> p = toy_dual_stage()
    >>> s = ServoSetup(disturbances=(force_noise(1.5e-4), sensor_noise(1.2e-3)), track_pitch=0.1)
    >>> d = design_dual_dvsc(p, dual_target(p, crossover_hz=2000.0), setup=s, rho=1e6)
    >>> bool(np.allclose(d.parameters.phi, 4.0 * d.sigma_S))
    True
    """
    if observer not in OBSERVERS:
        raise InputError(f"observer must be one of {', '.join(OBSERVERS)}; got {observer!r}")
    A, B, Ch = plant.A, plant.B, plant.head
    R = _input_weight(plant, target, pzt_weight, weights)
    hd = multi_lqr_hyperplane(A, B, as_positive(rho, "rho") * Ch.T @ Ch, alphas, R=R, directions=directions,
                              metric=metric, dt=plant.ts)
    al = hd.alphas
    ls = as_positive(layer_sigmas, "layer_sigmas")

    def build(p: Any) -> Any:
        if observer == "current":
            return current_dvsc_controller((A, B, Ch), hd.G, K=p.K, phi=p.phi, M=target.M, ts=plant.ts,
                                           switching=switching, names=("vcm", "pzt"), name=name)
        return multi_implemented_controller((A, B, Ch), hd.G, K=p.K, phi=p.phi, H=target.H, ts=plant.ts,
                                            switching=switching, names=("vcm", "pzt"), name=name)

    trial = solve_multi_constraints(alpha=al, dt=plant.ts, phi=1.0)
    k1 = build(trial)
    ev = plant if evaluate_on is None else evaluate_on
    loop = dual_loop(ev, loop_view(k1), disturbances=setup.disturbances)
    sig = _sigma_S(loop) if loop.stable else np.full(2, math.nan)
    if phi is None:
        ph = ls * sig if loop.stable else trial.phi
    else:
        ph = phi
    params = solve_multi_constraints(alpha=al, dt=plant.ts, phi=np.broadcast_to(np.asarray(ph, float), (2,)).copy())
    k = build(params)
    an = mimo_analysis(dual_loop(ev, loop_view(k), disturbances=setup.disturbances), name=name,
                       track_pitch=setup.track_pitch, output=setup.output, combine=setup.combine, spectrum=spectrum)
    tc = None if target.crossover is None else target.crossover / (2 * math.pi)
    return DualDvscDesign(al, float(rho), float(pzt_weight), R, weights, tc, ls, sig, params, an, hd, k, target, plant,
                          observer)
