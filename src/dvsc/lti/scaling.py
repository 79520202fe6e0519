"""Exact (power-of-two) diagonal scaling: the one balancing routine of dvsc.

The thesis plants span up to 30 orders of magnitude (the Chapter 5 discrete
``B`` runs from 4e-4 to 1.5e11, the Goh ``B`` from 1e-19 to 4e-5). Every
routine in dvsc that hands matrices to LAPACK first changes coordinates
``x = T x_s`` with ``T`` a vector of powers of two, so that the similarity
itself is exact (multiplying by a power of two only changes the exponent)
and the matrices the solvers see have rows and columns of comparable size.

Which function to call
----------------------
- :func:`balance_vector` ``(M)``: the power-of-two ``d`` balancing one square
  matrix (``diag(d)^-1 M diag(d)``), real or complex. LAPACK ``gebal`` without
  permutation, called directly (about 1 us on a 9x9).
- :func:`state_scaling` ``(A, B=None, C=None)``: the state scaling ``T`` of a
  system, balancing ``[[A, B], [C, 0]]`` (inputs and outputs stay fixed), with
  its geometric mean centred at 1; :func:`state_scaling_unchecked` is the
  same without the argument checks, for hot loops.
- :func:`balance` ``(A, B=None, C=None, *, inputs=False, outputs=False)``: a
  :class:`Scaling` (``T`` plus optional power-of-two input / output scalings)
  whose methods apply it to a system, a cost or a covariance and map gains and
  Riccati solutions back. Use it instead of writing ``A / T[:, None] * T``.
- :func:`pow2`, :func:`input_scaling`, :func:`output_scaling`: the building
  blocks.
- :func:`controllability_margin`, :func:`observability_margin`: scaled PBH
  margins (stabilizability / detectability with ``modes="unstable_*"``).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any, Literal

import numpy as np
from scipy.linalg.lapack import dgebal, zgebal

from .._result import Result
from .._tol import EPS, TINY
from .._validate import as_matrix, check_AB, check_AC, reject_text
from ..errors import InputError

__all__ = [
    "pow2",
    "balance_vector",
    "state_scaling",
    "state_scaling_unchecked",
    "input_scaling",
    "output_scaling",
    "Scaling",
    "balance",
    "controllability_margin",
    "observability_margin",
]

#: State scaling factors are kept within 2^+-this (1e30): the thesis plants need up to about
#: 2^+-45; factors beyond 2^+-100 arise only from balancing entries at the round-off or subnormal
#: level against the rest (a delay of 1e-200 samples), and squared quantities (a cost T Q T, a
#: covariance) would overflow.
SCALE_EXPONENT_MAX = 100

#: The ``modes`` options of the PBH margins, and the filter each one selects.
MARGIN_MODES = ("all", "unstable_discrete", "unstable_continuous")

#: A mode counts as unstable for the margins when ``|lam| >= 1 - k eps`` /
#: ``Re lam >= -k eps |lam|_max``: eigenvalues on the boundary computed a few
#: ulps inside must still count (k = 100 covers eigenvalue errors of balanced
#: matrices of order up to ~50).
_BOUNDARY_ULPS = 100.0


def pow2(x: Any) -> np.ndarray:
    """Round positive numbers to the nearest power of two (exact scaling factors).

    Non-positive or non-finite entries become 1.

    Parameters
    ----------
    x : array_like
        Positive scale factors.

    Returns
    -------
    ndarray
        Powers of two, same shape as ``x``.

    Raises
    ------
    InputError
        If ``x`` is text.

    Examples
    --------
    >>> pow2([3.0, 0.2, 0.0])
    array([4.  , 0.25, 1.  ])
    """
    reject_text(x, "x", "an array of numbers")
    x = np.asarray(x, dtype=float)
    out = np.ones_like(x)
    ok = np.isfinite(x) & (x > 0)
    out[ok] = np.exp2(np.round(np.log2(x[ok])))
    return out


def balance_vector(M: Any) -> np.ndarray:
    """Power-of-two ``d`` with ``diag(d)^-1 M diag(d)`` balanced (LAPACK ``gebal``, no permutation).

    Parameters
    ----------
    M : (N, N) array_like, real or complex
        A finite square matrix. An all-zero matrix gives ones.

    Returns
    -------
    d : (N,) ndarray
        Powers of two (not centred; :func:`state_scaling` centres its result).

    Raises
    ------
    InputError, DimensionError
        Text, non-finite entries, a non-square matrix.

    Examples
    --------
    >>> d = balance_vector([[1.0, 1e6], [1e-6, 1.0]])
    >>> d
    array([8.1920e+03, 1.5625e-02])
    >>> bool(np.all(np.exp2(np.round(np.log2(d))) == d))
    True
    """
    M = as_matrix(M, "M", square=True, complex_ok=True)
    return _balance(M)


def _balance(M: np.ndarray) -> np.ndarray:
    """:func:`balance_vector` without the argument checks (callers have checked ``M``)."""
    n = M.shape[0]
    if n == 0 or not np.any(M):
        return np.ones(n)
    gebal = zgebal if np.iscomplexobj(M) else dgebal
    _, _, _, d, info = gebal(M, permute=0, scale=1)
    d = np.asarray(d[:n], dtype=float)
    if info != 0:  # pragma: no cover - LAPACK argument error; cannot happen for checked input
        return np.ones(n)
    return pow2(d)  # gebal's factors are powers of two already; this also maps 0/inf to 1


def _center(T: np.ndarray) -> np.ndarray:
    """Divide by the power of two nearest the geometric mean (keeps the numbers near 1), then clamp
    to ``2^+-SCALE_EXPONENT_MAX`` (see there)."""
    T = T / np.exp2(np.round(np.mean(np.log2(T))))
    return np.clip(T, 2.0**-SCALE_EXPONENT_MAX, 2.0**SCALE_EXPONENT_MAX)


def state_scaling(A: Any, B: Any | None = None, C: Any | None = None) -> np.ndarray:
    """Power-of-two diagonal state scaling ``T`` (``x = T * x_s``).

    ``T`` balances the block matrix ``[[A, B], [C, 0]]`` (or the parts given)
    by LAPACK's ``gebal`` without permutation, so that in the scaled
    coordinates ``A_s = T^-1 A T``, ``B_s = T^-1 B``, ``C_s = C T`` rows and
    columns have comparable norms. The input rows and output columns of the
    block matrix are zero, so the inputs and outputs stay unscaled: ``B`` and
    ``C`` enter as fixed couplings the states balance against. Every entry of
    ``T`` is a power of two, so the transformation adds no rounding error.

    Parameters
    ----------
    A : (n, n) array_like, real or complex
    B : (n, m) array_like, optional
    C : (p, n) array_like, optional

    Returns
    -------
    T : (n,) ndarray
        Powers of two, centred so that their geometric mean is about 1.

    Raises
    ------
    InputError, DimensionError
        Text, non-finite entries, shapes that do not fit.

    Examples
    --------
    >>> A = [[0.0, 1e4], [-1e-4, 0.0]]
    >>> T = state_scaling(A)
    >>> As = np.asarray(A) / T[:, None] * T[None, :]
    >>> float(abs(As[0, 1])), float(abs(As[1, 0]))
    (1.220703125, 0.8192)
    """
    A = as_matrix(A, "A", square=True, complex_ok=True)
    if B is not None:
        B = as_matrix(B, "B", complex_ok=True)
        check_AB(A.real, B.real)
    if C is not None:
        C = as_matrix(C, "C", complex_ok=True)
        check_AC(A.real, C.real)
    return _state_scaling(A, B, C)


def state_scaling_unchecked(A: np.ndarray, B: np.ndarray | None = None, C: np.ndarray | None = None) -> np.ndarray:
    """:func:`state_scaling` without argument checks, for hot loops (a design per call).

    The caller guarantees finite float or complex 2-D arrays of fitting shapes;
    about 1 us of LAPACK ``gebal`` plus a few array operations on a 4-state plant.

    Parameters
    ----------
    A : (n, n) ndarray
    B : (n, m) ndarray, optional
    C : (p, n) ndarray, optional

    Returns
    -------
    T : (n,) ndarray
        As :func:`state_scaling`.

    Raises
    ------
    ValueError
        Only what numpy raises for arrays that do not fit (nothing is checked).

    Examples
    --------
    >>> A = np.array([[0.0, 1e4], [-1e-4, 0.0]])
    >>> bool(np.array_equal(state_scaling_unchecked(A), state_scaling(A)))
    True
    """
    return _state_scaling(A, B, C)


def _state_scaling(A: np.ndarray, B: np.ndarray | None, C: np.ndarray | None) -> np.ndarray:
    n = A.shape[0]
    m = 0 if B is None else B.shape[1]
    p = 0 if C is None else C.shape[0]
    cplx = any(x is not None and np.iscomplexobj(x) for x in (A, B, C))
    M = np.zeros((n + m + p,) * 2, dtype=complex if cplx else float)
    M[:n, :n] = A
    if B is not None:
        M[:n, n:n + m] = B
    if C is not None:
        M[n + m:, :n] = C
    return _center(_balance(M)[:n])


def input_scaling(B_s: Any) -> np.ndarray:
    """Power-of-two input scaling ``S`` (``u = S * u_s``) giving ``B_s S`` columns of 2-norm about 1.

    Parameters
    ----------
    B_s : (n, m) array_like
        The (state-scaled) input matrix. Zero columns get 1.

    Returns
    -------
    S : (m,) ndarray of powers of two

    Raises
    ------
    InputError
        Text or non-finite entries.

    Examples
    --------
    >>> input_scaling([[1e3, 0.0], [0.0, 0.01]])
    array([9.765625e-04, 1.280000e+02])
    """
    B_s = as_matrix(B_s, "B_s", complex_ok=True)
    nrm = np.linalg.norm(B_s, axis=0)
    nrm[nrm == 0] = 1.0
    return pow2(1.0 / nrm)


def output_scaling(C_s: Any) -> np.ndarray:
    """Power-of-two output scaling ``P`` (``y = P * y_s``) giving ``P^-1 C_s`` rows of 2-norm about 1.

    Parameters
    ----------
    C_s : (p, n) array_like
        The (state-scaled) output matrix. Zero rows get 1.

    Returns
    -------
    P : (p,) ndarray of powers of two

    Raises
    ------
    InputError
        Text or non-finite entries.

    Examples
    --------
    >>> output_scaling([[1e3, 0.0]])
    array([1024.])
    """
    C_s = as_matrix(C_s, "C_s", complex_ok=True)
    nrm = np.linalg.norm(C_s, axis=1)
    nrm[nrm == 0] = 1.0
    return pow2(nrm)


@dataclass(frozen=True, repr=False)
class Scaling(Result):
    """An exact power-of-two change of coordinates ``x = T x_s``, ``u = S u_s``, ``y = P y_s``.

    Made by :func:`balance`. The methods apply it; every one of them only
    multiplies by powers of two, so nothing is rounded.

    Attributes
    ----------
    T : (n,) ndarray
        State scaling.
    S : (m,) ndarray
        Input scaling (ones unless ``inputs=True``).
    P : (p,) ndarray
        Output scaling (ones unless ``outputs=True``).

    Examples
    --------
    >>> sc = balance([[0.0, 1e4], [-1e-4, 0.0]], [[0.0], [1e-3]], inputs=True)
    >>> A_s, B_s, _, _ = sc.system([[0.0, 1e4], [-1e-4, 0.0]], [[0.0], [1e-3]])
    >>> K_s = np.array([[1.0, 2.0]])
    >>> bool(np.allclose(sc.gain(K_s) * sc.T, sc.S[:, None] * K_s))
    True
    """

    T: np.ndarray
    S: np.ndarray
    P: np.ndarray

    def system(
        self, A: np.ndarray, B: np.ndarray | None = None, C: np.ndarray | None = None, D: np.ndarray | None = None
    ) -> tuple[np.ndarray, np.ndarray | None, np.ndarray | None, np.ndarray | None]:
        """``(T^-1 A T, T^-1 B S, P^-1 C T, P^-1 D S)`` (``None`` stays ``None``)."""
        T, S, P = self.T, self.S, self.P
        A_s = A * (1.0 / T)[:, None] * T[None, :]
        B_s = None if B is None else B * (1.0 / T)[:, None] * S[None, :]
        C_s = None if C is None else C * (1.0 / P)[:, None] * T[None, :]
        D_s = None if D is None else D * (1.0 / P)[:, None] * S[None, :]
        return A_s, B_s, C_s, D_s

    def cost(self, Q: np.ndarray) -> np.ndarray:
        """A state weight in scaled coordinates: ``x'Qx = x_s' (T Q T) x_s``."""
        return Q * self.T[:, None] * self.T[None, :]

    def input_cost(self, R: np.ndarray) -> np.ndarray:
        """An input weight in scaled coordinates: ``S R S``."""
        return R * self.S[:, None] * self.S[None, :]

    def cross_cost(self, N: np.ndarray) -> np.ndarray:
        """A cross weight ``x'N u`` in scaled coordinates: ``T N S``."""
        return N * self.T[:, None] * self.S[None, :]

    def covariance(self, W: np.ndarray) -> np.ndarray:
        """A state covariance in scaled coordinates: ``T^-1 W T^-1``."""
        return W / self.T[:, None] / self.T[None, :]

    def gain(self, K_s: np.ndarray) -> np.ndarray:
        """A state feedback ``u_s = -K_s x_s`` back in original units: ``S K_s T^-1``."""
        return K_s * self.S[:, None] / self.T[None, :]

    def solution(self, X_s: np.ndarray) -> np.ndarray:
        """A quadratic form ``x_s' X_s x_s`` back in original units: ``T^-1 X_s T^-1``."""
        return X_s / self.T[:, None] / self.T[None, :]


