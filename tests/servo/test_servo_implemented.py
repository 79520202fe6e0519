"""The implemented DVSC controller (issue 10.4 / 10.6): its state space is the control step it claims to be.

Each case runs an independent step-by-step implementation of the law (eq. 2.33
through :func:`dvsc.design.control_law.dvsc_law`, the observer of eqs. 2.26-2.32
/ 3.20-3.23, feedforward u = u_c - d_hat, the blocks) and compares it sample by
sample with the LTI system, inside the boundary layer and, with the correction
input v, outside it.
"""

from __future__ import annotations

import control
import numpy as np
import pytest
import scipy.signal
from servo_helpers import TS, dvsc_design, kalman_gain, modal_plant

from dvsc.design.blocks import notch, second_order_section
from dvsc.design.control_law import dvsc_law
from dvsc.design.implemented import augmented_model, implemented_controller
from dvsc.errors import DimensionError, InputError

A, B, C, D = modal_plant()
N_X = A.shape[0]
G, ALPHA, F = dvsc_design(A, B, C)
DIST = (np.array([[0.6]]), np.array([[1.0]]), np.array([[1e-3]]))  # a first-order input-disturbance model


def _gain(aug, form):
    Aa, Ba, Ca, _, _ = augmented_model(A, B, C, aug, DIST if aug == "disturbance-state" else None)
    na = Aa.shape[0]
    Gn = np.zeros((na, 1 + na - N_X))
    Gn[:N_X, 0] = B[:, 0]
    Gn[N_X:, 1:] = np.eye(na - N_X)
    q = np.diag([1e-6] + [1e-8] * (na - N_X))
    return kalman_gain(Aa, Ca, Gn, q, 1e-4, current=form == "current")  # current: M (the prediction gain is A_a M)


def _block_step(blk, x, u):
    return blk.A @ x + blk.B[:, 0] * u, float(blk.C[0] @ x + blk.D[0, 0] * u)


def reference_steps(y, r, *, aug, form, K, phi, ff, ref, ublk, yblk, observer_input, v_nl=False):
    """Independent control steps: returns (u, S, d_hat) per sample."""
    Aa, Ba, Ca, d_row, _ = augmented_model(A, B, C, aug, DIST if aug == "disturbance-state" else None)
    gain = _gain(aug, form)
    xi = np.zeros(Aa.shape[0])
    xd = np.zeros(N_X)
    xu = [np.zeros(b.A.shape[0]) for b in ublk]
    xy = [np.zeros(b.A.shape[0]) for b in yblk]
    out = []
    for k in range(y.size):
        meas = y[k] - (r[k] if ref == "error" else 0.0)
        for j, b in enumerate(yblk):
            xy[j], meas = _block_step(b, xy[j], meas)
        innov = meas - float(Ca[0] @ xi)
        x_est = xi + gain * innov if form == "current" else xi
        x_hat, d_hat = x_est[:N_X], float(d_row @ x_est)
        if ref == "model":
            Ar, Br = REF
            xd_next = Ar @ xd + Br * r[k]
        else:
            xd_next = np.zeros(N_X)
        S = float(G @ ((xd if ref == "model" else 0.0) - x_hat))
        if v_nl:
            u_c = dvsc_law(x_hat, xd if ref == "model" else np.zeros(N_X), xd_next, A=A, B=B, G=G, K=K, phi=phi)
        else:  # inside the layer: sat(S/phi) = S/phi
            u_c = float(G @ (x_hat - A @ x_hat) + G @ (xd_next - (xd if ref == "model" else 0))
                        + K * S / phi) / float(G @ B[:, 0])
        u_l = u_c - d_hat if ff else u_c
        u = u_l
        for j, b in enumerate(ublk):
            xu[j], u = _block_step(b, xu[j], u)
        u_o = u if observer_input == "plant" else u_l
        xi = Aa @ x_est + Ba[:, 0] * u_o if form == "current" else Aa @ xi + Ba[:, 0] * u_o + gain * innov
        xd = xd_next
        out.append((u, S, d_hat))
    return np.array(out)


