"""Gain and phase margins and the exact peak sensitivity of a SISO loop (issue 10.4).

The loop ``L`` (unity negative feedback) is evaluated on a logarithmic grid
with points added at and around every lightly damped pole (open and closed
loop), with the balanced Hessenberg evaluator of :mod:`dvsc.lti.freqresp`
(no polynomials, so badly scaled plants such as the disk drive keep their
digits). Every crossing found on the grid is solved to full precision
(Brent's method on ``log|L|`` for gain crossovers, on ``Im L`` for phase
crossovers) and the peak of ``|S| = 1/|1 + L|`` is found and certified by
level sets on a realization of ``S`` (:func:`dvsc.analysis.closedloop.refine_peak`:
no frequency of the grid's span is more than 0.001 dB above it).

Headline figures (as a drive engineer reads them): the phase margin ``pm``
at the **first (lowest) gain crossover** ``wcp``, and the gain margin ``gm``
at the **first phase crossover above it** ``wcg``; every crossing is listed
in ``gain_crossings`` / ``phase_crossings``. An unstable closed loop has no
margins: ``gm``, ``pm`` and the peak sensitivity are ``None``,
``unstable_reason`` names the pole, and :meth:`Margins.summary` says so
first.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any, Callable

import numpy as np

from .._format import db as fmt_db
from .._format import deg as fmt_deg
from .._format import quantity
from .._result import Result
from .._tol import spacing_tol
from .._validate import SystemData
from ..errors import DimensionError, InputError
from ..lti.freqresp import ReducedSystems, as_dt, as_omega
from ._common import db, is_system, system_input
from .closedloop import (add_pole_points, default_grid, refine_peak, sensitivity_realization, stability,
                         unity_feedback_poles)
from .crossover import BRENT_XTOL_REL, crossover_frequencies

__all__ = ["Crossing", "Margins", "margins", "loop_at_a_time_margins"]

#: A root of ``Im L`` found by Brent's method counts as a phase crossing only if
#: ``|Im L| <= PHASE_ROOT_REL |L|`` there (a sign change of ``Im L`` through a
#: pole on the axis is not a crossing); 1e-8 is far above the ~1e-14 of a root.
PHASE_ROOT_REL = 1e-8

#: A phase crossing found within this many units of round-off (~2e-10 relative)
#: of the Nyquist frequency is the Nyquist crossing itself, not another one.
NYQUIST_SAME_ULPS = 1e6


@dataclass(frozen=True, repr=False)
class Crossing(Result):
    """One crossing of the loop: a gain crossover (``|L| = 1``) or a phase crossover (``L`` real < 0).

    Attributes
    ----------
    omega : float
        Frequency (rad/s).
    margin : float
        Phase margin (deg) at a gain crossover, gain margin (dB) at a phase crossover.
    kind : str
        ``"gain"`` or ``"phase"`` (which crossover).

    Examples
    --------
    >>> Crossing(10.0, 45.0, "gain").margin
    45.0
    """

    omega: float
    margin: float
    kind: str


@dataclass(frozen=True, repr=False)
class Margins(Result):
    """Stability margins of a SISO loop ``L`` (unity negative feedback).

    Attributes
    ----------
    gm : float or None
        Gain margin (absolute) at ``wcg``, the first phase crossover above
        the first gain crossover; ``inf`` when there is none; None when the
        closed loop is unstable.
    gm_db : float or None
        ``20 log10 gm``.
    pm : float or None
        Phase margin (deg) at ``wcp``, the first (lowest) gain crossover;
        ``inf`` when ``|L|`` never crosses 1; None when the closed loop is unstable.
    wcg, wcp : float or None
        The frequencies (rad/s) of the headline gain and phase margins (None: no such crossing).
    peak_sensitivity : float or None
        ``max_w |1 / (1 + L)|`` (absolute), refined so that no peak is
        missed by more than 0.01 dB; None when unstable.
    w_peak_sensitivity : float or None
    closed_loop_stable : bool or None
        From the closed-loop poles; None when not known (``L`` given as data
        without ``closed_loop_poles``).
    all_gm, all_pm : tuple of float
        Gain margins (absolute) at every phase crossover and phase margins
        (deg) at every gain crossover, ascending in frequency.
    gain_crossings, phase_crossings : tuple of Crossing
        Every crossing with its frequency and margin.
    closed_loop_poles : ndarray or None
    unstable_reason : str or None
        Why the margins are None (e.g. "pole at z = 1.02, |z| = 1.02 outside the unit circle").
    peak_sensitivity_db : float or None
    dt : float or None
    peak_refined : bool
        Whether the peak was refined on the loop's system (False for data).
    omega, response : ndarray
        The grid searched (rad/s, with the points added at the poles) and ``L`` on it
        (not in ``to_dict()``; ``.plot()`` draws them).

    Examples
    --------
    >>> import control
    >>> m = margins(control.tf([2.0], [1.0, 1.0, 0.0]))
    >>> round(m.pm, 2), m.gm
    (38.67, inf)
    """

    _plot_kind = "margins"

    gm: float | None
    gm_db: float | None
    pm: float | None
    wcg: float | None
    wcp: float | None
    peak_sensitivity: float | None
    w_peak_sensitivity: float | None
    closed_loop_stable: bool | None
    all_gm: tuple[float, ...] = ()
    all_pm: tuple[float, ...] = ()
    gain_crossings: tuple[Crossing, ...] = ()
    phase_crossings: tuple[Crossing, ...] = ()
    closed_loop_poles: np.ndarray | None = field(default=None, repr=False)
    unstable_reason: str | None = None
    peak_sensitivity_db: float | None = None
    dt: float | None = None
    peak_refined: bool = False
    omega: np.ndarray | None = field(default=None, repr=False, metadata={"json": False})
    response: np.ndarray | None = field(default=None, repr=False, metadata={"json": False})

    @property
    def stable(self) -> bool | None:
        """The closed loop's stability (``closed_loop_stable``)."""
        return self.closed_loop_stable

    def summary(self) -> str:
        """One line a person reads: the instability first, or the headline margins."""
        if self.closed_loop_stable is False:
            return f"closed loop UNSTABLE ({self.unstable_reason}): no stability margins"
        parts = []
        if self.closed_loop_stable is None:
            parts.append("closed-loop stability NOT CHECKED (no poles given)")
        ng, npc = len(self.gain_crossings), len(self.phase_crossings)
        if self.wcp is None:
            parts.append("PM inf (|L| does not cross 0 dB)")
        else:
            more = f", {ng} gain crossovers" if ng > 1 else ""
            parts.append(f"PM {fmt_deg(self.pm)} at {quantity(self.wcp, 'rad/s')} (first gain crossover{more})")
        if self.wcg is None:
            parts.append("GM inf (no phase crossover above it)")
        else:
            more = f", {npc} phase crossovers" if npc > 1 else ""
            parts.append(f"GM {fmt_db(self.gm_db)} at {quantity(self.wcg, 'rad/s')}{more}")
        if self.peak_sensitivity is not None:
            parts.append(f"peak |S| {fmt_db(self.peak_sensitivity_db)} at {quantity(self.w_peak_sensitivity, 'rad/s')}")
        return ", ".join(parts)


