"""Sampled plants: modal realization, exact ZOH with fractional delay, units, typed errors."""

from __future__ import annotations

import math

import numpy as np
import pytest

from dvsc import models
from dvsc import pipeline as P
from dvsc.errors import DimensionError, InputError
from dvsc.lti import c2d, c2d_delay


def test_modal_realization_is_the_sum_of_modes():
    modes = [(2.0, 0.0, 0.0), (3.0, 100.0, 0.05), (0.5, 250.0, 0.2)]
    A, B, C = P.modal_realization(modes)
    s = 1j * 2 * math.pi * 37.0
    got = (C @ np.linalg.solve(s * np.eye(6) - A, B))[0, 0]
    want = sum(g / (s * s + 2 * z * (2 * math.pi * f) * s + (2 * math.pi * f) ** 2) for g, f, z in modes)
    assert got == pytest.approx(want, rel=1e-13)


def test_model_plant_is_the_thesis_model():
    # eq. 5.7 (listing C.1): the discrete disk drive of dvsc.models, bit for bit
    p = P.model_plant("disk-drive", ts=40e-6)
    Ad, Bd, Cd, Dd = models.disk_drive_matrices(ts=40e-6)
    assert np.array_equal(p.A, Ad) and np.array_equal(p.B, Bd) and np.array_equal(p.C, Cd)
    assert p.state_names == ("position", "velocity", "acceleration", "jerk") and p.continuous is not None


def test_fractional_delay_is_exact():
    A, B, C = P.modal_realization([(1.0, 0.0, 0.0), (1.0, 500.0, 0.1)])
    p = P.sample_plant(A, B, C, ts=1e-4, input_delay=0.4)
    Ad, Bd = c2d_delay(A, B, 1e-4, 0.4e-4)
    assert np.array_equal(p.A, Ad) and np.array_equal(p.B, Bd)
    assert p.C.tolist() == [[*C[0].tolist(), 0.0]] and p.delay_state and p.state_names[-1] == "u(k-1)"
    q = P.sample_plant(A, B, C, ts=1e-4)
    assert np.array_equal(q.A, c2d(A, B, 1e-4)[0]) and not q.delay_state


def test_units_and_names():
    p = P.plant_from_modes([(4e7, 0, 0)], ts=40e-6, tpi=17500, output_unit="in", input_unit="A")
    assert (p.unit, p.position_scale, p.input_unit) == ("tracks", 17500.0, "A")
    assert p.state_names == ("mode0.p (0 Hz)", "mode0.v")
    q = P.plant_from_tf([1.0], [1.0, 0.0, 0.0], ts=1e-3, output_unit="m")
    assert (q.unit, q.position_scale) == ("m", 1.0)
    assert P.discrete_plant([[1.0]], [[1.0]], [[1.0]], ts=0.1).unit == "output units"


def test_python_control_systems_are_accepted():
    import control

    c = control.tf([1.0], [1.0, 1.0, 0.0])
    p = P.sample_plant(c, ts=0.01)
    d = P.discrete_plant(control.c2d(control.ss(c), 0.01), ts=0.01)
    assert p.statespace().dt == 0.01 and d.n == 2
    assert P.plant_from_tf([1.0, 0.5], [1.0, -0.5], ts=0.1, time="discrete").continuous is None


@pytest.mark.parametrize("call, match", [
    (lambda: P.sample_plant([[0.0]], [[1.0]], [[1.0]], ts=0.1, input_delay=1.0), "input_delay"),
    (lambda: P.sample_plant([[0.0]], [[1.0]], [[1.0]], ts=-1), "ts"),
    (lambda: P.sample_plant([[0.0]], [[1.0]], [[1.0]], ts="0.1"), "ts"),
    (lambda: P.sample_plant([[0.0]], [[1.0]], [[1.0]], ts=0.1, tpi=0), "tpi"),
    (lambda: P.sample_plant([[0.0]], [[1.0]], [[1.0]], ts=0.1, output_unit=3), "output_unit"),
    (lambda: P.sample_plant([[0.0]], [[1.0]], [[1.0]], ts=0.1, state_names=["a", "b"]), "state_names"),
    (lambda: P.discrete_plant([[1.0]], [[1.0]], [[1.0]]), "discrete"),
    (lambda: P.plant_from_modes([], ts=0.1), "at least one mode"),
    (lambda: P.plant_from_modes([(1.0, -5.0, 0.1)], ts=0.1), "modes\\[0\\]"),
    (lambda: P.plant_from_modes(["abc"], ts=0.1), "modes\\[0\\]"),
    (lambda: P.plant_from_tf("1", [1.0, 1.0], ts=0.1), "num"),
    (lambda: P.plant_from_tf([1.0], [1.0, 1.0], ts=0.1, time="z"), "time"),
    (lambda: P.model_plant("hdd", ts=0.1), "model"),
    (lambda: P.model_plant("goh", {"nope": 1.0}, ts=0.1), "parameters"),
])
def test_typed_errors_name_the_argument(call, match):
    with pytest.raises(InputError, match=match):
        call()


def test_shape_mismatch_is_a_dimension_error():
    with pytest.raises(DimensionError):
        P.sample_plant(np.eye(2), np.ones((3, 1)), np.ones((1, 2)), ts=0.1)


def test_double_integrator_zero_is_a_note_not_a_warning():
    # issue 15.7: the zero at exactly -1 of a sampled double integrator is expected
    d = P.plant_diagnostics(P.plant_from_modes([(1.0, 0.0, 0.0)], ts=1e-3))
    assert d.warnings == () and "double integrator" in d.notes[0] and d.minimum_phase
    assert "note:" in d.summary()


def test_diagnostics_flag_an_unobservable_unstable_mode():
    p = P.discrete_plant([[1.01, 0.0], [0.0, 0.5]], [[1.0], [1.0]], [[0.0, 1.0]], ts=0.1)
    d = P.plant_diagnostics(p)
    assert not d.detectable and any("not detectable" in w for w in d.warnings)
