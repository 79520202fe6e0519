"""Single-input pole placement on badly scaled plants, left eigenvectors, scaling."""

from __future__ import annotations

import warnings

import numpy as np
import pytest
from lti_models import TS_DISK, disk_drive, goh, rpv

from dvsc.errors import DesignError, DimensionError, InputError, PlacementError
from dvsc.lti import (
    c2d,
    controllability_margin,
    left_eigenvector,
    match_poles,
    observability_margin,
    place,
    state_scaling,
)

# Example 2.1 (listing A.1) closed-loop poles
CPOLE = np.array(
    [
        0.4611643777792891 + 0.8682636351410205j,
        0.4611643777792891 - 0.8682636351410205j,
        0.9016391355195683,
        0.7709338644383628,
    ]
)


def trajectory_poles(m):
    """Listing C.2 / A.1: exp(roots(den) ts) with den = conv([1 2 zeta wn wn^2], [tau1 tau2, tau1+tau2, 1])."""
    zeta = 0.96
    wn = 4000 / (zeta * m)
    tau1 = tau2 = 1 / (10 * wn * zeta)
    den = np.convolve([1, 2 * zeta * wn, wn**2], [tau1 * tau2, tau1 + tau2, 1])
    return np.exp(np.roots(den) * TS_DISK)


@pytest.fixture(scope="module")
def example21():
    Ag, Bg, _, _ = goh()
    return c2d(Ag, Bg, TS_DISK)


@pytest.fixture(scope="module")
def chapter5():
    A, B, _ = disk_drive()
    return c2d(A, B, TS_DISK)


def test_example_2_1_poles_exact(example21):
    A, B = example21
    res = place(A, B, CPOLE)
    assert res.max_rel_error <= 1e-12  # measured 4e-16
    _, err = match_poles(CPOLE, np.linalg.eigvals(A - B @ res.F))
    assert np.max(err) <= 1e-8  # also when the eigenvalues are computed unscaled
    assert res.F.shape == (1, 4)
    assert res.backward_error <= 1e-14


@pytest.mark.parametrize("m", [0.2, 0.4])  # listing A.1 uses m = 0.2, C.1 sets m = 0.4
def test_chapter5_trajectory_poles(chapter5, m):
    A, B = chapter5
    p = trajectory_poles(m)
    res = place(A, B, p)
    simple = np.abs(p.imag) > 0  # the complex pair; the real pair is (nearly) double
    assert np.max(np.abs(res.achieved[simple] - p[simple]) / np.maximum(np.abs(p[simple]), 1)) <= 1e-12
    # the double real pole of den: forward error ~ sqrt(round-off), cluster mean exact
    dbl = ~simple
    assert np.max(np.abs(res.achieved[dbl] - p[dbl])) <= 1e-6
    assert abs(np.mean(res.achieved[dbl]) - np.mean(p[dbl])) <= 1e-12
    assert res.backward_error <= 1e-14  # each requested pole is an eigenvalue of a matrix 1e-14 away


def test_baseline_figures(example21, chapter5, capsys):
    import control
    from scipy.signal import place_poles

    lines = []
    for name, (A, B), p in (
        ("example 2.1", example21, CPOLE),
        ("chapter 5 m=0.4", chapter5, trajectory_poles(0.4)),
        ("chapter 5 m=0.2", chapter5, trajectory_poles(0.2)),
    ):
        F = place_poles(A, B, p).gain_matrix
        e_scipy = np.max(match_poles(p, np.linalg.eigvals(A - B @ F))[1])
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            Fc = np.asarray(control.place(A, B, p))
        e_ctrl = np.max(match_poles(p, np.linalg.eigvals(A - B @ Fc))[1])
        mine = place(A, B, p)
        lines.append(
            f"[baseline] place {name}: scipy place_poles {e_scipy:.2e}, control.place {e_ctrl:.2e}, "
            f"dvsc {mine.max_rel_error:.2e} (backward {mine.backward_error:.1e})"
        )
        assert mine.backward_error <= 1e-14
    with capsys.disabled():
        print("\n" + "\n".join(lines))


def test_random_controllable_plants_badly_scaled():
    rng = np.random.default_rng(11)
    for trial in range(20):
        n = int(rng.integers(2, 7))
        T = 10.0 ** rng.uniform(-6, 6, n)
        A0 = rng.standard_normal((n, n))
        b0 = rng.standard_normal((n, 1))
        A = A0 * T[:, None] / T[None, :]
        B = b0 * T[:, None]
        re = rng.uniform(-0.9, 0.9, n)
        p = re.astype(complex)
        if n >= 2:
            p[0], p[1] = complex(re[0], 0.3), complex(re[0], -0.3)
        res = place(A, B, p)
        assert res.max_rel_error <= 1e-8, trial


