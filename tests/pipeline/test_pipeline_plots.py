"""Every pipeline result draws through ``.plot()`` on a pyplot-managed figure (issue 15.3)."""

from __future__ import annotations

import math

import matplotlib.pyplot as plt
import pytest

from dvsc import pipeline as P


@pytest.fixture
def results(ch5):
    a = ch5["analyses"][0]
    obs = P.design_observer(ch5["plant"], ch5["target"])
    run = P.run_scenario(P.Scenario("one-track step", "step", 0.004, amplitude=1.0), ch5["plant"], obs, a.G,
                         ch5["params"], method="reference")
    fam = P.evaluate_family(ch5["plant"], [P.FamilyMember("nominal", ch5["plant"])], a.F, a.G, ch5["params"], obs)
    auto = P.search_rho(lambda rho: -math.log10(rho), tolerance_db=-3, rho_max=1e6)
    return [ch5["plant"], P.plant_diagnostics(ch5["plant"]), ch5["target"], a, auto, fam, run]


def test_plot_returns_the_pyplot_figure(results):
    for obj in results:
        plt.close("all")
        fig = obj.plot()
        assert fig is plt.gcf(), type(obj).__name__
        assert fig.axes and all(ax.has_data() for ax in fig.axes), type(obj).__name__
    plt.close("all")


def test_plot_on_a_given_axis(results):
    fig, ax = plt.subplots()
    for obj in results:
        assert obj.plot(ax=ax) is fig
    plt.close("all")
