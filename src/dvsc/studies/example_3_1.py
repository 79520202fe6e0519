"""Example 3.1: LQG/LTR of the remotely piloted vehicle (Section 3.4, Appendix B).

Continuous and discrete (``ts = 1e-4``) LQG/LTR at the plant output of the
RPV of Section 3.4.1 (listing B.1's 2x6 ``C``, ERRATA):

1. augment each input with a free integrator (eqs. 3.8-3.9);
2. target filter loops by Athans (``H``, eqs. 3.16-3.17) and O'Dell
   (``H_o``, eq. 3.19) with ``mu = 1/10^2`` (crossover 10 rad/s, eq. 3.18):
   continuous ``lqe``; discrete ``lqed`` on the *continuous* augmented data
   with ``H = A_d M`` (ERRATA on listing B.2);
3. recovery with ``Q = C'C``, ``R = rho I`` for ``rho = 1e-1, 1e-5, 1e-10,
   1e-15``: continuous ``lqr``; discrete ``lqrd`` (continuous cost), the
   augmented plant discretized once;
4. the model-based compensator step responses for ``rho = 1e-10`` and
   ``ref = [-0.1, 0.1]`` (Figures 3.9, 3.13).

Figures: 3.4 / 3.10 (target loops), 3.5 / 3.11 (recovery with ``H``),
3.6 / 3.12 (recovery with ``H_o``), 3.9 / 3.13 (step responses).
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any, Sequence

import numpy as np

from .._json import jsonable
from ..analysis.frequency import LoopResponse
from ..analysis.margins import Margins, loop_at_a_time_margins
from ..analysis.recovery import RecoveryResult
from ..design.ltr import LTRDesign, recover_target
from ..design.target import TargetFilter, target_filter
from ..simulate.linear import StepResponse, design_step_response

__all__ = ["Example31Case", "Example31Result", "run_example_3_1", "FIGURES"]

#: figure -> (method, time base, kind)
FIGURES: dict[str, tuple[str | None, str, str]] = {
    "3.4": (None, "continuous", "target"),
    "3.5": ("athans", "continuous", "recovery"),
    "3.6": ("odell", "continuous", "recovery"),
    "3.9": (None, "continuous", "step"),
    "3.10": (None, "discrete", "target"),
    "3.11": ("athans", "discrete", "recovery"),
    "3.12": ("odell", "discrete", "recovery"),
    "3.13": (None, "discrete", "step"),
}


@dataclass(frozen=True)
class Example31Case:
    """One target design (Athans or O'Dell) in one time base, with its recovery designs."""

    method: str
    discrete: bool
    target: TargetFilter = field(repr=False)
    target_loop: LoopResponse = field(repr=False)
    designs: tuple[LTRDesign, ...] = field(repr=False)
    recovery: tuple[RecoveryResult, ...] = field(repr=False)
    step: StepResponse | None = field(repr=False)
    step_rho: float
    step_margins: tuple[Margins, ...] = field(repr=False)

    @property
    def key(self) -> str:
        return f"{self.method}/{'discrete' if self.discrete else 'continuous'}"

    @property
    def rhos(self) -> tuple[float, ...]:
        return tuple(d.rho for d in self.designs)

    def summary(self) -> dict[str, Any]:
        """Crossovers, recovery error, Riccati residuals and step figures."""
        rec = []
        for d, r in zip(self.designs, self.recovery):
            rec.append(
                {
                    "rho": d.rho,
                    "riccati_residual": d.riccati_residual,
                    "compensator_crossover": r.compensator_crossover,
                    "max_error_db_below_crossover": r.max_error_db_below_crossover,
                    "max_relative_error_db_below_crossover": r.max_relative_error_db_below_crossover,
                    "max_error_db_below_nyquist": r.max_error_db_below_nyquist,
                    "identity_error": r.identity_error,
                    "closed_loop_stable": bool(
                        np.all(np.abs(d.closed_loop_poles) < 1) if self.discrete else np.all(d.closed_loop_poles.real < 0)
                    ),
                }
            )
        out: dict[str, Any] = {
            "key": self.key,
            "target_crossover": self.target_loop.crossover,
            "target_crossover_min": self.target_loop.crossover_min,
            "target_riccati_residual": float(self.target.kalman.residual),
            "recovery": rec,
        }
        if self.step is not None:
            m = self.step.metrics
            out["step"] = {
                "rho": self.step_rho,
                "settling_time_2pct": jsonable(m.settling_time),
                "settling_time_5pct": jsonable(self._settling(0.05)),
                "steady_state_error": jsonable(m.steady_state_error),
                "overshoot_percent": jsonable(m.overshoot_percent),
                "rise_time": jsonable(m.rise_time),
            }
            out["step_loop_at_a_time_margins"] = [mg.to_dict() for mg in self.step_margins]
        return out

    def _settling(self, band: float) -> np.ndarray:
        from ..simulate.linear import step_metrics

        assert self.step is not None
        return step_metrics(self.step.t, self.step.y, self.step.ref, final_value=self.step.metrics.final_value, band=band).settling_time


@dataclass(frozen=True)
class Example31Result:
    """All of Example 3.1: four cases (Athans / O'Dell x continuous / discrete)."""

    omega: np.ndarray
    rhos: tuple[float, ...]
    ts: float
    crossover_request: float
    ref: np.ndarray
    step_rho: float
    cases: tuple[Example31Case, ...] = field(repr=False)

    def case(self, method: str, discrete: bool) -> Example31Case:
        for c in self.cases:
            if c.method == method and c.discrete == discrete:
                return c
        raise KeyError(f"no case {method!r}, discrete={discrete}")

    def summary(self) -> dict[str, Any]:
        return {c.key: c.summary() for c in self.cases}

    def figure_data(self, figure: str) -> dict[str, Any]:
        """The curves of one thesis figure ("3.4", "3.5", ..., "3.13") as JSON-ready data."""
        if figure not in FIGURES:
            raise KeyError(f"figure must be one of {sorted(FIGURES)}; got {figure!r}")
        method, base, kind = FIGURES[figure]
        discrete = base == "discrete"
        with np.errstate(divide="ignore"):
            if kind == "target":
                curves = {
                    f"target {m}": jsonable(20 * np.log10(self.case(m, discrete).target_loop.sigma_loop))
                    for m in ("athans", "odell")
                }
                return {"figure": figure, "omega": jsonable(self.omega), "sigma_db": curves}
            if kind == "recovery":
                c = self.case(method, discrete)  # type: ignore[arg-type]
                curves = {"target": jsonable(20 * np.log10(c.target_loop.sigma_loop))}
                for d, r in zip(c.designs, c.recovery):
                    curves[f"rho = {d.rho:g}"] = jsonable(20 * np.log10(r.compensator.sigma_loop))
                return {"figure": figure, "omega": jsonable(self.omega), "sigma_db": curves}
        out = {"figure": figure, "ref": jsonable(self.ref), "rho": self.step_rho}
        for m in ("athans", "odell"):
            st = self.case(m, discrete).step
            assert st is not None
            every = max(1, st.t.size // 2000)
            out[m] = {"t": jsonable(st.t[::every]), "y": jsonable(st.y[::every])}
        return out

    def to_dict(self) -> dict[str, Any]:
        return {
            "omega": jsonable(self.omega),
            "rhos": list(self.rhos),
            "ts": self.ts,
            "crossover_request": self.crossover_request,
            "ref": jsonable(self.ref),
            "step_rho": self.step_rho,
            "summary": self.summary(),
            "figures": {f: self.figure_data(f) for f in FIGURES},
        }

    def plot(self, figure: str = "3.4", ax: Any = None) -> Any:
        """Draw one thesis figure ("3.4" ... "3.13")."""
        from ..analysis._plot import sigma_overlay, step_plot

        method, base, kind = FIGURES[figure]
        discrete = base == "discrete"
        dt = self.ts if discrete else None
        with np.errstate(divide="ignore"):
            if kind == "target":
                curves = [(f"target {m}", 20 * np.log10(self.case(m, discrete).target_loop.sigma_loop)) for m in ("athans", "odell")]
                return sigma_overlay(self.omega, curves, ax=ax, dt=dt, title=f"Figure {figure}: target filter loops")
            if kind == "recovery":
                c = self.case(method, discrete)  # type: ignore[arg-type]
                curves = [("target", 20 * np.log10(c.target_loop.sigma_loop))]
                curves += [(f"rho = {d.rho:g}", 20 * np.log10(r.compensator.sigma_loop)) for d, r in zip(c.designs, c.recovery)]
                return sigma_overlay(self.omega, curves, ax=ax, dt=dt, title=f"Figure {figure}: recovery with {method}")
        for m in ("athans", "odell"):
            st = self.case(m, discrete).step
            assert st is not None
            ax = step_plot(st.t, st.y, ax=ax, label=m, ref=self.ref)
        ax.set_title(f"Figure {figure}: step responses, rho = {self.step_rho:g}")
        return ax


def run_example_3_1(
    *,
    rhos: Sequence[float] = (1e-1, 1e-5, 1e-10, 1e-15),
    ts: float = 1e-4,
    crossover: float = 10.0,
    omega: Any = None,
    n_omega: int = 400,
    ref: Sequence[float] = (-0.1, 0.1),
    step_rho: float = 1e-10,
    t_final: float = 1.5,
    discretization: str = "lqrd",
    margins: bool = True,
) -> Example31Result:
    """Run Example 3.1 (Section 3.4): targets, recovery and step responses.

    Parameters
    ----------
    rhos : control weights of the recovery (Section 3.4: 1e-1 ... 1e-15).
    ts : sampling time of the discrete design (1e-4 s).
    crossover : requested target crossover (rad/s), ``mu = 1/crossover^2``.
    omega : frequency grid (default ``logspace(-3, 5, n_omega)`` as listing B.1).
    ref, step_rho, t_final : the step responses of Figures 3.9 / 3.13.
    discretization : "lqrd" (listing B.2 intent) or "dlqr".
    margins : compute loop-at-a-time margins of the ``step_rho`` loops.
    """
    from ..models import rpv_plant

    P = rpv_plant()
    A, B, C = (np.asarray(M, dtype=float) for M in (P.A, P.B, P.C))
    w = np.logspace(-3, 5, int(n_omega)) if omega is None else np.asarray(omega, dtype=float)
    r = np.asarray(ref, dtype=float)
    rho_t = tuple(float(x) for x in rhos)
    all_rhos = rho_t if step_rho in rho_t else rho_t + (float(step_rho),)
    cases = []
    for discrete in (False, True):
        for method in ("athans", "odell"):
            tf = target_filter(A, B, C, method=method, crossover=crossover, ts=ts if discrete else None)  # type: ignore[arg-type]
            tl = tf.loop(w)
            ds = recover_target(tf, all_rhos, discretization=discretization)  # type: ignore[arg-type]
            rec = tuple(d.recovery(w) for d in ds)
            step_design = ds[all_rhos.index(float(step_rho))]
            step = design_step_response(step_design, r, t_final=t_final, n_points=1501, label=method)
            mg: tuple[Margins, ...] = ()
            if margins:
                import control

                K = step_design.compensator("prediction")
                G = control.ss(step_design.A, step_design.B, step_design.C, 0, step_design.dt if step_design.dt else 0)
                mg = loop_at_a_time_margins(control.series(K, G))
            keep = [i for i, d in enumerate(ds) if d.rho in rho_t]
            cases.append(
                Example31Case(
                    method=method,
                    discrete=discrete,
                    target=tf,
                    target_loop=tl,
                    designs=tuple(ds[i] for i in keep),
                    recovery=tuple(rec[i] for i in keep),
                    step=step,
                    step_rho=float(step_rho),
                    step_margins=mg,
                )
            )
    return Example31Result(
        omega=w,
        rhos=rho_t,
        ts=float(ts),
        crossover_request=float(crossover),
        ref=r,
        step_rho=float(step_rho),
        cases=tuple(cases),
    )