def balance(
    A: Any, B: Any | None = None, C: Any | None = None, *, inputs: bool = False, outputs: bool = False
) -> Scaling:
    """The exact power-of-two :class:`Scaling` of a system (states, and optionally inputs / outputs).

    ``T = state_scaling(A, B, C)``; with ``inputs=True`` also ``S`` making the
    columns of ``T^-1 B S`` of norm about 1, with ``outputs=True`` ``P``
    making the rows of ``P^-1 C T`` of norm about 1.

    Parameters
    ----------
    A : (n, n) array_like, real or complex
    B : (n, m) array_like, optional
    C : (p, n) array_like, optional
    inputs, outputs : bool
        Whether to scale the inputs / outputs too (needs ``B`` / ``C``).

    Returns
    -------
    Scaling

    Raises
    ------
    InputError, DimensionError
        Bad matrices, or ``inputs=True`` without ``B`` (``outputs=True`` without ``C``).

    Examples
    --------
    >>> sc = balance([[1.0, 1e6], [0.0, 2.0]], [[0.0], [1.0]], inputs=True)
    >>> sc.T, sc.S
    (array([5.120000e+02, 9.765625e-04]), array([0.00097656]))
    """
    for flag, name in ((inputs, "inputs"), (outputs, "outputs")):
        if not isinstance(flag, (bool, np.bool_)):
            raise InputError(f"{name} must be True or False; got {flag!r}"[:120])
    if inputs and B is None:
        raise InputError("inputs=True needs B")
    if outputs and C is None:
        raise InputError("outputs=True needs C")
    A = as_matrix(A, "A", square=True, complex_ok=True)
    B = None if B is None else as_matrix(B, "B", complex_ok=True)
    C = None if C is None else as_matrix(C, "C", complex_ok=True)
    if B is not None:
        check_AB(A.real, B.real)
    if C is not None:
        check_AC(A.real, C.real)
    T = _state_scaling(A, B, C)
    S = input_scaling(B / T[:, None]) if inputs else np.ones(0 if B is None else B.shape[1])
    P = output_scaling(C * T[None, :]) if outputs else np.ones(0 if C is None else C.shape[0])
    return Scaling(T=T, S=S, P=P)


