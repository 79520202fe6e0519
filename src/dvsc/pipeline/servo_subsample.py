"""Exact discrete model of input disturbances held over sub-periods ``ts / N`` (issue 10.1).

The continuous plant ``x' = Ac x + Bc w(t)`` sees ``w(t) = v(t - tau)``, the
total input ``v = u + d`` delayed by ``tau = input_delay ts`` (the
disturbance enters with the control, as in :mod:`dvsc.analysis.servo`). The
control ``u(k)`` is held over the period; the disturbance sample ``d_j(k)``,
``j = 0 .. N-1``, over ``[j h, (j+1) h)``, ``h = ts / N``. After the delay,
sample ``j`` of period ``k`` acts on ``[j h + tau, (j+1) h + tau)``: within
period ``k`` where that is below ``ts``, in period ``k + 1`` for the rest.
So, exactly::

    x(k+1) = Phi x(k) + B1 u(k-1) + B0 u(k) + sum_j Pnow_j d_j(k) + sum_j Pprev_j d_j(k-1)
    P over [a, b) in [0, ts):  e^{Ac (ts - b)} int_0^{b - a} e^{Ac s} ds Bc

(``Phi, B0, B1`` as :func:`dvsc.lti.c2d_delay`). The previous period's
samples that still act are kept in memory states ``m_j(k+1) = d_j(k)``;
the model :func:`subsample_plant` returns has the state ``[x; u(k-1); m]``
and one input column per sub-sample (``B_sub``). With ``N = 1`` it is the
design model with ``d`` added to ``u`` (the delay state holds ``u + d``),
split into ``u(k-1)`` and ``m = d(k-1)``.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .._result import Result
from ..errors import InputError
from ..lti import c2d
from .plant import SampledPlant

__all__ = ["SubsamplePlant", "subsample_plant"]


@dataclass(frozen=True, repr=False)
class SubsamplePlant(Result):
    """The plant at the controller rate with ``rate`` input-disturbance samples per period (module docstring).

    Attributes
    ----------
    A, B, C : ndarray
        ``(na, na)``, ``(na, 1)``, ``(1, na)``: state ``[design-model state; memory]``.
    B_sub : ndarray
        ``(rate, na)``: the input vector of each sub-sample of the current period.
    rate : int
    n_design : int
        States of the design model (the leading ones).
    ts : float

    Examples
    --------
    >>> from dvsc.pipeline.plant import sample_plant
    >>> p = sample_plant([[0.0, 1.0], [0.0, 0.0]], [[0.0], [1.0]], [[1.0, 0.0]], ts=1.0, input_delay=0.5)
    >>> s = subsample_plant(p, 2)
    >>> s.B_sub.shape, s.n_design, bool(np.allclose(s.B_sub.sum(axis=0)[:2] + s.A[:2, 3:].sum(axis=1), p.B[:2, 0]
    ...                                                                      + p.A[:2, 2]))
    ((2, 4), 3, True)
    """

    A: np.ndarray
    B: np.ndarray
    C: np.ndarray
    B_sub: np.ndarray
    rate: int
    n_design: int
    ts: float


def _piece(Ac: np.ndarray, Bc: np.ndarray, ts: float, a: float, b: float) -> np.ndarray:
    """``e^{Ac (ts - b)} int_0^{b - a} e^{Ac s} ds Bc`` for ``0 <= a < b <= ts``."""
    _, G = c2d(Ac, Bc, b - a)
    if ts - b > 0:
        Phi, _ = c2d(Ac, Bc, ts - b)
        G = Phi @ G
    return G[:, 0]


def subsample_plant(plant: SampledPlant, rate: int) -> SubsamplePlant:
    """The exact model of ``rate`` held input-disturbance samples per period (module docstring).

    Parameters
    ----------
    plant : SampledPlant
        The sampled plant (its continuous model and input delay are used).
    rate : int
        Samples per controller period (>= 1).

    Returns
    -------
    SubsamplePlant

    Raises
    ------
    InputError
        ``rate`` not a positive int; ``rate > 1`` for a plant given in discrete time (no continuous model).

    Examples
    --------
    >>> from dvsc.pipeline.plant import sample_plant
    >>> p = sample_plant([[0.0, 1.0], [0.0, 0.0]], [[0.0], [1.0]], [[1.0, 0.0]], ts=1.0)
    >>> subsample_plant(p, 2).B_sub.round(6).tolist()  # [3/8, 1/2] and [1/8, 1/2]
    [[0.375, 0.5], [0.125, 0.5]]
    """
    if isinstance(rate, bool) or not isinstance(rate, (int, np.integer)) or rate < 1:
        raise InputError(f"rate must be a positive int; got {rate!r}")
    N, ts, nd = int(rate), float(plant.ts), plant.n
    c = plant.continuous
    if c is None:
        if N > 1:
            raise InputError("input samples at a multiple of the controller rate need the continuous plant (this "
                             "plant was given in discrete time)")
        return SubsamplePlant(plant.A.copy(), plant.B.copy(), plant.C.copy(), plant.B[:, 0][None, :].copy(), 1, nd, ts)
    Ac, Bc = np.asarray(c.A, float), np.asarray(c.B, float)
    n = Ac.shape[0]
    tau = plant.input_delay * ts
    h = ts / N
    now, prev = [], []
    for j in range(N):
        a, b = j * h + tau, (j + 1) * h + tau
        now.append(_piece(Ac, Bc, ts, a, min(b, ts)) if a < ts else np.zeros(n))
        lo, hi = max(a - ts, 0.0), b - ts
        prev.append(_piece(Ac, Bc, ts, lo, hi) if hi > 0 else None)
    mem = [j for j in range(N) if prev[j] is not None]
    na = nd + len(mem)
    A = np.zeros((na, na))
    A[:nd, :nd] = plant.A
    B = np.zeros((na, 1))
    B[:nd] = plant.B
    C = np.zeros((1, na))
    C[:, :nd] = plant.C
    Bs = np.zeros((N, na))
    for j in range(N):
        Bs[j, :n] = now[j]
    for k, j in enumerate(mem):
        A[:n, nd + k] = prev[j]
        Bs[j, nd + k] = 1.0
    return SubsamplePlant(A, B, C, Bs, N, nd, ts)
