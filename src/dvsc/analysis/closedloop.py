"""Closed-loop poles and stability of a loop, frequency grids, and the exact peak of a closed-loop gain.

A sharp closed-loop resonance (a pole at ``|z| = 0.9997``) is narrower than
the spacing of any practical fixed grid, so the peak of ``|S|`` is found by
refinement. Given a realization of the function, :func:`refine_peak`
certifies the peak by level sets (a ``2n x 2n`` eigenvalue problem says
where the function crosses a level, so nothing the grid missed escapes);
otherwise every local maximum of the grid and the frequency of every complex
closed-loop pole (bracketed by a few times its damping times its natural
frequency, the width of its resonance) is refined by Brent's method.
"""

from __future__ import annotations

from typing import Any, Callable

import numpy as np
import scipy.linalg

from .._format import num
from .._tol import EPS, spacing_tol
from .._validate import SystemData
from ..errors import InputError
from ..lti.scaling import state_scaling_unchecked

__all__ = ["unity_feedback_poles", "sensitivity_realization", "stability", "default_grid", "add_pole_points", "pole_features", "refine_peak",
           "level_crossings", "BOUNDARY_ULPS", "PEAK_BRACKET", "PEAK_SAMPLES", "PEAK_XTOL_REL", "PEAK_CERTIFY_DB",
           "LEVEL_CIRCLE_TOL"]

#: A pole within this many units of round-off of the stability boundary
#: (``|z| = 1`` or ``Re s = 0``) counts as on it, i.e. not stable: rounding
#: must not turn an integrator left in the closed loop into a stable pole.
BOUNDARY_ULPS = 100

#: Half-width of the bracket around a closed-loop pole's frequency, in units of
#: ``zeta * w_n`` (the half-power half-width of its resonance): the peak of
#: ``|S|`` sits within ~2 of them for light damping, 8 leave room for its skew.
PEAK_BRACKET = 8.0

#: A bracket never reaches below this fraction of the pole's frequency (nor above 1 + it).
MAX_BRACKET_FRACTION = 0.5

#: Points sampled in each bracket before the Brent step (the resonance is then
#: resolved by ~5 points per half-power width, so the best one is on its crest).
PEAK_SAMPLES = 41

#: Relative frequency tolerance of the Brent step: the peak value is then exact
#: to round-off (the crest is quadratic: a 1e-10 relative miss costs ~1e-14 dB
#: even for damping 1e-4).
PEAK_XTOL_REL = 1e-10

#: The level-set search certifies that no frequency of the span has ``f`` more than this (dB) above the
#: returned peak: a tenth of the 0.01 dB of issue 10.4, leaving the rest to the eigenvalues' rounding.
PEAK_CERTIFY_DB = 1e-3

#: Eigenvalues of the level-set pencil within this distance of the unit circle (``|Re s| / |s|`` in
#: continuous time) are taken as level crossings. QZ puts true crossings within 1e-11 of the circle on
#: most loops and within 1.4e-4 on the worst measured one (an ill-conditioned DVSC loop, 1e-5 below its
#: peak); a false candidate costs one evaluation of ``f`` and cannot hide a crossing, so the margin is wide.
LEVEL_CIRCLE_TOL = 1e-2

#: Level tests before the exhaustive refinement takes over (the iteration converges quadratically:
#: 1-3 tests on every loop measured).
LEVEL_ITERATIONS = 30

#: ``gamma^2 I - D'D`` with a condition number above ``LEVEL_RCOND / eps`` (``gamma`` practically a
#: singular value of ``D``) admits no level test: the exhaustive refinement answers.
LEVEL_RCOND = 1e-6

#: Points of the default logarithmic grid (plus those placed at the poles).
DEFAULT_POINTS = 4000

#: The default grid spans this factor below the slowest and above the fastest pole.
GRID_SPAN = 100.0

#: Span (rad/s) of the default grid of a loop without poles away from the origin.
STATIC_SPAN = (1e-3, 1e3)

#: A discrete default grid reaches at least this factor below the Nyquist frequency.
DISCRETE_DECADES = 1e6

#: Offsets (in units of ``zeta * w_n``) of the grid points added around each
#: complex pole, so that sharp resonances show on the grid (crossings included).
POLE_OFFSETS = np.array([-8.0, -4.0, -2.0, -1.0, -0.5, 0.0, 0.5, 1.0, 2.0, 4.0, 8.0])


