"""dvsc.report.figures: figures as data, drawn in the report layer."""

from __future__ import annotations

import numpy as np
import pytest

from dvsc.errors import InputError
from dvsc.report.figures import FigureSpec, Panel, render, save


def _time(label="y"):
    return Panel("time", ({"t": np.linspace(0, 1e-2, 11), "y": np.arange(11.0), "label": label},), {"xlim": (0, 5)})


def test_panels_fill_the_grid_column_by_column():
    spec = FigureSpec((Panel("bode", ({"omega": [1.0, 10.0], "response": [1.0, 0.5j]},)), _time(), _time("z")),
                      grid=(2, 2))
    fig = render(spec)
    (a00, a01), (a10, a11) = np.asarray(fig.axes).reshape(2, 2)  # fig.axes lists the grid row by row
    assert a00.get_ylabel() == "Magnitude (dB)" and a10.get_ylabel() == "Phase (deg)"  # first column: the Bode
    assert a01.get_xlim() == (0.0, 5.0) and a11.get_xlim() == (0.0, 5.0)


def test_bad_grid_and_kind_are_refused():
    with pytest.raises(InputError, match="grid"):
        FigureSpec((_time(), _time()), grid=(1, 1))
    with pytest.raises(InputError, match="panel kind"):
        Panel("pie")


def test_render_on_an_axis_and_on_pyplot():
    import matplotlib.pyplot as plt

    fig = render(FigureSpec((_time(),)), pyplot=True)
    assert plt.fignum_exists(fig.number)
    plt.close(fig)
    fig2, ax = plt.subplots()
    assert render(FigureSpec((_time(),)), ax=ax) is fig2
    with pytest.raises(InputError, match="axes"):
        render(FigureSpec((_time(), _time())), ax=ax)
    plt.close(fig2)


def test_save_is_byte_identical(tmp_path):
    spec = FigureSpec((Panel("sliding", ({"t": [0, 1e-3, 2e-3], "S": [2.0, 0.5, 0.1]},), {"phi": 1.0}),))
    a = save(spec, tmp_path / "a.png").read_bytes()
    b = save(spec, tmp_path / "b.png").read_bytes()
    assert a[:4] == b"\x89PNG" and a == b


def test_example_report_plot_draws_on_pyplot():
    """A result's .plot(figure=...) goes through dvsc._plotting to report.draw_examples (issue 15.3)."""
    import matplotlib.pyplot as plt

    from dvsc.examples.core import ExampleReport, ThesisFigure

    rep = ExampleReport(key="k", title="t", summary="", results={}, claims=(),
                        figures=(ThesisFigure("1.1", "x", FigureSpec((_time(),))),))
    fig = rep.plot(figure="1.1")
    assert fig is plt.gcf() and len(fig.axes) == 1
    with pytest.raises(InputError, match="1.1"):
        rep.plot(figure="9.9")
    plt.close("all")
