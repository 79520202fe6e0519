"""The usual decoupled dual-stage baseline: a PZT loop, and a VCM loop fed the PZT's estimated displacement.

Structure (the "decoupled" master-slave design drive engineers use)::

    e    = r - y_m                       measured error (PES with the sign of :mod:`dvsc.design.baseline`)
    u_p  = C_p(z) e                      PZT controller (integral law with notches)
    y^_p = P^_p(z) u_p                   the PZT's estimated displacement (its nominal model)
    u_v  = C_v(z) (e + y^_p)             VCM controller (PID with notches), fed the error the VCM alone would see

With ``P^_p = P_p`` the loop factors exactly: ``S = 1/(1 + P_v C_v + P_p C_p + P_v C_v P_p C_p) = S_v S_p``
with ``S_v = 1/(1 + P_v C_v)`` and ``S_p = 1/(1 + P_p C_p)``, so each loop is designed
alone on its own actuator: :func:`tune_vcm` is :func:`dvsc.design.baseline.tune_pid`
(lead at the crossover, integral a decade below) and :func:`tune_pzt` an integral
law ``k ts z/(z - 1)`` whose gain puts the crossover at the requested frequency.
Notches are placed automatically (:func:`auto_notches`): on every mode of the
actuator (at its aliased frequency) whose peak in the loop without it comes within
``margin_db`` of 0 dB above the crossover, deep enough to bring it ``margin_db``
below, then the law is tuned again with the notches in place (their phase at the
crossover included), until no mode needs one.

:class:`DualBaseline` is the whole controller as one discrete system from ``e``
to ``[u_v, u_p]`` (states ``[C_p; P^_p; C_v]``); :meth:`DualBaseline.applied_form`
feeds the PZT model the input the PZT actually gets (for a stroke-limited loop).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field, replace
from typing import Any, ClassVar, Sequence

import numpy as np

from .._result import Result
from .._validate import SystemData, as_positive, as_system
from ..errors import InfeasibleError, InputError
from ..lti.freqresp import freqresp
from .baseline import BaselineController, pid, tune_pid
from .blocks import SAMPLE_TIME_RTOL, FixedBlock, discrete_block, notch

__all__ = ["DualBaseline", "decoupled_baseline", "tune_vcm", "tune_pzt", "auto_notches", "tune_dual_baseline",
           "aliased_hz", "CONVENTIONS", "NOTCH_MARGIN_DB"]

#: Signal conventions of :class:`DualBaseline` (kept in its JSON).
CONVENTIONS = ("inputs ['e'] with e = r - y_m; outputs ['u_vcm', 'u_pzt']; u_pzt = C_p e, u_vcm = C_v (e + P^_p u_pzt); "
               "states [C_p; P^_p; C_v]; applied form: inputs [e, u_pzt applied] (the model sees what the PZT gets)")
#: A mode's peak must stay this far below 0 dB above crossover (gain stabilisation; the usual 6 dB GM plus 2)
NOTCH_MARGIN_DB = 8.0
#: Notch depth limits (dB) and width as a fraction of the centre frequency
_DEPTH_MIN_DB, _DEPTH_MAX_DB = 6.0, 40.0
_WIDTH_FRACTION = 0.3
#: a notch band must end this fraction of Nyquist below it
_NYQUIST_GUARD = 0.98
#: rounds of notch placement and re-tuning (each round can only add notches)
_NOTCH_ROUNDS = 4
#: points of the search grid per decade for the mode peaks
_GRID_PER_DECADE = 400


def aliased_hz(f_hz: float, ts: float) -> float:
    """Where a continuous frequency appears after sampling at ``ts``: ``|f - k/ts|`` folded into ``[0, 1/(2 ts)]``.

    Parameters
    ----------
    f_hz : float
    ts : float

    Returns
    -------
    float

    Raises
    ------
    InputError
        A non-positive ``ts``.

    Examples
    --------
    >>> aliased_hz(46000.0, 25e-6), aliased_hz(5000.0, 25e-6)
    (6000.0, 5000.0)
    """
    fs = 1.0 / as_positive(ts, "ts")
    x = math.fmod(abs(float(f_hz)), fs)
    return min(x, fs - x)


def _siso(plant: Any, ts: float | None, name: str):
    if isinstance(plant, SystemData):
        plant, ts = (plant.A, plant.B, plant.C, plant.D), float(plant.dt)
    args = plant[:4] if isinstance(plant, tuple) else (plant,)
    s = as_system(*args, dt=ts, name=name, domain="discrete")
    if s.B.shape[1] != 1 or s.C.shape[0] != 1:
        raise InputError(f"{name} must be single-input single-output; got {s.C.shape[0]}x{s.B.shape[1]}")
    return s


def _loop(s: Any, c: BaselineController, w: np.ndarray) -> np.ndarray:
    return freqresp(s.A, s.B, s.C, s.D, w, dt=float(s.dt))[:, 0, 0] * c.freqresp(w)


def auto_notches(plant: Any, controller: BaselineController, modes_hz: Sequence[float], *, crossover_hz: float,
                 margin_db: float = NOTCH_MARGIN_DB, ts: float | None = None) -> tuple[FixedBlock, ...]:
    """Notches for the modes whose loop peak above the crossover is within ``margin_db`` of 0 dB.

    Parameters
    ----------
    plant : control.StateSpace or (A, B, C, D)
        Discrete SISO actuator model.
    controller : BaselineController
        The law without the new notches (its own blocks count).
    modes_hz : sequence of float
        Continuous mode frequencies (aliased here).
    crossover_hz : float
        Modes at or below ``1.5 crossover_hz`` are left alone (they shape the crossover).
    margin_db : float
    ts : float, optional
        With a tuple plant.

    Returns
    -------
    tuple of FixedBlock
        One notch per mode that needs one (depth to ``margin_db`` below 0 dB, width
        ``0.3 f``), named ``notch <f> Hz``.

    Raises
    ------
    InputError
        A non-SISO or continuous plant.

    Examples
    --------
    >>> from dvsc.models.dual_stage import example_dual_stage
    >>> p = example_dual_stage()
    >>> c = pid(0.0, 2e6, 0.0, p.ts, discretization="backward")
    >>> [b.name for b in auto_notches(p.block("pzt"), c, [31000.0], crossover_hz=1000.0, ts=p.ts)]
    ['notch 9000 Hz']
    """
    s = _siso(plant, ts, "plant")
    step = float(s.dt)
    nyq = 0.5 / step
    out: list[FixedBlock] = []
    for f in modes_hz:
        fa = aliased_hz(f, step)
        if fa <= 1.5 * crossover_hz or fa >= _NYQUIST_GUARD * nyq:
            continue
        half = 0.5 * _WIDTH_FRACTION * fa
        w = 2 * np.pi * np.linspace(max(fa - half, 1.0), min(fa + half, _NYQUIST_GUARD * nyq), _GRID_PER_DECADE)
        peak = 20 * np.log10(float(np.max(np.abs(_loop(s, controller, w)))))
        if peak <= -margin_db:
            continue
        depth = min(max(peak + margin_db, _DEPTH_MIN_DB), _DEPTH_MAX_DB)
        width = min(_WIDTH_FRACTION * fa, 2 * (_NYQUIST_GUARD * nyq - fa), 2 * (fa - 1.0))
        out.append(notch(fa, depth, width, step, name=f"notch {fa:.0f} Hz"))
    return tuple(out)


def tune_vcm(plant: Any, crossover_hz: float, *, phase_margin_deg: float = 40.0, modes_hz: Sequence[float] = (),
             margin_db: float = NOTCH_MARGIN_DB, ts: float | None = None, name: str = "VCM PID") -> BaselineController:
    """The VCM law: :func:`~dvsc.design.baseline.tune_pid` at the crossover, with automatic notches (module docstring).

    Parameters
    ----------
    plant : control.StateSpace or (A, B, C, D)
        Discrete VCM model (delay included).
    crossover_hz, phase_margin_deg : float
    modes_hz : sequence of float
        The actuator's mode frequencies (candidates for notches).
    margin_db : float
    ts : float, optional
    name : str

    Returns
    -------
    BaselineController

    Raises
    ------
    InputError, InfeasibleError
        As :func:`~dvsc.design.baseline.tune_pid`.

    Examples
    --------
    >>> from dvsc.models.dual_stage import example_dual_stage
    >>> p = example_dual_stage()
    >>> c = tune_vcm(p.block("vcm"), 800.0, modes_hz=[f for _, f, _ in p.vcm.modes], ts=p.ts)
    >>> c.parameters["crossover_hz"], len(c.blocks) >= 1
    (800.0, True)
    """
    s = _siso(plant, ts, "plant")
    sys = _as_ss(s)
    blocks: tuple[FixedBlock, ...] = ()
    c = tune_pid(sys, crossover_hz, phase_margin_deg, blocks=blocks, name=name)
    for _ in range(_NOTCH_ROUNDS):
        more = auto_notches(s, c, [f for f in modes_hz if not any(abs(aliased_hz(f, float(s.dt)) -
                            b.parameters.get("center_hz", -1.0)) < 1.0 for b in blocks)],
                            crossover_hz=crossover_hz, margin_db=margin_db)
        if not more:
            break
        blocks = blocks + more
        c = tune_pid(sys, crossover_hz, phase_margin_deg, blocks=blocks, name=name)
    return c


def tune_pzt(plant: Any, crossover_hz: float, *, modes_hz: Sequence[float] = (), margin_db: float = NOTCH_MARGIN_DB,
             nyquist_zero: bool = True, ts: float | None = None, name: str = "PZT integral") -> BaselineController:
    """The PZT law: ``C_p = k ts z/(z - 1)`` (backward-Euler integral) with ``|P_p C_p| = 1`` at the crossover.

    With ``nyquist_zero`` the law ends with the average ``(1 + z^-1)/2`` (a zero at ``z = -1``):
    the integral law keeps a gain ``k ts / 2`` up to Nyquist, where the PZT's main mode aliases to, and
    the zero removes it there (phase cost ``pi f ts``: 11 deg at 2.5 kHz with 25 us).

    Parameters
    ----------
    plant : control.StateSpace or (A, B, C, D)
        Discrete PZT model (delay included), a static gain at low frequency.
    crossover_hz : float
    modes_hz : sequence of float
        Mode frequencies (candidates for notches).
    margin_db : float
    nyquist_zero : bool
    ts : float, optional
    name : str

    Returns
    -------
    BaselineController
        ``parameters`` holds ``crossover_hz`` and ``phase_margin_deg`` (at that crossover).

    Raises
    ------
    InputError
        A crossover at or above Nyquist, a non-SISO plant.

    Examples
    --------
    >>> from dvsc.models.dual_stage import example_dual_stage
    >>> p = example_dual_stage()
    >>> c = tune_pzt(p.block("pzt"), 2500.0, ts=p.ts)
    >>> round(c.parameters["crossover_hz"], 6)
    2500.0
    """
    s = _siso(plant, ts, "plant")
    step = float(s.dt)
    fc = as_positive(crossover_hz, "crossover_hz")
    if fc >= 0.5 / step:
        raise InputError(f"crossover_hz = {fc:g} must be below the Nyquist frequency {0.5 / step:g} Hz")
    wc = np.array([2 * np.pi * fc])
    blocks: tuple[FixedBlock, ...] = ()
    if nyquist_zero:
        blocks = (discrete_block(([0.5, 0.5], [1.0, 0.0]), step, name="Nyquist zero"),)
    def law(blocks: tuple) -> BaselineController:
        unit = pid(0.0, 1.0, 0.0, step, discretization="backward", blocks=blocks, name=name)
        return pid(0.0, 1.0 / float(np.abs(_loop(s, unit, wc))[0]), 0.0, step, discretization="backward",
                   blocks=blocks, name=name)

    c = law(blocks)
    for _ in range(_NOTCH_ROUNDS):
        more = auto_notches(s, c, [f for f in modes_hz if not any(abs(aliased_hz(f, step) -
                            b.parameters.get("center_hz", -1.0)) < 1.0 for b in blocks)],
                            crossover_hz=fc, margin_db=margin_db)
        if not more:
            break
        blocks = blocks + more
        c = law(blocks)
    pm = 180.0 + float(np.angle(_loop(s, c, wc)[0], deg=True))
    pm = (pm + 180.0) % 360.0 - 180.0
    return replace(c, parameters={**c.parameters, "crossover_hz": fc, "phase_margin_deg": pm, "rule": "tune_pzt"})


def _as_ss(s: Any) -> Any:
    import control  # ~1.3 s CPU to import (docs/STATUS.md); tune_pid takes a system

    return control.ss(s.A, s.B, s.C, s.D, float(s.dt))


@dataclass(frozen=True, repr=False)
class DualBaseline(Result):
    """The decoupled dual-stage controller from ``e`` to ``[u_vcm, u_pzt]`` (module docstring).

    Attributes
    ----------
    A, B, C, D : ndarray
        Inputs ``["e"]``, outputs ``["u_vcm", "u_pzt"]``; states ``[C_p; P^_p; C_v]``.
    ts : float
    vcm, pzt : BaselineController
    pzt_model : tuple of ndarray
        ``(A, B, C, D)`` of the PZT displacement estimate.
    name, conventions : str

    Examples
    --------
    >>> from dvsc.design.baseline import pid
    >>> b = decoupled_baseline(pid(1.0, 0.0, 0.0, 1e-4), pid(0.0, 10.0, 0.0, 1e-4, discretization="backward"),
    ...                        ([[0.0]], [[1.0]], [[0.5]], [[0.0]]))
    >>> b.B.shape, b.C.shape
    ((2, 1), (2, 2))
    """

    _plot_kind: ClassVar[str | None] = None

    A: np.ndarray
    B: np.ndarray
    C: np.ndarray
    D: np.ndarray
    ts: float
    vcm: BaselineController = field(repr=False)
    pzt: BaselineController = field(repr=False)
    pzt_model: tuple = field(repr=False)
    name: str = "dual-stage PID+notch"
    conventions: str = CONVENTIONS
    inputs: tuple = ("e",)
    outputs: tuple = ("u_vcm", "u_pzt")

    def applied_form(self) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        """``(A, B, C, D)`` with inputs ``[e, u_pzt applied]``: the PZT model driven by what the PZT gets."""
        return _assemble(self.vcm, self.pzt, self.pzt_model, applied=True)

    @property
    def parameters(self) -> dict:
        """The two laws' parameters (crossovers, margins at them, notches)."""
        return {"vcm": {**self.vcm.parameters, "notches": [b.name for b in self.vcm.blocks]},
                "pzt": {**self.pzt.parameters, "notches": [b.name for b in self.pzt.blocks]}}


