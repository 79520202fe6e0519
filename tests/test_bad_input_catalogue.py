"""Every raw exception, silent coercion and unflagged wrong number that the
fault-injection pass of issue 16 listed is now a typed dvsc error (one
parametrized test over the whole list, in the issue's own words).

Each area has its own detailed tests; this file keeps the issue's catalogue
in one place so a regression in any of them is visible at once.
"""

from __future__ import annotations

import warnings

import control
import numpy as np
import pytest

import dvsc.analysis as an
import dvsc.design as de
import dvsc.lti as lti
import dvsc.simulate as sim
from dvsc.errors import DimensionError, DvscError, InputError, NumericalError
from dvsc.lti.expm import expm_scaled
from dvsc.models import disk_drive_matrices

A, B, C, D = disk_drive_matrices(ts=40e-6)
H = np.array([[0.0487656], [0.0], [0.0], [0.0]])  # Chapter 5 target gain (listing C.2)
G = np.array([1.0, 5.2351e-05, 1.1706e-09, 1.2148e-14])  # Chapter 5 hyperplane, rho = 1e14
F = np.array([[244.14475927, 1.7867426e-2, 6.2880247e-7, 1.4846592e-11]])


def _gb_almost_zero() -> np.ndarray:
    g = np.array([1.0, 5.2e-5, 1.17e-9, 0.0])
    g[3] = -(g @ B.ravel() + 4.5e-19) / B[3, 0]
    return g


def _loop(plant=(A, B, C), **kw):
    return sim.simulate_obdvsc(plant, sim.Observer.plant(A, B, C, H), sim.DvscController(A, B, G, 3.2e-6, 40e-6),
                               n_steps=10, ts=40e-6, **kw)


CASES = {
    # unflagged wrong numbers
    "c2d(double integrator, ts=1e300)": (lambda: lti.c2d([[0, 1], [0, 0]], [[0], [1]], 1e300), NumericalError),
    "expm_scaled([[1000.]])": (lambda: expm_scaled([[1000.0]]), NumericalError),
    # raw exceptions
    "controllability_margin(modes='bogus')": (lambda: lti.controllability_margin(A, B, modes="bogus"), InputError),
    "nearest_psd_on_hyperplane(maxiter=0)": (
        lambda: de.nearest_psd_on_hyperplane(np.eye(2), np.eye(2), 1.0, maxiter=0), InputError),
    "ShapedNoise(tf([1], [1, -1]))": (lambda: sim.ShapedNoise(control.tf([1], [1, -1]), rms=1.0, seed=1), InputError),
    "Samples([], periodic=True)": (lambda: sim.Samples([], periodic=True), InputError),
    "crossover_frequencies with mismatched lengths": (
        lambda: an.crossover_frequencies(np.array([1.0, 2.0, 3.0]), np.array([1.0, 2.0])), DimensionError),
    "simulate_obdvsc(seed=-1)": (lambda: _loop(seed=-1), InputError),
    "DvscController(G=[1+1j, ...])": (lambda: sim.DvscController(A, B, [1 + 1j, 0, 0, 0], 0.1, 40e-6), InputError),
    "sat('a')": (lambda: de.sat("a"), InputError),
    # silent coercions
    "complex alpha": (lambda: de.solve_constraints(alpha=-0.9 + 1j, dt=1e-3, phi=1e-3), InputError),
    "complex ts": (lambda: lti.c2d([[0.0]], [[1.0]], 1e-3 + 1e-4j), InputError),
    "ts given as text": (lambda: lti.c2d([[0.0]], [[1.0]], "0.1"), InputError),
    "tf2ss([[1], [2]], [1, 2])": (lambda: lti.tf2ss([[1], [2]], [1, 2]), InputError),
    "DvscController with K <= 0": (lambda: sim.DvscController(A, B, G, -1.0, 40e-6), InputError),
    "DvscController with G B = -4.5e-19": (lambda: sim.DvscController(A, B, _gb_almost_zero(), 0.1, 40e-6), InputError),
    "discrete plant dt=8e-5 with ts=4e-5": (lambda: _loop(plant=control.ss(A, B, C, D, 80e-6)), InputError),
    "van_loan with a negative Q": (lambda: lti.van_loan([[0.0]], [[1.0]], [[-1.0]], 0.1), InputError),
    "van_loan with a non-symmetric Q": (
        lambda: lti.van_loan(np.zeros((2, 2)), np.eye(2), [[1.0, 2.0], [0.0, 1.0]], 0.1), InputError),
    "recovery_error on discrete matrices without dt": (
        lambda: an.recovery_error(A, B, C, F, H, np.array([10.0, 100.0])), InputError),
    "qltr_hyperplanes with C = 0": (lambda: de.qltr_hyperplanes(A, B, 0 * C, H, -0.92, [1e14]), InputError),
}


@pytest.mark.parametrize("case", sorted(CASES))
def test_bad_call_raises_a_typed_error(case):
    call, kind = CASES[case]
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        with pytest.raises(kind) as info:
            call()
    assert isinstance(info.value, DvscError)
    assert str(info.value).strip(), "the message must say what was wrong"


def _nan_free(x) -> bool:
    if isinstance(x, float):
        return not np.isnan(x)
    if isinstance(x, dict):
        return all(_nan_free(v) for v in x.values())
    if isinstance(x, list):
        return all(_nan_free(v) for v in x)
    return x != "nan"


@pytest.mark.parametrize("case", ["Qd = 0", "rho = 1e-300", "single frequency"])
def test_degenerate_requests_give_no_nan_fields(case):
    if case == "Qd = 0":
        res = de.lqr_hyperplane(A, B, np.zeros((4, 4)), -0.92)
    elif case == "rho = 1e-300":
        res = de.qltr_hyperplanes(A, B, C, H, -0.92, [1e-300]).designs[0]
    else:
        res = an.recovery_error(A, B, C, F, H, np.array([100.0]), dt=40e-6)
    assert _nan_free(res.to_dict())


def test_unsorted_frequencies_give_the_sorted_answer():
    w = np.array([2000.0, 10.0, 500.0])
    a = an.recovery_error(A, B, C, F, H, w, dt=40e-6)
    b = an.recovery_error(A, B, C, F, H, np.sort(w), dt=40e-6)
    assert a.compensator_crossover == pytest.approx(b.compensator_crossover, rel=1e-12)
    assert a.target_crossover == pytest.approx(b.target_crossover, rel=1e-12)
