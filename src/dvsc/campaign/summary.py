"""What a campaign's results say: distributions, worst cases, instability, each factor, the worst members.

:func:`summarise` reads the per-run metrics (the store holds nothing else
unless ``keep_series``; about ``runs x metrics x 8`` bytes) and returns the
document written as ``summary.json``:

* per metric: runs with a value, undefined (NaN) and infinite ones (a
  settling time that never came), mean, percentiles 50 / 95 / 99.9, the worst
  value and its coordinates, a histogram (finite values);
* instability: the fraction of runs not stable, overall and per member;
* per factor (each axis with more than one value): box-plot statistics of
  each metric at each value of the factor (5 / 25 / 50 / 75 / 95 %, worst);
* the worst members by the headline metric (the first kept of
  3-sigma PES, settling time, peak |u|, ...): their worst value, median and
  unstable fraction.

Percentiles interpolate linearly between order statistics (numpy's default);
one next to an infinite value is infinite. For every metric larger is worse.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np

__all__ = ["summarise", "percentile", "PERCENTILES", "HEADLINE_ORDER", "headline_metric", "WORST_MEMBERS"]

#: The percentiles reported for every metric (issue 12).
PERCENTILES = (50.0, 95.0, 99.9)
#: Box-plot statistics per factor value.
_BOX = (5.0, 25.0, 50.0, 75.0, 95.0)
#: Which metric ranks the members (the first one kept).
HEADLINE_ORDER = ("three_sigma_pes", "settling_time", "peak_u", "peak_error", "rms_error", "fraction_outside", "rms_u")
#: Members listed as the worst.
WORST_MEMBERS = 10
_BINS = 30


def percentile(s: np.ndarray, q: float) -> float | None:
    """The ``q``-th percentile of the sorted values ``s`` (no NaN; ``inf`` allowed), None if empty.

    Parameters
    ----------
    s : ndarray
        Sorted ascending.
    q : float
        0 to 100.

    Returns
    -------
    float or None

    Raises
    ------
    IndexError
        Not a 1-D array.

    Examples
    --------
    >>> percentile(np.array([1.0, 2.0, 3.0, 4.0]), 50.0), percentile(np.array([1.0, np.inf]), 99.9)
    (2.5, inf)
    """
    n = s.size
    if n == 0:
        return None
    h = (n - 1) * q / 100.0
    lo = int(math.floor(h))
    hi = min(lo + 1, n - 1)
    f = h - lo
    a, b = float(s[lo]), float(s[hi])
    if math.isinf(a) or math.isinf(b):
        return b if f > 0 else a
    return a + (b - a) * f


def headline_metric(metrics: tuple) -> str | None:
    """The metric that ranks members: the first of :data:`HEADLINE_ORDER` among ``metrics``.

    Parameters
    ----------
    metrics : tuple of str

    Returns
    -------
    str or None

    Raises
    ------
    TypeError
        ``metrics`` is not a container.

    Examples
    --------
    >>> headline_metric(("stable", "peak_u", "settling_time"))
    'settling_time'
    """
    return next((m for m in HEADLINE_ORDER if m in metrics), None)


def _coords_at(flat: int, shape: tuple, coords: dict) -> dict:
    ix = np.unravel_index(flat, shape)
    return {d: coords[d][int(i)] for d, i in zip(coords, ix)}


def _stats(v: np.ndarray) -> dict:
    """Box statistics of the non-NaN values of ``v``."""
    s = np.sort(v[~np.isnan(v)])
    out = {f"p{q:g}": percentile(s, q) for q in _BOX}
    out.update(n=int(s.size), worst=None if s.size == 0 else float(s[-1]))
    return out


def _histogram(v: np.ndarray) -> dict:
    f = v[np.isfinite(v)]
    if f.size == 0:
        return {"edges": [], "counts": [], "log": False}
    lo, hi = float(f.min()), float(f.max())
    log = lo > 0 and hi / lo > 1e3
    if hi == lo:
        edges = np.array([lo - 0.5 * max(abs(lo), 1e-300), hi + 0.5 * max(abs(hi), 1e-300)])
    elif log:
        edges = np.logspace(math.log10(lo), math.log10(hi), _BINS + 1)
    else:
        edges = np.linspace(lo, hi, _BINS + 1)
    counts, edges = np.histogram(f, bins=edges)
    return {"edges": edges.tolist(), "counts": counts.tolist(), "log": bool(log)}


def _metric(v: np.ndarray, shape: tuple, coords: dict, unit: str) -> dict:
    flat = v.ravel()
    nan = np.isnan(flat)
    s = np.sort(flat[~nan])
    out: dict[str, Any] = {"unit": unit, "runs": int(s.size), "undefined": int(nan.sum()),
                           "infinite": int(np.isinf(s).sum()),
                           "mean": float(np.mean(s[np.isfinite(s)])) if np.isfinite(s).any() else None,
                           "percentiles": {f"{q:g}": percentile(s, q) for q in PERCENTILES},
                           "histogram": _histogram(flat)}
    if s.size:
        w = int(np.flatnonzero(~nan)[np.argmax(flat[~nan])])
        out["worst"] = {"value": float(flat[w]), "at": _coords_at(w, shape, coords)}
    else:
        out["worst"] = None
    return out


def summarise(values: dict[str, np.ndarray], coords: dict, units: dict, *, design_errors: dict | None = None
              ) -> dict:
    """The summary document of a campaign's metrics (module docstring).

    Parameters
    ----------
    values : dict
        Metric -> array over the axes of ``coords`` (``stable`` boolean).
    coords : dict
        Axis -> coordinate values, in the arrays' axis order.
    units : dict
        Metric -> unit.
    design_errors : dict, optional
        Design point -> why it could not be designed.

    Returns
    -------
    dict

    Raises
    ------
    ValueError
        Arrays whose shapes do not match ``coords``.

    Examples
    --------
    >>> c = {"member": ["a", "b"], "seed": [0, 1]}
    >>> doc = summarise({"peak_u": np.array([[1.0, 2.0], [3.0, 4.0]]), "stable": np.array([[True, True], [True, False]])},
    ...                 c, {"peak_u": "A"})
    >>> doc["metrics"]["peak_u"]["worst"], doc["unstable"]["fraction"]
    ({'value': 4.0, 'at': {'member': 'b', 'seed': 1}}, 0.25)
    >>> [m["member"] for m in doc["worst_members"]]
    ['b', 'a']
    """
    shape = tuple(len(v) for v in coords.values())
    dims = list(coords)
    runs = math.prod(shape)
    doc: dict[str, Any] = {"runs": runs, "axes": {d: list(coords[d]) for d in dims}, "metrics": {}, "factors": {},
                           "design_errors": dict(design_errors or {})}
    for m, v in values.items():
        if m == "stable" or m == "pes":
            continue
        doc["metrics"][m] = _metric(np.asarray(v, float), shape, coords, units.get(m, ""))
    if "stable" in values:
        st = np.asarray(values["stable"], bool)
        mi = dims.index("member")
        per = 1.0 - st.mean(axis=tuple(i for i in range(st.ndim) if i != mi))
        doc["unstable"] = {"fraction": float(1.0 - st.mean()), "runs": int((~st).sum()),
                           "per_member": {str(n): float(f) for n, f in zip(coords["member"], per)}}
    else:
        doc["unstable"] = None
    for d in dims:
        if len(coords[d]) < 2:
            continue
        i = dims.index(d)
        doc["factors"][d] = {}
        for m in doc["metrics"]:
            v = np.moveaxis(np.asarray(values[m], float), i, 0).reshape(len(coords[d]), -1)
            doc["factors"][d][m] = [dict(value=coords[d][k], **_stats(v[k])) for k in range(len(coords[d]))]
    head = headline_metric(tuple(doc["metrics"]))
    doc["headline"] = head
    rows = []
    mi = dims.index("member")
    for k, name in enumerate(coords["member"]):
        row: dict[str, Any] = {"member": name}
        if head is not None:
            v = np.take(np.asarray(values[head], float), k, axis=mi).ravel()
            s = np.sort(v[~np.isnan(v)])
            row.update(worst=float(s[-1]) if s.size else None, median=percentile(s, 50.0))
        if doc["unstable"] is not None:
            row["unstable"] = doc["unstable"]["per_member"][str(name)]
        rows.append(row)

    def rank(r: dict) -> tuple:
        w = r.get("worst")
        return (-(r.get("unstable") or 0.0), -(w if w is not None else -math.inf))

    doc["worst_members"] = sorted(rows, key=rank)[:WORST_MEMBERS]
    return doc
