"""The Lyapunov / Stein operator of a closed loop, factored once by a Schur form.

For a closed-loop matrix ``Ac`` the linearised Riccati equations are

* continuous: ``Omega(Z) = Ac^H Z + Z Ac``,
* discrete:   ``Omega(Z) = Ac^H Z Ac - Z``.

:class:`LyapunovOperator` computes ``Ac = U T U^H`` once (real Schur for a
real continuous problem, complex otherwise) and then applies ``Omega^-1``
and its adjoint in ``O(n^3)`` each: LAPACK ``dtrsyl`` / ``ztrsyl`` for the
continuous case; for the discrete one a single triangular solve with the
``n^2 x n^2`` Kronecker form up to :data:`KRON_MAX`, a column recurrence with
triangular solves above (Barraud's method on the triangular form). One
factorisation serves the Newton corrections, the forward-error estimate and
the condition estimate, and unlike SciPy's ``solve_discrete_lyapunov`` (a
Kronecker solve up to n = 12, a bilinear map to a continuous equation above,
which loses accuracy for eigenvalues near 1) the Stein solve stays backward
stable for closed loops with poles near ``z = 1``.
"""

from __future__ import annotations

import numpy as np
import scipy.linalg as sla
from scipy.linalg.blas import ztrsv
from scipy.linalg.lapack import dtrsyl, ztrsyl

from .._tol import TINY

__all__ = ["LyapunovOperator"]

#: Power-iteration steps for ``||Omega^-1||_2``: each one is a lower bound that
#: increases; four steps land within a factor ~2 on the thesis and CAREX/DAREX
#: problems (checked against the exact Kronecker value in the tests).
_POWER_STEPS = 4
#: Up to this order the Stein equation is solved by one triangular solve of the
#: n^2 x n^2 Kronecker form (a 256 x 256 system; faster than the column loop there).
KRON_MAX = 16


