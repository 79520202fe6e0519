"""Double-double matrix arithmetic for evaluating residuals to ~1e-32 (no extended precision needed).

A value is a pair ``(hi, lo)`` of float arrays with ``hi + lo`` the number
(``|lo| <= ulp(hi)``). Products of double matrices are computed *exactly*
with the error-free splitting of Ozaki, Ogita, Oishi & Rump ("Error-free
transformations of matrix multiplication by using fast routines of matrix
multiplication and its applications", Numer. Algorithms 59, 2012): each
factor is cut into slices whose entries carry few enough bits (per row of
the left factor, per column of the right one) that every slice product,
sums included, is exact in IEEE double, whatever order BLAS adds in. The
exact slice products are then accumulated with Knuth's TwoSum. So the
matrix products run at BLAS speed (9 to 16 calls per product) and the
result is accurate to about 2^-104 relative to ``|A| |B|``, on any
platform (``np.longdouble`` is only a double on some).

Complex matrices are handled as pairs of real ones. Underflow is the one
case the splitting does not cover; the Riccati residuals call it on scaled
data (entries near 1), and :func:`product_error_bound` bounds what is left.
"""

from __future__ import annotations

import math
from typing import NamedTuple

import numpy as np

__all__ = [
    "DD", "dd", "two_sum", "two_prod", "add", "neg", "mul", "reciprocal", "matmul", "ctranspose", "value",
    "product_error_bound", "UNIT",
]

#: Unit round-off of the accumulated double-double result (2^-104, with a factor 2 of slack
#: for the "sloppy" double-double addition used here).
UNIT: float = 2.0**-103

#: Dekker's splitting constant 2^27 + 1, and the size below which it cannot overflow.
_SPLITTER = 134217729.0
_VELTKAMP_MAX = 2.0**995
#: Products with ``m k n`` up to this use the elementwise route (measured: faster than the slicing up to about 24 x 24 x 24).
_SMALL = 2**14

#: Largest number of slices per factor; with at least ~20 bits a slice, 4 cover 53 bits plus
#: the rounding carry, and whatever is left (zero in practice) goes into the error bound.
_MAX_SLICES = 5


class DD(NamedTuple):
    """A double-double array: the value is ``hi + lo``."""

    hi: np.ndarray
    lo: np.ndarray


def dd(x: np.ndarray) -> DD:
    """A double array as a double-double (``lo = 0``)."""
    x = np.asarray(x)
    return DD(x, np.zeros_like(x))


