"""DVSC parameter constraints (eqs. 2.42-2.47, Remark 5.1, eq. 5.11).

Six quantities, three equations::

    alpha = 1 - K / phi            (2.42)
    K     = gamma + 2 dt epsilon   (2.43)
    phi   = gamma + dt epsilon     (2.44)

and the inequalities ``gamma > 0`` (2.45), ``epsilon > 0`` (2.46),
``alpha in (-1, 1), alpha != 0`` (2.47); ``dt``, ``phi`` and ``K`` are
positive by their meaning (a sampling period, a boundary-layer thickness and
a sliding gain).

Eliminating ``K``, ``gamma`` and ``epsilon`` gives the whole solution set in
terms of ``(phi, alpha, dt)``::

    K = phi (1 - alpha),   gamma = phi (1 + alpha),   epsilon = -alpha phi / dt

so that, with ``phi, dt > 0``, (2.45) holds exactly when ``alpha > -1`` and
(2.46) exactly when ``alpha < 0``: **the constraints admit only
``alpha in (-1, 0)``**, a sharper range than (2.47) states. (The
pole-placement design of Example 2.1 uses ``lambda = 0.771`` with
``K = phi (1 - lambda)``, which makes ``epsilon < 0``; that example does not
use the constraints.) The thesis case alpha = -0.92, dt = phi = 40e-6 gives
``gamma = 3.2e-6``, ``epsilon = 0.92``, ``K = 7.68e-5`` (Section 5.2).

Of the 20 ways to fix three quantities, 16 determine the rest. The four that
do not are the triples taken from ``{alpha, phi, K, gamma}``: those four
quantities are tied by two equations (``K = phi (1 - alpha)``,
``gamma = phi (1 + alpha)``), so any three of them are either inconsistent or
redundant, and ``dt`` and ``epsilon`` are then only known through their
product ``dt epsilon = K - phi``.
"""

from __future__ import annotations

import itertools
from dataclasses import dataclass
from typing import ClassVar

from .._result import Result
from .._validate import as_scalar
from ..errors import InfeasibleError, InputError

__all__ = ["DvscParameters", "solve_constraints", "NAMES", "DETERMINING_TRIPLES", "UNDETERMINED_TRIPLES"]

NAMES: tuple[str, ...] = ("alpha", "dt", "phi", "K", "gamma", "epsilon")

_UNDET = frozenset(frozenset(t) for t in itertools.combinations(("alpha", "phi", "K", "gamma"), 3))
UNDETERMINED_TRIPLES: tuple[tuple[str, ...], ...] = tuple(
    t for t in itertools.combinations(NAMES, 3) if frozenset(t) in _UNDET
)
DETERMINING_TRIPLES: tuple[tuple[str, ...], ...] = tuple(
    t for t in itertools.combinations(NAMES, 3) if frozenset(t) not in _UNDET
)

_EQ = {
    "alpha": "alpha in (-1, 1), alpha != 0 (eq. 2.47)",
    "gamma": "gamma > 0 (eq. 2.45)",
    "epsilon": "epsilon > 0 (eq. 2.46)",
    "dt": "dt > 0 (a sampling period)",
    "phi": "phi > 0 (a boundary-layer thickness)",
    "K": "K > 0 (a sliding gain)",
}


@dataclass(frozen=True, repr=False)
class DvscParameters(Result):
    """The six DVSC design quantities, satisfying eqs. (2.42)-(2.47).

    ``.plot()`` draws the constraint region: with ``dt`` and ``phi`` fixed,
    ``K/phi = 1 - alpha``, ``gamma/phi = 1 + alpha`` and
    ``epsilon dt/phi = -alpha`` against ``alpha``, the admissible range
    ``-1 < alpha < 0`` shaded and the chosen point marked.

    Attributes
    ----------
    alpha : float
        The preset real eigenvalue ``1 - K/phi`` (eq. 2.42), in (-1, 0).
    dt : float
        Sampling period (s).
    phi : float
        Boundary-layer thickness.
    K : float
        Sliding gain ``gamma + 2 dt epsilon`` (eq. 2.43).
    gamma : float
        Bound on the additive uncertainty (> 0).
    epsilon : float
        Reaching-rate constant (> 0), ``phi = gamma + dt epsilon`` (eq. 2.44).
    given : tuple of str
        The three names that were fixed; the others were solved for.

    Examples
    --------
    >>> p = solve_constraints(alpha=-0.92, dt=40e-6, phi=40e-6)
    >>> p.given, max(p.residuals().values()) < 1e-15
    (('alpha', 'dt', 'phi'), True)
    """

    _plot_kind: ClassVar[str] = "dvsc_parameters"

    alpha: float
    dt: float
    phi: float
    K: float
    gamma: float
    epsilon: float
    given: tuple[str, ...] = ()

    def residuals(self) -> dict[str, float]:
        """Relative residuals of eqs. (2.42)-(2.44) (all ~1e-16 for a solved set)."""
        return {
            "eq_2_42": abs(self.alpha - (1 - self.K / self.phi)) / max(1.0, abs(self.alpha)),
            "eq_2_43": abs(self.K - (self.gamma + 2 * self.dt * self.epsilon)) / self.K,
            "eq_2_44": abs(self.phi - (self.gamma + self.dt * self.epsilon)) / self.phi,
        }


