"""White noise through a continuous shaping filter (windage model, eq. 2.58; Figure 2.9).

Discretizing the shaping filter
-------------------------------
A continuous filter ``x' = Af x + Bf w``, ``d = Cf x + Df w`` driven by
continuous white noise of intensity ``q`` (``E w(t) w(s) = q delta(t-s)``)
is sampled exactly by (``method="exact"``)::

    x(k+1) = e^{Af ts} x(k) + v(k),   v(k) ~ N(0, Qd),
    Qd = int_0^ts e^{Af s} Bf q Bf' e^{Af' s} ds       (Van Loan)

which needs ``n_f`` normal draws per step (``Qd`` has full rank). The
thesis's Simulink picture (Figure 2.9: a random number block, held over the
sample period, into the filter) is ``method="zoh"``: the ZOH-discretized
filter ``(Ad, Bd) = c2d(Af, Bf, ts)`` driven by a held white sequence of
variance ``q / ts`` (so that the low-frequency PSD equals ``q``); one draw
per step. Both use the exact power-of-two-scaled exponentials of
:mod:`dvsc.lti` (the windage model spans 30 orders of magnitude). When
``rms`` is given the intensity is set so that the stationary discrete
sequence has exactly that RMS (discrete Lyapunov equation, solved in the
power-of-two coordinates of :func:`dvsc.lti.state_scaling`). The filter
starts from its stationary distribution (``start="stationary"``, default)
or from rest (``start="zero"``); a stationary start and ``rms=`` need a
stable filter (an integrator has no stationary RMS).
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any, Literal

import numpy as np
import scipy.linalg as sla

from .._validate import as_matrix, as_positive, as_system
from ..errors import InputError
from ..lti import c2d, state_scaling, van_loan
from ..lti.scaling import pow2
from .seeds import SeedLike, _rng_from, stream_normals, stream_of
from .signals_base import Disturbance, n_steps_of

__all__ = ["ShapedNoise", "DiscreteShapingFilter", "filter_noise"]

@dataclass(frozen=True)
class DiscreteShapingFilter:
    """Sampled shaping filter ``x(k+1) = Ad x + Bw v``, ``d = Cd x + Dw v``, ``v ~ N(0, I)``.

    ``Pss`` is the stationary covariance of ``x``. Built by
    :meth:`ShapedNoise.discrete`.

    Examples
    --------
    >>> f = ShapedNoise(([[-20.0]], [[20.0]], [[1.0]], 0.0), rms=0.05).discrete(0.01)
    >>> f.n_w, round(f.stationary_rms(), 12)
    (1, 0.05)
    """

    Ad: np.ndarray
    Bw: np.ndarray
    Cd: np.ndarray
    Dw: np.ndarray
    Pss: np.ndarray
    intensity: float
    method: str

    @property
    def n_w(self) -> int:
        """Number of unit normals drawn per step."""
        return self.Bw.shape[1]

    def stationary_rms(self) -> float:
        """RMS of the stationary output sequence, ``sqrt(Cd Pss Cd' + Dw Dw')``."""
        v = self.Cd @ self.Pss @ self.Cd.T + self.Dw @ self.Dw.T
        return float(np.sqrt(max(v[0, 0], 0.0)))

    def to_dict(self) -> dict:
        """JSON-ready matrices."""
        return {k: (v.tolist() if isinstance(v, np.ndarray) else v) for k, v in self.__dict__.items()}


def _sqrt_psd(Q: np.ndarray) -> np.ndarray:
    """A factor ``L`` with ``L L' = Q`` for a symmetric PSD ``Q`` of any scaling."""
    d = np.sqrt(np.abs(np.diag(Q)))
    d[d == 0] = 1.0
    t = pow2(d)  # exact power-of-two scaling
    Qs = Q / t[:, None] / t[None, :]
    w, V = np.linalg.eigh(0.5 * (Qs + Qs.T))
    w = np.clip(w, 0.0, None)
    return (V * np.sqrt(w)[None, :]) * t[:, None]


def _dlyap_scaled(A: np.ndarray, Q: np.ndarray) -> np.ndarray:
    """Stationary covariance ``P = A P A' + Q`` in exact power-of-two coordinates."""
    t = state_scaling(A)
    As = A / t[:, None] * t[None, :]
    Qs = Q / t[:, None] / t[None, :]
    P = sla.solve_discrete_lyapunov(As, Qs)
    P = 0.5 * (P + P.T)
    return P * t[:, None] * t[None, :]


