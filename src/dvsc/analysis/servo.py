"""The servo loop that is implemented: plant, controller, fixed blocks and where disturbances enter.

:func:`servo_loop` assembles the discrete closed loop (issue 10.4)::

    plant     x_p(k+1) = A_p x_p + B_p u_p,   y = C_p x_p + D_p u_p      (input delay states included)
              u_p = u + d_in                    (input / force disturbances enter with the control)
    sensor    y_m = y + d_out + n                (runout at the output, sensor noise)
    blocks    y_c = Fo(y_m),  u = Fi(u_k)        (extra output_blocks / input_blocks, outside the controller)
    controller
      ImplementedController   inputs [y_c, r], outputs [u_k, S, (d_hat)]
      BaselineController      u_k = C(z) e,  e = r - y_c
      any discrete system     as a baseline: from e = r - y_c to u_k

Exogenous inputs ``("r", "d_in", "d_out", "n")``; outputs ``("pes",
"off_track", "position", "u")`` plus ``"S"`` and ``"d_hat"`` when the
controller has them, where

* ``pes = y_m - r``: the position error signal the controller sees (with sensor noise);
* ``off_track = y + d_out - r``: the true position of the head relative to the track;
* ``position = y``: the plant output;
* ``u``: the plant input from the controller (after all blocks, without ``d_in``).

Loop functions (SISO, negative-feedback convention): the loop broken at the
plant input ``L = -T(v -> u)`` with the plant input cut and driven by ``v``
(``L = K P`` for ``u = -K y``); ``S = 1/(1 + L)`` equals ``T(d_out -> pes)``,
``T = 1 - S`` (``= -T(n -> position)``), the control sensitivity ``KS =
T(d_out -> u)`` (sign as it is: ``-K S``). Margins and the exact peak of
``|S|`` come from :func:`dvsc.analysis.margins.margins` on ``L`` with the
closed-loop poles of the assembled loop.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any, Sequence

import numpy as np

from .._result import Result
from .._validate import as_system
from ..design.baseline import BaselineController
from ..design.blocks import SAMPLE_TIME_RTOL, FixedBlock, series_matrices
from ..design.implemented import ImplementedController
from ..errors import InputError
from ..lti.freqresp import ReducedSystems
from ..models.disturbances import as_disturbances
from .closedloop import default_grid, stability
from .margins import margins

__all__ = ["ServoLoop", "servo_loop", "closed_loop_poles", "stable", "LoopFunctions", "loop_functions",
           "frequency_grid", "loop_margins", "EXOGENOUS", "ALGEBRAIC_LOOP_RCOND"]

#: Exogenous inputs of every assembled loop, in order.
EXOGENOUS = ("r", "d_in", "d_out", "n")
_CHANNEL = {"input": "d_in", "output": "d_out", "sensor": "n"}
#: ``I - D M`` of the interconnection with a reciprocal condition number below
#: this is singular: the loop has a delay-free algebraic loop (plant and
#: controller both with direct feedthrough and unit loop gain at z = inf).
ALGEBRAIC_LOOP_RCOND = 1e-12


class LoopPoles:
    """The closed-loop poles of a loop with matrix ``A`` and sample time ``ts`` (:class:`ServoLoop`, ``DualLoop``)."""

    @property
    def poles(self) -> np.ndarray:
        """Closed-loop poles (eigenvalues of ``A``)."""
        return np.linalg.eigvals(self.A).astype(complex) if self.A.size else np.zeros(0, complex)

    @property
    def stable(self) -> bool:
        """All closed-loop poles strictly inside the unit circle (:func:`dvsc.analysis.closedloop.stability`)."""
        return bool(stability(self.poles, self.ts)[0])

    @property
    def unstable_reason(self) -> str | None:
        """The worst pole, in words, when the loop is not stable; else None."""
        return stability(self.poles, self.ts)[1]

    @property
    def spectral_radius(self) -> float:
        """``max |z|`` over the closed-loop poles."""
        return float(np.max(np.abs(self.poles))) if self.A.size else 0.0


@dataclass(frozen=True, repr=False)
class ServoLoop(Result, LoopPoles):
    """The assembled discrete closed loop (module docstring).

    Attributes
    ----------
    A, B, C, D : ndarray
        Closed loop from :data:`EXOGENOUS` to ``outputs``.
    ts : float
    outputs, states : tuple of str
    L : tuple of ndarray
        ``(A, B, C, D)`` of the loop broken at the plant input (negative-feedback form).
    plant : tuple of ndarray
        ``(A, B, C, D)`` of the plant.
    controller_io : tuple of ndarray
        ``(A, B, C, D)`` of the controller with inputs ``[y_c, r]`` and its outputs.
    controller_kind : str
        ``"dvsc"``, ``"baseline"`` or ``"system"``.
    disturbances : tuple
        The disturbance models of the loop (:mod:`dvsc.models.disturbances`).
    n_plant, n_controller : int

    Examples
    --------
    >>> import control
    >>> from dvsc.design.baseline import pid
    >>> P = control.ss([[1.0, 1e-4], [0.0, 1.0]], [[5e-9], [1e-4]], [[1e3, 0.0]], 0.0, 1e-4)
    >>> loop = servo_loop(P, pid(300.0, 2e4, 1.0, 1e-4, tau=2e-4))
    >>> loop.outputs, loop.stable
    (('pes', 'off_track', 'position', 'u'), True)
    """

    A: np.ndarray
    B: np.ndarray
    C: np.ndarray
    D: np.ndarray
    ts: float
    outputs: tuple
    states: tuple
    L: tuple = field(repr=False)
    plant: tuple = field(repr=False)
    controller_io: tuple = field(repr=False)
    controller_kind: str = "system"
    disturbances: tuple = ()
    n_plant: int = 0
    n_controller: int = 0

    @property
    def statespace(self) -> Any:
        """The closed loop as a named discrete ``control.StateSpace``."""
        import control  # ~1.3 s to import (docs/STATUS.md): only when a system object is asked for

        return control.ss(self.A, self.B, self.C, self.D, self.ts, inputs=list(EXOGENOUS),
                          outputs=list(self.outputs), states=list(self.states))

    @property
    def loop_statespace(self) -> Any:
        """``L`` (broken at the plant input) as a discrete ``control.StateSpace``."""
        import control  # as in statespace

        return control.ss(*self.L, self.ts)

    def channel(self, inp: str, out: str) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        """``(A, B, C, D)`` from one exogenous input (or a disturbance's ``where``) to one output."""
        i, o = _index(EXOGENOUS, _CHANNEL.get(inp, inp), "input"), _index(self.outputs, out, "output")
        return self.A, self.B[:, [i]], self.C[[o]], self.D[[o]][:, [i]]

    def freqresp(self, inp: str, out: str, omega: Any) -> np.ndarray:
        """Complex response of one channel at ``omega`` (rad/s), by :mod:`dvsc.lti.freqresp`."""
        A, B, C, D = self.channel(inp, out)
        return ReducedSystems(A, B, C, D, dt=self.ts)(omega)[:, 0, 0]


def _index(names: Sequence[str], name: str, what: str) -> int:
    if name not in names:
        raise InputError(f"unknown {what} {name!r}; the loop has {list(names)}")
    return list(names).index(name)


def _controller(controller: Any, ts: float) -> tuple[tuple, tuple, str]:
    """``((A, B, C, D) with inputs [y_c, r], output names, kind)``."""
    if isinstance(controller, ImplementedController):
        A, B, C, D = controller.A, controller.B, controller.C, controller.D
        if B.shape[1] == 1:
            B, D = np.hstack([B, np.zeros_like(B)]), np.hstack([D, np.zeros_like(D)])
        kind, outs, step = "dvsc", tuple(controller.outputs), controller.ts
    else:
        if isinstance(controller, BaselineController):
            A, B, C, D, step, kind = controller.A, controller.B, controller.C, controller.D, controller.ts, "baseline"
        else:
            s = as_system(controller, name="controller", domain="discrete")
            if s.B.shape[1] != 1 or s.C.shape[0] != 1:
                raise InputError(f"controller must be SISO (from e = r - y to u); got {s.C.shape[0]}x{s.B.shape[1]}")
            A, B, C, D, step, kind = s.A, s.B, s.C, s.D, float(s.dt), "system"
        B, D = np.hstack([-B, B]), np.hstack([-D, D])  # e = r - y_c
        outs = ("u",)
    if abs(step - ts) > SAMPLE_TIME_RTOL * ts:
        raise InputError(f"the controller runs at ts = {step:g} s but the plant at {ts:g} s")
    return (A, B, C, D), outs, kind


def _blocks(blocks: Sequence[FixedBlock], ts: float, name: str) -> tuple:
    for i, b in enumerate(blocks):
        if not isinstance(b, FixedBlock):
            raise InputError(f"{name}[{i}] must be a FixedBlock; got {type(b).__name__}")
        if abs(b.ts - ts) > SAMPLE_TIME_RTOL * ts:
            raise InputError(f"{name}[{i}] ({b.name}) runs at ts = {b.ts:g} s; the loop at {ts:g} s")
    return series_matrices(*((b.A, b.B, b.C, b.D) for b in blocks))


def _connect(subs: list[tuple], M: np.ndarray, N: np.ndarray, P: np.ndarray, Q: np.ndarray):
    """Interconnection: subsystem inputs ``u = M y + N w``, outputs ``z = P y + Q w`` (y: subsystem outputs).

    With the block-diagonal ``(A, B, C, D)`` of the subsystems, ``y = E (C x + D N w)``, ``E = (I - D M)^-1``.
    """
    n = [s[0].shape[0] for s in subs]
    m = [s[1].shape[1] for s in subs]
    p = [s[2].shape[0] for s in subs]
    A, B = np.zeros((sum(n), sum(n))), np.zeros((sum(n), sum(m)))
    C, D = np.zeros((sum(p), sum(n))), np.zeros((sum(p), sum(m)))
    r = c = k = 0
    for s, ni, mi, pi in zip(subs, n, m, p):
        A[r:r + ni, r:r + ni], B[r:r + ni, c:c + mi] = s[0], s[1]
        C[k:k + pi, r:r + ni], D[k:k + pi, c:c + mi] = s[2], s[3]
        r, c, k = r + ni, c + mi, k + pi
    IDM = np.eye(D.shape[0]) - D @ M
    if 1.0 / np.linalg.cond(IDM) < ALGEBRAIC_LOOP_RCOND:
        raise InputError("the loop has an algebraic loop without delay (plant and controller both with direct "
                         "feedthrough and unit loop gain at z = inf); it cannot be implemented")
    E = np.linalg.inv(IDM)
    EC, EDN = E @ C, E @ D @ N
    return A + B @ M @ EC, B @ (M @ EDN + N), P @ EC, P @ EDN + Q


def servo_loop(plant: Any, controller: Any, *, disturbances: Any = (), input_blocks: Sequence[FixedBlock] = (),
               output_blocks: Sequence[FixedBlock] = (), ts: float | None = None) -> ServoLoop:
    """Assemble the servo loop that is implemented (module docstring).

    Parameters
    ----------
    plant : control.StateSpace, TransferFunction or (A, B, C[, D])
        Discrete SISO plant (input delay states included), e.g. from
        :func:`dvsc.lti.c2d_delay`.
    controller : ImplementedController, BaselineController or a discrete SISO system
        A plain system is read as a baseline: from ``e = r - y`` to ``u``.
    disturbances : disturbance model or sequence, optional
        Kept with the loop for :mod:`dvsc.analysis.pes` (their ``where``
        picks the exogenous input: ``input -> d_in``, ``output -> d_out``,
        ``sensor -> n``).
    input_blocks, output_blocks : sequence of FixedBlock
        Blocks outside the controller (the controller does not know of them).
    ts : float, optional
        Sample time with a tuple plant.

    Returns
    -------
    ServoLoop

    Raises
    ------
    InputError
        A continuous or non-SISO plant or controller, different sample
        times, an algebraic loop, a bad disturbance list.

    Examples
    --------
    >>> import control
    >>> from dvsc.design.baseline import pid
    >>> P = control.ss([[1.0, 1e-4], [0.0, 1.0]], [[5e-9], [1e-4]], [[1e3, 0.0]], 0.0, 1e-4)
    >>> loop = servo_loop(P, pid(300.0, 2e4, 1.0, 1e-4, tau=2e-4))
    >>> bool(abs(loop.freqresp("d_out", "pes", [1.0])[0]) < 1e-4)  # |S| -> 0 at low frequency (integral action)
    True
    """
    args = plant[:4] if isinstance(plant, tuple) else (plant,)
    p = as_system(*args, dt=ts, name="plant", domain="discrete")
    if p.B.shape[1] != 1 or p.C.shape[0] != 1:
        raise InputError(f"plant must be single-input single-output; got {p.C.shape[0]}x{p.B.shape[1]}")
    step = float(p.dt)
    K, kouts, kind = _controller(controller, step)
    Fi = _blocks(input_blocks, step, "input_blocks")
    Fo = _blocks(output_blocks, step, "output_blocks")
    dist = as_disturbances(disturbances)
    ny_k = K[2].shape[0]
    # subsystem outputs y = [yP (1); yK (ny_k); yFi (1); yFo (1)], inputs u = [uP; uK (y_c, r); uFi; uFo]
    iP, iK, iFi, iFo = 0, 1, 1 + ny_k, 2 + ny_k
    ny = 3 + ny_k
    M = np.zeros((5, ny))
    M[0, iFi] = 1.0          # u_p = u + d_in
    M[1, iFo] = 1.0          # controller measurement = y_c
    M[3, iK] = 1.0           # input blocks <- controller's u
    M[4, iP] = 1.0           # output blocks <- y + d_out + n
    N = np.zeros((5, 4))
    N[0, 1] = 1.0
    N[2, 0] = 1.0            # controller r
    N[4, 2] = N[4, 3] = 1.0
    extra = [o for o in kouts if o != "u"]
    outs = ("pes", "off_track", "position", "u", *extra)
    P = np.zeros((len(outs), ny))
    Q = np.zeros((len(outs), 4))
    P[0, iP] = P[1, iP] = P[2, iP] = 1.0
    Q[0] = [-1.0, 0.0, 1.0, 1.0]
    Q[1] = [-1.0, 0.0, 1.0, 0.0]
    P[3, iFi] = 1.0
    for j, o in enumerate(extra):
        P[4 + j, iK + kouts.index(o)] = 1.0
    subs = [(p.A, p.B, p.C, p.D), K, Fi, Fo]
    A, B, C, D = _connect(subs, M, N, P, Q)
    # the loop broken at the plant input: u_p = v, output u (the controller's, through the input blocks)
    Mo = M.copy()
    Mo[0, iFi] = 0.0
    No = np.zeros((5, 1))
    No[0, 0] = 1.0
    Po = np.zeros((1, ny))
    Po[0, iFi] = -1.0        # L = -T(v -> u)
    La, Lb, Lc, Ld = _connect(subs, Mo, No, Po, np.zeros((1, 1)))
    names = tuple(f"plant[{i}]" for i in range(p.A.shape[0])) + tuple(f"ctrl[{i}]" for i in range(K[0].shape[0])) \
        + tuple(f"in_block[{i}]" for i in range(Fi[0].shape[0])) + tuple(f"out_block[{i}]" for i in range(Fo[0].shape[0]))
    return ServoLoop(A, B, C, D, step, outs, names, (La, Lb, Lc, Ld), (p.A, p.B, p.C, p.D), K, kind, dist,
                     p.A.shape[0], K[0].shape[0])


def closed_loop_poles(loop: ServoLoop) -> np.ndarray:
    """Poles of the assembled closed loop.

    Parameters
    ----------
    loop : ServoLoop

    Returns
    -------
    ndarray of complex

    Raises
    ------
    InputError
        If ``loop`` is not a :class:`ServoLoop`.

    Examples
    --------
    >>> import control
    >>> from dvsc.design.baseline import pid
    >>> P = control.ss([[0.5]], [[1.0]], [[1.0]], 0.0, 1e-3)
    >>> closed_loop_poles(servo_loop(P, pid(0.25, 0.0, 0.0, 1e-3))).round(6).tolist()
    [(0.25+0j)]
    """
    if not isinstance(loop, ServoLoop):
        raise InputError(f"loop must be a ServoLoop (from servo_loop); got {type(loop).__name__}")
    return loop.poles


def stable(loop: ServoLoop) -> bool:
    """Whether every closed-loop pole is strictly inside the unit circle.

    Parameters
    ----------
    loop : ServoLoop

    Returns
    -------
    bool

    Raises
    ------
    InputError
        If ``loop`` is not a :class:`ServoLoop`.

    Examples
    --------
    >>> import control
    >>> from dvsc.design.baseline import pid
    >>> P = control.ss([[0.5]], [[1.0]], [[1.0]], 0.0, 1e-3)
    >>> stable(servo_loop(P, pid(0.25, 0.0, 0.0, 1e-3))), stable(servo_loop(P, pid(-2.0, 0.0, 0.0, 1e-3)))
    (True, False)
    """
    return bool(stability(closed_loop_poles(loop), loop.ts)[0])


@dataclass(frozen=True, repr=False)
class LoopFunctions(Result):
    """``L``, ``S``, ``T`` and ``KS`` of a servo loop on a frequency grid (module docstring).

    Attributes
    ----------
    omega : ndarray
        rad/s.
    L, S, T, KS : ndarray of complex
    stable : bool
    unstable_reason : str or None
    ts : float

    Examples
    --------
    >>> import control
    >>> from dvsc.design.baseline import pid
    >>> P = control.ss([[1.0, 1e-4], [0.0, 1.0]], [[5e-9], [1e-4]], [[1e3, 0.0]], 0.0, 1e-4)
    >>> lf = loop_functions(servo_loop(P, pid(300.0, 2e4, 1.0, 1e-4, tau=2e-4)), omega=[10.0, 100.0])
    >>> bool(np.allclose(lf.S * (1 + lf.L), 1.0)), bool(np.allclose(lf.S + lf.T, 1.0))
    (True, True)
    """

    _plot_kind = "loop_functions"

    omega: np.ndarray
    L: np.ndarray
    S: np.ndarray
    T: np.ndarray
    KS: np.ndarray
    stable: bool
    unstable_reason: str | None
    ts: float


def frequency_grid(loop: ServoLoop, *, points: int = 2000) -> np.ndarray:
    """Log grid up to Nyquist with points at and around every complex pole of the loop (open and closed).

    Parameters
    ----------
    loop : ServoLoop
    points : int
        Points of the logarithmic part (:func:`dvsc.analysis.closedloop.default_grid`).

    Returns
    -------
    ndarray
        Ascending frequencies (rad/s), the last ``pi / ts``.

    Raises
    ------
    InputError
        ``loop`` not a :class:`ServoLoop`.

    Examples
    --------
    >>> import control
    >>> from dvsc.design.baseline import pid
    >>> P = control.ss([[0.5]], [[1.0]], [[1.0]], 0.0, 1e-3)
    >>> w = frequency_grid(servo_loop(P, pid(0.25, 0.0, 0.0, 1e-3)), points=50)
    >>> bool(np.isclose(w[-1], np.pi / 1e-3))
    True
    """
    if not isinstance(loop, ServoLoop):
        raise InputError(f"loop must be a ServoLoop (from servo_loop); got {type(loop).__name__}")
    return default_grid(np.concatenate([loop.poles, np.linalg.eigvals(loop.L[0]) if loop.L[0].size else []]),
                        loop.ts, points=points)


def loop_functions(loop: ServoLoop, *, omega: Any = None) -> LoopFunctions:
    """``L`` (broken at the plant input), ``S``, ``T`` and ``KS`` of the implemented loop on a grid.

    Parameters
    ----------
    loop : ServoLoop
    omega : array_like, optional
        Frequencies (rad/s); default :func:`frequency_grid`.

    Returns
    -------
    LoopFunctions

    Raises
    ------
    InputError
        ``loop`` not a :class:`ServoLoop`; bad frequencies.

    Examples
    --------
    >>> import control
    >>> from dvsc.design.baseline import pid
    >>> P = control.ss([[0.5]], [[1.0]], [[1.0]], 0.0, 1e-3)
    >>> lf = loop_functions(servo_loop(P, pid(0.25, 0.0, 0.0, 1e-3)), omega=[0.0])
    >>> round(complex(lf.L[0]).real, 12), round(complex(lf.S[0]).real, 12)  # L(1) = 0.25 / (1 - 0.5)
    (0.5, 0.666666666667)
    """
    if not isinstance(loop, ServoLoop):
        raise InputError(f"loop must be a ServoLoop (from servo_loop); got {type(loop).__name__}")
    w = frequency_grid(loop) if omega is None else np.atleast_1d(np.asarray(omega, dtype=float))
    Lw = ReducedSystems(*loop.L, dt=loop.ts)(w)[:, 0, 0]
    iS, iU = EXOGENOUS.index("d_out"), loop.outputs.index("u")
    red = ReducedSystems(loop.A, loop.B[:, [iS]], loop.C[[0, iU]], loop.D[[0, iU]][:, [iS]], dt=loop.ts)
    G = red(w)
    S, KS = G[:, 0, 0], G[:, 1, 0]
    ok, why = stability(loop.poles, loop.ts)
    return LoopFunctions(w, Lw, S, 1.0 - S, KS, bool(ok), why, loop.ts)


def loop_margins(loop: ServoLoop, *, omega: Any = None) -> Any:
    """Margins and exact peak ``|S|`` of the implemented loop, broken at the plant input.

    :func:`dvsc.analysis.margins.margins` on ``L`` with the closed-loop poles
    of the assembled loop (so an unstable loop is stated as such, in words,
    and the peak of ``|S|`` is refined around its lightly damped poles).

    Parameters
    ----------
    loop : ServoLoop
    omega : array_like, optional
        Search grid (rad/s); default :func:`frequency_grid`.

    Returns
    -------
    dvsc.analysis.margins.Margins
        Headline PM at the first gain crossover, GM at the first phase
        crossover above it, every crossing listed.

    Raises
    ------
    InputError
        ``loop`` not a :class:`ServoLoop`.

    Examples
    --------
    >>> import control
    >>> from dvsc.design.baseline import pid
    >>> P = control.ss([[0.5]], [[1.0]], [[1.0]], 0.0, 1e-3)
    >>> loop_margins(servo_loop(P, pid(-2.0, 0.0, 0.0, 1e-3)), omega=np.logspace(0, 3.4, 40)).summary()[:28]
    'closed loop UNSTABLE (pole a'
    """
    w = frequency_grid(loop) if omega is None else np.atleast_1d(np.asarray(omega, dtype=float))
    return margins(loop.loop_statespace, omega=w, closed_loop_poles=loop.poles)  # the contract of TEAM.md
