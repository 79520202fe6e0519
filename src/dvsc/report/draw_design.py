"""Drawings of :mod:`dvsc.design` results: ``plot_<kind>(obj, ax=None, **options) -> Figure``.

Called through :mod:`dvsc._plotting` by the results' ``.plot()``. With
``ax=None`` each function makes its figure with pyplot (so ``plt.savefig``
sees it); with an axis it draws there and returns ``ax.figure``. matplotlib
is imported only when something is drawn.

=========================  ==================================================================
kind                       drawing
=========================  ==================================================================
``hyperplane_design``      closed-loop poles of the LQR hyperplane, ``alpha`` marked, unit circle
``placement_hyperplane``   eig(A_eq) against the requested poles, ``lambda`` marked
``qltr_design``            closed-loop poles of every ``rho``, ``alpha`` marked, unit circle
``dvsc_parameters``        the constraint region of eqs. 2.42-2.47 with the chosen point
``target_filter``          singular values of the target loop, crossover marked
``ltr_design``             singular values of the compensator loop ``G K``
=========================  ==================================================================
"""

from __future__ import annotations

from typing import Any

import numpy as np

from .._format import num
from ..errors import DesignError
from ..analysis.frequency import compensator_loop
from .primitives import COLORS, mark_frequency, sigma_plot

__all__ = [
    "plot_hyperplane_design",
    "plot_placement_hyperplane",
    "plot_qltr_design",
    "plot_dvsc_parameters",
    "plot_target_filter",
    "plot_ltr_design",
]

#: points of the unit circle and of default frequency grids
_CIRCLE_POINTS = 400
_GRID_POINTS = 400


def _figure(ax: Any, figsize: tuple[float, float]) -> tuple[Any, Any]:
    if ax is not None:
        return ax.figure, ax
    import matplotlib.pyplot as plt  # drawing only: never imported at dvsc import time

    fig, ax = plt.subplots(figsize=figsize)
    return fig, ax


def _z_plane(ax: Any, title: str) -> None:
    t = np.linspace(0.0, 2.0 * np.pi, _CIRCLE_POINTS)
    ax.plot(np.cos(t), np.sin(t), color="0.6", lw=0.8, label="unit circle")
    ax.axhline(0.0, color="0.85", lw=0.6)
    ax.axvline(0.0, color="0.85", lw=0.6)
    ax.set_aspect("equal")
    ax.set_xlabel("Re z")
    ax.set_ylabel("Im z")
    ax.set_title(title, fontsize=10)
    ax.grid(True, alpha=0.3)


def _mark(ax: Any, z: complex, label: str) -> None:
    ax.plot([np.real(z)], [np.imag(z)], "o", mfc="none", color="#cc0000", ms=12, mew=1.5, label=label)


def _poles(ax: Any, poles: Any, label: str, color: str = COLORS[0], marker: str = "x") -> None:
    p = np.asarray(poles, dtype=complex).ravel()
    ax.plot(p.real, p.imag, marker, color=color, ms=8, ls="none", label=label)


def plot_hyperplane_design(obj: Any, ax: Any = None, **options: Any) -> Any:
    """Closed-loop poles of a :class:`dvsc.design.HyperplaneDesign` in the z-plane, ``alpha`` marked.

    Parameters
    ----------
    obj : HyperplaneDesign
    ax : matplotlib Axes, optional
    **options
        ``title`` (str).

    Returns
    -------
    matplotlib.figure.Figure

    Raises
    ------
    AttributeError
        ``obj`` is not a hyperplane design.

    Examples
    --------
    >>> import matplotlib
    >>> matplotlib.use("Agg")
    >>> from dvsc.design import lqr_hyperplane
    >>> fig = plot_hyperplane_design(lqr_hyperplane([[0.5]], [[1.0]], [[1.0]], 0.3))
    >>> fig.axes[0].get_title()
    'LQR hyperplane (constrained), alpha = 0.3'
    """
    fig, ax = _figure(ax, (5.0, 5.0))
    _z_plane(ax, options.get("title", f"LQR hyperplane ({obj.method}), alpha = {num(obj.alpha)}"))
    _poles(ax, obj.closed_loop_poles, "closed-loop poles eig(A - B F)")
    _mark(ax, obj.alpha, f"alpha = {num(obj.alpha)}")
    ax.legend(loc="lower left", fontsize=8)
    return fig


