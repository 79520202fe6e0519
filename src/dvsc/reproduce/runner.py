"""Run thesis examples and write their reports.

``compute(key)`` runs one example's study and returns an
:class:`~dvsc.reproduce.core.ExampleReport` (nothing written);
``write_report(report, out)`` writes ``out/<key>/`` atomically (figures,
``results.json``, ``report.html``) and refreshes ``out/index.html``;
``reproduce(target, out)`` does both for one example or ``"all"``.
"""

from __future__ import annotations

import importlib
import json
from collections.abc import Sequence
from pathlib import Path

from ..errors import InputError
from .core import ExampleReport, NullProgress, Progress
from .output import atomic_directory, atomic_write_text, dump_json

__all__ = ["EXAMPLES", "TARGETS", "compute", "write_report", "write_index", "reproduce"]

#: Example key -> module (under dvsc.reproduce) that builds it, in report order.
EXAMPLES: dict[str, str] = {
    "section-2.1": "section_2_1",
    "example-2.1": "example_2_1",
    "example-3.1": "example_3_1",
    "chapter-5": "chapter_5",
}
TARGETS: tuple[str, ...] = (*EXAMPLES, "all")


def _module(key: str):
    if key not in EXAMPLES:
        raise InputError(f"example must be one of {', '.join(TARGETS)}; got {key!r}")
    return importlib.import_module(f"{__package__}.{EXAMPLES[key]}")


def compute(key: str, *, progress: Progress | None = None) -> ExampleReport:
    """Run one example's study and evaluate its claims (writes nothing)."""
    return _module(key).build(progress or NullProgress())


def write_report(report: ExampleReport, out: str | Path, *, progress: Progress | None = None) -> Path:
    """Write ``out/<key>/`` atomically and refresh ``out/index.html``.

    Writes one ``figure-<n>.png`` per thesis figure, ``results.json`` and
    ``report.html`` into a temporary directory beside ``out/<key>`` and
    renames it into place only when all of them are written.
    """
    from ..report import html

    progress = progress or NullProgress()
    out = Path(out)
    target = out / report.key
    doc = report.to_dict()
    # Check the document before any rendering: it must be pure JSON.
    text = dump_json(doc)
    with atomic_directory(target) as tmp:
        from ..report.plots import save_figure

        for spec in report.figures:
            with progress.step(f"{report.key}: figure {spec.number}"):
                fig = spec.draw()
                save_figure(fig, tmp / spec.filename)
                fig.clear()
        (tmp / "results.json").write_text(text, encoding="utf-8")
        (tmp / html.EXAMPLE_PAGE).write_text(html.example_page(doc, summary=report.summary), encoding="utf-8")
    write_index(out)
    return target


def write_index(out: str | Path) -> Path:
    """(Re)write ``out/index.html`` from the ``results.json`` files present under ``out``."""
    from ..report import html

    out = Path(out)
    docs = []
    for key in EXAMPLES:
        p = out / key / "results.json"
        if p.is_file():
            docs.append(json.loads(p.read_text(encoding="utf-8")))
    return atomic_write_text(out / "index.html", html.index_page(docs))


def reproduce(
    target: str,
    out: str | Path,
    *,
    progress: Progress | None = None,
) -> list[ExampleReport]:
    """Reproduce one example (``"chapter-5"`` ...) or ``"all"`` into ``out``.

    Each example is computed, then written atomically, before the next one
    starts; if one fails, the examples already written stay complete and the
    failing one leaves nothing behind.
    """
    keys: Sequence[str] = tuple(EXAMPLES) if target == "all" else (target,)
    for k in keys:
        _module(k)  # validate every key (and import) before writing anything
    reports = []
    for k in keys:
        rep = compute(k, progress=progress)
        write_report(rep, out, progress=progress)
        reports.append(rep)
    return reports
