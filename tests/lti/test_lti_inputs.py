"""Typed errors and no coercion (issue 16.5): every public dvsc.lti function refuses bad arguments
with a DimensionError / InputError whose message names the argument; and python-control interop."""

from __future__ import annotations

import control
import numpy as np
import pytest

from dvsc.errors import DimensionError, InputError
from dvsc.lti import (
    balance,
    balance_vector,
    c2d,
    c2d_delay,
    c2d_sys,
    care,
    controllability_margin,
    dare,
    dlqe,
    dlqr,
    expm1_scaled,
    expm_scaled,
    left_eigenvector,
    lqe,
    lqed,
    lqr,
    lqrd,
    match_poles,
    observability_margin,
    place,
    riccati_residual,
    state_scaling,
    tf2ss,
    van_loan,
)

A2 = np.array([[0.0, 1.0], [-2.0, -3.0]])
B2 = np.array([[0.0], [1.0]])
C2 = np.array([[1.0, 0.0]])
I2 = np.eye(2)
R1 = np.eye(1)
AD = np.array([[0.9, 0.1], [0.0, 0.8]])

# (call, error type, text the message must contain: the argument's name and what is wrong)
CASES = {
    "margin-modes-bogus": (lambda: controllability_margin(A2, B2, modes="bogus"), InputError,
                           "modes must be one of 'all', 'unstable_discrete', 'unstable_continuous'"),
    "obs-margin-modes-bogus": (lambda: observability_margin(A2, C2, modes=3), InputError, "modes must be one of"),
    "tf2ss-column-num": (lambda: tf2ss([[1], [2]], [1, 2]), DimensionError, "num must be one polynomial"),
    "tf2ss-matrix-den": (lambda: tf2ss([1.0], [[1.0, 2.0], [3.0, 4.0]]), DimensionError, "den must be one polynomial"),
    "tf2ss-text": (lambda: tf2ss("1 2", [1.0, 2.0]), InputError, "num must be a numeric vector"),
    "tf2ss-complex": (lambda: tf2ss([1.0], [1.0, 1j]), InputError, "den must be real"),
    "van_loan-negative-Q": (lambda: van_loan(A2, None, -I2, 0.1), InputError, "Q must be positive semi-definite"),
    "van_loan-asymmetric-Q": (lambda: van_loan(A2, None, [[1.0, 1.0], [0.0, 1.0]], 0.1), InputError,
                              "Q (a noise intensity) must be symmetric"),
    "van_loan-G-shape": (lambda: van_loan(A2, np.ones((3, 1)), R1, 0.1), DimensionError, "G has 3 rows"),
    "c2d-ts-text": (lambda: c2d(A2, B2, "0.1"), InputError, "ts must be a real number; got the text"),
    "c2d-ts-complex": (lambda: c2d(A2, B2, 0.1 + 0.1j), InputError, "ts must be a real number; got the complex"),
    "c2d-ts-bool": (lambda: c2d(A2, B2, True), InputError, "ts must be a real number; got bool"),
    "c2d-ts-negative": (lambda: c2d(A2, B2, -1.0), InputError, "ts must be > 0"),
    "c2d-A-text": (lambda: c2d("A", B2, 0.1), InputError, "A must be a numeric matrix"),
    "c2d-A-complex": (lambda: c2d(A2 * 1j, B2, 0.1), InputError, "A must be real"),
    "c2d-B-rows": (lambda: c2d(A2, np.ones((3, 1)), 0.1), DimensionError, "B has 3 rows"),
    "c2d-system": (lambda: c2d(control.ss(A2, B2, C2, 0), B2, 0.1), InputError, "A must be a numeric matrix"),
    "c2d_sys-array": (lambda: c2d_sys(A2, 0.1), InputError, "sys must be a continuous control.StateSpace"),
    "c2d_sys-discrete": (lambda: c2d_sys(control.ss(AD, B2, C2, 0, 0.1), 0.1), InputError,
                         "sys must be a continuous system"),
    "c2d_sys-ts-text": (lambda: c2d_sys(control.ss(A2, B2, C2, 0), "0.1"), InputError, "ts must be a real number"),
    "c2d_delay-tau-text": (lambda: c2d_delay(A2, B2, 0.1, "0.05"), InputError, "tau must be a real number"),
    "c2d_delay-tau-complex": (lambda: c2d_delay(A2, B2, 0.1, 0.05j), InputError, "tau must be a real number"),
    "c2d_delay-tau-range": (lambda: c2d_delay(A2, B2, 0.1, 0.1), InputError, "tau must satisfy 0 <= tau < ts"),
    "expm-text": (lambda: expm_scaled("M"), InputError, "M must be a numeric matrix"),
    "expm-complex": (lambda: expm_scaled([[1j]]), InputError, "M must be real"),
    "expm1-not-square": (lambda: expm1_scaled(np.ones((2, 3))), DimensionError, "M must be square"),
    "lqr-tol-text": (lambda: lqr(A2, B2, I2, R1, tol="1e-10"), InputError, "tol must be a real number"),
    "lqr-tol-negative": (lambda: lqr(A2, B2, I2, R1, tol=-1.0), InputError, "tol must be > 0"),
    "lqr-Q-text": (lambda: lqr(A2, B2, "Q", R1), InputError, "Q must be a numeric matrix"),
    "lqr-R-missing": (lambda: lqr(A2, B2, I2), InputError, "lqr needs (A, B, Q, R[, N]) or (sys, Q, R[, N])"),
    "lqr-X0-shape": (lambda: lqr(A2, B2, I2, R1, X0=np.eye(3)), DimensionError, "X0 must have 2 rows"),
    "lqr-X0-asymmetric": (lambda: lqr(A2, B2, I2, R1, X0=[[1.0, 2.0], [0.0, 1.0]]), InputError,
                          "X0 must be symmetric"),
    "lqr-discrete-system": (lambda: lqr(control.ss(AD, B2, C2, 0, 0.1), I2, R1), InputError,
                            "the plant must be a continuous system"),
    "dlqr-continuous-system": (lambda: dlqr(control.ss(A2, B2, C2, 0), I2, R1), InputError,
                               "the plant must be a discrete system"),
    "dlqr-system-and-B": (lambda: dlqr(control.ss(AD, B2, C2, 0, 0.1), B=B2, Q=I2, R=R1), InputError,
                          "do not also pass B"),
    "dlqr-N-shape": (lambda: dlqr(AD, B2, I2, R1, N=np.ones((1, 2))), DimensionError, "N is 1x2; it must be 2x1"),
    "lqrd-complex": (lambda: lqrd(A2, B2, I2 * (1 + 1j), R1, 0.1), InputError, "Q must be real"),
    "lqrd-ts-text": (lambda: lqrd(A2, B2, I2, R1, "0.1"), InputError, "ts must be a real number"),
    "care-dual-not-bool": (lambda: care(A2, B2, I2, R1, dual="yes"), InputError, "dual must be True or False"),
    "dare-R-shape": (lambda: dare(AD, B2, I2, I2), DimensionError, "R is 2x2; B has 1 column(s)"),
    "dare-tol-complex": (lambda: dare(AD, B2, I2, R1, tol=1e-10j), InputError, "tol must be a real number"),
    "riccati_residual-discrete": (lambda: riccati_residual(AD, B2, I2, R1, I2, discrete="yes"), InputError,
                                  "discrete must be True or False"),
    "riccati_residual-X-shape": (lambda: riccati_residual(AD, B2, I2, R1, np.eye(3), discrete=True),
                                 DimensionError, "X must have 2 rows"),
    "lqe-Q-text": (lambda: lqe(A2, I2, C2, "Q", R1), InputError, "Q must be a numeric matrix"),
    "lqe-R-complex": (lambda: lqe(A2, I2, C2, I2, [[1j]]), InputError, "R must be real"),
    "lqe-Q-indefinite": (lambda: lqe(A2, I2, C2, -I2, R1), InputError,
                         "Q (process noise covariance) must be positive semi-definite"),
    "dlqe-G-shape": (lambda: dlqe(AD, np.ones((3, 2)), C2, I2, R1), DimensionError, "G has 3 rows"),
    "dlqe-missing": (lambda: dlqe(AD, I2, C2), InputError, "dlqe needs (A, G, C, Q, R) or (sys, Q, R)"),
    "lqed-ts-complex": (lambda: lqed(A2, I2, C2, I2, R1, 0.1j), InputError, "ts must be a real number"),
    "place-poles-text": (lambda: place(AD, B2, "0.5 0.6"), InputError, "poles must be a vector of numbers"),
    "place-tol-text": (lambda: place(AD, B2, [0.5, 0.6], tol="1e-8"), InputError, "tol must be a real number"),
    "place-two-inputs": (lambda: place(AD, np.ones((2, 2)), [0.5, 0.6]), DimensionError, "place is single-input"),
    "place-A-complex": (lambda: place(AD * 1j, B2, [0.5, 0.6]), InputError, "A must be real"),
    "match_poles-sizes": (lambda: match_poles([0.5, 0.6], [0.5]), DimensionError, "requested has 2 poles"),
    "match_poles-text": (lambda: match_poles("0.5", [0.5]), InputError, "requested must be a vector of numbers"),
    "left_eigenvector-lam-text": (lambda: left_eigenvector(AD, "0.9"), InputError, "lam must be a number; got the text"),
    "left_eigenvector-tol": (lambda: left_eigenvector(AD, 0.9, tol=0.0), InputError, "tol must be > 0"),
    "left_eigenvector-B": (lambda: left_eigenvector(AD, 0.9, B=np.ones(3)), DimensionError, "B must be an n-vector"),
    "state_scaling-text": (lambda: state_scaling("A"), InputError, "A must be a numeric matrix"),
    "state_scaling-C-columns": (lambda: state_scaling(A2, C=np.ones((1, 3))), DimensionError, "C has 3 columns"),
    "balance-inputs-flag": (lambda: balance(A2, B2, inputs="yes"), InputError, "inputs must be True or False"),
    "balance-inputs-without-B": (lambda: balance(A2, inputs=True), InputError, "inputs=True needs B"),
    "balance_vector-inf": (lambda: balance_vector([[np.inf]]), InputError, "M must be finite"),
}


