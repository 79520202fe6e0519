"""Bad design files: one message per problem, with file, key path, value and what was expected.

Each case writes a small file, checks it, and asserts on the messages of the
DesignFileError (issue 7, "Errors").
"""

from __future__ import annotations

import textwrap

import pytest

from dvsc.errors import DesignFileError, InputError
from dvsc.project import check_file, load_design

BASE = """
[plant]
kind = "tf"
num = [1]
den = [1, 0, 0]
ts = 1e-3

[target]
method = "kalman"
G = "input"
Q = 1.0
R = 1.0

[dvsc]
alpha = -0.5
dt = 1e-3
phi = 1e-3

[hyperplane]
method = "qltr"
rho = [1e2, 1e4]
"""


def _write(tmp_path, text, name="bad.toml"):
    p = tmp_path / name
    p.write_text(textwrap.dedent(text))
    return p


def _problems(path, *, deep=True) -> list[str]:
    with pytest.raises(DesignFileError) as ei:
        (check_file if deep else load_design)(path)
    err = ei.value
    assert isinstance(err, InputError) and isinstance(err, ValueError)
    assert err.path == str(path)
    for p in err.problems:  # every message names the file
        assert p.startswith(f"{path}: "), p
    return err.problems


def test_base_file_is_valid(tmp_path):
    res = check_file(_write(tmp_path, BASE, "ok.toml"))
    assert res.parameters.gamma == pytest.approx(0.5e-3)
    assert res.plant.n == 2


def test_unknown_key_suggests_nearest(tmp_path):
    p = _write(tmp_path, BASE + '\n[observer]\naugmentaton = "bias"\n')
    (msg,) = _problems(p, deep=False)
    assert "observer.augmentaton: unknown key (did you mean 'augmentation'?)" in msg
    assert "valid keys here: form, augmentation" in msg


def test_unknown_section_suggests_nearest(tmp_path):
    p = _write(tmp_path, BASE + '\n[observr]\nform = "prediction"\n')
    (msg,) = _problems(p, deep=False)
    assert "observr: unknown key (did you mean 'observer'?)" in msg


def test_bad_choice_value_names_options(tmp_path):
    p = _write(tmp_path, BASE + '\n[observer]\naugmentation = "bais"\n')
    (msg,) = _problems(p, deep=False)
    assert "observer.augmentation = 'bais': expected one of 'none', 'bias', 'disturbance-state'" in msg
    assert "(did you mean 'bias'?)" in msg


def test_gamma_not_positive(tmp_path):
    p = _write(tmp_path, BASE.replace("phi = 1e-3", "gamma = -1e-4"))
    (msg,) = _problems(p, deep=False)
    assert "dvsc.gamma = -0.0001: expected the uncertainty bound gamma, > 0 (eq. 2.45)" in msg


def test_alpha_outside_unit_interval(tmp_path):
    p = _write(tmp_path, BASE.replace("alpha = -0.5", "alpha = 1.5"))
    (msg,) = _problems(p, deep=False)
    assert "dvsc.alpha = 1.5: expected the real sliding eigenvalue alpha = 1 - K/phi, inside (-1, 1)" in msg


def test_positive_alpha_is_infeasible_in_file_terms(tmp_path):
    # alpha in (-1, 1) passes eq. 2.47, but with dt and phi fixed epsilon = -alpha phi/dt < 0 (eq. 2.46)
    p = _write(tmp_path, BASE.replace("alpha = -0.5", "alpha = 0.5"))
    (msg,) = _problems(p)
    assert "dvsc (dvsc.alpha = 0.5, dvsc.dt = 0.001, dvsc.phi = 0.001)" in msg
    assert "epsilon" in msg and "2.46" in msg


def test_wrong_number_of_dvsc_parameters(tmp_path):
    p = _write(tmp_path, BASE.replace("phi = 1e-3\n", ""))
    (msg,) = _problems(p, deep=False)
    assert "dvsc: gives 2 of alpha, dt, phi, K, gamma, epsilon (alpha, dt); give exactly three" in msg


