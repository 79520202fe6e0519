"""From the servo sections of a design file to the objects of the servo core (issue 10).

``[[blocks]]`` -> :class:`dvsc.design.blocks.FixedBlock`, ``[baseline]`` ->
:class:`dvsc.design.baseline.BaselineController`, ``[[disturbances]]`` ->
the models of :mod:`dvsc.models.disturbances` and
:class:`dvsc.pipeline.servo_parts.SampleSeries` (sample files), ``[pes]`` ->
:class:`dvsc.pipeline.servo_parts.ServoSetup`.

Everything here runs on the check path (:func:`dvsc.project.check_file`:
< 1 s CPU, no python-control, numba or matplotlib), so that a bad block,
baseline, disturbance or sample file is reported with its key path before
any design work. Two things need python-control and wait for the design: a
PID tuned to ``crossover_hz`` (:func:`dvsc.design.baseline.tune_pid` takes a
system object) - :func:`tuned_baseline` - and nothing else. A shaping filter
given as a table is checked here with numpy (strictly stable; strictly
proper for ``method = "exact"``, the rules of :func:`dvsc.models.disturbances.nrro`)
and its :class:`~dvsc.models.disturbances.FilteredNoise` made directly.
"""

from __future__ import annotations

import re
from pathlib import Path
from typing import Any

import numpy as np

from .._tol import EPS
from ..design import baseline as BL
from ..design import blocks as BK
from ..errors import DvscError
from ..lti import tf2ss
from ..models import disturbances as DM
from ..pipeline.servo_parts import SampleSeries, ServoSetup
from .schema_servo import SERVO_LIMITS, block_names, disturbance_names

__all__ = ["block_of", "blocks_of", "baseline_of", "tuned_baseline", "disturbance_of", "read_samples", "servo_setup",
           "ServoBuild"]

#: A continuous shaping-filter pole with Re(s) >= -this * max(|s|, 1), or a discrete pole (of a filter or
#: a block) with |z| >= 1 - this, is not strictly stable: the margins nrro and the blocks use.
_S_MARGIN = 1e3 * EPS
_SEP = re.compile(r"[,;\s]+")


def _first_line(exc: BaseException) -> str:
    s = str(exc).strip()
    return s.splitlines()[0] if s else type(exc).__name__


