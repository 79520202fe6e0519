"""``dvsc design`` with the design rules of issue 11: ``[rules]`` and ``[optimize]`` (H11's pipeline).

* ``[rules]``: :func:`dvsc.pipeline.rules_design.auto_design` designs THE DVSC
  controller (Kalman target of the ``[[disturbances]]``, integral action,
  units-invariant auto-rho with the plateau rule and the family's margin
  floors, ``phi`` from the noise); the servo evaluation (DVSC next to the
  baseline) then scores that design instead of the ``[dvsc]`` /
  ``[hyperplane]`` / ``[observer]`` one.
* ``[optimize]``: :func:`dvsc.pipeline.optimize.pes_search`, the PES-optimal
  search over alpha x rho x target weights with the margin floors, compared
  with plain LQG and the baseline.

Both need ``[[disturbances]]`` (the analytic PES); sample files have no
analytic model and are not passed to them.
"""

from __future__ import annotations

from typing import Any, Callable

import numpy as np

from ..errors import DesignFileError, DvscError

__all__ = ["rules_design", "optimize_design", "layer_warnings"]


def _first_line(exc: BaseException) -> str:
    s = str(exc).strip()
    return s.splitlines()[0] if s else type(exc).__name__


def _need_disturbances(chk: Any, key: str) -> None:
    if chk.servo is None or not chk.servo.disturbances:
        raise DesignFileError(chk.spec.path, [f"{chk.spec.path}: {key}: needs [[disturbances]] (the design rules "
                                              "score the analytic PES of their models)"])


def rules_design(chk: Any, members: list, say: Callable[[str], None]) -> Any:
    """``[rules]``: the DVSC design by :func:`dvsc.pipeline.rules_design.auto_design` (module docstring).

    Parameters
    ----------
    chk : CheckResult
    members : list of dvsc.pipeline.FamilyMember
    say : callable

    Returns
    -------
    dvsc.pipeline.rules_design.RulesDesign

    Raises
    ------
    DesignFileError
        No ``[[disturbances]]``, or the rules find no design (the reason in the file's terms).
    """
    from ..pipeline.rules_design import auto_design  # design-time only

    spec = chk.spec
    _need_disturbances(chk, "rules")
    s = chk.servo
    if spec.rules.robust:
        return _robust(chk, members, say)
    say("designing by the rules (issue 11)")
    try:
        return auto_design(chk.plant, s.disturbances, members=members if spec.rules.family else (),
                           track_pitch=s.track_pitch, input_blocks=s.input_blocks, output_blocks=s.output_blocks,
                           **spec.rules.auto_design_kwargs())
    except (DvscError, np.linalg.LinAlgError) as exc:
        raise DesignFileError(spec.path, [f"{spec.path}: rules: no design: {_first_line(exc)}"]) from exc


def _robust(chk: Any, members: list, say: Callable[[str], None]) -> Any:
    """``[rules] robust = true``: :func:`dvsc.pipeline.robust.robust_design` on the file's plant and family."""
    from ..pipeline.robust import robust_design  # design-time only
    from .schema_rules import _floors

    spec, s = chk.spec, chk.servo
    given = (spec.source.get("rules") or {}).get("integral")  # not given: both structures, the PES chooses
    say("designing by the robust rules (notches on the modes above crossover, the worst member's PES)")
    try:
        return robust_design(chk.plant, s.disturbances, members=members if spec.rules.family else (),
                             track_pitch=s.track_pitch, input_blocks=s.input_blocks, output_blocks=s.output_blocks,
                             floors=_floors(spec.rules), integral="auto" if given is None else bool(given),
                             integrator_ratio=spec.rules.integrator_ratio)
    except (DvscError, np.linalg.LinAlgError) as exc:
        raise DesignFileError(spec.path, [f"{spec.path}: rules: no robust design: {_first_line(exc)}"]) from exc


def optimize_design(chk: Any, members: list, rules: Any, baseline: Any, say: Callable[[str], None]) -> Any:
    """``[optimize]``: the PES-optimal search (:func:`dvsc.pipeline.optimize.pes_search`).

    Parameters
    ----------
    chk : CheckResult
    members : list of dvsc.pipeline.FamilyMember
    rules : RulesDesign or None
        Its ``(alpha, rho_relative)`` seeds the search.
    baseline : BaselineController or None
    say : callable

    Returns
    -------
    dvsc.pipeline.optimize_result.PesSearchResult

    Raises
    ------
    DesignFileError
        No ``[[disturbances]]``, or the search fails.
    """
    from ..pipeline.optimize import pes_search  # design-time only

    spec = chk.spec
    _need_disturbances(chk, "optimize")
    say("searching the PES-optimal design (issue 11)")
    s = chk.servo
    seed = (rules.alpha, rules.rho_relative) if rules is not None else None
    try:
        return pes_search(chk.plant, s.disturbances, members=members, track_pitch=s.track_pitch, baseline=baseline,
                          seed=seed, input_blocks=s.input_blocks, output_blocks=s.output_blocks,
                          **spec.optimize.pes_search_kwargs())
    except (DvscError, np.linalg.LinAlgError) as exc:
        raise DesignFileError(spec.path, [f"{spec.path}: optimize: the search failed: {_first_line(exc)}"]) from exc


def layer_warnings(loop: Any, phi: float) -> tuple[str, ...]:
    """Issue 11.1 for every design: is the boundary layer ``phi`` thinner than the noise on ``S``?

    Parameters
    ----------
    loop : dvsc.analysis.servo.ServoLoop
        The DVSC loop as implemented, with the disturbance models.
    phi : float

    Returns
    -------
    tuple of str
        :func:`dvsc.pipeline.rules.layer_check`'s warnings (empty when the layer is wide enough or the
        statistics cannot be computed).
    """
    try:
        from ..pipeline import rules  # design-time only

        return tuple(rules.layer_check(phi, rules.sliding_statistics(loop)).warnings)
    except (DvscError, ValueError, np.linalg.LinAlgError, ImportError):
        return ()
