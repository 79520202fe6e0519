"""Shared fixtures of the servo tests: a small resonant drive, DVSC and PID+notch controllers, a linear simulator.

The drive (tracks per ampere): rigid body ``g0 / s^2`` plus four modes between
2 and 25 kHz, sampled at ts = 25 us with an input delay of half a sample
(exact ZOH with delay, :func:`dvsc.lti.c2d_delay`). Everything is computed
here from these parameters; nothing is typed in from a result.
"""

from __future__ import annotations

import math

import numba
import numpy as np
import scipy.linalg

from dvsc.lti import c2d_delay, dlqe, dlqr, place

TS = 25e-6
G0 = 4e8  # tracks / (A s^2): |P| = 1 track/A near 3.2 kHz
MODES = ((3200.0, 0.02, 0.30), (7100.0, 0.015, -0.12), (12400.0, 0.01, 0.20), (23000.0, 0.01, 0.25))


def modal_plant(g0: float = G0, modes=MODES, ts: float = TS, delay: float = 0.5):
    """Discrete (A, B, C, D) of rigid body + modes (gain of mode i: kappa_i g0), input delay ``delay * ts``."""
    k = 1 + len(modes)
    A = np.zeros((2 * k, 2 * k))
    B = np.zeros((2 * k, 1))
    C = np.zeros((1, 2 * k))
    for i, (f, z, kap) in enumerate(((0.0, 0.0, 1.0),) + tuple(modes)):
        w = 2 * math.pi * f
        A[2 * i, 2 * i + 1] = 1.0
        A[2 * i + 1, 2 * i] = -w * w
        A[2 * i + 1, 2 * i + 1] = -2 * z * w
        B[2 * i + 1, 0] = kap * g0
        C[0, 2 * i] = 1.0
    Ad, Bd = c2d_delay(A, B, ts, delay * ts)
    Cd = np.hstack([C, np.zeros((1, 1))])
    return Ad, Bd, Cd, np.zeros((1, 1))


def dvsc_design(A, B, C, *, rho: float = 1e6, alpha: float = 0.5):
    """(G, alpha, F): the LQR poles for ``Q = rho C'C``, the one nearest 0 moved to ``alpha``, placed (Section 2.5).

    With G the left eigenvector of A - B F for alpha, G (A - B F) = alpha G, so
    G (A - alpha I) / (G B) = F: the hyperplane structure of eq. 4.2.
    """
    n = A.shape[0]
    Q = rho * C.T @ C
    Q[-1, -1] = 1e-3  # the delay state
    K = np.asarray(dlqr(A, B, Q, np.eye(1)).K, float).reshape(1, n)
    poles = np.linalg.eigvals(A - B @ K)
    poles[np.argmin(np.abs(poles))] = alpha
    F = np.asarray(place(A, B, poles).F, float).reshape(1, n)
    ev, W = scipy.linalg.eig(A - B @ F, left=True, right=False)
    j = int(np.argmin(np.abs(ev - alpha)))
    G = np.real(W[:, j].conj())
    return G / (G @ B[:, 0]), alpha, F


def kalman_gain(A, C, Gn, q, r, *, current: bool = False):
    """Prediction gain H = A M of dlqe(A, Gn, C, q, r), or the current-estimator gain M."""
    res = dlqe(A, Gn, C, np.atleast_2d(q), np.atleast_2d(r))
    return np.asarray(res.M if current else res.L, float)[:, 0]


@numba.njit(cache=True, nogil=True)
def _run(A, B, C, D, w, y):  # pragma: no cover - compiled
    n, N = A.shape[0], w.shape[0]
    x = np.zeros(n)
    xn = np.zeros(n)
    for k in range(N):
        for i in range(C.shape[0]):
            acc = 0.0
            for j in range(n):
                acc += C[i, j] * x[j]
            for j in range(w.shape[1]):
                acc += D[i, j] * w[k, j]
            y[k, i] = acc
        for i in range(n):
            acc = 0.0
            for j in range(n):
                acc += A[i, j] * x[j]
            for j in range(w.shape[1]):
                acc += B[i, j] * w[k, j]
            xn[i] = acc
        for i in range(n):
            x[i] = xn[i]


def simulate_lti(A, B, C, D, w):
    """y(k) = C x + D w, x(k+1) = A x + B w from x(0) = 0, step by step, for a long input ``w`` (N, m).

    A plain state recursion (compiled with numba so that 1e6 steps take about a second).
    """
    A, B, C, D, w = (np.ascontiguousarray(np.asarray(m, dtype=float)) for m in (A, B, C, D, w))
    y = np.empty((w.shape[0], C.shape[0]))
    _run(A, B, C, D, w, y)
    return y
