"""Section 2.1: sliding mode on the double integrator (Figures 2.2, 2.3, 2.5).

The thesis draws these figures by hand; here they are computed. The plant
is the double integrator ``ydot' = u`` (eq. 2.1, state ``x = [y, ydot]``,
eq. 2.12) with the sliding function ``S = m y + ydot`` (``G = [m, 1]``).
The control is computed from the state at sample instants ``k h`` and held
for one period, and the plant is integrated exactly over each period (the
zero-order-hold solution of the double integrator, no ODE solver), so the
only approximation is the one a digital controller makes: a switch that can
act only at samples, i.e. with a delay of up to ``h``.

Three runs from the same initial condition ``x0`` (point 1 of Figure 2.2):

* ``ideal`` (Figure 2.2): the sgn law ``u = -sgn(S)`` (eq. 2.3) with a very
  short period ``h_ideal``. Chattering is then of size ``O(h_ideal)``,
  invisible at the figure's scale: the reaching phase (parabolic arcs),
  reaching in finite time, and sliding along ``S = 0`` to the origin (point 2),
  ``y(t) = y1 exp(-m (t - t1))``. The reaching time is also computed in closed
  form for comparison.
* ``chattering`` (Figure 2.3): the same law with a coarse period ``h``; the
  switch acts late, so the trajectory zig-zags about ``S = 0``.
* ``boundary_layer`` (Figure 2.5): the boundary-layer law of eq. 2.19,
  ``u = -(1/GB)(G A x + K sat(S/phi))`` (regulation, ``x_d = 0``), at the
  same coarse period: inside ``|S| <= phi`` the switch is replaced by a linear
  law, ``S`` decays without changing sign and the chattering is gone.

The control laws are H3's :func:`dvsc.design.vsc_law_sgn` and
:func:`dvsc.design.vsc_law_sat` when they are importable; see
:func:`_laws`.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

__all__ = ["PhasePlaneRun", "Section21Result", "run_section_2_1", "DOUBLE_INTEGRATOR"]

#: The double integrator of eq. 2.12-2.13: A, B, C.
DOUBLE_INTEGRATOR = (
    np.array([[0.0, 1.0], [0.0, 0.0]]),
    np.array([[0.0], [1.0]]),
    np.array([[1.0, 0.0]]),
)


@dataclass(frozen=True)
class PhasePlaneRun:
    """One sampled run of the double integrator under a switching law.

    Attributes
    ----------
    name, law
        Run name and the law used (``"sgn"`` eq. 2.3, ``"sat"`` eq. 2.19).
    h
        Control period (s); the plant is integrated exactly between samples.
    t, x, u, S
        Sample times, states ``[y, ydot]`` (N x 2), controls (held over
        ``[t_k, t_k + h)``) and sliding function at the samples.
    t_fine, x_fine
        The exact trajectory between samples (``substeps`` points per period),
        for drawing.
    phi
        Boundary-layer width (``None`` for the sgn law).
    """

    name: str
    law: str
    h: float
    m: float
    t: np.ndarray
    x: np.ndarray
    u: np.ndarray
    S: np.ndarray
    t_fine: np.ndarray
    x_fine: np.ndarray
    phi: float | None = None
    K: float | None = None

    # -- metrics ---------------------------------------------------------
    @property
    def reach_index(self) -> int:
        """First sample at which S has reached the surface: changed sign (sgn)
        or entered the boundary layer (sat). -1 if never."""
        S = self.S
        if self.phi is None:
            s0 = np.sign(S[0])
            hit = np.nonzero(np.sign(S) != s0)[0]
        else:
            hit = np.nonzero(np.abs(S) <= self.phi)[0]
        return int(hit[0]) if hit.size else -1

    @property
    def reach_time(self) -> float:
        i = self.reach_index
        return float(self.t[i]) if i >= 0 else math.inf

    @property
    def after_reach_max_abs_S(self) -> float:
        """max |S| over the samples after the surface (layer) was reached."""
        i = self.reach_index
        return float(np.max(np.abs(self.S[i:]))) if i >= 0 else math.inf

    @property
    def after_reach_sign_changes(self) -> int:
        """Number of sign changes of S after reaching (chattering count)."""
        i = self.reach_index
        if i < 0:
            return 0
        s = np.sign(self.S[i:])
        s = s[s != 0]
        return int(np.count_nonzero(s[1:] != s[:-1]))

    @property
    def control_switches(self) -> int:
        """Number of sign changes of u after reaching."""
        i = self.reach_index
        if i < 0:
            return 0
        s = np.sign(self.u[i:])
        s = s[s != 0]
        return int(np.count_nonzero(s[1:] != s[:-1]))

    @property
    def reaching_condition_held(self) -> bool:
        """S * dS/dt < 0 (eq. 2.7) at every sample of the reaching phase,
        with dS/dt = m ydot + u evaluated just after each sample."""
        i = self.reach_index
        end = i if i >= 0 else len(self.S)
        Sdot = self.m * self.x[:end, 1] + self.u[:end]
        return bool(np.all(self.S[:end] * Sdot < 0))

    @property
    def stayed_in_layer(self) -> bool:
        """(sat law) |S| <= phi at every sample after first entering the layer."""
        if self.phi is None:
            return False
        i = self.reach_index
        return bool(i >= 0 and np.all(np.abs(self.S[i:]) <= self.phi * (1 + 1e-12)))

    @property
    def final_norm(self) -> float:
        return float(np.linalg.norm(self.x[-1]))

    def to_dict(self) -> dict:
        return {
            "name": self.name,
            "law": self.law,
            "h": self.h,
            "m": self.m,
            "phi": self.phi,
            "K": self.K,
            "n_samples": int(self.t.size),
            "reach_time": self.reach_time,
            "after_reach_max_abs_S": self.after_reach_max_abs_S,
            "after_reach_sign_changes": self.after_reach_sign_changes,
            "control_switches_after_reach": self.control_switches,
            "reaching_condition_held": self.reaching_condition_held,
            "stayed_in_layer": self.stayed_in_layer,
            "final_state": self.x[-1],
            "final_norm": self.final_norm,
        }

    def plot(self, ax=None):
        from ..report.plots import phase_plane_plot

        return phase_plane_plot(
            [{"y": self.x_fine[:, 0], "ydot": self.x_fine[:, 1], "label": f"{self.law} law, h = {self.h:g} s"}],
            m=self.m, phi=self.phi, ax=ax,
        )


@dataclass(frozen=True)
class Section21Result:
    """The three double-integrator runs of Section 2.1 and the closed-form
    reaching point of the ideal case."""

    m: float
    x0: np.ndarray
    ideal: PhasePlaneRun
    chattering: PhasePlaneRun
    boundary_layer: PhasePlaneRun
    analytic_reach_time: float
    analytic_reach_state: np.ndarray
    ideal_sliding_max_error: float  # max |y - y1 exp(-m (t - t1))| after reaching, ideal run
    laws_source: str

    def to_dict(self) -> dict:
        return {
            "m": self.m,
            "x0": self.x0,
            "analytic_reach_time": self.analytic_reach_time,
            "analytic_reach_state": self.analytic_reach_state,
            "ideal_sliding_max_error": self.ideal_sliding_max_error,
            "laws_source": self.laws_source,
            "ideal": self.ideal.to_dict(),
            "chattering": self.chattering.to_dict(),
            "boundary_layer": self.boundary_layer.to_dict(),
        }


def _laws() -> tuple[Callable, Callable, str]:
    """The continuous laws, as functions of the state x = [y, ydot].

    Uses H3's ``dvsc.design.vsc_law_sgn`` (eq. 2.3) and ``vsc_law_sat``
    (eq. 2.19) when present. Until they exist this module falls back on a
    private two-line evaluation of the same equations (documented in the
    report as ``laws_source``).
    """
    A, B, _ = DOUBLE_INTEGRATOR
    try:
        from ..design import vsc_law_sat, vsc_law_sgn  # type: ignore[attr-defined]
    except ImportError:
        try:
            from ..design.control_law import vsc_law_sat, vsc_law_sgn
        except ImportError:
            vsc_law_sgn = vsc_law_sat = None
    if vsc_law_sgn is not None and vsc_law_sat is not None:

        def sgn_law(x, m):  # eq. 2.3 through H3's implementation
            return float(vsc_law_sgn(x, np.array([m, 1.0])))

        def sat_law(x, m, K, phi):  # eq. 2.19, regulation (x_d = 0, u_d = 0)
            return float(vsc_law_sat(x, A=A, B=B, G=np.array([m, 1.0]), K=K, phi=phi))

        return sgn_law, sat_law, "dvsc.design.vsc_law_sgn (eq. 2.3) and vsc_law_sat (eq. 2.19)"

    def sgn_law(x, m):  # eq. 2.3: u = -sgn(m y + ydot)
        return -float(np.sign(m * x[0] + x[1]))

    def sat_law(x, m, K, phi):  # eq. 2.19 with x_d = 0, u_d = 0
        G = np.array([m, 1.0])
        S = G @ x
        return -float((G @ A @ x + K * np.clip(S / phi, -1.0, 1.0)) / (G @ B[:, 0]))

    return sgn_law, sat_law, "private fallback (dvsc.design continuous laws not importable)"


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
    # exact intersample points for drawing
    tau = np.arange(substeps) / substeps * h
    yk, vk, uk = x[:-1, 0:1], x[:-1, 1:2], u[:-1, None]
    yf = yk + vk * tau + 0.5 * uk * tau**2
    vf = vk + uk * tau
    x_fine = np.concatenate([np.stack([yf.ravel(), vf.ravel()], axis=1), x[-1:]], axis=0)
    t_fine = np.concatenate([(np.arange(n)[:, None] * h + tau).ravel(), [n * h]])
    return x, u, x_fine, t_fine


def _analytic_reach(x0: np.ndarray, m: float) -> tuple[float, np.ndarray]:
    """Closed-form reaching time and point under u = -sgn(S0) (constant)."""
    y0, v0 = float(x0[0]), float(x0[1])
    S0 = m * y0 + v0
    if S0 == 0:
        return 0.0, np.array([y0, v0])
    uc = -math.copysign(1.0, S0)
    # S(t) = m (y0 + v0 t + uc t^2/2) + v0 + uc t = S0 + (m v0 + uc) t + (m uc / 2) t^2
    a, b, c = m * uc / 2.0, m * v0 + uc, S0
    roots = np.roots([a, b, c])
    roots = np.sort(roots[np.isreal(roots)].real)
    tr = float(roots[roots > 0][0])
    return tr, np.array([y0 + v0 * tr + 0.5 * uc * tr * tr, v0 + uc * tr])


def run_section_2_1(
    *,
    m: float = 1.0,
    x0: tuple[float, float] = (1.0, 0.0),
    h: float = 0.1,
    h_ideal: float = 1e-4,
    phi: float = 0.2,
    K: float = 1.0,
    t_final: float = 6.0,
) -> Section21Result:
    """Compute Figures 2.2, 2.3 and 2.5 on the double integrator.

    Parameters
    ----------
    m
        Sliding-line slope, S = m y + ydot (eq. 2.2); sliding needs m |ydot| < 1
        for |u| <= 1 (eq. 2.7).
    x0
        Initial state [y, ydot] (point 1 of Figure 2.2).
    h, h_ideal
        Control periods of the chattering / boundary-layer runs and of the
        "ideal" run.
    phi, K
        Boundary-layer width and sliding gain of the eq. 2.19 law.
    t_final
        Simulated time (s).
    """
    if not (m > 0 and h > 0 and h_ideal > 0 and phi > 0 and K > 0 and t_final > 0):
        from ..errors import InputError

        raise InputError(
            f"m, h, h_ideal, phi, K and t_final must all be positive; got m={m}, h={h}, "
            f"h_ideal={h_ideal}, phi={phi}, K={K}, t_final={t_final}"
        )
    x0a = np.asarray(x0, dtype=float)
    sgn_law, sat_law, source = _laws()

    def run(name, law_name, law, hh, substeps, phi_=None, K_=None):
        n = int(round(t_final / hh))
        x, u, xf, tf = _simulate(law, x0a, hh, n, substeps)
        t = np.arange(n + 1) * hh
        S = m * x[:, 0] + x[:, 1]
        return PhasePlaneRun(name=name, law=law_name, h=hh, m=m, t=t, x=x, u=u, S=S,
                             t_fine=tf, x_fine=xf, phi=phi_, K=K_)

    ideal = run("ideal", "sgn", lambda x: sgn_law(x, m), h_ideal, 1)
    chat = run("chattering", "sgn", lambda x: sgn_law(x, m), h, 20)
    bl = run("boundary_layer", "sat", lambda x: sat_law(x, m, K, phi), h, 20, phi_=phi, K_=K)

    tr, xr = _analytic_reach(x0a, m)
    i = ideal.reach_index
    t_after = ideal.t[i:]
    y1 = ideal.x[i, 0]
    ideal_err = float(np.max(np.abs(ideal.x[i:, 0] - y1 * np.exp(-m * (t_after - t_after[0])))))
    return Section21Result(
        m=m, x0=x0a, ideal=ideal, chattering=chat, boundary_layer=bl,
        analytic_reach_time=tr, analytic_reach_state=xr,
        ideal_sliding_max_error=ideal_err, laws_source=source,
    )
