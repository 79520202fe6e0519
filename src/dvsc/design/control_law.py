"""Sliding-mode control laws: continuous (Section 2.1) and discrete (eq. 2.33).

All laws are plain functions of numpy arrays, vectorised over a leading batch
axis: a state argument of shape ``(n,)`` gives a float, one of shape
``(N, n)`` gives an ``(N,)`` array. They are the reference implementations;
the simulation kernels (``dvsc.simulate``) compile their own copies and are
tested against these.

Sign conventions follow the thesis: the continuous laws use
``S = G (x - x_d)`` (eq. 2.14), the discrete law ``S_hat = G (x_d - x_hat)``
(Section 2.3.3). ``sat`` is eq. (2.11)/(2.34) with the third case read as
``S < -phi`` (ERRATA.md).
"""

from __future__ import annotations

from typing import Any, Literal

import numpy as np

from .._validate import as_positive, as_scalar, as_vector, check_AB
from ..errors import DimensionError, InputError

__all__ = [
    "sat",
    "sgn",
    "sliding_function",
    "dvsc_law",
    "dvsc_law_terms",
    "equivalent_feedback",
    "sliding_matrix",
    "vsc_law_sgn",
    "vsc_law_sat",
    "obvsc_law",
]

Switching = Literal["sat", "sgn"]


def sat(x: Any) -> np.ndarray | float:
    """Saturation ``sat(x) = x`` for ``|x| <= 1``, else ``sign(x)`` (eqs. 2.11, 2.34 with ``x = S/phi``).

    ERRATA: the printed third case ``-1, S < phi`` means ``S < -phi``.
    """
    out = np.clip(np.asarray(x, dtype=float), -1.0, 1.0)
    return float(out) if out.ndim == 0 else out


def sgn(x: Any) -> np.ndarray | float:
    """Signum (eq. 2.3): +1 for x > 0, -1 for x < 0, and 0 at exactly 0."""
    out = np.sign(np.asarray(x, dtype=float))
    return float(out) if out.ndim == 0 else out


def _switch(S: np.ndarray, phi: float, switching: str) -> np.ndarray:
    if switching == "sat":
        return np.clip(S / phi, -1.0, 1.0)
    if switching == "sgn":
        return np.sign(S)
    raise InputError(f"switching must be 'sat' or 'sgn'; got {switching!r}")


def _row(G: Any, n: int, name: str = "G") -> np.ndarray:
    g = as_vector(G, name)
    if g.size != n:
        raise DimensionError(f"{name} must have {n} entries (one per state); got {g.size}")
    return g


def _states(x: Any, n: int, name: str) -> np.ndarray:
    a = np.asarray(x, dtype=float)
    if a.ndim == 0 or a.shape[-1] != n:
        raise DimensionError(f"{name} must have shape (n,) or (N, n) with n = {n}; got shape {a.shape}")
    if a.ndim > 2:
        raise DimensionError(f"{name} must be 1-D or 2-D; got shape {a.shape}")
    return a


def _out(v: np.ndarray) -> np.ndarray | float:
    return float(v) if np.ndim(v) == 0 else v


def _gb(G: np.ndarray, B: np.ndarray) -> float:
    gb = float(G @ B[:, 0])
    if not np.isfinite(gb) or abs(gb) <= 1e-13 * float(np.abs(G) @ np.abs(B[:, 0])):
        raise InputError(
            f"G B must be nonzero (the laws divide by it); got G B = {gb:.3g}, which is zero to "
            f"rounding relative to |G| |B| = {float(np.abs(G) @ np.abs(B[:, 0])):.3g}"
        )
    return gb


def sliding_function(x: Any, G: Any, *, x_d: Any | None = None, form: Literal["discrete", "continuous"] = "discrete"):
    """Sliding function: ``G (x_d - x)`` (discrete, Section 2.3.3) or ``G (x - x_d)`` (continuous, eq. 2.14)."""
    x = np.asarray(x, dtype=float)
    g = _row(G, x.shape[-1])
    xd = np.zeros_like(x) if x_d is None else np.asarray(x_d, dtype=float)
    if form == "discrete":
        return _out((xd - x) @ g)
    if form == "continuous":
        return _out((x - xd) @ g)
    raise InputError(f"form must be 'discrete' or 'continuous'; got {form!r}")


def dvsc_law_terms(A: Any, B: Any, G: Any) -> tuple[np.ndarray, np.ndarray, float]:
    """Precomputed rows of eq. (2.33): ``(G (I - A), G, G B)``, for tight loops."""
    A, B = check_AB(A, B)
    if B.shape[1] != 1:
        raise DimensionError(f"B must be a single column (single-input DVSC); got {B.shape[1]} columns")
    n = A.shape[0]
    g = _row(G, n)
    return g - g @ A, g, _gb(g, B)


