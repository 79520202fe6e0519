"""Thesis-style figures for simulation results (matplotlib imported lazily, here only)."""

from __future__ import annotations

from typing import Any

import numpy as np


def _plt():
    import matplotlib.pyplot as plt

    return plt


def _axes(ax: Any, n: int, height: float = 2.4):
    plt = _plt()
    if ax is None:
        fig, axs = plt.subplots(n, 1, figsize=(6.4, height * n), sharex=True, squeeze=False)
        return fig, list(axs[:, 0])
    axs = list(np.atleast_1d(ax).ravel())
    if len(axs) < n:
        raise ValueError(f"need {n} axes for this figure; got {len(axs)}")
    return axs[0].figure, axs


def plot_result(res, *, ax=None, tpi=None, what=("position", "control", "sliding")):
    """Position (tracks, or inches without TPI) vs ms, control effort, sliding function with +/-phi."""
    fig, axs = _axes(ax, len(what))
    t_ms = res.t * 1e3
    for a, w in zip(axs, what):
        if w == "position":
            v = res.tpi if tpi is None else tpi
            if v is not None:
                a.plot(t_ms, res.y * v, label="position")
                if np.any(res.r != 0):
                    a.plot(t_ms, res.r * v, "k--", lw=0.8, label="set point")
                a.set_ylabel("position (tracks)")
            else:
                a.plot(t_ms, res.y)
                a.set_ylabel("position (in)")
        elif w == "control":
            a.plot(t_ms, res.u)
            a.set_ylabel("control u")
        elif w == "sliding":
            a.plot(t_ms, res.s_hat, label=r"$\hat S$")
            a.axhline(res.phi, color="r", ls="--", lw=0.8, label=r"$\pm\phi$")
            a.axhline(-res.phi, color="r", ls="--", lw=0.8)
            a.set_ylabel("sliding function")
            a.legend(loc="best", fontsize=8)
        elif w == "disturbance":
            a.plot(t_ms, res.d, label="d")
            a.plot(t_ms, res.d_hat, label=r"$\hat d$")
            a.set_ylabel("disturbance")
            a.legend(loc="best", fontsize=8)
        else:
            raise ValueError(f"unknown panel {w!r}; use position, control, sliding, disturbance")
        a.grid(True, alpha=0.3)
    axs[len(what) - 1].set_xlabel("time (ms)")
    return fig


def plot_sampled(sres, *, ax=None, tpi=None):
    fig, axs = _axes(ax, 1, height=3.2)
    a = axs[0]
    d = sres.discrete
    v = d.tpi if tpi is None else tpi
    sc = 1.0 if v is None else v
    a.plot(sres.t_fine * 1e3, sres.y_fine * sc, lw=1.0, label="continuous output (exact)")
    a.plot(d.t * 1e3, d.y * sc, "o", ms=2.5, label="samples")
    a.set_xlabel("time (ms)")
    a.set_ylabel("position (tracks)" if v is not None else "position (in)")
    a.legend(loc="best", fontsize=8)
    a.grid(True, alpha=0.3)
    return fig


def plot_chapter_5(study, *, ax=None):
    plt = _plt()
    fig, axs = plt.subplots(2, 2, figsize=(10, 6))
    plot_result(study.one_track, ax=[axs[0, 0], axs[1, 0]], what=("position", "control"))
    axs[0, 0].set_title("Figure 5.9: one-track step")
    for a, r, title in ((axs[0, 1], study.ic_25, "Figure 5.10: x(0) = [25/TPI 0 0 0]"),
                        (axs[1, 1], study.seek_25, "Figure 5.11: 25-track set-point change")):
        plot_result(r, ax=[a], what=("sliding",))
        a.set_xlim(0, 1.0)
        a.set_title(title)
        a.set_xlabel("time (ms)")
    fig.tight_layout()
    return fig
