"""``e^M - I`` with an a-posteriori error bound: exact balancing, Taylor series, squaring.

SciPy's ``expm`` (Pade with scaling and squaring) is accurate in norm, but on
the thesis plants the entries span 30 orders of magnitude and a norm-wise
error of 1e-16 leaves the small entries with few correct digits. Here the
matrix is first balanced by an exact power-of-two diagonal similarity
(:func:`dvsc.lti.scaling.balance_vector`) and ``e^M - I`` is computed by a
Taylor series of ``phi1`` and the squaring ``S <- S^2 + 2S``, never adding
the identity to small numbers: every entry is then accurate relative to its
own size (about 2e-16 on the thesis models, against 7e-12 for SciPy).

The evaluation in double carries an entrywise bound ``E`` of its error,
propagated through the squaring: ``E' = |I + S| E + E |I + S| + gamma |S|^2``
(first order: the ``E^2`` term is dropped, it matters only once the result has no digits left)
(first the Taylor round-off ``gamma p(|X|)`` and truncation). On a
non-normal matrix the squaring amplifies round-off by the "hump"
``||e^{M t}||``, which the bound sees. When the bound exceeds
:data:`DD_SWITCH`, the computation is repeated in double-double arithmetic
(:mod:`dvsc.lti._dd`; round-off 1e-32), twice, with ``s`` and ``s + 1``
squarings, and their difference estimates the error: this recovers full
double accuracy for amplifications up to ~1e16. Once ``e^X`` is no longer
near ``I`` the squaring continues on ``e^X`` itself, so decaying modes keep
their relative accuracy. What is left is reported to the caller, which
warns (:class:`dvsc.lti.AccuracyWarning`) or raises.
"""

from __future__ import annotations

import math
import warnings
from typing import Any, NamedTuple

import numpy as np

from .._tol import EPS
from .._validate import as_square
from . import _dd
from ._common import AccuracyWarning, check_finite
from .scaling import _balance

__all__ = ["expm_scaled", "expm1_scaled", "Expm1", "expm1_bounded", "ACCURACY", "DD_SWITCH"]

#: Taylor degree of ``phi1``; with ``||X||_1 <= THETA`` the truncation is
#: ``THETA^19 / 20! < 2e-30`` relative, below the double-double round-off.
DEGREE = 18
THETA = 0.25
#: Round-off of the Horner evaluation of phi1, in units of one matrix product's gamma_{N+2}:
#: step k's error is damped by the later factors X / (k + 1) with ||X|| <= THETA = 1/4, so the
#: total is the last step's error plus a tail below it (2), plus the final product X phi (1).
HORNER_STEPS = 3
#: Accuracy these routines promise: a result whose estimated norm-wise relative
#: error exceeds it comes with an AccuracyWarning (stricter than the project's
#: dvsc._tol.ACCURACY_WARN = 1e-10, so an unwarned result is good to 1e-12).
ACCURACY = 1e-12
#: The double computation is redone in double-double when its bound exceeds this
#: (two decades below ACCURACY: the bound is an upper bound, often 10-100x pessimistic).
DD_SWITCH = 1e-14
#: The squaring works on ``S = e^X - I`` (no cancellation while ``e^X`` is near ``I``) until
#: ``||S||_1`` reaches this, then on ``e^X`` itself (so a decaying ``e^X`` keeps its digits).
SWITCH_NORM = 1.0
#: The difference of two double-double evaluations is multiplied by this to estimate their
#: error (the two errors are of one size but not equal; 10 leaves a decade of margin).
COMPARE_SAFETY = 10.0
#: Squarings beyond this mean ``||M|| > 2^1100``: the result overflows anyway.
MAX_SQUARINGS = 1100


class Expm1(NamedTuple):
    """``S = e^M - I`` and ``F = e^M`` (original coordinates) with entrywise bounds of their errors."""

    S: np.ndarray
    F: np.ndarray
    E: np.ndarray  #: bound on the error of ``S``
    EF: np.ndarray  #: bound on the error of ``F``
    doubled: bool  #: whether the double-double route was used


def _gamma(k: int, u: float) -> float:
    return k * u / (1.0 - k * u)


def _squarings(X: np.ndarray) -> int:
    nrm = float(np.linalg.norm(X, 1))
    if not math.isfinite(nrm):
        return MAX_SQUARINGS
    return 0 if nrm <= THETA else min(MAX_SQUARINGS, int(math.ceil(math.log2(nrm / THETA))))


def _taylor_abs(Xa: np.ndarray) -> np.ndarray:
    """``|X| phi1(|X|)`` (>= |e^X - I| entrywise): the size the round-off bound scales with."""
    eye = np.eye(Xa.shape[0])
    phi = eye.copy()
    for k in range(DEGREE, 0, -1):
        phi = eye + (Xa @ phi) / (k + 1)
    return Xa @ phi