def _assemble(cv: BaselineController, cp: BaselineController, pm: tuple, *, applied: bool):
    Ap, Bp, Cp, Dp = cp.A, cp.B, cp.C, cp.D
    Am, Bm, Cm, Dm = (np.atleast_2d(np.asarray(x, float)) for x in pm)
    Av, Bv, Cv, Dv = cv.A, cv.B, cv.C, cv.D
    n1, n2, n3 = Ap.shape[0], Am.shape[0], Av.shape[0]
    n = n1 + n2 + n3
    ni = 2 if applied else 1
    A, B = np.zeros((n, n)), np.zeros((n, ni))
    C, D = np.zeros((2, n)), np.zeros((2, ni))
    s1, s2, s3 = slice(0, n1), slice(n1, n1 + n2), slice(n1 + n2, n)
    # u_p = Cp x1 + Dp e
    up_x, up_e = np.zeros((1, n)), Dp[0, 0]
    up_x[:, s1] = Cp
    A[s1, s1], B[s1, 0] = Ap, Bp[:, 0]
    # model input: u_p (linear) or the applied u_p (input 1)
    if applied:
        A[s2, s2], B[s2, 1] = Am, Bm[:, 0]
        yp_x, yp_e, yp_a = np.zeros((1, n)), 0.0, Dm[0, 0]
        yp_x[:, s2] = Cm
    else:
        A[s2] = Bm @ up_x
        A[s2, s2] += Am
        B[s2, 0] = Bm[:, 0] * up_e
        yp_x = Dm @ up_x
        yp_x[:, s2] += Cm
        yp_e, yp_a = Dm[0, 0] * up_e, 0.0
    # e_v = e + y^_p
    ev_x, ev_e = yp_x, 1.0 + yp_e
    A[s3] = Bv @ ev_x
    A[s3, s3] += Av
    B[s3, 0] = Bv[:, 0] * ev_e
    C[0] = (Dv @ ev_x)[0]
    C[0, s3] += Cv[0]
    D[0, 0] = Dv[0, 0] * ev_e
    if applied:
        B[s3, 1] = Bv[:, 0] * yp_a
        D[0, 1] = Dv[0, 0] * yp_a
    C[1] = up_x[0]
    D[1, 0] = up_e
    return A, B, C, D