class LyapunovOperator:
    """``Omega`` of the closed loop ``Ac`` (see the module docstring), factored by a complex Schur form."""

    def __init__(self, Ac: np.ndarray, *, discrete: bool):
        self.discrete = discrete
        self.real = not np.iscomplexobj(Ac)
        self.n = Ac.shape[0]
        # real Schur (quasi-triangular, ~4x cheaper) where dtrsyl can use it: real continuous problems
        self.quasi = self.real and not discrete
        if self.quasi:
            self.T, self.U = sla.schur(np.asarray(Ac, dtype=float), output="real", check_finite=False)
        else:
            self.T, self.U = sla.schur(np.asarray(Ac, dtype=complex), output="complex", check_finite=False)
        self._Tc: np.ndarray | None = None if self.quasi else self.T
        self._kron: dict[bool, np.ndarray] = {}
        self._inverse_norm: float | None = None

    @property
    def Tc(self) -> np.ndarray:
        """The complex upper-triangular Schur form (from the real one by ``rsf2csf`` when needed)."""
        if self._Tc is None:
            self._Tc, _ = sla.rsf2csf(self.T, self.U, check_finite=False)
        return self._Tc

    @property
    def eigenvalues(self) -> np.ndarray:
        """Eigenvalues of ``Ac`` (the diagonal of :attr:`Tc`, or the 2 x 2 blocks of the real form)."""
        if not self.quasi:
            return np.diag(self.T).astype(complex)
        T, n = self.T, self.n
        out = np.empty(n, dtype=complex)
        i = 0
        while i < n:
            if i + 1 < n and T[i + 1, i] != 0.0:
                out[i:i + 2] = np.linalg.eigvals(T[i:i + 2, i:i + 2])
                i += 2
            else:
                out[i] = T[i, i]
                i += 1
        return out

    # ------------------------------------------------------------------ applying Omega^-1

    def _to_schur(self, C: np.ndarray) -> np.ndarray:
        return self.U.conj().T @ C @ self.U

    def _from_schur(self, Y: np.ndarray, hermitian: bool) -> np.ndarray:
        Z = self.U @ Y @ self.U.conj().T
        if self.quasi and not hermitian:
            return Z
        if not hermitian:
            return Z
        Z = 0.5 * (Z + Z.conj().T)
        return Z.real if self.real else Z

    def solve(self, C: np.ndarray, *, hermitian: bool = True) -> np.ndarray:
        """``Z`` with ``Omega(Z) = C``; ``hermitian=True`` (Hermitian ``C``) returns the Hermitian part
        (and the real part for real data), which is the exact solution up to round-off."""
        Ct = self._to_schur(C)
        Y = self._stein(Ct, adjoint=False) if self.discrete else self._sylv(Ct, adjoint=False)
        return self._from_schur(Y, hermitian)

    def solve_adjoint(self, C: np.ndarray, *, hermitian: bool = True) -> np.ndarray:
        """``Z`` with ``Omega^*(Z) = C``: ``Ac Z + Z Ac^H`` / ``Ac Z Ac^H - Z`` equal to ``C``."""
        Ct = self._to_schur(C)
        Y = self._stein(Ct, adjoint=True) if self.discrete else self._sylv(Ct, adjoint=True)
        return self._from_schur(Y, hermitian)

    def _sylv(self, Ct: np.ndarray, *, adjoint: bool) -> np.ndarray:
        # T^H Y + Y T = Ct (Omega), T Y + Y T^H = Ct (adjoint)
        if self.quasi:
            if np.iscomplexobj(Ct):
                return self._sylv(Ct.real, adjoint=adjoint) + 1j * self._sylv(Ct.imag, adjoint=adjoint)
            ta, tb = ("N", "T") if adjoint else ("T", "N")
            Y, scale, info = dtrsyl(self.T, self.T, Ct, trana=ta, tranb=tb, isgn=1)
        else:
            ta, tb = ("N", "C") if adjoint else ("C", "N")
            Y, scale, info = ztrsyl(self.T, self.T, Ct, trana=ta, tranb=tb, isgn=1)
        if info < 0:  # pragma: no cover - argument error
            raise np.linalg.LinAlgError(f"ztrsyl argument {-info} is invalid")
        return Y / scale if scale != 1.0 else Y

    def _stein(self, Ct: np.ndarray, *, adjoint: bool) -> np.ndarray:
        n = self.n
        if n <= KRON_MAX:
            return self._stein_kron(Ct, adjoint=adjoint)
        T = self.T
        Th = np.asfortranarray(T.conj().T)
        Tf = np.asfortranarray(T)
        eye = np.eye(n)
        Y = np.zeros((n, n), dtype=complex)
        # BLAS ztrsv directly: the solves are n x n triangular, one per column, and the wrapper of
        # scipy.linalg.solve_triangular costs ~10x the solve itself at these sizes (measured)
        if not adjoint:
            # column j of T^H Y T - Y = C:  (T_jj T^H - I) y_j = c_j - T^H (Y[:, :j] T[:j, j])
            for j in range(n):
                rhs = Ct[:, j] - Th @ (Y[:, :j] @ T[:j, j]) if j else Ct[:, j].copy()
                Y[:, j] = ztrsv(np.asfortranarray(T[j, j] * Th - eye), rhs, lower=1)
        else:
            # column j of T Y T^H - Y = C:  (conj(T_jj) T - I) y_j = c_j - T (Y[:, j+1:] conj(T[j, j+1:]))
            for j in range(n - 1, -1, -1):
                rhs = Ct[:, j] - T @ (Y[:, j + 1:] @ np.conj(T[j, j + 1:])) if j < n - 1 else Ct[:, j].copy()
                Y[:, j] = ztrsv(np.asfortranarray(np.conj(T[j, j]) * Tf - eye), rhs, lower=0)
        return Y

    def _stein_kron(self, Ct: np.ndarray, *, adjoint: bool) -> np.ndarray:
        """Small ``n``: one triangular solve with the ``n^2 x n^2`` Kronecker form.

        ``vec(T^H Y T) = (T^T kron T^H) vec(Y)`` (column-major vec) is lower
        triangular, ``vec(T Y T^H) = (conj(T) kron T) vec(Y)`` upper triangular.
        """
        n = self.n
        K = self._kron.get(adjoint)
        if K is None:
            T = self.T
            K = (np.kron(np.conj(T), T) if adjoint else np.kron(T.T, T.conj().T)) - np.eye(n * n)
            K = np.asfortranarray(K)
            self._kron[adjoint] = K
        # BLAS ztrsv (one right-hand side): LAPACK's trtrs wakes OpenBLAS threads (see _stein)
        y = ztrsv(K, np.ascontiguousarray(Ct.reshape(-1, order="F")), lower=0 if adjoint else 1)
        return y.reshape((n, n), order="F")

    # ------------------------------------------------------------------ norms

    def inverse_norm(self) -> float:
        """Estimate of ``||Omega^-1||`` (operator norm induced by the Frobenius norm), a lower bound.

        Power iteration on ``Omega^-* Omega^-1`` over Hermitian matrices, from a
        fixed start (the estimate is reproducible). Computed once per operator.
        """
        if self._inverse_norm is not None:
            return self._inverse_norm
        n = self.n
        rng = np.random.default_rng(20260101)
        Z = rng.standard_normal((n, n)) + np.eye(n)
        if not self.real:
            Z = Z + 1j * rng.standard_normal((n, n))
        Z = 0.5 * (Z + Z.conj().T)
        Z /= np.linalg.norm(Z)
        est = 0.0
        for _ in range(_POWER_STEPS):
            W = self.solve(Z)
            est = max(est, float(np.linalg.norm(W)))
            V = self.solve_adjoint(W)
            nv = float(np.linalg.norm(V))
            if not np.isfinite(nv) or nv <= TINY:
                break
            Z = V / nv
        self._inverse_norm = est
        return est

    def norm(self) -> float:
        """``||Omega||`` bound: ``2 ||Ac||_F`` (continuous) or ``||Ac||_F^2 + 1`` (discrete)."""
        a = float(np.linalg.norm(self.T))
        return a * a + 1.0 if self.discrete else 2.0 * a
