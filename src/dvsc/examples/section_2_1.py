"""Section 2.1: sliding mode on the double integrator (Figures 2.2, 2.3, 2.5).

The thesis draws these figures by hand; here they are computed. The plant
is the double integrator ``ydot' = u`` (eq. 2.1, state ``x = [y, ydot]``,
eq. 2.12) with the sliding function ``S = m y + ydot`` (``G = [m, 1]``).
The control is computed from the state at sample instants ``k h`` and held
for one period, and the plant is integrated exactly over each period (the
zero-order-hold solution, no ODE solver), so the only approximation is the
one a digital controller makes: a switch that acts only at samples.

Three runs from the same initial condition ``x0`` (point 1 of Figure 2.2):

* ``ideal`` (Figure 2.2): ``u = -sgn(S)`` (eq. 2.3) with a very short period
  ``h_ideal``; reaching in finite time (closed form :func:`reaching_closed_form`),
  then sliding along ``S = 0`` to the origin, ``y(t) = y1 exp(-m (t - t1))``.
* ``chattering`` (Figure 2.3): the same law with a coarse period ``h``: the
  switch acts late and the trajectory zig-zags about ``S = 0``.
* ``boundary_layer`` (Figure 2.5): the law of eq. 2.19,
  ``u = -(1/GB)(G A x + K sat(S/phi))``, at the same coarse period: inside
  ``|S| <= phi`` S decays without changing sign; no chattering.

The laws are :func:`dvsc.design.vsc_law_sgn` and :func:`dvsc.design.vsc_law_sat`.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass, field

import numpy as np

from .._format import num, quantity, yesno
from .._result import Result
from ..design import vsc_law_sat, vsc_law_sgn
from ..errors import InputError
from ..report.figures import FigureSpec, Panel
from .core import ExampleReport, NullProgress, Progress, ThesisFigure, claim

__all__ = ["KEY", "PARAMS", "PhasePlaneRun", "Section21Result", "run_section_2_1", "reaching_closed_form",
           "claims", "figures", "build"]

KEY = "section-2.1"
TITLE = "Section 2.1: sliding mode on the double integrator (Figures 2.2, 2.3, 2.5)"
#: Parameters of the runs (nothing random in this example).
PARAMS = {"m": 1.0, "x0": (1.0, 0.0), "h": 0.08, "h_ideal": 1e-4, "phi": 0.2, "K": 1.0, "t_final": 6.0}
#: The double integrator of eqs. 2.12-2.13.
A_DI = np.array([[0.0, 1.0], [0.0, 0.0]])
B_DI = np.array([[0.0], [1.0]])
#: Points per period of the drawn intersample trajectory (coarse runs).
SUBSTEPS = 20
#: |S| <= phi (1 + this) counts as inside the layer: the boundary sample itself is rounding-close.
LAYER_SLACK = 1e-12


@dataclass(frozen=True, repr=False)
class PhasePlaneRun(Result):
    """One sampled run of the double integrator under a switching law.

    Parameters
    ----------
    name, law
        Run name and law (``"sgn"``, eq. 2.3; ``"sat"``, eq. 2.19).
    h, m
        Control period (s) and slope of ``S = m y + ydot``.
    t, x, u, S
        Sample times, states ``[y, ydot]`` (N x 2), held controls and the
        sliding function at the samples.
    t_fine, x_fine
        The exact trajectory between samples, for drawing.
    phi, K
        Boundary-layer width and gain (None for the sgn law).

    Examples
    --------
    >>> r = run_section_2_1(t_final=1.0, h_ideal=1e-3).chattering
    >>> r.law, r.reach_index > 0
    ('sgn', True)
    """

    name: str
    law: str
    h: float
    m: float
    t: np.ndarray = field(metadata={"json": False})
    x: np.ndarray = field(metadata={"json": False})
    u: np.ndarray = field(metadata={"json": False})
    S: np.ndarray = field(metadata={"json": False})
    t_fine: np.ndarray = field(metadata={"json": False})
    x_fine: np.ndarray = field(metadata={"json": False})
    phi: float | None = None
    K: float | None = None

    @property
    def reach_index(self) -> int:
        """First sample on the surface: S changed sign (sgn) or entered the layer (sat); -1 if never."""
        if self.phi is None:
            hit = np.nonzero(np.sign(self.S) != np.sign(self.S[0]))[0]
        else:
            hit = np.nonzero(np.abs(self.S) <= self.phi)[0]
        return int(hit[0]) if hit.size else -1

    @property
    def reach_time(self) -> float:
        """Time of :attr:`reach_index` (inf if never)."""
        i = self.reach_index
        return float(self.t[i]) if i >= 0 else math.inf

    @property
    def after_reach_max_abs_S(self) -> float:
        """max |S| over the samples after reaching."""
        i = self.reach_index
        return float(np.max(np.abs(self.S[i:]))) if i >= 0 else math.inf

    def _sign_changes(self, v: np.ndarray) -> int:
        i = self.reach_index
        if i < 0:
            return 0
        s = np.sign(v[i:])
        s = s[s != 0]
        return int(np.count_nonzero(s[1:] != s[:-1]))

    @property
    def after_reach_sign_changes(self) -> int:
        """Sign changes of S after reaching (the chattering count)."""
        return self._sign_changes(self.S)

    @property
    def control_switches(self) -> int:
        """Sign changes of u after reaching."""
        return self._sign_changes(self.u)

    @property
    def reaching_condition_held(self) -> bool:
        """S dS/dt < 0 (eq. 2.7) at every sample of the reaching phase, dS/dt = m ydot + u."""
        i = self.reach_index
        end = i if i >= 0 else len(self.S)
        return bool(np.all(self.S[:end] * (self.m * self.x[:end, 1] + self.u[:end]) < 0))

    @property
    def stayed_in_layer(self) -> bool:
        """(sat law) |S| <= phi at every sample after first entering the layer."""
        if self.phi is None:
            return False
        i = self.reach_index
        return bool(i >= 0 and np.all(np.abs(self.S[i:]) <= self.phi * (1 + LAYER_SLACK)))

    @property
    def final_norm(self) -> float:
        """|x| at the last sample."""
        return float(np.linalg.norm(self.x[-1]))

    def to_dict(self) -> dict:
        """Scalar figures of the run (the series stay out of ``results.json``)."""
        return {"name": self.name, "law": self.law, "h": self.h, "m": self.m, "phi": self.phi, "K": self.K,
                "n_samples": int(self.t.size), "reach_time": self.reach_time,
                "after_reach_max_abs_S": self.after_reach_max_abs_S,
                "after_reach_sign_changes": self.after_reach_sign_changes,
                "control_switches_after_reach": self.control_switches,
                "reaching_condition_held": self.reaching_condition_held, "stayed_in_layer": self.stayed_in_layer,
                "final_state": self.x[-1], "final_norm": self.final_norm}


@dataclass(frozen=True, repr=False)
class Section21Result(Result):
    """The three runs of Section 2.1 and the closed-form reaching point of the ideal case.

    Parameters
    ----------
    m, x0
        Slope and initial state.
    ideal, chattering, boundary_layer
        The three runs.
    analytic_reach_time, analytic_reach_state
        :func:`reaching_closed_form` at ``x0``.
    ideal_sliding_max_error
        ``max |y - y1 exp(-m (t - t1))|`` after reaching, ideal run.
    laws_source
        Which functions computed the laws.

    Examples
    --------
    >>> r = run_section_2_1(t_final=2.0, h_ideal=1e-3)
    >>> round(r.analytic_reach_time, 4)
    0.7321
    """

    m: float
    x0: np.ndarray
    ideal: PhasePlaneRun
    chattering: PhasePlaneRun
    boundary_layer: PhasePlaneRun
    analytic_reach_time: float
    analytic_reach_state: np.ndarray
    ideal_sliding_max_error: float
    laws_source: str


def reaching_closed_form(x0, m: float) -> tuple[float, np.ndarray]:
    """Reaching time and point under the constant control ``u = -sgn(S(0))``.

    ``S(t) = S0 + (m v0 + u) t + (m u / 2) t^2`` with ``u = -sgn(S0)``; the
    reaching time is its first positive root.

    Parameters
    ----------
    x0
        Initial state ``[y0, ydot0]``.
    m
        Slope of ``S = m y + ydot``.

    Returns
    -------
    (t_r, x_r)
        Reaching time (s) and state.

    Examples
    --------
    >>> t, x = reaching_closed_form([1.0, 0.0], 1.0)   # t^2 + 2 t - 2 = 0
    >>> round(t, 12) == round(3 ** 0.5 - 1, 12)
    True
    """
    y0, v0 = float(x0[0]), float(x0[1])
    S0 = m * y0 + v0
    if S0 == 0:
        return 0.0, np.array([y0, v0])
    uc = -math.copysign(1.0, S0)
    roots = np.roots([m * uc / 2.0, m * v0 + uc, S0])
    roots = np.sort(roots[np.isreal(roots)].real)
    tr = float(roots[roots > 0][0])
    return tr, np.array([y0 + v0 * tr + 0.5 * uc * tr * tr, v0 + uc * tr])


def _simulate(law: Callable[[np.ndarray], float], x0: np.ndarray, h: float, n: int, substeps: int):
    """Exact ZOH simulation of the double integrator under a sampled law."""
    x = np.empty((n + 1, 2))
    u = np.empty(n + 1)
    x[0] = x0
    Ad = np.array([[1.0, h], [0.0, 1.0]])
    Bd = np.array([h * h / 2.0, h])
    for k in range(n):
        u[k] = law(x[k])
        x[k + 1] = Ad @ x[k] + Bd * u[k]
    u[n] = law(x[n])
    tau = np.arange(substeps) / substeps * h
    yk, vk, uk = x[:-1, 0:1], x[:-1, 1:2], u[:-1, None]
    yf = yk + vk * tau + 0.5 * uk * tau**2
    vf = vk + uk * tau
    x_fine = np.concatenate([np.stack([yf.ravel(), vf.ravel()], axis=1), x[-1:]], axis=0)
    t_fine = np.concatenate([(np.arange(n)[:, None] * h + tau).ravel(), [n * h]])
    return x, u, x_fine, t_fine


def run_section_2_1(*, m: float = 1.0, x0=(1.0, 0.0), h: float = 0.08, h_ideal: float = 1e-4, phi: float = 0.2,
                    K: float = 1.0, t_final: float = 6.0) -> Section21Result:
    """Compute the runs of Figures 2.2, 2.3 and 2.5 on the double integrator.

    Parameters
    ----------
    m
        Sliding-line slope, ``S = m y + ydot`` (eq. 2.2).
    x0
        Initial state ``[y, ydot]`` (point 1 of Figure 2.2).
    h, h_ideal
        Control periods of the chattering / boundary-layer runs and of the ideal run (s).
    phi, K
        Boundary-layer width and sliding gain of the eq. 2.19 law.
    t_final
        Simulated time (s).

    Returns
    -------
    Section21Result

    Raises
    ------
    InputError
        If a parameter is not positive.

    Examples
    --------
    >>> r = run_section_2_1(t_final=2.0, h_ideal=1e-3)
    >>> r.boundary_layer.stayed_in_layer, r.chattering.after_reach_sign_changes
    (True, 8)
    """
    if not (m > 0 and h > 0 and h_ideal > 0 and phi > 0 and K > 0 and t_final > 0):
        raise InputError(f"m, h, h_ideal, phi, K and t_final must all be positive; got m={m}, h={h}, "
                         f"h_ideal={h_ideal}, phi={phi}, K={K}, t_final={t_final}")
    x0a = np.asarray(x0, dtype=float)
    G = np.array([m, 1.0])

    def sgn_law(x):  # eq. 2.3
        return float(vsc_law_sgn(x, G))

    def sat_law(x):  # eq. 2.19, regulation (x_d = 0, u_d = 0)
        return float(vsc_law_sat(x, A=A_DI, B=B_DI, G=G, K=K, phi=phi))

    def run(name, law_name, law, hh, substeps, phi_=None, K_=None):
        n = int(round(t_final / hh))
        x, u, xf, tf = _simulate(law, x0a, hh, n, substeps)
        return PhasePlaneRun(name=name, law=law_name, h=hh, m=m, t=np.arange(n + 1) * hh, x=x, u=u,
                             S=m * x[:, 0] + x[:, 1], t_fine=tf, x_fine=xf, phi=phi_, K=K_)

    ideal = run("ideal", "sgn", sgn_law, h_ideal, 1)
    chat = run("chattering", "sgn", sgn_law, h, SUBSTEPS)
    bl = run("boundary_layer", "sat", sat_law, h, SUBSTEPS, phi_=phi, K_=K)
    tr, xr = reaching_closed_form(x0a, m)
    i = ideal.reach_index
    ta = ideal.t[i:]
    err = float(np.max(np.abs(ideal.x[i:, 0] - ideal.x[i, 0] * np.exp(-m * (ta - ta[0])))))
    return Section21Result(m=m, x0=x0a, ideal=ideal, chattering=chat, boundary_layer=bl, analytic_reach_time=tr,
                           analytic_reach_state=xr, ideal_sliding_max_error=err,
                           laws_source="dvsc.design.vsc_law_sgn (eq. 2.3) and vsc_law_sat (eq. 2.19)")


# ----------------------------------------------------------------------------- claims
#: Criteria of the claims (stated in the report beside each verdict).
IDEAL_S_REL = 1e-3      # max|S| after reaching, relative to |S(0)|, that counts as "on the surface"
IDEAL_SLIDE_ERR = 1e-3  # |y - y1 exp(-m t)| allowed for ideal sliding at h_ideal = 1e-4 s
IDEAL_FINAL = 1e-2      # |x(t_final)|: "slides to the origin"
CHATTER_MIN_CHANGES = 10
CHATTER_AMPLITUDE_RATIO = 100.0
LAYER_FINAL = 0.05


def claims(r: Section21Result) -> tuple:
    """The thesis's statements about Figures 2.2, 2.3 and 2.5, with verdicts.

    Parameters
    ----------
    r
        The runs.

    Returns
    -------
    tuple of Claim

    Examples
    --------
    With a ten times coarser "ideal" period the ideal run no longer slides ideally:

    >>> [c.verdict for c in claims(run_section_2_1(h_ideal=1e-3))]
    ['agrees', 'agrees', 'differs', 'differs', 'agrees']
    """
    ideal, chat, bl, m = r.ideal, r.chattering, r.boundary_layer, r.m
    out = [claim(
        "section2_1.finite_time_reaching",
        "Under u = -sgn(S) the trajectory from point 1 reaches S = 0 in finite time (eq. 2.10, Figure 2.2)",
        thesis="reaches S = 0 in finite time",
        value={"sampled": ideal.reach_time, "closed_form": r.analytic_reach_time},
        measured=f"t_r = {quantity(ideal.reach_time, 's', 4)} (closed form {quantity(r.analytic_reach_time, 's', 4)})",
        holds=math.isfinite(ideal.reach_time) and abs(ideal.reach_time - r.analytic_reach_time) <= 2 * ideal.h,
        criterion="finite, and equal to the closed-form reaching time within 2 periods h_ideal",
        reason_if_differs="the sampled run does not reach the surface when the closed form says it should",
    )]
    held = ideal.reaching_condition_held and bl.reaching_condition_held
    out.append(claim(
        "section2_1.reaching_condition",
        "S dS/dt < 0 along the reaching phase while m|ydot| < 1 (eqs. 2.5-2.7)",
        thesis="S dS/dt < |S|(m|ydot| - 1) < 0", value=bool(held), holds=held,
        criterion="S(k)(m ydot(k) + u(k)) < 0 at every sample before reaching, sgn and sat runs",
        reason_if_differs="the reaching condition failed at some sample of the reaching phase",
    ))
    s_rel = ideal.after_reach_max_abs_S / abs(m * r.x0[0] + r.x0[1])
    out.append(claim(
        "section2_1.ideal_sliding",
        "Once on the surface the trajectory remains on it and slides to the origin, y = y1 exp(-m t) (Figure 2.2)",
        thesis="ideal sliding along S = 0 to point 2 (the origin)",
        value={"max_abs_S_after_reach": ideal.after_reach_max_abs_S,
               "max_sliding_error": r.ideal_sliding_max_error, "final_norm": ideal.final_norm},
        measured=(f"max|S| after reaching {num(ideal.after_reach_max_abs_S)}; |y - y1 e^(-m t)| <= "
                  f"{num(r.ideal_sliding_max_error)}; |x({num(ideal.t[-1])} s)| = {num(ideal.final_norm)}"),
        holds=s_rel < IDEAL_S_REL and r.ideal_sliding_max_error < IDEAL_SLIDE_ERR and ideal.final_norm < IDEAL_FINAL,
        criterion=(f"max|S| after reaching < {num(IDEAL_S_REL)} |S(0)|, sliding error < {num(IDEAL_SLIDE_ERR)}, "
                   f"|x(end)| < {num(IDEAL_FINAL)} (h_ideal = {quantity(ideal.h, 's')})"),
        reason_if_differs="with this short period the motion after reaching is not ideal sliding",
    ))
    out.append(claim(
        "section2_1.chattering",
        "With a switch that acts only at samples the trajectory oscillates about S = 0 instead of sliding on it "
        "(Figure 2.3)",
        thesis="trajectories oscillate (chatter) about S = 0",
        value={"sign_changes_after_reach": chat.after_reach_sign_changes,
               "max_abs_S_after_reach": chat.after_reach_max_abs_S, "h": chat.h},
        measured=(f"S changes sign {chat.after_reach_sign_changes} times in "
                  f"{quantity(chat.t[-1] - chat.reach_time, 's')} after reaching; max|S| = "
                  f"{num(chat.after_reach_max_abs_S)} (h = {quantity(chat.h, 's')})"),
        holds=(chat.after_reach_sign_changes >= CHATTER_MIN_CHANGES
               and chat.after_reach_max_abs_S > CHATTER_AMPLITUDE_RATIO * ideal.after_reach_max_abs_S),
        criterion=(f"at least {CHATTER_MIN_CHANGES} sign changes of S after reaching, amplitude > "
                   f"{num(CHATTER_AMPLITUDE_RATIO)}x the ideal run's"),
        reason_if_differs="the sampled sgn law did not chatter",
    ))
    out.append(claim(
        "section2_1.boundary_layer",
        "Replacing sgn by sat(S/phi) (eq. 2.11, law 2.19) keeps the trajectory in the boundary layer without "
        "chattering (Figure 2.5)",
        thesis="trajectory enters |S| <= phi and stays; no chattering",
        value={"stayed_in_layer": bl.stayed_in_layer, "sign_changes_after_reach": bl.after_reach_sign_changes,
               "max_abs_S_after_reach": bl.after_reach_max_abs_S, "final_norm": bl.final_norm},
        measured=(f"stays in layer: {yesno(bl.stayed_in_layer)}; S changes sign {bl.after_reach_sign_changes} "
                  f"times; |x({num(bl.t[-1])} s)| = {num(bl.final_norm)}"),
        holds=bl.stayed_in_layer and bl.after_reach_sign_changes <= 1 and bl.final_norm < LAYER_FINAL,
        criterion=f"|S| <= phi at every sample after entering, at most 1 sign change of S, |x(end)| < {LAYER_FINAL}",
        reason_if_differs="the sat law left the layer or chattered at this period",
    ))
    return tuple(out)


# ----------------------------------------------------------------------------- figures
#: The ideal run has 6e4 samples; every 20th is plenty for a line drawing.
IDEAL_DRAW_EVERY = 20


def figures(r: Section21Result) -> tuple[ThesisFigure, ...]:
    """Figures 2.2, 2.3 and 2.5 as data.

    Parameters
    ----------
    r
        The runs.

    Returns
    -------
    tuple of ThesisFigure

    Examples
    --------
    >>> [f.number for f in figures(run_section_2_1(t_final=1.0, h_ideal=1e-3))]
    ['2.2', '2.3', '2.5']
    """
    ideal, chat, bl, m = r.ideal, r.chattering, r.boundary_layer, r.m
    start = {"y": r.x0[0], "ydot": r.x0[1], "text": "1"}
    f22 = FigureSpec((Panel("phase_plane", ({"y": ideal.x_fine[::IDEAL_DRAW_EVERY, 0],
                                              "ydot": ideal.x_fine[::IDEAL_DRAW_EVERY, 1],
                                              "label": f"u = -sgn(S), h = {quantity(ideal.h, 's')}"},),
                            {"m": m, "title": "Reaching and sliding motion in the phase plane",
                             "marks": [start, {"y": 0.0, "ydot": 0.0, "text": "2"},
                                       {"y": r.analytic_reach_state[0], "ydot": r.analytic_reach_state[1],
                                        "text": "reaching ends"}]}),), size=(6.5, 5.0))
    Sf = m * chat.x_fine[:, 0] + chat.x_fine[:, 1]
    f23 = FigureSpec((
        Panel("phase_plane", ({"y": chat.x_fine[:, 0], "ydot": chat.x_fine[:, 1],
                               "label": f"u = -sgn(S) sampled, h = {quantity(chat.h, 's')}"},),
              {"m": m, "marks": [start], "title": "Reaching and sliding with chattering"}),
        Panel("time", ({"t": chat.t_fine, "y": Sf, "label": "S(t) = m y + ydot"},),
              {"time_scale": 1.0, "xlabel": "Time (s)", "ylabel": "S",
               "title": "Sliding function: chattering about S = 0"}),
    ), grid=(1, 2), size=(10.5, 4.6))
    f25 = FigureSpec((
        Panel("phase_plane", ({"y": bl.x_fine[:, 0], "ydot": bl.x_fine[:, 1],
                               "label": f"u = -(GAx + K sat(S/phi))/GB, h = {quantity(bl.h, 's')}"},),
              {"m": m, "phi": bl.phi, "marks": [start], "title": "Sliding surface with boundary layer"}),
        Panel("sliding", ({"t": bl.t, "S": bl.S},),
              {"phi": bl.phi, "time_scale": 1.0, "xlabel": "Time (s)", "ylabel": "S",
               "title": "S(k) enters the layer and decays without chattering"}),
    ), grid=(1, 2), size=(10.5, 4.6))
    return (
        ThesisFigure("2.2", "Reaching and Sliding Motion in Phase Plane", f22,
                     f"Double integrator, S = {num(m)} y + ydot, u = -sgn(S) (eq. 2.3) sampled every "
                     f"{quantity(ideal.h, 's')} (the ideal limit); point 1 = x0, point 2 = origin."),
        ThesisFigure("2.3", "Reaching and Sliding Motion in Phase Plane with Chattering", f23,
                     f"The same law with the switch acting only every h = {quantity(chat.h, 's')}: chattering "
                     "about S = 0."),
        ThesisFigure("2.5", "Sliding Surface with Boundary Layer", f25,
                     f"Boundary-layer law eq. 2.19 (K = {num(bl.K)}, phi = {num(bl.phi)}), same period "
                     f"h = {quantity(bl.h, 's')}."),
    )


def build(progress: Progress | None = None) -> ExampleReport:
    """Run Section 2.1 with :data:`PARAMS` and return its report (nothing written).

    Parameters
    ----------
    progress
        Progress display (none by default).

    Returns
    -------
    ExampleReport

    Examples
    --------
    >>> rep = build()
    >>> rep.key, len(rep.claims), [f.number for f in rep.figures]
    ('section-2.1', 5, ['2.2', '2.3', '2.5'])
    """
    progress = progress or NullProgress()
    with progress.step(f"{KEY}: double-integrator runs (sgn, sampled sgn, sat)"):
        r = run_section_2_1(**PARAMS)
    results = {
        "parameters": PARAMS, "double_integrator": {"A": A_DI, "B": B_DI}, "laws_source": r.laws_source,
        "analytic_reach_time": r.analytic_reach_time, "analytic_reach_state": r.analytic_reach_state,
        "ideal_sliding_max_error": r.ideal_sliding_max_error, "ideal": r.ideal.to_dict(),
        "chattering": r.chattering.to_dict(), "boundary_layer": r.boundary_layer.to_dict(),
    }
    return ExampleReport(
        key=KEY, title=TITLE,
        summary=("Double integrator ydot' = u with S = m y + ydot; controls computed at samples and held, "
                 "plant integrated exactly. Laws: " + r.laws_source + "."),
        results=results, claims=claims(r), figures=figures(r), seeds={}, study=r)
