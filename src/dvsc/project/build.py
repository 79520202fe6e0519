"""From a validated design file to the plain objects of :mod:`dvsc.pipeline`.

The pipeline takes arrays and numbers (a :class:`~dvsc.pipeline.SampledPlant`,
weights, rho lists), so that the thesis examples and the design files run
the same design steps. This module is the only place that knows both: it
turns each section of a :class:`~dvsc.project.schema.DesignSpec` into the
pipeline's arguments, and a ``[family]`` member's key paths into a changed
plant section (:func:`perturb`).

The plant sampling goes through :mod:`dvsc.pipeline.plant` only (no
python-control, no numba), because :func:`dvsc.project.check_file` builds
the plant too and must start fast; the design steps import the rest of the
pipeline when they run.
"""

from __future__ import annotations

import dataclasses
import math
import re
from typing import Any

import numpy as np

from .. import models as M
from ..errors import InputError
from ..lti import tf2ss
from .schema_plant import ModeSpec, model_parameter_defaults

__all__ = ["plant_of", "perturb", "family_members", "scale_gain", "target_kwargs", "hyperplane_kwargs", "scenario_of",
           "disturbance_system", "observer_kwargs", "frequency_kwargs"]

_IDX = re.compile(r"\[(\d+)\]")


def _units(p: Any) -> dict[str, Any]:
    return {"tpi": p.tpi, "output_unit": p.output_unit, "input_unit": p.input_unit}


def plant_of(p: Any) -> Any:
    """The sampled design model of a ``[plant]`` section (exact ZOH, exact fractional input delay).

    Parameters
    ----------
    p : ModelPlant, TfPlant, SsPlant or ModesPlant
        A validated plant section.

    Returns
    -------
    dvsc.pipeline.SampledPlant

    Raises
    ------
    DvscError
        What the sampling raises (a model the library refuses).
    """
    from ..pipeline import plant as P  # not at the top: `import dvsc.pipeline` costs ~1.9 s CPU (check must start fast)

    if p.kind == "model":
        return P.model_plant(p.model, dict(p.parameters), ts=p.ts, input_delay=p.input_delay, **_units(p))
    if p.kind == "tf":
        kw = {} if p.time == "discrete" else {"input_delay": p.input_delay}
        return P.plant_from_tf(p.num, p.den, ts=p.ts, time=p.time, **kw, **_units(p))
    if p.kind == "ss":
        A, B, C, D = (np.array(getattr(p, k), float) for k in "ABCD")
        if p.time == "discrete":
            return P.discrete_plant(A, B, C, D, ts=p.ts, **_units(p))
        return P.sample_plant(A, B, C, D, ts=p.ts, input_delay=p.input_delay, **_units(p))
    modes = [(m.gain, m.frequency_hz, m.damping) for m in p.modes]
    return P.plant_from_modes(modes, ts=p.ts, input_delay=p.input_delay, **_units(p))