def decoupled_baseline(vcm: BaselineController, pzt: BaselineController, pzt_model: Any, *,
                       name: str = "dual-stage PID+notch") -> DualBaseline:
    """Assemble the decoupled structure (module docstring) from the two laws and the PZT model.

    Parameters
    ----------
    vcm, pzt : BaselineController
        ``C_v`` and ``C_p`` (from their errors to their inputs).
    pzt_model : control.StateSpace or (A, B, C, D)
        Discrete SISO model of the PZT displacement (``P^_p``).
    name : str

    Returns
    -------
    DualBaseline

    Raises
    ------
    InputError
        Laws that are not :class:`~dvsc.design.baseline.BaselineController`, different sample times,
        a model that is not SISO.

    Examples
    --------
    >>> from dvsc.design.baseline import pid
    >>> b = decoupled_baseline(pid(2.0, 0.0, 0.0, 1e-4), pid(3.0, 0.0, 0.0, 1e-4), ([[0.0]], [[1.0]], [[0.5]], [[0.0]]))
    >>> b.D.ravel().tolist()  # u_v = 2 (e + y^_p) with y^_p delayed by the model; u_p = 3 e
    [2.0, 3.0]
    """
    for c, k in ((vcm, "vcm"), (pzt, "pzt")):
        if not isinstance(c, BaselineController):
            raise InputError(f"{k} must be a BaselineController; got {type(c).__name__}")
    if abs(vcm.ts - pzt.ts) > SAMPLE_TIME_RTOL * vcm.ts:
        raise InputError(f"the laws run at different sample times ({vcm.ts:g} s, {pzt.ts:g} s)")
    s = _siso(pzt_model, vcm.ts, "pzt_model")
    pm = (s.A, s.B, s.C, s.D)
    A, B, C, D = _assemble(vcm, pzt, pm, applied=False)
    return DualBaseline(A, B, C, D, float(vcm.ts), vcm, pzt, pm, str(name))