def _truncation(Xs: np.ndarray) -> np.ndarray:
    """Entrywise bound of the Taylor remainder ``sum_{k > DEGREE} X^k / (k+1)!`` (times X): ``|X|^19 / 20!``
    with a geometric tail factor; it keeps the zero pattern (a zero block has a zero bound)."""
    Xa = np.abs(Xs)
    P = np.linalg.matrix_power(Xa, DEGREE + 1)
    t = float(np.linalg.norm(Xs, 1))
    return P / math.factorial(DEGREE + 2) / max(1.0 - t / (DEGREE + 3), 0.5)


def _double(Xs: np.ndarray, s: int) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """``(e^X - I, e^X, E_S, E_F)`` by Taylor and ``s`` squarings in double (module docstring)."""
    N = Xs.shape[0]
    eye = np.eye(N)
    phi = eye.copy()
    for k in range(DEGREE, 0, -1):  # phi1(X) = sum X^k / (k+1)!, Horner
        phi = eye + (Xs @ phi) / (k + 1)
    S = Xs @ phi
    E = HORNER_STEPS * _gamma(N + 2, EPS) * _taylor_abs(np.abs(Xs)) + _truncation(Xs)
    gN = _gamma(N + 2, EPS)
    F = None  # e^X itself, once it is no longer close to I
    switched = False
    with np.errstate(over="ignore", invalid="ignore"):
        for _ in range(s):
            if F is None and not float(np.linalg.norm(S, 1)) < SWITCH_NORM:
                F = S + eye
                E = E + EPS * np.abs(F)
                switched = True
            Phi = np.abs(F) if F is not None else np.abs(S + eye)
            E = Phi @ E + E @ Phi
            if F is None:
                E = E + gN * (np.abs(S) @ np.abs(S))
                S = S @ S + 2.0 * S
                E = E + EPS * np.abs(S)
            else:
                E = E + gN * (Phi @ Phi)
                F = F @ F
    if not switched:
        F = S + eye
        return S, F, E, E + EPS * np.abs(F)
    S = F - eye
    return S, F, E + EPS * np.abs(S), E


def _double_double(Xs: np.ndarray, s: int) -> tuple[np.ndarray, np.ndarray]:
    """``(e^X - I, e^X)`` by the same Taylor series and squarings in double-double arithmetic."""
    N = Xs.shape[0]
    eye = np.eye(N)
    phi = _dd.dd(eye.copy())
    for k in range(DEGREE, 0, -1):
        phi = _dd.add(_dd.dd(eye), _dd.mul(_dd.matmul(Xs, phi), _dd.reciprocal(k + 1.0)))
    S = _dd.matmul(Xs, phi)
    F = None
    with np.errstate(over="ignore", invalid="ignore"):
        for _ in range(s):
            if F is None and not float(np.linalg.norm(_dd.value(S), 1)) < SWITCH_NORM:
                F = _dd.add(S, _dd.dd(eye))
            if F is None:
                S = _dd.add(_dd.matmul(S, S), _dd.DD(2.0 * S.hi, 2.0 * S.lo))
            else:
                F = _dd.matmul(F, F)
    if F is None:
        F = _dd.add(S, _dd.dd(eye))
    else:
        S = _dd.add(F, _dd.dd(-eye))
    return _dd.value(S), _dd.value(F)


def _compared(Ms: np.ndarray, s: int) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """Double-double results with ``s`` and ``s + 1`` squarings, and error estimates from their difference.

    The two evaluations round differently everywhere, so their difference
    (times :data:`COMPARE_SAFETY`) estimates the error of either; an entrywise
    bound in double-double would be useless here, since the squaring of a
    strongly non-normal matrix makes such bounds grow like the product of the
    "hump" at every level while the actual error grows like the hump once.
    """
    Sa, Fa = _double_double(Ms / 2.0**s, s)
    Sb, Fb = _double_double(Ms / 2.0 ** (s + 1), s + 1)
    with np.errstate(invalid="ignore"):
        ES = COMPARE_SAFETY * np.abs(Sa - Sb) + EPS * np.abs(Sa)
        EF = COMPARE_SAFETY * np.abs(Fa - Fb) + EPS * np.abs(Fa)
    return Sa, Fa, ES, EF


