"""python-control interop (issue 15.1): every public design function takes a StateSpace / TransferFunction.

Each case calls the function twice, with a system and with the matrices
``dvsc._validate.as_system`` takes from it, and requires the same result (the
computation is deterministic, so the JSON forms are equal). A
TransferFunction is realised by python-control; the matrices compared are
that realisation's.
"""

import json

import control
import numpy as np
import pytest

from dvsc import design as D
from dvsc._json import jsonable
from dvsc._validate import as_system
from dvsc.errors import InputError

TS = 0.1
A2 = np.array([[1.0, TS], [0.0, 1.0]])
B2 = np.array([[TS**2 / 2], [TS]])
C2 = np.array([[1.0, 0.0]])
DISCRETE = control.ss(A2, B2, C2, [[0.0]], TS)
CONTINUOUS = control.ss([[-1.0, 1.0], [0.0, -2.0]], [[0.0], [1.0]], [[1.0, 0.0]], [[0.0]])


def _mats(sys):
    s = as_system(sys)
    return s.A, s.B, s.C, s.dt


# name: (kind, call with the system, call with the matrices (A, B, C, dt))
CASES = {
    "tang_constraint": ("d", lambda s: D.tang_constraint(s, -0.5), lambda A, B, C, dt: D.tang_constraint(A, B, -0.5)),
    "nearest_weight": ("d", lambda s: D.nearest_weight(s, np.eye(2), -0.5),
                       lambda A, B, C, dt: D.nearest_weight(A, B, np.eye(2), -0.5)),
    "weight_problem": ("d", lambda s: D.weight_problem(s, np.eye(2), -0.5),
                       lambda A, B, C, dt: D.weight_problem(A, B, np.eye(2), -0.5)),
    "prepare_plant": ("d", lambda s: D.prepare_plant(s).weight(np.eye(2), -0.5),
                      lambda A, B, C, dt: D.prepare_plant(A, B).weight(np.eye(2), -0.5)),
    "lqr_hyperplane": ("d", lambda s: D.lqr_hyperplane(s, np.eye(2), -0.5),
                       lambda A, B, C, dt: D.lqr_hyperplane(A, B, np.eye(2), -0.5, dt=dt)),
    "qltr_hyperplanes": ("d", lambda s: D.qltr_hyperplanes(s, [[0.1], [0.01]], -0.5, [1.0, 10.0]),
                         lambda A, B, C, dt: D.qltr_hyperplanes(A, B, C, [[0.1], [0.01]], -0.5, [1.0, 10.0], dt=dt)),
    "placement_hyperplane": ("d", lambda s: D.placement_hyperplane(s, [0.5, 0.8], 0.8),
                             lambda A, B, C, dt: D.placement_hyperplane(A, B, [0.5, 0.8], 0.8, dt=dt)),
    "equivalent_feedback": ("d", lambda s: D.equivalent_feedback(s, [1.0, 0.5], -0.5),
                            lambda A, B, C, dt: D.equivalent_feedback(A, B, [1.0, 0.5], -0.5)),
    "sliding_matrix": ("d", lambda s: D.sliding_matrix(s, [1.0, 0.5], -0.5),
                       lambda A, B, C, dt: D.sliding_matrix(A, B, [1.0, 0.5], -0.5)),
    "dvsc_law_terms": ("d", lambda s: D.dvsc_law_terms(s, [1.0, 0.5]), lambda A, B, C, dt: D.dvsc_law_terms(A, B, [1.0, 0.5])),
    "dvsc_law": ("d", lambda s: D.dvsc_law([0.1, 0.0], [0, 0], [0, 0], A=s, G=[1.0, 0.5], K=0.1, phi=1.0),
                 lambda A, B, C, dt: D.dvsc_law([0.1, 0.0], [0, 0], [0, 0], A=A, B=B, G=[1.0, 0.5], K=0.1, phi=1.0)),
    "scale_by_max": ("d", lambda s: D.scale_by_max(s, [2.0, 4.0]), lambda A, B, C, dt: D.scale_by_max(A, B, C, [2.0, 4.0])),
    "prediction_observer_gain": ("d", lambda s: D.prediction_observer_gain(s, method="place", poles=[0.5, 0.6]),
                                 lambda A, B, C, dt: D.prediction_observer_gain(A, C, method="place", poles=[0.5, 0.6])),
    "dlqe_target_filter": ("d", lambda s: D.dlqe_target_filter(s, np.eye(2), np.eye(2), 1.0),
                           lambda A, B, C, dt: D.dlqe_target_filter(A, B, C, np.eye(2), np.eye(2), 1.0, ts=dt)),
    "compensator": ("d", lambda s: D.compensator(s, [[1.0, 2.0]], [[0.5], [0.1]]),
                    lambda A, B, C, dt: D.compensator(A, B, C, [[1.0, 2.0]], [[0.5], [0.1]], dt=dt)),
    "compensator_matrices": ("d", lambda s: D.compensator_matrices(s, [[1.0, 2.0]], [[0.5], [0.1]], discrete=True),
                             lambda A, B, C, dt: D.compensator_matrices(A, B, C, [[1.0, 2.0]], [[0.5], [0.1]],
                                                                        discrete=True)),
    "target_filter": ("c", lambda s: D.target_filter(s, method="athans", crossover=10.0),
                      lambda A, B, C, dt: D.target_filter(A, B, C, method="athans", crossover=10.0)),
    "target_noise_input": ("c", lambda s: D.target_noise_input(s, method="odell"),
                           lambda A, B, C, dt: D.target_noise_input(A, B, C, method="odell")),
    "lqg_ltr": ("c", lambda s: D.lqg_ltr(s, [[1.0], [0.5]], [1e-2]),
                lambda A, B, C, dt: D.lqg_ltr(A, B, C, [[1.0], [0.5]], [1e-2])),
    "vsc_law_sat": ("c", lambda s: D.vsc_law_sat([0.1, 0.0], A=s, G=[1.5, 1.0], K=0.7, phi=0.2),
                    lambda A, B, C, dt: D.vsc_law_sat([0.1, 0.0], A=A, B=B, G=[1.5, 1.0], K=0.7, phi=0.2)),
    "obvsc_law": ("c", lambda s: D.obvsc_law([0.1, 0.0], A=s, G=[1.5, 1.0], K=0.7, phi=0.2),
                  lambda A, B, C, dt: D.obvsc_law([0.1, 0.0], A=A, B=B, G=[1.5, 1.0], K=0.7, phi=0.2)),
}


