"""Chapter 5: qLTR hyperplane design for the disk drive (Sections 5.2-5.3, Appendix C).

1. The discrete disk-drive model (eqs. 5.7-5.10, ``ts = 40e-6``, ERRATA).
2. Target filter loop (Section 5.2, listing C.2):
   ``[M, P, Z, E] = dlqe(A, diag([.05 0 0 0]), C, diag([1 0 0 0]), 1)``,
   ``H = A M``. Closed form (ERRATA): ``P = p e1 e1'`` with
   ``p^2 = q (p + 1)``, ``q = 0.05^2``; ``H = p/(1+p) e1``; the target loop
   is ``h/(z - 1)`` with crossover ``(2/ts) asin(h/2)`` (Figure 5.7).
3. qLTR hyperplanes (Section 5.3, Conjecture 4.1): ``Qd = rho C'C`` for
   ``rho = 1e14, 1e16, 1e17`` with ``alpha = -0.92`` (H3's
   :func:`dvsc.design.qltr_hyperplanes`), ``F = G (A - alpha I)/(G B)``
   (eq. 4.2).
4. Compensator loop ``G(z) K(z)``, ``K(z) = F (zI - A + BF + HC)^{-1} H``
   (eq. 4.8; Figures 4.3 and 5.4: ``u = -F x_hat`` inside the boundary
   layer with ``x_d = 0``, observer ``x_hat+ = A x_hat + B u + H (y - C x_hat)``,
   so ``u = -K y`` and the loop broken at the plant output is ``G K`` under
   negative feedback), its recovery error (Theorem 4.1) and the residue
   check of eq. 5.12 (Figure 5.8).
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any, Sequence

import numpy as np
import scipy.linalg

from .._json import jsonable
from ..analysis.frequency import LoopResponse, compensator_loop
from ..analysis.margins import Margins, margins
from ..analysis.recovery import RecoveryResult, recovery_error
from ..design.target import CHAPTER5_G, TargetFilter, chapter5_target_filter

__all__ = ["ResidueCheck", "Chapter5Design", "run_chapter_5_design", "target_closed_form"]


def target_closed_form(ts: float = 40e-6, g: float = 0.05) -> dict[str, float]:
    """Closed-form Chapter 5 target filter (ERRATA): ``p``, ``h`` and the crossover."""
    q = g * g
    p = 0.5 * (q + np.sqrt(q * q + 4 * q))
    h = p / (1 + p)
    return {"p": float(p), "h": float(h), "crossover": float(2.0 / ts * np.arcsin(h / 2.0))}


@dataclass(frozen=True)
class ResidueCheck:
    """Eq. (5.12), evaluated honestly for one design.

    The thesis states ``sum_i v_i^* H ~ 0`` with the unscaled left
    eigenvectors of MATLAB's ``eig`` (unit 2-norm). Recorded here:

    * ``vH_unit``: ``v_i^* H`` with unit-norm left eigenvectors of ``A_eq``
      (original coordinates, as MATLAB), and ``sum_unit`` their sum;
    * ``sum_unit_rel`` = ``|sum_unit| / |H|`` and ``max_unit_rel`` = ``max_i |v_i^* H| / |H|``;
    * ``Cu_rel``, ``vH_rel``: the scale-free sizes of ``C u_i`` and
      ``v_i^* H`` (``U V^* = I``; Theorem 4.1 needs one of each pair to vanish);
    * ``residue_norms``: ``|C u_i v_i^* H|``;
    * ``exact_recovery``: Theorem 4.1 condition 3 at relative tolerance 1e-8.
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

    def to_dict(self) -> dict[str, Any]:
        return {k: jsonable(getattr(self, k)) for k in self.__dataclass_fields__}


