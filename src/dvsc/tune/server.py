"""The local Bokeh server of ``dvsc tune``: in-process, bound to 127.0.0.1, BokehJS served by itself.

:func:`start_server` runs a ``bokeh.server.server.Server`` with one
FunctionHandler application (:func:`dvsc.tune.app.make_document`) on its own
thread and event loop, and returns a :class:`TuneServer` handle (URL,
``stop()``); :func:`serve` is the blocking form the command uses. The
server listens on the loopback interface only and serves BokehJS from its
own ``/static`` route (Bokeh's ``server`` resources), so the page needs no
internet. A port in use is one :class:`~dvsc.errors.InputError` line naming it.
"""

from __future__ import annotations

import asyncio
import errno
import socket
import threading
from dataclasses import dataclass
from typing import Any, Callable

from ..errors import InputError
from .app import make_document
from .dual_app import make_dual_document
from .dual_session import DualTuneSession
from .jobs import Workers
from .session import TuneSession

__all__ = ["TuneServer", "start_server", "serve", "check_port", "LOCAL", "START_TIMEOUT_S"]

#: The only interface the tuner listens on.
LOCAL = "127.0.0.1"
#: Seconds to wait for the server thread to bind and start.
START_TIMEOUT_S = 60.0


def _in_use(port: int, address: str, exc: OSError) -> InputError:
    if exc.errno == errno.EADDRINUSE:
        return InputError(f"port {port} on {address} is in use; choose another with --port")
    return InputError(f"cannot listen on {address} port {port}: {exc.strerror or exc}")


def check_port(port: int, address: str = LOCAL) -> int:
    """A port that can be listened on now: ``port`` itself, or a free one for 0.

    Parameters
    ----------
    port : int
        0 to 65535 (0: any free port).
    address : str

    Returns
    -------
    int

    Raises
    ------
    InputError
        The port is in use (one line naming it) or out of range.

    Examples
    --------
    >>> p = check_port(0)
    >>> 0 < p < 65536
    True
    >>> s = socket.socket(); s.bind((LOCAL, p)); s.listen()
    >>> check_port(p)
    Traceback (most recent call last):
    ...
    dvsc.errors.InputError: port ... on 127.0.0.1 is in use; choose another with --port
    >>> s.close()
    """
    if not isinstance(port, int) or isinstance(port, bool) or not 0 <= port <= 65535:
        raise InputError(f"--port must be an integer from 0 to 65535; got {port!r}")
    s = socket.socket(socket.AF_INET, socket.SOCK_STREAM)
    try:
        s.setsockopt(socket.SOL_SOCKET, socket.SO_REUSEADDR, 1)  # as tornado binds: a TIME_WAIT port is free
        s.bind((address, port))
        return int(s.getsockname()[1])
    except OSError as exc:
        raise _in_use(port, address, exc) from None
    finally:
        s.close()


@dataclass
class TuneServer:
    """A running tuner server (:func:`start_server`).

    Attributes
    ----------
    url : str
        ``http://127.0.0.1:<port>/``.
    port : int
    session : TuneSession or DualTuneSession
    thread : threading.Thread

    Examples
    --------
    >>> import pathlib, tempfile
    >>> from dvsc.project import write_template
    >>> srv = start_server(TuneSession.load(write_template(pathlib.Path(tempfile.mkdtemp()) / "t.toml", plant="tf")))
    >>> srv.url.startswith("http://127.0.0.1:")
    True
    >>> srv.stop()
    """

    url: str
    port: int
    session: Any
    thread: threading.Thread
    _server: Any = None
    _workers: Any = None

    def stop(self, timeout: float = 10.0) -> None:
        """Stop serving and join the server thread."""
        srv = self._server
        if srv is not None and self.thread.is_alive():
            def halt() -> None:
                srv.stop()
                srv.io_loop.stop()

            srv.io_loop.add_callback(halt)
            self.thread.join(timeout)
        if self._workers is not None:
            self._workers.shutdown()

    def wait(self, poll: float = 0.5) -> None:
        """Block until the server stops (Ctrl-C raises KeyboardInterrupt here)."""
        while self.thread.is_alive():
            self.thread.join(poll)