def _from_base(phi: float, alpha: float, dt: float) -> dict[str, float]:
    return {
        "alpha": alpha,
        "dt": dt,
        "phi": phi,
        "K": phi * (1 - alpha),
        "gamma": phi * (1 + alpha),
        "epsilon": -alpha * phi / dt,
    }


def _base(g: dict[str, float]) -> tuple[float, float, float]:
    """(phi, alpha, dt) from a determining triple (all divisions guarded by the caller's checks)."""
    k = frozenset(g)
    a, dt, phi, K, gam, eps = (g.get(x) for x in NAMES)

    def need_nonzero(name: str, value: float, why: str) -> None:
        if value == 0:
            raise InfeasibleError(f"{why}: {name} = 0 violates {_EQ.get(name, name + ' != 0')}")

    # phi first
    if phi is None:
        if "alpha" in k:
            if K is not None:
                phi = K / (1 - a)
            elif gam is not None:
                phi = gam / (1 + a)
            elif eps is not None and dt is not None:
                need_nonzero("alpha", a, "phi = -epsilon dt / alpha")
                phi = -eps * dt / a
            else:  # pragma: no cover - unreachable for a determining triple
                raise AssertionError(k)
        elif K is not None and gam is not None:
            phi = 0.5 * (K + gam)
        elif K is not None:  # with dt, eps
            phi = K - eps * dt
        else:  # gamma, dt, eps
            phi = gam + eps * dt
    if a is None:
        if K is not None:
            a = 1 - K / phi
        elif gam is not None:
            a = gam / phi - 1
        else:  # eps and dt
            a = -eps * dt / phi
    if dt is None:
        need_nonzero("alpha", a, "dt = -alpha phi / epsilon")
        dt = -a * phi / eps
    return phi, a, dt


def solve_constraints(
    *,
    alpha: float | None = None,
    dt: float | None = None,
    phi: float | None = None,
    K: float | None = None,
    gamma: float | None = None,
    epsilon: float | None = None,
) -> DvscParameters:
    """Solve the DVSC constraint equations (2.42)-(2.44) from any three quantities.

    Implements Remark 5.1 / eq. (5.11) generalised to every choice of three
    fixed quantities (see the module docstring for the closed forms).

    Parameters
    ----------
    alpha, dt, phi, K, gamma, epsilon : float, optional
        Exactly three must be given (keyword only).

    Returns
    -------
    DvscParameters
        All six quantities.

    Raises
    ------
    InputError
        If not exactly three are given, a value is not a finite number, or
        the three are one of the triples that do not determine the rest
        (any three of ``alpha, phi, K, gamma``); the message lists which
        triples do.
    InfeasibleError
        If a given or solved value violates an inequality; the message names
        it (e.g. "epsilon > 0 (eq. 2.46)") and gives the value.

    Examples
    --------
    >>> p = solve_constraints(alpha=-0.92, dt=40e-6, phi=40e-6)
    >>> round(p.gamma, 12), round(p.epsilon, 12)
    (3.2e-06, 0.92)
    """
    raw = {"alpha": alpha, "dt": dt, "phi": phi, "K": K, "gamma": gamma, "epsilon": epsilon}
    given = {k: as_scalar(v, k) for k, v in raw.items() if v is not None}
    names = tuple(k for k in NAMES if k in given)
    if len(given) != 3:
        raise InputError(
            f"solve_constraints needs exactly three of {', '.join(NAMES)} (three equations, six "
            f"unknowns); got {len(given)}: {', '.join(names) or 'none'}"
        )
    if frozenset(given) in _UNDET:
        raise InputError(
            f"{', '.join(names)} do not determine the rest: alpha, phi, K and gamma are tied by two "
            f"equations (K = phi (1 - alpha), gamma = phi (1 + alpha)), so these three are redundant "
            f"(or inconsistent) and dt, epsilon are only known through dt*epsilon = K - phi. "
            f"Replace one of them by dt or epsilon (the {len(DETERMINING_TRIPLES)} determining triples "
            f"are all triples except the four drawn from alpha, phi, K, gamma)"
        )
    # inequalities on the given values first, so the message names the user's own number
    for k, v in given.items():
        _check_one(k, v, given=True)
    phi_, a_, dt_ = _base(given)
    vals = _from_base(phi_, a_, dt_)
    for k in given:  # keep the user's exact values
        vals[k] = given[k]
    # positivity of the physical quantities first: a negative phi or dt is the root cause of an
    # out-of-range alpha, not the other way round
    for k in ("dt", "phi", "K", "gamma", "epsilon", "alpha"):
        _check_one(k, vals[k], given=False)
    return DvscParameters(**vals, given=names)


def _check_one(name: str, v: float, *, given: bool) -> None:
    what = "given" if given else "solved"
    if name == "alpha":
        if not (-1 < v < 1) or v == 0:
            raise InfeasibleError(f"{what} alpha = {v:.6g} violates {_EQ['alpha']}")
        return
    if not v > 0:
        hint = ""
        if name == "epsilon" and not given:
            hint = " (epsilon = -alpha phi / dt, so the constraints need alpha < 0)"
        elif name == "gamma" and not given:
            hint = " (gamma = phi (1 + alpha), so the constraints need alpha > -1)"
        raise InfeasibleError(f"{what} {name} = {v:.6g} violates {_EQ[name]}{hint}")
