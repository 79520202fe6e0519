"""The auto-rho criterion, computed once per plant and cheaply per rho.

The criterion of a qLTR design at ``rho`` is the largest relative recovery
error ``sigma_max(E_o) / sigma_max(C Phi H)`` at the grid frequencies up to
the target crossover (eq. 4.7; the figure
``max_relative_error_db_below_crossover`` of
:func:`dvsc.analysis.recovery.recovery_error`), with
``E_o = (I + C Phi H)(I + M_o)^{-1} M_o`` (eq. 3.26) and
``M_o = C (zI - A + B F)^{-1} H`` (eq. 3.27).

Only ``F`` depends on rho. :class:`RecoveryCriterion` therefore computes
once per plant, on the frequencies below the crossover only: the target
loop ``T = C Phi H`` and the resolvent products ``X = Phi B`` and
``Y = Phi H`` (``Phi = (zI - A)^{-1}``; one balanced delta-form Hessenberg
reduction of ``A`` for all frequencies, :func:`dvsc.lti.freqresp.freqresp`).
Per rho, by the Sherman-Morrison-Woodbury identity
``(zI - A + BF)^{-1} = Phi - Phi B (I + F Phi B)^{-1} F Phi``,

    M_o = T - (C X) (I + F X)^{-1} (F Y),

which costs O(n) per frequency instead of a reduction of ``A - B F`` and
O(n^2) solves (and the compensator loop, the direct ``E_o``, the modal
residues that :func:`recovery_error` also computes). The subtraction can
cancel when ``F`` is large; a first-order bound of its rounding error is
computed at every frequency and, where it exceeds :data:`REUSE_REL_ERR` of
``|M_o|``, that rho is evaluated directly (reduction of ``A - B F``), so
the figure never depends on which path computed it by more than that.

The design at each rho is :func:`dvsc.design.lqr_hyperplane` with
``Qd = rho C'C`` (``C'C`` formed once), warm-started from the nearest rho
already designed: ``start=`` (that design: its dual multiplier and Riccati
solution) where :func:`dvsc.design.lqr_hyperplane` takes it, else ``X0=``
(its Riccati solution; measured with :func:`dvsc.lti.dlqr` on the 32-state
benchmark plant: 31 ms instead of 65 ms per solve, same gain). A warm start
never decides whether a design exists: a failure is retried cold.
"""

from __future__ import annotations

import inspect
import math
from dataclasses import dataclass
from typing import Any

import numpy as np

from .. import design as D
from .._tol import EPS
from .._validate import as_positive
from ..analysis.frequency import target_loop
from ..analysis.recovery import recovery_error
from ..errors import DvscError, InputError
from ..lti.freqresp import freqresp, singular_values
from .plant import SampledPlant
from .target import TargetDesign

__all__ = ["RecoveryCriterion", "Evaluation", "direct_criterion", "REUSE_REL_ERR"]

#: Largest accepted rounding-error bound of the criterion computed with the reused M_o, relative to the
#: criterion (else M_o is evaluated directly). 1e-6 is 9e-6 dB, far below any tolerance a user sets; the
#: low-frequency cancellation of a plant with integrators (|T| / |M_o| ~ 1e7) needs more than 1e-8.
REUSE_REL_ERR = 1e-6
#: Multiple of eps in the rounding bound of a dot product / subtraction (n-term sums are bounded by n eps;
#: the factor leaves room for the conditioning of the small (I + F X) solve).
ROUNDING_ULPS = 4.0


@dataclass(frozen=True)
class Evaluation:
    """The criterion at one rho: ``error_db`` and the design it was computed for.

    Attributes
    ----------
    rho : float
    error_db : float
        Max relative recovery error below the target crossover (dB).
    design : HyperplaneDesign
    direct : bool
        Whether ``M_o`` was evaluated directly (the reused form was not accurate enough).

    Examples
    --------
    >>> Evaluation(1e4, -18.0, None).direct
    False
    """

    rho: float
    error_db: float
    design: Any
    direct: bool = False


def _db(x: float) -> float:
    return 20.0 * math.log10(x) if x > 0 else -math.inf


def _max_db(rel: np.ndarray) -> float:
    if rel.size == 0 or not np.any(np.isfinite(rel)):
        return math.nan
    return _db(float(np.nanmax(rel)))


