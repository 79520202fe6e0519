"""Single-input pole placement that is exact on badly scaled plants, and left eigenvectors.

On the discrete Goh plant of Example 2.1 (``B`` from 1e-19 to 4e-5) GNU
Octave's ``place`` silently leaves two poles unplaced. Here the plant is
first put into exact power-of-two scaled coordinates (:func:`state_scaling`,
plus a power of two for the input), shifted by ``sigma = trace(A_s)/n`` (the
discrete thesis plants have every mode near ``z = 1``; the shift removes the
common part so that the Krylov basis is well conditioned), reduced by an
orthogonal similarity to controller-Hessenberg form ``(H, beta e1)``, and
the gain is obtained from Ackermann's formula in that form, where the
controllability matrix is triangular: ``f = e_n' p(H) / (beta prod h_{k+1,k})``
(``e_n' p(H)`` is built one factor at a time, conjugate pairs as real
quadratics). The achieved poles (eigenvalues of the scaled closed loop) are
then compared with the requested ones and a :class:`PlacementError` is
raised when any misses.

Measured comparison (SciPy 1.17.1, python-control 0.10.2;
``tests/lti/test_lti_place.py::test_baseline_figures`` prints them): on
Example 2.1 (discrete Goh plant, ts = 40e-6) ``scipy.signal.place_poles``
and ``control.place`` (which calls it) on the unscaled data reach relative
pole errors of 2.2e-5; on the Chapter 5 trajectory poles (listing C.2,
``exp(roots(den) ts)``) they miss by 0.75 (m = 0.4) and 1.04 (m = 0.2),
i.e. the poles are not placed at all (``control.acker(A, B, poles)`` raised
a numpy matmul shape error on these inputs in 0.10.2; not pursued). Here:
4e-16 on Example 2.1; on Chapter 5
the simple poles are placed to 5e-14 and the nearly double real pole of
``den`` to 3e-7 forward error with backward error 1e-17 (the gain is exact;
a double pole's eigenvalues scatter like sqrt(round-off)).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any, ClassVar, NamedTuple

import numpy as np
import scipy.linalg as sla

from .._result import Result
from .._tol import EIGENVALUE_REL, EPS, TINY
from .._validate import as_matrix, as_positive, as_square, check_AB, reject_text
from ..errors import DesignError, DimensionError, InputError, PlacementError
from ._common import check_finite
from .scaling import balance, state_scaling

__all__ = ["PlacementResult", "place", "left_eigenvector", "match_poles"]

#: Two requested poles are conjugates when they agree to this (relative): poles typed
#: or computed separately (np.roots, exp(s ts)) agree to round-off, far below it.
CONJUGATE_REL = 1e-10
#: An imaginary part below this (relative) is round-off of a real pole (np.roots of a
#: real polynomial returns such parts); it is dropped.
REAL_REL = 100 * EPS
#: Requested poles this close (relative) form a multiple pole, accepted at tol^(1/k):
#: the eigenvalues of a k-fold cluster scatter like the k-th root of the round-off.
CLUSTER_REL = 1e-6


@dataclass(frozen=True, repr=False)
class PlacementResult(Result):
    """State feedback ``F`` (1 x n, ``u = -F x``) placing ``eig(A - B F)`` at ``requested``.

    Attributes
    ----------
    F : (1, n) ndarray
        The gain.
    requested : (n,) complex ndarray
        The poles asked for.
    achieved : (n,) complex ndarray
        Eigenvalues of ``A - B F`` (computed in the scaled coordinates),
        ordered to match ``requested``.
    max_rel_error : float
        ``max_i |achieved_i - requested_i| / max(|requested_i|, 1)``.
    backward_error : float
        ``max_i sigma_min(Acl_s - requested_i I) / ||Acl_s||_2`` with ``Acl_s``
        the scaled closed loop: each requested pole is an exact eigenvalue of
        a matrix that close to it (for a multiple pole the forward error is
        of the order of ``sqrt(backward error)``, intrinsically).
    method : str
        "hessenberg-ackermann" or "scipy-place_poles(scaled)".

    Examples
    --------
    >>> res = place([[1.0, 1.0], [0.0, 1.0]], [[0.0], [1.0]], [0.5, 0.25])
    >>> res.achieved.real.round(12), res.method
    (array([0.5 , 0.25]), 'hessenberg-ackermann')
    """

    _plot_kind: ClassVar[str] = "lti_placement"

    F: np.ndarray
    requested: np.ndarray
    achieved: np.ndarray
    max_rel_error: float
    backward_error: float = float("nan")
    method: str = "hessenberg-ackermann"


class _Trial(NamedTuple):
    ratio: float  #: worst error / its tolerance (<= 1 is accepted)
    method: str
    F_s: np.ndarray
    achieved: np.ndarray
    err: np.ndarray


def _as_poles(x: Any, name: str) -> np.ndarray:
    reject_text(x, name, "a vector of numbers")
    try:
        p = np.asarray(x, dtype=complex).ravel()
    except (TypeError, ValueError):
        raise InputError(f"{name} must be a vector of numbers; got {x!r}"[:200]) from None
    if not np.all(np.isfinite(p)):
        raise InputError(f"{name} must be finite")
    return p


def match_poles(requested: Any, achieved: Any) -> tuple[np.ndarray, np.ndarray]:
    """Reorder ``achieved`` to best match ``requested`` (optimal assignment); return it and the errors.

    Parameters
    ----------
    requested, achieved : (n,) array_like, real or complex
        Two sets of poles of the same size.

    Returns
    -------
    matched : (n,) complex ndarray
        ``achieved`` reordered.
    err : (n,) ndarray
        ``|matched - requested| / max(|requested|, 1)``.

    Raises
    ------
    InputError, DimensionError
        Text, non-finite values, different sizes.

    Examples
    --------
    >>> m, e = match_poles([0.5, 0.1], [0.1, 0.5 + 1e-9])
    >>> m.real, bool(e.max() < 2e-9)
    (array([0.5, 0.1]), True)
    """
    # scipy.optimize costs ~0.15 s to import (measured, docs/STATUS.md) and only this needs it
    from scipy.optimize import linear_sum_assignment

    requested = _as_poles(requested, "requested")
    achieved = _as_poles(achieved, "achieved")
    if requested.size != achieved.size:
        raise DimensionError(f"requested has {requested.size} poles but achieved has {achieved.size}")
    cost = np.abs(requested[:, None] - achieved[None, :])
    r, c = linear_sum_assignment(cost)
    out = np.empty_like(achieved)
    out[r] = achieved[c]
    err = np.abs(out - requested) / np.maximum(np.abs(requested), 1.0)
    return out, err


def _check_poles(poles: Any, n: int) -> np.ndarray:
    p = _as_poles(poles, "poles")
    if p.size != n:
        raise DimensionError(f"poles has {p.size} entries; A is {n}x{n}, so {n} poles are needed")
    cplx = p[np.abs(p.imag) > 0]
    used = np.zeros(cplx.size, bool)
    for i, z in enumerate(cplx):  # complex poles must come in conjugate pairs
        if used[i]:
            continue
        d = np.abs(cplx - np.conj(z))
        d[used] = np.inf
        d[i] = np.inf
        j = int(np.argmin(d))
        if not d[j] <= CONJUGATE_REL * max(1.0, abs(z)):
            raise InputError(f"poles must be real or come in complex-conjugate pairs; {z:.6g} has no conjugate")
        used[i] = used[j] = True
    return np.where(np.abs(p.imag) <= REAL_REL * np.maximum(1, np.abs(p)), p.real + 0j, p)


def _factors(p: np.ndarray) -> list[tuple[float, float, int]]:
    """Real factors of prod(s - p_i): (a1, a0, deg) meaning s^2 + a1 s + a0 (deg 2) or s + a0 (deg 1)."""
    real = sorted(float(z.real) for z in p if z.imag == 0)
    upper = sorted((z for z in p if z.imag > 0), key=lambda z: (z.real, z.imag))
    fac: list[tuple[float, float, int]] = [(0.0, -r, 1) for r in real]
    for z in upper:
        fac.append((-2.0 * z.real, float(abs(z) ** 2), 2))
    return fac


def _place_hessenberg(A_s: np.ndarray, b_s: np.ndarray, p: np.ndarray) -> np.ndarray:
    n = A_s.shape[0]
    sigma = float(np.trace(A_s).real) / n
    Ah = A_s - sigma * np.eye(n)
    ph = p - sigma
    # Householder U1 with U1' b = beta e1
    v = b_s.ravel().copy()
    beta = np.linalg.norm(v)
    if beta == 0:
        raise PlacementError("B is zero: no pole can be moved")
    U1 = np.eye(n)
    w = v.copy()
    w[0] += np.copysign(beta, v[0] if v[0] != 0 else 1.0)
    nw = np.linalg.norm(w)
    if nw > 0:
        w /= nw
        U1 = np.eye(n) - 2.0 * np.outer(w, w)
    beta_signed = (U1.T @ v)[0]
    H, Qh = sla.hessenberg(U1.T @ Ah @ U1, calc_q=True)
    U = U1 @ Qh
    sub = np.diag(H, -1)
    denom = beta_signed * np.prod(sub)
    if denom == 0 or not np.isfinite(denom):
        raise PlacementError(
            "(A, B) is not controllable in the scaled coordinates (a zero sub-diagonal in the "
            "controller-Hessenberg form); the poles cannot all be placed"
        )
    # row vector e_n' p(H)
    r = np.zeros(n)
    r[-1] = 1.0
    for a1, a0, deg in _factors(ph):
        if deg == 1:
            r = r @ H + a0 * r
        else:
            rH = r @ H
            r = rH @ H + a1 * rH + a0 * r
    f_h = r / denom
    return (f_h @ U.T).reshape(1, n)


def place(A: Any, B: Any, poles: Any, *, tol: float = EIGENVALUE_REL) -> PlacementResult:
    """Single-input pole placement ``eig(A - B F) = poles``, verified.

    Exact power-of-two state and input scaling, a real shift, orthogonal
    reduction to controller-Hessenberg form and Ackermann's formula there
    (module docstring). If that misses, SciPy's ``place_poles`` on the same
    scaled data is tried, and the better gain kept.

    Parameters
    ----------
    A : (n, n) array_like
        Real state matrix.
    B : (n, 1) array_like
        Real input matrix (one input).
    poles : (n,) array_like
        Real poles or complex-conjugate pairs.
    tol : float
        Largest accepted ``|achieved - requested| / max(|requested|, 1)``
        (per pole). A pole of multiplicity ``k`` is accepted at
        ``tol ** (1/k)`` *and* the mean of the cluster must match to ``tol``.

    Returns
    -------
    PlacementResult

    Raises
    ------
    InputError, DimensionError
        Text, complex or non-finite matrices, wrong shapes, ``B`` with more
        than one column, poles not closed under conjugation, ``tol <= 0``.
    PlacementError
        Uncontrollable pair or achieved poles off by more than ``tol``.

    Examples
    --------
    >>> res = place([[1.0, 0.1], [0.0, 1.0]], [[0.005], [0.1]], [0.5, 0.6])
    >>> bool(res.max_rel_error < 1e-12), res.F.shape
    (True, (1, 2))
    """
    A, B = check_AB(A, B)
    n, m = B.shape
    if m != 1:
        raise DimensionError(f"place is single-input: B must have 1 column; got {n}x{m}")
    tol = as_positive(tol, "tol")
    p = _check_poles(poles, n)
    sc = balance(A, B, inputs=True)
    A_s, b_s, _, _ = sc.system(A, B)
    tolvec = _tolerances(p, tol)
    best = _evaluate("hessenberg-ackermann", A_s, b_s, _place_hessenberg(A_s, b_s, p), p, tolvec)
    if best.ratio > 1:  # try SciPy's place_poles on the scaled data as well
        # scipy.signal costs ~0.3 s to import; only this rare fallback needs it
        from scipy.signal import place_poles

        try:
            F_s = place_poles(A_s, b_s, p).gain_matrix
            other = _evaluate("scipy-place_poles(scaled)", A_s, b_s, F_s, p, tolvec)
            best = other if other.ratio < best.ratio else best
        except (ValueError, np.linalg.LinAlgError):
            pass
    if best.ratio > 1:
        k = int(np.argmax(best.err / tolvec))
        raise PlacementError(
            f"pole placement missed: requested {p[k]:.10g}, achieved {best.achieved[k]:.10g} "
            f"(relative error {best.err[k]:.3g} > tolerance {tolvec[k]:.3g}); "
            "the pair (A, B) is too weakly controllable for these poles"
        )
    check_finite("the placement gain F", best.F_s)
    Acl = A_s - b_s @ best.F_s
    nA = max(np.linalg.norm(Acl, 2), TINY)
    bwd = max(float(np.linalg.svd(Acl - z * np.eye(n), compute_uv=False)[-1]) / nA for z in p)
    return PlacementResult(
        F=sc.gain(best.F_s),
        requested=p,
        achieved=best.achieved,
        max_rel_error=float(np.max(best.err)),
        backward_error=bwd,
        method=best.method,
    )


def _clusters(p: np.ndarray) -> list[np.ndarray]:
    return [np.abs(p - z) <= CLUSTER_REL * max(1.0, abs(z)) for z in p]


def _tolerances(p: np.ndarray, tol: float) -> np.ndarray:
    return np.array([tol ** (1.0 / int(cl.sum())) for cl in _clusters(p)])


def _evaluate(method: str, A_s, b_s, F_s, p, tolvec) -> _Trial:
    achieved, err = match_poles(p, np.linalg.eigvals(A_s - b_s @ F_s))
    ratio = float(np.max(err / tolvec))
    for i, cl in enumerate(_clusters(p)):  # cluster means must match to the plain tolerance
        if cl.sum() > 1:
            e = abs(np.mean(achieved[cl]) - np.mean(p[cl])) / max(1.0, abs(p[i]))
            ratio = max(ratio, e / (tolvec[i] ** cl.sum()))
    return _Trial(ratio, method, F_s, achieved, err)


def left_eigenvector(M: Any, lam: complex, *, B: Any | None = None, tol: float = EIGENVALUE_REL) -> np.ndarray:
    """Left eigenvector ``g`` (1-D) with ``g M = lam g``.

    Computed as the left singular vector of ``M_s - lam I`` for its smallest
    singular value, in exact power-of-two scaled coordinates
    (``M_s = T^-1 M T``, ``g = g_s T^-1``), which keeps the small entries
    accurate on badly scaled ``M`` (the thesis' ``null(M')'``, ERRATA).

    Parameters
    ----------
    M : (n, n) array_like
        Real square matrix.
    lam : complex
        An eigenvalue of ``M``.
    B : (n,) or (n, 1) array_like, optional
        Fixes the sign (real case): ``g @ B > 0`` when ``g @ B != 0``.
    tol : float
        ``lam`` must satisfy ``sigma_min(M_s - lam I) <= tol max(||M_s||_2, |lam|)``.

    Returns
    -------
    g : (n,) ndarray
        Unit 2-norm; real for real ``lam`` (sign from ``B``, else its largest
        entry positive), complex otherwise with its largest entry real positive.

    Raises
    ------
    InputError, DimensionError
        Bad arguments.
    DesignError
        ``lam`` is not an eigenvalue of ``M``.

    Examples
    --------
    >>> left_eigenvector([[0.5, 0.0], [1.0, 0.2]], 0.2).round(6)
    array([ 0.957826, -0.287348])
    """
    M = as_square(M, "M")
    n = M.shape[0]
    reject_text(lam, "lam")
    try:
        lam = complex(lam)
    except (TypeError, ValueError):
        raise InputError(f"lam must be a number; got {lam!r}"[:200]) from None
    if not np.isfinite(lam):
        raise InputError(f"lam must be finite; got {lam}")
    tol = as_positive(tol, "tol")
    b = None
    if B is not None:
        b = as_matrix(B, "B")
        if b.shape not in ((1, n), (n, 1)) or (b.shape == (1, n) and np.ndim(B) == 2 and n > 1):
            raise DimensionError(f"B must be an n-vector or n x 1 with n = {n}; got shape {np.shape(B)}")
        b = b.ravel()
    T = state_scaling(M)
    M_s = M * (1.0 / T)[:, None] * T[None, :]
    real = lam.imag == 0
    U, s, _ = np.linalg.svd(M_s - (lam.real if real else lam) * np.eye(n))
    scale = max(np.linalg.norm(M_s, 2), abs(lam), TINY)
    if s[-1] > tol * scale:
        lam_s = f"{lam.real:.10g}" if real else f"{lam:.10g}"
        raise DesignError(
            f"lam = {lam_s} is not an eigenvalue of M: sigma_min(M - lam I) / ||M|| = "
            f"{s[-1] / scale:.3g} > {tol:g} (eigenvalues: {np.array2string(np.linalg.eigvals(M), precision=6)})"
        )
    g = np.conj(U[:, -1]) / T  # g_s (M_s - lam I) = s_min v'
    g = g / np.linalg.norm(g)
    check_finite("the left eigenvector", g)
    if not real:
        k = int(np.argmax(np.abs(g)))
        g = g * (abs(g[k]) / g[k])
        g[k] = abs(g[k])  # exactly real positive
        return g
    g = np.real(g)
    sgn = float(np.sign(g @ b)) if b is not None else 0.0
    if sgn == 0.0:
        sgn = float(np.sign(g[np.argmax(np.abs(g))]))
    return g * sgn
