"""Numbers a person can read: engineering notation with units.

Used by every summary, table and figure label, so the same number is written
the same way everywhere: ``1e14``, ``2.05e4``, ``3.24 ms``, ``2.80 mA``,
``-18.0 dB``, ``yes``/``no``, and "did not settle within 8 ms" instead of
``inf``.
"""

from __future__ import annotations

import math
from typing import Any

__all__ = ["num", "quantity", "db", "deg", "yesno", "settling", "percent"]

# SI prefixes for units that take them (seconds, amperes, volts, metres, hertz ...)
_PREFIXES = {-15: "f", -12: "p", -9: "n", -6: "u", -3: "m", 0: "", 3: "k", 6: "M", 9: "G"}
_SI_UNITS = {"s", "A", "V", "m", "Hz", "N", "W", "Nm", "N m", "rad"}


def _finite_text(x: float) -> str | None:
    if math.isnan(x):
        return "n/a"
    if math.isinf(x):
        return "inf" if x > 0 else "-inf"
    return None


def num(x: Any, digits: int = 3) -> str:
    """A number in ``digits`` significant digits; powers of ten as ``2.05e4``.

    Examples
    --------
    >>> num(1e14), num(20535.25026457146), num(0.92), num(-18.004), num(0)
    ('1e14', '2.05e4', '0.92', '-18', '0')
    >>> num(3.2e-6), num(1234.5), num(12345.0)
    ('3.2e-6', '1.23e3', '1.23e4')
    """
    x = float(x)
    t = _finite_text(x)
    if t is not None:
        return t
    if x == 0:
        return "0"
    ax = abs(x)
    if 1e-2 <= ax < 1e3:
        s = f"{x:.{digits}g}"
        return s
    mant, exp = f"{x:.{digits - 1}e}".split("e")
    mant = mant.rstrip("0").rstrip(".") if "." in mant else mant
    return f"{mant}e{int(exp)}"


def quantity(x: Any, unit: str, digits: int = 3) -> str:
    """``x`` with its unit; SI units get a prefix and keep ``digits`` significant digits.

    Examples
    --------
    >>> quantity(3.24e-3, "s"), quantity(2.8e-3, "A"), quantity(1219.26, "rad/s")
    ('3.24 ms', '2.80 mA', '1.22e3 rad/s')
    >>> quantity(0.5, "track")
    '0.5 track'
    """
    x = float(x)
    t = _finite_text(x)
    if t is not None:
        return f"{t} {unit}".strip()
    if unit in _SI_UNITS and x != 0:
        e3 = int(math.floor(math.log10(abs(x)) / 3)) * 3
        e3 = max(min(e3, 9), -15)
        m = x / 10.0**e3
        if round(abs(m), digits - 1 - int(math.floor(math.log10(abs(m))))) >= 1000 and e3 < 9:
            e3 += 3
            m = x / 10.0**e3
        lead = int(math.floor(math.log10(abs(m)))) + 1 if m != 0 else 1
        dec = max(digits - lead, 0)
        return f"{m:.{dec}f} {_PREFIXES[e3]}{unit}"
    return f"{num(x, digits)} {unit}".strip()


def db(x: Any, digits: int = 3) -> str:
    """A level in dB, one decimal: ``-18.0 dB``; ``inf dB`` for an infinite margin.

    Examples
    --------
    >>> db(-18.004), db(float("inf"))
    ('-18.0 dB', 'inf dB')
    """
    x = float(x)
    t = _finite_text(x)
    return f"{t} dB" if t is not None else f"{x:.1f} dB"


def deg(x: Any) -> str:
    """An angle in degrees, one decimal: ``41.3 deg``.

    Examples
    --------
    >>> deg(41.27)
    '41.3 deg'
    """
    x = float(x)
    t = _finite_text(x)
    return f"{t} deg" if t is not None else f"{x:.1f} deg"


def percent(x: Any, digits: int = 3) -> str:
    """A percentage: ``9.8 %``.

    Examples
    --------
    >>> percent(9.81), percent(0.0123)
    ('9.81 %', '0.0123 %')
    """
    return f"{num(x, digits)} %"


def yesno(b: Any) -> str:
    """``yes`` / ``no`` (``n/a`` for None).

    Examples
    --------
    >>> yesno(True), yesno(False), yesno(None)
    ('yes', 'no', 'n/a')
    """
    if b is None:
        return "n/a"
    return "yes" if bool(b) else "no"


def settling(t: Any, horizon: float | None = None) -> str:
    """A settling time, or "did not settle within <horizon>" for inf / None.

    Examples
    --------
    >>> settling(3.24e-3), settling(float("inf"), 8e-3)
    ('3.24 ms', 'did not settle within 8.00 ms')
    """
    if t is None or not math.isfinite(float(t)):
        return "did not settle" + (f" within {quantity(horizon, 's')}" if horizon else "")
    return quantity(t, "s")
