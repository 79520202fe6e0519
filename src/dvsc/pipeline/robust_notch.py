"""Automatic notches: keep the loop gain at every removed mode below the margin floors on every member.

A mode left out of the design model (:func:`dvsc.pipeline.robust_model.reduce_model`)
is **gain stabilized** when ``|L(e^{j w ts})| = |K P_m|`` stays below
:func:`allowed_gain_db` over the mode's band on every plant ``m`` of the
family: then no phase of the mode can bring the loop nearer to -1 than the
floors allow (``|L| <= 1/2`` keeps ``|S| <= 6 dB`` and any phase crossing
there >= 6 dB from instability), whatever its frequency within the band.
:func:`place_notches` checks each removed mode's band with the controller's
own frequency response and sizes a notch (:func:`~dvsc.pipeline.robust_model.notch_for`:
the narrowest, i.e. the least phase lag at crossover) where the requirement
is not met; a mode that already has a notch is re-sized, never notched twice.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from typing import Any

import numpy as np

from .._tol import TINY
from ..design.blocks import FixedBlock
from ..errors import DesignError, InputError
from ..lti.freqresp import freqresp
from .family import MarginFloors
from .plant import SampledPlant
from .robust_model import RemovedMode, notch_for

__all__ = ["allowed_gain_db", "band_grid", "BandResponses", "place_notches", "NOTCH_MARGIN_DB"]

#: Safety below the floors' loop-gain limit at a removed mode (dB): the band grid's resolution of a peak
#: (< 0.3 dB, :data:`POINTS_PER_HALF_WIDTH`); the floors are verified exactly on every plant afterwards, so a
#: larger safety only deepens the notches (on the example drive 3 dB cost ~1 % of track of worst-member PES).
#: A mode between the members' frequencies: the notch, centred on the band and sized at its edges, attenuates
#: more there (on the example drive a 73-plant family at 1.25 % steps keeps the floors).
NOTCH_MARGIN_DB = 0.3
#: The limit (dB) for a ``|S|`` ceiling at or below 0 dB, which no loop gain meets for every phase.
NO_GAIN_DB = -120.0
#: Points of a band per ``damping x frequency`` (a resonance's half-power half-width): 4 resolve its peak
#: to < 0.3 dB.
POINTS_PER_HALF_WIDTH = 4.0
#: Damping floor of the band grid's spacing (an undamped mode would need infinitely many points).
MIN_DAMPING = 1e-4
#: Band grid extends this many half-widths beyond the family's lowest and highest mode frequency ...
BAND_HALF_WIDTHS = 4.0
#: ... with at most this many points (the densest grid on the example drive needs ~150).
BAND_POINTS_MAX = 600
#: Band grid stays this fraction below Nyquist.
NYQUIST_FRACTION = 0.999


def allowed_gain_db(floors: MarginFloors, margin_db: float = NOTCH_MARGIN_DB) -> float:
    """Largest ``|L|`` (dB) at a gain-stabilized mode: ``-GM`` floor and ``|S|`` ceiling, less ``margin_db``.

    ``|S| <= s`` holds for any phase when ``|L| <= 1 - 1/s``; a gain margin ``g`` when ``|L| <= 1/g``.
    Without floors the stability limit ``|L| < 1`` is used.

    Parameters
    ----------
    floors : MarginFloors
    margin_db : float

    Returns
    -------
    float

    Raises
    ------
    InputError
        A negative margin.

    Examples
    --------
    The 6 dB ``|S|`` ceiling allows ``20 log10(1 - 10^(-6/20))`` = -6.041 dB, tighter than the 6 dB gain
    margin's -6 dB; less 3 dB:

    >>> round(allowed_gain_db(MarginFloors(6.0, 30.0, 6.0), 3.0), 3), round(20 * math.log10(1 - 10 ** (-0.3)) - 3, 3)
    (-9.041, -9.041)
    >>> allowed_gain_db(MarginFloors(gain_margin_db=10.0), margin_db=0.0)
    -10.0
    """
    if margin_db < 0:
        raise InputError(f"margin_db must be >= 0; got {margin_db!r}")
    lim = 0.0
    if floors.gain_margin_db is not None:
        lim = min(lim, -float(floors.gain_margin_db))
    if floors.peak_sensitivity_db is not None:
        s = 10.0 ** (float(floors.peak_sensitivity_db) / 20.0)
        lim = min(lim, 20.0 * math.log10(1.0 - 1.0 / s) if s > 1 else NO_GAIN_DB)
    return lim - float(margin_db)


def band_grid(mode: RemovedMode, ts: float) -> np.ndarray:
    """Frequencies (Hz) covering the mode over its family band (:data:`POINTS_PER_HALF_WIDTH` per half-width).

    Parameters
    ----------
    mode : RemovedMode
        With ``band_hz``.
    ts : float

    Returns
    -------
    ndarray

    Raises
    ------
    InputError
        A mode without a band.

    Examples
    --------
    >>> g = band_grid(RemovedMode(3000.0, 0.02, (2850.0, 3150.0)), 25e-6)
    >>> float(g[0]) < 2850.0 < 3150.0 < float(g[-1])
    True
    """
    if not mode.band_hz:
        raise InputError("band_grid needs the mode's family band (mode_bands)")
    lo, hi = mode.band_hz
    hw = max(mode.damping, MIN_DAMPING) * mode.frequency_hz
    a = max(lo - BAND_HALF_WIDTHS * hw, 0.5 * lo)
    b = min(hi + BAND_HALF_WIDTHS * hw, NYQUIST_FRACTION * 0.5 / ts)
    n = int(min(BAND_POINTS_MAX, max(16, math.ceil((b - a) / hw * POINTS_PER_HALF_WIDTH))))
    return np.union1d(np.linspace(a, b, n), np.clip([lo, mode.frequency_hz, hi], a, b))


class BandResponses:
    """Every plant's frequency response on every removed mode's band grid (computed once, reused).

    Parameters
    ----------
    plants : sequence of SampledPlant
        The nominal plant and the family members.
    modes : sequence of RemovedMode
        With their bands.

    Attributes
    ----------
    grids : list of ndarray
        Hz, one per mode.
    P : list of ndarray
        ``(plants, points)`` complex, one per mode.

    Examples
    --------
    >>> from dvsc.pipeline.plant import plant_from_modes
    >>> p = plant_from_modes([(1e9, 0.0, 0.0), (2e8, 3000.0, 0.02)], ts=25e-6)
    >>> br = BandResponses([p], [RemovedMode(3000.0, 0.02, (3000.0, 3000.0))])
    >>> br.P[0].shape[0]
    1
    """

    def __init__(self, plants: Sequence[SampledPlant], modes: Sequence[RemovedMode]) -> None:
        self.modes = tuple(modes)
        ts = plants[0].ts
        self.ts = ts
        self.grids = [band_grid(m, ts) for m in self.modes]
        self.P = [np.array([freqresp(p.A, p.B, p.C, p.D, 2 * math.pi * g, dt=ts)[:, 0, 0] for p in plants])
                  for g in self.grids]


def _response(blocks: Sequence[FixedBlock], f: np.ndarray) -> np.ndarray:
    out = np.ones(f.size, complex)
    for b in blocks:
        out = out * b.freqresp(2 * math.pi * f)
    return out


def place_notches(controller_response: Any, bands: BandResponses, notches: dict[int, FixedBlock],
                  floors: MarginFloors, *, margin_db: float = NOTCH_MARGIN_DB) -> tuple[dict[int, FixedBlock], list]:
    """Add or re-size the notches the removed modes need (module docstring).

    Parameters
    ----------
    controller_response : callable
        ``f_hz -> K(e^{j 2 pi f ts})`` of the controller without the automatic notches (blocks of the
        user included), from measured output to plant input, sign as in the loop ``L = K P``.
    bands : BandResponses
    notches : dict of int to FixedBlock
        The automatic notches so far, by mode index.
    floors : MarginFloors
    margin_db : float

    Returns
    -------
    (dict, list of str)
        The new notch set and one note per mode that was notched, re-sized, or could not be notched.

    Raises
    ------
    InputError
        Through the notch design (a band at Nyquist is reported in the notes instead).

    Examples
    --------
    >>> from dvsc.pipeline.plant import plant_from_modes
    >>> p = plant_from_modes([(1e9, 0.0, 0.0), (2e8, 3000.0, 0.02)], ts=25e-6)
    >>> br = BandResponses([p], [RemovedMode(3000.0, 0.02, (2900.0, 3100.0))])
    >>> n, notes = place_notches(lambda f: np.full(f.size, 0.05), br, {}, MarginFloors(6.0, 30.0, 6.0))
    >>> sorted(n), notes[0].startswith("notch")
    ([0], True)
    """
    allow = allowed_gain_db(floors, margin_db)
    out = dict(notches)
    notes = []
    for i, (m, f, P) in enumerate(zip(bands.modes, bands.grids, bands.P)):
        others = [b for j, b in out.items() if j != i]
        K = controller_response(f) * _response(others, f)
        L = np.max(np.abs(K[None, :] * P), axis=0)
        have = out.get(i)
        now = L * (np.abs(have.freqresp(2 * math.pi * f)) if have is not None else 1.0)
        if np.max(20 * np.log10(np.maximum(now, TINY))) <= allow:
            continue
        need = 20 * np.log10(np.maximum(L, TINY)) - allow
        try:
            b = notch_for(f, need, bands.ts, name=f"auto notch {m.frequency_hz:.0f} Hz")
        except (DesignError, InputError) as exc:
            notes.append(f"mode {m.frequency_hz:.0f} Hz: no notch meets the floors there ({exc})")
            continue
        out[i] = b
        p = b.parameters
        notes.append(f"notch {p.get('center_hz', m.frequency_hz):.0f} Hz, {p.get('depth_db', 0.0):.1f} dB deep, "
                     f"{p.get('width_hz', 0.0):.0f} Hz wide for the mode at {m.frequency_hz:.0f} Hz (family "
                     f"{m.band_hz[0]:.0f}-{m.band_hz[1]:.0f} Hz; loop gain {20 * math.log10(L.max()):.1f} dB "
                     f"there before, allowed {allow:.1f} dB)" + (" (re-sized)" if have is not None else ""))
    return out, notes
