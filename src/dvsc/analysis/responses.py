"""Result objects of the frequency analysis: responses, singular values, loops with S and T.

Drawing lives in :mod:`dvsc.report.draw_analysis` (``.plot()`` hands over
by name through :mod:`dvsc._plotting`).
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any, Callable, Literal

import numpy as np

from .._result import Result
from ..lti.freqresp import singular_values
from ._common import db, jsonable
from .crossover import crossover_frequencies, first_or_none

__all__ = ["FrequencyResponse", "SigmaResponse", "LoopResponse"]


def inverse_stack(M: np.ndarray) -> np.ndarray:
    """Inverses of a stack of square matrices; a singular or non-finite one becomes all ``inf``.

    (``numpy.linalg.inv`` raises for the whole stack when one member is singular.)
    """
    M = np.asarray(M)
    k = M.shape[-1]
    bad = ~np.all(np.isfinite(M), axis=(-2, -1))
    if k == 1:
        bad |= M[..., 0, 0] == 0
    safe = np.where(bad[..., None, None], np.eye(k), M)
    if k == 1:
        out = 1.0 / safe
    else:
        try:
            out = np.linalg.inv(safe)
        except np.linalg.LinAlgError:
            out = np.stack([_inv_or_inf(x) for x in safe.reshape((-1, k, k))]).reshape(M.shape)
    out = np.array(out, dtype=complex if np.iscomplexobj(M) else float)
    out[bad] = np.inf
    return out


def _inv_or_inf(x: np.ndarray) -> np.ndarray:
    try:
        return np.linalg.inv(x)
    except np.linalg.LinAlgError:
        return np.full_like(x, np.inf)


@dataclass(frozen=True, repr=False)
class FrequencyResponse(Result):
    """Complex frequency response ``response[k] = G(point(omega[k]))``.

    Attributes
    ----------
    omega : ndarray, shape (nw,)
        Frequencies (rad/s).
    response : ndarray, shape (nw, p, m), complex
        ``G`` at each frequency (``inf`` at a frequency on a pole).
    dt : float or None
        Sample time (s); ``None``: continuous.

    Examples
    --------
    >>> import control
    >>> from dvsc.analysis import freqresp
    >>> r = freqresp(control.tf([1.0], [1.0, 1.0]), [1.0])
    >>> r.response.shape, round(float(abs(r.response[0, 0, 0])), 6)
    ((1, 1, 1), 0.707107)
    """

    _plot_kind = "frequency_response"

    omega: np.ndarray
    response: np.ndarray
    dt: float | None = None

    def sigma(self, label: str | None = None) -> "SigmaResponse":
        """Singular values of the response."""
        return SigmaResponse(self.omega, singular_values(self.response), self.dt, label)

    def to_dict(self) -> dict[str, Any]:
        return {"omega": jsonable(self.omega), "response": jsonable(self.response), "dt": self.dt}


@dataclass(frozen=True, repr=False)
class SigmaResponse(Result):
    """Singular values ``sv[k, i]`` (descending in i) at ``omega[k]`` (rad/s).

    ``db`` gives them in dB (``20 log10``). ``.plot()`` draws the sigma plot
    (dB against rad/s on a log axis; :func:`dvsc.report.draw_analysis.plot_sigma_response`).

    Attributes
    ----------
    omega : ndarray (nw,)
    sv : ndarray (nw, k)
    dt : float or None
    label : str or None

    Examples
    --------
    >>> r = SigmaResponse(np.array([1.0, 10.0]), np.array([[10.0], [0.1]]))
    >>> r.db[:, 0].round(6), r.crossover() is not None
    (array([ 20., -20.]), True)
    """

    _plot_kind = "sigma_response"

    omega: np.ndarray
    sv: np.ndarray
    dt: float | None = None
    label: str | None = None

    @property
    def db(self) -> np.ndarray:
        return db(self.sv)

    @property
    def max(self) -> np.ndarray:
        return self.sv[:, 0]

    @property
    def min(self) -> np.ndarray:
        return self.sv[:, -1]

    def crossover(self, which: Literal["max", "min"] = "max") -> float | None:
        """Lowest frequency where the largest (or smallest) singular value falls through 0 dB (None: none on the grid)."""
        g = self.max if which == "max" else self.min
        return first_or_none(crossover_frequencies(self.omega, g))

    def to_dict(self) -> dict[str, Any]:
        return {
            "label": self.label,
            "dt": self.dt,
            "omega": jsonable(self.omega),
            "sigma_db": jsonable(self.db),
            "crossover": self.crossover(),
        }


@dataclass(frozen=True, repr=False)
class LoopResponse(Result):
    """A loop ``L`` (broken at the plant output) with ``S`` and ``T``.

    Attributes
    ----------
    omega : ndarray (nw,)
    loop : ndarray (nw, p, p), complex
        ``L`` at each frequency.
    dt : float or None
    name : str
    sigma_loop, sigma_S, sigma_T : ndarray (nw, p)
        Singular values of ``L``, ``S = (I + L)^{-1}`` and ``T = L S``.
    crossover : float or None
        Lowest frequency (rad/s) where ``sigma_max(L)`` falls through 0 dB
        (solved to full precision when the loop's system is known); None
        when it does not cross on the grid.
    crossover_min : float or None
        The same for ``sigma_min(L)``.

    Examples
    --------
    >>> from dvsc.analysis import target_loop
    >>> lr = target_loop([[1.0]], [[1.0]], [[0.1]], np.logspace(-1, 3, 50), dt=0.01)
    >>> round(lr.crossover, 4)  # h/(z - 1) crosses at (2/ts) asin(h/2)
    10.0042
    """

    _plot_kind = "loop_response"

    omega: np.ndarray
    loop: np.ndarray
    dt: float | None
    name: str
    sigma_loop: np.ndarray = field(repr=False)
    sigma_S: np.ndarray = field(repr=False)
    sigma_T: np.ndarray = field(repr=False)
    crossover: float | None = None
    crossover_min: float | None = None

    @property
    def sensitivity(self) -> np.ndarray:
        """``S = (I + L)^{-1}`` at each frequency, (nw, p, p) (``inf`` where ``I + L`` is singular)."""
        return inverse_stack(np.eye(self.loop.shape[-1]) + self.loop)

    @property
    def complementary_sensitivity(self) -> np.ndarray:
        """``T = L (I + L)^{-1}``, (nw, p, p)."""
        return self.loop @ self.sensitivity

    def sigma(self, which: Literal["loop", "S", "T"] = "loop") -> SigmaResponse:
        """Singular values of ``L``, ``S`` or ``T`` as a :class:`SigmaResponse`."""
        sv = {"loop": self.sigma_loop, "S": self.sigma_S, "T": self.sigma_T}[which]
        label = self.name if which == "loop" else f"{which} ({self.name})"
        return SigmaResponse(self.omega, sv, self.dt, label)

    @property
    def peak_sensitivity(self) -> float:
        """``max sigma_max(S)`` over the grid points (absolute). The exact peak: :func:`dvsc.analysis.margins`."""
        return float(np.nanmax(self.sigma_S[:, 0]))

    def to_dict(self) -> dict[str, Any]:
        return {
            "name": self.name,
            "dt": self.dt,
            "omega": jsonable(self.omega),
            "sigma_loop_db": jsonable(db(self.sigma_loop)),
            "sigma_S_db": jsonable(db(self.sigma_S)),
            "sigma_T_db": jsonable(db(self.sigma_T)),
            "crossover": self.crossover,
            "crossover_min": self.crossover_min,
            "peak_sensitivity": self.peak_sensitivity,
        }


def loop_result(
    omega: np.ndarray,
    L: np.ndarray,
    dt: float | None,
    name: str,
    evaluator: Callable[[np.ndarray], np.ndarray] | None = None,
) -> LoopResponse:
    """A :class:`LoopResponse` from loop values; ``evaluator`` (``omega -> L``) refines the crossovers."""
    S = inverse_stack(np.eye(L.shape[-1]) + L)
    with np.errstate(all="ignore"):
        T = L @ S
    sl, sS, sT = singular_values(L), singular_values(S), singular_values(T)

    def refine(col: int) -> Callable[[float], float] | None:
        if evaluator is None:
            return None
        return lambda x: float(singular_values(evaluator(np.array([x])))[0, col])

    wc = first_or_none(crossover_frequencies(omega, sl[:, 0], refine=refine(0)))
    wcm = first_or_none(crossover_frequencies(omega, sl[:, -1], refine=refine(-1)))
    return LoopResponse(omega, L, dt, name, sl, sS, sT, wc, wcm)