# ----------------------------------------------------------------------------- PBH margins


def _check_modes(modes: Any) -> str:
    if not isinstance(modes, str) or modes not in MARGIN_MODES:
        raise InputError(f"modes must be one of {', '.join(repr(m) for m in MARGIN_MODES)}; got {modes!r}"[:200])
    return modes


def pbh_margins(A_s: np.ndarray, B_s: np.ndarray, modes: np.ndarray) -> np.ndarray:
    """``sigma_min([A_s - lam I, B_s]) / max(||A_s||_2, ||B_s||_2)`` for each ``lam`` in ``modes``."""
    n = A_s.shape[0]
    scale = max(np.linalg.norm(A_s, 2), np.linalg.norm(B_s, 2), TINY)
    out = np.empty(len(modes))
    for k, lam in enumerate(modes):
        s = np.linalg.svd(np.hstack([A_s - lam * np.eye(n), B_s]), compute_uv=False)
        out[k] = float(s[n - 1]) / scale if s.size >= n else 0.0
    return out


def unstable_modes(ev: np.ndarray, discrete: bool | None) -> np.ndarray:
    """The eigenvalues on or outside the stability boundary (all of them for ``discrete=None``)."""
    if discrete is None:
        return ev
    slack = _BOUNDARY_ULPS * EPS
    if discrete:
        return ev[np.abs(ev) >= 1 - slack]
    return ev[np.real(ev) >= -slack * max(1.0, float(np.max(np.abs(ev))))]


