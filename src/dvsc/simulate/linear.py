"""Step responses of linear model-based compensator loops (Section 3.4.2, Figures 3.9 and 3.13).

The servo loop of Figures 3.7-3.8: the error ``e = r - y`` drives the
compensator ``K`` (``u = K e``; the negative-feedback convention ``u = -K y``
of :func:`dvsc.design.ltr.compensator` with the reference added), which
drives the design plant (for Example 3.1 the RPV with its input
integrators, eqs. 3.8-3.9). For a constant reference ``r`` the response is
computed exactly: in continuous time by the zero-order-hold transition
matrices of the closed loop over the output grid (the input is constant, so
ZOH is exact), in discrete time by iterating the closed-loop recursion.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any, ClassVar

import numpy as np

from .._json import jsonable
from .._result import Result
from .._validate import as_matrix, as_positive, as_system, as_vector, is_system
from ..errors import DimensionError, InputError, SimulationError
from ..lti import c2d

__all__ = ["StepMetrics", "StepResponse", "servo_closed_loop", "step_response", "step_metrics", "design_step_response"]

#: Relative agreement required between the plant's and the compensator's sample times.
DT_REL = 1e-12
#: Output instants at or beyond ``t_final`` by less than this fraction of ``dt`` still count (rounding of t_final/dt).
_STEP_SLACK = 1e-9


@dataclass(frozen=True, repr=False)
class StepMetrics(Result):
    """Per-output step-response figures (arrays of length p).

    Attributes
    ----------
    final_value : ndarray
        Exact steady-state output (closed-loop DC gain times ``r``).
    steady_state_error : ndarray
        ``r - final_value``.
    settling_time : ndarray
        Time after which ``|y - final| <= band * |final - y(0)|`` stays true
        (default band 2 %); ``inf`` if it has not settled by the end of the
        window (or the loop is unstable), never nan.
    rise_time : ndarray
        10 % to 90 % rise time (``inf`` if 90 % is not reached in the window).
    overshoot_percent : ndarray
        ``100 * max(0, (peak - final) / (final - y0))`` in the direction of the step.
    peak : ndarray
    band : float

    Examples
    --------
    >>> m = step_metrics([0.0, 1.0, 2.0, 3.0], [0.0, 0.5, 0.99, 1.0], [1.0])
    >>> float(m.settling_time[0])
    2.0
    """

    final_value: np.ndarray
    steady_state_error: np.ndarray
    settling_time: np.ndarray
    rise_time: np.ndarray
    overshoot_percent: np.ndarray
    peak: np.ndarray
    band: float = 0.02


@dataclass(frozen=True, repr=False)
class StepResponse(Result):
    """Response of the servo loop to a constant reference applied at ``t = 0``.

    Attributes
    ----------
    t : ndarray (nt,)
    y : ndarray (nt, p)
    u : ndarray (nt, m)
        Plant input (for Example 3.1 the input of the augmented plant,
        i.e. the integrators' input).
    ref : ndarray (p,)
    dt : float or None
    label : str or None
    metrics : StepMetrics

    Examples
    --------
    >>> gain2 = (np.zeros((0, 0)), np.zeros((0, 1)), np.zeros((1, 0)), [[2.0]])  # u = 2 (r - y)
    >>> r = step_response([[0.0]], [[1.0]], [[1.0]], gain2, [1.0], t_final=3.0)
    >>> round(float(r.metrics.final_value[0]), 12), round(float(r.y[-1, 0]), 4)
    (1.0, 0.9975)
    """

    _plot_kind: ClassVar[str] = "step_response"
    t: np.ndarray
    y: np.ndarray = field(repr=False)
    u: np.ndarray = field(repr=False)
    ref: np.ndarray
    dt: float | None
    label: str | None
    metrics: StepMetrics

    def to_dict(self, *, every: int = 1) -> dict[str, Any]:
        """JSON-ready data, every ``every``-th sample."""
        sl = slice(None, None, max(1, int(every)))
        return {
            "label": self.label,
            "dt": self.dt,
            "ref": jsonable(self.ref),
            "t": jsonable(self.t[sl]),
            "y": jsonable(self.y[sl]),
            "u": jsonable(self.u[sl]),
            "metrics": self.metrics.to_dict(),
        }


def _plant(A: Any, B: Any, C: Any, dt: float | None):
    """The plant through :func:`as_system` (a system given as ``A`` brings its own ``dt``)."""
    if is_system(A) and B is None and C is None:
        return as_system(A, dt=dt, name="plant")
    return as_system(A, B, C, dt=dt, name="plant")


def step_metrics(t: Any, y: Any, ref: Any, *, final_value: Any | None = None, band: float = 0.02) -> StepMetrics:
    """Settling time, rise time, overshoot and steady-state error of each output.

    ``final_value`` defaults to the last sample; pass the exact DC value
    when known (as :func:`step_response` does).

    Parameters
    ----------
    t : array_like (nt,)
    y : array_like (nt,) or (nt, p)
    ref : array_like (p,)
    final_value : array_like (p,), optional
    band : float
        Settling band, relative to the step size.

    Returns
    -------
    StepMetrics

    Raises
    ------
    InputError, DimensionError

    Examples
    --------
    >>> step_metrics([0.0, 1.0, 2.0], [0.0, 1.2, 1.0], [1.0]).overshoot_percent.round(6).tolist()
    [20.0]
    """
    t = as_vector(t, "t")
    y = np.asarray(y, dtype=float)
    if y.ndim == 1:
        y = y[:, None]
    if y.shape[0] != t.size:
        raise DimensionError(f"y has {y.shape[0]} samples; t has {t.size}")
    p = y.shape[1]
    r = as_vector(ref, "ref", size=p)
    band = as_positive(band, "band")
    yf = y[-1] if final_value is None else as_vector(final_value, "final_value", size=p)
    y0 = y[0]
    ts = np.full(p, np.inf)
    tr = np.full(p, np.inf)
    os_ = np.zeros(p)
    peak = np.zeros(p)
    for i in range(p):
        span = yf[i] - y0[i]
        if span == 0:
            ts[i] = 0.0
            peak[i] = y[:, i].max()
            continue
        dev = np.abs(y[:, i] - yf[i]) > band * abs(span)
        if not dev.any():
            ts[i] = t[0]
        elif not dev[-1]:
            k = np.nonzero(dev)[0][-1]
            ts[i] = t[k + 1]
        norm = (y[:, i] - y0[i]) / span
        k10 = np.nonzero(norm >= 0.1)[0]
        k90 = np.nonzero(norm >= 0.9)[0]
        if k10.size and k90.size:
            tr[i] = t[k90[0]] - t[k10[0]]
        pk = norm.max()
        os_[i] = 100.0 * max(0.0, pk - 1.0)
        peak[i] = y0[i] + pk * span
    return StepMetrics(yf, r - yf, ts, tr, os_, peak, band)


def servo_closed_loop(
    A: Any, B: Any, C: Any, K: Any, *, dt: float | None = None
) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """Closed loop from ``r`` to ``y`` with ``u = K (r - y)``.

    State ``[x; xi]`` (plant, compensator). Returns ``(Acl, Bcl, Ccl, Cu, Du)``
    with ``y = Ccl [x; xi]`` and ``u = Cu [x; xi] + Du r``.

    Parameters
    ----------
    A, B, C : array_like or a python-control system
        The plant: matrices, or a ``StateSpace`` / ``TransferFunction`` as ``A``
        (then ``B``, ``C`` are None and its ``dt`` is used).
    K : control.StateSpace / TransferFunction or a tuple ``(Ak, Bk, Ck, Dk)``
        The compensator, on the same time base.
    dt : float, optional
        Sample time of a discrete loop given as matrices.

    Returns
    -------
    (Acl, Bcl, Ccl, Cu, Du)

    Raises
    ------
    InputError
        Time bases that disagree.
    DimensionError
        A compensator that does not map the plant's outputs to its inputs.

    Examples
    --------
    >>> gain2 = (np.zeros((0, 0)), np.zeros((0, 1)), np.zeros((1, 0)), [[2.0]])
    >>> Acl, *_ = servo_closed_loop([[0.0]], [[1.0]], [[1.0]], gain2)
    >>> Acl.tolist()
    [[-2.0]]
    """
    plant = _plant(A, B, C, dt)
    A, B, C, dt = plant.A, plant.B, plant.C, plant.dt
    n, m = B.shape
    p = C.shape[0]
    if isinstance(K, tuple):
        if len(K) != 4:
            raise InputError(f"K as a tuple must be (Ak, Bk, Ck, Dk); got {len(K)} items")
        Ak, Bk, Ck, Dk = (as_matrix(x, f"K {nm}") if np.size(x) else np.atleast_2d(np.asarray(x, float))
                          for x, nm in zip(K, "ABCD"))
        kdt = dt
    else:
        ks = as_system(K, name="K")
        Ak, Bk, Ck, Dk, kdt = ks.A, ks.B, ks.C, ks.D, ks.dt
        if (kdt is None) != (dt is None) or (dt is not None and abs(kdt - dt) > DT_REL * dt):
            raise InputError(f"K has dt={kdt}; the plant has dt={dt}")
    nk = Ak.shape[0]
    if Bk.shape != (nk, p) or Ck.shape != (m, nk) or Dk.shape != (m, p):
        raise DimensionError(
            f"K must map the plant's {p} outputs to its {m} inputs; got Bk {Bk.shape}, Ck {Ck.shape}, Dk {Dk.shape}"
        )
    Acl = np.block([[A - B @ Dk @ C, B @ Ck], [-Bk @ C, Ak]])
    Bcl = np.vstack([B @ Dk, Bk])
    Ccl = np.hstack([C, np.zeros((p, nk))])
    Cu = np.hstack([-Dk @ C, Ck])
    Du = Dk
    return Acl, Bcl, Ccl, Cu, Du


def step_response(
    A: Any,
    B: Any,
    C: Any,
    K: Any,
    ref: Any,
    *,
    dt: float | None = None,
    t_final: float = 1.5,
    n_points: int = 1501,
    label: str | None = None,
    band: float = 0.02,
) -> StepResponse:
    """Response of the servo loop ``u = K (r - y)`` to the constant reference ``ref``.

    Parameters
    ----------
    A, B, C : arrays
        Design plant (discrete when ``dt`` is given).
    K : control.StateSpace or (Ak, Bk, Ck, Dk)
        Compensator (same time base).
    ref : array (p,)
        Reference, e.g. ``[-0.1, 0.1]`` (Section 3.4.2).
    dt : float, optional
        Sampling time (discrete loop: every sample up to ``t_final``).
    t_final : float
        Length of the response, s.
    n_points : int
        Continuous time: number of output instants on ``[0, t_final]``.
    label : str, optional
    band : float
        Settling band (2 %).

    Returns
    -------
    StepResponse

    Raises
    ------
    InputError, DimensionError
        Bad arguments (see :func:`servo_closed_loop`).
    SimulationError
        The loop diverged to non-finite values.

    Examples
    --------
    >>> r = step_response([[1.0]], [[0.1]], [[1.0]], ([[1.0]], [[1.0]], [[0.5]], [[1.0]]), [1.0], dt=0.1,
    ...                   t_final=20.0)
    >>> round(float(r.metrics.final_value[0]), 12)
    1.0
    """
    plant = _plant(A, B, C, dt)
    A, B, C, dt = plant.A, plant.B, plant.C, plant.dt
    p = C.shape[0]
    r = as_vector(ref, "ref", size=p)
    t_final = as_positive(t_final, "t_final")
    Acl, Bcl, Ccl, Cu, Du = servo_closed_loop(A, B, C, K, dt=dt)
    N = Acl.shape[0]
    b = Bcl @ r
    if dt is None:
        n_points = int(n_points)
        if n_points < 2:
            raise InputError(f"n_points must be >= 2; got {n_points}")
        t = np.linspace(0.0, t_final, n_points)
        h = t[1] - t[0]
        Phi, Gam = c2d(Acl, b.reshape(-1, 1), h)
        Gam = Gam[:, 0]
        X = np.empty((n_points, N))
        x = np.zeros(N)
        for k in range(n_points):
            X[k] = x
            x = Phi @ x + Gam
        ev = np.linalg.eigvals(Acl)
        stable = bool(np.all(ev.real < 0))
        xss = np.linalg.solve(Acl, -b) if stable else None
    else:
        dt = as_positive(dt, "dt")
        nsteps = int(np.floor(t_final / dt + _STEP_SLACK))
        t = np.arange(nsteps + 1) * dt
        X = np.empty((nsteps + 1, N))
        x = np.zeros(N)
        for k in range(nsteps + 1):
            X[k] = x
            x = Acl @ x + b
        ev = np.linalg.eigvals(Acl)
        stable = bool(np.all(np.abs(ev) < 1))
        xss = np.linalg.solve(np.eye(N) - Acl, b) if stable else None
    if not np.all(np.isfinite(X)):
        k = int(np.argmax(~np.all(np.isfinite(X), axis=1)))
        raise SimulationError(f"the closed loop diverged to non-finite values at sample {k} (t = {t[k]:g} s)")
    y = X @ Ccl.T
    u = X @ Cu.T + Du @ r
    yf = Ccl @ xss if xss is not None else y[-1]
    metrics = step_metrics(t, y, r, final_value=yf, band=band)
    if xss is None:
        metrics = StepMetrics(
            y[-1], r - y[-1], np.full(p, np.inf), metrics.rise_time, metrics.overshoot_percent, metrics.peak, band
        )
    return StepResponse(t, y, u, r, dt, label, metrics)


def design_step_response(
    design: Any,
    ref: Any,
    *,
    t_final: float = 1.5,
    n_points: int = 1501,
    label: str | None = None,
) -> StepResponse:
    """:func:`step_response` of an :class:`dvsc.design.ltr.LTRDesign` (prediction form).

    Parameters
    ----------
    design : LTRDesign
        Anything with ``A, B, C, dt, rho`` and ``compensator("prediction")``.
    ref, t_final, n_points, label
        As :func:`step_response`.

    Returns
    -------
    StepResponse

    Raises
    ------
    InputError, SimulationError
        As :func:`step_response`.

    Examples
    --------
    >>> from types import SimpleNamespace
    >>> d = SimpleNamespace(A=[[0.0]], B=[[1.0]], C=[[1.0]], dt=None, rho=1.0,
    ...                     compensator=lambda form: (np.zeros((0, 0)), np.zeros((0, 1)), np.zeros((1, 0)), [[2.0]]))
    >>> design_step_response(d, [1.0], t_final=2.0).label
    'rho = 1'
    """
    K = design.compensator("prediction")
    lab = label if label is not None else f"rho = {design.rho:g}"
    return step_response(design.A, design.B, design.C, K, ref, dt=design.dt, t_final=t_final, n_points=n_points, label=lab)
