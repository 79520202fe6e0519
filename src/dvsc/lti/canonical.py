"""MATLAB's controller-canonical ``tf2ss`` (thesis eqs. 2.52-2.54)."""

from __future__ import annotations

from typing import Any

import numpy as np

from .._validate import as_vector, reject_text
from ..errors import DimensionError, InputError
from ._common import check_finite

__all__ = ["tf2ss"]


def _coefficients(x: Any, name: str) -> np.ndarray:
    """A polynomial as a 1-D coefficient vector: a list or a single row, never a column or a matrix."""
    reject_text(x, name, "a numeric vector")
    try:
        arr = np.asarray(x)
    except (TypeError, ValueError):  # ragged lists: as_vector words the error
        return as_vector(x, name)
    shape = arr.shape
    if len(shape) > 2 or (len(shape) == 2 and shape[0] != 1):
        raise DimensionError(
            f"{name} must be one polynomial (a list or a single row of coefficients); got shape {shape}: "
            "tf2ss is single-input single-output (a column would be read as several outputs)"
        )
    if np.iscomplexobj(arr) and np.any(np.imag(arr) != 0):
        # (checked here: dvsc._validate.as_vector reports this case as "not a numeric vector")
        raise InputError(f"{name} must be real; got complex coefficients")
    return as_vector(x, name)


def tf2ss(num: Any, den: Any) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """Controller canonical realisation of a SISO transfer function, as MATLAB's ``tf2ss``.

    Implements eqs. (2.52)-(2.55): with ``den`` made monic,
    ``A = [-den(2:end); eye(n-1, n)]``, ``B = e1``, ``C = num`` padded on the
    left to ``n + 1`` coefficients, minus ``D`` times the denominator, and
    ``D`` the direct feedthrough (non-zero only when ``num`` and ``den`` have
    the same degree).

    Parameters
    ----------
    num, den : array_like
        Polynomial coefficients, highest power first. Leading zeros of
        ``den`` are dropped; ``num`` may have leading zeros.

    Returns
    -------
    A : (n, n) ndarray
    B : (n, 1) ndarray
    C : (1, n) ndarray
    D : (1, 1) ndarray

    Raises
    ------
    InputError
        Text, complex or non-finite coefficients; ``den`` zero; ``num`` of
        higher degree than ``den`` (improper).
    DimensionError
        ``num`` or ``den`` given as a column or a matrix (several outputs):
        this ``tf2ss`` is single-input single-output.
    NumericalError
        Normalising by a tiny leading coefficient of ``den`` overflowed.

    Examples
    --------
    >>> A, B, C, D = tf2ss([1.0, 2.0], [1.0, 3.0, 2.0])
    >>> A
    array([[-3., -2.],
           [ 1.,  0.]])
    >>> C, D
    (array([[1., 2.]]), array([[0.]]))
    """
    num = _coefficients(num, "num")
    den = _coefficients(den, "den")
    nz = np.flatnonzero(den)
    if nz.size == 0:
        raise InputError("den must have a non-zero coefficient; got all zeros")
    den = den[nz[0]:]
    nzn = np.flatnonzero(num)
    num = num[nzn[0]:] if nzn.size else np.zeros(1)
    n = den.size - 1
    if num.size > den.size:
        raise InputError(
            f"num has degree {num.size - 1} but den has degree {n}; tf2ss needs a proper "
            "transfer function (deg num <= deg den)"
        )
    lead = den[0]
    with np.errstate(over="ignore", invalid="ignore"):  # an overflow is reported below
        den = den / lead
        num = num / lead
    num = np.concatenate([np.zeros(den.size - num.size), num])
    D = np.array([[num[0]]])
    if n == 0:
        check_finite("tf2ss: the static gain", D)
        return np.zeros((0, 0)), np.zeros((0, 1)), np.zeros((1, 0)), D
    A = np.zeros((n, n))
    A[0, :] = -den[1:] + 0.0  # "+ 0.0" turns -0.0 into 0.0
    A[1:, :-1] = np.eye(n - 1)
    B = np.zeros((n, 1))
    B[0, 0] = 1.0
    with np.errstate(over="ignore", invalid="ignore"):  # reported just below
        C = (num[1:] - num[0] * den[1:]).reshape(1, n)
    check_finite("tf2ss: the realisation (normalising by the leading coefficient of den overflowed)", A, C, D)
    return A, B, C, D
