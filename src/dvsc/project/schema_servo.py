"""The servo sections of a design file (issue 10): ``[[blocks]]``, ``[baseline]``, ``[[disturbances]]``, ``[pes]``.

* ``[[blocks]]``: fixed discrete blocks of the DVSC controller as it is
  implemented, in series with its output (``at = "input"``: before the
  plant) or with the measurement (``at = "output"``); ``kind`` = ``notch``,
  ``peak``, ``sos`` (a biquad), ``tf`` or ``ss`` (any discrete system).
* ``[baseline]``: the controller drive engineers already have, evaluated on
  the same plants, disturbances and metrics: ``kind = "pid"`` (gains, or
  ``crossover_hz`` to tune it), ``"lead-lag"``, ``"tf"`` or ``"ss"``, with
  its own ``[[baseline.blocks]]`` (notches) after the law.
* ``[[disturbances]]``: the drive's disturbances as models - ``rro``
  (spindle harmonics), ``nrro`` (noise through a shaping filter), ``psd``
  (a one-sided PSD table), ``sensor``, ``force`` - or as a ``samples`` file
  at the controller rate or an integer multiple of it, at the plant input or
  output.
* ``[pes]``: how the PES is scored (track pitch, output, how RRO and NRRO
  combine, the simulation that cross-checks the analytic value).

Checks that need the plant (Nyquist, sizes) are in
:mod:`dvsc.project.schema_checks`; those that need numerics (a block's
poles, the tuned PID, the shaping filter's stability, reading the sample
files) in :mod:`dvsc.project.feasibility_servo`, all before any design work.
"""

from __future__ import annotations

from typing import Annotated, Literal, Union

from pydantic import Field, Tag

from .schema_base import LIMITS, Bool, Checked, Choice, Int, Num, Text, bad, fld, matrix, note, section, tag_of, vector
from .schema_loop import DisturbanceModelSpec

__all__ = [
    "NotchBlock",
    "PeakBlock",
    "SosBlock",
    "TfBlock",
    "SsBlock",
    "BlockSpec",
    "PidBaseline",
    "LeadLagBaseline",
    "TfBaseline",
    "SsBaseline",
    "BaselineSpec",
    "RroDisturbance",
    "NrroDisturbance",
    "PsdDisturbance",
    "SensorDisturbance",
    "ForceDisturbance",
    "SamplesDisturbance",
    "DisturbanceSpec",
    "PesSpec",
    "SERVO_LIMITS",
    "DEFAULT_NAMES",
]

#: Size caps of the servo sections (issue 16.3), checked before anything is built.
SERVO_LIMITS: dict[str, int] = {
    "blocks": 32,  # fixed blocks of one controller
    "disturbances": 32,  # [[disturbances]]
    "rate": 64,  # samples per controller period of a sample file
    "sample_values": 4_000_000,  # values of one sample file (32 MB as doubles)
    "sample_file_bytes": 64 << 20,  # bytes of one sample file (text)
    "pes_steps": 2_000_000,  # steps of the PES simulation of one loop
}

#: The name of a disturbance when the file gives none (names must be unique: the tables list them).
DEFAULT_NAMES = {"rro": "RRO", "nrro": "NRRO", "psd": "NRRO", "sensor": "sensor noise", "force": "force noise",
                 "samples": "samples"}

_AT = ("where the block is: 'input' (in series with the controller output, before the plant) or 'output' "
       "(in series with the measured output, before the controller)")


# ----------------------------------------------------------------------------
# [[blocks]]
# ----------------------------------------------------------------------------
@section
class _BlockBase(Checked):
    kind: str = fld(..., "the kind of block")
    at: Literal["input", "output"] = fld("input", _AT)
    name: Text | None = fld(None, "a name for tables and messages (default: the kind and its index)")


