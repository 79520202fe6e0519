"""Fixed discrete blocks in series with the controller output or the measured output (issue 10.1).

A :class:`FixedBlock` is a stable, proper, single-input single-output
discrete system at the controller rate: a notch (:func:`notch`), a peak
filter (:func:`peak_filter`), a biquad (:func:`second_order_section`) or any
discrete transfer function / state space (:func:`discrete_block`).
:func:`chain` puts blocks in series (the first block acts first).

Notch design (exact depth and width)
------------------------------------
``notch(f0, depth_db, width_hz, ts)`` gives ``|H(f0)| = 10^(-depth_db/20)``
at the centre and ``|H| = 1/sqrt(2)`` (-3 dB) exactly at two frequencies
``f1 < f0 < f2`` with ``f2 - f1 = width_hz``, both in the *discrete*
frequency response. Design: the analog prototype

    H_a(s) = (s^2 + 2 zeta_z W0 s + W0^2) / (s^2 + 2 zeta_p W0 s + W0^2)

is mapped by the bilinear transform ``s = (2/ts) (z - 1)/(z + 1)``, which
sends the discrete frequency ``f`` to the analog ``W(f) = (2/ts) tan(pi f
ts)`` (prewarping) exactly. The analog -3 dB points are geometrically
symmetric (``W1 W2 = W0^2``), so ``f1`` solves ``W(f1) W(f1 + width) =
W(f0)^2`` (Brent); then with ``g = 10^(-depth/20)`` and ``B = W2 - W1``,
``|H_a(jW1)|^2 = 1/2`` gives ``zeta_p = (B / W0) / (2 sqrt(1 - 2 g^2))`` and
``zeta_z = g zeta_p``. A -3 dB width exists only for ``depth_db > 3.0103``
(``g^2 < 1/2``). The design is verified: depth and both -3 dB points are
evaluated on the discrete response and must match to :data:`DESIGN_RTOL`.

:func:`peak_filter` is the inverse (a notch's numerator and denominator
swapped): ``+gain_db`` at the centre and exactly +3 dB at ``f1``, ``f2``.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any, Sequence

import numpy as np

from .._result import Result
from .._tol import EPS
from .._validate import as_positive, as_scalar, as_system, as_vector
from ..errors import DesignError, InputError
from ..lti.canonical import tf2ss

__all__ = ["FixedBlock", "notch", "peak_filter", "second_order_section", "discrete_block", "chain",
           "series_matrices", "DESIGN_RTOL", "SAMPLE_TIME_RTOL"]

#: Relative accuracy to which a designed notch / peak filter must hit its depth
#: and -3 dB points (the bilinear design is exact; rounding leaves ~1e-14).
DESIGN_RTOL = 1e-9
#: Two sample times closer than this (relative) are the same rate (``25e-6`` and ``1 / 40e3``).
SAMPLE_TIME_RTOL = 1e-9
#: Brent's tolerance for the -3 dB point: a few units of round-off (the root is simple).
_BRENT_RTOL = 4 * EPS
#: Units of round-off kept between the upper -3 dB point and Nyquist (where tan(pi f ts) is infinite).
_NYQUIST_ULPS = 64
#: A block pole with |z| >= 1 - this is not strictly stable (a fixed block in
#: series with the loop must not add a marginal mode the controller cannot see).
_STABLE_MARGIN = 1e3 * EPS


def _freqresp_small(A: np.ndarray, B: np.ndarray, C: np.ndarray, D: np.ndarray, omega: np.ndarray,
                    ts: float) -> np.ndarray:
    """``C (zI - A)^-1 B + D`` at ``z = exp(j w ts)`` for a small SISO system, in delta form
    (``(z - 1) I - (A - I)``, ``z - 1 = expm1(j w ts)``) so that poles near 1 keep their digits."""
    n = A.shape[0]
    if n == 0:
        return np.full(omega.size, complex(D[0, 0]))
    x = omega * ts
    d = -2.0 * np.sin(0.5 * x) ** 2 + 1j * np.sin(x)
    E = A - np.eye(n)
    M = d[:, None, None] * np.eye(n) - E
    X = np.linalg.solve(M, np.broadcast_to(B.astype(complex), (omega.size, n, 1)))
    return (C @ X)[:, 0, 0] + D[0, 0]


@dataclass(frozen=True, repr=False)
class FixedBlock(Result):
    """A fixed, stable, proper SISO discrete block ``x(k+1) = A x + B u``, ``y = C x + D u`` at ``ts``.

    Attributes
    ----------
    A, B, C, D : ndarray
        The realisation (``(n, n)``, ``(n, 1)``, ``(1, n)``, ``(1, 1)``).
    ts : float
        Sample time (s), the controller's.
    num, den : ndarray
        The transfer function in ``z`` (highest power first; ``den`` monic).
    kind : str
        ``"notch"``, ``"peak"``, ``"sos"`` or ``"discrete"``.
    name : str
    parameters : dict
        The design parameters (centre, depth, width, the -3 dB points ...).

    Examples
    --------
    >>> b = notch(3000.0, 20.0, 600.0, 25e-6)
    >>> b.statespace.dt, b.A.shape
    (2.5e-05, (2, 2))
    >>> round(float(20 * np.log10(abs(b.freqresp([2 * np.pi * 3000.0])[0]))), 9)
    -20.0
    """

    A: np.ndarray
    B: np.ndarray
    C: np.ndarray
    D: np.ndarray
    ts: float
    num: np.ndarray
    den: np.ndarray
    kind: str
    name: str
    parameters: dict = field(default_factory=dict)

    @property
    def n(self) -> int:
        """Number of states."""
        return int(self.A.shape[0])

    @property
    def statespace(self) -> Any:
        """``control.StateSpace`` with ``dt = ts``."""
        import control  # ~1.3 s to import (docs/STATUS.md): only when a system object is asked for

        return control.ss(self.A, self.B, self.C, self.D, self.ts)

    @property
    def tf(self) -> Any:
        """``control.TransferFunction`` in ``z`` with ``dt = ts``."""
        import control  # as in statespace

        return control.tf(self.num, self.den, self.ts)

    @property
    def poles(self) -> np.ndarray:
        """Eigenvalues of ``A``."""
        return np.linalg.eigvals(self.A) if self.n else np.zeros(0, complex)

    def freqresp(self, omega: Any) -> np.ndarray:
        """Complex response ``H(e^{j w ts})`` at the frequencies ``omega`` (rad/s)."""
        w = as_vector(omega, "omega")
        return _freqresp_small(self.A, self.B, self.C, self.D, w, self.ts)


def _check_stable(A: np.ndarray, name: str) -> None:
    if A.size:
        r = float(np.max(np.abs(np.linalg.eigvals(A))))
        if r >= 1.0 - _STABLE_MARGIN:
            raise InputError(f"{name} is not strictly stable: a pole has |z| = {r:.12g} (a fixed block must have "
                             "every pole inside the unit circle)")


def _from_tf(num: Any, den: Any, ts: float, kind: str, name: str, params: dict) -> FixedBlock:
    num = as_vector(num, f"{name} num")
    den = as_vector(den, f"{name} den")
    nzd = np.flatnonzero(den)
    if nzd.size == 0:
        raise InputError(f"{name}: the denominator is zero")
    den = den[nzd[0]:]
    nzn = np.flatnonzero(num)
    num = num[nzn[0]:] if nzn.size else np.zeros(1)
    if num.size > den.size:
        raise InputError(f"{name} is improper (numerator degree {num.size - 1} > denominator degree {den.size - 1}): "
                         "it would need future inputs; a fixed block must be proper")
    A, B, C, D = tf2ss(num, den)
    _check_stable(A, name)
    lead = den[0]
    return FixedBlock(A, B, C, D, ts, num / lead, den / lead, kind, name, params)


def _biquad(Kb: float, w0: float, zeta_num: float, zeta_den: float) -> tuple[np.ndarray, np.ndarray]:
    """Bilinear image (``s = Kb (z-1)/(z+1)``) of ``(s^2 + 2 zn w0 s + w0^2)/(s^2 + 2 zd w0 s + w0^2)``."""
    def poly(zeta):
        K2, c, w2 = Kb * Kb, 2.0 * zeta * w0 * Kb, w0 * w0
        return np.array([K2 + c + w2, 2.0 * (w2 - K2), K2 - c + w2])
    return poly(zeta_num), poly(zeta_den)


def _notch_design(center_hz: float, level_db: float, width_hz: float, ts: float, what: str, name: str):
    import scipy.optimize  # 0.15 s to import (docs/STATUS.md): only a notch / peak design needs it

    f0 = as_positive(center_hz, "center_hz")
    ts = as_positive(ts, "ts")
    W = as_positive(width_hz, "width_hz")
    nyq = 0.5 / ts
    if f0 >= nyq:
        raise InputError(f"{name}: centre {f0:g} Hz is at or above the Nyquist frequency {nyq:g} Hz (ts = {ts:g} s)")
    lvl = as_scalar(level_db, "depth_db" if what == "notch" else "gain_db")
    if not lvl > 20 * np.log10(np.sqrt(2.0)):
        word = "depth_db" if what == "notch" else "gain_db"
        raise InputError(f"{name}: {word} must be > 3.0103 dB (a positive number: the {'attenuation' if what == 'notch' else 'boost'} "
                         f"at the centre) for a -3 dB width to exist; got {lvl:g}")
    Kb = 2.0 / ts
    warp = lambda f: Kb * np.tan(np.pi * f * ts)  # noqa: E731  analog frequency of the discrete f (rad/s)
    W0 = warp(f0)
    lo, hi = max(0.0, f0 - W), min(f0, nyq - W - _NYQUIST_ULPS * np.spacing(nyq))  # f1 + W below Nyquist
    g = lambda f1: warp(f1) * warp(f1 + W) - W0 * W0  # noqa: E731
    if not (hi > lo and g(hi) > 0):
        raise InputError(f"{name}: width {W:g} Hz around {f0:g} Hz does not fit below the Nyquist frequency {nyq:g} Hz")
    f1 = scipy.optimize.brentq(g, lo, hi, xtol=_BRENT_RTOL * f0, rtol=_BRENT_RTOL, maxiter=200)
    f2 = f1 + W
    gain = 10.0 ** (-lvl / 20.0)
    zp = (warp(f2) - warp(f1)) / W0 / (2.0 * np.sqrt(1.0 - 2.0 * gain * gain))
    num, den = _biquad(Kb, W0, gain * zp, zp)
    if what == "peak":
        num, den = den, num
    blk = _from_tf(num, den, ts, what, name, {"center_hz": f0, f"{'depth' if what == 'notch' else 'gain'}_db": lvl,
                                              "width_hz": W, "f_low_hz": f1, "f_high_hz": f2,
                                              "zeta_num": gain * zp if what == "notch" else zp,
                                              "zeta_den": zp if what == "notch" else gain * zp})
    h = np.abs(blk.freqresp(2 * np.pi * np.array([f0, f1, f2])))
    want = np.array([gain, _inv_sqrt2(), _inv_sqrt2()]) if what == "notch" else np.array([1 / gain, np.sqrt(2.0), np.sqrt(2.0)])
    if np.max(np.abs(h / want - 1.0)) > DESIGN_RTOL:
        raise DesignError(f"{name}: the designed block misses its specification by {np.max(np.abs(h / want - 1.0)):.3g} "
                          f"(|H| at centre, f1, f2 = {h.tolist()})")
    return blk


def _inv_sqrt2() -> float:
    return float(1.0 / np.sqrt(2.0))


def notch(center_hz: float, depth_db: float, width_hz: float, ts: float, *, name: str = "notch") -> FixedBlock:
    """Second-order notch with exact depth and exact -3 dB width (prewarped bilinear design, module docstring).

    Parameters
    ----------
    center_hz : float
        Centre frequency (Hz), below the Nyquist frequency ``1 / (2 ts)``.
    depth_db : float
        Attenuation at the centre, a positive number of dB (> 3.0103): 20
        means ``|H(center)| = -20 dB``.
    width_hz : float
        Distance (Hz) between the two frequencies where ``|H| = -3 dB``.
    ts : float
        Sample time (s).
    name : str

    Returns
    -------
    FixedBlock
        ``parameters`` holds ``f_low_hz``, ``f_high_hz`` (the -3 dB points)
        and the prototype dampings.

    Raises
    ------
    InputError
        Centre at or above Nyquist, non-positive width or sample time, a
        depth that is not a number > 3.0103 dB (e.g. a negative one), a
        band that does not fit below Nyquist.
    DesignError
        The verification of depth and width fails.

    Examples
    --------
    >>> b = notch(5000.0, 30.0, 1000.0, 25e-6)
    >>> f1, f2 = b.parameters["f_low_hz"], b.parameters["f_high_hz"]
    >>> round(f2 - f1, 9), round(float(20 * np.log10(abs(b.freqresp([2 * np.pi * f1])[0]))), 6)
    (1000.0, -3.0103)
    >>> notch(25000.0, 20.0, 500.0, 25e-6)
    Traceback (most recent call last):
    ...
    dvsc.errors.InputError: notch: centre 25000 Hz is at or above the Nyquist frequency 20000 Hz (ts = 2.5e-05 s)
    """
    return _notch_design(center_hz, depth_db, width_hz, ts, "notch", name)


def peak_filter(center_hz: float, gain_db: float, width_hz: float, ts: float, *, name: str = "peak") -> FixedBlock:
    """Second-order peak (resonant boost) filter: the inverse of :func:`notch`.

    ``|H(center)| = +gain_db`` and ``|H| = +3 dB`` exactly at two frequencies
    ``width_hz`` apart.

    Parameters
    ----------
    center_hz : float
        Centre frequency (Hz), below Nyquist.
    gain_db : float
        Boost at the centre, a positive number of dB (> 3.0103).
    width_hz : float
        Distance (Hz) between the +3 dB points.
    ts : float
    name : str

    Returns
    -------
    FixedBlock

    Raises
    ------
    InputError
        As :func:`notch`.
    DesignError
        The verification fails.

    Examples
    --------
    >>> b = peak_filter(120.0, 20.0, 20.0, 25e-6)
    >>> round(float(20 * np.log10(abs(b.freqresp([2 * np.pi * 120.0])[0]))), 9)
    20.0
    """
    return _notch_design(center_hz, gain_db, width_hz, ts, "peak", name)


def second_order_section(b: Any, a: Any, ts: float, *, name: str = "sos") -> FixedBlock:
    """A biquad ``H(z) = (b0 + b1 z^-1 + b2 z^-2) / (a0 + a1 z^-1 + a2 z^-2)`` (SciPy's ``sos`` row order).

    Parameters
    ----------
    b, a : array_like
        Three coefficients each, in powers of ``z^-1``; ``a[0] != 0``.
    ts : float
        Sample time (s).
    name : str

    Returns
    -------
    FixedBlock

    Raises
    ------
    InputError
        Not three coefficients, ``a[0] == 0`` (a non-causal section), a
        pole on or outside the unit circle.

    Examples
    --------
    >>> second_order_section([1.0, 0.0, 0.0], [1.0, -1.0, 0.0], 1e-4)
    Traceback (most recent call last):
    ...
    dvsc.errors.InputError: sos is not strictly stable: a pole has |z| = 1 (a fixed block must have every pole inside the unit circle)
    """
    b = as_vector(b, f"{name} b", size=3)
    a = as_vector(a, f"{name} a", size=3)
    if a[0] == 0:
        raise InputError(f"{name}: a[0] must be nonzero (a0 = 0 makes the section non-causal: improper in z)")
    return _from_tf(b, a, as_positive(ts, "ts"), "sos", name, {"b": b.tolist(), "a": a.tolist()})


def discrete_block(sys_or_tf: Any, ts: float | None = None, *, name: str = "block") -> FixedBlock:
    """Any stable, proper SISO discrete system as a fixed block.

    Parameters
    ----------
    sys_or_tf : control.TransferFunction, control.StateSpace or (num, den)
        A discrete system (its ``dt`` must equal ``ts`` when both are
        given), or polynomial coefficients in ``z`` (highest power first).
    ts : float, optional
        Sample time (s); required with ``(num, den)``.
    name : str

    Returns
    -------
    FixedBlock

    Raises
    ------
    InputError
        A continuous system, a ``dt`` that contradicts ``ts``, not SISO,
        improper (numerator degree above the denominator's), not strictly stable.

    Examples
    --------
    >>> discrete_block(([1.0, 0.0, 0.0], [1.0, -0.5]), 1e-4)
    Traceback (most recent call last):
    ...
    dvsc.errors.InputError: block is improper (numerator degree 2 > denominator degree 1): it would need future inputs; a fixed block must be proper
    >>> discrete_block(([0.5], [1.0, -0.5]), 1e-4).D.item()
    0.0
    """
    if isinstance(sys_or_tf, tuple) and len(sys_or_tf) == 2:
        if ts is None:
            raise InputError(f"{name}: give ts with (num, den)")
        return _from_tf(sys_or_tf[0], sys_or_tf[1], as_positive(ts, "ts"), "discrete", name, {})
    if type(sys_or_tf).__name__ == "TransferFunction":
        s = sys_or_tf
        if not s.dt:
            raise InputError(f"{name} must be discrete; got a continuous transfer function (discretize it first, "
                             "e.g. control.sample_system(sys, ts, 'tustin'))")
        if s.ninputs != 1 or s.noutputs != 1:
            raise InputError(f"{name} must be single-input single-output")
        step = as_positive(s.dt, f"{name}.dt") if ts is None else as_system(s, dt=ts, name=name, domain="discrete").dt
        return _from_tf(np.ravel(s.num[0][0]), np.ravel(s.den[0][0]), step, "discrete", name, {})
    try:
        s = as_system(sys_or_tf, dt=ts, name=name, domain="discrete")
    except InputError as exc:
        raise InputError(f"{exc} (a fixed block must be discrete; discretize it first, e.g. with Tustin)") from None
    if s.B.shape[1] != 1 or s.C.shape[0] != 1:
        raise InputError(f"{name} must be single-input single-output; got {s.C.shape[0]}x{s.B.shape[1]}")
    _check_stable(s.A, name)
    import scipy.signal  # imported by python-control anyway when a system is given; not at module import

    num, den = scipy.signal.ss2tf(s.A, s.B, s.C, s.D) if s.A.size else (s.D.reshape(1, 1), np.ones(1))
    return FixedBlock(s.A, s.B, s.C, s.D, float(s.dt), np.ravel(num), np.ravel(den), "discrete", name, {})


def series_matrices(*systems: tuple) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """``(A, B, C, D)`` of SISO systems in series, the first acting first.

    ``x = [x1; x2; ...]``; for two: ``A = [[A1, 0], [B2 C1, A2]]``,
    ``B = [B1; B2 D1]``, ``C = [D2 C1, C2]``, ``D = D2 D1``. No systems:
    the unit gain with no states.

    Parameters
    ----------
    *systems : tuple of (A, B, C, D) arrays

    Returns
    -------
    (A, B, C, D) : tuple of ndarray

    Raises
    ------
    InputError
        A system that is not SISO.

    Examples
    --------
    >>> A, B, C, D = series_matrices(([[0.5]], [[1.0]], [[1.0]], [[0.0]]), ([[0.2]], [[1.0]], [[2.0]], [[1.0]]))
    >>> A.tolist(), D.item()
    ([[0.5, 0.0], [1.0, 0.2]], 0.0)
    """
    A, B, C, D = np.zeros((0, 0)), np.zeros((0, 1)), np.zeros((1, 0)), np.ones((1, 1))
    for i, sys in enumerate(systems):
        A2, B2, C2, D2 = (np.atleast_2d(np.asarray(m, dtype=float)) for m in sys)
        if B2.shape[1] != 1 or C2.shape[0] != 1 or D2.shape != (1, 1):
            raise InputError(f"systems[{i}] must be single-input single-output")
        n1, n2 = A.shape[0], A2.shape[0]
        A = np.block([[A, np.zeros((n1, n2))], [B2 @ C, A2]]) if n1 + n2 else np.zeros((0, 0))
        B = np.vstack([B, B2 @ D]) if n1 + n2 else np.zeros((0, 1))
        C = np.hstack([D2 @ C, C2]) if n1 + n2 else np.zeros((1, 0))
        D = D2 @ D
    return A, B, C, D


def chain(blocks: Sequence[FixedBlock], ts: float | None = None) -> Any:
    """The blocks in series (the first acts first) as one ``control.StateSpace``.

    Parameters
    ----------
    blocks : sequence of FixedBlock
        All at the same sample time.
    ts : float, optional
        Sample time; required when ``blocks`` is empty (the unit gain).

    Returns
    -------
    control.StateSpace

    Raises
    ------
    InputError
        Something that is not a :class:`FixedBlock`, blocks at different
        sample times, or no blocks and no ``ts``.

    Examples
    --------
    >>> c = chain([notch(3000.0, 20.0, 600.0, 25e-6), notch(7000.0, 15.0, 900.0, 25e-6)])
    >>> c.nstates, c.dt
    (4, 2.5e-05)
    """
    import control  # as in FixedBlock.statespace

    blocks = tuple(blocks)
    for i, b in enumerate(blocks):
        if not isinstance(b, FixedBlock):
            raise InputError(f"blocks[{i}] must be a FixedBlock (notch, peak_filter, second_order_section, "
                             f"discrete_block); got {type(b).__name__}")
    dts = {b.ts for b in blocks}
    if ts is not None:
        dts.add(as_positive(ts, "ts"))
    if not dts:
        raise InputError("chain of no blocks needs ts")
    step = min(dts)
    if any(abs(d - step) > SAMPLE_TIME_RTOL * step for d in dts):
        raise InputError(f"blocks must share one sample time; got {sorted(dts)}")
    A, B, C, D = series_matrices(*((b.A, b.B, b.C, b.D) for b in blocks))
    return control.ss(A, B, C, D, step)
