"""Gain-stabilizing design models: modal truncation, mode bands over a family, automatic notches.

A DVSC design on the full resonant model stabilizes the lightly damped
modes above crossover through their **phase**: its observer predicts each
mode and the law acts against it. A shift of a few per cent in a mode's
frequency (a production family) turns that phase around and the loop goes
unstable (``examples/resonant_drive.toml``: every member with modes shifted
by +-5 % is unstable). The robust rules (:mod:`dvsc.pipeline.robust`)
stabilize those modes by **gain** instead, as a drive engineer's PID + notch
does: the controller is designed on a reduced model and the loop gain at
each removed mode is kept below the margin floors on every member by
notches in series with the controller output. This module holds the pieces:

* :func:`reduce_model`: the design model without the lightly damped modes
  above a cutoff (an ordered real Schur form, decoupled by a Sylvester
  equation, then truncated: general, no modal realization needed; the
  input-delay state and every real or well-damped pole stay);
* :func:`mode_bands`: each removed mode's frequency on every member (the
  member's nearest pole), so the notches cover the family's spread;
* :func:`notch_for`: the narrowest notch (least phase lag at crossover)
  whose attenuation meets a required profile over a band (a prewarped
  second-order notch, :func:`dvsc.design.blocks.notch`);
* :func:`with_delays`: the model with whole samples of extra input delay,
  the design's stand-in for the phase lag of the series blocks at
  crossover (pure delays have no zeros for loop-transfer recovery to cancel,
  whereas a notch inside the design model is inverted by it: measured on the
  resonant drive, the controller's gain at 3.1 kHz went up 15 dB).
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np
import scipy.linalg as sla
from scipy.optimize import linear_sum_assignment

from .._result import Result
from .._tol import EPS
from ..design.blocks import FixedBlock, notch
from ..errors import DesignError, InputError
from .plant import SampledPlant, discrete_plant

__all__ = ["RemovedMode", "reduce_model", "mode_bands", "notch_for", "with_delays", "block_phase",
           "LIGHT_DAMPING", "NOTCH_DEPTH_MAX_DB", "NOTCH_DEPTH_MIN_DB"]

#: A complex pole pair counts as a lightly damped mode below this damping ratio (the demo drive's 90 Hz pivot,
#: damping 0.2, is below crossover and stays in any case).
LIGHT_DAMPING = 0.3
#: Poles nearer to z = 0 than this (relative) are delay states: always kept.
DELAY_POLE = 1e-9
#: Deepest notch the sizing may use (dB); a requirement beyond it makes the notch wider instead.
NOTCH_DEPTH_MAX_DB = 40.0
#: Shallowest notch (dB): :func:`dvsc.design.blocks.notch` needs more than 3.0103 dB.
NOTCH_DEPTH_MIN_DB = 3.5
#: Width candidates of the notch sizing: geometric, from this fraction of the centre ...
NOTCH_WIDTH_MIN = 0.02
#: ... to this fraction (a notch 1.6 x its centre wide is a broad band-stop), in this many steps.
NOTCH_WIDTH_MAX = 1.6
NOTCH_WIDTH_STEPS = 40
#: Bisection steps on the depth (dB) for a given width (40 dB / 2^20: far below any margin).
NOTCH_DEPTH_STEPS = 20
#: Depth bisection stops at this bracket (dB).
NOTCH_DEPTH_TOL_DB = 1e-3


@dataclass(frozen=True, repr=False)
class RemovedMode(Result):
    """A lightly damped mode left out of the design model.

    Attributes
    ----------
    frequency_hz : float
        On the nominal plant (the discrete pole's angle: an aliased mode shows at its alias).
    damping : float
    band_hz : (float, float)
        Lowest and highest frequency of the mode over the nominal plant and the family (:func:`mode_bands`).

    Examples
    --------
    >>> RemovedMode(3100.0, 0.02, (2945.0, 3255.0)).spread
    0.05
    """

    frequency_hz: float
    damping: float
    band_hz: tuple = ()

    @property
    def spread(self) -> float:
        """Largest relative deviation of the family's frequency from the nominal one."""
        if not self.band_hz:
            return 0.0
        lo, hi = self.band_hz
        return round(max(1.0 - lo / self.frequency_hz, hi / self.frequency_hz - 1.0), 12)


def _pole_mode(z: complex, ts: float) -> tuple[float, float] | None:
    """``(frequency rad/s, damping)`` of a complex discrete pole, None for a real or delay pole."""
    if abs(z) < DELAY_POLE or abs(z.imag) <= EPS * max(1.0, abs(z)):
        return None
    s = np.log(z) / ts
    w = abs(s)
    return float(w), float(-s.real / w)


def _is_removed(z: complex, ts: float, cutoff: float) -> bool:
    pm = _pole_mode(z, ts)
    return pm is not None and pm[0] > cutoff and pm[1] < LIGHT_DAMPING


def reduce_model(plant: SampledPlant, cutoff: float) -> tuple[SampledPlant, tuple[RemovedMode, ...]]:
    """The design model without the lightly damped modes above ``cutoff`` (module docstring).

    Parameters
    ----------
    plant : SampledPlant
        SISO, strictly proper (``D = 0``).
    cutoff : float
        rad/s: complex poles with natural frequency above it and damping below
        :data:`LIGHT_DAMPING` are removed (their DC contribution too: truncation).

    Returns
    -------
    (SampledPlant, tuple of RemovedMode)
        The reduced model (Schur coordinates; same ``ts``, units) and the removed modes, nominal only
        (``band_hz`` empty; see :func:`mode_bands`).

    Raises
    ------
    InputError
        A plant with direct feedthrough, a non-positive cutoff.

    Examples
    --------
    >>> from dvsc.pipeline.plant import plant_from_modes
    >>> p = plant_from_modes([(1e9, 0.0, 0.0), (2e8, 3000.0, 0.02)], ts=25e-6, input_delay=0.4)
    >>> r, modes = reduce_model(p, 2 * np.pi * 1000)
    >>> r.n, [round(m.frequency_hz) for m in modes]
    (3, [3000])
    """
    if not cutoff > 0:
        raise InputError(f"cutoff must be > 0 rad/s; got {cutoff!r}")
    if np.any(np.asarray(plant.D) != 0):
        raise InputError("reduce_model: the plant must be strictly proper (D = 0)")
    ts = plant.ts
    T, Z, k = sla.schur(plant.A, output="real", sort=lambda re, im: not _is_removed(complex(re, im), ts, cutoff))
    n = plant.n
    A11, A12, A22 = T[:k, :k], T[:k, k:], T[k:, k:]
    X = sla.solve_sylvester(A11, -A22, -A12) if k < n else np.zeros((k, 0))
    Bz, Cz = Z.T @ plant.B, plant.C @ Z
    B1 = Bz[:k] - X @ Bz[k:]
    modes = []
    for z in np.linalg.eigvals(A22) if k < n else ():
        if z.imag > 0:
            w, zeta = _pole_mode(complex(z), ts)  # type: ignore[misc]
            modes.append(RemovedMode(w / (2 * math.pi), zeta))
    modes.sort(key=lambda m: m.frequency_hz)
    red = discrete_plant(A11, B1, Cz[:, :k], ts=ts, tpi=plant.tpi, output_unit=plant.output_unit,
                         input_unit=plant.input_unit)
    return red, tuple(modes)


def mode_bands(modes: Sequence[RemovedMode], plants: Sequence[SampledPlant]) -> tuple[RemovedMode, ...]:
    """Each mode's frequency band over ``plants`` (the nominal one included): the matching pole of each.

    On each plant the modes are matched one to one with its complex poles (least total distance in
    log-frequency plus damping). Two modes whose frequencies cross over the family (an aliased mode moves
    down as the others move up) may swap; the bands only guide the notch sizing, the floors are verified
    on every plant exactly (:func:`dvsc.pipeline.robust.robust_design`).

    Parameters
    ----------
    modes : sequence of RemovedMode
    plants : sequence of SampledPlant

    Returns
    -------
    tuple of RemovedMode
        With ``band_hz`` filled.

    Raises
    ------
    InputError
        No plants.

    Examples
    --------
    >>> from dvsc.pipeline.plant import plant_from_modes
    >>> ps = [plant_from_modes([(1e9, 0.0, 0.0), (2e8, f, 0.02)], ts=25e-6) for f in (2850.0, 3000.0, 3150.0)]
    >>> (m,) = reduce_model(ps[1], 2e3 * np.pi)[1]
    >>> [round(f) for f in mode_bands([m], ps)[0].band_hz]
    [2850, 3150]
    """
    if not plants:
        raise InputError("mode_bands needs at least one plant")
    ts = plants[0].ts
    poles = []
    for p in plants:
        pm = [_pole_mode(complex(z), ts) for z in np.linalg.eigvals(p.A)]
        poles.append([q for q in pm if q is not None])
    fs: list[list[float]] = [[m.frequency_hz] for m in modes]
    for pm in poles:
        if not pm or not modes:
            continue
        # one pole per mode (an assignment, so two modes never take the same pole), nearest in log-frequency
        # and damping
        cost = np.array([[abs(math.log(q[0] / (2 * math.pi * m.frequency_hz))) + abs(q[1] - m.damping)
                          for q in pm] for m in modes])
        rows, cols = linear_sum_assignment(cost)
        for i, j in zip(rows, cols):
            fs[i].append(pm[j][0] / (2 * math.pi))
    return tuple(RemovedMode(m.frequency_hz, m.damping, (min(f), max(f))) for m, f in zip(modes, fs))


def with_delays(model: SampledPlant, d: int) -> SampledPlant:
    """``model`` with its input delayed by ``d`` more whole samples (states ``[x; u(k-1) ... u(k-d)]``).

    Parameters
    ----------
    model : SampledPlant
    d : int
        >= 0.

    Returns
    -------
    SampledPlant

    Raises
    ------
    InputError
        Negative ``d``.

    Examples
    --------
    >>> m = with_delays(discrete_plant([[1.0]], [[1.0]], [[1.0]], ts=1.0), 2)
    >>> m.n, (m.C @ np.linalg.matrix_power(m.A, 2) @ m.B).item()
    (3, 1.0)
    """
    d = int(d)
    if d < 0:
        raise InputError(f"d must be >= 0; got {d}")
    if d == 0:
        return model
    n = model.n
    A = np.zeros((n + d, n + d))
    A[:n, :n], A[:n, n + d - 1:] = model.A, model.B
    for i in range(1, d):
        A[n + i, n + i - 1] = 1.0
    B = np.zeros((n + d, 1))
    B[n, 0] = 1.0
    return discrete_plant(A, B, np.hstack([model.C, np.zeros((1, d))]), ts=model.ts, tpi=model.tpi,
                          output_unit=model.output_unit, input_unit=model.input_unit)


def block_phase(blocks: Sequence[FixedBlock], omega: float) -> float:
    """Phase (rad, <= 0 for a lag) of the blocks in series at ``omega`` rad/s, unwrapped from DC.

    Parameters
    ----------
    blocks : sequence of FixedBlock
    omega : float

    Returns
    -------
    float

    Raises
    ------
    InputError
        Through :meth:`FixedBlock.freqresp`.

    Examples
    --------
    A 20 dB notch at 3 kHz, 1500 Hz wide at -3 dB (prototype dampings 0.263 / 0.0263), at 1 kHz: the bilinear
    design's phase is the continuous prototype's at the prewarped ratio ``r = tan(pi 1000 ts) / tan(pi 3000 ts)``,
    ``atan(2 0.0263 r / (1 - r^2)) - atan(2 0.263 r / (1 - r^2))``, -9.8 deg:

    >>> b = notch(3000.0, 20.0, 1500.0, 25e-6)
    >>> r = math.tan(math.pi * 1000.0 * 25e-6) / math.tan(math.pi * 3000.0 * 25e-6)
    >>> zn, zd = b.parameters["zeta_num"], b.parameters["zeta_den"]
    >>> proto = math.atan2(2 * zn * r, 1 - r * r) - math.atan2(2 * zd * r, 1 - r * r)
    >>> round(math.degrees(block_phase([b], 2 * math.pi * 1000.0)), 1), round(math.degrees(proto), 1)
    (-9.8, -9.8)
    """
    if not blocks:
        return 0.0
    w = np.linspace(0.0, float(omega), 64)
    ph = np.zeros_like(w)
    for b in blocks:
        ph = ph + np.unwrap(np.angle(b.freqresp(w)))
    return float(ph[-1])


def notch_for(freq_hz: np.ndarray, need_db: np.ndarray, ts: float, *, name: str = "notch") -> FixedBlock:
    """The narrowest notch with ``|N(f)| <= -need_db(f)`` at every given frequency (module docstring).

    Parameters
    ----------
    freq_hz : array_like
        Frequencies (Hz) of the band to attenuate (below Nyquist).
    need_db : array_like
        Attenuation needed there (dB, > 0 where needed; others are ignored).
    ts : float
    name : str

    Returns
    -------
    FixedBlock
        Centred at the geometric middle of the band that needs attenuation.

    Raises
    ------
    InputError
        Nothing to attenuate, or a band at Nyquist.
    DesignError
        No width up to :data:`NOTCH_WIDTH_MAX` x the centre and depth up to :data:`NOTCH_DEPTH_MAX_DB` meets it.

    Examples
    --------
    >>> f = np.linspace(2900.0, 3300.0, 41)
    >>> b = notch_for(f, np.full(41, 12.0), 25e-6)
    >>> bool(np.all(20 * np.log10(np.abs(b.freqresp(2 * np.pi * f))) <= -12.0 + 1e-9))
    True
    """
    f = np.asarray(freq_hz, float)
    need = np.asarray(need_db, float)
    sel = need > 0
    if not np.any(sel):
        raise InputError("notch_for: no frequency needs attenuation")
    f, need = f[sel], need[sel]
    c = math.sqrt(f.min() * f.max())
    w = 2 * math.pi * f
    best = None
    for width in c * np.geomspace(NOTCH_WIDTH_MIN, NOTCH_WIDTH_MAX, NOTCH_WIDTH_STEPS):

        def ok(depth: float) -> bool:
            b = notch(c, depth, width, ts, name=name)
            return bool(np.all(20 * np.log10(np.abs(b.freqresp(w))) <= -need))

        try:
            if not ok(NOTCH_DEPTH_MAX_DB):
                continue
        except InputError:  # the band no longer fits below Nyquist: no wider notch will
            break
        lo_d, hi_d = NOTCH_DEPTH_MIN_DB, NOTCH_DEPTH_MAX_DB
        if ok(lo_d):
            hi_d = lo_d
        for _ in range(NOTCH_DEPTH_STEPS):
            if hi_d - lo_d < NOTCH_DEPTH_TOL_DB:
                break
            mid = 0.5 * (lo_d + hi_d)
            lo_d, hi_d = (lo_d, mid) if ok(mid) else (mid, hi_d)
        best = notch(c, hi_d, width, ts, name=name)
        break
    if best is None:
        raise DesignError(f"no notch up to {NOTCH_DEPTH_MAX_DB:g} dB deep and {NOTCH_WIDTH_MAX:g} x its centre "
                          f"wide gives {need.max():.3g} dB over {f.min():.6g}-{f.max():.6g} Hz below Nyquist")
    return best
