"""``dvsc reproduce``: recompute the thesis's examples, figures and claims.

The command parses its arguments, shows progress and calls
:func:`dvsc.examples.reproduce`. Ctrl-C at any moment gives one line and exit
status 130 (before this command runs, :mod:`dvsc.__main__` and
:func:`dvsc.cli.run` give the same); the output directory is left with the
previous or the new result of each example, never a half-written one.
"""

from __future__ import annotations

import enum
import signal
import sys
import threading
import time
from contextlib import contextmanager
from pathlib import Path
from typing import Iterator

import typer

INTERRUPTED = "dvsc reproduce: interrupted; nothing half-written was left behind\n"
EXIT_INTERRUPTED = 130


class Target(str, enum.Enum):
    section_2_1 = "section-2.1"
    example_2_1 = "example-2.1"
    example_3_1 = "example-3.1"
    chapter_5 = "chapter-5"
    all = "all"


def register(app: typer.Typer) -> None:
    """Add the ``reproduce`` command to ``app``."""
    app.command("reproduce")(reproduce)


class _RichProgress:
    """One spinner line per step on stderr, ticked off when the step ends."""

    def __init__(self, console) -> None:
        from rich.progress import Progress, SpinnerColumn, TextColumn, TimeElapsedColumn  # only when shown


        self._p = Progress(SpinnerColumn(finished_text="[green]done[/green]"), TextColumn("{task.description}"),
                           TimeElapsedColumn(), console=console, transient=False)

    def __enter__(self):
        self._p.start()
        return self

    def __exit__(self, *exc) -> None:
        self._p.stop()

    @contextmanager
    def step(self, text: str) -> Iterator[None]:
        task = self._p.add_task(text, total=1)
        try:
            yield
        finally:
            self._p.update(task, completed=1)


class _QuietProgress:
    def __enter__(self):
        return self

    def __exit__(self, *exc) -> None:
        return None

    @contextmanager
    def step(self, text: str) -> Iterator[None]:
        yield


class _InterruptGuard:
    """Make Ctrl-C reliable.

    Python drops a ``KeyboardInterrupt`` raised while it runs a weakref
    callback or ``__del__`` (matplotlib has many) and prints "Exception
    ignored in ..." instead. This guard's SIGINT handler also sets a flag;
    every progress step re-raises at its start and end while the flag is set,
    and the unraisable hook keeps such a swallowed interrupt off stderr.
    """

    def __init__(self) -> None:
        self.interrupted = False
        self._old = None
        self._old_hook = None

    def _handler(self, signum, frame):
        self.interrupted = True
        raise KeyboardInterrupt

    def _unraisable(self, info) -> None:
        if isinstance(info.exc_value, KeyboardInterrupt):
            self.interrupted = True  # re-raised at the next step
            return
        assert self._old_hook is not None
        self._old_hook(info)

    def __enter__(self):
        if threading.current_thread() is threading.main_thread():
            self._old = signal.signal(signal.SIGINT, self._handler)
        self._old_hook, sys.unraisablehook = sys.unraisablehook, self._unraisable
        return self

    def __exit__(self, *exc) -> None:
        if self._old is not None:
            signal.signal(signal.SIGINT, self._old)
            self._old = None
        if self._old_hook is not None:
            sys.unraisablehook, self._old_hook = self._old_hook, None

    def check(self) -> None:
        if self.interrupted:
            raise KeyboardInterrupt

    def wrap(self, progress):
        guard = self

        class _Checked:
            @contextmanager
            def step(self, text: str) -> Iterator[None]:
                guard.check()
                with progress.step(text):
                    yield
                guard.check()

        return _Checked()


def _one_line(exc: BaseException) -> str:
    msg = str(exc).strip().splitlines()
    head = msg[0] if msg else ""
    return f"{type(exc).__name__}: {head}" if head else type(exc).__name__


def reproduce(
    target: Target = typer.Argument(..., help="Which example to reproduce, or 'all'."),
    out: Path = typer.Option(Path("results"), "--out", "-o", help="Output directory (DIR/<example>/ per example)."),
    quiet: bool = typer.Option(False, "--quiet", "-q", help="Print nothing but errors."),
) -> None:
    """Reproduce thesis examples: figures, results.json and an HTML report with a claims table.

    Writes DIR/<example>/figure-<n>.png for every numbered thesis figure,
    DIR/<example>/results.json, DIR/<example>/report.html and DIR/index.html.
    Each example directory is written atomically. Seeds are fixed, so re-runs
    give identical files.
    """
    started = time.perf_counter()
    guard = _InterruptGuard()
    try:
        with guard:
            # imported when the command runs, under the guard: `dvsc --help` stays fast (issue 15.4)
            from rich.console import Console

            from .._format import quantity
            from ..examples import reproduce as run

            # soft_wrap: never break a summary line or a path at the terminal width
            console = Console(stderr=True, highlight=False, soft_wrap=True)
            with (_QuietProgress() if quiet else _RichProgress(console)) as progress:
                reports = run(target.value, out, progress=guard.wrap(progress))
            guard.check()
            if not quiet:
                for rep in reports:
                    agree = sum(c.verdict == "agrees" for c in rep.claims)
                    console.print(f"{rep.key}: {len(rep.figures)} figures, {len(rep.claims)} claims ({agree} agree, "
                                  f"{len(rep.claims) - agree} differ) -> {out / rep.key}")
                console.print(f"report: {out / 'index.html'}  ({quantity(time.perf_counter() - started, 's')})")
    except KeyboardInterrupt:
        sys.stderr.write(INTERRUPTED)
        raise typer.Exit(code=EXIT_INTERRUPTED)
    except Exception as exc:  # one line, non-zero exit
        sys.stderr.write(f"dvsc reproduce: failed: {_one_line(exc)}\n")
        raise typer.Exit(code=1)