@pytest.mark.parametrize("name", sorted(CASES))
def test_bad_argument_is_a_typed_error_naming_it(name):
    call, kind, text = CASES[name]
    with pytest.raises(kind) as info:
        call()
    assert text in str(info.value)


# ----------------------------------------------------------------------------- python-control interop


def test_c2d_sys_accepts_statespace_and_transfer_function():
    sd = c2d_sys(control.ss(A2, B2, C2, 0), 0.1)
    Ad, Bd = c2d(A2, B2, 0.1)
    np.testing.assert_array_equal(sd.A, Ad)
    np.testing.assert_array_equal(sd.B, Bd)
    assert sd.dt == 0.1
    tfd = c2d_sys(control.tf([1.0], [1.0, 3.0, 2.0]), 0.1)
    np.testing.assert_allclose(tfd.dcgain(), 0.5, rtol=1e-12)


def test_lqr_family_accepts_systems():
    sys_c = control.ss(A2, B2, C2, 0)
    np.testing.assert_array_equal(lqr(sys_c, I2, R1).K, lqr(A2, B2, I2, R1).K)
    sys_d = control.ss(AD, B2, C2, 0, 0.1)
    np.testing.assert_array_equal(dlqr(sys_d, I2, R1).K, dlqr(AD, B2, I2, R1).K)
    np.testing.assert_array_equal(lqrd(sys_c, I2, R1, 0.1).K, lqrd(A2, B2, I2, R1, 0.1).K)
    # as python-control's lqe: G = sys.B, C = sys.C
    np.testing.assert_array_equal(lqe(sys_c, R1, R1).L, lqe(A2, B2, C2, R1, R1).L)
    np.testing.assert_array_equal(dlqe(sys_d, R1, R1).M, dlqe(AD, B2, C2, R1, R1).M)
    np.testing.assert_array_equal(lqed(sys_c, R1, R1, 0.1).M, lqed(A2, B2, C2, R1, R1, 0.1).M)
