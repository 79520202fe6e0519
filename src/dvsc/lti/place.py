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
from typing import Any

import numpy as np
import scipy.linalg as sla
from scipy.optimize import linear_sum_assignment

from .._validate import as_scalar, as_square, check_AB
from ..errors import DesignError, DimensionError, InputError, PlacementError
from ._common import ToDictMixin, pole_map
from .scaling import input_scaling, state_scaling

__all__ = ["PlacementResult", "place", "left_eigenvector", "match_poles"]


@dataclass(frozen=True)
class PlacementResult(ToDictMixin):
    """State feedback ``F`` (1 x n, ``u = -F x``) placing ``eig(A - B F)`` at ``requested``.

    ``achieved`` holds the eigenvalues of ``A - B F`` (computed in the scaled
    coordinates), ordered to match ``requested``; ``max_rel_error`` is
    ``max_i |achieved_i - requested_i| / max(|requested_i|, 1)``;
    ``backward_error`` is ``max_i sigma_min(Acl_s - requested_i I) / ||Acl_s||_2``
    with ``Acl_s`` the scaled closed loop: each requested pole is an exact
    eigenvalue of a matrix that close to it. (For a multiple pole the forward
    error is of the order of ``sqrt(backward error)``, intrinsically.)
    """

    F: np.ndarray
    requested: np.ndarray
    achieved: np.ndarray
    max_rel_error: float
    backward_error: float = float("nan")
    method: str = "hessenberg-ackermann"

    def plot(self, ax=None, *, discrete: bool = True):
        """Requested (o) and achieved (x) poles; returns the axes."""
        return pole_map(
            ax, self.achieved, discrete=discrete, requested=self.requested,
            title=f"placement, max rel. error {self.max_rel_error:.1e}",
        )


