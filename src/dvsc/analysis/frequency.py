"""Frequency responses, singular values and loop transfer functions.

Everything here evaluates many frequencies (and many designs) at once: the
state matrix of each system is reduced once to Hessenberg form and the
shifted systems are solved in one compiled batch
(:mod:`dvsc.analysis._hessenberg`). Continuous systems are evaluated at
``s = j w``, discrete ones at ``z = exp(j w dt)``.

Loops follow the thesis's recovery at the plant output (Sections 3.1, 4.2):

* target filter loop ``C Phi H`` with ``Phi = (sI - A)^{-1}`` (eq. 3.10;
  eq. 4.6 for discrete time);
* compensator loop ``G K`` broken at the plant output, ``G = C Phi B`` and the
  model-based compensator ``K = F (sI - A + BF + HC)^{-1} H`` (Lemma 3.1,
  eq. 4.8) with negative feedback ``u = -K y``;
* sensitivity ``S = (I + L)^{-1}`` and complementary sensitivity
  ``T = L (I + L)^{-1}``.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any, Callable, Literal

import numpy as np
import scipy.optimize

from .._validate import as_matrix
from ..errors import DimensionError, InputError
from ._common import as_dt, as_omega, jsonable, system_arrays
from ._hessenberg import reduce_batch, resolvent_products

__all__ = [
    "evaluation_points",
    "freqresp_batch",
    "singular_values",
    "sigma_batch",
    "freqresp",
    "sigma",
    "FrequencyResponse",
    "SigmaResponse",
    "LoopResponse",
    "loop_response",
    "target_loop",
    "compensator_loop",
    "compensator_loop_batch",
    "target_loop_batch",
    "crossover_frequencies",
    "ReducedSystems",
]


# --------------------------------------------------------------------------
# core batched evaluation
# --------------------------------------------------------------------------


def evaluation_points(omega: Any, *, dt: float | None = None) -> np.ndarray:
    """``j w`` (continuous, ``dt=None``) or ``exp(j w dt)`` (discrete)."""
    w = as_omega(omega)
    dt = as_dt(dt)
    if dt is None:
        return 1j * w
    return np.exp(1j * w * dt)


def _stack(x: Any, name: str) -> np.ndarray:
    try:
        a = np.asarray(x)
    except Exception:  # pragma: no cover - ragged input
        raise InputError(f"{name} must be a numeric array; got {type(x).__name__}") from None
    if a.dtype == object or not np.issubdtype(a.dtype, np.number):
        raise InputError(f"{name} must be a numeric array; got dtype {a.dtype}")
    if a.ndim == 0:
        a = a.reshape(1, 1)
    elif a.ndim == 1:
        a = a.reshape(1, -1)
    if not np.all(np.isfinite(a)):
        raise InputError(f"{name} must be finite")
    return a.astype(complex if np.iscomplexobj(a) else float)


class ReducedSystems:
    """A stack of systems reduced once to Hessenberg form, evaluated at any frequencies.

    ``ReducedSystems(A, B, C, D, dt=dt)(omega)`` equals
    :func:`freqresp_batch` ``(A, B, C, D, omega, dt=dt)`` bit for bit (it is
    how that function is computed), but the balancing and Hessenberg
    reduction are done only once, so repeated evaluations at a few
    frequencies (the Brent refinement of crossovers, margins) cost only the
    O(n^2) solves.
    """

    __slots__ = ("Hq", "Bq", "Cq", "D", "batch", "p", "m", "dt")

    def __init__(self, A: Any, B: Any, C: Any, D: Any | None = None, *, dt: float | None = None) -> None:
        A, B, C, D = _check_systems(A, B, C, D)
        self._setup(A, B, C, D, as_dt(dt))

    @classmethod
    def _checked(cls, A, B, C, D, dt) -> "ReducedSystems":
        self = cls.__new__(cls)
        self._setup(A, B, C, D, dt)
        return self

    def _setup(self, A: np.ndarray, B: np.ndarray, C: np.ndarray, D: np.ndarray, dt: float | None) -> None:
        n = A.shape[-1]
        p, m = C.shape[-2], B.shape[-1]
        try:
            batch = np.broadcast_shapes(A.shape[:-2], B.shape[:-2], C.shape[:-2], D.shape[:-2])
        except ValueError:
            raise DimensionError(
                f"batch dimensions of A {A.shape[:-2]}, B {B.shape[:-2]}, C {C.shape[:-2]} "
                f"and D {D.shape[:-2]} do not broadcast"
            ) from None
        nb = int(np.prod(batch)) if batch else 1
        Ab = np.broadcast_to(A, batch + (n, n)).reshape(nb, n, n)
        Bb = np.broadcast_to(B, batch + (n, m)).reshape(nb, n, m)
        Cb = np.broadcast_to(C, batch + (p, n)).reshape(nb, p, n)
        self.Hq, self.Bq, self.Cq = reduce_batch(Ab, Bb, Cb)
        self.D = np.broadcast_to(D, batch + (p, m)).reshape(nb, 1, p, m)
        self.batch, self.p, self.m, self.dt = batch, p, m, dt

    def at_points(self, s: np.ndarray) -> np.ndarray:
        """The responses at evaluation points ``s`` (see :func:`evaluation_points`)."""
        G = resolvent_products(self.Hq, self.Bq, self.Cq, s)
        G = G + self.D
        return G.reshape(self.batch + (s.shape[0], self.p, self.m))

    def __call__(self, omega: Any) -> np.ndarray:
        """Complex array ``(..., len(omega), p, m)``, as :func:`freqresp_batch`."""
        return self.at_points(evaluation_points(omega, dt=self.dt))


def _check_systems(A: Any, B: Any, C: Any, D: Any | None) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    A = _stack(A, "A")
    B = _stack(B, "B")
    C = _stack(C, "C")
    n = A.shape[-1]
    if A.shape[-2] != n:
        raise DimensionError(f"A must be square in its last two dimensions; got shape {A.shape}")
    if B.shape[-2] != n:
        raise DimensionError(f"B has {B.shape[-2]} rows; A is {n}x{n}, so B needs {n} rows")
    if C.shape[-1] != n:
        raise DimensionError(f"C has {C.shape[-1]} columns; A is {n}x{n}, so C needs {n} columns")
    p, m = C.shape[-2], B.shape[-1]
    if D is None:
        D = np.zeros((p, m))
    D = _stack(D, "D")
    if D.shape[-2:] != (p, m):
        raise DimensionError(f"D must be {p}x{m} (outputs x inputs); got {D.shape[-2]}x{D.shape[-1]}")
    return A, B, C, D


def freqresp_batch(
    A: Any,
    B: Any,
    C: Any,
    D: Any | None,
    omega: Any,
    *,
    dt: float | None = None,
) -> np.ndarray:
    """Frequency response ``C (sI - A)^{-1} B + D`` of one or many systems.

    Parameters
    ----------
    A, B, C, D : array_like
        State-space matrices, shapes ``(..., n, n)``, ``(..., n, m)``,
        ``(..., p, n)`` and ``(..., p, m)``; leading (batch) dimensions
        broadcast against each other, so many designs are evaluated in one
        call. ``D`` may be ``None`` (zero).
    omega : array_like
        Frequencies in rad/s (1-D).
    dt : float, optional
        Sampling time; ``None`` for continuous time (``s = j w``), else the
        response is evaluated at ``z = exp(j w dt)``.

    Returns
    -------
    numpy.ndarray
        Complex array of shape ``(..., len(omega), p, m)``.

    Notes
    -----
    Each system is balanced by an exact power-of-two diagonal state scaling
    of ``[[A, B], [C, 0]]`` and reduced once to Hessenberg form; every shifted
    system is then solved by an O(n^2) Hessenberg LU in a compiled batch,
    so nothing runs in Python once per frequency or per design. A frequency
    at a pole gives ``inf``/``nan`` entries. To evaluate the same systems
    again at other frequencies without repeating the reduction, use
    :class:`ReducedSystems`.
    """
    A, B, C, D = _check_systems(A, B, C, D)
    s = evaluation_points(omega, dt=dt)
    return ReducedSystems._checked(A, B, C, D, as_dt(dt)).at_points(s)


def singular_values(G: Any) -> np.ndarray:
    """Singular values (descending) of each matrix in a stack ``(..., p, m)``.

    1x1 and 2x2 stacks use closed forms that are accurate to a few units
    of round-off relative to the largest singular value (the 2x2 form uses
    ``sigma_max^2 = (a + d + hypot(a - d, 2|b|)) / 2`` of ``G^H G`` and
    ``sigma_min = |det G| / sigma_max``); larger ones call LAPACK's SVD.
    """
    G = np.asarray(G)
    p, m = G.shape[-2:]
    if p == 1 and m == 1:
        return np.abs(G[..., 0, :])
    if p == 2 and m == 2:
        g11, g12, g21, g22 = G[..., 0, 0], G[..., 0, 1], G[..., 1, 0], G[..., 1, 1]
        a = np.abs(g11) ** 2 + np.abs(g21) ** 2
        d = np.abs(g12) ** 2 + np.abs(g22) ** 2
        b = np.abs(np.conj(g11) * g12 + np.conj(g21) * g22)
        with np.errstate(all="ignore"):
            smax = np.sqrt(0.5 * (a + d + np.hypot(a - d, 2 * b)))
            smin = np.abs(g11 * g22 - g12 * g21) / smax
        smin = np.where(smax == 0, 0.0, smin)
        return np.stack([smax, smin], axis=-1)
    with np.errstate(all="ignore"):
        return np.linalg.svd(G, compute_uv=False)


def sigma_batch(
    A: Any, B: Any, C: Any, D: Any | None, omega: Any, *, dt: float | None = None
) -> np.ndarray:
    """Singular values of :func:`freqresp_batch`: shape ``(..., len(omega), min(p, m))``."""
    return singular_values(freqresp_batch(A, B, C, D, omega, dt=dt))


# --------------------------------------------------------------------------
# crossover frequencies
# --------------------------------------------------------------------------


def crossover_frequencies(
    omega: np.ndarray,
    gain: np.ndarray,
    *,
    level: float = 1.0,
    refine: Callable[[float], float] | None = None,
    direction: Literal["down", "up", "both"] = "down",
) -> np.ndarray:
    """Frequencies where ``gain`` crosses ``level`` (default 1, i.e. 0 dB).

    A crossing between two grid points is located by linear interpolation
    of ``log(gain)`` against ``log(omega)``; with ``refine`` (a function
    ``w -> gain(w)``) it is then solved to full precision by Brent's method.
    ``direction="down"`` keeps only crossings where the gain falls through
    the level with rising frequency.
    """
    w = np.asarray(omega, dtype=float)
    g = np.asarray(gain, dtype=float)
    with np.errstate(divide="ignore", invalid="ignore"):
        lg = np.log(g) - np.log(level)
    ok = np.isfinite(lg)
    out: list[float] = []
    for i in range(len(w) - 1):
        if not (ok[i] and ok[i + 1]):
            continue
        a, b = lg[i], lg[i + 1]
        down = a >= 0 > b
        up = a < 0 <= b
        if not ((down and direction in ("down", "both")) or (up and direction in ("up", "both"))):
            continue
        w0, w1 = w[i], w[i + 1]
        if w0 > 0:
            t = a / (a - b)
            wc = float(np.exp(np.log(w0) + t * (np.log(w1) - np.log(w0))))
        else:
            wc = float(w0 + a / (a - b) * (w1 - w0))
        if refine is not None:
            def f(x: float) -> float:
                return float(np.log(refine(x)) - np.log(level))
            try:
                fa, fb = f(w0), f(w1)
                if fa == 0:
                    wc = float(w0)
                elif fb == 0:
                    wc = float(w1)
                elif np.sign(fa) != np.sign(fb):
                    wc = float(scipy.optimize.brentq(f, w0, w1, xtol=1e-14 * w1, rtol=1e-14))
            except (ValueError, RuntimeError):  # keep the interpolated value
                pass
        out.append(wc)
    return np.asarray(out, dtype=float)


def _first(x: np.ndarray) -> float | None:
    return float(x[0]) if x.size else None


# --------------------------------------------------------------------------
# result objects
# --------------------------------------------------------------------------


@dataclass(frozen=True)
class FrequencyResponse:
    """Complex frequency response ``response[k] = G(point(omega[k]))``.

    Attributes
    ----------
    omega : ndarray, shape (nw,)
    response : ndarray, shape (nw, p, m), complex
    dt : float or None
        Sampling time (``None``: continuous).
    """

    omega: np.ndarray
    response: np.ndarray
    dt: float | None = None

    def sigma(self, label: str | None = None) -> "SigmaResponse":
        """Singular values of the response."""
        return SigmaResponse(self.omega, singular_values(self.response), self.dt, label)

    def to_dict(self) -> dict[str, Any]:
        return {"omega": jsonable(self.omega), "response": jsonable(self.response), "dt": self.dt}


@dataclass(frozen=True)
class SigmaResponse:
    """Singular values ``sv[k, i]`` (descending in i) at ``omega[k]`` (rad/s).

    ``db`` gives them in dB (``20 log10``). ``.plot()`` draws the familiar
    sigma plot: dB against rad/s on a log axis.
    """

    omega: np.ndarray
    sv: np.ndarray
    dt: float | None = None
    label: str | None = None

    @property
    def db(self) -> np.ndarray:
        with np.errstate(divide="ignore"):
            return 20.0 * np.log10(self.sv)

    @property
    def max(self) -> np.ndarray:
        return self.sv[:, 0]

    @property
    def min(self) -> np.ndarray:
        return self.sv[:, -1]

    def crossover(self, which: Literal["max", "min"] = "max") -> float | None:
        """Lowest frequency where the largest (or smallest) singular value falls through 0 dB."""
        g = self.max if which == "max" else self.min
        return _first(crossover_frequencies(self.omega, g))

    def to_dict(self) -> dict[str, Any]:
        return {
            "label": self.label,
            "dt": self.dt,
            "omega": jsonable(self.omega),
            "sigma_db": jsonable(self.db),
            "crossover": self.crossover(),
        }

    def plot(self, ax: Any = None, **kwargs: Any) -> Any:
        """Sigma plot (dB vs rad/s, log axis) on ``ax`` (new figure if None); returns ax."""
        from ._plot import sigma_plot

        return sigma_plot(self.omega, self.db, ax=ax, label=self.label, dt=self.dt, **kwargs)


@dataclass(frozen=True)
class LoopResponse:
    """A loop ``L`` (broken at the plant output) with ``S`` and ``T``.

    Attributes
    ----------
    omega : ndarray (nw,)
    loop : ndarray (nw, p, p), complex
        ``L`` at each frequency.
    dt : float or None
    name : str
    sigma_loop, sigma_S, sigma_T : ndarray (nw, p)
        Singular values of ``L``, ``S = (I + L)^{-1}`` and ``T = L S``.
    crossover : float or None
        Lowest frequency (rad/s) where ``sigma_max(L)`` falls through 0 dB
        (solved to full precision when the loop's system is known).
    crossover_min : float or None
        The same for ``sigma_min(L)``.
    """

    omega: np.ndarray
    loop: np.ndarray
    dt: float | None
    name: str
    sigma_loop: np.ndarray = field(repr=False)
    sigma_S: np.ndarray = field(repr=False)
    sigma_T: np.ndarray = field(repr=False)
    crossover: float | None = None
    crossover_min: float | None = None

    @property
    def sensitivity(self) -> np.ndarray:
        """``S = (I + L)^{-1}`` at each frequency, (nw, p, p)."""
        eye = np.eye(self.loop.shape[-1])
        return np.linalg.inv(eye + self.loop)

    @property
    def complementary_sensitivity(self) -> np.ndarray:
        """``T = L (I + L)^{-1}``, (nw, p, p)."""
        return self.loop @ self.sensitivity

    def sigma(self, which: Literal["loop", "S", "T"] = "loop") -> SigmaResponse:
        sv = {"loop": self.sigma_loop, "S": self.sigma_S, "T": self.sigma_T}[which]
        label = self.name if which == "loop" else f"{which} ({self.name})"
        return SigmaResponse(self.omega, sv, self.dt, label)

    @property
    def peak_sensitivity(self) -> float:
        """``max_w sigma_max(S)`` on the grid (absolute, not dB)."""
        return float(np.nanmax(self.sigma_S[:, 0]))

    def to_dict(self) -> dict[str, Any]:
        with np.errstate(divide="ignore"):
            return {
                "name": self.name,
                "dt": self.dt,
                "omega": jsonable(self.omega),
                "sigma_loop_db": jsonable(20 * np.log10(self.sigma_loop)),
                "sigma_S_db": jsonable(20 * np.log10(self.sigma_S)),
                "sigma_T_db": jsonable(20 * np.log10(self.sigma_T)),
                "crossover": self.crossover,
                "crossover_min": self.crossover_min,
                "peak_sensitivity": self.peak_sensitivity,
            }

    def plot(self, ax: Any = None, which: Literal["loop", "S", "T", "all"] = "loop", **kwargs: Any) -> Any:
        """Sigma plot of ``L`` (or ``S``, ``T``, or all three) in dB vs rad/s."""
        from ._plot import sigma_plot

        kinds = ("loop", "S", "T") if which == "all" else (which,)
        for kind in kinds:
            r = self.sigma(kind)
            ax = sigma_plot(r.omega, r.db, ax=ax, label=r.label, dt=self.dt, **kwargs)
        return ax


def _loop_result(
    omega: np.ndarray,
    L: np.ndarray,
    dt: float | None,
    name: str,
    evaluator: Callable[[np.ndarray], np.ndarray] | None = None,
) -> LoopResponse:
    p = L.shape[-1]
    eye = np.eye(p)
    with np.errstate(all="ignore"):
        S = np.linalg.inv(eye + L)
        T = L @ S
    sl, sS, sT = singular_values(L), singular_values(S), singular_values(T)

    def refine(col: int) -> Callable[[float], float] | None:
        if evaluator is None:
            return None
        return lambda x: float(singular_values(evaluator(np.array([x])))[0, col])

    wc = _first(crossover_frequencies(omega, sl[:, 0], refine=refine(0)))
    wcm = _first(crossover_frequencies(omega, sl[:, -1], refine=refine(-1)))
    return LoopResponse(omega, L, dt, name, sl, sS, sT, wc, wcm)


# --------------------------------------------------------------------------
# convenience: python-control systems
# --------------------------------------------------------------------------


def freqresp(sys: Any, omega: Any) -> FrequencyResponse:
    """Frequency response of a python-control system (continuous or discrete)."""
    A, B, C, D, dt = system_arrays(sys)
    w = as_omega(omega)
    return FrequencyResponse(w, freqresp_batch(A, B, C, D, w, dt=dt), dt)


def sigma(sys: Any, omega: Any, *, label: str | None = None) -> SigmaResponse:
    """Singular values of a python-control system over ``omega`` (rad/s)."""
    return freqresp(sys, omega).sigma(label)


def loop_response(G: Any, K: Any, omega: Any, *, name: str = "GK") -> LoopResponse:
    """Loop ``L = G K`` of two python-control systems (same time base).

    ``K`` follows the negative-feedback convention ``u = -K y``.
    """
    Ag, Bg, Cg, Dg, dtg = system_arrays(G, "G")
    Ak, Bk, Ck, Dk, dtk = system_arrays(K, "K")
    if (dtg is None) != (dtk is None) or (dtg is not None and not np.isclose(dtg, dtk, rtol=1e-12)):
        raise InputError(f"G and K must share a time base; got dt={dtg} and dt={dtk}")
    if Bg.shape[1] != Ck.shape[0] or Bk.shape[1] != Cg.shape[0]:
        raise DimensionError(
            f"G is {Cg.shape[0]}x{Bg.shape[1]} and K is {Ck.shape[0]}x{Bk.shape[1]}; "
            "G K needs K to have as many outputs as G has inputs and as many inputs as G has outputs"
        )
    w = as_omega(omega)
    Gr = ReducedSystems(Ag, Bg, Cg, Dg, dt=dtg)  # reduced once, also for the crossover refinement
    Kr = ReducedSystems(Ak, Bk, Ck, Dk, dt=dtk)

    def ev(x: np.ndarray) -> np.ndarray:
        return Gr(x) @ Kr(x)

    return _loop_result(w, ev(w), dtg, name, ev)


# --------------------------------------------------------------------------
# thesis loops from matrices
# --------------------------------------------------------------------------


def _check_ltr(A: Any, B: Any | None, C: Any, F: Any | None, H: Any) -> tuple[np.ndarray, ...]:
    A = as_matrix(A, "A", square=True)
    n = A.shape[0]
    C = as_matrix(C, "C")
    if C.shape[1] != n:
        raise DimensionError(f"C has {C.shape[1]} columns; A is {n}x{n}, so C needs {n} columns")
    p = C.shape[0]
    Hm = np.asarray(H, dtype=float)
    if Hm.ndim == 1:
        Hm = Hm.reshape(-1, 1)
    if Hm.shape[-2:] != (n, p):
        raise DimensionError(f"H must be {n}x{p} (states x outputs); got shape {Hm.shape}")
    out = [A, C, Hm]
    if B is not None:
        B = as_matrix(B, "B")
        if B.shape[0] != n:
            raise DimensionError(f"B has {B.shape[0]} rows; A is {n}x{n}, so B needs {n} rows")
        Fm = np.asarray(F, dtype=float)
        if Fm.ndim == 1:
            Fm = Fm.reshape(1, -1)
        if Fm.shape[-2:] != (B.shape[1], n):
            raise DimensionError(f"F must be {B.shape[1]}x{n} (inputs x states); got shape {Fm.shape}")
        if not (np.all(np.isfinite(Fm)) and np.all(np.isfinite(Hm))):
            raise InputError("F and H must be finite")
        out += [B, Fm]
    return tuple(out)


def target_loop_batch(A: Any, C: Any, H: Any, omega: Any, *, dt: float | None = None) -> np.ndarray:
    """``C (sI - A)^{-1} H`` for one ``A`` and a stack of ``H`` (shape (..., n, p)).

    Returns ``(..., nw, p, p)``. Implements eq. (3.10) / the loop of Figure 5.3.
    """
    A, C, H = _check_ltr(A, None, C, None, H)
    return freqresp_batch(A, H, C, None, omega, dt=dt)


def compensator_loop_batch(
    A: Any,
    B: Any,
    C: Any,
    F: Any,
    H: Any,
    omega: Any,
    *,
    dt: float | None = None,
    method: Literal["auto", "product"] = "auto",
) -> np.ndarray:
    """Compensator loops ``G K`` for stacks of gains ``F (..., m, n)``, ``H (..., n, p)``.

    ``G = C (sI - A)^{-1} B`` is evaluated once; each
    ``K = F (sI - A + BF + HC)^{-1} H`` (eq. 4.8, prediction form) is
    evaluated for every design in one batch. Returns ``(..., nw, p, p)``.

    ``method="product"`` returns the plain product ``G K``. ``"auto"``
    (default) uses ``G K = C Phi H - E_o`` with ``E_o`` from eq. (3.26) at the
    frequencies where recovery is good (``|E_o| <= sigma_min(C Phi H)/2``):
    with cheap-control gains (``|F| ~ 1/sqrt(rho)``) the product loses up to
    ``|F|`` times round-off there (measured for the RPV O'Dell design at
    ``rho = 1e-15``, against 50-digit arithmetic: product 2e-9 relative at
    1e-3 rad/s, the eq. 3.26 route 2e-12).
    """
    A, C, H, B, F = _check_ltr(A, B, C, F, H)
    evaluation_points(omega, dt=dt)  # validate omega and dt first (as freqresp_batch does)
    return _compensator_evaluator(A, B, C, F, H, dt=dt, method=method)(omega)


def _compensator_evaluator(
    A: np.ndarray,
    B: np.ndarray,
    C: np.ndarray,
    F: np.ndarray,
    H: np.ndarray,
    *,
    dt: float | None,
    method: str = "auto",
) -> Callable[[Any], np.ndarray]:
    """``omega -> compensator_loop_batch(A, B, C, F, H, omega, ...)`` with every system reduced once.

    The four systems (``G``, ``K``, ``C Phi H`` and ``M_o``) are balanced and
    reduced to Hessenberg form here, not at every call, so the crossover
    refinement (a few dozen single-frequency calls) costs only the solves.
    The values are exactly those of :func:`compensator_loop_batch`.
    """
    if method not in ("auto", "product"):
        raise InputError(f"method must be 'auto' or 'product'; got {method!r}")
    Gr = ReducedSystems(A, B, C, None, dt=dt)  # (nw, p, m)
    Acl = A - B @ F - H @ C
    Kr = ReducedSystems(Acl, H, F, None, dt=dt)  # (..., nw, m, p)
    if method == "product":
        def product(omega: Any) -> np.ndarray:
            s = evaluation_points(omega, dt=dt)
            return Gr.at_points(s) @ Kr.at_points(s)

        return product
    # Where recovery is good, G K = T - E with T = C Phi H and
    # E = (I + T)(I + M_o)^{-1} M_o (eq. 3.26) is far more accurate than the
    # product: K carries gains of size 1/sqrt(rho) whose round-off the
    # product G K inherits. Use it where |E| <= sigma_min(T) / 2 (then
    # |G K| >= |T| / 2 and no cancellation can occur).
    p = C.shape[0]
    eye = np.eye(p)
    Tr = ReducedSystems(A, H, C, None, dt=dt)
    Mr = ReducedSystems(A - B @ F, H, C, None, dt=dt)

    def auto(omega: Any) -> np.ndarray:
        s = evaluation_points(omega, dt=dt)
        L = Gr.at_points(s) @ Kr.at_points(s)
        T = Tr.at_points(s)
        M = Mr.at_points(s)
        with np.errstate(all="ignore"):
            E = (eye + T) @ np.linalg.solve(eye + M, M)
            good = singular_values(E)[..., 0] <= 0.5 * singular_values(T)[..., -1]
            good &= np.all(np.isfinite(E), axis=(-1, -2))
        return np.where(good[..., None, None], T - E, L)

    return auto


def target_loop(
    A: Any, C: Any, H: Any, omega: Any, *, dt: float | None = None, name: str = "target"
) -> LoopResponse:
    """Target filter loop ``C (sI - A)^{-1} H`` (eq. 3.10; Figure 5.3 for ``dt``)."""
    A, C, H = _check_ltr(A, None, C, None, H)
    if H.ndim != 2:
        raise DimensionError(f"H must be one {A.shape[0]}x{C.shape[0]} matrix here; use target_loop_batch for stacks")
    w = as_omega(omega)
    dt = as_dt(dt)
    ev = ReducedSystems(A, H, C, None, dt=dt)  # reduced once, also for the crossover refinement
    return _loop_result(w, ev(w), dt, name, ev)


def compensator_loop(
    A: Any,
    B: Any,
    C: Any,
    F: Any,
    H: Any,
    omega: Any,
    *,
    dt: float | None = None,
    name: str = "compensator",
) -> LoopResponse:
    """Compensator loop ``G K`` broken at the plant output (Lemma 3.2; eq. 4.5).

    ``K = F (sI - A + BF + HC)^{-1} H`` is the prediction-form model-based
    compensator with ``u = -K y`` (Figures 3.3, 4.3, 5.4). For the other
    observer forms build ``K`` with :func:`dvsc.design.ltr.compensator` and
    use :func:`loop_response`.
    """
    A, C, H, B, F = _check_ltr(A, B, C, F, H)
    if H.ndim != 2 or F.ndim != 2:
        raise DimensionError("F and H must be single matrices here; use compensator_loop_batch for stacks")
    w = as_omega(omega)
    dt = as_dt(dt)
    ev = _compensator_evaluator(A, B, C, F, H, dt=dt)  # reduced once, also for the crossover refinement
    return _loop_result(w, ev(w), dt, name, ev)