def start_server(session: TuneSession | DualTuneSession, *, port: int = 0, address: str = LOCAL) -> TuneServer:
    """Serve the tuner for ``session`` on ``address:port`` from a background thread.

    Parameters
    ----------
    session : TuneSession or DualTuneSession
        One actuator (:mod:`dvsc.tune.app`'s page) or two (:mod:`dvsc.tune.dual_app`'s).
    port : int
        0: a free port.
    address : str
        The interface (default the loopback; the tuner is a local tool).

    Returns
    -------
    TuneServer

    Raises
    ------
    InputError
        The port is in use, or the server does not start.

    Examples
    --------
    >>> import pathlib, tempfile, urllib.request
    >>> from dvsc.project import write_template
    >>> srv = start_server(TuneSession.load(write_template(pathlib.Path(tempfile.mkdtemp()) / "t.toml", plant="tf")))
    >>> b"/static/js/bokeh.min.js" in urllib.request.urlopen(srv.url).read()  # BokehJS from the server itself
    True
    >>> srv.stop()
    """
    # Bokeh is an optional dependency (extra "tune"): the server is where it is needed
    from bokeh.application import Application
    from bokeh.application.handlers.function import FunctionHandler
    from bokeh.server.server import Server

    port = check_port(port, address)
    workers = Workers()
    box: dict[str, Any] = {}
    ready = threading.Event()

    def run() -> None:
        asyncio.set_event_loop(asyncio.new_event_loop())
        try:
            page = make_dual_document if isinstance(session, DualTuneSession) else make_document
            app = Application(FunctionHandler(page(session, workers)))
            srv = Server({"/": app}, address=address, port=port, num_procs=1,
                         allow_websocket_origin=[f"{LOCAL}:{port}", f"localhost:{port}"])
            srv.start()
        except OSError as exc:
            box["error"] = _in_use(port, address, exc)
            ready.set()
            return
        except Exception as exc:  # anything else: reported to the caller, not lost in the thread
            box["error"] = InputError(f"the tuner server did not start: {type(exc).__name__}: {exc}")
            ready.set()
            return
        box["server"] = srv
        ready.set()
        srv.io_loop.start()

    th = threading.Thread(target=run, name="dvsc-tune-server", daemon=True)
    th.start()
    if not ready.wait(START_TIMEOUT_S):
        raise InputError(f"the tuner server did not start within {START_TIMEOUT_S:g} s")
    if "error" in box:
        workers.shutdown()
        raise box["error"]
    return TuneServer(f"http://{address}:{port}/", port, session, th, box["server"], workers)


def serve(session: TuneSession | DualTuneSession, *, port: int, open_browser: bool = True,
          say: Callable[[str], None] = print) -> None:
    """Serve until Ctrl-C (the body of ``dvsc tune``).

    Parameters
    ----------
    session : TuneSession or DualTuneSession
    port : int
    open_browser : bool
        Open the page in the default browser.
    say : callable
        Where the URL line goes.

    Returns
    -------
    None

    Raises
    ------
    InputError
        The port is in use.
    KeyboardInterrupt
        Ctrl-C (after the server is stopped).

    Examples
    --------
    >>> import pathlib, tempfile, threading, _thread
    >>> from dvsc.project import write_template
    >>> s = TuneSession.load(write_template(pathlib.Path(tempfile.mkdtemp()) / "t.toml", plant="tf"))
    >>> threading.Timer(0.5, _thread.interrupt_main).start()  # Ctrl-C after 0.5 s
    >>> try:
    ...     serve(s, port=0, open_browser=False, say=lambda s: None)
    ... except KeyboardInterrupt:
    ...     print("stopped")
    stopped
    """
    srv = start_server(session, port=port)
    say(f"dvsc tune: serving {session.path} at {srv.url} (Ctrl-C stops)")
    if open_browser:
        import webbrowser  # only when a browser is wanted

        webbrowser.open(srv.url)
    try:
        srv.wait()
    finally:
        srv.stop()
