"""Sampled-data view: the discrete OBDVSC loop driving the continuous plant through a ZOH.

The controller output ``u(k)`` (and the input disturbance sample ``d(k)``)
is held over ``[k ts, (k+1) ts)``. The plant state at the sample instants
is then exactly the discrete simulation with ``(A, B) = c2d(Ac, Bc, ts)``;
between samples, at ``t = k ts + j h`` (``h = ts / n_sub``)::

    x(k ts + j h) = Phi_j x(k) + Gamma_j (u(k) + d(k)),
    Phi_j = e^{Ac j h},  Gamma_j = int_0^{j h} e^{Ac s} ds Bc

with each ``(Phi_j, Gamma_j)`` from an exact (power-of-two scaled) ZOH
exponential, so no ODE integration and no error accumulation: every
intersample point is computed from the sample it follows. The output at
``j = 0`` is the discrete simulation's output itself.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any, ClassVar

import numpy as np

from .._result import Result
from .._validate import as_positive, as_system, check_AB, positive_int
from ..errors import InputError
from ..lti import c2d
from .closed_loop import simulate_obdvsc
from .results import SimulationResult

__all__ = ["sampled_data_response", "SampledDataResult", "intersample_matrices"]


def intersample_matrices(Ac: Any, Bc: Any, ts: float, n_sub: int) -> tuple[np.ndarray, np.ndarray]:
    """``Phi`` (n_sub, n, n) and ``Gamma`` (n_sub, n) for ``j h``, ``j = 0 .. n_sub - 1``, ``h = ts/n_sub``.

    Parameters
    ----------
    Ac, Bc : array_like
        Continuous plant (one input).
    ts : float
    n_sub : int

    Returns
    -------
    (ndarray, ndarray)

    Raises
    ------
    InputError, DimensionError

    Examples
    --------
    >>> Phi, Gam = intersample_matrices([[0.0]], [[1.0]], 1.0, 4)
    >>> Gam[:, 0].tolist()
    [0.0, 0.25, 0.5, 0.75]
    """
    Ac, Bc = check_AB(Ac, Bc)
    ts = as_positive(ts, "ts")
    n = Ac.shape[0]
    Phi = np.empty((n_sub, n, n))
    Gam = np.empty((n_sub, n))
    Phi[0] = np.eye(n)
    Gam[0] = 0.0
    for j in range(1, n_sub):
        P, Gm = c2d(Ac, Bc, j * ts / n_sub)
        Phi[j] = P
        Gam[j] = Gm[:, 0]
    return Phi, Gam


@dataclass(frozen=True, repr=False)
class SampledDataResult(Result):
    """Intersample output ``y_fine`` at times ``t_fine`` (``n_sub`` points per period) and the discrete run.

    Attributes
    ----------
    t_fine, y_fine : ndarray (n_steps * n_sub,)
    x_fine : ndarray (n_steps * n_sub, n)
    n_sub : int
    discrete : SimulationResult
        The discrete run the fine grid belongs to.

    Examples
    --------
    >>> from dvsc.simulate import SimulationResult
    >>> SampledDataResult._plot_kind
    'sampled_data'
    """

    _plot_kind: ClassVar[str] = "sampled_data"
    t_fine: np.ndarray
    y_fine: np.ndarray
    x_fine: np.ndarray
    n_sub: int
    discrete: SimulationResult

    def to_dict(self) -> dict:
        """JSON-ready data (the fine grid without ``x_fine``) and the discrete run."""
        return {"t_fine": self.t_fine.tolist(), "y_fine": self.y_fine.tolist(), "n_sub": self.n_sub,
                "discrete": self.discrete.to_dict()}

    def intersample_ripple(self) -> float:
        """Largest ``|y_fine - y at the preceding sample|`` (how far the output moves between samples)."""
        y = self.y_fine.reshape(-1, self.n_sub)
        return float(np.max(np.abs(y - y[:, :1])))


def sampled_data_response(plant: Any, observer: Any, controller: Any, *, ts: float, n_steps: int,
                          n_sub: int = 10, **kwargs: Any) -> SampledDataResult:
    """Run the discrete loop on the ZOH-discretized continuous ``plant`` and add the exact intersample output.

    Parameters
    ----------
    plant
        Continuous plant: ``control.StateSpace`` (dt = 0) or ``(Ac, Bc, Cc)``.
    observer, controller, ts, n_steps, **kwargs
        As for :func:`simulate_obdvsc` (``seed``, ``disturbance``, ``reference``, ...).
    n_sub
        Output points per sample period (>= 1).

    Returns
    -------
    SampledDataResult

    Raises
    ------
    InputError
        A discrete plant, a multirate input disturbance, bad ``n_sub``; and as :func:`simulate_obdvsc`.

    Examples
    --------
    >>> from dvsc.lti import c2d
    >>> from dvsc.simulate import DvscController, Observer
    >>> Ac, Bc, Cc = [[0.0, 1.0], [0.0, 0.0]], [[0.0], [1.0]], [[1.0, 0.0]]
    >>> A, B = c2d(Ac, Bc, 0.01)
    >>> ctl = DvscController(A, B, [10.0, 1.0], K=0.025, phi=0.05)
    >>> obs = Observer.plant(A, B, Cc, [1.0, 20.0])
    >>> sd = sampled_data_response((Ac, Bc, Cc), obs, ctl, ts=0.01, n_steps=100, n_sub=4, x0=[0.1, 0.0],
    ...                            method="reference")
    >>> sd.y_fine.shape
    (400,)
    """
    if isinstance(plant, tuple):
        s = as_system(*plant[:3], name="plant", domain="continuous")
    else:
        s = as_system(plant, name="plant", domain="continuous")
    Ac, Bc, Cc = s.A, s.B, s.C
    if "disturbances" in kwargs and getattr(kwargs["disturbances"], "input_rate", 1) > 1:
        raise InputError("the sampled-data view holds d(k) over the period; a multirate input is not supported")
    if kwargs.get("record_states") is False or getattr(kwargs.get("recording"), "states", True) is False:
        raise InputError("the sampled-data view needs the states of every step (record_states=True)")
    n_sub = positive_int(n_sub, "n_sub")
    ts = as_positive(ts, "ts")
    if Bc.shape[1] != 1 or Cc.shape[0] != 1:
        raise InputError(f"plant must be single-input single-output; got B {Bc.shape}, C {Cc.shape}")
    Ad, Bd = c2d(Ac, Bc, ts)
    res = simulate_obdvsc((Ad, Bd, Cc), observer, controller, ts=ts, n_steps=n_steps, **kwargs)
    Phi, Gam = intersample_matrices(Ac, Bc, ts, int(n_sub))
    X = res.x[:-1]  # x(k), k = 0..N-1
    w = res.u + (res.d if res.d is not None else 0.0)
    Xf = np.einsum("jab,kb->kja", Phi, X) + w[:, None, None] * Gam[None, :, :]
    Xf[:, 0, :] = X  # exact: the sample itself
    c = Cc[0]
    Yf = Xf @ c
    Yf[:, 0] = res.y
    N = res.n_steps
    t = (np.arange(N)[:, None] * ts + np.arange(n_sub)[None, :] * (ts / n_sub)).ravel()
    return SampledDataResult(t, Yf.ravel(), Xf.reshape(N * n_sub, -1), int(n_sub), res)
