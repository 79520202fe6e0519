"""Transmission zeros of a sampled plant, and what each one is (issues 11.4, 15.7).

The qLTR recovery (Chapter 4) drives closed-loop poles to the plant's
transmission zeros, so a zero outside the unit circle limits recovery: no
stable loop cancels it. A zero-order hold creates zeros of its own: a
continuous plant with ``m`` zeros and relative degree ``r`` sampled at ``ts``
has the ``m`` *intrinsic* zeros near ``exp(c_j ts)`` and ``r - 1`` *sampling*
zeros, which approach the roots of the Euler-Frobenius polynomial as
``ts -> 0`` (Astrom, Hagander & Sternby 1984): ``-1`` for ``r = 2``,
``-2 +- sqrt(3)`` for ``r = 3`` (one outside the unit circle), ... A
fractional input delay adds one more zero. :func:`classify_zeros` tells them
apart and says in one line what each means; the double integrator's zero at
exactly ``z = -1`` is expected and explained, not a warning.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import warnings

import numpy as np
import scipy.linalg as sla

from .._format import num, quantity
from .._result import Result
from .._tol import EPS, spacing_tol
from .._validate import SystemData, as_scalar
from ..errors import DimensionError, InputError
from ..lti import AccuracyWarning, c2d, state_scaling
from ._common import is_system, system_input

__all__ = ["ZeroInfo", "transmission_zeros", "classify_zeros", "ZERO_KINDS"]

#: The kinds of zero :func:`classify_zeros` names.
ZERO_KINDS = ("sampling", "continuous-rhp", "continuous-lhp", "delay", "integrator-pair(-1)")

#: A generalized eigenvalue ``alpha/beta`` of the Rosenbrock pencil is infinite
#: (not a zero) when ``|beta| <= INFINITE_REL |alpha|`` plus round-off of the
#: pencil: 1e-10 keeps zeros up to 1e10 times the pencil's scale.
INFINITE_REL = 1e-10

#: Round-off allowance of the pencil's ``beta`` (units of ``eps * |pencil|``).
PENCIL_ULPS = 500

#: A zero is outside the unit circle when ``|z| > 1 + OUTSIDE_TOL``, and is the
#: double integrator's ``-1`` when ``|z + 1| <= OUTSIDE_TOL`` (1e-9: sampled data
#: carry ~1e-15, and a zero 1e-9 off the circle is as good as on it).
OUTSIDE_TOL = 1e-9

#: Steps of the continuation in the input delay (from 0 to its fraction of a
#: sample) that tells the delay's zero from the sampling zeros; zeros move
#: smoothly with the delay, 32 steps keep each step well below their spacing.
DELAY_STEPS = 32

#: A continuation step matches each zero to its nearest successor when that one is
#: nearer than this fraction of the distance to the second nearest (no ambiguity);
#: otherwise the step is matched by the optimal assignment.
UNAMBIGUOUS = 0.5


def transmission_zeros(A: Any, B: Any = None, C: Any = None, D: Any = None) -> np.ndarray:
    """Finite transmission (invariant) zeros of a square system, largest modulus first.

    Generalized eigenvalues of the Rosenbrock pencil ``[[A, B], [C, D]] - z [[I, 0], [0, 0]]``
    in exact power-of-two scaled coordinates (:func:`dvsc.lti.state_scaling`),
    with ``B`` and ``C`` normalised; infinite eigenvalues are dropped.

    Parameters
    ----------
    A, B, C, D : array_like
        The system (``D`` defaults to zero), or a control system as ``A``.

    Returns
    -------
    numpy.ndarray
        Complex zeros, sorted by decreasing modulus.

    Raises
    ------
    DimensionError
        A non-square system (``p != m``): its zeros are not given by a square pencil.
    InputError
        Bad matrices.

    Examples
    --------
    >>> A = [[1.0, 4e-5], [0.0, 1.0]]  # ZOH double integrator, ts = 4e-5
    >>> transmission_zeros(A, [[8e-10], [4e-5]], [[1.0, 0.0]]).round(12)
    array([-1.+0.j])
    """
    sd = system_input(A, "sys") if (is_system(A) or isinstance(A, SystemData)) else system_input((A, B, C, D), "sys")
    A, B, C, D = sd.A, sd.B, sd.C, sd.D
    n, m = B.shape
    p = C.shape[0]
    if p != m:
        raise DimensionError(f"transmission_zeros needs a square system; got {p} outputs and {m} inputs")
    T = state_scaling(A, B, C)
    As = A / T[:, None] * T[None, :]
    Bs, Cs = B / T[:, None], C * T[None, :]
    bs = np.linalg.norm(Bs) or 1.0
    cs = np.linalg.norm(Cs) or 1.0
    M = np.block([[As, Bs / bs], [Cs / cs, D / (bs * cs)]])
    N = np.zeros_like(M)
    N[:n, :n] = np.eye(n)
    alpha, beta = sla.eigvals(M, N, homogeneous_eigvals=True)
    scale = max(np.linalg.norm(M, 1), 1.0)
    finite = np.abs(beta) > INFINITE_REL * np.abs(alpha) + PENCIL_ULPS * EPS * scale
    z = alpha[finite] / beta[finite]
    z = z[np.isfinite(z)]
    return z[np.argsort(-np.abs(z), kind="stable")]


@dataclass(frozen=True, repr=False)
class ZeroInfo(Result):
    """One zero of the sampled plant and what it is.

    Attributes
    ----------
    z : complex
        The zero (z-plane).
    s : complex
        Its s-plane equivalent ``log(z) / ts`` (rad/s; a zero on the negative
        real axis maps to the Nyquist frequency, ``Im s = pi/ts``).
    kind : str
        One of :data:`ZERO_KINDS`.
    outside_unit_circle : bool
        ``|z| > 1``: it limits loop recovery (no stable loop cancels it).
    explanation : str
        One line for the user.

    Examples
    --------
    >>> zi = classify_zeros(SystemData(np.array([[1.0, 1e-3], [0.0, 1.0]]), np.array([[5e-7], [1e-3]]),
    ...                                np.array([[1.0, 0.0]]), np.zeros((1, 1)), 1e-3))
    >>> zi[0].kind, zi[0].outside_unit_circle
    ('integrator-pair(-1)', False)
    """

    z: complex
    s: complex
    kind: str
    outside_unit_circle: bool
    explanation: str

    def to_dict(self) -> dict[str, Any]:
        return {"z": [self.z.real, self.z.imag], "s": [self.s.real, self.s.imag], "kind": self.kind,
                "outside_unit_circle": self.outside_unit_circle, "explanation": self.explanation}


def _ztext(z: complex) -> str:
    if abs(z.imag) <= spacing_tol(abs(z), 4):
        return num(z.real, 5)
    return f"{num(z.real, 4)} {'+' if z.imag > 0 else '-'} {num(abs(z.imag), 4)}j"


def _s_equivalent(z: complex, ts: float) -> complex:
    return complex(np.log(complex(z)) / ts) if z != 0 else complex(-np.inf)


def _limit_text(outside: bool) -> str:
    if outside:
        return "outside the unit circle: it limits loop recovery (no stable loop cancels it)"
    return "inside the unit circle: it does not limit recovery"


def _explain(kind: str, z: complex, s: complex, c: complex | None, ts: float, rdeg: int | None, delay: float) -> str:
    outside = abs(z) > 1 + OUTSIDE_TOL
    if kind == "integrator-pair(-1)":
        return (f"zero at z = -1 of the sampled double integrator (ZOH sampling zero of relative degree 2): "
                f"expected, on the unit circle at the Nyquist frequency {quantity(np.pi / ts, 'rad/s')}; "
                "no limitation below Nyquist")
    if kind in ("continuous-rhp", "continuous-lhp"):
        side = "right" if kind == "continuous-rhp" else "left"
        what = ("a genuine non-minimum-phase zero: it limits the achievable bandwidth to below about "
                f"{quantity(abs(c), 'rad/s')}" if kind == "continuous-rhp" else "minimum phase, no limitation")
        return f"{side}-half-plane zero of the continuous plant at s = {_ztext(c)} rad/s, sampled to z = {_ztext(z)}: {what}"
    if kind == "delay":
        frac = (delay / ts) % 1.0
        return (f"zero at z = {_ztext(z)} from the fractional input delay ({num(frac, 3)} sample): "
                + _limit_text(outside))
    rd = f" of a plant of relative degree {rdeg}" if rdeg else ""
    return (f"ZOH sampling zero at z = {_ztext(z)} (s-equivalent {_ztext(s)} rad/s), created by sampling{rd}: "
            + _limit_text(outside))


def _assignment(cost: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Minimum-cost assignment (rows, cols) of a rectangular cost matrix: the Hungarian method, O(n^2 m).

    As ``scipy.optimize.linear_sum_assignment`` (rows ascending, ``min(shape)``
    pairs), here because scipy.optimize costs ~0.1 s to import (measured) and
    ``dvsc check`` needs only this from it; the matrices are a few zeros wide.
    """
    cost = np.asarray(cost, dtype=float)
    flip = cost.shape[0] > cost.shape[1]
    c = cost.T if flip else cost
    n, m = c.shape
    u, v = np.zeros(n + 1), np.zeros(m + 1)
    p = np.zeros(m + 1, dtype=int)  # p[j]: row (1-based) assigned to column j; column 0 is the free root
    way = np.zeros(m + 1, dtype=int)
    for i in range(1, n + 1):
        p[0], j0 = i, 0
        minv = np.full(m + 1, np.inf)
        used = np.zeros(m + 1, dtype=bool)
        while True:
            used[j0] = True
            i0 = p[j0]
            free = ~used[1:]
            cur = c[i0 - 1] - u[i0] - v[1:]
            better = free & (cur < minv[1:])
            minv[1:][better] = cur[better]
            way[1:][better] = j0
            cand = np.where(free, minv[1:], np.inf)
            j1 = int(np.argmin(cand)) + 1
            delta = cand[j1 - 1]
            u[p[used]] += delta
            v[used] -= delta
            minv[~used] -= delta
            j0 = j1
            if p[j0] == 0:
                break
        while j0:
            j1 = way[j0]
            p[j0] = p[j1]
            j0 = j1
    cols = np.flatnonzero(p[1:])
    rows = p[1:][cols] - 1
    if flip:
        rows, cols = cols, rows
    order = np.argsort(rows, kind="stable")
    return rows[order], cols[order]


