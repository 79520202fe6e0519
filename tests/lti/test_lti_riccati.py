"""Checked Riccati solutions at the thesis' extreme weights (issue 2 item 3).

Acceptance: Chapter 5 dlqr (Q = rho C'C, R = 1) for every decade rho = 1 ... 1e18
and RPV lqr (Q = Caug'Caug, R = rho I) down to rho = 1e-15, relative residual
<= 1e-10, closed loop stable. The residual is also re-evaluated at 50 digits
(mpmath) on the returned P in the original coordinates, so that a residual
that floating point under-reports would be caught.
"""

from __future__ import annotations

import json
import warnings

import numpy as np
import pytest
import scipy.linalg as sla
from lti_models import TS_DISK, TS_RPV, disk_drive, rpv_augmented
from lti_mp import care_residual_mp, dare_residual_mp
from scipy.integrate import quad_vec
from scipy.linalg import expm

from dvsc.errors import DimensionError, InputError, RiccatiError
from dvsc.lti import c2d, care, dare, dlqr, lqr, lqrd, riccati_residual


@pytest.fixture(scope="module")
def chapter5():
    A, B, C = disk_drive()
    Ad, Bd = c2d(A, B, TS_DISK)
    return Ad, Bd, C


@pytest.mark.parametrize("k", range(0, 19))
def test_chapter5_dlqr_every_decade(chapter5, k):
    A, B, C = chapter5
    rho = 10.0**k
    Q = rho * C.T @ C
    res = dlqr(A, B, Q, 1.0)
    assert res.discrete
    assert res.residual <= 1e-10
    assert res.residual_original <= 1e-10
    assert np.max(np.abs(res.poles)) < 1 and res.stability_margin > 0
    np.testing.assert_allclose(res.poles, np.linalg.eigvals(A - B @ res.K), rtol=1e-6, atol=1e-9)
    # the residual of the returned (rounded) P, in original coordinates, at 50 digits
    assert dare_residual_mp(A, B, Q, np.eye(1), res.P) <= 1e-10
    # the gain satisfies its defining equation K = (R + B'PB)^-1 B'PA
    K_def = np.linalg.solve(1.0 + B.T @ res.P @ B, B.T @ res.P @ A)
    np.testing.assert_allclose(res.K, K_def, rtol=1e-8)


@pytest.mark.parametrize("rho", [1e-1, 1e-5, 1e-10, 1e-15])
def test_rpv_lqr_cheap_control(rho):
    A, B, C = rpv_augmented()
    Q = C.T @ C
    R = rho * np.eye(2)
    res = lqr(A, B, Q, R)
    assert not res.discrete
    assert res.residual <= 1e-10
    assert res.residual_original <= 1e-10
    assert np.max(np.real(res.poles)) < 0
    assert care_residual_mp(A, B, Q, R, res.P) <= 1e-10
    np.testing.assert_allclose(res.K, np.linalg.solve(R, B.T @ res.P), rtol=1e-8, atol=1e-12 * np.abs(res.K).max())


def test_baseline_figures(chapter5, capsys):
    """Measure SciPy / python-control on the same problems (figures quoted in dvsc.lti.riccati)."""
    import control

    A, B, C = chapter5
    Z = np.zeros((4, 1))
    worst_scipy, worst_dvsc = 0.0, 0.0
    for k in range(19):
        Q = 10.0**k * C.T @ C
        X = sla.solve_discrete_are(A, B, Q, np.eye(1))
        worst_scipy = max(worst_scipy, riccati_residual(A, B, Q, 1.0, X, discrete=True))
        worst_dvsc = max(worst_dvsc, dlqr(A, B, Q, 1.0).residual)
    Aa, Ba, Ca = rpv_augmented()
    Q, R = Ca.T @ Ca, 1e-15 * np.eye(2)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        K_c, X_c, _ = control.lqr(Aa, Ba, Q, R)
    res_c = riccati_residual(Aa, Ba, Q, R, X_c, discrete=False)
    mine = lqr(Aa, Ba, Q, R)
    gain_err = np.linalg.norm(K_c - mine.K) / np.linalg.norm(mine.K)
    with capsys.disabled():
        print(
            f"\n[baseline] chapter 5 dlqr rho=1..1e18: scipy unscaled worst residual {worst_scipy:.2e}, "
            f"dvsc worst {worst_dvsc:.2e}\n[baseline] RPV lqr rho=1e-15: control.lqr residual "
            f"{res_c:.2e}, gain error {gain_err:.2f}; dvsc residual {mine.residual:.2e} "
            f"(first solve {mine.residual_initial:.2e}, {mine.newton_steps} Newton step(s))"
        )
    assert worst_dvsc <= 1e-10
    assert mine.residual <= 1e-10


