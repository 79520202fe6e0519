"""Figure specifications: what a figure shows, as data; drawn here, in the report layer.

An example (or a design page) describes each figure as a :class:`FigureSpec`:
a grid of :class:`Panel` objects, each naming one drawing primitive of
:mod:`dvsc.report.primitives` (``"sigma"``, ``"bode"``, ``"time"``,
``"sliding"``, ``"phase_plane"``) with its curves and options. The caller
never touches matplotlib; :func:`render` draws the spec on an Agg figure and
:func:`save` writes it as a byte-reproducible PNG. Because a spec is data,
tests can check what a figure shows (its horizon, its labels) without
drawing it.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from ..errors import InputError
from . import primitives

__all__ = ["Panel", "FigureSpec", "render", "save", "PANEL_KINDS"]

#: Panel kind -> number of axes it fills.
PANEL_KINDS: dict[str, int] = {"sigma": 1, "bode": 2, "time": 1, "sliding": 1, "phase_plane": 1}


@dataclass(frozen=True)
class Panel:
    """One drawing: a primitive, its curves and its keyword options.

    Parameters
    ----------
    kind
        ``"sigma"`` (:func:`~dvsc.report.primitives.sigma_plot`), ``"bode"``
        (:func:`~dvsc.report.primitives.bode_plot`, fills two stacked axes),
        ``"time"`` (:func:`~dvsc.report.primitives.time_plot`), ``"sliding"``
        (:func:`~dvsc.report.primitives.sliding_plot`: one curve with ``t``
        and ``S``; ``phi`` in ``options``) or ``"phase_plane"``
        (:func:`~dvsc.report.primitives.phase_plane_plot`; ``m`` in ``options``).
    curves
        Curve dicts in the primitive's format.
    options
        Keyword arguments of the primitive (``title``, ``xlim``, ``nyquist``, ...).

    Raises
    ------
    InputError
        For an unknown kind.

    Examples
    --------
    >>> p = Panel("time", ({"t": [0, 1], "y": [0, 1], "label": "y"},), {"xlim": (0, 2)})
    >>> p.option("xlim"), p.option("title")
    ((0, 2), None)
    """

    kind: str
    curves: tuple = ()
    options: Mapping[str, Any] = field(default_factory=dict)

    def __post_init__(self) -> None:
        if self.kind not in PANEL_KINDS:
            raise InputError(f"panel kind must be one of {', '.join(PANEL_KINDS)}; got {self.kind!r}")

    def option(self, name: str, default: Any = None) -> Any:
        """The option ``name`` (``default`` when absent)."""
        return self.options.get(name, default)


@dataclass(frozen=True)
class FigureSpec:
    """A figure: panels on a grid, its size and an optional overall title.

    Parameters
    ----------
    panels
        The panels, filling the grid column by column (so a ``"bode"`` panel
        fills two stacked axes of one column).
    grid
        ``(rows, columns)``; defaults to one column with one row per axis.
    size
        Figure size in inches.
    sharex
        Share the x axis between the panels.
    suptitle
        Title over the whole figure.

    Raises
    ------
    InputError
        If the panels do not fill the grid.

    Examples
    --------
    >>> spec = FigureSpec((Panel("time", ({"t": [0, 1], "y": [1, 0]},)),), size=(3, 2))
    >>> spec.grid, spec.n_axes
    ((1, 1), 1)
    """

    panels: tuple[Panel, ...]
    grid: tuple[int, int] | None = None
    size: tuple[float, float] = (7.0, 4.6)
    sharex: bool = False
    suptitle: str | None = None

    def __post_init__(self) -> None:
        n = self.n_axes
        if self.grid is None:
            object.__setattr__(self, "grid", (n, 1))
        rows, cols = self.grid  # type: ignore[misc]
        if rows * cols != n:
            raise InputError(f"{len(self.panels)} panels fill {n} axes but the grid is {rows}x{cols}")

    @property
    def n_axes(self) -> int:
        """Number of axes the panels fill."""
        return sum(PANEL_KINDS[p.kind] for p in self.panels)


def _draw_panel(p: Panel, axes: list) -> None:
    opts = dict(p.options)
    if p.kind == "sigma":
        primitives.sigma_plot(p.curves, ax=axes[0], **opts)
    elif p.kind == "bode":
        primitives.bode_plot(p.curves, axes=axes, **opts)
    elif p.kind == "time":
        primitives.time_plot(p.curves, ax=axes[0], **opts)
    elif p.kind == "sliding":
        (c,) = p.curves
        primitives.sliding_plot(c["t"], c["S"], opts.pop("phi"), ax=axes[0], label=c.get("label", "S(k)"), **opts)
    else:
        primitives.phase_plane_plot(p.curves, ax=axes[0], **opts)


def render(spec: FigureSpec, *, ax: Any = None, pyplot: bool = False):
    """Draw ``spec`` on a new figure (or on ``ax``) and return the figure.

    Parameters
    ----------
    spec
        The figure specification.
    ax
        Draw a one-axis spec on this axis instead of a new figure.
    pyplot
        Make the new figure with :mod:`matplotlib.pyplot` (so ``plt.savefig``
        and ``plt.show`` see it) instead of on the Agg canvas.

    Returns
    -------
    matplotlib.figure.Figure

    Raises
    ------
    InputError
        If ``ax`` is given for a spec of several axes.

    Examples
    --------
    >>> spec = FigureSpec((Panel("bode", ({"omega": [1.0, 10.0], "response": [1.0, 0.1j]},)),))
    >>> len(render(spec).axes)
    2
    """
    rows, cols = spec.grid  # type: ignore[misc]
    if ax is not None:
        if spec.n_axes != 1:
            raise InputError(f"this figure has {spec.n_axes} axes; draw it without ax= (or pass one panel)")
        _draw_panel(spec.panels[0], [ax])
        return ax.figure
    if pyplot:
        import matplotlib.pyplot as plt  # an interactive .plot(): the figure must be pyplot's

        fig = plt.figure(figsize=spec.size, layout="constrained")
        axes = fig.subplots(rows, cols, sharex=spec.sharex, squeeze=True)
        if spec.suptitle:
            fig.suptitle(spec.suptitle, fontsize=11)
    else:
        fig, axes = primitives.new_figure(rows, cols, figsize=spec.size, sharex=spec.sharex, title=spec.suptitle)
    flat = list(np.atleast_1d(axes).ravel()) if cols == 1 else list(np.atleast_2d(axes).T.ravel())
    i = 0
    for p in spec.panels:
        k = PANEL_KINDS[p.kind]
        _draw_panel(p, flat[i:i + k])
        i += k
    return fig


def save(spec: FigureSpec, path: str | Path) -> Path:
    """Render ``spec`` and write it as PNG (byte-identical across runs).

    Parameters
    ----------
    spec
        The figure specification.
    path
        The PNG file to write.

    Returns
    -------
    pathlib.Path
        ``path``.

    Raises
    ------
    OSError
        If the file cannot be written.

    Examples
    --------
    >>> import tempfile, pathlib
    >>> spec = FigureSpec((Panel("time", ({"t": [0, 1], "y": [0, 1]},)),), size=(2, 2))
    >>> save(spec, pathlib.Path(tempfile.mkdtemp()) / "a.png").suffix
    '.png'
    """
    fig = render(spec)
    try:
        return primitives.save_figure(fig, path)
    finally:
        fig.clear()
