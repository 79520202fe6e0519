"""Batched frequency responses ``C (sI - A)^{-1} B + D`` of many systems at many frequencies.

Continuous systems are evaluated at ``s = j w``, discrete ones at
``z = exp(j w dt)``. Discrete systems are evaluated in the *delta form*

    z I - A = d I - (A - I),    d = z - 1 = expm1(j w dt),

so that a pole near ``z = 1`` (an integrator, any slow mode of a fast
sampled plant) keeps its digits: ``A - I`` is formed once from the data
(exactly, for the diagonal entries near 1), its entries are of the size of
``dt`` times the continuous ones, and ``d`` is computed without the
cancellation of ``exp(j w dt) - 1``. With ``A`` itself, the orthogonal
reduction perturbs a pole at 1 by ``eps |A|``, which at ``w dt = 1e-7`` (the
RPV of Example 3.1 at 1e-3 rad/s) costs eight digits.

Each system is balanced once by the exact power-of-two state scaling of
the balancing routine of :mod:`dvsc.lti.scaling` and reduced once to Hessenberg form;
every frequency then costs an O(n^2) Hessenberg solve in a compiled batch
(:mod:`dvsc.lti.freqresp_kernel`), refined in the original coordinates where
an a-posteriori estimate says the plain solve could be off by more than
:data:`~dvsc.lti.freqresp_kernel.REFINE_ABOVE`. Small evaluations (at most
:data:`SMALL_POINTS` system-frequency pairs, e.g. one frequency of a
crossover search) run the same algorithm in numpy, always refined, so they
neither import nor compile numba.
"""

from __future__ import annotations

import warnings
from typing import Any

import numpy as np
import scipy.linalg

from ..errors import DimensionError
from .freqresp_points import as_dt, as_omega, check_systems, evaluation_points, shifted_points
from .scaling import _balance_vector

__all__ = [
    "freqresp",
    "sigma",
    "singular_values",
    "evaluation_points",
    "shifted_points",
    "ReducedSystems",
    "as_omega",
    "as_dt",
    "check_systems",
    "SMALL_POINTS",
]

#: Evaluations of at most this many (system, frequency) pairs run in numpy
#: (no numba import or compile; one dense LAPACK solve per point is cheaper
#: than the kernel's dispatch for a handful of points).
SMALL_POINTS = 64

# Flags of ReducedSystems.evaluate (the kernel's values; repeated here so that
# importing this module does not import numba)
POINT_PLAIN, POINT_REFINED, POINT_SINGULAR = 0, 1, 2


# --------------------------------------------------------------------------
# the reduced form
# --------------------------------------------------------------------------


def _scaling(E: np.ndarray, B: np.ndarray, C: np.ndarray) -> np.ndarray:
    """Power-of-two state scaling balancing ``[[E, B], [C, 0]]`` (as :func:`~dvsc.lti.scaling.state_scaling`).

    The block matrix is built here and handed to the balancing routine of
    :mod:`dvsc.lti.scaling` directly: the data are already checked, and the
    public wrapper's validation (40 us a system, measured) is a fifth of the
    whole reduction of a 14-state system. Complex data are balanced by their
    moduli (gebal measures complex entries by size as well).
    """
    n, m, p = E.shape[0], B.shape[1], C.shape[0]
    M = np.zeros((n + m + p, n + m + p))
    M[:n, :n] = np.abs(E) if np.iscomplexobj(E) else E
    M[:n, n:n + m] = np.abs(B) if np.iscomplexobj(B) else B
    M[n + m:, :n] = np.abs(C) if np.iscomplexobj(C) else C
    return _balance_vector(M)[:n]


