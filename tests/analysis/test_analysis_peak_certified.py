"""The certified (level-set) peak search of ``closedloop.refine_peak`` (issue 10.4: no peak missed by > 0.01 dB).

Independent references: polynomial evaluation of the transfer function on
dense grids (numpy ``polyval``), python-control's frequency responses, and the
exhaustive refinement of every grid maximum (``_refine_all_maxima``).
"""

from __future__ import annotations

import importlib

import control
import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from dvsc._validate import SystemData
from dvsc.analysis import margins, sensitivities
from dvsc.lti.freqresp import ReducedSystems

CL = importlib.import_module("dvsc.analysis.closedloop")


def two_resonances(dt: float = 1e-3):
    """``G(z) = 100 H(0.5, 0.2) + H(1.3, 1e-4)``: a broad and a sharp resonance (angle, damping), unit DC gains.

    Returns the tf (num, den) and the state space.
    """
    def section(theta, zeta):
        r = np.exp(-zeta * theta / np.sqrt(1 - zeta**2))
        den = np.real(np.poly([r * np.exp(1j * theta), r * np.exp(-1j * theta)]))
        return np.array([np.sum(den)]), den

    (n1, d1), (n2, d2) = section(0.5, 0.2), section(1.3, 1e-4)
    num = np.polyadd(100.0 * np.polymul(n1, d2), np.polymul(n2, d1))
    den = np.polymul(d1, d2)
    return num, den, control.ss(control.tf(num, den, dt))


def test_a_lower_grid_maximum_hiding_the_global_peak_is_found():
    """The grid's largest maximum is the broad hump; the sharp peak between two grid points is higher."""
    dt = 1e-3
    num, den, sys = two_resonances(dt)
    x = np.linspace(1.29, 1.31, 400_001)  # dense, independent: polynomials on the unit circle
    true = np.max(np.abs(np.polyval(num, np.exp(1j * x)) / np.polyval(den, np.exp(1j * x))))
    w = (0.025 + 0.05 * np.arange(60)) / dt  # a coarse grid: points 1.275 and 1.325 straddle the sharp resonance
    red = ReducedSystems(sys.A, sys.B, sys.C, sys.D, dt=dt)

    def f(om):
        return np.abs(red(np.atleast_1d(om))[:, 0, 0])

    fw = f(w)
    k = int(np.argmax(fw))
    assert abs(w[k] * dt - 0.5) < 0.2  # the grid's maximum is at the broad hump ...
    assert 20 * np.log10(true / fw.max()) > 20.0  # ... and the true peak is 20 dB above it
    near = np.abs(w * dt - 1.3) < 0.1
    assert 20 * np.log10(fw.max() / fw[near].max()) > 10.0  # the sharp peak's grid maximum is 10 dB lower
    # refining only the grid maxima within 6 dB of the largest (a pruning by grid value) loses it
    i = np.flatnonzero((fw[1:-1] >= fw[:-2]) & (fw[1:-1] >= fw[2:])) + 1
    top = [j for j in i if fw[j] >= fw.max() / 2]
    pruned = max(CL._maximise(f, w[j - 1], w[j + 1])[0] for j in top)
    assert 20 * np.log10(true / pruned) > 20.0
    # refining every maximum (the exhaustive rule) finds it, at the cost of one Brent search per maximum
    assert abs(20 * np.log10(CL._refine_all_maxima(f, w, fw, [], dt)[0] / true)) <= 0.01
    # the level sets find it, given only a realization (no poles)
    peak, wp = CL.refine_peak(f, w, fw, [], dt, system=(sys.A, sys.B, sys.C, sys.D))
    assert abs(20 * np.log10(peak / true)) <= 0.01
    assert peak >= true * (1 - 1e-9)
    assert wp * dt == pytest.approx(1.3, abs=1e-3)


def test_level_crossings_are_where_the_gain_crosses_the_level():
    """|G| of a discrete first-order lag crosses gamma where the closed form says."""
    a, dt = 0.8, 0.01
    A, B, C, D = np.array([[a]]), np.array([[1 - a]]), np.array([[1.0]]), np.zeros((1, 1))  # G(1) = 1
    gamma = 0.5
    # |1 - a|^2 = gamma^2 |e^{j t} - a|^2 = gamma^2 (1 - 2 a cos t + a^2)
    t = np.arccos((1 + a * a - (1 - a) ** 2 / gamma**2) / (2 * a))
    x = CL.level_crossings(A, B, C, D, dt, gamma, 1e-3, np.pi / dt)
    assert x.size == 1 and x[0] * dt == pytest.approx(t, rel=1e-10)
    # above the maximum (1 at z = 1) there is no crossing
    assert CL.level_crossings(A, B, C, D, dt, 1.01, 1e-3, np.pi / dt).size == 0


