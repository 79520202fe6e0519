"""Thesis-style figures, drawn with matplotlib (imported lazily).

Every drawing function takes plain arrays and an optional matplotlib
``Axes``; without one it makes a new figure. Figures meant for files are made
with :func:`new_figure`, which builds a :class:`matplotlib.figure.Figure` on
the non-interactive Agg canvas (no pyplot, no display, safe in threads and
on machines without a screen). Nothing here imports dvsc, so any result's
``.plot(ax=None)`` may call it.

The conventions follow the thesis's MATLAB figures:

* singular values (``sigma``/``dsigma``) in dB against frequency in rad/s on
  a log axis, discrete loops drawn up to the Nyquist frequency pi/ts;
* Bode diagrams as magnitude (dB) over phase (degrees) against rad/s;
* disk-drive positions in tracks against time in milliseconds;
* the sliding function with its boundary layer +/-phi shaded;
* double-integrator phase planes with position on the abscissa and velocity
  on the ordinate, the sliding line S = m y + ydot = 0 drawn through the origin.
"""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path
from typing import Any, Literal

import numpy as np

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


def _axes(ax: Any | None, *, nrows: int = 1, figsize: tuple[float, float] = (7.0, 4.5)):
    if ax is not None:
        return ax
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
    """A figure on the Agg canvas and its axes (a single Axes when 1x1).

    Returns
    -------
    (fig, axes)
        ``axes`` is one ``Axes`` for a 1x1 grid, else a numpy array of them.
    """
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure

    fig = Figure(figsize=figsize, layout="constrained")
    FigureCanvasAgg(fig)
    axes = fig.subplots(nrows, ncols, sharex=sharex, squeeze=True)
    if title:
        fig.suptitle(title, fontsize=11)
    return fig, axes


def save_figure(fig, path: str | Path, *, dpi: int = 110) -> Path:
    """Write ``fig`` as PNG to ``path`` (metadata stripped so re-runs are byte-identical)."""
    path = Path(path)
    fig.savefig(path, dpi=dpi, format="png", metadata={"Software": None})
    return path


def to_db(x: Any) -> np.ndarray:
    """20 log10 |x|, with zeros mapped to -inf-free floor (-400 dB)."""
    mag = np.abs(np.asarray(x))
    with np.errstate(divide="ignore"):
        return np.maximum(20.0 * np.log10(mag), -400.0)


