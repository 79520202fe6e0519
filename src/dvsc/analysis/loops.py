"""The thesis's loops from matrices: target filter loop and model-based compensator loop.

Loops follow the recovery at the plant output (Sections 3.1, 4.2):

* target filter loop ``C Phi H`` with ``Phi = (sI - A)^{-1}`` (eq. 3.10;
  eq. 4.6 for discrete time);
* compensator loop ``G K`` broken at the plant output, ``G = C Phi B`` and the
  model-based compensator ``K = F (sI - A + BF + HC)^{-1} H`` (Lemma 3.1,
  eq. 4.8) with negative feedback ``u = -K y``.

Every function takes the plant as matrices (then ``dt`` must be given:
the sample time, or ``None`` for continuous time) or as a python-control
system in the first place (``target_loop(sys, H, omega)``).
"""

from __future__ import annotations

from typing import Any, Callable, Literal

import numpy as np

from .._validate import SystemData, as_matrix
from ..errors import DimensionError, InputError
from ..lti.freqresp import ReducedSystems, as_omega, shifted_points, singular_values
from ._common import DT_REQUIRED, is_system, matrix_dt, system_input
from .responses import LoopResponse, loop_result

__all__ = ["target_loop", "target_loop_batch", "compensator_loop", "compensator_loop_batch"]

#: Where ``|E_o| <= GOOD_RECOVERY * sigma_min(C Phi H)`` the compensator loop is
#: evaluated as ``C Phi H - E_o`` (then ``|G K| >= |C Phi H| / 2``: no cancellation).
GOOD_RECOVERY = 0.5


def plant_args(first: Any, rest: tuple, dt: Any, needs_B: bool) -> tuple[np.ndarray, ...]:
    """``(A, [B,] C, *rest, dt)`` from either ``(A, [B,] C, *rest)`` or ``(sys, *rest)``.

    With a system first, the plant's matrices come from it (and its ``dt``);
    the remaining positional arguments shift left.
    """
    k = 2 if needs_B else 1
    if is_system(first) or isinstance(first, SystemData):
        sd = system_input(first, "sys", dt=dt)
        if any(x is not None for x in rest[len(rest) - k:]):
            raise InputError(f"with a system first, pass only the {len(rest) - k} arguments after the plant "
                             "(the plant matrices come from the system)")
        mats = (sd.A, sd.B, sd.C) if needs_B else (sd.A, sd.C)
        return (*mats, *rest[:len(rest) - k], sd.dt)
    return (first, *rest, matrix_dt(dt))


def check_ltr(A: Any, B: Any | None, C: Any, F: Any | None, H: Any) -> tuple[np.ndarray, ...]:
    """``(A, C, H)`` or ``(A, C, H, B, F)`` checked; ``F`` and ``H`` may be stacks (..., m, n) / (..., n, p)."""
    A = as_matrix(A, "A", square=True)
    n = A.shape[0]
    C = as_matrix(C, "C")
    if C.shape[1] != n:
        raise DimensionError(f"C has {C.shape[1]} columns; A is {n}x{n}, so C needs {n} columns")
    p = C.shape[0]
    Hm = _gain_stack(H, "H", (n, p), column=True)
    out = [A, C, Hm]
    if B is not None:
        B = as_matrix(B, "B")
        if B.shape[0] != n:
            raise DimensionError(f"B has {B.shape[0]} rows; A is {n}x{n}, so B needs {n} rows")
        out += [B, _gain_stack(F, "F", (B.shape[1], n), column=False)]
    return tuple(out)


def _gain_stack(X: Any, name: str, shape: tuple[int, int], *, column: bool) -> np.ndarray:
    if X is None:
        raise InputError(f"{name} is required")
    try:
        M = np.asarray(X, dtype=float)
    except (TypeError, ValueError):
        raise InputError(f"{name} must be a real matrix (or a stack of them); got {type(X).__name__}") from None
    if M.ndim == 1:
        M = M.reshape(-1, 1) if column else M.reshape(1, -1)
    what = "states x outputs" if column else "inputs x states"
    if M.ndim < 2 or M.shape[-2:] != shape:
        raise DimensionError(f"{name} must be {shape[0]}x{shape[1]} ({what}); got shape {M.shape}")
    if not np.all(np.isfinite(M)):
        raise InputError(f"{name} must be finite")
    return M


