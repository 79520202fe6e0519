"""A numpy reference simulation of the dual-stage loop with the microactuator's stroke limit (issue 17).

One step ``k`` (track following, ``r = 0``)::

    y_p     = C_p x                                  PZT displacement of the linear model
    y_p,eff = clip(y_p, -stroke, stroke)             the end stop: the head never moves the PZT further
    y       = C_v x + y_p,eff,   y_m = y + d_out + n
    v_c     = controller(y_m - C xi)                 DVSC: the full law (sat / sgn / unit vector); baseline: LTI
    v       = v_c + v_aw,   v_aw = -F_aw xi          the VCM takes over (F_aw's PZT row is zero)
    u_a     = actuator inputs (v through the controller's input blocks, if the plant has them)
    u_a,pzt = clip(u_a,pzt, -u_max, u_max)           command limit u_max = stroke / |PZT static gain|
    x(k+1)  = A x + B v + B_v d_in + B_p (u_a,pzt,clipped - u_a,pzt)
    xi(k+1) = A_m xi + B_m v_aw + B_u (u_a,pzt,clipped - u_a,pzt);   the controller is updated with v_c

the DVSC's anti-windup (:func:`dvsc.design.multi_implemented.anti_windup`: the model of what the limit
took away, ``xi``, fed back through the VCM; the observer, sliding variables and law see the loop they
would have had without the limit), with ``B_v``, ``B_p`` the bare VCM and PZT columns (the limit acts on
the PZT voltage behind the blocks; force noise acts on the VCM,
:attr:`~dvsc.models.dual_stage.DualStagePlant.bare_B`). ``anti_windup=False`` (the former loop, kept to
compare) and the baseline have no ``xi``: the PZT entry of ``v`` is moved so that the blocks give the
clipped voltage and the controller is updated with it (back-calculation; a chain without feedthrough: the
clip enters the PZT alone and the controller is not told). Behind the DVSC's blocks this runs their
inverse while the limit acts (the PZT integrator's zero at ``z = -1``), and with the PZT held the VCM row
of the law alone does not stabilize the example: such a DVSC loop diverges once the limit acts.

The first ``transient_steps`` (not scored) run with the linear law and without the limits: the
loop settles into track following from rest (starting at rest, the first measurements put ``S``
far outside a layer sized for the stationary noise, and the multi-input law's reaching step
``(G B)^-1 K`` drives the PZT into its limits; from there the law, which inverts ``G B`` each step,
need not recover), then the full law and the limits act on the scored steps.

So the stroke limit is honoured by construction on the head position, and the
report says how often and how far the loop pushed against it:
``fraction_at_limit`` (share of scored steps with the end stop or the command
limit active), ``worst_excursion`` (largest ``|y_p| / stroke`` the linear
model asked for), ``max_displacement`` (largest ``|y_p,eff|``, never above the
stroke). Disturbances are one realization of the models
(:func:`dvsc.pipeline.servo_sim.realize`). Without a stroke (``stroke=None``)
the loop is linear for a linear controller and its simulated 3-sigma PES
matches :func:`dvsc.analysis.mimo.mimo_analysis` (tests/dual). A DVSC with a current observer
(:class:`~dvsc.pipeline.dual_current.CurrentDvscController`) runs the same law on ``x_hat(k|k) = x_bar +
M (y_c - C x_bar)`` (its anti-windup is that of its prediction twin: the compensator depends on the law and
the model only). ``pes_aw`` records
``C xi``, the part of the PES the command limit caused (the rest is the unlimited loop's, as long as the
end stop does not act beyond the command limit and the model is exact; tests/dual/test_dual_windup.py).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Any, ClassVar

import numpy as np

from .._format import num, percent
from .._result import Result
from .._validate import as_positive, positive_int
from ..design.multi_implemented import AntiWindup, anti_windup as _anti_windup
from ..errors import InputError, SimulationError
from .dual_current import CurrentDvscController
from .servo_parts import ServoSetup
from .servo_sim import realize

__all__ = ["DualSimulation", "simulate_dual", "TRANSIENT_STEPS"]

#: Steps run before scoring (the loops settle in a few hundred; the slowest observer pole of the examples
#: has a time constant of ~100 steps)
TRANSIENT_STEPS = 2048


@dataclass(frozen=True, repr=False)
class DualSimulation(Result):
    """One stroke-limited run of a dual-stage loop (module docstring).

    Attributes
    ----------
    controller : str
    steps : int
        Scored steps.
    three_sigma, three_sigma_percent : float, float or None
        3 standard deviations of the PES over the scored steps (output units, % of track pitch).
    pzt_three_sigma : float
        Of the effective PZT displacement.
    stroke : float or None
    fraction_at_limit : float
        Scored steps with the end stop or the command limit active.
    fraction_command_limited : float
    worst_excursion : float or None
        Largest ``|y_p| / stroke`` of the linear model.
    max_displacement : float
        Largest ``|y_p,eff|`` (at most the stroke).
    fraction_outside : float or None
        DVSC: scored steps with ``S`` outside the boundary layer.
    pes, pzt, pzt_demand, u : ndarray
        Scored series (not in ``to_dict``).
    pes_aw : ndarray or None
        The anti-windup model's output ``C xi`` on the scored steps (None without the compensator).

    Examples
    --------
    >>> DualSimulation("x", 10, 0.1, None, 0.01, 0.1, 0.0, 0.0, 0.5, 0.05, None).summary()
    'x: 3-sigma PES 0.1; PZT 3-sigma 0.01; at the stroke limit 0 % of the time, worst excursion 50 % of stroke'
    """

    _plot_kind: ClassVar[str | None] = "dual_simulation"

    controller: str
    steps: int
    three_sigma: float
    three_sigma_percent: float | None
    pzt_three_sigma: float
    stroke: float | None
    fraction_at_limit: float
    fraction_command_limited: float
    worst_excursion: float | None
    max_displacement: float
    fraction_outside: float | None
    pes: np.ndarray = field(default=None, repr=False, metadata={"json": False})  # type: ignore[assignment]
    pzt: np.ndarray = field(default=None, repr=False, metadata={"json": False})  # type: ignore[assignment]
    pzt_demand: np.ndarray = field(default=None, repr=False, metadata={"json": False})  # type: ignore[assignment]
    u: np.ndarray = field(default=None, repr=False, metadata={"json": False})  # type: ignore[assignment]
    pes_aw: np.ndarray | None = field(default=None, repr=False, metadata={"json": False})

    def summary(self) -> str:
        """One line: 3-sigma PES, PZT use, time at the limit and the worst excursion."""
        pct = "" if self.three_sigma_percent is None else f" = {percent(self.three_sigma_percent)} of track"
        lim = ("" if self.stroke is None else
               f"; at the stroke limit {percent(100 * self.fraction_at_limit)} of the time, worst excursion "
               f"{percent(100 * self.worst_excursion)} of stroke")
        return f"{self.controller}: 3-sigma PES {num(self.three_sigma)}{pct}; PZT 3-sigma {num(self.pzt_three_sigma)}{lim}"


def _switched(S: np.ndarray, phi: np.ndarray, sw: str) -> np.ndarray:
    w = S / phi
    if sw == "sat":
        return np.clip(w, -1.0, 1.0)
    if sw == "sgn":
        return np.sign(S)
    return w / max(float(np.sqrt(w @ w)), 1.0)


def _current_steps(ctrl: CurrentDvscController, linear: bool) -> tuple[Any, Any]:
    """``(output, update)`` of a current-observer DVSC (:mod:`dvsc.pipeline.dual_current`)."""
    law = ctrl.law
    A, Bm, M, Cm = law.A, law.B, ctrl.M[:, 0], ctrl.model_C[0]
    G, F, K, phi, sw = law.G, law.F, law.K, law.phi, law.switching
    GIA = G - G @ A
    GBi = np.linalg.inv(law.GB)

    def out(xk: np.ndarray, ym: float) -> tuple[np.ndarray, np.ndarray]:
        xh = xk + M * (ym - float(Cm @ xk))
        S = -(G @ xh)
        if linear:
            return -(F @ xh), S
        return GBi @ (GIA @ xh + K * _switched(S, phi, sw)), S

    def upd(xk: np.ndarray, ym: float, ua: np.ndarray) -> np.ndarray:
        return A @ (xk + M * (ym - float(Cm @ xk))) + Bm @ ua

    return out, upd


def _law_step(ctrl: Any) -> tuple[Any, Any]:
    """``(output, update)`` closures of the controller in applied form (module docstring)."""
    if isinstance(ctrl, CurrentDvscController):
        return _current_steps(ctrl, False)
    kind = type(ctrl).__name__
    if kind == "MultiImplementedController":
        law = ctrl.law
        Aa, Ba, Ca, _ = ctrl.applied_form()
        G, K, phi, sw = law.G, law.K, law.phi, law.switching
        GIA = G - G @ law.A
        GBi = np.linalg.inv(law.GB)
        H = ctrl.H[:, 0]
        nB = law.B

        def out(xk: np.ndarray, ym: float) -> tuple[np.ndarray, np.ndarray]:
            S = -(G @ xk)
            return GBi @ (GIA @ xk + K * _switched(S, phi, sw)), S

        def upd(xk: np.ndarray, ym: float, ua: np.ndarray) -> np.ndarray:
            return Aa @ xk + H * ym + nB @ ua

        return out, upd
    if kind == "DualBaseline":
        Aa, Ba, Ca, Da = ctrl.applied_form()

        def out_b(xk: np.ndarray, ym: float) -> tuple[np.ndarray, None]:
            return Ca @ xk - Da[:, 0] * ym, None  # e = -y_m; the applied input does not feed u through

        def upd_b(xk: np.ndarray, ym: float, ua: np.ndarray) -> np.ndarray:
            return Aa @ xk - Ba[:, 0] * ym + Ba[:, 1] * ua[1]

        return out_b, upd_b
    raise InputError(f"controller must be a MultiImplementedController, a CurrentDvscController or a DualBaseline; "
                     f"got {kind}")


def _linear_step(ctrl: Any) -> tuple[Any, Any]:
    """``(output, update)`` of the controller's linear part (the DVSC inside its layers; a baseline as it is)."""
    if isinstance(ctrl, CurrentDvscController):
        return _current_steps(ctrl, True)
    if type(ctrl).__name__ != "MultiImplementedController":
        return _law_step(ctrl)
    Ak, _, _, _ = ctrl.applied_form()
    F, G, H, Bm = ctrl.law.F, ctrl.law.G, ctrl.H[:, 0], ctrl.law.B

    def out(xk: np.ndarray, ym: float) -> tuple[np.ndarray, np.ndarray]:
        return -(F @ xk), -(G @ xk)

    def upd(xk: np.ndarray, ym: float, ua: np.ndarray) -> np.ndarray:
        return Ak @ xk + H * ym + Bm @ ua

    return out, upd


