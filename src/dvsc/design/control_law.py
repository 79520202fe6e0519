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

from .._tol import EPS
from .._validate import as_matrix, as_positive, as_scalar, as_vector, check_AB
from ..errors import DimensionError, InputError
from ._inputs import choice, real_array
from ._interop import system_args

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
    "GB_ZERO_ULPS",
]

Switching = Literal["sat", "sgn"]
SWITCHINGS: tuple[str, ...] = ("sat", "sgn")
#: ``G B`` counts as zero (the laws divide by it) below this many ulps of ``|G| |B|``: the
#: computed product of a ``G`` orthogonal to ``B`` lands at a few ulps of that size
GB_ZERO_ULPS = 450.0


def sat(x: Any) -> np.ndarray | float:
    """Saturation ``sat(x) = x`` for ``|x| <= 1``, else ``sign(x)`` (eqs. 2.11, 2.34 with ``x = S/phi``).

    ERRATA: the printed third case ``-1, S < phi`` means ``S < -phi``.

    Parameters
    ----------
    x : float or array_like
        Real values (NaN refused; infinities saturate).

    Returns
    -------
    float or ndarray
        Same shape as ``x``.

    Raises
    ------
    InputError
        Text, complex values or NaN.

    Examples
    --------
    >>> sat(0.3), sat(-2.0), sat([0.5, 3.0]).tolist()
    (0.3, -1.0, [0.5, 1.0])
    """
    out = np.clip(real_array(x, "x"), -1.0, 1.0)
    return float(out) if out.ndim == 0 else out


def sgn(x: Any) -> np.ndarray | float:
    """Signum (eq. 2.3): +1 for x > 0, -1 for x < 0, and 0 at exactly 0.

    Parameters
    ----------
    x : float or array_like
        Real values (NaN refused).

    Returns
    -------
    float or ndarray

    Raises
    ------
    InputError
        Text, complex values or NaN.

    Examples
    --------
    >>> sgn(-3.0), sgn(0.0), sgn([2.0, -1e-300]).tolist()
    (-1.0, 0.0, [1.0, -1.0])
    """
    out = np.sign(real_array(x, "x"))
    return float(out) if out.ndim == 0 else out


def _switch(S: np.ndarray, phi: float, switching: str) -> np.ndarray:
    if choice(switching, "switching", SWITCHINGS) == "sat":
        return np.clip(S / phi, -1.0, 1.0)
    return np.sign(S)


def _row(G: Any, n: int, name: str = "G") -> np.ndarray:
    """``G`` as a 1-D row of ``n`` entries (a ``(1, n)`` matrix is accepted too)."""
    g = as_vector(G, name)
    if g.size != n:
        raise DimensionError(f"{name} must have {n} entries (one per state); got {g.size}")
    return g


def _states(x: Any, n: int, name: str) -> np.ndarray:
    a = real_array(x, name, finite=True)
    if a.ndim == 0 or a.shape[-1] != n:
        raise DimensionError(f"{name} must have shape (n,) or (N, n) with n = {n}; got shape {a.shape}")
    if a.ndim > 2:
        raise DimensionError(f"{name} must be 1-D or 2-D; got shape {a.shape}")
    return a


def _out(v: np.ndarray) -> np.ndarray | float:
    return float(v) if np.ndim(v) == 0 else v


def _gb(G: np.ndarray, B: np.ndarray) -> np.ndarray:
    """``G B`` (m x m), refused when singular to rounding relative to ``|G| |B|``."""
    gb = G @ B
    mag = np.abs(G) @ np.abs(B)
    if gb.shape == (1, 1):
        ok = np.isfinite(gb[0, 0]) and abs(gb[0, 0]) > GB_ZERO_ULPS * EPS * mag[0, 0]
        detail = f"G B = {gb[0, 0]:.3g}, which is zero to rounding relative to |G| |B| = {mag[0, 0]:.3g}"
    else:
        sv = np.linalg.svd(gb, compute_uv=False)
        ok = bool(np.all(np.isfinite(sv))) and sv[-1] > GB_ZERO_ULPS * EPS * float(np.linalg.norm(mag, 2))
        detail = f"the singular values of G B are {np.array2string(sv, precision=3)}"
    if not ok:
        raise InputError(f"G B must be nonzero (the laws divide by it); got {detail}")
    return gb


def _surface(G: Any, n: int, m: int) -> np.ndarray:
    """``G`` as an ``(m, n)`` matrix: a 1-D row for a single input, ``m`` rows for ``m`` inputs (issue 17)."""
    if m == 1:
        return _row(G, n).reshape(1, n)
    return as_matrix(G, "G", shape=(m, n))


