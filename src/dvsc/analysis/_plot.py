"""Matplotlib drawing for :mod:`dvsc.analysis` and the LTR studies.

Imported only from ``.plot()`` methods, never at package import, so that
nothing below :mod:`dvsc.report` imports matplotlib at import time. The
drawing is handed to :mod:`dvsc.report.plots` (the project's plotting
module, thesis styles) when it is importable; the small fallbacks below
keep ``.plot()`` working without it.
"""

from __future__ import annotations

from typing import Any, Sequence

import numpy as np


def _axes(ax: Any) -> Any:
    if ax is None:
        import matplotlib.pyplot as plt

        _, ax = plt.subplots(figsize=(7, 4.5))
    return ax


def _report():
    try:
        from ..report import plots
    except Exception:  # pragma: no cover - report layer missing or broken
        return None
    return plots if hasattr(plots, "sigma_plot") and hasattr(plots, "time_plot") else None


def sigma_plot(
    omega: np.ndarray,
    sv_db: np.ndarray,
    *,
    ax: Any = None,
    label: str | None = None,
    dt: float | None = None,
    nyquist: bool = True,
    **kwargs: Any,
) -> Any:
    """Singular values in dB against frequency (rad/s, log axis)."""
    rp = _report()
    if rp is not None:
        curve = {"omega": omega, "sv": np.asarray(sv_db), "label": label}
        if "ls" in kwargs:
            curve["linestyle"] = kwargs["ls"]
        if "lw" in kwargs:
            curve["linewidth"] = kwargs["lw"]
        wn = np.pi / dt if (dt is not None and nyquist and np.min(omega) <= np.pi / dt <= np.max(omega)) else None
        if ax is not None:  # keep colours cycling across successive calls on one axis
            curve.setdefault("color", f"C{len(ax.get_lines()) % 10}")
        return rp.sigma_plot([curve], ax=ax, nyquist=wn, db=True)
    ax = _axes(ax)
    sv_db = np.asarray(sv_db)
    if sv_db.ndim == 1:
        sv_db = sv_db[:, None]
    lines = ax.semilogx(omega, sv_db, **kwargs)
    if label is not None and lines:
        lines[0].set_label(label)
        for ln in lines[1:]:
            ln.set_color(lines[0].get_color())
    ax.set_xlabel("frequency (rad/s)")
    ax.set_ylabel("singular values (dB)")
    ax.grid(True, which="both", alpha=0.3)
    if dt is not None and nyquist:
        wn = np.pi / dt
        if omega.min() <= wn <= omega.max():
            ax.axvline(wn, color="0.5", lw=0.8, ls=":")
    ax.axhline(0.0, color="0.3", lw=0.6)
    if label is not None:
        ax.legend(loc="best", fontsize="small")
    return ax


def sigma_overlay(
    omega: np.ndarray,
    curves: Sequence[tuple[str, np.ndarray]],
    *,
    ax: Any = None,
    dt: float | None = None,
    title: str | None = None,
) -> Any:
    """Several sigma curves (label, sv_db) on one axis."""
    rp = _report()
    if rp is not None:
        cs = []
        for i, (label, db) in enumerate(curves):
            c = {"omega": omega, "sv": np.asarray(db), "label": label}
            if i == 0:
                c.update({"linestyle": "--", "linewidth": 2.0})
            cs.append(c)
        wn = np.pi / dt if (dt is not None and np.min(omega) <= np.pi / dt <= np.max(omega)) else None
        return rp.sigma_plot(cs, ax=ax, nyquist=wn, db=True, title=title)
    ax = _axes(ax)
    for i, (label, db) in enumerate(curves):
        style = {"ls": "--", "lw": 2.0} if i == 0 else {"lw": 1.0}
        sigma_plot(omega, db, ax=ax, label=label, dt=dt, nyquist=(i == 0), **style)
    if title:
        ax.set_title(title)
    return ax


def step_plot(
    t: np.ndarray,
    y: np.ndarray,
    *,
    ax: Any = None,
    label: str | None = None,
    ref: np.ndarray | None = None,
    discrete: bool = False,
) -> Any:
    """Outputs against time (one line per output), optional reference lines."""
    rp = _report()
    if rp is not None:
        yy = np.asarray(y)
        if yy.ndim == 1:
            yy = yy[:, None]
        offset = 0 if ax is None else len(ax.get_lines())
        cs = [
            {"t": t, "y": yy[:, i], "label": f"{label} y{i + 1}" if label else f"y{i + 1}", "color": f"C{(offset + i) % 10}"}
            for i in range(yy.shape[1])
        ]
        ax = rp.time_plot(cs, ax=ax, ylabel="output", xlabel="time (s)", time_scale=1.0, step=discrete)
        if ref is not None:
            for r in np.atleast_1d(ref):
                ax.axhline(float(r), color="0.5", lw=0.6, ls=":")
        return ax
    ax = _axes(ax)
    y = np.asarray(y)
    if y.ndim == 1:
        y = y[:, None]
    for i in range(y.shape[1]):
        lab = f"{label} y{i + 1}" if label else f"y{i + 1}"
        if discrete:
            ax.step(t, y[:, i], where="post", label=lab)
        else:
            ax.plot(t, y[:, i], label=lab)
    if ref is not None:
        for r in np.atleast_1d(ref):
            ax.axhline(float(r), color="0.5", lw=0.6, ls=":")
    ax.set_xlabel("time (s)")
    ax.set_ylabel("output")
    ax.grid(True, alpha=0.3)
    ax.legend(loc="best", fontsize="small")
    return ax
