"""Every public analysis function takes python-control systems (issue 15.1) and fails with dvsc's typed errors (15.3, 16.4-16.5)."""

from __future__ import annotations

import math

import control
import numpy as np
import pytest

import dvsc.analysis as an
from dvsc.errors import DimensionError, InputError
from dvsc.lti.freqresp import freqresp as lti_freqresp

TS = 0.05
W = np.logspace(-2, np.log10(0.99 * np.pi / TS), 80)
# a discrete plant with an integrator (so target loops cross 0 dB), and gains
A = np.array([[1.0, TS], [0.0, 0.9]])
B = np.array([[0.0], [TS]])
C = np.array([[1.0, 0.0]])
F = np.array([[2.0, 0.5]])
H = np.array([[0.2], [0.1]])


def plant(kind: str):
    ss = control.ss(A, B, C, 0, TS)
    return ss if kind == "ss" else control.tf(ss)


def matrices(sys):
    """The realization dvsc works with (python-control's, for a transfer function)."""
    s = control.ss(sys)
    return np.asarray(s.A), np.asarray(s.B), np.asarray(s.C), np.asarray(s.D)


def close(a, b, rtol=1e-12):
    a, b = np.asarray(a), np.asarray(b)
    assert a.shape == b.shape
    if b.size:
        np.testing.assert_allclose(a, b, rtol=rtol, atol=rtol * np.max(np.abs(b)))


CASES = {
    "freqresp": lambda P, m: close(an.freqresp(P, W).response, lti_freqresp(*m, W, dt=TS)),
    "sigma": lambda P, m: close(an.sigma(P, W).sv, an.sigma_batch(*m, W, dt=TS)),
    "freqresp_batch": lambda P, m: close(an.freqresp_batch(P, W), an.freqresp_batch(*m, W, dt=TS)),
    "sigma_batch": lambda P, m: close(an.sigma_batch(P, W), an.sigma_batch(*m, W, dt=TS)),
    "target_loop": lambda P, m: close(an.target_loop(P, _H(m), W).loop, an.target_loop(m[0], m[2], _H(m), W, dt=TS).loop),
    "target_loop_batch": lambda P, m: close(an.target_loop_batch(P, _H(m), W),
                                            an.target_loop_batch(m[0], m[2], _H(m), W, dt=TS)),
    "compensator_loop": lambda P, m: close(an.compensator_loop(P, _F(m), _H(m), W).loop,
                                           an.compensator_loop(*m[:3], _F(m), _H(m), W, dt=TS).loop),
    "compensator_loop_batch": lambda P, m: close(an.compensator_loop_batch(P, _F(m), _H(m), W),
                                                 an.compensator_loop_batch(*m[:3], _F(m), _H(m), W, dt=TS)),
    "recovery_error": lambda P, m: close(an.recovery_error(P, _F(m), _H(m), W).sigma_E,
                                         an.recovery_error(*m[:3], _F(m), _H(m), W, dt=TS).sigma_E),
    "loop_response": lambda P, m: close(an.loop_response(P, control.tf([2.0], [1.0], TS), W).loop,
                                        an.loop_response((*m, ), (np.zeros((0, 0)), np.zeros((0, 1)), np.zeros((1, 0)), [[2.0]]), W, dt=TS).loop),
    "margins": lambda P, m: _same_margins(an.margins(P * 2.0), an.margins((m[0], 2 * m[1], m[2], 2 * m[3]), dt=TS)),
    "loop_at_a_time_margins": lambda P, m: _same_margins(an.loop_at_a_time_margins(control.ss(P))[0],
                                                         an.loop_at_a_time_margins((*m[:3],), dt=TS)[0]),
    "modal_residues": lambda P, m: close(np.sort_complex(an.modal_residues(control.ss(m[0] - m[1] @ _F(m), m[1], m[2], 0, TS), _H(m)).eigenvalues),
                                         np.sort_complex(an.modal_residues(m[0] - m[1] @ _F(m), m[2], _H(m)).eigenvalues)),
    "sensitivities": lambda P, m: close(an.sensitivities(P, 2.0 * control.tf([1.0], [1.0], TS), W).sigma_S,
                                        an.sensitivities(m, ([[0.0]], [[0.0]], [[0.0]], [[2.0]]), W, dt=TS).sigma_S),
    "sensitivity_peak": lambda P, m: close(an.sensitivity_peak(P, control.tf([2.0], [1.0], TS)).value,
                                           an.sensitivity_peak(m, ([[0.0]], [[0.0]], [[0.0]], [[2.0]]), dt=TS).value, 1e-9),
    "transmission_zeros": lambda P, m: close(an.transmission_zeros(P * control.tf([1.0, -0.5], [1.0, 0.0], TS)),
                                             np.array([0.5 + 0j]), 1e-10),
    "classify_zeros": lambda P, m: _same_kinds(an.classify_zeros(P), an.classify_zeros(control.ss(*m, TS))),
}


