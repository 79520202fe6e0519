"""Design rules that hold on any plant: the boundary layer from the noise and integral action (issue 11.1, 11.3).

Boundary layer from the loop's noise (``phi = "auto"``)
-------------------------------------------------------
Inside the boundary layer ``|S| <= phi`` the DVSC law is linear (eq. 4.2)
and depends on ``G``, ``alpha`` and the observer only, not on ``phi``
(``K/phi = 1 - alpha``), so the sliding variable's statistics under the
disturbance models are those of the implemented linear loop
(:func:`dvsc.design.implemented.implemented_controller`,
:func:`dvsc.analysis.servo.servo_loop`) whatever ``phi`` is. With them:

* the random part of ``S`` (NRRO, flutter, sensor and force noise, PSD
  tables) is Gaussian with the analytic standard deviation ``sigma_rnd``
  (discrete Lyapunov equation, :func:`dvsc.analysis.pes.pes_analysis`);
* the RRO part is a deterministic periodic waveform ``r(t)``: each harmonic
  through the loop's channel to ``S`` (amplitude and phase);
* the fraction of time outside the layer is
  ``mean_t [Q((phi - r(t))/sigma_rnd) + Q((phi + r(t))/sigma_rnd)]``
  (``Q`` the Gaussian tail), over one spindle period.

:func:`auto_phi` sets the smallest ``phi`` whose predicted fraction of time
inside is the stated probability ``p``: by default that of a 4-sigma Gaussian
layer (:data:`DEFAULT_LAYER_SIGMAS` = 4: ``p = erf(4 / sqrt 2)`` = 99.994 %;
with RRO in ``S`` the tails are lighter than Gaussian and ``phi`` comes out a
little below ``4 sigma_S``), or ``phi = layer_sigmas * sigma_S`` when
``layer_sigmas`` is given (``sigma_S`` the RMS of ``S``, RRO and noise together). The other DVSC quantities follow from ``(alpha, dt, phi)`` by eqs.
2.42-2.47 (:func:`dvsc.design.solve_constraints`: ``K = phi (1 - alpha)``,
``gamma = phi (1 + alpha)``, ``epsilon = -alpha phi / dt``; ``alpha`` in
(-1, 0)). :func:`layer_check` reports ``sigma_S / phi`` for any design and
warns when the layer is thinner than the noise: then ``S`` is outside the
layer much of the time and the linear analysis does not describe the loop.

Integral action: :mod:`dvsc.pipeline.rules_integral` (its names are re-exported here).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Any, ClassVar

import numpy as np
from scipy.special import erfc

from .._format import num, percent
from .._result import Result
from .._validate import as_positive
from ..analysis.pes import pes_analysis
from ..analysis.servo import ServoLoop, servo_loop
from ..design.implemented import implemented_controller
from ..errors import DesignError, InputError
from .hyperplanes import dvsc_parameters
from .plant import SampledPlant
from .scenarios import ObserverDesign

__all__ = ["SlidingStatistics", "sliding_statistics", "LayerCheck", "layer_check", "PhiChoice", "auto_phi",
           "IntegralAction", "integral_action", "probability_of_sigmas", "fraction_outside", "phi_for_probability",
           "DEFAULT_LAYER_SIGMAS", "DEFAULT_INTEGRATOR_RATIO"]

from .rules_integral import DEFAULT_INTEGRATOR_RATIO, IntegralAction, integral_action  # noqa: E402 (re-export)

#: Default boundary layer: phi = 4 sigma_S (Gaussian S inside 99.994 % of the time).
DEFAULT_LAYER_SIGMAS = 4.0
#: Points per period of the highest RRO harmonic on the waveform grid (a trigonometric polynomial of
#: degree h is averaged exactly by > 2 h uniform points; the tail function is smooth, 16 is plenty).
RRO_POINTS_PER_HARMONIC = 16
#: Spindle periods averaged when RRO sources have different spindle frequencies (not one period).
RRO_PERIODS = 50
#: Largest waveform grid.
RRO_MAX_POINTS = 200_000
#: Bisection steps for phi from a probability (relative accuracy 2^-60 of the bracket).
PHI_BISECT = 60
#: sigma_S at the chosen phi must equal the one at phi = 1 to this (it does not depend on phi inside the layer).
PHI_INDEPENDENCE_RTOL = 1e-6
#: A layer holds S "as asked" when its outside fraction exceeds the allowed one by no more than this (relative):
#: the bisection of phi for a probability stops at 2^-60 of its bracket, far inside it.
PROBABILITY_RTOL = 1e-6


def probability_of_sigmas(n_sigmas: float) -> float:
    """``P(|X| <= n sigma)`` for a Gaussian ``X``: ``erf(n / sqrt 2)``.

    Parameters
    ----------
    n_sigmas : float

    Returns
    -------
    float

    Raises
    ------
    InputError
        A non-positive ``n_sigmas``.

    Examples
    --------
    >>> round(probability_of_sigmas(4.0), 6), round(probability_of_sigmas(2.0), 4)
    (0.999937, 0.9545)
    """
    return math.erf(as_positive(n_sigmas, "n_sigmas") / math.sqrt(2.0))


@dataclass(frozen=True, repr=False)
class SlidingStatistics(Result):
    """The sliding variable's statistics inside the layer under the loop's disturbances.

    Attributes
    ----------
    sigma_S : float
        RMS of ``S`` (RRO and random parts together).
    sigma_random : float
        Standard deviation of the random (Gaussian) part.
    rms_rro : float
        RMS of the RRO part.
    rro_waveform : ndarray
        ``r(t)`` of the RRO part on :attr:`rro_time` (empty without RRO).
    rro_time : ndarray
    shares : dict
        Disturbance name -> its variance on ``S``.

    Examples
    --------
    >>> st = SlidingStatistics(0.5, 0.5, 0.0, np.zeros(0), np.zeros(0), {"noise": 0.25})
    >>> round(fraction_outside(1.0, st), 6)  # a 2-sigma layer
    0.0455
    """

    sigma_S: float
    sigma_random: float
    rms_rro: float
    rro_waveform: np.ndarray = field(repr=False)
    rro_time: np.ndarray = field(repr=False)
    shares: dict = field(default_factory=dict)


def _rro_grid(loop: ServoLoop) -> tuple[np.ndarray, np.ndarray]:
    """``(t, r(t))``: the RRO part of ``S`` over one spindle period (or :data:`RRO_PERIODS` of the slowest)."""
    harm = [d for d in loop.disturbances if d.kind == "harmonic"]
    if not harm:
        return np.zeros(0), np.zeros(0)
    f0 = sorted({float(d.spindle_hz) for d in harm})
    fmax = max(float(np.max(d.frequencies_hz)) for d in harm)
    periods = 1 if len(f0) == 1 else RRO_PERIODS
    T = periods / f0[0]
    n = int(min(RRO_MAX_POINTS, max(64, math.ceil(RRO_POINTS_PER_HARMONIC * fmax * T))))
    t = np.arange(n) * (T / n)
    r = np.zeros(n)
    for d in harm:
        d.check_rate(loop.ts)
        Tk = loop.freqresp(d.where, "S", 2 * np.pi * d.frequencies_hz)
        arg = (2 * np.pi * d.frequencies_hz[:, None] * t[None, :] + np.deg2rad(d.phases_deg)[:, None]
               + np.angle(Tk)[:, None])
        r += np.sum((d.amplitudes * np.abs(Tk))[:, None] * np.sin(arg), axis=0)
    return t, r


def sliding_statistics(loop: ServoLoop) -> SlidingStatistics:
    """``S``'s statistics in a DVSC servo loop (module docstring).

    Parameters
    ----------
    loop : ServoLoop
        With an :class:`~dvsc.design.implemented.ImplementedController` (output ``S``) and its disturbances.

    Returns
    -------
    SlidingStatistics

    Raises
    ------
    InputError
        A loop without ``S`` (not a DVSC controller).
    DesignError
        An unstable loop (``S`` has no stationary statistics).

    Examples
    --------
    >>> from dvsc.analysis.servo import servo_loop
    >>> from dvsc.design.implemented import implemented_controller
    >>> from dvsc.models.disturbances import sensor_noise
    >>> A, B, C = [[1.0, 1e-4], [0.0, 1.0]], [[5e-9], [1e-4]], [[1.0, 0.0]]
    >>> k = implemented_controller((A, B, C), [1e4, 1.0], K=1.5, phi=1.0, H=[0.5, 2e3], ts=1e-4)
    >>> st = sliding_statistics(servo_loop((A, B, C), k, disturbances=[sensor_noise(1e-4)], ts=1e-4))
    >>> st.rms_rro, st.sigma_S == st.sigma_random
    (0.0, True)
    """
    if "S" not in loop.outputs:
        raise InputError("the loop has no sliding variable S: its controller is not a DVSC ImplementedController")
    pa = pes_analysis(loop, spectrum=False)
    if not pa.stable:
        raise DesignError(f"the loop inside the boundary layer is UNSTABLE ({pa.unstable_reason}): S has no "
                          "stationary statistics, so no boundary layer can be chosen from the noise")
    shares = {s.name: float(s.variance_S) for s in pa.shares}
    var_rnd = sum(v for s, v in zip(pa.shares, shares.values()) if s.kind != "harmonic")
    t, r = _rro_grid(loop)
    var_rro = float(np.mean(r * r)) if r.size else 0.0
    return SlidingStatistics(float(pa.sigma_S), math.sqrt(var_rnd), math.sqrt(var_rro), r, t, shares)


def fraction_outside(phi: float, stats: SlidingStatistics) -> float:
    """Predicted fraction of time with ``|S| > phi`` (Gaussian random part plus the RRO waveform).

    Parameters
    ----------
    phi : float
    stats : SlidingStatistics

    Returns
    -------
    float
        In ``[0, 1]``.

    Raises
    ------
    InputError
        A non-positive ``phi``.

    Examples
    --------
    >>> st = SlidingStatistics(1.0, 1.0, 0.0, np.zeros(0), np.zeros(0))
    >>> round(fraction_outside(3.0, st), 5)
    0.0027
    """
    phi = as_positive(phi, "phi")
    r = stats.rro_waveform if stats.rro_waveform.size else np.zeros(1)
    s = stats.sigma_random
    if s <= 0:
        return float(np.mean(np.abs(r) > phi))
    k = 1.0 / (s * math.sqrt(2.0))
    return float(np.mean(0.5 * (erfc((phi - r) * k) + erfc((phi + r) * k))))


def phi_for_probability(p: float, stats: SlidingStatistics) -> float:
    """The smallest ``phi`` with ``fraction_outside(phi, stats) <= 1 - p`` (bisection).

    Parameters
    ----------
    p : float
        In (0, 1).
    stats : SlidingStatistics

    Returns
    -------
    float

    Raises
    ------
    InputError
        ``p`` outside (0, 1).

    Examples
    --------
    >>> st = SlidingStatistics(1.0, 1.0, 0.0, np.zeros(0), np.zeros(0))
    >>> round(phi_for_probability(probability_of_sigmas(3.0), st), 9)
    3.0
    """
    if not 0.0 < p < 1.0:
        raise InputError(f"p must be a probability in (0, 1); got {p!r}")
    lo, hi = 0.0, float(np.max(np.abs(stats.rro_waveform), initial=0.0)) + 12.0 * stats.sigma_random
    for _ in range(PHI_BISECT):
        mid = 0.5 * (lo + hi)
        if mid > 0 and fraction_outside(mid, stats) <= 1.0 - p:
            hi = mid
        else:
            lo = mid
    return hi


@dataclass(frozen=True, repr=False)
class LayerCheck(Result):
    """A boundary layer against the noise: ``sigma_S / phi`` and the predicted fraction inside.

    Attributes
    ----------
    phi, sigma_S : float
    ratio : float
        ``sigma_S / phi`` (reported for every design).
    fraction_inside : float
        Predicted fraction of time with ``|S| <= phi``.
    required : float
        The probability asked for (default: that of a 4-sigma Gaussian layer).
    warnings : tuple of str
        Empty when the layer holds the noise with the required probability.

    Examples
    --------
    >>> st = SlidingStatistics(1.0, 1.0, 0.0, np.zeros(0), np.zeros(0))
    >>> layer_check(0.5, st).warnings[0][:48]
    'the boundary layer phi = 0.5 is THINNER THAN THE'
    """

    phi: float
    sigma_S: float
    ratio: float
    fraction_inside: float
    required: float
    warnings: tuple = ()

    def summary(self) -> str:
        """One line: ``sigma_S / phi`` and the predicted fraction inside."""
        return (f"sigma_S / phi = {num(self.ratio)} (phi = {num(self.phi)}, sigma_S = {num(self.sigma_S)}); "
                f"S inside the layer {percent(100.0 * self.fraction_inside, 5)} of the time (analytic)")


def layer_check(phi: float, stats: SlidingStatistics, *, required: float | None = None) -> LayerCheck:
    """Check a boundary layer against the noise on ``S`` (module docstring).

    Parameters
    ----------
    phi : float
    stats : SlidingStatistics
    required : float, optional
        Fraction of time ``S`` should stay inside (default
        ``probability_of_sigmas(DEFAULT_LAYER_SIGMAS)``).

    Returns
    -------
    LayerCheck

    Raises
    ------
    InputError
        A non-positive ``phi`` or a ``required`` outside (0, 1).

    Examples
    --------
    >>> st = SlidingStatistics(1.0, 1.0, 0.0, np.zeros(0), np.zeros(0))
    >>> layer_check(4.0, st).warnings, round(layer_check(4.0, st).ratio, 2)
    ((), 0.25)
    """
    phi = as_positive(phi, "phi")
    req = probability_of_sigmas(DEFAULT_LAYER_SIGMAS) if required is None else float(required)
    if not 0.0 < req < 1.0:
        raise InputError(f"required must be a probability in (0, 1); got {required!r}")
    inside = 1.0 - fraction_outside(phi, stats)
    ratio = stats.sigma_S / phi
    warn = []
    short = (1.0 - inside) > (1.0 - req) * (1.0 + PROBABILITY_RTOL)
    if ratio > 1.0:
        warn.append(f"the boundary layer phi = {num(phi)} is THINNER THAN THE NOISE on the sliding variable "
                    f"(sigma_S = {num(stats.sigma_S)}, sigma_S / phi = {num(ratio)}): S is outside the layer "
                    f"{percent(100.0 * (1.0 - inside))} of the time, so the linear analysis inside the layer "
                    "(margins, PES) does not describe the loop; use phi = \"auto\"")
    elif short:
        warn.append(f"the boundary layer phi = {num(phi)} holds S only {percent(100.0 * inside, 5)} of the time "
                    f"(sigma_S / phi = {num(ratio)}); {percent(100.0 * req, 5)} was asked for")
    return LayerCheck(phi, stats.sigma_S, ratio, inside, req, tuple(warn))


@dataclass(frozen=True, repr=False)
class PhiChoice(Result):
    """``phi`` from the noise and the DVSC quantities it gives (eqs. 2.42-2.47).

    Attributes
    ----------
    phi : float
    parameters : DvscParameters
        ``alpha, dt, phi, K, gamma, epsilon``.
    stats : SlidingStatistics
    check : LayerCheck
    rule : str
        ``"sigmas"`` (phi = layer_sigmas sigma_S) or ``"probability"``.
    layer_sigmas : float
        ``phi / sigma_S``.

    Examples
    --------
    >>> from dvsc.pipeline.hyperplanes import dvsc_parameters
    >>> st = SlidingStatistics(1.0, 1.0, 0.0, np.zeros(0), np.zeros(0))
    >>> c = PhiChoice(4.0, dvsc_parameters(alpha=-0.5, dt=1e-4, phi=4.0), st, layer_check(4.0, st), "sigmas", 4.0)
    >>> c.parameters.K
    6.0
    """

    _plot_kind: ClassVar[str] = "rules_layer"

    phi: float
    parameters: Any
    stats: SlidingStatistics
    check: LayerCheck
    rule: str
    layer_sigmas: float

    def summary(self) -> str:
        """One line: the rule, phi and the layer check."""
        how = (f"phi = {num(self.layer_sigmas)} sigma_S" if self.rule == "sigmas"
               else f"phi for {percent(100.0 * self.check.required, 5)} inside")
        return f"{how} = {num(self.phi)}; {self.check.summary()}"


def _stats_at(plant: SampledPlant, G: Any, alpha: float, phi: float, observer: Any, disturbances: Any,
              opts: dict[str, Any], sim_plant: SampledPlant | None) -> SlidingStatistics:
    k = implemented_controller((plant.A, plant.B, plant.C), G, K=phi * (1.0 - alpha), phi=phi, observer=observer,
                               ts=plant.ts, **opts)
    sim = plant if sim_plant is None else sim_plant
    return sliding_statistics(servo_loop((sim.A, sim.B, sim.C, sim.D), k, disturbances=disturbances, ts=sim.ts))


def auto_phi(plant: SampledPlant, G: Any, alpha: float, observer: Any, disturbances: Any, *, dt: float | None = None,
             layer_sigmas: float | None = None, probability: float | None = None, feedforward: bool | None = None,
             input_blocks: Any = (), output_blocks: Any = (), sim_plant: SampledPlant | None = None) -> PhiChoice:
    """``phi = "auto"``: the boundary layer from the analytic statistics of ``S`` (module docstring).

    Parameters
    ----------
    plant : SampledPlant
        The design model (the controller's model).
    G : array_like
        Sliding hyperplane row.
    alpha : float
        In (-1, 0) (eqs. 2.45-2.46).
    observer : ObserverDesign or dvsc.simulate.Observer
        The implemented observer (e.g. :attr:`IntegralAction.observer`).
    disturbances : disturbance model or sequence
        :mod:`dvsc.models.disturbances` models (RRO, NRRO, sensor, force noise).
    dt : float, optional
        The DVSC ``dt`` (default the sample time).
    layer_sigmas : float, optional
        ``phi = layer_sigmas * sigma_S``.
    probability : float, optional
        The fraction of time ``S`` must stay inside (0.5 < p < 1); default
        ``probability_of_sigmas(DEFAULT_LAYER_SIGMAS)`` (99.994 %), used when
        ``layer_sigmas`` is not given.
    feedforward : bool, optional
        As :func:`~dvsc.design.implemented.implemented_controller` (default: on with a disturbance estimate).
    input_blocks, output_blocks : sequence of FixedBlock
        The controller's fixed blocks.
    sim_plant : SampledPlant, optional
        The plant the loop runs on (default the design model).

    Returns
    -------
    PhiChoice

    Raises
    ------
    InputError
        Both ``layer_sigmas`` and ``probability``; values out of range.
    InfeasibleError
        ``alpha`` outside (-1, 0) (eqs. 2.45-2.46).
    DesignError
        An unstable loop inside the layer.

    Examples
    --------
    >>> from types import SimpleNamespace
    >>> from dvsc.pipeline.plant import discrete_plant
    >>> from dvsc.models.disturbances import sensor_noise
    >>> p = discrete_plant([[1.0, 1e-4], [0.0, 1.0]], [[5e-9], [1e-4]], [[1.0, 0.0]], ts=1e-4)
    >>> obs = SimpleNamespace(A=p.A, B=p.B, C=p.C, H=[0.5, 2e3], n_x=2, d_row=[0.0, 0.0])
    >>> c = auto_phi(p, [1e4, 1.0], -0.5, obs, [sensor_noise(1e-4)])  # Gaussian S: phi = 4 sigma_S
    >>> round(c.phi / c.stats.sigma_S, 9), c.parameters.given, c.check.warnings
    (4.0, ('alpha', 'dt', 'phi'), ())
    """
    if layer_sigmas is not None and probability is not None:
        raise InputError("give layer_sigmas or probability, not both")
    if probability is not None and not 0.5 < float(probability) < 1.0:
        raise InputError(f"probability must be in (0.5, 1); got {probability!r}")
    n_sig = DEFAULT_LAYER_SIGMAS if layer_sigmas is None else as_positive(layer_sigmas, "layer_sigmas")
    obs = observer.observer if isinstance(observer, ObserverDesign) else observer
    opts = {"feedforward": feedforward, "input_blocks": tuple(input_blocks), "output_blocks": tuple(output_blocks)}
    dt_ = plant.ts if dt is None else as_positive(dt, "dt")
    dvsc_parameters(alpha=alpha, dt=dt_, phi=1.0)  # alpha in (-1, 0) before any work (InfeasibleError names it)
    st = _stats_at(plant, G, alpha, 1.0, obs, disturbances, opts, sim_plant)
    if st.sigma_S <= 0:
        raise DesignError("the disturbances do not reach the sliding variable (sigma_S = 0): phi cannot be "
                          "chosen from the noise; give phi")
    if layer_sigmas is not None:
        phi, rule, req = n_sig * st.sigma_S, "sigmas", probability_of_sigmas(n_sig)
    else:
        req = probability_of_sigmas(DEFAULT_LAYER_SIGMAS) if probability is None else float(probability)
        phi, rule = phi_for_probability(req, st), "probability"
    at = _stats_at(plant, G, alpha, phi, obs, disturbances, opts, sim_plant)
    if abs(at.sigma_S - st.sigma_S) > PHI_INDEPENDENCE_RTOL * st.sigma_S:
        raise DesignError(f"sigma_S depends on phi ({num(st.sigma_S)} at phi = 1, {num(at.sigma_S)} at phi = "
                          f"{num(phi)}): the controller is not the DVSC law inside the layer")
    chk = layer_check(phi, at, required=req)
    return PhiChoice(phi, dvsc_parameters(alpha=alpha, dt=dt_, phi=phi), at, chk, rule, phi / at.sigma_S)