def unity_feedback_poles(sd: SystemData) -> np.ndarray:
    """Poles of ``(I + L)^{-1}`` for a loop ``L`` given as a system (unity negative feedback).

    The closed-loop state matrix is ``A - B (I + D)^{-1} C``.

    Parameters
    ----------
    sd : SystemData
        The loop ``L`` (square).

    Returns
    -------
    numpy.ndarray
        Complex closed-loop poles.

    Raises
    ------
    InputError
        If ``I + D`` is singular: the feedback loop is not well posed.

    Examples
    --------
    >>> L = SystemData(np.array([[0.0]]), np.array([[1.0]]), np.array([[2.0]]), np.zeros((1, 1)), None)
    >>> unity_feedback_poles(L)  # 2/s in unity feedback: s = -2
    array([-2.+0.j])
    """
    p = sd.D.shape[0]
    ID = np.eye(p) + sd.D
    if np.linalg.matrix_rank(ID) < p:
        raise InputError("I + D is singular: unity feedback around this loop is not well posed (algebraic loop)")
    if sd.A.size == 0:
        return np.empty(0, dtype=complex)
    return np.linalg.eigvals(sd.A - sd.B @ np.linalg.solve(ID, sd.C)).astype(complex)


def sensitivity_realization(sd: SystemData) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """``(A, B, C, D)`` of ``S = (I + L)^{-1}`` for a loop ``L`` given as a system (unity negative feedback).

    With ``E = (I + D)^{-1}``: ``S = (A - B E C, B E, -E C, E)``; ``T = I - S``
    shares ``A`` and ``B`` (``C_T = E C``, ``D_T = I - E``).

    Parameters
    ----------
    sd : SystemData
        The loop ``L`` (square).

    Returns
    -------
    (A, B, C, D) : tuple of ndarray

    Raises
    ------
    InputError
        If ``I + D`` is singular.

    Examples
    --------
    >>> L = SystemData(np.array([[0.0]]), np.array([[1.0]]), np.array([[2.0]]), np.zeros((1, 1)), None)
    >>> [float(x[0, 0]) for x in sensitivity_realization(L)]  # S = s / (s + 2) = 1 - 2 / (s + 2)
    [-2.0, 1.0, -2.0, 1.0]
    """
    p = sd.D.shape[0]
    ID = np.eye(p) + sd.D
    if np.linalg.matrix_rank(ID) < p:
        raise InputError("I + D is singular: unity feedback around this loop is not well posed (algebraic loop)")
    E = np.linalg.inv(ID)
    return sd.A - sd.B @ E @ sd.C, sd.B @ E, -E @ sd.C, E


def _pole_text(lam: complex, dt: float | None) -> str:
    z = complex(lam)
    v = f"{num(z.real, 4)}" + (f" {'+' if z.imag >= 0 else '-'} {num(abs(z.imag), 4)}j" if z.imag != 0 else "")
    if dt is None:
        return f"s = {v}"
    return f"z = {v}, |z| = {num(abs(z), 6)}"


def stability(poles: Any, dt: float | None) -> tuple[bool, str | None]:
    """``(stable, reason)``: all poles strictly inside the unit circle (``dt``) or the left half plane.

    ``reason`` names the worst pole when not stable, e.g. ``"pole at z = 1.02,
    |z| = 1.02 outside the unit circle"``. Poles within :data:`BOUNDARY_ULPS`
    units of round-off of the boundary count as on it (not stable).

    Parameters
    ----------
    poles : array_like
        Closed-loop poles (z-plane for ``dt``, else s-plane).
    dt : float or None
        Sample time; None for continuous time.

    Returns
    -------
    (bool, str or None)

    Raises
    ------
    TypeError
        Non-numeric poles.

    Examples
    --------
    >>> stability([0.5, 0.9j], 0.1)
    (True, None)
    >>> stability([1.0], 0.1)[1]
    'pole at z = 1, |z| = 1 on the unit circle'
    """
    lam = np.asarray(poles, dtype=complex).ravel()
    if lam.size == 0:
        return True, None
    if dt is None:
        k = int(np.argmax(lam.real))
        scale = max(float(np.max(np.abs(lam))), 1.0)
        edge = lam[k].real >= -spacing_tol(scale, BOUNDARY_ULPS)
        where = "on the imaginary axis" if abs(lam[k].real) <= spacing_tol(scale, BOUNDARY_ULPS) else "in the right half plane"
    else:
        k = int(np.argmax(np.abs(lam)))
        edge = abs(lam[k]) >= 1.0 - spacing_tol(1.0, BOUNDARY_ULPS)
        where = "on the unit circle" if abs(abs(lam[k]) - 1.0) <= spacing_tol(1.0, BOUNDARY_ULPS) else "outside the unit circle"
    if not edge:
        return True, None
    return False, f"pole at {_pole_text(lam[k], dt)} {where}"


