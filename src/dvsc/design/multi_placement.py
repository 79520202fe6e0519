"""Sliding hyperplanes for ``m`` inputs by pole placement of the sliding dynamics (issue 17).

``F = place(A, B, poles)`` (scipy's robust multi-input placement on exactly scaled data), ``G`` the
left eigenvectors of ``A - B F`` at the alphas, ``A_eq = A - B (G B)^-1 (G A - Lambda G)`` (eq. 2.37
for ``m`` inputs) and the checks of :mod:`dvsc.design.multi_hyperplane`. One input: the single-input
design of :func:`dvsc.design.placement_hyperplane`.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any, ClassVar

import numpy as np

from .._result import Result
from .._tol import EIGENVALUE_REL, TINY
from .._validate import as_matrix, check_AB
from ..errors import DesignError, InputError
from ..lti import match_poles, state_scaling
from ._inputs import positive
from ._interop import system_args
from .lqr import SIMPLE_TOL, STRUCTURE_TOL
from .multi import gb_matrix, multi_sliding_matrix
from .multi_hyperplane import _eig_checks, _scaled, _structure, left_surfaces
from .multi_weight import _alphas
from .placement import placement_hyperplane

__all__ = ["MultiPlacementHyperplane", "multi_placement_hyperplane", "REAL_POLE_REL", "POLE_MATCH_REL"]

#: a requested pole counts as real below this imaginary part relative to ``max(1, |p|)`` (as
#: :data:`dvsc.design.placement.REAL_POLE_REL`)
REAL_POLE_REL = 1e-14
#: an alpha must equal a real requested pole to this relative accuracy (the same number typed twice)
POLE_MATCH_REL = 1e-12


@dataclass(frozen=True, repr=False)
class MultiPlacementHyperplane(Result):
    """Sliding hyperplanes for ``m`` inputs by pole placement of the sliding dynamics.

    Attributes
    ----------
    F : (m, n) ndarray
        Placement gain, ``eig(A - B F) = requested_poles``.
    G : (m, n) ndarray
        Left eigenvectors of ``A - B F`` at the alphas.
    alphas : (m,) ndarray
    A_eq : (n, n) ndarray
        ``A - B (G B)^-1 (G A - Lambda G)`` (eq. 2.37 for ``m`` inputs).
    sliding_poles, requested_poles : (n,) complex ndarray
        ``eig(A_eq)`` ordered to match the request, and the request.
    surface_poles : (n - m,) complex ndarray
        The motion on ``S = 0`` (``sliding_poles`` without the alphas).
    max_pole_error : float
    structure_error : float
        ``||F - (G B)^-1 (G A - Lambda G)|| / ||F||``.
    GB : (m, m) ndarray
    gb_condition : float
    method : str
        The placement method.
    dt : float or None
    single : object or None
        For ``m = 1``: the :class:`dvsc.design.PlacementHyperplane` (not in ``to_dict``).

    Examples
    --------
    >>> d = multi_placement_hyperplane(np.diag([1.0, 0.9]), np.eye(2), [0.5, -0.5], [0.5, -0.5])
    >>> d.max_pole_error < 1e-12, d.surface_poles.size
    (True, 0)
    """

    _plot_kind: ClassVar[str | None] = None

    F: np.ndarray
    G: np.ndarray
    alphas: np.ndarray
    A_eq: np.ndarray
    sliding_poles: np.ndarray
    requested_poles: np.ndarray
    surface_poles: np.ndarray
    max_pole_error: float
    structure_error: float
    GB: np.ndarray
    gb_condition: float
    method: str
    dt: float | None = None
    single: Any = field(default=None, repr=False, metadata={"json": False})


def _place_multi(A: np.ndarray, B: np.ndarray, req: np.ndarray) -> tuple[np.ndarray, str]:
    """``F`` with ``eig(A - B F) = req`` for several inputs (scipy's robust placement on scaled data)."""
    # scipy.signal costs ~0.3 s to import; only multi-input placement needs it
    from scipy.signal import place_poles

    T = state_scaling(A, B)
    A_s, B_s = _scaled(A, T), B / T[:, None]
    S = 1.0 / np.maximum(np.linalg.norm(B_s, axis=0), TINY)
    try:
        res = place_poles(A_s, B_s * S, req, method="YT", maxiter=100)
    except (ValueError, np.linalg.LinAlgError) as exc:
        raise DesignError(f"multi-input pole placement failed: {exc}") from None
    F_s = res.gain_matrix
    return (F_s * S[:, None]) / T[None, :], "scipy-place_poles(YT, scaled)"


@system_args("A", "B", dt="dt")
def multi_placement_hyperplane(A: Any, B: Any, poles: Any, alphas: Any, *, tol: float = EIGENVALUE_REL,
                               dt: float | None = None) -> MultiPlacementHyperplane:
    """Sliding hyperplanes for ``m`` inputs by pole placement (Section 2.5 / listing A.1 generalised).

    ``F = place(A, B, poles)``, ``G`` the left eigenvectors of ``A - B F`` at
    the alphas (which must be among the real requested poles, a repeated alpha
    as often as it is requested), ``A_eq = A - B (G B)^-1 (G A - Lambda G)``
    and its eigenvalues reported against the request. For one input this is
    :func:`dvsc.design.placement_hyperplane`.

    Parameters
    ----------
    A : (n, n) array_like or control.StateSpace
        Discrete plant (a discrete system stands for ``A, B`` and gives ``dt``).
    B : (n, m) array_like
    poles : (n,) array_like
        Closed-loop poles (real or conjugate pairs; a pole at most ``rank(B)`` times).
    alphas : float or (m,) array_like
        The boundary-layer eigenvalues, among the real ``poles``.
    tol : float
        Accepted relative pole error.
    dt : float, optional
        Sample time (s).

    Returns
    -------
    MultiPlacementHyperplane

    Raises
    ------
    InputError, DimensionError
        An alpha not among the requested real poles; bad shapes or values.
    DesignError
        Placement failed or missed the request by more than ``tol``; the checks of the module docstring.
    PlacementError
        From :func:`dvsc.design.placement_hyperplane` (one input).

    Examples
    --------
    >>> A, B = [[1.0, 0.1, 0.0], [0.0, 1.0, 0.1], [0.0, 0.0, 0.9]], [[0.0, 0.0], [1.0, 0.0], [0.0, 1.0]]
    >>> d = multi_placement_hyperplane(A, B, [0.6, 0.3, -0.4], [0.3, -0.4])
    >>> np.round(np.sort(d.surface_poles.real), 10).tolist(), d.max_pole_error < 1e-10
    ([0.6], True)
    """
    A, B = check_AB(A, B)
    n, m = B.shape
    dt = None if dt is None else positive(dt, "dt")
    al = _alphas(alphas, m)
    req = as_matrix(poles, "poles", complex_ok=True).ravel().astype(complex)
    tol = positive(tol, "tol")
    if req.size != n:
        raise InputError(f"poles must have n = {n} entries; got {req.size}")
    real = req[np.abs(req.imag) <= REAL_POLE_REL * np.maximum(1.0, np.abs(req))].real
    for a in np.unique(al):
        if np.sum(np.abs(real - a) <= POLE_MATCH_REL * max(1.0, abs(a))) < np.sum(al == a):
            raise InputError(f"alpha = {a:.12g} must be among the real requested poles (as often as it is given); "
                             f"real poles: {np.array2string(real, precision=12)}")
    if m == 1:
        d = placement_hyperplane(A, B, req, float(al[0]), tol=tol, dt=dt)
        G = d.G.reshape(1, -1)
        return MultiPlacementHyperplane(d.F, G, al, d.A_eq, d.sliding_poles, d.requested_poles, d.surface_poles,
                                        d.max_pole_error, 0.0, G @ B, 1.0, "single-input", dt, d)
    F, method = _place_multi(A, B, req)
    T = state_scaling(A, B)
    _eig_checks(A, B, F, al, T, tol, SIMPLE_TOL)
    G = left_surfaces(A - B @ F, B, al)
    gb = gb_matrix(G, B)
    e, _ = _structure(A, B, F, G, al, T, STRUCTURE_TOL)
    A_eq = multi_sliding_matrix(A, B, G, al)
    ach, err = match_poles(req, np.linalg.eigvals(_scaled(A_eq, T)))
    max_err = float(np.max(err))
    if not max_err <= tol:
        raise DesignError(f"eig(A_eq) misses the requested poles: max relative error {max_err:.3g} > tol = {tol:g}")
    rest = list(range(n))
    for a in al:
        i = min(rest, key=lambda j: abs(ach[j] - a))
        rest.remove(i)
    return MultiPlacementHyperplane(F, G, al, A_eq, ach, req, ach[rest], max_err, e, gb, float(np.linalg.cond(gb)),
                                    method, dt)
