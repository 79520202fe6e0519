"""Demonstration problems for the design rules: a resonant drive with a pivot mode, its family, an RHP-zero plant.

Every number here is a physical parameter (mode frequencies, dampings and
gains, noise levels), not a result; the rules' tests, the PES-search
benchmark and the README use these problems.

* :func:`demo_drive`: a hard-disk actuator in **tracks** per **ampere**: a
  pivot mode at 90 Hz (bearing stiffness, so a constant force leaves a static
  error without integral action) and six flexible modes from 2.8 to 22 kHz
  (the last above the 20 kHz Nyquist frequency: it aliases), one of them
  with a negative residue; sampled at 25 us with an input delay of half a
  sample. Disturbances: RRO at the 120 Hz spindle harmonics, NRRO/flutter
  (white noise through a first-order 1.2 kHz low pass) at the output,
  sensor noise, and white force noise at the input.
* :func:`demo_family`: the drive with every resonance shifted by -4 %, 0 and
  +4 % and the damping nominal or 20 % lower (six members).
* :func:`demo_rhp_drive`: a drive whose continuous transfer function has a
  genuine right-half-plane zero at 4 kHz (a flexible suspension whose
  motion opposes the arm's), a pivot mode at 60 Hz and a 6.5 kHz
  resonance; output in micrometres, input in volts, 40 us sampling.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import numpy as np

from .._result import Result
from ..models.disturbances import force_noise, nrro, rro, sensor_noise
from .family import FamilyMember
from .plant import SampledPlant, plant_from_modes, sample_plant

__all__ = ["DemoProblem", "demo_drive", "demo_family", "demo_rhp_drive", "DRIVE_MODES", "DRIVE_TS"]

#: Sample time of the demo drive (s).
DRIVE_TS = 25e-6
#: Rigid-body gain scale (tracks / (A s^2)): |P| = 1 track/A near 1.5 kHz.
DRIVE_G0 = 9.0e7
#: (relative gain, frequency Hz, damping): pivot mode, then six flexible modes (one negative residue).
DRIVE_MODES = ((1.0, 90.0, 0.2), (0.06, 2800.0, 0.02), (-0.03, 4600.0, 0.015), (0.12, 7300.0, 0.01),
               (0.05, 10800.0, 0.01), (0.08, 15500.0, 0.008), (0.06, 22000.0, 0.01))


@dataclass(frozen=True, repr=False)
class DemoProblem(Result):
    """A plant with its disturbance models and track pitch.

    Attributes
    ----------
    plant : SampledPlant
    disturbances : tuple
        :mod:`dvsc.models.disturbances` models.
    track_pitch : float
        In the plant's output unit.
    modes : tuple
        ``(gain, frequency_hz, damping)`` per mode (empty for a transfer-function plant).
    name : str

    Examples
    --------
    >>> d = demo_drive()
    >>> d.plant.n, d.plant.output_unit, len(d.disturbances), d.track_pitch
    (15, 'tracks', 4, 1.0)
    """

    plant: SampledPlant
    disturbances: tuple
    track_pitch: float
    modes: tuple = ()
    name: str = "demo"


def _low_pass(w: float) -> Any:
    """``w / (s + w)`` as a continuous state space (the NRRO shaping filter)."""
    import control  # ~1.3 s to import; dvsc.pipeline.family has already paid it on this path

    return control.ss([[-w]], [[w]], [[1.0]], [[0.0]])


def _drive_modes(freq_factor: float = 1.0, damping_factor: float = 1.0, output_scale: float = 1.0,
                 input_scale: float = 1.0) -> tuple:
    g = DRIVE_G0 * output_scale * input_scale
    out = []
    for i, (k, f, z) in enumerate(DRIVE_MODES):
        if i == 0:  # the pivot mode stays (the family perturbs the resonances)
            out.append((k * g, f, z))
        else:
            out.append((k * g, f * freq_factor, z * damping_factor))
    return tuple(out)


def demo_drive(*, output_scale: float = 1.0, input_scale: float = 1.0, freq_factor: float = 1.0,
               damping_factor: float = 1.0, ts: float = DRIVE_TS) -> DemoProblem:
    """The resonant demo drive and its disturbances (module docstring).

    Parameters
    ----------
    output_scale : float
        Output unit change (``y -> output_scale y``; disturbances and track pitch follow).
    input_scale : float
        Input unit change (``u -> u / input_scale``, so the plant gain grows by it; force noise follows).
    freq_factor, damping_factor : float
        Factors on the flexible modes' frequencies and dampings.
    ts : float
        Sample time (s).

    Returns
    -------
    DemoProblem

    Raises
    ------
    InputError
        Non-positive factors (through the plant builders).

    Examples
    --------
    >>> from dvsc.pipeline.rules_scale import plant_scales
    >>> a, b = demo_drive(), demo_drive(output_scale=1e3)
    >>> round(plant_scales(b.plant).gain / plant_scales(a.plant).gain, 9), b.track_pitch
    (1000.0, 1000.0)
    """
    c, b = float(output_scale), float(input_scale)
    modes = _drive_modes(freq_factor, damping_factor, c, b)
    unit = "tracks" if c == 1.0 else f"tracks/{c:g}"
    p = plant_from_modes(modes, ts=ts, input_delay=0.5, output_unit=unit, input_unit="A" if b == 1.0 else f"A*{b:g}")
    w = 2 * math.pi * 1200.0
    flutter = nrro(_low_pass(w), rms=0.012 * c, name="NRRO")
    dist = (rro(120.0, [0.04 * c, 0.015 * c, 0.008 * c], [0.0, 60.0, 150.0], name="RRO"), flutter,
            sensor_noise(0.004 * c), force_noise(2.0e-4 / b))
    return DemoProblem(p, dist, c, modes, "demo resonant drive")


def demo_family(**kw: Any) -> tuple[FamilyMember, ...]:
    """Six members: resonances -4 %, 0, +4 %; damping nominal or -20 % (module docstring).

    Parameters
    ----------
    **kw
        ``output_scale``, ``input_scale`` as :func:`demo_drive`.

    Returns
    -------
    tuple of FamilyMember

    Raises
    ------
    InputError
        As :func:`demo_drive`.

    Examples
    --------
    >>> [m.name for m in demo_family()][:3]
    ['f -4 %', 'f +0 %', 'f +4 %']
    """
    out = []
    for dz in (1.0, 0.8):
        for df in (0.96, 1.0, 1.04):
            name = f"f {100 * (df - 1):+.0f} %" + ("" if dz == 1.0 else ", damping -20 %")
            p = demo_drive(freq_factor=df, damping_factor=dz, **kw).plant
            out.append(FamilyMember(name, p, {"frequency": df, "damping": dz}))
    return tuple(out)


def demo_rhp_drive(*, output_scale: float = 1.0, input_scale: float = 1.0) -> DemoProblem:
    """A drive with a continuous right-half-plane zero at 4 kHz (module docstring).

    ``P(s) = g (1 - s/wz) / ((s^2 + 2 z_p w_p s + w_p^2)(s^2/w_r^2 + 2 z_r s/w_r + 1))``,
    ``wz = 2 pi 4000``, pivot ``w_p = 2 pi 60`` (``z_p = 0.15``), resonance
    ``w_r = 2 pi 6500`` (``z_r = 0.02``), ``g = 2.5e7`` um/(V s^2); input delay
    0.3 sample at 40 us; track pitch 0.1 um.

    Parameters
    ----------
    output_scale : float
        Output unit change (disturbances and pitch follow).
    input_scale : float
        Input unit change (``u -> u / input_scale``; the force noise follows).

    Returns
    -------
    DemoProblem

    Raises
    ------
    InputError
        A non-positive scale (through the plant builder).

    Examples
    --------
    >>> d = demo_rhp_drive()
    >>> d.plant.n, d.plant.output_unit
    (5, 'um')
    """
    c, b = float(output_scale), float(input_scale)
    wz, wp, zp, wr, zr = 2 * math.pi * 4000.0, 2 * math.pi * 60.0, 0.15, 2 * math.pi * 6500.0, 0.02
    g = 2.5e7 * c * b
    # a cascade in physical states (a companion-form realization of this tf spans 1e-20..1e16 and no Riccati
    # solution of it can be certified): resonance r'' = wr^2 (u - r) - 2 zr wr r' with rho = r'/wr, then the
    # pivot q'' = g r - wp^2 q - 2 zp wp q', and y = q - q'/wz (the numerator 1 - s/wz)
    A = np.array([[0.0, wr, 0.0, 0.0], [-wr, -2 * zr * wr, 0.0, 0.0], [0.0, 0.0, 0.0, 1.0],
                  [g, 0.0, -wp * wp, -2 * zp * wp]])
    B = np.array([[0.0], [wr], [0.0], [0.0]])
    C = np.array([[0.0, 0.0, 1.0, -1.0 / wz]])
    unit = "um" if c == 1.0 else f"um/{c:g}"
    p = sample_plant(A, B, C, np.zeros((1, 1)), ts=40e-6, input_delay=0.3, output_unit=unit,
                     input_unit="V" if b == 1.0 else f"V*{b:g}",
                     state_names=("suspension r", "suspension r'/wr", "arm q", "arm q'"))
    w = 2 * math.pi * 800.0
    flutter = nrro(_low_pass(w), rms=0.002 * c, name="NRRO")
    dist = (rro(90.0, [0.004 * c, 0.002 * c], name="RRO"), flutter, sensor_noise(5e-4 * c), force_noise(2e-4 / b))
    return DemoProblem(p, dist, 0.1 * c, (), "demo RHP-zero drive")
