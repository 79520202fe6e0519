"""Arguments of the Riccati solvers, and naming why a problem has no stabilizing solution.

Which weights are accepted (``lq=True`` is the LQR / Kalman use):

* ``Q`` Hermitian, of any inertia: a stabilizing solution can exist for an
  indefinite ``Q`` (CAREX 3, 4, 11; DAREX 4), and then ``u = -K x`` still
  minimises the cost over the inputs that drive ``x`` to 0 (completion of
  squares needs only ``R > 0`` / ``R + B^H X B > 0``).
* CARE: ``R`` Hermitian positive definite.
* DARE: ``R`` Hermitian; ``R + B^H X B`` must be nonsingular at the solution
  (positive definite for ``lq=True``, where ``R`` must be positive semi-definite),
  so a singular ``R`` is fine (DAREX 3, 4).
* complex data only where the caller allows it (``care``, ``dare``, ``lqr``, ``dlqr``).
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np
import scipy.linalg as sla

from .._tol import EPS, TINY
from .._validate import as_matrix, check_AB
from ..errors import DimensionError, InputError
from .scaling import pbh_margins, unstable_modes

__all__ = [
    "Problem", "check_problem", "check_hermitian", "check_weights", "pbh_precheck", "diagnose", "pencil",
    "SYMMETRY_REL",
]

#: ``||M - M^H||_F <= SYMMETRY_REL ||M||_F`` for a weight to count as Hermitian: weights
#: assembled in floating point (``C'C``, ``G Q G'``) are Hermitian to ~n eps; 1e-10 only
#: rejects matrices that were not meant to be symmetric.
SYMMETRY_REL = 1e-10

#: A PBH margin (balanced coordinates, divided by the norm) this many unit round-offs
#: times ``n`` or less is zero to working precision: the mode is uncontrollable.
#: Weak but non-zero margins are left to the solver (CAREX 13 has 1.8e-13 and a
#: stabilizing solution); if it fails, the diagnosis names the weakest mode.
PBH_ZERO_ULPS = 16.0

#: A pencil eigenvalue within ``sqrt(eps)`` (relative) of the stability boundary is
#: reported as on it: a pair of eigenvalues mirrored across the boundary at distance
#: d merges under a perturbation of order d^2, so closer than sqrt(eps) they cannot be
#: told from a pair on the boundary.
BOUNDARY_REL = float(np.sqrt(EPS))


class Problem(NamedTuple):
    """Checked data of one Riccati equation (original coordinates)."""

    A: np.ndarray
    B: np.ndarray
    Q: np.ndarray
    R: np.ndarray
    N: np.ndarray


def check_problem(A, B, Q, R, N, *, complex_ok: bool) -> Problem:
    """Shapes, finiteness, numeric type (text and, unless allowed, complex refused)."""
    A = as_matrix(A, "A", square=True, complex_ok=complex_ok)
    B = as_matrix(B, "B", complex_ok=complex_ok)
    check_AB(np.real(A), np.real(B))
    n, m = B.shape
    Q = as_matrix(Q, "Q", complex_ok=complex_ok)
    if Q.shape != (n, n):
        raise DimensionError(f"Q is {Q.shape[0]}x{Q.shape[1]}; A is {n}x{n}, so Q must be {n}x{n}")
    R = as_matrix(R, "R", complex_ok=complex_ok)
    if R.shape != (m, m):
        raise DimensionError(f"R is {R.shape[0]}x{R.shape[1]}; B has {m} column(s), so R must be {m}x{m}")
    if N is None:
        N = np.zeros((n, m))
    else:
        N = as_matrix(N, "N", complex_ok=complex_ok)
        if N.shape != (n, m):
            raise DimensionError(f"N is {N.shape[0]}x{N.shape[1]}; it must be {n}x{m} (like B)")
    cplx = any(np.iscomplexobj(x) for x in (A, B, Q, R, N))
    if cplx:
        A, B, Q, R, N = (np.asarray(x, dtype=complex) for x in (A, B, Q, R, N))
    return Problem(A, B, Q, R, N)


def check_hermitian(M: np.ndarray, name: str, what: str = "") -> None:
    """:class:`InputError` unless ``||M - M^H|| <= SYMMETRY_REL ||M||`` (``what`` describes ``M``)."""
    asym = float(np.linalg.norm(M - M.conj().T))
    nrm = float(np.linalg.norm(M))
    if asym > SYMMETRY_REL * max(nrm, TINY):
        word = "Hermitian" if np.iscomplexobj(M) else "symmetric"
        label = f"{name} ({what})" if what else name
        raise InputError(f"{label} must be {word}; ||{name} - {name}'||_F / ||{name}||_F = {asym / nrm:.3g}")


def _eig_range(M: np.ndarray) -> tuple[float, float]:
    e = np.linalg.eigvalsh(0.5 * (M + M.conj().T))
    return float(e[0]), float(e[-1])


def check_weights(Q: np.ndarray, R: np.ndarray, R_s: np.ndarray, *, discrete: bool, lq: bool) -> None:
    """The weight conditions of the module docstring (``R_s``: ``R`` in the scaled coordinates)."""
    check_hermitian(Q, "Q")
    check_hermitian(R, "R")
    lo, hi = _eig_range(R_s)
    size = max(abs(lo), abs(hi), TINY)
    if not discrete and not lo > R.shape[0] * EPS * size:
        e0, e1 = _eig_range(R)
        raise InputError(f"R must be positive definite; its smallest eigenvalue is {e0:.3g} (largest {e1:.3g})")
    if discrete and lq and lo < -R.shape[0] * EPS * size:
        e0, e1 = _eig_range(R)
        raise InputError(
            f"R must be positive semi-definite; its smallest eigenvalue is {e0:.3g} (largest {e1:.3g})"
        )


def _what(discrete: bool) -> str:
    return "|lambda| >= 1" if discrete else "Re(lambda) >= 0"


def pbh_precheck(A_s: np.ndarray, B_s: np.ndarray, *, discrete: bool, dual: bool) -> str | None:
    """A message if an unstable mode is uncontrollable to working precision, else None."""
    ev = np.linalg.eigvals(A_s)
    modes = unstable_modes(ev, discrete)
    if modes.size == 0:
        return None
    marg = pbh_margins(A_s, B_s, modes)
    zero = PBH_ZERO_ULPS * A_s.shape[0] * EPS
    k = int(np.argmin(marg))
    if marg[k] > zero:
        return None
    lam = complex(modes[k])
    if dual:
        return (
            f"(A, C) is not detectable: the mode lambda = {lam:.6g} ({_what(discrete)}) is unobservable "
            f"(scaled PBH margin sigma_min([A' - lambda I, C']) = {marg[k]:.2g}, zero to working precision "
            f"(<= {zero:.1g})); no stabilizing filter Riccati solution exists"
        )
    return (
        f"(A, B) is not stabilizable: the mode lambda = {lam:.6g} ({_what(discrete)}) is uncontrollable "
        f"(scaled PBH margin sigma_min([A - lambda I, B]) = {marg[k]:.2g}, zero to working precision "
        f"(<= {zero:.1g})); no stabilizing Riccati solution exists"
    )


def pencil(A, B, Q, R, N, discrete: bool) -> tuple[np.ndarray, np.ndarray]:
    """``(H, J)``: the extended Hamiltonian / symplectic pencil ``H - lambda J`` (SciPy's construction).

    Its finite eigenvalues are the closed-loop poles of the stabilizing
    solution and their mirror images across the stability boundary.
    """
    n, m = B.shape
    dt = complex if np.iscomplexobj(A) else float
    H = np.zeros((2 * n + m, 2 * n + m), dtype=dt)
    J = np.zeros_like(H)
    NH = N.conj().T
    if discrete:
        H[:n, :n], H[:n, 2 * n:] = A, B
        H[n:2 * n, :n], H[n:2 * n, n:2 * n], H[n:2 * n, 2 * n:] = -Q, np.eye(n), -N
        H[2 * n:, :n], H[2 * n:, 2 * n:] = NH, R
        J[:n, :n], J[n:2 * n, n:2 * n], J[2 * n:, n:2 * n] = np.eye(n), A.conj().T, -B.conj().T
    else:
        H[:n, :n], H[:n, 2 * n:] = A, B
        H[n:2 * n, :n], H[n:2 * n, n:2 * n], H[n:2 * n, 2 * n:] = -Q, -A.conj().T, -N
        H[2 * n:, :n], H[2 * n:, n:2 * n], H[2 * n:, 2 * n:] = NH, B.conj().T, R
        J[:2 * n, :2 * n] = np.eye(2 * n)
    return H, J


def _pencil_eigenvalues(A, B, Q, R, N, discrete: bool) -> np.ndarray:
    """Finite eigenvalues of the Hamiltonian matrix / symplectic pencil."""
    H, J = pencil(A, B, Q, R, N, discrete)
    ev = sla.eigvals(H, J)
    return ev[np.isfinite(ev)]


def _unseen_boundary_mode(A_s, B_s, Q_s, R_s, N_s, *, discrete: bool, dual: bool) -> str | None:
    """A mode of ``A - B R^-1 N^H`` on the boundary that ``Q - N R^-1 N^H`` does not weight."""
    RiNh = np.linalg.lstsq(R_s, N_s.conj().T, rcond=None)[0]
    Ar = A_s - B_s @ RiNh
    Qr = Q_s - N_s @ RiNh
    w, V = np.linalg.eig(Ar)
    qn = max(float(np.linalg.norm(Qr)), TINY)
    for k, lam in enumerate(w):
        d = abs(abs(lam) - 1.0) if discrete else abs(lam.real) / max(1.0, abs(lam))
        if d > BOUNDARY_REL:
            continue
        v = V[:, k]
        if abs(complex(np.conj(v) @ Qr @ v)) / qn > BOUNDARY_REL:
            continue
        where = "unit circle" if discrete else "imaginary axis"
        seen = "is not excited by the process noise (G Q G')" if dual else "is unobservable from Q (Q - N R^-1 N')"
        return f"the mode lambda = {complex(lam):.6g} lies on the {where} and {seen}, so no stabilizing solution exists"
    return None


def diagnose(A_s, B_s, Q_s, R_s, N_s, *, discrete: bool, dual: bool) -> str | None:
    """Name the existence condition that fails: a weakly controllable unstable mode, or pencil
    eigenvalues on the stability boundary (so no stabilizing solution exists)."""
    ev = np.linalg.eigvals(A_s)
    modes = unstable_modes(ev, discrete)
    weak = ""
    if modes.size:
        marg = pbh_margins(A_s, B_s, modes)
        k = int(np.argmin(marg))
        weak = (
            f"; the least {'observable' if dual else 'controllable'} unstable mode is lambda = "
            f"{complex(modes[k]):.6g} (scaled PBH margin {marg[k]:.2g})"
        )
    blind = _unseen_boundary_mode(A_s, B_s, Q_s, R_s, N_s, discrete=discrete, dual=dual)
    if blind:
        return blind + weak
    try:
        pe = _pencil_eigenvalues(A_s, B_s, Q_s, R_s, N_s, discrete)
    except (np.linalg.LinAlgError, ValueError):  # pragma: no cover - QZ failure
        return weak[2:] or None
    scale = max(1.0, float(np.max(np.abs(pe)))) if pe.size else 1.0
    dist = np.abs(np.abs(pe) - 1.0) if discrete else np.abs(pe.real) / scale
    on = pe[dist <= BOUNDARY_REL]
    if on.size:
        where = "unit circle" if discrete else "imaginary axis"
        name = "symplectic pencil" if discrete else "Hamiltonian matrix"
        shown = ", ".join(f"{complex(z):.6g}" for z in on[:4])
        cause = (
            "a mode on it that the noise does not excite" if dual else "a mode on it that Q does not see"
        )
        return (
            f"the {name} has {on.size} eigenvalue(s) on the {where} to working precision ({shown}; "
            f"within sqrt(eps) = {BOUNDARY_REL:.1g}), typically {cause}, so no stabilizing solution "
            "exists" + weak
        )
    return weak[2:] or None
