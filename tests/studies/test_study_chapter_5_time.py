"""Chapter 5 time-domain study (Sections 5.3, 5.4; Figures 5.9-5.11)."""

from __future__ import annotations

import numpy as np
import pytest

from dvsc.studies.chapter_5_time import run_chapter_5_time


@pytest.fixture(scope="module")
def study():
    return run_chapter_5_time()


def test_one_track_step_settles_in_a_few_ms_with_small_effort(study):
    """Figure 5.9: thesis ~4.5 ms; measured 3.24 ms (2 % band), peak |u| 2.8e-3 A."""
    f = study.figures["one_track"]
    assert 2.0 < f["settling_time_ms"] < 5.0
    assert f["settling_time_ms"] == pytest.approx(3.24, abs=0.05)
    assert f["peak_u"] < 5e-3
    assert f["final_tracks"] == pytest.approx(1.0, abs=1e-6)
    assert f["inside_boundary_layer_throughout"]


def test_25_track_initial_condition_leaves_and_returns(study):
    """Figure 5.10: S_hat leaves the layer at step 1 and is back by step 4 (measured)."""
    f = study.figures["ic_25"]
    assert f["left_at_step"] == 1
    assert f["returned_at_step"] is not None and f["returned_at_step"] <= 6
    assert len(f["excursions"]) == 1
    assert f["max_abs_s_over_phi"] > 1.5
    assert f["reaching_condition_held"]
    r = study.ic_25
    assert r.inside[f["returned_at_step"]:].all()
    assert abs(r.y[-1]) * study.tpi < 1e-6


def test_25_track_seek_leaves_and_returns(study):
    """Figure 5.11 in the compensator loop (Figure 5.6): mirror image of the initial-condition run."""
    f = study.figures["seek_25"]
    assert f["left_at_step"] == 1 and f["returned_at_step"] <= 6
    assert np.allclose(study.seek_25.s_hat, -study.ic_25.s_hat, rtol=1e-9, atol=1e-12 * study.phi)


def test_tracking_loop_stays_in_the_layer(study):
    """With the listing C.2 reference model and an exact model, S_hat stays at rounding level."""
    assert study.figures["seek_25_tracking"]["max_abs_s_over_phi"] < 1e-9
    assert study.figures["one_track_tracking"]["settling_time_ms"] < 2.0
    assert study.to_dict()["figures"]["thesis"]["one_track_settling_ms"] == 4.5
