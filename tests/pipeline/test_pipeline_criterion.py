"""The reused auto-rho criterion equals the direct one (:func:`dvsc.analysis.recovery.recovery_error`).

``RecoveryCriterion`` evaluates ``M_o`` through the Sherman-Morrison-Woodbury
identity on resolvent products computed once; the reference reduces
``A - B F`` per rho. Compared for arbitrary feedback gains ``F`` (hypothesis,
random stable plants; no hyperplane design involved), and for the qLTR
designs of Chapter 5 and of the resonant example over many decades of rho.
"""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from dvsc import pipeline as P
from dvsc.analysis.recovery import recovery_error
from dvsc.errors import InputError

#: Agreement of the two routes (dB): the reused M_o is accepted only when its rounding bound is below
#: REUSE_REL_ERR of the criterion (9e-6 dB); measured agreement on these cases is 1e-13 dB.
AGREE_DB = 1e-5


def _direct(plant, target, F):
    rec = recovery_error(plant.A, plant.B, plant.C, F, target.H, target.omega, dt=plant.ts, on_defective="skip")
    return rec.max_relative_error_db_below_crossover


@settings(max_examples=30, deadline=None)
@given(st.integers(2, 7), st.integers(0, 2**31 - 1))
def test_any_feedback_gives_the_direct_value(n, seed):
    rng = np.random.default_rng(seed)
    A = rng.standard_normal((n, n))
    A *= 0.95 / max(np.abs(np.linalg.eigvals(A)))
    B, C = rng.standard_normal((n, 1)), rng.standard_normal((1, n))
    plant = P.discrete_plant(A, B, C, np.zeros((1, 1)), ts=1e-3)
    target = P.design_target(plant, G="input", Q=10.0 ** rng.uniform(0, 4))
    if target.crossover is None:
        return  # no crossover on the grid: the criterion is undefined (tested below)
    crit = P.RecoveryCriterion(plant, target, -0.5)
    F = rng.standard_normal((1, n)) * 10.0 ** rng.uniform(-2, 2)
    fast, _ = crit.error_db(F)
    assert fast == pytest.approx(_direct(plant, target, F), abs=AGREE_DB)


@pytest.mark.parametrize("rho", [1e2, 1e6, 1e10, 1e14, 1e17])
def test_chapter5_designs(ch5, rho):
    crit = P.RecoveryCriterion(ch5["plant"], ch5["target"], -0.92)
    ev = crit(rho)
    ref = P.direct_criterion(ch5["plant"], ch5["target"], -0.92)(rho)
    assert ev.error_db == pytest.approx(ref.error_db, abs=AGREE_DB)
    assert not ev.direct  # the reused form was accurate enough


@pytest.mark.parametrize("rho", [1.0, 1e4, 2.0535e4, 1e8, 1e12, 1e20])
def test_resonant_designs_with_integrator_cancellation(resonant, rho):
    # |T| / |M_o| reaches 1e7 at low frequency (double integrator): the weighted bound still accepts reuse
    crit = P.RecoveryCriterion(resonant["plant"], resonant["target"], resonant["alpha"])
    ev = crit(rho)
    ref = P.direct_criterion(resonant["plant"], resonant["target"], resonant["alpha"])(rho)
    assert ev.error_db == pytest.approx(ref.error_db, abs=AGREE_DB)
    assert crit.direct_evaluations == 0


def test_no_crossover_is_an_input_error():
    plant = P.discrete_plant([[0.5]], [[1.0]], [[1.0]], ts=1e-3)
    target = P.design_target(plant, G="input", Q=1e-6)
    with pytest.raises(InputError, match="does not cross"):
        P.RecoveryCriterion(plant, target, -0.5)


def test_reused_and_naive_searches_choose_the_same_rho(resonant):
    kw = {"tolerance_db": -18, "rho_min": 1, "rho_max": 1e20, "refine": 6}
    fast = P.auto_rho(resonant["plant"], resonant["target"], resonant["alpha"], **kw)
    slow = P.auto_rho(resonant["plant"], resonant["target"], resonant["alpha"], reuse=False, **kw)
    assert fast.rho == slow.rho and [p.rho for p in fast.scan] == [p.rho for p in slow.scan]
    assert max(abs(a.error_db - b.error_db) for a, b in zip(fast.scan, slow.scan)) < AGREE_DB


def test_warm_start_is_passed_when_the_design_accepts_it(resonant, monkeypatch):
    from dvsc import design as D

    real, seen = D.lqr_hyperplane, []

    def with_x0(A, B, Qd, alpha, *, X0=None, **kw):
        seen.append(X0)
        return real(A, B, Qd, alpha, **kw)

    monkeypatch.setattr(D, "lqr_hyperplane", with_x0)
    crit = P.RecoveryCriterion(resonant["plant"], resonant["target"], resonant["alpha"])
    first, second = crit(1e3), crit(1e4)
    assert seen[0] is None and seen[1] is first.design.P  # the nearest rho's Riccati solution
    assert second.error_db == pytest.approx(P.direct_criterion(resonant["plant"], resonant["target"],
                                                               resonant["alpha"])(1e4).error_db, abs=AGREE_DB)