def perturb(p: Any, changes: dict[str, float], how: str) -> Any:
    """A copy of plant section ``p`` with key-path values changed (``relative``: multiplied; ``absolute``: replaced).

    Key paths as in ``[family]``: ``plant.parameters.J``, ``plant.modes[1].frequency_hz``,
    ``plant.num[0]``, ``plant.A[3][1]``, ``plant.input_delay``; then the named factors
    of ``[family.factors]`` (always relative: ``frequency``, ``damping``, ``mode_gain``
    on every flexible mode, ``delay``, ``modes[i].frequency`` ...; ``loop_gain`` is
    applied to the sampled plant by :func:`family_members`). The copy is validated
    like the file's own plant.

    Parameters
    ----------
    p : PlantSpec
        The nominal plant section.
    changes : dict
        Key path -> value.
    how : {"relative", "absolute"}

    Returns
    -------
    PlantSpec

    Raises
    ------
    pydantic.ValidationError
        A change that makes the plant invalid (the family checks refuse these first).
    """
    kw: dict[str, Any] = {}
    params = dict(p.parameters) if p.kind == "model" else {}
    modes = [dataclasses.asdict(m) for m in p.modes]
    arrays: dict[str, Any] = {}

    def new(old: float, v: float) -> float:
        return old * v if how == "relative" else v

    factors = {k: v for k, v in changes.items() if not k.startswith("plant.")}
    for path, v in changes.items():
        if path in factors:
            continue
        rest = path.removeprefix("plant.")
        if rest == "input_delay":
            kw["input_delay"] = new(p.input_delay, v)
        elif rest.startswith("parameters."):
            name = rest.split(".", 1)[1]
            params[name] = new(params.get(name, model_parameter_defaults(p.model)[name]), v)
        elif rest.startswith("modes["):
            i = int(_IDX.findall(rest)[0])
            key = rest.split(".", 1)[1]
            modes[i][key] = new(modes[i][key], v)
        else:
            name = rest.split("[", 1)[0]
            idx = [int(x) for x in _IDX.findall(rest)]
            if name not in arrays:
                src = getattr(p, name)
                arrays[name] = [list(r) for r in src] if name in "ABC" else list(src)
            if name in ("num", "den"):
                arrays[name][idx[0]] = new(arrays[name][idx[0]], v)
            else:
                arrays[name][idx[0]][idx[1]] = new(arrays[name][idx[0]][idx[1]], v)
    for name, v in factors.items():
        if name == "delay":
            kw["input_delay"] = kw.get("input_delay", p.input_delay) * v
        elif name in ("frequency", "damping", "mode_gain"):
            key = {"frequency": "frequency_hz", "damping": "damping", "mode_gain": "gain"}[name]
            for m in modes:
                if m["frequency_hz"] > 0:
                    m[key] *= v
        elif name.startswith("modes["):
            i = int(_IDX.findall(name)[0])
            key = {"frequency": "frequency_hz", "damping": "damping", "gain": "gain"}[name.split(".", 1)[1]]
            modes[i][key] *= v
    if p.kind == "model":
        kw["parameters"] = params
    if p.kind == "modes":
        kw["modes"] = tuple(ModeSpec(**m) for m in modes)
    for k, a in arrays.items():
        kw[k] = tuple(tuple(r) for r in a) if k in "ABC" else tuple(a)
    return dataclasses.replace(p, **kw)


def family_members(spec: Any) -> list[Any]:
    """The ``[family]`` members as :class:`dvsc.pipeline.FamilyMember` (each plant sampled like the nominal).

    Parameters
    ----------
    spec : DesignSpec
        A file with a ``[family]``.

    Returns
    -------
    list of dvsc.pipeline.FamilyMember
    """
    from ..pipeline.family import FamilyMember  # design-time only (start-up budget of the check path)

    fam = spec.family
    return [FamilyMember(m.name, scale_gain(plant_of(perturb(spec.plant, m.changes, fam.perturb)),
                                            m.changes.get("loop_gain", 1.0)), dict(m.changes))
            for m in fam.members]


def scale_gain(plant: Any, gain: float) -> Any:
    """The sampled plant with its output (and its continuous model's) multiplied by ``gain`` (``loop_gain``).

    Parameters
    ----------
    plant : dvsc.pipeline.SampledPlant
    gain : float

    Returns
    -------
    dvsc.pipeline.SampledPlant
    """
    if gain == 1.0:
        return plant
    c = plant.continuous
    cont = None if c is None else dataclasses.replace(c, C=c.C * gain, D=c.D * gain)
    return dataclasses.replace(plant, C=plant.C * gain, D=plant.D * gain, continuous=cont)


def _weight(v: Any) -> Any:
    """A schema weight (number, diagonal tuple, matrix) as the pipeline takes it."""
    if isinstance(v, float):
        return v
    if v and isinstance(v[0], tuple):
        return np.array(v, float)
    return list(v)


def target_kwargs(t: Any) -> dict[str, Any]:
    """Keyword arguments of :func:`dvsc.pipeline.design_target` for a ``[target]`` section.

    Parameters
    ----------
    t : KalmanTarget or CrossoverTarget

    Returns
    -------
    dict
    """
    G = t.G if t.G == "input" else _weight(t.G)
    if t.method == "kalman":
        return {"method": "kalman", "G": G, "Q": _weight(t.Q), "R": t.R}
    return {"method": "crossover", "G": G, "crossover": t.crossover}


def hyperplane_kwargs(h: Any, rhos: Any = None) -> dict[str, Any]:
    """Keyword arguments of :func:`dvsc.pipeline.design_hyperplanes` (``rhos`` overrides a qLTR list).

    Parameters
    ----------
    h : QltrHyperplane, LqrHyperplane or PlacementHyperplane
    rhos : sequence of float, optional

    Returns
    -------
    dict
    """
    if h.method == "qltr":
        return {"method": "qltr", "rhos": list(rhos if rhos is not None else h.rho), "lqr_method": h.lqr_method}
    if h.method == "lqr":
        return {"method": "lqr", "Qd": _weight(h.Qd), "R": h.R, "lqr_method": h.lqr_method}
    return {"method": "placement", "poles": list(h.poles), "domain": h.domain}


