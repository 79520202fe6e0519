"""Drawings of :mod:`dvsc.analysis` results: ``plot_<kind>(obj, ax=None, **options) -> Figure``.

Called through :mod:`dvsc._plotting` by the results' ``.plot()``. With
``ax=None`` each function makes its figure with pyplot (so ``plt.savefig``
sees it); with an axis it draws there and returns ``ax.figure``. Singular
values are drawn in dB against rad/s on a log axis, discrete loops up to
the Nyquist frequency (the thesis's ``sigma``/``dsigma`` figures).
"""

from __future__ import annotations

from typing import Any, Literal

import numpy as np

from .._format import quantity
from .primitives import bode_plot, mark_frequency, sigma_plot

__all__ = [
    "plot_sigma_response",
    "plot_loop_response",
    "plot_frequency_response",
    "plot_recovery",
    "plot_margins",
    "plot_sensitivities",
]


def _nyquist(omega: np.ndarray, dt: float | None) -> float | None:
    if dt is None:
        return None
    wn = np.pi / dt
    return wn if np.min(omega) <= wn <= np.max(omega) else None


def _next_color(ax: Any) -> dict:
    # keep colours cycling when several results are drawn on one axis
    return {} if ax is None else {"color": f"C{len(ax.get_lines()) % 10}"}


def plot_sigma_response(obj: Any, ax: Any = None, **options: Any) -> Any:
    """Sigma plot of a :class:`~dvsc.analysis.SigmaResponse` (dB vs rad/s).

    Parameters
    ----------
    obj : SigmaResponse
    ax : matplotlib Axes, optional
        Axis to draw on (a new pyplot figure if None).
    **options
        ``title``, ``ylim``, ``linestyle``, ``linewidth``, ``color``.

    Returns
    -------
    matplotlib.figure.Figure

    Raises
    ------
    ImportError
        Without matplotlib.

    Examples
    --------
    >>> from dvsc.analysis import SigmaResponse
    >>> fig = plot_sigma_response(SigmaResponse(np.logspace(0, 2, 5), np.ones((5, 1)), None, "G"))
    >>> fig.axes[0].get_xscale()
    'log'
    """
    curve = {"omega": obj.omega, "sv": obj.sv, "label": obj.label, **_next_color(ax)}
    for k in ("linestyle", "linewidth", "color"):
        if k in options:
            curve[k] = options.pop(k)
    ax = sigma_plot([curve], ax=ax, nyquist=_nyquist(obj.omega, obj.dt), **options)
    return ax.figure


def plot_loop_response(obj: Any, ax: Any = None, which: Literal["loop", "S", "T", "all"] = "loop",
                       **options: Any) -> Any:
    """Sigma plot of a :class:`~dvsc.analysis.LoopResponse`: ``L`` (or ``S``, ``T``, or all three).

    Parameters
    ----------
    obj : LoopResponse
    ax : matplotlib Axes, optional
    which : {"loop", "S", "T", "all"}
    **options
        ``title``, ``ylim``.

    Returns
    -------
    matplotlib.figure.Figure

    Raises
    ------
    ImportError
        Without matplotlib.

    Examples
    --------
    >>> from dvsc.analysis import target_loop
    >>> lr = target_loop([[1.0]], [[1.0]], [[0.1]], np.logspace(-1, 2.4, 30), dt=0.01)
    >>> len(plot_loop_response(lr, which="all").axes[0].get_lines()) >= 3
    True
    """
    kinds = ("loop", "S", "T") if which == "all" else (which,)
    curves = []
    for i, kind in enumerate(kinds):
        r = obj.sigma(kind)
        curves.append({"omega": r.omega, "sv": r.sv, "label": r.label})
    marks = [(obj.crossover, f"crossover {quantity(obj.crossover, 'rad/s')}")] if obj.crossover else []
    ax = sigma_plot(curves, ax=ax, nyquist=_nyquist(obj.omega, obj.dt), marks=marks, **options)
    return ax.figure


def plot_frequency_response(obj: Any, ax: Any = None, **options: Any) -> Any:
    """Bode diagram of a SISO :class:`~dvsc.analysis.FrequencyResponse` (sigma plot if MIMO).

    Parameters
    ----------
    obj : FrequencyResponse
    ax : matplotlib Axes or pair of Axes, optional
        Two axes (magnitude, phase) for the Bode diagram.
    **options
        ``title``.

    Returns
    -------
    matplotlib.figure.Figure

    Raises
    ------
    ImportError
        Without matplotlib.

    Examples
    --------
    >>> from dvsc.analysis import FrequencyResponse
    >>> w = np.logspace(0, 2, 5)
    >>> fig = plot_frequency_response(FrequencyResponse(w, (1 / (1j * w)).reshape(5, 1, 1)))
    >>> len(fig.axes)
    2
    """
    G = np.asarray(obj.response)
    if G.shape[-2:] != (1, 1):
        return plot_sigma_response(obj.sigma(), ax=ax, **options)
    axes = None if ax is None else (ax if isinstance(ax, (tuple, list, np.ndarray)) else (ax, ax.twinx()))
    mag, _ph = bode_plot([{"omega": obj.omega, "response": G[:, 0, 0]}], axes=axes, title=options.get("title"))
    return mag.figure