@dataclass(frozen=True)
class ShapedNoise(Disturbance):
    """White noise through a continuous shaping filter (windage model, eq. 2.58; Figure 2.9).

    Parameters
    ----------
    system
        Continuous shaping filter, a ``control.StateSpace`` / ``TransferFunction``
        or a tuple ``(A, B, C, D)``; single input, single output.
    rms
        RMS of the stationary sampled disturbance (set exactly), or
    intensity
        two-sided PSD ``q`` of the continuous white noise (give one of the two).
    method
        ``"exact"`` (default): exact sampling of the continuous process
        (Van Loan covariance, ``n_f`` draws per step); ``"zoh"``: held white
        noise of variance ``q/ts`` into the ZOH-discretized filter (Figure 2.9).
    start
        ``"stationary"`` (default) or ``"zero"`` initial filter state.
    seed
        Default seed (overridden by ``sample(..., seed=)``).

    Raises
    ------
    InputError
        A discrete or non-SISO system, both or neither of ``rms`` /
        ``intensity``, ``D != 0`` with ``method="exact"``, or an unstable
        filter (e.g. an integrator) with ``rms=`` or a stationary start: it
        has no stationary RMS.

    Examples
    --------
    >>> n = ShapedNoise(([[-20.0]], [[20.0]], [[1.0]], 0.0), rms=0.05)
    >>> round(n.discrete(0.01).stationary_rms(), 12)
    0.05
    >>> import control
    >>> ShapedNoise(control.tf([1], [1, 0]), rms=1.0)
    Traceback (most recent call last):
    ...
    dvsc.errors.InputError: ShapedNoise.system has a pole at s = 0 (real part >= 0): it has no stationary RMS; give intensity= and start='zero' to simulate it from rest
    """

    system: Any = None
    rms: float | None = None
    intensity: float | None = None
    method: Literal["exact", "zoh"] = "exact"
    start: Literal["stationary", "zero"] = "stationary"
    seed: Any = None
    random = True
    _counter = True
    _cache: dict = field(default_factory=dict, repr=False, compare=False)

    def __post_init__(self):
        if self.system is None:
            raise InputError("ShapedNoise.system must be given (a continuous shaping filter)")
        if isinstance(self.system, tuple):
            if len(self.system) != 4:
                raise InputError(f"ShapedNoise.system as a tuple must be (A, B, C, D); got {len(self.system)} items")
            A, B, C, D = self.system
            A = as_matrix(A, "ShapedNoise.system A", square=True)
            B = as_matrix(B, "ShapedNoise.system B")
            if B.shape[0] != A.shape[0] and B.shape == (1, A.shape[0]):
                B = B.T
            C = as_matrix(C, "ShapedNoise.system C", shape=(None, A.shape[0]))
            s = as_system(A, B, C, 0.0 if D is None else np.reshape(as_matrix(D, "ShapedNoise.system D"), (1, 1)),
                          name="ShapedNoise.system", domain="continuous")
        else:
            s = as_system(self.system, name="ShapedNoise.system", domain="continuous")
        A, B, C, D = s.A, s.B, s.C, s.D
        if B.shape[1] != 1 or C.shape[0] != 1:
            raise InputError(f"ShapedNoise.system must be single-input single-output; got B {B.shape}, C {C.shape}")
        D = np.asarray(D, float).reshape(1, 1)
        if (self.rms is None) == (self.intensity is None):
            raise InputError("ShapedNoise needs exactly one of rms= or intensity=")
        if self.rms is not None:
            object.__setattr__(self, "rms", as_positive(self.rms, "ShapedNoise.rms"))
        else:
            object.__setattr__(self, "intensity", as_positive(self.intensity, "ShapedNoise.intensity"))
        if self.method not in ("exact", "zoh"):
            raise InputError(f"ShapedNoise.method must be 'exact' or 'zoh'; got {self.method!r}")
        if self.start not in ("stationary", "zero"):
            raise InputError(f"ShapedNoise.start must be 'stationary' or 'zero'; got {self.start!r}")
        if self.method == "exact" and np.any(D != 0):
            raise InputError("ShapedNoise with method='exact' needs D = 0 (continuous white noise has no finite variance)")
        if self.rms is not None or self.start == "stationary":
            ev = np.linalg.eigvals(A)
            bad = ev[ev.real >= 0]
            if bad.size:
                raise InputError(
                    f"ShapedNoise.system has a pole at s = {complex(bad[0]).real + 0.0:.4g}"
                    + (f"{complex(bad[0]).imag:+.4g}j" if bad[0].imag else "")
                    + " (real part >= 0): it has no stationary RMS; give intensity= and start='zero' "
                    "to simulate it from rest")
        object.__setattr__(self, "_abcd", (A, B, C, D))

    def to_dict(self) -> dict:
        """JSON-ready description."""
        A, B, C, D = self._abcd
        return {"type": "ShapedNoise", "A": A.tolist(), "B": B.tolist(), "C": C.tolist(), "D": D.tolist(),
                "rms": self.rms, "intensity": self.intensity, "method": self.method, "start": self.start,
                "seed": self.seed if isinstance(self.seed, (int, type(None))) else str(self.seed)}

    def discrete(self, ts: float) -> DiscreteShapingFilter:
        """The sampled filter with unit-variance noise input (see the module docstring)."""
        ts = as_positive(ts, "ts")
        if ts in self._cache:
            return self._cache[ts]
        A, B, C, D = self._abcd
        n = A.shape[0]
        q = 1.0 if self.intensity is None else self.intensity
        if self.method == "exact":
            Ad, _ = c2d(A, B, ts)
            Qd = van_loan(A, B, np.array([[q]]), ts)
            Bw = _sqrt_psd(Qd)
            Dw = np.zeros((1, n))
        else:
            Ad, Bd = c2d(A, B, ts)
            s = np.sqrt(q / ts)
            Bw = Bd * s
            Dw = D * s
        Pss = _dlyap_scaled(Ad, Bw @ Bw.T)
        filt = DiscreteShapingFilter(Ad, Bw, C.copy(), Dw, Pss, q, self.method)
        if self.rms is not None:
            g = self.rms / filt.stationary_rms()
            filt = DiscreteShapingFilter(Ad, Bw * g, C.copy(), Dw * g, Pss * g * g, q * g * g, self.method)
        self._cache[ts] = filt
        return filt

    def sample(self, n_steps, ts, seed=None):
        """``n_steps`` samples (see :meth:`Disturbance.sample`); ``seed=None`` uses the signal's own seed."""
        return super().sample(n_steps, ts, self.seed if seed is None else seed)

    def draw(self, n_steps: int, ts: float, seed: SeedLike = None) -> tuple[np.ndarray, np.ndarray]:
        """The raw draws: initial filter state ``x0`` (n_f,) and unit normals ``v`` (n_steps, n_w).

        ``sample`` is ``filter(x0, v)``; the batched kernel takes these draws.
        """
        n = n_steps_of(n_steps)
        seed = self.seed if seed is None else seed
        src = stream_of(seed)
        return self._draw(n, ts, _rng_from(seed) if src is None else src)

    def _draw(self, n, ts, rng):
        """Counter streams (``rng = (ss, index)``): draws ``0 .. n_f - 1`` set the stationary
        start, then draw ``off + k n_w + j`` (``off = n_f`` or 0) drives input ``j`` at step ``k``."""
        filt = self.discrete(ts)
        nf = filt.Ad.shape[0]
        nw = filt.n_w
        if isinstance(rng, np.random.Generator):
            x0 = _sqrt_psd(filt.Pss) @ rng.standard_normal(nf) if self.start == "stationary" else np.zeros(nf)
            return x0, rng.standard_normal((n, nw))
        off = nf if self.start == "stationary" else 0
        x0 = _sqrt_psd(filt.Pss) @ stream_normals(rng, 0, nf) if off else np.zeros(nf)
        return x0, stream_normals(rng, off, n * nw).reshape(n, nw)

    def _sample(self, n, ts, rng):
        x0, v = self._draw(n, ts, rng)
        return filter_noise(self.discrete(ts), x0, v)


def filter_noise(filt: DiscreteShapingFilter, x0: np.ndarray, v: np.ndarray) -> np.ndarray:
    """``d(k) = Cd x(k) + Dw v(k)``, ``x(k+1) = Ad x(k) + Bw v(k)`` for the draws ``v`` (n, n_w)."""
    # numba (0.4 s import, measured with -X importtime) only when a shaped sequence is materialised
    from ._filters import filter_sequence

    return filter_sequence(filt.Ad, filt.Bw, filt.Cd[0], filt.Dw[0], np.ascontiguousarray(x0, float),
                           np.ascontiguousarray(v, float))