def _lqrd_reference(A, B, Q, R, N, ts):
    """Qd, Nd, Rd by quadrature of Phi' Q Phi, Phi'(Q Gam + N), Gam'Q Gam + Gam'N + N'Gam + R."""
    n, m = B.shape
    F = np.zeros((n + m, n + m))
    F[:n, :n], F[:n, n:] = A, B
    W = np.block([[Q, N], [N.T, R]])

    def integrand(s):
        E = expm(F * s)
        return E.T @ W @ E

    val, _ = quad_vec(integrand, 0.0, ts, epsabs=0, epsrel=1e-13, norm="max")
    return val[:n, :n], val[:n, n:], val[n:, n:]


def test_lqrd_van_loan_against_quadrature():
    A, B, C = rpv_augmented()
    rng = np.random.default_rng(3)
    Q = C.T @ C + 0.01 * np.eye(8)
    R = np.diag([0.5, 2.0])
    N = 0.01 * rng.standard_normal((8, 2))
    ts = 0.05
    res = lqrd(A, B, Q, R, ts, N)
    Qd, Nd, Rd = _lqrd_reference(A, B, Q, R, N, ts)
    for got, ref in ((res.Qd, Qd), (res.Nd, Nd), (res.Rd, Rd)):
        assert np.max(np.abs(got - ref)) <= 1e-11 * np.max(np.abs(ref))
    Ad, Bd = c2d(A, B, ts)
    np.testing.assert_array_equal(res.Ad, Ad)
    direct = dlqr(Ad, Bd, res.Qd, res.Rd, res.Nd)
    np.testing.assert_allclose(res.K, direct.K, rtol=1e-12)
    assert res.discrete and res.residual <= 1e-10
    assert np.max(np.abs(np.linalg.eigvals(Ad - Bd @ res.K))) < 1


def test_lqrd_rpv_cheap_control_ts_1e_4():
    # listing B.2 as intended (ERRATA): continuous data into lqrd, ts = 1e-4
    A, B, C = rpv_augmented()
    for rho in (1e-1, 1e-5, 1e-10, 1e-15):
        res = lqrd(A, B, C.T @ C, rho * np.eye(2), TS_RPV)
        assert res.residual <= 1e-10, rho
        assert np.max(np.abs(res.poles)) < 1


def test_lqrd_tends_to_lqr_for_small_ts():
    A, B, C = rpv_augmented()
    Q, R = C.T @ C, np.eye(2)
    Kc = lqr(A, B, Q, R).K
    Kd = lqrd(A, B, Q, R, 1e-5).K
    assert np.linalg.norm(Kd - Kc) / np.linalg.norm(Kc) < 1e-3


def test_results_to_dict_is_json(chapter5):
    A, B, C = chapter5
    d = dlqr(A, B, 1e14 * C.T @ C, 1.0).to_dict()
    s = json.dumps(d)
    assert "residual" in d and isinstance(d["poles"][0], list)
    assert json.loads(s)["discrete"] is True


# ----------------------------------------------------------------------------- errors


def test_unstabilizable_pair_named():
    A = np.diag([1.5, 0.5])
    B = np.array([[0.0], [1.0]])
    with pytest.raises(RiccatiError, match=r"\(A, B\) is not stabilizable: the mode lambda = 1\.5"):
        dlqr(A, B, np.eye(2), 1.0)
    with pytest.raises(RiccatiError, match=r"not stabilizable.*Re\(lambda\) >= 0"):
        lqr(np.diag([1.0, -1.0]), B, np.eye(2), 1.0)


def test_uncontrollable_but_stable_mode_is_fine():
    A = np.diag([0.5, 1.2])
    B = np.array([[0.0], [1.0]])
    res = dlqr(A, B, np.eye(2), 1.0)
    assert res.residual <= 1e-12 and np.min(np.abs(res.poles - 0.5)) < 1e-12  # the uncontrollable mode stays


def test_unobservable_mode_on_unit_circle_named():
    # rotation on the unit circle, not weighted by Q: no stabilizing solution
    th = 0.3
    A = np.array([[np.cos(th), -np.sin(th)], [np.sin(th), np.cos(th)]])
    B = np.array([[0.0], [1.0]])
    with pytest.raises(RiccatiError, match="lies on the unit circle and is unobservable from Q"):
        dare(A, B, np.zeros((2, 2)), np.eye(1))


