"""The update jobs of a tuner page, shared by the one-actuator and the two-actuator pages.

A control change marks the page dirty; one fast job at a time computes the
session's ``update(settings)`` in a worker thread, and the result is applied on
the document's own thread (``doc.add_next_tick_callback``, the thread-safe way
into a Bokeh document). After the fast plots, the slow part (the family table,
and what else the session's ``slow`` computes) runs in a second worker and
says that it is working; a result for settings that have changed since is
dropped. A page class supplies ``_build`` (widgets, plots, ``self.status``,
``self.family_status``, ``self.w["save_path" | "overwrite" | "save_status"]``),
``settings()``, ``_apply(view)`` and ``_apply_slow(view, slow)``.

The ``status`` text's ``tags`` are ``[updates applied, slow parts applied,
label of the settings shown, label of the settings of the slow part shown]``:
tests (and a user's script) wait on them.
"""

from __future__ import annotations

import html
import threading
from abc import ABC, abstractmethod
import time
from concurrent.futures import ThreadPoolExecutor
from typing import Any

from .._format import quantity
from ..errors import DvscError

__all__ = ["Workers", "PageJobs", "one_line"]


class Workers:
    """The two worker threads of a server (fast updates, slow parts), shared by its pages.

    Attributes
    ----------
    fast, slow : concurrent.futures.ThreadPoolExecutor
        One thread each: fast updates never wait behind a slow part in the same queue.

    Examples
    --------
    >>> w = Workers()
    >>> w.fast.submit(lambda: 2 + 2).result()
    4
    >>> w.shutdown()
    """

    def __init__(self) -> None:
        self.fast = ThreadPoolExecutor(max_workers=1, thread_name_prefix="dvsc-tune-fast")
        self.slow = ThreadPoolExecutor(max_workers=1, thread_name_prefix="dvsc-tune-slow")

    def shutdown(self) -> None:
        """Stop both (running jobs finish)."""
        self.fast.shutdown(wait=False, cancel_futures=True)
        self.slow.shutdown(wait=False, cancel_futures=True)


def _submit(pool: ThreadPoolExecutor, fn: Any, *args: Any) -> Any:
    """``pool.submit(fn, *args)``, or None once the server is stopping (Ctrl-C shut the workers down while a
    page still finished an update: nothing more to compute, and no traceback on the way out)."""
    try:
        return pool.submit(fn, *args)
    except RuntimeError:
        return None


def one_line(exc: BaseException) -> str:
    """An exception as one line: a design file's problems joined, else its first line.

    Examples
    --------
    >>> one_line(ValueError("first\\nsecond"))
    'first'
    """
    probs = getattr(exc, "problems", None)
    if probs:
        return "; ".join(str(p) for p in probs)
    s = str(exc).strip()
    return s.splitlines()[0] if s else type(exc).__name__


