"""Simulation results and the time-domain metrics of Sections 2.5.3, 5.3 and 5.4."""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

import numpy as np

from .._json import jsonable as _jsonable

from ..errors import InputError

__all__ = ["SimulationResult", "BatchResult", "settling_index"]


def _window(t: np.ndarray, start: float | None, stop: float | None) -> np.ndarray:
    m = np.ones(t.size, bool)
    if start is not None:
        m &= t >= start - 1e-12 * max(1.0, abs(start))
    if stop is not None:
        m &= t < stop
    if not m.any():
        raise InputError(f"the window [{start}, {stop}) s holds no samples (t runs {t[0]} .. {t[-1]} s)")
    return m


def settling_index(y: np.ndarray, target: float, band: float) -> int:
    """First index after which ``|y - target| <= band`` for good (``y.size`` if the last sample is outside)."""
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


@dataclass(frozen=True)
class SimulationResult:
    """Time series of one closed-loop run (Figure 2.8) and its metrics.

    Sample ``k`` (time ``t[k] = k ts``) holds the quantities computed at that
    step: ``y[k] = C x(k)`` (true position), ``y_meas[k]`` (with sensor noise,
    what the observer sees), ``u[k]`` (applied), ``u_c[k]`` (DVSC law),
    ``d[k]`` (input disturbance), ``d_hat[k]``, ``s_hat[k] = G (x_d(k) -
    x_hat(k))`` and ``s[k] = G (x_d(k) - x(k))`` (NaN if the plant order
    differs from the model's). State arrays have ``n_steps + 1`` rows
    (``x(0) .. x(n_steps)``). ``r[k]`` is the set point.
    """

    t: np.ndarray = _TimeField()  # type: ignore[assignment]  # may be built lazily (see _LazyTimes)
    y: np.ndarray
    y_meas: np.ndarray
    r: np.ndarray
    u: np.ndarray
    u_c: np.ndarray
    d: np.ndarray
    d_hat: np.ndarray
    s_hat: np.ndarray
    s: np.ndarray | None
    x: np.ndarray
    xi: np.ndarray
    x_d: np.ndarray
    n_x: int
    phi: float
    ts: float
    tpi: float | None = None
    feedforward: bool = True
    info: dict = field(default_factory=dict)

    # ----------------------------------------------------------------- views
    @property
    def n_steps(self) -> int:
        v = self.__dict__.get("_t_value")
        return v.n if isinstance(v, _LazyTimes) else self.t.size

    @property
    def x_hat(self) -> np.ndarray:
        """Observer estimate of the plant states (``xi[:, :n_x]``)."""
        return self.xi[:, : self.n_x]

    @property
    def inside(self) -> np.ndarray:
        """``|S_hat(k)| <= phi`` (inside the boundary layer)."""
        return np.abs(self.s_hat) <= self.phi

    @property
    def error(self) -> np.ndarray:
        """Position error ``y - r``."""
        return self.y - self.r

    def _tpi(self, tpi: float | None) -> float:
        v = self.tpi if tpi is None else tpi
        if v is None:
            raise InputError("tpi (tracks per inch) is needed; pass tpi= here or to the simulation")
        return float(v)

    def y_tracks(self, tpi: float | None = None) -> np.ndarray:
        """Position in tracks (``y * tpi``)."""
        return self.y * self._tpi(tpi)

    # --------------------------------------------------------------- metrics
    def off_track_percent(self, start: float | None = None, stop: float | None = None, *,
                          tpi: float | None = None) -> float:
        """Largest ``|y - r|`` over ``[start, stop)`` s as % of the track width ``1/tpi`` (Section 2.5.3)."""
        m = _window(self.t, start, stop)
        return float(100.0 * np.max(np.abs(self.error[m])) * self._tpi(tpi))

    def rms(self, start: float | None = None, stop: float | None = None) -> float:
        """RMS of the position error over the window."""
        e = self.error[_window(self.t, start, stop)]
        return float(np.sqrt(np.mean(e * e)))

    def three_sigma(self, start: float | None = None, stop: float | None = None) -> float:
        """Three standard deviations of the position error over the window."""
        e = self.error[_window(self.t, start, stop)]
        return float(3.0 * np.std(e))

    def peak_u(self, start: float | None = None, stop: float | None = None) -> float:
        return float(np.max(np.abs(self.u[_window(self.t, start, stop)])))

    def rms_u(self, start: float | None = None, stop: float | None = None) -> float:
        u = self.u[_window(self.t, start, stop)]
        return float(np.sqrt(np.mean(u * u)))

    def settling_time(self, tol: float = 0.02) -> float:
        """``tol`` (2 %) settling time of ``y`` to the final set point, from the last set-point change.

        The band is ``tol * |r_final - y(t0)|`` (a step) or, for a regulation
        run from an initial condition (constant ``r``), ``tol * |y(0) - r|``.
        Returns ``inf`` if ``y`` is still outside the band at the end (never nan).
        """
        r = self.r
        target = float(r[-1])
        ch = np.flatnonzero(r != target)
        k0 = 0 if ch.size == 0 else int(ch[-1]) + 1
        size = abs(target - float(self.y[k0 - 1 if k0 > 0 else 0])) if k0 > 0 else abs(float(self.y[0]) - target)
        if size == 0:
            size = abs(target) if target != 0 else 0.0
        if size == 0:
            raise InputError("settling_time needs a set-point change or a nonzero initial error")
        k = settling_index(self.y[k0:], target, tol * size)
        if k0 + k >= self.y.size:
            return float("inf")
        return float(k * self.ts)

    def fraction_outside(self, start: float | None = None, stop: float | None = None) -> float:
        """Fraction of samples with ``|S_hat| > phi``."""
        return float(np.mean(~self.inside[_window(self.t, start, stop)]))

    def reaching_violations(self) -> np.ndarray:
        """Steps ``k`` outside the layer where ``|S_hat(k+1)| < |S_hat(k)|`` (eq. 2.24) fails."""
        a = np.abs(self.s_hat)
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
        """All metrics as a dict (window for the error/effort ones)."""
        out = {
            "rms": self.rms(start, stop),
            "three_sigma": self.three_sigma(start, stop),
            "peak_u": self.peak_u(start, stop),
            "rms_u": self.rms_u(start, stop),
            "fraction_outside": self.fraction_outside(start, stop),
            "reaching_condition_held": self.reaching_condition_held(),
            "excursions": self.excursions(),
        }
        if self.tpi is not None:
            out["off_track_percent"] = self.off_track_percent(start, stop)
        try:
            out["settling_time"] = self.settling_time()
        except InputError:
            out["settling_time"] = None
        return out

    def to_dict(self) -> dict:
        d = {k: _jsonable(getattr(self, k)) for k in self.__dataclass_fields__}
        d["metrics"] = _jsonable(self.metrics())
        return d

    def plot(self, ax: Any = None, *, tpi: float | None = None, what: tuple[str, ...] = ("position", "control", "sliding")):
        """Thesis-style figures: position (tracks) vs ms, control effort, sliding function with +/-phi."""
        from ._plot import plot_result

        return plot_result(self, ax=ax, tpi=tpi, what=what)


@dataclass(frozen=True)
class BatchResult:
    """Results of :func:`simulate_batch`: arrays with a leading trajectory axis.

    Recorded series (``record="outputs"`` or ``"states"``) are (n_traj,
    n_steps) views; states (``"states"``) are (n_traj, n_steps, n).
    ``summary`` holds per-trajectory metrics computed in the kernel over
    steps ``k >= metric_start``: ``rms``, ``max_abs_error``, ``rms_u``,
    ``peak_u``, ``fraction_outside``, ``reaching_violations``.
    """

    ts: float
    phi: float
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

    @property
    def n_traj(self) -> int:
        return self.x_final.shape[0]

    def off_track_percent(self, tpi: float | None = None) -> np.ndarray:
        """Per trajectory: 100 * max |y - r| * tpi over the metric window."""
        v = self.tpi if tpi is None else tpi
        if v is None:
            raise InputError("tpi is needed")
        return 100.0 * self.summary["max_abs_error"] * v

    def to_dict(self) -> dict:
        return {k: _jsonable(getattr(self, k)) for k in self.__dataclass_fields__}
