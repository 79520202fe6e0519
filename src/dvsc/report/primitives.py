"""Thesis-style drawing primitives, with matplotlib imported when something is drawn.

Every drawing function takes plain arrays and an optional matplotlib
``Axes``; without one it makes a new figure through :mod:`matplotlib.pyplot`
(so ``plt.savefig`` / ``plt.show`` see it). Figures meant for files are made
with :func:`new_figure`, which builds a :class:`matplotlib.figure.Figure` on
the non-interactive Agg canvas (no pyplot, no display, safe in threads and on
machines without a screen); :func:`save_figure` writes it byte-reproducibly.

The conventions follow the thesis's MATLAB figures:

* singular values (``sigma``/``dsigma``) in dB against frequency in rad/s on
  a log axis, discrete loops drawn up to the Nyquist frequency pi/ts;
* Bode diagrams as magnitude (dB) over phase (degrees) against rad/s;
* disk-drive positions in tracks against time in milliseconds;
* the sliding function with its boundary layer +/-phi shaded;
* double-integrator phase planes with position on the abscissa and velocity
  on the ordinate, the sliding line S = m y + ydot = 0 drawn through the origin.

Numbers that the primitives write into labels go through :mod:`dvsc._format`
(three significant digits), so every legend of a figure has one precision.
"""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path
from typing import Any, Literal

import numpy as np

from .._format import num, quantity

__all__ = [
    "new_figure",
    "save_figure",
    "to_db",
    "sigma_plot",
    "bode_plot",
    "time_plot",
    "sliding_plot",
    "phase_plane_plot",
    "mark_frequency",
]

#: Colour / line-style cycle close to MATLAB's defaults (blue, green, red, ...).
COLORS = ("#0000cc", "#008000", "#cc0000", "#00a0a0", "#a000a0", "#a08000", "#333333")
STYLES = ("-", "--", "-.", ":")
#: Floor of :func:`to_db` (dB): where |x| = 0, so a curve never reaches -inf.
DB_FLOOR = -400.0


def _axes(ax: Any | None, *, nrows: int = 1, figsize: tuple[float, float] = (7.0, 4.5)):
    if ax is not None:
        return ax
    # pyplot only when no axis was given: a user's .plot() then appears in plt.gcf()
    import matplotlib.pyplot as plt

    _, new = plt.subplots(nrows, 1, figsize=figsize, squeeze=True)
    return new


def new_figure(
    nrows: int = 1,
    ncols: int = 1,
    *,
    figsize: tuple[float, float] = (7.0, 4.6),
    sharex: bool = False,
    title: str | None = None,
):
    """A figure on the Agg canvas and its axes, for writing to a file.

    Parameters
    ----------
    nrows, ncols
        Grid of axes.
    figsize
        Size in inches.
    sharex
        Share the x axis between the axes.
    title
        Optional figure title (``suptitle``).

    Returns
    -------
    (fig, axes)
        ``axes`` is one ``Axes`` for a 1x1 grid, else a numpy array of them.

    Examples
    --------
    >>> fig, axes = new_figure(2, 1, sharex=True)
    >>> len(axes), type(fig).__name__
    (2, 'Figure')
    """
    # matplotlib costs ~0.3 s to import: only when a figure is made
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure

    fig = Figure(figsize=figsize, layout="constrained")
    FigureCanvasAgg(fig)
    axes = fig.subplots(nrows, ncols, sharex=sharex, squeeze=True)
    if title:
        fig.suptitle(title, fontsize=11)
    return fig, axes


def save_figure(fig, path: str | Path, *, dpi: int = 110) -> Path:
    """Write ``fig`` as PNG with no metadata, so re-runs are byte-identical.

    Parameters
    ----------
    fig
        A matplotlib Figure.
    path
        Target file (``.png``).
    dpi
        Resolution.

    Returns
    -------
    pathlib.Path
        ``path``.

    Examples
    --------
    >>> import tempfile, pathlib
    >>> fig, ax = new_figure(figsize=(2, 2))
    >>> p = save_figure(fig, pathlib.Path(tempfile.mkdtemp()) / "f.png")
    >>> p.read_bytes()[:4]
    b'\\x89PNG'
    """
    path = Path(path)
    fig.savefig(path, dpi=dpi, format="png", metadata={"Software": None})
    return path


