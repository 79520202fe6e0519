"""Dual-stage actuators (issue 17): a voice-coil motor and a piezoelectric microactuator moving one head.

Each actuator is a continuous sum of second-order modes with its own gain,
input delay (a fraction of a sample) and input unit::

    y_a / u_a = gain * sum_i g_i / (s^2 + 2 zeta_i w_i s + w_i^2),   w_i = 2 pi f_i   (f_i = 0: g_i / s^2)

realised block-diagonally (per mode its position and velocity contribution,
``p' = v``, ``v' = -w^2 p - 2 zeta w v + gain g u``) and sampled by exact ZOH
with its delay (:func:`dvsc.lti.c2d_delay`: the extra state ``u_a(k-1)``).
The two discrete blocks sit side by side::

    x = [x_vcm; x_pzt],   u = [u_vcm; u_pzt],
    y   = C_v x_vcm + C_p x_pzt          head position (the shared, measured output)
    y_p = C_p x_pzt                      PZT displacement (not measured: for the stroke limit)

so ``C`` has the two rows ``("position", "pzt")`` and ``B`` two columns. The
microactuator's stroke limit is a bound ``|y_p| <= stroke``
(:attr:`DualStagePlant.stroke`, output units), enforced in simulation and
reported as a 3-sigma fraction by :mod:`dvsc.analysis.mimo`.

:func:`example_dual_stage` is the project's example: a VCM with a rigid body and
six flexible modes (2.9-16.5 kHz), a PZT with three modes (21-46 kHz, above the
Nyquist frequency of the 25 us sampling: they alias), a 0.4-sample VCM and a
0.25-sample PZT delay, micrometre output, a 0.1 um track pitch and a
+-0.12 um stroke (PZT gain 20 nm/V).
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field, replace
from typing import Any, ClassVar

import numpy as np

from .._result import Result
from .._validate import as_positive, as_scalar
from ..errors import InputError
from ..lti import c2d, c2d_delay
from ._common import modal_blocks, mode_triple

__all__ = ["Actuator", "DualStagePlant", "dual_stage_plant", "actuator_matrices", "example_vcm", "example_pzt",
           "example_dual_stage", "toy_dual_stage", "OUTPUTS", "INPUTS"]

#: Rows of :attr:`DualStagePlant.C`: the head position (measured) and the PZT displacement.
OUTPUTS = ("position", "pzt")
#: Columns of :attr:`DualStagePlant.B`.
INPUTS = ("u_vcm", "u_pzt")
#: two sample times this close (relative) are one rate (25e-6 and 1 / 40e3)
_TS_RTOL = 1e-9
_ACCEPTED = "a (gain, frequency_hz, damping) triple or a mapping"


@dataclass(frozen=True)
class Actuator:
    """One actuator: a sum of modes, an overall gain, an input delay and an input unit.

    Parameters
    ----------
    name : str
    modes : tuple of (gain, frequency_hz, damping)
        Output units per input unit per s^2 (``frequency_hz = 0``: a rigid-body mode ``gain / s^2``).
    gain : float
        Overall factor on every mode (a family's gain perturbation), nonzero.
    input_delay : float
        Delay as a fraction of a sample, ``0 <= input_delay < 1``.
    input_unit : str
        ``"A"`` for a VCM current, ``"V"`` for a PZT voltage.

    Examples
    --------
    >>> a = Actuator("pzt", ((0.02 * (2 * np.pi * 2e4) ** 2, 2e4, 0.03),), input_unit="V")
    >>> round(a.dc_gain, 12), a.rigid
    (0.02, False)
    """

    name: str
    modes: tuple
    gain: float = 1.0
    input_delay: float = 0.0
    input_unit: str = "A"

    def __post_init__(self) -> None:
        if not isinstance(self.name, str) or not self.name:
            raise InputError(f"actuator name must be a non-empty string; got {self.name!r}")
        ms = tuple(mode_triple(m, f"{self.name}.modes[{i}]", _ACCEPTED) for i, m in enumerate(self.modes))
        if not ms:
            raise InputError(f"{self.name}.modes must contain at least one mode")
        object.__setattr__(self, "modes", ms)
        g = as_scalar(self.gain, f"{self.name}.gain")
        if g == 0:
            raise InputError(f"{self.name}.gain must be nonzero")
        object.__setattr__(self, "gain", g)
        d = as_scalar(self.input_delay, f"{self.name}.input_delay")
        if not 0.0 <= d < 1.0:
            raise InputError(f"{self.name}.input_delay is a fraction of a sample, 0 <= input_delay < 1; got {d:g}")
        object.__setattr__(self, "input_delay", d)
        if not isinstance(self.input_unit, str):
            raise InputError(f"{self.name}.input_unit must be a string such as 'A' or 'V'; got {self.input_unit!r}")

    @property
    def rigid(self) -> bool:
        """Whether a mode is a rigid body (the actuator integrates twice)."""
        return any(f == 0 for _, f, _ in self.modes)

    @property
    def dc_gain(self) -> float:
        """Static gain (output units per input unit); ``inf`` with a rigid-body mode."""
        if self.rigid:
            return math.inf
        return float(self.gain * sum(g / (2 * math.pi * f) ** 2 for g, f, _ in self.modes))

    def damped(self, min_damping: float) -> "Actuator":
        """The actuator with every flexible mode's damping raised to at least ``min_damping`` (a robust design model)."""
        zmin = as_scalar(min_damping, "min_damping")
        if not 0 <= zmin < 1:
            raise InputError(f"min_damping must be in [0, 1); got {zmin:g}")
        return replace(self, modes=tuple((g, f, max(z, zmin) if f > 0 else z) for g, f, z in self.modes))

    def perturbed(self, *, frequency: float = 1.0, damping: float = 1.0, gain: float = 1.0) -> "Actuator":
        """The actuator with every mode frequency, every damping and the gain scaled (family members)."""
        f, z, g = (as_positive(v, k) for v, k in ((frequency, "frequency"), (damping, "damping"), (gain, "gain")))
        ms = tuple((gm * (f * f if fr > 0 else 1.0), fr * f, zt * z) for gm, fr, zt in self.modes)
        return replace(self, modes=ms, gain=self.gain * g)


def actuator_matrices(act: Actuator) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Continuous block-diagonal realisation ``(A, B, C)`` of an actuator (module docstring).

    Parameters
    ----------
    act : Actuator

    Returns
    -------
    A : (2k, 2k) ndarray
    B : (2k, 1) ndarray
    C : (1, 2k) ndarray

    Raises
    ------
    InputError
        ``act`` is not an :class:`Actuator`.

    Examples
    --------
    >>> A, B, C = actuator_matrices(Actuator("vcm", ((1e9, 0.0, 0.0),)))
    >>> A.tolist(), B.ravel().tolist()
    ([[0.0, 1.0], [0.0, 0.0]], [0.0, 1000000000.0])
    """
    if not isinstance(act, Actuator):
        raise InputError(f"expected an Actuator; got {type(act).__name__}")
    return modal_blocks([(act.gain * g, f, z) for g, f, z in act.modes])


def _sample(act: Actuator, ts: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    A, B, C = actuator_matrices(act)
    if act.input_delay > 0:
        Ad, Bd = c2d_delay(A, B, ts, act.input_delay * ts)
        return Ad, Bd, np.hstack([C, np.zeros((1, 1))])
    Ad, Bd = c2d(A, B, ts)
    return Ad, Bd, C


@dataclass(frozen=True, repr=False)
class DualStagePlant(Result):
    """The sampled dual-stage plant (module docstring).

    Attributes
    ----------
    A : (n, n) ndarray
    B : (n, 2) ndarray
        Columns :data:`INPUTS`.
    C : (2, n) ndarray
        Rows :data:`OUTPUTS`: head position and PZT displacement.
    D : (2, 2) ndarray
    ts : float
    vcm, pzt : Actuator
    n_vcm, n_pzt : int
        Discrete states of each block (delay state included).
    stroke : float or None
        PZT stroke limit ``|y_p| <= stroke`` (output units).
    track_pitch : float or None
        Output units.
    output_unit : str
    state_names : tuple of str

    Examples
    --------
    >>> p = example_dual_stage()
    >>> p.B.shape, p.C.shape, p.n_vcm, p.n_pzt
    ((22, 2), (2, 22), 15, 7)
    """

    _plot_kind: ClassVar[str | None] = None

    A: np.ndarray
    B: np.ndarray
    C: np.ndarray
    D: np.ndarray
    ts: float
    vcm: Actuator = field(repr=False)
    pzt: Actuator = field(repr=False)
    n_vcm: int
    n_pzt: int
    stroke: float | None = None
    track_pitch: float | None = None
    output_unit: str = "output units"
    state_names: tuple = field(default=(), repr=False)
    input_blocks: tuple = field(default=((), ()), repr=False, metadata={"json": False})
    input_map: tuple = field(default=None, repr=False, metadata={"json": False})  # type: ignore[assignment]

    @property
    def n(self) -> int:
        """Number of discrete states."""
        return int(self.A.shape[0])

    @property
    def head(self) -> np.ndarray:
        """``(1, n)`` row of the head position (the measured output)."""
        return self.C[:1]

    @property
    def pzt_row(self) -> np.ndarray:
        """``(1, n)`` row of the PZT displacement."""
        return self.C[1:2]

    @property
    def bare_B(self) -> np.ndarray:
        """``(n, 2)``: the bare actuators' input columns (zero on the states of input blocks)."""
        if self.input_map is None:
            return self.B
        return self.input_map[2]

    def actuator_inputs(self, x: np.ndarray, v: np.ndarray) -> np.ndarray:
        """What the actuators get, ``[u_vcm, u_pzt]``, at state ``x`` with block inputs ``v`` (after the input
        blocks of :meth:`with_input_blocks`; ``v`` itself without blocks)."""
        if self.input_map is None:
            return np.asarray(v, float).copy()
        c, d, _ = self.input_map
        return c @ x + d * np.asarray(v, float)

    def block(self, which: str) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        """``(A, B, C, D)`` of one actuator alone (``"vcm"`` or ``"pzt"``), SISO, to its displacement."""
        if which == "vcm":
            s = slice(0, self.n_vcm)
            return self.A[s, s], self.B[s, :1], self.C[:1, s], np.zeros((1, 1))
        if which == "pzt":
            s = slice(self.n_vcm, self.n)
            return self.A[s, s], self.B[s, 1:], self.C[1:, s], np.zeros((1, 1))
        raise InputError(f"which must be 'vcm' or 'pzt'; got {which!r}")

    def perturbed(self, *, vcm: Mapping | None = None, pzt: Mapping | None = None) -> "DualStagePlant":
        """A family member: :meth:`Actuator.perturbed` on either actuator, sampled again (same input blocks)."""
        v = self.vcm.perturbed(**dict(vcm or {}))
        p = self.pzt.perturbed(**dict(pzt or {}))
        out = dual_stage_plant(v, p, ts=self.ts, stroke=self.stroke, track_pitch=self.track_pitch,
                               output_unit=self.output_unit)
        return out.with_input_blocks(*self.input_blocks) if any(self.input_blocks) else out

    def with_input_blocks(self, vcm: Sequence[Any] = (), pzt: Sequence[Any] = ()) -> "DualStagePlant":
        """The plant behind fixed discrete SISO blocks at its inputs (notches of a controller), states appended.

        Each block has ``A, B, C, D`` (e.g. :class:`dvsc.design.blocks.FixedBlock`) at the plant's sample
        time; ``u_vcm -> blocks -> VCM``, ``u_pzt -> blocks -> PZT``. :meth:`block` keeps returning the bare
        actuators; the rows of ``C`` stay head position and PZT displacement.
        """
        if any(self.input_blocks):
            raise InputError("the plant already has input blocks; add them to the bare plant")
        A, B, C = self.A, self.B, self.C
        n = A.shape[0]
        # what each actuator gets, u_act = c x + d v (v the input of the outermost block), and the bare columns
        cmap, dmap, Bbare = np.zeros((2, n)), np.ones(2), B.copy()
        for ch, blocks in ((0, tuple(vcm)), (1, tuple(pzt))):
            for i, b in enumerate(blocks):
                Ab, Bb, Cb, Db = (np.atleast_2d(np.asarray(getattr(b, k), float)) for k in "ABCD")
                if Bb.shape[1] != 1 or Cb.shape[0] != 1:
                    raise InputError(f"input block {i} of channel {ch} must be SISO")
                if abs(getattr(b, "ts", self.ts) - self.ts) > _TS_RTOL * self.ts:
                    raise InputError(f"input block {i} of channel {ch} runs at another sample time")
                nb = Ab.shape[0]
                # u_ch -> block -> old input ch: x_b+ = Ab x_b + Bb u_ch; old u_ch = Cb x_b + Db u_ch
                An = np.zeros((n + nb, n + nb))
                An[:n, :n], An[:n, n:] = A, B[:, [ch]] @ Cb
                An[n:, n:] = Ab
                Bn = np.zeros((n + nb, 2))
                Bn[:n] = B
                Bn[:n, ch] = B[:, ch] * Db[0, 0]
                Bn[n:, ch] = Bb[:, 0]
                cn = np.hstack([cmap, np.zeros((2, nb))])
                cn[ch, n:] = dmap[ch] * Cb[0]
                dmap[ch] *= Db[0, 0]
                cmap, Bbare = cn, np.vstack([Bbare, np.zeros((nb, 2))])
                A, B, C, n = An, Bn, np.hstack([C, np.zeros((2, nb))]), n + nb
        names = self.state_names + tuple(f"block[{i}]" for i in range(n - self.A.shape[0]))
        return replace(self, A=A, B=B, C=C, state_names=names, input_blocks=(tuple(vcm), tuple(pzt)),
                       input_map=(cmap, dmap, Bbare))

    def reduced(self, vcm_modes: int = 1, pzt_modes: int = 1) -> "DualStagePlant":
        """A reduced design model: the first modes of each actuator (a static gain kept where there is no rigid
        body), sampled like this plant, with the same input blocks."""
        def cut(act: Actuator, k: int) -> Actuator:
            if not 1 <= int(k) <= len(act.modes):
                raise InputError(f"{act.name}: keep between 1 and {len(act.modes)} modes; got {k!r}")
            kept = act.modes[:int(k)]
            if act.rigid:
                return replace(act, modes=kept)
            dc = sum(g / (2 * math.pi * f) ** 2 for g, f, _ in kept)
            full = sum(g / (2 * math.pi * f) ** 2 for g, f, _ in act.modes)
            return replace(act, modes=tuple((g * full / dc, f, z) for g, f, z in kept))

        out = dual_stage_plant(cut(self.vcm, vcm_modes), cut(self.pzt, pzt_modes), ts=self.ts, stroke=self.stroke,
                               track_pitch=self.track_pitch, output_unit=self.output_unit)
        return out.with_input_blocks(*self.input_blocks) if any(self.input_blocks) else out

    def design_model(self, min_damping: float) -> "DualStagePlant":
        """The plant with every flexible mode's damping at least ``min_damping`` (same states): a model-based
        controller designed on it does not rely on cancelling the lightly damped modes exactly, which a
        few per cent of frequency shift (temperature) would undo."""
        return dual_stage_plant(self.vcm.damped(min_damping), self.pzt.damped(min_damping), ts=self.ts,
                                stroke=self.stroke, track_pitch=self.track_pitch, output_unit=self.output_unit)

    def statespace(self) -> Any:
        """The discrete plant as a python-control ``StateSpace`` (inputs/outputs named)."""
        import control  # ~1.3 s CPU to import (measured by the lead): only when a system object is asked for

        return control.ss(self.A, self.B, self.C, self.D, self.ts, inputs=list(INPUTS), outputs=list(OUTPUTS))


def dual_stage_plant(vcm: Actuator, pzt: Actuator, *, ts: float, stroke: float | None = None,
                     track_pitch: float | None = None, output_unit: str = "output units") -> DualStagePlant:
    """Sample two actuators and join them at the head position (module docstring).

    Parameters
    ----------
    vcm, pzt : Actuator
        The coarse (usually with a rigid-body mode) and the fine actuator.
    ts : float
        Sample time (s).
    stroke : float, optional
        PZT stroke limit (output units, > 0).
    track_pitch : float, optional
        Output units (> 0).
    output_unit : str

    Returns
    -------
    DualStagePlant

    Raises
    ------
    InputError
        Not two :class:`Actuator`, a bad ``ts``, ``stroke`` or ``track_pitch``.

    Examples
    --------
    >>> v = Actuator("vcm", ((1e9, 0.0, 0.0),), input_delay=0.5)
    >>> p = Actuator("pzt", ((0.02 * (2 * np.pi * 2e4) ** 2, 2e4, 0.03),), input_unit="V")
    >>> d = dual_stage_plant(v, p, ts=25e-6, stroke=0.1)
    >>> d.n, d.state_names[2], d.stroke
    (5, 'vcm.u(k-1)', 0.1)
    """
    for a, k in ((vcm, "vcm"), (pzt, "pzt")):
        if not isinstance(a, Actuator):
            raise InputError(f"{k} must be an Actuator; got {type(a).__name__}")
    ts = as_positive(ts, "ts")
    st = None if stroke is None else as_positive(stroke, "stroke")
    tp = None if track_pitch is None else as_positive(track_pitch, "track_pitch")
    Av, Bv, Cv = _sample(vcm, ts)
    Ap, Bp, Cp = _sample(pzt, ts)
    nv, npz = Av.shape[0], Ap.shape[0]
    n = nv + npz
    A = np.zeros((n, n))
    A[:nv, :nv], A[nv:, nv:] = Av, Ap
    B = np.zeros((n, 2))
    B[:nv, 0], B[nv:, 1] = Bv[:, 0], Bp[:, 0]
    C = np.zeros((2, n))
    C[0, :nv], C[0, nv:], C[1, nv:] = Cv[0], Cp[0], Cp[0]
    names: list[str] = []
    for a, nb in ((vcm, nv), (pzt, npz)):
        for i, (_, f, _) in enumerate(a.modes):
            names += [f"{a.name}.mode{i}.p ({f:g} Hz)", f"{a.name}.mode{i}.v"]
        names += [f"{a.name}.u(k-1)"] * (nb - 2 * len(a.modes))
    return DualStagePlant(A, B, C, np.zeros((2, 2)), ts, vcm, pzt, nv, npz, st, tp, str(output_unit), tuple(names))


def example_vcm(**changes: Any) -> Actuator:
    """The example's voice-coil motor: rigid body (1e9 um/s^2/A) and six flexible modes, 0.4-sample delay.

    Parameters
    ----------
    **changes
        Fields of :class:`Actuator` to replace.

    Returns
    -------
    Actuator

    Raises
    ------
    InputError
        A bad replacement value.

    Examples
    --------
    >>> v = example_vcm()
    >>> len(v.modes), v.input_unit, v.input_delay
    (7, 'A', 0.4)
    """
    modes = ((1.0e9, 0.0, 0.0), (2.5e8, 2900.0, 0.02), (-1.5e8, 5200.0, 0.015), (2.0e8, 7400.0, 0.02),
             (1.0e8, 10500.0, 0.01), (-0.8e8, 13800.0, 0.015), (0.6e8, 16500.0, 0.01))
    return replace(Actuator("vcm", modes, input_delay=0.4, input_unit="A"), **changes)


def example_pzt(**changes: Any) -> Actuator:
    """The example's microactuator: 20 nm/V static gain in three modes (21, 31, 46 kHz), 0.25-sample delay.

    Parameters
    ----------
    **changes
        Fields of :class:`Actuator` to replace.

    Returns
    -------
    Actuator

    Raises
    ------
    InputError
        A bad replacement value.

    Examples
    --------
    >>> p = example_pzt()
    >>> len(p.modes), round(p.dc_gain, 6), p.input_unit
    (3, 0.02, 'V')
    """
    w = [2 * math.pi * f for f in (21000.0, 31000.0, 46000.0)]
    dc = (0.0185, 0.0025, -0.001)  # um/V per mode: sums to 0.02 um/V
    modes = tuple((d * wi * wi, wi / (2 * math.pi), z) for d, wi, z in zip(dc, w, (0.03, 0.02, 0.02)))
    return replace(Actuator("pzt", modes, input_delay=0.25, input_unit="V"), **changes)


def example_dual_stage(*, ts: float = 25e-6, stroke: float = 0.12, track_pitch: float = 0.1) -> DualStagePlant:
    """The example dual-stage plant (module docstring), micrometre output.

    Parameters
    ----------
    ts : float
        Sample time (s), 20-40 us in practice.
    stroke : float
        PZT stroke limit (um).
    track_pitch : float
        um.

    Returns
    -------
    DualStagePlant

    Raises
    ------
    InputError
        Bad values.

    Examples
    --------
    >>> p = example_dual_stage()
    >>> p.ts, p.stroke, p.output_unit
    (2.5e-05, 0.12, 'um')
    """
    return dual_stage_plant(example_vcm(), example_pzt(), ts=ts, stroke=stroke, track_pitch=track_pitch,
                            output_unit="um")


def toy_dual_stage(*, ts: float = 25e-6, stroke: float = 0.12, track_pitch: float = 0.1) -> DualStagePlant:
    """A small dual-stage plant for quick examples: a VCM rigid body and a one-mode PZT (6 states).

    The VCM is ``1e9 / s^2`` um/A with a 0.4-sample delay, the PZT 20 nm/V in one mode at 25 kHz
    (damping 0.03, aliasing to 15 kHz at 25 us) with a 0.25-sample delay: the structure of
    :func:`example_dual_stage` without its flexible VCM modes, so that designs take milliseconds.

    Parameters
    ----------
    ts : float
    stroke, track_pitch : float
        um.

    Returns
    -------
    DualStagePlant

    Raises
    ------
    InputError
        Bad values.

    Examples
    --------
    >>> p = toy_dual_stage()
    >>> p.n, round(p.pzt.dc_gain, 12)
    (6, 0.02)
    """
    w = 2 * math.pi * 25e3
    vcm = Actuator("vcm", ((1.0e9, 0.0, 0.0),), input_delay=0.4, input_unit="A")
    pzt = Actuator("pzt", ((0.02 * w * w, 25e3, 0.03),), input_delay=0.25, input_unit="V")
    return dual_stage_plant(vcm, pzt, ts=ts, stroke=stroke, track_pitch=track_pitch, output_unit="um")