def expm1_bounded(M: np.ndarray, blocks: Any = None) -> Expm1:
    """``e^M - I`` and ``e^M`` of a checked square ``M`` with an error bound (module docstring); no warning.

    ``blocks`` (a function of an :class:`Expm1` returning the relative error
    estimate the caller cares about, e.g. of the ``Ad`` and ``Bd`` blocks)
    decides whether the double-double route is needed; by default the whole
    matrix's norm-wise estimate.
    """
    judge = blocks or (lambda r: relative_bound(r.S, r.E))
    d = _balance(M)
    Ms = M * (1.0 / d)[:, None] * d[None, :]
    s = _squarings(Ms)
    Xs = Ms / 2.0**s
    back = d[:, None] * (1.0 / d)[None, :]
    with np.errstate(over="ignore", invalid="ignore"):  # non-finite results are the caller's error
        S, F, E, EF = _double(Xs, s)
        r = Expm1(S * back, F * back, E * back, EF * back, False)
        if np.all(np.isfinite(F)) and not judge(r) <= DD_SWITCH:
            S2, F2, E2, EF2 = _compared(Ms, s)
            r2 = Expm1(S2 * back, F2 * back, E2 * back, EF2 * back, True)
            if np.all(np.isfinite(F2)) and judge(r2) < judge(r):
                r = r2
    return r


def _norm(X: np.ndarray) -> float:
    """Frobenius norm without overflow of the squares (scaled by the largest entry)."""
    m = float(np.max(np.abs(X))) if X.size else 0.0
    if m == 0.0 or not math.isfinite(m):
        return m
    return m * float(np.linalg.norm(X / m))


def _estimate(S: np.ndarray, E: np.ndarray) -> float:
    ns = _norm(S)
    ne = _norm(E)
    if not math.isfinite(ne):
        return math.inf
    return 0.0 if ne == 0 else ne / max(ns, np.finfo(float).tiny)


def relative_bound(X: np.ndarray, E: np.ndarray) -> float:
    """Norm-wise relative error bound ``||E||_F / ||X||_F`` (``inf`` when ``X`` is 0 and ``E`` is not)."""
    return _estimate(X, E)


def warn_if_inaccurate(what: str, bound: float, *, stacklevel: int = 3) -> None:
    """Issue an :class:`AccuracyWarning` when ``bound`` exceeds :data:`ACCURACY`."""
    if not bound <= ACCURACY:
        warnings.warn(
            f"{what}: estimated relative error {bound:.2g} exceeds {ACCURACY:g} (a strongly non-normal or "
            "large-norm matrix: the squaring amplifies round-off even in double-double arithmetic); "
            "the result may be inaccurate",
            AccuracyWarning,
            stacklevel=stacklevel,
        )


def expm1_scaled(M: Any) -> np.ndarray:
    """``expm(M) - I``, computed without ever adding 1 to small numbers (module docstring).

    Parameters
    ----------
    M : (N, N) array_like
        A finite real square matrix.

    Returns
    -------
    (N, N) ndarray
        ``e^M - I``, each entry accurate relative to its own size on the
        thesis models; norm-wise relative error estimated a posteriori.

    Raises
    ------
    InputError, DimensionError
        Text, complex, non-finite or non-square ``M``.
    NumericalError
        The result overflows (``e^M`` is not representable).

    Warns
    -----
    AccuracyWarning
        When the error estimate exceeds :data:`ACCURACY`.

    Examples
    --------
    >>> expm1_scaled([[1e-20]])
    array([[1.e-20]])
    >>> float(expm1_scaled([[0.0, 1.0], [0.0, 0.0]])[0, 1])
    1.0
    """
    M = as_square(M, "M")
    r = expm1_bounded(M)
    check_finite("expm(M) - I", r.S)
    warn_if_inaccurate("expm1_scaled", relative_bound(r.S, r.E))
    return r.S


def expm_scaled(M: Any) -> np.ndarray:
    """``expm(M)`` from :func:`expm1_scaled` (exact balancing, then ``I + (e^M - I)``).

    Parameters
    ----------
    M : (N, N) array_like
        A finite real square matrix.

    Returns
    -------
    (N, N) ndarray

    Raises
    ------
    InputError, DimensionError
        Text, complex, non-finite or non-square ``M``.
    NumericalError
        The result overflows (for example ``expm_scaled([[1000.0]])``).

    Warns
    -----
    AccuracyWarning
        When the error estimate exceeds :data:`ACCURACY`.

    Examples
    --------
    >>> expm_scaled([[0.0, 1.0], [-1.0, 0.0]]).round(6)
    array([[ 0.540302,  0.841471],
           [-0.841471,  0.540302]])
    """
    M = as_square(M, "M")
    r = expm1_bounded(M, lambda r: relative_bound(r.F, r.EF))
    check_finite("expm(M)", r.F)
    warn_if_inaccurate("expm_scaled", relative_bound(r.F, r.EF))
    return r.F
