"""Drawings of the thesis examples' results (:mod:`dvsc.examples`).

An example result knows its thesis figures as data (``figure_specs()``:
figure number -> :class:`~dvsc.report.figures.FigureSpec`); its ``.plot()``
comes here through :mod:`dvsc._plotting`, and :func:`plot_thesis_figure`
draws the figure asked for.
"""

from __future__ import annotations

from typing import Any

from ..errors import InputError
from .figures import render

__all__ = ["plot_thesis_figure"]


def plot_thesis_figure(obj: Any, ax: Any = None, *, figure: str | None = None) -> Any:
    """Draw one thesis figure of an example result and return the matplotlib figure.

    Parameters
    ----------
    obj
        An example result with ``figure_specs() -> {number: FigureSpec}``.
    ax
        Draw on this axis (one-axis figures only); a new pyplot figure if None.
    figure
        The figure number (``"5.8"``); the first figure when None.

    Returns
    -------
    matplotlib.figure.Figure

    Raises
    ------
    InputError
        If ``figure`` is not one of the example's figures.

    Examples
    --------
    >>> from dvsc.report.figures import FigureSpec, Panel
    >>> class Demo:
    ...     def figure_specs(self):
    ...         return {"1.1": FigureSpec((Panel("time", ({"t": [0, 1], "y": [0, 1]},)),), size=(2, 2))}
    >>> fig = plot_thesis_figure(Demo(), figure="1.1")
    >>> len(fig.axes)
    1
    >>> import matplotlib.pyplot as plt; plt.close(fig)
    """
    specs = obj.figure_specs()
    key = next(iter(specs)) if figure is None else str(figure)
    if key not in specs:
        raise InputError(f"figure must be one of {', '.join(specs)}; got {figure!r}")
    return render(specs[key], ax=ax, pyplot=ax is None)