@section
class NotchBlock(_BlockBase):
    """A second-order notch with exact depth and -3 dB width (:func:`dvsc.design.blocks.notch`)."""

    kind: Literal["notch"] = fld(..., "'notch': attenuation at a centre frequency")
    center_hz: Num = fld(..., "the centre frequency in Hz, > 0 and below the Nyquist frequency", unit="Hz", gt=0)
    depth_db: Num = fld(..., "the attenuation at the centre in dB, a number > 3.0103 (20 means -20 dB)", unit="dB",
                        gt=3.0103)
    width_hz: Num = fld(..., "the distance between the -3 dB points in Hz, > 0", unit="Hz", gt=0)


@section
class PeakBlock(_BlockBase):
    """A second-order peak (resonant boost) filter (:func:`dvsc.design.blocks.peak_filter`)."""

    kind: Literal["peak"] = fld(..., "'peak': a boost at a centre frequency")
    center_hz: Num = fld(..., "the centre frequency in Hz, > 0 and below the Nyquist frequency", unit="Hz", gt=0)
    gain_db: Num = fld(..., "the boost at the centre in dB, a number > 3.0103", unit="dB", gt=3.0103)
    width_hz: Num = fld(..., "the distance between the +3 dB points in Hz, > 0", unit="Hz", gt=0)


@section
class SosBlock(_BlockBase):
    """A biquad ``(b0 + b1 z^-1 + b2 z^-2) / (a0 + a1 z^-1 + a2 z^-2)`` (SciPy's ``sos`` row order)."""

    kind: Literal["sos"] = fld(..., "'sos': a second-order section")
    b: vector(3, min_size=3) = fld(..., "three numerator coefficients in powers of z^-1")
    a: vector(3, min_size=3) = fld(..., "three denominator coefficients in powers of z^-1, a[0] not 0")

    def _problems(self) -> list:
        if self.a[0] == 0:
            return [bad(("a",), list(self.a), "a[0] that is not 0 (a0 = 0 makes the section non-causal)")]
        return []


def _tf_problems(num: tuple, den: tuple) -> list:
    d = list(den)
    while d and d[0] == 0:
        d.pop(0)
    n = list(num)
    while len(n) > 1 and n[0] == 0:
        n.pop(0)
    if not d:
        return [bad(("den",), list(den), "a denominator that is not zero")]
    if len(n) > len(d):
        return [note(("num",), f"has degree {len(n) - 1} but den has degree {len(d) - 1}: it is improper (it would "
                     "need future inputs); it must be proper")]
    return []


def _ss_problems(A: tuple, B: tuple, C: tuple, D: tuple) -> list:
    n = len(A)
    if len(A[0]) != n:
        return [bad(("A",), [list(r) for r in A], f"a square matrix (got {n}x{len(A[0])})")]
    out = []
    if len(B) != n or len(B[0]) != 1:
        out.append(bad(("B",), [list(r) for r in B], f"the input column: {n} rows, 1 column"))
    if len(C) != 1 or len(C[0]) != n:
        out.append(bad(("C",), [list(r) for r in C], f"the output row: 1 row, {n} columns"))
    if len(D) != 1 or len(D[0]) != 1:
        out.append(bad(("D",), [list(r) for r in D], "the feedthrough, 1x1"))
    return out


_NUM_Z = "numerator coefficients in z, highest power first"
_DEN_Z = "denominator coefficients in z, highest power first"


@section
class TfBlock(_BlockBase):
    """Any discrete transfer function ``num(z) / den(z)`` (highest power first)."""

    kind: Literal["tf"] = fld(..., "'tf': a discrete transfer function")
    num: vector(LIMITS["states"] + 1) = fld(..., _NUM_Z)
    den: vector(LIMITS["states"] + 1) = fld(..., _DEN_Z)

    def _problems(self) -> list:
        return _tf_problems(self.num, self.den)


