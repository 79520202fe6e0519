"""Small shared helpers of :mod:`dvsc.lti` (JSON conversion, system input)."""

from __future__ import annotations

import dataclasses
from typing import Any

import numpy as np

from .._json import jsonable


class ToDictMixin:
    """``to_dict()`` for frozen result dataclasses."""

    def to_dict(self) -> dict[str, Any]:
        return {f.name: jsonable(getattr(self, f.name)) for f in dataclasses.fields(self)}  # type: ignore[arg-type]


def pole_map(ax: Any, poles: Any, *, discrete: bool, requested: Any | None = None, title: str = ""):
    """Draw ``poles`` (x) and optionally ``requested`` (o) in the complex plane.

    matplotlib is imported here, lazily (never at dvsc import time). Draws the
    unit circle for discrete-time poles and the imaginary axis otherwise.
    """
    if ax is None:
        import matplotlib.pyplot as plt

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
    return ax