def to_db(x: Any) -> np.ndarray:
    """``20 log10 |x|``, floored at :data:`DB_FLOOR` where ``x`` is zero.

    Parameters
    ----------
    x
        Array-like, real or complex.

    Returns
    -------
    numpy.ndarray
        Levels in dB.

    Examples
    --------
    >>> to_db([10.0, 1.0, 0.0]).tolist()
    [20.0, 0.0, -400.0]
    """
    mag = np.abs(np.asarray(x))
    with np.errstate(divide="ignore"):
        return np.maximum(20.0 * np.log10(mag), DB_FLOOR)


def _style(i: int, color: str | None, linestyle: Any | None) -> dict:
    return {
        "color": color or COLORS[i % len(COLORS)],
        "linestyle": linestyle or STYLES[(i // len(COLORS)) % len(STYLES)],
    }


def _finish(ax, *, xlabel: str | None, ylabel: str | None, title: str | None, legend: bool,
            xlim=None, ylim=None, which: str = "major") -> None:
    if xlabel is not None:
        ax.set_xlabel(xlabel)
    if ylabel is not None:
        ax.set_ylabel(ylabel)
    if xlim is not None:
        ax.set_xlim(*xlim)
    if ylim is not None:
        ax.set_ylim(*ylim)
    if title:
        ax.set_title(title, fontsize=10)
    ax.grid(True, which=which, linewidth=0.4, alpha=0.6)
    if legend:
        ax.legend(fontsize=8, loc="best")


def sigma_plot(
    curves: Sequence[dict],
    *,
    ax: Any | None = None,
    title: str | None = None,
    nyquist: float | None = None,
    ylim: tuple[float, float] | None = None,
    db: bool = False,
    legend_loc: str = "best",
    marks: Sequence[tuple[float, str]] = (),
):
    """Singular-value plot: dB against rad/s on a log axis.

    Parameters
    ----------
    curves
        Each a dict with ``omega`` (rad/s, 1-D), ``sv`` (singular values,
        shape ``(len(omega),)`` or ``(len(omega), k)``; linear magnitudes
        unless ``db=True``), ``label``, and optional ``color``/``linestyle``/
        ``linewidth``. All singular values of a curve share its style; only
        the first carries the legend label.
    ax
        Axis to draw on (a new pyplot figure if None).
    title
        Axis title.
    nyquist
        If given (discrete loops), a dotted vertical line at pi/ts.
    ylim
        y-axis limits (dB).
    db
        ``sv`` is already in dB.
    legend_loc
        matplotlib legend location.
    marks
        ``(omega, label)`` pairs drawn as labelled vertical markers
        (:func:`mark_frequency`), e.g. a crossover.

    Returns
    -------
    matplotlib.axes.Axes

    Examples
    --------
    >>> w = np.logspace(0, 3, 20)
    >>> fig, ax = new_figure()
    >>> ax = sigma_plot([{"omega": w, "sv": 100 / w, "label": "100/s"}], ax=ax, nyquist=500.0)
    >>> ax.get_xscale(), [t.get_text() for t in ax.get_legend().get_texts()]
    ('log', ['100/s', 'Nyquist 500 rad/s'])
    """
    ax = _axes(ax)
    for i, c in enumerate(curves):
        omega = np.asarray(c["omega"], dtype=float)
        sv = np.asarray(c["sv"])
        if sv.ndim == 1:
            sv = sv[:, None]
        if sv.shape[0] != omega.shape[0] and sv.shape[1] == omega.shape[0]:
            sv = sv.T
        val = sv.real.astype(float) if db else to_db(sv)
        st = _style(i, c.get("color"), c.get("linestyle"))
        for j in range(val.shape[1]):
            ax.semilogx(omega, val[:, j], label=c.get("label") if j == 0 else None,
                        linewidth=c.get("linewidth", 1.3), **st)
    if nyquist is not None:
        ax.axvline(nyquist, color="0.4", linestyle=":", linewidth=1.0, label=f"Nyquist {quantity(nyquist, 'rad/s')}")
    ax.axhline(0.0, color="0.6", linewidth=0.7)
    for omega_m, text in marks:
        mark_frequency(ax, omega_m, text)
    _finish(ax, xlabel="Frequency (rad/sec)", ylabel="Singular Values (dB)", title=title, legend=False,
            ylim=ylim, which="both")
    if any(c.get("label") for c in curves) or nyquist is not None:
        ax.legend(fontsize=8, loc=legend_loc)
    return ax


def mark_frequency(ax, omega: float, label: str, *, color: str = "0.3") -> None:
    """A labelled vertical marker, for example at a crossover frequency.

    Parameters
    ----------
    ax
        Axis to draw on.
    omega
        Position on the x axis.
    label
        Text written along the marker.
    color
        Line and text colour.

    Examples
    --------
    >>> fig, ax = new_figure()
    >>> mark_frequency(ax, 1219.3, "crossover 1.22e3 rad/s")
    >>> ax.texts[0].get_text()
    'crossover 1.22e3 rad/s'
    """
    ax.axvline(omega, color=color, linestyle="--", linewidth=0.8)
    ax.annotate(label, xy=(omega, 0.02), xycoords=("data", "axes fraction"), rotation=90, fontsize=7,
                color=color, ha="right", va="bottom")


def bode_plot(
    curves: Sequence[dict],
    *,
    axes: Sequence[Any] | None = None,
    title: str | None = None,
    unwrap: bool = True,
    xunit: Literal["rad/s", "Hz"] = "rad/s",
):
    """Bode diagram: magnitude (dB) above phase (degrees) against frequency.

    Parameters
    ----------
    curves
        Dicts with ``omega`` (rad/s), ``response`` (complex frequency
        response, 1-D), ``label``, optional ``color``/``linestyle``.
    axes
        Two axes (magnitude, phase); a new pyplot figure if None.
    title
        Title of the magnitude axis.
    unwrap
        Unwrap the phase and shift it by a multiple of 360 degrees so that it
        starts in (-270, 90] degrees (MATLAB's convention: a double integrator
        starts at -180).
    xunit
        Frequency axis unit; ``"Hz"`` divides omega by 2 pi.

    Returns
    -------
    (ax_mag, ax_phase)

    Examples
    --------
    >>> w = np.logspace(0, 2, 10)
    >>> fig, axes = new_figure(2, 1)
    >>> mag, ph = bode_plot([{"omega": w, "response": 1 / (1j * w) ** 2}], axes=axes)
    >>> round(float(ph.lines[0].get_ydata()[0]), 6)
    -180.0
    """
    if axes is None:
        import matplotlib.pyplot as plt  # pyplot-managed figure for an interactive call

        _, axes = plt.subplots(2, 1, sharex=True, figsize=(7.0, 6.0))
    ax_mag, ax_ph = axes[0], axes[1]
    scale = 1.0 / (2 * np.pi) if xunit == "Hz" else 1.0
    for i, c in enumerate(curves):
        omega = np.asarray(c["omega"], dtype=float) * scale
        h = np.asarray(c["response"], dtype=complex)
        st = _style(i, c.get("color"), c.get("linestyle"))
        ph = np.angle(h)
        if unwrap:
            ph = np.unwrap(ph)
            k = np.ceil((np.degrees(ph[0]) - 90.0) / 360.0)
            ph = ph - 2 * np.pi * k
        ax_mag.semilogx(omega, to_db(h), label=c.get("label"), linewidth=1.3, **st)
        ax_ph.semilogx(omega, np.degrees(ph), linewidth=1.3, **st)
    _finish(ax_mag, xlabel=None, ylabel="Magnitude (dB)", title=title,
            legend=any(c.get("label") for c in curves), which="both")
    _finish(ax_ph, xlabel="Frequency (Hz)" if xunit == "Hz" else "Frequency (rad/sec)", ylabel="Phase (deg)",
            title=None, legend=False, which="both")
    return ax_mag, ax_ph


def time_plot(
    curves: Sequence[dict],
    *,
    ax: Any | None = None,
    title: str | None = None,
    ylabel: str = "Position (tracks)",
    xlabel: str = "Time (ms)",
    time_scale: float = 1e3,
    band: tuple[float, float] | None = None,
    band_label: str | None = None,
    step: bool = False,
    xlim: tuple[float, float] | None = None,
    ylim: tuple[float, float] | None = None,
    hlines: Sequence[tuple[float, str | None]] = (),
    vlines: Sequence[tuple[float, str | None]] = (),
):
    """Time responses: ``y`` against ``t * time_scale`` (seconds to ms by default).

    Parameters
    ----------
    curves
        Dicts with ``t`` (seconds), ``y`` (1-D), ``label``, optional style keys.
        Scale ``y`` yourself (for example metres to tracks) before passing it.
    ax
        Axis to draw on (a new pyplot figure if None).
    title, ylabel, xlabel
        Text.
    time_scale
        Factor from seconds to the unit of the x axis.
    band, band_label
        Optional horizontal band (lo, hi), shaded, e.g. the +/-5 % track criterion.
    step
        Draw as zero-order-hold staircases (``drawstyle="steps-post"``).
    xlim, ylim
        Axis limits (``xlim`` in the scaled time unit).
    hlines, vlines
        ``(value, label)`` pairs: thin dotted reference lines (a set point, a
        settling time); a label of None adds no legend entry.

    Returns
    -------
    matplotlib.axes.Axes

    Examples
    --------
    >>> t = np.linspace(0, 1e-2, 11)
    >>> fig, ax = new_figure()
    >>> ax = time_plot([{"t": t, "y": 1 - np.exp(-500 * t), "label": "y"}], ax=ax, hlines=[(1.0, "set point")])
    >>> bool(ax.get_xlim()[1] > 9.9), ax.get_xlabel()
    (True, 'Time (ms)')
    """
    ax = _axes(ax)
    if band is not None:
        ax.axhspan(band[0], band[1], color="0.88", alpha=0.7, label=band_label, linewidth=0, zorder=0)
    for i, c in enumerate(curves):
        st = _style(i, c.get("color"), c.get("linestyle"))
        ax.plot(np.asarray(c["t"], dtype=float) * time_scale, np.asarray(c["y"], dtype=float),
                label=c.get("label"), linewidth=c.get("linewidth", 1.2),
                drawstyle="steps-post" if step else "default", **st)
    for y, text in hlines:
        ax.axhline(y, color="0.45", linewidth=0.8, linestyle=":", label=text)
    for x, text in vlines:
        ax.axvline(x, color="0.45", linewidth=0.8, linestyle="-.", label=text)
    labelled = any(c.get("label") for c in curves) or band_label or any(t for _, t in (*hlines, *vlines))
    _finish(ax, xlabel=xlabel, ylabel=ylabel, title=title, legend=bool(labelled), xlim=xlim, ylim=ylim)
    return ax


def sliding_plot(
    t: Any,
    S: Any,
    phi: float,
    *,
    ax: Any | None = None,
    title: str | None = None,
    time_scale: float = 1e3,
    xlabel: str = "Time (ms)",
    ylabel: str = "Sliding function S",
    label: str | None = "S(k)",
    symlog: bool = False,
):
    """The sliding function against time with the boundary layer +/-phi shaded.

    Parameters
    ----------
    t, S
        Sample times (s) and the sliding function at them.
    phi
        Boundary-layer half-width.
    ax
        Axis to draw on (a new pyplot figure if None).
    title, xlabel, ylabel, label
        Text.
    time_scale
        Factor from seconds to the unit of the x axis.
    symlog
        Symmetric-log y axis (linear inside +/-phi), which shows both a large
        excursion and the motion inside the layer.

    Returns
    -------
    matplotlib.axes.Axes

    Examples
    --------
    >>> fig, ax = new_figure()
    >>> ax = sliding_plot([0, 1e-3, 2e-3], [2.0, 0.5, 0.1], 1.0, ax=ax)
    >>> [t.get_text() for t in ax.get_legend().get_texts()][0]
    'boundary layer $\\\\pm\\\\phi$ = $\\\\pm$1'
    """
    ax = _axes(ax)
    t = np.asarray(t, dtype=float) * time_scale
    S = np.asarray(S, dtype=float)
    ax.axhspan(-phi, phi, color="#ffd27f", alpha=0.5, linewidth=0,
               label=rf"boundary layer $\pm\phi$ = $\pm${num(phi)}")
    ax.axhline(phi, color="#b36b00", linewidth=0.8, linestyle="--")
    ax.axhline(-phi, color="#b36b00", linewidth=0.8, linestyle="--")
    ax.plot(t, S, color=COLORS[0], linewidth=1.1, label=label, drawstyle="steps-post")
    if symlog:
        ax.set_yscale("symlog", linthresh=phi)
    _finish(ax, xlabel=xlabel, ylabel=ylabel, title=title, legend=True)
    return ax


def phase_plane_plot(
    trajectories: Sequence[dict],
    *,
    m: float,
    ax: Any | None = None,
    phi: float | None = None,
    title: str | None = None,
    xlim: tuple[float, float] | None = None,
    ylim: tuple[float, float] | None = None,
    marks: Sequence[dict] = (),
):
    """Phase plane (position y on the abscissa, velocity ydot on the ordinate).

    Draws the sliding line S = m y + ydot = 0 and, if ``phi`` is given, the
    boundary-layer lines S = +/-phi (shaded between).

    Parameters
    ----------
    trajectories
        Dicts with ``y``, ``ydot`` (1-D), ``label``, optional style keys and
        ``marker`` (e.g. ``"."`` to show samples).
    m
        Slope of the sliding line.
    ax
        Axis to draw on (a new pyplot figure if None).
    phi
        Boundary-layer half-width, or None.
    title, xlim, ylim
        Title and axis limits.
    marks
        Dicts with ``y``, ``ydot``, ``text``: labelled points (e.g. "1", "2").

    Returns
    -------
    matplotlib.axes.Axes

    Examples
    --------
    >>> fig, ax = new_figure()
    >>> ax = phase_plane_plot([{"y": [1, 0.5, 0], "ydot": [0, -0.5, 0], "label": "run"}], m=1.0, ax=ax)
    >>> [t.get_text() for t in ax.get_legend().get_texts()]
    ['$S = 1\\\\,y + \\\\dot y = 0$', 'run']
    """
    ax = _axes(ax)
    ys = np.concatenate([np.asarray(tr["y"], dtype=float) for tr in trajectories])
    lo = min(ys.min(), -0.1) if xlim is None else xlim[0]
    hi = max(ys.max(), 0.1) if xlim is None else xlim[1]
    pad = 0.08 * (hi - lo)
    yy = np.linspace(lo - pad, hi + pad, 200)
    if phi is not None:
        ax.fill_between(yy, -m * yy - phi, -m * yy + phi, color="#ffd27f", alpha=0.5, linewidth=0,
                        label=rf"boundary layer $|S|\leq\phi$ = {num(phi)}")
        ax.plot(yy, -m * yy + phi, color="#b36b00", linestyle="--", linewidth=0.8)
        ax.plot(yy, -m * yy - phi, color="#b36b00", linestyle="--", linewidth=0.8)
    ax.plot(yy, -m * yy, color="0.25", linewidth=1.0, label=rf"$S = {num(m)}\,y + \dot y = 0$")
    for i, tr in enumerate(trajectories):
        st = _style(i, tr.get("color"), tr.get("linestyle"))
        ax.plot(np.asarray(tr["y"], dtype=float), np.asarray(tr["ydot"], dtype=float), label=tr.get("label"),
                linewidth=tr.get("linewidth", 1.3), marker=tr.get("marker"),
                markersize=tr.get("markersize", 2.5), **st)
    for mk in marks:
        ax.plot([mk["y"]], [mk["ydot"]], "ko", markersize=4)
        ax.annotate(mk["text"], (mk["y"], mk["ydot"]), textcoords="offset points", xytext=(5, 5), fontsize=9)
    ax.axhline(0.0, color="0.6", linewidth=0.6)
    ax.axvline(0.0, color="0.6", linewidth=0.6)
    _finish(ax, xlabel=r"position $y$", ylabel=r"velocity $\dot y$", title=title, legend=True,
            xlim=xlim if xlim is not None else (lo - pad, hi + pad), ylim=ylim)
    return ax