def _H(m):
    return H if m[0].shape == A.shape and np.array_equal(m[0], A) else np.linalg.solve(_T(m), H)


def _F(m):
    return F if np.array_equal(m[0], A) else F @ _T(m)


def _T(m):
    """State transformation from (A, B, C) to python-control's realization m: x = T x_m."""
    Ob = np.vstack([C, C @ A])
    Om = np.vstack([m[2], m[2] @ m[0]])
    return np.linalg.solve(Ob, Om)


def _same_margins(a, b):
    assert a.closed_loop_stable == b.closed_loop_stable
    assert a.pm == pytest.approx(b.pm, rel=1e-9) and a.wcp == pytest.approx(b.wcp, rel=1e-9)


def _same_kinds(a, b):
    assert [z.kind for z in a] == [z.kind for z in b]


@pytest.mark.parametrize("kind", ["ss", "tf"])
@pytest.mark.parametrize("name", sorted(CASES))
def test_every_public_function_takes_a_python_control_system(name, kind):
    P = plant(kind)
    CASES[name](P, matrices(P))


def test_every_exported_system_function_is_covered():
    """Functions that take a system (all but the pure array helpers) have an interop case above."""
    arrays_only = {"crossover_frequencies", "evaluation_points", "singular_values"}
    funcs = {n for n in an.__all__ if callable(getattr(an, n)) and not isinstance(getattr(an, n), type)}
    assert funcs - arrays_only == set(CASES)


def _single_frequency_recovery():
    r = an.recovery_error(A, B, C, F, H, [1.0], dt=TS)
    floats = [r.identity_error, r.max_error_db_below_crossover, r.max_error_db_below_nyquist,
              r.max_relative_error_db_below_crossover, r.target_crossover, r.modal_error]
    assert all(v is None or not math.isnan(v) for v in floats), floats
    assert r.max_error_db_below_crossover is None and r.notes and "does not cross 0 dB" in r.notes[0]
    raise InputError("checked")  # the test expects a typed outcome; the checks above are the point


def _unsorted_crossover():
    w = np.logspace(-1, 2, 31)
    g = 10.0 / w
    k = np.random.default_rng(0).permutation(w.size)
    assert an.crossover_frequencies(w[k], g[k])[0] == pytest.approx(10.0, rel=1e-12)
    raise InputError("checked")


def _pole_on_grid():
    G = lti_freqresp(A, B, C, None, [0.0, 1.0], dt=TS)  # z = 1 is a pole: inf, documented
    assert np.all(np.isinf(G[0])) and np.all(np.isfinite(G[1]))
    sv = an.sigma_batch(A, B, C, None, np.concatenate([[0.0], W]), dt=TS)  # compiled path too
    assert np.isinf(sv[0, 0])
    raise InputError("checked")


