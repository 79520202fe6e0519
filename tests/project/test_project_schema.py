"""The pydantic schema (issue 14.3): strict types, unions by kind, messages in the file's terms, the reference."""

from __future__ import annotations

import dataclasses
import re
import tomllib
from pathlib import Path

import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from dvsc.errors import DesignFileError
from dvsc.project import parse_design
from dvsc.project.schema_loop import BiasObserver, PlainObserver
from dvsc.project.schema_plant import ModeSpec, ModesPlant, TfPlant

ROOT = Path(__file__).resolve().parents[2]
EXAMPLES = ROOT / "examples"
#: Texts of pydantic's own messages, which must never reach a user.
PYDANTIC_TEXT = re.compile(r"Input should|Field required|errors\.pydantic\.dev|Value error|validation error|"
                           r"Unexpected keyword|type=|Tagged union|Unable to extract")

BASE = {
    "plant": {"kind": "tf", "num": [1], "den": [1, 0, 0], "ts": 1e-3},
    "target": {"method": "kalman", "G": "input", "Q": 1.0},
    "dvsc": {"alpha": -0.5, "dt": 1e-3, "phi": 1e-3},
    "hyperplane": {"method": "qltr", "rho": [1e2, 1e4]},
}


def _problems(doc) -> list[str]:
    with pytest.raises(DesignFileError) as ei:
        parse_design(doc, "f.toml")
    for p in ei.value.problems:
        assert p.startswith("f.toml: ") and not PYDANTIC_TEXT.search(p), p
    return [p.removeprefix("f.toml: ") for p in ei.value.problems]


def _with(section: str, **changes):
    doc = {k: dict(v) for k, v in BASE.items()}
    doc[section].update(changes)
    return doc


@pytest.mark.parametrize("value, shown", [("1e-3", "'1e-3'"), (True, "true"), (float("inf"), "inf"),
                                          (float("nan"), "nan"), ([1e-3], "[0.001]")])
def test_numbers_are_strict(value, shown):
    """Text, booleans and non-finite values are refused for a number, not coerced (issue 16.5)."""
    (msg,) = _problems(_with("plant", ts=value))
    assert msg.startswith(f"plant.ts = {shown}: expected the sampling time in seconds, a number > 0"), msg


def test_integers_stay_integers():
    (msg,) = _problems(_with("hyperplane", rho="auto", auto={"refine": 2.5}))
    assert msg == "hyperplane.auto.refine = 2.5: expected bisection steps after the decade scan, an integer >= 0"


def test_key_of_another_kind_says_which_kind():
    (msg,) = _problems(_with("plant", poles=[0.5]))
    assert msg.startswith("plant.poles: unknown key; valid keys here: kind, time, ts")
    (msg,) = _problems(_with("plant", modes=[{"gain": 1, "frequency_hz": 0}]))
    assert msg.startswith("plant.modes: not used with plant.kind = 'tf' (only with 'modes')")


def test_shared_keys_checked_even_with_a_bad_kind():
    probs = _problems(_with("plant", kind="tff", ts=-1))
    assert probs[0].startswith("plant.kind = 'tff': expected one of 'model', 'tf', 'ss', 'modes'")
    assert "(did you mean 'tf'?)" in probs[0]
    assert probs[1] == "plant.ts = -1.0: expected the sampling time in seconds, a number > 0"


def test_section_that_is_not_a_table():
    (msg,) = _problems(dict(BASE, dvsc=3))
    assert msg == "dvsc = 3: expected a table [dvsc] (three of alpha, dt, phi, K, gamma, epsilon)"
    (msg,) = _problems(dict(BASE, plant="tf"))
    assert msg.startswith("plant = 'tf': expected a table with kind = one of 'model', 'tf'")


def test_missing_sections_all_reported():
    probs = _problems({"meta": {"name": "x"}})
    assert [p.split(":")[0] for p in probs] == ["plant", "target", "dvsc", "hyperplane"]


def test_observer_union_default_and_feedforward_default():
    spec = parse_design(BASE, "f.toml")
    assert isinstance(spec.observer, PlainObserver) and spec.observer.feedforward is False
    spec = parse_design(dict(BASE, observer={"augmentation": "bias", "disturbance_weight": 1.0}), "f.toml")
    assert isinstance(spec.observer, BiasObserver) and spec.observer.feedforward is True


