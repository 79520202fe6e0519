"""DVSC parameters, sliding hyperplanes and their loops inside the boundary layer.

Steps 2-4 of the thesis's design procedure (Section 4.5):

* :func:`dvsc_parameters`: all six DVSC quantities from any three
  (eqs. 2.42-2.47, :func:`dvsc.design.solve_constraints`);
* :func:`design_hyperplanes`: qLTR (``Qd = rho C'C``, Conjecture 4.1), LQR
  with preset ``alpha`` (Section 2.4) or pole placement (Section 2.5);
* :func:`analyse_hyperplane`: inside the boundary layer the DVSC law is the
  linear feedback ``u = -F x_hat`` (eq. 4.2), so the loop is the prediction
  compensator ``K(z) = F (zI - A + BF + HC)^{-1} H`` (eq. 4.8) around the
  plant: its recovery error (eqs. 4.7-4.20), margins and peak sensitivity.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Any, ClassVar

import control
import numpy as np

from .. import design as D
from .._result import Result
from .._validate import as_scalar, reject_text
from ..analysis.margins import margins
from ..analysis.recovery import RecoveryResult, recovery_error
from ..errors import DvscError, InputError
from .plant import SampledPlant
from .target import TargetDesign

__all__ = [
    "dvsc_parameters",
    "design_hyperplanes",
    "compensator_system",
    "HyperplaneAnalysis",
    "analyse_hyperplane",
    "margin_figures",
    "HYPERPLANE_METHODS",
]

#: The hyperplane methods of :func:`design_hyperplanes`.
HYPERPLANE_METHODS = ("qltr", "lqr", "placement")


def dvsc_parameters(**three: float) -> D.DvscParameters:
    """All six DVSC quantities (alpha, dt, phi, K, gamma, epsilon) from any three (eqs. 2.42-2.47).

    Parameters
    ----------
    **three : float
        Exactly three of ``alpha, dt, phi, K, gamma, epsilon``.

    Returns
    -------
    DvscParameters

    Raises
    ------
    InputError
        Not three, an unknown name, or a triple that does not determine the rest.
    InfeasibleError
        A value violating an inequality (the message names it).

    Examples
    --------
    >>> p = dvsc_parameters(alpha=-0.92, dt=40e-6, phi=40e-6)
    >>> round(p.gamma, 12), round(p.epsilon, 12)
    (3.2e-06, 0.92)
    """
    known = ("alpha", "dt", "phi", "K", "gamma", "epsilon")
    bad = sorted(set(three) - set(known))
    if bad:
        raise InputError(f"unknown DVSC quantity {', '.join(bad)}; give three of {', '.join(known)}")
    return D.solve_constraints(**three)


def _square(x: Any, n: int, name: str) -> np.ndarray:
    reject_text(x, name, "a matrix")
    M = np.array(x, float)
    M = M * np.eye(n) if M.ndim == 0 else (np.diag(M) if M.ndim == 1 else M)
    if M.shape != (n, n):
        raise InputError(f"{name} must be a scalar, a diagonal list of {n} or an {n}x{n} matrix; got shape {M.shape}")
    return M


def _placement_poles(plant: SampledPlant, poles: Any, alpha: float, domain: str) -> np.ndarray:
    if domain not in ("z", "s"):
        raise InputError(f"domain must be 'z' or 's'; got {domain!r}")
    reject_text(poles, "poles", "a list of poles")
    ps = [complex(p) for p in np.atleast_1d(np.asarray(poles, complex))]
    if domain == "s":
        ps = [complex(np.exp(p * plant.ts)) for p in ps]
    if len(ps) == plant.n - 1:
        ps.append(complex(alpha))
    if len(ps) != plant.n:
        raise InputError(f"poles has {len(ps)} entries; give {plant.n - 1} (alpha is added) or {plant.n}")
    return np.array([p.real if p.imag == 0 else p for p in ps])


def design_hyperplanes(plant: SampledPlant, H: Any, alpha: float, *, method: str = "qltr", rhos: Any = None,
                       Qd: Any = None, poles: Any = None, domain: str = "z", R: float = 1.0,
                       lqr_method: str = "constrained", metric: str = "reachability") -> tuple[Any, ...]:
    """Sliding hyperplanes of ``plant`` for one ``alpha``: one per rho (qLTR), else one.

    Parameters
    ----------
    plant : SampledPlant
    H : (n, p) array_like
        Target filter gain (kept by the qLTR designs for the recovery analysis).
    alpha : float
        Preset real eigenvalue of the sliding dynamics.
    method : {"qltr", "lqr", "placement"}
    rhos : sequence of float
        qLTR weights ``Qd = rho C'C`` (``method="qltr"``).
    Qd : scalar, diagonal list or (n, n) array_like
        LQR state weight (``method="lqr"``).
    poles : sequence of complex
        Placement poles, ``n - 1`` (alpha added) or ``n`` (``method="placement"``).
    domain : {"z", "s"}
        Whether ``poles`` are discrete or continuous (``exp(s ts)``).
    R : float
        LQR input weight.
    lqr_method, metric : str
        As :func:`dvsc.design.lqr_hyperplane`.

    Returns
    -------
    tuple of HyperplaneDesign or PlacementHyperplane

    Raises
    ------
    InputError
        Unknown ``method`` or the argument it needs missing.
    DvscError
        Whatever the design raises (infeasible weight, Riccati failure ...).

    Examples
    --------
    >>> from dvsc.pipeline.plant import model_plant
    >>> from dvsc.pipeline.target import design_target
    >>> p = model_plant("disk-drive", ts=40e-6)
    >>> t = design_target(p, G=[0.05, 0, 0, 0], Q=[1, 0, 0, 0])
    >>> (d,) = design_hyperplanes(p, t.H, -0.92, rhos=[1e14])
    >>> round(float(d.F[0, 0]), 4)
    244.1448
    """
    A, B, C = plant.A, plant.B, plant.C
    a = as_scalar(alpha, "alpha")
    if method == "qltr":
        if rhos is None:
            raise InputError("rhos (the qLTR weights, Qd = rho C'C) is required with method='qltr'")
        q = D.qltr_hyperplanes(A, B, C, H, a, list(np.atleast_1d(rhos)), method=lqr_method, R=R, metric=metric)
        return tuple(q.designs)
    if method == "lqr":
        if Qd is None:
            raise InputError("Qd (the LQR state weight) is required with method='lqr'")
        return (D.lqr_hyperplane(A, B, _square(Qd, plant.n, "Qd"), a, R=R, method=lqr_method, metric=metric),)
    if method == "placement":
        if poles is None:
            raise InputError("poles is required with method='placement'")
        return (D.placement_hyperplane(A, B, _placement_poles(plant, poles, a, domain), a),)
    raise InputError(f"method must be one of {', '.join(HYPERPLANE_METHODS)}; got {method!r}")


def compensator_system(plant: SampledPlant, F: Any, H: Any) -> control.StateSpace:
    """The prediction compensator ``K(z) = F (zI - A + BF + HC)^{-1} H`` (eq. 4.8), ``u = -K y``.

    Parameters
    ----------
    plant : SampledPlant
    F : (1, n) array_like
        Equivalent linear feedback inside the boundary layer (eq. 4.2).
    H : (n, p) array_like
        Observer (target filter) gain.

    Returns
    -------
    control.StateSpace

    Raises
    ------
    ValueError
        ``F`` or ``H`` whose shapes do not fit the plant.

    Examples
    --------
    >>> from dvsc.pipeline.plant import discrete_plant
    >>> p = discrete_plant([[1.0]], [[1.0]], [[1.0]], ts=0.1)
    >>> compensator_system(p, [[0.5]], [[0.5]]).A.tolist()
    [[0.0]]
    """
    F = np.atleast_2d(np.asarray(F, float))
    H = np.atleast_2d(np.asarray(H, float))
    A, B, C = plant.A, plant.B, plant.C
    return control.StateSpace(A - B @ F - H @ C, H, F, np.zeros((F.shape[0], C.shape[0])), plant.ts)


def _grid_for_margins(omega: np.ndarray, ts: float) -> np.ndarray:
    nyq = math.pi / ts
    return np.unique(np.concatenate([omega[omega < nyq], [nyq]]))


def margin_figures(L: control.StateSpace, omega: np.ndarray | None = None) -> dict[str, Any]:
    """Gain margin (dB), phase margin (deg), peak sensitivity (absolute) of a discrete SISO loop.

    Searched on the analysis grid (up to Nyquist) and refined to full
    precision by :func:`dvsc.analysis.margins.margins`. A margin that does
    not exist (no crossing, or an unstable loop) is ``None`` and
    ``margin_note`` says why.

    Parameters
    ----------
    L : control.StateSpace
        The loop (discrete).
    omega : ndarray, optional
        Search grid (rad/s).

    Returns
    -------
    dict
        ``gain_margin_db``, ``phase_margin_deg``, ``peak_sensitivity``,
        ``margins`` (the Margins object or None), ``margin_note``.

    Raises
    ------
    Nothing
        A failure of the margin computation is reported in ``margin_note``.

    Examples
    --------
    >>> import control
    >>> f = margin_figures(control.ss([[1.0]], [[1.0]], [[0.5]], [[0.0]], 0.1))
    >>> round(f["phase_margin_deg"], 1), f["margin_note"]
    (75.5, None)
    """
    try:
        m = margins(L) if omega is None else margins(L, omega=_grid_for_margins(omega, float(L.dt)))
    except (DvscError, ValueError, np.linalg.LinAlgError) as exc:
        return {"gain_margin_db": None, "phase_margin_deg": None, "peak_sensitivity": None, "margins": None,
                "margin_note": f"margins could not be computed: {exc}"}
    note = getattr(m, "unstable_reason", None)
    out: dict[str, Any] = {"margins": m, "margin_note": note}
    for key, attr in (("gain_margin_db", "gm_db"), ("phase_margin_deg", "pm"), ("peak_sensitivity", "peak_sensitivity")):
        v = getattr(m, attr, None)
        out[key] = None if v is None or math.isnan(float(v)) else float(v)
    return out


@dataclass(frozen=True, repr=False)
class HyperplaneAnalysis(Result):
    """One hyperplane and its loops inside the boundary layer.

    Attributes
    ----------
    rho : float or None
        The qLTR weight (None for lqr / placement).
    F, G : ndarray
        Equivalent linear feedback (eq. 4.2) and sliding row.
    Q : ndarray or None
        LQR weight used.
    closed_loop_poles, sliding_poles : ndarray
        ``eig(A - B F)`` and ``eig(A_eq)`` (eq. 2.37).
    riccati_residual, alpha_error, structure_error : float or None
        The design's own checks.
    GB : float
    recovery : RecoveryResult
        Loops and recovery error (not in ``to_dict``; its summary is).
    recovery_error_db : float or None
        Max relative recovery error below the target crossover (dB; the auto-rho criterion);
        None when the target loop does not cross 0 dB on the grid.
    error_db_below_crossover : float or None
        Max absolute recovery error below the target crossover (dB).
    crossover : float or None
        Compensator loop crossover (rad/s).
    gain_margin_db, phase_margin_deg, peak_sensitivity : float or None
        Of the loop broken at the plant output (None with ``margin_note``).
    margins : Margins or None
    eigvec_condition : float or None
    closed_loop_stable : bool
        Plant + prediction observer + ``u = -F x_hat`` stable.
    design : object
        The design object (not in ``to_dict``).

    Examples
    --------
    >>> from dvsc.pipeline.plant import plant_from_modes
    >>> from dvsc.pipeline.target import design_target
    >>> p = plant_from_modes([(1.0, 0.0, 0.0)], ts=1e-3)
    >>> t = design_target(p, G="input", Q=1e4)
    >>> a = analyse_hyperplane(p, t, design_hyperplanes(p, t.H, -0.5, rhos=[1e2])[0], -0.5, rho=1e2)
    >>> a.closed_loop_stable, a.peak_sensitivity_db is not None
    (True, True)
    """

    _plot_kind: ClassVar[str] = "hyperplane_analysis"

    rho: float | None
    F: np.ndarray
    G: np.ndarray
    Q: np.ndarray | None
    closed_loop_poles: np.ndarray
    sliding_poles: np.ndarray
    riccati_residual: float | None
    alpha_error: float | None
    structure_error: float | None
    GB: float
    recovery: RecoveryResult = field(repr=False, metadata={"json": False})
    recovery_error_db: float | None
    error_db_below_crossover: float | None
    crossover: float | None
    gain_margin_db: float | None
    phase_margin_deg: float | None
    peak_sensitivity: float | None
    margin_note: str | None
    margins: Any = field(repr=False)
    eigvec_condition: float | None
    closed_loop_stable: bool
    design: Any = field(repr=False, metadata={"json": False})

    @property
    def peak_sensitivity_db(self) -> float | None:
        """``20 log10 max|S|`` (None when unknown)."""
        ps = self.peak_sensitivity
        return None if ps is None or ps <= 0 else 20 * math.log10(ps)

    def summary(self) -> dict[str, Any]:
        """The scalar figures and gains (JSON-ready), without the frequency responses."""
        d = self.to_dict()
        d.pop("margins", None)
        d["peak_sensitivity_db"] = self.peak_sensitivity_db
        return d

    def to_dict(self) -> dict[str, Any]:
        d = super().to_dict()
        d["peak_sensitivity_db"] = self.peak_sensitivity_db
        d["recovery"] = self.recovery.summary()
        return d


def _finite(x: Any) -> float | None:
    """A figure, or None where it does not exist (no grid point below the target crossover): never NaN."""
    return None if x is None or not math.isfinite(float(x)) else float(x)


def _inside_layer_stable(plant: SampledPlant, F: np.ndarray, H: np.ndarray) -> bool:
    A, B, C = plant.A, plant.B, plant.C
    Acl = np.block([[A, -B @ F], [H @ C, A - B @ F - H @ C]])
    return bool(np.max(np.abs(np.linalg.eigvals(Acl))) < 1.0)


def analyse_hyperplane(plant: SampledPlant, target: TargetDesign, design: Any, alpha: float, omega: Any = None,
                       *, rho: float | None = None) -> HyperplaneAnalysis:
    """Loops, recovery error and margins of one hyperplane design (inside the boundary layer).

    Parameters
    ----------
    plant : SampledPlant
    target : TargetDesign
    design : HyperplaneDesign or PlacementHyperplane
        Anything with ``F`` and ``G``.
    alpha : float
    omega : array_like, optional
        Analysis grid (default ``target.omega``).
    rho : float, optional
        The qLTR weight, recorded.

    Returns
    -------
    HyperplaneAnalysis

    Raises
    ------
    InputError
        No grid, or a design without ``F`` / ``G``.

    Examples
    --------
    >>> from dvsc.pipeline.plant import model_plant
    >>> from dvsc.pipeline.target import design_target, frequency_grid
    >>> p = model_plant("disk-drive", ts=40e-6)
    >>> t = design_target(p, G=[0.05, 0, 0, 0], Q=[1, 0, 0, 0], omega=frequency_grid(p.ts, w_min=10, w_max=1e6, points=700))
    >>> (d,) = design_hyperplanes(p, t.H, -0.92, rhos=[1e14])
    >>> a = analyse_hyperplane(p, t, d, -0.92, rho=1e14)
    >>> round(a.crossover, 2), round(a.recovery_error_db, 2), round(a.gain_margin_db, 1), round(a.phase_margin_deg, 1)
    (1119.55, -18.87, 23.4, 84.3)
    """
    w = target.omega if omega is None else np.asarray(omega, float)
    if w is None:
        raise InputError("omega is required: the target design carries no grid")
    if not (hasattr(design, "F") and hasattr(design, "G")):
        raise InputError(f"design must have F and G (a hyperplane design); got {type(design).__name__}")
    A, B = plant.A, plant.B
    G = np.atleast_2d(np.asarray(design.G, float))
    F = np.atleast_2d(np.asarray(design.F, float))
    H = target.H
    rec = recovery_error(A, B, plant.C, F, H, w, dt=plant.ts, on_defective="skip")
    mf = margin_figures(plant.statespace() * compensator_system(plant, F, H), w)
    if mf["peak_sensitivity"] is None:
        mf["peak_sensitivity"] = float(rec.compensator.peak_sensitivity)
    return HyperplaneAnalysis(
        rho=rho, F=F, G=G, Q=getattr(design, "Q", None), closed_loop_poles=np.linalg.eigvals(A - B @ F),
        sliding_poles=np.linalg.eigvals(D.sliding_matrix(A, B, G, alpha)),
        riccati_residual=getattr(design, "riccati_residual", None), alpha_error=getattr(design, "alpha_error", None),
        structure_error=getattr(design, "structure_error", None), GB=float((G @ B).item()), recovery=rec,
        recovery_error_db=_finite(rec.max_relative_error_db_below_crossover),
        error_db_below_crossover=_finite(rec.max_error_db_below_crossover), crossover=rec.compensator_crossover,
        eigvec_condition=None if rec.residues is None else float(rec.residues.eigvec_condition),
        closed_loop_stable=_inside_layer_stable(plant, F, H), design=design, **mf,
    )
