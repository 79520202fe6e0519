"""Recovery error matrix: Lemma 3.3 / 4.1 (eq. 3.26) and Theorem 3.1 / 4.1."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from dvsc.analysis import freqresp_batch, modal_residues, recovery_error
from dvsc.analysis.frequency import compensator_loop_batch, target_loop_batch
from dvsc.errors import DesignError


def _grid(dt):
    return np.logspace(-2, 2, 120) if dt is None else np.logspace(-2, np.log10(0.999 * np.pi / dt), 120)


@settings(max_examples=30, deadline=None)
@given(
    seed=st.integers(0, 2**31 - 1),
    n=st.integers(2, 8),
    p=st.integers(1, 3),
    m=st.integers(1, 3),
    discrete=st.booleans(),
)
def test_eq_3_26_identity_on_random_designs(seed, n, p, m, discrete):
    """E_o = C Phi H - G K equals Gamma (I + M_o)^-1 M_o (eqs. 3.25-3.27, 4.7-4.10)."""
    rng = np.random.default_rng(seed)
    dt = 0.1 if discrete else None
    A = rng.standard_normal((n, n))
    B = rng.standard_normal((n, m))
    C = rng.standard_normal((p, n))
    F = rng.standard_normal((m, n))
    H = rng.standard_normal((n, p))
    if dt is None:
        A -= (np.linalg.eigvals(A).real.max() + 0.5) * np.eye(n)
    else:
        A /= 1.2 * np.abs(np.linalg.eigvals(A)).max()
    w = _grid(dt)
    # independent evaluation of both sides with numpy dense solves
    s = 1j * w if dt is None else np.exp(1j * w * dt)
    I = np.eye(n)
    Ip = np.eye(p)
    for k in range(0, w.size, 17):
        Phi = np.linalg.inv(s[k] * I - A)
        T = C @ Phi @ H
        GK = C @ Phi @ B @ F @ np.linalg.solve(s[k] * I - A + B @ F + H @ C, H)
        M = C @ np.linalg.solve(s[k] * I - A + B @ F, H)
        E_def = T - GK
        E_id = (Ip + T) @ np.linalg.solve(Ip + M, M)
        scale = np.linalg.norm(Ip + T, 2) * np.linalg.norm(np.linalg.solve(Ip + M, M), 2)
        assert np.linalg.norm(E_def - E_id, 2) <= 1e-9 * scale
    r = recovery_error(A, B, C, F, H, w, dt=dt, on_defective="skip")
    assert r.identity_error <= 1e-9
    # the result's E_o against the definition computed here
    Ek = np.stack(
        [
            C @ np.linalg.inv(s[k] * I - A) @ H
            - C @ np.linalg.inv(s[k] * I - A) @ B @ F @ np.linalg.solve(s[k] * I - A + B @ F + H @ C, H)
            for k in range(w.size)
        ]
    )
    num = np.linalg.norm(r.E - Ek, ord=2, axis=(1, 2))
    den = np.linalg.norm(np.eye(p) + r.target.loop, ord=2, axis=(1, 2)) * np.linalg.norm(
        np.linalg.solve(np.eye(p) + r.M, r.M), ord=2, axis=(1, 2)
    )
    assert np.max(num / den) <= 1e-9


def _exact_recovery_case(rng, n=6, p=2, m=2, k1=3, discrete=True):
    """Build A, B, C, F, H with A - BF = U Lam V^* and C u_i = 0 (i < k1), v_i^* H = 0 (i >= k1)."""
    U = rng.standard_normal((n, n)) + 2 * np.eye(n)
    Vh = np.linalg.inv(U)  # rows v_i^*, V^* U = I
    lam = rng.uniform(-0.8, 0.8, n) if discrete else -rng.uniform(0.5, 5.0, n)
    Acl = U @ np.diag(lam) @ Vh
    X = rng.standard_normal((p, n - k1))
    C = X @ Vh[k1:, :]  # rows in span{v_i^*, i >= k1}: C u_i = 0 for i < k1
    Y = rng.standard_normal((k1, p))
    H = U[:, :k1] @ Y  # columns in span{u_i, i < k1}: v_i^* H = 0 for i >= k1
    B = rng.standard_normal((n, m))
    F = rng.standard_normal((m, n))
    A = Acl + B @ F
    return A, B, C, F, H, lam


@pytest.mark.parametrize("discrete", [True, False])
def test_theorem_4_1_exact_recovery_case(discrete):
    """Condition 3 (C u_i = 0 or v_i^* H = 0 for all i) => M_o = 0 => E_o = 0."""
    rng = np.random.default_rng(11 if discrete else 12)
    A, B, C, F, H, lam = _exact_recovery_case(rng, discrete=discrete)
    dt = 0.05 if discrete else None
    w = _grid(dt)
    r = recovery_error(A, B, C, F, H, w, dt=dt)
    assert r.residues is not None
    assert r.residues.exact_recovery(1e-10)
    assert np.all(r.residues.mode_vanishes(1e-10))
    Tn = np.linalg.norm(r.target.loop, ord=2, axis=(1, 2))
    assert np.max(r.sigma_M[:, 0]) <= 1e-12 * np.max(np.linalg.norm(C, 2) * np.linalg.norm(H, 2)) * 1e3
    assert np.max(r.sigma_E[:, 0] / Tn) <= 1e-10
    # the definition (3.25) agrees: the compensator loop equals the target loop
    L = compensator_loop_batch(A, B, C, F, H, w, dt=dt, method="product")
    np.testing.assert_allclose(L, r.target.loop, rtol=0, atol=1e-10 * Tn.max())
    assert r.compensator_crossover == pytest.approx(r.target_crossover, rel=1e-9) if r.target_crossover else True


@pytest.mark.parametrize("discrete", [True, False])
def test_theorem_4_1_fails_when_one_mode_couples(discrete):
    """Break condition 3 for one mode: residues and M_o are non-zero, E_o is not 0."""
    rng = np.random.default_rng(21)
    A, B, C, F, H, lam = _exact_recovery_case(rng, discrete=discrete)
    dt = 0.05 if discrete else None
    n = A.shape[0]
    # add a component along u_5 (a mode with C u_5 != 0): now v_5^* H != 0
    U = modal_residues(A - B @ F, C, H).U
    j = int(np.argmax(np.linalg.norm(C @ U, axis=0)))
    H2 = H + 0.3 * np.real(U[:, [j]]) @ np.ones((1, H.shape[1]))
    w = _grid(dt)
    r = recovery_error(A, B, C, F, H2, w, dt=dt)
    assert not r.residues.exact_recovery(1e-6)
    assert int(np.sum(~r.residues.mode_vanishes(1e-6))) == 1
    assert np.max(r.sigma_M[:, 0]) > 1e-3
    assert np.max(r.sigma_E[:, 0]) > 1e-3
    # 2 <=> 3: the modal sum (eq. 4.20) reproduces M_o
    Mm = r.residues.evaluate(w, dt=dt)
    assert np.max(np.linalg.norm(Mm - r.M, ord=2, axis=(1, 2))) <= 1e-10 * np.max(np.linalg.norm(r.M, ord=2, axis=(1, 2)))
    assert r.modal_error <= 1e-10
    assert n == 6


def test_residues_scaled_so_that_U_Vstar_is_identity():
    rng = np.random.default_rng(5)
    Acl = rng.standard_normal((5, 5)) * 0.3
    C = rng.standard_normal((2, 5))
    H = rng.standard_normal((5, 2))
    mr = modal_residues(Acl, C, H)
    np.testing.assert_allclose(mr.U @ np.conj(mr.V).T, np.eye(5), atol=1e-12)
    np.testing.assert_allclose(Acl @ mr.U, mr.U * mr.eigenvalues[None, :], atol=1e-12)
    np.testing.assert_allclose(np.conj(mr.V).T @ Acl, mr.eigenvalues[:, None] * np.conj(mr.V).T, atol=1e-12)
    R = np.einsum("pi,qi->ipq", C @ mr.U, (np.conj(mr.V).T @ H).T)
    np.testing.assert_allclose(mr.residues, R, atol=1e-12)


def test_defective_matrix_is_reported():
    """A - BF with a Jordan block: DesignError (raise) or a message (skip)."""
    A = np.array([[0.5, 1.0, 0.0], [0.0, 0.5, 0.0], [0.0, 0.0, 0.2]])
    B = np.zeros((3, 1))
    F = np.zeros((1, 3))
    C = np.array([[1.0, 0.0, 1.0]])
    H = np.array([[0.1], [0.2], [0.1]])
    w = np.logspace(-1, 1, 20)
    with pytest.raises(DesignError, match="defective"):
        modal_residues(A - B @ F, C, H)
    with pytest.raises(DesignError, match="non-defective"):
        recovery_error(A, B, C, F, H, w, dt=0.1)
    r = recovery_error(A, B, C, F, H, w, dt=0.1, on_defective="skip")
    assert r.residues is None and "defective" in r.defect_message
    # F = 0: the compensator loop is zero, so E_o is the whole target loop
    np.testing.assert_allclose(r.E, r.target.loop, rtol=1e-12)


def test_summary_figures_and_plot():
    rng = np.random.default_rng(8)
    A = np.diag([1.0, 0.5, 0.3])  # an integrator, so the target loop crosses 0 dB
    B = rng.standard_normal((3, 1))
    C = np.ones((1, 3))
    F = rng.standard_normal((1, 3)) * 0.1
    H = np.array([[0.05], [0.1], [0.1]])
    w = np.logspace(-2, np.log10(0.999 * np.pi / 0.05), 200)
    r = recovery_error(A, B, C, F, H, w, dt=0.05)
    s = r.summary()
    assert r.target_crossover is not None
    assert s["nyquist"] == pytest.approx(np.pi / 0.05)
    below = w <= r.target_crossover
    assert r.max_error_db_below_crossover == pytest.approx(20 * np.log10(r.sigma_E[below, 0].max()))
    assert r.max_error_db_below_nyquist >= r.max_error_db_below_crossover
    d = r.to_dict()
    assert len(d["sigma_E_db"]) == 200
    pytest.importorskip("matplotlib")
    ax = r.plot().axes[0]
    assert ax.get_xscale() == "log"
    import matplotlib.pyplot as plt

    plt.close("all")


def test_target_and_M_batches_agree_with_freqresp():
    rng = np.random.default_rng(2)
    A = rng.standard_normal((4, 4)) * 0.3
    C = rng.standard_normal((1, 4))
    Hs = rng.standard_normal((5, 4, 1))
    w = np.logspace(-1, 1, 10)
    T = target_loop_batch(A, C, Hs, w, dt=0.1)
    assert T.shape == (5, 10, 1, 1)
    np.testing.assert_allclose(T[2], freqresp_batch(A, Hs[2], C, None, w, dt=0.1), rtol=1e-13)
