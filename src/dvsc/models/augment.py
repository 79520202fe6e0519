"""Augmented models used by the observers and the target-filter designs.

* :func:`augment_integrators`: free integrators at the plant input,
  eqs. (3.8, 3.9) (state ``[u_p; x]``).
* :func:`augment_bias`: bias estimator, eqs. (2.26, 2.27) (state ``[x; d]``,
  ``d(k+1) = d(k)``).
* :func:`augment_disturbance_state`: disturbance-state model,
  eqs. (2.31, 2.32) (state ``[x; x_ds]``, input ``[u; w_ds]``).

All three work on plain arrays (continuous or discrete data alike: they
only stack blocks). :func:`augment_integrators` is meant for continuous data
(``u_p' = u``); :func:`augment_bias` is written for discrete data
(``d(k+1) = d(k)``; for continuous data the constant bias has ``d' = 0``,
pass ``discrete=False``).
"""

from __future__ import annotations

from typing import Any

import numpy as np

from .._validate import as_matrix, check_AB, check_AC
from ..errors import DimensionError

__all__ = ["augment_integrators", "augment_bias", "augment_disturbance_state"]


def _abc(A: Any, B: Any, C: Any) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    A, B = check_AB(A, B)
    A, C = check_AC(A, C)
    return A, B, C


def augment_integrators(A: Any, B: Any, C: Any) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Augment each plant input with a free integrator.

    Implements eqs. (3.8, 3.9)::

        [u_p'; x'] = [[0, 0], [B, A]] [u_p; x] + [I; 0] u,   y = [0, C] [u_p; x]

    (listing B.1: ``Aaug = [zeros(m, n+m); B A]``, ``Baug = [eye(m); 0]``,
    ``Caug = [zeros(p, m) C]``).

    Parameters
    ----------
    A, B, C
        Plant matrices (n x n, n x m, p x n).

    Returns
    -------
    (Aa, Ba, Ca)
        (n+m) x (n+m), (n+m) x m, p x (n+m); the integrator states come first.

    Raises
    ------
    InputError, DimensionError
        Non-numeric matrices, or shapes that do not fit.

    Examples
    --------
    >>> Aa, Ba, Ca = augment_integrators([[0.0]], [[1.0]], [[1.0]])
    >>> Aa.tolist(), Ba.ravel().tolist(), Ca.tolist()
    ([[0.0, 0.0], [1.0, 0.0]], [1.0, 0.0], [[0.0, 1.0]])
    """
    A, B, C = _abc(A, B, C)
    n, m = B.shape
    p = C.shape[0]
    Aa = np.block([[np.zeros((m, m)), np.zeros((m, n))], [B, A]])
    Ba = np.vstack([np.eye(m), np.zeros((n, m))])
    Ca = np.hstack([np.zeros((p, m)), C])
    return Aa, Ba, Ca


def augment_bias(
    A: Any, B: Any, C: Any, *, discrete: bool = True
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Bias-estimator augmentation (input bias ``d`` with ``d(k+1) = d(k)``).

    Implements eqs. (2.26, 2.27)::

        [x(k+1); d(k+1)] = [[A, B], [0, I]] [x; d] + [B; 0] u,   y = [C, 0] [x; d]

    (listing A.1: ``Aaug = [A B; zeros(1, 4) 1]``, ``Baug = [B; 0]``,
    ``Caug = [C 0]``). With several inputs there is one bias per input.

    Parameters
    ----------
    A, B, C
        Plant matrices (n x n, n x m, p x n).
    discrete
        ``True`` (default): the bias block is ``I`` (``d(k+1) = d(k)``).
        ``False``: continuous data, the bias block is ``0`` (``d' = 0``).

    Returns
    -------
    (Aa, Ba, Ca)
        (n+m) x (n+m), (n+m) x m, p x (n+m); the bias states come last.

    Raises
    ------
    InputError, DimensionError
        Non-numeric matrices, or shapes that do not fit.

    Examples
    --------
    >>> Aa, Ba, Ca = augment_bias([[1.0]], [[0.5]], [[1.0]])
    >>> Aa.tolist(), Ca.tolist()
    ([[1.0, 0.5], [0.0, 1.0]], [[1.0, 0.0]])
    """
    A, B, C = _abc(A, B, C)
    n, m = B.shape
    p = C.shape[0]
    Aa = np.block([[A, B], [np.zeros((m, n)), np.eye(m) if discrete else np.zeros((m, m))]])
    Ba = np.vstack([B, np.zeros((m, m))])
    Ca = np.hstack([C, np.zeros((p, m))])
    return Aa, Ba, Ca


