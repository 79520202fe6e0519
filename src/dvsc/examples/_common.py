"""Helpers shared by the loop-recovery examples (Example 3.1, Chapter 5)."""

from __future__ import annotations

import numpy as np

__all__ = ["sigma_gap_db"]


def sigma_gap_db(omega, sigma_target, sigma_loop, w_max: float) -> float:
    """How far apart two singular-value plots are below ``w_max``, as a reader of the dB plot sees it.

    ``max over omega <= w_max and over i of |20 log10 sigma_i(loop) - 20 log10 sigma_i(target)|``.

    Parameters
    ----------
    omega
        Frequency grid (rad/s).
    sigma_target, sigma_loop
        Singular values on the grid (one row per frequency).
    w_max
        Upper end of the band (rad/s).

    Returns
    -------
    float
        dB.

    Raises
    ------
    ValueError
        If no grid point lies at or below ``w_max``.

    Examples
    --------
    >>> w = np.array([1.0, 10.0, 100.0])
    >>> sigma_gap_db(w, np.array([10.0, 1.0, 0.1]), np.array([10.0, 2.0, 1.0]), 10.0)
    6.020599913279624
    """
    m = np.asarray(omega) <= w_max
    with np.errstate(divide="ignore"):
        st, sl = np.asarray(sigma_target)[m], np.asarray(sigma_loop)[m]
        return float(np.max(np.abs(20 * np.log10(sl) - 20 * np.log10(st))))
