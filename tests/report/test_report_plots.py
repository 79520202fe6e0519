"""dvsc.report.plots: thesis-style figures on the Agg canvas."""

from __future__ import annotations

import subprocess
import sys

import numpy as np
import pytest

from dvsc.report import plots


def test_importing_examples_and_report_does_not_import_matplotlib():
    code = (
        "import sys, dvsc, dvsc.report, dvsc.report.plots, dvsc.report.figures, dvsc.report.html, dvsc.examples\n"
        "import dvsc.commands.reproduce, dvsc.examples.section_2_1, dvsc.examples.example_2_1\n"
        "assert 'matplotlib' not in sys.modules, 'matplotlib imported at import time'\n"
    )
    subprocess.run([sys.executable, "-c", code], check=True)


def test_sigma_plot_is_db_against_log_rad_per_s():
    w = np.logspace(0, 4, 50)
    sv = np.stack([1e3 / w, 10 / w], axis=1)  # two singular values
    fig, ax = plots.new_figure()
    plots.sigma_plot([{"omega": w, "sv": sv, "label": "loop"}], ax=ax, nyquist=3000.0)
    assert ax.get_xscale() == "log"
    assert "rad/sec" in ax.get_xlabel() and "dB" in ax.get_ylabel()
    y = ax.lines[0].get_ydata()
    np.testing.assert_allclose(y, 20 * np.log10(1e3 / w))
    assert len([ln for ln in ax.lines if ln.get_label() == "loop"]) == 1  # one legend entry per curve


def test_bode_plot_magnitude_and_phase():
    w = np.logspace(0, 3, 30)
    h = 1.0 / (1j * w)  # integrator: -20 dB/dec, -90 deg
    ax_mag, ax_ph = plots.bode_plot([{"omega": w, "response": h, "label": "1/s"}])
    np.testing.assert_allclose(ax_mag.lines[0].get_ydata(), -20 * np.log10(w), atol=1e-12)
    np.testing.assert_allclose(ax_ph.lines[0].get_ydata(), -90.0, atol=1e-9)
    assert ax_ph.get_ylabel() == "Phase (deg)"


def test_time_and_sliding_plots_use_ms_and_phi_band():
    t = np.arange(100) * 40e-6
    fig, axes = plots.new_figure(2, 1)
    plots.time_plot([{"t": t, "y": np.ones_like(t), "label": "y"}], ax=axes[0])
    assert axes[0].lines[0].get_xdata()[-1] == pytest.approx(99 * 0.04)
    assert axes[0].get_xlabel() == "Time (ms)" and "tracks" in axes[0].get_ylabel()
    plots.sliding_plot(t, np.sin(t * 1e4) * 1e-4, 4e-5, ax=axes[1])
    ylo, yhi = axes[1].patches[0].get_extents().y0, axes[1].patches[0].get_extents().y1
    assert ylo < yhi  # the shaded band exists
    assert sorted(ln.get_ydata()[0] for ln in axes[1].lines[:2]) == pytest.approx([-4e-5, 4e-5])


def test_phase_plane_draws_sliding_line_and_layer():
    y = np.linspace(1, 0, 20)
    fig, ax = plots.new_figure()
    plots.phase_plane_plot([{"y": y, "ydot": -y}], m=2.0, phi=0.1, ax=ax)
    line = [ln for ln in ax.lines if "S =" in str(ln.get_label())][0]
    np.testing.assert_allclose(line.get_ydata(), -2.0 * line.get_xdata())


def test_saved_png_is_byte_identical_across_runs(tmp_path):
    def draw(p):
        w = np.logspace(1, 5, 40)
        fig, ax = plots.new_figure()
        plots.sigma_plot([{"omega": w, "sv": 1 / w, "label": "a"}], ax=ax)
        return plots.save_figure(fig, p).read_bytes()

    a, b = draw(tmp_path / "a.png"), draw(tmp_path / "b.png")
    assert a[:8] == b"\x89PNG\r\n\x1a\n"
    assert a == b


def test_bode_phase_starts_on_matlab_branch():
    w = np.logspace(0, 2, 20)
    h = -1.0 / w**2 + 0j  # double integrator 1/(jw)^2: np.angle gives +180 deg
    _, ax_ph = plots.bode_plot([{"omega": w, "response": h}])
    np.testing.assert_allclose(ax_ph.lines[0].get_ydata(), -180.0)


def test_backend_names_are_unique_and_cover_every_draw_module():
    """report/plots.py star-imports every draw module: a name defined twice would shadow one silently."""
    import importlib
    import pkgutil

    import dvsc.report

    names = []
    for info in pkgutil.iter_modules(dvsc.report.__path__):
        if info.name.startswith("draw_"):
            mod = importlib.import_module(f"dvsc.report.{info.name}")
            names += list(mod.__all__)
            assert set(mod.__all__) <= set(plots.__all__), f"plots.py does not aggregate {info.name}"
    names += list(plots.primitives.__all__)
    assert len(names) == len(set(names)), sorted(n for n in names if names.count(n) > 1)


def test_legends_use_three_significant_digits():
    """Issue 15.7: numbers in labels come from dvsc._format (one precision per figure)."""
    fig, ax = plots.new_figure()
    plots.sigma_plot([{"omega": [1.0, 10.0], "sv": [1.0, 0.1]}], ax=ax, nyquist=78539.81633974483)
    assert [t.get_text() for t in ax.get_legend().get_texts()] == ["Nyquist 7.85e4 rad/s"]
    fig, ax = plots.new_figure()
    plots.sliding_plot([0.0, 1.0], [0.0, 1.0], 4.0e-5, ax=ax)
    assert ax.get_legend().get_texts()[0].get_text().endswith("4e-5")


def test_time_plot_limits_and_reference_lines():
    fig, ax = plots.new_figure()
    plots.time_plot([{"t": [0.0, 10.0], "y": [0.0, 1.0]}], ax=ax, time_scale=1.0, xlim=(0.0, 6.0),
                    hlines=[(1.0, "set point")], vlines=[(4.63, "settled")])
    assert ax.get_xlim() == (0.0, 6.0)
    assert [t.get_text() for t in ax.get_legend().get_texts()] == ["set point", "settled"]
