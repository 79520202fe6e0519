"""Gain and phase margins and peak sensitivity of SISO loops.

The loop is evaluated on a dense logarithmic grid with the batched
Hessenberg evaluator (no polynomial transfer functions, so badly scaled
plants such as the disk drive keep their digits); every crossing found on
the grid is then solved to full precision (Brent's method on ``log|L|``
for gain crossovers, on ``Im L`` for phase crossovers) and the peak of
``|S| = 1/|1 + L|`` is refined by a bounded scalar minimisation.

Conventions follow MATLAB's ``margin`` and python-control's
``stability_margins``: ``gm`` is the gain margin (absolute; ``gm_db`` in dB)
measured at the phase crossover ``wcg``, ``pm`` the phase margin in degrees
at the gain crossover ``wcp``; where several crossings exist the reported
gain margin is the one closest to 1 (smallest ``|log gm|``) and the phase
margin the one smallest in magnitude.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np
import scipy.optimize

from ..errors import DimensionError, InputError
from ._common import as_omega, jsonable, system_arrays
from .frequency import ReducedSystems, crossover_frequencies

__all__ = ["Margins", "margins", "loop_at_a_time_margins"]


@dataclass(frozen=True)
class Margins:
    """Stability margins of a SISO loop ``L`` (unity negative feedback).

    Attributes
    ----------
    gm : float
        Gain margin (absolute; ``inf`` if the phase never crosses -180 deg).
    gm_db : float
        ``20 log10 gm``.
    pm : float
        Phase margin, degrees (``inf`` if ``|L|`` never crosses 1).
    wcg : float
        Phase-crossover frequency (rad/s) where ``gm`` is measured (nan if none).
    wcp : float
        Gain-crossover frequency (rad/s) where ``pm`` is measured (nan if none).
    peak_sensitivity : float
        ``max_w |1 / (1 + L)|`` (absolute); its inverse is the stability margin.
    w_peak_sensitivity : float
    closed_loop_stable : bool
        Eigenvalues of the unity-feedback closed loop in the open left half
        plane (continuous) or open unit disc (discrete).
    all_gm, all_pm : tuple of float
        Every gain / phase margin found.
    """

    gm: float
    gm_db: float
    pm: float
    wcg: float
    wcp: float
    peak_sensitivity: float
    w_peak_sensitivity: float
    closed_loop_stable: bool
    all_gm: tuple[float, ...] = ()
    all_pm: tuple[float, ...] = ()

    def to_dict(self) -> dict[str, Any]:
        return {k: jsonable(getattr(self, k)) for k in self.__dataclass_fields__}


def _default_grid(A: np.ndarray, dt: float | None, npts: int = 4000) -> np.ndarray:
    lam = np.linalg.eigvals(A) if A.size else np.array([])
    if dt is not None:
        with np.errstate(divide="ignore"):
            lam = np.log(lam.astype(complex)) / dt
    mags = np.abs(lam[np.isfinite(lam)])
    mags = mags[mags > 0]
    lo = 1e-3 if mags.size == 0 else mags.min() / 100.0
    hi = 1e3 if mags.size == 0 else mags.max() * 100.0
    if dt is not None:
        hi = np.pi / dt
        lo = min(lo, hi / 1e6)
    w = np.logspace(np.log10(lo), np.log10(hi), npts)
    if dt is not None:
        w[-1] = np.pi / dt
    return w


def margins(L: Any, *, omega: Any = None) -> Margins:
    """Gain margin, phase margin and peak sensitivity of a SISO loop.

    Parameters
    ----------
    L : control.StateSpace or control.TransferFunction
        Loop transfer function (continuous or discrete), SISO, under unity
        negative feedback.
    omega : array, optional
        Search grid in rad/s (default: 4000 log-spaced points from 1/100 of
        the slowest pole to 100 times the fastest, or to the Nyquist
        frequency ``pi/dt``). Crossings outside the grid are not found.

    Raises
    ------
    InputError
        If ``L`` is not SISO.
    """
    A, B, C, D, dt = system_arrays(L, "L")
    if B.shape[1] != 1 or C.shape[0] != 1:
        raise InputError(f"margins needs a SISO loop; L is {C.shape[0]}x{B.shape[1]} (use loop_at_a_time_margins)")
    w = _default_grid(A, dt) if omega is None else as_omega(omega)

    red = ReducedSystems(A, B, C, D, dt=dt)  # reduced once for the grid and every refinement

    def ev(x: np.ndarray | float) -> np.ndarray:
        return red(np.atleast_1d(np.asarray(x, dtype=float)))[:, 0, 0]

    Lw = ev(w)
    mag = np.abs(Lw)
    # gain crossovers -> phase margins
    wgc = crossover_frequencies(w, mag, direction="both", refine=lambda x: float(np.abs(ev(x))[0]))
    pms = np.remainder(np.angle(ev(wgc), deg=True), 360.0) - 180.0 if wgc.size else np.array([])
    # phase crossovers (Nyquist plot crosses the negative real axis) -> gain margins
    im = Lw.imag
    re = Lw.real
    wpc: list[float] = []
    for i in range(len(w) - 1):
        if not (np.isfinite(im[i]) and np.isfinite(im[i + 1])):
            continue
        if im[i] == 0 and re[i] < 0:
            wpc.append(float(w[i]))
            continue
        if np.sign(im[i]) != np.sign(im[i + 1]) and im[i + 1] != 0 and (re[i] < 0 or re[i + 1] < 0):
            try:
                x = scipy.optimize.brentq(lambda v: float(ev(v)[0].imag), w[i], w[i + 1], xtol=1e-14 * w[i + 1], rtol=1e-14)
            except (ValueError, RuntimeError):
                continue
            if ev(x)[0].real < 0:
                wpc.append(float(x))
    if dt is not None and abs(w[-1] - np.pi / dt) <= 1e-12 * w[-1]:
        z = ev(np.pi / dt)[0]
        if z.real < 0 and (not wpc or abs(wpc[-1] - np.pi / dt) > 1e-9 * np.pi / dt):
            wpc.append(float(np.pi / dt))
    wpc_a = np.asarray(wpc, dtype=float)
    with np.errstate(divide="ignore"):
        gms = 1.0 / np.abs(ev(wpc_a)) if wpc_a.size else np.array([])
    if gms.size:
        with np.errstate(divide="ignore"):
            k = int(np.argmin(np.abs(np.log(gms))))
        gm, wcg = float(gms[k]), float(wpc_a[k])
    else:
        gm, wcg = float("inf"), float("nan")
    if pms.size:
        k = int(np.argmin(np.abs(pms)))
        pm, wcp = float(pms[k]), float(wgc[k])
    else:
        pm, wcp = float("inf"), float("nan")
    # peak sensitivity
    d = np.abs(1.0 + Lw)
    i = int(np.nanargmin(d))
    lo, hi = w[max(i - 1, 0)], w[min(i + 1, len(w) - 1)]
    best_w, best_d = float(w[i]), float(d[i])
    if hi > lo:
        res = scipy.optimize.minimize_scalar(
            lambda v: float(np.abs(1.0 + ev(v)[0])), bounds=(lo, hi), method="bounded", options={"xatol": 1e-12 * hi}
        )
        if res.fun < best_d:
            best_w, best_d = float(res.x), float(res.fun)
    # closed-loop stability (unity negative feedback)
    if abs(1.0 + D[0, 0]) == 0:
        stable = False
    else:
        Acl = A - B @ C / (1.0 + D[0, 0])
        ev_cl = np.linalg.eigvals(Acl) if A.size else np.array([])
        stable = bool(np.all(np.abs(ev_cl) < 1.0)) if dt is not None else bool(np.all(ev_cl.real < 0))
    with np.errstate(divide="ignore"):
        gm_db = float(20 * np.log10(gm))
    return Margins(
        gm=gm,
        gm_db=gm_db,
        pm=pm,
        wcg=wcg,
        wcp=wcp,
        peak_sensitivity=1.0 / best_d if best_d > 0 else float("inf"),
        w_peak_sensitivity=best_w,
        closed_loop_stable=stable,
        all_gm=tuple(float(x) for x in gms),
        all_pm=tuple(float(x) for x in pms),
    )


def loop_at_a_time_margins(L: Any, *, omega: Any = None) -> tuple[Margins, ...]:
    """Margins of each channel of a square MIMO loop with the other channels closed.

    Channel ``i`` is broken at output ``i`` while every other output is fed
    back with unity negative feedback. ``L`` must be strictly proper
    (``D = 0``), as every model-based compensator loop is.
    """
    import control

    A, B, C, D, dt = system_arrays(L, "L")
    p, m = C.shape[0], B.shape[1]
    if p != m:
        raise DimensionError(f"loop_at_a_time_margins needs a square loop; L is {p}x{m}")
    if np.any(D != 0):
        raise InputError("loop_at_a_time_margins needs a strictly proper loop (D = 0)")
    out = []
    for i in range(p):
        o = [j for j in range(p) if j != i]
        Ai = A - B[:, o] @ C[o, :]
        Li = control.ss(Ai, B[:, [i]], C[[i], :], 0.0, dt if dt is not None else 0)
        out.append(margins(Li, omega=omega))
    return tuple(out)
