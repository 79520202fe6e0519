"""The one claim system of the thesis examples, and what an example produces.

* :class:`Claim` - one statement of the thesis beside what we computed, with
  a verdict (``"agrees"`` / ``"differs"``), the criterion used and, where it
  differs, the reason. :func:`claim` builds one from a measured value and the
  outcome of comparing it with the criterion, so a verdict is always the
  result of a comparison, never typed in.
* :class:`ThesisFigure` - a numbered thesis figure: its specification as data
  (:class:`dvsc.report.figures.FigureSpec`), drawn by the report layer.
* :class:`ExampleReport` - everything one example produces before it is
  written: results (JSON-ready), claims, figures, seeds. ``.plot(figure=...)``
  draws one of its figures.
* :class:`Progress` / :class:`NullProgress` - what an example reports while it runs.
"""

from __future__ import annotations

from collections.abc import Iterator, Mapping
from contextlib import contextmanager
from dataclasses import dataclass, field
from typing import Any, ClassVar, Literal, Protocol, runtime_checkable

import numpy as np

from .. import __version__
from .._format import num, yesno
from .._json import jsonable
from .._result import Result
from ..errors import InputError
from ..report.figures import FigureSpec

__all__ = ["Claim", "claim", "ThesisFigure", "ExampleReport", "Progress", "NullProgress", "SCHEMA"]

#: Version of the ``results.json`` layout (README, "reproduce").
SCHEMA = 1

Verdict = Literal["agrees", "differs"]


@dataclass(frozen=True, repr=False)
class Claim(Result):
    """A thesis claim beside the computed value.

    Parameters
    ----------
    id
        Stable key, e.g. ``"chapter5.target_crossover"``.
    text
        The claim in words, with the thesis section or figure.
    thesis
        The thesis's value or statement (text).
    measured
        What we computed, formatted for people (text).
    value
        The computed number(s) behind ``measured`` (JSON-ready).
    verdict
        ``"agrees"`` if ``value`` meets ``criterion``, else ``"differs"``.
    criterion
        The test applied (e.g. ``"within 30 % of 1000 rad/s"``).
    reason
        For ``"differs"``: why our computation does not support the claim;
        for ``"agrees"``: an optional note.

    Examples
    --------
    >>> c = claim("demo.x", "x is small", thesis="< 1", value=0.5, holds=0.5 < 1, criterion="x < 1")
    >>> c.verdict, c.to_dict()["claim"]
    ('agrees', 'x is small')
    """

    id: str
    text: str
    thesis: str
    measured: str
    value: Any
    verdict: Verdict
    criterion: str
    reason: str = ""

    def to_dict(self) -> dict[str, Any]:
        """The claim as it appears in ``results.json`` (``claim`` holds the text)."""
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
    """Make a :class:`Claim` whose verdict is the caller's comparison ``holds``.

    Parameters
    ----------
    id, text, thesis, criterion
        See :class:`Claim`.
    value
        The measured number(s).
    holds
        Outcome of comparing ``value`` with ``criterion``.
    measured
        Text for people; by default ``value`` formatted by :mod:`dvsc._format`.
    reason_if_differs
        Why the claim is not supported; required when ``holds`` is False.
    note
        Shown in the reason column when the claim agrees.

    Returns
    -------
    Claim

    Raises
    ------
    InputError
        If the claim differs and no reason is given.

    Examples
    --------
    >>> claim("d.y", "y equals 1", thesis="1", value=2.0, holds=False, criterion="== 1",
    ...       reason_if_differs="y is 2 here").reason
    'y is 2 here'
    >>> claim("d.z", "z", thesis="1", value=True, holds=True, criterion="c").measured
    'yes'
    """
    ok = bool(holds)
    if not ok and not reason_if_differs:
        raise InputError(f"claim {id!r} differs but no reason was given")
    return Claim(id=id, text=text, thesis=thesis, measured=_fmt(value) if measured is None else measured,
                 value=value, verdict="agrees" if ok else "differs", criterion=criterion,
                 reason=note if ok else reason_if_differs)


