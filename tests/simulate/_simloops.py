"""Small loops for the simulate tests, designed with SciPy only (independent of dvsc.lti)."""

from __future__ import annotations

import numpy as np
import scipy.linalg as sla
import scipy.signal as ss

from dvsc.simulate import DvscController, Observer

TS = 0.01


def place(A, B, poles) -> np.ndarray:
    """State feedback ``F`` with ``eig(A - B F) = poles`` (scipy.signal.place_poles)."""
    return ss.place_poles(np.asarray(A, float), np.asarray(B, float), poles).gain_matrix


def left_eigenvector(M, lam, B) -> np.ndarray:
    """Real left eigenvector of ``M`` at the real eigenvalue ``lam``, signed so that ``G B > 0``."""
    w, vl = sla.eig(np.asarray(M, float), left=True, right=False)
    i = int(np.argmin(np.abs(w - lam)))
    g = np.real(vl[:, i])
    g = g / np.linalg.norm(g)
    return g if float(g @ np.ravel(B)) > 0 else -g


def toy(alpha=0.5):
    """Discrete double integrator (ts = 0.01) with a placement hyperplane (Example 2.1 style) and observer gain."""
    A = np.array([[1.0, TS], [0.0, 1.0]])
    B = np.array([[TS**2 / 2], [TS]])
    C = np.array([[1.0, 0.0]])
    F = place(A, B, [alpha, 0.8])
    G = left_eigenvector(A - B @ F, alpha, B)
    phi = 0.05
    K = phi * (1 - alpha)
    H = place(A.T, C.T, [0.6, 0.65]).T
    return A, B, C, G, K, phi, H


def toy_loop(alpha=0.5, observer="plant"):
    """``(plant tuple, observer, controller)`` of :func:`toy`."""
    A, B, C, G, K, phi, H = toy(alpha)
    ctl = DvscController(A, B, G, K, phi)
    obs = bias_observer(A, B, C) if observer == "bias" else Observer.plant(A, B, C, H)
    return (A, B, C), obs, ctl


def bias_observer(A, B, C, poles=(0.5, 0.55, 0.6)):
    """Bias estimator (eqs. 2.26-2.28) with the observer poles placed."""
    n = A.shape[0]
    Aa = np.block([[A, B], [np.zeros((1, n)), np.ones((1, 1))]])
    Ca = np.hstack([C, [[0.0]]])
    H = place(Aa.T, Ca.T, list(poles)).T
    return Observer.bias(A, B, C, H)


def close(a, b, rtol=1e-12) -> bool:
    """``max |a - b| <= rtol * max |a|`` (relative to the series' largest value)."""
    a, b = np.asarray(a, float), np.asarray(b, float)
    if a.shape != b.shape:
        return False
    scale = max(float(np.max(np.abs(a))) if a.size else 0.0, 1e-300)
    return bool(np.max(np.abs(a - b)) <= rtol * scale) if a.size else True


def worst(a, b) -> float:
    """The relative difference :func:`close` compares."""
    a, b = np.asarray(a, float), np.asarray(b, float)
    return float(np.max(np.abs(a - b)) / max(float(np.max(np.abs(a))), 1e-300))
