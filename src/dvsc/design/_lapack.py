"""Direct LAPACK calls for the small dense problems of the hyperplane engine.

The engine (:mod:`dvsc.design.engine`) works on ``n x n`` matrices with
``n`` of a few to a few tens. At that size ``numpy.linalg`` spends most of
its time in Python-level dispatch (``np.linalg.eigh`` of an 8 x 8 matrix:
10 us, of which LAPACK ``dsyevd`` itself is 5.7 us; ``np.linalg.eigvals``
17 us against ``dgeev`` 9.8 us; measured on the project's 2-core machine),
so the engine calls the LAPACK routines SciPy ships directly. Each wrapper
checks LAPACK's ``info`` and turns a failure into a typed error.

The engine's hot paths call the raw f2py routines re-exported below
(``dsyevd``, ``dgebal``, ``dgetrf``, ``dgetri``, ``dgesv``, ``dlange``)
themselves and check ``info`` there: a wrapper's Python call frame costs
~0.15-0.3 us, and one design makes a dozen such calls.
"""

from __future__ import annotations

import numpy as np
from scipy.linalg import lapack as _lp

from ..errors import NumericalError

__all__ = ["eigh", "eigvals", "lu", "lu_solve", "lu_factor_solve", "lu_inverse", "inverse_or_none", "rcond", "cholesky", "balance",
           "balance_matrix", "norm1", "dsyevd", "dgebal", "dgetrf", "dgetri", "dgesv", "dlange", "eigh_failed"]

#: raw f2py routines for the hot paths (the caller checks ``info``; :func:`eigh_failed` for ``dsyevd``)
dsyevd = _lp.dsyevd
dgebal = _lp.dgebal
dgetrf = _lp.dgetrf
dgetri = _lp.dgetri
dgesv = _lp.dgesv
dlange = _lp.dlange


def eigh(M: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Eigenvalues (ascending) and orthonormal eigenvectors of the symmetric ``M`` (upper triangle used)."""
    w, v, info = _lp.dsyevd(M)
    if info != 0:
        raise eigh_failed(info)
    return w, v


def eigh_failed(info: int) -> NumericalError:
    """The error for a nonzero ``info`` of :data:`dsyevd`."""
    return NumericalError(f"symmetric eigendecomposition failed (LAPACK dsyevd info = {info})")


def eigvals(M: np.ndarray) -> np.ndarray:
    """Eigenvalues of the real square ``M`` (complex)."""
    wr, wi, _, _, info = _lp.dgeev(M, compute_vl=0, compute_vr=0)
    if info != 0:
        raise NumericalError(f"eigenvalue computation failed (LAPACK dgeev info = {info})")
    return wr + 1j * wi


def lu(M: np.ndarray) -> tuple[np.ndarray, np.ndarray, int]:
    """LU factors with partial pivoting; ``info > 0`` means ``U`` has an exact zero pivot."""
    f, piv, info = _lp.dgetrf(M)
    return f, piv, int(info)


def lu_solve(f: np.ndarray, piv: np.ndarray, rhs: np.ndarray) -> np.ndarray:
    """Solve with the factors of :func:`lu` for one right-hand side (a 1-D ``rhs``).

    Several columns at once go through OpenBLAS' threaded ``trsm``, whose thread
    start-up cost milliseconds on a loaded machine (measured); call once per column.
    """
    x, info = _lp.dgetrs(f, piv, rhs)
    if info != 0:  # pragma: no cover - only for malformed arguments
        raise NumericalError(f"triangular solve failed (LAPACK dgetrs info = {info})")
    return x


def lu_factor_solve(M: np.ndarray, rhs: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray, int]:
    """``(f, piv, x, info)``: the factors of :func:`lu` and the solution for one right-hand side (``dgesv``).

    One LAPACK call instead of :func:`lu` and :func:`lu_solve` (the same
    ``dgetrf`` + ``dgetrs``, so the same numbers); ``x`` means nothing when
    ``info > 0`` (an exact zero pivot).
    """
    f, piv, x, info = _lp.dgesv(M, rhs)
    return f, piv, x, int(info)


def lu_inverse(f: np.ndarray, piv: np.ndarray) -> np.ndarray:
    """The inverse from the factors of :func:`lu`."""
    inv, info = _lp.dgetri(f, piv)
    if info != 0:
        raise NumericalError(f"matrix inverse failed (LAPACK dgetri info = {info})")
    return inv


def inverse_or_none(f: np.ndarray, piv: np.ndarray) -> np.ndarray | None:
    """The inverse from the factors of :func:`lu`, or None when ``dgetri`` reports a zero pivot."""
    inv, info = _lp.dgetri(f, piv)
    return None if info != 0 else inv


def rcond(f: np.ndarray, norm1: float) -> float:
    """Reciprocal 1-norm condition estimate from the factors of :func:`lu` and ``||M||_1``."""
    r, info = _lp.dgecon(f, norm1)
    return float(r) if info == 0 else 0.0


def cholesky(M: np.ndarray) -> np.ndarray | None:
    """Lower Cholesky factor of ``M``, or None when ``M`` is not (numerically) positive definite."""
    c, info = _lp.dpotrf(M, lower=1, clean=1)
    return c if info == 0 else None


def balance(M: np.ndarray) -> np.ndarray | None:
    """LAPACK ``dgebal`` scaling vector of ``M`` (no permutation; powers of two), or None on failure."""
    _, _, _, d, info = _lp.dgebal(M, permute=0, scale=1)
    if info != 0:  # pragma: no cover - LAPACK failure
        return None
    return d


def balance_matrix(M: np.ndarray) -> tuple[np.ndarray, np.ndarray] | None:
    """``(D^-1 M D, d)`` from LAPACK ``dgebal`` (no permutation; ``d`` powers of two, so the scaling is exact), or None."""
    ba, _, _, d, info = _lp.dgebal(M, permute=0, scale=1)
    if info != 0:  # pragma: no cover - LAPACK failure
        return None
    return ba, d


def norm1(M: np.ndarray) -> float:
    """``||M||_1``, the largest absolute column sum (LAPACK ``dlange``: 0.4 us against 1.8 us for numpy's reductions)."""
    return float(_lp.dlange("1", M))