def test_mimo_peak_of_sigma_max_against_python_control():
    rng = np.random.default_rng(4)
    dt = 1e-3
    A = np.diag([0.9, 0.8, 0.5])
    P = control.ss(A, rng.standard_normal((3, 2)), rng.standard_normal((2, 3)), 0, dt)
    K = control.ss([[0.5]], [[0.1, 0.0]], [[0.2], [0.1]], 0.1 * np.eye(2), dt)
    r = sensitivities(P, K, np.logspace(0, np.log10(np.pi / dt), 50))
    wf = np.logspace(0, np.log10(np.pi / dt), 20_000)
    S = control.feedback(control.ss([], [], [], np.eye(2), dt), P * K)
    KS = control.feedback(K, P)
    for which, ref in (("S", S), ("KS", KS), ("T", control.feedback(P * K, control.ss([], [], [], np.eye(2), dt)))):
        sv = np.asarray(control.singular_values_response(ref, wf).magnitude)[0].ravel()
        assert r.peaks[which].value >= sv.max() * (1 - 1e-9)
        assert r.peaks[which].value_db - 20 * np.log10(sv.max()) <= 0.01


def test_the_certificate_is_used_and_the_exhaustive_search_is_its_fallback(monkeypatch):
    from dvsc.analysis.margins import Margins  # noqa: F401 (the module is loaded)

    L = control.ss(control.tf([1.0], [0.1, 1.0, 0.0]) * control.tf([1 / 400, 1 / 20, 1], [1 / 400, 0.02 / 20, 1]))
    ref = margins(L)

    def refuse(*a, **k):
        raise AssertionError("the exhaustive refinement ran although the level sets answer")

    monkeypatch.setattr(CL, "_refine_all_maxima", refuse)
    m = margins(L)
    assert m.peak_sensitivity == ref.peak_sensitivity
    monkeypatch.undo()
    # a level test that cannot be made (gamma a singular value of D, QZ failure) hands over to the exhaustive search
    monkeypatch.setattr(CL, "level_crossings", lambda *a: None)
    m2 = margins(L)
    assert m2.peak_sensitivity == pytest.approx(ref.peak_sensitivity, rel=1e-9)


@st.composite
def stable_loops(draw):
    """Random SISO loops: 1-4 modes (damping 1e-4 .. 0.5) in random coordinates, a gain, sometimes D != 0."""
    seed = draw(st.integers(0, 2**31 - 1))
    rng = np.random.default_rng(seed)
    k = int(rng.integers(1, 5))
    n = 2 * k
    A = np.zeros((n, n))
    B = rng.standard_normal((n, 1))
    for i in range(k):
        wn, z = 10 ** rng.uniform(0, 3), 10 ** rng.uniform(-4, -0.3)
        A[2 * i:2 * i + 2, 2 * i:2 * i + 2] = [[0, 1], [-wn * wn, -2 * z * wn]]
        B[2 * i + 1] *= wn * wn
    T = rng.standard_normal((n, n))
    A, B = np.linalg.solve(T, A @ T), np.linalg.solve(T, B)
    C = rng.standard_normal((1, n)) @ T * 10 ** rng.uniform(-2, 0.5)
    D = np.zeros((1, 1)) if rng.random() < 0.7 else 0.3 * rng.standard_normal((1, 1))
    dt = None
    if draw(st.booleans()):
        import scipy.linalg

        dt = 10 ** rng.uniform(-4, -2)
        E = scipy.linalg.expm(np.block([[A, B], [np.zeros((1, n + 1))]]) * dt)
        A, B = E[:n, :n], E[:n, n:]
    return SystemData(A, B, C, D, dt), int(rng.choice([60, 300, 2000]))


@settings(max_examples=50, deadline=None, suppress_health_check=[HealthCheck.too_slow, HealthCheck.filter_too_much])
@given(stable_loops())
def test_certified_peak_is_never_below_the_exhaustive_or_a_dense_grid(case):
    sd, points = case
    try:
        cl = CL.unity_feedback_poles(sd)
    except ValueError:
        return
    if not CL.stability(cl, sd.dt)[0]:
        return
    red = ReducedSystems(sd.A, sd.B, sd.C, sd.D, dt=sd.dt)

    def f(x):
        with np.errstate(all="ignore"):
            return 1.0 / np.abs(1.0 + red(np.atleast_1d(np.asarray(x, float)))[:, 0, 0])

    poles = np.concatenate([np.linalg.eigvals(sd.A), cl])
    span = CL.default_grid(poles, sd.dt, points=10)
    w = np.logspace(np.log10(span[0]), np.log10(span[-1]), points)  # no points at the poles
    fw = f(w)
    got = CL._certified_peak(f, w, fw, CL.sensitivity_realization(sd), sd.dt)
    assert got is not None  # the level test was made
    old = CL._refine_all_maxima(f, w, fw, cl, sd.dt)
    dense = np.concatenate([np.linspace(w[i], w[i + 1], 40, endpoint=False) for i in range(w.size - 1)])
    ref = max(old[0], float(np.max(f(dense))))
    assert 20 * np.log10(ref / got[0]) <= 0.01
    # a value of f, not a bound: f re-evaluated at the returned point (near a damping-1e-4 peak f moves
    # ~1e-11 relative over the last bits of x; a bound would sit 0.01 dB = 1e-3 away)
    assert got[0] == pytest.approx(float(f(np.array([got[1]]))[0]), rel=1e-9)