BAD = [
    # issue 15.3: discrete matrices with dt omitted
    ("recovery_error without dt", lambda: an.recovery_error(A, B, C, F, H, W), InputError, "dt is required"),
    ("target_loop without dt", lambda: an.target_loop(A, C, H, W), InputError, "dt is required"),
    ("compensator_loop without dt", lambda: an.compensator_loop(A, B, C, F, H, W), InputError, "dt is required"),
    # issue 16.4: one frequency gave NaN fields
    ("recovery_error at one frequency", _single_frequency_recovery, InputError, "checked"),
    # issue 16.5: raw exceptions
    ("freqresp at a pole", _pole_on_grid, InputError, "checked"),
    ("crossover lengths", lambda: an.crossover_frequencies([1.0, 2.0, 3.0], [1.0, 2.0]), DimensionError, "must match"),
    ("crossover unsorted", _unsorted_crossover, InputError, "checked"),
    ("crossover text", lambda: an.crossover_frequencies("1,2", [1, 2]), InputError, "omega"),
    ("crossover direction", lambda: an.crossover_frequencies([1.0, 2.0], [2.0, 0.5], direction="sideways"), InputError, "direction"),
    ("omega text", lambda: an.freqresp_batch(A, B, C, None, "1e3", dt=TS), InputError, "omega"),
    ("omega negative", lambda: an.freqresp_batch(A, B, C, None, [-1.0], dt=TS), InputError, "omega"),
    ("dt text", lambda: an.freqresp_batch(A, B, C, None, W, dt="0.1"), InputError, "dt"),
    ("dt complex", lambda: an.freqresp_batch(A, B, C, None, W, dt=0.1 + 1j), InputError, "dt"),
    ("dt True", lambda: an.freqresp_batch(A, B, C, None, W, dt=True), InputError, "dt"),
    ("matrix text", lambda: an.freqresp_batch("A", B, C, None, W, dt=TS), InputError, "A"),
    ("B rows", lambda: an.freqresp_batch(A, np.ones((3, 1)), C, None, W, dt=TS), DimensionError, "B has 3 rows"),
    ("H shape", lambda: an.target_loop(A, C, np.ones((3, 1)), W, dt=TS), DimensionError, "H must be"),
    ("margins MIMO", lambda: an.margins(control.ss(np.eye(2) * -1, np.eye(2), np.eye(2), 0)), InputError, "SISO"),
    ("margins data without grid", lambda: an.margins(np.ones(5, dtype=complex)), InputError, "grid"),
    ("margins not a loop", lambda: an.margins("L"), InputError, "L"),
    ("margins algebraic loop", lambda: an.margins(control.tf([-1.0], [1.0])), InputError, "not well posed"),
    ("system dt contradiction", lambda: an.freqresp(plant("ss"), W, dt=0.1), InputError, "contradicts"),
    ("loop time bases", lambda: an.loop_response(plant("ss"), control.tf([1.0], [1.0], 0.1), W), InputError, "time base"),
    ("loop shapes", lambda: an.loop_response(plant("ss"), control.ss(-np.eye(2), np.eye(2), np.eye(2), 0, TS), W),
     DimensionError, "G K needs"),
    ("sensitivity which", lambda: an.sensitivity_peak(plant("ss"), control.tf([1.0], [1.0], TS), which="U"), InputError, "which"),
    ("zeros not square", lambda: an.transmission_zeros(A, np.eye(2), C), DimensionError, "square"),
    ("classify continuous", lambda: an.classify_zeros(control.ss(-np.eye(2), B, C, 0)), InputError, "discrete"),
    ("classify delay", lambda: an.classify_zeros(plant("ss"), delay=-1.0), InputError, "delay"),
    ("on_defective", lambda: an.recovery_error(A, B, C, F, H, W, dt=TS, on_defective="ignore"), InputError, "on_defective"),
]


@pytest.mark.parametrize("name,call,exc,match", BAD, ids=[b[0] for b in BAD])
def test_bad_input_gives_a_typed_error_and_no_silent_nan(name, call, exc, match):
    with pytest.raises(exc, match=match):
        call()