def test_unstabilizable_plant_explained(tmp_path):
    # x1' = u, x2' = x2: the unstable mode s = 1 is not reachable from the input
    text = BASE.replace('kind = "tf"\nnum = [1]\nden = [1, 0, 0]', 'kind = "ss"\nA = [[0, 0], [0, 1]]\nB = [1, 0]\nC = [[1, 1]]')
    p = _write(tmp_path, text)
    probs = _problems(p)
    msg = next(m for m in probs if "not stabilizable" in m)
    assert "plant: the plant is not stabilizable - a mode with |z| >= 1 cannot be moved by the input" in msg
    assert "s = 1" in msg  # the offending mode, in continuous terms


def test_unstabilizable_mode_named(tmp_path):
    text = BASE.replace('kind = "tf"\nnum = [1]\nden = [1, 0, 0]', 'kind = "modes"') + (
        '[[plant.modes]]\ngain = 1.0\nfrequency_hz = 0\ndamping = 0\n'
        '[[plant.modes]]\ngain = 1.0\nfrequency_hz = 50\ndamping = 0.1\n'
        '[[plant.modes]]\ngain = 2.0\nfrequency_hz = 50\ndamping = 0.1\n')
    (msg,) = _problems(_write(tmp_path, text), deep=False)
    assert "modes [1, 2] have the same frequency 50.0 Hz and damping" in msg
    assert "uncontrollable" in msg


def test_missing_required_value(tmp_path):
    p = _write(tmp_path, BASE.replace("ts = 1e-3\n", ""))
    (msg,) = _problems(p, deep=False)
    assert "plant.ts: missing; expected the sampling time in seconds, a number > 0" in msg


def test_toml_syntax_error(tmp_path):
    p = _write(tmp_path, BASE + "\n[sweep\nalpha = 1\n")
    (msg,) = _problems(p, deep=False)
    assert "not valid TOML" in msg and "line" in msg


def test_modal_gain_and_damping(tmp_path):
    text = BASE.replace('kind = "tf"\nnum = [1]\nden = [1, 0, 0]', 'kind = "modes"') + (
        '[[plant.modes]]\ngain = 0\nfrequency_hz = 0\n'
        '[[plant.modes]]\ngain = 1.0\nfrequency_hz = 100\ndamping = -0.1\n')
    probs = _problems(_write(tmp_path, text), deep=False)
    assert any("plant.modes[0].gain = 0.0: expected a modal gain that is not 0" in m for m in probs)
    assert any("plant.modes[1].damping = -0.1: expected the damping ratio, >= 0" in m for m in probs)


def test_improper_transfer_function(tmp_path):
    p = _write(tmp_path, BASE.replace("num = [1]", "num = [1, 2, 3]"))
    (msg,) = _problems(p, deep=False)
    assert "plant.num: has degree 2 but plant.den has degree 2: the plant must be strictly proper" in msg


def test_target_weight_size(tmp_path):
    p = _write(tmp_path, BASE.replace('G = "input"\nQ = 1.0', "G = [1, 0, 0]\nQ = [1, 0, 0]"))
    probs = _problems(p, deep=False)
    assert any(m.startswith(f"{p}: target.G = [1, 0, 0]: expected") and "with 2 entries (got 3)" in m for m in probs)


def test_rho_values(tmp_path):
    p = _write(tmp_path, BASE.replace("rho = [1e2, 1e4]", 'rho = "automatic"'))
    (msg,) = _problems(p, deep=False)
    assert "hyperplane.rho = 'automatic': expected a list of rho > 0 or \"auto\"" in msg
    p = _write(tmp_path, BASE.replace("rho = [1e2, 1e4]", "rho = [1e2, -3]"), "bad2.toml")
    (msg,) = _problems(p, deep=False)
    assert "hyperplane.rho = [100.0, -3]: expected rho values > 0" in msg


def test_family_path_suggestion(tmp_path):
    p = _write(tmp_path, BASE + '\n[family]\n[family.grid]\n"plant.nun[0]" = [0.9, 1.1]\n')
    (msg,) = _problems(p, deep=False)
    assert "family.grid.\"plant.nun[0]\": 'plant.nun[0]' is not a plant value that can be perturbed (did you mean 'plant.num[0]'?)" in msg