def augment_disturbance_state(
    A: Any, B: Any, C: Any, Ads: Any, Bds: Any, Cds: Any, Dds: Any = None
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Disturbance-state augmentation with a shaping-filter disturbance model.

    Implements eqs. (2.29-2.32): the input disturbance ``d = Cds x_ds + Dds w``
    with ``x_ds(k+1) = Ads x_ds + Bds w`` enters at the plant input
    (``x(k+1) = A x + B (u + d)``), giving::

        [x; x_ds](k+1) = [[A, B Cds], [0, Ads]] [x; x_ds] + [[B, B Dds], [0, Bds]] [u; w]
        y = [C, 0] [x; x_ds]

    Parameters
    ----------
    A, B, C
        Plant (n x n, n x m, p x n).
    Ads, Bds, Cds, Dds
        Disturbance model (q x q, q x r, m x q, m x r). ``Dds`` defaults to
        zeros (the thesis has ``D_ds = 0``).

    Returns
    -------
    (Aa, Ba, Ca)
        ``Aa`` is (n+q) x (n+q), ``Ca`` is p x (n+q), and ``Ba`` is
        (n+q) x (m+r) with its columns ordered ``[u (m columns), w_ds
        (r columns)]``: ``Ba[:, :m]`` is the control input matrix and
        ``Ba[:, m:]`` the noise (process-noise) input matrix, as in
        eq. (2.31) and listing A.1 (``Baug = [B B*Dd; zeros(4,1) Bd]``; the
        listing prints ``zeros(4,1)`` for ``Bd``, which we take to be a typo
        since eq. 2.31 has ``B_ds`` there).

    Raises
    ------
    InputError, DimensionError
        Non-numeric matrices, or shapes that do not fit.

    Examples
    --------
    >>> Aa, Ba, Ca = augment_disturbance_state([[1.0]], [[1.0]], [[1.0]], [[0.5]], [[1.0]], [[2.0]])
    >>> Aa.shape, Ba.shape
    ((2, 2), (2, 2))
    """
    A, B, C = _abc(A, B, C)
    n, m = B.shape
    p = C.shape[0]
    Ads = as_matrix(Ads, "Ads", square=True)
    q = Ads.shape[0]
    Bds = as_matrix(Bds, "Bds")
    if Bds.shape[0] != q:
        if Bds.shape == (1, q):
            Bds = Bds.T
        else:
            raise DimensionError(f"Bds has {Bds.shape[0]} rows; Ads is {q}x{q}, so Bds needs {q} rows")
    r = Bds.shape[1]
    Cds = as_matrix(Cds, "Cds")
    if Cds.shape != (m, q):
        raise DimensionError(
            f"Cds must be {m}x{q} (one row per plant input, one column per disturbance state); "
            f"got {Cds.shape[0]}x{Cds.shape[1]}"
        )
    if Dds is None:
        Dds = np.zeros((m, r))
    Dds = as_matrix(Dds, "Dds")
    if Dds.shape != (m, r):
        raise DimensionError(f"Dds must be {m}x{r}; got {Dds.shape[0]}x{Dds.shape[1]}")
    Aa = np.block([[A, B @ Cds], [np.zeros((q, n)), Ads]])
    Ba = np.block([[B, B @ Dds], [np.zeros((q, m)), Bds]])
    Ca = np.hstack([C, np.zeros((p, q))])
    return Aa, Ba, Ca