def pole_features(poles: Any, dt: float | None) -> tuple[np.ndarray, np.ndarray]:
    """``(w_d, zeta_wn)`` of the complex poles: damped frequency (rad/s) and ``zeta * w_n`` (1/s).

    Discrete poles are mapped by ``s = log(z) / dt``; real poles (no
    resonance at a finite frequency) and poles at the origin are left out.

    Parameters
    ----------
    poles : array_like
    dt : float or None

    Returns
    -------
    (w_d, zeta_wn) : tuple of ndarray

    Raises
    ------
    TypeError
        Non-numeric poles.

    Examples
    --------
    >>> wd, zw = pole_features([-0.1 + 10j, -0.1 - 10j, -3.0], None)
    >>> wd, zw
    (array([10.]), array([0.1]))
    """
    lam = np.asarray(poles, dtype=complex).ravel()
    if dt is not None:
        lam = lam[lam != 0]
        lam = np.log(lam) / dt
    lam = lam[np.isfinite(lam) & (lam.imag > 0)]
    return np.abs(lam.imag), np.abs(lam.real)


def default_grid(poles: Any, dt: float | None, *, points: int = DEFAULT_POINTS) -> np.ndarray:
    """A logarithmic grid spanning the poles (``GRID_SPAN`` beyond them; up to ``pi/dt`` for ``dt``).

    Grid points are added around every complex pole (see :data:`POLE_OFFSETS`).

    Parameters
    ----------
    poles : array_like
        Poles that should lie inside the span (open and closed loop).
    dt : float or None
        Sample time; the grid then ends at ``pi/dt``.
    points : int
        Points of the logarithmic part.

    Returns
    -------
    numpy.ndarray
        Ascending frequencies (rad/s).

    Raises
    ------
    TypeError
        Non-numeric poles.

    Examples
    --------
    >>> w = default_grid([-1.0 + 0j, -100.0], None, points=50)
    >>> float(w[0]), float(w[-1])
    (0.01, 10000.0)
    """
    lam = np.asarray(poles, dtype=complex).ravel()
    if dt is not None:
        lam = np.log(lam[lam != 0]) / dt
    mags = np.abs(lam[np.isfinite(lam)])
    mags = mags[mags > 0]
    lo = mags.min() / GRID_SPAN if mags.size else STATIC_SPAN[0]
    hi = mags.max() * GRID_SPAN if mags.size else STATIC_SPAN[1]
    if dt is not None:
        hi = np.pi / dt
        lo = min(lo, hi / DISCRETE_DECADES)
    w = np.logspace(np.log10(lo), np.log10(hi), points)
    return add_pole_points(w, poles, dt)


def add_pole_points(w: np.ndarray, poles: Any, dt: float | None) -> np.ndarray:
    """``w`` with points at and around each complex pole's frequency (inside the grid's span), sorted.

    Parameters
    ----------
    w : ndarray
        The grid (rad/s).
    poles : array_like
    dt : float or None

    Returns
    -------
    numpy.ndarray

    Raises
    ------
    TypeError
        Non-numeric poles.

    Examples
    --------
    >>> add_pole_points(np.array([1.0, 100.0]), [-0.01 + 10j, -0.01 - 10j], None).size
    13
    """
    wd, zw = pole_features(poles, dt)
    if wd.size == 0:
        return np.sort(w)
    extra = (wd[:, None] + POLE_OFFSETS[None, :] * np.maximum(zw, spacing_tol(1.0, 1) * wd)[:, None]).ravel()
    extra = extra[(extra >= w.min()) & (extra <= w.max())]
    return np.unique(np.concatenate([w, extra]))