def _ss_num_den(A: np.ndarray, B: np.ndarray, C: np.ndarray, D: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """``C (zI - A)^-1 B + D`` as polynomials: ``(det(zI - A + BC) - det(zI - A)) / det(zI - A) + D``."""
    if A.size == 0:
        return np.atleast_1d(D.ravel()[:1]), np.ones(1)
    den = np.real(np.poly(A))
    num = np.real(np.poly(A - B @ C)) - den + D[0, 0] * den
    return num, den


def block_of(b: Any, ts: float, name: str) -> Any:
    """A ``[[blocks]]`` entry as a :class:`~dvsc.design.blocks.FixedBlock` at ``ts``.

    Parameters
    ----------
    b : NotchBlock, PeakBlock, SosBlock, TfBlock or SsBlock
    ts : float
    name : str

    Returns
    -------
    FixedBlock

    Raises
    ------
    DvscError
        Unstable, improper, or not designable (a band above Nyquist ...).
    """
    if b.kind == "notch":
        return BK.notch(b.center_hz, b.depth_db, b.width_hz, ts, name=name)
    if b.kind == "peak":
        return BK.peak_filter(b.center_hz, b.gain_db, b.width_hz, ts, name=name)
    if b.kind == "sos":
        return BK.second_order_section(b.b, b.a, ts, name=name)
    if b.kind == "tf":
        return BK.discrete_block((list(b.num), list(b.den)), ts, name=name)
    A, B, C, D = (np.array(getattr(b, k), float) for k in "ABCD")
    if A.size and float(np.max(np.abs(np.linalg.eigvals(A)))) >= 1.0 - _S_MARGIN:
        r = float(np.max(np.abs(np.linalg.eigvals(A))))
        raise DvscError(f"{name} is not strictly stable: a pole has |z| = {r:.12g} (a fixed block must have every "
                        "pole inside the unit circle)")
    num, den = _ss_num_den(A, B, C, D)
    return BK.FixedBlock(A, B, C, D, ts, num, den, "discrete", name, {})


def blocks_of(items: tuple, ts: float, key: str) -> tuple[list, list]:
    """``(blocks, problems)``: every entry built, or its key path and why it cannot be."""
    out, problems = [], []
    for i, (b, nm) in enumerate(zip(items, block_names(items, key))):
        try:
            out.append((b.at, block_of(b, ts, nm)))
        except (DvscError, ValueError, np.linalg.LinAlgError) as exc:
            problems.append(f"{key}[{i}] ({b.kind}): {_first_line(exc)}")
    return out, problems


def baseline_of(spec: Any, ts: float) -> tuple[Any, list[str]]:
    """``(BaselineController or None, problems)`` for ``[baseline]``; a tuned PID is None here (:func:`tuned_baseline`).

    Parameters
    ----------
    spec : DesignSpec
    ts : float

    Returns
    -------
    (BaselineController or None, list of str)
    """
    b = spec.baseline
    if b is None:
        return None, []
    built, problems = blocks_of(b.blocks, ts, "baseline.blocks")
    if problems:
        return None, problems
    blocks = [x for _, x in built]
    name = b.name or ("PID" if b.kind == "pid" else "baseline")
    try:
        if b.kind == "pid":
            if b.tuned:
                return None, []
            return BL.pid(b.kp, b.ki, b.kd, ts, tau=b.tau, discretization=b.discretization, prewarp_hz=b.prewarp_hz,
                          blocks=blocks, name=name), []
        if b.kind == "lead-lag":
            return BL.lead_lag(b.gain, b.zero_hz, b.pole_hz, ts, lag_zero_hz=b.lag_zero_hz, lag_pole_hz=b.lag_pole_hz,
                               integral_hz=b.integral_hz, discretization=b.discretization, prewarp_hz=b.prewarp_hz,
                               blocks=blocks, name=name), []
        if b.kind == "tf":
            core = tf2ss(list(b.num), list(b.den))
        else:
            core = tuple(np.array(getattr(b, k), float) for k in "ABCD")
        A, B, C, D = BK.series_matrices(core, *((x.A, x.B, x.C, x.D) for x in blocks))
        return BL.BaselineController(A, B, C, D, ts, "discrete", name, {}, tuple(blocks), core[0].shape[0]), []
    except (DvscError, ValueError, np.linalg.LinAlgError) as exc:
        return None, [f"baseline ({b.kind}): {_first_line(exc)}"]


def tuned_baseline(spec: Any, plant: Any, ts: float) -> Any:
    """The PID of ``[baseline]`` tuned to ``crossover_hz`` on the nominal ``plant`` (:func:`dvsc.design.baseline.tune_pid`).

    Parameters
    ----------
    spec : DesignSpec
        With a ``kind = "pid"`` baseline giving ``crossover_hz``.
    plant : dvsc.pipeline.SampledPlant
        The nominal design model (delay state included).
    ts : float

    Returns
    -------
    BaselineController

    Raises
    ------
    DvscError
        The tuning is infeasible (more lead than ``max_lead_deg`` ...).
    """
    b = spec.baseline
    built, problems = blocks_of(b.blocks, ts, "baseline.blocks")
    if problems:  # pragma: no cover - the check refused these already
        raise DvscError(problems[0])
    return BL.tune_pid(plant.statespace(), b.crossover_hz, b.phase_margin_deg, integral_ratio=b.integral_ratio,
                       max_lead_deg=b.max_lead_deg, blocks=[x for _, x in built], name=b.name or "PID")


def _filter_arrays(m: Any) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray, bool]:
    """``(A, B, C, D, continuous)`` of a shaping-filter table (windage, tf or ss)."""
    from .. import models as M

    if m.kind == "windage":
        A, B, C, D = M.windage_matrices(M.WindageParameters(**m.parameters))
        return (np.asarray(A, float), np.asarray(B, float), np.asarray(C, float), np.asarray(D, float), True)
    if m.kind == "tf":
        A, B, C, D = tf2ss(list(m.num), list(m.den))
    else:
        A, B, C, D = (np.array(getattr(m, k), float) for k in "ABCD")
    return A, B, C, D, m.time == "continuous"


