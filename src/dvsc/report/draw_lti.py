"""Drawings of :mod:`dvsc.lti` results: ``plot_<kind>(obj, ax=None, **options) -> Figure``.

Called through :mod:`dvsc._plotting` by the results' ``.plot()``. With
``ax=None`` each function makes its figure with pyplot (so ``plt.savefig``
sees it); with an axis it draws there and returns ``ax.figure``.
"""

from __future__ import annotations

__all__: list[str] = []
