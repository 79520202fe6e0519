"""Controllers exported for implementation (issue 10.6).

:func:`c_code` / :func:`write_c`: a dependency-free C99 source and header
for one control step of the DVSC law as it is implemented (observer update,
sliding variable, sat/sgn law, feedforward, fixed blocks), in double
precision, with a state struct and an init function (:mod:`dvsc.export.c`).
The ``dvsc export FILE --format c --out DIR`` command designs the file and
writes them.
"""

from __future__ import annotations

from .c import CCode, c_code, write_c

__all__ = ["CCode", "c_code", "write_c"]
