"""The target filter loop ``C Phi H`` of a sampled plant (Section 4.5 step 1, listing C.2).

``method="kalman"``: the Kalman filter ``dlqe(A, G, C, Q, R)`` with the
prediction gain ``H = A M`` (:func:`dvsc.design.target.dlqe_target_filter`).
``method="crossover"``: the same filter with ``Q`` scaled by ``10**s`` and
``s`` found by bisection until the loop crosses 0 dB at the requested
frequency: a bracket is grown in steps of ``BRACKET_STEP`` decades from a
reference scale (``G Q G'`` comparable to ``R``), then bisected to
``BISECT_TOL`` decades.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Any, ClassVar

import numpy as np

from .._result import Result
from .._tol import TINY
from .._validate import as_matrix, as_positive, as_scalar, reject_text
from ..analysis.frequency import LoopResponse, target_loop
from ..design.target import dlqe_target_filter
from ..errors import DvscError, InfeasibleError, InputError
from ._text import first_line
from .plant import SampledPlant

__all__ = ["TargetDesign", "design_target", "noise_matrices", "frequency_grid",
           "GRID_POINTS", "GRID_DECADES"]

#: Default analysis grid: this many log-spaced points ...
GRID_POINTS = 600
#: ... over this many decades below the Nyquist frequency.
GRID_DECADES = 5.0
#: Bracket growth step (decades of the Q scale) of the crossover search.
BRACKET_STEP = 2.0
#: Largest distance (decades) from the reference Q scale that the bracket may reach.
BRACKET_SPAN = 40.0
#: Bisection stops at this bracket width (decades of the Q scale): crossover then exact to ~1e-9 relative.
BISECT_TOL = 1e-9
#: Bisection step cap (BRACKET_STEP / 2**60 is far below BISECT_TOL).
BISECT_MAX = 60
#: Search grid of the crossover: decades below the request ...
SEARCH_BELOW = 3.0
#: ... and above it (capped just below Nyquist by SEARCH_NYQUIST), with SEARCH_POINTS points.
SEARCH_ABOVE = 3.0
SEARCH_NYQUIST = 0.999
SEARCH_POINTS = 400


def frequency_grid(ts: float, *, w_min: float | None = None, w_max: float | None = None,
                   points: int = GRID_POINTS) -> np.ndarray:
    """Analysis frequencies (rad/s): ``points`` log-spaced from ``w_min`` to ``w_max``.

    Parameters
    ----------
    ts : float
        Sample time (s); defaults are ``pi/ts * 10**-GRID_DECADES`` to ``pi/ts``.
    w_min, w_max : float, optional
    points : int

    Returns
    -------
    ndarray

    Raises
    ------
    InputError
        ``w_min >= w_max``, a non-positive bound or fewer than 2 points.

    Examples
    --------
    >>> w = frequency_grid(40e-6, w_min=10, w_max=1e6, points=700)
    >>> len(w), float(w[0]), float(w[-1])
    (700, 10.0, 1000000.0)
    """
    nyq = math.pi / as_positive(ts, "ts")
    lo = nyq * 10.0**-GRID_DECADES if w_min is None else as_positive(w_min, "w_min")
    hi = nyq if w_max is None else as_positive(w_max, "w_max")
    if isinstance(points, bool) or not isinstance(points, (int, np.integer)) or points < 2:
        raise InputError(f"points must be an integer >= 2; got {points!r}")
    if not lo < hi:
        raise InputError(f"w_min = {lo:g} must be below w_max = {hi:g} rad/s")
    return np.logspace(math.log10(lo), math.log10(hi), int(points))


@dataclass(frozen=True, repr=False)
class TargetDesign(Result):
    """The target filter: ``H = A M`` (prediction form) from ``dlqe(A, G, C, Q, R)``.

    Attributes
    ----------
    H, M, P : ndarray
        Prediction gain, filter gain and Riccati solution.
    poles : ndarray
        Observer poles ``eig(A - H C)``.
    residual : float
        Relative Riccati residual.
    G, Q, R : ndarray, ndarray, float
        The noise model used (``Q`` already scaled by ``q_scale``).
    crossover : float or None
        Lowest 0 dB crossing of the target loop on ``omega`` (rad/s).
    requested_crossover : float or None
        The request of ``method="crossover"``.
    q_scale : float
        The factor ``Q`` was multiplied by (1 for ``method="kalman"``).
    omega : ndarray
        The analysis grid.
    loop : LoopResponse
        The target loop on ``omega`` (not in ``to_dict``).

    Examples
    --------
    >>> from dvsc.pipeline.plant import model_plant
    >>> t = design_target(model_plant("disk-drive", ts=40e-6), G=[0.05, 0, 0, 0], Q=[1, 0, 0, 0])
    >>> t.H.shape, t.q_scale, sorted(t.to_dict())[:3]
    ((4, 1), 1.0, ['G', 'H', 'M'])
    """

    _plot_kind: ClassVar[str] = "target_design"

    H: np.ndarray
    M: np.ndarray
    P: np.ndarray
    poles: np.ndarray
    residual: float
    G: np.ndarray
    Q: np.ndarray
    R: float
    crossover: float | None
    requested_crossover: float | None
    q_scale: float
    omega: np.ndarray = field(default=None, metadata={"json": False})  # type: ignore[assignment]
    loop: LoopResponse | None = field(default=None, repr=False, metadata={"json": False})


def noise_matrices(plant: SampledPlant, G: Any = "input", Q: Any = None, R: Any = 1.0
                   ) -> tuple[np.ndarray, np.ndarray, float]:
    """The fictitious noise model ``(G, Q, R)`` of the target filter.

    Parameters
    ----------
    plant : SampledPlant
    G : "input" or array_like
        Noise input matrix: ``"input"`` is ``B`` (noise at the plant input); a
        1-D list is a diagonal matrix.
    Q : None, scalar, 1-D or 2-D array_like
        Process-noise intensity (None: identity; scalar: times identity; 1-D: diagonal).
    R : float
        Measurement-noise intensity, > 0.

    Returns
    -------
    (G, Q, R)

    Raises
    ------
    InputError
        ``G`` with a row count other than the number of states, or a bad ``Q``/``R``.

    Examples
    --------
    >>> from dvsc.pipeline.plant import model_plant
    >>> G, Q, R = noise_matrices(model_plant("disk-drive", ts=40e-6), [0.05, 0, 0, 0], [1, 0, 0, 0])
    >>> G.shape, Q.shape, R
    ((4, 4), (4, 4), 1.0)
    """
    if isinstance(G, str):
        if G != "input":
            raise InputError(f"G must be 'input' (G = B) or a matrix; got {G!r}")
        Gm = plant.B.copy()
    else:
        reject_text(G, "G", "a matrix")
        Gm = np.array(G, float)
        Gm = np.diag(Gm) if Gm.ndim == 1 else as_matrix(Gm, "G")
    if Gm.shape[0] != plant.n:
        raise InputError(f"G has {Gm.shape[0]} rows; the design model has {plant.n} states")
    q = Gm.shape[1]
    if Q is None:
        Qm = np.eye(q)
    else:
        reject_text(Q, "Q", "a matrix")
        Qm = np.array(Q, float)
        Qm = Qm * np.eye(q) if Qm.ndim == 0 else (np.diag(Qm) if Qm.ndim == 1 else as_matrix(Qm, "Q", shape=(q, q)))
    return Gm, Qm, as_positive(R, "R")


def _filter(plant: SampledPlant, G: np.ndarray, Q: np.ndarray, R: float):
    return dlqe_target_filter(plant.A, plant.B, plant.C, G, Q, R, ts=plant.ts)


def _crossing(plant: SampledPlant, H: np.ndarray, omega: np.ndarray) -> float | None:
    return target_loop(plant.A, plant.C, H, omega, dt=plant.ts).crossover


def _bracket(wc_of: Any, ref: float, want: float) -> tuple[float, float]:
    """Grow ``[lo, hi]`` (log10 Q scales) from ``ref`` until ``wc(lo) < want <= wc(hi)``."""
    lo = hi = ref
    f = wc_of(ref)
    up = f < want
    side = "above the highest" if up else "below the lowest"
    while True:
        probe = (hi if up else lo) + (BRACKET_STEP if up else -BRACKET_STEP)
        try:
            f = wc_of(probe)
        except (DvscError, np.linalg.LinAlgError) as exc:  # the filter cannot be designed further out
            raise InfeasibleError(f"crossover = {want:g} rad/s is {side} crossover reached by scaling Q "
                                  f"({f:.4g} rad/s): beyond it the filter design fails ({first_line(exc)})") from None
        if (f >= want) if up else (f < want):
            return (hi, probe) if up else (probe, lo)
        lo = hi = probe
        if abs(probe - ref) > BRACKET_SPAN:
            raise InfeasibleError(f"crossover = {want:g} rad/s is {side} crossover reached by scaling Q "
                                  f"({f:.4g} rad/s); ask for a {'lower' if up else 'higher'} crossover")


def _q_scale_for(plant: SampledPlant, G: np.ndarray, Q: np.ndarray, R: float, want: float) -> float:
    """log10 of the Q scale whose target loop crosses 0 dB at ``want`` (module docstring)."""
    top = min(want * 10.0**SEARCH_ABOVE, math.pi / plant.ts * SEARCH_NYQUIST)
    grid = np.logspace(math.log10(want) - SEARCH_BELOW, math.log10(top), SEARCH_POINTS)

    def wc_of(logs: float) -> float:
        wc = _crossing(plant, _filter(plant, G, Q * 10.0**logs, R).H, grid)
        return -math.inf if wc is None else wc  # no crossover: the loop is below 0 dB everywhere

    ref = -math.log10(max(float(np.max(np.abs(G @ Q @ G.T))), TINY)) + math.log10(R)
    lo, hi = _bracket(wc_of, ref, want)
    for _ in range(BISECT_MAX):
        mid = 0.5 * (lo + hi)
        lo, hi = (mid, hi) if wc_of(mid) < want else (lo, mid)
        if hi - lo < BISECT_TOL:
            break
    return hi


def design_target(plant: SampledPlant, *, method: str = "kalman", G: Any = "input", Q: Any = None, R: Any = 1.0,
                  crossover: float | None = None, omega: Any = None) -> TargetDesign:
    """Design the target filter loop (module docstring).

    Parameters
    ----------
    plant : SampledPlant
    method : {"kalman", "crossover"}
    G, Q, R
        The noise model (:func:`noise_matrices`).
    crossover : float, optional
        Requested 0 dB crossover (rad/s), needed for ``method="crossover"``.
    omega : array_like, optional
        Analysis grid (default :func:`frequency_grid`).

    Returns
    -------
    TargetDesign

    Raises
    ------
    InputError
        Unknown ``method``, ``crossover`` missing or given with ``"kalman"``, bad noise matrices.
    InfeasibleError
        No Q scale reaches the requested crossover.
    RiccatiError
        No stabilizing filter Riccati solution.

    Examples
    --------
    >>> from dvsc.pipeline.plant import model_plant
    >>> p = model_plant("disk-drive", ts=40e-6)
    >>> t = design_target(p, G=[0.05, 0, 0, 0], Q=[1, 0, 0, 0], R=1,
    ...                   omega=frequency_grid(p.ts, w_min=10, w_max=1e6, points=700))
    >>> round(t.crossover, 2)
    1219.26
    """
    if method not in ("kalman", "crossover"):
        raise InputError(f"method must be 'kalman' or 'crossover'; got {method!r}")
    w = frequency_grid(plant.ts) if omega is None else np.asarray(omega, float)
    Gm, Qm, Rf = noise_matrices(plant, G, Q, R)
    want = None
    logs = 0.0
    if method == "crossover":
        if crossover is None:
            raise InputError("crossover (rad/s) is required with method='crossover'")
        want = as_positive(crossover, "crossover")
        logs = _q_scale_for(plant, Gm, Qm, Rf, want)
        Qm = Qm * 10.0**logs
    elif crossover is not None:
        raise InputError("crossover is only used with method='crossover'")
    tf = _filter(plant, Gm, Qm, Rf)
    k = tf.kalman
    loop = target_loop(plant.A, plant.C, tf.H, w, dt=plant.ts)
    return TargetDesign(tf.H, k.M, k.P, k.poles, float(as_scalar(k.residual, "residual")), Gm, Qm, Rf,
                        loop.crossover, want, 10.0**logs, w, loop)
