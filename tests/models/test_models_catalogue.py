"""``catalogue()`` used by the ``dvsc models`` command."""

from __future__ import annotations

import control
import numpy as np
import pytest

from dvsc.models import catalogue


def test_catalogue_keys_and_types():
    cat = catalogue()
    assert set(cat) == {
        "goh", "goh_discrete", "disk_drive", "disk_drive_discrete", "windage",
        "windage_discrete", "windage_mismatched", "windage_mismatched_discrete", "rpv",
    }
    for name, sys in cat.items():
        assert isinstance(sys, control.StateSpace)
        if name.endswith("_discrete"):
            assert sys.dt == pytest.approx(40e-6)
        else:
            assert sys.isctime()
        assert np.all(np.isfinite(np.asarray(sys.A)))


def test_models_command_prints_every_model():
    import typer
    from typer.testing import CliRunner

    from dvsc.commands.models import register

    app = typer.Typer()
    register(app)

    @app.command("noop")
    def _noop() -> None:  # a second command so typer keeps the "models" name
        pass

    res = CliRunner().invoke(app, ["models"])
    assert res.exit_code == 0, res.output
    for name in catalogue():
        assert f"== {name} ==" in res.output