def _residue_check(rho: float, A_eq: np.ndarray, H: np.ndarray, rec: RecoveryResult) -> ResidueCheck:
    lam, W = scipy.linalg.eig(A_eq, left=True, right=False)
    W = W / np.linalg.norm(W, axis=0, keepdims=True)  # MATLAB: unit 2-norm columns, W' A = D W'
    vH = (np.conj(W).T @ H)[:, 0]
    nH = float(np.linalg.norm(H))
    s = complex(vH.sum())
    res = rec.residues
    assert res is not None
    return ResidueCheck(
        rho=float(rho),
        eigenvalues=lam,
        vH_unit=vH,
        sum_unit=s,
        sum_unit_rel=abs(s) / nH,
        max_unit_rel=float(np.abs(vH).max() / nH),
        Cu_rel=res.Cu_rel,
        vH_rel=res.vH_rel,
        residue_norms=np.linalg.norm(res.residues, ord=2, axis=(1, 2)),
        exact_recovery=res.exact_recovery(1e-8),
    )


@dataclass(frozen=True)
class Chapter5Design:
    """The Chapter 5 frequency-domain design (Figures 5.7 and 5.8)."""

    A: np.ndarray = field(repr=False)
    B: np.ndarray = field(repr=False)
    C: np.ndarray = field(repr=False)
    ts: float
    alpha: float
    rhos: tuple[float, ...]
    omega: np.ndarray = field(repr=False)
    target: TargetFilter = field(repr=False)
    closed_form: dict[str, float]
    target_loop: LoopResponse = field(repr=False)
    qltr: Any = field(repr=False)
    loops: tuple[LoopResponse, ...] = field(repr=False)
    recovery: tuple[RecoveryResult, ...] = field(repr=False)
    residue_checks: tuple[ResidueCheck, ...] = field(repr=False)
    target_margins: Margins
    loop_margins: tuple[Margins, ...] = field(repr=False)

    @property
    def designs(self) -> tuple[Any, ...]:
        return tuple(self.qltr.designs)

    def summary(self) -> dict[str, Any]:
        per = []
        for d, r, rc, mg in zip(self.designs, self.recovery, self.residue_checks, self.loop_margins):
            per.append(
                {
                    "rho": float(rc.rho),
                    "F": jsonable(d.F),
                    "riccati_residual": float(d.riccati_residual),
                    "alpha_error": float(d.alpha_error),
                    "closed_loop_poles": jsonable(d.closed_loop_poles),
                    "compensator_crossover": r.compensator_crossover,
                    "max_error_db_below_crossover": r.max_error_db_below_crossover,
                    "max_relative_error_db_below_crossover": r.max_relative_error_db_below_crossover,
                    "max_error_db_below_nyquist": r.max_error_db_below_nyquist,
                    "identity_error": r.identity_error,
                    "eq_5_12_sum_rel": rc.sum_unit_rel,
                    "eq_5_12_max_rel": rc.max_unit_rel,
                    "exact_recovery": rc.exact_recovery,
                    "margins": mg.to_dict(),
                }
            )
        return {
            "ts": self.ts,
            "alpha": self.alpha,
            "target_crossover": self.target_loop.crossover,
            "target_crossover_closed_form": self.closed_form["crossover"],
            "target_H": jsonable(self.target.H[:, 0]),
            "target_h_closed_form": self.closed_form["h"],
            "target_riccati_residual": float(self.target.kalman.residual),
            "observer_poles": jsonable(self.target.observer_poles),
            "target_margins": self.target_margins.to_dict(),
            "designs": per,
        }

    def figure_data(self, figure: str) -> dict[str, Any]:
        """Curves of Figure 5.7 (target loop) or 5.8 (recovery)."""
        with np.errstate(divide="ignore"):
            tgt = jsonable(20 * np.log10(self.target_loop.sigma_loop[:, 0]))
            if figure == "5.7":
                return {"figure": figure, "omega": jsonable(self.omega), "sigma_db": {"target": tgt}}
            if figure == "5.8":
                curves = {"target": tgt}
                for rho, lp in zip(self.rhos, self.loops):
                    curves[f"rho = {rho:g}"] = jsonable(20 * np.log10(lp.sigma_loop[:, 0]))
                return {"figure": figure, "omega": jsonable(self.omega), "sigma_db": curves}
        raise KeyError(f"figure must be '5.7' or '5.8'; got {figure!r}")

    def to_dict(self) -> dict[str, Any]:
        return {
            "summary": self.summary(),
            "residue_checks": [rc.to_dict() for rc in self.residue_checks],
            "figures": {f: self.figure_data(f) for f in ("5.7", "5.8")},
        }

    def plot(self, figure: str = "5.8", ax: Any = None) -> Any:
        """Draw Figure 5.7 or 5.8 (sigma in dB vs rad/s)."""
        from ..analysis._plot import sigma_overlay

        data = self.figure_data(figure)
        curves = [(k, np.asarray(v, dtype=float)) for k, v in data["sigma_db"].items()]
        title = "Figure 5.7: target filter loop" if figure == "5.7" else "Figure 5.8: qLTR recovery"
        return sigma_overlay(self.omega, curves, ax=ax, dt=self.ts, title=title)


