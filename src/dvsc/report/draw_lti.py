"""Drawings of :mod:`dvsc.lti` results: ``plot_<kind>(obj, ax=None, **options) -> Figure``.

Called through :mod:`dvsc._plotting` by the results' ``.plot()``. With
``ax=None`` each function makes its figure with pyplot (so ``plt.savefig``
sees it); with an axis it draws there and returns ``ax.figure``. matplotlib
is imported only when something is drawn.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from .._format import num

__all__ = ["plot_lti_riccati", "plot_lti_lqr", "plot_lti_kalman", "plot_lti_placement"]


def _pole_map(ax: Any, poles: Any, *, discrete: bool, requested: Any | None = None, title: str = "") -> Any:
    """Draw ``poles`` (x) and optionally ``requested`` (o) in the complex plane; return the figure.

    The unit circle is drawn for discrete-time poles, the imaginary axis otherwise.

    Parameters
    ----------
    ax : matplotlib Axes or None
        Where to draw; ``None`` makes a new pyplot figure.
    poles : array_like
        Achieved (or closed-loop) poles.
    discrete : bool
        Discrete-time (unit circle) or continuous (imaginary axis).
    requested : array_like, optional
        Requested poles, drawn as circles.
    title : str
        Axes title.

    Returns
    -------
    matplotlib.figure.Figure

    Raises
    ------
    ValueError
        From matplotlib, for poles that are not numbers.

    Examples
    --------
    >>> import matplotlib
    >>> matplotlib.use("Agg")
    >>> fig = _pole_map(None, [0.5 + 0.1j, 0.5 - 0.1j], discrete=True)
    >>> len(fig.axes)
    1
    """
    if ax is None:
        import matplotlib.pyplot as plt  # drawing only: never imported at dvsc import time

        _, ax = plt.subplots(figsize=(5.0, 5.0))
    p = np.asarray(poles, dtype=complex).ravel()
    if discrete:
        th = np.linspace(0, 2 * np.pi, 400)
        ax.plot(np.cos(th), np.sin(th), color="0.6", lw=0.8)
        ax.set_aspect("equal", adjustable="datalim")
    else:
        ax.axvline(0.0, color="0.6", lw=0.8)
    if requested is not None:
        r = np.asarray(requested, dtype=complex).ravel()
        ax.plot(r.real, r.imag, "o", mfc="none", mec="#cc0000", ms=9, label="requested")
    ax.plot(p.real, p.imag, "x", color="#0000cc", ms=8, label="achieved" if requested is not None else "poles")
    ax.set_xlabel("Re")
    ax.set_ylabel("Im")
    if title:
        ax.set_title(title)
    ax.legend(loc="best", fontsize=8)
    return ax.figure


def plot_lti_riccati(obj: Any, ax: Any = None, **options: Any) -> Any:
    """Closed-loop poles of a :class:`dvsc.lti.RiccatiSolution` (residual and condition in the title).

    Parameters
    ----------
    obj : RiccatiSolution
    ax : matplotlib Axes, optional
    **options
        ``title`` overrides the title.

    Returns
    -------
    matplotlib.figure.Figure

    Raises
    ------
    AttributeError
        ``obj`` is not a Riccati solution.

    Examples
    --------
    >>> import matplotlib
    >>> matplotlib.use("Agg")
    >>> from dvsc.lti import dare
    >>> fig = plot_lti_riccati(dare([[1.1]], [[1.0]], [[1.0]], [[1.0]]))
    >>> fig.axes[0].get_title().startswith("DARE")
    True
    """
    kind = "DARE" if obj.discrete else "CARE"
    title = options.get("title") or (
        f"{kind} closed-loop poles, residual {num(obj.residual)}, condition {num(obj.condition)}"
    )
    return _pole_map(ax, obj.poles, discrete=obj.discrete, title=title)


def plot_lti_lqr(obj: Any, ax: Any = None, **options: Any) -> Any:
    """Closed-loop poles of a :class:`dvsc.lti.LQRResult` (unit circle for discrete designs).

    Parameters
    ----------
    obj : LQRResult
    ax : matplotlib Axes, optional
    **options
        ``title`` overrides the title.

    Returns
    -------
    matplotlib.figure.Figure

    Raises
    ------
    AttributeError
        ``obj`` is not an LQR result.

    Examples
    --------
    >>> import matplotlib
    >>> matplotlib.use("Agg")
    >>> from dvsc.lti import dlqr
    >>> fig = dlqr([[1.1]], [[1.0]], [[1.0]], [[1.0]]).plot()
    >>> fig.axes[0].get_title().startswith("dlqr")
    True
    """
    kind = "dlqr" if obj.discrete else "lqr"
    title = options.get("title") or f"{kind} poles, residual {num(obj.residual)}"
    return _pole_map(ax, obj.poles, discrete=obj.discrete, title=title)


def plot_lti_kalman(obj: Any, ax: Any = None, **options: Any) -> Any:
    """Estimator poles of a :class:`dvsc.lti.KalmanResult` / :class:`dvsc.lti.DiscreteKalmanResult`.

    Parameters
    ----------
    obj : KalmanResult or DiscreteKalmanResult
    ax : matplotlib Axes, optional
    **options
        ``title`` overrides the title.

    Returns
    -------
    matplotlib.figure.Figure

    Raises
    ------
    AttributeError
        ``obj`` is not a Kalman result.

    Examples
    --------
    >>> import matplotlib
    >>> matplotlib.use("Agg")
    >>> from dvsc.lti import dlqe
    >>> fig = dlqe([[0.5]], [[1.0]], [[1.0]], [[1.0]], [[1.0]]).plot()
    >>> fig.axes[0].get_title()
    'dlqe estimator poles'
    """
    name = "dlqe" if obj.discrete else "lqe"
    return _pole_map(ax, obj.poles, discrete=obj.discrete, title=options.get("title") or f"{name} estimator poles")


def plot_lti_placement(obj: Any, ax: Any = None, **options: Any) -> Any:
    """Requested (o) and achieved (x) poles of a :class:`dvsc.lti.PlacementResult`.

    Parameters
    ----------
    obj : PlacementResult
    ax : matplotlib Axes, optional
    **options
        ``discrete`` (default True: draw the unit circle), ``title``.

    Returns
    -------
    matplotlib.figure.Figure

    Raises
    ------
    AttributeError
        ``obj`` is not a placement result.

    Examples
    --------
    >>> import matplotlib
    >>> matplotlib.use("Agg")
    >>> from dvsc.lti import place
    >>> fig = place([[1.0, 0.1], [0.0, 1.0]], [[0.0], [0.1]], [0.5, 0.6]).plot()
    >>> fig.axes[0].get_legend() is not None
    True
    """
    title = options.get("title") or f"placement, max rel. error {num(obj.max_rel_error)}"
    return _pole_map(
        ax, obj.achieved, discrete=bool(options.get("discrete", True)), requested=obj.requested, title=title
    )
