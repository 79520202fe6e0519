"""S, T and K S of plant-controller pairs against python-control's assembled loops (issue 10.4)."""

from __future__ import annotations

import control
import numpy as np
import pytest

from dvsc.analysis import sensitivities, sensitivity_peak

TS = 1e-3


def resonant_pair():
    """A discrete resonant plant (double integrator + mode of damping 0.02 at 600 rad/s) and a lead controller."""
    w0, z0 = 600.0, 0.02
    Pc = control.tf([1.0], [1.0, 0.0, 0.0]) * control.tf([w0**2], [1.0, 2 * z0 * w0, w0**2])
    P = control.c2d(control.ss(Pc), TS)
    Kc = 2000.0 * control.tf([1 / 20.0, 1.0], [1 / 400.0, 1.0])
    K = control.c2d(control.ss(Kc), TS, method="tustin")
    return P, K


def pc_response(sys, w):
    r = np.asarray(sys.frequency_response(w).complex)
    return r.reshape(-1, r.shape[-1]) if r.ndim > 1 else r[None, :]


def test_siso_S_T_KS_match_python_control():
    P, K = resonant_pair()
    w = np.logspace(0, np.log10(np.pi / TS), 400)
    r = sensitivities(P, K, w)
    assert r.closed_loop_stable
    for ours, ref in ((r.S, control.feedback(1, P * K)), (r.T, control.feedback(P * K, 1)), (r.KS, control.feedback(K, P))):
        R = pc_response(ref, r.omega)[0]
        np.testing.assert_allclose(ours[:, 0, 0], R, rtol=1e-9, atol=1e-12 * np.abs(R).max())
    # exact peaks against a fine grid of python-control's assembled S (40k points)
    wf = np.logspace(0, np.log10(np.pi / TS), 40_000)
    S_pc = np.abs(pc_response(control.feedback(1, P * K), wf)[0])
    assert r.peaks["S"].value >= S_pc.max() * (1 - 1e-9)
    assert r.peaks["S"].value_db - 20 * np.log10(S_pc.max()) <= 0.01
    KS_pc = np.abs(pc_response(control.feedback(K, P), wf)[0])
    assert r.peaks["KS"].value == pytest.approx(KS_pc.max(), rel=1e-4)
    assert sensitivity_peak(P, K).value == pytest.approx(r.peaks["S"].value, rel=1e-9)


def test_mimo_sigma_max():
    rng = np.random.default_rng(4)
    A = np.diag([0.9, 0.8, 0.5])
    P = control.ss(A, rng.standard_normal((3, 2)), rng.standard_normal((2, 3)), 0, TS)
    K = control.ss([[0.5]], [[0.1, 0.0]], [[0.2], [0.1]], 0.1 * np.eye(2), TS)
    w = np.logspace(0, np.log10(np.pi / TS), 200)
    r = sensitivities(P, K, w)
    assert r.closed_loop_stable
    S_pc = control.feedback(control.ss([], [], [], np.eye(2), TS), P * K)
    sv = np.asarray(control.singular_values_response(S_pc, r.omega).magnitude).reshape(2, -1).T
    np.testing.assert_allclose(r.sigma_S, sv, rtol=1e-9)


def test_unstable_pair_has_no_peaks():
    P, K = resonant_pair()
    r = sensitivities(P, 50 * K)
    assert not r.closed_loop_stable and "pole at z =" in r.unstable_reason
    assert all(pk.value is None for pk in r.peaks.values())
    assert sensitivity_peak(P, 50 * K).summary().startswith("closed loop UNSTABLE")
