"""Direct LAPACK calls for the small dense problems of the hyperplane engine.

The engine (:mod:`dvsc.design.engine`) works on ``n x n`` matrices with
``n`` of a few to a few tens. At that size ``numpy.linalg`` spends most of
its time in Python-level dispatch (``np.linalg.eigh`` of an 8 x 8 matrix:
10 us, of which LAPACK ``dsyevd`` itself is 5.7 us; ``np.linalg.eigvals``
17 us against ``dgeev`` 9.8 us; measured on the project's 2-core machine),
so the engine calls the LAPACK routines SciPy ships directly. Each wrapper
checks LAPACK's ``info`` and turns a failure into a typed error.
"""

from __future__ import annotations

import numpy as np
from scipy.linalg import lapack as _lp

from ..errors import NumericalError

__all__ = ["eigh", "eigvals", "lu", "lu_solve", "lu_inverse", "rcond", "cholesky", "balance"]

#: the raw f2py routines, for the engine's inner loops (one Python call fewer: ~0.2 us each, measured);
#: callers check ``info`` themselves
dsyevd, dgetrf, dlange = _lp.dsyevd, _lp.dgetrf, _lp.dlange


def eigh(M: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Eigenvalues (ascending) and orthonormal eigenvectors of the symmetric ``M`` (upper triangle used)."""
    w, v, info = _lp.dsyevd(M)
    if info != 0:
        raise NumericalError(f"symmetric eigendecomposition failed (LAPACK dsyevd info = {info})")
    return w, v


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


def lu_inverse(f: np.ndarray, piv: np.ndarray) -> np.ndarray:
    """The inverse from the factors of :func:`lu`."""
    inv, info = _lp.dgetri(f, piv)
    if info != 0:
        raise NumericalError(f"matrix inverse failed (LAPACK dgetri info = {info})")
    return inv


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
