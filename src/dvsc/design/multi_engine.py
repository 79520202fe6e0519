"""The numerical core of :mod:`dvsc.design.multi_weight`: the dual Newton iteration and the face polish.

:func:`dual_newton` finds the root of ``r(lam) = <W_k, Proj_PSD(Xh - sum lam_l W_l)> - c_k`` for the
rank-2 constraint matrices ``W_k = sym(a_k b_k')`` (semismooth Newton on the convex dual with an Armijo
line search on the dual, or on ``||r||`` where the dual is flat to rounding); :func:`face_polish`
restores every constraint to rounding inside the active face of the PSD cone in the plant's scaled
coordinates. :mod:`dvsc.design.multi_weight` has the derivation.
"""

from __future__ import annotations

import math

from typing import Any

import numpy as np

from .._tol import EPS, TINY
from ..errors import InfeasibleError

__all__ = ["dual_newton", "face_polish", "residual", "loewner", "MULTIPLIER_MAX"]

#: a multiplier beyond this (normalised problem) means the constraints are met only asymptotically
MULTIPLIER_MAX = 1e30
#: the dual of the normalised problem (``||Xh|| <= 1``, ``|c| <= 1``) is bounded below by ``1/2 - p*``
#: (``p* = ||X - Xh||^2 / 2`` at the optimum); a dual below ``-1e20`` means no feasible ``Q`` nearer than
#: ~1e10 times the data's size, which no design can use
DUAL_UNBOUNDED = 1e20
#: rounding level of the dual residual in units of ``n eps (sum |d| + |c|)`` (as :mod:`dvsc.design.engine`)
_DUAL_ULPS = 16.0
#: Armijo constant and the smallest step of the line search
_ARMIJO = 1e-4
_STEP_MIN = 2.0**-40
#: Levenberg regularisation of the generalized Hessian, relative to its trace (keeps the step defined
#: where few eigenvalues of ``Xd - sum lam W`` are positive)
_REG_REL = 1e-12
#: the iteration stops when, for ``_STALL_STEPS`` steps, the dual has not decreased by more than
#: ``_H_ULPS`` ulps and the residual has not fallen below this fraction of its best: nearly dependent
#: constraints stall it a few orders above rounding, and the exact face polish (which solves the
#: constraints in scaled coordinates) finishes from there
_STALL_FACTOR = 0.5
_STALL_STEPS = 3
_H_ULPS = 64.0
#: the polished face matrix may have eigenvalues this many ``r eps max(E)`` below zero (the face holds
#: rounding-level eigenvalues of the dual solution, which an exact step moves by as much)
_FACE_ULPS = 16.0
#: exact polish steps inside the active face (linear constraints: one suffices, a second absorbs rounding)
_POLISH_STEPS = 2
#: eigenvalue ties in the Loewner matrix within this many ``n eps max|d|`` take the one-sided value 1/2
_TIE_ULPS = 1.0


def loewner(d: np.ndarray) -> np.ndarray:
    """Divided differences of ``max(., 0)`` at the eigenvalues ``d``."""
    pos = d > 0
    n = d.size
    Om = np.zeros((n, n))
    Om[np.ix_(pos, pos)] = 1.0
    if pos.any() and (~pos).any():
        dp, dn = d[pos][:, None], d[~pos][None, :]
        den = dp - dn
        noise = _TIE_ULPS * n * EPS * max(abs(d).max(), TINY)
        blk = np.where(den > noise, dp / np.where(den > noise, den, 1.0), 0.5)
        Om[np.ix_(pos, ~pos)] = blk
        Om[np.ix_(~pos, pos)] = blk.T
    return Om