@section
class SsBlock(_BlockBase):
    """Any discrete state space ``w(k+1) = A w + B s``, ``out = C w + D s`` (one input, one output)."""

    kind: Literal["ss"] = fld(..., "'ss': discrete state-space matrices")
    A: matrix() = fld(..., "the state matrix (square)")
    B: matrix(bare="column") = fld(..., "the input column")
    C: matrix() = fld(..., "the output row")
    D: matrix() = fld(((0.0,),), "the feedthrough (1x1)")

    def _problems(self) -> list:
        return _ss_problems(self.A, self.B, self.C, self.D)


BlockSpec = Annotated[
    Union[Annotated[NotchBlock, Tag("notch")], Annotated[PeakBlock, Tag("peak")], Annotated[SosBlock, Tag("sos")],
          Annotated[TfBlock, Tag("tf")], Annotated[SsBlock, Tag("ss")]],
    tag_of("kind"),
    Choice("kind", "notch; peak; sos: a biquad; tf: a discrete transfer function; ss: discrete matrices"),
]

Blocks = Annotated[tuple[BlockSpec, ...], Field(max_length=SERVO_LIMITS["blocks"])]


# ----------------------------------------------------------------------------
# [baseline]
# ----------------------------------------------------------------------------
_DISC = "'tustin' (bilinear, prewarped at prewarp_hz when given) or 'backward' (backward Euler)"
_BL_BLOCKS = (f"an array of tables [[baseline.blocks]] (notches ...) in series after the law (at most "
              f"{SERVO_LIMITS['blocks']})")


@section
class _BaselineBase(Checked):
    kind: str = fld(..., "the kind of baseline controller")
    name: Text | None = fld(None, "a name for tables and figures (default 'baseline')")
    blocks: Blocks = fld((), _BL_BLOCKS)

    def _problems(self) -> list:
        return [note(("blocks", i, "at"), "= 'output': a baseline's blocks act after its law, at the plant input "
                     "(leave at out or set at = 'input')") for i, b in enumerate(self.blocks) if b.at != "input"]


_TUNED = ("crossover_hz", "phase_margin_deg", "integral_ratio", "max_lead_deg")
_GAINS = ("kp", "ki", "kd", "tau")


@section
class PidBaseline(_BaselineBase):
    """PID with filtered derivative ``kp + ki/s + kd s/(tau s + 1)``: given gains, or tuned to ``crossover_hz``."""

    kind: Literal["pid"] = fld(..., "'pid': PID with filtered derivative (gains, or crossover_hz to tune it)")
    kp: Num | None = fld(None, "the proportional gain (input units per output unit)")
    ki: Num = fld(0.0, "the integral gain (1/s)")
    kd: Num = fld(0.0, "the derivative gain (s)")
    tau: Num | None = fld(None, "the derivative filter time constant in s, > 0 (default: one sample)", unit="s", gt=0)
    crossover_hz: Num | None = fld(None, "tune the PID (lead at crossover, integral a decade below) to this gain "
                                   "crossover in Hz, > 0", unit="Hz", gt=0)
    phase_margin_deg: Num = fld(40.0, "the phase margin of the tuned PID at crossover_hz, in (0, 90)", unit="deg",
                                gt=0, lt=90)
    integral_ratio: Num = fld(10.0, "crossover / integral corner of the tuned PID, > 1", gt=1)
    max_lead_deg: Num = fld(70.0, "the largest lead the tuning may use, in (0, 90)", unit="deg", gt=0, lt=90)
    discretization: Literal["tustin", "backward"] = fld("tustin", _DISC)
    prewarp_hz: Num | None = fld(None, "the Tustin prewarping frequency in Hz (given gains only)", unit="Hz", gt=0)

    @classmethod
    def _presence_problems(cls, raw: dict) -> list:
        tuned = "crossover_hz" in raw
        if tuned and any(k in raw for k in _GAINS + ("prewarp_hz",)):
            given = ", ".join(k for k in _GAINS + ("prewarp_hz",) if k in raw)
            return [note((), f"gives crossover_hz (tune the PID) and {given} (given gains); give one or the other")]
        if not tuned and "kp" not in raw:
            return [note(("kp",), "missing; expected the gains kp (with ki, kd, tau) or crossover_hz to tune the PID")]
        if not tuned and any(k in raw for k in _TUNED[1:]):
            extra = ", ".join(k for k in _TUNED[1:] if k in raw)
            return [note((), f"{extra} tune a PID: they need baseline.crossover_hz")]
        return []

    @property
    def tuned(self) -> bool:
        """Tuned to a crossover (else given gains)."""
        return self.crossover_hz is not None