def tune_dual_baseline(plant: Any, *, vcm_crossover_hz: float, pzt_crossover_hz: float,
                       vcm_phase_margin_deg: float = 40.0, margin_db: float = NOTCH_MARGIN_DB,
                       name: str = "dual-stage PID+notch") -> DualBaseline:
    """Tune both laws on a :class:`~dvsc.models.dual_stage.DualStagePlant` and assemble them (module docstring).

    Parameters
    ----------
    plant : DualStagePlant
        Its ``block("vcm")`` / ``block("pzt")`` and the actuators' mode frequencies are used; the PZT
        model of the structure is the nominal ``block("pzt")``.
    vcm_crossover_hz, pzt_crossover_hz : float
        Crossovers of the two loops designed alone (``P_v C_v`` and ``P_p C_p``).
    vcm_phase_margin_deg : float
    margin_db : float
        Notch rule (:func:`auto_notches`).
    name : str

    Returns
    -------
    DualBaseline

    Raises
    ------
    InputError
        Not a dual-stage plant, bad crossovers.
    InfeasibleError
        A law cannot reach its crossover (:func:`~dvsc.design.baseline.tune_pid`), or the PZT crossover
        is not above the VCM's.

    Examples
    --------
    >>> from dvsc.models.dual_stage import example_dual_stage
    >>> b = tune_dual_baseline(example_dual_stage(), vcm_crossover_hz=800.0, pzt_crossover_hz=2500.0)
    >>> b.outputs, b.parameters["pzt"]["crossover_hz"]
    (('u_vcm', 'u_pzt'), 2500.0)
    """
    if not hasattr(plant, "block") or not hasattr(plant, "vcm"):
        raise InputError(f"plant must be a DualStagePlant (dvsc.models.dual_stage); got {type(plant).__name__}")
    fv, fp = as_positive(vcm_crossover_hz, "vcm_crossover_hz"), as_positive(pzt_crossover_hz, "pzt_crossover_hz")
    if not fp > fv:
        raise InfeasibleError(f"the PZT loop must cross over above the VCM loop; got {fp:g} Hz <= {fv:g} Hz")
    ts = plant.ts
    cv = tune_vcm(plant.block("vcm"), fv, phase_margin_deg=vcm_phase_margin_deg,
                  modes_hz=[f for _, f, _ in plant.vcm.modes if f > 0], margin_db=margin_db, ts=ts)
    cp = tune_pzt(plant.block("pzt"), fp, modes_hz=[f for _, f, _ in plant.pzt.modes], margin_db=margin_db, ts=ts)
    return decoupled_baseline(cv, cp, plant.block("pzt"), name=name)
