"""Plant building, family perturbations, auto-rho, robustness and the less common file features of dvsc.project."""

from __future__ import annotations

import dataclasses
import json
import math
from pathlib import Path

import numpy as np
import pytest

from dvsc.project import check_file, design_file
from dvsc.project.build import perturb, plant_of
from dvsc.project.schema_plant import ModelPlant, ModeSpec, ModesPlant, SsPlant, TfPlant

EXAMPLES = Path(__file__).resolve().parents[2] / "examples"


def test_input_delay_discretization_of_an_integrator():
    # y' = u(t - tau): y(k+1) = y(k) + (ts - tau) u(k) + tau u(k-1), state [y; u(k-1)]
    ts, frac = 1e-3, 0.3
    p = plant_of(TfPlant(kind="tf", ts=ts, input_delay=frac, num=(1.0,), den=(1.0, 0.0)))
    assert p.n == 2 and p.delay_state and p.state_names[-1] == "u(k-1)"
    assert np.allclose(p.A, [[1, frac * ts], [0, 0]], rtol=1e-14, atol=0)
    assert np.allclose(p.B[:, 0], [(1 - frac) * ts, 1], rtol=1e-14)
    assert np.array_equal(p.C, [[1.0, 0.0]])


def test_every_plant_kind_gives_the_same_double_integrator():
    """tf, ss and a rigid-body mode describe 1/s^2: the same sampled frequency response."""
    from dvsc.lti.freqresp import freqresp

    ts = 1e-3
    plants = [plant_of(TfPlant(kind="tf", ts=ts, num=(1.0,), den=(1.0, 0.0, 0.0))),
              plant_of(SsPlant(kind="ss", ts=ts, A=((0.0, 1.0), (0.0, 0.0)), B=((0.0,), (1.0,)), C=((1.0, 0.0),))),
              plant_of(ModesPlant(kind="modes", ts=ts, modes=(ModeSpec(gain=1.0, frequency_hz=0.0),)))]
    w = np.logspace(-1, math.log10(math.pi / ts) - 0.01, 40)
    ref = freqresp(plants[0].A, plants[0].B, plants[0].C, plants[0].D, w, dt=ts)
    for p in plants[1:]:
        got = freqresp(p.A, p.B, p.C, p.D, w, dt=ts)
        assert np.allclose(got, ref, rtol=1e-11)  # realisations differ; the transfer function does not


def test_chapter5_plant_zeros():
    c = check_file(EXAMPLES / "chapter5.toml")
    z = np.sort(c.diagnostics.zeros.real)
    # high-precision values (mpmath root of C (zI - A)^-1 B for the ZOH disk drive)
    assert np.allclose(z, [-9.681315688608684, -0.9871919760533025, -0.10069366592138406], rtol=1e-8)
    assert any("non-minimum phase" in w and "-9.68" in w for w in c.warnings)  # the ZOH sampling zero (Section 1.3)


def test_double_integrator_zero_at_minus_one_is_a_note_not_a_warning():
    """Issue 15.7: the ZOH zero at exactly -1 of a double integrator is expected, explained once."""
    c = check_file(EXAMPLES / "double_integrator.toml")
    assert not any("unit circle" in w for w in c.warnings)
    assert len([n for n in c.notes if "-1" in n]) == 1
    assert c.summary().count("z = -1") == 1


def test_perturb_paths():
    spec = ModesPlant(kind="modes", ts=4e-5, input_delay=0.4,
                      modes=(ModeSpec(gain=4e7, frequency_hz=0.0), ModeSpec(gain=1e7, frequency_hz=3000.0,
                                                                            damping=0.02)))
    q = perturb(spec, {"plant.modes[1].frequency_hz": 1.1, "plant.input_delay": 0.5}, "relative")
    assert q.modes[1].frequency_hz == pytest.approx(3300.0) and q.input_delay == pytest.approx(0.2)
    assert q.modes[0] == spec.modes[0]
    q = perturb(spec, {"plant.modes[0].gain": 5e7}, "absolute")
    assert q.modes[0].gain == 5e7
    m = ModelPlant(kind="model", ts=4e-5, model="disk-drive")
    q = perturb(m, {"plant.parameters.J": 2.0}, "relative")
    assert q.parameters["J"] == pytest.approx(1e-4)
    t = SsPlant(kind="ss", ts=1e-3, A=((0.0, 1.0), (0.0, 0.0)), B=((0.0,), (1.0,)), C=((1.0, 0.0),))
    q = perturb(t, {"plant.A[0][1]": 3.0}, "absolute")
    assert q.A == ((0.0, 3.0), (0.0, 0.0))
    with pytest.raises(ValueError):  # a perturbed plant is validated like the file's own
        perturb(spec, {"plant.modes[0].gain": 0.0}, "relative")