@section
class LeadLagBaseline(_BaselineBase):
    """Lead(-lag) ``k (1 + s/wz)/(1 + s/wp) [(1 + s/wlz)/(1 + s/wlp)] [(1 + wi/s)]``."""

    kind: Literal["lead-lag"] = fld(..., "'lead-lag': a lead (and lag, integral) law")
    gain: Num = fld(..., "the gain k (input units per output unit)")
    zero_hz: Num = fld(..., "the lead zero in Hz, > 0", unit="Hz", gt=0)
    pole_hz: Num = fld(..., "the lead pole in Hz, > 0", unit="Hz", gt=0)
    lag_zero_hz: Num | None = fld(None, "a lag zero in Hz, > 0 (with lag_pole_hz)", unit="Hz", gt=0)
    lag_pole_hz: Num | None = fld(None, "a lag pole in Hz, > 0 (with lag_zero_hz)", unit="Hz", gt=0)
    integral_hz: Num | None = fld(None, "an integral corner (1 + wi/s) in Hz, > 0", unit="Hz", gt=0)
    discretization: Literal["tustin", "backward"] = fld("tustin", _DISC)
    prewarp_hz: Num | None = fld(None, "the Tustin prewarping frequency in Hz", unit="Hz", gt=0)

    @classmethod
    def _presence_problems(cls, raw: dict) -> list:
        if ("lag_zero_hz" in raw) != ("lag_pole_hz" in raw):
            return [note((), "give both lag_zero_hz and lag_pole_hz, or neither")]
        return []


@section
class TfBaseline(_BaselineBase):
    """Any discrete transfer function from the error ``e = r - y_m`` to the plant input."""

    kind: Literal["tf"] = fld(..., "'tf': a discrete transfer function from e = r - y_m to u")
    num: vector(LIMITS["states"] + 1) = fld(..., _NUM_Z)
    den: vector(LIMITS["states"] + 1) = fld(..., _DEN_Z)

    def _problems(self) -> list:
        return _tf_problems(self.num, self.den) + super()._problems()


@section
class SsBaseline(_BaselineBase):
    """Any discrete state space from the error ``e = r - y_m`` to the plant input."""

    kind: Literal["ss"] = fld(..., "'ss': discrete matrices from e = r - y_m to u")
    A: matrix() = fld(..., "the state matrix (square)")
    B: matrix(bare="column") = fld(..., "the input column")
    C: matrix() = fld(..., "the output row")
    D: matrix() = fld(((0.0,),), "the feedthrough (1x1)")

    def _problems(self) -> list:
        return _ss_problems(self.A, self.B, self.C, self.D) + super()._problems()


BaselineSpec = Annotated[
    Union[Annotated[PidBaseline, Tag("pid")], Annotated[LeadLagBaseline, Tag("lead-lag")],
          Annotated[TfBaseline, Tag("tf")], Annotated[SsBaseline, Tag("ss")]],
    tag_of("kind"),
    Choice("kind", "pid: PID with filtered derivative (gains or crossover_hz); lead-lag; tf / ss: any discrete "
           "controller from e = r - y_m to u"),
]


