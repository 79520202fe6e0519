"""``rho = "auto"``: the smallest rho whose qLTR recovery is within tolerance.

Criterion: the relative recovery error ``sigma_max(E_o) / sigma_max(C Phi H)``
(eq. 4.7, H4's :func:`dvsc.analysis.recovery.recovery_error`, figure
``max_relative_error_db_below_crossover``) at every grid frequency up to the
target crossover must be at most ``hyperplane.auto.tolerance_db`` (default
-20 dB, a 10 % mismatch).

Search: rho = 10^k for every integer k from ``rho_min`` to ``rho_max`` (a
design that fails - no stabilizing Riccati solution, an infeasible nearest
Q - is recorded with its reason), then ``refine`` bisection steps in
``log10 rho`` between the last failing decade below the first passing one
and that one (6 steps: 1/64 decade). The first passing rho of the scan is
taken, so the answer is the smallest rho that passes to that resolution.

Where no rho passes, the result says so, gives the best rho found and the
limiting cause: zeros of the sampled plant outside the unit circle
(non-minimum phase after sampling, thesis Section 1.3 - the hyperplane's
poles then go to the mirror images of those zeros, not to the zeros, and
``E_o`` cannot vanish), designs failing above some rho, or an error that
levels off.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Callable

import numpy as np

from ..errors import DvscError
from .diagnostics import PlantDiagnostics
from .util import fmt, jsonable

__all__ = ["AutoRhoResult", "auto_rho"]


@dataclass(frozen=True)
class AutoRhoResult:
    """Outcome of the auto-rho search.

    ``reached``: a rho met the tolerance; ``rho`` the chosen one (the
    smallest passing, or the best when none passes); ``error_db`` its
    recovery error; ``scan``: every rho tried as ``(rho, error_db or None,
    failure message or None)``; ``cause``: why the tolerance was not met
    (None when reached); ``message``: one readable sentence.
    """

    reached: bool
    rho: float
    error_db: float
    tolerance_db: float
    scan: tuple
    cause: str | None
    message: str

    def to_dict(self) -> dict:
        return jsonable({
            "reached": self.reached, "rho": self.rho, "error_db": self.error_db,
            "tolerance_db": self.tolerance_db, "cause": self.cause, "message": self.message,
            "scan": [{"rho": r, "error_db": e, "failure": f} for r, e, f in self.scan],
        })


def auto_rho(
    evaluate: Callable[[float], float],
    *,
    tolerance_db: float,
    rho_min: float,
    rho_max: float,
    refine: int,
    diagnostics: PlantDiagnostics | None = None,
) -> AutoRhoResult:
    """Search rho (see module docstring). ``evaluate(rho)`` returns the recovery error in dB or raises."""
    scan: list[tuple[float, float | None, str | None]] = []

    def ev(rho: float):
        try:
            e = float(evaluate(rho))
            if not math.isfinite(e):
                raise ValueError(f"recovery error is {e}")
            scan.append((rho, e, None))
            return e
        except (DvscError, ValueError, np.linalg.LinAlgError) as exc:
            scan.append((rho, None, f"{type(exc).__name__}: {str(exc).splitlines()[0][:300]}"))
            return None

    k0 = math.ceil(math.log10(rho_min) - 1e-12)
    k1 = math.floor(math.log10(rho_max) + 1e-12)
    first_pass = None
    prev_k = None
    for k in range(k0, k1 + 1):
        e = ev(10.0**k)
        if e is not None and e <= tolerance_db:
            first_pass = k
            break
        prev_k = k
    if first_pass is not None:
        hi = float(first_pass)
        if prev_k is not None:
            lo = float(prev_k)
            for _ in range(refine):
                mid = 0.5 * (lo + hi)
                e = ev(10.0**mid)
                if e is not None and e <= tolerance_db:
                    hi = mid
                else:
                    lo = mid
        rho = 10.0**hi
        err = next(e for r, e, f in scan if r == rho and e is not None)
        return AutoRhoResult(True, rho, err, tolerance_db, tuple(sorted(scan)), None,
                             f"rho = {rho:.4g} is the smallest rho (to 1/{2 ** refine} decade) whose relative recovery "
                             f"error below the target crossover, {err:.2f} dB, is within the tolerance {tolerance_db:g} dB")
    ok = [(r, e) for r, e, f in scan if e is not None]
    failed = [(r, f) for r, e, f in scan if f is not None]
    if not ok:
        cause = "every design failed: " + (failed[0][1] if failed else "no rho in range")
        return AutoRhoResult(False, float("nan"), float("nan"), tolerance_db, tuple(sorted(scan)), cause,
                             f"no rho in [{rho_min:g}, {rho_max:g}] gives a design; {cause}")
    best_r, best_e = min(ok, key=lambda t: t[1])
    causes = []
    if diagnostics is not None and diagnostics.zeros_outside.size:
        zs = ", ".join(f"{fmt(z)} (|z| = {abs(z):.3g})" for z in diagnostics.zeros_outside)
        causes.append(
            f"the sampled plant is non-minimum phase: zero(s) outside the unit circle at {zs} "
            "(thesis Section 1.3: discrete LTR needs a minimum-phase design plant; as rho grows the hyperplane's "
            "poles approach the mirror images 1/z of these zeros, so M_o and the recovery error E_o cannot vanish)"
        )
    big_fail = [r for r, f in failed if r > best_r]
    if big_fail:
        causes.append(f"the LQR hyperplane design fails for rho >= {min(big_fail):.3g} ({dict(failed)[min(big_fail)]})")
    errs = [e for r, e in sorted(ok)]
    if len(errs) >= 3 and abs(errs[-1] - errs[-3]) < 0.5:
        causes.append(f"the recovery error levels off near {errs[-1]:.2f} dB as rho grows")
    if not causes:
        causes.append(f"rho_max = {rho_max:g} is too small; raise hyperplane.auto.rho_max")
    cause = "; ".join(causes)
    return AutoRhoResult(False, best_r, best_e, tolerance_db, tuple(sorted(scan)), cause,
                         f"no rho in [{rho_min:g}, {rho_max:g}] reaches the tolerance {tolerance_db:g} dB; "
                         f"best rho = {best_r:.4g} with {best_e:.2f} dB; limiting cause: {cause}")
