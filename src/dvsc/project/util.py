"""Small helpers of :mod:`dvsc.project`: JSON conversion and atomic output."""

from __future__ import annotations

import json
import math
from typing import Any

import numpy as np

from .._json import jsonable

__all__ = ["jsonable", "dump_json", "fmt"]


def dump_json(doc: Any) -> str:
    """Deterministic JSON text (sorted keys, full float precision)."""
    return json.dumps(jsonable(doc), indent=1, sort_keys=True, allow_nan=False) + "\n"


def fmt(x: Any, digits: int = 4) -> str:
    """Short human formatting of a number (complex as a+bj)."""
    if isinstance(x, (complex, np.complexfloating)) and np.imag(x) != 0:
        return f"{np.real(x):.{digits}g}{np.imag(x):+.{digits}g}j"
    x = float(np.real(x))
    if not math.isfinite(x):
        return str(x)
    return f"{x:.{digits}g}"
