"""``dvsc init``: a commented design file for every plant kind that passes ``dvsc check`` (issue 15.6)."""

from __future__ import annotations

import os

import pytest
from typer.testing import CliRunner

from dvsc.project import check_file
from dvsc.project.template import PLANT_KINDS, template_text


@pytest.mark.parametrize("kind", PLANT_KINDS)
def test_template_passes_check(cli_app, tmp_path, kind):
    p = tmp_path / f"{kind}.toml"
    r = CliRunner().invoke(cli_app, ["init", "--plant", kind, str(p)])
    assert r.exit_code == 0, r.output
    assert f"next: dvsc check {p}" in r.output
    res = check_file(p)
    assert res.spec.plant.kind == kind and res.spec.plant.input_unit
    text = p.read_text()
    assert text.count("#") > 20  # commented: every section explained
    for section in ("[plant]", "[target]", "[dvsc]", "[hyperplane]", "[[scenarios]]", "# [observer]", "# [family]",
                    "# [sweep]", "# [frequency]"):
        assert section in text, section


def test_default_kind_is_modes(cli_app, tmp_path):
    p = tmp_path / "d.toml"
    assert CliRunner().invoke(cli_app, ["init", str(p)]).exit_code == 0
    assert 'kind = "modes"' in p.read_text()


def test_never_overwrites_without_force(cli_app, tmp_path):
    p = tmp_path / "mine.toml"
    p.write_text("my own work\n")
    r = CliRunner().invoke(cli_app, ["init", str(p)])
    assert r.exit_code == 2 and "exists; use --force to replace it" in r.output
    assert p.read_text() == "my own work\n"
    r = CliRunner().invoke(cli_app, ["init", "--force", "--plant", "tf", str(p)])
    assert r.exit_code == 0 and 'kind = "tf"' in p.read_text()
    assert [x.name for x in tmp_path.iterdir()] == ["mine.toml"]  # no temporary file left


def test_refuses_a_fifo_or_directory(cli_app, tmp_path):
    fifo = tmp_path / "f.toml"
    os.mkfifo(fifo)
    for target in (fifo, tmp_path):
        r = CliRunner().invoke(cli_app, ["init", "--force", str(target)])
        assert r.exit_code == 2 and "is not a regular file" in r.output, r.output


def test_unknown_kind(cli_app, tmp_path):
    r = CliRunner().invoke(cli_app, ["init", "--plant", "spline", str(tmp_path / "x.toml")])
    assert r.exit_code == 2 and not (tmp_path / "x.toml").exists()
    with pytest.raises(ValueError, match="--plant must be one of modes, tf, ss, model"):
        template_text("spline")