def target_loop_batch(A: Any, C: Any, H: Any = None, omega: Any = None, *, dt: Any = DT_REQUIRED) -> np.ndarray:
    """``C (sI - A)^{-1} H`` for one ``A`` and a stack of ``H`` (shape (..., n, p)).

    Implements eq. (3.10) / the loop of Figure 5.3.

    Parameters
    ----------
    A, C : array_like
        Plant (or pass a control system first: ``target_loop_batch(sys, H, omega)``).
    H : array_like
        Observer gain(s), ``(n, p)`` or ``(..., n, p)``.
    omega : array_like
        Frequencies (rad/s).
    dt : float or None
        Required with matrices: sample time (s), or ``None`` for continuous time.

    Returns
    -------
    numpy.ndarray
        Complex, ``(..., len(omega), p, p)``.

    Raises
    ------
    InputError
        ``dt`` omitted with matrices, bad data.
    DimensionError
        Shapes that do not fit.

    Examples
    --------
    >>> L = target_loop_batch([[1.0]], [[1.0]], [[[0.1]], [[0.2]]], [1.0, 10.0], dt=0.01)
    >>> L.shape
    (2, 2, 1, 1)
    """
    A, C, H, omega, dt = plant_args(A, (C, H, omega), dt, needs_B=False)
    A, C, H = check_ltr(A, None, C, None, H)
    return ReducedSystems(A, H, C, None, dt=dt)(as_omega(omega))


def compensator_evaluator(
    A: np.ndarray, B: np.ndarray, C: np.ndarray, F: np.ndarray, H: np.ndarray, *,
    dt: float | None, method: str = "auto",
) -> Callable[[Any], np.ndarray]:
    """``omega -> compensator_loop_batch(A, B, C, F, H, omega, ...)`` with every system reduced once.

    The four systems (``G``, ``K``, ``C Phi H`` and ``M_o``) are balanced and
    reduced here, not at every call, so the crossover refinement (a few
    dozen single-frequency calls) costs only the solves.
    """
    if method not in ("auto", "product"):
        raise InputError(f"method must be 'auto' or 'product'; got {method!r}")
    Gr = ReducedSystems(A, B, C, None, dt=dt)  # (nw, p, m)
    Kr = ReducedSystems(A - B @ F - H @ C, H, F, None, dt=dt)  # (..., nw, m, p)
    if method == "product":
        def product(omega: Any) -> np.ndarray:
            d = shifted_points(omega, dt=dt)
            return Gr.at_shifted(d) @ Kr.at_shifted(d)

        return product
    # Where recovery is good, G K = T - E with T = C Phi H and
    # E = (I + T)(I + M_o)^{-1} M_o (eq. 3.26) is far more accurate than the
    # product: K carries gains of size 1/sqrt(rho) whose round-off the
    # product G K inherits.
    eye = np.eye(C.shape[0])
    Tr = ReducedSystems(A, H, C, None, dt=dt)
    Mr = ReducedSystems(A - B @ F, H, C, None, dt=dt)

    def auto(omega: Any) -> np.ndarray:
        d = shifted_points(omega, dt=dt)
        L = Gr.at_shifted(d) @ Kr.at_shifted(d)
        T = Tr.at_shifted(d)
        M = Mr.at_shifted(d)
        with np.errstate(all="ignore"):
            E = (eye + T) @ np.linalg.solve(eye + M, M)
            good = singular_values(E)[..., 0] <= GOOD_RECOVERY * singular_values(T)[..., -1]
            good &= np.all(np.isfinite(E), axis=(-1, -2))
        return np.where(good[..., None, None], T - E, L)

    return auto


def compensator_loop_batch(
    A: Any, B: Any, C: Any = None, F: Any = None, H: Any = None, omega: Any = None, *,
    dt: Any = DT_REQUIRED, method: Literal["auto", "product"] = "auto",
) -> np.ndarray:
    """Compensator loops ``G K`` for stacks of gains ``F (..., m, n)``, ``H (..., n, p)``.

    ``G = C (sI - A)^{-1} B`` is evaluated once; each
    ``K = F (sI - A + BF + HC)^{-1} H`` (eq. 4.8, prediction form) for every
    design in one batch.

    Parameters
    ----------
    A, B, C : array_like
        Plant (or a control system first: ``compensator_loop_batch(sys, F, H, omega)``).
    F, H : array_like
        State-feedback and observer gains, single or stacked.
    omega : array_like
        Frequencies (rad/s).
    dt : float or None
        Required with matrices: sample time (s), or ``None`` for continuous time.
    method : {"auto", "product"}
        ``"product"``: the plain product ``G K``. ``"auto"`` (default) uses
        ``G K = C Phi H - E_o`` with ``E_o`` from eq. (3.26) where recovery is
        good (``|E_o| <= sigma_min(C Phi H)/2``): with cheap-control gains
        (``|F| ~ 1/sqrt(rho)``) the product loses up to ``|F|`` times
        round-off there (RPV O'Dell design at ``rho = 1e-15`` against
        50-digit arithmetic: product 2e-9 relative at 1e-3 rad/s, eq. 3.26
        route 2e-12).

    Returns
    -------
    numpy.ndarray
        Complex, ``(..., len(omega), p, p)``.

    Raises
    ------
    InputError
        ``dt`` omitted with matrices, bad data or method.
    DimensionError
        Shapes that do not fit.

    Examples
    --------
    >>> L = compensator_loop_batch([[1.0]], [[1.0]], [[1.0]], [[0.5]], [[0.5]], [1.0], dt=0.1)
    >>> L.shape
    (1, 1, 1)
    """
    A, B, C, F, H, omega, dt = plant_args(A, (B, C, F, H, omega), dt, needs_B=True)
    A, C, H, B, F = check_ltr(A, B, C, F, H)
    w = as_omega(omega)
    return compensator_evaluator(A, B, C, F, H, dt=dt, method=method)(w)


