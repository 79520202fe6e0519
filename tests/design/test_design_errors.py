"""Typed errors, no coercion, no NaN in results (issue 16.4-16.5, the design items).

Every bad argument gets a dvsc error naming it (never a raw TypeError /
ValueError / ZeroDivisionError from numpy, never a silently parsed string or
a dropped imaginary part); degenerate weights give documented ``None``
fields or an error, never NaN.
"""

import json
import math

import numpy as np
import pytest

from dvsc import design as D
from dvsc.errors import DimensionError, DvscError, InputError

A2 = np.array([[1.0, 0.1], [0.0, 1.0]])
B2 = np.array([[0.005], [0.1]])
C2 = np.array([[1.0, 0.0]])
G2 = [1.0, 0.5]
Z2 = np.zeros(2)


def _law(**kw):
    args = dict(A=A2, B=B2, G=G2, K=0.1, phi=1.0)
    args.update(kw)
    x = args.pop("x", Z2)
    return lambda: D.dvsc_law(x, Z2, Z2, **args)


# (call, error type, words the message must contain: the argument's name)
BAD = {
    "nearest_psd maxiter=0": (lambda: D.nearest_psd_on_hyperplane(np.eye(2), np.diag([1.0, -1.0]), 1.0, maxiter=0),
                              InputError, "maxiter"),
    "nearest_psd maxiter=True": (lambda: D.nearest_psd_on_hyperplane(np.eye(2), np.diag([1.0, -1.0]), 1.0,
                                                                     maxiter=True), InputError, "maxiter"),
    "sat text": (lambda: D.sat("a"), InputError, "x"),
    "sat complex": (lambda: D.sat(1 + 1j), InputError, "complex"),
    "sat nan": (lambda: D.sat(np.nan), InputError, "NaN"),
    "sgn text": (lambda: D.sgn(["1", "2"]), InputError, "x"),
    "sgn complex": (lambda: D.sgn(np.array([1j])), InputError, "complex"),
    "dvsc_law complex state": (_law(x=np.array([1j, 0.0])), InputError, "x_hat"),
    "dvsc_law text state": (_law(x="0.1"), InputError, "x_hat"),
    "dvsc_law complex G": (_law(G=[1 + 1j, 0.5]), InputError, "G"),
    "dvsc_law text K": (_law(K="0.1"), InputError, "K"),
    "dvsc_law complex phi": (_law(phi=1 + 2j), InputError, "phi"),
    "dvsc_law K <= 0": (_law(K=-1.0), InputError, "K"),
    "dvsc_law no B": (_law(B=None), InputError, "B"),
    "dvsc_law G B = 0": (_law(G=[1.0, -0.05]), InputError, "G B"),
    "dvsc_law switching": (_law(switching="tanh"), InputError, "switching"),
    "vsc_law_sat text x_d": (lambda: D.vsc_law_sat([0.1, 0.0], A=A2, B=B2, G=G2, K=1.0, phi=1.0, x_d="0"),
                             InputError, "x_d"),
    "vsc_law_sgn complex": (lambda: D.vsc_law_sgn([1j, 0.0], G2), InputError, "x"),
    "equivalent_feedback text alpha": (lambda: D.equivalent_feedback(A2, B2, G2, "0.5"), InputError, "alpha"),
    "sliding_function form": (lambda: D.sliding_function(Z2, G2, form="other"), InputError, "form"),
    "lqr alpha text": (lambda: D.lqr_hyperplane(A2, B2, np.eye(2), "-0.5"), InputError, "alpha"),
    "lqr alpha complex": (lambda: D.lqr_hyperplane(A2, B2, np.eye(2), -0.5 + 1e-3j), InputError, "alpha"),
    "lqr R text": (lambda: D.lqr_hyperplane(A2, B2, np.eye(2), -0.5, R="1"), InputError, "R"),
    "lqr Qd complex": (lambda: D.lqr_hyperplane(A2, B2, np.eye(2) * (1 + 1j), -0.5), InputError, "Qd"),
    "lqr Qd nan": (lambda: D.lqr_hyperplane(A2, B2, np.full((2, 2), np.nan), -0.5), InputError, "Qd"),
    "lqr Qd shape": (lambda: D.lqr_hyperplane(A2, B2, np.eye(3), -0.5), DimensionError, "Qd"),
    "lqr method": (lambda: D.lqr_hyperplane(A2, B2, np.eye(2), -0.5, method="lmi"), InputError, "method"),
    "lqr metric": (lambda: D.lqr_hyperplane(A2, B2, np.eye(2), -0.5, metric=3), InputError, "metric"),
    "lqr alpha_tol": (lambda: D.lqr_hyperplane(A2, B2, np.eye(2), -0.5, alpha_tol=0.0), InputError, "alpha_tol"),
    "lqr start": (lambda: D.lqr_hyperplane(A2, B2, np.eye(2), -0.5, start="x"), InputError, "start"),
    "lqr dt text": (lambda: D.lqr_hyperplane(A2, B2, np.eye(2), -0.5, dt="0.1"), InputError, "dt"),
    "lqr A text": (lambda: D.lqr_hyperplane("A", B2, np.eye(2), -0.5), InputError, "A"),
    "lqr B zero": (lambda: D.lqr_hyperplane(A2, np.zeros((2, 1)), np.eye(2), -0.5), InputError, "B"),
    "qltr C zero": (lambda: D.qltr_hyperplanes(A2, B2, np.zeros((1, 2)), np.zeros((2, 1)), -0.5, [1.0]),
                    InputError, "C"),
    "qltr rhos text": (lambda: D.qltr_hyperplanes(A2, B2, C2, [[0.1], [0.0]], -0.5, "1e3"), InputError, "rhos"),
    "qltr rhos empty": (lambda: D.qltr_hyperplanes(A2, B2, C2, [[0.1], [0.0]], -0.5, []), InputError, "rho"),
    "qltr rho negative": (lambda: D.qltr_hyperplanes(A2, B2, C2, [[0.1], [0.0]], -0.5, [-1.0]), InputError, "rho"),
    "placement lam complex": (lambda: D.placement_hyperplane(A2, B2, [0.5, 0.8], 0.8 + 1j), InputError, "lam"),
    "placement poles text": (lambda: D.placement_hyperplane(A2, B2, ["a", "b"], 0.8), InputError, "poles"),
    "placement tol": (lambda: D.placement_hyperplane(A2, B2, [0.5, 0.8], 0.8, tol=-1.0), InputError, "tol"),
    "tang tol": (lambda: D.tang_constraint(A2, B2, -0.5, tol="1e-10"), InputError, "tol"),
    "constraints text": (lambda: D.solve_constraints(alpha="-0.9", dt=1e-3, phi=1e-3), InputError, "alpha"),
    "constraints complex": (lambda: D.solve_constraints(alpha=-0.9, dt=1e-3 + 1j, phi=1e-3), InputError, "dt"),
    "target method": (lambda: D.target_noise_input([[-1.0]], [[1.0]], [[1.0]], method="kalman"), InputError, "method"),
    "target crossover text": (lambda: D.target_filter([[-1.0]], [[1.0]], [[1.0]], method="athans", crossover="10"),
                              InputError, "crossover"),
    "target tol": (lambda: D.target_filter([[-1.0]], [[1.0]], [[1.0]], method="athans", crossover=10.0, tol=0.0),
                   InputError, "tol"),
    "ltr rhos text": (lambda: D.lqg_ltr([[-1.0]], [[1.0]], [[1.0]], [[1.0]], "0.1"), InputError, "rhos"),
    "ltr discretization": (lambda: D.lqg_ltr([[-1.0]], [[1.0]], [[1.0]], [[1.0]], [0.1], ts=0.1,
                                             discretization="tustin"), InputError, "discretization"),
    "compensator form": (lambda: D.compensator(A2, B2, C2, [[1.0, 1.0]], [[0.1], [0.1]], form="x", dt=0.1),
                         InputError, "form"),
    "recover_target type": (lambda: D.recover_target("tf", [0.1]), InputError, "target"),
    "observer method": (lambda: D.prediction_observer_gain(A2, C2, method="kalman"), InputError, "method"),
    "unscale_gain text": (lambda: D.unscale_gain(["a"], [1.0]), InputError, "Hs"),
    "unscale_gain xmax <= 0": (lambda: D.unscale_gain([1.0], [0.0]), InputError, "xmax"),
    "project_psd text": (lambda: D.project_psd("X"), InputError, "X"),
    "nearest_symmetric W = 0": (lambda: D.nearest_symmetric_on_hyperplane(np.eye(2), np.zeros((2, 2)), 1.0),
                                InputError, "W"),
}


