"""ZOH discretization and Van Loan integrals against 50-digit mpmath references.

Acceptance (issue 2 item 3): relative error <= 1e-12 against the exact ZOH on
every thesis model. The error measured here is component-wise (every entry
relative to its own size), stricter than a norm-wise error.
"""

from __future__ import annotations

import control
import numpy as np
import pytest
from lti_models import TS_DISK, continuous_models, disk_drive, goh, rpv
from lti_mp import rel_entrywise, van_loan_exact, zoh_exact
from scipy.integrate import quad_vec
from scipy.linalg import expm

from dvsc.errors import DimensionError, InputError
from dvsc.lti import c2d, c2d_delay, c2d_sys, state_scaling, van_loan
from dvsc.lti import expm1_scaled

MODELS = continuous_models()


@pytest.mark.parametrize("name", sorted(MODELS))
def test_c2d_matches_mpmath_entrywise(name):
    A, B, ts = MODELS[name]
    S_ex, Ad_ex, Bd_ex = zoh_exact(A, B, ts)
    Ad, Bd = c2d(A, B, ts)
    n, m = B.shape
    assert rel_entrywise(Ad, Ad_ex) <= 1e-12
    assert rel_entrywise(Bd, Bd_ex) <= 1e-12
    # e^{M} - I itself is accurate entry by entry (the diagonal's departure from 1)
    M = np.zeros((n + m, n + m))
    M[:n, :n], M[:n, n:] = A * ts, B * ts
    assert rel_entrywise(expm1_scaled(M)[:n, :n], S_ex) <= 1e-12


def test_c2d_beats_plain_expm_on_windage():
    # measured: plain scipy expm of the block matrix loses ~4 digits (5e-12) on
    # the mismatched windage model (listing A.2), dvsc keeps 4e-16
    A, B, ts = MODELS["windage_mismatched"]
    _, Ad_ex, Bd_ex = zoh_exact(A, B, ts)
    n, m = B.shape
    M = np.zeros((n + m, n + m))
    M[:n, :n], M[:n, n:] = A * ts, B * ts
    raw = expm(M)
    err_raw = rel_entrywise(raw[:n, n:], Bd_ex)
    Ad, Bd = c2d(A, B, ts)
    assert rel_entrywise(Bd, Bd_ex) < 1e-14 < err_raw


def test_c2d_reproduces_eq_2_56_2_57():
    # eqs. 2.56, 2.57 (printed entries truncated, ERRATA): B to 4 digits
    Ag, Bg, _, _ = goh()
    Ad, Bd = c2d(Ag, Bg, TS_DISK)
    printed_B = np.array([3.774e-5, 7.731e-10, 1.042e-14, 1.047e-19])
    assert np.all(np.abs(Bd.ravel() - printed_B) / printed_B < 1e-3)
    assert Ad[0, 1] == pytest.approx(-3.685e3, rel=1e-3)  # printed -3.6e3 (truncated)
    assert Ad[3, 0] == pytest.approx(1.0417e-14, rel=1e-3)  # printed 1.0e-14


def test_c2d_reproduces_eq_5_7_with_errata():
    A, B, _ = disk_drive()
    Ad, Bd = c2d(A, B, TS_DISK)
    assert Ad[0, 1] == pytest.approx(4.00e-5, rel=5e-3)
    assert Ad[0, 2] == pytest.approx(7.90e-10, rel=5e-3)
    assert Ad[0, 3] == pytest.approx(1.04e-14, rel=5e-3)
    assert Ad[1, 3] == pytest.approx(7.73e-10, rel=5e-3)  # ERRATA: printed 7.73e-9
    assert Ad[3, 1] == pytest.approx(-7.37e3, rel=5e-3)
    # ERRATA: eq. 5.8 is printed exactly 10x too small
    assert Bd.ravel() == pytest.approx(10 * np.array([4.09e-5, 4.07e0, 3.02e5, 1.47e10]), rel=5e-3)


def test_c2d_sys_keeps_C_D_and_sets_dt():
    A, B, C = rpv()
    sys = control.ss(A, B, C, np.zeros((2, 2)))
    sd = c2d_sys(sys, 1e-4)
    Ad, Bd = c2d(A, B, 1e-4)
    assert sd.dt == 1e-4
    np.testing.assert_array_equal(sd.A, Ad)
    np.testing.assert_array_equal(sd.B, Bd)
    np.testing.assert_array_equal(sd.C, C)
    with pytest.raises(InputError, match="continuous"):
        c2d_sys(sd, 1e-4)


def _delay_reference(A, B, ts, tau):
    """Exact delayed ZOH from mpmath: Bd1 = e^{A(ts-tau)} int_0^tau e^{As} ds B, Bd0 = int_0^{ts-tau}."""
    _, P1, G1 = zoh_exact(A, B, ts - tau)
    _, P2, G2 = zoh_exact(A, B, tau)
    return P1 @ P2, P1 @ G2, G1


