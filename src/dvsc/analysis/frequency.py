"""Frequency responses, singular values and loop transfer functions.

The batched evaluation itself is :mod:`dvsc.lti.freqresp` (balanced delta
form, one Hessenberg reduction per system, compiled batched solves with an
a-posteriori refinement); this module adds the python-control interop and
the result objects, and keeps the names the rest of dvsc imports from here
(:mod:`dvsc.analysis.loops` holds the thesis loops from matrices,
:mod:`dvsc.analysis.responses` the result classes,
:mod:`dvsc.analysis.crossover` the crossover search).
"""

from __future__ import annotations

from typing import Any

import numpy as np

from ..errors import DimensionError, InputError
from ..lti.freqresp import ReducedSystems, as_omega, evaluation_points, singular_values
from ..lti.freqresp import freqresp as _lti_freqresp
from ._common import is_system, system_input
from .crossover import crossover_frequencies
from .loops import compensator_loop, compensator_loop_batch, target_loop, target_loop_batch
from .responses import FrequencyResponse, LoopResponse, SigmaResponse, loop_result

__all__ = [
    "evaluation_points",
    "freqresp_batch",
    "singular_values",
    "sigma_batch",
    "freqresp",
    "sigma",
    "FrequencyResponse",
    "SigmaResponse",
    "LoopResponse",
    "loop_response",
    "target_loop",
    "compensator_loop",
    "compensator_loop_batch",
    "target_loop_batch",
    "crossover_frequencies",
    "ReducedSystems",
]

#: Relative difference under which two sample times count as one time base.
SAME_DT_REL = 1e-12


def _batch_args(A: Any, B: Any, C: Any, D: Any, omega: Any, dt: Any) -> tuple:
    if is_system(A):
        if C is not None or D is not None or omega is not None:
            raise InputError("with a system first, pass only omega: freqresp_batch(sys, omega)")
        sd = system_input(A, "sys", dt=dt)
        return sd.A, sd.B, sd.C, sd.D, B, sd.dt
    return A, B, C, D, omega, dt


def freqresp_batch(A: Any, B: Any = None, C: Any = None, D: Any | None = None, omega: Any = None, *,
                   dt: float | None = None) -> np.ndarray:
    """Frequency response ``C (sI - A)^{-1} B + D`` of one or many systems (:func:`dvsc.lti.freqresp.freqresp`).

    Parameters
    ----------
    A, B, C, D : array_like
        Stacks ``(..., n, n)``, ``(..., n, m)``, ``(..., p, n)``, ``(..., p, m)``
        (``D`` may be None); or a control system as ``A`` and the grid as
        ``B``: ``freqresp_batch(sys, omega)``.
    omega : array_like
        Frequencies (rad/s).
    dt : float, optional
        Sample time (s); ``None`` (default) for continuous matrices.

    Returns
    -------
    numpy.ndarray
        Complex ``(..., len(omega), p, m)``; ``inf`` at a frequency on a pole.

    Raises
    ------
    InputError
        Bad data, negative frequencies, a bad ``dt``.
    DimensionError
        Shapes that do not fit.

    Examples
    --------
    >>> G = freqresp_batch([[-1.0]], [[1.0]], [[1.0]], None, [0.0, 1.0])
    >>> G[:, 0, 0].round(12)
    array([1. +0.j , 0.5-0.5j])
    """
    A, B, C, D, omega, dt = _batch_args(A, B, C, D, omega, dt)
    return _lti_freqresp(A, B, C, D, omega, dt=dt)


def sigma_batch(A: Any, B: Any = None, C: Any = None, D: Any | None = None, omega: Any = None, *,
                dt: float | None = None) -> np.ndarray:
    """Singular values of :func:`freqresp_batch`: ``(..., len(omega), min(p, m))``, descending.

    Parameters
    ----------
    A, B, C, D, omega, dt
        As :func:`freqresp_batch`.

    Returns
    -------
    numpy.ndarray
        ``inf`` at a frequency on a pole.

    Raises
    ------
    InputError, DimensionError
        As :func:`freqresp_batch`.

    Examples
    --------
    >>> sigma_batch(np.zeros((2, 2)), np.eye(2), np.diag([1.0, 3.0]), None, [1.0]).round(12)
    array([[3., 1.]])
    """
    return singular_values(freqresp_batch(A, B, C, D, omega, dt=dt))


