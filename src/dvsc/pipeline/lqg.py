"""The plain LQG controller of the same plant and noise: the linear optimum without the sliding structure.

A DVSC design is an observer-based state feedback ``u = -F x_hat`` whose
gain has the sliding structure ``F = G (A - alpha I) / (G B)`` (eq. 4.2:
one closed-loop pole fixed at ``alpha``, ``G`` from the qLTR weight) and
whose observer is the target filter. The LQG controller drops the structure:

* the **Kalman filter** of the plant augmented with the random disturbances'
  discrete shaping models (:meth:`dvsc.models.disturbances.FilteredNoise.discrete`:
  force noise through the plant input, NRRO / flutter and coloured sensor
  noise at the output; white ones enter as process or measurement noise of
  their variance; PSD tables as white noise of their variance; RRO, being
  deterministic, is left out, as in
  :func:`~dvsc.design.implemented.kalman_weights`);
* the **LQR gain** on the augmented state for the cost
  ``sum rho e^2 + u^2`` with ``e = C x + d_out`` (plus coloured sensor noise
  when the scored output is the measured ``"pes"``), so the controller also
  acts on the estimated runout; ``rho = rho_rel / g^2`` relative to the
  plant's gain (:mod:`dvsc.pipeline.rules_scale`: units invariant).

Forms: ``"prediction"`` (``x_hat(k+1)`` from ``y(k)``, the information the
DVSC prediction observer uses) or ``"current"`` (``x_bar(k) = x_hat(k) + M
(y(k) - C x_hat(k))`` used at once, as the current estimator of eq. 3.23).
The controller maps ``e = r - y_m`` to ``u`` (the baseline convention of
:func:`dvsc.analysis.servo.servo_loop`). Cross-correlation between process
and measurement noise (a shaping filter with direct feedthrough) is ignored
(it is zero for every exactly sampled strictly proper filter and white noise).
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass, field
from typing import Any, ClassVar

import numpy as np

from .._format import num
from .._result import Result
from .._validate import as_positive
from ..design.baseline import baseline_controller
from ..errors import InputError
from ..lti import dlqe, dlqr
from ..models.disturbances import as_disturbances
from .optimize_eval import ControllerScore, LoopEvaluator
from .plant import SampledPlant
from .rules_scale import absolute_rho, balance

__all__ = ["LqgController", "lqg_controller", "LqgSearch", "lqg_search", "LQG_FORMS"]

LQG_FORMS = ("prediction", "current")


@dataclass(frozen=True, repr=False)
class LqgController(Result):
    """The LQG controller as a discrete system from ``e = r - y_m`` to ``u``.

    Attributes
    ----------
    A, B, C, D : ndarray
        The controller (SISO).
    ts : float
    K : ndarray
        LQR gain on the augmented state ``[x_s; noise states]`` (``x_s`` the balanced plant
        state of :func:`dvsc.pipeline.rules_scale.balance`).
    M, L : ndarray
        Kalman current-estimator and prediction gains (``L = A_z M``).
    form : str
    rho, rho_relative : float
    noise_states : int
        States of the disturbance models in the filter.
    q_scale : float
        Factor on the filter's process noise.
    left_out : tuple of str
        Disturbances the filter does not model (and why).
    name : str

    Examples
    --------
    >>> from dvsc.models.disturbances import force_noise, sensor_noise
    >>> from dvsc.pipeline.plant import plant_from_modes
    >>> p = plant_from_modes([(1.0, 0.0, 0.0)], ts=0.01)
    >>> c = lqg_controller(p, [force_noise(1.0), sensor_noise(1e-3)], rho_relative=1e4)
    >>> c.statespace.nstates, c.form
    (2, 'prediction')
    """

    A: np.ndarray
    B: np.ndarray
    C: np.ndarray
    D: np.ndarray
    ts: float
    K: np.ndarray
    M: np.ndarray
    L: np.ndarray
    form: str
    rho: float
    rho_relative: float
    noise_states: int
    q_scale: float = 1.0
    left_out: tuple = ()
    name: str = "LQG"

    @property
    def statespace(self) -> Any:
        """The controller as a discrete ``control.StateSpace`` (input ``e``, output ``u``)."""
        import control  # ~1.3 s to import: only when a system object is asked for

        return control.ss(self.A, self.B, self.C, self.D, self.ts, inputs=["e"], outputs=["u"], name=self.name)

    @property
    def controller(self) -> Any:
        """As a :class:`~dvsc.design.baseline.BaselineController` (what :func:`~dvsc.analysis.servo.servo_loop` takes)."""
        return baseline_controller(self.statespace, name=self.name)


def _augmented(plant: SampledPlant, disturbances: Any, output: str):
    """``(A_z, B_z, C_z, E, Gp, Rm, q, left_out)``: plant + noise states, error row, noise gains."""
    A, B, C = plant.A, plant.B, plant.C
    n, ts = plant.n, plant.ts
    blocks, left = [], []
    for d in as_disturbances(disturbances):
        if not d.random:
            left.append(f"{d.name} (deterministic harmonics)")
            continue
        if d.kind == "psd":
            m = (np.zeros((0, 0)), np.zeros((0, 1)), np.zeros((1, 0)), np.array([[np.sqrt(d.variance(ts))]]))
            left.append(f"{d.name} (PSD table: modelled as white noise of its variance)")
        else:
            nm = d.discrete(ts)
            m = (nm.A, nm.B, nm.C, nm.D)
        blocks.append((d.where, m))
    q = sum(m[0].shape[0] for _, m in blocks)
    r = sum(m[1].shape[1] for _, m in blocks)
    N = n + q
    Az, Gp = np.zeros((N, N)), np.zeros((N, r))
    Az[:n, :n] = A
    Cz, Em, Dmeas = np.zeros((1, N)), np.zeros((1, N)), np.zeros((1, r))
    Cz[0, :n], Em[0, :n] = C[0], C[0]
    i, j = n, 0
    for where, (Aw, Bw, Cw, Dw) in blocks:
        qi, ri = Aw.shape[0], Bw.shape[1]
        Az[i:i + qi, i:i + qi] = Aw
        Gp[i:i + qi, j:j + ri] = Bw
        if where == "input":
            Az[:n, i:i + qi] = B @ Cw
            Gp[:n, j:j + ri] = B @ Dw
        else:
            Cz[0, i:i + qi] = Cw[0]
            Dmeas[0, j:j + ri] = Dw[0]
            if where == "output" or output == "pes":
                Em[0, i:i + qi] = Cw[0]
        i, j = i + qi, j + ri
    Bz = np.zeros((N, 1))
    Bz[:n] = B
    return Az, Bz, Cz, Em, Gp, float((Dmeas @ Dmeas.T)[0, 0]), q, tuple(left)


def lqg_controller(plant: SampledPlant, disturbances: Any, *, rho_relative: float | None = None,
                   rho: float | None = None, form: str = "prediction", output: str = "pes",
                   q_scale: float = 1.0) -> LqgController:
    """The LQG controller of ``plant`` under ``disturbances`` (module docstring).

    Parameters
    ----------
    plant : SampledPlant
        SISO design model (input-delay state included).
    disturbances : disturbance models
    rho_relative : float, optional
        LQR weight relative to the plant's gain scale (give this or ``rho``).
    rho : float, optional
        Absolute weight of ``e^2`` (``R = 1``).
    form : {"prediction", "current"}
    output : {"pes", "off_track"}
        Whether coloured sensor noise is part of the weighted error.
    q_scale : float
        Factor on the filter's process noise (1: the true statistics; larger: a
        faster filter that trusts the measurement more, the same lever as the
        target weights of the DVSC search).

    Returns
    -------
    LqgController

    Raises
    ------
    InputError
        Both or neither of ``rho`` / ``rho_relative``, a bad form, no random
        input disturbance (no process noise) or no measurement noise.
    RiccatiError
        No stabilizing Riccati solution.

    Examples
    --------
    >>> from dvsc.models.disturbances import force_noise, sensor_noise
    >>> from dvsc.pipeline.plant import plant_from_modes
    >>> p = plant_from_modes([(1.0, 0.0, 0.0)], ts=0.01)
    >>> c = lqg_controller(p, [force_noise(1.0), sensor_noise(1e-3)], rho_relative=1e4, form="current")
    >>> bool(abs(c.D[0, 0]) > 0)  # the current form uses y(k) at once
    True
    """
    if (rho is None) == (rho_relative is None):
        raise InputError("give rho_relative= or rho=, not both or neither")
    if form not in LQG_FORMS:
        raise InputError(f"form must be one of {', '.join(LQG_FORMS)}; got {form!r}")
    bal = balance(plant)  # balanced state coordinates (rules_scale): the controller's I/O does not depend on them
    sc = bal.scales
    rho_abs = absolute_rho(rho_relative, sc) if rho is None else as_positive(rho, "rho")
    Az, Bz, Cz, Em, Gp, Rm, q, left = _augmented(bal.plant, disturbances, output)
    if not np.any(Gp):
        raise InputError("LQG: no random disturbance drives the plant or the noise states (no process noise)")
    if Rm <= 0:
        raise InputError("LQG: no white measurement noise (sensor noise or white output noise): R would be 0")
    est = dlqe(Az, Gp, Cz, as_positive(q_scale, "q_scale") * np.eye(Gp.shape[1]), np.array([[Rm]]))
    Mz = np.asarray(est.M, float).reshape(-1, 1)
    Lz = Az @ Mz
    K = np.asarray(dlqr(Az, Bz, rho_abs * (Em.T @ Em), np.eye(1)).K, float).reshape(1, -1)
    Acl = Az - Bz @ K
    if form == "prediction":
        Ac, By, Cc, Dy = Acl - Lz @ Cz, Lz, -K, np.zeros((1, 1))
    else:
        IMC = np.eye(Az.shape[0]) - Mz @ Cz
        Ac, By, Cc, Dy = Acl @ IMC, Acl @ Mz, -K @ IMC, -K @ Mz
    return LqgController(Ac, -By, Cc, -Dy, plant.ts, K, Mz, Lz, form, rho_abs, rho_abs / sc.rho_unit, q,
                         float(q_scale), left, f"LQG ({form})")


@dataclass(frozen=True, repr=False)
class LqgSearch(Result):
    """The LQG weight of least PES with the floors (one form).

    Attributes
    ----------
    form : str
    rhos : ndarray
        Relative weights tried.
    q_scales : ndarray
        Filter process-noise factors tried.
    criterion : ndarray
        Screened criterion, ``(len(q_scales), len(rhos))`` (output units; ``inf``: unstable or failed).
    feasible : ndarray of bool
        Screened floors verdict, same shape.
    best : LqgController or None
    score : ControllerScore or None
        The best design's exact score.
    unconstrained : float
        Least criterion over the grid without the floors (the linear optimum on it).
    message : str

    Examples
    --------
    >>> one = np.array([1.0])
    >>> LqgSearch("current", one, one, np.array([[0.1]]), np.array([[True]]), None, None, 0.1, "x").form
    'current'
    """

    _plot_kind: ClassVar[str | None] = None

    form: str
    rhos: np.ndarray
    q_scales: np.ndarray
    criterion: np.ndarray
    feasible: np.ndarray
    best: LqgController | None = field(repr=False)
    score: ControllerScore | None
    unconstrained: float
    message: str


def lqg_search(evaluator: LoopEvaluator, disturbances: Any, rhos: Sequence[float], *, form: str = "prediction",
               q_scales: Sequence[float] = (1.0,)) -> LqgSearch:
    """Least-PES LQG over relative weights ``rhos``, subject to the evaluator's floors (screened, then exact).

    Parameters
    ----------
    evaluator : LoopEvaluator
        Plants, criterion and floors (the same as the DVSC search's).
    disturbances : disturbance models
        For the filter (usually ``evaluator.disturbances``).
    rhos : sequence of float
        Relative LQR weights.
    form : {"prediction", "current"}
    q_scales : sequence of float
        Factors on the filter's process noise (each with every rho).

    Returns
    -------
    LqgSearch

    Raises
    ------
    InputError
        As :func:`lqg_controller`, or no weight.

    Examples
    --------
    >>> from dvsc.models.disturbances import force_noise, sensor_noise
    >>> from dvsc.pipeline.plant import plant_from_modes
    >>> from dvsc.pipeline.family import MarginFloors
    >>> p = plant_from_modes([(1.0, 0.0, 0.0)], ts=0.01)
    >>> d = [force_noise(1.0), sensor_noise(1e-3)]
    >>> s = lqg_search(LoopEvaluator(p, d, floors=MarginFloors(phase_margin_deg=30.0)), d, [1e2, 1e4])
    >>> s.best is not None and bool(s.score.feasible)
    True
    """
    rs = np.asarray([as_positive(r, "rho") for r in rhos], float)
    qs = np.asarray([as_positive(q, "q_scale") for q in q_scales], float)
    if rs.size == 0 or qs.size == 0:
        raise InputError("rhos and q_scales must hold at least one value each")
    out = evaluator.output
    grid = [(q, r) for q in qs for r in rs]
    crit, feas, ctrls = np.full(len(grid), np.inf), np.zeros(len(grid), bool), []
    for i, (q, r) in enumerate(grid):
        try:
            c = lqg_controller(evaluator.plant, disturbances, rho_relative=float(r), form=form, output=out,
                               q_scale=float(q))
        except (InputError, np.linalg.LinAlgError, ValueError):
            ctrls.append(None)
            continue
        ctrls.append(c)
        s = evaluator.combine(c.name, evaluator.members(c.controller, margins_how="screen", which=evaluator.covered))
        crit[i], feas[i] = s.criterion, s.feasible
    order = [i for i in np.argsort(crit) if feas[i] and ctrls[i] is not None]
    best = score = None
    for i in order:
        s = evaluator.score(ctrls[i].controller, ctrls[i].name, exact=True)
        if s.feasible:
            best, score = ctrls[i], s
            break
    unc = float(np.min(crit)) if crit.size else float("inf")
    if best is None:
        msg = f"LQG ({form}): no weight in {num(rs.min())}..{num(rs.max())} meets the floors"
    else:
        msg = (f"rho_rel = {num(best.rho_relative)}, filter noise x {num(best.q_scale)}; "  # type: ignore[union-attr]
               f"{score.summary()}")
    return LqgSearch(form, rs, qs, crit.reshape(qs.size, rs.size), feas.reshape(qs.size, rs.size), best, score,
                     unc, msg)