@pytest.mark.parametrize("frac", [0.0, 0.3, 0.9])
def test_c2d_delay_against_reference_and_simulation(frac):
    A, B, ts = MODELS["windage"]
    tau = frac * ts
    Aa, Ba = c2d_delay(A, B, ts, tau)
    n, m = B.shape
    assert Aa.shape == (n + m, n + m) and Ba.shape == (n + m, m)
    if frac == 0:
        Ad, Bd = c2d(A, B, ts)
        np.testing.assert_array_equal(Aa[:n, :n], Ad)
        np.testing.assert_array_equal(Ba[:n], Bd)
        assert not np.any(Aa[:n, n:])
    else:
        Ad_ref, B1_ref, B0_ref = _delay_reference(A, B, ts, tau)
        assert rel_entrywise(Aa[:n, n:], B1_ref) <= 1e-12
        assert rel_entrywise(Ba[:n], B0_ref) <= 1e-12
        assert np.max(np.abs(Aa[:n, :n] - Ad_ref) / np.abs(Ad_ref)) <= 1e-12
    np.testing.assert_array_equal(Ba[n:], np.eye(m))
    assert not np.any(Aa[n:])


def test_c2d_delay_rejects_bad_tau():
    A, B, ts = MODELS["goh"]
    with pytest.raises(InputError, match=r"tau must satisfy 0 <= tau < ts"):
        c2d_delay(A, B, ts, ts)
    with pytest.raises(InputError, match=r"tau must satisfy"):
        c2d_delay(A, B, ts, -1e-9)


@pytest.mark.parametrize("name", ["disk_drive", "windage_mismatched", "rpv_augmented"])
def test_van_loan_matches_mpmath(name):
    A, B, ts = MODELS[name]
    W = B @ B.T
    Qd = van_loan(A, B, np.eye(B.shape[1]), ts)
    ref = van_loan_exact(A, W, ts)
    # compare in the scaled coordinates where all entries are of one size
    T = state_scaling(A, B)
    Qs, Rs = Qd / T[:, None] / T[None, :], ref / T[:, None] / T[None, :]
    assert np.max(np.abs(Qs - Rs)) <= 1e-12 * np.max(np.abs(Rs))
    # and entry by entry (no entry of the Gramian integral vanishes here)
    assert rel_entrywise(Qd, ref) <= 1e-10
    np.testing.assert_array_equal(Qd, Qd.T)


def test_van_loan_matches_quadrature():
    # RPV, G = I, Q = a random PSD matrix: quad_vec of e^{As} G Q G' e^{A's}
    A, _, _ = rpv()
    rng = np.random.default_rng(1)
    Gm = rng.standard_normal((6, 3))
    Qm = np.diag([1.0, 2.0, 0.5])
    ts = 1e-2
    Qd = van_loan(A, Gm, Qm, ts)
    W = Gm @ Qm @ Gm.T
    quad, err = quad_vec(lambda s: expm(A * s) @ W @ expm(A.T * s), 0.0, ts, epsabs=0, epsrel=1e-13, norm="max")
    assert np.max(np.abs(Qd - quad)) <= 1e-12 * np.max(np.abs(quad))


def test_van_loan_identity_G_default():
    A, B, ts = MODELS["goh"]
    Qm = np.diag([1.0, 2.0, 3.0, 4.0])
    np.testing.assert_array_equal(van_loan(A, None, Qm, ts), van_loan(A, np.eye(4), Qm, ts))


def test_discretize_input_errors():
    A, B, ts = MODELS["goh"]
    with pytest.raises(DimensionError, match="B has 1 row; A is 4x4, so B needs 4 rows"):
        c2d(A, B.T, ts)
    with pytest.raises(DimensionError, match="A must be square; got 3x4"):
        c2d(A[:3], B, ts)
    with pytest.raises(InputError, match="ts must be > 0"):
        c2d(A, B, 0.0)
    Abad = A.copy()
    Abad[1, 1] = np.nan
    with pytest.raises(InputError, match=r"A must be finite; entry \(1, 1\) is nan"):
        c2d(Abad, B, ts)
    with pytest.raises(DimensionError, match="Q must have 4 rows"):
        van_loan(A, np.eye(4), np.eye(3), ts)


def test_c2d_stiff_and_large_norm_agree_with_expm():
    # far outside the thesis regime: many squarings; must still agree with SciPy norm-wise
    A = np.array([[-1e6, 1.0, 0.0], [0.0, -1.0, 1e3], [0.0, 0.0, -5e2]])
    B = np.array([[1.0], [0.0], [1.0]])
    for ts in (1e-3, 1.0, 30.0):
        Ad, Bd = c2d(A, B, ts)
        M = np.zeros((4, 4))
        M[:3, :3], M[:3, 3:] = A * ts, B * ts
        E = expm(M)
        assert np.linalg.norm(Ad - E[:3, :3]) <= 1e-12 * max(1.0, np.linalg.norm(E[:3, :3]))
        assert np.linalg.norm(Bd - E[:3, 3:]) <= 1e-12 * max(1.0, np.linalg.norm(E[:3, 3:]))
    # oscillatory with a large norm (100 squarings would be wrong without care)
    A = np.array([[0.0, 1.0], [-1e8, 0.0]])
    Ad, Bd = c2d(A, np.array([[0.0], [1.0]]), 1e-2)
    w = 1e4
    np.testing.assert_allclose(Ad, [[np.cos(w * 1e-2), np.sin(w * 1e-2) / w], [-w * np.sin(w * 1e-2), np.cos(w * 1e-2)]], rtol=1e-9, atol=1e-12)
