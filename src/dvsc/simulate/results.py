"""Simulation results and the time-domain metrics of Sections 2.5.3, 5.3 and 5.4.

Both result types derive from :class:`dvsc._result.Result` (``to_dict``, a
short ``repr``, ``plot`` drawn by :mod:`dvsc.report.draw_simulate`).
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any, ClassVar

import numpy as np

from .._json import jsonable
from .._result import Result
from ..errors import InputError

__all__ = ["SimulationResult", "BatchResult", "settling_index"]

#: A window start given in seconds selects the sample it names although ``k * ts`` rounds
#: (relative slack, far below one sample period for any run shorter than 1e9 steps).
WINDOW_REL = 1e-12


def _window(t: np.ndarray, start: float | None, stop: float | None) -> np.ndarray:
    m = np.ones(t.size, bool)
    if start is not None:
        m &= t >= start - WINDOW_REL * max(1.0, abs(start))
    if stop is not None:
        m &= t < stop
    if not m.any():
        raise InputError(f"the window [{start}, {stop}) s holds no samples (t runs {t[0]} .. {t[-1]} s)")
    return m


def settling_index(y: np.ndarray, target: float, band: float) -> int:
    """First index after which ``|y - target| <= band`` for good (``y.size`` if the last sample is outside).

    Parameters
    ----------
    y : ndarray
    target, band : float

    Returns
    -------
    int

    Examples
    --------
    >>> settling_index(np.array([0.0, 0.9, 1.05, 0.99, 1.0]), 1.0, 0.02)
    3
    """
    out = np.flatnonzero(np.abs(y - target) > band)
    return 0 if out.size == 0 else int(out[-1]) + 1


class _LazyTimes:
    """``t = arange(n) * ts``, built on first access of ``SimulationResult.t``.

    A 2e6-step run would otherwise spend ~10 % of its time writing a time
    vector that long runs rarely read (same values as building it eagerly).
    """

    __slots__ = ("n", "ts")

    def __init__(self, n: int, ts: float):
        self.n, self.ts = int(n), float(ts)

    def __getstate__(self):
        return (self.n, self.ts)

    def __setstate__(self, state):
        self.n, self.ts = state

    def build(self) -> np.ndarray:
        t = np.arange(self.n, dtype=float)
        t *= self.ts
        return t


class _TimeField:
    """Data descriptor for the ``t`` field: stores an array or a :class:`_LazyTimes`, returns the array."""

    def __set_name__(self, owner, name):
        self.key = f"_{name}_value"

    def __get__(self, obj, objtype=None):
        if obj is None:
            raise AttributeError  # no default for the dataclass field
        v = obj.__dict__[self.key]
        if isinstance(v, _LazyTimes):
            v = v.build()
            obj.__dict__[self.key] = v
        return v

    def __set__(self, obj, value):
        obj.__dict__[self.key] = value


def _need(v: Any, name: str) -> np.ndarray:
    if v is None:
        raise InputError(f"the series {name!r} was not recorded; run again with it in record=")
    return v


@dataclass(frozen=True, repr=False)
class SimulationResult(Result):
    """Time series of one closed-loop run (Figure 2.8 and its extensions) and its metrics.

    Sample ``k`` (time ``t[k] = k ts``) holds the quantities of that step
    (conventions in :mod:`dvsc.simulate.closed_loop`): ``y[k] = C x(k)``
    (plant output), ``y_meas[k]`` (what the observer / controller sees),
    ``u[k]`` (applied plant input), ``u_c[k]`` (DVSC law, or the linear
    controller's output), ``d[k]`` (input disturbance), ``d_hat[k]``,
    ``s_hat[k] = G (x_d(k) - x_hat(k))``, ``s[k] = G (x_d(k) - x(k))`` (None
    when the plant order differs from the model's), ``pes[k] = r - (y + o + v)``
    and ``pes_true[k] = r - (y + o)``. A series not recorded is ``None``.
    State arrays have ``n_steps + 1`` rows (``x(0) .. x(n_steps)``); ``xi``
    is the observer's (or the linear controller's) state. ``r[k]`` is the set point.

    Attributes
    ----------
    t, y, y_meas, r, u, u_c, d, d_hat, s_hat, s, pes, pes_true : ndarray (n_steps,) or None
    x, xi, x_d : ndarray (n_steps + 1, .) or None
    n_x : int
    phi : float or None
    ts : float
    tpi : float or None
    feedforward : bool
    info : dict
        ``method``, ``loop``, ``kernel`` (``"unrolled"`` / ``"generic"``), final states when not recorded.

    Examples
    --------
    >>> from dvsc.simulate import DvscController, Observer, simulate_obdvsc
    >>> A, B, C = [[1.0, 0.01], [0.0, 1.0]], [5e-5, 0.01], [1.0, 0.0]
    >>> ctl = DvscController(A, B, [10.0, 1.0], K=0.025, phi=0.05)
    >>> obs = Observer.plant(A, B, C, [1.0, 20.0])
    >>> r = simulate_obdvsc((A, B, C), obs, ctl, n_steps=400, ts=0.01, x0=[0.1, 0.0], method="reference")
    >>> r.n_steps, bool(abs(r.y[-1]) < 1e-3)
    (400, True)
    """

    _plot_kind: ClassVar[str] = "simulation"
    t: np.ndarray = _TimeField()  # type: ignore[assignment]  # may be built lazily (see _LazyTimes)
    y: np.ndarray | None
    y_meas: np.ndarray | None
    r: np.ndarray
    u: np.ndarray | None
    u_c: np.ndarray | None
    d: np.ndarray | None
    d_hat: np.ndarray | None
    s_hat: np.ndarray | None
    s: np.ndarray | None
    x: np.ndarray | None
    xi: np.ndarray | None
    x_d: np.ndarray | None
    n_x: int
    phi: float | None
    ts: float
    tpi: float | None = None
    feedforward: bool = True
    info: dict = field(default_factory=dict)
    pes: np.ndarray | None = None
    pes_true: np.ndarray | None = None

    # ----------------------------------------------------------------- views
    @property
    def n_steps(self) -> int:
        """Number of steps."""
        v = self.__dict__.get("_t_value")
        return v.n if isinstance(v, _LazyTimes) else self.t.size

    @property
    def x_hat(self) -> np.ndarray:
        """Observer estimate of the plant states (``xi[:, :n_x]``; a current-form observer's prediction)."""
        return _need(self.xi, "xi")[:, : self.n_x]

    @property
    def inside(self) -> np.ndarray:
        """``|S_hat(k)| <= phi`` (inside the boundary layer)."""
        if self.phi is None:
            raise InputError("this run has no boundary layer (linear controller)")
        return np.abs(_need(self.s_hat, "s_hat")) <= self.phi

    @property
    def error(self) -> np.ndarray:
        """Position error ``y - r``."""
        return _need(self.y, "y") - self.r

    def _tpi(self, tpi: float | None) -> float:
        v = self.tpi if tpi is None else tpi
        if v is None:
            raise InputError("tpi (tracks per inch) is needed; pass tpi= here or to the simulation")
        return float(v)

    def y_tracks(self, tpi: float | None = None) -> np.ndarray:
        """Position in tracks (``y * tpi``)."""
        return _need(self.y, "y") * self._tpi(tpi)

    # --------------------------------------------------------------- metrics
    def off_track_percent(self, start: float | None = None, stop: float | None = None, *,
                          tpi: float | None = None) -> float:
        """Largest ``|y - r|`` over ``[start, stop)`` s as % of the track width ``1/tpi`` (Section 2.5.3)."""
        m = _window(self.t, start, stop)
        return float(100.0 * np.max(np.abs(self.error[m])) * self._tpi(tpi))

    def rms(self, start: float | None = None, stop: float | None = None) -> float:
        """RMS of the position error ``y - r`` over the window."""
        e = self.error[_window(self.t, start, stop)]
        return float(np.sqrt(np.mean(e * e)))

    def three_sigma(self, start: float | None = None, stop: float | None = None) -> float:
        """Three standard deviations of the position error ``y - r`` over the window."""
        e = self.error[_window(self.t, start, stop)]
        return float(3.0 * np.std(e))

    def three_sigma_pes(self, start: float | None = None, stop: float | None = None, *,
                        sensor_noise: bool = True) -> float:
        """Three standard deviations of the PES over the window (``pes``, or ``pes_true`` without sensor noise)."""
        v = _need(self.pes if sensor_noise else self.pes_true, "pes" if sensor_noise else "pes_true")
        return float(3.0 * np.std(v[_window(self.t, start, stop)]))

    def peak_u(self, start: float | None = None, stop: float | None = None) -> float:
        """Largest ``|u|`` over the window."""
        return float(np.max(np.abs(_need(self.u, "u")[_window(self.t, start, stop)])))

    def rms_u(self, start: float | None = None, stop: float | None = None) -> float:
        """RMS of ``u`` over the window."""
        u = _need(self.u, "u")[_window(self.t, start, stop)]
        return float(np.sqrt(np.mean(u * u)))

    def settling_time(self, tol: float = 0.02) -> float:
        """``tol`` (2 %) settling time of ``y`` to the final set point, from the last set-point change.

        The band is ``tol * |r_final - y(t0)|`` (a step) or, for a regulation
        run from an initial condition (constant ``r``), ``tol * |y(0) - r|``.
        Returns ``inf`` if ``y`` is still outside the band at the end (never nan).
        """
        r = self.r
        y = _need(self.y, "y")
        target = float(r[-1])
        ch = np.flatnonzero(r != target)
        k0 = 0 if ch.size == 0 else int(ch[-1]) + 1
        size = abs(target - float(y[k0 - 1 if k0 > 0 else 0])) if k0 > 0 else abs(float(y[0]) - target)
        if size == 0:
            size = abs(target) if target != 0 else 0.0
        if size == 0:
            raise InputError("settling_time needs a set-point change or a nonzero initial error")
        k = settling_index(y[k0:], target, tol * size)
        if k0 + k >= y.size:
            return float("inf")
        return float(k * self.ts)

    def fraction_outside(self, start: float | None = None, stop: float | None = None) -> float:
        """Fraction of samples with ``|S_hat| > phi``."""
        return float(np.mean(~self.inside[_window(self.t, start, stop)]))

    def reaching_violations(self) -> np.ndarray:
        """Steps ``k`` outside the layer where ``|S_hat(k+1)| < |S_hat(k)|`` (eq. 2.24) fails."""
        a = np.abs(_need(self.s_hat, "s_hat"))
        out = a[:-1] > self.phi
        bad = out & ~(a[1:] < a[:-1])
        return np.flatnonzero(bad)

    def reaching_condition_held(self) -> bool:
        """Did ``|S_hat(k+1)| < |S_hat(k)|`` hold at every step outside the boundary layer (eq. 2.24)?"""
        return self.reaching_violations().size == 0

    def excursions(self) -> list[tuple[int, int | None]]:
        """Boundary-layer excursions as ``(first step outside, first step back inside or None)``."""
        ins = self.inside
        res: list[tuple[int, int | None]] = []
        k, n = 0, ins.size
        while k < n:
            if not ins[k]:
                j = k
                while j < n and not ins[j]:
                    j += 1
                res.append((k, j if j < n else None))
                k = j
            else:
                k += 1
        return res

    def metrics(self, *, start: float | None = None, stop: float | None = None) -> dict:
        """The metrics the recorded series allow, as a dict (window for the error / effort ones)."""
        out: dict = {}
        if self.y is not None:
            out.update(rms=self.rms(start, stop), three_sigma=self.three_sigma(start, stop))
            if self.tpi is not None:
                out["off_track_percent"] = self.off_track_percent(start, stop)
            try:
                out["settling_time"] = self.settling_time()
            except InputError:
                out["settling_time"] = None
        if self.u is not None:
            out.update(peak_u=self.peak_u(start, stop), rms_u=self.rms_u(start, stop))
        if self.s_hat is not None and self.phi is not None:
            out.update(fraction_outside=self.fraction_outside(start, stop),
                       reaching_condition_held=self.reaching_condition_held(), excursions=self.excursions())
        if self.pes is not None:
            out["three_sigma_pes"] = self.three_sigma_pes(start, stop)
        return out

    def to_dict(self) -> dict:
        """JSON-ready fields and :meth:`metrics`."""
        d = super().to_dict()
        d["metrics"] = jsonable(self.metrics())
        return d


@dataclass(frozen=True, repr=False)
class BatchResult(Result):
    """Results of :func:`~dvsc.simulate.simulate_batch`: arrays with a leading trajectory axis.

    Recorded series are (n_traj, n_steps); states (``record="states"``) are
    (n_traj, n_steps + 1, n). ``summary`` holds per-trajectory metrics
    computed in the kernel over steps ``k >= metric_start``: ``rms``,
    ``max_abs_error`` (of ``y - r``), ``rms_u``, ``peak_u``,
    ``fraction_outside``, ``reaching_violations`` (DVSC only), ``pes_mean``
    and ``three_sigma_pes``.

    Attributes
    ----------
    ts : float
    phi : float or None
    n_x : int
    x_final, xi_final : ndarray (n_traj, .)
    summary : dict of ndarray (n_traj,)
    y, u, s_hat, d_hat, d, r, y_meas, u_c, s, pes, pes_true : ndarray (n_traj, n_steps) or None
    x, xi : ndarray (n_traj, n_steps + 1, .) or None
    tpi : float or None
    info : dict

    Examples
    --------
    >>> import numpy as np
    >>> from dvsc.simulate import DvscController, Observer, simulate_batch
    >>> A, B, C = [[1.0, 0.01], [0.0, 1.0]], [5e-5, 0.01], [1.0, 0.0]
    >>> ctl = DvscController(A, B, [10.0, 1.0], K=0.025, phi=0.05)
    >>> obs = Observer.plant(A, B, C, [1.0, 20.0])
    >>> b = simulate_batch((A, B, C), obs, ctl, n_steps=50, ts=0.01, x0=[[0.1, 0.0], [0.2, 0.0]],
    ...                    method="reference")
    >>> b.n_traj, b.y.shape
    (2, (2, 50))
    """

    _plot_kind: ClassVar[str] = "batch"
    ts: float
    phi: float | None
    n_x: int
    x_final: np.ndarray
    xi_final: np.ndarray
    summary: dict
    y: np.ndarray | None = None
    u: np.ndarray | None = None
    s_hat: np.ndarray | None = None
    d_hat: np.ndarray | None = None
    d: np.ndarray | None = None
    r: np.ndarray | None = None
    x: np.ndarray | None = None
    xi: np.ndarray | None = None
    tpi: float | None = None
    info: dict = field(default_factory=dict)
    y_meas: np.ndarray | None = None
    u_c: np.ndarray | None = None
    s: np.ndarray | None = None
    pes: np.ndarray | None = None
    pes_true: np.ndarray | None = None

    @property
    def n_traj(self) -> int:
        """Number of trajectories."""
        return self.x_final.shape[0]

    @property
    def t(self) -> np.ndarray:
        """Sample times ``k ts`` of the recorded series."""
        return np.arange(int(self.info.get("n_steps", 0))) * self.ts

    def off_track_percent(self, tpi: float | None = None) -> np.ndarray:
        """Per trajectory: 100 * max |y - r| * tpi over the metric window."""
        v = self.tpi if tpi is None else tpi
        if v is None:
            raise InputError("tpi is needed")
        return 100.0 * self.summary["max_abs_error"] * v
