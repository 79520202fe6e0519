"""``[[scenarios]]``: simulated runs, one model per scenario ``kind`` and per disturbance ``kind``.

Scenario kinds: ``step`` (set-point jump in the output-error loop of Figures
5.5-5.6), ``seek`` (shaped trajectory, listings A.1/C.2), ``initial``
(regulation from an initial condition), ``track-following`` (regulation under
the file's ``[[disturbances]]``, scored by its PES, for DVSC and the
baseline). Disturbances act at the plant input
(``bias``, ``sinusoids``, ``noise``); ``sensor_noise`` adds white noise to
the measured output.

Wave 2 (issue 10) adds output-side disturbances (RRO harmonics of a spindle
frequency, NRRO from a PSD table, sample files at an integer multiple of the
controller rate) as further kinds of :data:`SignalSpec` with a ``at = "input"
| "output"`` key; :class:`_ScenarioBase` keeps the keys all scenarios share.
"""

from __future__ import annotations

from typing import Annotated, Literal, Union

from pydantic import Tag

from .schema_base import LIMITS, Checked, Choice, Int, Num, Text, bad, fld, note, section, tag_of, vector
from .schema_loop import DisturbanceModelSpec

__all__ = [
    "BiasSignal",
    "SinusoidsSignal",
    "NoiseSignal",
    "SignalSpec",
    "SensorNoiseSpec",
    "TrajectorySpec",
    "StepScenario",
    "SeekScenario",
    "InitialScenario",
    "TrackFollowingScenario",
    "ScenarioSpec",
    "DEFAULT_WN",
]

#: Listing C.2's trajectory natural frequency (rad/s), 4000 / (0.96 * 0.4).
DEFAULT_WN = 4000 / (0.96 * 0.4)


@section
class BiasSignal(Checked):
    """A constant input disturbance."""

    kind: Literal["bias"] = fld(..., "'bias': a constant input disturbance")
    value: Num = fld(..., "the constant input bias (plant input units)", unit="input unit")


@section
class SinusoidsSignal(Checked):
    """A sum of sinusoids at the plant input."""

    kind: Literal["sinusoids"] = fld(..., "'sinusoids': a sum of sinusoids")
    amplitudes: vector() = fld(..., "a list of amplitudes", unit="input unit")
    frequencies_hz: vector() = fld(..., "a list of frequencies in Hz, >= 0", unit="Hz")
    phases_deg: vector() = fld((), "a list of phases in degrees, one per frequency (default 0)", unit="deg")

    def __post_init__(self) -> None:
        if not self.phases_deg:
            object.__setattr__(self, "phases_deg", tuple(0.0 for _ in self.frequencies_hz))

    @classmethod
    def _presence_problems(cls, raw: dict) -> list:
        a, f, p = (raw.get(k) for k in ("amplitudes", "frequencies_hz", "phases_deg"))
        out = []
        if isinstance(a, list) and isinstance(f, list) and len(a) != len(f):
            out.append(note((), f"amplitudes has {len(a)} entries but frequencies_hz has {len(f)}; "
                            "give one amplitude per frequency"))
        if isinstance(p, list) and isinstance(f, list) and len(p) != len(f):
            out.append(note(("phases_deg",), f"has {len(p)} entries; give one phase per frequency ({len(f)})"))
        return out

    def _problems(self) -> list:
        if any(f < 0 for f in self.frequencies_hz):
            return [bad(("frequencies_hz",), list(self.frequencies_hz), "frequencies >= 0")]
        return []


@section
class NoiseSignal(Checked):
    """White (or shaped) noise at the plant input, seeded so that runs repeat bit for bit."""

    kind: Literal["noise"] = fld(..., "'noise': white or shaped noise")
    std: Num = fld(..., "the white-noise standard deviation, >= 0 (the stationary RMS for a shaped noise)",
                   unit="input unit", ge=0)
    seed: Int = fld(..., "a seed (an integer >= 0) so that runs repeat bit for bit", ge=0)
    model: DisturbanceModelSpec | None = fld(None, "a continuous shaping filter (kind = 'windage', 'tf' or 'ss'); "
                                             "white noise without it")


SignalSpec = Annotated[
    Union[Annotated[BiasSignal, Tag("bias")], Annotated[SinusoidsSignal, Tag("sinusoids")],
          Annotated[NoiseSignal, Tag("noise")]],
    tag_of("kind"),
    Choice("kind", "an input disturbance"),
]