def match_poles(requested: np.ndarray, achieved: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Reorder ``achieved`` to best match ``requested``; return it and the per-pole relative errors."""
    requested = np.asarray(requested, dtype=complex)
    achieved = np.asarray(achieved, dtype=complex)
    cost = np.abs(requested[:, None] - achieved[None, :])
    r, c = linear_sum_assignment(cost)
    out = np.empty_like(achieved)
    out[r] = achieved[c]
    err = np.abs(out - requested) / np.maximum(np.abs(requested), 1.0)
    return out, err


def _check_poles(poles: Any, n: int) -> np.ndarray:
    try:
        p = np.asarray(poles, dtype=complex).ravel()
    except (TypeError, ValueError):
        raise InputError(f"poles must be a vector of numbers; got {poles!r}"[:200]) from None
    if p.size != n:
        raise DimensionError(f"poles has {p.size} entries; A is {n}x{n}, so {n} poles are needed")
    if not np.all(np.isfinite(p)):
        raise InputError("poles must be finite")
    # complex poles must come in conjugate pairs
    cplx = p[np.abs(p.imag) > 0]
    if cplx.size:
        used = np.zeros(cplx.size, bool)
        for i, z in enumerate(cplx):
            if used[i]:
                continue
            d = np.abs(cplx - np.conj(z))
            d[used] = np.inf
            d[i] = np.inf
            j = int(np.argmin(d))
            if not d[j] <= 1e-10 * max(1.0, abs(z)):
                raise InputError(
                    f"poles must be real or come in complex-conjugate pairs; {z:.6g} has no conjugate"
                )
            used[i] = used[j] = True
    return p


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


def place(A: Any, B: Any, poles: Any, *, tol: float = 1e-8) -> PlacementResult:
    """Single-input pole placement ``eig(A - B F) = poles``, verified.

    Exact power-of-two state and input scaling, a real shift, orthogonal
    reduction to controller-Hessenberg form and Ackermann's formula there
    (module docstring). If that misses, SciPy's ``place_poles`` on the same
    scaled data is tried, and the better gain kept.

    Parameters
    ----------
    A : (n, n) array_like
    B : (n, 1) array_like
    poles : (n,) array_like, real or complex-conjugate pairs
    tol : float
        Largest accepted ``|achieved - requested| / max(|requested|, 1)``
        (per pole). Multiple poles are intrinsically sensitive: a pole of
        multiplicity ``k`` is accepted at ``tol ** (1/k)`` (the achieved
        eigenvalues of a Jordan block scatter like the ``k``-th root of the
        round-off) *and* the mean of the cluster must match to ``tol``.

    Returns
    -------
    PlacementResult

    Raises
    ------
    InputError, DimensionError
        Wrong shapes, non-finite entries, B with more than one column, poles
        not closed under conjugation.
    PlacementError
        Uncontrollable pair or achieved poles off by more than ``tol``.
    """
    A, B = check_AB(A, B)
    n, m = B.shape
    if m != 1:
        raise DimensionError(f"place is single-input: B must have 1 column; got {n}x{m}")
    tol = as_scalar(tol, "tol")
    p = _check_poles(poles, n)
    p = np.where(np.abs(p.imag) <= 1e-14 * np.maximum(1, np.abs(p)), p.real + 0j, p)
    T = state_scaling(A, B)
    A_s = A * (1.0 / T)[:, None] * T[None, :]
    b_s = B / T[:, None]
    S = input_scaling(b_s)
    b_s = b_s * S[None, :]
    tolvec = _tolerances(p, tol)
    best = _evaluate("hessenberg-ackermann", A_s, b_s, _place_hessenberg(A_s, b_s, p), p, tolvec, None)
    if best[0] > 1:  # try SciPy's place_poles on the scaled data as well
        try:
            from scipy.signal import place_poles

            F_s = place_poles(A_s, b_s, p).gain_matrix
            best = _evaluate("scipy-place_poles(scaled)", A_s, b_s, F_s, p, tolvec, best)
        except (ValueError, np.linalg.LinAlgError):
            pass
    ratio, method, F_s, achieved, err = best
    F = S[:, None] * F_s / T[None, :]
    if ratio > 1:
        k = int(np.argmax(err / tolvec))
        raise PlacementError(
            f"pole placement missed: requested {p[k]:.10g}, achieved {achieved[k]:.10g} "
            f"(relative error {err[k]:.3g} > tolerance {tolvec[k]:.3g}); "
            "the pair (A, B) is too weakly controllable for these poles"
        )
    Acl = A_s - b_s @ F_s
    nA = max(np.linalg.norm(Acl, 2), np.finfo(float).tiny)
    bwd = max(float(np.linalg.svd(Acl - z * np.eye(n), compute_uv=False)[-1]) / nA for z in p)
    return PlacementResult(
        F=F,
        requested=p,
        achieved=achieved,
        max_rel_error=float(np.max(err)),
        backward_error=bwd,
        method=method,
    )


def _tolerances(p: np.ndarray, tol: float) -> np.ndarray:
    out = np.full(p.size, tol)
    for i, z in enumerate(p):
        k = int(np.sum(np.abs(p - z) <= 1e-6 * max(1.0, abs(z))))
        if k > 1:
            out[i] = tol ** (1.0 / k)
    return out


def _evaluate(method, A_s, b_s, F_s, p, tolvec, best):
    achieved, err = match_poles(p, np.linalg.eigvals(A_s - b_s @ F_s))
    # cluster means must match to the plain tolerance
    ratio = float(np.max(err / tolvec))
    for i, z in enumerate(p):
        cl = np.abs(p - z) <= 1e-6 * max(1.0, abs(z))
        if cl.sum() > 1:
            e = abs(np.mean(achieved[cl]) - np.mean(p[cl])) / max(1.0, abs(z))
            ratio = max(ratio, e / (tolvec[i] ** cl.sum()))
    cand = (ratio, method, F_s, achieved, err)
    if best is None or ratio < best[0]:
        return cand
    return best


def left_eigenvector(M: Any, lam: complex, *, B: Any | None = None, tol: float = 1e-8) -> np.ndarray:
    """Left eigenvector ``g`` (1-D) with ``g M = lam g``.

    Computed as the left singular vector of ``M_s - lam I`` for its smallest
    singular value, in exact power-of-two scaled coordinates
    (``M_s = T^-1 M T``, ``g = g_s T^-1``), which keeps the small entries
    accurate on badly scaled ``M`` (the thesis' ``null(M')'``, ERRATA).

    Convention: unit 2-norm; sign (real case) such that ``g @ B > 0`` when
    ``B`` (n-vector or n x 1) is given and ``g @ B != 0``, otherwise such
    that the entry of largest magnitude is positive. For complex ``lam`` the
    vector is complex and scaled so that its largest-magnitude entry is
    real positive.

    Raises
    ------
    DesignError
        If ``lam`` is not an eigenvalue of ``M``:
        ``sigma_min(M_s - lam I) > tol * max(||M_s||_2, |lam|, tiny)``.
    """
    M = as_square(M, "M")
    n = M.shape[0]
    try:
        lam = complex(lam)
    except (TypeError, ValueError):
        raise InputError(f"lam must be a number; got {lam!r}"[:200]) from None
    if not np.isfinite(lam):
        raise InputError(f"lam must be finite; got {lam}")
    b = None
    if B is not None:
        b = np.asarray(B, dtype=float)
        if b.ndim == 2 and b.shape[1] == 1:
            b = b[:, 0]
        if b.ndim != 1 or b.size != n:
            raise DimensionError(f"B must be an n-vector or n x 1 with n = {n}; got shape {np.shape(B)}")
    T = state_scaling(M)
    M_s = M * (1.0 / T)[:, None] * T[None, :]
    real = lam.imag == 0
    Z = M_s - (lam.real if real else lam) * np.eye(n)
    U, s, _ = np.linalg.svd(Z)
    scale = max(np.linalg.norm(M_s, 2), abs(lam), np.finfo(float).tiny)
    if s[-1] > tol * scale:
        lam_s = f"{lam.real:.10g}" if real else f"{lam:.10g}"
        raise DesignError(
            f"lam = {lam_s} is not an eigenvalue of M: sigma_min(M - lam I) / ||M|| = "
            f"{s[-1] / scale:.3g} > {tol:g} (eigenvalues: {np.array2string(np.linalg.eigvals(M), precision=6)})"
        )
    g_s = np.conj(U[:, -1])  # g_s (M_s - lam I) = s_min v'
    g = g_s / T
    g = g / np.linalg.norm(g)
    if real:
        g = np.real(g)
        sgn = 0.0
        if b is not None:
            sgn = float(np.sign(g @ b))
        if sgn == 0.0:
            sgn = float(np.sign(g[np.argmax(np.abs(g))]))
        return g * sgn
    k = int(np.argmax(np.abs(g)))
    g = g * (abs(g[k]) / g[k])
    g[k] = abs(g[k])  # exactly real positive
    return g
