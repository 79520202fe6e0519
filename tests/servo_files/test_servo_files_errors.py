"""Bad [baseline], [[blocks]], [[disturbances]] and [family.factors] entries get key-path errors before any design work.

Each case edits a small valid design file and runs :func:`dvsc.project.check_file` (schema, cross
checks and the library checks of ``dvsc check``: no design); the message names the file, the key path
and what is wrong.
"""

from __future__ import annotations

import copy
import math
import tomllib

import pytest

from dvsc.errors import DesignFileError
from dvsc.project import check_file

BASE = """
[plant]
kind = "modes"
ts = 25e-6
input_delay = 0.4
output_unit = "um"
[[plant.modes]]
gain = 1e9
frequency_hz = 0
[[plant.modes]]
gain = 2e8
frequency_hz = 3100
damping = 0.02

[target]
method = "disturbances"

[dvsc]
alpha = -0.5
dt = 25e-6
phi = 0.01

[hyperplane]
method = "qltr"
rho = [1e6]

[[disturbances]]
kind = "rro"
spindle_hz = 125
amplitudes = [0.01, 0.005]

[[disturbances]]
kind = "sensor"
std = 0.001

[[disturbances]]
kind = "force"
std = 1e-4

[pes]
track_pitch = 0.1
simulate_steps = 4096

[baseline]
kind = "pid"
crossover_hz = 800
"""


def _toml(doc: dict) -> str:
    """A small TOML writer for these tests (tables, arrays of tables, numbers, strings, lists)."""

    def val(v):
        if isinstance(v, bool):
            return "true" if v else "false"
        if isinstance(v, str):
            return '"' + v.replace("\\", "\\\\").replace('"', '\\"') + '"'
        if isinstance(v, (list, tuple)):
            return "[" + ", ".join(val(x) for x in v) + "]"
        if isinstance(v, dict):
            return "{" + ", ".join(f'"{k}" = {val(x)}' for k, x in v.items()) + "}"
        return repr(float(v)) if isinstance(v, float) else repr(v)

    out = []

    def table(path, t):
        scalars = {k: v for k, v in t.items() if not isinstance(v, dict) and not (isinstance(v, list) and v
                                                                                   and isinstance(v[0], dict))}
        out.append(f"[{path}]")
        out.extend(f'"{k}" = {val(v)}' for k, v in scalars.items())
        for k, v in t.items():
            if isinstance(v, dict):
                table(f"{path}.{k}", v)
            elif isinstance(v, list) and v and isinstance(v[0], dict):
                for item in v:
                    out.append(f"[[{path}.{k}]]")
                    out.extend(f'"{kk}" = {val(vv)}' for kk, vv in item.items())

    for k, v in doc.items():
        if isinstance(v, list):
            for item in v:
                out.append(f"[[{k}]]")
                for kk, vv in item.items():
                    if isinstance(vv, list) and vv and isinstance(vv[0], dict):
                        for it in vv:
                            out.append(f"[[{k}.{kk}]]")
                            out.extend(f'"{a}" = {val(b)}' for a, b in it.items())
                    elif isinstance(vv, dict):
                        out.append(f'"{kk}" = {val(vv)}')
                    else:
                        out.append(f'"{kk}" = {val(vv)}')
        else:
            table(k, v)
    return "\n".join(out) + "\n"


def _check(tmp_path, edit, files: dict | None = None):
    doc = copy.deepcopy(tomllib.loads(BASE))
    edit(doc)
    for name, text in (files or {}).items():
        (tmp_path / name).write_text(text, encoding="utf-8")
    p = tmp_path / "f.toml"
    p.write_text(_toml(doc), encoding="utf-8")
    return str(p)


def _problems(tmp_path, edit, files=None) -> list[str]:
    p = _check(tmp_path, edit, files)
    with pytest.raises(DesignFileError) as ei:
        check_file(p)
    return [x.removeprefix(f"{p}: ") for x in ei.value.problems]


def test_the_base_file_is_valid(tmp_path):
    res = check_file(_check(tmp_path, lambda d: None))
    assert res.servo.track_pitch == 0.1 and [d.name for d in res.servo.disturbances] == ["RRO", "sensor noise",
                                                                                        "force noise"]