def test_scenario_problems(tmp_path):
    text = BASE + textwrap.dedent("""
        [[scenarios]]
        name = "a"
        kind = "step"
        amplitude = 1
        duration = 0.1
        [[scenarios]]
        name = "a"
        kind = "stp"
        duration = -1
        [sweep]
        alpha = [-0.5]
        rho = [1.0]
        scenario = "b"
    """)
    probs = _problems(_write(tmp_path, text), deep=False)
    assert any("scenarios[1].name = 'a': expected a name not used by another scenario" in m for m in probs)
    assert any("scenarios[1].kind = 'stp': expected one of 'step', 'seek', 'initial'" in m and "did you mean 'step'" in m for m in probs)
    assert any("scenarios[1].duration = -1.0: expected the simulated time in seconds, > 0" in m for m in probs)
    assert any("sweep.scenario = 'b': expected one of the scenario names" in m for m in probs)


def test_placement_needs_alpha_and_stable_poles(tmp_path):
    text = BASE.replace('method = "qltr"\nrho = [1e2, 1e4]', 'method = "placement"\npoles = [0.9, 0.8]')
    (msg,) = _problems(_write(tmp_path, text), deep=False)
    assert "hyperplane.poles: none of the 2 poles is the real sliding eigenvalue dvsc.alpha = -0.5" in msg
    text = BASE.replace('method = "qltr"\nrho = [1e2, 1e4]', 'method = "placement"\npoles = [1.2]')
    (msg,) = _problems(_write(tmp_path, text, "b.toml"), deep=False)
    assert "hyperplane.poles = [1.2]: expected discrete poles inside the unit circle" in msg


def test_sweep_alpha_infeasible(tmp_path):
    p = _write(tmp_path, BASE + "\n[sweep]\nalpha = [-0.5, 0.3]\nrho = [1.0, 10.0]\n")
    (msg,) = _problems(p)
    assert "sweep.alpha = 0.3 (with dvsc.dt = 0.001, dvsc.phi = 0.001)" in msg and "epsilon" in msg


def test_augmentation_needs_gain(tmp_path):
    p = _write(tmp_path, BASE + '\n[observer]\naugmentation = "disturbance-state"\n')
    probs = _problems(p, deep=False)
    assert any("observer.disturbance: missing; expected the disturbance model table" in m for m in probs)
    assert any("observer.poles: missing; expected the augmented observer's poles" in m for m in probs)


def test_one_message_per_problem(tmp_path):
    text = (BASE.replace("ts = 1e-3", "ts = -1").replace("alpha = -0.5", "alpha = 0")
            .replace('method = "kalman"', 'method = "kalmann"') + '\n[meta]\nnmae = "x"\n')
    probs = _problems(_write(tmp_path, text), deep=False)
    assert len(probs) == 4, probs
    keys = [p.split(": ")[1].split(" ")[0].rstrip(":") for p in probs]
    assert set(keys) == {"plant.ts", "target.method", "dvsc.alpha", "meta.nmae"}


def test_target_unreachable_kalman_noise(tmp_path):
    # noise on the position only cannot reach the velocity integrator of 1/s^2: no stabilizing filter
    p = _write(tmp_path, BASE.replace('G = "input"\nQ = 1.0', "G = [0, 1]\nQ = [1, 1]"))
    (msg,) = _problems(p)
    # found by dvsc check without designing (a PBH test of (A, G Q^1/2) on the unit circle, issue 15.4)
    assert msg.startswith(f"{p}: target.G: the target filter cannot be designed: the process noise G Q^(1/2) "
                          "does not reach the mode at z = 1")
    assert "try target.G = \"input\"" in msg


def test_cli_reports_problems_and_exit_code(tmp_path):
    import typer
    from typer.testing import CliRunner

    from dvsc.commands.project import register

    app = typer.Typer()
    register(app)
    p = _write(tmp_path, BASE + '\n[observer]\naugmentation = "bais"\n')
    r = CliRunner().invoke(app, ["check", str(p)])
    assert r.exit_code == 2
    assert "1 problem(s)" in r.output and "observer.augmentation = 'bais'" in r.output
