"""SciPy's own algebraic Riccati test set (CAREX / DAREX, 39 cases) through care/dare and lqr/dlqr.

Every case with a stabilizing solution must be solved with a relative residual
(an upper bound, evaluated in double-double) no larger than SciPy's own
solution's residual (the same definition, evaluated the same way) or below
1e-12; the case without one must be refused with a RiccatiError naming why.
Case data: tests/lti/lti_are_cases.py (copied from SciPy, BSD licence).

What each case is (``NOTES``; SciPy's xfail reason where it has one):
"""

from __future__ import annotations

import warnings

import mpmath as mp
import numpy as np
import pytest
import scipy.linalg as sla
from lti_are_cases import care_cases, dare_cases

from dvsc._tol import RICCATI_RESIDUAL_MAX
from dvsc.errors import RiccatiError
from dvsc.lti import care, dare, dlqe, dlqr, lqe, lqr, riccati_residual

CARE = care_cases()
DARE = dare_cases()

#: The accuracy every solved case must reach when SciPy's residual is larger (relative).
RESIDUAL_TARGET = 1e-12
#: SciPy's own solve is run for the comparison up to this order (all cases but carex #20).
SCIPY_MAX_ORDER = 100

#: Per case: what is special. "refused" marks the one case without a stabilizing solution.
NOTES = {
    ("care", 2): "carex #3: Q (given to 3 digits) slightly indefinite, smallest eigenvalue -5e-4",
    ("care", 3): "carex #4: Q indefinite (eigenvalue -0.137)",
    ("care", 6): "carex #7: SciPy xfail 'Bad residual accuracy'",
    ("care", 7): "carex #8: R nearly singular (eigenvalue 5e-7)",
    ("care", 10): "refused: carex #11, Q indefinite; the unique solution X = [[2, 1], [1, 1]] puts the closed-loop "
    "poles exactly at +-i (test_care_10_has_no_stabilizing_solution)",
    ("care", 11): "carex #12: SciPy xfail 'Bad Residual Accuracy' (SciPy 3.6e-4)",
    ("care", 12): "carex #13: badly scaled; PBH margin 1.8e-13 of the mode at 0, yet stabilizable",
    ("care", 13): "refused: carex #14, closed-loop poles 5e-13 from the imaginary axis, below the sqrt(eps) "
    "margin that can be told from the boundary (test_care_13_is_refused_though_its_exact_poles_are_stable)",
    ("care", 16): "carex #17: SciPy xfail 'Bad Residual Accuracy' (SciPy 1e-7)",
    ("care", 18): "carex #19: SciPy xfail; SciPy raises (Hamiltonian eigenvalues too close to the axis)",
    ("care", 19): "carex #20, n = 421: SciPy xfail 'Bad Residual Accuracy' (3.8e-5 measured; not re-run)",
    ("dare", 0): "complex A",
    ("dare", 1): "complex B",
    ("dare", 2): "complex Q, R",
    ("dare", 6): "darex #3: R = 0 (R + B'XB nonsingular)",
    ("dare", 7): "darex #4: R singular, Q indefinite",
    ("dare", 15): "darex #12: 'numerically least accurate example'",
    ("dare", 18): "darex #15: n = 100 shift; the exact gain is 0",
}
__doc__ += "\n".join(f"\n* {kind} {j}: {text}" for (kind, j), text in sorted(NOTES.items()))

REFUSED = {("care", 10), ("care", 13)}


def _arrays(case):
    a, b, q, r, _ = case
    return tuple(np.atleast_2d(np.asarray(x)) for x in (a, b, q, r))


def _scipy_residual(a, b, q, r, discrete: bool) -> float:
    """SciPy's solution's relative residual (our definition, evaluated as an upper bound); inf if SciPy fails."""
    try:
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            X = (sla.solve_discrete_are if discrete else sla.solve_continuous_are)(a, b, q, r)
    except (np.linalg.LinAlgError, ValueError):
        return float("inf")
    return riccati_residual(a, b, q, r, X, discrete=discrete)