def _brackets(poles: Any, dt: float | None, lo: float, hi: float) -> list[tuple[float, float]]:
    wd, zw = pole_features(poles, dt)
    out = []
    for f, h in zip(wd, zw):
        half = min(PEAK_BRACKET * max(h, spacing_tol(f, 4)), MAX_BRACKET_FRACTION * f)
        a, b = max(lo, f - half), min(hi, f + half)
        if b > a:
            out.append((a, b))
    return out


def refine_peak(
    f: Callable[[np.ndarray], np.ndarray],
    w: np.ndarray,
    fw: np.ndarray,
    poles: Any,
    dt: float | None,
    *,
    system: tuple | None = None,
) -> tuple[float, float]:
    """``(peak, w_peak)``: the maximum of ``f`` (``omega -> values``) over the grid's span ``[w[0], w[-1]]``.

    ``fw = f(w)`` on the grid ``w`` (ascending). With ``system = (A, B, C, D)``,
    a realization of the transfer function ``G`` with ``f = sigma_max(G)`` at
    ``z = exp(j w dt)`` (``s = j w`` for ``dt=None``), the peak is found and
    **certified** by level sets (below); without it every local maximum of the
    grid and every complex pole's bracket is refined (the exhaustive
    :func:`_refine_all_maxima`, also the fallback where a level test fails).

    The level-set rule (Boyd, Balakrishnan and Kabamba 1989; Bruinsma and
    Steinbuch 1990). For ``gamma`` not a singular value of ``D``, let
    ``R = gamma^2 I - D'D``, ``Ab = A + B R^-1 D'C``, ``P = B R^-1 B'`` and
    ``Q = C'(I + D R^-1 D')C``. If ``gamma`` is a singular value of
    ``G(e^{j theta})`` (``A`` without eigenvalues there), with
    ``G' G u = gamma^2 u``, ``x = (zI - A)^-1 B u`` and
    ``q = (z^-1 I - A')^-1 C'(Cx + Du)`` the vector ``[x; q]`` is nonzero (else
    ``gamma`` were a singular value of ``D``) and
    ``[[Ab, P], [0, I]] v = z [[I, 0], [Q, Ab']] v`` at ``z = e^{j theta}``
    (continuous time: ``[[Ab, P], [-Q, -Ab']] v = s v`` at ``s = j w``).
    So every frequency where some singular value of ``G`` crosses ``gamma``
    is the angle of a unit-circle eigenvalue of that pencil. Take ``X``, the
    angles in the span of every eigenvalue within :data:`LEVEL_CIRCLE_TOL` of
    the circle (extra points do no harm). Between two consecutive points of
    ``X`` plus the span's ends, ``f - gamma`` is continuous without zeros,
    so of one sign: probing each interval's midpoint (and the points of ``X``)
    decides where ``f > gamma``. If no probe exceeds ``gamma``, then
    ``f <= gamma`` on the whole span. The iteration: ``best`` = the grid's
    maximum polished by Brent's method; test ``gamma = best *
    10^(PEAK_CERTIFY_DB / 20)``; while some probe exceeds it, polish that
    probe's interval (Brent) into the new ``best`` and test again. On exit no
    frequency of the span has ``f`` more than :data:`PEAK_CERTIFY_DB` above
    the returned peak (a tenth of the 0.01 dB promised by issue 10.4), whatever
    the grid missed, however lightly damped the mode; the cost is one
    ``2n x 2n`` eigenvalue problem per test (1-3 tests on every loop measured),
    not one Brent search per grid maximum.

    Parameters
    ----------
    f : callable
        ``omega (ndarray) -> values (ndarray)``, e.g. ``sigma_max(S)``.
    w, fw : ndarray
        Grid and ``f`` on it.
    poles : array_like
        Closed-loop poles (their resonances are bracketed by the exhaustive refinement).
    dt : float or None
    system : tuple (A, B, C, D), optional
        A realization of the function whose largest singular value ``f`` is (same ``dt``).

    Returns
    -------
    (peak, w_peak) : tuple of float

    Raises
    ------
    ValueError
        From ``f`` on bad frequencies.

    Examples
    --------
    >>> f = lambda x: 1.0 / np.abs(10.0 - x**2 + 0.02j * x)  # a resonance at sqrt(10), damping 0.003
    >>> w = np.linspace(0.1, 10.0, 50)
    >>> round(refine_peak(f, w, f(w), [-0.01 + np.sqrt(10 - 1e-4) * 1j], None)[0], 3)
    15.811
    >>> G = (np.array([[0.0, 1.0], [-10.0, -0.02]]), np.array([[0.0], [1.0]]), np.array([[1.0, 0.0]]), np.zeros((1, 1)))
    >>> round(refine_peak(f, w, f(w), [], None, system=G)[0], 3)  # the same function, certified by level sets
    15.811
    """
    if system is not None and w.size > 1:
        try:
            found = _certified_peak(f, w, fw, system, dt)
        except np.linalg.LinAlgError:  # QZ did not converge: the exhaustive search still answers
            found = None
        if found is not None:
            return found
    return _refine_all_maxima(f, w, fw, poles, dt)


