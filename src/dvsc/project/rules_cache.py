"""THE DVSC of a file with ``[rules]``: designed once by ``dvsc design``, reused by ``simulate`` and ``export``.

The controller that ``dvsc design`` scores, ``dvsc simulate`` runs and
``dvsc export`` writes is :func:`controller_of` the design of
:func:`dvsc.project.rules_run.rules_design` on the file's ``[family]``
members (as ``dvsc design`` without ``--no-family``). The robust rules
design it on a reduced model with automatic notches after a search of about
a minute, so it cannot be rebuilt from a few choices: the design cache
(:mod:`dvsc.project.cache`, field ``"rules"`` of the block, also in
``design.json``) holds the implemented controller itself - every array with
its shape, every number at ``repr`` precision - so a reused controller is
bit for bit the designed one. A stored controller is checked when loaded
(field set, shapes, finite numbers, the file's sample time); one that fails,
or a cache file that is not JSON, is ignored with a note and the controller
designed again.
"""

from __future__ import annotations

import dataclasses
import math
from typing import Any, Callable, NamedTuple

import numpy as np

__all__ = ["RULES", "ROBUST_RULES", "RULES_FORMAT", "RulesController", "controller_of", "design_controller",
           "pack", "unpack", "design_entry", "obtain"]

#: The design of a file with ``[rules]`` (``robust = false`` / ``true``), as ``controller.json`` says it.
RULES = "[rules] (issue 11)"
ROBUST_RULES = "[rules] robust = true (reduced design model, automatic notches)"
#: Version of the ``"rules"`` entry; bump it when its content or meaning changes.
RULES_FORMAT = 1


class RulesController(NamedTuple):
    """The rules' DVSC controller of a file and where it came from.

    Attributes
    ----------
    controller : ImplementedController
    rho : float
    design : str
        :data:`RULES` or :data:`ROBUST_RULES`.
    source : str
        ``computed`` or the cache / ``design.json`` it was read from.
    notes : tuple of str
        Why a stored controller was not used.
    """

    controller: Any
    rho: float
    design: str
    source: str
    notes: tuple = ()


def _c_order(obj: Any) -> Any:
    """``obj`` with every array a C-ordered copy, recursively: a stored controller is rebuilt C-ordered, and
    numpy sums a product of an F-ordered or strided matrix in another order (a last-bit difference in the
    exported C constants otherwise)."""
    ch = {}
    for f in dataclasses.fields(obj):
        v = getattr(obj, f.name)
        if isinstance(v, np.ndarray):
            ch[f.name] = np.array(v, dtype=float, order="C")
        elif dataclasses.is_dataclass(v):
            ch[f.name] = _c_order(v)
        elif isinstance(v, tuple) and v and all(dataclasses.is_dataclass(b) for b in v):
            ch[f.name] = tuple(_c_order(b) for b in v)
    return dataclasses.replace(obj, **ch)


def controller_of(chk: Any, rules: Any) -> tuple[Any, str]:
    """``(controller, design)``: a rules design as implemented, named ``"DVSC"`` (``servo_design`` runs it).

    The robust design's own controller (its reduced model, notches and observer form cannot be rebuilt
    around the file's plant); the plain design around the file's plant with its blocks, feedforward of the
    bias estimate when the observer has one. Its arrays are C-ordered copies, as :func:`unpack` rebuilds them.
    """
    if hasattr(rules, "removed"):
        return _c_order(dataclasses.replace(rules.controller, name="DVSC")), ROBUST_RULES
    from ..pipeline import servo as SV  # design-time only

    k = SV.dvsc_controller(chk.plant, rules.G, rules.parameters, rules.observer, feedforward=bool(np.any(
        rules.observer.observer.d_row != 0)), switching=chk.spec.dvsc.switching, setup=chk.servo, name="DVSC")
    return _c_order(k), RULES


def design_controller(chk: Any, say: Callable[[str], None]) -> tuple[Any, float, str]:
    """``(controller, rho, design)`` designed now, on the family members ``dvsc design`` uses by default."""
    from .build import family_members
    from .rules_run import rules_design

    spec = chk.spec
    rules = rules_design(chk, family_members(spec) if spec.family is not None else [], say)
    k, which = controller_of(chk, rules)
    return k, float(rules.rho), which


# ----------------------------------------------------------------------------
# the stored form
# ----------------------------------------------------------------------------
class _Bad(ValueError):
    """A stored controller that fails its checks."""


def _array(x: Any) -> dict:
    a = np.asarray(x, dtype=float)
    return {"shape": list(a.shape), "data": a.ravel().tolist()}  # the shape: an empty (0, 1) stays (0, 1)


def _fields(obj: Any) -> dict:
    from .._json import jsonable

    return {f.name: (_array(v) if isinstance(v, np.ndarray) else jsonable(v))
            for f in dataclasses.fields(obj) for v in (getattr(obj, f.name),)}