def two_sum(a: np.ndarray, b: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Knuth's TwoSum: ``s + e == a + b`` exactly, ``s = fl(a + b)``."""
    s = a + b
    bb = s - a
    e = (a - (s - bb)) + (b - bb)
    return s, e


def _renorm(s: np.ndarray, e: np.ndarray) -> DD:
    hi = s + e
    return DD(hi, e - (hi - s))


def add(x: DD, y: DD) -> DD:
    """``x + y`` in double-double (absolute error about ``UNIT (|x| + |y|)``)."""
    s, e = two_sum(x.hi, y.hi)
    return _renorm(s, e + (x.lo + y.lo))


def neg(x: DD) -> DD:
    """``-x``."""
    return DD(-x.hi, -x.lo)


def ctranspose(x: DD) -> DD:
    """Conjugate transpose of a double-double matrix."""
    return DD(np.conj(x.hi).T, np.conj(x.lo).T)


def value(x: DD) -> np.ndarray:
    """The double nearest to ``x``."""
    return x.hi + x.lo


def _slice_bits(k: int) -> int:
    """Shift ``beta`` of the splitting: slice products summed over ``k`` terms stay exact."""
    return int(math.ceil((53 + math.ceil(math.log2(max(k, 2)))) / 2)) + 1


def _split(A: np.ndarray, axis: int, k: int) -> tuple[list[np.ndarray], np.ndarray]:
    """Cut real ``A`` into slices summing exactly to ``A`` minus a remainder (returned).

    Each slice's entries are multiples of ``2^(e - 53 + beta)`` where ``2^e``
    bounds the row (``axis=1``) or column (``axis=0``) maximum of what is left.
    """
    beta = _slice_bits(k)
    rest = A.copy()
    out = []
    for _ in range(_MAX_SLICES):
        mu = np.max(np.abs(rest), axis=axis, keepdims=True)
        if not np.any(mu):
            break
        with np.errstate(divide="ignore"):
            e = np.where(mu > 0, np.ceil(np.log2(np.where(mu > 0, mu, 1.0))), 0.0)
        sigma = np.where(mu > 0, np.ldexp(1.0, (e + beta).astype(int)), 0.0)
        s = (rest + sigma) - sigma
        out.append(s)
        rest = rest - s
    return out, rest


def _veltkamp(a: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    c = _SPLITTER * a
    hi = c - (c - a)
    return hi, a - hi


def _sum_stack(p: np.ndarray, e: np.ndarray) -> DD:
    """``sum over axis 0 of (p + e)`` by a pairwise TwoSum tree (Ogita, Rump & Oishi's Sum2 in tree order).

    The ``p`` are added with their rounding errors kept; the errors and ``e``
    are summed in double, which costs only terms of order ``u^2`` relative.
    """
    while p.shape[0] > 1:
        if p.shape[0] % 2:
            z = np.zeros((1,) + p.shape[1:], dtype=p.dtype)
            p = np.concatenate([p, z])
            e = np.concatenate([e, z])
        s, t = two_sum(p[0::2], p[1::2])
        e = e[0::2] + e[1::2] + t
        p = s
    return _renorm(p[0], e[0])


def _exact_small(A: np.ndarray, B: np.ndarray) -> DD:
    """``A @ B`` by elementwise TwoProduct (Dekker) and a TwoSum tree over ``k``.

    For small matrices this costs far fewer numpy calls than the slicing.
    """
    a = A.T[:, :, None]  # (k, m, 1)
    b = B[:, None, :]  # (k, 1, n)
    p = a * b
    ah, al = _veltkamp(a)
    bh, bl = _veltkamp(b)
    e = ((ah * bh - p) + ah * bl + al * bh) + al * bl
    return _sum_stack(p, e)


def _exact_real(A: np.ndarray, B: np.ndarray) -> DD:
    """``A @ B`` of real double matrices, exact up to the final double-double rounding."""
    k = A.shape[1]
    if k == 0 or A.size == 0 or B.size == 0:
        z = np.zeros((A.shape[0], B.shape[1]))
        return DD(z, z.copy())
    big = max(float(np.max(np.abs(A))), float(np.max(np.abs(B))))
    if A.shape[0] * k * B.shape[1] <= _SMALL and big < _VELTKAMP_MAX:
        return _exact_small(A, B)
    sa, ra = _split(A, 1, k)
    sb, rb = _split(B, 0, k)
    if not sa or not sb:
        z = np.zeros((A.shape[0], B.shape[1]))
        return DD(z, z.copy())
    prods = np.matmul(np.stack(sa)[:, None], np.stack(sb)[None, :])  # every slice product, exact
    prods = prods.reshape((-1,) + prods.shape[2:])
    e = np.zeros_like(prods)
    if np.any(ra) or np.any(rb):  # only for huge k (slices of < 20 bits): the rest in double
        e[0] = ra @ B + (A - ra) @ rb
    return _sum_stack(prods, e)


def _exact(A: np.ndarray, B: np.ndarray) -> DD:
    if not (np.iscomplexobj(A) or np.iscomplexobj(B)):
        return _exact_real(A, B)
    Ar, Ai = np.real(A), np.imag(A)
    Br, Bi = np.real(B), np.imag(B)
    re = add(_exact_real(Ar, Br), neg(_exact_real(Ai, Bi)))
    im = add(_exact_real(Ar, Bi), _exact_real(Ai, Br))
    return DD(re.hi + 1j * im.hi, re.lo + 1j * im.lo)


def matmul(x: DD | np.ndarray, y: DD | np.ndarray) -> DD:
    """``x @ y`` for doubles or double-doubles: ``hi @ hi`` exactly, the cross terms in double."""
    xh, xl = (x.hi, x.lo) if isinstance(x, DD) else (np.asarray(x), None)
    yh, yl = (y.hi, y.lo) if isinstance(y, DD) else (np.asarray(y), None)
    out = _exact(xh, yh)
    cross = None
    if yl is not None:
        cross = xh @ yl
    if xl is not None:
        cross = xl @ yh if cross is None else cross + xl @ yh
    if cross is None:
        return out
    return add(out, dd(cross))


def product_error_bound(x: DD | np.ndarray, y: DD | np.ndarray) -> np.ndarray:
    """Entrywise bound on the error of :func:`matmul` ``(x, y)``: ``2 UNIT |x| |y|`` plus the dropped ``lo lo`` term."""
    ax = np.abs(x.hi) + np.abs(x.lo) if isinstance(x, DD) else np.abs(x)
    ay = np.abs(y.hi) + np.abs(y.lo) if isinstance(y, DD) else np.abs(y)
    k = ax.shape[1]
    return (2.0 * UNIT + 4.0 * k * 2.0**-106) * (ax @ ay)


def two_prod(a: np.ndarray, b: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Dekker's TwoProduct: ``p + e == a * b`` exactly (no overflow: ``|a|, |b| < 2^995``)."""
    p = a * b
    ah, al = _veltkamp(a)
    bh, bl = _veltkamp(b)
    return p, ((ah * bh - p) + ah * bl + al * bh) + al * bl


def mul(x: DD, y: DD) -> DD:
    """Elementwise ``x * y`` (broadcasting) in double-double."""
    p, e = two_prod(x.hi, y.hi)
    return _renorm(p, e + (x.hi * y.lo + x.lo * y.hi))


def reciprocal(k: float) -> DD:
    """``1 / k`` as a double-double scalar."""
    h = 1.0 / k
    p, e = two_prod(np.asarray(h), np.asarray(float(k)))
    return DD(np.asarray(h), np.asarray(-((p - 1.0) + e) / k))
