"""Input checking with messages that name the argument.

Everything public in dvsc converts its matrix arguments through
:func:`as_matrix` (or the system helpers below), so that a wrong call fails
at the boundary with "B has 3 rows; A is 4x4, so B needs 4 rows" instead of
a traceback from deep inside numpy.
"""

from __future__ import annotations

import functools
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any, Literal, TypeVar

import numpy as np

from .errors import DimensionError, InputError

__all__ = [
    "as_matrix",
    "as_square",
    "as_vector",
    "as_scalar",
    "as_positive",
    "check_AB",
    "check_AC",
    "as_statespace_arrays",
    "SystemData",
    "as_system",
    "reject_text",
    "is_system",
    "system_args",
    "positive_int",
    "real_array",
]


def _describe(x: Any) -> str:
    if isinstance(x, np.ndarray):
        return f"an array of shape {x.shape} and dtype {x.dtype}"
    return f"{type(x).__name__} {x!r}"[:120]


def as_matrix(
    x: Any,
    name: str,
    *,
    shape: tuple[int | None, int | None] | None = None,
    square: bool = False,
    finite: bool = True,
    complex_ok: bool = False,
) -> np.ndarray:
    """Return ``x`` as a 2-D float (or complex) array, or raise :class:`InputError`.

    Scalars become 1x1 and 1-D sequences become a single row. ``shape`` may
    hold ``None`` for a free dimension.
    """
    try:
        a = np.asarray(x)
    except Exception as exc:  # ragged lists and the like
        raise InputError(f"{name} must be a numeric matrix; got {_describe(x)} ({exc})") from None
    if a.dtype == object or not (np.issubdtype(a.dtype, np.number) or a.dtype == bool):
        raise InputError(f"{name} must be a numeric matrix; got {_describe(x)}")
    if np.iscomplexobj(a):
        if not complex_ok:
            if np.any(np.imag(a) != 0):
                raise InputError(f"{name} must be real; got complex entries")
            a = np.real(a)
    a = a.astype(complex if np.iscomplexobj(a) else float)
    if a.ndim == 0:
        a = a.reshape(1, 1)
    elif a.ndim == 1:
        a = a.reshape(1, -1)
    elif a.ndim != 2:
        raise InputError(f"{name} must be 2-D; got an array with {a.ndim} dimensions, shape {a.shape}")
    if a.size == 0:
        raise InputError(f"{name} must not be empty; got shape {a.shape}")
    if square and a.shape[0] != a.shape[1]:
        raise DimensionError(f"{name} must be square; got {a.shape[0]}x{a.shape[1]}")
    if shape is not None:
        for axis, want in enumerate(shape):
            if want is not None and a.shape[axis] != want:
                what = "rows" if axis == 0 else "columns"
                raise DimensionError(
                    f"{name} must have {want} {what}; got {a.shape[0]}x{a.shape[1]}"
                )
    if finite and not np.all(np.isfinite(a)):
        bad = np.argwhere(~np.isfinite(a))[0]
        raise InputError(
            f"{name} must be finite; entry ({bad[0]}, {bad[1]}) is {a[tuple(bad)]}"
        )
    return a


def as_square(x: Any, name: str) -> np.ndarray:
    """A finite square matrix."""
    return as_matrix(x, name, square=True)


def as_vector(x: Any, name: str, *, size: int | None = None, finite: bool = True) -> np.ndarray:
    """A finite 1-D float array (a column or row matrix is flattened); text and complex are refused."""
    reject_text(x, name, "a numeric vector")
    try:
        a = np.asarray(x)
    except (TypeError, ValueError):  # ragged lists and the like
        raise InputError(f"{name} must be a numeric vector; got {_describe(x)}") from None
    if a.dtype.kind in "USO" and a.dtype != object:
        raise InputError(f"{name} must be a numeric vector; got text entries")
    if np.iscomplexobj(a):
        if np.any(np.imag(a) != 0):
            raise InputError(f"{name} must be real; got complex entries")
        a = np.real(a)
    try:
        a = np.asarray(a, dtype=float)
    except (TypeError, ValueError):
        raise InputError(f"{name} must be a numeric vector; got {_describe(x)}") from None
    if a.ndim == 2 and 1 in a.shape:
        a = a.ravel()
    elif a.ndim == 0:
        a = a.reshape(1)
    if a.ndim != 1:
        raise InputError(f"{name} must be a vector; got shape {a.shape}")
    if size is not None and a.size != size:
        raise DimensionError(f"{name} must have {size} entries; got {a.size}")
    if finite and not np.all(np.isfinite(a)):
        raise InputError(f"{name} must be finite; entry {int(np.argmin(np.isfinite(a)))} is not")
    return a


