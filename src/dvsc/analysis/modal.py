"""Modal form of ``M_o(s) = C (sI - A_cl)^{-1} H`` (eqs. 3.36-3.43, 4.11-4.20).

For a non-defective ``A_cl = A - BF`` (the sliding matrix ``A_eq`` of
eq. 2.37 when ``F`` is a hyperplane gain, eq. 4.17) with right/left
eigenvectors scaled so that ``U V^* = I``,

    M_o(s) = sum_i C u_i v_i^* H / (s - lambda_i)         (eqs. 3.43, 4.20)

so that ``E_o = 0  <=>  M_o = 0  <=>  C u_i = 0 or v_i^* H = 0 for every i``.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

import numpy as np
import scipy.linalg

from .._result import Result
from .._validate import SystemData, as_matrix
from ..errors import DesignError, InputError
from ..lti.freqresp import evaluation_points
from ._common import is_system, jsonable, system_input

__all__ = ["ModalResidues", "modal_residues", "DEFECT_TOL", "VANISH_TOL"]

#: Largest eigenvector condition number (unit columns, after balancing) taken as
#: non-defective: beyond 1e8 the modal residues lose more than half the digits.
DEFECT_TOL = 1e8

#: A residue factor ``|C u_i| / (|C| |u_i|)`` or ``|v_i^* H| / (|v_i| |H|)`` at or
#: below this counts as zero (Theorem 3.1 / 4.1 condition 3): 1e-10 leaves six
#: digits above the round-off of a condition-1e6 eigenvector.
VANISH_TOL = 1e-10


@dataclass(frozen=True, repr=False)
class ModalResidues(Result):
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

    Examples
    --------
    >>> mr = modal_residues(np.diag([0.5, 0.2]), [[1.0, 0.0]], [[0.0], [1.0]])
    >>> mr.exact_recovery()  # C u_2 = 0 and v_1^* H = 0
    True
    """

    eigenvalues: np.ndarray
    U: np.ndarray = field(repr=False)
    V: np.ndarray = field(repr=False)
    residues: np.ndarray = field(repr=False)
    Cu: np.ndarray = field(repr=False)
    vH: np.ndarray = field(repr=False)
    Cu_rel: np.ndarray = field(repr=False)
    vH_rel: np.ndarray = field(repr=False)
    eigvec_condition: float = float("inf")

    def mode_vanishes(self, tol: float = VANISH_TOL) -> np.ndarray:
        """Per mode: ``C u_i = 0`` or ``v_i^* H = 0`` to relative ``tol`` (condition 3)."""
        return (self.Cu_rel <= tol) | (self.vH_rel <= tol)

    def exact_recovery(self, tol: float = VANISH_TOL) -> bool:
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


def _defect_error(lam: np.ndarray, cond: float, defect_tol: float) -> DesignError:
    n = lam.size
    d = np.abs(lam[:, None] - lam[None, :]) + np.diag(np.full(n, np.inf))
    i, j = np.unravel_index(np.argmin(d), d.shape)
    return DesignError(
        "A - BF (A_eq) is defective or numerically defective: its eigenvector matrix has "
        f"condition number {cond:.3g} > defect_tol={defect_tol:.3g} "
        f"(closest eigenvalues {lam[i]:.6g} and {lam[j]:.6g}); the modal residue form of "
        "eqs. 3.43/4.20 and Theorems 3.1/4.1 assume a non-defective matrix"
    )


def modal_residues(A_cl: Any, C: Any, H: Any = None, *, defect_tol: float = DEFECT_TOL) -> ModalResidues:
    """Residues ``C u_i v_i^* H`` of ``C (sI - A_cl)^{-1} H`` (eqs. 3.43 / 4.20).

    Parameters
    ----------
    A_cl : (n, n) array_like, or a system
        ``A - B F``; for a DVSC hyperplane gain this is ``A_eq`` (eq. 2.37).
        A control system (or :class:`~dvsc._validate.SystemData`) gives
        ``A_cl`` and ``C``: ``modal_residues(sys, H)``.
    C : (p, n) array_like
    H : (n, p) array_like
    defect_tol : float
        Largest eigenvector condition number accepted as non-defective.

    Returns
    -------
    ModalResidues

    Raises
    ------
    DesignError
        If ``A_cl`` is defective (or numerically so): its eigenvector matrix
        has condition number above ``defect_tol``, so the modal form (which
        Theorems 3.1 and 4.1 assume) does not exist or is meaningless.
    InputError, DimensionError
        Bad matrices.

    Examples
    --------
    >>> mr = modal_residues([[0.5, 1.0], [0.0, 0.2]], [[1.0, 0.0]], [[1.0], [1.0]])
    >>> round(float(mr.residues[:, 0, 0].sum().real), 12)  # sum of residues = C H
    1.0
    """
    if is_system(A_cl) or isinstance(A_cl, SystemData):
        if H is not None:
            raise InputError("with a system first, pass modal_residues(sys, H)")
        sd = system_input(A_cl, "A_cl")
        A_cl, C, H = sd.A, sd.C, C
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
        raise _defect_error(lam, cond, defect_tol)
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
    Cu_rel = np.linalg.norm(Cu, axis=1) / (nC * nu) if nC > 0 else np.zeros(n)
    vH_rel = np.linalg.norm(vH, axis=1) / (nv * nH) if nH > 0 else np.zeros(n)
    return ModalResidues(lam, U, np.conj(Vh).T, residues, Cu, vH, Cu_rel, vH_rel, cond)
