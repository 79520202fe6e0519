"""Drawings of :mod:`dvsc.simulate` results: ``plot_<kind>(obj, ax=None, **options) -> Figure``.

Called through :mod:`dvsc._plotting` by the results' ``.plot()``. With
``ax=None`` each function makes its figure with pyplot (so ``plt.savefig``
sees it); with an axis (or a list of axes for the multi-panel drawings) it
draws there and returns ``ax.figure``. matplotlib is imported only when
something is drawn. Thesis conventions: positions in tracks against time in
milliseconds, the sliding function with its boundary layer +/-phi.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from .._format import num
from ..errors import InputError

__all__ = ["plot_simulation", "plot_batch", "plot_sampled_data", "plot_step_response"]

_PANELS = ("position", "control", "sliding", "disturbance", "pes")


def _axes(ax: Any, n: int, height: float = 2.4) -> tuple[Any, list]:
    """``(figure, n axes)``: a new pyplot figure of ``n`` stacked panels, or the axes given."""
    if ax is None:
        import matplotlib.pyplot as plt  # drawing only: never imported at dvsc import time

        fig, axs = plt.subplots(n, 1, figsize=(6.4, height * n), sharex=True, squeeze=False)
        return fig, list(axs[:, 0])
    axs = list(np.atleast_1d(ax).ravel())
    if len(axs) < n:
        raise InputError(f"need {n} axes for this figure; got {len(axs)}")
    return axs[0].figure, axs


def _position(a: Any, res: Any, tpi: float | None) -> None:
    t_ms = res.t * 1e3
    v = res.tpi if tpi is None else tpi
    sc, unit = (1.0, "position (output units)") if v is None else (v, "position (tracks)")
    a.plot(t_ms, res.y * sc, label="position", linewidth=1.1)
    if np.any(res.r != 0):
        a.plot(t_ms, np.broadcast_to(res.r, t_ms.shape) * sc, "k--", lw=0.8, label="set point")
        a.legend(loc="best", fontsize=8)
    a.set_ylabel(unit)


def plot_simulation(res: Any, ax: Any = None, *, tpi: float | None = None,
                    what: tuple[str, ...] = ("position", "control", "sliding"), **_: Any) -> Any:
    """Thesis-style panels of a :class:`~dvsc.simulate.SimulationResult`.

    Parameters
    ----------
    res : SimulationResult
    ax : matplotlib Axes or a list of them, optional
        One per panel; a new pyplot figure when None.
    tpi : float, optional
        Tracks per inch (positions in tracks); default the result's.
    what : tuple of str
        Panels from ``("position", "control", "sliding", "disturbance", "pes")``.

    Returns
    -------
    matplotlib.figure.Figure

    Raises
    ------
    InputError
        An unknown panel, too few axes, or a panel whose series was not recorded.

    Examples
    --------
    >>> import matplotlib
    >>> matplotlib.use("Agg")
    >>> from dvsc.simulate import DvscController, Observer, simulate_obdvsc
    >>> A, B, C = [[1.0, 0.01], [0.0, 1.0]], [5e-5, 0.01], [1.0, 0.0]
    >>> r = simulate_obdvsc((A, B, C), Observer.plant(A, B, C, [1.0, 20.0]),
    ...                     DvscController(A, B, [10.0, 1.0], K=0.025, phi=0.05),
    ...                     n_steps=50, ts=0.01, x0=[0.1, 0.0], method="reference")
    >>> len(plot_simulation(r).axes)
    3
    """
    bad = [w for w in what if w not in _PANELS]
    if bad:
        raise InputError(f"unknown panel(s) {bad}; use {_PANELS}")
    fig, axs = _axes(ax, len(what))
    t_ms = res.t * 1e3
    for a, w in zip(axs, what):
        need = {"position": "y", "control": "u", "sliding": "s_hat", "disturbance": "d", "pes": "pes"}[w]
        if getattr(res, need) is None:
            raise InputError(f"the {w} panel needs the series {need!r}; it was not recorded")
        if w == "position":
            _position(a, res, tpi)
        elif w == "control":
            a.plot(t_ms, res.u, linewidth=1.0)
            a.set_ylabel("control u")
        elif w == "sliding":
            a.axhspan(-res.phi, res.phi, color="#ffd27f", alpha=0.5, linewidth=0,
                      label=rf"boundary layer $\pm\phi$ = $\pm${num(res.phi)}")
            a.plot(t_ms, res.s_hat, label=r"$\hat S$", linewidth=1.0, drawstyle="steps-post")
            a.set_ylabel("sliding function")
            a.legend(loc="best", fontsize=8)
        elif w == "disturbance":
            a.plot(t_ms, res.d, label="d", linewidth=1.0)
            if res.d_hat is not None:
                a.plot(t_ms, res.d_hat, label=r"$\hat d$", linewidth=1.0)
            a.set_ylabel("disturbance")
            a.legend(loc="best", fontsize=8)
        else:
            a.plot(t_ms, res.pes, label="PES (measured)", linewidth=1.0)
            if res.pes_true is not None:
                a.plot(t_ms, res.pes_true, label="without sensor noise", linewidth=0.8)
            a.set_ylabel("PES")
            a.legend(loc="best", fontsize=8)
        a.grid(True, alpha=0.3)
    axs[len(what) - 1].set_xlabel("time (ms)")
    return fig


def plot_batch(res: Any, ax: Any = None, *, tpi: float | None = None, max_lines: int = 50, **_: Any) -> Any:
    """Recorded positions of a :class:`~dvsc.simulate.BatchResult` overlaid, or its RMS error per trajectory.

    Parameters
    ----------
    res : BatchResult
    ax : matplotlib Axes, optional
    tpi : float, optional
        Tracks per inch; default the result's.
    max_lines : int
        At most this many trajectories are drawn.

    Returns
    -------
    matplotlib.figure.Figure

    Raises
    ------
    InputError
        Only from the axes handling.

    Examples
    --------
    >>> import matplotlib
    >>> matplotlib.use("Agg")
    >>> from dvsc.simulate import DvscController, Observer, simulate_batch
    >>> A, B, C = [[1.0, 0.01], [0.0, 1.0]], [5e-5, 0.01], [1.0, 0.0]
    >>> b = simulate_batch((A, B, C), Observer.plant(A, B, C, [1.0, 20.0]),
    ...                    DvscController(A, B, [10.0, 1.0], K=0.025, phi=0.05),
    ...                    n_steps=30, ts=0.01, x0=[[0.1, 0.0], [0.2, 0.0]], method="reference")
    >>> len(plot_batch(b).axes)
    1
    """
    fig, (a,) = _axes(ax, 1, height=3.2)
    v = res.tpi if tpi is None else tpi
    sc = 1.0 if v is None else v
    if res.y is not None:
        t_ms = np.arange(res.y.shape[1]) * res.ts * 1e3
        for i in range(min(res.n_traj, int(max_lines))):
            a.plot(t_ms, res.y[i] * sc, linewidth=0.7, alpha=0.7)
        a.set_xlabel("time (ms)")
        a.set_ylabel("position (tracks)" if v is not None else "position (output units)")
        a.set_title(f"{res.n_traj} trajectories" + (f" ({max_lines} drawn)" if res.n_traj > max_lines else ""),
                    fontsize=10)
    else:
        a.plot(np.arange(res.n_traj), res.summary["rms"] * sc, "o", ms=3)
        a.set_xlabel("trajectory")
        a.set_ylabel("RMS error (tracks)" if v is not None else "RMS error")
    a.grid(True, alpha=0.3)
    return fig


def plot_sampled_data(sres: Any, ax: Any = None, *, tpi: float | None = None, **_: Any) -> Any:
    """The exact intersample output of a :class:`~dvsc.simulate.SampledDataResult` with its samples.

    Parameters
    ----------
    sres : SampledDataResult
    ax : matplotlib Axes, optional
    tpi : float, optional

    Returns
    -------
    matplotlib.figure.Figure

    Raises
    ------
    InputError
        Only from the axes handling.

    Examples
    --------
    >>> import matplotlib
    >>> matplotlib.use("Agg")
    >>> from dvsc.lti import c2d
    >>> from dvsc.simulate import DvscController, Observer, sampled_data_response
    >>> Ac, Bc, Cc = [[0.0, 1.0], [0.0, 0.0]], [[0.0], [1.0]], [[1.0, 0.0]]
    >>> A, B = c2d(Ac, Bc, 0.01)
    >>> sd = sampled_data_response((Ac, Bc, Cc), Observer.plant(A, B, Cc, [1.0, 20.0]),
    ...                            DvscController(A, B, [10.0, 1.0], K=0.025, phi=0.05), ts=0.01, n_steps=20,
    ...                            n_sub=4, x0=[0.1, 0.0], method="reference")
    >>> len(plot_sampled_data(sd).axes)
    1
    """
    fig, (a,) = _axes(ax, 1, height=3.2)
    d = sres.discrete
    v = d.tpi if tpi is None else tpi
    sc = 1.0 if v is None else v
    a.plot(sres.t_fine * 1e3, sres.y_fine * sc, lw=1.0, label="continuous output (exact)")
    a.plot(d.t * 1e3, d.y * sc, "o", ms=2.5, label="samples")
    a.set_xlabel("time (ms)")
    a.set_ylabel("position (tracks)" if v is not None else "position (output units)")
    a.legend(loc="best", fontsize=8)
    a.grid(True, alpha=0.3)
    return fig


def plot_step_response(res: Any, ax: Any = None, **_: Any) -> Any:
    """Outputs of a :class:`~dvsc.simulate.linear.StepResponse` against time, with the reference levels.

    Parameters
    ----------
    res : StepResponse
    ax : matplotlib Axes, optional

    Returns
    -------
    matplotlib.figure.Figure

    Raises
    ------
    InputError
        Only from the axes handling.

    Examples
    --------
    >>> import matplotlib
    >>> matplotlib.use("Agg")
    >>> from dvsc.simulate.linear import step_response
    >>> gain2 = (np.zeros((0, 0)), np.zeros((0, 1)), np.zeros((1, 0)), [[2.0]])
    >>> r = step_response([[0.0]], [[1.0]], [[1.0]], gain2, [1.0], t_final=3.0, n_points=31)
    >>> len(plot_step_response(r).axes)
    1
    """
    fig, (a,) = _axes(ax, 1, height=3.2)
    for i in range(res.y.shape[1]):
        lab = res.label if res.y.shape[1] == 1 else f"{res.label or 'y'}[{i}]"
        a.plot(res.t, res.y[:, i], label=lab, linewidth=1.2, drawstyle="steps-post" if res.dt else "default")
        a.axhline(res.ref[i], color="0.5", linestyle=":", linewidth=0.8)
    a.set_xlabel("time (s)")
    a.set_ylabel("output")
    if res.label:
        a.legend(loc="best", fontsize=8)
    a.grid(True, alpha=0.3)
    return fig
