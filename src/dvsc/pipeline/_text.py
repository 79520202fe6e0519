"""Readable text for the pipeline's messages: complex numbers and lists of them."""

from __future__ import annotations

from typing import Any

import numpy as np

from .._format import num

__all__ = ["cnum", "cnums", "first_line"]


def cnum(z: Any, digits: int = 4) -> str:
    """A real or complex number in ``digits`` significant digits (``0.75+0.634j``).

    Examples
    --------
    >>> cnum(-3.0321), cnum(0.7505 + 0.6337j), cnum(complex(2.0, 0.0))
    ('-3.032', '0.7505+0.6337j', '2')
    """
    z = complex(z)
    if z.imag == 0:
        return num(z.real, digits)
    sign = "-" if z.imag < 0 else "+"
    return f"{num(z.real, digits)}{sign}{num(abs(z.imag), digits)}j"


def cnums(zs: Any, digits: int = 4) -> str:
    """Comma-separated :func:`cnum` of every entry; ``"none"`` when empty.

    Examples
    --------
    >>> cnums([1, -1j]), cnums([])
    ('1, 0-1j', 'none')
    """
    zs = np.atleast_1d(np.asarray(zs))
    return ", ".join(cnum(z, digits) for z in zs) or "none"


def first_line(exc: BaseException) -> str:
    """The first line of an exception's message (its type name when empty).

    Examples
    --------
    >>> first_line(ValueError("bad\\nmore"))
    'bad'
    """
    text = str(exc).strip()
    return text.splitlines()[0] if text else type(exc).__name__
