"""One JSON converter for every result's ``to_dict()`` and for results.json.

numpy arrays become nested lists (a matrix is a list of rows); complex
numbers become ``[re, im]`` (also inside arrays); dataclasses with a
``to_dict()`` use it, other dataclasses their fields; python-control
``StateSpace`` / ``TransferFunction`` systems become their matrices or
polynomials; non-finite floats become ``"inf"``, ``"-inf"`` or ``"nan"``, so
the output is strict JSON (``json.dumps(..., allow_nan=False)`` accepts it).
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Mapping
from typing import Any

import numpy as np

__all__ = ["jsonable"]


def _float(f: float) -> Any:
    if math.isfinite(f):
        return f
    return "nan" if math.isnan(f) else ("inf" if f > 0 else "-inf")


def jsonable(x: Any) -> Any:
    """Convert ``x`` to JSON-ready Python data (see the module docstring)."""
    if x is None or isinstance(x, (str, bool)):
        return x
    if isinstance(x, np.bool_):
        return bool(x)
    if isinstance(x, (int, np.integer)):
        return int(x)
    if isinstance(x, (float, np.floating)):
        return _float(float(x))
    if isinstance(x, (complex, np.complexfloating)):
        return [_float(float(x.real)), _float(float(x.imag))]
    if isinstance(x, np.ndarray):
        if x.dtype.kind in "fiub" and (x.dtype.kind != "f" or np.all(np.isfinite(x))):
            return x.tolist()  # fast path: long time series stay cheap
        if x.ndim == 0:
            return jsonable(x[()])
        if x.dtype == object:
            return [jsonable(v) for v in x.tolist()]
        return [jsonable(v) for v in x]
    if isinstance(x, Mapping):
        return {str(k): jsonable(v) for k, v in x.items()}
    if isinstance(x, (list, tuple)):
        return [jsonable(v) for v in x]
    if hasattr(x, "to_dict") and callable(x.to_dict):
        return jsonable(x.to_dict())
    if dataclasses.is_dataclass(x) and not isinstance(x, type):
        return {f.name: jsonable(getattr(x, f.name)) for f in dataclasses.fields(x)}
    import control

    if isinstance(x, control.StateSpace):
        return {"A": jsonable(x.A), "B": jsonable(x.B), "C": jsonable(x.C), "D": jsonable(x.D), "dt": jsonable(x.dt)}
    if isinstance(x, control.TransferFunction):
        return {"num": jsonable(np.asarray(x.num, dtype=object)), "den": jsonable(np.asarray(x.den, dtype=object)),
                "dt": jsonable(x.dt)}
    raise TypeError(f"cannot convert {type(x).__name__} to JSON")
