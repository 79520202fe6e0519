"""``dvsc simulate`` / ``dvsc export`` of a ``[rules]`` file run THE rules DVSC, stored once in ``OUT/.cache``.

The controller ``dvsc design`` scores (``servo.controllers["DVSC"]``) is the one ``dvsc simulate`` runs in
every scenario it can (track following beside the baseline, steps, regulation) and ``dvsc export``
writes; ``dvsc design --out`` stores it (:mod:`dvsc.project.rules_cache`) and the other commands reuse it
bit for bit without designing again; a damaged entry is ignored with a note and designed again.

Files: ``examples/rhp_zero_rules.toml`` (plain rules) with a track-following, an initial and a seek scenario
added, and ``tests/rules/robust_small.toml`` (robust rules, the current estimator behind a notch).
"""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest

from dvsc.project import api, rules_run
from dvsc.project.api_export import export_file
from dvsc.project.cache import cache_path

ROOT = Path(__file__).resolve().parents[2]
PLAIN = ROOT / "examples" / "rhp_zero_rules.toml"
ROBUST = Path(__file__).with_name("robust_small.toml")
#: 2^16 steps scored less the transient: the simulated 3-sigma of a loop is within a few % of its analytic
#: value (the tolerance of test_rules_robust_file.py for the same estimate).
STEPS = 1 << 16
SIM_REL = 0.05
#: The analytic PES of the same loop assembled twice (design's family row, simulate's nominal evaluation).
SAME_LOOP_REL = 1e-9


def _with_scenarios(src: Path, dst: Path, ts: float) -> Path:
    dst.write_text(src.read_text() + f"""
[[scenarios]]
name = "tf"
kind = "track-following"
duration = {STEPS * ts!r}

[[scenarios]]
name = "from 0.05"
kind = "initial"
initial_output = 0.05
duration = 0.02
  [[scenarios.disturbances]]
  kind = "bias"
  value = 0.001
  [scenarios.sensor_noise]
  std = 1e-4
  seed = 3

[[scenarios]]
name = "seek"
kind = "seek"
amplitude = 0.1
duration = 0.005
""")
    return dst


def _forbid_design(monkeypatch):
    def fail(*a, **k):
        raise AssertionError("the [rules] controller was designed again")

    monkeypatch.setattr(rules_run, "rules_design", fail)


def _counting(monkeypatch) -> list:
    calls, real = [], rules_run.rules_design

    def count(*a, **k):
        calls.append(1)
        return real(*a, **k)

    monkeypatch.setattr(rules_run, "rules_design", count)
    return calls


@pytest.fixture(scope="module")
def plain(tmp_path_factory):
    """``dvsc design --out`` of the plain rules file with the added scenarios."""
    d = tmp_path_factory.mktemp("h28-plain")
    f = _with_scenarios(PLAIN, d / "plain.toml", 40e-6)
    out = d / "out"
    return f, out, api.design_file(f, out=out)