def _params():
    out = []
    for kind, cases in (("care", CARE), ("dare", DARE)):
        for j in range(len(cases)):
            marks = [pytest.mark.slow] if (kind, j) == ("care", 19) else []
            out.append(pytest.param(kind, j, id=f"{kind}-{j}", marks=marks))
    return out


@pytest.mark.parametrize("kind,j", _params())
def test_scipy_are_case(kind, j, capsys):
    discrete = kind == "dare"
    a, b, q, r = _arrays((DARE if discrete else CARE)[j])
    solver = dare if discrete else care
    if (kind, j) in REFUSED:
        with pytest.raises(RiccatiError, match="not stabilizing.*imaginary axis, below sqrt\\(eps\\)"):
            solver(a, b, q, r)
        return
    sol = solver(a, b, q, r)
    # SciPy's solve of carex #20 (n = 421) takes 5-25 s here; there the stronger criterion (our
    # residual below RESIDUAL_TARGET) is checked without it (SciPy measured 3.8e-5 while developing)
    big = a.shape[0] > SCIPY_MAX_ORDER
    theirs = float("nan") if big else _scipy_residual(a, b, q, r, discrete)
    with capsys.disabled():
        print(
            f"\n[ARE] {kind} {j:2d} n={a.shape[0]:3d}: dvsc {sol.residual_original:.1e} (scaled {sol.residual:.1e}), "
            f"scipy {theirs:.1e}, condition {sol.condition:.1e}, forward error {sol.forward_error:.1e}, "
            f"{sol.newton_steps} step(s)"
        )
    # the residual of the returned X in the caller's coordinates; the scaled one meets the tolerance
    assert sol.residual_original <= (RESIDUAL_TARGET if big else max(theirs, RESIDUAL_TARGET))
    assert sol.residual <= RICCATI_RESIDUAL_MAX
    poles = sol.poles
    assert np.all(np.abs(poles) < 1) if discrete else np.all(poles.real < 0)
    # the gain is the one of the returned X
    G = r + b.conj().T @ sol.X @ b if discrete else r
    L = b.conj().T @ sol.X @ a if discrete else b.conj().T @ sol.X
    np.testing.assert_allclose(G @ sol.K, L, rtol=1e-8, atol=1e-8 * np.abs(L).max() + 1e-300)
    # LQR on top: every case has R > 0 (CARE) or R >= 0 with R + B'XB > 0 (DARE). (Skipped for
    # carex #20, n = 421, to keep the suite short: the same solver path, with the LQR weight checks.)
    if a.shape[0] <= 100:
        lq = (dlqr if discrete else lqr)(a, b, q, r)
        np.testing.assert_allclose(lq.P, sol.X, rtol=1e-10, atol=1e-10 * np.abs(sol.X).max())


def _psd(q) -> bool:
    return bool(np.linalg.eigvalsh(0.5 * (q + q.conj().T))[0] >= 0)


#: The filter variant runs on the cases up to this order (the larger ones repeat the same solver path).
FILTER_MAX_ORDER = 10


@pytest.mark.parametrize("kind,j", [(k, j) for k, c in (("care", CARE), ("dare", DARE)) for j in range(len(c))
                                    if (k, j) not in REFUSED and np.shape(c[j][0])[0] <= FILTER_MAX_ORDER])
def test_scipy_are_case_as_kalman_filter(kind, j):
    """The dual filter problem (A', B' as C, Q as G Q G') gives the same solution, where Q is a covariance."""
    discrete = kind == "dare"
    a, b, q, r = _arrays((DARE if discrete else CARE)[j])
    if np.iscomplexobj(a) or np.iscomplexobj(b) or np.iscomplexobj(q) or np.iscomplexobj(r) or not _psd(q):
        pytest.skip("the filter needs real data and a positive semi-definite process noise covariance")
    if not discrete and not np.linalg.eigvalsh(r)[0] > 0:
        pytest.skip("lqe needs a positive definite measurement noise covariance")
    n = a.shape[0]
    X = (dare if discrete else care)(a, b, q, r).X
    k = (dlqe if discrete else lqe)(a.T, np.eye(n), b.T, q, r)
    np.testing.assert_allclose(k.P, X, rtol=1e-10, atol=1e-10 * np.abs(X).max())


