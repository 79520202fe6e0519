"""The plotting backend named by :data:`dvsc._plotting.BACKEND`.

It gathers the drawing primitives (:mod:`dvsc.report.primitives`: sigma and
Bode plots, time responses, sliding function, phase planes) and every
``plot_<kind>`` function of the per-layer drawing modules, so a result's
``.plot()`` finds its drawing here by name. Importing it does not import
matplotlib; each function does, when it draws.
"""

from __future__ import annotations

from . import (
    draw_analysis,
    draw_design,
    draw_examples,
    draw_lti,
    draw_pipeline,
    draw_project,
    draw_simulate,
    primitives,
)
from .draw_analysis import *  # noqa: F401,F403
from .draw_design import *  # noqa: F401,F403
from .draw_examples import *  # noqa: F401,F403
from .draw_lti import *  # noqa: F401,F403
from .draw_pipeline import *  # noqa: F401,F403
from .draw_project import *  # noqa: F401,F403
from .draw_simulate import *  # noqa: F401,F403
from .primitives import *  # noqa: F401,F403

__all__ = [
    *primitives.__all__,
    *draw_lti.__all__,
    *draw_design.__all__,
    *draw_analysis.__all__,
    *draw_simulate.__all__,
    *draw_pipeline.__all__,
    *draw_examples.__all__,
    *draw_project.__all__,
]
