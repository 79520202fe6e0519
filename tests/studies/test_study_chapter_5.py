"""Chapter 5 (Sections 5.2-5.3): target filter, qLTR hyperplanes and their recovery."""

from __future__ import annotations

import json

import numpy as np
import pytest

from dvsc.studies.chapter_5 import run_chapter_5_design, target_closed_form


@pytest.fixture(scope="module")
def ch5():
    # rho = 1e8 is added to show the approach; the thesis's values are 1e14, 1e16, 1e17
    return run_chapter_5_design(rhos=(1e8, 1e14, 1e16, 1e17))


def test_target_crossover_between_1000_and_1300(ch5):
    """Section 5.2 / Figure 5.7: crossover 'near 1000 rad/s'; closed form (ERRATA) 1219.26 rad/s."""
    wc = ch5.target_loop.crossover
    assert 1000.0 <= wc <= 1300.0
    assert wc == pytest.approx(target_closed_form(40e-6)["crossover"], rel=1e-10)
    assert ch5.target.H[0, 0] == pytest.approx(ch5.closed_form["h"], rel=1e-12)
    assert np.all(np.abs(ch5.target.observer_poles) < 1)


def test_qltr_hyperplanes_have_alpha(ch5):
    """F = G (A - alpha I)/(G B) puts alpha = -0.92 in A - BF (eq. 4.2)."""
    for d in ch5.designs:
        ev = np.linalg.eigvals(ch5.A - ch5.B @ np.atleast_2d(d.F))
        assert np.min(np.abs(ev + 0.92)) <= 1e-9
        assert np.all(np.abs(ev) < 1)


def test_recovery_approaches_target_as_rho_rises(ch5):
    """Figure 5.8 / Conjecture 4.1: the loop G K moves towards C Phi H as rho grows, then saturates."""
    errs = [r.max_relative_error_db_below_crossover for r in ch5.recovery]
    wcs = [r.compensator_crossover for r in ch5.recovery]
    wt = ch5.target_loop.crossover
    assert errs[0] > errs[1] + 1.0  # rho = 1e8 is clearly worse than 1e14
    assert all(b <= a + 1e-6 for a, b in zip(errs[1:], errs[2:]))
    assert abs(wcs[0] - wt) > abs(wcs[1] - wt)
    # measured: compensator crossover 1119.55 rad/s vs target 1219.26, -18.87 dB below crossover
    for r in ch5.recovery[1:]:
        assert 1050.0 <= r.compensator_crossover <= wt
        assert -25.0 < r.max_relative_error_db_below_crossover < -12.0


def test_theorem_4_1_residues_and_eq_5_12(ch5):
    """Eq. 4.20 reproduces M_o; recovery is not exact, and eq. 5.12 does not hold termwise."""
    for r, rc in zip(ch5.recovery, ch5.residue_checks):
        assert r.modal_error <= 1e-9
        assert r.identity_error <= 1e-8
        assert not rc.exact_recovery
        # with unit-norm left eigenvectors every |v_i^* H| is |H| (H = h e1 and each v_i
        # is dominated by its first entry), so the sum in eq. 5.12 depends only on the
        # arbitrary eigenvector signs: it is 0, 2h or 4h in size, never "small" by design
        np.testing.assert_allclose(np.abs(rc.vH_unit), np.linalg.norm(ch5.target.H), rtol=1e-6)


def test_loop_margins(ch5):
    assert ch5.target_margins.closed_loop_stable
    for mg in ch5.loop_margins[1:]:
        assert mg.closed_loop_stable
        assert mg.pm > 60.0 and mg.gm_db > 10.0


def test_figures_and_json(ch5):
    d = ch5.figure_data("5.8")
    assert set(d["sigma_db"]) == {"target", "rho = 1e+08", "rho = 1e+14", "rho = 1e+16", "rho = 1e+17"}
    assert len(d["omega"]) == 700
    json.dumps(ch5.to_dict())
    pytest.importorskip("matplotlib")
    import matplotlib.pyplot as plt

    ax = ch5.plot("5.7")
    assert ax.get_xscale() == "log"
    plt.close("all")
