"""Every analysis result that a user plots has .plot(): a pyplot-managed Figure (issue 15.3), or the given axis'."""

from __future__ import annotations

import control
import numpy as np
import pytest

import dvsc.analysis as an

plt = pytest.importorskip("matplotlib.pyplot")

TS = 0.05
W = np.logspace(-2, np.log10(0.99 * np.pi / TS), 60)
P = control.ss([[1.0, TS], [0.0, 0.9]], [[0.0], [TS]], [[1.0, 0.0]], 0, TS)


def results():
    A, B, C = P.A, P.B, P.C
    F, H = np.array([[2.0, 0.5]]), np.array([[0.2], [0.1]])
    K = control.ss([], [], [], [[2.0]], TS)
    return {
        "frequency_response": an.freqresp(P, W),
        "sigma_response": an.sigma(P, W, label="P"),
        "loop_response": an.target_loop(A, C, H, W, dt=TS),
        "recovery": an.recovery_error(A, B, C, F, H, W, dt=TS),
        "margins": an.margins(P * 2.0),
        "sensitivities": an.sensitivities(P, K, W),
    }


@pytest.mark.parametrize("kind", sorted(results()))
def test_plot_returns_a_pyplot_figure_and_uses_a_given_axis(kind):
    obj = results()[kind]
    assert obj._plot_kind == kind
    plt.close("all")
    fig = obj.plot()
    assert fig.number in plt.get_fignums() and fig.axes and fig.axes[0].get_xscale() == "log"
    assert any(ax.get_lines() for ax in fig.axes)
    if kind in ("margins", "frequency_response"):
        fig2, axes = plt.subplots(2, 1)
        assert obj.plot(ax=axes) is fig2
    else:
        fig2, ax = plt.subplots()
        assert obj.plot(ax=ax) is fig2 and ax.get_lines()
    plt.close("all")


def test_results_have_short_reprs_and_strict_json():
    import json

    for obj in results().values():
        text = repr(obj)
        assert len(text) < 400 and "\n" not in text  # arrays by shape, never dumped
        json.dumps(obj.to_dict(), allow_nan=False)
