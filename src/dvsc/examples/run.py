"""Run thesis examples and write their reports (``dvsc reproduce``).

``compute(key)`` runs one example and returns its
:class:`~dvsc.examples.core.ExampleReport` (nothing written);
``write_report(report, out)`` writes ``out/<key>/`` atomically (figures,
``results.json``, ``report.html``) and refreshes ``out/index.html``;
``reproduce(target, out)`` checks ``out`` first, then does both for one
example or ``"all"``.

Interrupt and crash points for tests (:func:`dvsc._faults.checkpoint`,
``DVSC_SIGINT_AT=<name>[#k]`` / ``DVSC_KILL_AT=<name>[#k]``):
``reproduce.compute`` (before each example is computed),
``reproduce.between`` (after an example is written, before the next),
``reproduce.figure`` (before each figure is written),
``reproduce.rename`` (all files written, before the result is swapped in),
``reproduce.index`` (before ``index.html`` is replaced).
"""

from __future__ import annotations

import importlib
import json
from collections.abc import Sequence
from pathlib import Path

from .. import _fs
from .._faults import checkpoint
from ..errors import InputError
from ..report import html
from ..report.figures import save
from .core import ExampleReport, NullProgress, Progress

__all__ = ["EXAMPLES", "TARGETS", "CHECKPOINTS", "compute", "write_report", "write_index", "reproduce"]

#: Example key -> module (under dvsc.examples) that builds it, in report order.
EXAMPLES: dict[str, str] = {
    "section-2.1": "section_2_1",
    "example-2.1": "example_2_1",
    "example-3.1": "example_3_1",
    "chapter-5": "chapter_5",
}
#: What ``dvsc reproduce`` accepts.
TARGETS: tuple[str, ...] = (*EXAMPLES, "all")
#: The fault-injection checkpoints of a run, in the order they are reached.
CHECKPOINTS = ("reproduce.compute", "reproduce.figure", "reproduce.rename", "reproduce.index", "reproduce.between")


def _module(key: str):
    if key not in EXAMPLES:
        raise InputError(f"example must be one of {', '.join(TARGETS)}; got {key!r}")
    # each example imports its own layers (design, simulate, pipeline ...): load only the one asked for
    return importlib.import_module(f"{__package__}.{EXAMPLES[key]}")


def compute(key: str, *, progress: Progress | None = None) -> ExampleReport:
    """Run one example and evaluate its claims (writes nothing).

    Parameters
    ----------
    key
        One of :data:`EXAMPLES` (``"section-2.1"``, ``"example-2.1"``,
        ``"example-3.1"``, ``"chapter-5"``).
    progress
        Progress display (none by default).

    Returns
    -------
    ExampleReport

    Raises
    ------
    InputError
        For an unknown key.

    Examples
    --------
    >>> rep = compute("section-2.1")
    >>> rep.claim("section2_1.chattering").verdict
    'agrees'
    """
    return _module(key).build(progress or NullProgress())


def write_report(report: ExampleReport, out: str | Path, *, progress: Progress | None = None) -> Path:
    """Write ``out/<key>/`` atomically and refresh ``out/index.html``.

    One ``figure-<n>.png`` per thesis figure, ``results.json`` and
    ``report.html`` are written into a temporary directory beside
    ``out/<key>`` and swapped into place only when all are complete
    (:func:`dvsc._fs.replace_dir`, under the output directory's lock).

    Parameters
    ----------
    report
        From :func:`compute`.
    out
        Output directory (created if missing).
    progress
        Progress display (none by default).

    Returns
    -------
    pathlib.Path
        ``out/<key>``.

    Raises
    ------
    InputError
        If ``out`` exists and is not a directory.

    Examples
    --------
    >>> import tempfile
    >>> from dvsc.examples.core import ExampleReport
    >>> rep = ExampleReport(key="section-2.1", title="Demo", summary="", results={}, claims=(), figures=())
    >>> sorted(p.name for p in write_report(rep, tempfile.mkdtemp()).iterdir())
    ['report.html', 'results.json']
    """
    progress = progress or NullProgress()
    out = _fs.check_out_dir(out)
    doc = report.to_dict()
    text = _fs.dump_json(doc)  # checks the document is pure JSON before anything is drawn

    def build(tmp: Path) -> None:
        for f in report.figures:
            with progress.step(f"{report.key}: figure {f.number}"):
                checkpoint("reproduce.figure")
                save(f.spec, tmp / f.filename)
        (tmp / "results.json").write_text(text, encoding="utf-8")
        (tmp / html.EXAMPLE_PAGE).write_text(html.example_page(doc, summary=report.summary), encoding="utf-8")
        checkpoint("reproduce.rename")

    with _fs.lock(out):  # the result and the index that links it, as one step for a concurrent run
        target = _fs.replace_dir(out, report.key, build)
        write_index(out)
    return target


def write_index(out: str | Path) -> Path:
    """(Re)write ``out/index.html`` from the ``results.json`` files present under ``out``.

    Parameters
    ----------
    out
        Output directory.

    Returns
    -------
    pathlib.Path
        ``out/index.html``.

    Raises
    ------
    OSError
        If the index cannot be written (the previous one is kept).

    Examples
    --------
    >>> import tempfile
    >>> write_index(tempfile.mkdtemp()).name
    'index.html'
    """
    out = Path(out)
    docs = []
    for key in EXAMPLES:
        p = out / key / "results.json"
        if p.is_file():
            docs.append(json.loads(p.read_text(encoding="utf-8")))
    checkpoint("reproduce.index")
    return _fs.write_text_atomic(out / "index.html", html.index_page(docs))


def reproduce(target: str, out: str | Path, *, progress: Progress | None = None) -> list[ExampleReport]:
    """Reproduce one example (``"chapter-5"`` ...) or ``"all"`` into ``out``.

    The target and ``out`` are checked before any work. Each example is
    computed, then written atomically, before the next one starts; if one
    fails (or Ctrl-C), the examples already written stay complete and the
    failing one leaves the previous result, or nothing.

    Parameters
    ----------
    target
        One of :data:`TARGETS`.
    out
        Output directory.
    progress
        Progress display (none by default).

    Returns
    -------
    list of ExampleReport

    Raises
    ------
    InputError
        For an unknown target or an ``out`` that is not a directory.

    Examples
    --------
    Arguments are checked before any work (a full run takes seconds):

    >>> import tempfile
    >>> reproduce("example-9.9", tempfile.mkdtemp())
    Traceback (most recent call last):
    ...
    dvsc.errors.InputError: example must be one of section-2.1, example-2.1, example-3.1, chapter-5, all; got 'example-9.9'
    
    """
    if target not in TARGETS:
        raise InputError(f"example must be one of {', '.join(TARGETS)}; got {target!r}")
    out = _fs.check_out_dir(out)
    keys: Sequence[str] = tuple(EXAMPLES) if target == "all" else (target,)
    reports = []
    for k in keys:
        checkpoint("reproduce.compute")
        rep = compute(k, progress=progress)
        write_report(rep, out, progress=progress)
        reports.append(rep)
        checkpoint("reproduce.between")
    return reports