# ----------------------------------------------------------------------------
# [[disturbances]]
# ----------------------------------------------------------------------------
_WHERE_OUT = "where it enters: 'output' (added to the position, runout) or 'input' (added to the control, a force)"


@section
class _DisturbanceBase(Checked):
    kind: str = fld(..., "the kind of disturbance")
    name: Text | None = fld(None, "a unique name for tables and figures (default: RRO, NRRO, sensor noise, ...)")


@section
class RroDisturbance(_DisturbanceBase):
    """Repeatable runout: harmonics of the spindle frequency, ``sum a_k sin(2 pi h_k f t + phi_k)``."""

    kind: Literal["rro"] = fld(..., "'rro': harmonics of the spindle frequency")
    spindle_hz: Num = fld(..., "the spindle frequency in Hz, > 0 (120 for 7200 rpm)", unit="Hz", gt=0)
    amplitudes: vector() = fld(..., "one amplitude >= 0 per harmonic (output units at the output)",
                               unit="output unit")
    phases_deg: vector() = fld((), "one phase in degrees per harmonic (default 0)", unit="deg")
    orders: vector() = fld((), "the harmonic numbers, distinct integers >= 1 (default 1, 2, 3, ...)")
    at: Literal["output", "input"] = fld("output", _WHERE_OUT)

    @classmethod
    def _presence_problems(cls, raw: dict) -> list:
        a = raw.get("amplitudes")
        out = []
        for k in ("phases_deg", "orders"):
            v = raw.get(k)
            if isinstance(a, list) and isinstance(v, list) and len(v) != len(a):
                out.append(note((k,), f"has {len(v)} entries; give one per amplitude ({len(a)})"))
        return out

    def _problems(self) -> list:
        out = []
        if any(x < 0 for x in self.amplitudes):
            out.append(bad(("amplitudes",), list(self.amplitudes), "amplitudes >= 0 (give a sign through the phase)"))
        h = self.orders
        if h and (any(x < 1 or x != round(x) for x in h) or len(set(h)) != len(h)):
            out.append(bad(("orders",), list(h), "distinct integers >= 1 (harmonic numbers)"))
        return out

    @property
    def harmonics(self) -> tuple[float, ...]:
        """The harmonic numbers (given, or 1, 2, 3, ...)."""
        return tuple(self.orders) if self.orders else tuple(float(i + 1) for i in range(len(self.amplitudes)))


def _rms_or_intensity(raw: dict) -> list:
    if ("rms" in raw) == ("intensity" in raw):
        return [note(("rms",), "give exactly one of rms (the RMS of the sampled noise) or intensity (of the "
                     "white noise driving the filter)")]
    return []


_FILTER = ("the shaping filter, a table {kind = 'tf' | 'ss' | 'windage', ...} (continuous unless time = 'discrete'; "
           "strictly stable)")


@section
class NrroDisturbance(_DisturbanceBase):
    """Non-repeatable runout / disk flutter: white noise through a shaping filter."""

    kind: Literal["nrro"] = fld(..., "'nrro': noise shaped by a filter")
    filter: DisturbanceModelSpec = fld(..., _FILTER)
    rms: Num | None = fld(None, "the RMS of the sampled disturbance, > 0", unit="output unit", gt=0)
    intensity: Num | None = fld(None, "the intensity of the white noise driving the filter, > 0", gt=0)
    method: Literal["exact", "zoh"] = fld("exact", "sampling of a continuous filter: 'exact' (strictly proper "
                                          "filter) or 'zoh' (a held white sequence)")
    at: Literal["output", "input"] = fld("output", _WHERE_OUT)

    @classmethod
    def _presence_problems(cls, raw: dict) -> list:
        return _rms_or_intensity(raw)