def test_place_errors(example21):
    A, B = example21
    with pytest.raises(DimensionError, match="place is single-input: B must have 1 column"):
        place(A, np.hstack([B, B]), CPOLE)
    with pytest.raises(DimensionError, match="poles has 3 entries; A is 4x4, so 4 poles are needed"):
        place(A, B, CPOLE[:3])
    with pytest.raises(InputError, match="complex-conjugate pairs"):
        place(A, B, [0.5 + 0.1j, 0.5 + 0.1j, 0.2, 0.3])
    with pytest.raises(PlacementError, match="not controllable"):
        place(np.diag([0.5, 0.7]), np.array([[1.0], [0.0]]), [0.1, 0.2])
    with pytest.raises(InputError, match="poles must be finite"):
        place(A, B, [np.nan, 0.1, 0.2, 0.3])


def test_place_raises_when_poles_are_missed():
    # controllable, but so weakly that the placed poles cannot be verified
    A = np.diag([0.5, 0.5 + 1e-13])
    B = np.array([[1.0], [1.0]])
    with pytest.raises(PlacementError, match=r"(missed|not controllable)"):
        place(A, B, [0.1, 0.9])


# ----------------------------------------------------------------------------- left eigenvectors


def test_left_eigenvector_convention(example21):
    A, B = example21
    res = place(A, B, CPOLE)
    Acl = A - B @ res.F
    lam = CPOLE[2].real
    g = left_eigenvector(Acl, lam, B=B)
    assert g.ndim == 1 and np.linalg.norm(g) == pytest.approx(1.0, abs=1e-15)
    assert g @ B.ravel() > 0
    # g M = lam g, entry by entry relative to the scaled size of g M
    T = state_scaling(Acl)
    assert np.max(np.abs((g @ Acl - lam * g) * T)) <= 1e-12 * np.max(np.abs(g * T))
    g2 = left_eigenvector(Acl, lam)
    assert g2[np.argmax(np.abs(g2))] > 0
    np.testing.assert_allclose(np.abs(g2), np.abs(g), rtol=1e-10)


def test_left_eigenvector_complex_and_errors():
    M = np.array([[0.0, 1.0], [-1.0, 0.0]])
    g = left_eigenvector(M, 1j)
    np.testing.assert_allclose(g @ M, 1j * g, atol=1e-14)
    k = np.argmax(np.abs(g))
    assert g[k].imag == 0 and g[k].real > 0
    with pytest.raises(DesignError, match="lam = 0.5 is not an eigenvalue of M"):
        left_eigenvector(M, 0.5)
    with pytest.raises(DimensionError, match="B must be an n-vector"):
        left_eigenvector(np.eye(2), 1.0, B=np.ones(3))
    with pytest.raises(DimensionError, match="M must be square"):
        left_eigenvector(np.ones((2, 3)), 1.0)


# ----------------------------------------------------------------------------- scaling


def test_state_scaling_is_powers_of_two_and_balances(chapter5):
    A, B = chapter5
    T = state_scaling(A, B)
    assert np.all(np.exp2(np.round(np.log2(T))) == T)
    As = A / T[:, None] * T[None, :]
    off = np.abs(As - np.diag(np.diag(As)))
    # the unscaled A spans 1e-14 ... 7e3; scaled, the off-diagonal entries are within 1e4 of each other
    nz = off[off > 0]
    assert np.max(nz) / np.min(nz) < 1e6 < np.max(np.abs(A)) / np.min(np.abs(A[A != 0]))


def test_margins():
    A, B, C = rpv()
    assert 0 < controllability_margin(A, B) < 1
    assert 0 < observability_margin(A, C) < 1
    # an uncontrollable mode gives margin ~ 0, invariant to diagonal scaling
    A2 = np.diag([1.0, 2.0])
    B2 = np.array([[1.0], [0.0]])
    assert controllability_margin(A2, B2) <= 1e-15
    assert controllability_margin(A2, B2, modes="unstable_continuous") <= 1e-15
    assert controllability_margin(np.diag([-1.0, -2.0]), B2, modes="unstable_continuous") == np.inf
    D = np.diag([2.0**-20, 2.0**20])
    m1 = controllability_margin(A, B)
    Ad = np.linalg.inv(np.diag(np.r_[np.diag(D), 1, 1, 1, 1])) @ A @ np.diag(np.r_[np.diag(D), 1, 1, 1, 1])
    Bd = np.linalg.inv(np.diag(np.r_[np.diag(D), 1, 1, 1, 1])) @ B
    m2 = controllability_margin(Ad, Bd)
    assert m1 / 100 < m2 < m1 * 100  # measured: factor 16 (balancing is not unique)
    # the plain (unbalanced) PBH value on the re-scaled data collapses
    lam = np.linalg.eigvals(Ad)
    raw = min(
        np.linalg.svd(np.hstack([Ad - z * np.eye(6), Bd]), compute_uv=False)[-1]
        / max(np.linalg.norm(Ad, 2), np.linalg.norm(Bd, 2))
        for z in lam
    )
    assert raw < m2 / 1e6