def reject_text(x: Any, name: str, what: str = "a number") -> None:
    """Raise :class:`InputError` for a string or bytes where ``what`` is expected (no silent parsing)."""
    if isinstance(x, (str, bytes)) or (isinstance(x, np.ndarray) and x.dtype.kind in "USO" and x.dtype != object):
        raise InputError(f"{name} must be {what}; got the text {x!r:.60}")


def as_scalar(x: Any, name: str) -> float:
    """A finite real number (not a bool, not text, not complex with an imaginary part).

    Examples
    --------
    >>> as_scalar(0.5, "alpha")
    0.5
    >>> as_scalar("0.1", "ts")
    Traceback (most recent call last):
    ...
    dvsc.errors.InputError: ts must be a real number; got the text '0.1'
    """
    if isinstance(x, bool):
        raise InputError(f"{name} must be a real number; got bool {x!r}")
    reject_text(x, name, "a real number")
    if isinstance(x, (complex, np.complexfloating)) or (isinstance(x, np.ndarray) and np.iscomplexobj(x)):
        if np.imag(x) != 0:
            raise InputError(f"{name} must be a real number; got the complex value {complex(np.asarray(x).reshape(()))}")
        x = np.real(x)
    try:
        v = float(np.asarray(x, dtype=float).reshape(()))
    except (TypeError, ValueError):
        raise InputError(f"{name} must be a real number; got {_describe(x)}") from None
    if not np.isfinite(v):
        raise InputError(f"{name} must be finite; got {v}")
    return v


def as_positive(x: Any, name: str) -> float:
    """A finite number > 0."""
    v = as_scalar(x, name)
    if v <= 0:
        raise InputError(f"{name} must be > 0; got {v}")
    return v


def check_AB(A: Any, B: Any, *, nameA: str = "A", nameB: str = "B") -> tuple[np.ndarray, np.ndarray]:
    """A square and B with as many rows as A."""
    A = as_square(A, nameA)
    B = as_matrix(B, nameB)
    n = A.shape[0]
    if B.shape[0] != n:
        if B.shape[0] == 1 and B.shape[1] == n:
            raise DimensionError(
                f"{nameB} has 1 row; {nameA} is {n}x{n}, so {nameB} needs {n} rows "
                f"(pass a column, e.g. {nameB}.reshape(-1, 1))"
            )
        raise DimensionError(
            f"{nameB} has {B.shape[0]} rows; {nameA} is {n}x{n}, so {nameB} needs {n} rows"
        )
    return A, B


def check_AC(A: Any, C: Any, *, nameA: str = "A", nameC: str = "C") -> tuple[np.ndarray, np.ndarray]:
    """A square and C with as many columns as A."""
    A = as_square(A, nameA)
    C = as_matrix(C, nameC)
    n = A.shape[0]
    if C.shape[1] != n:
        raise DimensionError(
            f"{nameC} has {C.shape[1]} columns; {nameA} is {n}x{n}, so {nameC} needs {n} columns"
        )
    return A, C


def as_statespace_arrays(sys: Any, name: str = "sys") -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray, float | None]:
    """(A, B, C, D, dt) from a python-control ``StateSpace`` (or ``TransferFunction``).

    ``dt`` is ``None`` or ``0`` for continuous time, as python-control uses it.
    """
    import control

    if isinstance(sys, control.TransferFunction):
        sys = control.ss(sys)
    if not isinstance(sys, control.StateSpace):
        raise InputError(f"{name} must be a control.StateSpace or TransferFunction; got {_describe(sys)}")
    A = as_square(sys.A, f"{name}.A")
    B, C, D = (np.asarray(m, dtype=float) for m in (sys.B, sys.C, sys.D))
    dt = sys.dt
    if dt is True:
        raise InputError(f"{name} is discrete with an unspecified sampling time (dt=True); give dt in seconds")
    return A, B, C, D, (None if not dt else float(dt))


@dataclass(frozen=True)
class SystemData:
    """Plain matrices of a linear system; ``dt`` is None for continuous time, else the sample time (s)."""

    A: np.ndarray
    B: np.ndarray
    C: np.ndarray
    D: np.ndarray
    dt: float | None

    @property
    def discrete(self) -> bool:
        return self.dt is not None


def is_system(x: Any) -> bool:
    """Whether ``x`` is a python-control ``StateSpace`` or ``TransferFunction``.

    Duck-typed by module and class name, so that asking does not import
    python-control (its import costs ~1.3 s CPU).

    Examples
    --------
    >>> is_system([[1.0]])
    False
    """
    mod = type(x).__module__ or ""
    return mod.startswith("control") and type(x).__name__ in ("StateSpace", "TransferFunction")