def test_resonant_auto_rho(runs):
    r, d = runs[("resonant_actuator.toml", "design")]
    assert r.exit_code == 0, r.output
    doc = json.loads((d / "design.json").read_text())
    a = doc["auto_rho"]
    assert a["reached"] is True and a["tolerance_db"] == -18.0
    assert a["error_db"] <= -18.0 and 1e4 < a["rho"] < 1e5
    assert doc["designs"][0]["rho"] == a["rho"]
    # the scan is monotone here and every rho below the answer fails the tolerance
    below = [s["error_db"] for s in a["scan"] if s["rho"] < a["rho"]]
    assert below and all(e > -18.0 for e in below)
    z = np.array(doc["diagnostics"]["zeros_outside"], dtype=float)
    assert z.shape == (1, 2) and z[0, 0] == pytest.approx(-3.032, abs=1e-3) and z[0, 1] == 0.0


def test_resonant_default_tolerance_not_reachable(tmp_path):
    """At the default -20 dB the non-minimum-phase sampling zero limits recovery (Section 1.3)."""
    text = (EXAMPLES / "resonant_actuator.toml").read_text()
    text = text.replace("tolerance_db = -18", "# tolerance_db default").replace("rho_min = 1\n", "rho_min = 1e2\n").replace("rho_max = 1e20", "rho_max = 1e10")
    text = text.split("[family]")[0]
    p = tmp_path / "res.toml"
    p.write_text(text)
    run = design_file(p, family=False)
    a = run.auto
    assert not a.reached and a.tolerance_db == -20.0
    assert -19.5 < a.error_db < -18.0 and a.rho >= 1e8
    assert "non-minimum phase" in a.cause and "-3.03" in a.cause  # the sampling zero is named as the cause
    assert "levels off" in a.cause


def test_family_worst_member_and_stability(tmp_path):
    text = (EXAMPLES / "double_integrator.toml").read_text().split("[family]")[0]
    text += '[family]\nperturb = "relative"\nscenarios = []\n[family.grid]\n"plant.num[0]" = [1.0, 1.3, 1000.0]\n'
    p = tmp_path / "fam.toml"
    p.write_text(text)
    run = design_file(p)
    rb = run.robustness
    assert [m.stable for m in rb.members] == [True, True, False]
    assert not rb.all_stable and rb.worst_member == "num[0]=1000"
    assert "unstable inside the boundary layer" in rb.worst_reason
    assert rb.members[2].spectral_radius > 1
    w = rb.worst["spectral_radius"]
    assert w["member"] == "num[0]=1000" and w["value"] == rb.members[2].spectral_radius
    assert rb.mean["spectral_radius"] == pytest.approx(np.mean([m.spectral_radius for m in rb.members]))
    # the nominal member is the nominal loop: the spectral radius is the slowest closed-loop pole
    from dvsc.pipeline import inside_layer_loop

    Acl, _ = inside_layer_loop(run.check.plant, run.design.F, run.observer, True)
    assert rb.members[0].spectral_radius == pytest.approx(np.max(np.abs(np.linalg.eigvals(Acl))), rel=1e-12)


# The disk drive of Chapter 5 with the windage model of Table 2.1 as a disturbance state (eqs. 2.31-2.32).
# (The Goh plant of Example 2.1 was used here until the Riccati certification of wave 1 refused its LQR
# hyperplanes; the plumbing tested is the same.)
DS_FILE = """
[plant]
kind = "model"
model = "disk-drive"
ts = 40e-6
tpi = 17500

[target]
method = "kalman"
G = [0.05, 0, 0, 0]
Q = [1, 0, 0, 0]

[dvsc]
alpha = -0.92
dt = 40e-6
phi = 40e-6

[hyperplane]
method = "lqr"
Qd = [1e14, 0, 0, 0]
lqr_method = "LQM"

[observer]
augmentation = "disturbance-state"
disturbance_weight = 1e-6
[observer.disturbance]
kind = "windage"
parameters = { percent_f1 = 0.8, percent_f2 = 1.2, percent_z = 1.2 }

[[scenarios]]
name = "windage"
kind = "step"
amplitude = 1
duration = 0.002
  [[scenarios.disturbances]]
  kind = "noise"
  std = 0.01
  seed = 3
  model = { kind = "windage" }
"""