def sliding_function(x: Any, G: Any, *, x_d: Any | None = None, form: Literal["discrete", "continuous"] = "discrete"):
    """Sliding function: ``G (x_d - x)`` (discrete, Section 2.3.3) or ``G (x - x_d)`` (continuous, eq. 2.14).

    Parameters
    ----------
    x : (n,) or (N, n) array_like
    G : (n,) array_like
    x_d : array_like, optional
        Desired state (broadcast against ``x``; zero by default).
    form : {"discrete", "continuous"}

    Returns
    -------
    float or (N,) ndarray

    Raises
    ------
    InputError, DimensionError
        Text, complex or non-finite values, shapes that do not fit, a bad ``form``.

    Examples
    --------
    >>> sliding_function([1.0, 2.0], [0.5, 1.0])
    -2.5
    """
    choice(form, "form", ("discrete", "continuous"))
    x = real_array(x, "x", finite=True)
    g = _row(G, x.shape[-1] if x.ndim else 1)
    xd = np.zeros_like(x) if x_d is None else real_array(x_d, "x_d", finite=True)
    return _out((xd - x) @ g) if form == "discrete" else _out((x - xd) @ g)


@system_args("A", "B")
def dvsc_law_terms(A: Any, B: Any, G: Any) -> tuple[np.ndarray, np.ndarray, float]:
    """Precomputed rows of eq. (2.33): ``(G (I - A), G, G B)``, for tight loops.

    Parameters
    ----------
    A : (n, n) array_like or control.StateSpace
        Discrete plant (a system stands for ``A, B``).
    B : (n, 1) array_like
    G : (n,) array_like

    Returns
    -------
    (ndarray, ndarray, float)

    Raises
    ------
    InputError, DimensionError
        Bad shapes, ``G B = 0``, several inputs.

    Examples
    --------
    >>> dvsc_law_terms([[1.0, 0.1], [0.0, 1.0]], [[0.0], [0.1]], [1.0, 1.0])[2]
    0.1
    """
    A, B = check_AB(A, B)
    if B.shape[1] != 1:
        raise DimensionError(f"B must be a single column (single-input DVSC); got {B.shape[1]} columns")
    g = _row(G, A.shape[0])
    return g - g @ A, g, float(_gb(g.reshape(1, -1), B)[0, 0])