def dual_newton(Xh: np.ndarray, a: np.ndarray, b: np.ndarray, ch: np.ndarray, lam: np.ndarray,
                 maxiter: int) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray, int]:
    """Root of ``r(lam) = <W_k, Proj(Xh - sum lam W)> - ch``, ``W_k = sym(a_k b_k')`` (module docstring)."""
    n = Xh.shape[0]

    def at(lam_):
        Y = Xh - 0.5 * ((a * lam_) @ b.T + (b * lam_) @ a.T)
        d, V = np.linalg.eigh(0.5 * (Y + Y.T))
        P = d > 0
        Xa = (V[:, P] * d[P]) @ (V[:, P].T @ a)
        r = np.einsum("ik,ik->k", b, Xa) - ch
        h = 0.5 * float(d[P] @ d[P]) + float(lam_ @ ch)
        return d, V, r, h

    d, V, r, h = at(lam)
    it, best, stalled, h_prev = 0, math.inf, 0, math.inf
    for it in range(1, maxiter + 1):
        tol = _DUAL_ULPS * n * EPS * (float(np.abs(d).sum()) + np.abs(ch))
        if np.all(np.abs(r) <= tol):
            break
        size = float(np.max(np.abs(r) / tol))
        flat = it > 1 and h_prev - h <= _H_ULPS * EPS * max(abs(h), 1.0)
        stalled = stalled + 1 if (size > _STALL_FACTOR * best and flat) else 0
        best = min(best, size)
        if stalled >= _STALL_STEPS:  # rounding level of a (nearly) singular Hessian: the face polish finishes
            break
        h_prev = h
        Om = loewner(d)
        At, Bt = V.T @ a, V.T @ b
        Wt = 0.5 * (np.einsum("ik,jk->kij", At, Bt) + np.einsum("ik,jk->kij", Bt, At))
        J = np.einsum("kij,lij->kl", Wt * Om, Wt)
        tr = float(np.trace(J))
        step = np.linalg.solve(J + max(_REG_REL * tr, TINY) * np.eye(J.shape[0]), r) if tr > 0 else r.copy()
        slope = -float(r @ step)
        rn = float(np.linalg.norm(r))
        t = 1.0
        while True:
            lam_t = lam + t * step
            d_t, V_t, r_t, h_t = at(lam_t)
            # the dual decreases (Armijo), or, where h is flat to rounding (a small c against a large Xd),
            # the residual does
            if h_t <= h + _ARMIJO * t * slope or float(np.linalg.norm(r_t)) <= (1.0 - _ARMIJO * t) * rn \
                    or t <= _STEP_MIN:
                break
            t *= 0.5
        if t <= _STEP_MIN and h_t > h and float(np.linalg.norm(r_t)) >= rn:  # no progress at rounding level
            break
        lam, d, V, r, h = lam_t, d_t, V_t, r_t, h_t
        if not np.all(np.abs(lam) <= MULTIPLIER_MAX) or h < -DUAL_UNBOUNDED:
            raise InfeasibleError(
                "no positive semidefinite Q within ~1e10 times the size of Qd (in the metric) satisfies the "
                "eigenvalue constraints (the dual multipliers run away): no usable LQR weight Q >= 0 puts these "
                "alphas in the closed loop with these directions")
    return lam, d, V, r, it


def face_polish(plant: Any, Vp: np.ndarray, E: np.ndarray, v: np.ndarray, w: np.ndarray, c: np.ndarray,
                 psd: bool) -> np.ndarray:
    """``Q_s = Zb E Zb'`` with ``E`` moved by exact steps until ``w_k' Q_s v_k = c_k`` to rounding."""
    Zb = plant.L_inv.T @ Vp
    av, bw = Zb.T @ v, Zb.T @ w
    for _ in range(_POLISH_STEPS):
        delta = np.einsum("ik,ij,jk->k", bw, E, av) - c
        mag = np.abs(c) + np.einsum("ik,ij,jk->k", abs(bw), abs(E), abs(av))
        if np.all(np.abs(delta) <= 4 * EPS * mag):
            break
        Ms = 0.5 * (np.einsum("ik,jk->kij", av, bw) + np.einsum("ik,jk->kij", bw, av))
        Gm = np.einsum("ik,lij,jk->kl", bw, Ms, av)
        mu = np.linalg.lstsq(Gm, delta, rcond=None)[0]
        E_new = E - np.einsum("k,kij->ij", mu, Ms)
        E_new = 0.5 * (E_new + E_new.T)
        if psd:
            e = np.linalg.eigvalsh(E_new)
            if e.size and e[0] < -_FACE_ULPS * e.size * EPS * max(e[-1], TINY):
                break  # the step would leave the face: keep the last PSD solution
        E = E_new
    Q_s = Zb @ E @ Zb.T
    return 0.5 * (Q_s + Q_s.T)


def residual(Q_s: np.ndarray, v: np.ndarray, w: np.ndarray, c: np.ndarray) -> float:
    val = np.einsum("ik,ij,jk->k", w, Q_s, v) - c
    mag = np.abs(c) + np.einsum("ik,ij,jk->k", abs(w), abs(Q_s), abs(v))
    return float(np.max(np.abs(val) / np.maximum(mag, TINY)))
