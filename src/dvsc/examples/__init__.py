"""The thesis examples: every figure and claim of the thesis, recomputed.

One module (or small package) per example, each computing its results, its
claims (one claim system, :mod:`dvsc.examples.core`) and its figures as data
(drawn by :mod:`dvsc.report`):

==========================  ===============================================  =====================
module                      what                                             figures
==========================  ===============================================  =====================
``section_2_1``             sliding mode on the double integrator            2.2, 2.3, 2.5
``example_2_1``             OBDVSC, bias estimator vs disturbance state      2.10-2.14
``example_3_1``             LQG/LTR of the RPV, continuous and discrete      3.4-3.6, 3.9-3.13
``chapter_5``               qLTR hyperplane for the disk drive               5.2, 5.7-5.11
==========================  ===============================================  =====================

:func:`compute` runs one example (nothing written), :func:`reproduce` runs
and writes them (``dvsc reproduce`` on the command line). Importing this
package imports no example module and no matplotlib.

Examples
--------
>>> from dvsc.examples import compute
>>> rep = compute("section-2.1")
>>> [(c.id, c.verdict) for c in rep.claims][0]
('section2_1.finite_time_reaching', 'agrees')
"""

from __future__ import annotations

from .core import Claim, ExampleReport, NullProgress, Progress, ThesisFigure, claim
from .run import CHECKPOINTS, EXAMPLES, TARGETS, compute, reproduce, write_index, write_report

__all__ = [
    "EXAMPLES",
    "TARGETS",
    "CHECKPOINTS",
    "compute",
    "reproduce",
    "write_report",
    "write_index",
    "Claim",
    "claim",
    "ExampleReport",
    "ThesisFigure",
    "Progress",
    "NullProgress",
]