def _fmt(v: Any) -> str:
    if isinstance(v, (bool, np.bool_)):
        return yesno(v)
    if isinstance(v, (int, np.integer)):
        return str(int(v))
    if isinstance(v, (float, np.floating)):
        return num(v)
    if isinstance(v, Mapping):
        return ", ".join(f"{k}: {_fmt(x)}" for k, x in v.items())
    if isinstance(v, (list, tuple, np.ndarray)):
        return "[" + ", ".join(_fmt(x) for x in np.asarray(v, dtype=object).ravel()) + "]"
    return str(v)


@dataclass(frozen=True)
class ThesisFigure:
    """A numbered thesis figure as data: what it shows, drawn by :mod:`dvsc.report.figures`.

    Parameters
    ----------
    number
        Thesis figure number, ``"5.8"``.
    title
        The thesis's caption.
    spec
        The figure's panels and curves.
    notes
        What the PNG shows and any choice the thesis leaves open.

    Examples
    --------
    >>> from dvsc.report.figures import FigureSpec, Panel
    >>> f = ThesisFigure("2.2", "Phase plane", FigureSpec((Panel("time", ({"t": [0], "y": [0]},)),)))
    >>> f.filename
    'figure-2.2.png'
    """

    number: str
    title: str
    spec: FigureSpec = field(repr=False)
    notes: str = ""

    @property
    def filename(self) -> str:
        """``figure-<number>.png``."""
        return f"figure-{self.number}.png"


@dataclass(frozen=True, repr=False)
class ExampleReport(Result):
    """Everything one thesis example produces, before it is written to disk.

    Parameters
    ----------
    key
        Example key (``"chapter-5"``).
    title
        Page title.
    summary
        One paragraph for the page.
    results
        The numbers (JSON-ready after :func:`dvsc._json.jsonable`).
    claims
        The thesis's claims with their verdicts.
    figures
        The thesis figures.
    seeds
        Random seeds used (empty when nothing is random).
    study
        The example's result object the numbers came from (not written).

    Examples
    --------
    >>> rep = ExampleReport(key="demo", title="Demo", summary="", results={"x": np.float64(1.5)},
    ...                     claims=(), figures=())
    >>> rep.to_dict()["results"], rep.to_dict()["schema"]
    ({'x': 1.5}, 1)
    """

    _plot_kind: ClassVar[str] = "thesis_figure"

    key: str
    title: str
    summary: str
    results: dict
    claims: tuple[Claim, ...]
    figures: tuple[ThesisFigure, ...]
    seeds: dict = field(default_factory=dict)
    study: Any = field(default=None, metadata={"json": False})

    def to_dict(self) -> dict[str, Any]:
        """The ``results.json`` document (see README, "reproduce")."""
        return {
            "schema": SCHEMA,
            "example": self.key,
            "title": self.title,
            "dvsc_version": __version__,
            "seeds": jsonable(self.seeds),
            "figures": [{"number": f.number, "file": f.filename, "title": f.title, "notes": f.notes}
                        for f in self.figures],
            "claims": [c.to_dict() for c in self.claims],
            "results": jsonable(self.results),
        }

    def figure_specs(self) -> dict[str, FigureSpec]:
        """Figure number -> specification (what ``.plot(figure=...)`` draws)."""
        return {f.number: f.spec for f in self.figures}

    def claim(self, id: str) -> Claim:
        """The claim with this id.

        Raises
        ------
        InputError
            If there is none.
        """
        for c in self.claims:
            if c.id == id:
                return c
        raise InputError(f"{self.key} has no claim {id!r}; it has {', '.join(c.id for c in self.claims)}")


@runtime_checkable
class Progress(Protocol):
    """What an example reports while it runs: ``with progress.step(text): ...``.

    Attributes
    ----------
    step
        ``step(text)`` returns a context manager around one step of the
        computation (the command line shows a spinner line per step).

    Examples
    --------
    >>> isinstance(NullProgress(), Progress)
    True
    """

    def step(self, text: str) -> Any:  # a context manager around one step
        ...


class NullProgress:
    """Progress that shows nothing.

    Attributes
    ----------
    step
        A context manager that does nothing.

    Examples
    --------
    >>> with NullProgress().step("compute"):
    ...     pass
    """

    @contextmanager
    def step(self, text: str) -> Iterator[None]:
        """A step that shows nothing."""
        yield
