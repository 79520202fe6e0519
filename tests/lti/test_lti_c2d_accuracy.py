"""c2d on strongly non-normal plants: accurate to 1e-12 against 60-digit mpmath, or flagged (issue 16.4).

Also: overflow is an error, never a NaN/inf result; the thesis models are not flagged.
"""

from __future__ import annotations

import warnings

import mpmath as mp
import numpy as np
import pytest
import scipy.linalg as sla
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st
from lti_models import continuous_models
from lti_mp import to_mp, to_np

from dvsc.errors import NumericalError
from dvsc.lti import AccuracyWarning, c2d, c2d_delay, expm1_scaled, expm_scaled, tf2ss, van_loan
from dvsc.lti.expm import ACCURACY

#: The accuracy c2d promises when it does not warn (dvsc.lti.expm.ACCURACY).
PROMISE = 1e-12
DPS = 60
SETTINGS = dict(max_examples=50, deadline=None, derandomize=True, suppress_health_check=[HealthCheck.too_slow])


def zoh_reference(A, B, ts, dps=DPS):
    """(Ad, Bd) from mpmath's expm of the block matrix at ``dps`` digits (A ts, B ts formed in double, as c2d does)."""
    n, m = B.shape
    with mp.workdps(dps):
        M = mp.zeros(n + m, n + m)
        At, Bt = to_mp(A * ts), to_mp(B * ts)
        for i in range(n):
            for j in range(n):
                M[i, j] = At[i, j]
            for j in range(m):
                M[i, n + j] = Bt[i, j]
        E = to_np(mp.expm(M))
    return E[:n, :n], E[:n, n:]


def rel(X, R):
    return float(np.linalg.norm(X - R) / np.linalg.norm(R))


@st.composite
def nonnormal_plants(draw):
    """Random plants far from normal: a Schur form with off-diagonal entries up to 1e4 times the
    eigenvalues, dense matrices of norm up to 100, or a stable diagonal seen through an
    ill-conditioned similarity (cond up to 1e3); sampling times 1e-3 ... 3."""
    seed = draw(st.integers(0, 2**32 - 1))
    kind = draw(st.sampled_from(["schur", "dense", "similar"]))
    rng = np.random.default_rng(seed)
    n = int(rng.integers(2, 7))
    m = int(rng.integers(1, 3))
    if kind == "schur":
        lam = rng.uniform(-5, 1, n) * 10 ** rng.uniform(-1, 2)
        T = np.diag(lam) + np.triu(rng.standard_normal((n, n)), 1) * 10 ** rng.uniform(0, 4)
        U, _ = np.linalg.qr(rng.standard_normal((n, n)))
        A = U @ T @ U.T
    elif kind == "dense":
        A = rng.standard_normal((n, n)) * 10 ** rng.uniform(-1, 2)
    else:
        S = rng.standard_normal((n, n)) * 10 ** rng.uniform(0, 3, n)[None, :]
        A = np.linalg.solve(S, np.diag(-(10 ** rng.uniform(-1, 2, n))) @ S)
    B = rng.standard_normal((n, m))
    ts = 10 ** rng.uniform(-3, 0.5)
    return A, B, ts


@settings(**SETTINGS)
@given(nonnormal_plants())
def test_c2d_accurate_or_flagged(plant):
    A, B, ts = plant
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        try:
            Ad, Bd = c2d(A, B, ts)
        except NumericalError:
            return  # overflow: refused, never a NaN/inf result
    flagged = any(issubclass(w.category, AccuracyWarning) for w in caught)
    assert np.all(np.isfinite(Ad)) and np.all(np.isfinite(Bd))
    if not flagged:
        Ar, Br = zoh_reference(A, B, ts)
        assert rel(Ad, Ar) <= PROMISE and rel(Bd, Br) <= PROMISE


def _hump_plant(coupling: float = 300.0):
    """A stable 5-state plant with off-diagonal couplings ``coupling`` x its eigenvalues (ts = 2): the
    squaring of e^{A ts / 2^k} amplifies round-off by the hump of ||e^{A t}||."""
    rng = np.random.default_rng(38)
    n = 5
    lam = -rng.uniform(0.5, 5, n)
    T = np.diag(lam) + np.triu(rng.standard_normal((n, n)), 1) * coupling
    U, _ = np.linalg.qr(rng.standard_normal((n, n)))
    return U @ T @ U.T, rng.standard_normal((n, 1)), 2.0


def test_hump_plant_that_scipy_gets_wrong():
    """Measured: SciPy's expm of the block matrix is 34x off (relative error 34), dvsc 1.1e-15, unflagged
    (the double-double squaring takes over when the bound in double is poor)."""
    A, B, ts = _hump_plant()
    Ar, Br = zoh_reference(A, B, ts)
    n = A.shape[0]
    M = np.zeros((n + 1, n + 1))
    M[:n, :n], M[:n, n:] = A * ts, B * ts
    E = sla.expm(M)
    assert max(rel(E[:n, :n], Ar), rel(E[:n, n:], Br)) > 1.0
    with warnings.catch_warnings():
        warnings.simplefilter("error", AccuracyWarning)
        Ad, Bd = c2d(A, B, ts)
    assert rel(Ad, Ar) <= 1e-14 and rel(Bd, Br) <= 1e-14


def test_hopeless_hump_is_flagged():
    """Couplings 1e3 times the eigenvalues: even double-double squaring cannot recover the digits
    (measured: 1e-8 relative error), and the result comes with an AccuracyWarning giving the estimate
    (1.5e-7). (At 1e4 the squaring overflows and c2d raises NumericalError instead.)"""
    A, B, ts = _hump_plant(1e3)
    with pytest.warns(AccuracyWarning, match="estimated relative error"):
        Ad, Bd = c2d(A, B, ts)
    Ar, Br = zoh_reference(A, B, ts)
    assert max(rel(Ad, Ar), rel(Bd, Br)) > PROMISE


@pytest.mark.parametrize("name", sorted(continuous_models()))
def test_thesis_models_are_not_flagged(name):
    A, B, ts = continuous_models()[name]
    with warnings.catch_warnings():
        warnings.simplefilter("error", AccuracyWarning)
        c2d(A, B, ts)
        c2d_delay(A, B, ts, 0.3 * ts)
        van_loan(A, B, np.eye(B.shape[1]), ts)


@pytest.mark.parametrize(
    "call",
    [
        lambda: c2d([[0.0, 1.0], [0.0, 0.0]], [[0.0], [1.0]], 1e300),
        lambda: expm_scaled([[1000.0]]),
        lambda: expm1_scaled([[800.0, 0.0], [0.0, 1.0]]),
        lambda: c2d([[1e200]], [[1.0]], 1e200),
        lambda: van_loan([[700.0]], None, [[1.0]], 1.0),
        lambda: c2d_delay([[800.0]], [[1.0]], 1.0, 0.5),
        lambda: tf2ss([1.0], [1e-320, 1.0, 2.0]),
    ],
    ids=["c2d-1e300", "expm-1000", "expm1-800", "c2d-At-overflow", "van_loan-overflow", "c2d_delay-overflow",
         "tf2ss-tiny-leading-coefficient"],
)
def test_overflow_raises_numerical_error(call):
    with pytest.raises(NumericalError, match="not finite"):
        call()


def test_accuracy_constant_is_stricter_than_the_project_ceiling():
    from dvsc._tol import ACCURACY_WARN

    assert ACCURACY == PROMISE <= ACCURACY_WARN
