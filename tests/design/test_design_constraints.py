"""DVSC parameter constraints, eqs. (2.42)-(2.47), Remark 5.1, eq. (5.11)."""

import numpy as np
import pytest

from dvsc.design import DETERMINING_TRIPLES, UNDETERMINED_TRIPLES, DvscParameters, solve_constraints
from dvsc.design.constraints import NAMES
from dvsc.errors import InfeasibleError, InputError


def test_design_constraints_thesis_case_section_5_2():
    # Section 5.2: alpha = -0.92, dt = ts = 40e-6, phi = 1 * ts  ->  gamma = 3.2e-6, epsilon = 0.92
    p = solve_constraints(alpha=-0.92, dt=40e-6, phi=40e-6)
    assert p.gamma == pytest.approx(3.2e-6, rel=1e-12)
    assert p.epsilon == pytest.approx(0.92, rel=1e-12)
    assert p.K == pytest.approx(40e-6 * (1 + 0.92), rel=1e-14)  # listing C.2: K = phi (1 - alp)
    assert p.given == ("alpha", "dt", "phi")
    assert max(p.residuals().values()) < 1e-15


def test_design_constraints_matches_listing_c2_matrix_inverse():
    # listing C.2: M = inv([1 2ts; 1 ts]) * [phi (1 - alp); phi]
    ts, alp = 40e-6, -0.92
    phi = ts
    M = np.linalg.solve([[1, 2 * ts], [1, ts]], [phi * (1 - alp), phi])
    p = solve_constraints(alpha=alp, dt=ts, phi=phi)
    assert p.gamma == pytest.approx(M[0], rel=1e-10)
    assert p.epsilon == pytest.approx(M[1], rel=1e-10)


def test_design_constraints_triples_classified():
    assert len(DETERMINING_TRIPLES) == 16
    assert len(UNDETERMINED_TRIPLES) == 4
    assert all(set(t) <= {"alpha", "phi", "K", "gamma"} for t in UNDETERMINED_TRIPLES)
    assert len(set(DETERMINING_TRIPLES) | set(UNDETERMINED_TRIPLES)) == 20


@pytest.mark.parametrize("triple", DETERMINING_TRIPLES)
def test_design_constraints_every_determining_triple_round_trips(triple):
    base = solve_constraints(alpha=-0.37, dt=1e-3, phi=2.5e-2).to_dict()
    p = solve_constraints(**{k: base[k] for k in triple})
    for k in NAMES:
        assert getattr(p, k) == pytest.approx(base[k], rel=1e-13), k
    assert max(p.residuals().values()) < 1e-14


@pytest.mark.parametrize("triple", UNDETERMINED_TRIPLES)
def test_design_constraints_undetermined_triple_says_so(triple):
    base = solve_constraints(alpha=-0.5, dt=1e-3, phi=1e-2).to_dict()
    with pytest.raises(InputError, match="do not determine the rest"):
        solve_constraints(**{k: base[k] for k in triple})


@pytest.mark.parametrize("n_given", [0, 1, 2, 4, 6])
def test_design_constraints_needs_exactly_three(n_given):
    base = solve_constraints(alpha=-0.5, dt=1e-3, phi=1e-2).to_dict()
    kw = {k: base[k] for k in NAMES[:n_given]}
    with pytest.raises(InputError, match="exactly three"):
        solve_constraints(**kw)


@pytest.mark.parametrize(
    "kw, pattern",
    [
        (dict(alpha=0.5, dt=40e-6, phi=40e-6), r"epsilon > 0 \(eq. 2.46\)"),  # epsilon = -alpha phi/dt
        (dict(alpha=-1.0, dt=40e-6, phi=40e-6), r"alpha in \(-1, 1\), alpha != 0 \(eq. 2.47\)"),
        (dict(alpha=0.0, dt=40e-6, phi=40e-6), r"eq. 2.47"),
        (dict(alpha=1.3, dt=40e-6, phi=40e-6), r"eq. 2.47"),
        (dict(gamma=-1e-6, dt=40e-6, phi=40e-6), r"given gamma .* gamma > 0 \(eq. 2.45\)"),
        (dict(epsilon=-1.0, dt=40e-6, phi=40e-6), r"given epsilon = -1 violates epsilon > 0 \(eq. 2.46\)"),
        (dict(K=1e-4, gamma=3e-4, dt=40e-6), r"solved epsilon"),  # K < gamma -> dt eps = (K - gamma)/2 < 0
        (dict(K=1e-4, epsilon=1.0, dt=1e-3), r"solved phi .* phi > 0"),  # phi = K - eps dt < 0
        (dict(phi=1.0, K=3.0, epsilon=1.0), r"solved gamma = -1 .*need alpha > -1"),  # alpha = -2
        (dict(alpha=-0.5, dt=-1.0, phi=1.0), r"given dt .* dt > 0"),
    ],
)
def test_design_constraints_violations_are_named(kw, pattern):
    with pytest.raises(InfeasibleError, match=pattern):
        solve_constraints(**kw)


def test_design_constraints_admissible_alpha_is_negative():
    # gamma = phi (1 + alpha) > 0 and epsilon = -alpha phi/dt > 0  <=>  -1 < alpha < 0
    for a in np.linspace(-0.99, -0.01, 25):
        p = solve_constraints(alpha=a, dt=1.0, phi=1.0)
        assert p.gamma > 0 and p.epsilon > 0
    for a in (0.01, 0.5, 0.99):
        with pytest.raises(InfeasibleError, match="need alpha < 0"):
            solve_constraints(alpha=a, dt=1.0, phi=1.0)


def test_design_constraints_input_errors_and_dict():
    with pytest.raises(InputError, match="alpha"):
        solve_constraints(alpha="x", dt=1.0, phi=1.0)
    with pytest.raises(InputError, match="finite"):
        solve_constraints(alpha=np.nan, dt=1.0, phi=1.0)
    p = solve_constraints(alpha=-0.92, dt=40e-6, phi=40e-6)
    d = p.to_dict()
    assert set(d) == set(NAMES) | {"given"} and d["given"] == ["alpha", "dt", "phi"]
    assert isinstance(p, DvscParameters)
    with pytest.raises(Exception):
        p.alpha = 0.1  # frozen