def test_care_10_has_no_stabilizing_solution():
    """carex #11 (SciPy's case 10) is refused: X = [[2, 1], [1, 1]] solves it exactly, with closed loop
    A - B B'X = [[0, -1], [1, 0]] (poles +-i), and the Hamiltonian's eigenvalues are +-i, each double
    (checked at 50 digits), so no solution is stabilizing. (Newton from SciPy's solution drifts along
    the degenerate direction to poles a few 1e-8 inside; the contraction test and the margin test
    both see it.)"""
    a, b, q, r = _arrays(CARE[10])
    X = np.array([[2.0, 1.0], [1.0, 1.0]])
    np.testing.assert_array_equal(a.T @ X + X @ a - X @ b @ b.T @ X / r[0, 0] + q, np.zeros((2, 2)))
    np.testing.assert_array_equal(a - b @ b.T @ X, [[0.0, -1.0], [1.0, 0.0]])
    with mp.workdps(50):
        H = mp.matrix(np.block([[a, -b @ b.T], [-q, -a.T]]).tolist())
        ev = mp.eig(H, left=False, right=False)
        assert max(abs(mp.re(v)) for v in ev) < mp.mpf(10) ** -20
    with pytest.raises(RiccatiError, match=r"closed-loop pole -?[0-9.e-]+[+-]1j"):
        care(a, b, q, r)


def _care_newton_mp(a, b, q, r, X0, dps=60, steps=6):
    """Newton's method for the CARE in mpmath from X0 (Kronecker solves); returns X* and its closed-loop poles."""
    n = a.shape[0]
    with mp.workdps(dps):
        A, B, Q, R = (mp.matrix(np.asarray(x, float).tolist()) for x in (a, b, q, r))
        X = mp.matrix(np.asarray(X0, float).tolist())
        Ri = mp.inverse(R)
        for _ in range(steps):
            Ac = A - B * Ri * B.T * X
            Res = A.T * X + X * A - X * B * Ri * B.T * X + Q
            L = mp.zeros(n * n, n * n)
            for i in range(n):
                for jj in range(n):
                    for k in range(n):
                        L[i * n + jj, k * n + jj] += Ac.T[i, k]
                        L[i * n + jj, i * n + k] += Ac[k, jj]
            d = mp.lu_solve(L, mp.matrix([-Res[i, jj] for i in range(n) for jj in range(n)]))
            for i in range(n):
                for jj in range(n):
                    X[i, jj] += d[i * n + jj]
        poles = mp.eig(A - B * Ri * B.T * X, left=False, right=False)
        return np.array([[float(X[i, jj]) for jj in range(n)] for i in range(n)]), poles


def test_care_13_is_refused_though_its_exact_poles_are_stable():
    """carex #14 (SciPy's case 13) is refused, as the issue asks: its closed-loop poles lie 5e-13 left of
    the imaginary axis, far below the sqrt(eps) margin that can be told from the boundary. For the record
    (a 60-digit Newton reference from SciPy's solution): the exact poles are -5.00000000000375e-13 +-
    0.9999999999995i, so the exact data do have a stabilizing solution; SciPy's X is 4.7e-4 off it."""
    a, b, q, r = _arrays(CARE[13])
    with pytest.raises(RiccatiError, match="5e-13 .*below sqrt"):
        care(a, b, q, r)
    Xsp = sla.solve_continuous_are(a, b, q, r)
    Xs, poles = _care_newton_mp(a, b, q, r, Xsp)
    assert all(-mp.mpf("5.1e-13") < mp.re(p) < -mp.mpf("4.9e-13") for p in poles if abs(mp.im(p)) > 0.5)
    assert np.linalg.norm(Xsp - Xs) / np.linalg.norm(Xs) > 1e-5
