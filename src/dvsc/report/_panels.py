"""Shared pieces of the result figures (``draw_*`` modules): a new figure's axes, the PES pair of panels."""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

import numpy as np

from .._format import num

__all__ = ["figure_axes", "pes_panels"]


def figure_axes(ax: Any | None, nrows: int = 1, figsize: tuple[float, float] = (7.0, 4.5), *,
                sharex: bool = False) -> Any:
    """``ax`` itself, or the axes of a new pyplot figure of ``nrows`` stacked panels (constrained layout).

    Parameters
    ----------
    ax : Axes or array of Axes, optional
    nrows : int
    figsize : (float, float)
        Inches.
    sharex : bool
        Panels share the frequency / time axis.

    Returns
    -------
    Axes or ndarray of Axes

    Examples
    --------
    >>> len(figure_axes(None, 2, sharex=True))
    2
    """
    if ax is not None:
        return ax
    import matplotlib.pyplot as plt  # ~0.3 s to import: only when something is drawn

    _, new = plt.subplots(nrows, 1, figsize=figsize, squeeze=True, sharex=sharex, layout="constrained")
    return new


def pes_panels(axes: Any, curves: Sequence[tuple[str, str, Any]], scale: float, unit: str, *,
               floor: float, suffix: str = "") -> None:
    """PES spectrum (top, log-log) and cumulative 3-sigma (bottom) of each ``(label, color, pes)``.

    Parameters
    ----------
    axes : pair of Axes
    curves : sequence of (str, str, PesAnalysis)
        ``pes`` has ``freq_hz``, ``psd`` and ``cumulative_three_sigma`` (non-empty).
    scale : float
        Output unit -> ``unit`` (e.g. 100 / track pitch for % of track).
    unit : str
    floor : float
        The PSD axis spans ``floor x`` the largest value to 10 x it (an integrator's zero at 0 Hz
        would stretch it to 1e-60).
    suffix : str
        Appended to each cumulative label.

    Examples
    --------
    >>> from types import SimpleNamespace as NS
    >>> f = np.geomspace(1.0, 2e4, 20)
    >>> pa = NS(freq_hz=f, psd=1e-6 / (1 + f), cumulative_three_sigma=np.linspace(0, 0.05, 20))
    >>> axes = figure_axes(None, 2)
    >>> pes_panels(axes, [("DVSC", "k", pa)], 1.0, "um", floor=1e-8)
    >>> axes[1].get_legend().get_texts()[0].get_text()
    'DVSC: 0.05 um'
    """
    top = 0.0
    for label, col, pa in curves:
        f = np.maximum(pa.freq_hz, pa.freq_hz[1] if pa.freq_hz.size > 1 else 1.0)
        axes[0].loglog(f, np.maximum(pa.psd * scale ** 2, 1e-300), color=col, linewidth=1.0, label=label)
        top = max(top, float(np.max(pa.psd)) * scale ** 2)
        axes[1].semilogx(f, pa.cumulative_three_sigma * scale, color=col, linewidth=1.4,
                         label=f"{label}: {num(pa.cumulative_three_sigma[-1] * scale)} {unit}{suffix}")
    if top > 0:
        axes[0].set_ylim(top * floor, top * 10)
    axes[0].set_ylabel(f"PES PSD ({unit})^2/Hz")
    axes[1].set_xlabel("Frequency (Hz)")
    for a in axes:
        a.grid(True, which="both", linewidth=0.3, alpha=0.6)
        a.legend(fontsize=7)