def target_loop(
    A: Any, C: Any, H: Any = None, omega: Any = None, *, dt: Any = DT_REQUIRED, name: str = "target"
) -> LoopResponse:
    """Target filter loop ``C (sI - A)^{-1} H`` (eq. 3.10; Figure 5.3 for ``dt``).

    Parameters
    ----------
    A, C : array_like
        Plant (or a control system first: ``target_loop(sys, H, omega)``).
    H : array_like
        Observer gain ``(n, p)``.
    omega : array_like
        Frequencies (rad/s).
    dt : float or None
        Required with matrices: sample time (s), or ``None`` for continuous time.
    name : str
        Label of the loop.

    Returns
    -------
    LoopResponse
        With the crossovers refined to full precision.

    Raises
    ------
    InputError
        ``dt`` omitted with matrices, bad data.
    DimensionError
        Shapes that do not fit, or a stack of ``H``.

    Examples
    --------
    >>> lr = target_loop([[1.0]], [[1.0]], [[0.1]], np.logspace(-1, 3, 50), dt=0.01)
    >>> round(lr.crossover, 4)
    10.0042
    """
    A, C, H, omega, dt = plant_args(A, (C, H, omega), dt, needs_B=False)
    A, C, H = check_ltr(A, None, C, None, H)
    if H.ndim != 2:
        raise DimensionError(f"H must be one {A.shape[0]}x{C.shape[0]} matrix here; use target_loop_batch for stacks")
    w = as_omega(omega)
    ev = ReducedSystems(A, H, C, None, dt=dt)  # reduced once, also for the crossover refinement
    return loop_result(w, ev(w), dt, name, ev)


def compensator_loop(
    A: Any, B: Any, C: Any = None, F: Any = None, H: Any = None, omega: Any = None, *,
    dt: Any = DT_REQUIRED, name: str = "compensator",
) -> LoopResponse:
    """Compensator loop ``G K`` broken at the plant output (Lemma 3.2; eq. 4.5).

    ``K = F (sI - A + BF + HC)^{-1} H`` is the prediction-form model-based
    compensator with ``u = -K y`` (Figures 3.3, 4.3, 5.4). For other
    observer forms build ``K`` as a system and use
    :func:`dvsc.analysis.loop_response`.

    Parameters
    ----------
    A, B, C : array_like
        Plant (or a control system first: ``compensator_loop(sys, F, H, omega)``).
    F, H : array_like
        State-feedback gain ``(m, n)`` and observer gain ``(n, p)``.
    omega : array_like
        Frequencies (rad/s).
    dt : float or None
        Required with matrices: sample time (s), or ``None`` for continuous time.
    name : str
        Label of the loop.

    Returns
    -------
    LoopResponse

    Raises
    ------
    InputError
        ``dt`` omitted with matrices, bad data.
    DimensionError
        Shapes that do not fit, or stacks of gains.

    Examples
    --------
    >>> lr = compensator_loop([[1.0]], [[1.0]], [[1.0]], [[0.5]], [[0.5]], np.logspace(-2, 1.4, 40), dt=0.1)
    >>> lr.loop.shape
    (40, 1, 1)
    """
    A, B, C, F, H, omega, dt = plant_args(A, (B, C, F, H, omega), dt, needs_B=True)
    A, C, H, B, F = check_ltr(A, B, C, F, H)
    if H.ndim != 2 or F.ndim != 2:
        raise DimensionError("F and H must be single matrices here; use compensator_loop_batch for stacks")
    w = as_omega(omega)
    ev = compensator_evaluator(A, B, C, F, H, dt=dt)  # reduced once, also for the crossover refinement
    return loop_result(w, ev(w), dt, name, ev)