def freqresp(sys: Any, omega: Any, *, dt: float | None = None) -> FrequencyResponse:
    """Frequency response of a system (python-control system, or a tuple ``(A, B, C[, D])`` with ``dt``).

    Parameters
    ----------
    sys : control.StateSpace, control.TransferFunction or tuple
        Continuous or discrete; a tuple of matrices is continuous unless
        ``dt`` is given.
    omega : array_like
        Frequencies (rad/s).
    dt : float, optional
        Sample time for a tuple of matrices (a system brings its own).

    Returns
    -------
    FrequencyResponse

    Raises
    ------
    InputError
        Not a system, a ``dt`` contradicting the system's, bad frequencies.

    Examples
    --------
    >>> import control
    >>> r = freqresp(control.tf([1.0], [1.0, -1.0], 0.1), [1.0])  # discrete integrator 1/(z - 1)
    >>> round(float(abs(r.response[0, 0, 0])), 6)  # 1 / (2 sin(w dt / 2))
    10.004168
    """
    s = system_input(sys, "sys", dt=dt)
    w = as_omega(omega)
    return FrequencyResponse(w, _lti_freqresp(s.A, s.B, s.C, s.D, w, dt=s.dt), s.dt)


def sigma(sys: Any, omega: Any, *, label: str | None = None, dt: float | None = None) -> SigmaResponse:
    """Singular values of a system over ``omega`` (rad/s).

    Parameters
    ----------
    sys : control.StateSpace, control.TransferFunction or tuple
        As :func:`freqresp`.
    omega : array_like
        Frequencies (rad/s).
    label : str, optional
        Label of the curve.
    dt : float, optional
        Sample time for a tuple of matrices.

    Returns
    -------
    SigmaResponse

    Raises
    ------
    InputError
        As :func:`freqresp`.

    Examples
    --------
    >>> import control
    >>> s = sigma(control.tf([10.0], [1.0, 0.0]), np.logspace(0, 2, 21))
    >>> round(s.crossover(), 9)
    10.0
    """
    return freqresp(sys, omega, dt=dt).sigma(label)


def loop_response(G: Any, K: Any, omega: Any, *, name: str = "GK", dt: float | None = None) -> LoopResponse:
    """Loop ``L = G K`` of two systems on one time base; ``K`` in the negative-feedback convention ``u = -K y``.

    Parameters
    ----------
    G, K : control.StateSpace, control.TransferFunction or tuple
        Plant and controller (tuples of matrices take ``dt``).
    omega : array_like
        Frequencies (rad/s).
    name : str
        Label of the loop.
    dt : float, optional
        Sample time for tuples of matrices.

    Returns
    -------
    LoopResponse

    Raises
    ------
    InputError
        Different time bases.
    DimensionError
        ``G K`` not defined (shapes).

    Examples
    --------
    >>> import control
    >>> lr = loop_response(control.tf([1.0], [1.0, 0.0]), control.tf([2.0], [1.0]), np.logspace(-1, 1, 21))
    >>> round(lr.crossover, 9)
    2.0
    """
    g = system_input(G, "G", dt=dt)
    k = system_input(K, "K", dt=dt)
    if (g.dt is None) != (k.dt is None) or (g.dt is not None and abs(g.dt - k.dt) > SAME_DT_REL * g.dt):
        raise InputError(f"G and K must share a time base; got dt={g.dt} and dt={k.dt}")
    if g.B.shape[1] != k.C.shape[0] or k.B.shape[1] != g.C.shape[0]:
        raise DimensionError(
            f"G is {g.C.shape[0]}x{g.B.shape[1]} and K is {k.C.shape[0]}x{k.B.shape[1]}; "
            "G K needs K to have as many outputs as G has inputs and as many inputs as G has outputs"
        )
    w = as_omega(omega)
    Gr = ReducedSystems(g.A, g.B, g.C, g.D, dt=g.dt)  # reduced once, also for the crossover refinement
    Kr = ReducedSystems(k.A, k.B, k.C, k.D, dt=k.dt)

    def ev(x: np.ndarray) -> np.ndarray:
        return Gr(x) @ Kr(x)

    return loop_result(w, ev(w), g.dt, name, ev)
