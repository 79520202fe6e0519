"""Drive disturbances as models: where each enters, its discrete shaping model and its PSD.

Factories (issue 10.1): :func:`rro` (spindle harmonics), :func:`nrro` (shaped noise),
:func:`nrro_psd` (PSD table), :func:`sensor_noise`, :func:`force_noise`;
:func:`dvsc.design.implemented.kalman_weights` makes target-filter weights of them.

``where``: ``"input"``, added to the control at the plant input (through its
ZOH and delay); ``"output"``, added to the plant output (runout: the head
relative to the track is ``y + d``); ``"sensor"``, added to the measurement
only (``y_m = y + d_out + n``), not to the true off-track error.

Conventions
-----------
* A random disturbance's **discrete model** (:class:`NoiseModel`) is driven by
  unit white noise ``w(k) ~ N(0, I)`` at the controller rate.
* A **continuous shaping filter** ``x' = Af x + Bf w`` is driven by white noise
  of two-sided intensity ``q`` (``E w(t) w(s) = q delta(t - s)``), as
  :class:`dvsc.simulate.ShapedNoise` takes it. ``method="exact"``: ``A = e^{Af ts}``,
  ``B B' = int_0^ts e^{Af s} Bf q Bf' e^{Af' s} ds`` (:func:`dvsc.lti.van_loan`);
  ``"zoh"``: a held white sequence of variance ``q / ts`` (:func:`dvsc.lti.c2d`).
  ``rms=`` scales the model to exactly that RMS. A discrete filter runs at the
  controller rate, driven by a sequence of variance ``intensity``.
* **PSDs are one-sided**, units^2/Hz over ``0 <= f <= fs/2``: the variance is
  ``int_0^{fs/2} S(f) df``; unit discrete white noise has ``S = 2 ts``.
* **RRO** is ``d(t) = sum_k a_k sin(2 pi h_k f_spindle t + phi_k)`` (phases in degrees).
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any, ClassVar, Literal

import numpy as np

from .._result import Result
from .._tol import EPS
from .._validate import as_positive, as_system, as_vector, reject_text
from ..errors import DimensionError, InputError, NumericalError

__all__ = ["NoiseModel", "Harmonics", "FilteredNoise", "PsdNoise", "rro", "nrro", "nrro_psd", "sensor_noise",
           "force_noise", "as_disturbances", "stationary_covariance", "LYAPUNOV_RESIDUAL_MAX"]

Where = Literal["input", "output", "sensor"]
_WHERE = ("input", "output", "sensor")

#: Largest accepted relative residual of a discrete Lyapunov solution. Scaled
#: solves land at 1e-16..1e-13; 1e-8 still rejects a solver that lost the answer
#: while leaving room for loops with poles within 1e-4 of the unit circle
#: (condition ~ 1 / (1 - |z|^2)).
LYAPUNOV_RESIDUAL_MAX = 1e-8
#: A continuous pole with Re(s) >= -this * max(|s|, 1), or a discrete one with
#: |z| >= 1 - this, is not strictly stable: its noise has no stationary variance.
_STABILITY_MARGIN = 1e3 * EPS
_TS_RTOL = 1e-9  # two sample times this close (relative) are one rate (25e-6 and 1 / 40e3)


def _where(where: Any, name: str) -> str:
    if where not in _WHERE:
        raise InputError(f"{name}: where must be one of {_WHERE}; got {where!r}")
    return str(where)


def stationary_covariance(A: Any, W: Any) -> tuple[np.ndarray, float]:
    """Stationary covariance ``P = A P A' + W`` of ``x(k+1) = A x + v``, ``E v v' = W``.

    :func:`scipy.linalg.solve_discrete_lyapunov` in exact power-of-two
    balanced coordinates (:func:`dvsc.lti.state_scaling`), mapped back and
    checked: the relative residual ``||A P A' - P + W|| / (||A||^2 ||P|| +
    ||P|| + ||W||)`` (scaled coordinates) must be below :data:`LYAPUNOV_RESIDUAL_MAX`.

    Parameters
    ----------
    A, W : (n, n) array_like
        Strictly stable ``A``; symmetric positive semi-definite ``W``.

    Returns
    -------
    (P, residual) : ((n, n) ndarray, float)

    Raises
    ------
    InputError
        ``A`` not square or not strictly stable; ``W`` of the wrong shape.
    NumericalError
        The residual check fails.

    Examples
    --------
    >>> P, res = stationary_covariance([[0.5]], [[0.75]])
    >>> float(P[0, 0]), res < 1e-14
    (1.0, True)
    """
    import scipy.linalg as sla  # with dvsc.lti ~0.6 s to import (docs/STATUS.md): `import dvsc.models` stays light

    from ..lti.scaling import state_scaling  # as above

    A, W = np.asarray(A, dtype=float), np.asarray(W, dtype=float)
    n = A.shape[0] if A.ndim == 2 and A.shape[0] == A.shape[1] else -1
    if n < 0 or W.shape != (n, n):
        raise DimensionError(f"A must be square and W of its size; got A {A.shape}, W {W.shape}")
    if n == 0:
        return np.zeros((0, 0)), 0.0
    if not (rho := float(np.max(np.abs(np.linalg.eigvals(A))))) < 1.0:
        raise InputError(f"A must be strictly stable for a stationary covariance; spectral radius {rho:.12g}")
    T = state_scaling(A)
    As, Ws = A / T[:, None] * T[None, :], W / T[:, None] / T[None, :]
    Ps = sla.solve_discrete_lyapunov(As, Ws := 0.5 * (Ws + Ws.T))
    Ps = 0.5 * (Ps + Ps.T)
    scale = np.linalg.norm(As) ** 2 * np.linalg.norm(Ps) + np.linalg.norm(Ps) + np.linalg.norm(Ws)
    res = float(np.linalg.norm(As @ Ps @ As.T - Ps + Ws) / scale) if scale > 0 else 0.0
    if not np.isfinite(res) or res > LYAPUNOV_RESIDUAL_MAX:
        raise NumericalError(f"discrete Lyapunov solution failed its check: relative residual {res:.3g} "
                             f"(spectral radius {rho:.12g})")
    return Ps * T[:, None] * T[None, :], res


@dataclass(frozen=True, repr=False)
class NoiseModel(Result):
    """Discrete shaping model ``x(k+1) = A x + B w``, ``d = C x + D w``, ``w ~ N(0, I)`` at ``ts``.

    Attributes
    ----------
    A, B, C, D : ndarray
        ``(q, q)``, ``(q, r)``, ``(1, q)``, ``(1, r)``; ``q = 0`` for white noise.
    ts : float
        Controller sample time (s).
    where, name : str

    Examples
    --------
    >>> m = sensor_noise(0.01).discrete(25e-6)
    >>> m.A.shape, float(m.D[0, 0]), round(m.variance(), 12)
    ((0, 0), 0.01, 0.0001)
    """

    A: np.ndarray
    B: np.ndarray
    C: np.ndarray
    D: np.ndarray
    ts: float
    where: str
    name: str

    @property
    def statespace(self) -> Any:
        """The model as a discrete ``control.StateSpace`` (``dt = ts``)."""
        import control  # ~1.3 s to import (docs/STATUS.md): loaded only when a system object is asked for

        return control.ss(self.A, self.B, self.C, self.D, self.ts)

    def variance(self) -> float:
        """Stationary variance ``C P C' + D D'`` (:func:`stationary_covariance`)."""
        P, _ = stationary_covariance(self.A, self.B @ self.B.T)
        return float((self.C @ P @ self.C.T + self.D @ self.D.T)[0, 0])

    def response(self, freq_hz: Any) -> np.ndarray:
        """``H(e^{j 2 pi f ts})``, shape ``(len(f), r)`` (one column per draw)."""
        f, q = as_vector(freq_hz, "freq_hz"), self.A.shape[0]
        if q == 0:
            return np.tile(self.D[0].astype(complex), (f.size, 1))
        z = np.exp(2j * np.pi * f * self.ts)
        X = np.linalg.solve(z[:, None, None] * np.eye(q) - self.A, np.broadcast_to(self.B, (f.size,) + self.B.shape))
        return (self.C @ X)[:, 0, :] + self.D[0]

    def psd(self, freq_hz: Any) -> np.ndarray:
        """One-sided PSD (units^2/Hz): ``2 ts sum_j |H_j(e^{j 2 pi f ts})|^2``."""
        return 2.0 * self.ts * np.sum(np.abs(self.response(freq_hz)) ** 2, axis=1)


@dataclass(frozen=True, repr=False)
class Harmonics(Result):
    """Repeatable runout ``d(t) = sum_k a_k sin(2 pi h_k f_spindle t + phi_k)``; build with :func:`rro`.

    Attributes
    ----------
    spindle_hz : float
    orders : ndarray
        Harmonic numbers ``h_k`` (integers >= 1).
    amplitudes, phases_deg : ndarray
    where, name : str

    Examples
    --------
    >>> d = rro(120.0, [0.05, 0.02])
    >>> d.frequencies_hz.tolist(), round(d.rms, 6)
    ([120.0, 240.0], 0.038079)
    """

    spindle_hz: float
    orders: np.ndarray
    amplitudes: np.ndarray
    phases_deg: np.ndarray
    where: str = "output"
    name: str = "RRO"
    kind: ClassVar[str] = "harmonic"
    random: ClassVar[bool] = False

    @property
    def frequencies_hz(self) -> np.ndarray:
        """``h_k f_spindle`` (Hz)."""
        return self.orders * self.spindle_hz

    @property
    def rms(self) -> float:
        """``sqrt(sum a_k^2 / 2)``."""
        return float(np.sqrt(np.sum(self.amplitudes**2) / 2.0))

    def variance(self, ts: float | None = None) -> float:
        """Mean square ``sum a_k^2 / 2`` (with ``ts``, the harmonics are checked against Nyquist first)."""
        _ = None if ts is None else self.check_rate(ts)
        return self.rms**2

    def check_rate(self, ts: float) -> None:
        """Raise :class:`InputError` if a harmonic is at or above the Nyquist frequency ``1/(2 ts)``."""
        ts = as_positive(ts, "ts")
        bad = np.flatnonzero(self.frequencies_hz >= 0.5 / ts)
        if bad.size:
            k = int(bad[0])
            raise InputError(f"{self.name}: harmonic {int(self.orders[k])} at {self.frequencies_hz[k]:g} Hz is at or "
                             f"above the Nyquist frequency {0.5 / ts:g} Hz of ts = {ts:g} s; it would alias")

    def sample(self, n_steps: int, ts: float, seed: Any = None, *, t0: float = 0.0) -> np.ndarray:
        """``d(t0 + k ts)``, ``k = 0 .. n_steps - 1`` (``seed`` ignored: deterministic)."""
        self.check_rate(ts)
        t = t0 + np.arange(int(n_steps)) * ts
        arg = 2 * np.pi * self.frequencies_hz[:, None] * t[None, :] + np.deg2rad(self.phases_deg)[:, None]
        return np.sum(self.amplitudes[:, None] * np.sin(arg), axis=0)


@dataclass(frozen=True, repr=False)
class FilteredNoise(Result):
    """White noise through a shaping filter (NRRO, flutter, sensor or force noise; no states: white).

    Attributes
    ----------
    A, B, C, D : ndarray
        The SISO shaping filter.
    dt : float or None
        ``None``: continuous (or static); else the filter's sample time.
    rms, intensity : float or None
        Exactly one is set (module conventions).
    method : {"exact", "zoh"}
    where, name : str

    Examples
    --------
    >>> import control
    >>> d = nrro(control.tf([2 * 3.1416 * 2000], [1, 2 * 3.1416 * 2000]), rms=0.02)
    >>> round(d.discrete(25e-6).variance() ** 0.5, 12), d.kind
    (0.02, 'filtered')
    """

    A: np.ndarray
    B: np.ndarray
    C: np.ndarray
    D: np.ndarray
    dt: float | None
    rms: float | None
    intensity: float | None
    method: str = "exact"
    where: str = "output"
    name: str = "NRRO"
    random: ClassVar[bool] = True
    _cache: dict = field(default_factory=dict, repr=False, compare=False, metadata={"json": False})

    @property
    def kind(self) -> str:
        """``"white"`` (no states) or ``"filtered"``."""
        return "white" if self.A.shape[0] == 0 else "filtered"

    def discrete(self, ts: float) -> NoiseModel:
        """The :class:`NoiseModel` at the controller rate ``ts`` (module conventions).

        Raises :class:`InputError` if a discrete filter's ``dt`` is not ``ts``.
        """
        ts = as_positive(ts, "ts")
        if ts in self._cache:
            return self._cache[ts]
        from ..lti import c2d, van_loan  # as in stationary_covariance: only when a model is sampled

        A, B, C, D = self.A, self.B, self.C, self.D
        q = 1.0 if self.intensity is None else self.intensity
        if self.dt is not None and abs(self.dt - ts) > _TS_RTOL * ts:
            raise InputError(f"{self.name}: the discrete shaping filter has dt = {self.dt:g} s but the controller "
                             f"runs at ts = {ts:g} s; give it at the controller rate or as a continuous filter")
        if self.dt is not None or A.shape[0] == 0:
            Ad, Bw, Dw = A, B * np.sqrt(q), D * np.sqrt(q)
        elif self.method == "exact":
            Ad, _ = c2d(A, B, ts)
            Qd = van_loan(A, B, np.array([[q]]), ts)
            t = np.exp2(np.round(np.log2(np.sqrt(np.where(np.diag(Qd) > 0, np.diag(Qd), 1.0)))))  # exact scaling
            w, V = np.linalg.eigh(Qd / t[:, None] / t[None, :])
            Bw = (V * np.sqrt(np.clip(w, 0.0, None))[None, :]) * t[:, None]
            Dw = np.zeros((1, Bw.shape[1]))
        else:
            Ad, Bd = c2d(A, B, ts)
            Bw, Dw = Bd * np.sqrt(q / ts), D * np.sqrt(q / ts)
        m = NoiseModel(Ad, Bw, C.copy(), Dw, ts, self.where, self.name)
        if self.rms is not None:
            g = self.rms / np.sqrt(m.variance())
            m = NoiseModel(Ad, Bw * g, C.copy(), Dw * g, ts, self.where, self.name)
        self._cache[ts] = m
        return m

    def variance(self, ts: float) -> float:
        """Variance of the sampled disturbance at rate ``ts``."""
        return self.discrete(ts).variance()


@dataclass(frozen=True, repr=False)
class PsdNoise(Result):
    """Noise given by a one-sided PSD table; see :func:`nrro_psd`.

    ``S(f)`` is linear between the points, zero outside; content above the
    controller's Nyquist frequency is left out (it would alias).

    Attributes
    ----------
    freq_hz, psd : ndarray
        Strictly increasing frequencies >= 0 (Hz); values >= 0 (units^2/Hz).
    where, name : str

    Examples
    --------
    >>> d = nrro_psd([0.0, 1000.0, 2000.0], [1e-6, 1e-6, 0.0])
    >>> round(d.variance(25e-6), 12)
    0.0015
    """

    freq_hz: np.ndarray
    psd: np.ndarray
    where: str = "output"
    name: str = "NRRO"
    kind: ClassVar[str] = "psd"
    random: ClassVar[bool] = True

    def psd_at(self, freq_hz: Any) -> np.ndarray:
        """``S(f)`` by linear interpolation (zero outside the table)."""
        return np.interp(as_vector(freq_hz, "freq_hz"), self.freq_hz, self.psd, left=0.0, right=0.0)

    def band(self, ts: float) -> tuple[float, float]:
        """The part of the table the loop sees at rate ``ts``: ``(f_min, min(f_max, fs/2))``."""
        nyq, lo = 0.5 / as_positive(ts, "ts"), float(self.freq_hz[0])
        if lo >= nyq:
            raise InputError(f"{self.name}: the PSD table starts at {lo:g} Hz, at or above the Nyquist frequency "
                             f"{nyq:g} Hz of ts = {ts:g} s")
        return lo, min(float(self.freq_hz[-1]), nyq)

    def variance(self, ts: float) -> float:
        """``int S(f) df`` over :meth:`band` (exact for the piecewise-linear table)."""
        lo, hi = self.band(ts)
        f = np.unique(np.concatenate([self.freq_hz[(self.freq_hz > lo) & (self.freq_hz < hi)], [lo, hi]]))
        return float(np.trapezoid(self.psd_at(f), f))


_MODELS = (Harmonics, FilteredNoise, PsdNoise)


def rro(spindle_hz: float, amplitudes: Any, phases_deg: Any = None, *, orders: Any = None,
        where: Where = "output", name: str = "RRO") -> Harmonics:
    """Repeatable runout as harmonics of the spindle frequency.

    Parameters
    ----------
    spindle_hz : float
        Spindle frequency (Hz), e.g. 120 for 7200 rpm.
    amplitudes, phases_deg : array_like
        Per harmonic: amplitude >= 0, phase in degrees (default 0).
    orders : array_like of int, optional
        Harmonic numbers (default ``1 .. len(amplitudes)``).
    where, name : str

    Returns
    -------
    Harmonics

    Raises
    ------
    InputError
        A non-positive spindle frequency, negative amplitudes, orders that are
        not distinct integers >= 1, mismatched lengths.

    Examples
    --------
    >>> rro(120.0, [0.05, 0.02], [0.0, 90.0], orders=[1, 3]).frequencies_hz.tolist()
    [120.0, 360.0]
    """
    f = as_positive(spindle_hz, "spindle_hz")
    a = as_vector(amplitudes, "amplitudes")
    if np.any(a < 0):
        raise InputError(f"{name}: amplitudes must be >= 0 (give the sign through the phase); got {a.tolist()}")
    ph = np.zeros(a.size) if phases_deg is None else as_vector(phases_deg, "phases_deg", size=a.size)
    h = np.arange(1, a.size + 1, dtype=float) if orders is None else as_vector(orders, "orders", size=a.size)
    if np.any(h < 1) or np.any(h != np.round(h)) or np.unique(h).size != h.size:
        raise InputError(f"{name}: orders must be distinct integers >= 1 (harmonic numbers); got {h.tolist()}")
    return Harmonics(f, h, a, ph, _where(where, name), str(name))


def nrro(filter: Any, *, rms: float | None = None, intensity: float | None = None,
         method: Literal["exact", "zoh"] = "exact", where: Where = "output", name: str = "NRRO") -> FilteredNoise:
    """Noise shaped by a filter: NRRO / disk flutter (``where="input"``: a shaped force).

    Parameters
    ----------
    filter : control.StateSpace or TransferFunction
        SISO, strictly stable, continuous or discrete (at the controller
        rate). Continuous with ``method="exact"``: strictly proper.
    rms, intensity : float, optional
        RMS of the sampled disturbance, or intensity of the driving white
        noise (module conventions); give exactly one.
    method : {"exact", "zoh"}
        Sampling of a continuous filter.
    where, name : str

    Returns
    -------
    FilteredNoise

    Raises
    ------
    InputError
        Not SISO, not strictly stable, improper for ``"exact"``, both or
        neither of ``rms``/``intensity``, a bad ``method`` or ``where``.

    Examples
    --------
    >>> import control
    >>> nrro(control.tf([1.0], [1.0, -1.0]), rms=0.01)
    Traceback (most recent call last):
    ...
    dvsc.errors.InputError: NRRO: the shaping filter must be strictly stable (poles in the open left half plane); its poles are [1.0]
    """
    s = as_system(filter, name="filter", domain="any")
    if s.B.shape[1] != 1 or s.C.shape[0] != 1:
        raise InputError(f"{name}: the filter must be single-input single-output; got {s.C.shape[0]}x{s.B.shape[1]}")
    if (rms is None) == (intensity is None):
        raise InputError(f"{name}: give exactly one of rms= or intensity=")
    rms_v, q = (None, as_positive(intensity, "intensity")) if rms is None else (as_positive(rms, "rms"), None)
    if method not in ("exact", "zoh"):
        raise InputError(f"{name}: method must be 'exact' or 'zoh'; got {method!r}")
    ev = np.linalg.eigvals(s.A) if s.A.size else np.array([])
    if s.dt is None:
        if not np.all(ev.real < -_STABILITY_MARGIN * np.maximum(np.abs(ev), 1.0)):
            raise InputError(f"{name}: the shaping filter must be strictly stable (poles in the open left half plane); "
                             f"its poles are {[complex(x) if x.imag else float(x.real) for x in np.round(ev, 6)]}")
        if method == "exact" and s.A.size and np.any(s.D != 0):
            raise InputError(f"{name}: a continuous filter with method='exact' must be strictly proper (D = 0): "
                             "continuous white noise through D has no finite variance; use method='zoh'")
    elif ev.size and np.max(np.abs(ev)) >= 1.0 - _STABILITY_MARGIN:
        raise InputError(f"{name}: the shaping filter must be strictly stable (|z| < 1); "
                         f"largest pole modulus {np.max(np.abs(ev)):.12g}")
    return FilteredNoise(s.A, s.B, s.C, s.D, s.dt, rms_v, q, method, _where(where, name), str(name))


def nrro_psd(freq_hz: Any, psd: Any, *, where: Where = "output", name: str = "NRRO") -> PsdNoise:
    """Noise given by a one-sided PSD table (Hz, units^2/Hz).

    Parameters
    ----------
    freq_hz : array_like
        Strictly increasing frequencies >= 0 (at least two).
    psd : array_like
        One-sided PSD >= 0 at each frequency (not all zero).
    where, name : str

    Returns
    -------
    PsdNoise

    Raises
    ------
    InputError
        Unsorted, repeated or negative frequencies, negative PSD values,
        fewer than two points, mismatched lengths, an all-zero table.

    Examples
    --------
    >>> nrro_psd([100.0, 50.0], [1.0, 1.0])
    Traceback (most recent call last):
    ...
    dvsc.errors.InputError: NRRO: the PSD table frequencies must be strictly increasing; entry 1 (50 Hz) follows 100 Hz
    """
    reject_text(freq_hz, "freq_hz", "an array of frequencies in Hz")
    f = as_vector(freq_hz, "freq_hz")
    S = as_vector(psd, "psd", size=f.size)
    if f.size < 2:
        raise InputError(f"{name}: a PSD table needs at least two points; got {f.size}")
    if np.any(f < 0):
        raise InputError(f"{name}: the PSD table frequencies must be >= 0 Hz; got {f[f < 0][0]:g}")
    step = np.diff(f)
    if np.any(step <= 0):
        k = int(np.argmax(step <= 0)) + 1
        raise InputError(f"{name}: the PSD table frequencies must be strictly increasing; entry {k} ({f[k]:g} Hz) "
                         f"follows {f[k - 1]:g} Hz")
    if np.any(S < 0):
        k = int(np.argmax(S < 0))
        raise InputError(f"{name}: PSD values must be >= 0 (units^2/Hz); entry {k} at {f[k]:g} Hz is {S[k]:g}")
    if not np.any(S > 0):
        raise InputError(f"{name}: the PSD table is zero everywhere")
    return PsdNoise(f, S, _where(where, name), str(name))


def _white(std: float, where: str, name: str) -> FilteredNoise:
    return FilteredNoise(np.zeros((0, 0)), np.zeros((0, 1)), np.zeros((1, 0)), np.array([[as_positive(std, "std")]]),
                         None, None, 1.0, "exact", where, str(name))


def sensor_noise(std: float, *, name: str = "sensor noise") -> FilteredNoise:
    """White measurement noise, ``std`` per sample, at the sensor.

    Parameters
    ----------
    std : float
        Standard deviation (output units), > 0.
    name : str

    Returns
    -------
    FilteredNoise
        With no states (``kind == "white"``) and ``where == "sensor"``.

    Raises
    ------
    InputError
        ``std`` not a positive number.

    Examples
    --------
    >>> n = sensor_noise(0.01)
    >>> n.where, n.kind, n.variance(25e-6)
    ('sensor', 'white', 0.0001)
    """
    return _white(std, "sensor", name)


def force_noise(std: float | None = None, *, filter: Any = None, rms: float | None = None,
                intensity: float | None = None, method: Literal["exact", "zoh"] = "exact",
                name: str = "force noise") -> FilteredNoise:
    """Noise at the plant input: white (``std`` per sample) or shaped by ``filter`` (as :func:`nrro`).

    Parameters
    ----------
    std : float, optional
        Standard deviation of white force noise (input units); or
    filter, rms, intensity, method
        a shaping filter as in :func:`nrro`.
    name : str

    Returns
    -------
    FilteredNoise

    Raises
    ------
    InputError
        Both or neither of ``std`` and ``filter``; the errors of :func:`nrro`.

    Examples
    --------
    >>> force_noise(1e-3).where, force_noise(1e-3).kind
    ('input', 'white')
    """
    if (std is None) == (filter is None):
        raise InputError(f"{name}: give std= (white) or filter= (shaped), not both or neither")
    if std is not None:
        return _white(std, "input", name)
    return nrro(filter, rms=rms, intensity=intensity, method=method, where="input", name=name)


def as_disturbances(disturbances: Any) -> tuple:
    """A tuple of disturbance models (one model or a sequence; ``None`` is empty), names unique.

    Parameters
    ----------
    disturbances : Harmonics, FilteredNoise, PsdNoise, a sequence of them, or None

    Returns
    -------
    tuple

    Raises
    ------
    InputError
        An item that is not a disturbance model; two with the same name.

    Examples
    --------
    >>> [d.name for d in as_disturbances([rro(120.0, [0.1]), sensor_noise(0.01)])]
    ['RRO', 'sensor noise']
    """
    items = () if disturbances is None else (disturbances,) if isinstance(disturbances, _MODELS) else tuple(disturbances)
    seen: set[str] = set()
    for i, d in enumerate(items):
        if not isinstance(d, _MODELS):
            raise InputError(f"disturbances[{i}] must be a disturbance model (rro, nrro, nrro_psd, sensor_noise, "
                             f"force_noise); got {type(d).__name__}")
        if d.name in seen:
            raise InputError(f"disturbances[{i}]: the name {d.name!r} is used twice; give each disturbance its own name")
        seen.add(d.name)
    return items