def simulate_dual(plant: Any, controller: Any, setup: ServoSetup, *, n_steps: int = 1 << 14,
                  transient_steps: int = TRANSIENT_STEPS, stroke: float | None | str = "plant",
                  command_limit: bool = True, end_stop: bool = True, linear: bool = False, seed: int | None = None,
                  anti_windup: bool | AntiWindup = True, name: str = "controller") -> DualSimulation:
    """Simulate the dual-stage loop with the stroke limit (module docstring).

    Parameters
    ----------
    plant : DualStagePlant
    controller : MultiImplementedController, CurrentDvscController or DualBaseline
    setup : ServoSetup
        Disturbances (``input`` ones enter at the VCM input), track pitch, seed.
    n_steps : int
        Scored steps.
    transient_steps : int
        Steps run first and not scored, with the linear law and without the limits (the loop settles
        into track following from rest; the limits and the full law then act on the scored steps).
    stroke : float, None or "plant"
        The limit (output units); ``None``: no limit; default the plant's.
    command_limit : bool
        Also clip the PZT command at ``stroke / |static gain|``.
    end_stop : bool
        Clip the PZT displacement at the stroke (False: the command limit alone, an end stop out of
        reach; ``max_displacement`` may then exceed the stroke).
    linear : bool
        DVSC: use the linear law inside the layer everywhere (``u = -F x_hat``).
    seed : int, optional
        Overrides ``setup.seed``.
    anti_windup : bool or AntiWindup
        DVSC with a finite command limit: the compensator of the module docstring (True: the default one,
        :func:`~dvsc.design.multi_implemented.anti_windup` of the controller and ``plant.input_blocks``; or
        a given one); False: the back-calculation instead (the former loop). Ignored for a baseline.
    name : str

    Returns
    -------
    DualSimulation

    Raises
    ------
    InputError
        Not a dual-stage plant, an unknown controller, bad counts or stroke.
    SimulationError
        The run diverges (the loop does not recover from the limits or the switching).

    Examples
    --------
    >>> from dvsc.models.dual_stage import example_dual_stage
    >>> from dvsc.design.dual_baseline import tune_dual_baseline
    >>> from dvsc.models.disturbances import sensor_noise
    >>> p = example_dual_stage()
    >>> b = tune_dual_baseline(p, vcm_crossover_hz=800.0, pzt_crossover_hz=2500.0)
    >>> r = simulate_dual(p, b, ServoSetup(disturbances=(sensor_noise(1e-3),), track_pitch=0.1), n_steps=512)
    >>> r.max_displacement <= p.stroke, r.steps
    (True, 512)
    """
    # the DVSC's anti-windup model (module docstring): xi, fed back through the other actuators
    if not hasattr(plant, "block") or not hasattr(plant, "pzt"):
        raise InputError(f"plant must be a DualStagePlant; got {type(plant).__name__}")
    n = positive_int(n_steps, "n_steps")
    tr = 0 if transient_steps == 0 else positive_int(transient_steps, "transient_steps")
    st = plant.stroke if (isinstance(stroke, str) and stroke == "plant") else stroke
    if isinstance(st, str):
        raise InputError(f"stroke must be a number, None or 'plant'; got {st!r}")
    st = None if st is None else as_positive(st, "stroke")
    lin_out, lin_upd = _linear_step(controller)
    out, upd = (lin_out, lin_upd) if linear else _law_step(controller)
    ts = plant.ts
    total = n + tr
    setup_s = setup if seed is None else ServoSetup(**{**{f: getattr(setup, f) for f in setup.__dataclass_fields__},
                                                      "seed": seed})
    d = realize(setup_s, total, ts, samples=False)
    d_in, d_out = np.asarray(d["input"], float).reshape(total, -1)[:, 0], d["output"] + d["sensor"]
    A, B = plant.A, plant.B
    Bb = np.asarray(getattr(plant, "bare_B", B), float)
    bmap = getattr(plant, "input_map", None)
    d_pzt = 1.0 if bmap is None else float(bmap[1][1])
    Cp = plant.C[1]
    Cv = plant.C[0] - Cp  # the VCM's part of the head position (input blocks add states to neither row)
    u_max = math.inf if (st is None or not command_limit or not math.isfinite(plant.pzt.dc_gain)) \
        else st / abs(plant.pzt.dc_gain)
    phi = getattr(getattr(controller, "law", None), "phi", None)
    aw = None
    dvsc = isinstance(controller, CurrentDvscController) or type(controller).__name__ == "MultiImplementedController"
    if dvsc and math.isfinite(u_max) and anti_windup is not False:
        twin = controller.model_twin() if isinstance(controller, CurrentDvscController) else controller
        aw = anti_windup if isinstance(anti_windup, AntiWindup) else \
            _anti_windup(twin, getattr(plant, "input_blocks", None), limited=1)
        if aw.limited != 1 or aw.A.shape != controller.law.A.shape:
            raise InputError("anti_windup must be the compensator of this controller's PZT (actuator 1)")
    x = np.zeros(A.shape[0])
    xk = np.zeros(controller.A.shape[0])
    xi = None if aw is None else np.zeros(aw.A.shape[0])
    pes, pzt, dem, uu = np.empty(total), np.empty(total), np.empty(total), np.empty((total, 2))
    yaw = np.zeros(total)
    stop, clipped, outside = np.zeros(total, bool), np.zeros(total, bool), np.zeros(total, bool)
    with np.errstate(over="ignore", invalid="ignore"):  # a diverging run is reported below, not warned about
        for k in range(total):
            settling = k < tr  # the loop settles into track following first: linear law, no limits
            yp = float(Cp @ x)
            ye = yp if (st is None or settling or not end_stop) else min(max(yp, -st), st)
            y = float(Cv @ x) + ye
            ym = y + d_out[k]
            if aw is not None:
                yaw[k] = float(aw.C @ xi)
            yc = ym - yaw[k]
            vc, S = (lin_out if settling else out)(xk, yc)
            v = np.array(vc, float)
            if aw is not None:
                vc = v.copy()
                vaw = -(aw.F @ xi)
                v = v + vaw
            ua = plant.actuator_inputs(x, v) if bmap is not None else v.copy()
            extra = 0.0
            if abs(ua[1]) > u_max and not settling:
                lim = math.copysign(u_max, ua[1])
                if d_pzt != 0.0 and aw is None:
                    v[1] += (lim - ua[1]) / d_pzt
                else:
                    extra = lim - ua[1]
                ua[1] = lim
                clipped[k] = True
            if S is not None and phi is not None:
                outside[k] = bool(np.any(np.abs(S) > phi))
            x = A @ x + B @ v + Bb[:, 0] * d_in[k] + Bb[:, 1] * extra
            xk = (lin_upd if settling else upd)(xk, yc, v if aw is None else vc)
            if aw is not None:
                xi = aw.A @ xi + aw.B @ vaw + aw.Bu * extra
            pes[k], pzt[k], dem[k], uu[k] = ym, ye, yp, ua
            stop[k] = st is not None and not settling and end_stop and abs(yp) > st
            if not math.isfinite(ym):
                law = "the linear law" if linear else "the full law"
                raise SimulationError(f"{name}: the stroke-limited run diverged at step {k - tr} of the scored run "
                                      f"({law} with the stroke and command limits): the loop does not recover from "
                                      "them")
    sl = slice(tr, total)
    pitch = setup.track_pitch
    three = 3.0 * float(np.std(pes[sl]))
    lim = stop[sl] | clipped[sl]
    return DualSimulation(
        name, n, three, None if pitch is None else 100.0 * three / pitch, 3.0 * float(np.std(pzt[sl])), st,
        float(np.mean(lim)), float(np.mean(clipped[sl])), None if st is None else float(np.max(np.abs(dem[sl])) / st),
        float(np.max(np.abs(pzt[sl]))), None if phi is None else float(np.mean(outside[sl])),
        pes[sl], pzt[sl], dem[sl], uu[sl], None if aw is None else yaw[sl])
