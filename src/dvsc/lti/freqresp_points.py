"""Argument checks and evaluation points of :mod:`dvsc.lti.freqresp`."""

from __future__ import annotations

from typing import Any

import numpy as np

from .._validate import as_positive, reject_text
from ..errors import DimensionError, InputError

__all__ = ["as_omega", "as_dt", "check_systems", "evaluation_points", "shifted_points"]


# --------------------------------------------------------------------------
# argument checks
# --------------------------------------------------------------------------


def as_omega(omega: Any, name: str = "omega") -> np.ndarray:
    """A non-empty 1-D array of finite frequencies >= 0 in rad/s.

    Parameters
    ----------
    omega : array_like
        Frequencies (a scalar becomes one frequency).
    name : str
        Name used in error messages.

    Returns
    -------
    numpy.ndarray

    Raises
    ------
    InputError
        Text, non-numeric, empty, non-finite or negative entries.

    Examples
    --------
    >>> as_omega([1, 10])
    array([ 1., 10.])
    """
    reject_text(omega, name, "an array of frequencies in rad/s")
    try:
        w = np.asarray(omega, dtype=float)
    except (TypeError, ValueError):
        raise InputError(f"{name} must be a 1-D array of frequencies in rad/s; got {omega!r:.80}") from None
    if w.ndim == 0:
        w = w.reshape(1)
    if w.ndim != 1 or w.size == 0:
        raise InputError(f"{name} must be a non-empty 1-D array of frequencies; got shape {w.shape}")
    if not np.all(np.isfinite(w)):
        raise InputError(f"{name} must be finite; entry {int(np.argmin(np.isfinite(w)))} is not")
    if np.any(w < 0):
        raise InputError(f"{name} must be >= 0 rad/s; got min {w.min()}")
    return w


def as_dt(dt: Any) -> float | None:
    """``None`` (continuous; also ``0`` or ``False`` as python-control writes it) or a sample time > 0.

    Parameters
    ----------
    dt : float, None, 0 or False

    Returns
    -------
    float or None

    Raises
    ------
    InputError
        ``dt=True`` (unspecified), text, a non-positive or non-finite value.

    Examples
    --------
    >>> as_dt(0), as_dt(1e-4)
    (None, 0.0001)
    """
    if dt is None or dt is False or (not isinstance(dt, (bool, str, bytes)) and np.ndim(dt) == 0 and dt == 0):
        return None
    if dt is True:
        raise InputError("dt=True (unspecified sampling time) is not allowed; give dt in seconds")
    return as_positive(dt, "dt")


def _stack(x: Any, name: str) -> np.ndarray:
    reject_text(x, name, "a numeric array")
    try:
        a = np.asarray(x)
    except (TypeError, ValueError):
        raise InputError(f"{name} must be a numeric array; got {type(x).__name__}") from None
    if a.dtype == object or not np.issubdtype(a.dtype, np.number):
        raise InputError(f"{name} must be a numeric array; got dtype {a.dtype}")
    if a.ndim == 0:
        a = a.reshape(1, 1)
    elif a.ndim == 1:
        a = a.reshape(1, -1)
    if not np.all(np.isfinite(a)):
        raise InputError(f"{name} must be finite")
    return a.astype(complex if np.iscomplexobj(a) else float)


def check_systems(A: Any, B: Any, C: Any, D: Any | None) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """Stacks ``A (..., n, n)``, ``B (..., n, m)``, ``C (..., p, n)``, ``D (..., p, m)`` (``None``: zero).

    Parameters
    ----------
    A, B, C, D : array_like

    Returns
    -------
    (A, B, C, D) : tuple of ndarray
        Float (or complex) arrays, ``D`` filled in.

    Raises
    ------
    InputError
        Text, non-numeric or non-finite entries.
    DimensionError
        Shapes that do not fit.

    Examples
    --------
    >>> A, B, C, D = check_systems([[0.5]], [[1.0]], [[2.0]], None)
    >>> D
    array([[0.]])
    """
    A, B, C = _stack(A, "A"), _stack(B, "B"), _stack(C, "C")
    n = A.shape[-1]
    if A.shape[-2] != n:
        raise DimensionError(f"A must be square in its last two dimensions; got shape {A.shape}")
    if B.shape[-2] != n:
        raise DimensionError(f"B has {B.shape[-2]} rows; A is {n}x{n}, so B needs {n} rows")
    if C.shape[-1] != n:
        raise DimensionError(f"C has {C.shape[-1]} columns; A is {n}x{n}, so C needs {n} columns")
    p, m = C.shape[-2], B.shape[-1]
    D = np.zeros((p, m)) if D is None else _stack(D, "D")
    if D.shape[-2:] != (p, m):
        raise DimensionError(f"D must be {p}x{m} (outputs x inputs); got {D.shape[-2]}x{D.shape[-1]}")
    return A, B, C, D


# --------------------------------------------------------------------------
# evaluation points
# --------------------------------------------------------------------------


def evaluation_points(omega: Any, *, dt: float | None = None) -> np.ndarray:
    """``j w`` (continuous, ``dt=None``) or ``exp(j w dt)`` (discrete).

    Parameters
    ----------
    omega : array_like
        Frequencies (rad/s).
    dt : float, optional
        Sample time (s).

    Returns
    -------
    numpy.ndarray
        Complex points.

    Raises
    ------
    InputError
        Bad frequencies or ``dt``.

    Examples
    --------
    >>> evaluation_points([0.0, np.pi], dt=1.0).round(12)
    array([ 1.+0.j, -1.+0.j])
    """
    w = as_omega(omega)
    dt = as_dt(dt)
    return 1j * w if dt is None else np.exp(1j * w * dt)


def shifted_points(omega: Any, *, dt: float | None = None) -> np.ndarray:
    """The points the solver uses: ``j w`` (continuous) or ``z - 1 = expm1(j w dt)`` (discrete).

    ``expm1(j x) = -2 sin^2(x/2) + j sin(x)`` has full relative accuracy for
    small ``x``, where ``exp(j x) - 1`` would keep only ``eps / x`` of it.

    Parameters
    ----------
    omega : array_like
        Frequencies (rad/s).
    dt : float, optional
        Sample time (s).

    Returns
    -------
    numpy.ndarray
        Complex points.

    Raises
    ------
    InputError
        Bad frequencies or ``dt``.

    Examples
    --------
    >>> shifted_points([1e-3], dt=1e-4)
    array([-5.e-15+1.e-07j])
    """
    w = as_omega(omega)
    dt = as_dt(dt)
    if dt is None:
        return 1j * w
    x = w * dt
    return -2.0 * np.sin(0.5 * x) ** 2 + 1j * np.sin(x)