@section
class PsdDisturbance(_DisturbanceBase):
    """Noise given by a one-sided PSD table (Hz, units^2/Hz), linear between the points."""

    kind: Literal["psd"] = fld(..., "'psd': a one-sided PSD table")
    freq_hz: vector(LIMITS["vector"], min_size=2) = fld(..., "strictly increasing frequencies >= 0 in Hz",
                                                         unit="Hz")
    psd: vector(LIMITS["vector"], min_size=2) = fld(..., "one-sided PSD values >= 0, one per frequency (not all 0)",
                                                     unit="unit^2/Hz")
    at: Literal["output", "input"] = fld("output", _WHERE_OUT)

    @classmethod
    def _presence_problems(cls, raw: dict) -> list:
        f, p = raw.get("freq_hz"), raw.get("psd")
        if isinstance(f, list) and isinstance(p, list) and len(f) != len(p):
            return [note(("psd",), f"has {len(p)} entries but freq_hz has {len(f)}; give one PSD value per frequency")]
        return []

    def _problems(self) -> list:
        f, p = self.freq_hz, self.psd
        out = []
        if f[0] < 0:
            out.append(bad(("freq_hz",), list(f), "frequencies >= 0"))
        for i in range(1, len(f)):
            if f[i] <= f[i - 1]:
                out.append(note(("freq_hz",), f"is not strictly increasing: entry {i} ({f[i]:g} Hz) follows "
                                f"{f[i - 1]:g} Hz (sort the table)"))
                break
        k = next((i for i, x in enumerate(p) if x < 0), None)
        if k is not None:
            out.append(note(("psd",), f"entry {k} at {f[k] if k < len(f) else float('nan'):g} Hz is {p[k]:g}: PSD "
                            "values must be >= 0 (units^2/Hz)"))
        elif not any(x > 0 for x in p):
            out.append(note(("psd",), "is zero everywhere"))
        return out


@section
class SensorDisturbance(_DisturbanceBase):
    """White measurement noise (in the PES the controller sees, not in the true position)."""

    kind: Literal["sensor"] = fld(..., "'sensor': white measurement noise")
    std: Num = fld(..., "the standard deviation per sample in output units, > 0", unit="output unit", gt=0)


@section
class ForceDisturbance(_DisturbanceBase):
    """Noise at the plant input: white (``std``) or shaped by ``filter`` (with ``rms`` or ``intensity``)."""

    kind: Literal["force"] = fld(..., "'force': noise at the plant input")
    std: Num | None = fld(None, "the standard deviation of white force noise per sample, > 0", unit="input unit",
                          gt=0)
    filter: DisturbanceModelSpec | None = fld(None, _FILTER)
    rms: Num | None = fld(None, "with filter: the RMS of the sampled force, > 0", unit="input unit", gt=0)
    intensity: Num | None = fld(None, "with filter: the intensity of the driving white noise, > 0", gt=0)
    method: Literal["exact", "zoh"] = fld("exact", "sampling of a continuous filter ('exact' or 'zoh')")

    @classmethod
    def _presence_problems(cls, raw: dict) -> list:
        if ("std" in raw) == ("filter" in raw):
            return [note(("std",), "give std (white force noise) or filter (shaped), not both or neither")]
        if "filter" in raw:
            return _rms_or_intensity(raw)
        if "rms" in raw or "intensity" in raw:
            return [note(("rms" if "rms" in raw else "intensity",), "is used with filter only (white noise has std)")]
        return []

    at = "input"


@section
class SamplesDisturbance(_DisturbanceBase):
    """A recorded sequence (a text file of numbers) at the controller rate or an integer multiple of it."""

    kind: Literal["samples"] = fld(..., "'samples': a file of samples")
    file: Text = fld(..., "the sample file (numbers separated by spaces, commas or new lines; '#' starts a "
                     "comment), relative to the design file")
    at: Literal["output", "input"] = fld(..., "where it enters: 'output' (sampled at the controller instants) or "
                                         "'input' (each sample held over ts / rate, exact intersample treatment)")
    rate: Int = fld(1, f"samples per controller period, an integer from 1 to {SERVO_LIMITS['rate']}", ge=1,
                    le=SERVO_LIMITS["rate"])
    sample_rate_hz: Num | None = fld(None, "the rate the samples were recorded at (Hz), checked against rate / "
                                     "plant.ts", unit="Hz", gt=0)
    scale: Num = fld(1.0, "a factor from the file's unit to the plant's (output or input) unit")
    periodic: Bool = fld(False, "repeat the sequence (e.g. one revolution); else the file must cover every run")