def frequency_kwargs(f: Any) -> dict[str, Any]:
    """Keyword arguments of :func:`dvsc.pipeline.frequency_grid` for ``[frequency]``."""
    return {"w_min": f.w_min, "w_max": f.w_max, "points": f.points}


def disturbance_system(m: Any, ts: float, *, for_noise: bool = False) -> Any:
    """A disturbance model section as a system: ``(A, B, C, D)`` (continuous) or a discrete python-control system.

    Parameters
    ----------
    m : WindageModel, TfModel or SsModel
    ts : float
        Sample time (for a discrete model).
    for_noise : bool
        A noise shaping filter (:class:`dvsc.simulate.ShapedNoise` takes continuous matrices).

    Returns
    -------
    tuple or control.StateSpace
    """
    if m.kind == "windage":
        A, B, C, D = M.windage_matrices(M.WindageParameters(**m.parameters))
        time = "continuous"
    elif m.kind == "tf":
        A, B, C, D = tf2ss(m.num, m.den)
        time = m.time
    else:
        A, B, C, D = (np.array(getattr(m, k), float) for k in "ABCD")
        time = m.time
    if for_noise and time != "continuous":
        raise InputError("a noise shaping filter (model) must be continuous (time = 'continuous')")
    if for_noise:
        return (A, B, C, D)
    import control  # ~1 s to import; only the design path needs it (the observer design imports it anyway)

    return control.ss(A, B, C, D) if time == "continuous" else control.ss(A, B, C, D, ts)


def observer_kwargs(o: Any, ts: float) -> dict[str, Any]:
    """Keyword arguments of :func:`dvsc.pipeline.design_observer` for ``[observer]``.

    Parameters
    ----------
    o : PlainObserver, BiasObserver or DisturbanceStateObserver
    ts : float

    Returns
    -------
    dict
    """
    kw: dict[str, Any] = {"augmentation": o.augmentation}
    if o.augmentation != "none":
        kw.update(poles=None if o.poles is None else list(o.poles), disturbance_weight=o.disturbance_weight)
    if o.augmentation == "disturbance-state":
        kw["disturbance"] = disturbance_system(o.disturbance, ts)
    return kw


def _signal(sig: Any) -> Any:
    from .. import simulate as S  # design-time only: dvsc.simulate imports numba

    if sig.kind == "bias":
        return S.Bias(sig.value)
    if sig.kind == "sinusoids":
        return S.Sinusoids(sig.amplitudes, sig.frequencies_hz, tuple(math.radians(p) for p in sig.phases_deg))
    if sig.model is None:
        return S.WhiteNoise(sig.std, seed=sig.seed)
    return S.ShapedNoise(disturbance_system(sig.model, 0.0, for_noise=True), rms=sig.std, seed=sig.seed)


def scenario_of(s: Any) -> Any:
    """A ``[[scenarios]]`` entry as a :class:`dvsc.pipeline.Scenario` (disturbances as dvsc.simulate signals).

    Parameters
    ----------
    s : StepScenario, SeekScenario or InitialScenario

    Returns
    -------
    dvsc.pipeline.Scenario
    """
    from .. import simulate as S  # design-time only: dvsc.simulate imports numba
    from ..pipeline.scenarios import Scenario, Trajectory  # design-time only (start-up budget)

    dist = None
    for sig in s.disturbances:
        d = _signal(sig)
        dist = d if dist is None else dist + d
    noise = None if s.sensor_noise is None else S.WhiteNoise(s.sensor_noise.std, seed=s.sensor_noise.seed)
    kw: dict[str, Any] = {"disturbance": dist, "sensor_noise": noise, "settle_tolerance": s.settle_tolerance}
    if s.kind in ("step", "seek"):
        kw["amplitude"] = s.amplitude
    if s.kind == "seek":
        t = s.trajectory
        kw["trajectory"] = Trajectory(t.zeta, t.wn, t.tau)
    if s.kind == "initial":
        kw["initial_state"] = s.initial_state
        kw["initial_output"] = s.initial_output
    return Scenario(s.name, s.kind, s.duration, **kw)