def test_weight_errors():
    A = np.array([[1.1, 1.0], [0.0, 0.9]])
    B = np.array([[0.0], [1.0]])
    with pytest.raises(InputError, match=r"R must be positive semi-definite; its smallest eigenvalue is -1"):
        dlqr(A, B, np.eye(2), -1.0)
    with pytest.raises(InputError, match=r"R must be positive definite; its smallest eigenvalue is 0"):
        lqr(A, np.hstack([B, B]), np.eye(2), np.diag([1.0, 0.0]))
    with pytest.raises(InputError, match="Q must be symmetric"):
        dlqr(A, B, np.array([[1.0, 1.0], [0.0, 1.0]]), 1.0)
    with pytest.raises(InputError, match="R must be symmetric"):
        dare(A, np.hstack([B, B]), np.eye(2), np.array([[1.0, 1.0], [0.0, 1.0]]))


def test_indefinite_weights_and_singular_R_are_solved():
    """Q need not be PSD and R may be singular when R + B'XB > 0 (CAREX 3/4/11, DAREX 3/4 are the
    published cases; here small ones whose stabilizing solution is checked through its definition)."""
    A = np.array([[1.1, 1.0], [0.0, 0.9]])
    B = np.array([[0.0], [1.0]])
    Q = np.diag([1.0, -1.0])
    res = dlqr(A, B, Q, 1.0)
    assert res.residual <= 1e-15 and np.max(np.abs(res.poles)) < 1
    G = 1.0 + B.T @ res.P @ B
    np.testing.assert_allclose(res.K, np.linalg.solve(G, B.T @ res.P @ A), rtol=1e-13)
    # singular R: two identical inputs, R = diag(1, 0); R + B'XB is positive definite
    B2 = np.hstack([B, B])
    res2 = dlqr(A, B2, np.eye(2), np.diag([1.0, 0.0]))
    assert res2.residual <= 1e-15 and np.max(np.abs(res2.poles)) < 1
    # [[Q, N], [N', R]] indefinite: still the stabilizing solution (completion of squares)
    res3 = dlqr(A, B, np.eye(2), 1.0, N=np.array([[2.0], [0.0]]))
    assert res3.residual <= 1e-15 and res3.stability_margin > 0


def test_shape_and_finiteness_errors():
    A = np.array([[1.1, 1.0], [0.0, 0.9]])
    B = np.array([[0.0], [1.0]])
    with pytest.raises(DimensionError, match="Q is 3x3; A is 2x2, so Q must be 2x2"):
        dlqr(A, B, np.eye(3), 1.0)
    with pytest.raises(DimensionError, match=r"R is 2x2; B has 1 column\(s\), so R must be 1x1"):
        lqr(A, B, np.eye(2), np.eye(2))
    with pytest.raises(DimensionError, match="B has 3 rows; A is 2x2, so B needs 2 rows"):
        dlqr(A, np.ones((3, 1)), np.eye(2), 1.0)
    with pytest.raises(DimensionError, match="A must be square; got 2x3"):
        lqr(np.ones((2, 3)), B, np.eye(2), 1.0)
    with pytest.raises(DimensionError, match="N is 1x2; it must be 2x1"):
        dlqr(A, B, np.eye(2), 1.0, N=np.ones((1, 2)))
    with pytest.raises(InputError, match=r"Q must be finite; entry \(0, 0\) is inf"):
        dlqr(A, B, np.diag([np.inf, 1.0]), 1.0)
    with pytest.raises(InputError, match=r"B must be finite"):
        dlqr(A, np.array([[np.nan], [1.0]]), np.eye(2), 1.0)
    with pytest.raises(InputError, match="ts must be > 0"):
        lqrd(A, B, np.eye(2), 1.0, -1.0)


def test_care_dare_return_checked_solutions():
    A = np.array([[0.0, 1.0], [2.0, -1.0]])
    B = np.array([[0.0], [1.0]])
    sc = care(A, B, np.eye(2), np.eye(1))
    X = sla.solve_continuous_are(A, B, np.eye(2), np.eye(1))
    np.testing.assert_allclose(sc.X, X, rtol=1e-12)
    assert sc.residual == pytest.approx(riccati_residual(A, B, np.eye(2), 1.0, sc.X, discrete=False) + 0, abs=1e-15)
    sd = dare(np.eye(2) + 0.1 * A, 0.1 * B, np.eye(2), np.eye(1))
    assert sd.discrete and sd.stability_margin > 0 and sd.residual <= 1e-14