class ReducedSystems:
    """A stack of systems balanced and reduced once, evaluated at any frequencies.

    ``ReducedSystems(A, B, C, D, dt=dt)(omega)`` equals
    :func:`freqresp` ``(A, B, C, D, omega, dt=dt)`` bit for bit (it is how
    that function is computed), but the balancing, the delta shift, the
    Hessenberg reduction are done once, so repeated
    evaluations (the Brent refinement of crossovers, margins, peaks) cost
    only the O(n^2) solves.

    Parameters
    ----------
    A, B, C, D : array_like
        As in :func:`freqresp` (leading batch dimensions broadcast).
    dt : float, optional
        Sample time (s); ``None`` for continuous time.

    Examples
    --------
    >>> red = ReducedSystems([[1.0]], [[1e-4]], [[1.0]], dt=1e-4)  # integrator 1e-4/(z - 1)
    >>> G = red([1.0, 10.0])
    >>> G.shape, bool(abs(abs(G[0, 0, 0]) - 1.0) < 1e-8)
    ((2, 1, 1), True)
    """

    __slots__ = ("Hq", "Bq", "Cq", "Q", "Es", "Bs", "Cs", "normE", "D", "batch", "p", "m", "dt")

    def __init__(self, A: Any, B: Any, C: Any, D: Any | None = None, *, dt: float | None = None) -> None:
        A, B, C, D = check_systems(A, B, C, D)
        self._setup(A, B, C, D, as_dt(dt))

    @classmethod
    def _checked(cls, A, B, C, D, dt) -> "ReducedSystems":
        self = cls.__new__(cls)
        self._setup(A, B, C, D, dt)
        return self

    def _setup(self, A: np.ndarray, B: np.ndarray, C: np.ndarray, D: np.ndarray, dt: float | None) -> None:
        n = A.shape[-1]
        p, m = C.shape[-2], B.shape[-1]
        try:
            batch = np.broadcast_shapes(A.shape[:-2], B.shape[:-2], C.shape[:-2], D.shape[:-2])
        except ValueError:
            raise DimensionError(
                f"batch dimensions of A {A.shape[:-2]}, B {B.shape[:-2]}, C {C.shape[:-2]} "
                f"and D {D.shape[:-2]} do not broadcast"
            ) from None
        nb = int(np.prod(batch)) if batch else 1
        Ab = np.broadcast_to(A, batch + (n, n)).reshape(nb, n, n)
        Bb = np.broadcast_to(B, batch + (n, m)).reshape(nb, n, m)
        Cb = np.broadcast_to(C, batch + (p, n)).reshape(nb, p, n)
        dtype = np.result_type(Ab, Bb, Cb, float)
        self.Hq = np.empty((nb, n, n), dtype=dtype)
        self.Q = np.empty((nb, n, n), dtype=dtype)
        self.Es = np.empty((nb, n, n), dtype=dtype)
        self.Bq = np.empty((nb, n, m), dtype=dtype)
        self.Bs = np.empty((nb, n, m), dtype=dtype)
        self.Cq = np.empty((nb, p, n), dtype=dtype)
        self.Cs = np.empty((nb, p, n), dtype=dtype)
        self.normE = np.empty(nb)
        eye = np.eye(n)
        for k in range(nb):  # one reduction per system, never per frequency
            E = Ab[k] if dt is None else Ab[k] - eye  # delta form for discrete time
            T = _scaling(E, Bb[k], Cb[k])
            Es, Bs, Cs = E / T[:, None] * T[None, :], Bb[k] / T[:, None], Cb[k] * T[None, :]
            if n <= 2:
                Hk, Qk = Es, eye
            else:
                Hk, Qk = scipy.linalg.hessenberg(Es, calc_q=True)
            self.Hq[k], self.Q[k], self.Es[k] = Hk, Qk, Es
            self.Bs[k], self.Cs[k] = Bs, Cs
            self.Bq[k] = np.conj(Qk).T @ Bs
            self.Cq[k] = Cs @ Qk
            self.normE[k] = np.linalg.norm(Es)
        self.D = np.broadcast_to(D, batch + (p, m)).reshape(nb, 1, p, m)
        self.batch, self.p, self.m, self.dt = batch, p, m, dt

    def evaluate(self, omega: Any) -> tuple[np.ndarray, np.ndarray]:
        """Responses and per-point flags at the frequencies ``omega`` (rad/s).

        Returns
        -------
        G : ndarray, complex, shape ``batch + (len(omega), p, m)``
        flags : ndarray of int8, shape ``batch + (len(omega),)``
            0: plain Hessenberg solve; 1: refined in the original
            coordinates; 2: the frequency is on a pole (every entry ``inf``).
        """
        return self.at_shifted(shifted_points(omega, dt=self.dt), flags=True)

    def __call__(self, omega: Any) -> np.ndarray:
        """Complex array ``batch + (len(omega), p, m)``, as :func:`freqresp`."""
        return self.at_shifted(shifted_points(omega, dt=self.dt))

    def at_points(self, s: np.ndarray) -> np.ndarray:
        """The responses at points ``s = j w`` or ``z`` (see :func:`evaluation_points`).

        For discrete systems ``z - 1`` is formed here by subtraction; pass
        frequencies to :meth:`__call__` instead where ``z`` is near 1.
        """
        s = np.asarray(s, dtype=complex).reshape(-1)
        return self.at_shifted(s if self.dt is None else s - 1.0)

    def at_shifted(self, d: np.ndarray, *, flags: bool = False) -> Any:
        """Responses at shifted points ``d`` (``s``, or ``z - 1`` in discrete time)."""
        d = np.asarray(d, dtype=complex).reshape(-1)
        nb = self.Hq.shape[0]
        if nb * d.size <= SMALL_POINTS:
            G, fl = _solve_numpy(self, d)
        else:
            # numba (0.28 s to import, measured) is loaded only for batches that use the kernel
            from .freqresp_kernel import solve_points

            G, fl = solve_points(self.Hq, self.Bq, self.Cq, self.Q, self.Es, self.Bs, self.Cs, self.normE, d)
        G = G + self.D  # inf at a pole stays inf
        G = G.reshape(self.batch + (d.size, self.p, self.m))
        return (G, fl.reshape(self.batch + (d.size,))) if flags else G


