"""The dual-stage servo loop (issue 17): two actuators, one measured head position, MIMO loop analysis.

:func:`dual_loop` assembles the discrete closed loop of a two-input plant
(:class:`dvsc.models.dual_stage.DualStagePlant`: outputs head position and PZT
displacement, ``D = 0``) with a controller from the measurement to both inputs::

    plant      x(k+1) = A x + B [u_vcm; u_pzt] + B_v d_in,   y = C_h x,   y_p = C_p x
    sensor     y_m = y + d_out + n
    controller inputs [y_m, r], outputs [u_vcm, u_pzt, extra...]
               (MultiImplementedController; DualBaseline: e = r - y_m; or any (A, B, C, D) in that form)

Exogenous inputs are those of :mod:`dvsc.analysis.servo` (``r, d_in, d_out, n``;
force noise enters at the VCM itself: ``B_v`` is the bare VCM column, after any
input blocks of the controller, :attr:`~dvsc.models.dual_stage.DualStagePlant.bare_B`), outputs ``pes = y_m - r``, ``off_track = y +
d_out - r``, ``position``, ``u`` (the VCM input), ``u_pzt``, ``pzt`` (the PZT
displacement) and the controller's extra outputs (``S_vcm``, ``S_pzt``).

:func:`mimo_analysis` reads it as a drive engineer does:

* the **sensitivity** from output disturbance to PES, ``S = T(d_out -> pes)``
  (one measured output: its ``sigma_max`` is ``|S|``), peak found exactly
  (grid points at and around every pole, the candidates polished by Brent);
* ``sigma_max`` of the **input sensitivity** ``(I + K P)^-1`` (2 x 2, at the two
  actuator inputs), after the diagonal (Osborne) input scaling that makes it
  independent of the actuators' units: the multivariable robustness measure;
* **each loop's margins with the other closed** (as
  :func:`dvsc.analysis.margins.loop_at_a_time_margins`: the loop ``L_i = K P``
  broken at the plant inputs, one channel open at a time): VCM and PZT crossover,
  PM at the first crossover, GM; and the margins of the loop broken at the sensor
  (the overall crossover). Margins come from the responses on a grid with points
  at and around every pole (:func:`dvsc.analysis.margins.margins` on data, the
  implemented loop's poles deciding stability); the peaks are refined;
* the analytic **3-sigma PES** by :func:`dvsc.analysis.pes.pes_analysis` on the
  loop seen as a :class:`~dvsc.analysis.servo.ServoLoop`, and the **PZT
  displacement's 3-sigma** the same way (the scored row replaced by ``pzt``),
  against the stroke.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Any, ClassVar

import numpy as np

from .._format import db, deg, num, percent, quantity
from .._result import Result
from .._validate import as_positive, as_system
from ..design.blocks import SAMPLE_TIME_RTOL
from ..errors import InputError
from ..lti.freqresp import ReducedSystems
from ..models.disturbances import as_disturbances
from .closedloop import PEAK_XTOL_REL, default_grid
from .margins import margins
from .pes import pes_analysis
from .servo import EXOGENOUS, LoopPoles, ServoLoop

__all__ = ["DualLoop", "dual_loop", "MimoAnalysis", "mimo_analysis", "DualResponses", "dual_responses", "OUTPUTS",
           "GRID_POINTS"]

#: Outputs of every dual-stage loop before the controller's extra ones.
OUTPUTS = ("pes", "off_track", "position", "u", "u_pzt", "pzt")
#: Logarithmic points of the default analysis grid (points at and around every pole are added): the
#: crossings are interpolated on it (PM to ~0.01 deg), the peaks refined.
GRID_POINTS = 2000
#: grid maxima within this many dB of the largest are refined (a peak between grid points is at most a
#: fraction of a dB above its neighbours once the pole points are in the grid)
PEAK_CANDIDATE_DB = 1.0


def _controller(controller: Any, ts: float) -> tuple[tuple, tuple, str]:
    """``((A, B, C, D) with inputs [y_m, r] and outputs [u_vcm, u_pzt, ...]), extra output names, kind)``."""
    kind = type(controller).__name__
    if kind in ("MultiImplementedController", "CurrentDvscController"):  # prediction or current observer
        A, B, C, D = controller.A, controller.B, controller.C, controller.D
        extra, step, k = tuple(controller.outputs[2:]), controller.ts, "dvsc"
    elif kind == "DualBaseline":
        A, B, C, D = controller.A, controller.B, controller.C, controller.D
        B, D = np.hstack([-B, B]), np.hstack([-D, D])  # e = r - y_m
        extra, step, k = (), controller.ts, "baseline"
    elif isinstance(controller, tuple) and len(controller) == 4:
        A, B, C, D = (np.atleast_2d(np.asarray(x, float)) for x in controller)
        extra, step, k = tuple(f"out{i}" for i in range(2, C.shape[0])), ts, "system"
    else:
        raise InputError(f"controller must be a MultiImplementedController, a CurrentDvscController, a DualBaseline "
                         f"or (A, B, C, D) with "
                         f"inputs [y_m, r]; got {kind}")
    if B.shape[1] != 2 or C.shape[0] < 2:
        raise InputError(f"the controller needs inputs [y_m, r] and outputs [u_vcm, u_pzt, ...]; got "
                         f"{C.shape[0]}x{B.shape[1]}")
    if abs(step - ts) > SAMPLE_TIME_RTOL * ts:
        raise InputError(f"the controller runs at ts = {step:g} s but the plant at {ts:g} s")
    return (A, B, C, D), extra, k


@dataclass(frozen=True, repr=False)
class DualLoop(Result, LoopPoles):
    """The assembled dual-stage closed loop (module docstring).

    Attributes
    ----------
    A, B, C, D : ndarray
        From :data:`dvsc.analysis.servo.EXOGENOUS` to ``outputs``.
    ts : float
    outputs : tuple of str
    plant : tuple of ndarray
        ``(A, B, C)`` of the plant (``C`` rows: position, PZT displacement).
    controller_io : tuple of ndarray
        ``(A, B, C, D)`` of the controller, inputs ``[y_m, r]``.
    controller_kind : str
    disturbances : tuple
    n_plant, n_controller : int
    stroke, track_pitch : float or None

    Examples
    --------
    >>> from dvsc.models.dual_stage import example_dual_stage
    >>> from dvsc.design.dual_baseline import tune_dual_baseline
    >>> p = example_dual_stage()
    >>> loop = dual_loop(p, tune_dual_baseline(p, vcm_crossover_hz=800.0, pzt_crossover_hz=2500.0))
    >>> loop.outputs, loop.stable
    (('pes', 'off_track', 'position', 'u', 'u_pzt', 'pzt'), True)
    """

    _plot_kind: ClassVar[str | None] = None

    A: np.ndarray
    B: np.ndarray
    C: np.ndarray
    D: np.ndarray
    ts: float
    outputs: tuple
    plant: tuple = field(repr=False)
    controller_io: tuple = field(repr=False)
    controller_kind: str = "system"
    disturbances: tuple = ()
    n_plant: int = 0
    n_controller: int = 0
    stroke: float | None = None
    track_pitch: float | None = None

    def input_loop(self) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        """``L_i = K P`` broken at both plant inputs (negative feedback, 2 x 2, ``D = 0``)."""
        Ap, Bp, Cp = self.plant
        Ak, Bk, Ck, Dk = self.controller_io
        Ch = Cp[:1]
        n, nk = Ap.shape[0], Ak.shape[0]
        A = np.block([[Ap, np.zeros((n, nk))], [Bk[:, :1] @ Ch, Ak]])
        B = np.vstack([Bp, np.zeros((nk, 2))])
        C = -np.hstack([Dk[:2, :1] @ Ch, Ck[:2]])
        return A, B, C, np.zeros((2, 2))

    def output_loop(self) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        """``L_o = P K`` broken at the sensor (negative feedback, SISO)."""
        Ap, Bp, Cp = self.plant
        Ak, Bk, Ck, Dk = self.controller_io
        n, nk = Ap.shape[0], Ak.shape[0]
        A = np.block([[Ap, Bp @ Ck[:2]], [np.zeros((nk, n)), Ak]])
        B = np.vstack([Bp @ Dk[:2, :1], Bk[:, :1]])
        C = -np.hstack([Cp[:1], np.zeros((1, nk))])
        return A, B, C, np.zeros((1, 1))

    def servo_view(self, score: str = "pes") -> ServoLoop:
        """The loop as a :class:`~dvsc.analysis.servo.ServoLoop` for :func:`~dvsc.analysis.pes.pes_analysis`.

        ``score="pes"`` keeps the PES rows; another output's name (``"pzt"``,
        ``"S_vcm"``, ...) puts that output in the scored rows, so that its
        3-sigma is computed the same way.
        """
        rows = [0, 1, 2, 3]
        C, D = self.C[rows].copy(), self.D[rows].copy()
        if score != "pes":
            if score not in self.outputs:
                raise InputError(f"score must be 'pes' or one of the loop's outputs {list(self.outputs)}; got {score!r}")
            k = self.outputs.index(score)
            C[:2], D[:2] = self.C[k], self.D[k]
        names = tuple(f"x[{i}]" for i in range(self.A.shape[0]))
        return ServoLoop(self.A, self.B, C, D, self.ts, ("pes", "off_track", "position", "u"), names,
                         self.output_loop(), self.plant, self.controller_io, self.controller_kind, self.disturbances,
                         self.n_plant, self.n_controller)


def dual_loop(plant: Any, controller: Any, *, disturbances: Any = (), ts: float | None = None) -> DualLoop:
    """Assemble the dual-stage closed loop (module docstring).

    Parameters
    ----------
    plant : DualStagePlant or (A, B, C[, D])
        Two inputs ``[u_vcm, u_pzt]``; ``C`` rows ``[position, pzt]``; ``D = 0``.
    controller : MultiImplementedController, DualBaseline or (A, B, C, D)
        From ``[y_m, r]`` to ``[u_vcm, u_pzt, ...]`` (a DualBaseline maps ``e = r - y_m``).
    disturbances : disturbance model or sequence
        Kept for the PES (``input`` enters at the VCM input).
    ts : float, optional
        With a tuple plant.

    Returns
    -------
    DualLoop

    Raises
    ------
    InputError
        A plant without two inputs and the two output rows, a plant with feedthrough, a controller of
        the wrong shape or sample time.

    Examples
    --------
    >>> from dvsc.models.dual_stage import example_dual_stage
    >>> from dvsc.design.dual_baseline import tune_dual_baseline
    >>> p = example_dual_stage()
    >>> loop = dual_loop(p, tune_dual_baseline(p, vcm_crossover_hz=800.0, pzt_crossover_hz=2500.0))
    >>> loop.A.shape[0] == p.n + loop.n_controller
    True
    """
    stroke = getattr(plant, "stroke", None)
    pitch = getattr(plant, "track_pitch", None)
    # force noise acts on the VCM itself, not through the controller's input blocks (DualStagePlant.bare_B)
    force_col = np.asarray(plant.bare_B, float)[:, 0] if hasattr(plant, "bare_B") else None
    if hasattr(plant, "block"):
        plant, ts = (plant.A, plant.B, plant.C, plant.D), plant.ts
    args = plant[:4] if isinstance(plant, tuple) else (plant,)
    p = as_system(*args, dt=ts, name="plant", domain="discrete")
    if p.B.shape[1] != 2 or p.C.shape[0] != 2:
        raise InputError(f"plant must have inputs [u_vcm, u_pzt] and outputs [position, pzt]; got "
                         f"{p.C.shape[0]}x{p.B.shape[1]}")
    if np.any(p.D != 0):
        raise InputError("the dual-stage plant must be strictly proper (D = 0), as a sampled plant is")
    step = float(p.dt)
    (Ak, Bk, Ck, Dk), extra, kind = _controller(controller, step)
    A, B, Cp = p.A, p.B, p.C
    Ch = Cp[:1]
    n, nk = A.shape[0], Ak.shape[0]
    Cu, Duy, Dur = Ck, Dk[:, :1], Dk[:, 1:]
    Acl = np.block([[A + B @ Duy[:2] @ Ch, B @ Cu[:2]], [Bk[:, :1] @ Ch, Ak]])
    Bcl = np.zeros((n + nk, 4))
    Bcl[:, 0] = np.concatenate([(B @ Dur[:2])[:, 0], Bk[:, 1]])
    Bcl[:n, 1] = B[:, 0] if force_col is None else force_col
    Bcl[:, 2] = Bcl[:, 3] = np.concatenate([(B @ Duy[:2])[:, 0], Bk[:, 0]])
    zk = np.zeros((1, nk))
    rows_C = [np.hstack([Ch, zk])] * 3
    rows_D = [np.array([[-1.0, 0.0, 1.0, 1.0]]), np.array([[-1.0, 0.0, 1.0, 0.0]]), np.zeros((1, 4))]
    for i in range(Ck.shape[0]):
        if i == 2:
            rows_C.append(np.hstack([Cp[1:], zk]))
            rows_D.append(np.zeros((1, 4)))
        rows_C.append(np.hstack([Duy[i] * Ch, Cu[i:i + 1]]))
        rows_D.append(np.array([[Dur[i, 0], 0.0, Duy[i, 0], Duy[i, 0]]]))
    if Ck.shape[0] == 2:
        rows_C.append(np.hstack([Cp[1:], zk]))
        rows_D.append(np.zeros((1, 4)))
    return DualLoop(Acl, Bcl, np.vstack(rows_C), np.vstack(rows_D), step, OUTPUTS + extra, (A, B, Cp),
                    (Ak, Bk, Ck, Dk), kind, as_disturbances(disturbances), n, nk, stroke, pitch)


@dataclass(frozen=True, repr=False)
class MimoAnalysis(Result):
    """A dual-stage loop scored as a drive engineer scores it (module docstring).

    Attributes
    ----------
    controller, member : str
    stable : bool
    unstable_reason : str or None
    spectral_radius : float
    vcm_crossover_hz, pzt_crossover_hz, crossover_hz : float or None
        First gain crossover of the VCM loop and of the PZT loop (each broken at its input with the
        other closed), and of the loop broken at the sensor.
    vcm_pm_deg, vcm_gm_db, pzt_pm_deg, pzt_gm_db, pm_deg, gm_db : float or None
        PM at that first crossover, GM at the first phase crossover above it (None: none, or unstable).
    peak_sensitivity_db, peak_sensitivity_hz : float or None
        Exact peak of ``|S|`` (``= sigma_max`` of the output sensitivity).
    peak_input_sensitivity_db, peak_input_sensitivity_hz : float or None
        Peak of ``sigma_max((I + K P)^-1)`` with the units-invariant input scaling.
    three_sigma, three_sigma_percent : float, float or None
        Analytic 3-sigma PES (output units, % of track pitch).
    rms_rro, sigma_nrro : float
    pzt_three_sigma : float
        Analytic 3-sigma of the PZT displacement.
    stroke_fraction : float or None
        ``pzt_three_sigma / stroke``.
    shares : tuple of dict
        Per disturbance: name, variance, fraction of the PES variance.
    margins : dict
        ``"vcm"``, ``"pzt"``, ``"output"`` -> :class:`~dvsc.analysis.margins.Margins` (not in ``to_dict``).
    pes : PesAnalysis
        (not in ``to_dict``)

    Examples
    --------
    >>> MimoAnalysis("PID", "nominal", False, "pole at z = 1.1", 1.1).headline()
    'PID on nominal: closed loop UNSTABLE (pole at z = 1.1)'
    """

    _plot_kind: ClassVar[str | None] = None

    controller: str
    member: str
    stable: bool
    unstable_reason: str | None
    spectral_radius: float
    vcm_crossover_hz: float | None = None
    pzt_crossover_hz: float | None = None
    crossover_hz: float | None = None
    vcm_pm_deg: float | None = None
    vcm_gm_db: float | None = None
    pzt_pm_deg: float | None = None
    pzt_gm_db: float | None = None
    pm_deg: float | None = None
    gm_db: float | None = None
    peak_sensitivity_db: float | None = None
    peak_sensitivity_hz: float | None = None
    peak_input_sensitivity_db: float | None = None
    peak_input_sensitivity_hz: float | None = None
    three_sigma: float = math.inf
    three_sigma_percent: float | None = None
    rms_rro: float = math.inf
    sigma_nrro: float = math.inf
    pzt_three_sigma: float = math.inf
    stroke_fraction: float | None = None
    shares: tuple = ()
    margins: dict = field(default_factory=dict, repr=False, metadata={"json": False})
    pes: Any = field(default=None, repr=False, metadata={"json": False})

    def headline(self) -> str:
        """One line: instability first, else crossovers, margins, peaks, 3-sigma PES and stroke use."""
        head = f"{self.controller} on {self.member}"
        if not self.stable:
            return f"{head}: closed loop UNSTABLE ({self.unstable_reason})"

        def loop(name: str, f: float | None, pm: float | None, gm: float | None) -> str:
            xo = "no crossover" if f is None else quantity(f, "Hz")
            return f"{name} {xo}, PM {deg(pm) if pm is not None else 'inf'}, GM {db(gm) if gm is not None else 'inf'}"

        pct = "" if self.three_sigma_percent is None else f" = {percent(self.three_sigma_percent)} of track"
        st = "" if self.stroke_fraction is None else f", PZT 3-sigma {percent(100 * self.stroke_fraction)} of stroke"
        return (f"{head}: {loop('VCM', self.vcm_crossover_hz, self.vcm_pm_deg, self.vcm_gm_db)}; "
                f"{loop('PZT', self.pzt_crossover_hz, self.pzt_pm_deg, self.pzt_gm_db)}; "
                f"{loop('overall', self.crossover_hz, self.pm_deg, self.gm_db)}; peak |S| {db(self.peak_sensitivity_db)}, "
                f"peak sigma_max(S_i) {db(self.peak_input_sensitivity_db)}; 3-sigma PES {num(self.three_sigma)}{pct}{st}")


def _hz(w: float | None) -> float | None:
    return None if w is None else float(w) / (2 * math.pi)


def _pm(m: Any) -> tuple[float | None, float | None, float | None]:
    return (_hz(m.wcp), m.pm if m.wcp is not None else None, m.gm_db if m.wcg is not None else None)


def _balanced_sigma(G: np.ndarray) -> np.ndarray:
    """``sigma_max`` of each 2 x 2 ``G`` after the diagonal (Osborne) scaling ``diag(1, d)``,
    ``d = sqrt(|G_21| / |G_12|)``: the input units drop out (A for the VCM, V for the PZT)."""
    a, b = np.abs(G[:, 0, 1]), np.abs(G[:, 1, 0])
    d = np.sqrt(np.where((a > 0) & (b > 0), b / np.where(a > 0, a, 1.0), 1.0))
    Gs = G.copy()
    Gs[:, 0, 1] *= d
    Gs[:, 1, 0] /= d
    return np.linalg.svd(Gs, compute_uv=False)[:, 0]


def _peak(f: Any, w: np.ndarray) -> tuple[float, float]:
    """Maximum of ``f`` (``omega -> values``): every grid maximum within :data:`PEAK_CANDIDATE_DB` of the
    largest, polished by bounded Brent between its neighbours (the grid has points at and around
    every lightly damped pole, so a resonance peak shows on it within a fraction of a dB)."""
    # scipy.optimize costs ~0.1 s to import (measured by H3); only the peak refinement needs it
    from scipy.optimize import minimize_scalar

    fw = f(w)
    fw = np.where(np.isfinite(fw), fw, -np.inf)
    k0 = int(np.argmax(fw))
    best_v, best_w = float(fw[k0]), float(w[k0])
    floor = best_v * 10.0 ** (-PEAK_CANDIDATE_DB / 20.0)
    idx = [k for k in range(w.size) if fw[k] >= floor and (k == 0 or fw[k] >= fw[k - 1])
           and (k == w.size - 1 or fw[k] >= fw[k + 1])]
    for k in idx:
        a, b = float(w[max(k - 1, 0)]), float(w[min(k + 1, w.size - 1)])
        if not b > a:
            continue
        res = minimize_scalar(lambda x: -float(f(np.array([x]))[0]), bounds=(a, b), method="bounded",
                              options={"xatol": PEAK_XTOL_REL * b})
        if -res.fun > best_v:
            best_v, best_w = -float(res.fun), float(res.x)
    return 20 * math.log10(best_v), best_w / (2 * math.pi)


def _channel_loops(Li: tuple) -> list[tuple]:
    """The SISO loops of ``L_i`` broken at input ``i`` with the other channel closed (``D = 0``)."""
    A, B, C, _ = Li
    out = []
    for i in range(B.shape[1]):
        o = [j for j in range(B.shape[1]) if j != i]
        out.append((A - B[:, o] @ C[o, :], B[:, [i]], C[[i], :], np.zeros((1, 1))))
    return out


def mimo_analysis(loop: DualLoop, *, name: str = "controller", member: str = "nominal", omega: Any = None,
                  track_pitch: float | None = None, stroke: float | None = None, output: str = "pes",
                  combine: str = "rss", spectrum: bool = False) -> MimoAnalysis:
    """Margins of each loop, sensitivity peaks, analytic 3-sigma PES and PZT stroke use (module docstring).

    Parameters
    ----------
    loop : DualLoop
    name, member : str
        For tables.
    omega : array_like, optional
        Search grid (rad/s); default :data:`GRID_POINTS` log points to Nyquist plus pole points.
    track_pitch, stroke : float, optional
        Output units; default the plant's.
    output : {"pes", "off_track"}
        The scored signal (:func:`~dvsc.analysis.pes.pes_analysis`): the measured PES (sensor noise
        included) or the true head position relative to the track.
    combine : {"rss", "linear"}
        How RRO and NRRO make one 3-sigma.
    spectrum : bool
        Keep the PES spectrum (in ``.pes``).

    Returns
    -------
    MimoAnalysis

    Raises
    ------
    InputError
        Not a :class:`DualLoop`; bad ``track_pitch`` or ``stroke``.

    Examples
    --------
    >>> from dvsc.models.dual_stage import example_dual_stage
    >>> from dvsc.design.dual_baseline import tune_dual_baseline
    >>> from dvsc.models.disturbances import sensor_noise
    >>> p = example_dual_stage()
    >>> b = tune_dual_baseline(p, vcm_crossover_hz=800.0, pzt_crossover_hz=2500.0)
    >>> a = mimo_analysis(dual_loop(p, b, disturbances=[sensor_noise(1e-3)]), name="baseline")
    >>> a.crossover_hz > a.vcm_crossover_hz, a.stroke_fraction < 1  # the PZT lifts the overall crossover
    (True, True)
    """
    if not isinstance(loop, DualLoop):
        raise InputError(f"loop must be a DualLoop (from dual_loop); got {type(loop).__name__}")
    pitch = loop.track_pitch if track_pitch is None else as_positive(track_pitch, "track_pitch")
    st = loop.stroke if stroke is None else as_positive(stroke, "stroke")
    poles = loop.poles
    if not loop.stable:
        return MimoAnalysis(name, member, False, loop.unstable_reason, loop.spectral_radius)
    Li, Lo = loop.input_loop(), loop.output_loop()
    if omega is None:
        ol = np.concatenate([poles, np.linalg.eigvals(Li[0])])
        w = default_grid(ol, loop.ts, points=GRID_POINTS)
    else:
        w = np.sort(np.atleast_1d(np.asarray(omega, dtype=float)))
    # margins from the loops' responses on the grid (pole points included) with the implemented loop's
    # poles for stability; the peaks are refined here (margins' own refinement of a 40-state loop at every
    # closed-loop pole took ~4 s per loop)
    mv, mp, mo = (margins(ReducedSystems(*L, dt=loop.ts)(w)[:, 0, 0], omega=w, closed_loop_poles=poles, dt=loop.ts)
                  for L in (*_channel_loops(Li), Lo))
    iS, iD = loop.outputs.index("pes"), EXOGENOUS.index("d_out")
    S = ReducedSystems(loop.A, loop.B[:, [iD]], loop.C[[iS]], loop.D[[iS]][:, [iD]], dt=loop.ts)
    Ai, Bi, Ci, _ = Li
    Si = ReducedSystems(Ai - Bi @ Ci, Bi, -Ci, np.eye(2), dt=loop.ts)  # (I + L_i)^-1 = I - C (zI - A + BC)^-1 B
    ps, fs = _peak(lambda x: np.abs(S(x)[:, 0, 0]), w)
    pi, fi = _peak(lambda x: _balanced_sigma(Si(x)), w)
    pa = pes_analysis(loop.servo_view("pes"), track_pitch=pitch, output=output, combine=combine, spectrum=spectrum)
    pz = pes_analysis(loop.servo_view("pzt"), spectrum=False)
    shares = tuple({"name": s.name, "where": s.where, "variance": s.variance, "fraction": s.fraction}
                   for s in pa.shares)
    (fv, pmv, gmv), (fp, pmp, gmp), (fo, pmo, gmo) = _pm(mv), _pm(mp), _pm(mo)
    return MimoAnalysis(
        name, member, True, None, loop.spectral_radius, fv, fp, fo, pmv, gmv, pmp, gmp, pmo, gmo, ps, fs, pi, fi,
        pa.three_sigma, pa.three_sigma_percent, pa.rms_rro, pa.sigma_nrro, pz.three_sigma,
        None if st is None else pz.three_sigma / st, shares, {"vcm": mv, "pzt": mp, "output": mo}, pa)



@dataclass(frozen=True, repr=False)
class DualResponses(Result):
    """Frequency responses of a dual-stage loop for drawings: ``S``, ``T``, the loop at the sensor, per-path shares.

    Attributes
    ----------
    freq_hz : ndarray
    S : complex ndarray
        From output disturbance to PES (``= 1 / (1 + L_o)``).
    T : complex ndarray
        ``1 - S``.
    L : complex ndarray
        The loop broken at the sensor, ``L_o = P K``.
    L_vcm, L_pzt : complex ndarray
        Its two paths: ``P_v K_v`` and ``P_p K_p`` (``L_o = L_vcm + L_pzt``).
    input_sigma : ndarray
        ``sigma_max`` of the input sensitivity with the units-invariant scaling.
    stable : bool

    Examples
    --------
    >>> from dvsc.models.dual_stage import example_dual_stage
    >>> from dvsc.design.dual_baseline import tune_dual_baseline
    >>> p = example_dual_stage()
    >>> r = dual_responses(dual_loop(p, tune_dual_baseline(p, vcm_crossover_hz=800.0, pzt_crossover_hz=2500.0)),
    ...                    np.array([100.0, 1000.0]))
    >>> bool(np.allclose(r.S * (1 + r.L), 1.0)), bool(np.allclose(r.L, r.L_vcm + r.L_pzt))
    (True, True)
    """

    _plot_kind: ClassVar[str | None] = None

    freq_hz: np.ndarray
    S: np.ndarray
    T: np.ndarray
    L: np.ndarray
    L_vcm: np.ndarray
    L_pzt: np.ndarray
    input_sigma: np.ndarray
    stable: bool


def dual_responses(loop: DualLoop, freq_hz: Any) -> DualResponses:
    """``S``, ``T``, the loop at the sensor and its two paths, and the input sensitivity on a grid (Hz).

    Parameters
    ----------
    loop : DualLoop
    freq_hz : array_like
        Frequencies (Hz, > 0).

    Returns
    -------
    DualResponses

    Raises
    ------
    InputError
        Not a :class:`DualLoop`.

    Examples
    --------
    >>> from dvsc.models.dual_stage import example_dual_stage
    >>> from dvsc.design.dual_baseline import tune_dual_baseline
    >>> p = example_dual_stage()
    >>> r = dual_responses(dual_loop(p, tune_dual_baseline(p, vcm_crossover_hz=800.0, pzt_crossover_hz=2500.0)),
    ...                    [10.0])
    >>> bool(abs(r.S[0]) < 0.01)  # the product S_v S_p is small at 10 Hz
    True
    """
    if not isinstance(loop, DualLoop):
        raise InputError(f"loop must be a DualLoop (from dual_loop); got {type(loop).__name__}")
    f = np.sort(np.atleast_1d(np.asarray(freq_hz, dtype=float)))
    w = 2 * math.pi * f
    Ap, Bp, Cp = loop.plant
    Ak, Bk, Ck, Dk = loop.controller_io
    n, nk = Ap.shape[0], Ak.shape[0]
    paths = []
    for i in range(2):  # L_i = P_i K_i: the head row through input i, the controller's output i (negative feedback)
        A = np.block([[Ap, Bp[:, [i]] @ Ck[[i]]], [np.zeros((nk, n)), Ak]])
        B = np.vstack([Bp[:, [i]] * Dk[i, 0], Bk[:, :1]])
        C = -np.hstack([Cp[:1], np.zeros((1, nk))])
        paths.append(ReducedSystems(A, B, C, np.zeros((1, 1)), dt=loop.ts)(w)[:, 0, 0])
    L = paths[0] + paths[1]
    Ai, Bi, Ci, _ = loop.input_loop()
    Si = ReducedSystems(Ai - Bi @ Ci, Bi, -Ci, np.eye(2), dt=loop.ts)(w)
    S = 1.0 / (1.0 + L)
    return DualResponses(f, S, 1.0 - S, L, paths[0], paths[1], _balanced_sigma(Si), loop.stable)