def _phase_margin(L: np.ndarray) -> np.ndarray:
    """``180 + angle(L)`` wrapped into [-180, 180) degrees."""
    return np.remainder(np.angle(L, deg=True), 360.0) - 180.0


def _phase_crossings(w: np.ndarray, Lw: np.ndarray, ev: Callable | None, dt: float | None) -> np.ndarray:
    """Frequencies (ascending) where the Nyquist curve crosses the negative real axis."""
    im, re = Lw.imag, Lw.real
    ok = np.isfinite(Lw)
    pair = ok[:-1] & ok[1:]
    on_axis = pair & (im[:-1] == 0) & (re[:-1] < 0)
    change = pair & (np.sign(im[:-1]) != np.sign(im[1:])) & (im[1:] != 0) & ((re[:-1] < 0) | (re[1:] < 0)) & ~on_axis
    out = [float(w[i]) for i in np.flatnonzero(on_axis)]
    for i in np.flatnonzero(change):
        x = _phase_root(w, im, re, i, ev)
        if x is not None:
            out.append(x)
    out.sort()
    nyq = None if dt is None else np.pi / dt
    if nyq is not None and ok[-1] and abs(w[-1] - nyq) <= spacing_tol(nyq, 8) and re[-1] < 0:
        if not out or abs(out[-1] - w[-1]) > spacing_tol(w[-1], NYQUIST_SAME_ULPS):
            out.append(float(w[-1]))  # at the Nyquist frequency a discrete loop is real
    return np.asarray(out, dtype=float)


