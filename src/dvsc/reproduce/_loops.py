"""Small shared helpers for the loop-recovery examples (Example 3.1, Chapter 5)."""

from __future__ import annotations

import numpy as np


def sigma_gap_db(omega: np.ndarray, sigma_target: np.ndarray, sigma_loop: np.ndarray, w_max: float) -> float:
    """max over omega <= w_max and over the singular values of
    |20 log10 sigma_i(loop) - 20 log10 sigma_i(target)| (dB): how far apart
    the curves of a recovery figure are, as a reader of the dB plot sees it."""
    m = np.asarray(omega) <= w_max
    st = np.asarray(sigma_target)[m]
    sl = np.asarray(sigma_loop)[m]
    with np.errstate(divide="ignore"):
        return float(np.max(np.abs(20 * np.log10(sl) - 20 * np.log10(st))))


def sigma_curve(omega, sigma, label, *, w_max=None, **style) -> dict:
    """A curve dict for :func:`dvsc.report.plots.sigma_plot`, cut at ``w_max`` (Nyquist)."""
    omega = np.asarray(omega)
    sigma = np.asarray(sigma)
    if w_max is not None:
        m = omega <= w_max * (1 + 1e-12)
        omega, sigma = omega[m], sigma[m]
    return {"omega": omega, "sv": sigma, "label": label, **style}


RHO_STYLES = ("--", "-.", ":", (0, (5, 1, 1, 1, 1, 1)))
