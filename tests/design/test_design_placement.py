"""Hyperplane by pole placement: Example 2.1 (Section 2.5, listing A.1), eq. (2.37)."""

import numpy as np
import pytest

from dvsc.design import placement_hyperplane, sliding_matrix
from dvsc.errors import DimensionError, InputError

# listing A.1
CPOLE = np.array(
    [
        4.611643777792891e-001 + 8.682636351410205e-001j,
        4.611643777792891e-001 - 8.682636351410205e-001j,
        9.016391355195683e-001,
        7.709338644383628e-001,
    ]
)
PHI = 0.1


@pytest.fixture(scope="module")
def goh():
    from dvsc.models import goh_plant_discrete

    s = goh_plant_discrete()
    return np.asarray(s.A), np.asarray(s.B)


def test_design_example_2_1_sliding_dynamics_eq_2_37(goh):
    A, B = goh
    lam = CPOLE[3].real  # lambda = cpole(4)
    d = placement_hyperplane(A, B, CPOLE, lam)
    # eig(A_eq) = the placed poles (Example 2.1): A_eq = A - B G/(GB) (A - (1 - K/phi) I), K = phi (1 - lambda)
    K = PHI * (1 - lam)
    assert 1 - K / PHI == pytest.approx(lam, rel=1e-15)
    Aeq = sliding_matrix(A, B, d.G, 1 - K / PHI)
    T = 2.0 ** np.round(np.log2(np.abs(np.linalg.solve(np.eye(4) * 0.5 - A, B[:, 0]))))  # an exact scaling
    ev = np.linalg.eigvals(Aeq / T[:, None] * T[None, :])
    for p in CPOLE:
        assert np.min(np.abs(ev - p)) < 1e-9
    assert d.max_pole_error < 1e-9
    assert np.allclose(d.A_eq, Aeq, rtol=0, atol=0)
    # G: unit norm, G B > 0 (ERRATA sign convention), left eigenvector of A - B F at lambda
    assert np.linalg.norm(d.G) == pytest.approx(1.0, rel=1e-14)
    assert float(d.G @ B[:, 0]) > 0
    Acl = A - B @ d.F
    Ts = np.abs(d.G) + 1e-300
    assert np.max(np.abs(d.G @ Acl - lam * d.G) / (np.abs(d.G) @ np.abs(Acl) + Ts)) < 1e-10
    # the n - 1 poles of the motion on S = 0 are the other three
    assert sorted(np.round(d.surface_poles, 8), key=lambda z: (z.real, z.imag)) == sorted(
        np.round(CPOLE[:3], 8), key=lambda z: (z.real, z.imag)
    )
    assert d.lam == lam and d.F.shape == (1, 4)
    js = d.to_dict()
    assert js["lam"] == lam and len(js["sliding_poles"]) == 4


def test_design_placement_hyperplane_errors(goh):
    A, B = goh
    with pytest.raises(InputError, match="lam must be one of the real requested poles"):
        placement_hyperplane(A, B, CPOLE, 0.5)
    with pytest.raises(InputError, match="lam must be one of the real"):
        placement_hyperplane(A, B, CPOLE, CPOLE[0].real)  # real part of a complex pole
    with pytest.raises(DimensionError, match="single column"):
        placement_hyperplane(A, np.hstack([B, B]), CPOLE, CPOLE[3].real)


def test_design_placement_hyperplane_plot(goh):
    A, B = goh
    d = placement_hyperplane(A, B, CPOLE, CPOLE[3].real)
    fig = d.plot()
    assert len(fig.axes[0].lines) >= 3