def _loop_system(A, B, C, F, H, ts):
    import control

    n = A.shape[0]
    Al = np.block([[A, B @ F], [np.zeros((n, n)), A - B @ F - H @ C]])
    Bl = np.vstack([np.zeros_like(H), H])
    Cl = np.hstack([C, np.zeros_like(C)])
    return control.ss(Al, Bl, Cl, np.zeros((C.shape[0], H.shape[1])), ts)


def run_chapter_5_design(
    rhos: Sequence[float] = (1e14, 1e16, 1e17),
    alpha: float = -0.92,
    *,
    omega: Any = None,
    method: str = "constrained",
) -> Chapter5Design:
    """Run the Chapter 5 frequency-domain design (Sections 5.2-5.3).

    Parameters
    ----------
    rhos : qLTR weights ``Qd = rho C'C`` (Section 5.3: 1e14, 1e16, 1e17).
    alpha : the preset real eigenvalue (-0.92, Section 5.2).
    omega : frequency grid (default ``logspace(1, 6, 700)``, listing C.2).
    method : passed to :func:`dvsc.design.qltr_hyperplanes`.
    """
    from ..design import qltr_hyperplanes
    from ..models import disk_drive_plant_discrete

    P = disk_drive_plant_discrete()
    A, B, C = (np.asarray(M, dtype=float) for M in (P.A, P.B, P.C))
    ts = float(P.dt)
    w = np.logspace(1, 6, 700) if omega is None else np.asarray(omega, dtype=float)
    tf = chapter5_target_filter(A, C, B=B, ts=ts)
    g = float(CHAPTER5_G[0, 0])
    cf = target_closed_form(ts, g)
    tl = tf.loop(w)
    q = qltr_hyperplanes(A, B, C, tf.H, alpha, list(rhos), method=method)  # type: ignore[arg-type]
    loops, recs, checks, mgs = [], [], [], []
    for rho, d in zip(q.rhos, q.designs):
        F = np.atleast_2d(np.asarray(d.F, dtype=float))
        loops.append(compensator_loop(A, B, C, F, tf.H, w, dt=ts, name=f"rho = {rho:g}"))
        rec = recovery_error(A, B, C, F, tf.H, w, dt=ts)
        recs.append(rec)
        checks.append(_residue_check(rho, A - B @ F, tf.H, rec))
        mgs.append(margins(_loop_system(A, B, C, F, tf.H, ts)))
    return Chapter5Design(
        A=A,
        B=B,
        C=C,
        ts=ts,
        alpha=float(alpha),
        rhos=tuple(float(r) for r in q.rhos),
        omega=w,
        target=tf,
        closed_form=cf,
        target_loop=tl,
        qltr=q,
        loops=tuple(loops),
        recovery=tuple(recs),
        residue_checks=tuple(checks),
        target_margins=margins(tf.system()),
        loop_margins=tuple(mgs),
    )