rng0 = np.random.default_rng(0)
_Ar = np.diag(rng0.uniform(0.2, 0.9, N_X))
REF = (_Ar, rng0.standard_normal(N_X) * 1e-2)

CASES = [
    ("none", "prediction", None, (), (), "plant"),
    ("bias", "prediction", None, (), (), "plant"),
    ("disturbance-state", "prediction", None, (), (), "plant"),
    ("bias", "current", None, (), (), "plant"),
    ("none", "current", "error", (), (), "plant"),
    ("bias", "prediction", "model", (), (), "plant"),
    ("bias", "prediction", None, ("notch",), ("sos",), "plant"),
    ("disturbance-state", "current", "error", ("notch",), (), "law"),
]


def _blocks(names):
    return tuple({"notch": notch(3200.0, 20.0, 1500.0, TS),
                  "sos": second_order_section([0.6, 0.3, 0.1], [1.0, -0.3, 0.05], TS)}[n] for n in names)


@pytest.mark.parametrize("aug,form,ref,ub,yb,obs_in", CASES)
def test_state_space_is_the_control_step(aug, form, ref, ub, yb, obs_in):
    K, phi = 1e6 * (1 - ALPHA), 1e6  # a layer so wide that sat never acts
    ublk, yblk = _blocks(ub), _blocks(yb)
    k = implemented_controller(control.ss(A, B, C, D, TS), G, K=K, phi=phi, H=_gain(aug, form), form=form,
                               augmentation=aug, disturbance_model=DIST if aug == "disturbance-state" else None,
                               reference=REF if ref == "model" else ref, input_blocks=ublk, output_blocks=yblk,
                               observer_input=obs_in)
    rng = np.random.default_rng(1)
    n = 400
    y = rng.standard_normal(n) * 0.1
    r = rng.standard_normal(n) * 0.1
    want = reference_steps(y, r, aug=aug, form=form, K=K, phi=phi, ff=aug != "none", ref=ref, ublk=ublk,
                           yblk=yblk, observer_input=obs_in)
    U = np.column_stack([y, r]) if ref is not None else y[:, None]
    _, got, _ = scipy.signal.dlsim(scipy.signal.dlti(k.A, k.B, k.C, k.D, dt=TS), U)
    assert k.outputs == (("u", "S", "d_hat") if aug != "none" else ("u", "S"))
    scale = np.max(np.abs(want[:, :2]), axis=0)
    assert np.max(np.abs(got[:, 0] - want[:, 0])) <= 1e-9 * scale[0]
    assert np.max(np.abs(got[:, 1] - want[:, 1])) <= 1e-9 * scale[1]
    if aug != "none":
        assert np.max(np.abs(got[:, 2] - want[:, 2])) <= 1e-9 * max(np.max(np.abs(want[:, 2])), 1e-300)


@pytest.mark.parametrize("aug", ["none", "bias"])
def test_full_law_is_the_lti_part_plus_the_correction_input(aug):
    """Outside the layer: v = (K/GB)(sat(S/phi) - S/phi) added to u_c gives eq. 2.33 exactly."""
    phi = 2e-2
    K = phi * (1 - ALPHA)
    k = implemented_controller((A, B, C), G, K=K, phi=phi, H=_gain(aug, "prediction"), augmentation=aug, ts=TS)
    rng = np.random.default_rng(2)
    y = rng.standard_normal(300) * 0.5
    want = reference_steps(y, y * 0, aug=aug, form="prediction", K=K, phi=phi, ff=aug != "none", ref=None, ublk=(),
                           yblk=(), observer_input="plant", v_nl=True)
    Af, Bf, Cf, Df = (np.asarray(m) for m in (k.full_statespace.A, k.full_statespace.B, k.full_statespace.C,
                                              k.full_statespace.D))
    assert np.all(Df[1, -1] == 0)  # S does not depend on v: no algebraic loop
    x = np.zeros(Af.shape[0])
    got, outside = [], 0
    for yk in y:
        S = float(Cf[1] @ x + Df[1, 0] * yk)
        sat = np.clip(S / phi, -1, 1)
        outside += abs(S) > phi
        v = K / k.law.GB * (sat - S / phi)
        w = np.array([yk, v])
        got.append(float(Cf[0] @ x + Df[0] @ w))
        x = Af @ x + Bf @ w
    assert outside > 50  # the test exercises the nonlinear region
    assert np.allclose(got, want[:, 0], rtol=1e-9, atol=1e-9 * np.max(np.abs(want[:, 0])))


