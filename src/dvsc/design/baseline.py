"""The controller drive engineers already have: PID or lead-lag with notches, or any discrete tf/ss.

Sign and signal convention
--------------------------
A :class:`BaselineController` maps the measured error ``e = r - y_m`` to the
plant input ``u``: ``u = C(z) e`` (negative feedback of the measurement;
``y_m`` is the measured position, ``r`` the target track). Its fixed
``blocks`` (notches, ...) act in series after the core law, so
``statespace`` is ``blocks(core(e))``, inputs ``["e"]``, outputs ``["u"]``.

Discretization of the PID and lead-lag laws
-------------------------------------------
The continuous laws

    PID:      C(s) = kp + ki / s + kd s / (tau s + 1)
    lead-lag: C(s) = k (1 + s/wz)/(1 + s/wp) [(1 + s/wlz)/(1 + s/wlp)] [(1 + wi/s)]

are discretized term by term with ``discretization="tustin"`` (bilinear,
``s = c (z - 1)/(z + 1)`` with ``c = 2/ts``, or ``c = w_p / tan(w_p ts / 2)``
when ``prewarp_hz`` is given, which makes the discrete response equal the
continuous one exactly at ``w_p``) or ``"backward"`` (``s = (z - 1)/(z ts)``).
The PID is realised as the parallel sum of its terms (no pole-zero
cancellations): Tustin gives ``ki/s -> (ki/c) (1 + 2/(z - 1))`` and
``kd s/(tau s + 1) -> g (z - 1)/(z - p)`` with ``g = kd c/(tau c + 1)``,
``p = (tau c - 1)/(tau c + 1)`` (so Tustin needs ``tau > 0``; ``tau = 0``
would put a pole at ``z = -1``); backward gives ``ki ts z/(z - 1)`` and
``(kd/(tau + ts)) (z - 1)/(z - tau/(tau + ts))``.

Tuning rule of :func:`tune_pid`
-------------------------------
For a crossover ``fc`` and phase margin ``PM``: integral corner a factor
``integral_ratio`` (default 10, a decade) below ``fc``, a lead centred at
``fc`` (``wz = wc/sqrt(a)``, ``wp = wc sqrt(a)``, maximum phase ``asin((a -
1)/(a + 1))`` at ``wc``) supplying exactly the phase the discrete plant, the
blocks and the integral term leave short of ``-180 + PM`` at ``fc``, and the
gain that makes ``|L(e^{j wc ts})| = 1``. All of it is evaluated on the
discrete loop (plant with its delay and ZOH, blocks, Tustin prewarped at
``fc``), so ``fc`` is a gain crossover with phase margin ``PM`` exactly;
whether it is the *first* crossover, and the gain margin, are for
:mod:`dvsc.analysis.servo` to say.
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass, field
from typing import Any, Literal, Sequence

import numpy as np

from .._result import Result
from .._validate import as_positive, as_scalar, as_system
from ..errors import InfeasibleError, InputError
from ..lti.canonical import tf2ss
from .blocks import SAMPLE_TIME_RTOL, FixedBlock, _freqresp_small, series_matrices

__all__ = ["BaselineController", "pid", "lead_lag", "baseline_controller", "tune_pid", "CONVENTIONS"]

Discretization = Literal["tustin", "backward"]
#: The signal conventions of :attr:`BaselineController.statespace`, kept in its JSON.
CONVENTIONS = ("u = C(z) e with e = r - y_m (measured error: target minus measured position); fixed blocks act "
               "after the core law; inputs ['e'], outputs ['u'] (the plant input)")
#: The tuned loop must meet |L(wc)| = 1 and its phase to this relative accuracy (rounding only).
TUNE_RTOL = 1e-9


@dataclass(frozen=True, repr=False)
class BaselineController(Result):
    """A discrete linear controller ``u = C(z) e``, ``e = r - y_m`` (module docstring).

    Attributes
    ----------
    A, B, C, D : ndarray
        Realisation from ``e`` to ``u``, fixed blocks included (core states first).
    ts : float
    kind : str
        ``"pid"``, ``"lead-lag"`` or ``"discrete"``.
    name : str
    parameters : dict
        Gains, corners, discretization, tuning results.
    blocks : tuple of FixedBlock
        In series after the core law.
    n_core : int
        Number of states of the core law.
    conventions : str
        :data:`CONVENTIONS`.

    Examples
    --------
    >>> c = pid(1.0, 100.0, 1e-4, 25e-6, tau=5e-5)
    >>> c.statespace.input_labels, c.statespace.output_labels
    (['e'], ['u'])
    """

    A: np.ndarray
    B: np.ndarray
    C: np.ndarray
    D: np.ndarray
    ts: float
    kind: str
    name: str
    parameters: dict = field(default_factory=dict)
    blocks: tuple = ()
    n_core: int = 0
    conventions: str = CONVENTIONS

    @property
    def statespace(self) -> Any:
        """Discrete ``control.StateSpace`` from ``e`` to ``u`` (``dt = ts``)."""
        import control  # ~1.3 s to import (docs/STATUS.md): only when a system object is asked for

        return control.ss(self.A, self.B, self.C, self.D, self.ts, inputs=["e"], outputs=["u"], name=self.name)

    @property
    def poles(self) -> np.ndarray:
        """Eigenvalues of ``A``."""
        return np.linalg.eigvals(self.A) if self.A.size else np.zeros(0, complex)

    def freqresp(self, omega: Any) -> np.ndarray:
        """``C(e^{j w ts})`` at ``omega`` (rad/s), blocks included."""
        return _freqresp_small(self.A, self.B, self.C, self.D, np.atleast_1d(np.asarray(omega, float)), self.ts)


def _blocks(blocks: Sequence[FixedBlock], ts: float) -> tuple:
    out = tuple(blocks)
    for i, b in enumerate(out):
        if not isinstance(b, FixedBlock):
            raise InputError(f"blocks[{i}] must be a FixedBlock; got {type(b).__name__}")
        if abs(b.ts - ts) > SAMPLE_TIME_RTOL * ts:
            raise InputError(f"blocks[{i}] ({b.name}) runs at ts = {b.ts:g} s; the controller at {ts:g} s")
    return out


def _assemble(core: tuple, ts: float, kind: str, name: str, params: dict, blocks: Sequence[FixedBlock]):
    bl = _blocks(blocks, ts)
    A, B, C, D = series_matrices(core, *((b.A, b.B, b.C, b.D) for b in bl))
    return BaselineController(A, B, C, D, ts, kind, name, params, bl, int(np.asarray(core[0]).shape[0]))


def _c_of(discretization: str, ts: float, prewarp_hz: float | None) -> float:
    if discretization not in ("tustin", "backward"):
        raise InputError(f"discretization must be 'tustin' or 'backward'; got {discretization!r}")
    if prewarp_hz is None:
        return 2.0 / ts
    wp = 2 * np.pi * as_positive(prewarp_hz, "prewarp_hz")
    if wp * ts >= np.pi:
        raise InputError(f"prewarp_hz = {prewarp_hz:g} must be below the Nyquist frequency {0.5 / ts:g} Hz")
    return wp / np.tan(wp * ts / 2.0)


def pid(kp: float, ki: float, kd: float, ts: float, *, tau: float | None = None,
        discretization: Discretization = "tustin", prewarp_hz: float | None = None,
        blocks: Sequence[FixedBlock] = (), name: str = "PID") -> BaselineController:
    """Discrete PID with filtered derivative, ``C(s) = kp + ki/s + kd s/(tau s + 1)`` (module docstring).

    Parameters
    ----------
    kp, ki, kd : float
        Proportional, integral (1/s) and derivative (s) gains.
    ts : float
        Sample time (s).
    tau : float, optional
        Derivative filter time constant (s); default ``ts``.
    discretization : {"tustin", "backward"}
    prewarp_hz : float, optional
        Tustin prewarping frequency (exact match there).
    blocks : sequence of FixedBlock
        Notches etc. after the PID.
    name : str

    Returns
    -------
    BaselineController

    Raises
    ------
    InputError
        Non-numeric gains, a bad discretization, Tustin with ``tau = 0`` and
        ``kd != 0``, blocks at another sample time.

    Examples
    --------
    >>> c = pid(2.0, 0.0, 0.0, 1e-4)
    >>> c.A.shape, c.D.item()
    ((0, 0), 2.0)
    """
    kp, ki, kd = (as_scalar(v, k) for v, k in ((kp, "kp"), (ki, "ki"), (kd, "kd")))
    ts = as_positive(ts, "ts")
    tau_v = ts if tau is None else as_scalar(tau, "tau")
    if tau_v < 0:
        raise InputError(f"tau must be >= 0; got {tau_v}")
    c = _c_of(discretization, ts, prewarp_hz)
    diag, Bs, Cs, D = [], [], [], kp
    if ki != 0:
        gi = 1.0 / c if discretization == "tustin" else ts
        diag.append(1.0)
        Bs.append(1.0)
        Cs.append(ki * (2.0 * gi if discretization == "tustin" else gi))
        D += ki * gi
    if kd != 0:
        if discretization == "tustin":
            if tau_v == 0:
                raise InputError("Tustin needs a filtered derivative (tau > 0): tau = 0 puts a pole at z = -1")
            g, p = kd * c / (tau_v * c + 1.0), (tau_v * c - 1.0) / (tau_v * c + 1.0)
        else:
            g, p = kd / (tau_v + ts), tau_v / (tau_v + ts)
        diag.append(p)
        Bs.append(1.0)
        Cs.append(g * (p - 1.0))
        D += g
    core = (np.diag(diag) if diag else np.zeros((0, 0)), np.array(Bs, float).reshape(-1, 1),
            np.array(Cs, float).reshape(1, -1), np.array([[D]]))
    params = {"kp": kp, "ki": ki, "kd": kd, "tau": tau_v, "discretization": discretization, "prewarp_hz": prewarp_hz}
    return _assemble(core, ts, "pid", name, params, blocks)


def _map_poly(p: np.ndarray, N: int, discretization: str, c: float, ts: float) -> np.ndarray:
    """``p(s)`` with ``s -> c (z-1)/(z+1)`` times ``(z+1)^N`` (Tustin) or ``s -> (z-1)/(z ts)`` times ``z^N``."""
    other, scale = ([1.0, 1.0], c) if discretization == "tustin" else ([1.0, 0.0], 1.0 / ts)
    out = np.zeros(N + 1)
    for k, coef in enumerate(p):
        j = p.size - 1 - k  # coef multiplies s^j
        term = np.array([scale**j])
        for f in [[1.0, -1.0]] * j + [other] * (N - j):
            term = np.polymul(term, f)
        out[N + 1 - term.size:] += coef * term
    return out


def lead_lag(gain: float, zero_hz: float, pole_hz: float, ts: float, *, lag_zero_hz: float | None = None,
             lag_pole_hz: float | None = None, integral_hz: float | None = None,
             discretization: Discretization = "tustin", prewarp_hz: float | None = None,
             blocks: Sequence[FixedBlock] = (), name: str = "lead-lag") -> BaselineController:
    """Discrete lead(-lag) law ``k (1 + s/wz)/(1 + s/wp) [(1 + s/wlz)/(1 + s/wlp)] [(1 + wi/s)]``.

    Parameters
    ----------
    gain : float
        ``k``.
    zero_hz, pole_hz : float
        Lead zero and pole (a lead has ``zero_hz < pole_hz``).
    ts : float
    lag_zero_hz, lag_pole_hz : float, optional
        A lag stage (both or neither).
    integral_hz : float, optional
        An integral term ``(1 + wi/s)`` with corner ``wi``.
    discretization : {"tustin", "backward"}
    prewarp_hz : float, optional
    blocks : sequence of FixedBlock
    name : str

    Returns
    -------
    BaselineController

    Raises
    ------
    InputError
        Non-positive corners, only one of the lag corners, corners at or
        above Nyquist, a bad discretization.

    Examples
    --------
    >>> c = lead_lag(10.0, 300.0, 3000.0, 25e-6)
    >>> round(float(abs(c.freqresp([0.0])[0])), 9)
    10.0
    """
    k = as_scalar(gain, "gain")
    ts = as_positive(ts, "ts")
    c = _c_of(discretization, ts, prewarp_hz)
    nyq = 0.5 / ts
    stages = [(zero_hz, pole_hz, "zero_hz", "pole_hz")]
    if (lag_zero_hz is None) != (lag_pole_hz is None):
        raise InputError("give both lag_zero_hz and lag_pole_hz, or neither")
    if lag_zero_hz is not None:
        stages.append((lag_zero_hz, lag_pole_hz, "lag_zero_hz", "lag_pole_hz"))
    num, den = np.array([k]), np.array([1.0])
    for fz, fp, nz, np_ in stages:
        wz, wp = 2 * np.pi * as_positive(fz, nz), 2 * np.pi * as_positive(fp, np_)
        if max(fz, fp) >= nyq:
            raise InputError(f"{nz}/{np_} must be below the Nyquist frequency {nyq:g} Hz; got {fz:g}, {fp:g}")
        num, den = np.polymul(num, [1.0 / wz, 1.0]), np.polymul(den, [1.0 / wp, 1.0])
    if integral_hz is not None:
        wi = 2 * np.pi * as_positive(integral_hz, "integral_hz")
        num, den = np.polymul(num, [1.0, wi]), np.polymul(den, [1.0, 0.0])
    N = den.size - 1
    numz = _map_poly(np.concatenate([np.zeros(den.size - num.size), num]), N, discretization, c, ts)
    denz = _map_poly(den, N, discretization, c, ts)
    core = tf2ss(numz, denz)
    params = {"gain": k, "zero_hz": zero_hz, "pole_hz": pole_hz, "lag_zero_hz": lag_zero_hz, "lag_pole_hz": lag_pole_hz,
              "integral_hz": integral_hz, "discretization": discretization, "prewarp_hz": prewarp_hz}
    return _assemble(core, ts, "lead-lag", name, params, blocks)


def baseline_controller(sys: Any, ts: float | None = None, *, blocks: Sequence[FixedBlock] = (),
                        name: str = "baseline") -> BaselineController:
    """Any discrete SISO transfer function or state space as a baseline controller (``u = C(z) e``).

    Poles on the unit circle (integrators) are allowed; the controller must be proper.

    Parameters
    ----------
    sys : control.TransferFunction or control.StateSpace
        Discrete, from ``e = r - y_m`` to ``u``.
    ts : float, optional
        Must match ``sys.dt`` when given.
    blocks : sequence of FixedBlock
    name : str

    Returns
    -------
    BaselineController

    Raises
    ------
    InputError
        A continuous system, a contradicting ``ts``, not SISO, an improper
        transfer function.

    Examples
    --------
    >>> import control
    >>> baseline_controller(control.tf([1.0, -0.9], [1.0, -1.0], 1e-4)).poles.real.tolist()
    [1.0]
    """
    if type(sys).__name__ == "TransferFunction" and sys.dt:
        num, den = np.trim_zeros(np.ravel(sys.num[0][0]), "f"), np.trim_zeros(np.ravel(sys.den[0][0]), "f")
        if num.size > den.size:
            raise InputError(f"{name} is improper (numerator degree {num.size - 1} > denominator degree "
                             f"{den.size - 1}): it would need future errors")
    s = as_system(sys, dt=ts, name=name, domain="discrete")
    if s.B.shape[1] != 1 or s.C.shape[0] != 1:
        raise InputError(f"{name} must be single-input single-output; got {s.C.shape[0]}x{s.B.shape[1]}")
    return _assemble((s.A, s.B, s.C, s.D), float(s.dt), "discrete", name, {}, blocks)


def _wrap(deg: float) -> float:
    return float((deg + 180.0) % 360.0 - 180.0)


def tune_pid(plant: Any, crossover_hz: float, phase_margin_deg: float = 40.0, *, integral_ratio: float = 10.0,
             max_lead_deg: float = 70.0, blocks: Sequence[FixedBlock] = (), name: str = "PID") -> BaselineController:
    """A PID (lead at crossover, integral a decade below) with a given crossover and phase margin there.

    Rule in the module docstring; the discretization is Tustin prewarped at
    the crossover, so the stated crossover and phase margin hold exactly on
    the discrete loop.

    Parameters
    ----------
    plant : control.StateSpace or TransferFunction
        Discrete SISO plant (input delay states included).
    crossover_hz : float
        Wanted gain crossover (Hz), below Nyquist.
    phase_margin_deg : float
        Phase margin at that crossover (0 < PM < 90).
    integral_ratio : float
        ``fc / f_integral`` (> 1).
    max_lead_deg : float
        Largest lead (or lag) the rule may use (< 90).
    blocks : sequence of FixedBlock
        Fixed blocks of the controller (their phase at ``fc`` is accounted for).
    name : str

    Returns
    -------
    BaselineController
        ``parameters`` also holds ``crossover_hz``, ``phase_margin_deg``,
        ``lead_deg``, ``integral_hz``, ``lead_zero_hz``, ``lead_pole_hz``.

    Raises
    ------
    InputError
        A continuous or non-SISO plant, arguments out of range.
    InfeasibleError
        The plant needs more than ``max_lead_deg`` of lead (or lag) at ``fc``.

    Examples
    --------
    >>> import control
    >>> P = control.ss([[1.0, 1e-4], [0.0, 1.0]], [[5e-9], [1e-4]], [[1e3, 0.0]], 0.0, 1e-4)  # 1e3/s^2, ZOH
    >>> c = tune_pid(P, 200.0, 45.0)
    >>> L = c.freqresp([2 * np.pi * 200.0])[0] * control.evalfr(P, np.exp(2j * np.pi * 200.0 * 1e-4))
    >>> round(float(abs(L)), 9), round(float(np.angle(L, deg=True)), 6)
    (1.0, -135.0)
    """
    s = as_system(plant, name="plant", domain="discrete")
    if s.B.shape[1] != 1 or s.C.shape[0] != 1:
        raise InputError(f"plant must be single-input single-output; got {s.C.shape[0]}x{s.B.shape[1]}")
    ts = float(s.dt)
    fc = as_positive(crossover_hz, "crossover_hz")
    if fc >= 0.5 / ts:
        raise InputError(f"crossover_hz = {fc:g} must be below the Nyquist frequency {0.5 / ts:g} Hz")
    pm = as_scalar(phase_margin_deg, "phase_margin_deg")
    if not 0 < pm < 90:
        raise InputError(f"phase_margin_deg must be in (0, 90); got {pm}")
    ratio = as_scalar(integral_ratio, "integral_ratio")
    if ratio <= 1:
        raise InputError(f"integral_ratio must be > 1 (the integral corner below crossover); got {ratio}")
    lead_max = as_scalar(max_lead_deg, "max_lead_deg")
    if not 0 < lead_max < 90:
        raise InputError(f"max_lead_deg must be in (0, 90); got {lead_max}")
    bl = _blocks(blocks, ts)
    wc = 2 * np.pi * fc
    Pc = complex(_freqresp_small(s.A, s.B, s.C, s.D, np.array([wc]), ts)[0])
    Bc = np.prod([complex(b.freqresp([wc])[0]) for b in bl]) if bl else 1.0
    have = np.angle(Pc * Bc, deg=True) - np.degrees(np.arctan(1.0 / ratio))
    lead = _wrap(-180.0 + pm - have)
    sign = 1.0
    if abs(lead) > lead_max and abs(_wrap(lead + 180.0)) <= lead_max:  # a plant of negative gain
        lead, sign = _wrap(lead + 180.0), -1.0
    if abs(lead) > lead_max:
        raise InfeasibleError(f"tune_pid: the loop needs {lead:.1f} deg of {'lead' if lead > 0 else 'lag'} at "
                              f"{fc:g} Hz (plant and blocks phase there {np.angle(Pc * Bc, deg=True):.1f} deg) but "
                              f"max_lead_deg = {lead_max:g}; choose a lower crossover or a smaller phase margin")
    sn = np.sin(np.radians(lead))
    a = (1.0 + sn) / (1.0 - sn)
    wz, wp, wi = wc / np.sqrt(a), wc * np.sqrt(a), wc / ratio
    tau, g, ki = 1.0 / wp, 1.0 / wz, wi  # K = 1 for now
    kp = g * (wi + wz) - ki * tau
    kd = g - kp * tau
    trial = pid(kp, ki, kd, ts, tau=tau, prewarp_hz=fc)
    K = sign / abs(complex(trial.freqresp([wc])[0]) * Pc * Bc)
    c = pid(K * kp, K * ki, K * kd, ts, tau=tau, prewarp_hz=fc, blocks=bl, name=name)
    L = complex(c.freqresp([wc])[0]) * Pc
    got_pm = 180.0 + float(np.angle(L, deg=True))
    if abs(abs(L) - 1.0) > TUNE_RTOL or abs(_wrap(got_pm - pm)) > TUNE_RTOL * 360:  # pragma: no cover - rounding only
        raise InfeasibleError(f"tune_pid: the tuned loop misses its crossover (|L| = {abs(L):.12g}, PM {got_pm:.9g})")
    params = {**c.parameters, "crossover_hz": fc, "phase_margin_deg": pm, "lead_deg": lead, "integral_hz": wi / (2 * np.pi),
              "lead_zero_hz": wz / (2 * np.pi), "lead_pole_hz": wp / (2 * np.pi), "rule": "tune_pid"}
    return dataclasses.replace(c, parameters=params)