def pack(k: Any, rho: float, design: str) -> dict:
    """The ``"rules"`` entry of the cache block: the implemented controller, field by field."""
    d = _fields(k)
    d["law"], d["observer"] = _fields(k.law), _fields(k.observer)
    d["input_blocks"] = [_fields(b) for b in k.input_blocks]
    d["output_blocks"] = [_fields(b) for b in k.output_blocks]
    return {"format": RULES_FORMAT, "design": design, "rho": float(rho), "controller": d}


def _number(v: Any, what: str) -> float:
    if isinstance(v, bool) or not isinstance(v, (int, float)) or not math.isfinite(v):
        raise _Bad(f"{what} is not a finite number")
    return float(v)


def _arr(d: dict, key: str, shape: tuple, what: str) -> np.ndarray:
    v = d.get(key)
    if not isinstance(v, dict) or set(v) != {"shape", "data"} or not isinstance(v["data"], list):
        raise _Bad(f"{what}.{key} is not a stored array")
    sh = v["shape"]
    if not isinstance(sh, list) or len(sh) != len(shape) or any(isinstance(s, bool) or not isinstance(s, int)
                                                                 or s < 0 for s in sh):
        raise _Bad(f"{what}.{key} has shape {sh!r}; expected {len(shape)} dimension(s)")
    if any(want is not None and s != want for s, want in zip(sh, shape)):
        raise _Bad(f"{what}.{key} has shape {tuple(sh)}; expected {tuple('any' if w is None else w for w in shape)}")
    vals = [_number(x, f"an entry of {what}.{key}") for x in v["data"]]
    if len(vals) != math.prod(sh):
        raise _Bad(f"{what}.{key}: {len(vals)} values for shape {tuple(sh)}")
    return np.array(vals, dtype=float).reshape(sh)


def _names(d: dict, key: str, n: int, what: str) -> tuple:
    v = d.get(key)
    if not isinstance(v, list) or len(v) != n or not all(isinstance(s, str) for s in v):
        raise _Bad(f"{what}.{key} is not a list of {n} name(s)")
    return tuple(v)


def _text(d: dict, key: str, what: str, allowed: tuple | None = None) -> str:
    v = d.get(key)
    if not isinstance(v, str) or (allowed is not None and v not in allowed):
        raise _Bad(f"{what}.{key} = {v!r}" + ("" if allowed is None else f"; expected one of {', '.join(allowed)}"))
    return v


def _keys(d: Any, cls: type, what: str) -> dict:
    want = {f.name for f in dataclasses.fields(cls)}
    if not isinstance(d, dict) or set(d) != want:
        raise _Bad(f"{what}: not the fields of a {cls.__name__}")
    return d


def _block(d: Any, ts: float, what: str) -> Any:
    from ..design.blocks import FixedBlock

    _keys(d, FixedBlock, what)
    n = _arr(d, "A", (None, None), what).shape[0]
    A = _arr(d, "A", (n, n), what)
    if _number(d["ts"], f"{what}.ts") != ts:
        raise _Bad(f"{what}.ts is not the controller's sample time")
    if not isinstance(d["parameters"], dict):
        raise _Bad(f"{what}.parameters is not a table")
    return FixedBlock(A, _arr(d, "B", (n, 1), what), _arr(d, "C", (1, n), what), _arr(d, "D", (1, 1), what), ts,
                      _arr(d, "num", (None,), what), _arr(d, "den", (None,), what), _text(d, "kind", what),
                      _text(d, "name", what), d["parameters"])


