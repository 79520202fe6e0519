"""Example 3.1, computation: LQG/LTR of the remotely piloted vehicle (Section 3.4, Appendix B).

Continuous and discrete (``ts = 1e-4``) LQG/LTR at the plant output of the
RPV of Section 3.4.1 (listing B.1's 2x6 ``C``, ERRATA):

1. each input augmented with a free integrator (eqs. 3.8-3.9);
2. target filter loops by Athans (``H``, eqs. 3.16-3.17) and O'Dell (``H_o``,
   eq. 3.19) with ``mu = 1/10^2`` (crossover 10 rad/s, eq. 3.18): continuous
   ``lqe``; discrete ``lqed`` on the *continuous* augmented data with
   ``H = A_d M`` (ERRATA on listing B.2);
3. recovery with ``Q = C'C``, ``R = rho I`` for ``rho = 1e-1, 1e-5, 1e-10,
   1e-15``: continuous ``lqr``; discrete ``lqrd`` (continuous cost);
4. the model-based compensator step responses for ``rho = 1e-10`` and
   ``ref = [-0.1, 0.1]`` (Figures 3.9, 3.13) with 2 % and 5 % settling times.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any, Sequence

import numpy as np

from ..._result import Result
from ...analysis import LoopResponse, RecoveryResult, recovery_error, target_loop
from ...design.ltr import LTRDesign, recover_target
from ...design.target import TargetFilter, target_filter
from ...models import rpv_plant
from ...simulate.linear import StepResponse, design_step_response, step_metrics

__all__ = ["Example31Case", "Example31Result", "run_example_3_1", "CASES"]

#: Case keys in report order: method/time base.
CASES = ("athans/continuous", "odell/continuous", "athans/discrete", "odell/discrete")
#: Points of the step-response time grid (over ``t_final``).
STEP_POINTS = 1501


@dataclass(frozen=True, repr=False)
class Example31Case(Result):
    """One target design (Athans or O'Dell) in one time base, with its recovery designs.

    Parameters
    ----------
    method
        ``"athans"`` or ``"odell"``.
    discrete
        Discrete (``ts``) or continuous design.
    target, target_loop
        Target filter and its loop ``C Phi H`` over the grid.
    designs, recovery
        One LTR design and its recovery analysis per rho.
    step, step_rho
        Step response of the model-based compensator at ``step_rho``.
    settling_5pct
        5 % settling time per channel.

    Examples
    --------
    >>> r = run_example_3_1(rhos=(1e-5,), step_rho=1e-5, n_omega=30, t_final=1.0)
    >>> r.case("odell", True).key
    'odell/discrete'
    """

    method: str
    discrete: bool
    target: TargetFilter = field(metadata={"json": False})
    target_loop: LoopResponse = field(metadata={"json": False})
    designs: tuple[LTRDesign, ...] = field(metadata={"json": False})
    recovery: tuple[RecoveryResult, ...] = field(metadata={"json": False})
    step: StepResponse = field(metadata={"json": False})
    step_rho: float = 0.0
    settling_5pct: np.ndarray = field(default_factory=lambda: np.zeros(0))

    @property
    def key(self) -> str:
        """``"<method>/<continuous|discrete>"``."""
        return f"{self.method}/{'discrete' if self.discrete else 'continuous'}"

    @property
    def rhos(self) -> tuple[float, ...]:
        """The recovery weights."""
        return tuple(d.rho for d in self.designs)


@dataclass(frozen=True, repr=False)
class Example31Result(Result):
    """All of Example 3.1: four cases (Athans / O'Dell x continuous / discrete).

    Parameters
    ----------
    omega
        Frequency grid (rad/s).
    rhos, ts, crossover_request, ref, step_rho, t_final
        The settings.
    cases
        The four :class:`Example31Case`, in :data:`CASES` order.

    Examples
    --------
    >>> r = run_example_3_1(rhos=(1e-5,), step_rho=1e-5, n_omega=30, t_final=1.0)
    >>> [c.key for c in r.cases] == list(CASES)
    True
    """

    omega: np.ndarray
    rhos: tuple[float, ...]
    ts: float
    crossover_request: float
    ref: np.ndarray
    step_rho: float
    t_final: float
    cases: tuple[Example31Case, ...] = field(metadata={"json": False})

    def case(self, method: str, discrete: bool) -> Example31Case:
        """The case of ``method`` in the given time base.

        Raises
        ------
        KeyError
            For an unknown method.
        """
        for c in self.cases:
            if c.method == method and c.discrete == discrete:
                return c
        raise KeyError(f"no case {method!r}, discrete={discrete}")


def run_example_3_1(
    *,
    rhos: Sequence[float] = (1e-1, 1e-5, 1e-10, 1e-15),
    ts: float = 1e-4,
    crossover: float = 10.0,
    omega: Any = None,
    n_omega: int = 400,
    ref: Sequence[float] = (-0.1, 0.1),
    step_rho: float = 1e-10,
    t_final: float = 10.0,
    discretization: str = "lqrd",
) -> Example31Result:
    """Run Example 3.1 (Section 3.4): targets, recovery and step responses.

    Parameters
    ----------
    rhos
        Control weights of the recovery (Section 3.4: 1e-1 ... 1e-15).
    ts
        Sampling time of the discrete design (1e-4 s).
    crossover
        Requested target crossover (rad/s), ``mu = 1/crossover^2``.
    omega, n_omega
        Frequency grid (default ``logspace(-3, 5, n_omega)`` as listing B.1).
    ref, step_rho, t_final
        The step responses of Figures 3.9 / 3.13 (reference, weight, horizon in s;
        10 s so that every channel's 2 % settling time is measured: the slow
        plant zero at s = -0.024 gives tails longer than 4 s).
    discretization
        ``"lqrd"`` (listing B.2 intent) or ``"dlqr"``.

    Returns
    -------
    Example31Result

    Examples
    --------
    >>> r = run_example_3_1(rhos=(1e-5,), step_rho=1e-5, n_omega=30, t_final=1.0)
    >>> round(r.case("athans", False).target_loop.crossover, 1)
    11.9
    """
    P = rpv_plant()
    A, B, C = (np.asarray(M, dtype=float) for M in (P.A, P.B, P.C))
    w = np.logspace(-3, 5, int(n_omega)) if omega is None else np.asarray(omega, dtype=float)
    r = np.asarray(ref, dtype=float)
    rho_t = tuple(float(x) for x in rhos)
    all_rhos = rho_t if float(step_rho) in rho_t else rho_t + (float(step_rho),)
    cases = []
    for discrete in (False, True):
        for method in ("athans", "odell"):
            tf = target_filter(A, B, C, method=method, crossover=crossover,  # type: ignore[arg-type]
                               ts=ts if discrete else None)
            ds = recover_target(tf, all_rhos, discretization=discretization)  # type: ignore[arg-type]
            step = design_step_response(ds[all_rhos.index(float(step_rho))], r, t_final=t_final,
                                        n_points=STEP_POINTS, label=method)
            s5 = step_metrics(step.t, step.y, step.ref, final_value=step.metrics.final_value, band=0.05)
            keep = [ds[i] for i, d in enumerate(ds) if d.rho in rho_t]
            cases.append(Example31Case(
                method=method, discrete=discrete, target=tf, target_loop=target_loop(tf.A, tf.C, tf.H, w, dt=tf.dt),
                designs=tuple(keep), recovery=tuple(recovery_error(d.A, d.B, d.C, d.F, d.H, w, dt=d.dt) for d in keep),
                step=step, step_rho=float(step_rho), settling_5pct=np.asarray(s5.settling_time, dtype=float)))
    return Example31Result(omega=w, rhos=rho_t, ts=float(ts), crossover_request=float(crossover), ref=r,
                           step_rho=float(step_rho), t_final=float(t_final), cases=tuple(cases))
