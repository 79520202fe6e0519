"""Building blocks shared by the per-example reproduction modules.

* :class:`Claim` - one statement of the thesis beside what we computed, with
  a verdict (``"agrees"`` / ``"differs"``), the criterion used and, where it
  differs, the reason. :func:`claim` builds one from a measured value and a
  predicate, so a verdict is always the result of a comparison, never typed in.
* :class:`FigureSpec` - a numbered thesis figure and the function that draws it.
* :class:`ExampleReport` - everything one example produces: results (a
  JSON-ready dict), claims, figures, seeds.
* :func:`jsonable` - numbers, arrays, complex values and result dataclasses
  to JSON: complex as ``[re, im]``, matrices as lists of rows, non-finite
  floats as the strings ``"inf"``, ``"-inf"``, ``"nan"``.
* :class:`Progress` - the small protocol the command-line progress display
  implements (a no-op by default).
"""

from __future__ import annotations

from collections.abc import Callable, Iterator, Mapping
from contextlib import contextmanager
from dataclasses import dataclass, field
from typing import Any, Literal, Protocol

import numpy as np

from .._json import jsonable

__all__ = [
    "Claim",
    "FigureSpec",
    "ExampleReport",
    "claim",
    "jsonable",
    "Progress",
    "NullProgress",
]

Verdict = Literal["agrees", "differs"]


@dataclass(frozen=True)
class Claim:
    """A thesis claim beside the computed value.

    Attributes
    ----------
    id
        Stable key, e.g. ``"chapter5.target_crossover"``.
    text
        The claim in words, with the thesis section or figure.
    thesis
        The thesis's value or statement (text).
    measured
        What we computed, formatted for the report (text).
    value
        The computed number(s) behind ``measured`` (JSON-ready).
    verdict
        ``"agrees"`` if ``value`` meets ``criterion``, else ``"differs"``.
    criterion
        The test applied (e.g. ``"within 20 % of 1000 rad/s"``).
    reason
        For ``"differs"``: why our computation does not support the claim.
        For ``"agrees"``: an optional note.
    """

    id: str
    text: str
    thesis: str
    measured: str
    value: Any
    verdict: Verdict
    criterion: str
    reason: str = ""

    def to_dict(self) -> dict:
        return {
            "id": self.id,
            "claim": self.text,
            "thesis": self.thesis,
            "measured": self.measured,
            "value": jsonable(self.value),
            "verdict": self.verdict,
            "criterion": self.criterion,
            "reason": self.reason,
        }


def claim(
    id: str,
    text: str,
    *,
    thesis: str,
    value: Any,
    holds: bool,
    criterion: str,
    measured: str | None = None,
    reason_if_differs: str = "",
    note: str = "",
) -> Claim:
    """Make a :class:`Claim` whose verdict is ``holds`` evaluated by the caller.

    ``holds`` must be the outcome of comparing ``value`` against
    ``criterion``; ``reason_if_differs`` is reported only when it is False
    (and must then be given).
    """
    ok = bool(holds)
    if not ok and not reason_if_differs:
        raise ValueError(f"claim {id!r} differs but no reason was given")
    if measured is None:
        measured = _fmt(value)
    return Claim(
        id=id,
        text=text,
        thesis=thesis,
        measured=measured,
        value=value,
        verdict="agrees" if ok else "differs",
        criterion=criterion,
        reason=note if ok else reason_if_differs,
    )


def _fmt(v: Any) -> str:
    if isinstance(v, (bool, np.bool_)):
        return "yes" if v else "no"
    if isinstance(v, (int, np.integer)):
        return str(int(v))
    if isinstance(v, (float, np.floating)):
        return f"{float(v):.4g}"
    if isinstance(v, Mapping):
        return ", ".join(f"{k}: {_fmt(x)}" for k, x in v.items())
    if isinstance(v, (list, tuple, np.ndarray)):
        return "[" + ", ".join(_fmt(x) for x in np.asarray(v, dtype=object).ravel()) + "]"
    return str(v)


@dataclass(frozen=True)
class FigureSpec:
    """A numbered thesis figure.

    ``draw(fig_factory)`` must return a matplotlib Figure; ``fig_factory`` is
    :func:`dvsc.report.plots.new_figure`. ``notes`` says what the PNG shows
    and any choice we made that the thesis leaves open.
    """

    number: str
    title: str
    draw: Callable[[], Any]
    notes: str = ""

    @property
    def filename(self) -> str:
        return f"figure-{self.number}.png"


@dataclass(frozen=True)
class ExampleReport:
    """Everything one thesis example produces (before it is written to disk)."""

    key: str
    title: str
    summary: str
    results: dict
    claims: tuple[Claim, ...]
    figures: tuple[FigureSpec, ...]
    seeds: dict = field(default_factory=dict)
    study: Any = None  # the study result object the numbers came from

    def to_dict(self) -> dict:
        """The ``results.json`` document (see README, "reproduce")."""
        from .. import __version__

        return {
            "schema": 1,
            "example": self.key,
            "title": self.title,
            "dvsc_version": __version__,
            "seeds": jsonable(self.seeds),
            "figures": [{"number": f.number, "file": f.filename, "title": f.title, "notes": f.notes}
                        for f in self.figures],
            "claims": [c.to_dict() for c in self.claims],
            "results": jsonable(self.results),
        }


class Progress(Protocol):
    """What a reproduction module reports while it runs."""

    def step(self, text: str) -> Any:  # a context manager around one step
        ...


class NullProgress:
    """Progress that shows nothing."""

    @contextmanager
    def step(self, text: str) -> Iterator[None]:
        yield
