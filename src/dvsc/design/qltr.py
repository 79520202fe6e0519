"""qLTR sliding hyperplanes (Section 4.5, Conjecture 4.1): ``Qd = rho C'C`` for a list of ``rho``.

The plant is factored once (:class:`dvsc.design.PreparedPlant`) and each
design starts from its neighbour's dual multiplier and Riccati solution, so
a ``rho`` family costs less than the same number of separate designs.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any, ClassVar

import numpy as np

from .._result import Result
from .._validate import as_matrix, as_vector
from ..errors import DvscError, InputError
from . import engine
from ._inputs import check_alpha, choice, plant_arrays, positive
from ._interop import system_args
from .lqr import HyperplaneDesign, _riccati_start, design
from .ltr import compensator
from .weight import METHODS, METRICS, Method, Metric, _solve

__all__ = ["QLTRDesign", "qltr_hyperplanes"]


@dataclass(frozen=True, repr=False)
class QLTRDesign(Result):
    """qLTR hyperplanes (Section 4.5, Conjecture 4.1): one :class:`HyperplaneDesign` per ``rho``.

    Attributes
    ----------
    designs : tuple of HyperplaneDesign
    rhos : tuple of float
    H : (n, p) ndarray
        The fixed prediction observer gain of the target filter loop, kept
        for the loop and recovery analysis (``dvsc.analysis``).
    alpha : float
    A, B, C : ndarray
        The discrete plant.
    method : str
    dt : float or None
        Sample time when known.

    Examples
    --------
    >>> q = qltr_hyperplanes([[0.5]], [[1.0]], [[1.0]], [[0.1]], 0.3, [1.0, 10.0], dt=0.1)
    >>> q.gains().shape, q.compensator(0).dt
    ((2, 1), 0.1)
    """

    _plot_kind: ClassVar[str] = "qltr_design"

    designs: tuple[HyperplaneDesign, ...] = field(repr=False)
    rhos: tuple[float, ...]
    H: np.ndarray
    alpha: float
    A: np.ndarray
    B: np.ndarray
    C: np.ndarray
    method: str = "constrained"
    dt: float | None = None

    def __len__(self) -> int:
        return len(self.designs)

    def __iter__(self):
        return iter(self.designs)

    def __getitem__(self, i: int) -> HyperplaneDesign:
        return self.designs[i]

    def gains(self) -> np.ndarray:
        """``(len(rhos), n)`` array of the ``F`` rows."""
        return np.vstack([d.F for d in self.designs])

    def surfaces(self) -> np.ndarray:
        """``(len(rhos), n)`` array of the ``G`` rows."""
        return np.vstack([d.G for d in self.designs])

    def compensator(self, i: int = -1) -> Any:
        """The model-based compensator of design ``i``, ``K(z) = F (zI - A + BF + HC)^-1 H`` (``u = -K y``).

        A python-control ``StateSpace`` (prediction form, eq. 4.8); needs ``dt``.
        """
        if self.dt is None:
            raise InputError("the sample time is unknown: give dt to qltr_hyperplanes or design from a "
                             "discrete control.StateSpace")
        return compensator(self.A, self.B, self.C, self.designs[i].F, self.H, dt=self.dt)

    def to_statespace(self, i: int = -1) -> Any:
        """:meth:`compensator` of design ``i`` (the system this family defines)."""
        return self.compensator(i)


def _rhos(rhos: Any) -> np.ndarray:
    rl = as_vector(rhos, "rhos", finite=False)
    if rl.size == 0:
        raise InputError("rhos must contain at least one value")
    if not np.all(np.isfinite(rl)) or np.any(rl <= 0):
        raise InputError(f"every rho must be finite and > 0; got {rl.tolist()}")
    return rl


@system_args("A", "B", "C", dt="dt")
def qltr_hyperplanes(
    A: Any,
    B: Any,
    C: Any,
    H: Any,
    alpha: float,
    rhos: Any,
    *,
    method: Method = "constrained",
    R: float = 1.0,
    metric: Metric = "reachability",
    dt: float | None = None,
) -> QLTRDesign:
    """qLTR sliding hyperplanes (Section 4.5 step 3, Conjecture 4.1): ``Qd = rho C'C`` for each ``rho``.

    Parameters
    ----------
    A : (n, n) array_like or control.StateSpace
        Discrete plant; a discrete system stands for ``A, B, C`` (and gives ``dt``).
    B : (n, 1) array_like
        Single input.
    C : (p, n) array_like
        Outputs (nonzero).
    H : (n, p) array_like
        Fixed prediction observer gain (eq. 3.22), e.g. ``H = A M`` from the
        Chapter 5 ``dlqe``; stored for the recovery analysis.
    alpha : float
        Preset eigenvalue, ``0 < |alpha| < 1``.
    rhos : sequence of float > 0
    method, R, metric
        As :func:`dvsc.design.lqr_hyperplane`.
    dt : float, optional
        Sample time (s), for :meth:`QLTRDesign.compensator`.

    Returns
    -------
    QLTRDesign

    Raises
    ------
    InputError, DimensionError
        Bad shapes, ``C = 0`` (then ``Qd = 0`` for every ``rho``), a bad ``rho``,
        and what :func:`dvsc.design.lqr_hyperplane` raises for a given ``rho``
        (the message is prefixed with that ``rho``; numerical errors likewise).

    Examples
    --------
    >>> q = qltr_hyperplanes([[0.5]], [[1.0]], [[1.0]], [[0.1]], 0.3, [1.0, 10.0])
    >>> len(q), [round(float(d.F[0, 0]), 12) for d in q]
    (2, [0.2, 0.2])
    """
    A, b = plant_arrays(A, B)
    n = A.shape[0]
    C = as_matrix(C, "C", shape=(None, n))
    if not C.any():
        raise InputError("C must not be zero: Qd = rho C'C would be zero for every rho, so there is nothing to recover")
    H = as_matrix(H, "H", shape=(n, C.shape[0]))
    rl = _rhos(rhos)
    alpha = check_alpha(alpha)
    R = positive(R, "R")
    choice(method, "method", METHODS)
    dt = None if dt is None else positive(dt, "dt")
    plant = engine.Plant(A, b, choice(metric, "metric", METRICS))
    CtC = C.T @ C
    out: list[HyperplaneDesign] = []
    for rho in rl:
        prev = out[-1] if out else None
        try:
            ws = _solve(plant, rho * CtC, alpha, R, method, None if prev is None else prev.weight.start)
            out.append(design(A, b[:, None], ws, X0=_riccati_start(prev, ws.Q), dt=dt))
        except DvscError as exc:
            raise type(exc)(f"rho = {rho:g}: {exc}") from exc
    return QLTRDesign(designs=tuple(out), rhos=tuple(float(r) for r in rl), H=H, alpha=alpha, A=A, B=b[:, None],
                      C=C, method=method, dt=dt)
