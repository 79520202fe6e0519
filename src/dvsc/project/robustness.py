"""Robustness of one design over a plant family (``[family]``).

Every member is the nominal plant spec with some key-path values changed
(relative factors or absolute values), sampled the same way. The controller
(hyperplane ``G``, DVSC gains, observer ``H``) stays the nominal design.
Per member:

* **closed-loop stability inside the boundary layer**: the DVSC law is the
  linear feedback ``u = -F x_hat`` there (eq. 4.2; minus ``d_hat`` with
  feedforward), so the loop of the member plant with the nominal observer
  is linear, ``[x; xi](k+1) = A_cl [x; xi](k)``; stable when the spectral
  radius of ``A_cl`` is < 1;
* **gain and phase margins and peak sensitivity** of the loop broken at the
  member plant's output, ``L = P_member K`` (H4's :func:`dvsc.analysis.margins`);
* **scenario metrics**: the ``family.scenarios`` (default all) simulated on
  the member plant (model mismatch: the observer and law keep the nominal
  model).

The summary gives the mean over members (of the finite values) and the worst case of each figure
(smallest margin - for the gain margin the one nearest 0 dB, either sign -, largest peak sensitivity / spectral radius / error /
settling time; a run that never settles counts as worst), and names the
**worst member**: an unstable member if there is one (largest spectral
radius), else the one with the largest peak sensitivity ``max |S|``
(the inverse of the distance of the Nyquist curve to -1).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import numpy as np

from ..errors import DvscError
from .plant import SampledPlant, build_plant, perturb_plant
from .schema import DesignSpec
from .util import jsonable

__all__ = ["MemberResult", "RobustnessResult", "evaluate_family", "inside_layer_loop"]


def inside_layer_loop(member: SampledPlant, F: np.ndarray, observer, feedforward: bool):
    """``(A_cl, K)``: the linear loop inside the boundary layer and the compensator ``y -> -u``."""
    import control

    o = observer.observer
    Fo = np.zeros(o.m)
    Fo[: o.n_x] = np.ravel(F)
    if feedforward:
        Fo = Fo + o.d_row
    Ao, Bo, Co, Ho = o.A, o.B, o.C, o.H
    Am, Bm, Cm = member.A, member.B[:, 0], member.C[0]
    Acl = np.block([
        [Am, -np.outer(Bm, Fo)],
        [np.outer(Ho, Cm), Ao - np.outer(Ho, Co) - np.outer(Bo, Fo)],
    ])
    K = control.StateSpace(Ao - np.outer(Ho, Co) - np.outer(Bo, Fo), Ho[:, None], Fo[None, :], np.zeros((1, 1)), member.ts)
    return Acl, K


@dataclass(frozen=True)
class MemberResult:
    name: str
    changes: dict
    stable: bool
    spectral_radius: float
    gain_margin_db: float
    phase_margin_deg: float
    peak_sensitivity: float
    scenarios: dict  # scenario name -> metrics
    error: str | None = None

    def to_dict(self) -> dict:
        return jsonable({k: getattr(self, k) for k in self.__dataclass_fields__})


@dataclass(frozen=True)
class RobustnessResult:
    """Per-member results, mean and worst case of each figure, and the worst member."""

    members: tuple[MemberResult, ...]
    mean: dict
    worst: dict  # figure -> {"value": v, "member": name}
    worst_member: str
    worst_reason: str
    all_stable: bool

    def to_dict(self) -> dict:
        return jsonable({
            "members": [m.to_dict() for m in self.members],
            "mean": self.mean, "worst": self.worst, "worst_member": self.worst_member,
            "worst_reason": self.worst_reason, "all_stable": self.all_stable,
        })

    def summary(self) -> str:
        n = len(self.members)
        ns = sum(m.stable for m in self.members)
        w = self.worst
        parts = [f"{ns}/{n} members stable inside the boundary layer"]
        for key, label, unit in (("gain_margin_db", "gain margin", " dB"), ("phase_margin_deg", "phase margin", " deg"),
                                 ("peak_sensitivity_db", "peak sensitivity", " dB")):
            if key in w:
                parts.append(f"{label}: mean {self.mean.get(key, float('nan')):.3g}{unit}, worst {w[key]['value']:.3g}{unit} ({w[key]['member']})")
        parts.append(f"worst member: {self.worst_member} ({self.worst_reason})")
        return "; ".join(parts)

    def plot(self, ax: Any = None):
        """Peak sensitivity (dB) per member; unstable members in red."""
        from ..report.plots import new_figure

        if ax is None:
            _, ax = new_figure(figsize=(7.5, 4.2))
        names = [f"#{i}" for i in range(len(self.members))]
        vals = [20 * math.log10(m.peak_sensitivity) if m.peak_sensitivity > 0 and math.isfinite(m.peak_sensitivity) else np.nan
                for m in self.members]
        colors = ["#0000cc" if m.stable else "#cc0000" for m in self.members]
        ax.bar(range(len(names)), vals, color=colors)
        ax.set_xticks(range(len(names)))
        ax.set_xticklabels(names, fontsize=7)
        ax.set_xlabel("family member (see the table / design.json for its changes)")
        ax.set_ylabel("peak sensitivity max|S| (dB)")
        k = next(i for i, m in enumerate(self.members) if m.name == self.worst_member)
        ax.set_title(f"Plant family ({len(self.members)} members; red = unstable): worst #{k}", fontsize=10)
        ax.grid(True, axis="y", linewidth=0.4, alpha=0.6)
        return ax


_WORSE_HIGH = {"spectral_radius", "peak_sensitivity_db", "settling_time", "peak_error", "rms", "three_sigma",
               "off_track_percent", "peak_u", "rms_u", "fraction_outside", "final_error"}
_WORSE_LOW = {"gain_margin_db", "phase_margin_deg"}


def evaluate_family(spec: DesignSpec, nominal: SampledPlant, F: np.ndarray, G: np.ndarray, params, observer,
                    *, scenarios: tuple | None = None, method: str = "kernel") -> RobustnessResult:
    """Evaluate the nominal design on every family member (see module docstring)."""
    from .design import _margins, frequency_grid
    from .scenarios import run_scenario

    omega = frequency_grid(spec, nominal.ts)

    fam = spec.family
    names = fam.scenarios if fam.scenarios is not None else tuple(s.name for s in spec.scenarios)
    if scenarios is not None:
        names = tuple(n for n in names if n in scenarios)
    out: list[MemberResult] = []
    for mem in fam.members:
        try:
            p = build_plant(perturb_plant(spec.plant, mem.changes, fam.perturb))
            if p.n != nominal.n:
                raise ValueError(f"member has {p.n} states; the design model has {nominal.n}")
            Acl, K = inside_layer_loop(p, F, observer, spec.observer.feedforward)
            rho = float(np.max(np.abs(np.linalg.eigvals(Acl))))
            try:
                mg = _margins(p.statespace() * K, omega)
                gm, pm, ms = float(mg.gm_db), float(mg.pm), float(mg.peak_sensitivity)
            except (DvscError, ValueError, np.linalg.LinAlgError):
                gm = pm = ms = float("nan")
            sc = {}
            for nm in names:
                s = spec.scenario(nm)
                try:
                    run = run_scenario(spec, s, nominal, p, observer, G, params, method=method)
                    sc[nm] = run.metrics
                except (DvscError, ValueError, np.linalg.LinAlgError) as exc:
                    sc[nm] = {"error": str(exc).splitlines()[0]}
            out.append(MemberResult(mem.name, mem.changes, rho < 1.0, rho, gm, pm, ms, sc))
        except (DvscError, ValueError, np.linalg.LinAlgError) as exc:
            out.append(MemberResult(mem.name, mem.changes, False, float("nan"), float("nan"), float("nan"),
                                    float("nan"), {}, error=str(exc).splitlines()[0]))
    # figures per member
    figs: dict[str, list[tuple[float, str]]] = {}

    def add(key, v, name):
        if isinstance(v, bool) or v is None:
            return
        figs.setdefault(key, []).append((float(v), name))

    for m in out:
        add("spectral_radius", m.spectral_radius, m.name)
        add("gain_margin_db", m.gain_margin_db, m.name)
        add("phase_margin_deg", m.phase_margin_deg, m.name)
        add("peak_sensitivity_db", 20 * math.log10(m.peak_sensitivity) if m.peak_sensitivity > 0 else float("nan"), m.name)
        for nm, met in m.scenarios.items():
            for k in ("settling_time", "peak_error", "rms", "off_track_percent", "peak_u", "fraction_outside"):
                if k in met:
                    v = met[k]
                    add(f"{nm}.{k}", float("inf") if v is None or (isinstance(v, float) and math.isnan(v)) and k == "settling_time" else v, m.name)
    mean, worst = {}, {}
    for key, vals in figs.items():
        base = key.split(".")[-1]
        fin = [v for v, _ in vals if math.isfinite(v)]
        mean[key] = float(np.mean(fin)) if fin else float("nan")
        cand = [(v, n) for v, n in vals if not math.isnan(v)]
        if not cand:
            continue
        if base == "gain_margin_db":  # distance from 0 dB either way (a conditionally stable loop has gm < 1)
            v, n = min(cand, key=lambda t: abs(t[0]))
        elif base in _WORSE_LOW:
            v, n = min(cand)
        else:
            v, n = max(cand)
        worst[key] = {"value": v, "member": n}
    unstable = [m for m in out if not m.stable]
    if unstable:
        wm = max(unstable, key=lambda m: m.spectral_radius if math.isfinite(m.spectral_radius) else float("inf"))
        reason = (f"unstable inside the boundary layer, spectral radius {wm.spectral_radius:.4g}" if wm.error is None
                  else f"could not be evaluated: {wm.error}")
    else:
        wm = max(out, key=lambda m: m.peak_sensitivity)
        reason = f"largest peak sensitivity {20 * math.log10(wm.peak_sensitivity):.2f} dB"
    return RobustnessResult(tuple(out), mean, worst, wm.name, reason, not unstable)