def _solve_numpy(red: ReducedSystems, d: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """The kernel's algorithm for a few points, every point refined once (batched LAPACK solves)."""
    nb, n, _ = red.Hq.shape
    G = np.zeros((nb, d.size, red.p, red.m), dtype=complex)
    fl = np.full((nb, d.size), POINT_REFINED, dtype=np.int8)
    if n == 0 or d.size == 0:
        return G, fl
    M = d[None, :, None, None] * np.eye(n) - red.Hq[:, None]  # (nb, nw, n, n)
    rhs = np.broadcast_to(red.Bq[:, None], M.shape[:-1] + (red.m,)).astype(complex)
    try:
        Xq = np.linalg.solve(M, rhs)
        singular = np.zeros(M.shape[:-2], dtype=bool)
    except np.linalg.LinAlgError:  # some point is exactly on a pole: find it, solve the others
        singular = _singular_points(M)
        M = np.where(singular[..., None, None], np.eye(n), M)
        Xq = np.linalg.solve(M, rhs)
    Q = red.Q[:, None]
    Qh = np.conj(np.swapaxes(red.Q, -1, -2))[:, None]
    X = Q @ Xq
    r = red.Bs[:, None] - d[None, :, None, None] * X + red.Es[:, None] @ X
    X = X + Q @ np.linalg.solve(M, Qh @ r)
    G = red.Cs[:, None] @ X
    G[singular] = np.inf
    fl[singular] = POINT_SINGULAR
    return G, fl


def _singular_points(M: np.ndarray) -> np.ndarray:
    """Which matrices of a stack have an exact zero pivot in LU with partial pivoting (a pole)."""
    out = np.zeros(M.shape[:-2], dtype=bool)
    for idx in np.ndindex(*M.shape[:-2]):
        if np.all(np.isfinite(M[idx])):
            with warnings.catch_warnings():  # an exact zero pivot is the answer here, not a problem
                warnings.simplefilter("ignore", scipy.linalg.LinAlgWarning)
                lu = scipy.linalg.lu_factor(M[idx], check_finite=False)
            out[idx] = bool(np.any(lu[0].diagonal() == 0))
        else:
            out[idx] = True
    return out


# --------------------------------------------------------------------------
# public evaluation
# --------------------------------------------------------------------------


def freqresp(A: Any, B: Any, C: Any, D: Any | None, omega: Any, *, dt: float | None = None) -> np.ndarray:
    """Frequency response ``C (sI - A)^{-1} B + D`` of one or many systems.

    Parameters
    ----------
    A, B, C, D : array_like
        State-space matrices, shapes ``(..., n, n)``, ``(..., n, m)``,
        ``(..., p, n)`` and ``(..., p, m)``; leading (batch) dimensions
        broadcast against each other, so many designs are evaluated in one
        call. ``D`` may be ``None`` (zero).
    omega : array_like
        Frequencies in rad/s (1-D, any order).
    dt : float, optional
        Sample time (s); ``None`` for continuous time (``s = j w``), else the
        response is evaluated at ``z = exp(j w dt)``.

    Returns
    -------
    numpy.ndarray
        Complex, shape ``(..., len(omega), p, m)``. At a frequency that is a
        pole (``zI - A`` singular, e.g. ``w = 0`` with an integrator) every
        entry of that frequency is ``inf``.

    Raises
    ------
    InputError
        Non-numeric or non-finite data, negative frequencies, a bad ``dt``.
    DimensionError
        Shapes that do not fit or batch dimensions that do not broadcast.

    Notes
    -----
    Accuracy: each point is the Hessenberg solve of the balanced delta form,
    refined once in the original coordinates where the a-posteriori estimate
    exceeds 1e-12 (see :mod:`dvsc.lti.freqresp_kernel`). Measured against
    50-digit arithmetic on the integrator-augmented discrete RPV
    (``ts = 1e-4``, 1e-3 ... 1e5 rad/s): worst singular value 1e-14
    relative; the plain Hessenberg route of ``A`` lost 4.7e-9 at 1e-3 rad/s.

    Examples
    --------
    >>> G = freqresp([[0.0, 1.0], [-1.0, -0.2]], [[0.0], [1.0]], [[1.0, 0.0]], None, [0.1, 1.0])
    >>> G.shape
    (2, 1, 1)
    >>> round(float(abs(G[1, 0, 0])), 12)  # resonance of damping 0.1: |G(j)| = 1/0.2
    5.0
    """
    A, B, C, D = check_systems(A, B, C, D)
    d = shifted_points(omega, dt=dt)
    return ReducedSystems._checked(A, B, C, D, as_dt(dt)).at_shifted(d)


def singular_values(G: Any) -> np.ndarray:
    """Singular values (descending) of each matrix in a stack ``(..., p, m)``.

    1x1 and 2x2 stacks use closed forms accurate to a few units of
    round-off relative to the largest singular value (the 2x2 form uses
    ``sigma_max^2 = (a + d + hypot(a - d, 2|b|)) / 2`` of ``G^H G`` and
    ``sigma_min = |det G| / sigma_max``); larger ones call LAPACK's SVD. A
    matrix with a non-finite entry (a frequency on a pole) gets ``inf``
    singular values.

    Parameters
    ----------
    G : array_like
        Stack ``(..., p, m)``.

    Returns
    -------
    numpy.ndarray
        ``(..., min(p, m))``, descending.

    Raises
    ------
    numpy.linalg.LinAlgError
        If LAPACK's SVD does not converge (finite data: practically never).

    Examples
    --------
    >>> singular_values(np.array([[[3.0, 0.0], [0.0, -4.0]]]))
    array([[4., 3.]])
    """
    G = np.asarray(G)
    p, m = G.shape[-2:]
    bad = ~np.all(np.isfinite(G), axis=(-2, -1))
    Gf = np.where(bad[..., None, None], 0.0, G) if np.any(bad) else G
    if p == 1 and m == 1:
        sv = np.abs(Gf[..., 0, :])
    elif p == 2 and m == 2:
        g11, g12, g21, g22 = Gf[..., 0, 0], Gf[..., 0, 1], Gf[..., 1, 0], Gf[..., 1, 1]
        a = np.abs(g11) ** 2 + np.abs(g21) ** 2
        dd = np.abs(g12) ** 2 + np.abs(g22) ** 2
        b = np.abs(np.conj(g11) * g12 + np.conj(g21) * g22)
        with np.errstate(all="ignore"):
            smax = np.sqrt(0.5 * (a + dd + np.hypot(a - dd, 2 * b)))
            smin = np.abs(g11 * g22 - g12 * g21) / smax
        smin = np.where(smax == 0, 0.0, smin)
        sv = np.stack([smax, smin], axis=-1)
    else:
        sv = np.linalg.svd(Gf, compute_uv=False)
    if np.any(bad):
        sv = np.where(bad[..., None], np.inf, sv)
    return sv


def sigma(A: Any, B: Any, C: Any, D: Any | None, omega: Any, *, dt: float | None = None) -> np.ndarray:
    """Singular values of :func:`freqresp`: shape ``(..., len(omega), min(p, m))``, descending.

    Parameters
    ----------
    A, B, C, D : array_like
        As :func:`freqresp`.
    omega : array_like
        Frequencies (rad/s).
    dt : float, optional
        Sample time (s); ``None`` for continuous time.

    Raises
    ------
    InputError, DimensionError
        As :func:`freqresp`.

    Returns
    -------
    numpy.ndarray
        Real, ``inf`` at a frequency on a pole.

    Examples
    --------
    >>> sv = sigma(np.zeros((2, 2)), np.eye(2), np.diag([1.0, 2.0]), None, [1.0])
    >>> sv.round(12)
    array([[2., 1.]])
    """
    return singular_values(freqresp(A, B, C, D, omega, dt=dt))
