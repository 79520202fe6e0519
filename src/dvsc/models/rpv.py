"""Remotely piloted vehicle (RPV) of Example 3.1, Section 3.4.1 (Maciejowski).

Two inputs, two outputs, six states. The output matrix is listing B.1's
2x6 ``C = [0 1 0 0 0 0; 0 0 0 1 0 0]`` (the 3-row C printed in the text is
garbled), and row 4 of A is ``[0 0 1 0 0 0]`` (ERRATA.md); the eigenvalues
are then those of Table 3.1: -30, -30, -5.67, -0.26, 0.69 +/- 0.25j.
"""

from __future__ import annotations

from dataclasses import dataclass, replace

import numpy as np

from .._validate import as_matrix
from ..errors import DimensionError, InputError
from ._common import statespace

__all__ = ["RPVParameters", "rpv_plant", "RPV_TABLE_3_1_EIGENVALUES"]

_A = (
    (-0.02567, -36.6170, -18.8970, -32.0900, 3.2509, -0.76257),
    (9.257e-5, -1.8997, 0.98312, -7.256e-4, -0.1708, -4.965e-3),
    (0.012338, 11.720, -2.6316, 8.758e-4, -31.6040, 22.3960),
    (0.0, 0.0, 1.0, 0.0, 0.0, 0.0),
    (0.0, 0.0, 0.0, 0.0, -30.0, 0.0),
    (0.0, 0.0, 0.0, 0.0, 0.0, -30.0),
)
_B = ((0.0, 0.0), (0.0, 0.0), (0.0, 0.0), (0.0, 0.0), (30.0, 0.0), (0.0, 30.0))
_C = ((0.0, 1.0, 0.0, 0.0, 0.0, 0.0), (0.0, 0.0, 0.0, 1.0, 0.0, 0.0))

#: Table 3.1 as printed (two significant digits).
RPV_TABLE_3_1_EIGENVALUES = (-30.0, -30.0, -5.67, -0.26, 0.69 + 0.25j, 0.69 - 0.25j)


def _tuplify(M: np.ndarray) -> tuple[tuple[float, ...], ...]:
    return tuple(tuple(float(v) for v in row) for row in M)


@dataclass(frozen=True)
class RPVParameters:
    """State-space matrices of the RPV (Section 3.4.1, listing B.1).

    Parameters
    ----------
    A
        6x6 (any n x n) state matrix, rows as tuples.
    B
        n x m input matrix (actuator lag 30 rad/s on both inputs).
    C
        p x n output matrix (listing B.1: outputs are states 2 and 4).

    Raises
    ------
    InputError
        Matrices that are not finite numbers; DimensionError for sizes that do not fit.

    Examples
    --------
    >>> p = RPVParameters()
    >>> len(p.A), len(p.B[0]), len(p.C)
    (6, 2, 2)
    """

    A: tuple[tuple[float, ...], ...] = _A
    B: tuple[tuple[float, ...], ...] = _B
    C: tuple[tuple[float, ...], ...] = _C

    def __post_init__(self) -> None:
        o = "RPVParameters"
        A = as_matrix(self.A, f"{o}.A", square=True)
        B = as_matrix(self.B, f"{o}.B")
        C = as_matrix(self.C, f"{o}.C")
        n = A.shape[0]
        if B.shape[0] != n:
            raise DimensionError(f"{o}.B has {B.shape[0]} rows; A is {n}x{n}, so B needs {n} rows")
        if C.shape[1] != n:
            raise DimensionError(
                f"{o}.C has {C.shape[1]} columns; A is {n}x{n}, so C needs {n} columns"
            )
        object.__setattr__(self, "A", _tuplify(A))
        object.__setattr__(self, "B", _tuplify(B))
        object.__setattr__(self, "C", _tuplify(C))

    def replace(self, **changes) -> "RPVParameters":
        """A copy with some fields changed (validated again)."""
        return replace(self, **changes)

    def to_dict(self) -> dict:
        return {"A": [list(r) for r in self.A], "B": [list(r) for r in self.B], "C": [list(r) for r in self.C]}


def rpv_plant(p: RPVParameters | None = None):
    """Continuous RPV plant of Section 3.4.1 (listing B.1), ``D = 0``.

    Returns
    -------
    control.StateSpace
        6 states, 2 inputs, 2 outputs (listing B.1's 2x6 C).

    Parameters
    ----------
    p
        :class:`RPVParameters`; the listing B.1 values by default.

    Raises
    ------
    InputError
        If ``p`` is not an RPVParameters.

    Examples
    --------
    >>> rpv_plant().nstates
    6
    """
    return statespace(*rpv_matrices(p))


def rpv_matrices(p: RPVParameters | None = None) -> tuple[np.ndarray, ...]:
    """``(A, B, C, D)`` of :func:`rpv_plant`, plain arrays without python-control.

    Examples
    --------
    >>> A, B, C, D = rpv_matrices()
    >>> A.shape, C.shape
    ((6, 6), (2, 6))

    Parameters
    ----------
    p
        :class:`RPVParameters`; the listing B.1 values by default.

    Returns
    -------
    (A, B, C, D)
        float arrays (6x6, 6x2, 2x6, 2x2).

    Raises
    ------
    InputError
        If ``p`` is not an RPVParameters.
    """
    p = RPVParameters() if p is None else p
    if not isinstance(p, RPVParameters):
        raise InputError(f"p must be an RPVParameters; got {type(p).__name__}")
    A, B, C = (np.array(m, dtype=float) for m in (p.A, p.B, p.C))
    return A, B, C, np.zeros((C.shape[0], B.shape[1]))
