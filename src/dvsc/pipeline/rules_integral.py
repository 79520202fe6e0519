"""Integral action for track following: the bias augmentation with a units-invariant weight (issue 11.3).

The documented default is the **bias augmentation** (eqs. 2.26-2.28) with
feedforward ``u = u_c - d_hat``: at a steady state the observer's innovation
vanishes and ``x_hat`` goes to the equilibrium of ``A - B F``, so the
measured error is zero whatever constant force (a pivot's spring, a bias)
acts, on a plant with a low-frequency pivot mode too. Its margins are those
of the implemented loop (:func:`dvsc.analysis.servo.loop_margins`), which
includes the augmented observer and the feedforward.

The bias state's process-noise weight sets how fast the bias is learnt; a
fixed number (the old default 1) is not units invariant and on a drive in
tracks per ampere gave a 30 dB sensitivity peak. :func:`integral_action`
chooses it so that the observer's slowest pole sits at the target crossover
divided by ``ratio`` (default :data:`DEFAULT_INTEGRATOR_RATIO` = 5): a
secant search in ``log(weight)`` vs ``log|s|`` (``|s|`` of the pole grows
like ``sqrt(weight)`` while it is the bias pole). Poles are invariant under
any change of units, so is the choice.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from .._format import num
from .._result import Result
from .._validate import as_positive
from ..errors import DesignError, InputError
from ..lti import dlqe
from ..models.augment import augment_bias
from ..simulate import Observer
from .plant import SampledPlant
from .scenarios import ObserverDesign
from .target import TargetDesign

__all__ = ["IntegralAction", "integral_action", "DEFAULT_INTEGRATOR_RATIO"]

#: Default integral action: the bias pole at the target crossover / 5 (costs ~4 deg of phase margin).
DEFAULT_INTEGRATOR_RATIO = 5.0
#: Secant steps and accuracy (in log|s|) of the integral-action weight search; 0.01 = 1 % in frequency.
INTEGRAL_STEPS = 12
INTEGRAL_LOG_TOL = 0.01
#: The search starts with the bias pole far below the target: weight = this x the input noise intensity.
INTEGRAL_START = 1e-8


@dataclass(frozen=True, repr=False)
class IntegralAction(Result):
    """The bias-augmented observer chosen by :func:`integral_action`.

    Attributes
    ----------
    observer : ObserverDesign
        The bias observer (eqs. 2.26-2.28); use with feedforward.
    weight : float
        Process-noise weight of the bias state (input units^2).
    relative_weight : float
        ``weight`` over the input-referred process-noise intensity of the target filter.
    pole : complex
        The observer's slowest pole (z).
    pole_rad_s : float
        ``|ln(pole)| / ts``.
    wanted_rad_s : float
        ``crossover / ratio``.
    ratio : float
    crossover : float
        The target crossover it is referred to (rad/s).
    current_gain : ndarray
        The current-estimator gain ``M`` of the same filter (``H = A_a M``; for ``form="current"``).

    Examples
    --------
    >>> from dvsc.pipeline.plant import plant_from_modes
    >>> from dvsc.pipeline.target import design_target
    >>> p = plant_from_modes([(1.0, 0.0, 0.0)], ts=0.01)
    >>> ia = integral_action(p, design_target(p, Q=1.0, R=1e-4))
    >>> abs(ia.pole_rad_s / ia.wanted_rad_s - 1) < 0.01, ia.observer.observer.kind, ia.current_gain.shape
    (True, 'bias', (3,))
    """

    observer: ObserverDesign
    weight: float
    relative_weight: float
    pole: complex
    pole_rad_s: float
    wanted_rad_s: float
    ratio: float
    crossover: float
    current_gain: np.ndarray = field(default_factory=lambda: np.zeros(0), repr=False)


def _input_intensity(plant: SampledPlant, target: TargetDesign) -> float:
    """The target filter's process noise referred to the plant input: ``lambda_max(G Q G') / |B|^2``."""
    W = target.G @ target.Q @ target.G.T
    b2 = float(plant.B[:, 0] @ plant.B[:, 0])
    return float(np.max(np.linalg.eigvalsh(0.5 * (W + W.T)))) / b2


def integral_action(plant: SampledPlant, target: TargetDesign, *, ratio: float = DEFAULT_INTEGRATOR_RATIO,
                    crossover: float | None = None) -> IntegralAction:
    """The bias observer with its slowest pole at ``crossover / ratio`` (module docstring).

    Parameters
    ----------
    plant : SampledPlant
    target : TargetDesign
        The target filter (its ``G, Q, R`` weigh the plant states).
    ratio : float
        > 1 (default :data:`DEFAULT_INTEGRATOR_RATIO`).
    crossover : float, optional
        rad/s (default ``target.crossover``).

    Returns
    -------
    IntegralAction

    Raises
    ------
    InputError
        ``ratio <= 1``; no crossover.
    DesignError
        No weight puts the slowest pole there (the target filter itself has a slower pole).

    Examples
    --------
    >>> from dvsc.pipeline.plant import plant_from_modes
    >>> from dvsc.pipeline.target import design_target
    >>> p = plant_from_modes([(1.0, 0.0, 0.0)], ts=0.01)
    >>> t = design_target(p, Q=1.0, R=1e-4)
    >>> ia = integral_action(p, t, ratio=10.0)
    >>> round(ia.wanted_rad_s / t.crossover, 12), abs(ia.pole_rad_s / ia.wanted_rad_s - 1) < 0.01
    (0.1, True)
    """
    ratio = as_positive(ratio, "ratio")
    if ratio <= 1.0:
        raise InputError(f"ratio must be > 1 (the integral action below the crossover); got {ratio:g}")
    wc = target.crossover if crossover is None else as_positive(crossover, "crossover")
    if wc is None:
        raise InputError("the target loop has no crossover on its grid: give crossover= for the integral action")
    want = wc / ratio
    q_in = _input_intensity(plant, target)
    if not q_in > 0:
        raise DesignError("the target filter has no process noise at the plant input: no bias weight scale")

    def slowest(lw: float) -> tuple[float, ObserverDesign, complex]:
        od = _bias_observer(plant, target, q_in * 10.0**lw)
        z = od.poles.astype(complex)
        s = np.abs(np.log(z)) / plant.ts
        k = int(np.argmin(s))
        return float(s[k]), od, complex(z[k])

    pts: list[tuple[float, float]] = []
    lw = math.log10(INTEGRAL_START)
    best = None
    for _ in range(INTEGRAL_STEPS):
        s, od, z = slowest(lw)
        pts.append((lw, math.log(s)))
        if best is None or abs(math.log(s / want)) < abs(math.log(best[0] / want)):
            best = (s, od, z, lw)
        if abs(math.log(s / want)) < INTEGRAL_LOG_TOL:
            break
        if len(pts) == 1:
            lw = lw + 2.0 * math.log10(want / s)  # |s| ~ sqrt(weight) while the pole is the bias pole
            continue
        (l0, f0), (l1, f1) = pts[-2], pts[-1]
        slope = (f1 - f0) / (l1 - l0) if l1 != l0 else 0.0
        if slope <= 0:  # the slowest pole no longer moves with the weight: another pole is slower
            break
        lw = l1 + (math.log(want) - f1) / slope
    s, od, z, lw = best  # type: ignore[misc]
    if abs(math.log(s / want)) > 10 * INTEGRAL_LOG_TOL:
        raise DesignError(f"no bias weight puts the slowest observer pole at {num(want)} rad/s (crossover / "
                          f"{num(ratio)}): the closest is {num(s)} rad/s; the target filter has a pole slower "
                          "than that (lower the ratio)")
    return IntegralAction(od, q_in * 10.0**lw, 10.0**lw, z, s, want, ratio, float(wc), od.current_gain)


@dataclass(frozen=True, repr=False)
class _BiasObserver(ObserverDesign):
    """An :class:`ObserverDesign` that also keeps the current-estimator gain ``M`` (``H = A_a M``)."""

    current_gain: np.ndarray = field(default_factory=lambda: np.zeros(0), repr=False)


def _bias_observer(plant: SampledPlant, target: TargetDesign, weight: float) -> _BiasObserver:
    """dlqe on the bias-augmented model (eqs. 2.26-2.27): the target's noise plus ``weight`` on the bias state."""
    A, B, C = plant.A, plant.B, plant.C
    n = plant.n
    Aa, _, Ca = augment_bias(A, B, C)
    Gt, Qt = target.G, target.Q
    Ga = np.zeros((n + 1, Gt.shape[1] + 1))
    Ga[:n, :Gt.shape[1]], Ga[n, Gt.shape[1]] = Gt, 1.0
    Qa = np.zeros((Ga.shape[1], Ga.shape[1]))
    Qa[:Qt.shape[0], :Qt.shape[0]], Qa[-1, -1] = Qt, weight
    M = np.asarray(dlqe(Aa, Ga, Ca, Qa, target.R).M, float)[:, 0]
    H = Aa @ M
    obs = Observer.bias(A, B, C, H)
    return _BiasObserver(obs, H, obs.poles, f"dlqe on the bias-augmented model, bias weight {weight:.6g}", M)