def _style(i: int, color: str | None, linestyle: str | None) -> dict:
    return {
        "color": color or COLORS[i % len(COLORS)],
        "linestyle": linestyle or STYLES[(i // len(COLORS)) % len(STYLES)],
    }


def sigma_plot(
    curves: Sequence[dict],
    *,
    ax: Any | None = None,
    title: str | None = None,
    nyquist: float | None = None,
    ylim: tuple[float, float] | None = None,
    db: bool = False,
    legend_loc: str = "best",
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
    nyquist
        If given (discrete loops), a dotted vertical line at pi/ts.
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
            ax.semilogx(
                omega,
                val[:, j],
                label=c.get("label") if j == 0 else None,
                linewidth=c.get("linewidth", 1.3),
                **st,
            )
    if nyquist is not None:
        ax.axvline(nyquist, color="0.4", linestyle=":", linewidth=1.0, label=f"Nyquist {nyquist:.3g} rad/s")
    ax.axhline(0.0, color="0.6", linewidth=0.7)
    ax.set_xlabel("Frequency (rad/sec)")
    ax.set_ylabel("Singular Values (dB)")
    if ylim is not None:
        ax.set_ylim(*ylim)
    if title:
        ax.set_title(title, fontsize=10)
    ax.grid(True, which="both", linewidth=0.4, alpha=0.6)
    if any(c.get("label") for c in curves):
        ax.legend(fontsize=8, loc=legend_loc)
    return ax


def mark_frequency(ax, omega: float, label: str, *, color: str = "0.3") -> None:
    """A labelled vertical marker (for example a crossover frequency)."""
    ax.axvline(omega, color=color, linestyle="--", linewidth=0.8)
    ax.annotate(
        label,
        xy=(omega, 0.02),
        xycoords=("data", "axes fraction"),
        rotation=90,
        fontsize=7,
        color=color,
        ha="right",
        va="bottom",
    )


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
        Two axes (magnitude, phase); made with :func:`new_figure` if None.
    unwrap
        Unwrap the phase and shift it by a multiple of 360 degrees so that it
        starts in (-270, 90] degrees (MATLAB's convention: a double integrator
        starts at -180).
    xunit
        Frequency axis unit; ``"Hz"`` divides omega by 2 pi.
    """
    if axes is None:
        _, axes = new_figure(2, 1, sharex=True, figsize=(7.0, 6.0))
    ax_mag, ax_ph = axes[0], axes[1]
    scale = 1.0 / (2 * np.pi) if xunit == "Hz" else 1.0
    for i, c in enumerate(curves):
        omega = np.asarray(c["omega"], dtype=float) * scale
        h = np.asarray(c["response"], dtype=complex)
        st = _style(i, c.get("color"), c.get("linestyle"))
        ph = np.angle(h)
        if unwrap:
            ph = np.unwrap(ph)
            # MATLAB-like branch: start the curve in (-270, 90] degrees, so that
            # e.g. a double integrator starts at -180, not +180.
            k = np.ceil((np.degrees(ph[0]) - 90.0) / 360.0)
            ph = ph - 2 * np.pi * k
        ax_mag.semilogx(omega, to_db(h), label=c.get("label"), linewidth=1.3, **st)
        ax_ph.semilogx(omega, np.degrees(ph), linewidth=1.3, **st)
    ax_mag.set_ylabel("Magnitude (dB)")
    ax_ph.set_ylabel("Phase (deg)")
    ax_ph.set_xlabel("Frequency (Hz)" if xunit == "Hz" else "Frequency (rad/sec)")
    for a in (ax_mag, ax_ph):
        a.grid(True, which="both", linewidth=0.4, alpha=0.6)
    if title:
        ax_mag.set_title(title, fontsize=10)
    if any(c.get("label") for c in curves):
        ax_mag.legend(fontsize=8, loc="best")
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
):
    """Time responses: ``y`` against ``t * time_scale`` (seconds to ms by default).

    Parameters
    ----------
    curves
        Dicts with ``t`` (seconds), ``y`` (1-D), ``label``, optional style keys.
        Scale ``y`` yourself (for example metres to tracks) before passing it.
    band
        Optional horizontal band (lo, hi), shaded, e.g. the +/-5 % track criterion.
    step
        Draw as zero-order-hold staircases (``drawstyle="steps-post"``).
    """
    ax = _axes(ax)
    if band is not None:
        ax.axhspan(band[0], band[1], color="0.85", alpha=0.6, label=band_label, linewidth=0)
    for i, c in enumerate(curves):
        st = _style(i, c.get("color"), c.get("linestyle"))
        ax.plot(
            np.asarray(c["t"], dtype=float) * time_scale,
            np.asarray(c["y"], dtype=float),
            label=c.get("label"),
            linewidth=c.get("linewidth", 1.2),
            drawstyle="steps-post" if step else "default",
            **st,
        )
    ax.set_xlabel(xlabel)
    ax.set_ylabel(ylabel)
    if title:
        ax.set_title(title, fontsize=10)
    ax.grid(True, linewidth=0.4, alpha=0.6)
    if any(c.get("label") for c in curves) or band_label:
        ax.legend(fontsize=8, loc="best")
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

    ``symlog=True`` uses a symmetric-log y axis (linear inside +/-phi), which
    shows both a large excursion and the motion inside the layer.
    """
    ax = _axes(ax)
    t = np.asarray(t, dtype=float) * time_scale
    S = np.asarray(S, dtype=float)
    ax.axhspan(-phi, phi, color="#ffd27f", alpha=0.5, linewidth=0, label=rf"boundary layer $\pm\phi$ = $\pm${phi:.3g}")
    ax.axhline(phi, color="#b36b00", linewidth=0.8, linestyle="--")
    ax.axhline(-phi, color="#b36b00", linewidth=0.8, linestyle="--")
    ax.plot(t, S, color=COLORS[0], linewidth=1.1, label=label, drawstyle="steps-post")
    if symlog:
        ax.set_yscale("symlog", linthresh=phi)
    ax.set_xlabel(xlabel)
    ax.set_ylabel(ylabel)
    if title:
        ax.set_title(title, fontsize=10)
    ax.grid(True, linewidth=0.4, alpha=0.6)
    ax.legend(fontsize=8, loc="best")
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
    marks
        Dicts with ``y``, ``ydot``, ``text``: labelled points (e.g. "1", "2").
    """
    ax = _axes(ax)
    ys = np.concatenate([np.asarray(tr["y"], dtype=float) for tr in trajectories])
    lo = min(ys.min(), -0.1) if xlim is None else xlim[0]
    hi = max(ys.max(), 0.1) if xlim is None else xlim[1]
    pad = 0.08 * (hi - lo)
    yy = np.linspace(lo - pad, hi + pad, 200)
    if phi is not None:
        ax.fill_between(yy, -m * yy - phi, -m * yy + phi, color="#ffd27f", alpha=0.5, linewidth=0,
                        label=rf"boundary layer $|S|\leq\phi$ = {phi:.3g}")
        ax.plot(yy, -m * yy + phi, color="#b36b00", linestyle="--", linewidth=0.8)
        ax.plot(yy, -m * yy - phi, color="#b36b00", linestyle="--", linewidth=0.8)
    ax.plot(yy, -m * yy, color="0.25", linewidth=1.0, label=rf"$S = {m:g}\,y + \dot y = 0$")
    for i, tr in enumerate(trajectories):
        st = _style(i, tr.get("color"), tr.get("linestyle"))
        ax.plot(
            np.asarray(tr["y"], dtype=float),
            np.asarray(tr["ydot"], dtype=float),
            label=tr.get("label"),
            linewidth=tr.get("linewidth", 1.3),
            marker=tr.get("marker"),
            markersize=tr.get("markersize", 2.5),
            **st,
        )
    for mk in marks:
        ax.plot([mk["y"]], [mk["ydot"]], "ko", markersize=4)
        ax.annotate(mk["text"], (mk["y"], mk["ydot"]), textcoords="offset points", xytext=(5, 5), fontsize=9)
    ax.axhline(0.0, color="0.6", linewidth=0.6)
    ax.axvline(0.0, color="0.6", linewidth=0.6)
    ax.set_xlabel(r"position $y$")
    ax.set_ylabel(r"velocity $\dot y$")
    if xlim is not None:
        ax.set_xlim(*xlim)
    else:
        ax.set_xlim(lo - pad, hi + pad)
    if ylim is not None:
        ax.set_ylim(*ylim)
    if title:
        ax.set_title(title, fontsize=10)
    ax.grid(True, linewidth=0.4, alpha=0.6)
    ax.legend(fontsize=8, loc="best")
    return ax