_is_system = is_system  # former private name, kept for callers of wave 1


def positive_int(x: Any, name: str, *, minimum: int = 1) -> int:
    """An integer >= ``minimum`` (bools, floats with a fraction and text are refused).

    Examples
    --------
    >>> positive_int(3, "n_steps")
    3
    >>> positive_int(2.5, "n_steps")
    Traceback (most recent call last):
    ...
    dvsc.errors.InputError: n_steps must be an integer >= 1; got float 2.5
    """
    if isinstance(x, bool) or isinstance(x, (str, bytes)):
        raise InputError(f"{name} must be an integer >= {minimum}; got {_describe(x)}")
    try:
        v = int(x)
    except (TypeError, ValueError, OverflowError):
        raise InputError(f"{name} must be an integer >= {minimum}; got {_describe(x)}") from None
    if v != x:
        raise InputError(f"{name} must be an integer >= {minimum}; got {_describe(x)}")
    if v < minimum:
        raise InputError(f"{name} must be an integer >= {minimum}; got {v}")
    return v


def real_array(x: Any, name: str, *, ndim: int | None = None, finite: bool = True) -> np.ndarray:
    """A real float array of any shape (or exactly ``ndim`` dimensions); text and complex refused.

    Examples
    --------
    >>> real_array([[1, 2], [3, 4]], "M", ndim=2).dtype
    dtype('float64')
    """
    reject_text(x, name, "a real array")
    try:
        a = np.asarray(x)
    except Exception as exc:  # ragged lists and the like
        raise InputError(f"{name} must be a real array; got {_describe(x)} ({exc})") from None
    if a.dtype == object or not (np.issubdtype(a.dtype, np.number) or a.dtype == bool):
        raise InputError(f"{name} must be a real array; got {_describe(x)}")
    if np.iscomplexobj(a):
        if np.any(np.imag(a) != 0):
            raise InputError(f"{name} must be real; got complex entries")
        a = np.real(a)
    a = a.astype(float)
    if ndim is not None and a.ndim != ndim:
        raise InputError(f"{name} must have {ndim} dimension(s); got shape {a.shape}")
    if finite and not np.all(np.isfinite(a)):
        raise InputError(f"{name} must be finite; got a non-finite entry")
    return a


def as_system(
    sys_or_A: Any,
    B: Any = None,
    C: Any = None,
    D: Any = None,
    *,
    dt: float | None = None,
    name: str = "sys",
    domain: Literal["discrete", "continuous", "any"] = "any",
    need_C: bool = True,
) -> SystemData:
    """Matrices of a system given as a python-control system or as ``A, B, C[, D]``.

    A ``control.StateSpace`` or ``control.TransferFunction`` brings its own
    ``dt`` (python-control: 0 continuous, a number discrete); a ``dt`` given
    beside it must agree. Plain matrices are continuous unless ``dt`` is given.

    Parameters
    ----------
    sys_or_A : StateSpace, TransferFunction or array_like
        The system, or its ``A`` matrix.
    B, C, D : array_like, optional
        The other matrices when ``sys_or_A`` is ``A`` (``D`` defaults to zeros).
    dt : float, optional
        Sample time in seconds for discrete matrices.
    name : str
        Name used in error messages.
    domain : {"discrete", "continuous", "any"}
        What the caller needs; the wrong one raises :class:`InputError`.
    need_C : bool
        Whether ``C`` is required with plain matrices.

    Returns
    -------
    SystemData

    Raises
    ------
    InputError
        Wrong types, a continuous system where a discrete one is needed (or
        the reverse), a ``dt`` that contradicts the system's.
    DimensionError
        Matrices whose shapes do not fit.

    Examples
    --------
    >>> import control
    >>> s = as_system(control.ss([[1.0]], [[1.0]], [[1.0]], [[0.0]], 0.1), domain="discrete")
    >>> s.dt, s.A.shape
    (0.1, (1, 1))
    >>> as_system([[1.0]], [[1.0]], [[1.0]], domain="discrete")
    Traceback (most recent call last):
    ...
    dvsc.errors.InputError: sys must be a discrete system: give dt (the sample time in s) with plain matrices, or pass a discrete control.StateSpace
    """
    if is_system(sys_or_A):
        if B is not None or C is not None or D is not None:
            raise InputError(f"{name} is a {type(sys_or_A).__name__}; do not also pass B, C or D")
        A_, B_, C_, D_, sdt = as_statespace_arrays(sys_or_A, name)
        if dt is not None:
            given = as_positive(dt, "dt")
            if sdt is None:
                raise InputError(f"{name} is continuous (dt=0) but dt={given} was given; discretize it first "
                                 f"(dvsc.lti.c2d_sys({name}, {given}))")
            if abs(given - sdt) > 1e-12 * sdt:
                raise InputError(f"dt={given} contradicts {name}.dt={sdt}")
    else:
        if B is None or (need_C and C is None):
            raise InputError(f"{name}: give a control.StateSpace / TransferFunction, or the matrices A, B"
                             + (", C" if need_C else "") + f"; got only {_describe(sys_or_A)}")
        A_, B_ = check_AB(sys_or_A, B)
        if C is None:
            C_ = np.eye(A_.shape[0])
        else:
            _, C_ = check_AC(A_, C)
        if D is None:
            D_ = np.zeros((C_.shape[0], B_.shape[1]))
        else:
            D_ = as_matrix(D, "D", shape=(C_.shape[0], B_.shape[1]))
        sdt = None if dt is None else as_positive(dt, "dt")
    if domain == "discrete" and sdt is None:
        raise InputError(f"{name} must be a discrete system: give dt (the sample time in s) with plain matrices, "
                         "or pass a discrete control.StateSpace")
    if domain == "continuous" and sdt is not None:
        raise InputError(f"{name} must be a continuous system; got a discrete one (dt={sdt})")
    return SystemData(A_, B_, C_, D_, sdt)


