"""``examples/chapter5.toml`` computes exactly the Chapter 5 design of ``dvsc reproduce chapter-5``.

The reproduction runs :func:`dvsc.studies.chapter_5.run_chapter_5_design`
(listing C.2: ZOH disk drive at 40 us, dlqe target filter with H = A M,
alpha = -0.92, phi = dt = ts, qLTR for rho = 1e14, 1e16, 1e17). The design
file must give the same numbers bit for bit (same computation, not a copy).
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from dvsc.project import design_file

EXAMPLE = Path(__file__).resolve().parents[2] / "examples" / "chapter5.toml"


@pytest.fixture(scope="module")
def both():
    from dvsc.reproduce.chapter_5 import DESIGN_ARGS  # what `dvsc reproduce chapter-5` passes
    from dvsc.studies.chapter_5 import run_chapter_5_design

    return design_file(EXAMPLE, family=False), run_chapter_5_design(**DESIGN_ARGS)


def test_plant_and_target_identical(both):
    run, study = both
    p = run.check.plant
    assert np.array_equal(p.A, study.A) and np.array_equal(p.B, study.B) and np.array_equal(p.C, study.C)
    assert p.ts == study.ts
    assert np.array_equal(run.check.target.H, study.target.H)
    assert np.array_equal(run.check.target.M, study.target.M)
    assert run.check.target.crossover == study.target_loop.crossover
    # Section 5.2: gamma = 3.2e-6, epsilon = 0.92 (eq. 5.11)
    prm = run.check.parameters
    assert prm.alpha == study.alpha == -0.92
    assert prm.gamma == pytest.approx(3.2e-6, rel=1e-12) and prm.epsilon == pytest.approx(0.92, rel=1e-12)


def test_hyperplanes_identical(both):
    run, study = both
    assert tuple(a.rho for a in run.analyses) == study.rhos == (1e14, 1e16, 1e17)
    assert np.array_equal(run.check.omega, study.omega)
    for a, d, rec in zip(run.analyses, study.qltr.designs, study.recovery):
        assert np.array_equal(a.F, np.atleast_2d(d.F))
        assert np.array_equal(a.G.ravel(), np.ravel(d.G))
        assert np.array_equal(a.Q, d.Q)
        assert a.riccati_residual == d.riccati_residual
        assert a.recovery_error_db == rec.max_relative_error_db_below_crossover
        assert a.error_db_below_crossover == rec.max_error_db_below_crossover
        assert a.crossover == rec.compensator_crossover
        assert np.array_equal(a.recovery.sigma_E, rec.sigma_E)


def test_margins_agree(both):
    run, study = both
    for a, m in zip(run.analyses, study.loop_margins):
        # the design file searches margins on its own grid; crossings are refined to full precision
        assert a.margins.pm == pytest.approx(m.pm, rel=1e-9)
        assert a.margins.gm_db == pytest.approx(m.gm_db, rel=1e-9)
        assert a.peak_sensitivity == pytest.approx(m.peak_sensitivity, rel=1e-6)
