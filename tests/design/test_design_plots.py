"""Every design result a user plots has ``.plot()`` drawing on a pyplot-managed figure (issue 15.3).

Before, ``HyperplaneDesign.plot()`` drew on a figure pyplot did not know and
``plt.savefig`` wrote a blank PNG; here each drawing must be the current
pyplot figure, and the saved PNG must contain the drawing.
"""

import matplotlib

matplotlib.use("Agg")

import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
import pytest  # noqa: E402

from dvsc import design as D  # noqa: E402

A2 = np.array([[1.0, 0.1], [0.0, 1.0]])
B2 = np.array([[0.005], [0.1]])
C2 = np.array([[1.0, 0.0]])

RESULTS = {
    "hyperplane_design": lambda: D.lqr_hyperplane(A2, B2, np.eye(2), -0.5),
    "placement_hyperplane": lambda: D.placement_hyperplane(A2, B2, [0.5, 0.8], 0.8),
    "qltr_design": lambda: D.qltr_hyperplanes(A2, B2, C2, [[0.1], [0.01]], -0.5, [1.0, 1e3]),
    "dvsc_parameters": lambda: D.solve_constraints(alpha=-0.92, dt=40e-6, phi=40e-6),
    "target_filter": lambda: D.dlqe_target_filter([[1.0]], [[1.0]], [[1.0]], [[0.05]], [[1.0]], 1.0, ts=1e-3),
    "ltr_design": lambda: D.lqg_ltr([[-1.0]], [[1.0]], [[1.0]], [[2.0]], [1e-2])[0],
}


# frequency-domain drawings get a grid of at most dvsc.lti.freqresp.SMALL_POINTS points, which
# lti.freqresp evaluates in numpy: these tests then never wait for a numba compile
OPTIONS = {"target_filter": {"omega": np.logspace(-1, 3, 60)}, "ltr_design": {"omega": np.logspace(-2, 3, 60)}}


def _ink(path):
    img = plt.imread(path)
    return float(np.std(img[..., :3]))


@pytest.mark.parametrize("kind", sorted(RESULTS))
def test_design_plot_is_a_pyplot_figure_that_saves(kind, tmp_path):
    obj = RESULTS[kind]()
    assert obj._plot_kind == kind
    plt.close("all")
    fig = obj.plot(**OPTIONS.get(kind, {}))
    assert plt.gcf() is fig and fig.number in plt.get_fignums()
    assert fig.axes and (fig.axes[0].lines or fig.axes[0].patches)
    out = tmp_path / f"{kind}.png"
    plt.savefig(out)  # the pyplot call a user makes: must write this figure, not a blank one
    assert out.stat().st_size > 5000 and _ink(out) > 0.01
    plt.close("all")


@pytest.mark.parametrize("kind", sorted(RESULTS))
def test_design_plot_on_a_given_axis(kind):
    obj = RESULTS[kind]()
    fig, (ax1, ax2) = plt.subplots(1, 2)
    assert obj.plot(ax=ax2, **OPTIONS.get(kind, {})) is fig
    assert not ax1.lines and (ax2.lines or ax2.patches)
    plt.close(fig)


def test_design_plot_constraint_region_marks_the_chosen_point():
    p = D.solve_constraints(alpha=-0.92, dt=40e-6, phi=40e-6)
    ax = p.plot().axes[0]
    # the chosen point on each of the three curves K/phi = 1 - alpha, gamma/phi = 1 + alpha, -alpha
    points = [ln.get_xydata()[0] for ln in ax.lines if len(ln.get_xydata()) == 1]
    assert sorted(round(y, 12) for _, y in points) == [0.08, 0.92, 1.92]
    assert all(x == -0.92 for x, _ in points)
    plt.close("all")