DisturbanceSpec = Annotated[
    Union[Annotated[RroDisturbance, Tag("rro")], Annotated[NrroDisturbance, Tag("nrro")],
          Annotated[PsdDisturbance, Tag("psd")], Annotated[SensorDisturbance, Tag("sensor")],
          Annotated[ForceDisturbance, Tag("force")], Annotated[SamplesDisturbance, Tag("samples")]],
    tag_of("kind"),
    Choice("kind", "rro: spindle harmonics; nrro: shaped noise; psd: a PSD table; sensor; force; samples: a file"),
]

Disturbances = Annotated[tuple[DisturbanceSpec, ...], Field(max_length=SERVO_LIMITS["disturbances"])]


# ----------------------------------------------------------------------------
# [pes]
# ----------------------------------------------------------------------------
@section
class PesSpec(Checked):
    """How the position error signal is scored (3-sigma, % of track pitch, simulated cross-check)."""

    track_pitch: Num | None = fld(None, "the track pitch in output units, > 0 (default 1 / plant.tpi)",
                                  unit="output unit", gt=0)
    output: Literal["pes", "off_track"] = fld("pes", "'pes': the measured PES the controller sees (sensor noise "
                                              "included); 'off_track': the true head position relative to the track")
    combine: Literal["rss", "linear"] = fld("rss", "RRO and NRRO in one 3-sigma: 'rss' (3 sqrt(rms_RRO^2 + "
                                            "sigma_NRRO^2)) or 'linear' (3 rms_RRO + 3 sigma_NRRO)")
    simulate_steps: Int = fld(1 << 16, "controller steps of the simulation that cross-checks the analytic "
                              f"3-sigma (0: none), at most {SERVO_LIMITS['pes_steps']}", ge=0,
                              le=SERVO_LIMITS["pes_steps"])
    transient_steps: Int = fld(2048, "steps simulated first and not scored (the loop settles from rest), >= 0", ge=0,
                               le=SERVO_LIMITS["pes_steps"])
    seed: Int = fld(0, "the seed of the simulated noise, an integer >= 0 (runs repeat bit for bit)", ge=0)


def disturbance_names(items: tuple) -> list[str]:
    """Each ``[[disturbances]]`` entry's name: its own, else the kind's (numbered when a kind repeats).

    Parameters
    ----------
    items : tuple of disturbance sections

    Returns
    -------
    list of str

    Examples
    --------
    >>> disturbance_names((SensorDisturbance(kind="sensor", std=0.1), SensorDisturbance(kind="sensor", std=0.2),
    ...                    RroDisturbance(kind="rro", spindle_hz=120.0, amplitudes=(0.1,))))
    ['sensor noise 1', 'sensor noise 2', 'RRO']
    """
    base = [DEFAULT_NAMES[d.kind] if d.name is None else None for d in items]
    count = {b: base.count(b) for b in base if b is not None}
    seen: dict[str, int] = {}
    out = []
    for d, b in zip(items, base):
        if b is None:
            out.append(d.name)
        elif count[b] > 1:
            seen[b] = seen.get(b, 0) + 1
            out.append(f"{b} {seen[b]}")
        else:
            out.append(b)
    return out


def block_names(items: tuple, prefix: str) -> list[str]:
    """Each block's name: its own, else ``"<kind> <index>"`` (``"notch 0"``)."""
    return [b.name or f"{b.kind} {i}" for i, b in enumerate(items)]
