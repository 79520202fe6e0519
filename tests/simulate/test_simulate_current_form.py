"""The current-estimator form of the observer in the simulated loop (thesis eqs. 3.22-3.23).

``xi(k)`` is the predicted estimate; at step ``k`` the law (and ``S``) use the current estimate
``x_est(k) = xi(k) + M (y(k) - C xi(k))``, then ``xi(k+1) = A x_est(k) + B u(k)``; ``x_hat = x_est[:n]``,
``d_hat = d_row x_est``, with the law of eq. 2.33.
"""

from __future__ import annotations

from dataclasses import replace

import numpy as np
import pytest

from dvsc.design.blocks import notch
from dvsc.design.implemented import implemented_controller
from dvsc.pipeline.servo_sim import sim_controller
from dvsc.simulate import Disturbances, DvscController, LoopStructure, Observer, Plant, simulate_batch, simulate_loop
from dvsc.simulate import _codegen as cg
from dvsc.simulate import engine
from dvsc.simulate.program import fold

from _simloops import TS, place, toy, worst

N = 10_000
ALPHA = 0.5


def _current_bias_gain(A, B, C, poles=(0.5, 0.55, 0.6)):
    """``(A_a, C_a, M)``: bias-augmented model (eqs. 2.26-2.27) and a current-estimator gain with
    ``eig(A_a (I - M C_a)) = poles`` (``A_a M`` is the prediction gain placed by SciPy)."""
    n = A.shape[0]
    Aa = np.block([[A, B], [np.zeros((1, n)), np.ones((1, 1))]])
    Ca = np.hstack([C, [[0.0]]])
    H = place(Aa.T, Ca.T, list(poles)).T[:, 0]
    return Aa, Ca, np.linalg.solve(Aa, H)


def _current_observer(A, B, C):
    Aa, Ca, M = _current_bias_gain(A, B, C)
    return replace(Observer.bias(A, B, C, Aa @ M), form="current", M=M), M


def _signals(seed, n=N, d_rms=0.05, bias=0.2, v_rms=2e-4):
    rng = np.random.default_rng(seed)
    return bias + d_rms * rng.standard_normal(n), v_rms * rng.standard_normal(n)


def test_inside_the_layer_the_current_form_loop_is_the_implemented_linear_controller():
    """servo_sim.sim_controller passes a current-form ImplementedController to the simulator; with phi so
    large that |S| < phi throughout, the nonlinear loop is the controller's y -> u state space."""
    A, B, C, G, K, phi, H = toy(ALPHA)
    phi = 1e6
    Aa, Ca, M = _current_bias_gain(A, B, C)
    k = implemented_controller((A, B, C), G, K=phi * (1 - ALPHA), phi=phi, H=M, form="current", augmentation="bias",
                               input_blocks=(notch(12.0, 20.0, 4.0, TS),), observer_input="law", ts=TS)
    obs, ctl, st = sim_controller(k)
    assert obs.form == "current" and np.array_equal(obs.M, M) and st.actuator_block is not None
    _, lin, st_lin = sim_controller(k, linear=True)
    Ap = A.copy()
    Ap[0, 1] *= 1.03  # the simulated plant differs from the design model
    d, v = _signals(1)
    dist = Disturbances(input=d, sensor=v)
    r_nl = simulate_loop((Ap, B, C), ctl, observer=obs, n_steps=N, ts=TS, structure=st, disturbances=dist)
    r_lin = simulate_loop((Ap, B, C), lin, n_steps=N, ts=TS, structure=st_lin, disturbances=dist)
    assert np.max(np.abs(r_nl.s_hat)) < 1e-3 * phi  # inside the layer: sat(S/phi) = S/phi
    assert np.std(r_nl.y) > 0 and np.std(r_nl.u) > 0
    for key in ("y", "u", "pes"):
        assert worst(getattr(r_lin, key), getattr(r_nl, key)) < 1e-12, (key, worst(getattr(r_lin, key),
                                                                                  getattr(r_nl, key)))


def _numpy_current_loop(P, obs, ctl, d, v, x0, feedforward):
    """Step by step from eqs. 3.22-3.23 and 2.33 (regulation, x_d = 0; sat of eq. 2.34)."""
    A, B, C = P
    n = ctl.n
    x = np.array(x0, float)
    xi = np.zeros(obs.m)
    out = {k: np.zeros(d.size) for k in ("y", "u", "s_hat", "d_hat")}
    for k in range(d.size):
        y = float(C[0] @ x)
        ym = y + v[k]
        x_est = xi + obs.M * (ym - float(obs.C @ xi))  # eq. 3.23
        x_hat = x_est[:n]
        S = float(ctl.G @ (np.zeros(n) - x_hat))
        q = S / ctl.phi
        sat = 1.0 if q > 1.0 else (-1.0 if q < -1.0 else q)
        u_c = (float((ctl.G @ (np.eye(n) - ctl.A)) @ x_hat) + ctl.K * sat) / float(ctl.G @ ctl.B)  # eq. 2.33
        d_hat = float(obs.d_row @ x_est)
        u = u_c - d_hat if feedforward else u_c
        out["y"][k], out["u"][k], out["s_hat"][k], out["d_hat"][k] = y, u, S, d_hat
        x = A @ x + B[:, 0] * (u + d[k])
        xi = obs.A @ x_est + obs.B * u  # eq. 3.22
    return out


