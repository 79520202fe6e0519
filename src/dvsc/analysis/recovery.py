"""Recovery error of a model-based compensator loop (Lemmas 3.3 / 4.1, Theorems 3.1 / 4.1).

For recovery at the plant output the compensator loop ``G K`` should
approximate the target filter loop ``C Phi H``. The recovery error matrix is

    E_o = C Phi H - G K                                   (eqs. 3.25, 4.7)
        = Gamma (I + M_o)^{-1} M_o,   Gamma = I + C Phi H (eqs. 3.26, 4.10)
    M_o = C (sI - A + BF)^{-1} H                          (eq. 3.27)

and, for a non-defective ``A - BF`` (the sliding matrix ``A_eq`` of eq. 2.37
when ``F`` is a hyperplane gain, eq. 4.17) with right/left eigenvectors
scaled so that ``U V^* = I``,

    M_o(s) = sum_i C u_i v_i^* H / (s - lambda_i)         (eqs. 3.43, 4.20)

so that ``E_o = 0  <=>  M_o = 0  <=>  C u_i = 0 or v_i^* H = 0 for every i``.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any, Literal

import numpy as np
import scipy.linalg

from .._validate import as_matrix
from ..errors import DesignError, DimensionError, InputError
from ._common import as_dt, as_omega, jsonable
from .frequency import (
    LoopResponse,
    _check_ltr,
    compensator_loop,
    compensator_loop_batch,
    evaluation_points,
    freqresp_batch,
    singular_values,
    target_loop,
)

__all__ = ["ModalResidues", "modal_residues", "RecoveryResult", "recovery_error"]


def _db(x: Any) -> Any:
    with np.errstate(divide="ignore"):
        return 20.0 * np.log10(x)


@dataclass(frozen=True)
class ModalResidues:
    """Modal form of ``M_o(s) = C (sI - A_cl)^{-1} H`` (eqs. 3.36-3.43, 4.11-4.20).

    Attributes
    ----------
    eigenvalues : ndarray (n,), complex
        ``lambda_i`` of ``A_cl = A - B F`` (``A_eq`` for a hyperplane gain).
    U, V : ndarray (n, n), complex
        Right eigenvectors ``u_i`` (columns of U) and left eigenvectors
        ``v_i`` (columns of V), scaled so that ``U V^* = V^* U = I``.
    residues : ndarray (n, p, p), complex
        ``C u_i v_i^* H``.
    Cu, vH : ndarray (n, p), complex
        ``C u_i`` and ``v_i^* H`` (rows).
    Cu_rel, vH_rel : ndarray (n,)
        ``|C u_i| / (|C| |u_i|)`` and ``|v_i^* H| / (|v_i| |H|)`` (2-norms), the
        scale-free sizes used by :meth:`exact_recovery`.
    eigvec_condition : float
        2-norm condition number of U with unit columns, computed after
        diagonal (power-of-two) balancing of ``A_cl``.
    """

    eigenvalues: np.ndarray
    U: np.ndarray = field(repr=False)
    V: np.ndarray = field(repr=False)
    residues: np.ndarray = field(repr=False)
    Cu: np.ndarray = field(repr=False)
    vH: np.ndarray = field(repr=False)
    Cu_rel: np.ndarray = field(repr=False)
    vH_rel: np.ndarray = field(repr=False)
    eigvec_condition: float = float("nan")

    def mode_vanishes(self, tol: float = 1e-10) -> np.ndarray:
        """Per mode: ``C u_i = 0`` or ``v_i^* H = 0`` to relative ``tol`` (condition 3)."""
        return (self.Cu_rel <= tol) | (self.vH_rel <= tol)

    def exact_recovery(self, tol: float = 1e-10) -> bool:
        """Theorem 3.1 / 4.1 condition 3 for every mode."""
        return bool(np.all(self.mode_vanishes(tol)))

    def evaluate(self, omega: Any, *, dt: float | None = None) -> np.ndarray:
        """``sum_i R_i / (s - lambda_i)`` at the frequencies (nw, p, p), eq. (3.43)."""
        s = evaluation_points(omega, dt=dt)
        with np.errstate(all="ignore"):
            return np.einsum("wi,ipq->wpq", 1.0 / (s[:, None] - self.eigenvalues[None, :]), self.residues)

    def to_dict(self) -> dict[str, Any]:
        return {
            "eigenvalues": jsonable(self.eigenvalues),
            "residue_norms": jsonable(np.linalg.norm(self.residues, ord=2, axis=(1, 2))),
            "Cu_rel": jsonable(self.Cu_rel),
            "vH_rel": jsonable(self.vH_rel),
            "eigvec_condition": float(self.eigvec_condition),
        }


def modal_residues(
    A_cl: Any, C: Any, H: Any, *, defect_tol: float = 1e8
) -> ModalResidues:
    """Residues ``C u_i v_i^* H`` of ``C (sI - A_cl)^{-1} H`` (eqs. 3.43 / 4.20).

    Parameters
    ----------
    A_cl : (n, n) array
        ``A - B F``; for a DVSC hyperplane gain this is ``A_eq`` (eq. 2.37).
    C : (p, n) array
    H : (n, p) array
    defect_tol : float
        Largest eigenvector condition number accepted as non-defective.

    Raises
    ------
    DesignError
        If ``A_cl`` is defective (or numerically so): its eigenvector matrix
        has condition number above ``defect_tol``, so the modal form (which
        Theorems 3.1 and 4.1 assume) does not exist or is meaningless.
    """
    A_cl = as_matrix(A_cl, "A_cl", square=True)
    n = A_cl.shape[0]
    C = as_matrix(C, "C", shape=(None, n))
    H = as_matrix(H, "H", shape=(n, None))
    # exact power-of-two balancing: residues are invariant under similarity
    Ab, (sc, _perm) = scipy.linalg.matrix_balance(A_cl, permute=False, separate=True)
    Cb = C * sc[None, :]
    Hb = H / sc[:, None]
    lam, Ub = scipy.linalg.eig(Ab)
    Ub = Ub / np.linalg.norm(Ub, axis=0, keepdims=True)
    sv = np.linalg.svd(Ub, compute_uv=False)
    cond = float(sv[0] / sv[-1]) if sv[-1] > 0 else float("inf")
    if not np.isfinite(cond) or cond > defect_tol:
        # report the closest eigenvalue pair as the likely Jordan block
        d = np.abs(lam[:, None] - lam[None, :]) + np.diag(np.full(n, np.inf))
        i, j = np.unravel_index(np.argmin(d), d.shape)
        raise DesignError(
            "A - BF (A_eq) is defective or numerically defective: its eigenvector matrix has "
            f"condition number {cond:.3g} > defect_tol={defect_tol:.3g} "
            f"(closest eigenvalues {lam[i]:.6g} and {lam[j]:.6g}); the modal residue form of "
            "eqs. 3.43/4.20 and Theorems 3.1/4.1 assume a non-defective matrix"
        )
    Vh_b = np.linalg.solve(Ub, np.eye(n))  # rows v_i^* in balanced coordinates, V^* U = I
    U = Ub * sc[:, None]
    Vh = Vh_b / sc[None, :]
    Cu = (Cb @ Ub).T  # (n, p): C u_i
    vH = Vh_b @ Hb  # (n, p): v_i^* H
    residues = Cu[:, :, None] * vH[:, None, :]
    nC = np.linalg.norm(Cb, 2)
    nH = np.linalg.norm(Hb, 2)
    nu = np.linalg.norm(Ub, axis=0)
    nv = np.linalg.norm(Vh_b, axis=1)
    with np.errstate(all="ignore"):
        Cu_rel = np.linalg.norm(Cu, axis=1) / (nC * nu) if nC > 0 else np.zeros(n)
        vH_rel = np.linalg.norm(vH, axis=1) / (nv * nH) if nH > 0 else np.zeros(n)
    return ModalResidues(lam, U, np.conj(Vh).T, residues, Cu, vH, Cu_rel, vH_rel, cond)


@dataclass(frozen=True)
class RecoveryResult:
    """Recovery error of one design over frequency (Lemma 3.3 / 4.1).

    Attributes
    ----------
    omega : ndarray (nw,)
    dt : float or None
    target, compensator : LoopResponse
        ``C Phi H`` and ``G K``.
    E, M : ndarray (nw, p, p), complex
        ``E_o`` and ``M_o = C (sI - A + BF)^{-1} H`` (eq. 3.27). ``E`` is
        evaluated as ``Gamma (I + M_o)^{-1} M_o`` (eq. 3.26), which keeps its
        digits when recovery is good: the definition ``C Phi H - G K``
        (eq. 3.25) subtracts two nearly equal loops and, with cheap-control
        gains of size ``1/sqrt(rho)``, loses up to ``|F|`` times round-off.
    E_direct : ndarray (nw, p, p), complex
        ``C Phi H - G K`` as defined (eq. 3.25).
    sigma_E, sigma_M : ndarray (nw, p)
        Singular values of ``E`` and ``M``.
    identity_error : float
        ``max_w |E_direct - E| / (|Gamma| |(I + M_o)^{-1} M_o|)`` (2-norms):
        how well eq. 3.26 holds numerically (round-off level for well
        conditioned designs; it grows like ``|F| eps`` as ``rho -> 0``).
    residues : ModalResidues or None
        Modal form of ``M_o`` (None if skipped because ``A - BF`` is defective).
    modal_error : float or None
        ``max_w |M_o - sum_i R_i/(s - lambda_i)| / max_w |M_o|``.
    nyquist : float or None
        ``pi / dt`` (discrete) or None.
    target_crossover, compensator_crossover : float or None
        Lowest 0 dB crossing of ``sigma_max`` of each loop (rad/s).
    max_error_db_below_crossover, max_error_db_below_nyquist : float
        ``max 20 log10 sigma_max(E_o)`` over the grid points with
        ``w <= target_crossover`` and with ``w <= nyquist`` (the whole grid
        in continuous time).
    max_relative_error_db_below_crossover : float
        The same for ``sigma_max(E_o) / sigma_max(C Phi H)``.
    defect_message : str or None
        Why residues were skipped.
    """

    omega: np.ndarray
    dt: float | None
    target: LoopResponse = field(repr=False)
    compensator: LoopResponse = field(repr=False)
    E: np.ndarray = field(repr=False)
    M: np.ndarray = field(repr=False)
    E_direct: np.ndarray = field(repr=False)
    sigma_E: np.ndarray = field(repr=False)
    sigma_M: np.ndarray = field(repr=False)
    identity_error: float
    residues: ModalResidues | None = field(repr=False)
    modal_error: float | None
    nyquist: float | None
    target_crossover: float | None
    compensator_crossover: float | None
    max_error_db_below_crossover: float
    max_error_db_below_nyquist: float
    max_relative_error_db_below_crossover: float
    defect_message: str | None = None

    def summary(self) -> dict[str, Any]:
        """The scalar figures only."""
        return {
            "target_crossover": self.target_crossover,
            "compensator_crossover": self.compensator_crossover,
            "max_error_db_below_crossover": self.max_error_db_below_crossover,
            "max_error_db_below_nyquist": self.max_error_db_below_nyquist,
            "max_relative_error_db_below_crossover": self.max_relative_error_db_below_crossover,
            "identity_error": self.identity_error,
            "modal_error": self.modal_error,
            "nyquist": self.nyquist,
            "eigvec_condition": None if self.residues is None else self.residues.eigvec_condition,
            "defect_message": self.defect_message,
        }

    def to_dict(self) -> dict[str, Any]:
        d = self.summary()
        d.update(
            {
                "omega": jsonable(self.omega),
                "dt": self.dt,
                "sigma_E_db": jsonable(_db(self.sigma_E)),
                "sigma_M_db": jsonable(_db(self.sigma_M)),
                "target": self.target.to_dict(),
                "compensator": self.compensator.to_dict(),
                "residues": None if self.residues is None else self.residues.to_dict(),
            }
        )
        return d

    def plot(self, ax: Any = None) -> Any:
        """Target loop, compensator loop and recovery error sigma plots on one axis."""
        from ._plot import sigma_plot

        ax = sigma_plot(self.omega, _db(self.target.sigma_loop), ax=ax, label="target C Phi H", dt=self.dt, ls="--", lw=2)
        sigma_plot(self.omega, _db(self.compensator.sigma_loop), ax=ax, label="compensator G K", dt=self.dt, nyquist=False)
        sigma_plot(self.omega, _db(self.sigma_E), ax=ax, label="recovery error E_o", dt=self.dt, nyquist=False, lw=0.8)
        return ax


def _masked_max_db(x: np.ndarray, mask: np.ndarray) -> float:
    if not np.any(mask):
        return float("nan")
    v = np.nanmax(x[mask])
    return float(_db(v))


def recovery_error(
    A: Any,
    B: Any,
    C: Any,
    F: Any,
    H: Any,
    omega: Any,
    *,
    dt: float | None = None,
    on_defective: Literal["raise", "skip"] = "raise",
    defect_tol: float = 1e8,
) -> RecoveryResult:
    """Recovery error matrix ``E_o`` and its summary figures (Lemma 3.3 / 4.1).

    Implements eqs. (3.25)-(3.27) and (4.7)-(4.10), with the modal residues
    of eqs. (3.43)/(4.20).

    Parameters
    ----------
    A, B, C : arrays
        Design plant (discrete when ``dt`` is given).
    F : (m, n) array
        State feedback, ``u = -F x_hat`` (LQR gain, or ``F`` of eq. 4.2).
    H : (n, p) array
        Prediction-form observer gain (the target filter gain).
    omega : array
        Frequencies, rad/s.
    dt : float, optional
        Sampling time for discrete systems.
    on_defective : {"raise", "skip"}
        What to do if ``A - BF`` is defective: raise :class:`DesignError`
        (default) or return the result with ``residues=None`` and a
        ``defect_message``.
    defect_tol : float
        See :func:`modal_residues`.
    """
    A, C, H, B, F = _check_ltr(A, B, C, F, H)
    if H.ndim != 2 or F.ndim != 2:
        raise DimensionError("F and H must be single matrices")
    if on_defective not in ("raise", "skip"):
        raise InputError(f"on_defective must be 'raise' or 'skip'; got {on_defective!r}")
    w = as_omega(omega)
    dt = as_dt(dt)
    p = C.shape[0]
    eye = np.eye(p)
    tgt = target_loop(A, C, H, w, dt=dt)
    comp = compensator_loop(A, B, C, F, H, w, dt=dt)
    E_direct = tgt.loop - compensator_loop_batch(A, B, C, F, H, w, dt=dt, method="product")
    Acl = A - B @ F
    M = freqresp_batch(Acl, H, C, None, w, dt=dt)
    with np.errstate(all="ignore"):
        IMinvM = np.linalg.solve(eye + M, M)
        E_id = (eye + tgt.loop) @ IMinvM
        num = np.linalg.norm(E_direct - E_id, ord=2, axis=(1, 2))
        den = np.linalg.norm(eye + tgt.loop, ord=2, axis=(1, 2)) * np.linalg.norm(IMinvM, ord=2, axis=(1, 2))
        ratio = np.where(den > 0, num / np.where(den > 0, den, 1.0), num)
    identity_error = float(np.nanmax(ratio))
    E = E_id
    sE = singular_values(E)
    sM = singular_values(M)
    residues: ModalResidues | None = None
    modal_err: float | None = None
    msg: str | None = None
    try:
        residues = modal_residues(Acl, C, H, defect_tol=defect_tol)
    except DesignError as exc:
        if on_defective == "raise":
            raise
        msg = str(exc)
    if residues is not None:
        Mm = residues.evaluate(w, dt=dt)
        scale = np.nanmax(np.linalg.norm(M, ord=2, axis=(1, 2)))
        modal_err = float(np.nanmax(np.linalg.norm(M - Mm, ord=2, axis=(1, 2))) / scale) if scale > 0 else 0.0
    nyq = None if dt is None else float(np.pi / dt)
    wc = tgt.crossover
    below_c = w <= wc if wc is not None else np.zeros_like(w, dtype=bool)
    below_n = w <= nyq if nyq is not None else np.ones_like(w, dtype=bool)
    with np.errstate(all="ignore"):
        rel = sE[:, 0] / tgt.sigma_loop[:, 0]
    return RecoveryResult(
        omega=w,
        dt=dt,
        target=tgt,
        compensator=comp,
        E=E,
        M=M,
        E_direct=E_direct,
        sigma_E=sE,
        sigma_M=sM,
        identity_error=identity_error,
        residues=residues,
        modal_error=modal_err,
        nyquist=nyq,
        target_crossover=wc,
        compensator_crossover=comp.crossover,
        max_error_db_below_crossover=_masked_max_db(sE[:, 0], below_c),
        max_error_db_below_nyquist=_masked_max_db(sE[:, 0], below_n),
        max_relative_error_db_below_crossover=_masked_max_db(rel, below_c),
        defect_message=msg,
    )