CASES = {
    "unstable ss block": (lambda d: d.__setitem__("blocks", [{"kind": "ss", "A": [[1.2]], "B": [1.0], "C": [[1.0]]}]),
                          "blocks[0] (ss): ss 0 is not strictly stable: a pole has |z| = 1.2"),
    "improper tf block": (lambda d: d.__setitem__("blocks", [{"kind": "tf", "num": [1.0, 0.0, 0.0], "den": [1.0, 0.5]}]),
                          "blocks[0].num: has degree 2 but den has degree 1: it is improper"),
    "unstable tf block": (lambda d: d.__setitem__("blocks", [{"kind": "tf", "num": [1.0], "den": [1.0, -1.0]}]),
                          "blocks[0] (tf): tf 0 is not strictly stable: a pole has |z| = 1"),
    "notch above Nyquist": (lambda d: d.__setitem__("blocks", [{"kind": "notch", "center_hz": 25000.0, "depth_db": 20.0,
                                                                "width_hz": 500.0}]),
                            "blocks[0].center_hz = 25000.0: expected a centre frequency below the Nyquist frequency"),
    "notch band above Nyquist": (lambda d: d.__setitem__("blocks", [{"kind": "notch", "center_hz": 19000.0,
                                                                     "depth_db": 20.0, "width_hz": 25000.0}]),
                                 "blocks[0] (notch): notch 0: width 25000 Hz around 19000 Hz does not fit below"),
    "baseline notch above Nyquist": (lambda d: d["baseline"].__setitem__("blocks", [
        {"kind": "notch", "center_hz": 21000.0, "depth_db": 20.0, "width_hz": 500.0}]),
        "baseline.blocks[0].center_hz = 21000.0: expected a centre frequency below the Nyquist"),
    "baseline gains and tuning": (lambda d: d["baseline"].update(kp=0.01),
                                  "baseline: gives crossover_hz (tune the PID) and kp (given gains)"),
    "baseline crossover above Nyquist": (lambda d: d["baseline"].update(crossover_hz=30000.0),
                                         "baseline.crossover_hz = 30000.0: expected a crossover below the Nyquist"),
    "baseline unknown kind": (lambda d: d.__setitem__("baseline", {"kind": "pi"}), "baseline.kind = 'pi'"),
    "baseline improper tf": (lambda d: d.__setitem__("baseline", {"kind": "tf", "num": [1.0, 2.0, 3.0],
                                                                 "den": [1.0, 0.5]}),
                             "baseline.num: has degree 2 but den has degree 1: it is improper"),
    "PSD unsorted": (lambda d: d["disturbances"].append({"kind": "psd", "freq_hz": [0.0, 1000.0, 500.0],
                                                         "psd": [1e-9, 1e-9, 0.0]}),
                     "disturbances[3].freq_hz: is not strictly increasing: entry 2 (500 Hz) follows 1000 Hz"),
    "PSD negative": (lambda d: d["disturbances"].append({"kind": "psd", "freq_hz": [0.0, 1000.0],
                                                         "psd": [1e-9, -1e-9]}),
                     "disturbances[3].psd: entry 1 at 1000 Hz is -1e-09: PSD values must be >= 0"),
    "PSD lengths": (lambda d: d["disturbances"].append({"kind": "psd", "freq_hz": [0.0, 1000.0], "psd": [1e-9]}),
                    "disturbances[3].psd: has 1 entries but freq_hz has 2"),
    "RRO above Nyquist": (lambda d: d["disturbances"][0].update(amplitudes=[0.01] * 200),
                          "disturbances[0]: harmonic 160 of spindle_hz = 125 is at 20000 Hz, at or above the Nyquist"),
    "unstable NRRO filter": (lambda d: d["disturbances"].append({"kind": "nrro", "rms": 0.01, "filter": {
        "kind": "tf", "num": [1.0], "den": [1.0, -10.0]}}),
        "disturbances[3] (nrro): the shaping filter must be strictly stable"),
    "NRRO rms and intensity": (lambda d: d["disturbances"].append({"kind": "nrro", "rms": 0.01, "intensity": 1.0,
                                                                   "filter": {"kind": "tf", "num": [1.0],
                                                                              "den": [1.0, 10.0]}}),
                               "disturbances[3].rms: give exactly one of rms"),
    "duplicate names": (lambda d: d["disturbances"].append({"kind": "sensor", "std": 1e-3, "name": "RRO",
                                                            }) or d["disturbances"][0].update(name="RRO"),
                        "disturbances[3].name = 'RRO': expected a name no other disturbance uses"),
    "target without force noise": (lambda d: d["disturbances"].pop(2),
                                   "target.method = 'disturbances': needs a random input disturbance"),
    "unknown factor": (lambda d: d.__setitem__("family", {"factors": {"loop_gian": [0.9, 1.1]}}),
                       "family.factors.loop_gian: unknown factor (did you mean 'loop_gain'?)"),
    "factor not positive": (lambda d: d.__setitem__("family", {"factors": {"loop_gain": [0.9, -1.1]}}),
                            "family.factors.loop_gain[1] = -1.1: expected a factor > 0 on the nominal value"),
    "delay factor too large": (lambda d: d.__setitem__("family", {"factors": {"delay": [1.0, 3.0]}}),
                               "family.factors.delay[1] = 3.0: expected an input delay fraction below 1"),
    "mode factor out of range": (lambda d: d.__setitem__("family", {"factors": {"modes[5].frequency": [0.9]}}),
                                 "family.factors.\"modes[5].frequency\": names mode 5; the plant has modes 0 to 1"),
}


@pytest.mark.parametrize("case", list(CASES))
def test_bad_entry_is_reported_with_its_key_path(tmp_path, case):
    edit, want = CASES[case]
    probs = _problems(tmp_path, edit)
    assert any(p.startswith(want) or want in p for p in probs), probs


def _samples(**kw):
    def edit(d):
        d["disturbances"].append({"kind": "samples", "file": "w.txt", "at": "input", **kw})
    return edit


