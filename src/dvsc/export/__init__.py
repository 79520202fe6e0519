"""Controllers exported for implementation (issue 10.6; two actuators, issue 17).

:func:`c_code` / :func:`write_c`: a dependency-free C99 source and header
for one control step of the DVSC law as it is implemented (observer update,
sliding variable, sat/sgn law, feedforward, fixed blocks), in double
precision, with a state struct and an init function (:mod:`dvsc.export.c`).
:func:`multi_c_code` / :func:`write_multi_c`: the same for the multi-input
(dual-stage) DVSC law, one sliding variable and boundary layer per actuator,
the actuators' input blocks and the PZT's command limit
(:mod:`dvsc.export.c_dual`). The ``dvsc export FILE --format c --out DIR``
command designs the file (one or two actuators) and writes them.
"""

from __future__ import annotations

from .c import CCode, c_code, write_c
from .c_dual import DualCCode, multi_c_code, multi_controller_export, write_multi_c

__all__ = ["CCode", "c_code", "write_c", "DualCCode", "multi_c_code", "multi_controller_export", "write_multi_c"]