def controllability_margin(
    A: Any, B: Any, *, modes: Literal["all", "unstable_discrete", "unstable_continuous"] = "all"
) -> float:
    """Scaled PBH controllability margin of ``(A, B)``.

    ``min over eigenvalues lam of A of sigma_min([A_s - lam I, B_s]) / max(||A_s||_2, ||B_s||_2)``
    in the power-of-two coordinates of :func:`balance` (``inputs=True``). The
    value is 0 for an uncontrollable mode and of order 1 for a
    well-controllable one. Because it is evaluated after balancing it is
    insensitive to how the states were scaled (not exactly invariant: the
    balancing's fixed point depends on the starting scaling; on the RPV
    re-scaled by 2^+-20 it moves by a factor of about 16, where the unbalanced
    PBH value would move by 1e12).

    Parameters
    ----------
    A : (n, n) array_like
    B : (n, m) array_like
    modes : {"all", "unstable_discrete", "unstable_continuous"}
        Restrict the minimum to the unstable modes (``|lam| >= 1`` or
        ``Re lam >= 0``), which makes it a stabilizability margin.

    Returns
    -------
    float
        The margin; ``inf`` when no mode qualifies.

    Raises
    ------
    InputError, DimensionError
        Bad matrices, or ``modes`` not one of the three options.

    Examples
    --------
    >>> controllability_margin([[1.0, 0.0], [0.0, 2.0]], [[1.0], [0.0]])
    0.0
    >>> controllability_margin([[-1.0, 0.0], [0.0, -2.0]], [[1.0], [0.0]], modes="unstable_continuous")
    inf
    """
    modes = _check_modes(modes)
    A, B = check_AB(A, B)
    sc = balance(A, B, inputs=True)
    A_s, B_s, _, _ = sc.system(A, B)
    ev = np.linalg.eigvals(A_s)
    disc = {"all": None, "unstable_discrete": True, "unstable_continuous": False}[modes]
    sel = unstable_modes(ev, disc)
    return float(np.min(pbh_margins(A_s, B_s, sel))) if sel.size else float("inf")


def observability_margin(
    A: Any, C: Any, *, modes: Literal["all", "unstable_discrete", "unstable_continuous"] = "all"
) -> float:
    """Scaled PBH observability margin: :func:`controllability_margin` of ``(A', C')``.

    Parameters
    ----------
    A : (n, n) array_like
    C : (p, n) array_like
    modes : {"all", "unstable_discrete", "unstable_continuous"}
        As for :func:`controllability_margin` (a detectability margin).

    Returns
    -------
    float

    Raises
    ------
    InputError, DimensionError
        Bad matrices, or ``modes`` not one of the three options.

    Examples
    --------
    >>> observability_margin([[1.0, 0.0], [0.0, 2.0]], [[1.0, 1.0]]) > 0.1
    True
    """
    modes = _check_modes(modes)
    A, C = check_AC(A, C)
    return controllability_margin(A.T, C.T, modes=modes)


#: Kept for :mod:`dvsc.simulate.signals`, which imports it by this name.
_balance_vector = _balance
