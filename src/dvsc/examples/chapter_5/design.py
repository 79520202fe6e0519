"""Chapter 5, frequency domain: the qLTR hyperplane design of the disk drive (Sections 5.2-5.3, Appendix C).

The design goes through :mod:`dvsc.pipeline`, the same steps as the design
file ``examples/chapter5.toml`` (so the Chapter 5 design exists once):

1. :func:`~dvsc.pipeline.model_plant`: the disk-drive model (eqs. 5.1-5.10,
   ERRATA), ZOH at ``ts = 40e-6``;
2. :func:`~dvsc.pipeline.design_target`: listing C.2's
   ``dlqe(A, diag([.05 0 0 0]), C, diag([1 0 0 0]), 1)``, ``H = A M``;
3. :func:`~dvsc.pipeline.dvsc_parameters`: ``alpha = -0.92``, ``dt = phi = ts``
   (eq. 5.11);
4. :func:`~dvsc.pipeline.design_hyperplanes`: ``Qd = rho C'C`` for
   ``rho = 1e14, 1e16, 1e17`` (Conjecture 4.1);
5. :func:`~dvsc.pipeline.analyse_hyperplane`: the compensator loop ``G K``
   (loop broken at the plant output), recovery error (Theorem 4.1), margins.

On top of the pipeline: the residue check of eq. 5.12 with MATLAB's unit-norm
left eigenvectors, and Figure 5.2 (the symbolic model against Goh's).
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any, Sequence

import numpy as np
import scipy.linalg

from ..._result import Result
from ...design import DvscParameters
from ...models import GohParameters, disk_drive_transfer_function
from .._common import sigma_gap_db
from ...pipeline import (
    HyperplaneAnalysis,
    SampledPlant,
    TargetDesign,
    analyse_hyperplane,
    design_hyperplanes,
    design_target,
    dvsc_parameters,
    frequency_grid,
    margin_figures,
    model_plant,
)

__all__ = ["TS", "ALPHA", "RHOS", "TPI", "ResidueCheck", "Chapter5Design", "run_chapter_5_design",
           "bode_comparison", "recovery_numbers"]

#: Sampling time (s): the text and listing C.2 (Table 5.1's 50e-6 is a typo, ERRATA).
TS = 40e-6
#: The preset real eigenvalue (Section 5.2).
ALPHA = -0.92
#: The qLTR weights of Section 5.3.
RHOS = (1e14, 1e16, 1e17)
#: Tracks per inch.
TPI = 17500.0
#: Listing C.2's target noise model: dlqe(A, diag(G), C, diag(Q), R).
TARGET_NOISE = {"G": [0.05, 0.0, 0.0, 0.0], "Q": [1.0, 0.0, 0.0, 0.0], "R": 1.0}
#: Listing C.2's grid, logspace(1, 6, 700) rad/s.
GRID = {"w_min": 10.0, "w_max": 1e6, "points": 700}
#: Theorem 4.1's exact-recovery test: a mode vanishes when |C u_i| or |v_i* H| is below this (scale-free).
EXACT_RECOVERY_TOL = 1e-8
#: Figure 5.2: listing A.1's bode range (rad/s) and the band of the equivalence verdict (up to and past
#: the 9.88e3 rad/s resonance, a decade above the target crossover).
BODE_OMEGA = (2.0, 6.0, 600)
BODE_BAND = (1e2, 1e4)


@dataclass(frozen=True, repr=False)
class ResidueCheck(Result):
    """Eq. (5.12), evaluated honestly for one design.

    Parameters
    ----------
    rho
        The qLTR weight.
    eigenvalues
        Of ``A_eq = A - B F``.
    vH_unit, sum_unit
        ``v_i^* H`` with unit-norm left eigenvectors (MATLAB's ``eig``) and their sum.
    sum_unit_rel, max_unit_rel
        ``|sum| / |H|`` and ``max_i |v_i^* H| / |H|``.
    Cu_rel, vH_rel
        Scale-free sizes of ``C u_i`` and ``v_i^* H`` with ``U V^* = I``.
    residue_norms
        ``|C u_i v_i^* H|``.
    exact_recovery
        Theorem 4.1, condition 3, at :data:`EXACT_RECOVERY_TOL`.

    Examples
    --------
    >>> d = run_chapter_5_design(rhos=(1e14,), omega=np.logspace(1, 5, 40))
    >>> round(d.residue_checks[0].sum_unit_rel, 3)
    2.0
    """

    rho: float
    eigenvalues: np.ndarray
    vH_unit: np.ndarray
    sum_unit: complex
    sum_unit_rel: float
    max_unit_rel: float
    Cu_rel: np.ndarray
    vH_rel: np.ndarray
    residue_norms: np.ndarray
    exact_recovery: bool


def _residue_check(rho: float, A_eq: np.ndarray, H: np.ndarray, a: HyperplaneAnalysis) -> ResidueCheck:
    lam, W = scipy.linalg.eig(A_eq, left=True, right=False)
    W = W / np.linalg.norm(W, axis=0, keepdims=True)  # MATLAB: unit 2-norm columns, W' A = D W'
    vH = (np.conj(W).T @ H)[:, 0]
    nH = float(np.linalg.norm(H))
    s = complex(vH.sum())
    res = a.recovery.residues
    return ResidueCheck(rho=float(rho), eigenvalues=lam, vH_unit=vH, sum_unit=s, sum_unit_rel=abs(s) / nH,
                        max_unit_rel=float(np.abs(vH).max() / nH), Cu_rel=res.Cu_rel, vH_rel=res.vH_rel,
                        residue_norms=np.linalg.norm(res.residues, ord=2, axis=(1, 2)),
                        exact_recovery=res.exact_recovery(EXACT_RECOVERY_TOL))


def bode_comparison(omega=None) -> dict[str, Any]:
    """Figure 5.2: the symbolic drive model (eq. 5.2) against Goh's (eq. 2.51).

    Parameters
    ----------
    omega
        Frequencies (rad/s); listing A.1's ``logspace(2, 6, 600)`` by default.

    Returns
    -------
    dict
        ``omega``, the responses ``symbolic`` and ``goh``, and the largest
        magnitude (dB) and phase (deg) differences inside :data:`BODE_BAND`
        and over the whole grid.

    Raises
    ------
    InputError
        Never for the default grid (from the models for bad parameters).

    Examples
    --------
    >>> b = bode_comparison()
    >>> round(b["max_mag_diff_db_band"], 2), round(b["max_phase_diff_deg_band"], 1)
    (0.92, 5.7)
    """
    w = np.logspace(*BODE_OMEGA) if omega is None else np.asarray(omega, float)
    num, den = disk_drive_transfer_function()
    g = GohParameters()
    h_sym = np.polyval(num, 1j * w) / np.polyval(den, 1j * w)
    h_goh = np.polyval(np.asarray(g.num), 1j * w) / np.polyval(np.asarray(g.den), 1j * w)
    ratio = h_sym / h_goh
    band = (w >= BODE_BAND[0]) & (w <= BODE_BAND[1])
    mag = np.abs(20 * np.log10(np.abs(ratio)))
    ph = np.abs(np.degrees(np.angle(ratio)))
    return {"omega": w, "symbolic": h_sym, "goh": h_goh, "band": BODE_BAND,
            "max_mag_diff_db_band": float(mag[band].max()), "max_phase_diff_deg_band": float(ph[band].max()),
            "max_mag_diff_db_full": float(mag.max()), "max_phase_diff_deg_full": float(ph.max())}


@dataclass(frozen=True, repr=False)
class Chapter5Design(Result):
    """The Chapter 5 frequency-domain design (Figures 5.7 and 5.8).

    Parameters
    ----------
    plant
        The sampled drive (:class:`dvsc.pipeline.SampledPlant`).
    alpha, rhos
        Preset eigenvalue and qLTR weights.
    omega
        Analysis grid (rad/s).
    target
        :class:`dvsc.pipeline.TargetDesign` (its ``loop`` is Figure 5.7).
    target_margins
        Margins of the target loop (``margin_figures``).
    parameters
        :class:`dvsc.design.DvscParameters` (eq. 5.11).
    analyses
        One :class:`dvsc.pipeline.HyperplaneAnalysis` per rho (Figure 5.8).
    residue_checks
        Eq. 5.12 per rho.

    Examples
    --------
    >>> d = run_chapter_5_design(rhos=(1e14,), omega=np.logspace(1, 5, 40))
    >>> round(d.target.crossover, 2), d.plant.n
    (1219.26, 4)
    """

    plant: SampledPlant = field(metadata={"json": False})
    alpha: float
    rhos: tuple[float, ...]
    omega: np.ndarray = field(metadata={"json": False})
    target: TargetDesign = field(metadata={"json": False})
    target_margins: dict = field(metadata={"json": False})
    parameters: DvscParameters
    analyses: tuple[HyperplaneAnalysis, ...] = field(metadata={"json": False})
    residue_checks: tuple[ResidueCheck, ...] = field(metadata={"json": False})

    @property
    def ts(self) -> float:
        """Sampling time (s)."""
        return float(self.plant.ts)


def run_chapter_5_design(rhos: Sequence[float] = RHOS, alpha: float = ALPHA, *, omega: Any = None,
                         lqr_method: str = "constrained") -> Chapter5Design:
    """Run the Chapter 5 frequency-domain design (Sections 5.2-5.3) through :mod:`dvsc.pipeline`.

    Parameters
    ----------
    rhos
        qLTR weights ``Qd = rho C'C`` (Section 5.3: 1e14, 1e16, 1e17).
    alpha
        The preset real eigenvalue (-0.92, Section 5.2).
    omega
        Frequency grid (default listing C.2's ``logspace(1, 6, 700)``).
    lqr_method
        Passed to :func:`dvsc.pipeline.design_hyperplanes`.

    Returns
    -------
    Chapter5Design

    Raises
    ------
    DvscError
        Whatever a pipeline step raises (infeasible constraints, Riccati failure ...).

    Examples
    --------
    >>> d = run_chapter_5_design(rhos=(1e14,), omega=np.logspace(1, 5, 40))
    >>> a = d.analyses[0]
    >>> round(float(a.F[0, 0]), 4), round(d.parameters.gamma, 12)
    (244.1448, 3.2e-06)
    """
    plant = model_plant("disk-drive", ts=TS, tpi=TPI, output_unit="in")
    w = frequency_grid(plant.ts, **GRID) if omega is None else np.asarray(omega, dtype=float)
    target = design_target(plant, method="kalman", omega=w, **TARGET_NOISE)
    params = dvsc_parameters(alpha=alpha, dt=plant.ts, phi=plant.ts)
    rho_t = tuple(float(r) for r in rhos)
    designs = design_hyperplanes(plant, target.H, alpha, method="qltr", rhos=list(rho_t), lqr_method=lqr_method)
    analyses = tuple(analyse_hyperplane(plant, target, d, alpha, w, rho=rho) for rho, d in zip(rho_t, designs))
    checks = tuple(_residue_check(rho, plant.A - plant.B @ a.F, target.H, a) for rho, a in zip(rho_t, analyses))
    import control  # ~1 s to import; the design steps above already loaded it through dvsc.pipeline

    loop = control.ss(plant.A, target.H, plant.C, np.zeros((1, 1)), plant.ts)
    return Chapter5Design(plant=plant, alpha=float(alpha), rhos=rho_t, omega=w, target=target,
                          target_margins=margin_figures(loop, w), parameters=params, analyses=analyses,
                          residue_checks=checks)


def recovery_numbers(d: Chapter5Design) -> list[dict[str, float]]:
    """Per rho, how close the compensator loop is to the target loop (Figure 5.8).

    Parameters
    ----------
    d
        The design.

    Returns
    -------
    list of dict
        ``sigma_gap_db_below_crossover`` and ``sigma_gap_db_below_nyquist``
        (:func:`~dvsc.examples._common.sigma_gap_db`) and
        ``max_relative_error_db_below_crossover`` (Theorem 4.1's error).

    Raises
    ------
    ValueError
        If the grid has no point below the target crossover.

    Examples
    --------
    On a coarse 40-point grid (listing C.2's 700 points give -18.87 dB):

    >>> d = run_chapter_5_design(rhos=(1e14,), omega=np.logspace(1, 5, 40))
    >>> round(recovery_numbers(d)[0]["max_relative_error_db_below_crossover"], 1)
    -19.2
    """
    tl = d.target.loop
    nyq = np.pi / d.ts
    return [{"sigma_gap_db_below_crossover": sigma_gap_db(d.omega, tl.sigma_loop, a.recovery.compensator.sigma_loop,
                                                          tl.crossover),
             "max_relative_error_db_below_crossover": float(a.recovery_error_db),
             "sigma_gap_db_below_nyquist": sigma_gap_db(d.omega, tl.sigma_loop, a.recovery.compensator.sigma_loop,
                                                        nyq)} for a in d.analyses]
