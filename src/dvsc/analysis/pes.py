"""Analytic 3-sigma position error signal (PES) of a servo loop, no simulation (issue 10.3).

For a :class:`~dvsc.analysis.servo.ServoLoop` and its disturbance models
(:mod:`dvsc.models.disturbances`), each disturbance's contribution to the
scored output (``"pes"``, what the controller sees, or ``"off_track"``, the
true head position relative to the track) is computed exactly:

* **RRO** (deterministic harmonics): per harmonic through the closed loop,
  amplitude ``a_k |T(e^{j w_k ts})|``; mean square ``sum (a_k |T_k|)^2 / 2``.
* **Shaped or white noise**: the closed loop augmented with the noise's
  discrete shaping model (driven by unit white noise at the controller
  rate); the stationary covariance from the discrete Lyapunov equation
  (:func:`dvsc.models.disturbances.stationary_covariance`: scaled, residual checked).
* **PSD tables**: ``int |T(f)|^2 S(f) df`` over the table's band (below
  Nyquist) by the trapezoid rule on the table points, a dense linear grid
  (:data:`PSD_POINTS`) and points around every lightly damped closed-loop pole.

Sources are independent, so variances add and each has its share.
**Combining RRO and NRRO** (``combine="rss"``, default): ``3 sigma = 3
sqrt(rms_RRO^2 + sigma_NRRO^2)``, the 3-sigma of the total PES as a long
record's standard deviation gives it (the harmonics have zero mean);
``"linear"``: ``3 rms_RRO + 3 sigma_NRRO`` (conservative budget).

The PES **spectrum** is the one-sided PSD of the random part on a frequency
grid, and the **cumulative 3-sigma** ``3 sqrt(int_0^f PSD + sum of the RRO
lines below f)`` (the curve drive engineers read); its end point checks the
Lyapunov value (``spectrum_ratio``). For a DVSC controller the same is done
for the sliding variable: ``sigma_S`` (issue 11.1 picks ``phi`` from it).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Any, Literal

import numpy as np

from .._format import num, percent
from .._result import Result
from .._validate import as_positive
from ..errors import InputError
from ..lti.freqresp import ReducedSystems
from ..models.disturbances import as_disturbances, stationary_covariance
from .closedloop import add_pole_points, stability
from .servo import EXOGENOUS, ServoLoop

__all__ = ["DisturbanceShare", "PesAnalysis", "pes_analysis", "three_sigma_pes", "PSD_POINTS", "SPECTRUM_POINTS"]

_CHANNEL = {"input": "d_in", "output": "d_out", "sensor": "n"}
#: Linear grid points over a PSD table's band (plus the table's own points and
#: points around every lightly damped pole): the trapezoid error on a smooth
#: |T|^2 S is then ~1e-7 relative; the pole points resolve sharp resonances.
PSD_POINTS = 4000
#: Linear points of the default spectrum grid from 0 to Nyquist.
SPECTRUM_POINTS = 2048


@dataclass(frozen=True, repr=False)
class DisturbanceShare(Result):
    """One disturbance's contribution to the scored output (and to ``S``).

    Attributes
    ----------
    name, kind, where : str
    variance : float
        Its mean square on the scored output (units^2).
    fraction : float
        Its share of the total variance (0..1).
    three_sigma : float
        ``3 sqrt(variance)``.
    variance_S : float or None
        Its mean square on the sliding variable ``S`` (DVSC controllers).

    Examples
    --------
    >>> DisturbanceShare("RRO", "harmonic", "output", 1e-4, 0.5, 0.03, None).three_sigma
    0.03
    """

    name: str
    kind: str
    where: str
    variance: float
    fraction: float
    three_sigma: float
    variance_S: float | None


@dataclass(frozen=True, repr=False)
class PesAnalysis(Result):
    """Analytic 3-sigma PES with its split, per-source shares, spectrum and cumulative 3-sigma.

    Attributes
    ----------
    output : str
        ``"pes"`` or ``"off_track"``.
    three_sigma : float
        Output units (``inf`` for an unstable loop).
    three_sigma_percent : float or None
        In % of the track pitch (when given).
    track_pitch : float or None
        Output units.
    rms_rro, sigma_nrro : float
        RMS of the deterministic part, standard deviation of the random part.
    combine : str
    shares : tuple of DisturbanceShare
    rro_hz, rro_amplitude, rro_gain, rro_phase_deg : ndarray
        Per harmonic (all RRO sources): frequency, output amplitude, ``|T|``, output phase.
    freq_hz, psd, cumulative_three_sigma : ndarray
        Spectrum grid, one-sided PSD of the random part (units^2/Hz), and
        the cumulative 3-sigma (RRO lines included); empty without a spectrum.
    spectrum_ratio : float or None
        Integral of ``psd`` over the Lyapunov variance of the random part (1 when resolved).
    sigma_S : float or None
        RMS of the sliding variable (DVSC), RRO and noise combined as ``rss``.
    stable : bool
    unstable_reason : str or None
    residual : float
        Largest Lyapunov residual.

    Examples
    --------
    >>> import control
    >>> from dvsc.design.baseline import pid
    >>> from dvsc.analysis.servo import servo_loop
    >>> from dvsc.models.disturbances import sensor_noise
    >>> P = control.ss([[0.5]], [[1.0]], [[1.0]], 0.0, 1e-3)
    >>> r = pes_analysis(servo_loop(P, pid(0.25, 0.0, 0.0, 1e-3), disturbances=[sensor_noise(0.1)]), spectrum=False)
    >>> round(r.three_sigma, 6)  # pes = S n, S = (z - 0.5)/(z - 0.25): variance 0.01 (1 + 0.0625/0.9375)
    0.309839
    """

    _plot_kind = "pes_spectrum"

    output: str
    three_sigma: float
    three_sigma_percent: float | None
    track_pitch: float | None
    rms_rro: float
    sigma_nrro: float
    combine: str
    shares: tuple
    rro_hz: np.ndarray
    rro_amplitude: np.ndarray
    rro_gain: np.ndarray
    rro_phase_deg: np.ndarray
    freq_hz: np.ndarray = field(repr=False)
    psd: np.ndarray = field(repr=False)
    cumulative_three_sigma: np.ndarray = field(repr=False)
    spectrum_ratio: float | None
    sigma_S: float | None
    stable: bool
    unstable_reason: str | None
    residual: float
    psd_by_source: dict = field(default_factory=dict, repr=False)

    def summary(self) -> str:
        """One line: instability first, else 3-sigma, its split and the largest share."""
        if not self.stable:
            return f"closed loop UNSTABLE ({self.unstable_reason}): no PES"
        pct = f" = {percent(self.three_sigma_percent)} of track pitch" if self.three_sigma_percent is not None else ""
        top = max(self.shares, key=lambda s: s.fraction, default=None)
        big = f"; largest share {top.name} {percent(100.0 * top.fraction)} of the variance" if top is not None else ""
        return (f"3-sigma {self.output} {num(self.three_sigma)}{pct} (RRO rms {num(self.rms_rro)}, "
                f"NRRO sigma {num(self.sigma_nrro)}, {self.combine}){big}")


def _rows(loop: ServoLoop, output: str) -> list[int]:
    if output not in ("pes", "off_track"):
        raise InputError(f"output must be 'pes' or 'off_track'; got {output!r}")
    rows = [loop.outputs.index(output)]
    if "S" in loop.outputs:
        rows.append(loop.outputs.index("S"))
    return rows


def _noise_variance(loop: ServoLoop, col: int, rows: list[int], model: Any) -> tuple[np.ndarray, float]:
    """Stationary variance of ``rows`` with the shaping ``model`` (unit white in) at exogenous input ``col``."""
    A, b, c, d = loop.A, loop.B[:, [col]], loop.C[rows], loop.D[rows][:, [col]]
    Aw, Bw, Cw, Dw = model.A, model.B, model.C, model.D
    n, q = A.shape[0], Aw.shape[0]
    Aa = np.block([[A, b @ Cw], [np.zeros((q, n)), Aw]])
    Ba = np.vstack([b @ Dw, Bw])
    Ca = np.hstack([c, d @ Cw])
    Da = d @ Dw
    P, res = stationary_covariance(Aa, Ba @ Ba.T)
    return np.diag(Ca @ P @ Ca.T + Da @ Da.T).copy(), res


def _psd_grid(loop: ServoLoop, lo: float, hi: float, extra: np.ndarray) -> np.ndarray:
    f = np.linspace(lo, hi, PSD_POINTS)
    w = add_pole_points(2 * np.pi * f, loop.poles, loop.ts) / (2 * np.pi)
    return np.unique(np.concatenate([w, extra[(extra >= lo) & (extra <= hi)]]))


def _channel_response(loop: ServoLoop, col: int, rows: list[int], f: np.ndarray) -> np.ndarray:
    red = ReducedSystems(loop.A, loop.B[:, [col]], loop.C[rows], loop.D[rows][:, [col]], dt=loop.ts)
    return red(2 * np.pi * f)[:, :, 0]  # (len(f), len(rows))


def pes_analysis(loop: ServoLoop, disturbances: Any = None, *, output: Literal["pes", "off_track"] = "pes",
                 track_pitch: float | None = None, tpi: float | None = None,
                 combine: Literal["rss", "linear"] = "rss", spectrum: bool = True,
                 freq_hz: Any = None) -> PesAnalysis:
    """Analytic 3-sigma PES of the loop under its disturbances (module docstring).

    Parameters
    ----------
    loop : ServoLoop
    disturbances : disturbance model or sequence, optional
        Default: the loop's own (``servo_loop(..., disturbances=...)``).
    output : {"pes", "off_track"}
        The measured PES (with sensor noise; what the controller sees) or the true off-track error.
    track_pitch : float, optional
        Track pitch in output units (for % of track pitch); or
    tpi : float, optional
        tracks per inch, when the output is in inches (track pitch ``1/tpi``).
    combine : {"rss", "linear"}
        How RRO and NRRO make one 3-sigma.
    spectrum : bool
        Compute the PSD and the cumulative 3-sigma (off: the fast path).
    freq_hz : array_like, optional
        Spectrum grid (Hz, ascending, below Nyquist); default
        :data:`SPECTRUM_POINTS` linear points to Nyquist plus pole points.

    Returns
    -------
    PesAnalysis

    Raises
    ------
    InputError
        Not a :class:`ServoLoop`; a bad output or combine; both
        ``track_pitch`` and ``tpi``; an RRO harmonic at or above Nyquist.
    NumericalError
        A Lyapunov solution fails its residual check.

    Examples
    --------
    >>> import control
    >>> from dvsc.design.baseline import pid
    >>> from dvsc.analysis.servo import servo_loop
    >>> from dvsc.models.disturbances import rro
    >>> P = control.ss([[0.5]], [[1.0]], [[1.0]], 0.0, 1e-3)
    >>> r = pes_analysis(servo_loop(P, pid(0.25, 0.0, 0.0, 1e-3)), [rro(1e-6, [0.2])], track_pitch=1.0, spectrum=False)
    >>> round(r.three_sigma_percent, 3)  # 3 * 0.2 / sqrt(2) * |S(1)| = 0.4243 * 2/3
    28.284
    """
    if not isinstance(loop, ServoLoop):
        raise InputError(f"loop must be a ServoLoop (from dvsc.analysis.servo.servo_loop); got {type(loop).__name__}")
    dist = loop.disturbances if disturbances is None else as_disturbances(disturbances)
    rows = _rows(loop, output)
    if combine not in ("rss", "linear"):
        raise InputError(f"combine must be 'rss' or 'linear'; got {combine!r}")
    if track_pitch is not None and tpi is not None:
        raise InputError("give track_pitch or tpi, not both")
    pitch = as_positive(track_pitch, "track_pitch") if track_pitch is not None else (
        1.0 / as_positive(tpi, "tpi") if tpi is not None else None)
    ts, nyq = loop.ts, 0.5 / loop.ts
    ok, why = stability(loop.poles, ts)
    hz, amp, gain, phase = [], [], [], []
    if not ok:
        inf = float("inf")
        e = np.zeros(0)
        shares = tuple(DisturbanceShare(d.name, d.kind, d.where, inf, float("nan"), inf, None) for d in dist)
        return PesAnalysis(output, inf, inf if pitch else None, pitch, inf, inf, combine, shares, e, e, e, e, e, e, e,
                           None, None, False, why, float("nan"))
    var_rro, var_rro_S, var_n, var_n_S, res = 0.0, 0.0, 0.0, 0.0, 0.0
    per: list[tuple[Any, float, float | None]] = []
    rnd = []
    for d in dist:
        col = EXOGENOUS.index(_CHANNEL[d.where])
        if d.kind == "harmonic":
            d.check_rate(ts)
            T = _channel_response(loop, col, rows, d.frequencies_hz)
            v = float(np.sum((d.amplitudes * np.abs(T[:, 0])) ** 2) / 2.0)
            vS = float(np.sum((d.amplitudes * np.abs(T[:, 1])) ** 2) / 2.0) if len(rows) > 1 else None
            hz += d.frequencies_hz.tolist()
            amp += (d.amplitudes * np.abs(T[:, 0])).tolist()
            gain += np.abs(T[:, 0]).tolist()
            phase += (d.phases_deg + np.angle(T[:, 0], deg=True)).tolist()
            var_rro, var_rro_S = var_rro + v, var_rro_S + (vS or 0.0)
        elif d.kind == "psd":
            lo, hi = d.band(ts)
            f = _psd_grid(loop, lo, hi, d.freq_hz)
            T = _channel_response(loop, col, rows, f)
            Sd = d.psd_at(f)
            v = float(np.trapezoid(np.abs(T[:, 0]) ** 2 * Sd, f))
            vS = float(np.trapezoid(np.abs(T[:, 1]) ** 2 * Sd, f)) if len(rows) > 1 else None
            var_n, var_n_S = var_n + v, var_n_S + (vS or 0.0)
            rnd.append((d, col))
        else:
            vv, r = _noise_variance(loop, col, rows, d.discrete(ts))
            res = max(res, r)
            v, vS = float(vv[0]), (float(vv[1]) if len(rows) > 1 else None)
            var_n, var_n_S = var_n + v, var_n_S + (vS or 0.0)
            rnd.append((d, col))
        per.append((d, v, vS))
    total = var_rro + var_n
    shares = tuple(DisturbanceShare(d.name, d.kind, d.where, v, v / total if total > 0 else 0.0, 3.0 * math.sqrt(v), vS)
                   for d, v, vS in per)
    rms_rro, sig_n = math.sqrt(var_rro), math.sqrt(var_n)
    three = 3.0 * math.sqrt(total) if combine == "rss" else 3.0 * (rms_rro + sig_n)
    sigma_S = math.sqrt(var_rro_S + var_n_S) if len(rows) > 1 else None
    f_sp, psd, cum, ratio, by = np.zeros(0), np.zeros(0), np.zeros(0), None, {}
    if spectrum:
        f_sp = _spectrum_grid(loop, freq_hz, nyq)
        psd = np.zeros(f_sp.size)
        for d, col in rnd:
            T = _channel_response(loop, col, rows[:1], f_sp)[:, 0]
            if d.kind == "psd":
                p = np.abs(T) ** 2 * d.psd_at(f_sp)
            else:
                H = d.discrete(ts).response(f_sp)
                p = 2.0 * ts * np.sum(np.abs(T[:, None] * H) ** 2, axis=1)
            by[d.name] = p
            psd = psd + p
        cv = np.concatenate([[0.0], np.cumsum(0.5 * (psd[1:] + psd[:-1]) * np.diff(f_sp))])
        ratio = float(cv[-1] / var_n) if var_n > 0 else None
        lines = np.asarray(hz)
        cv = cv + np.array([np.sum(np.asarray(amp)[lines <= x] ** 2) / 2.0 for x in f_sp]) if lines.size else cv
        cum = 3.0 * np.sqrt(cv)
    return PesAnalysis(output, three, 100.0 * three / pitch if pitch else None, pitch, rms_rro, sig_n, combine, shares,
                       np.asarray(hz), np.asarray(amp), np.asarray(gain), np.asarray(phase), f_sp, psd, cum, ratio,
                       sigma_S, True, None, res, by)


def _spectrum_grid(loop: ServoLoop, freq_hz: Any, nyq: float) -> np.ndarray:
    if freq_hz is not None:
        f = np.sort(np.asarray(freq_hz, dtype=float).ravel())
        if f.size < 2 or f[0] < 0 or f[-1] > nyq:
            raise InputError(f"freq_hz must hold at least two frequencies in [0, {nyq:g}] Hz")
        return f
    f = np.linspace(0.0, nyq, SPECTRUM_POINTS)
    return add_pole_points(2 * np.pi * f, loop.poles, loop.ts) / (2 * np.pi)


def three_sigma_pes(loop: ServoLoop, disturbances: Any = None, *, output: Literal["pes", "off_track"] = "pes",
                    combine: Literal["rss", "linear"] = "rss") -> float:
    """The analytic 3-sigma PES alone (the fast path of :func:`pes_analysis`; ``inf`` if unstable).

    Parameters
    ----------
    loop : ServoLoop
    disturbances : optional
        Default: the loop's own.
    output : {"pes", "off_track"}
    combine : {"rss", "linear"}

    Returns
    -------
    float
        Output units.

    Raises
    ------
    InputError, NumericalError
        As :func:`pes_analysis`.

    Examples
    --------
    >>> import control
    >>> from dvsc.design.baseline import pid
    >>> from dvsc.analysis.servo import servo_loop
    >>> from dvsc.models.disturbances import sensor_noise
    >>> P = control.ss([[0.5]], [[1.0]], [[1.0]], 0.0, 1e-3)
    >>> round(three_sigma_pes(servo_loop(P, pid(0.25, 0.0, 0.0, 1e-3)), [sensor_noise(0.1)], output="off_track"), 6)
    0.07746
    """
    return pes_analysis(loop, disturbances, output=output, combine=combine, spectrum=False).three_sigma
