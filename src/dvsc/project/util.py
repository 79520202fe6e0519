"""Small helpers of :mod:`dvsc.project`: JSON conversion and atomic output."""

from __future__ import annotations

import dataclasses
import json
import math
from typing import Any

import numpy as np

__all__ = ["jsonable", "dump_json", "fmt"]


def jsonable(v: Any) -> Any:
    """JSON-ready python: complex as ``[re, im]``, matrices as row lists,
    non-finite floats as the strings ``"inf"``, ``"-inf"``, ``"nan"``."""
    if dataclasses.is_dataclass(v) and not isinstance(v, type):
        if hasattr(v, "to_dict"):
            return jsonable(v.to_dict())
        return {f.name: jsonable(getattr(v, f.name)) for f in dataclasses.fields(v)}
    if isinstance(v, np.ndarray):
        if v.dtype == object:
            return [jsonable(x) for x in v.tolist()]
        return [jsonable(x) for x in v] if v.ndim else jsonable(v.item())
    if isinstance(v, (bool, np.bool_)):
        return bool(v)
    if isinstance(v, (int, np.integer)):
        return int(v)
    if isinstance(v, (complex, np.complexfloating)):
        return [jsonable(float(np.real(v))), jsonable(float(np.imag(v)))]
    if isinstance(v, (float, np.floating)):
        f = float(v)
        if math.isfinite(f):
            return f
        return "nan" if math.isnan(f) else ("inf" if f > 0 else "-inf")
    if isinstance(v, (list, tuple)):
        return [jsonable(x) for x in v]
    if isinstance(v, dict):
        return {str(k): jsonable(x) for k, x in v.items()}
    return v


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
