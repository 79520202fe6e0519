"""Units-invariant weights: express rho, Q and R relative to the plant's own scales (issue 11.2).

A design choice is *units invariant* when changing the output unit (inches,
meters, tracks: ``C -> c C``) or scaling the input (``B -> b B``) gives the
same closed loop: the same poles, the same PES in % of the track pitch, the
same margins. The thesis's recipe (``Qd = rho C'C``, ``R = 1``, rho scanned
from 1 upwards) is not: with ``C -> c C`` the same rho weighs the output
``c^2`` times more.

The plant's own scale is its **gain** ``g`` (output units per input unit):
the geometric mean of ``|P(e^{j w ts})|`` over :data:`GAIN_POINTS` log-spaced
frequencies from :data:`GAIN_DECADES` decades below Nyquist to Nyquist (a
geometric mean scales exactly as ``c b`` and is not thrown by a zero or a
resonance on the grid). A **relative** rho is then

    rho_abs = rho_rel / g^2,      Qd = rho_abs C'C,   R = 1,

so the LQR cost ``rho_rel (y/g)^2 + u^2`` is the same problem in any units up
to a constant factor: ``C -> c C`` multiplies ``g`` by ``c`` and leaves
``rho_abs C'C`` unchanged, ``B -> b B`` multiplies ``g`` by ``b`` and the
cost by ``1/b^2``. The Kalman weights of the target filter are made from the
disturbance statistics (:func:`dvsc.design.implemented.kalman_weights`: force
noise in input units^2, runout and sensor noise in output units^2), so they
follow the units by themselves; a crossover-specified target is invariant as
the crossover is. The boundary layer ``phi`` follows ``sigma_S``
(:mod:`dvsc.pipeline.rules`).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import dataclasses

import numpy as np

from .._result import Result
from .._validate import as_positive
from ..errors import InputError
from ..lti.freqresp import freqresp
from ..lti.scaling import state_scaling
from .plant import SampledPlant

__all__ = ["PlantScales", "plant_scales", "absolute_rho", "relative_rho", "Balanced", "balance", "GAIN_POINTS",
           "GAIN_DECADES"]

#: Frequencies of the geometric-mean gain (log-spaced): enough to average over a few resonances.
GAIN_POINTS = 64
#: ... from this many decades below Nyquist up to (just below) Nyquist.
GAIN_DECADES = 3.0
#: The top point sits this fraction below Nyquist (a sampled plant may have a zero exactly at z = -1).
NYQUIST_FRACTION = 0.999


@dataclass(frozen=True, repr=False)
class PlantScales(Result):
    """The plant's own scales: its gain and the rho unit ``1 / gain^2``.

    Attributes
    ----------
    gain : float
        Geometric mean of ``|P|`` over the scale grid (output units per input unit).
    rho_unit : float
        ``1 / gain^2``: ``rho_abs = rho_rel * rho_unit``.
    omega : ndarray
        The scale grid (rad/s).

    Examples
    --------
    >>> PlantScales(2.0, 0.25, np.array([1.0])).rho_unit
    0.25
    """

    gain: float
    rho_unit: float
    omega: np.ndarray


def plant_scales(plant: SampledPlant) -> PlantScales:
    """The gain scale of a SISO sampled plant (module docstring).

    Parameters
    ----------
    plant : SampledPlant

    Returns
    -------
    PlantScales

    Raises
    ------
    InputError
        A plant that is not SISO, or whose response vanishes on the whole grid.

    Examples
    --------
    >>> from dvsc.pipeline.plant import plant_from_modes
    >>> p = plant_from_modes([(4e7, 0.0, 0.0)], ts=40e-6)
    >>> q = plant_from_modes([(4e7 * 1e3, 0.0, 0.0)], ts=40e-6)  # output in another unit
    >>> round(plant_scales(q).gain / plant_scales(p).gain, 9)
    1000.0
    """
    if plant.B.shape[1] != 1 or plant.C.shape[0] != 1:
        raise InputError(f"plant_scales needs a SISO plant; got {plant.C.shape[0]}x{plant.B.shape[1]}")
    nyq = math.pi / plant.ts * NYQUIST_FRACTION
    w = np.logspace(math.log10(nyq) - GAIN_DECADES, math.log10(nyq), GAIN_POINTS)
    mag = np.abs(freqresp(plant.A, plant.B, plant.C, plant.D, w, dt=plant.ts)[:, 0, 0])
    ok = np.isfinite(mag) & (mag > 0)
    if not np.any(ok):
        raise InputError("the plant's response is zero (or infinite) on the whole scale grid: no gain scale")
    g = float(np.exp(np.mean(np.log(mag[ok]))))
    return PlantScales(g, 1.0 / (g * g), w)


def absolute_rho(rho_rel: float, scales: PlantScales) -> float:
    """``rho_abs = rho_rel / gain^2`` (the weight of ``Qd = rho_abs C'C`` with ``R = 1``).

    Parameters
    ----------
    rho_rel : float
    scales : PlantScales

    Returns
    -------
    float

    Raises
    ------
    InputError
        A non-positive rho.

    Examples
    --------
    >>> absolute_rho(1e4, PlantScales(10.0, 0.01, np.array([1.0])))
    100.0
    """
    return as_positive(rho_rel, "rho") * scales.rho_unit


def relative_rho(rho_abs: float, scales: PlantScales) -> float:
    """The inverse of :func:`absolute_rho`.

    Parameters
    ----------
    rho_abs : float
    scales : PlantScales

    Returns
    -------
    float

    Raises
    ------
    InputError
        A non-positive rho.

    Examples
    --------
    >>> relative_rho(100.0, PlantScales(10.0, 0.01, np.array([1.0])))
    10000.0
    """
    return as_positive(rho_abs, "rho") / scales.rho_unit


@dataclass(frozen=True, repr=False)
class Balanced(Result):
    """A plant in balanced state coordinates ``x = T x_s`` and the maps back (module docstring).

    Attributes
    ----------
    plant : SampledPlant
        ``A_s = T^-1 A T``, ``B_s = T^-1 B``, ``C_s = C T`` (same input, output and sample time).
    T : ndarray
        Powers of two.
    scales : PlantScales

    Examples
    --------
    >>> from dvsc.pipeline.plant import discrete_plant
    >>> b = balance(discrete_plant([[0.5, 1e6], [0.0, 0.5]], [[0.0], [1.0]], [[1.0, 0.0]], ts=1.0))
    >>> bool(np.all(np.log2(b.T) == np.round(np.log2(b.T)))), b.row_to_original([1.0, 1.0]).shape
    (True, (2,))
    """

    plant: SampledPlant
    T: np.ndarray
    scales: PlantScales

    def row_to_original(self, g: object) -> np.ndarray:
        """A row acting on ``x_s`` (``G_s``, ``F_s``) as the row acting on ``x``: ``g / T``."""
        return np.ravel(np.asarray(g, float)) / self.T

    def column_to_original(self, h: object, extra: int = 0) -> np.ndarray:
        """A column into ``x_s`` (``H_s``, ``M_s``) as the column into ``x``: ``T h``; ``extra`` unscaled states after."""
        t = np.concatenate([self.T, np.ones(extra)])
        return np.ravel(np.asarray(h, float)) * t


def balance(plant: SampledPlant) -> Balanced:
    """The plant in balanced state coordinates (module docstring).

    Parameters
    ----------
    plant : SampledPlant
        SISO.

    Returns
    -------
    Balanced

    Raises
    ------
    InputError
        As :func:`plant_scales`.

    Examples
    --------
    >>> from dvsc.pipeline.plant import plant_from_modes
    >>> p = plant_from_modes([(4e7, 0.0, 0.0), (1e7, 3e3, 0.02)], ts=40e-6)
    >>> b = balance(p)
    >>> markov = lambda q: (q.C @ q.A @ q.B).item()  # a transfer-function property: the same in any coordinates
    >>> round(markov(b.plant) / markov(p), 12), bool(np.ptp(np.log2(b.T)) > 0)
    (1.0, True)
    """
    sc = plant_scales(plant)
    T = state_scaling(plant.A, plant.B, plant.C / sc.gain)
    A = plant.A / T[:, None] * T[None, :]
    pb = dataclasses.replace(plant, A=A, B=plant.B / T[:, None], C=plant.C * T[None, :])
    return Balanced(pb, T, sc)