@pytest.mark.parametrize("feedforward", [True, False])
def test_full_nonlinear_current_form_loop_equals_the_numpy_equations(feedforward, monkeypatch):
    A, B, C, G, K, phi, H = toy(ALPHA)
    ctl = DvscController(A, B, G, K, phi)  # phi = 0.05: sat acts while the initial offset is removed
    obs, _ = _current_observer(A, B, C)
    Ap = A.copy()
    Ap[0, 1] *= 0.97
    d, v = _signals(2, d_rms=3.0, bias=0.5, v_rms=1e-2)  # the sensor noise takes S out of the layer
    x0 = [0.3, -0.2]
    want = _numpy_current_loop((Ap, B, C), obs, ctl, d, v, x0, feedforward)
    out = np.abs(want["s_hat"]) > phi
    assert 10 < np.count_nonzero(out) < N - 10, "sat must act on some steps and not on others"
    st = LoopStructure(x0=x0, feedforward=feedforward, flush=0.0)
    dist = Disturbances(input=d, sensor=v)
    for method, kind in (("kernel", "unrolled"), ("kernel", "generic"), ("reference", None)):
        # generic: the loop-based kernels of large loops (every program above UNROLL_MAX_TERMS)
        monkeypatch.setattr(engine, "UNROLL_MAX_TERMS", -1 if kind == "generic" else 10**6)
        r = simulate_loop((Ap, B, C), ctl, observer=obs, n_steps=N, ts=TS, structure=st, disturbances=dist,
                          method=method)
        assert r.info.get("kernel") == kind
        for key in ("y", "u", "s_hat", "d_hat"):
            err = worst(want[key], getattr(r, key))
            assert err < 1e-12, (method, kind, key, err)


def test_the_current_form_has_its_own_program_and_kernel(monkeypatch):
    """The form changes the program's rows, hence the generated code and its cache key (the pattern)."""
    A, B, C, G, K, phi, H = toy(ALPHA)
    ctl = DvscController(A, B, G, K, phi)
    cur, M = _current_observer(A, B, C)
    pred = replace(cur, form="prediction", M=None)
    seen = []

    class Stop(Exception):
        pass

    def capture(p, *args, **kw):
        seen.append(cg.single_pattern(fold(p), p.draws))
        raise Stop

    monkeypatch.setattr(engine, "run_single", capture)
    for o in (pred, cur):
        with pytest.raises(Stop):
            simulate_loop((A, B, C), ctl, observer=o, n_steps=10, ts=TS)
    assert seen[0] != seen[1]


@pytest.mark.parametrize("kind", ["unrolled", "generic"])
def test_batch_of_plants_equals_single_runs_in_the_current_form(kind, monkeypatch):
    A, B, C, G, K, phi, H = toy(ALPHA)
    ctl = DvscController(A, B, G, K, phi)
    obs, _ = _current_observer(A, B, C)
    rng = np.random.default_rng(5)
    plants = []
    for j in range(5):
        Ap = A.copy()
        Ap[0, 1] *= 1 + 0.05 * rng.uniform(-1, 1)
        plants.append(Plant(Ap, B[:, 0] * (1 + 0.05 * rng.uniform(-1, 1)), C[0], dt=TS))
    n = 4000
    d = 0.4 + 0.3 * rng.standard_normal((len(plants), n))
    v = 1e-2 * rng.standard_normal((len(plants), n))
    x0 = 0.3 * rng.standard_normal((len(plants), 2))
    st = LoopStructure(x0=x0)
    monkeypatch.setattr(engine, "UNROLL_MAX_TERMS", -1 if kind == "generic" else 10**6)
    b = simulate_batch(plants, obs, ctl, n_steps=n, structure=st, disturbances=Disturbances(input=d, sensor=v))
    assert b.info["kernel"] == kind and np.any(np.abs(b.s_hat) > phi)
    monkeypatch.setattr(engine, "UNROLL_MAX_TERMS", 10**6)  # the single runs in the unrolled kernel
    for j, p in enumerate(plants):
        r = simulate_loop(p, ctl, observer=obs, n_steps=n, structure=LoopStructure(x0=x0[j]),
                          disturbances=Disturbances(input=d[j], sensor=v[j]))
        for key in ("y", "u", "s_hat"):
            err = worst(getattr(r, key), np.asarray(getattr(b, key))[j])
            assert err < 1e-12, (j, key, err)
        assert b.summary["three_sigma_pes"][j] == pytest.approx(3.0 * np.std(r.pes), rel=1e-9)


def test_current_form_observer_checks_its_gain():
    A, B, C, G, K, phi, H = toy(ALPHA)
    cur, M = _current_observer(A, B, C)
    from dvsc.errors import InputError

    with pytest.raises(InputError, match="H must be A M"):
        replace(cur, H=cur.H * 1.01)
    with pytest.raises(InputError, match="form"):
        replace(cur, M=None)
    with pytest.raises(InputError, match="form"):
        replace(cur, form="predicted")
    assert cur.to_dict()["form"] == "current" and "form" not in replace(cur, form="prediction", M=None).to_dict()