@section
class SensorNoiseSpec(Checked):
    """White noise added to the measured output."""

    std: Num = fld(..., "the sensor noise standard deviation (plant output units), >= 0", unit="output unit", ge=0)
    seed: Int = fld(0, "a seed, an integer >= 0", ge=0)

    kind = "noise"
    model = None


@section
class TrajectorySpec(Checked):
    """The seek reference model ``(s^2 + 2 zeta wn s + wn^2)(tau s + 1)^2`` of listings A.1/C.2."""

    zeta: Num = fld(0.96, "the trajectory damping ratio, > 0", gt=0)
    wn: Num = fld(DEFAULT_WN, "the trajectory natural frequency in rad/s, > 0", unit="rad/s", gt=0)
    tau: Num | None = fld(None, "the trajectory filter time constant in s, > 0 (default 1/(10 wn zeta))",
                          unit="s", gt=0)


@section
class _ScenarioBase(Checked):
    name: Text = fld(..., "a scenario name (a non-empty string)")
    kind: str = fld(..., "the kind of scenario")
    duration: Num = fld(..., "the simulated time in seconds, > 0", unit="s", gt=0)
    settle_tolerance: Num = fld(0.02, "the settling band as a fraction, in (0, 1)", gt=0, lt=1)
    disturbances: tuple[SignalSpec, ...] = fld(
        (), "an array of tables [[scenarios.disturbances]] (input disturbances)", max_length=LIMITS["disturbances"])
    sensor_noise: SensorNoiseSpec | None = fld(None, "white noise on the measured output, a table {std, seed}")


@section
class StepScenario(_ScenarioBase):
    """A set-point step in the output-error loop (Figures 5.5-5.6)."""

    kind: Literal["step"] = fld(..., "'step': set-point jump")
    amplitude: Num = fld(..., "the set-point change in tracks (with plant.tpi) or plant output units, not 0",
                         unit="tracks or output unit")

    def _problems(self) -> list:
        if self.amplitude == 0.0:
            return [bad(("amplitude",), 0.0, "a set-point change that is not 0")]
        return []


@section
class SeekScenario(StepScenario):
    """A seek along the shaped trajectory ``x_d`` of listings A.1/C.2."""

    kind: Literal["seek"] = fld(..., "'seek': shaped trajectory")
    trajectory: TrajectorySpec = fld(TrajectorySpec, "the reference model, a table {zeta, wn, tau}", factory=True)


@section
class InitialScenario(_ScenarioBase):
    """Regulation (``x_d = 0``) from an initial state or an equilibrium with a given output."""

    kind: Literal["initial"] = fld(..., "'initial': regulation from an initial condition")
    initial_state: vector(LIMITS["states"]) | None = fld(None, "the initial plant state (one entry per design state)")
    initial_output: Num | None = fld(None, "the initial output in tracks (with plant.tpi) or plant output units",
                                     unit="tracks or output unit")

    @classmethod
    def _presence_problems(cls, raw: dict) -> list:
        if ("initial_state" in raw) == ("initial_output" in raw):
            return [note((), "an 'initial' scenario needs exactly one of initial_state (one entry per design state) "
                         "or initial_output")]
        return []


@section
class TrackFollowingScenario(_ScenarioBase):
    """Track following (``r = 0``) under the file's ``[[disturbances]]``: simulated PES of DVSC and the baseline."""

    kind: Literal["track-following"] = fld(..., "'track-following': regulation under the [[disturbances]] (PES)")

    @classmethod
    def _presence_problems(cls, raw: dict) -> list:
        return [note((k,), "is not used by a 'track-following' scenario: its disturbances are the file's "
                     "[[disturbances]]") for k in ("disturbances", "sensor_noise") if k in raw]


ScenarioSpec = Annotated[
    Union[Annotated[StepScenario, Tag("step")], Annotated[SeekScenario, Tag("seek")],
          Annotated[InitialScenario, Tag("initial")], Annotated[TrackFollowingScenario, Tag("track-following")]],
    tag_of("kind"),
    Choice("kind", "step: set-point jump; seek: shaped trajectory; initial: regulation from an initial condition; "
           "track-following: the PES under the [[disturbances]]"),
]