_F = TypeVar("_F", bound=Callable[..., Any])


def system_args(
    *names: str,
    domain: Literal["discrete", "continuous", "any"] = "discrete",
    dt: str | None = None,
    keyword: bool = False,
    extra: tuple[str, ...] = (),
) -> Callable[[_F], _F]:
    """Decorator: the argument ``names[0]`` may be a system standing for the matrices ``names``.

    ``lqr_hyperplane(sys, Qd, alpha)`` then means ``lqr_hyperplane(A, B, Qd,
    alpha)`` with the matrices (and sample time) of ``sys``, converted by
    :func:`as_system`, so a continuous system where a discrete one is needed
    is one clear :class:`InputError`. Plain matrices pass through untouched.

    Parameters
    ----------
    names : str
        The matrix parameters, in the function's order (``"A", "B"`` or
        ``"A", "B", "C"`` ...); a system passed for the first stands for all.
    domain : {"discrete", "continuous", "any"}
        What the function needs.
    dt : str, optional
        Name of the function's sample-time keyword: filled from a discrete
        system, and checked against it when also given.
    keyword : bool
        The matrices are keyword arguments (``dvsc_law(..., A=sys)``), not
        the leading positional ones.
    extra : tuple of str
        Keyword-only matrix parameters also filled from the system when not given.

    Returns
    -------
    Callable
        The decorator.

    Raises
    ------
    InputError
        At call time: a system together with explicit matrices, a wrong domain,
        a ``dt`` that contradicts the system's.

    Examples
    --------
    >>> @system_args("A", "B", dt="ts")
    ... def n_states(A, B, *, ts=None):
    ...     return len(A), ts
    >>> import control
    >>> n_states(control.ss([[1.0]], [[1.0]], [[1.0]], [[0.0]], 0.5))
    (1, 0.5)
    """

    def deco(fn: _F) -> _F:
        @functools.wraps(fn)
        def wrapper(*args: Any, **kwargs: Any) -> Any:
            first = kwargs.get(names[0]) if keyword else (args[0] if args else kwargs.get(names[0]))
            if not is_system(first):
                return fn(*args, **kwargs)
            mats = _system_matrices(first, names, kwargs, domain, dt, extra)
            if keyword or not args:
                kwargs.update(mats)
                return fn(*args, **kwargs)
            lead = [mats.pop(k) for k in names]
            kwargs.update(mats)
            return fn(*lead, *args[1:], **kwargs)

        return wrapper  # type: ignore[return-value]

    return deco


def _system_matrices(sys: Any, names: tuple[str, ...], kwargs: dict, domain: str, dt: str | None,
                     extra: tuple[str, ...]) -> dict[str, Any]:
    for k in names[1:]:
        if kwargs.get(k) is not None:
            raise InputError(f"{names[0]} is a {type(sys).__name__}; do not also pass {k}")
    given_dt = kwargs.get(dt) if dt else None
    s = as_system(sys, dt=given_dt, name="the plant", domain=domain)  # type: ignore[arg-type]
    mats = {k: getattr(s, k) for k in names}
    for k in extra:
        if kwargs.get(k) is None:
            mats[k] = getattr(s, k)
    if dt and given_dt is None:
        mats[dt] = s.dt
    return mats