def test_lqr_hyperplane_disturbance_state_observer(tmp_path):
    from dvsc.errors import DesignFileError
    from dvsc.project import simulate_file

    p = tmp_path / "ds.toml"
    p.write_text(DS_FILE.replace('"LQM"', '"least_squares"').replace("Qd = [1e14", "Qd = [1e8"))  # Remark 5.2: < 3.3e9
    with pytest.raises(DesignFileError) as ei:
        design_file(p)
    (msg,) = ei.value.problems
    assert "hyperplane.Qd with lqr_method = 'least_squares', dvsc.alpha = -0.92: the hyperplane cannot be designed" in msg
    assert "Remark 5.2" in msg
    p.write_text(DS_FILE.replace('"LQM"', '"constrained"'))
    run = design_file(p)
    obs = run.observer
    assert obs.observer.kind == "disturbance_state" and obs.observer.m == 8  # 4 plant + 4 windage states
    assert np.max(np.abs(obs.poles)) < 1
    sim = simulate_file(p)
    r = sim.runs[0]
    assert r.result.feedforward and np.any(r.result.d_hat != 0) and np.any(r.result.d != 0)
    again = simulate_file(p)  # seeded noise: bit-for-bit repeatable
    assert np.array_equal(again.runs[0].result.y, r.result.y)


def test_discrete_state_space_plant(tmp_path):
    p = tmp_path / "dss.toml"
    p.write_text("""
[plant]
kind = "ss"
time = "discrete"
A = [[1, 0.001], [0, 1]]
B = [5e-7, 1e-3]
C = [[1, 0]]
ts = 1e-3

[target]
method = "kalman"
G = "input"
Q = 1e6

[dvsc]
alpha = -0.5
K = 1.5e-3
dt = 1e-3

[hyperplane]
method = "qltr"
rho = [1e4]
""")
    run = design_file(p)
    assert run.check.plant.Ac is None and np.array_equal(run.check.plant.A, [[1, 0.001], [0, 1]])
    assert run.check.parameters.phi == pytest.approx(1e-3)  # from K = phi (1 - alpha)
    assert run.design.closed_loop_stable and run.design.recovery_error_db < -20


def test_readme_example_is_the_resonant_example():
    import re
    import tomllib

    from dvsc.project import parse_design

    readme = (EXAMPLES.parent / "README.md").read_text()
    section = readme.split("<!-- BEGIN design-files -->")[1].split("<!-- END design-files -->")[0]
    block = re.search(r"```toml\n(.*?)```", section, flags=re.S).group(1)
    doc = tomllib.loads(block)
    ex = tomllib.loads((EXAMPLES / "resonant_actuator.toml").read_text())
    doc["meta"] = ex["meta"]
    a = parse_design(doc, "README")
    b = parse_design(ex, "README")
    assert dataclasses.replace(a, source={}) == dataclasses.replace(b, source={})
    assert "unit step" not in block  # the README shows the resonant file, not another one


def test_placement_in_the_s_plane(tmp_path):
    text = (EXAMPLES / "double_integrator.toml").read_text().split("[observer]")[0]
    text = text.replace("poles = [0.95]", 'poles = [-50]\ndomain = "s"')
    p = tmp_path / "s.toml"
    p.write_text(text)
    run = design_file(p)
    ev = np.sort_complex(run.design.closed_loop_poles)
    assert np.allclose(ev, np.sort_complex([-0.5, math.exp(-50 * 1e-3)]), atol=1e-9)
    # the sliding dynamics A_eq keep alpha and the placed surface pole (eq. 2.37)
    assert np.allclose(np.sort(run.design.sliding_poles.real), np.sort([-0.5, math.exp(-0.05)]), atol=1e-9)