def _controller(d: Any, ts: float) -> Any:
    from ..design.implemented import DvscLaw, ImplementedController, ObserverModel

    w = "controller"
    _keys(d, ImplementedController, w)
    n = _arr(d, "A", (None, None), w).shape[0]
    ni, no = len(d["inputs"]) if isinstance(d["inputs"], list) else -1, \
        len(d["outputs"]) if isinstance(d["outputs"], list) else -1
    if _number(d["ts"], "controller.ts") != ts:
        raise _Bad(f"controller.ts = {d['ts']!r} is not the file's sample time {ts!r}")
    law = _keys(d["law"], DvscLaw, "law")
    m = _arr(law, "A", (None, None), "law").shape[0]
    kk, phi = _number(law["K"], "law.K"), _number(law["phi"], "law.phi")
    if kk <= 0 or phi <= 0:
        raise _Bad("law.K and law.phi must be positive")
    lw = DvscLaw(_arr(law, "A", (m, m), "law"), _arr(law, "B", (m, 1), "law"), _arr(law, "G", (m,), "law"), kk, phi,
                 _number(law["alpha"], "law.alpha"), _text(law, "switching", "law", ("sat", "sgn")),
                 _number(law["GB"], "law.GB"), _arr(law, "F", (1, m), "law"))
    ob = _keys(d["observer"], ObserverModel, "observer")
    na = _arr(ob, "A", (None, None), "observer").shape[0]
    if ob["n_x"] != m:
        raise _Bad(f"observer.n_x = {ob['n_x']!r} is not the law's {m} states")
    o = ObserverModel(_arr(ob, "A", (na, na), "observer"), _arr(ob, "B", (na, 1), "observer"),
                      _arr(ob, "C", (1, na), "observer"), _arr(ob, "H", (na,), "observer"),
                      None if ob["M"] is None else _arr(ob, "M", (na,), "observer"),
                      _text(ob, "form", "observer", ("prediction", "current")), _text(ob, "augmentation", "observer"),
                      m, _arr(ob, "d_row", (na,), "observer"))
    if o.form == "current" and o.M is None:
        raise _Bad("observer: the current form without its gain M")
    ref = _text(d, "reference", w, ("none", "error", "model"))
    Ar = None if d["A_ref"] is None else _arr(d, "A_ref", (m, m), w)
    Br = None if d["B_ref"] is None else _arr(d, "B_ref", (m, 1), w)
    if (ref == "model") != (Ar is not None and Br is not None):
        raise _Bad("controller: the reference model does not match reference = " + repr(ref))
    if d["inputs"] not in (["y"], ["y", "r"]) or not isinstance(d["outputs"], list) or d["outputs"][:2] != ["u", "S"]:
        raise _Bad("controller: not the inputs [y(, r)] and outputs [u, S, ...] of a DVSC controller")
    for key in ("input_blocks", "output_blocks"):
        if not isinstance(d[key], list):
            raise _Bad(f"controller.{key} is not a list")
    if not isinstance(d["feedforward"], bool):
        raise _Bad("controller.feedforward is not true / false")
    return ImplementedController(
        _arr(d, "A", (n, n), w), _arr(d, "B", (n, ni), w), _arr(d, "C", (no, n), w), _arr(d, "D", (no, ni), w), ts,
        _names(d, "inputs", ni, w), _names(d, "outputs", no, w), _names(d, "states", n, w), lw, o,
        d["feedforward"], ref, Ar, Br,
        tuple(_block(b, ts, f"input_blocks[{i}]") for i, b in enumerate(d["input_blocks"])),
        tuple(_block(b, ts, f"output_blocks[{i}]") for i, b in enumerate(d["output_blocks"])),
        _text(d, "observer_input", w, ("plant", "law")), _text(d, "name", w), _arr(d, "Bv", (n, 1), w),
        _arr(d, "Dv", (no, 1), w), _text(d, "conventions", w))


def unpack(entry: Any, ts: float) -> tuple[Any, float, str]:
    """``(controller, rho, design)`` from a ``"rules"`` entry, checked (module docstring).

    Parameters
    ----------
    entry : dict
        As written by :func:`pack`.
    ts : float
        The file's sample time (the controller's must be it).

    Returns
    -------
    tuple

    Raises
    ------
    ValueError
        The entry fails a check (the message says which).
    """
    if not isinstance(entry, dict) or entry.get("format") != RULES_FORMAT:
        raise _Bad(f"not a [rules] entry of format {RULES_FORMAT}")
    which = entry.get("design")
    if which not in (RULES, ROBUST_RULES):
        raise _Bad(f"design = {which!r} is not a rules design")
    rho = _number(entry.get("rho"), "rho")
    try:
        k = _controller(entry.get("controller"), float(ts))
    except (TypeError, KeyError, AttributeError) as exc:  # a field of the wrong type deep inside
        raise _Bad(f"controller: {type(exc).__name__}: {exc}") from exc
    return k, rho, which


def design_entry(run: Any, *, family: bool) -> dict | None:
    """The ``"rules"`` entry of ``dvsc design``'s run: the controller its servo evaluation scored.

    None without ``[rules]``, and when the family was skipped (``--no-family``): the rules then designed
    on the nominal plant alone, not the controller ``simulate`` and ``export`` use.
    """
    if run.rules is None or run.servo is None or not (family or run.check.spec.family is None):
        return None
    return pack(run.servo.controllers["DVSC"], run.rules.rho,
                ROBUST_RULES if hasattr(run.rules, "removed") else RULES)


def obtain(chk: Any, key: str, *, out: Any = None, design: Any = None,
           say: Callable[[str], None] = lambda s: None) -> RulesController:
    """The rules' DVSC of ``chk``: from ``--design`` / ``out/.cache`` when stored and sound, else designed
    (and stored under ``out``).

    Parameters
    ----------
    chk : CheckResult
    key : str
        :func:`dvsc.project.cache.file_hash` of the file.
    out : path, optional
    design : path, optional
        A ``design.json`` of this file (another file's is a DesignFileError).
    say : callable

    Returns
    -------
    RulesController
    """
    from . import cache

    entry, source, problem = cache.load_rules(key, out=out, design=design, file=chk.spec.path)
    notes = [problem] if problem else []
    if entry is not None:
        try:
            k, rho, which = unpack(entry, chk.plant.ts)
        except ValueError as exc:
            notes.append(f"the stored [rules] controller ({source}) was ignored: {exc}; designed again")
        else:
            say(f"[rules] controller: {source}")
            return RulesController(k, rho, which, source, ())
    for n in notes:
        say(n)
    say("designing the [rules] controller")
    k, rho, which = design_controller(chk, say)
    if out is not None:
        cache.store_rules(out, key, pack(k, rho, which))
    return RulesController(k, rho, which, "computed", tuple(notes))