def _phase_root(w: np.ndarray, im: np.ndarray, re: np.ndarray, i: int, ev: Callable | None) -> float | None:
    """The crossing of the negative real axis between grid points i and i+1 (None: it crosses the positive one)."""
    if ev is None:  # data: interpolate the crossing and the real part there
        t = im[i] / (im[i] - im[i + 1])
        return float(w[i] + t * (w[i + 1] - w[i])) if re[i] + t * (re[i + 1] - re[i]) < 0 else None
    # scipy.optimize costs ~0.1 s to import (measured): loaded where a crossing is solved, not by `dvsc check`
    import scipy.optimize

    try:
        x = scipy.optimize.brentq(lambda v: float(ev(v).imag), w[i], w[i + 1],
                                  xtol=BRENT_XTOL_REL * w[i + 1], rtol=BRENT_XTOL_REL)
    except (ValueError, RuntimeError):
        return None
    Lx = ev(x)
    return float(x) if Lx.real < 0 and abs(Lx.imag) <= PHASE_ROOT_REL * abs(Lx) else None


def _loop_input(L: Any, omega: Any, dt: Any) -> tuple[SystemData | None, np.ndarray | None, np.ndarray | None]:
    """(system, data, grid): a loop as a system, or as frequency-response data with its grid."""
    if is_system(L) or isinstance(L, SystemData) or (
        isinstance(L, (tuple, list)) and len(L) in (3, 4) and not np.isscalar(L[0])
    ):
        sd = system_input(L, "L", dt=dt)
        if sd.B.shape[1] != 1 or sd.C.shape[0] != 1:
            raise InputError(f"margins needs a SISO loop; L is {sd.C.shape[0]}x{sd.B.shape[1]} "
                             "(use loop_at_a_time_margins)")
        return sd, None, None if omega is None else as_omega(omega)
    data = np.asarray(L)
    if data.dtype == object or not np.issubdtype(data.dtype, np.number):
        raise InputError(f"L must be a system or frequency-response data; got {type(L).__name__}")
    data = data.reshape(data.shape[0], -1) if data.ndim == 3 else data
    if data.ndim == 2 and data.shape[1] == 1:
        data = data[:, 0]
    if data.ndim != 1:
        raise InputError(f"margins needs a SISO loop; frequency-response data of shape {np.shape(L)}")
    if omega is None:
        raise InputError("L given as frequency-response data needs its grid: margins(L, omega=w)")
    w = as_omega(omega)
    if w.size != data.size:
        raise DimensionError(f"L has {data.size} values but omega has {w.size}")
    order = np.argsort(w, kind="stable")
    return None, data.astype(complex)[order], w[order]