def test_fallback_solvers_agree_with_scipy():
    """The doubling (DARE) and Bass + Kleinman (CARE) fallbacks, used when SciPy's ordered QZ fails."""
    from dvsc.lti._are_checks import check_problem
    from dvsc.lti._are_solve import _kleinman, _sda, scale_problem

    rng = np.random.default_rng(5)
    for _ in range(5):
        n, m = 4, 2
        A = rng.standard_normal((n, n))
        B = rng.standard_normal((n, m))
        Q = np.eye(n)
        R = np.diag([1.0, 2.0])
        N = 0.1 * rng.standard_normal((n, m))
        Ad = A / np.max(np.abs(np.linalg.eigvals(A))) * 1.2
        for disc, AA, fallback in ((True, Ad, _sda), (False, A, _kleinman)):
            s = scale_problem(check_problem(AA, B, Q, R, N, complex_ok=False))
            X_s = fallback(s)
            X = s.c * s.scaling.solution(X_s)
            ref = (sla.solve_discrete_are if disc else sla.solve_continuous_are)(AA, B, Q, R, s=N)
            np.testing.assert_allclose(X, ref, rtol=1e-9, atol=1e-12)


def test_result_plots_and_no_matplotlib_at_import(chapter5):
    import subprocess
    import sys

    code = "import sys, dvsc.lti; print('matplotlib' in sys.modules)"
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert out.stdout.strip() == "False"
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from dvsc.lti import dlqe, place

    A, B, C = chapter5
    fig = dlqr(A, B, 1e14 * C.T @ C, 1.0).plot()
    assert fig is plt.gcf()  # a pyplot-managed figure: plt.savefig sees it
    assert len(fig.axes[0].lines) >= 2  # unit circle + poles
    fig = place(A, B, [0.5, 0.6, 0.7, 0.8]).plot()
    assert fig.axes[0].get_legend() is not None
    fig = dlqe(A, np.diag([0.05, 0, 0, 0]), C, np.diag([1.0, 0, 0, 0]), 1.0).plot()
    assert fig.axes[0].get_title().startswith("dlqe")
    _, ax = plt.subplots()
    assert dare(A, B, 1e14 * C.T @ C, np.eye(1)).plot(ax) is ax.figure
    assert ax.get_title().startswith("DARE")
    plt.close("all")


def test_residual_tolerance_is_enforced(chapter5):
    A, B, C = chapter5
    with pytest.raises(RiccatiError, match=r"relative residual is .* the tolerance is 1e-30"):
        dlqr(A, B, 1e10 * C.T @ C, 1.0, tol=1e-30)


def test_ill_conditioned_coordinates_get_a_hint():
    """x = D U z with D = diag(2^k), |k| <= 20, after the rotation U: no diagonal scaling undoes it,
    the linearised equation's condition number exceeds 1/eps, Newton's corrections are noise,
    and the error says so (and what to do)."""
    rng = np.random.default_rng(5)
    n = int(rng.integers(2, 7))
    A = rng.standard_normal((n, n)) / np.sqrt(n)
    B = rng.standard_normal((n, 1))
    M = rng.standard_normal((n, n))
    Q = M @ M.T
    U, _ = np.linalg.qr(rng.standard_normal((n, n)))
    S = np.diag(2.0 ** rng.integers(-20, 21, n)) @ U
    Si = np.linalg.inv(S)
    assert dlqr(A, B, Q, 1.0).residual <= 1e-14
    with pytest.raises(RiccatiError, match="pose it in better-conditioned state coordinates"):
        dlqr(Si @ A @ S, Si @ B, S.T @ Q @ S, 1.0)
    # the same scaling applied *after* the rotation (x = U D z) is undone exactly by dvsc's scaling
    S2 = U @ np.diag(2.0 ** rng.integers(-20, 21, n))
    S2i = np.linalg.inv(S2)
    r2 = dlqr(S2i @ A @ S2, S2i @ B, S2.T @ Q @ S2, 1.0)
    assert r2.residual <= 1e-12


@pytest.mark.parametrize("k", [0, 6, 12, 18])
def test_lqrd_chapter5_continuous_cost(k):
    # continuous disk drive (listing C.1) with a continuous cost rho C'C, ts = 40e-6
    A, B, C = disk_drive()
    res = lqrd(A, B, 10.0**k * C.T @ C, 1.0, TS_DISK)
    assert res.residual <= 1e-10 and res.residual_original <= 1e-10
    assert np.max(np.abs(res.poles)) < 1
