"""Cross-section checks of the servo sections that need no numerics (sizes, Nyquist, names).

Run by :func:`dvsc.project.schema_checks.cross_checks` with the valid
sections; each message names the key path in the file's terms. The checks
that need numbers (a block's poles, the tuned PID, the shaping filters, the
sample files) are in :mod:`dvsc.project.feasibility_servo`.
"""

from __future__ import annotations

from typing import Any

from .schema_servo import disturbance_names

__all__ = ["servo_checks"]


def _nyquist_blocks(blocks: tuple, key: str, ts: float) -> list[str]:
    out = []
    nyq = 0.5 / ts
    for i, b in enumerate(blocks):
        if b.kind in ("notch", "peak") and b.center_hz >= nyq:
            out.append(f"{key}[{i}].center_hz = {b.center_hz!r}: expected a centre frequency below the Nyquist "
                       f"frequency 1/(2 plant.ts) = {nyq:g} Hz")
    return out


def _disturbances(items: tuple, plant: Any) -> list[str]:
    out = []
    names = disturbance_names(items)
    for i, (d, nm) in enumerate(zip(items, names)):
        if d.name is not None and names.count(nm) > 1:
            out.append(f"disturbances[{i}].name = {nm!r}: expected a name no other disturbance uses (the tables "
                       "list each by name)")
        if plant is None:
            continue
        nyq = 0.5 / plant.ts
        if d.kind == "rro":
            for k, h in enumerate(d.harmonics):
                if h * d.spindle_hz >= nyq:
                    out.append(f"disturbances[{i}]: harmonic {h:g} of spindle_hz = {d.spindle_hz:g} is at "
                               f"{h * d.spindle_hz:g} Hz, at or above the Nyquist frequency {nyq:g} Hz; it would alias "
                               "(leave it out)")
                    break
        if d.kind == "psd" and d.freq_hz[0] >= nyq:
            out.append(f"disturbances[{i}].freq_hz: the table starts at {d.freq_hz[0]:g} Hz, at or above the "
                       f"Nyquist frequency {nyq:g} Hz: the loop sees none of it")
        if d.kind == "samples":
            if d.at == "input" and d.rate > 1 and plant.time == "discrete":
                out.append(f"disturbances[{i}].rate = {d.rate}: input samples at {d.rate} times the controller rate "
                           "need the continuous plant (plant.time = 'continuous') for the exact intersample "
                           "treatment; give a continuous plant or samples at the controller rate")
            if d.sample_rate_hz is not None:
                want = d.rate / plant.ts
                if abs(d.sample_rate_hz - want) > 1e-9 * want:
                    ratio = d.sample_rate_hz * plant.ts
                    hint = (f"; rate = {round(ratio)} would fit" if abs(ratio - round(ratio)) <= 1e-9 * ratio
                            and round(ratio) >= 1 else "; it is not an integer multiple of the controller rate")
                    out.append(f"disturbances[{i}].sample_rate_hz = {d.sample_rate_hz!r}: expected rate / plant.ts = "
                               f"{want:g} Hz (rate = {d.rate} samples per controller period of {plant.ts:g} s){hint}")
    return out


def _target(t: Any, items: tuple) -> list[str]:
    if t is None or t.method != "disturbances":
        return []
    kinds = [(d.kind, getattr(d, "at", None)) for d in items]
    force = any(k == "force" or (k in ("nrro", "psd") and at == "input") for k, at in kinds)
    meas = any(k == "sensor" or (k in ("nrro", "psd") and at == "output") for k, at in kinds)
    out = []
    if not force:
        out.append("target.method = 'disturbances': needs a random input disturbance in [[disturbances]] (kind = "
                   "'force', or 'nrro' / 'psd' with at = 'input') for the process noise Q")
    if not meas:
        out.append("target.method = 'disturbances': needs a random output or sensor disturbance in [[disturbances]] "
                   "(kind = 'sensor', or 'nrro' / 'psd' at the output) for the measurement noise R")
    return out


def servo_checks(got: dict) -> list[str]:
    """The servo cross-checks on the valid sections ``got`` (module docstring).

    Parameters
    ----------
    got : dict
        Section name -> validated section.

    Returns
    -------
    list of str
        Problems, each starting with its key path.
    """
    plant = got.get("plant")
    out: list[str] = []
    items = got.get("disturbances") or ()
    if plant is not None:
        out += _nyquist_blocks(got.get("blocks") or (), "blocks", plant.ts)
        bl = got.get("baseline")
        if bl is not None:
            out += _nyquist_blocks(bl.blocks, "baseline.blocks", plant.ts)
            if bl.kind == "pid" and bl.crossover_hz is not None and bl.crossover_hz >= 0.5 / plant.ts:
                out.append(f"baseline.crossover_hz = {bl.crossover_hz!r}: expected a crossover below the Nyquist "
                           f"frequency {0.5 / plant.ts:g} Hz")
            for k in ("zero_hz", "pole_hz", "lag_zero_hz", "lag_pole_hz", "prewarp_hz"):
                v = getattr(bl, k, None)
                if v is not None and v >= 0.5 / plant.ts:
                    out.append(f"baseline.{k} = {v!r}: expected a frequency below the Nyquist frequency "
                               f"{0.5 / plant.ts:g} Hz")
    if "disturbances" in got:
        out += _disturbances(items, plant)
        rates = sorted({d.rate for d in items if d.kind == "samples" and d.at == "input"})
        if len(rates) > 1:
            out.append(f"disturbances: input sample files at different rates {rates}; give them at one rate")
    sw = got.get("sweep")
    kinds = {s.name: s.kind for s in got.get("scenarios") or ()}
    if sw is not None and kinds.get(sw.scenario) == "track-following":
        out.append(f"sweep.scenario = {sw.scenario!r}: a 'track-following' scenario has no settling time; name a "
                   "step, seek or initial scenario")
    for i, s in enumerate(got.get("scenarios") or ()):
        if s.kind == "track-following" and not items:
            out.append(f"scenarios[{i}]: a 'track-following' scenario needs [[disturbances]] (it runs under them)")
    if "target" in got and "disturbances" in got:
        out += _target(got["target"], items)
    return out