def plot_placement_hyperplane(obj: Any, ax: Any = None, **options: Any) -> Any:
    """Requested poles against ``eig(A_eq)`` of a :class:`dvsc.design.PlacementHyperplane`, ``lambda`` marked.

    Parameters
    ----------
    obj : PlacementHyperplane
    ax : matplotlib Axes, optional
    **options
        ``title`` (str).

    Returns
    -------
    matplotlib.figure.Figure

    Raises
    ------
    AttributeError
        ``obj`` is not a placement design.

    Examples
    --------
    >>> import matplotlib
    >>> matplotlib.use("Agg")
    >>> from dvsc.design import placement_hyperplane
    >>> d = placement_hyperplane([[1.0, 0.1], [0.0, 1.0]], [[0.005], [0.1]], [0.5, 0.8], 0.8)
    >>> len(plot_placement_hyperplane(d).axes[0].lines) >= 4
    True
    """
    fig, ax = _figure(ax, (5.0, 5.0))
    _z_plane(ax, options.get("title", "sliding dynamics A_eq (eq. 2.37)"))
    _poles(ax, obj.requested_poles, "requested poles", color="0.3", marker="+")
    _poles(ax, obj.sliding_poles, "eig(A_eq)")
    _mark(ax, obj.lam, f"lambda = {num(obj.lam)}")
    ax.legend(loc="lower left", fontsize=8)
    return fig


def plot_qltr_design(obj: Any, ax: Any = None, **options: Any) -> Any:
    """Closed-loop poles of every ``rho`` of a :class:`dvsc.design.QLTRDesign`, ``alpha`` marked, unit circle.

    Parameters
    ----------
    obj : QLTRDesign
    ax : matplotlib Axes, optional
    **options
        ``title`` (str).

    Returns
    -------
    matplotlib.figure.Figure

    Raises
    ------
    AttributeError
        ``obj`` is not a qLTR family.

    Examples
    --------
    >>> import matplotlib
    >>> matplotlib.use("Agg")
    >>> from dvsc.design import qltr_hyperplanes
    >>> q = qltr_hyperplanes([[0.5]], [[1.0]], [[1.0]], [[0.1]], 0.3, [1.0, 10.0])
    >>> [t.get_text() for t in plot_qltr_design(q).axes[0].get_legend().get_texts()][1:3]
    ['rho = 1', 'rho = 10']
    """
    fig, ax = _figure(ax, (5.2, 5.0))
    _z_plane(ax, options.get("title", f"qLTR hyperplanes (Qd = rho C'C), alpha = {num(obj.alpha)}"))
    markers = ("x", "+", "1", "2", "3", "4")
    for i, (rho, d) in enumerate(zip(obj.rhos, obj.designs)):
        _poles(ax, d.closed_loop_poles, f"rho = {num(rho)}", color=COLORS[i % len(COLORS)],
               marker=markers[i % len(markers)])
    _mark(ax, obj.alpha, f"alpha = {num(obj.alpha)}")
    ax.legend(loc="lower left", fontsize=8)
    return fig


def plot_dvsc_parameters(obj: Any, ax: Any = None, **options: Any) -> Any:
    """The constraint region of eqs. (2.42)-(2.47) with the chosen point of a :class:`dvsc.design.DvscParameters`.

    With ``dt`` and ``phi`` fixed the solutions are one curve in ``alpha``:
    ``K/phi = 1 - alpha``, ``gamma/phi = 1 + alpha``,
    ``epsilon dt/phi = -alpha``; ``gamma > 0`` (2.45) and ``epsilon > 0``
    (2.46) leave ``-1 < alpha < 0`` (shaded), inside (2.47).

    Parameters
    ----------
    obj : DvscParameters
    ax : matplotlib Axes, optional
    **options
        ``title`` (str).

    Returns
    -------
    matplotlib.figure.Figure

    Raises
    ------
    AttributeError
        ``obj`` is not a parameter set.

    Examples
    --------
    >>> import matplotlib
    >>> matplotlib.use("Agg")
    >>> from dvsc.design import solve_constraints
    >>> fig = plot_dvsc_parameters(solve_constraints(alpha=-0.92, dt=40e-6, phi=40e-6))
    >>> fig.axes[0].get_xlabel()
    'alpha = 1 - K/phi'
    """
    fig, ax = _figure(ax, (6.4, 4.4))
    a = np.linspace(-1.0, 1.0, _CIRCLE_POINTS)
    curves = (("K/phi = 1 - alpha", 1 - a, obj.K / obj.phi), ("gamma/phi = 1 + alpha", 1 + a, obj.gamma / obj.phi),
              ("epsilon dt/phi = -alpha", -a, obj.epsilon * obj.dt / obj.phi))
    ax.axvspan(-1.0, 0.0, color="#d8ecd8", label="admissible: gamma > 0, epsilon > 0")
    ax.axhline(0.0, color="0.5", lw=0.8)
    for i, (label, y, y0) in enumerate(curves):
        ax.plot(a, y, color=COLORS[i], lw=1.4, label=label)
        ax.plot([obj.alpha], [y0], "o", color=COLORS[i], ms=7)
    ax.axvline(obj.alpha, color="#cc0000", ls="--", lw=1.0,
               label=f"chosen: alpha = {num(obj.alpha)}, phi = {num(obj.phi)}, dt = {num(obj.dt)}")
    ax.set_xlim(-1.0, 1.0)
    ax.set_xlabel("alpha = 1 - K/phi")
    ax.set_ylabel("value / phi")
    ax.set_title(options.get("title", f"DVSC constraints (eqs. 2.42-2.47); given {', '.join(obj.given)}"),
                 fontsize=10)
    ax.grid(True, alpha=0.3)
    ax.legend(loc="upper right", fontsize=7)
    return fig