def _warm_start_keyword() -> str | None:
    """``"start"`` (a neighbouring design) or ``"X0"`` (a Riccati solution), whichever lqr_hyperplane takes."""
    try:
        params = inspect.signature(D.lqr_hyperplane).parameters
    except (TypeError, ValueError):  # a compiled or wrapped function without a signature
        return None
    return next((k for k in ("start", "X0") if k in params), None)


class RecoveryCriterion:
    """``rho -> Evaluation``: the auto-rho criterion with the rho-independent work done once.

    Parameters
    ----------
    plant : SampledPlant
    target : TargetDesign
    alpha : float
    omega : array_like, optional
        Analysis grid (default ``target.omega``).
    lqr_method, metric : str
        As :func:`dvsc.design.lqr_hyperplane`.
    R : float
        LQR input weight.

    Attributes
    ----------
    omega_below : ndarray
        The grid frequencies at or below the target crossover (where the criterion is taken).
    designs : int
        Designs computed so far.
    direct_evaluations : int
        Rhos whose ``M_o`` had to be evaluated directly.

    Raises
    ------
    InputError
        The target loop has no crossover on the grid (the criterion is undefined).

    Examples
    --------
    >>> from dvsc.pipeline.plant import model_plant
    >>> from dvsc.pipeline.target import design_target, frequency_grid
    >>> p = model_plant("disk-drive", ts=40e-6)
    >>> t = design_target(p, G=[0.05, 0, 0, 0], Q=[1, 0, 0, 0], omega=frequency_grid(p.ts, w_min=10, w_max=1e6, points=700))
    >>> crit = RecoveryCriterion(p, t, -0.92)
    >>> round(crit(1e14).error_db, 2)
    -18.87
    """

    def __init__(self, plant: SampledPlant, target: TargetDesign, alpha: float, *, omega: Any = None,
                 lqr_method: str = "constrained", metric: str = "reachability", R: float = 1.0) -> None:
        w = target.omega if omega is None else np.asarray(omega, float)
        if w is None:
            raise InputError("omega is required: the target design carries no grid")
        A, B, C, H = plant.A, plant.B, plant.C, target.H
        same = target.loop is not None and target.omega is not None and np.array_equal(w, target.omega)
        loop = target.loop if same else target_loop(A, C, H, w, dt=plant.ts)
        if loop.crossover is None:
            raise InputError("the target loop does not cross 0 dB on the grid, so the recovery criterion "
                             "(error below the target crossover) is undefined; widen omega")
        below = w <= loop.crossover
        self.plant, self.target, self.alpha = plant, target, float(alpha)
        self.lqr_method, self.metric, self.R = lqr_method, metric, as_positive(R, "R")
        self.omega_below = w[below]
        self._T = loop.loop[below]
        self._sigma_T = loop.sigma_loop[below, 0]
        m = B.shape[1]
        XY = freqresp(A, np.hstack([B, H]), np.eye(plant.n), None, self.omega_below, dt=plant.ts)
        self._X, self._Y = XY[:, :, :m], XY[:, :, m:]
        self._CX = C @ self._X
        self._absX, self._absY = np.abs(self._X), np.abs(self._Y)
        self._CtC = C.T @ C
        self._warm = _warm_start_keyword()
        self._solved: dict[float, Any] = {}
        self.designs = 0
        self.direct_evaluations = 0

    def design(self, rho: float) -> Any:
        """The qLTR hyperplane ``Qd = rho C'C`` (warm-started where supported); raises what the design raises."""
        rho = as_positive(rho, "rho")
        kw: dict[str, Any] = {}
        if self._warm and self._solved:
            near = min(self._solved, key=lambda r: abs(math.log(r / rho)))
            # "start": the design (its multiplier and P); "X0": its P, measured as good a start as P * (rho / near)
            kw[self._warm] = self._solved[near] if self._warm == "start" else self._solved[near].P
        args = (self.plant.A, self.plant.B, rho * self._CtC, self.alpha)
        opts = {"R": self.R, "method": self.lqr_method, "metric": self.metric}
        try:
            d = D.lqr_hyperplane(*args, **opts, **kw)
        except (DvscError, np.linalg.LinAlgError):
            if not kw:
                raise
            d = D.lqr_hyperplane(*args, **opts)  # a warm start never decides whether a design exists
        self.designs += 1
        self._solved[rho] = d
        return d

    def _reused_M(self, F: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """``M_o`` by the identity and a first-order bound of its rounding error relative to ``|M_o|``."""
        a = F @ self._X  # (nw, m, m)
        b = F @ self._Y  # (nw, m, p)
        eye = np.eye(a.shape[-1])
        with np.errstate(all="ignore"):
            corr = self._CX @ np.linalg.solve(eye + a, b)
            M = self._T - corr
            # rounding of the dot products F X, F Y (relative), carried by the correction, plus the subtraction
            aF = np.abs(F)
            ea = np.max(aF @ self._absX, axis=(-2, -1)) / np.min(np.abs(eye + a), axis=(-2, -1))
            eb = np.max(aF @ self._absY, axis=(-2, -1)) / np.maximum(np.max(np.abs(b), axis=(-2, -1)), EPS)
            size = lambda x: np.max(np.abs(x), axis=(-2, -1))  # noqa: E731
            bound = ROUNDING_ULPS * EPS * ((ea + eb) * size(corr) + size(self._T)) / size(M)
        return M, bound

    def _direct_M(self, F: np.ndarray) -> np.ndarray:
        p = self.plant
        return freqresp(p.A - p.B @ F, self.target.H, p.C, None, self.omega_below, dt=p.ts)

    def _rel(self, M: np.ndarray) -> np.ndarray:
        eye = np.eye(M.shape[-1])
        with np.errstate(all="ignore"):
            E = (eye + self._T) @ np.linalg.solve(eye + M, M)
            return singular_values(E)[:, 0] / self._sigma_T

    def error_db(self, F: Any) -> tuple[float, bool]:
        """The criterion (dB) for a feedback ``F`` and whether ``M_o`` was evaluated directly.

        The reused ``M_o`` is kept when its rounding bound, weighted by each
        frequency's share of the maximum, stays below :data:`REUSE_REL_ERR`
        (the criterion is then exact to that relative accuracy).
        """
        F = np.atleast_2d(np.asarray(F, float))
        M, bound = self._reused_M(F)
        rel = self._rel(M)
        with np.errstate(all="ignore"):
            top = np.nanmax(rel) if np.any(np.isfinite(rel)) else np.nan
            ok = bool(np.isfinite(top) and np.all(np.nan_to_num(rel * bound, nan=np.inf) <= REUSE_REL_ERR * top))
        if not ok:
            rel = self._rel(self._direct_M(F))
            self.direct_evaluations += 1
        return _max_db(rel), not ok

    def __call__(self, rho: float) -> Evaluation:
        d = self.design(rho)
        err, direct = self.error_db(d.F)
        return Evaluation(float(rho), err, d, direct)


def direct_criterion(plant: SampledPlant, target: TargetDesign, alpha: float, *, omega: Any = None,
                     lqr_method: str = "constrained", metric: str = "reachability", R: float = 1.0):
    """The naive criterion: a full qLTR design and :func:`recovery_error` per rho (the reference path).

    Parameters
    ----------
    plant, target, alpha, omega, lqr_method, metric, R
        As :class:`RecoveryCriterion`.

    Returns
    -------
    callable
        ``rho -> Evaluation``.

    Raises
    ------
    DvscError
        The returned callable raises what the design or the recovery analysis raises.

    Examples
    --------
    >>> from dvsc.pipeline.plant import model_plant
    >>> from dvsc.pipeline.target import design_target, frequency_grid
    >>> p = model_plant("disk-drive", ts=40e-6)
    >>> t = design_target(p, G=[0.05, 0, 0, 0], Q=[1, 0, 0, 0], omega=frequency_grid(p.ts, w_min=10, w_max=1e6, points=700))
    >>> round(direct_criterion(p, t, -0.92)(1e14).error_db, 2)
    -18.87
    """
    w = target.omega if omega is None else np.asarray(omega, float)

    def evaluate(rho: float) -> Evaluation:
        q = D.qltr_hyperplanes(plant.A, plant.B, plant.C, target.H, alpha, [rho], method=lqr_method, R=R,
                               metric=metric)
        d = q.designs[0]
        rec = recovery_error(plant.A, plant.B, plant.C, np.atleast_2d(d.F), target.H, w, dt=plant.ts,
                             on_defective="skip")
        return Evaluation(float(rho), float(rec.max_relative_error_db_below_crossover), d, True)

    return evaluate