def _refine_all_maxima(
    f: Callable[[np.ndarray], np.ndarray],
    w: np.ndarray,
    fw: np.ndarray,
    poles: Any,
    dt: float | None,
) -> tuple[float, float]:
    """The exhaustive refinement: every local maximum of the grid and the bracket of every complex pole.

    Candidates: every local maximum of the grid (refined between its
    neighbours) and the best of :data:`PEAK_SAMPLES` points in the bracket of
    every complex pole in the grid's span; each candidate is polished by
    bounded Brent maximisation. Kept for functions given without a
    realization, as the fallback of the level-set search and as the
    reference of ``benchmarks/bench_margins.py``.
    """
    fw = np.where(np.isfinite(fw), fw, -np.inf)
    lo, hi = float(w[0]), float(w[-1])
    i = np.flatnonzero((fw[1:-1] >= fw[:-2]) & (fw[1:-1] >= fw[2:])) + 1 if w.size > 2 else np.array([], int)
    brackets = [(float(w[k - 1]), float(w[k + 1])) for k in i]
    k0 = int(np.argmax(fw))
    if k0 in (0, w.size - 1) and w.size > 1:  # a maximum at the grid's end: refine beside it
        brackets.append((float(w[max(k0 - 1, 0)]), float(w[min(k0 + 1, w.size - 1)])))
    pb = _brackets(poles, dt, lo, hi)
    if pb:
        xs = np.concatenate([np.linspace(a, b, PEAK_SAMPLES) for a, b in pb])
        ys = np.where(np.isfinite(v := f(xs)), v, -np.inf).reshape(len(pb), PEAK_SAMPLES)
        for j, (a, b) in enumerate(pb):
            x = np.linspace(a, b, PEAK_SAMPLES)
            m = int(np.argmax(ys[j]))
            brackets.append((float(x[max(m - 1, 0)]), float(x[min(m + 1, PEAK_SAMPLES - 1)])))
    best_v, best_w = float(fw[k0]), float(w[k0])
    for a, b in brackets:
        v, x = _maximise(f, a, b)
        if v > best_v:
            best_v, best_w = v, x
    return best_v, best_w


def _finite(v: np.ndarray) -> np.ndarray:
    return np.where(np.isfinite(v), v, -np.inf)


def _certified_peak(f: Callable, w: np.ndarray, fw: np.ndarray, system: tuple, dt: float | None):
    """The level-set search of :func:`refine_peak`; None where a level test cannot be made."""
    A, B, C, D = (np.asarray(x, dtype=float) for x in system)
    if A.size:
        T = state_scaling_unchecked(A, B, C)  # power-of-two balancing: exact, and the pencil keeps its digits
        A, B, C = A / T[:, None] * T[None, :], B / T[:, None], C * T[None, :]
    fw = _finite(np.asarray(fw, dtype=float))
    lo, hi = float(w[0]), float(w[-1])
    k0 = int(np.argmax(fw))
    best, wb = float(fw[k0]), float(w[k0])
    if not np.isfinite(best):
        return None
    v, x = _maximise(f, float(w[max(k0 - 1, 0)]), float(w[min(k0 + 1, w.size - 1)]))
    if v > best:
        best, wb = v, x
    lift = 10.0 ** (PEAK_CERTIFY_DB / 20.0)
    for _ in range(LEVEL_ITERATIONS):
        gamma = best * lift
        x = level_crossings(A, B, C, D, dt, gamma, lo, hi)
        if x is None:
            return None
        pts = np.unique(np.concatenate([[lo], x, [hi]]))
        probe = np.concatenate([x, 0.5 * (pts[:-1] + pts[1:])])
        if probe.size == 0:
            return best, wb
        fp = _finite(np.asarray(f(probe), dtype=float))
        j = int(np.argmax(fp))
        if not fp[j] > gamma:
            return best, wb  # certified: f <= gamma on the whole span
        kl, kr = np.searchsorted(pts, probe[j], side="left"), np.searchsorted(pts, probe[j], side="right")
        a, b = float(pts[max(kl - 1, 0)]), float(pts[min(kr, pts.size - 1)])  # the probe's neighbours in X
        v, x = _maximise(f, a, b)
        best, wb = (v, x) if v > fp[j] else (float(fp[j]), float(probe[j]))
    return None