def margins(L: Any, *, omega: Any = None, closed_loop_poles: Any = None, dt: float | None = None) -> Margins:
    """Gain margin, phase margin and exact peak sensitivity of a SISO loop (issue 10.4).

    Parameters
    ----------
    L : control.StateSpace, control.TransferFunction, tuple (A, B, C[, D]), or array
        The loop under unity negative feedback (continuous or discrete), or
        its frequency response (complex values at ``omega``; margins then
        come from the grid by interpolation, without refinement).
    omega : array_like, optional
        Search grid (rad/s). Default: 4000 log-spaced points from 1/100 of the
        slowest pole to 100 times the fastest (or to the Nyquist frequency
        ``pi/dt``); points are added around every lightly damped pole either way.
    closed_loop_poles : array_like, optional
        Poles of the loop that is actually implemented; default (a system):
        those of ``feedback(L, 1)``. Without them, data give
        ``closed_loop_stable=None``.
    dt : float, optional
        Sample time of a tuple of matrices or of data (a system brings its own).

    Returns
    -------
    Margins
        Unstable closed loop: ``gm``, ``pm`` and the peak are None, with
        ``unstable_reason``.

    Raises
    ------
    InputError
        ``L`` not SISO, data without their grid, ``I + D`` singular.
    DimensionError
        Data and grid of different lengths.

    Examples
    --------
    >>> import control
    >>> m = margins(control.tf([0.5], [1.0, -1.0], 0.1))  # 0.5 / (z - 1)
    >>> round(m.pm, 1), round(m.gm_db, 2), m.closed_loop_stable
    (75.5, 12.04, True)
    >>> margins(control.tf([3.0], [1.0, -1.0], 0.1)).summary()[:50]
    'closed loop UNSTABLE (pole at z = -2, |z| = 2 outs'
    """
    sd, data, w = _loop_input(L, omega, dt)
    dt = sd.dt if sd is not None else as_dt(dt)
    ev, ol_poles, sys_S = None, np.empty(0, dtype=complex), None
    if sd is not None:
        try:
            sys_S = sensitivity_realization(sd)  # certifies the peak of |S| (closedloop.refine_peak)
        except InputError:  # I + D singular: said by unity_feedback_poles unless the poles are given
            sys_S = None
        red = ReducedSystems(sd.A, sd.B, sd.C, sd.D, dt=dt)  # reduced once for the grid and every refinement

        def ev(x: Any) -> Any:
            v = red(np.atleast_1d(np.asarray(x, dtype=float)))[:, 0, 0]
            return v if np.ndim(x) else v[0]

        ol_poles = np.linalg.eigvals(sd.A) if sd.A.size else ol_poles
    if closed_loop_poles is not None:
        cl = np.asarray(closed_loop_poles, dtype=complex).ravel()
    else:
        cl = unity_feedback_poles(sd) if sd is not None else None
    stable, reason = stability(cl, dt) if cl is not None else (None, None)
    if sd is not None:
        poles = np.concatenate([ol_poles, cl])
        w = default_grid(poles, dt) if w is None else add_pole_points(w, poles, dt)
        data = ev(w)
    return _assemble(w, data, ev, dt, cl, stable, reason, sys_S)


