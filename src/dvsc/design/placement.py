"""Sliding hyperplane by pole placement (Section 2.5, listing A.1).

``F = place(A, B, poles)``; ``G`` the left eigenvector of ``A - B F`` at the
real pole ``lam`` (``G B > 0``, unit norm, replacing listing A.1's
``null((A - B F - lam I)')'`` whose sign is arbitrary, ERRATA); and the
sliding dynamics ``A_eq = A - B G (A - lam I) / (G B)`` (eq. 2.37), whose
eigenvalues are reported against ``poles``.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any, ClassVar

import numpy as np

from .._result import Result
from .._tol import EIGENVALUE_REL
from .._validate import as_matrix, as_scalar
from ..errors import DesignError, InputError
from ..lti import left_eigenvector, match_poles, place
from . import _lapack, engine
from ._inputs import plant_arrays, positive
from ._interop import system_args
from .control_law import sliding_matrix

__all__ = ["PlacementHyperplane", "placement_hyperplane", "REAL_POLE_REL", "LAMBDA_MATCH_REL"]

#: a requested pole counts as real when its imaginary part is below this fraction of ``max(1, |p|)``
#: (conjugate pairs typed from a listing carry their imaginary parts to the last digit)
REAL_POLE_REL = 1e-14
#: ``lam`` must equal a real requested pole to this relative accuracy (it is the same number,
#: typed twice: listing A.1 takes ``cpole(4)``)
LAMBDA_MATCH_REL = 1e-12


@dataclass(frozen=True, repr=False)
class PlacementHyperplane(Result):
    """Sliding hyperplane from pole placement (Section 2.5, listing A.1).

    Attributes
    ----------
    F : (1, n) ndarray
        Placement gain, ``eig(A - B F) = requested_poles`` (``u = -F x``).
    G : (n,) ndarray
        Left eigenvector of ``A - B F`` at ``lam`` (unit 2-norm, ``G B > 0``).
    lam : float
        The real pole chosen as ``alpha = 1 - K/phi``.
    A_eq : (n, n) ndarray
        Sliding dynamics ``A - B G (A - lam I)/(G B)`` (eq. 2.37).
    sliding_poles : (n,) complex ndarray
        ``eig(A_eq)`` (scaled coordinates), ordered to match ``requested_poles``;
        it contains ``lam`` and the ``n - 1`` poles of the motion on ``S = 0``.
    requested_poles : (n,) complex ndarray
    max_pole_error : float
        ``max |sliding_poles - requested_poles| / max(|requested|, 1)``.
    surface_poles : (n - 1,) complex ndarray
        ``sliding_poles`` without ``lam``.
    placement_error : float
        :func:`dvsc.lti.place`'s achieved-pole error for ``F`` itself.
    B : (n, 1) ndarray
        The input matrix (for :meth:`to_statespace`; not in ``to_dict``).
    dt : float or None
        Sample time when known.

    Examples
    --------
    >>> d = placement_hyperplane([[1.0, 0.1], [0.0, 1.0]], [[0.005], [0.1]], [0.5, 0.8], 0.8)
    >>> d.lam, d.surface_poles.round(10).tolist()
    (0.8, [(0.5+0j)])
    """

    _plot_kind: ClassVar[str] = "placement_hyperplane"

    F: np.ndarray
    G: np.ndarray
    lam: float
    A_eq: np.ndarray
    sliding_poles: np.ndarray
    requested_poles: np.ndarray
    max_pole_error: float
    surface_poles: np.ndarray
    placement_error: float
    B: np.ndarray | None = field(default=None, repr=False, metadata={"json": False})
    dt: float | None = None

    def to_statespace(self, dt: float | None = None) -> Any:
        """The sliding dynamics ``x+ = A_eq x + B v``, ``y = x`` as a ``control.StateSpace``."""
        # python-control costs ~1.3 s CPU to import (measured by the lead); only this conversion needs it
        import control

        dt = self.dt if dt is None else dt
        if dt is None or self.B is None:
            raise InputError("the sample time is unknown: pass dt (s), or design from a discrete control.StateSpace")
        n = self.A_eq.shape[0]
        return control.ss(self.A_eq, self.B, np.eye(n), np.zeros((n, 1)), positive(dt, "dt"))


def _real_lam(req: np.ndarray, lam: float) -> None:
    real = req[np.abs(req.imag) <= REAL_POLE_REL * np.maximum(1.0, np.abs(req))]
    if real.size == 0 or np.min(np.abs(real.real - lam)) > LAMBDA_MATCH_REL * max(1.0, abs(lam)):
        raise InputError(
            f"lam must be one of the real requested poles (it becomes a closed-loop eigenvalue with "
            f"left eigenvector G); got lam = {lam:.12g}, real poles {np.array2string(real.real, precision=12)}"
        )


@system_args("A", "B", dt="dt")
def placement_hyperplane(
    A: Any, B: Any, poles: Any, lam: float, *, tol: float = EIGENVALUE_REL, dt: float | None = None
) -> PlacementHyperplane:
    """Sliding hyperplane by pole placement (Section 2.5, listing A.1; eq. 2.37).

    Parameters
    ----------
    A : (n, n) array_like or control.StateSpace
        Discrete plant (a discrete system stands for ``A, B`` and gives ``dt``).
    B : (n, 1) array_like
    poles : (n,) array_like
        Closed-loop poles (real or conjugate pairs).
    lam : float
        One of the real ``poles``: the boundary-layer eigenvalue
        ``1 - K/phi`` (listing A.1 takes ``cpole(4)``).
    tol : float
        Accepted relative pole error of ``A_eq``.
    dt : float, optional
        Sample time (s), for :meth:`PlacementHyperplane.to_statespace`.

    Returns
    -------
    PlacementHyperplane

    Raises
    ------
    InputError, DimensionError
        ``lam`` is not one of the real requested poles; bad shapes or values.
    PlacementError
        From :func:`dvsc.lti.place`.
    DesignError
        ``eig(A_eq)`` misses the requested poles by more than ``tol``.

    Examples
    --------
    >>> d = placement_hyperplane([[1.0, 0.1], [0.0, 1.0]], [[0.005], [0.1]], [0.5, 0.8], 0.8)
    >>> np.round(np.sort(d.sliding_poles.real), 10).tolist(), float(d.G @ [0.005, 0.1]) > 0
    ([0.5, 0.8], True)
    """
    A, b = plant_arrays(A, B)
    B = b[:, None]
    lam = as_scalar(lam, "lam")
    req = as_matrix(poles, "poles", complex_ok=True).ravel().astype(complex)
    tol = positive(tol, "tol")
    _real_lam(req, lam)
    pr = place(A, B, req)
    F = np.asarray(pr.F, dtype=float).reshape(1, -1)
    G = np.asarray(left_eigenvector(A - B @ F, lam, B=b), dtype=float).ravel()
    A_eq = sliding_matrix(A, B, G, lam)
    T = engine.scaling(A, b)
    ach, err = match_poles(req, _lapack.eigvals(np.ascontiguousarray(A_eq * np.multiply.outer(1.0 / T, T))))
    max_err = float(np.max(err))
    if not max_err <= tol:
        raise DesignError(f"eig(A_eq) misses the requested poles: max relative error {max_err:.3g} > tol = {tol:g}")
    i = int(np.argmin(np.abs(ach - lam)))
    return PlacementHyperplane(
        F=F, G=G, lam=lam, A_eq=A_eq, sliding_poles=ach, requested_poles=req, max_pole_error=max_err,
        surface_poles=np.delete(ach, i), placement_error=float(pr.max_rel_error), B=B,
        dt=None if dt is None else positive(dt, "dt"),
    )