def level_crossings(A: np.ndarray, B: np.ndarray, C: np.ndarray, D: np.ndarray, dt: float | None,
                    gamma: float, lo: float, hi: float) -> np.ndarray | None:
    """Frequencies in ``(lo, hi)`` where a singular value of ``G = (A, B, C, D)`` may cross ``gamma``.

    The angles (``dt``) or imaginary parts of the eigenvalues of the level-set
    pencil of :func:`refine_peak` within :data:`LEVEL_CIRCLE_TOL` of the unit
    circle (of the imaginary axis, relative to ``|s|``): a superset of the
    crossings. None where ``gamma`` is (nearly) a singular value of ``D`` or
    the eigenvalues are not finite numbers.

    Parameters
    ----------
    A, B, C, D : ndarray
        The realization (float).
    dt : float or None
    gamma : float
        The level.
    lo, hi : float
        The span (rad/s).

    Returns
    -------
    ndarray or None
        Ascending frequencies (rad/s).

    Raises
    ------
    numpy.linalg.LinAlgError
        QZ or the eigenvalue iteration did not converge.

    Examples
    --------
    >>> A, B, C, D = np.array([[-1.0]]), np.array([[1.0]]), np.array([[1.0]]), np.zeros((1, 1))
    >>> level_crossings(A, B, C, D, None, 1 / np.sqrt(2), 0.1, 10.0)  # |1/(jw + 1)| = 1/sqrt(2) at w = 1
    array([1.])
    """
    n, m, p = A.shape[0], B.shape[1], C.shape[0]
    R = gamma * gamma * np.eye(m) - D.T @ D
    if np.linalg.cond(R) * EPS > LEVEL_RCOND:  # gamma is a singular value of D: no pencil
        return None
    RD = np.linalg.solve(R, D.T @ C)
    Ab = A + B @ RD
    P = B @ np.linalg.solve(R, B.T)
    Q = C.T @ C + (C.T @ D) @ RD
    if dt is None:
        s = np.linalg.eigvals(np.block([[Ab, P], [-Q, -Ab.T]]))
        if not np.all(np.isfinite(s)):
            return None
        near = np.abs(s.real) <= LEVEL_CIRCLE_TOL * np.abs(s)
        x = np.abs(s.imag[near])
    else:
        I, Z = np.eye(n), np.zeros((n, n))
        alpha, beta = scipy.linalg.eigvals(np.block([[Ab, P], [Z, I]]), np.block([[I, Z], [Q, Ab.T]]),
                                           homogeneous_eigvals=True, check_finite=False)
        if not (np.all(np.isfinite(alpha)) and np.all(np.isfinite(beta))):
            return None
        fin = np.abs(beta) > EPS * np.abs(alpha)  # the others are infinite (A singular)
        z = alpha[fin] / beta[fin]
        near = np.abs(np.abs(z) - 1.0) <= LEVEL_CIRCLE_TOL
        x = np.abs(np.angle(z[near])) / dt
    return np.unique(x[(x > lo) & (x < hi)])


def _maximise(f: Callable[[np.ndarray], np.ndarray], a: float, b: float) -> tuple[float, float]:
    if not b > a:
        return -np.inf, a
    # scipy.optimize costs ~0.1 s to import (measured): loaded only where a peak is refined, not by `dvsc check`
    import scipy.optimize

    c = 0.5 * (a + b)  # searched as an offset from the middle: Brent's sqrt(eps)|x| term then scales with the bracket

    def neg(u: float) -> float:
        v = float(f(np.array([c + u]))[0])
        return -v if np.isfinite(v) else np.inf

    res = scipy.optimize.minimize_scalar(neg, bounds=(a - c, b - c), method="bounded",
                                         options={"xatol": PEAK_XTOL_REL * b})
    return -float(res.fun), float(c + res.x)