def _assemble(w, Lw, ev, dt, cl, stable, reason, sys_S=None) -> Margins:
    mag = np.abs(Lw)
    refine = None if ev is None else (lambda x: float(abs(ev(x))))
    wgc = crossover_frequencies(w, mag, direction="both", refine=refine)
    if ev is not None:
        pms = _phase_margin(ev(wgc)) if wgc.size else np.empty(0)
    else:
        pms = _phase_margin(np.interp(wgc, w, Lw.real) + 1j * np.interp(wgc, w, Lw.imag))
    wpc = _phase_crossings(w, Lw, ev, dt)
    Lpc = ev(wpc) if (ev is not None and wpc.size) else np.interp(wpc, w, Lw.real) + 0j
    with np.errstate(divide="ignore"):
        gms = 1.0 / np.abs(Lpc) if wpc.size else np.empty(0)
    gains = tuple(Crossing(float(x), float(p), "gain") for x, p in zip(wgc, pms))
    phases = tuple(Crossing(float(x), float(db(g)), "phase") for x, g in zip(wpc, gms))
    common = dict(all_gm=tuple(float(g) for g in gms), all_pm=tuple(float(p) for p in pms),
                  gain_crossings=gains, phase_crossings=phases, closed_loop_poles=cl,
                  dt=dt, peak_refined=ev is not None, closed_loop_stable=stable, omega=w, response=Lw)
    if stable is False:
        return Margins(gm=None, gm_db=None, pm=None, wcg=None, wcp=None, peak_sensitivity=None,
                       w_peak_sensitivity=None, unstable_reason=reason, **common)
    wcp = float(wgc[0]) if wgc.size else None
    pm = float(pms[0]) if wgc.size else float("inf")
    after = np.flatnonzero(wpc > wcp) if wcp is not None else np.arange(wpc.size)
    wcg = float(wpc[after[0]]) if after.size else None
    gm = float(gms[after[0]]) if after.size else float("inf")
    peak, wpk = _peak_sensitivity(w, Lw, ev, cl, dt, sys_S)
    return Margins(gm=gm, gm_db=float(db(gm)), pm=pm, wcg=wcg, wcp=wcp, peak_sensitivity=peak,
                   w_peak_sensitivity=wpk, peak_sensitivity_db=float(db(peak)), **common)


def _peak_sensitivity(w, Lw, ev, cl, dt, sys_S=None) -> tuple[float, float]:
    with np.errstate(divide="ignore", invalid="ignore"):
        Sw = 1.0 / np.abs(1.0 + Lw)
    if ev is None:
        k = int(np.nanargmax(Sw))
        return float(Sw[k]), float(w[k])

    def f(x: np.ndarray) -> np.ndarray:
        with np.errstate(divide="ignore", invalid="ignore"):
            return 1.0 / np.abs(1.0 + ev(x))

    return refine_peak(f, w, Sw, cl, dt, system=sys_S)


def loop_at_a_time_margins(L: Any, *, omega: Any = None, dt: float | None = None) -> tuple[Margins, ...]:
    """Margins of each channel of a square MIMO loop with the other channels closed.

    Channel ``i`` is broken at output ``i`` while every other output is fed
    back with unity negative feedback. ``L`` must be strictly proper
    (``D = 0``), as every model-based compensator loop is.

    Parameters
    ----------
    L : control.StateSpace, control.TransferFunction or tuple (A, B, C[, D])
        The square loop.
    omega : array_like, optional
        Search grid (rad/s), as :func:`margins`.
    dt : float, optional
        Sample time of a tuple of matrices.

    Returns
    -------
    tuple of Margins
        One per channel.

    Raises
    ------
    DimensionError
        A non-square loop.
    InputError
        ``D != 0``.

    Examples
    --------
    >>> ms = loop_at_a_time_margins((np.zeros((2, 2)), np.eye(2), np.eye(2)))  # two integrators 1/s
    >>> [round(m.pm, 1) for m in ms]
    [90.0, 90.0]
    """
    sd = system_input(L, "L", dt=dt)
    A, B, C, D = sd.A, sd.B, sd.C, sd.D
    p, m = C.shape[0], B.shape[1]
    if p != m:
        raise DimensionError(f"loop_at_a_time_margins needs a square loop; L is {p}x{m}")
    if np.any(D != 0):
        raise InputError("loop_at_a_time_margins needs a strictly proper loop (D = 0)")
    out = []
    for i in range(p):
        o = [j for j in range(p) if j != i]
        Ai = A - B[:, o] @ C[o, :]
        out.append(margins(SystemData(Ai, B[:, [i]], C[[i], :], np.zeros((1, 1)), sd.dt), omega=omega))
    return tuple(out)