@pytest.mark.parametrize("case", sorted(BAD))
def test_design_errors_are_typed_and_name_the_argument(case):
    call, err, word = BAD[case]
    with pytest.raises(err) as info:
        call()
    assert isinstance(info.value, DvscError)
    assert word in str(info.value), str(info.value)


def _finite_or_none(obj, path=""):
    """Every float field of a result (recursively) is finite or None."""
    import dataclasses

    for f in dataclasses.fields(obj):
        v = getattr(obj, f.name)
        if isinstance(v, float):
            assert math.isfinite(v), f"{path}{f.name} = {v}"
        elif isinstance(v, np.ndarray) and v.dtype.kind in "fc":
            assert np.all(np.isfinite(v)), f"{path}{f.name} has non-finite entries"
        elif dataclasses.is_dataclass(v) and not isinstance(v, type):
            _finite_or_none(v, f"{path}{f.name}.")


@pytest.mark.parametrize("Qd", [np.zeros((4, 4)), "rho=1e-300"], ids=["Qd=0", "rho=1e-300"])
def test_design_degenerate_weights_give_no_nan(Qd):
    # Qd = 0 (or so small that L'QdL underflows): the design is the least-weight Q that puts alpha in
    # the loop; the relative distance is then undefined and documented as None
    from dvsc.models import disk_drive_plant_discrete

    s = disk_drive_plant_discrete()
    A, B, C = (np.asarray(m) for m in (s.A, s.B, s.C))
    Qd = 1e-300 * C.T @ C if isinstance(Qd, str) else Qd
    d = D.lqr_hyperplane(A, B, Qd, -0.92)
    _finite_or_none(d)
    assert d.relative_distance is None and d.weight.relative_distance is None
    assert d.alpha_rel_error < 1e-9
    json.dumps(d.to_dict(), allow_nan=False)


def test_design_scalar_plant_separation_is_none_not_inf():
    d = D.lqr_hyperplane([[0.5]], [[1.0]], [[1.0]], 0.3)
    assert d.alpha_separation is None
    _finite_or_none(d)