def plot_recovery(obj: Any, ax: Any = None, **options: Any) -> Any:
    """Target loop, compensator loop and recovery error ``E_o`` of a :class:`~dvsc.analysis.RecoveryResult`.

    Parameters
    ----------
    obj : RecoveryResult
    ax : matplotlib Axes, optional
    **options
        ``title``, ``ylim``.

    Returns
    -------
    matplotlib.figure.Figure

    Raises
    ------
    ImportError
        Without matplotlib.

    Examples
    --------
    >>> from dvsc.analysis import recovery_error
    >>> r = recovery_error([[1.0]], [[1.0]], [[1.0]], [[0.5]], [[0.1]], np.logspace(-2, 1.4, 30), dt=0.1)
    >>> len(plot_recovery(r).axes[0].get_lines()) >= 3
    True
    """
    curves = [
        {"omega": obj.omega, "sv": obj.target.sigma_loop, "label": "target C Phi H", "linestyle": "--",
         "linewidth": 2.0},
        {"omega": obj.omega, "sv": obj.compensator.sigma_loop, "label": "compensator G K"},
        {"omega": obj.omega, "sv": obj.sigma_E, "label": "recovery error E_o", "linewidth": 0.8},
    ]
    marks = [(obj.target_crossover, "target crossover")] if obj.target_crossover else []
    ax = sigma_plot(curves, ax=ax, nyquist=_nyquist(obj.omega, obj.dt), marks=marks, **options)
    return ax.figure


def plot_margins(obj: Any, ax: Any = None, **options: Any) -> Any:
    """Bode diagram of the loop of a :class:`~dvsc.analysis.Margins`, every crossing marked.

    Parameters
    ----------
    obj : Margins
    ax : pair of matplotlib Axes, optional
        (magnitude, phase).
    **options
        ``title`` (default: the margins' one-line summary).

    Returns
    -------
    matplotlib.figure.Figure

    Raises
    ------
    ImportError
        Without matplotlib.

    Examples
    --------
    >>> import control
    >>> from dvsc.analysis import margins
    >>> fig = plot_margins(margins(control.tf([2.0], [1.0, 1.0, 0.0])))
    >>> len(fig.axes)
    2
    """
    axes = None if ax is None else (ax if isinstance(ax, (tuple, list, np.ndarray)) else (ax, ax.twinx()))
    title = options.get("title", obj.summary())
    mag, ph = bode_plot([{"omega": obj.omega, "response": obj.response, "label": "L"}], axes=axes, title=title)
    mag.title.set_fontsize(8)
    for c in obj.gain_crossings:
        mark_frequency(mag, c.omega, f"|L| = 1, PM {c.margin:.1f} deg")
    for c in obj.phase_crossings:
        mark_frequency(ph, c.omega, f"-180 deg, GM {c.margin:.1f} dB", color="#cc0000")
    return mag.figure


def plot_sensitivities(obj: Any, ax: Any = None, **options: Any) -> Any:
    """``S``, ``T`` and ``K S`` of a :class:`~dvsc.analysis.Sensitivities` (largest singular values, dB).

    Parameters
    ----------
    obj : Sensitivities
    ax : matplotlib Axes, optional
    **options
        ``title``, ``ylim``.

    Returns
    -------
    matplotlib.figure.Figure

    Raises
    ------
    ImportError
        Without matplotlib.

    Examples
    --------
    >>> import control
    >>> from dvsc.analysis import sensitivities
    >>> r = sensitivities(control.tf([1.0], [1.0, 0.0]), control.tf([1.0], [1.0]), np.logspace(-2, 2, 20))
    >>> len(plot_sensitivities(r).axes[0].get_lines()) >= 3
    True
    """
    curves = [{"omega": obj.omega, "sv": getattr(obj, f"sigma_{k}")[:, :1], "label": lab}
              for k, lab in (("S", "S"), ("T", "T"), ("KS", "K S"))]
    pk = obj.peaks.get("S")
    marks = [(pk.omega, f"peak |S| {pk.value_db:.2f} dB")] if pk is not None and pk.value is not None else []
    ax = sigma_plot(curves, ax=ax, nyquist=_nyquist(obj.omega, obj.dt), marks=marks, **options)
    return ax.figure
