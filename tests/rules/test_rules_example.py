"""``examples/rhp_zero.toml``: the RHP-zero drive as a design file, read through dvsc.project.

The file must describe exactly :func:`dvsc.pipeline.rules_demo.demo_rhp_drive` (plant and disturbance
statistics), its bias weight must be the one the integral-action rule chooses, and its thesis-recipe
boundary layer (phi = ts) must be reported as thinner than the noise.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
from rules_helpers import file_problem, rhp_design

from dvsc.analysis.servo import servo_loop
from dvsc.design.implemented import implemented_controller
from dvsc.pipeline.rules import layer_check, sliding_statistics

FILE = Path(__file__).resolve().parents[2] / "examples" / "rhp_zero.toml"


@pytest.mark.slow
def test_file_is_the_demo_rhp_drive_and_its_choices_are_the_rules():
    from dvsc.project.api import check_file

    d, r = rhp_design()
    fd, _, base = file_problem(str(FILE))
    p, q = fd.plant, d.plant
    assert np.allclose(p.A, q.A, rtol=1e-12, atol=0) and np.allclose(p.B, q.B, rtol=1e-12, atol=0)
    assert np.allclose(p.C, q.C, rtol=1e-12, atol=0) and p.ts == q.ts and p.input_delay == q.input_delay
    assert fd.track_pitch == d.track_pitch and base is not None
    var = {x.name: x.variance(p.ts) for x in fd.disturbances}
    assert var == pytest.approx({x.name: x.variance(q.ts) for x in d.disturbances}, rel=1e-9)
    spec = check_file(FILE).spec
    assert spec.observer.disturbance_weight == pytest.approx(r.integral.weight, rel=1e-6)
    # the file's phi = ts is thinner than the noise on S, and the check says so
    phi = spec.dvsc.given["phi"]
    k = implemented_controller((p.A, p.B, p.C), r.G, K=phi * (1 - r.alpha), phi=phi, observer=r.observer.observer,
                               ts=p.ts)
    chk = layer_check(phi, sliding_statistics(servo_loop((p.A, p.B, p.C, p.D), k, disturbances=fd.disturbances,
                                                         ts=p.ts)))
    assert chk.ratio > 1.0 and "THINNER THAN THE NOISE" in chk.warnings[0]