def test_sections_are_frozen_pydantic_dataclasses():
    """``dataclasses.replace`` re-validates (a family member is checked like the file's plant)."""
    p = ModesPlant(kind="modes", ts=4e-5, modes=(ModeSpec(gain=1.0, frequency_hz=0.0),))
    with pytest.raises(dataclasses.FrozenInstanceError):
        p.ts = 1.0  # type: ignore[misc]
    with pytest.raises(ValueError, match="input_delay"):
        dataclasses.replace(p, input_delay=1.5)
    assert TfPlant(kind="tf", ts=1.0, num=(0.0, 2.0), den=(1.0, 1.0)).num == (2.0,)  # leading zeros dropped


def test_all_problems_at_once_one_each():
    doc = {k: dict(v) for k, v in BASE.items()}
    doc["plant"].update(ts=0, tpi=-1, extra=1)
    doc["target"]["R"] = "one"
    doc["dvsc"]["gamma"] = 1.0  # four given
    doc["frequency"] = {"points": 5, "w_min": 10.0, "w_max": 1.0}
    probs = _problems(doc)
    keys = [re.split(r"[ :]", p, maxsplit=1)[0] for p in probs]
    assert keys == ["plant.ts", "plant.tpi", "plant.extra", "target.R", "dvsc", "frequency.points"], probs


def test_examples_and_readme_parse():
    from dvsc.project.schema_dual import is_dual, parse_dual_design

    for ex in sorted(EXAMPLES.glob("*.toml")):
        doc = tomllib.loads(ex.read_text())
        if is_dual(doc):  # a two-actuator file (issue 17): each actuator names its unit
            spec = parse_dual_design(doc, str(ex))
            assert spec.dual_stage.vcm.input_unit and spec.dual_stage.pzt.input_unit
            continue
        spec = parse_design(doc, str(ex))
        assert spec.plant.input_unit  # every example says the unit of its control effort (issue 15.7)


def test_readme_field_reference_is_generated_from_the_models():
    """The README's field reference is the output of field_reference(): it cannot drift from the schema."""
    from dvsc.project.reference import field_reference, reference_rows

    readme = (ROOT / "README.md").read_text()
    block = readme.split("<!-- BEGIN field-reference -->\n")[1].split("<!-- END field-reference -->")[0]
    assert block == field_reference()
    keys = {r[0] for r in reference_rows()}
    for must in ("plant.ts", "plant.input_unit", "plant.modes[].damping", "target.crossover", "dvsc.epsilon",
                 "hyperplane.auto.tolerance_db", "observer.disturbance.kind", "scenarios[].disturbances[].seed",
                 "scenarios[].trajectory.wn", "family.grid", "sweep.rho.num", "frequency.points"):
        assert must in keys, must
    assert all(r[4] for r in reference_rows())  # every key has a meaning


_KEYS = ["plant", "target", "dvsc", "hyperplane", "observer", "scenarios", "ts", "kind", "rho", "alpha", "Q", "G",
         "modes", "num", "den", "x"]
_VALUES = st.one_of(st.none(), st.booleans(), st.integers(-3, 3), st.floats(allow_nan=True), st.text(max_size=4),
                    st.lists(st.floats(-2, 2), max_size=3), st.dictionaries(st.sampled_from(_KEYS), st.integers(), max_size=2))


@settings(max_examples=50, deadline=None)
@given(st.sampled_from(list(BASE)), st.sampled_from(_KEYS), _VALUES)
def test_any_mutation_gives_clean_messages(section, key, value):
    """Random keys and values in any section: a valid spec or clean messages, never pydantic's text or a crash."""
    doc = {k: dict(v) for k, v in BASE.items()}
    if value is None:
        doc[section].pop(key, None)
    else:
        doc[section][key] = value
    try:
        parse_design(doc, "f.toml")
    except DesignFileError as exc:
        assert exc.problems
        for p in exc.problems:
            assert p.startswith("f.toml: ") and not PYDANTIC_TEXT.search(p), p