class PageJobs(ABC):
    """The job logic of one tuner page (module docstring); subclasses build the page.

    Parameters
    ----------
    session : TuneSession or DualTuneSession
        ``update(settings)``, ``slow(settings, stale)``, ``save(settings, path, overwrite=)``, ``members``.
    doc : bokeh.document.Document
    workers : Workers
    start : bool
        Start the first update now.
    """

    def __init__(self, session: Any, doc: Any, workers: Workers, *, start: bool = True) -> None:
        self.session, self.doc, self.workers = session, doc, workers
        self._lock = threading.Lock()
        self._requested = 0      # settings changes seen
        self._running = False    # a fast job is in flight
        self._applied = 0
        self._slow_applied = 0
        self._view: Any = None
        self._slow: Any = None
        self._busy_since = 0.0
        self._build()
        if start:
            self.request_update()

    # the page's own parts ----------------------------------------------
    @abstractmethod
    def _build(self) -> None:
        """Make the widgets, plots and texts and add them to ``self.doc``."""

    @abstractmethod
    def settings(self) -> Any:
        """The settings the controls show now."""

    @abstractmethod
    def _apply(self, view: Any) -> None:
        """Show a fast update's view."""

    @abstractmethod
    def _apply_slow(self, view: Any, slow: Any) -> None:
        """Show the slow part's result for ``view``'s settings."""

    # ------------------------------------------------------------------
    def model(self, name: str) -> Any:
        """The model called ``name`` in this page."""
        return self.doc.get_model_by_name(name)

    def _changed(self, attr: str, old: Any, new: Any) -> None:
        self.request_update()

    def request_update(self) -> None:
        """Recompute for the controls' current settings (coalesced: one fast job at a time, the latest wins)."""
        with self._lock:
            self._requested += 1
            if self._running:
                return
            self._running = True
        self._start()

    def _start(self) -> None:
        try:
            s = self.settings()
        except ValueError as exc:
            self._running = False
            self.status.text = f"<b>cannot read the controls</b>: {html.escape(str(exc))}"
            return
        gen = self._requested
        self._busy_since = time.perf_counter()
        self.status.text = "updating ..."
        fut = _submit(self.workers.fast, self._compute, s)
        if fut is not None:
            fut.add_done_callback(lambda f: self._next_tick(self._finish_fast, gen, f))

    def _compute(self, s: Any) -> Any:
        t0 = time.thread_time()
        v = self.session.update(s)
        return v, time.thread_time() - t0

    def _next_tick(self, fn: Any, *args: Any) -> None:
        try:
            self.doc.add_next_tick_callback(lambda: fn(*args))
        except Exception:  # the page was closed meanwhile (Bokeh raises one of several kinds): nothing to update
            pass

    def _finish_fast(self, gen: int, fut: Any) -> None:
        try:
            view, cpu = fut.result()
        except Exception as exc:  # a bug, not a design failure (those are part of the view): say it on the page
            view, cpu = None, 0.0
            self.status.text = f"<b>update failed</b>: {html.escape(type(exc).__name__)}: {html.escape(str(exc))}"
        if view is not None:
            self._view = view
            self._apply(view)
            wall = time.perf_counter() - self._busy_since
            self._applied += 1
            self.status.text = (f"up to date (update {self._applied}: {quantity(wall, 's')}, compute "
                                f"{quantity(cpu, 's')} CPU)")
            self._tags(fast=view.settings.label())
        with self._lock:
            again = self._requested != gen
            if not again:
                self._running = False
        if again:
            self._start()
        elif view is not None and view.error is None:
            self._start_slow(gen, view)

    def _start_slow(self, gen: int, view: Any) -> None:
        if self.session.members:
            self.family_status.text = f"family: evaluating {len(self.session.members)} members ... (working)"
        fut = _submit(self.workers.slow, self.session.slow, view.settings, lambda: gen != self._requested)
        if fut is not None:
            fut.add_done_callback(lambda f: self._next_tick(self._finish_slow, gen, view, f))

    def _finish_slow(self, gen: int, view: Any, fut: Any) -> None:
        if gen != self._requested:
            return  # the settings moved on; the next fast update starts a new slow part
        try:
            slow = fut.result()
        except Exception as exc:  # a bug: show it
            self.family_status.text = f"family: failed: {html.escape(type(exc).__name__)}: {html.escape(str(exc))}"
            return
        if slow is None:
            return  # skipped: the settings moved on meanwhile
        self._slow = slow
        self._apply_slow(view, slow)
        self._slow_applied += 1
        self._tags(slow=slow.settings.label())

    def _tags(self, *, fast: str | None = None, slow: str | None = None) -> None:
        t = list(self.status.tags)
        self.status.tags = [self._applied, self._slow_applied, t[2] if fast is None else fast,
                            t[3] if slow is None else slow]

    def _save(self) -> None:
        w = self.w
        try:
            p = self.session.save(self.settings(), w["save_path"].value.strip(), overwrite=bool(w["overwrite"].active))
        except (DvscError, ValueError, OSError) as exc:
            w["save_status"].text = f'<span style="color:#b00020">not saved: {html.escape(one_line(exc))}</span>'
            return
        w["save_status"].text = f"wrote {html.escape(str(p))}"
        w["overwrite"].active = False
