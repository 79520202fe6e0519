"""Checks across sections of a design file that need no numerics.

Run by :func:`dvsc.project.schema.parse_design` after each section passed
its own model, with whatever sections are valid (a check that needs the
plant's order is skipped while ``[plant]`` has problems of its own, so one
mistake gives one message). Each check returns messages in the file's terms;
:func:`cross_checks` also expands ``[family]`` and ``[sweep]`` once their
sizes are known to be within the limits.
"""

from __future__ import annotations

import math
from typing import Any

from .schema_base import LIMITS
from .schema_family import SweepSpec, expand_family, expand_sweep
from .schema_checks_servo import servo_checks
from .schema_messages import near, show

__all__ = ["cross_checks", "simulation_memory_mb"]

#: Two poles count as a conjugate pair / alpha counts as placed when this close (relative).
_POLE_MATCH = 1e-9


def _size(v: Any) -> tuple[str, int, int | None]:
    """``("scalar"|"diagonal"|"matrix", rows, cols)`` of a weight or noise-input value."""
    if isinstance(v, float):
        return "scalar", 1, None
    if v and isinstance(v[0], tuple):
        return "matrix", len(v), len(v[0])
    return "diagonal", len(v), len(v)


def _target(t: Any, n: int, ts: float, raw: dict) -> list[str]:
    out = []
    G = t.G
    q = 1
    if G != "input":
        kind, rows, cols = _size(G)
        if kind == "diagonal" and rows != n:
            out.append(f"target.G = {show(raw.get('G'))}: expected the noise input matrix G: 'input' (noise at the plant input, "
                       f"G = B), a diagonal list (one entry per design state) with {n} entries (got {rows})")
        elif kind == "matrix" and rows != n:
            out.append(f"target.G = {show(raw.get('G'))}: expected the noise input matrix G with one row per "
                       f"design state: {n} rows (got {rows})")
        q = rows if kind == "diagonal" else (cols or 1)
    if t.method == "kalman" and not isinstance(t.Q, float):
        kind, rows, cols = _size(t.Q)
        if rows != q or (kind == "matrix" and cols != q):
            out.append(f"target.Q = {show(raw.get('Q'))}: expected the process noise weight Q with {q} "
                       f"{'entries' if kind == 'diagonal' else 'rows and columns'} (one per column of G)")
    if t.method == "crossover" and t.crossover >= math.pi / ts:
        out.append(f"target.crossover = {t.crossover!r}: expected a crossover below the Nyquist frequency "
                   f"pi/plant.ts = {math.pi / ts:.6g} rad/s")
    return out


def _hyperplane(h: Any, n: int, ts: float, dvsc: Any) -> list[str]:
    out = []
    if h.method == "lqr" and not isinstance(h.Qd, float):
        kind, rows, cols = _size(h.Qd)
        if rows != n or (kind == "matrix" and cols != n):
            out.append(f"hyperplane.Qd: has {rows} {'entries' if kind == 'diagonal' else 'rows'}; the design model has "
                       f"{n} states")
    if h.method == "placement":
        shown = [[q.real, q.imag] if q.imag else q.real for q in h.poles]
        if len(h.poles) not in (n, n - 1):
            out.append(f"hyperplane.poles = {show(shown)}: expected {n} poles (one per design state; the real one at "
                       f"dvsc.alpha may be left out, then {n - 1})")
        elif dvsc is not None and dvsc.alpha is not None and len(h.poles) == n:
            a = dvsc.alpha
            zp = [complex(math.exp(q.real * ts) * math.cos(q.imag * ts), math.exp(q.real * ts) * math.sin(q.imag * ts))
                  if h.domain == "s" else q for q in h.poles]
            if not any(abs(q - a) <= _POLE_MATCH * max(1.0, abs(a)) and q.imag == 0 for q in zp):
                out.append(f"hyperplane.poles: none of the {n} poles is the real sliding eigenvalue dvsc.alpha = {a:g} "
                           "(placement makes alpha a closed-loop pole, eq. 2.37); include it, or give one pole fewer "
                           "and it is added")
    return out


def _observer_order(o: Any) -> int | None:
    """Disturbance states of the augmented observer (None when only the library knows: windage)."""
    if o.augmentation == "bias":
        return 1
    if o.augmentation == "disturbance-state":
        d = o.disturbance
        return len(d.den) - 1 if d.kind == "tf" else (len(d.A) if d.kind == "ss" else None)
    return 0


def simulation_memory_mb(n_design: int, n_observer: int, samples: int) -> float:
    """Estimated memory (MB) of one simulated scenario's recorded signals.

    Each step records the plant and observer states and about eight scalar
    signals (time, output, set point, control, sliding variable, disturbance
    and its estimate, inside-layer flag), 8 bytes each; :data:`LIMITS`
    ``["memory_mb"]`` caps it.

    Parameters
    ----------
    n_design, n_observer : int
        Plant and observer states.
    samples : int
        Simulation steps.

    Returns
    -------
    float
        Megabytes (1e6 bytes).

    Examples
    --------
    >>> round(simulation_memory_mb(5, 5, 2_000_000))
    288
    """
    return samples * (n_design + n_observer + 8) * 8 / 1e6