def test_simulate_runs_the_rules_controller_in_every_scenario_it_can(plain, monkeypatch):
    f, out, run = plain
    _forbid_design(monkeypatch)
    sim = api.simulate_file(f, out=out)
    k = run.servo.controllers["DVSC"]
    assert sim.rho == run.rules.rho and np.array_equal(sim.G, k.law.G)
    assert sim.design_source.startswith("reused from") and "[rules] (issue 11) controller" in sim.design_source
    assert "[dvsc] / [hyperplane] design" not in sim.design_source
    assert "not simulated: seek" in sim.design_source  # the rules' DVSC has no reference model for x_d
    tf = {r.controller: r.metrics for r in sim.servo_runs if r.kind == "track-following"}
    assert set(tf) == set(run.servo.controllers)  # DVSC and the baseline
    for c, m in tf.items():
        nominal = run.servo.nominal[c]
        assert m["analytic_three_sigma"] == pytest.approx(nominal.three_sigma, rel=SAME_LOOP_REL), c
        assert m["three_sigma_pes"] == pytest.approx(m["analytic_three_sigma"], rel=SIM_REL), c
        assert m["three_sigma_pes"] == pytest.approx(nominal.simulated_three_sigma, rel=SIM_REL), c
    runs = {r.scenario.name: r for r in sim.runs}
    assert sorted(runs) == ["from 0.05", "one-track step"]  # the DVSC's step and regulation runs
    for r in runs.values():
        assert r.result.phi == k.law.phi and r.metrics["returned_to_boundary_layer"]
        assert r.metrics["settling_time"] is not None and np.isfinite(r.metrics["settling_time"])
    assert runs["one-track step"].metrics["final_error"] < 0.02 * 0.1  # inside the 2 % band of the step
    assert {(r.scenario, r.kind) for r in sim.servo_runs if r.kind != "track-following"} == {
        ("one-track step", "step"), ("from 0.05", "initial")}  # the baseline beside them
    html = (out / "simulate" / "index.html").read_text(encoding="utf-8")
    assert "controller that dvsc design scores" in html and "not simulated: seek" in html
    assert sim.summary().splitlines()[0].startswith(f"{f}: 3 scenario(s)")


def test_cached_and_designed_controller_simulate_and_export_the_same(plain, tmp_path, monkeypatch):
    f, out, run = plain
    calls = _counting(monkeypatch)
    fresh_out = tmp_path / "fresh"
    fresh = api.simulate_file(f, out=fresh_out, scenarios=["tf", "one-track step"])  # no cache: designed, stored
    assert len(calls) == 1 and fresh.design_source.startswith("computed")
    ex_fresh = export_file(f, out=fresh_out)  # reuses what simulate stored
    assert len(calls) == 1 and ex_fresh.design_source.startswith("reused from")
    _forbid_design(monkeypatch)
    cached = api.simulate_file(f, out=out, scenarios=["tf", "one-track step"])
    ex = export_file(f, out=out)
    ex_json = export_file(f, out=tmp_path / "other", design=out / "design" / "design.json")
    assert ex_json.design_source.startswith("design from")
    for a, b, c in zip(ex.files, ex_fresh.files, ex_json.files):
        assert Path(a).read_bytes() == Path(b).read_bytes() == Path(c).read_bytes(), Path(a).name
    assert [r.metrics for r in cached.servo_runs] == [r.metrics for r in fresh.servo_runs]  # bit for bit
    assert [r.metrics for r in cached.runs] == [r.metrics for r in fresh.runs]
    doc = json.loads(Path(ex.files[2]).read_text(encoding="utf-8"))
    k = run.servo.controllers["DVSC"]
    for n in ("A", "B", "C", "D"):
        assert np.array_equal(np.array(doc["controller"][n], float), getattr(k, n)), n


@pytest.mark.parametrize("damage", ["shape", "nan", "fields", "json"])
def test_a_damaged_cache_is_ignored_with_a_note(plain, tmp_path, monkeypatch, damage):
    f, out, run = plain
    key = api._check(f)[1]
    block = json.loads(cache_path(out, key).read_text(encoding="utf-8"))
    c = block["rules"]["controller"]
    if damage == "shape":
        c["law"]["G"]["data"] = c["law"]["G"]["data"][:-1]
    elif damage == "nan":
        c["A"]["data"][0] = "nan"
    elif damage == "fields":
        del c["observer"]["H"]
    bad = tmp_path / "out"
    cache_path(bad, key).parent.mkdir(parents=True)
    cache_path(bad, key).write_text("{not json" if damage == "json" else json.dumps(block), encoding="utf-8")
    calls = _counting(monkeypatch)
    ex = export_file(f, out=bad)
    assert len(calls) == 1 and ex.design_source == "computed"
    assert ex.notes and ("ignored" in ex.notes[0]) and "note: " in ex.summary()
    k = run.servo.controllers["DVSC"]
    assert np.array_equal(ex.controller.A, k.A) and np.array_equal(ex.controller.law.G, k.law.G)
    again = export_file(f, out=bad)  # the controller designed again was stored over the damaged entry
    assert len(calls) == 1 and again.notes == ()


