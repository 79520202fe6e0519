"""Plain inputs of the servo evaluation (issue 10): sample sequences and the servo setup.

Light on purpose (numpy only): :func:`dvsc.project.check_file` builds these
on its path, which must start fast.

Sample sequences (:class:`SampleSeries`) are given at ``rate`` samples per
controller period ``ts``:

* at the **output** (added to the position before it is measured), the
  controller sees the sample at each of its instants ``k ts``: values
  ``k rate`` (:meth:`SampleSeries.at_instants`);
* at the **input** (added to the control), each sample is held over its
  sub-period ``ts / rate`` and then passes through the plant's input
  delay with the control; :mod:`dvsc.pipeline.servo_subsample` builds the
  exact discrete model of that (:meth:`SampleSeries.per_period` gives the
  ``(n_steps, rate)`` samples).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from .._result import Result
from ..errors import InputError

__all__ = ["SampleSeries", "ServoSetup", "JOINT"]

#: The key, in the sample-file variances of a loop, of every file and every RRO harmonic together
#: (repeatable parts add coherently where they share spindle harmonics).
JOINT = "__joint__"


@dataclass(frozen=True, repr=False)
class SampleSeries(Result):
    """A recorded disturbance sequence at ``rate`` samples per controller period (module docstring).

    Attributes
    ----------
    name : str
    values : ndarray
        The samples (plant units).
    rate : int
        Samples per controller period.
    where : {"input", "output"}
    periodic : bool
        Repeated when a run is longer.
    source : str
        Where it came from (a file name).

    Examples
    --------
    >>> s = SampleSeries("w", np.arange(6.0), 2, "output", True)
    >>> s.at_instants(4).tolist(), s.per_period(2).tolist()
    ([0.0, 2.0, 4.0, 0.0], [[0.0, 1.0], [2.0, 3.0]])
    """

    name: str
    values: np.ndarray = field(metadata={"json": False})
    rate: int
    where: str
    periodic: bool = False
    source: str = ""

    @property
    def random(self) -> bool:
        """A recorded sequence is neither a model nor random (it is scored by its response)."""
        return False

    @property
    def kind(self) -> str:
        """``"samples"``."""
        return "samples"

    def stream(self, n_steps: int) -> np.ndarray:
        """The first ``n_steps * rate`` samples (repeated when periodic).

        Raises :class:`InputError` when a non-periodic sequence is too short.
        """
        need = int(n_steps) * self.rate
        v = self.values
        if v.size >= need:
            return v[:need]
        if not self.periodic:
            raise InputError(f"{self.name}: {v.size} samples; a run of {n_steps} steps at rate {self.rate} needs "
                             f"{need} (or a periodic sequence)")
        return v[np.arange(need) % v.size]

    def at_instants(self, n_steps: int) -> np.ndarray:
        """The sample at each controller instant ``k ts`` (every ``rate``-th value), ``(n_steps,)``."""
        return np.ascontiguousarray(self.stream(n_steps)[:: self.rate])

    def per_period(self, n_steps: int) -> np.ndarray:
        """The samples of each controller period, ``(n_steps, rate)``."""
        return self.stream(n_steps).reshape(int(n_steps), self.rate)

    def to_dict(self) -> dict:
        return {"name": self.name, "rate": self.rate, "where": self.where, "periodic": self.periodic,
                "source": self.source, "samples": int(self.values.size), "rms": float(np.sqrt(np.mean(self.values ** 2)))}


@dataclass(frozen=True, repr=False)
class ServoSetup(Result):
    """The loop and its scoring, beside plant and DVSC design: blocks, baseline, disturbances, PES options.

    Attributes
    ----------
    disturbances : tuple
        Models of :mod:`dvsc.models.disturbances` (RRO, NRRO, PSD, sensor, force).
    samples : tuple of SampleSeries
    input_blocks, output_blocks : tuple of FixedBlock
        Fixed blocks of the DVSC controller (at its output / its measurement).
    baseline : BaselineController or None
    track_pitch : float or None
        Output units (for % of track pitch).
    output : {"pes", "off_track"}
    combine : {"rss", "linear"}
    simulate_steps, transient_steps : int
        The simulated cross-check: steps scored, and steps run first and not scored.
    seed : int
    unit : str
        The output unit's name.

    Examples
    --------
    >>> ServoSetup().simulate_steps
    65536
    """

    disturbances: tuple = ()
    samples: tuple = ()
    input_blocks: tuple = ()
    output_blocks: tuple = ()
    baseline: Any = None
    track_pitch: float | None = None
    output: str = "pes"
    combine: str = "rss"
    simulate_steps: int = 1 << 16
    transient_steps: int = 2048
    seed: int = 0
    unit: str = "output units"

    def to_dict(self) -> dict:
        return {"disturbances": [{"name": d.name, "kind": d.kind, "where": d.where} for d in self.disturbances],
                "samples": [s.to_dict() for s in self.samples],
                "input_blocks": [b.name for b in self.input_blocks], "output_blocks": [b.name for b in self.output_blocks],
                "baseline": None if self.baseline is None else self.baseline.name, "track_pitch": self.track_pitch,
                "output": self.output, "combine": self.combine, "simulate_steps": self.simulate_steps,
                "transient_steps": self.transient_steps, "seed": self.seed, "unit": self.unit}


def family_figures(rows: dict, figures: dict, abs_key: str) -> tuple[dict, dict, dict, dict]:
    """Per controller of ``rows`` (name -> analyses of the members): mean, worst, stable count, worst row.

    ``figures``: figure -> larger is worse; the worst of ``abs_key`` is the one nearest 0. The mean and the
    worst are over the stable members with a finite value; the worst row is the least stable one, or else
    the one with the largest ``three_sigma``.
    """
    mean, worst, n_stable, worst_row = {}, {}, {}, {}
    for c, rs in rows.items():
        mean[c], worst[c] = {}, {}
        for key, high in figures.items():
            vals = [(getattr(r, key), r.member) for r in rs if r.stable and getattr(r, key) is not None
                    and math.isfinite(getattr(r, key))]
            if not vals:
                continue
            mean[c][key] = float(np.mean([v for v, _ in vals]))
            if key == abs_key:
                v, m = min(vals, key=lambda t: abs(t[0]))
            else:
                v, m = max(vals) if high else min(vals)
            worst[c][key] = {"value": float(v), "member": m}
        n_stable[c] = sum(r.stable for r in rs)
        bad = [r for r in rs if not r.stable]
        if bad:
            worst_row[c] = max(bad, key=lambda r: r.spectral_radius)
        elif rs:
            worst_row[c] = max(rs, key=lambda r: r.three_sigma)
    return mean, worst, n_stable, worst_row