def dvsc_law(
    x_hat: Any,
    x_d: Any,
    x_d_next: Any,
    *,
    A: Any,
    B: Any,
    G: Any,
    K: float,
    phi: float,
    switching: Switching = "sat",
) -> np.ndarray | float:
    """Discrete VSC control effort ``u_c`` (eq. 2.33).

    Implements::

        u_c = (1/GB) [ G (I - A) x_hat + G (x_d(k+1) - x_d(k)) + K sat(S_hat / phi) ],
        S_hat = G (x_d(k) - x_hat(k))

    (eqs. 2.33-2.36), with ``switching="sgn"`` replacing ``sat(S/phi)`` by
    ``sgn(S)``. The total input is ``u = u_c - u_d`` with ``u_d`` the
    disturbance estimate (Section 2.3.3); that subtraction is the caller's.

    Inside the boundary layer (``|S_hat| <= phi``) with ``x_d = 0`` the law
    is the linear feedback ``u_c = -F x_hat``, ``F = G (A - (1 - K/phi) I) / (GB)``
    (eq. 4.2, :func:`equivalent_feedback`).

    Parameters
    ----------
    x_hat, x_d, x_d_next : array_like, shape (n,) or (N, n)
        State estimate, desired state now and at the next sample (batch axis
        first; ``x_d`` and ``x_d_next`` broadcast against ``x_hat``).
    A : (n, n) array_like
    B : (n, 1) array_like
    G : (n,) or (1, n) array_like
        Sliding surface row.
    K : float
        Sliding gain (> 0).
    phi : float
        Boundary-layer thickness (> 0).
    switching : {"sat", "sgn"}

    Returns
    -------
    float or (N,) ndarray
    """
    GIA, g, gb = dvsc_law_terms(A, B, G)
    n = g.size
    K = as_positive(K, "K")
    phi = as_positive(phi, "phi")
    xh = _states(x_hat, n, "x_hat")
    xd = _states(x_d, n, "x_d")
    xdn = _states(x_d_next, n, "x_d_next")
    S = (xd - xh) @ g
    u = (xh @ GIA + (xdn - xd) @ g + K * _switch(S, phi, switching)) / gb
    return _out(u)


def equivalent_feedback(A: Any, B: Any, G: Any, alpha: float) -> np.ndarray:
    """Linear equivalent of the DVSC law inside the boundary layer (eq. 4.2).

    ``F = G (A - alpha I) / (G B)`` with ``alpha = 1 - K/phi``; ``u = -F x``.
    Returns a ``(1, n)`` array.
    """
    A, B = check_AB(A, B)
    g = _row(G, A.shape[0])
    alpha = as_scalar(alpha, "alpha")
    gb = _gb(g, B)
    return ((g @ A - alpha * g) / gb).reshape(1, -1)


def sliding_matrix(A: Any, B: Any, G: Any, alpha: float) -> np.ndarray:
    """Error dynamics inside the boundary layer, ``A_eq = A - B G (A - alpha I) / (G B)`` (eq. 2.37)."""
    A, B = check_AB(A, B)
    F = equivalent_feedback(A, B, G, alpha)
    return A - B @ F


# --------------------------------------------------------------------------
# Continuous-time laws of Section 2.1 (double-integrator illustrations)
# --------------------------------------------------------------------------


def vsc_law_sgn(x: Any, G: Any, *, gain: float = 1.0, x_d: Any | None = None) -> np.ndarray | float:
    """Ideal switching law ``u = -gain sgn(S)``, ``S = G (x - x_d)`` (eqs. 2.2-2.3).

    For the double integrator of Section 2.1, ``x = [y, y']`` and
    ``G = [m, 1]`` give ``S = m y + y'`` and ``u = -sgn(S)`` (eq. 2.3).
    """
    x = np.asarray(x, dtype=float)
    g = _row(G, x.shape[-1])
    xd = 0.0 if x_d is None else np.asarray(x_d, dtype=float)
    return _out(-as_scalar(gain, "gain") * np.sign((x - xd) @ g))


def vsc_law_sat(
    x: Any,
    *,
    A: Any,
    B: Any,
    G: Any,
    K: float,
    phi: float,
    x_d: Any | None = None,
    u_d: Any = 0.0,
    switching: Switching = "sat",
) -> np.ndarray | float:
    """Continuous tracking law with a boundary layer (eq. 2.19).

    ``u = -(1/GB) (G A x_tilde + K sat(S/phi)) + u_d`` with ``x_tilde = x - x_d``,
    ``S = G x_tilde`` (eq. 2.14), which gives ``S S' = -K S sat(S/phi)``
    (eq. 2.20) for the nominal model ``x' = A x + B u`` tracking
    ``x_d' = A x_d + B u_d``. ``switching="sgn"`` uses ``sgn(S)`` instead
    (the ideal sliding law).
    """
    A, B = check_AB(A, B)
    n = A.shape[0]
    g = _row(G, n)
    gb = _gb(g, B)
    K = as_positive(K, "K")
    phi = as_positive(phi, "phi")
    x = _states(x, n, "x")
    xt = x - (0.0 if x_d is None else _states(x_d, n, "x_d"))
    S = xt @ g
    u = -(xt @ (g @ A) + K * _switch(S, phi, switching)) / gb + np.asarray(u_d, dtype=float)
    return _out(u)


def obvsc_law(
    x_hat: Any,
    *,
    A: Any,
    B: Any,
    G: Any,
    K: float,
    phi: float,
    x_d: Any | None = None,
    u_d: Any = 0.0,
    switching: Switching = "sat",
) -> np.ndarray | float:
    """Observer-based continuous VSC law (eq. 2.23).

    Eq. (2.19) with the estimate in place of the state:
    ``x_hat_tilde = x_hat - x_d`` (2.21), ``S_hat = G x_hat_tilde`` (2.22),
    ``u = -(1/GB) (G A x_hat_tilde + K sat(S_hat/phi)) + u_d``.
    """
    return vsc_law_sat(x_hat, A=A, B=B, G=G, K=K, phi=phi, x_d=x_d, u_d=u_d, switching=switching)