def _scenarios(scenarios: tuple, plant: Any, observer: Any) -> list[str]:
    out = []
    n = plant.n_design if plant is not None else None
    q = _observer_order(observer) if observer is not None else 0
    for i, s in enumerate(scenarios):
        kp = f"scenarios[{i}]"
        if plant is None:
            continue
        steps = s.duration / plant.ts
        if steps > LIMITS["samples"]:
            out.append(f"{kp}.duration = {s.duration!r}: expected at most {LIMITS['samples']:.0e} samples "
                       f"({LIMITS['samples'] * plant.ts:g} s at plant.ts = {plant.ts:g}); this is {steps:.3g}")
        elif steps < 2:
            out.append(f"{kp}.duration = {s.duration!r}: expected at least two samples ({2 * plant.ts:g} s)")
        else:
            mb = simulation_memory_mb(n, n + (q or 0), int(round(steps)))
            if mb > LIMITS["memory_mb"]:
                out.append(f"{kp}.duration = {s.duration!r}: the run would record about {mb:.0f} MB "
                           f"({int(round(steps))} steps of {n + n + (q or 0) + 8} values); at most {LIMITS['memory_mb']} MB")
        if s.kind == "initial" and s.initial_state is not None and len(s.initial_state) != n:
            out.append(f"{kp}.initial_state = {show(list(s.initial_state))}: expected the initial plant state (one entry "
                       f"per design state) with {n} entries (got {len(s.initial_state)})")
    return out


def _observer(o: Any, n: int) -> list[str]:
    q = _observer_order(o)
    if o.poles is not None and q is not None and len(o.poles) != n + q:
        return [f"observer.poles: has {len(o.poles)} poles; the augmented observer has {n + q} states "
                f"({n} plant + {q} disturbance)"]
    return []


def _work(got: dict, family: Any, sweep: SweepSpec | None) -> list[str]:
    """The simulation steps one command is asked for, against ``LIMITS["simulated_steps"]``."""
    plant = got.get("plant")
    scen = got.get("scenarios")
    if plant is None or scen is None:
        return []
    steps = {s.name: s.duration / plant.ts for s in scen}
    out = []
    if family is not None:
        names = family.scenarios if family.scenarios is not None else tuple(steps)
        total = len(family.members) * sum(steps.get(nm, 0.0) for nm in names)
        if total > LIMITS["simulated_steps"]:
            out.append(f"family: {len(family.members)} members x {', '.join(names)} = {total:.3g} simulation steps; at "
                       f"most {LIMITS['simulated_steps']:.0e} (fewer members, shorter or fewer family.scenarios)")
    if sweep is not None and sweep.scenario in steps:
        total = len(sweep.alpha) * len(sweep.rho) * steps[sweep.scenario]
        if total > LIMITS["simulated_steps"]:
            out.append(f"sweep: {len(sweep.alpha) * len(sweep.rho)} designs x scenario {sweep.scenario!r} = {total:.3g} "
                       f"simulation steps; at most {LIMITS['simulated_steps']:.0e}")
    return out


def cross_checks(got: dict, doc: dict) -> tuple[dict, list[str]]:
    """Checks between the valid sections ``got`` (see the module docstring).

    Parameters
    ----------
    got : dict
        Section name -> validated section, for the sections without problems.
    doc : dict
        The parsed file (scenario names are read from it when ``[[scenarios]]`` itself has problems).

    Returns
    -------
    (dict, list of str)
        ``{"family": FamilySpec | None, "sweep": SweepSpec | None, "campaign": CampaignSpec | None}`` and the
        problems.
    """
    plant = got.get("plant")
    ts = plant.ts if plant is not None else None
    n = plant.n_design if plant is not None else None
    problems: list[str] = []
    if plant is not None and "target" in got:
        problems += _target(got["target"], n, ts, doc["target"])
    if plant is not None and "hyperplane" in got:
        problems += _hyperplane(got["hyperplane"], n, ts, got.get("dvsc"))
    if plant is not None and "observer" in got:
        problems += _observer(got["observer"], n)
    raw = doc.get("scenarios", [])
    names = None
    if isinstance(raw, list):  # names from the file itself, so they are checked even if a scenario has problems
        names = []
        for i, x in enumerate(raw):
            nm = x.get("name") if isinstance(x, dict) else None
            if isinstance(nm, str) and nm in names:
                problems.append(f"scenarios[{i}].name = {nm!r}: expected a name not used by another scenario")
            elif isinstance(nm, str):
                names.append(nm)
    if "scenarios" in got:
        problems += _scenarios(got["scenarios"], plant, got.get("observer"))
    family = None
    if got.get("family") is not None:
        family, fam_problems = expand_family(got["family"], plant, names)
        problems += [f"{k}{' ' if m.startswith('=') else ': '}{m}" for k, m in fam_problems]
    sweep = None
    if got.get("sweep") is not None:
        t = got["sweep"]
        dv = got.get("dvsc")
        if dv is not None and dv.alpha is None:
            problems.append(f"sweep: sweeping alpha needs dvsc.alpha among the three given DVSC parameters (given: "
                            f"{', '.join(dv.given)}); the other two are kept and the rest re-solved for each alpha")
        if t.scenario is not None and names is not None and t.scenario not in names:
            problems.append(f"sweep.scenario = {t.scenario!r}: expected one of the scenario names{near(t.scenario, names)}: "
                            f"{', '.join(names) or 'none defined'}")
        else:
            sweep = expand_sweep(t)
    problems += _work(got, family, sweep)
    problems += servo_checks(got)
    campaign = None
    if got.get("campaign") is not None:
        from .schema_campaign import check_campaign

        campaign, more = check_campaign(got["campaign"], got, names, family)
        problems += more
    return {"family": family, "sweep": sweep, "campaign": campaign}, problems
