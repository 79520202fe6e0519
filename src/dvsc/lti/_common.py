"""Small shared helpers of :mod:`dvsc.lti` (JSON conversion, system input)."""

from __future__ import annotations

import dataclasses
from typing import Any

import numpy as np


def jsonable(v: Any) -> Any:
    """Convert numpy values to JSON-ready python (complex as ``[re, im]``)."""
    if isinstance(v, np.ndarray):
        if np.iscomplexobj(v):
            return [jsonable(x) for x in v]
        return v.tolist()
    if isinstance(v, (complex, np.complexfloating)):
        return [float(np.real(v)), float(np.imag(v))]
    if isinstance(v, np.floating):
        return float(v)
    if isinstance(v, np.integer):
        return int(v)
    if isinstance(v, np.bool_):
        return bool(v)
    if isinstance(v, (list, tuple)):
        return [jsonable(x) for x in v]
    if isinstance(v, dict):
        return {str(k): jsonable(x) for k, x in v.items()}
    return v


class ToDictMixin:
    """``to_dict()`` for frozen result dataclasses."""

    def to_dict(self) -> dict[str, Any]:
        return {f.name: jsonable(getattr(self, f.name)) for f in dataclasses.fields(self)}  # type: ignore[arg-type]