def _omega(dt: float | None, omega: Any) -> np.ndarray:
    if omega is not None:
        return np.asarray(omega, dtype=float)
    hi = 0.999 * np.pi / dt if dt else 1e5
    return np.logspace(-3, np.log10(hi), _GRID_POINTS)


def plot_target_filter(obj: Any, ax: Any = None, **options: Any) -> Any:
    """Singular values of the target loop ``C (zI - A)^-1 H`` of a :class:`dvsc.design.TargetFilter`.

    Parameters
    ----------
    obj : TargetFilter
    ax : matplotlib Axes, optional
    **options
        ``omega`` (rad/s grid; default 1e-3 rad/s to Nyquist or 1e5), ``title``.

    Returns
    -------
    matplotlib.figure.Figure

    Raises
    ------
    AttributeError
        ``obj`` is not a target filter.

    Examples
    --------
    >>> import matplotlib
    >>> matplotlib.use("Agg")
    >>> from dvsc.design import dlqe_target_filter
    >>> tf = dlqe_target_filter([[1.0]], [[1.0]], [[1.0]], [[0.05]], [[1.0]], 1.0, ts=1e-3)
    >>> fig = plot_target_filter(tf, omega=np.logspace(-1, 3, 50))
    >>> fig.axes[0].get_ylabel()
    'Singular Values (dB)'
    """
    fig, ax = _figure(ax, (7.0, 4.5))
    w = _omega(obj.dt, options.get("omega"))
    sigma_plot([{"omega": w, "sv": obj.sigma(w), "label": f"target loop ({obj.method})", "color": "k"}], ax=ax,
               title=options.get("title", "target filter loop C Phi H"), nyquist=np.pi / obj.dt if obj.dt else None)
    try:
        wc = obj.crossover(w)
    except DesignError:  # no crossing on this grid: nothing to mark
        return fig
    mark_frequency(ax, wc, f"crossover {num(wc)} rad/s")
    return fig


def plot_ltr_design(obj: Any, ax: Any = None, **options: Any) -> Any:
    """Singular values of the compensator loop ``G K`` of a :class:`dvsc.design.LTRDesign` (loop broken at the output).

    Parameters
    ----------
    obj : LTRDesign
    ax : matplotlib Axes, optional
    **options
        ``omega`` (rad/s grid), ``title``.

    Returns
    -------
    matplotlib.figure.Figure

    Raises
    ------
    AttributeError
        ``obj`` is not an LTR design.

    Examples
    --------
    >>> import matplotlib
    >>> matplotlib.use("Agg")
    >>> from dvsc.design import lqg_ltr
    >>> d = lqg_ltr([[-1.0]], [[1.0]], [[1.0]], [[2.0]], [1e-2])[0]
    >>> fig = plot_ltr_design(d, omega=np.logspace(-2, 3, 50))
    >>> fig.axes[0].get_title()
    'compensator loop G K, rho = 0.01'
    """
    fig, ax = _figure(ax, (7.0, 4.5))
    w = _omega(obj.dt, options.get("omega"))
    lr = compensator_loop(obj.A, obj.B, obj.C, obj.F, obj.H, w, dt=obj.dt)
    sigma_plot([{"omega": w, "sv": lr.sigma_loop, "label": f"G K, rho = {num(obj.rho)}"}], ax=ax,
               title=options.get("title", f"compensator loop G K, rho = {num(obj.rho)}"),
               nyquist=np.pi / obj.dt if obj.dt else None)
    return fig
