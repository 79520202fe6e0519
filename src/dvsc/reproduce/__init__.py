"""Reproduce the thesis: every example, figure and claim.

One module per thesis example (``section_2_1``, ``example_2_1``,
``example_3_1``, ``chapter_5``), each with ``build(progress) ->
ExampleReport`` that runs the study from :mod:`dvsc.studies`, evaluates the
thesis's claims against the computed numbers, and describes the figures.
:func:`reproduce` runs and writes them (``dvsc reproduce`` on the command
line).

Example
-------
>>> from dvsc.reproduce import compute, write_report
>>> rep = compute("chapter-5")                                   # doctest: +SKIP
>>> [(c.id, c.verdict) for c in rep.claims]                        # doctest: +SKIP
>>> write_report(rep, "results")                                   # doctest: +SKIP
"""

from __future__ import annotations

from .core import Claim, ExampleReport, FigureSpec, NullProgress, Progress, claim, jsonable
from .output import atomic_directory, atomic_write_text
from .runner import EXAMPLES, TARGETS, compute, reproduce, write_index, write_report

__all__ = [
    "EXAMPLES",
    "TARGETS",
    "compute",
    "reproduce",
    "write_report",
    "write_index",
    "Claim",
    "ExampleReport",
    "FigureSpec",
    "Progress",
    "NullProgress",
    "claim",
    "jsonable",
    "atomic_directory",
    "atomic_write_text",
]