@system_args("A", "B", keyword=True)
def dvsc_law(
    x_hat: Any,
    x_d: Any,
    x_d_next: Any,
    *,
    A: Any,
    B: Any = None,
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
    is ``u_c = -F x_hat``, ``F = G (A - (1 - K/phi) I) / (GB)`` (eq. 4.2,
    :func:`equivalent_feedback`).

    Parameters
    ----------
    x_hat, x_d, x_d_next : array_like, shape (n,) or (N, n)
        State estimate, desired state now and at the next sample (batch axis
        first; ``x_d`` and ``x_d_next`` broadcast against ``x_hat``).
    A : (n, n) array_like or control.StateSpace
        Discrete plant (a system stands for ``A, B``).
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

    Raises
    ------
    InputError, DimensionError
        Text, complex or non-finite values, bad shapes, ``G B = 0``,
        ``K`` or ``phi`` not positive, a bad ``switching``.

    Examples
    --------
    >>> A, B = [[1.0, 0.1], [0.0, 1.0]], [[0.005], [0.1]]
    >>> round(dvsc_law([0.01, 0.0], [0.0, 0.0], [0.0, 0.0], A=A, B=B, G=[1.0, 0.5], K=0.1, phi=1.0), 10)
    -0.0181818182
    """
    if B is None:
        raise InputError("dvsc_law needs B (or A=<a discrete control.StateSpace>)")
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


def _alphas(alpha: Any, m: int) -> np.ndarray:
    if m == 1 or np.ndim(alpha) == 0:
        return np.full(m, as_scalar(alpha, "alpha"))
    return as_vector(alpha, "alpha", size=m)


@system_args("A", "B")
def equivalent_feedback(A: Any, B: Any, G: Any, alpha: Any) -> np.ndarray:
    """Linear equivalent of the DVSC law inside the boundary layer (eq. 4.2).

    ``F = G (A - alpha I) / (G B)`` with ``alpha = 1 - K/phi``; ``u = -F x``.
    With ``m`` inputs (``B`` n x m, ``G`` m x n, issue 17) it is
    ``F = (G B)^-1 (G A - Lambda G)``, ``Lambda = diag(alpha)``.

    Parameters
    ----------
    A : (n, n) array_like or control.StateSpace
        Discrete plant (a system stands for ``A, B``).
    B : (n, m) array_like
    G : (n,) array_like, or (m, n)
    alpha : float, or (m,) array_like

    Returns
    -------
    (m, n) ndarray

    Raises
    ------
    InputError, DimensionError
        Bad shapes or values, ``G B`` singular.

    Examples
    --------
    >>> equivalent_feedback([[1.0, 0.1], [0.0, 1.0]], [[0.005], [0.1]], [1.0, 0.5], -0.5).round(6).tolist()
    [[27.272727, 15.454545]]
    """
    A, B = check_AB(A, B)
    m = B.shape[1]
    Gm = _surface(G, A.shape[0], m)
    lam = _alphas(alpha, m)
    gb = _gb(Gm, B)
    rhs = Gm @ A - lam[:, None] * Gm
    return rhs / gb[0, 0] if m == 1 else np.linalg.solve(gb, rhs)


@system_args("A", "B")
def sliding_matrix(A: Any, B: Any, G: Any, alpha: Any) -> np.ndarray:
    """Error dynamics inside the boundary layer, ``A_eq = A - B G (A - alpha I) / (G B)`` (eq. 2.37).

    Parameters
    ----------
    A : (n, n) array_like or control.StateSpace
        Discrete plant (a system stands for ``A, B``).
    B : (n, m) array_like
    G : (n,) array_like, or (m, n)
    alpha : float, or (m,) array_like

    Returns
    -------
    (n, n) ndarray
        ``A - B F`` with ``F`` of :func:`equivalent_feedback`.

    Raises
    ------
    InputError, DimensionError
        As :func:`equivalent_feedback`.

    Examples
    --------
    >>> Aeq = sliding_matrix([[1.0, 0.1], [0.0, 1.0]], [[0.005], [0.1]], [1.0, 0.5], -0.5)
    >>> np.round(np.array([1.0, 0.5]) @ Aeq, 12).tolist()  # G A_eq = alpha G
    [-0.5, -0.25]
    """
    A, B = check_AB(A, B)
    return A - B @ equivalent_feedback(A, B, G, alpha)


# --------------------------------------------------------------------------
# Continuous-time laws of Section 2.1 (double-integrator illustrations)
# --------------------------------------------------------------------------


def vsc_law_sgn(x: Any, G: Any, *, gain: float = 1.0, x_d: Any | None = None) -> np.ndarray | float:
    """Ideal switching law ``u = -gain sgn(S)``, ``S = G (x - x_d)`` (eqs. 2.2-2.3).

    For the double integrator of Section 2.1, ``x = [y, y']`` and
    ``G = [m, 1]`` give ``S = m y + y'`` and ``u = -sgn(S)`` (eq. 2.3).

    Parameters
    ----------
    x : (n,) or (N, n) array_like
    G : (n,) array_like
    gain : float
    x_d : array_like, optional
        Desired state (zero by default).

    Returns
    -------
    float or (N,) ndarray

    Raises
    ------
    InputError, DimensionError
        Text, complex or non-finite values, shapes that do not fit.

    Examples
    --------
    >>> vsc_law_sgn([0.1, -0.5], [1.5, 1.0])
    1.0
    """
    x = _states(x, np.shape(x)[-1] if np.ndim(x) else 1, "x")
    g = _row(G, x.shape[-1])
    xd = 0.0 if x_d is None else _states(x_d, x.shape[-1], "x_d")
    return _out(-as_scalar(gain, "gain") * np.sign((x - xd) @ g))


@system_args("A", "B", keyword=True, domain="continuous")
def vsc_law_sat(
    x: Any,
    *,
    A: Any,
    B: Any = None,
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

    Parameters
    ----------
    x : (n,) or (N, n) array_like
    A : (n, n) array_like or control.StateSpace
        Continuous plant (a continuous system stands for ``A, B``).
    B : (n, 1) array_like
    G : (n,) array_like
    K, phi : float
        Sliding gain and boundary-layer thickness (> 0).
    x_d : array_like, optional
    u_d : float or array_like
        Desired input (broadcast against the batch).
    switching : {"sat", "sgn"}

    Returns
    -------
    float or (N,) ndarray

    Raises
    ------
    InputError, DimensionError
        Text, complex or non-finite values, bad shapes, ``G B = 0``, a
        discrete system, ``K`` or ``phi`` not positive.

    Examples
    --------
    >>> A, B = [[0.0, 1.0], [0.0, 0.0]], [[0.0], [1.0]]
    >>> vsc_law_sat([0.1, 0.0], A=A, B=B, G=[1.5, 1.0], K=0.7, phi=0.2)
    -0.525
    """
    if B is None:
        raise InputError("vsc_law_sat needs B (or A=<a continuous control.StateSpace>)")
    A, B = check_AB(A, B)
    n = A.shape[0]
    g = _row(G, n)
    gb = float(_gb(g.reshape(1, -1), B)[0, 0])
    K = as_positive(K, "K")
    phi = as_positive(phi, "phi")
    x = _states(x, n, "x")
    xt = x - (0.0 if x_d is None else _states(x_d, n, "x_d"))
    S = xt @ g
    u = -(xt @ (g @ A) + K * _switch(S, phi, switching)) / gb + real_array(u_d, "u_d", finite=True)
    return _out(u)


@system_args("A", "B", keyword=True, domain="continuous")
def obvsc_law(
    x_hat: Any,
    *,
    A: Any,
    B: Any = None,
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

    Parameters
    ----------
    x_hat : (n,) or (N, n) array_like
        State estimate.
    A, B, G, K, phi, x_d, u_d, switching
        As :func:`vsc_law_sat`.

    Returns
    -------
    float or (N,) ndarray

    Raises
    ------
    InputError, DimensionError
        As :func:`vsc_law_sat`.

    Examples
    --------
    >>> A, B = [[0.0, 1.0], [0.0, 0.0]], [[0.0], [1.0]]
    >>> obvsc_law([0.1, 0.0], A=A, B=B, G=[1.5, 1.0], K=0.7, phi=0.2)
    -0.525
    """
    return vsc_law_sat(x_hat, A=A, B=B, G=G, K=K, phi=phi, x_d=x_d, u_d=u_d, switching=switching)