def _match(zd: np.ndarray, targets: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Optimal assignment of ``targets`` (z-plane) to zeros ``zd``: (indices into zd, indices into targets)."""
    if zd.size == 0 or targets.size == 0:
        return np.empty(0, int), np.empty(0, int)
    return _assignment(np.abs(zd[:, None] - targets[None, :]))


def _follow(cur: np.ndarray, nxt: np.ndarray) -> np.ndarray:
    """``nxt`` reordered to follow ``cur`` (one continuation step): nearest successors, else the assignment."""
    d = np.abs(cur[:, None] - nxt[None, :])
    if d.shape[1] > 1:
        part = np.partition(d, 1, axis=1)
        j = np.argmin(d, axis=1)
        if np.unique(j).size == j.size and np.all(part[:, 0] <= UNAMBIGUOUS * part[:, 1]):
            return nxt[j]
    i, j = _assignment(d)
    order = np.empty(cur.size, dtype=int)
    order[i] = j
    return nxt[order]


def _kinds_by_location(zd: np.ndarray) -> list[str]:
    """Without the continuous plant: negative real axis -> sampling, else continuous by ``|z|``."""
    kinds = []
    for z in zd:
        if z.real < 0 and abs(z.imag) <= spacing_tol(abs(z), PENCIL_ULPS):
            kinds.append("sampling")
        else:
            kinds.append("continuous-rhp" if abs(z) > 1 + OUTSIDE_TOL else "continuous-lhp")
    return kinds


def _reference_zeros(cd: SystemData, ts: float, cz: np.ndarray):
    """Zeros of the continuous plant sampled without delay, labelled intrinsic (matched to ``exp(c ts)``) or sampling.

    Returns ``(zs, kinds, cmap, (Ad, Bd))``; ``cz`` are the continuous plant's zeros.
    """
    Ad, Bd = c2d(cd.A, cd.B, ts)
    zs = transmission_zeros(Ad, Bd, cd.C, cd.D)
    kinds = ["sampling"] * zs.size
    cmap: dict[int, complex] = {}
    for a, b in zip(*_match(zs, np.exp(cz * ts))):
        kinds[a] = "continuous-rhp" if cz[b].real > 0 else "continuous-lhp"
        cmap[int(a)] = complex(cz[b])
    return zs, kinds, cmap, (Ad, Bd)


def _track_delay(cd: SystemData, ts: float, theta: float, zs: np.ndarray, kinds: list[str], cmap: dict,
                 sampled: tuple[np.ndarray, np.ndarray]):
    """Follow the zeros from delay 0 to ``theta`` samples: the one that starts at z = 0 is the delay's.

    With no delay the extra input state of :func:`dvsc.lti.c2d_delay` is
    decoupled and adds a zero at 0; as the delay grows that zero moves out
    (for a double integrator at 0.4 sample it is -0.11 while the sampling
    zero moves from -1 to -4), so nearness at the end would mislabel them.

    The delayed plants of the continuation are :func:`dvsc.lti.c2d_delay`'s
    ``[[Ad, B1], [0, 0]]``, ``[[B0], [I]]`` written with the undelayed
    ``(Ad, Bd)`` and ``Psi(tau) = int_0^tau e^{-A s} ds B``:
    ``B1 = Ad Psi(tau)`` (``e^{A (ts - tau)} int_0^tau e^{A s} ds B``) and
    ``B0 = Bd - B1``. ``[[e^{-A tau}, Psi(tau)], [0, I]]`` is a semigroup in
    ``tau``, so every step is one product with the first step's block (one
    discretization for the whole continuation, not two per step).
    """
    n, m = cd.B.shape
    Ad, Bd = sampled
    step = theta * ts / DELAY_STEPS
    with warnings.catch_warnings():  # the path only has to tell the zeros apart, not to 1e-12
        warnings.simplefilter("ignore", AccuracyWarning)
        Pd, Gd = c2d(-cd.A, cd.B, step)  # e^{-A step}, Psi(step)
    E = np.eye(n + m)
    Estep = np.eye(n + m)
    Estep[:n, :n], Estep[:n, n:] = Pd, Gd
    Cz = np.hstack([cd.C, np.zeros((cd.C.shape[0], m))])
    Aa = np.zeros((n + m, n + m))
    Aa[:n, :n] = Ad
    Ba = np.zeros((n + m, m))
    Ba[n:] = np.eye(m)
    cur = np.concatenate([zs, np.zeros(m, dtype=complex)])
    kinds = kinds + ["delay"] * m
    for _ in range(DELAY_STEPS):
        E = E @ Estep
        B1 = Ad @ E[:n, n:]
        Aa[:n, n:], Ba[:n] = B1, Bd - B1
        nxt = transmission_zeros(Aa, Ba, Cz, cd.D)
        if nxt.size != cur.size:
            continue  # a zero passing through infinity: keep the last labels
        cur = _follow(cur, nxt)
    return cur, kinds, dict(cmap)


def _kinds_from_continuous(zd: np.ndarray, cd: SystemData, ts: float, theta: float,
                           cz: np.ndarray) -> tuple[list[str], dict[int, complex]]:
    """Label ``zd`` by matching them to the zeros of the continuous plant sampled (and delayed) here."""
    ref, kinds, cmap, sampled = _reference_zeros(cd, ts, cz)
    if theta > 0:
        ref, kinds, cmap = _track_delay(cd, ts, theta, ref, kinds, cmap, sampled)
    out = ["sampling"] * zd.size
    cmatch: dict[int, complex] = {}
    for a, b in zip(*_match(zd, ref)):
        out[a] = kinds[b]
        if int(b) in cmap:
            cmatch[int(a)] = cmap[int(b)]
    return out, cmatch


def classify_zeros(
    discrete: Any, *, continuous: Any = None, delay: float = 0.0
) -> tuple[ZeroInfo, ...]:
    """Name each transmission zero of a sampled plant: sampling, continuous (rhp/lhp), delay, or the -1 pair.

    Parameters
    ----------
    discrete : SystemData, control.StateSpace or tuple (A, B, C[, D])
        The sampled (discrete) plant; a tuple needs ``SystemData`` or a system
        for its sample time.
    continuous : SystemData or control.StateSpace, optional
        The continuous plant it was sampled from. With it, zeros near
        ``exp(c ts)`` of a continuous zero ``c`` are "continuous-rhp/lhp",
        those of the same plant sampled without delay are "sampling", the
        rest "delay". Without it, zeros are named by location (negative real
        axis: sampling; else by ``|z|``).
    delay : float
        Input delay (s), ``0 <= delay``; only its fractional part creates a zero.

    Returns
    -------
    tuple of ZeroInfo
        Largest modulus first.

    Raises
    ------
    InputError
        A continuous ``discrete`` (or discrete ``continuous``), a negative delay.
    DimensionError
        A non-square plant.

    Examples
    --------
    >>> import control
    >>> P = control.ss(control.tf([1.0], [1.0, 0.0, 0.0, 0.0]))  # triple integrator
    >>> Pd = control.c2d(P, 0.01)
    >>> [(z.kind, round(z.z.real, 3), z.outside_unit_circle) for z in classify_zeros(Pd, continuous=P)]
    [('sampling', -3.732, True), ('sampling', -0.268, False)]
    """
    sd = system_input(discrete, "discrete", domain="discrete")
    cd = None if continuous is None else system_input(continuous, "continuous", domain="continuous")
    delay = as_scalar(delay, "delay")
    if delay < 0:
        raise InputError(f"delay must be >= 0 s; got {delay}")
    ts = float(sd.dt)
    zd = transmission_zeros(sd)
    cz = transmission_zeros(cd) if cd is not None else None
    kinds, cmatch = (_kinds_from_continuous(zd, cd, ts, (delay % ts) / ts, cz) if cd is not None
                     else (_kinds_by_location(zd), {}))
    for k, z in enumerate(zd):
        if kinds[k] == "sampling" and abs(z + 1) <= OUTSIDE_TOL:
            kinds[k] = "integrator-pair(-1)"
    rdeg = cd.A.shape[0] - cz.size if cd is not None else None
    out = []
    for k, z in enumerate(zd):
        z = complex(z)
        s = _s_equivalent(z, ts)
        c = cmatch.get(k)
        if c is None and kinds[k].startswith("continuous"):
            c = s  # named by location: its s-plane equivalent
        out.append(ZeroInfo(z, s, kinds[k], bool(abs(z) > 1 + OUTSIDE_TOL),
                            _explain(kinds[k], z, s, c, ts, rdeg, delay)))
    return tuple(out)
