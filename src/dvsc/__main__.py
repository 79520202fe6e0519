"""Entry point of the ``dvsc`` command (and ``python -m dvsc``).

Ctrl-C must give one line and exit status 130 at any moment, including while
the command is still importing numpy, typer and the rest (issue 15). So the
first thing this module does, before importing anything heavy, is install a
SIGINT handler that writes the line and leaves at once: nothing has been
written yet, so there is nothing to clean up. Once the command line is
built, SIGINT raises ``KeyboardInterrupt`` again, so commands that write
files can clean up (their own guards print the same one line).

``DVSC_SIGINT_AT=<phase>`` makes the process send itself SIGINT at a named
phase (``start``, ``imports``; library code adds its own checkpoints through
:mod:`dvsc._faults`); the tests use it to interrupt at exact points instead
of racing a timer.
"""

from __future__ import annotations

import os
import signal
import sys

EXIT_INTERRUPTED = 130
_MESSAGE = "dvsc: interrupted\n"


def _leave_now(signum, frame):  # noqa: ARG001 - signal handler signature
    try:
        os.write(2, _MESSAGE.encode())
    finally:
        os._exit(EXIT_INTERRUPTED)


def _maybe_interrupt(phase: str) -> None:
    from ._faults import checkpoint  # stdlib-only module: no import cost

    checkpoint(phase)


def main(argv: list[str] | None = None) -> int:
    """Run the command line; return the exit status."""
    # dvsc's matrices are small (n <= ~40): OpenBLAS worker threads only add
    # hand-off cost there (a 4x2 dgetrs took 8 ms with threads vs 1 us per
    # column without, on a loaded 2-core machine). A user's setting wins.
    for var in ("OPENBLAS_NUM_THREADS", "OMP_NUM_THREADS", "MKL_NUM_THREADS"):
        os.environ.setdefault(var, "1")
    if hasattr(signal, "SIGINT"):
        signal.signal(signal.SIGINT, _leave_now)
    _maybe_interrupt("start")
    from .cli import run  # typer, rich and the command modules' headers

    _maybe_interrupt("imports")
    signal.signal(signal.SIGINT, signal.default_int_handler)
    try:
        return run(argv)
    except KeyboardInterrupt:
        sys.stderr.write(_MESSAGE)
        return EXIT_INTERRUPTED


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
