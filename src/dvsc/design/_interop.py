"""python-control interop for the design functions (issue 15.1).

:func:`system_args` lets a public function whose first arguments are plant
matrices take a ``control.StateSpace`` or ``control.TransferFunction``
in their place: ``lqr_hyperplane(sys, Qd, alpha)`` is
``lqr_hyperplane(A, B, Qd, alpha)`` with the matrices (and sample time) of
``sys``, converted by :func:`dvsc._validate.as_system`, so a continuous
system where a discrete one is needed is one clear :class:`InputError`.
Plain matrices pass through untouched.
"""

from __future__ import annotations

import functools
from collections.abc import Callable
from typing import Any, Literal, TypeVar

from .._validate import _is_system, as_system
from ..errors import InputError

__all__ = ["system_args"]

F = TypeVar("F", bound=Callable[..., Any])


def system_args(
    *names: str,
    domain: Literal["discrete", "continuous", "any"] = "discrete",
    dt: str | None = None,
    keyword: bool = False,
    extra: tuple[str, ...] = (),
) -> Callable[[F], F]:
    """Decorator: the argument ``names[0]`` may be a system standing for the matrices ``names``.

    Parameters
    ----------
    names : str
        The matrix parameters, in the function's order (``"A", "B"`` or
        ``"A", "B", "C"`` ...); a system passed for the first stands for all.
    domain : {"discrete", "continuous", "any"}
        What the function needs (checked by :func:`dvsc._validate.as_system`).
    dt : str, optional
        Name of the function's sample-time keyword: filled from a discrete
        system, and checked against it when also given.
    keyword : bool
        The matrices are keyword arguments (``dvsc_law(..., A=sys)``), not
        the leading positional ones.
    extra : tuple of str
        Keyword-only matrix parameters also filled from the system when not given.
    """

    def deco(fn: F) -> F:
        @functools.wraps(fn)
        def wrapper(*args: Any, **kwargs: Any) -> Any:
            first = kwargs.get(names[0]) if keyword else (args[0] if args else kwargs.get(names[0]))
            if not _is_system(first):
                return fn(*args, **kwargs)
            mats = _matrices(first, names, kwargs, domain, dt, extra)
            if keyword or not args:
                kwargs.update(mats)
                return fn(*args, **kwargs)
            lead = [mats.pop(k) for k in names]
            kwargs.update(mats)
            return fn(*lead, *args[1:], **kwargs)

        return wrapper  # type: ignore[return-value]

    return deco


def _matrices(sys: Any, names: tuple[str, ...], kwargs: dict, domain: str, dt: str | None,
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