def test_sample_file_of_the_wrong_rate(tmp_path):
    probs = _problems(tmp_path, _samples(rate=2, sample_rate_hz=96000.0, periodic=True), {"w.txt": "1 2 3 4\n"})
    assert probs == ["disturbances[3].sample_rate_hz = 96000.0: expected rate / plant.ts = 80000 Hz (rate = 2 samples "
                     "per controller period of 2.5e-05 s); it is not an integer multiple of the controller rate"]
    probs = _problems(tmp_path, _samples(rate=2, sample_rate_hz=120000.0, periodic=True), {"w.txt": "1 2 3\n"})
    assert "; rate = 3 would fit" in probs[0]


def test_sample_file_of_the_wrong_length(tmp_path):
    probs = _problems(tmp_path, _samples(rate=2, periodic=True), {"w.txt": "1 2 3\n"})
    assert probs == ["disturbances[3] (samples): file = 'w.txt': 3 samples is not a whole number of controller "
                     "periods at rate = 2 (a multiple of 2)"]
    probs = _problems(tmp_path, _samples(rate=1), {"w.txt": " ".join(["0.1"] * 100)})
    assert probs[0].startswith("disturbances[3] (samples): file = 'w.txt': 100 samples cover 100 controller periods "
                               "at rate = 1; the PES simulation (pes.transient_steps + pes.simulate_steps = 6144 steps) "
                               "needs 6144")


def test_sample_file_missing_or_not_numbers(tmp_path):
    probs = _problems(tmp_path, _samples(periodic=True))
    assert probs[0].startswith("disturbances[3] (samples): file = 'w.txt': cannot read it (No such file")
    probs = _problems(tmp_path, _samples(periodic=True), {"w.txt": "1, 2; 3\n4 x5\n"})
    assert probs == ["disturbances[3] (samples): file = 'w.txt': 'x5' is not a number (the file holds numbers "
                     "separated by spaces, commas or new lines)"]
    probs = _problems(tmp_path, _samples(periodic=True), {"w.txt": "1 nan\n"})
    assert probs == ["disturbances[3] (samples): file = 'w.txt': value 1 is nan; samples must be finite"]


def test_every_problem_at_once(tmp_path):
    def edit(d):
        d["blocks"] = [{"kind": "notch", "center_hz": 25000.0, "depth_db": 20.0, "width_hz": 500.0}]
        d["disturbances"].append({"kind": "psd", "freq_hz": [0.0, 1000.0, 500.0], "psd": [1e-9, 1e-9, 0.0]})
        d["baseline"]["kp"] = 1.0

    probs = _problems(tmp_path, edit)
    assert len(probs) == 3, probs
    # and every numeric problem at once (after the schema is clean)

    def edit2(d):
        d["blocks"] = [{"kind": "ss", "A": [[1.2]], "B": [1.0], "C": [[1.0]]},
                       {"kind": "tf", "num": [1.0], "den": [1.0, -1.0]}]
        d["disturbances"].append({"kind": "nrro", "rms": 0.01, "filter": {"kind": "tf", "num": [1.0],
                                                                          "den": [1.0, -10.0]}})

    probs = _problems(tmp_path, edit2)
    assert [p.split(":")[0] for p in probs] == ["blocks[0] (ss)", "blocks[1] (tf)", "disturbances[3] (nrro)"], probs


def test_sample_file_is_read_relative_to_the_design_file(tmp_path):
    vals = " ".join(repr(math.sin(0.1 * i)) for i in range(640))
    res = check_file(_check(tmp_path, _samples(rate=2, sample_rate_hz=80000.0, periodic=True), {"w.txt": vals}))
    (s,) = res.servo.samples
    assert s.rate == 2 and s.values.size == 640 and s.name == "samples" and s.where == "input"


def test_check_does_not_import_control_numba_or_matplotlib(tmp_path):
    import subprocess
    import sys

    p = _check(tmp_path, lambda d: d.__setitem__("blocks", [{"kind": "notch", "center_hz": 3100.0, "depth_db": 20.0,
                                                            "width_hz": 1000.0}]))
    code = ("import sys; from dvsc.project import check_file; check_file(sys.argv[1]); "
            "print(sorted(m for m in ('control', 'numba', 'matplotlib', 'scipy.signal') if m in sys.modules))")
    out = subprocess.run([sys.executable, "-c", code, p], capture_output=True, text=True, check=True)
    assert out.stdout.strip() == "[]"


def test_rules_and_optimize_sections_are_hooked(tmp_path):
    """[rules] / [optimize] (issue 11, H11's models) parse into the spec like every other section."""
    from dvsc.project import load_design

    p = _check(tmp_path, lambda d: d.update(rules={"phi": "auto"}, optimize={"alpha": [-0.9, -0.5]}))
    spec = load_design(p)
    assert spec.rules.phi == "auto" and tuple(spec.optimize.alpha) == (-0.9, -0.5)
    probs = _problems(tmp_path, lambda d: d.update(rules={"phii": "auto"}))
    assert probs[0].startswith("rules.phii: unknown key (did you mean 'phi'?)"), probs