def test_an_old_cache_without_the_rules_entry_still_loads(plain, tmp_path, monkeypatch):
    f, out, run = plain
    key = api._check(f)[1]
    block = json.loads(cache_path(out, key).read_text(encoding="utf-8"))
    del block["rules"]  # as dvsc design wrote it before the rules entry
    old = tmp_path / "out"
    cache_path(old, key).parent.mkdir(parents=True)
    cache_path(old, key).write_text(json.dumps(block), encoding="utf-8")
    calls = _counting(monkeypatch)
    sim = api.simulate_file(f, out=old, scenarios=["one-track step"])
    assert len(calls) == 1 and sim.design_source.startswith("computed")
    stored = json.loads(cache_path(old, key).read_text(encoding="utf-8"))
    assert stored["hyperplane"] == block["hyperplane"] and stored["target"] == block["target"]  # kept
    assert stored["rules"] == json.loads(cache_path(out, key).read_text(encoding="utf-8"))["rules"]
    # the [dvsc] design is still reused from that block by the commands that run it (sweep's target)
    assert api._reuse(api._check(f)[0], key, out=old, design=None, say=lambda s: None,
                      hyperplane=True)[4].startswith("design reused from")


def test_a_design_json_without_the_rules_entry_is_designed_again_with_a_note(plain, tmp_path, monkeypatch):
    f, out, run = plain
    doc = json.loads((out / "design" / "design.json").read_text(encoding="utf-8"))
    del doc["cache"]["rules"]  # as --no-family (or an older dvsc design) writes it
    old = tmp_path / "design.json"
    old.write_text(json.dumps(doc), encoding="utf-8")
    calls = _counting(monkeypatch)
    ex = export_file(f, out=tmp_path / "o", design=old)
    assert len(calls) == 1 and "holds no [rules] controller" in ex.notes[0]
    assert np.array_equal(ex.controller.A, run.servo.controllers["DVSC"].A)


def _arrays(obj, path=""):
    import dataclasses

    for fl in dataclasses.fields(obj):
        v = getattr(obj, fl.name)
        if isinstance(v, np.ndarray):
            yield path + fl.name, v
        elif dataclasses.is_dataclass(v):
            yield from _arrays(v, f"{path}{fl.name}.")
        elif isinstance(v, tuple):
            for i, b in enumerate(v):
                if dataclasses.is_dataclass(b):
                    yield from _arrays(b, f"{path}{fl.name}[{i}].")


def test_robust_rules_controller_is_reused_bit_for_bit(tmp_path, monkeypatch):
    """The robust design (reduced model, notch, current estimator): stored by design, exported from the cache
    exactly as a fresh export designs it."""
    out = tmp_path / "out"
    run = api.design_file(ROBUST, out=out)
    k = run.servo.controllers["DVSC"]
    assert k.observer.form == "current" and k.input_blocks
    # C-ordered like the rebuilt one: numpy sums G @ A of an F-ordered A in another order (the C constants)
    assert all(a.flags.c_contiguous for _, a in _arrays(k)), [n for n, a in _arrays(k) if not a.flags.c_contiguous]
    fresh = export_file(ROBUST, out=tmp_path / "fresh")
    assert fresh.design_source == "computed"
    _forbid_design(monkeypatch)
    ex = export_file(ROBUST, out=out)
    for a, b in zip(ex.files, fresh.files):
        assert Path(a).read_bytes() == Path(b).read_bytes(), Path(a).name
    sim = api.simulate_file(ROBUST, out=out)
    (step,) = sim.runs
    assert step.result.phi == k.law.phi and step.metrics["returned_to_boundary_layer"]
    assert "robust = true" in sim.design_source and sim.rho == run.rules.rho