def _shaped(d: Any, where: str, name: str, ts: float) -> Any:
    """:class:`FilteredNoise` of a ``filter`` table, with the checks of :func:`dvsc.models.disturbances.nrro`."""
    A, B, C, D, cont = _filter_arrays(d.filter)
    if B.shape[1] != 1 or C.shape[0] != 1:
        raise DvscError(f"the shaping filter must be single-input single-output; got {C.shape[0]}x{B.shape[1]}")
    ev = np.linalg.eigvals(A) if A.size else np.zeros(0)
    if cont:
        if not np.all(ev.real < -_S_MARGIN * np.maximum(np.abs(ev), 1.0)):
            raise DvscError("the shaping filter must be strictly stable (poles in the open left half plane); its "
                            f"poles are {[complex(x) if x.imag else float(x.real) for x in np.round(ev, 6)]}")
        if d.method == "exact" and A.size and np.any(D != 0):
            raise DvscError("a continuous filter with method = 'exact' must be strictly proper (continuous white "
                            "noise through a feedthrough has no finite variance); use method = 'zoh'")
    elif ev.size and float(np.max(np.abs(ev))) >= 1.0 - _S_MARGIN:
        raise DvscError(f"the shaping filter must be strictly stable (|z| < 1); largest pole modulus "
                        f"{float(np.max(np.abs(ev))):.12g}")
    noise = DM.FilteredNoise(A, B, C, D, None if cont else ts, d.rms, d.intensity, d.method, where, name)
    noise.discrete(ts)  # samples it now: a filter that cannot be sampled is a problem of the file
    return noise


def disturbance_of(d: Any, name: str, ts: float) -> Any:
    """A ``[[disturbances]]`` model entry (not ``samples``) as a model of :mod:`dvsc.models.disturbances`.

    Parameters
    ----------
    d : RroDisturbance, NrroDisturbance, PsdDisturbance, SensorDisturbance or ForceDisturbance
    name : str
    ts : float

    Returns
    -------
    Harmonics, FilteredNoise or PsdNoise

    Raises
    ------
    DvscError
        What the model refuses.
    """
    if d.kind == "rro":
        return DM.rro(d.spindle_hz, list(d.amplitudes), list(d.phases_deg) or None, orders=list(d.harmonics),
                      where=d.at, name=name)
    if d.kind == "psd":
        return DM.nrro_psd(list(d.freq_hz), list(d.psd), where=d.at, name=name)
    if d.kind == "sensor":
        return DM.sensor_noise(d.std, name=name)
    if d.kind == "force" and d.std is not None:
        return DM.force_noise(d.std, name=name)
    return _shaped(d, "input" if d.kind == "force" else d.at, name, ts)


def read_samples(d: Any, base: Path, name: str) -> np.ndarray:
    """The numbers of a ``samples`` file (relative to ``base``), times ``scale``.

    Parameters
    ----------
    d : SamplesDisturbance
    base : Path
        The design file's folder.
    name : str

    Returns
    -------
    ndarray

    Raises
    ------
    DvscError
        Missing, not a regular file, too large, text that is not numbers, non-finite values,
        a length that is not a whole number of controller periods.
    """
    p = (base / d.file) if not Path(d.file).is_absolute() else Path(d.file)
    try:
        st = p.stat()
    except OSError as exc:
        raise DvscError(f"file = {d.file!r}: cannot read it ({exc.strerror or exc}; paths are relative to the "
                        "design file)") from None
    if not p.is_file():
        raise DvscError(f"file = {d.file!r}: not a regular file")
    cap = SERVO_LIMITS["sample_file_bytes"]
    if st.st_size > cap:
        raise DvscError(f"file = {d.file!r}: {st.st_size} bytes; a sample file may have at most {cap} bytes")
    try:
        text = p.read_text(encoding="utf-8")
    except (OSError, UnicodeDecodeError) as exc:
        raise DvscError(f"file = {d.file!r}: cannot read it as text ({exc})") from None
    words = [w for line in text.splitlines() for w in _SEP.split(line.split("#", 1)[0]) if w]
    if len(words) > SERVO_LIMITS["sample_values"]:
        raise DvscError(f"file = {d.file!r}: {len(words)} values; at most {SERVO_LIMITS['sample_values']}")
    try:
        v = np.array([float(w) for w in words], float)
    except ValueError:
        bad = next(w for w in words if not _is_float(w))
        raise DvscError(f"file = {d.file!r}: {bad!r} is not a number (the file holds numbers separated by spaces, "
                        "commas or new lines)") from None
    if v.size == 0:
        raise DvscError(f"file = {d.file!r}: holds no numbers")
    if not np.all(np.isfinite(v)):
        k = int(np.flatnonzero(~np.isfinite(v))[0])
        raise DvscError(f"file = {d.file!r}: value {k} is {float(v[k])!r}; samples must be finite")
    if v.size % d.rate:
        raise DvscError(f"file = {d.file!r}: {v.size} samples is not a whole number of controller periods at rate = "
                        f"{d.rate} (a multiple of {d.rate})")
    return v * d.scale