def _same(x, y):
    return json.dumps(jsonable(x), sort_keys=True) == json.dumps(jsonable(y), sort_keys=True)


@pytest.mark.parametrize("form", ["StateSpace", "TransferFunction"])
@pytest.mark.parametrize("name", sorted(CASES))
def test_design_interop_system_equals_matrices(name, form):
    kind, with_sys, with_mats = CASES[name]
    sys = DISCRETE if kind == "d" else CONTINUOUS
    if form == "TransferFunction":
        sys = control.tf(sys)
    assert _same(with_sys(sys), with_mats(*_mats(sys)))


EITHER_DOMAIN = ("scale_by_max", "compensator_matrices", "compensator")  # meaningful in both time domains


@pytest.mark.parametrize("name", sorted(set(CASES) - set(EITHER_DOMAIN)))
def test_design_interop_wrong_time_domain_is_one_clear_error(name):
    kind, with_sys, _ = CASES[name]
    wrong = CONTINUOUS if kind == "d" else DISCRETE
    expected = "must be a discrete system" if kind == "d" else "must be a continuous system"
    with pytest.raises(InputError, match=expected):
        with_sys(wrong)


def test_design_interop_every_public_plant_function_is_covered():
    # a new public design function that takes plant matrices must get a case above
    import inspect

    plant_fns = {
        n for n in D.__all__
        if inspect.isfunction(getattr(D, n))
        and set(inspect.signature(getattr(D, n)).parameters) & {"A", "B"}
    }
    assert plant_fns <= set(CASES) | {"chapter5_target_filter", "vsc_law_sgn", "recover_target"}


def test_design_interop_chapter5_and_dt_checks():
    from dvsc.models import disk_drive_plant_discrete

    s = disk_drive_plant_discrete()
    tf = D.chapter5_target_filter(s)
    assert tf.ts == pytest.approx(s.dt) and tf.B.shape == (4, 1) and np.any(tf.B)
    with pytest.raises(InputError, match="contradicts"):
        D.chapter5_target_filter(s, ts=2 * s.dt)
    with pytest.raises(InputError, match="do not also pass B"):
        D.lqr_hyperplane(DISCRETE, B=B2, Qd=np.eye(2), alpha=-0.5)


def test_design_interop_results_convert_back():
    d = D.lqr_hyperplane(DISCRETE, np.eye(2), -0.5)
    cl = d.to_statespace()
    assert cl.dt == TS and np.allclose(cl.A, A2 - B2 @ d.F)
    with pytest.raises(InputError, match="sample time is unknown"):
        D.lqr_hyperplane(A2, B2, np.eye(2), -0.5).to_statespace()
    q = D.qltr_hyperplanes(DISCRETE, [[0.1], [0.01]], -0.5, [1.0, 10.0])
    K = q.to_statespace(0)
    assert K.dt == TS and np.allclose(K.A, A2 - B2 @ q[0].F - np.array([[0.1], [0.01]]) @ C2)
    p = D.placement_hyperplane(DISCRETE, [0.5, 0.8], 0.8)
    assert np.allclose(np.sort(np.linalg.eigvals(p.to_statespace().A).real), [0.5, 0.8])
    tf = D.target_filter(CONTINUOUS, method="athans", crossover=10.0)
    assert tf.to_statespace().dt == 0 and tf.to_statespace().A.shape == (3, 3)
    ltr = D.lqg_ltr(CONTINUOUS, [[1.0], [0.5]], [1e-2])[0]
    assert ltr.to_statespace().A.shape == (2, 2)
