"""Plant building, diagnostics, auto-rho and robustness of dvsc.project."""

from __future__ import annotations

import dataclasses
import json
import math
from pathlib import Path

import numpy as np
import pytest

from dvsc.project import (
    auto_rho,
    build_plant,
    design_file,
    modal_realization,
    perturb_plant,
    plant_diagnostics,
    transmission_zeros,
)
from dvsc.project.schema import ModeSpec, PlantSpec

EXAMPLES = Path(__file__).resolve().parents[2] / "examples"


def test_modal_realization_is_sum_of_modes():
    from dvsc.analysis.frequency import freqresp_batch

    modes = (ModeSpec(4e7, 0.0, 0.0), ModeSpec(1.2e7, 3200.0, 0.03), ModeSpec(8e6, 6800.0, 0.02))
    A, B, C = modal_realization(modes)
    w = np.logspace(2, 5, 50)
    got = freqresp_batch(A, B, C, None, w)[:, 0, 0]
    s = 1j * w
    want = sum(m.gain / (s**2 + 2 * m.damping * (2 * np.pi * m.frequency_hz) * s + (2 * np.pi * m.frequency_hz) ** 2) for m in modes)
    assert np.allclose(got, want, rtol=1e-12)


def test_input_delay_discretization_of_an_integrator():
    # y' = u(t - tau): y(k+1) = y(k) + (ts - tau) u(k) + tau u(k-1), state [y; u(k-1)]
    ts, frac = 1e-3, 0.3
    spec = PlantSpec(kind="tf", time="continuous", ts=ts, input_delay=frac, num=(1.0,), den=(1.0, 0.0))
    p = build_plant(spec)
    assert p.n == 2 and p.delay_state and p.state_names[-1] == "u(k-1)"
    assert np.allclose(p.A, [[1, frac * ts], [0, 0]], rtol=1e-14, atol=0)
    assert np.allclose(p.B[:, 0], [(1 - frac) * ts, 1], rtol=1e-14)
    assert np.array_equal(p.C, [[1.0, 0.0]])


def test_zoh_sampling_zeros_of_triple_integrator():
    # ZOH of 1/s^3 has zeros -2 -/+ sqrt(3) (Astrom, Hagander, Sternby): non-minimum phase after sampling
    spec = PlantSpec(kind="tf", time="continuous", ts=0.01, num=(1.0,), den=(1.0, 0.0, 0.0, 0.0))
    p = build_plant(spec)
    z = np.sort(transmission_zeros(p.A, p.B, p.C, p.D).real)
    assert np.allclose(z, [-2 - math.sqrt(3), -2 + math.sqrt(3)], rtol=1e-9)
    d = plant_diagnostics(p)
    assert not d.minimum_phase and d.zeros_outside.size == 1
    assert "non-minimum phase" in d.warnings[0] and "-3.732" in d.warnings[0]
    assert d.stabilizable and d.detectable


def test_chapter5_plant_zeros():
    from dvsc.project import check_file

    c = check_file(EXAMPLES / "chapter5.toml")
    z = np.sort(c.diagnostics.zeros.real)
    # high-precision values (mpmath root of C (zI - A)^-1 B for the ZOH disk drive)
    assert np.allclose(z, [-9.681315688608684, -0.9871919760533025, -0.10069366592138406], rtol=1e-8)
    assert any("outside the unit circle at -9.681" in w for w in c.warnings)


def test_perturb_plant_paths():
    spec = PlantSpec(kind="modes", time="continuous", ts=4e-5, input_delay=0.4,
                     modes=(ModeSpec(4e7, 0.0, 0.0), ModeSpec(1e7, 3000.0, 0.02)))
    q = perturb_plant(spec, {"plant.modes[1].frequency_hz": 1.1, "plant.input_delay": 0.5}, "relative")
    assert q.modes[1].frequency_hz == pytest.approx(3300.0) and q.input_delay == pytest.approx(0.2)
    assert q.modes[0] == spec.modes[0]
    q = perturb_plant(spec, {"plant.modes[0].gain": 5e7}, "absolute")
    assert q.modes[0].gain == 5e7
    m = PlantSpec(kind="model", time="continuous", ts=4e-5, model="disk-drive")
    q = perturb_plant(m, {"plant.parameters.J": 2.0}, "relative")
    assert q.parameters["J"] == pytest.approx(1e-4)
    t = PlantSpec(kind="ss", time="continuous", ts=1e-3, A=((0.0, 1.0), (0.0, 0.0)), B=((0.0,), (1.0,)), C=((1.0, 0.0),), D=((0.0,),))
    q = perturb_plant(t, {"plant.A[0][1]": 3.0}, "absolute")
    assert q.A == ((0.0, 3.0), (0.0, 0.0))


def test_auto_rho_finds_smallest_passing_rho():
    # error falls 2 dB per decade from 0 dB at rho = 1: -20 dB is first met at rho = 1e10
    calls = []

    def ev(rho):
        calls.append(rho)
        return -2.0 * math.log10(rho)

    r = auto_rho(ev, tolerance_db=-15.0, rho_min=1.0, rho_max=1e20, refine=8)
    assert r.reached and r.error_db <= -15.0
    assert r.rho == pytest.approx(10**7.5, rel=10 ** (1 / 2**8) - 1)  # to 1/256 decade
    assert max(calls) <= 1e8 and "smallest rho" in r.message


def test_auto_rho_reports_limiting_cause():
    from dvsc.errors import RiccatiError

    def ev(rho):
        if rho > 1e6:
            raise RiccatiError("no stabilizing solution")
        return max(-10.0, -math.log10(rho))

    r = auto_rho(ev, tolerance_db=-20.0, rho_min=1.0, rho_max=1e10, refine=4)
    assert not r.reached and r.rho == 1e6 and r.error_db == -6.0
    assert "fails for rho >= 1e+07" in r.cause and "no stabilizing solution" in r.cause
    assert "no rho in [1, 1e+10] reaches the tolerance -20 dB" in r.message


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
    assert "zero(s) outside the unit circle at -3.032" in a.cause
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
    from dvsc.project.robustness import inside_layer_loop

    Acl, _ = inside_layer_loop(run.check.plant, run.design.F, run.check.observer, True)
    assert rb.members[0].spectral_radius == pytest.approx(np.max(np.abs(np.linalg.eigvals(Acl))), rel=1e-12)


DS_FILE = """
[plant]
kind = "model"
model = "goh"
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
    p.write_text(DS_FILE.replace('"LQM"', '"least_squares"'))
    with pytest.raises(DesignFileError) as ei:
        design_file(p)
    (msg,) = ei.value.problems
    assert "hyperplane.Qd with lqr_method = 'least_squares', dvsc.alpha = -0.92: the hyperplane cannot be designed" in msg
    assert "Remark 5.2" in msg
    p.write_text(DS_FILE.replace('"LQM"', '"constrained"'))
    sim = simulate_file(p)
    obs = sim.design.check.observer
    assert obs.observer.kind == "disturbance_state" and obs.observer.m == 8  # 4 plant + 4 windage states
    assert np.max(np.abs(obs.poles)) < 1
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