def _is_float(w: str) -> bool:
    try:
        float(w)
        return True
    except ValueError:
        return False


class ServoBuild:
    """What the servo sections build on the check path: a setup and the problems, by key path.

    Attributes
    ----------
    setup : ServoSetup or None
        None when there are problems.
    problems : list of str
    """

    def __init__(self, setup: ServoSetup | None, problems: list[str]):
        self.setup = setup
        self.problems = problems


def _needed_steps(spec: Any, ts: float) -> tuple[int, str]:
    """The longest run a sample file must cover: the PES simulation, each track-following scenario."""
    pes = spec.pes
    need, why = pes.transient_steps + pes.simulate_steps, (f"the PES simulation (pes.transient_steps + "
                                                           f"pes.simulate_steps = {pes.transient_steps + pes.simulate_steps} steps)")
    for i, s in enumerate(spec.scenarios):
        if getattr(s, "kind", None) == "track-following":
            n = max(2, int(round(s.duration / ts)))
            if n > need:
                need, why = n, f"scenarios[{i}] ({n} steps)"
    return need, why


def servo_setup(spec: Any, ts: float, base: Path | None = None) -> ServoBuild:
    """Build the servo sections of ``spec`` at ``ts`` (module docstring), collecting every problem.

    Parameters
    ----------
    spec : DesignSpec
    ts : float
        The controller's sample time.
    base : Path, optional
        Folder of sample files given by a relative path (default: the design file's).

    Returns
    -------
    ServoBuild
    """
    problems: list[str] = []
    built, more = blocks_of(spec.blocks, ts, "blocks")
    problems += more
    baseline, more = baseline_of(spec, ts)
    problems += more
    models, samples = [], []
    base = Path(spec.path).resolve().parent if base is None else base
    need, why = _needed_steps(spec, ts)
    for i, (d, nm) in enumerate(zip(spec.disturbances, disturbance_names(spec.disturbances))):
        try:
            if d.kind == "samples":
                v = read_samples(d, base, nm)
                if not d.periodic and v.size < need * d.rate:
                    raise DvscError(f"file = {d.file!r}: {v.size} samples cover {v.size // d.rate} controller "
                                    f"periods at rate = {d.rate}; {why} needs {need} ({need * d.rate} samples); give "
                                    "a longer file, shorter runs, or periodic = true")
                samples.append(SampleSeries(nm, v, d.rate, d.at, d.periodic, d.file))
            else:
                models.append(disturbance_of(d, nm, ts))
        except (DvscError, ValueError, np.linalg.LinAlgError) as exc:
            problems.append(f"disturbances[{i}] ({d.kind}): {_first_line(exc)}")
    if problems:
        return ServoBuild(None, problems)
    pitch = spec.pes.track_pitch if spec.pes.track_pitch is not None else (
        1.0 / spec.plant.tpi if spec.plant.tpi else None)
    setup = ServoSetup(
        disturbances=tuple(models), samples=tuple(samples),
        input_blocks=tuple(b for at, b in built if at == "input"),
        output_blocks=tuple(b for at, b in built if at == "output"),
        baseline=baseline, track_pitch=pitch, output=spec.pes.output, combine=spec.pes.combine,
        simulate_steps=spec.pes.simulate_steps, transient_steps=spec.pes.transient_steps, seed=spec.pes.seed,
        unit=spec.plant.output_unit or "output units")
    return ServoBuild(setup, [])
