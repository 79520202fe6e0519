"""Key-path errors of two-actuator design files, all reported at once and before any design work (issue 17.3)."""

from __future__ import annotations

import copy
import tomllib
from pathlib import Path

import pytest

from dvsc.errors import DesignFileError
from dvsc.project import design_file, load_design
from dvsc.project.schema_dual import parse_dual_design

EXAMPLE = Path(__file__).resolve().parents[2] / "examples" / "dual_stage.toml"
DOC = tomllib.loads(EXAMPLE.read_text(encoding="utf-8"))


def _problems(doc: dict) -> list[str]:
    with pytest.raises(DesignFileError) as err:
        parse_dual_design(doc, "d.toml")
    return [p.removeprefix("d.toml: ") for p in err.value.problems]


def _with(path: str, value) -> dict:
    doc = copy.deepcopy(DOC)
    keys = path.split(".")
    cur = doc
    for k in keys[:-1]:
        cur = cur[int(k)] if isinstance(cur, list) else cur[k]
    if value is KeyError:
        del cur[keys[-1]]
    else:
        cur[int(keys[-1]) if isinstance(cur, list) else keys[-1]] = value
    return doc


CASES = [
    ("dual_stage.ts", 0, "dual_stage.ts = 0.0: expected the sampling time in seconds, a number > 0"),
    ("dual_stage.vcm.input_delay", 1.0, "dual_stage.vcm.input_delay = 1.0: expected the input delay as a fraction of "
                                        "one sample, 0 <= input_delay < 1"),
    ("dual_stage.vcm.gain", 0.0, "dual_stage.vcm.gain = 0.0: expected a gain that is not 0"),
    ("dual_stage.vcm.modes", [], "dual_stage.vcm.modes"),
    ("dual_stage.pzt.stroke", -0.1, "dual_stage.pzt.stroke = -0.1: expected the stroke limit"),
    ("dual_stage.pzt.stroke", KeyError, "dual_stage.pzt.stroke: missing"),
    ("dual_stage.pzt.modes.0.frequency_hz", 0.0, "dual_stage.pzt.modes[0].frequency_hz = 0: a microactuator has a "
                                                  "finite static gain"),
    ("dual_stage.pzt.modes.1.damping", -0.02, "dual_stage.pzt.modes[1].damping = -0.02"),
    ("dual_stage.pzt", KeyError, "dual_stage.pzt: missing"),
    ("dvsc.crossover_hz", [2000.0, 25000.0], "dvsc.crossover_hz = [2000.0, 25000.0]: expected crossovers below the "
                                             "Nyquist frequency 20000 Hz"),
    ("dvsc.pzt_weight", [0.1, -1.0], "dvsc.pzt_weight = [0.1, -1.0]: expected values > 0"),
    ("dvsc.alphas", [[-0.5, 0.2]], "dvsc.alphas = [[-0.5, 0.2]]: expected preset sliding eigenvalues"),
    ("dvsc.layer_sigmas", 20.0, "dvsc.layer_sigmas = 20.0"),
    ("dvsc.switching", "tanh", "dvsc.switching = 'tanh'"),
    ("dvsc.integrator_hz", 30000.0, "dvsc.integrator_hz = 30000: expected a corner below the Nyquist frequency"),
    ("dvsc.rho", {"start": 1.0, "stop": 1e8, "num": 401}, "dvsc.rho.num = 401"),
    ("dvsc.crossover_hz", {"start": 1e3, "stop": 3e3, "num": 300}, "the grid has 1800 designs"),  # x 3 x 2 observers
    ("baseline.pzt_crossover_hz", [1000.0], "baseline: no PZT crossover is at least twice a VCM crossover (with the "
                                            "default grid vcm_crossover_hz = fs / (60, 45, 35, 28))"),
    ("baseline.kind", "pid", "baseline.kind = 'pid'"),
    ("family.pzt_gain", [0.95, 0.95], "family.pzt_gain: a factor is given twice"),
    ("family.temperatures", [{"name": "a"}, {"name": "a"}], "family.temperatures: the name 'a' is used twice"),
    ("family.temperatures", [{"name": "a", "frequency": 0.0}], "family.temperatures[0].frequency = 0.0"),
    ("disturbances.2.std", "big", "disturbances[2].std = 'big'"),
    ("disturbances", [{"kind": "rro", "spindle_hz": 120.0, "amplitudes": [0.01]}], "disturbances: only RRO is given"),
    ("disturbances", KeyError, "disturbances: missing; expected an array of tables"),
    ("pes.track_pitch", 0.0, "pes.track_pitch = 0.0"),
    ("sweep.pzt_weight", [0.0], "sweep.pzt_weight = [0.0]: expected values > 0"),
]


@pytest.mark.parametrize("path, value, expected", CASES, ids=[c[0] + "=" + repr(c[1])[:20] for c in CASES])
def test_a_bad_entry_is_named_by_its_key_path(path, value, expected):
    problems = _problems(_with(path, value))
    assert any(expected in p for p in problems), problems


def test_every_problem_at_once_and_sections_of_one_actuator_files():
    doc = _with("dual_stage.ts", -1.0)
    doc["dvsc"]["switchng"] = "sat"
    doc["target"] = {"method": "kalman"}
    doc["scenarios"] = [{"name": "s", "kind": "step"}]
    doc["mystery"] = {}
    p = _problems(doc)
    assert "target: not used in a two-actuator design file (the target filter is designed from [dvsc] (crossover_hz, " \
           "pzt_noise))" in p
    assert any(x.startswith("scenarios: not used in a two-actuator design file") for x in p)
    assert any(x.startswith("mystery: unknown key") for x in p)
    assert any("dvsc.switchng: unknown key (did you mean 'switching'?)" in x for x in p)
    assert any(x.startswith("dual_stage.ts = -1.0") for x in p)


def test_samples_and_a_bare_alpha_pair():
    doc = copy.deepcopy(DOC)
    doc["disturbances"].append({"kind": "samples", "file": "x.txt", "at": "output"})
    assert any("disturbances[4] (samples): sample files are not supported with two actuators yet" in x
               for x in _problems(doc))
    ok = parse_dual_design(_with("dvsc.alphas", [-0.7, -0.8]), "d.toml")
    assert ok.dvsc.grid()["alphas"] == ((-0.7, -0.8),) and ok.name == "dual_stage"


def test_problems_come_before_any_design_work(tmp_path):
    import time

    bad = tmp_path / "bad.toml"
    text = EXAMPLE.read_text(encoding="utf-8")
    bad.write_text(text.replace("stroke = 0.12", "stroke = 0.0"))
    t = time.process_time()
    with pytest.raises(DesignFileError, match="dual_stage.pzt.stroke = 0.0"):
        design_file(bad, out=tmp_path / "out")
    assert time.process_time() - t < 1.0 and not (tmp_path / "out" / "design").exists()
    with pytest.raises(DesignFileError, match="dual_stage.pzt.stroke = 0.0"):
        load_design(bad)  # the schema alone (no numerics) already refuses it


def test_the_schema_knows_the_baseline_defaults():
    from dvsc.pipeline.dual_search import DEFAULT_PZT_DIVISORS, DEFAULT_VCM_DIVISORS
    from dvsc.project.schema_dual import BASE_PZT, BASE_VCM

    assert (BASE_VCM, BASE_PZT) == (DEFAULT_VCM_DIVISORS, DEFAULT_PZT_DIVISORS)