def test_observer_object_gives_the_same_controller():
    from dvsc.simulate import Observer

    H = _gain("bias", "prediction")
    k1 = implemented_controller((A, B, C), G, K=1 - ALPHA, phi=1.0, H=H, augmentation="bias", ts=TS)
    k2 = implemented_controller((A, B, C), G, K=1 - ALPHA, phi=1.0, observer=Observer.bias(A, B, C, H), ts=TS)
    assert np.array_equal(k1.A, k2.A) and np.array_equal(k1.B, k2.B) and np.array_equal(k1.C, k2.C)
    assert k1.law.F == pytest.approx(F, rel=1e-6, abs=1e-9 * np.max(np.abs(F)))  # eq. 4.2 recovers the placed F
    assert k1.law.alpha == pytest.approx(ALPHA)


@pytest.mark.parametrize("kwargs,err,match", [
    ({}, InputError, "give the observer gain H"),
    ({"H": np.ones(N_X), "augmentation": "bias"}, DimensionError, "H has 11 entries \\(needs 12\\)"),
    ({"H": np.ones(N_X), "feedforward": True}, InputError, "feedforward = True needs a disturbance estimate"),
    ({"H": np.ones(N_X), "augmentation": "integrator"}, InputError, "augmentation must be"),
    ({"H": np.ones(N_X + 1), "augmentation": "disturbance-state"}, InputError, "needs disturbance_model"),
    ({"H": np.ones(N_X), "reference": "tracking"}, InputError, "reference must be None, 'error'"),
    ({"H": np.ones(N_X), "form": "filter"}, InputError, "form must be"),
    ({"H": np.ones(N_X), "input_blocks": [notch(3000.0, 20.0, 500.0, 2 * TS)]}, InputError, "runs at ts"),
])
def test_bad_controller_arguments_are_refused(kwargs, err, match):
    with pytest.raises(err, match=match):
        implemented_controller((A, B, C), G, K=1 - ALPHA, phi=1.0, ts=TS, **kwargs)


def test_controllers_and_results_export_to_strict_json_and_rebuild():
    import json

    from dvsc.analysis.pes import pes_analysis
    from dvsc.analysis.servo import servo_loop
    from dvsc.design.baseline import tune_pid
    from dvsc.models.disturbances import force_noise, rro, sensor_noise

    k = implemented_controller((A, B, C), G, K=1 - ALPHA, phi=1.0, H=_gain("bias", "prediction"), augmentation="bias",
                               input_blocks=_blocks(("notch",)), ts=TS)
    doc = json.loads(json.dumps(k.to_dict(), allow_nan=False))
    assert "S = G (x_d - x_hat)" in doc["conventions"]
    rebuilt = control.ss(np.array(doc["A"]), np.array(doc["B"]), np.array(doc["C"]), np.array(doc["D"]), doc["ts"])
    assert np.allclose(np.sort_complex(np.linalg.eigvals(rebuilt.A)), np.sort_complex(k.poles))
    assert doc["law"]["K"] == pytest.approx(1 - ALPHA) and len(doc["law"]["G"]) == N_X
    base = tune_pid(control.ss(A, B, C, D, TS), 800.0, 45.0, blocks=_blocks(("notch",)))
    assert "e = r - y_m" in json.loads(json.dumps(base.to_dict(), allow_nan=False))["conventions"]
    loop = servo_loop((A, B, C, D), k, disturbances=[rro(120.0, [0.05]), sensor_noise(0.01), force_noise(1e-3)], ts=TS)
    for obj in (loop, pes_analysis(loop, track_pitch=1.0)):
        json.dumps(obj.to_dict(), allow_nan=False)
