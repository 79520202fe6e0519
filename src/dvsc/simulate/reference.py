"""The numpy reference loop: the specification the compiled kernels are tested against.

Written from the block diagram (Figure 2.8, eqs. 2.28 and 2.33; the current
estimator of eqs. 3.22-3.23; and the extensions documented in :mod:`dvsc.simulate.closed_loop`) with the plain
formulas, independently of :mod:`dvsc.simulate.assemble`: the kernels run
the folded :class:`~dvsc.simulate.program.Program`, this loop the textbook
step. A multirate plant is advanced here by ``rate`` steps of its fast
model (not by the exact sub-sample formula the kernels use), so the two
also check each other.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..errors import SimulationError
from .assemble import LoopParts

__all__ = ["reference_loop", "ReferenceSignals"]


@dataclass
class ReferenceSignals:
    """Materialised inputs of one run: ``d`` (N,) or (N, rate), ``o``, ``v``, ``r`` (N,), ``x_d`` (N+1, n) or None."""

    d: np.ndarray
    o: np.ndarray
    v: np.ndarray
    r: np.ndarray
    x_d: np.ndarray | None


class _Block:
    """Step a fixed block: ``out = C w + D s``, ``w <- A w + B s``."""

    def __init__(self, blk):
        self.blk = blk
        self.w = np.zeros(blk.order) if blk is not None else None

    def __call__(self, s: float) -> float:
        if self.blk is None:
            return s
        b = self.blk
        out = float(b.C[0] @ self.w) + float(b.D[0, 0]) * s if b.order else float(b.D[0, 0]) * s
        if b.order:
            self.w = b.A @ self.w + b.B[:, 0] * s
        return out


def reference_loop(parts: LoopParts, sig: ReferenceSignals, x0: np.ndarray, c0: np.ndarray, flush: float):
    """Run the loop step by step; returns ``(series dict, X (N+1, n), C (N+1, nc))``.

    ``c0``: the observer's (DVSC) or the linear controller's initial state. A
    multirate plant (:meth:`~dvsc.simulate.Plant.multirate`) is advanced
    ``rate`` times per step by its fast model. The flush applies to the plant
    and controller states (the kernels also flush the blocks' and the reference
    model's states, not the noise filters'; below 1e-280 the difference is far
    below any tolerance).
    """
    P, ctl, obs, st = parts.plant, parts.controller, parts.observer, parts.structure
    N = sig.r.size
    n = P.n
    rate = P.rate if sig.d.ndim == 2 else 1
    names = ("y", "y_meas", "u", "u_c", "d", "d_hat", "s_hat", "s", "pes", "pes_true")
    out = {k: np.zeros(N) for k in names}
    X = np.zeros((N + 1, n))
    x = np.asarray(x0, float).copy()
    X[0] = x
    c = np.asarray(c0, float).copy()
    Cst = np.zeros((N + 1, c.size))
    Cst[0] = c
    sens, act = _Block(st.sensor_block), _Block(st.actuator_block)
    xd = sig.x_d
    dvsc = parts.dvsc
    if dvsc:
        nx = obs.n_x
        same = n == ctl.n
        Aoh = obs.A_obs
        cur = obs.form == "current"
    for k in range(N):
        y = float(P.C @ x)
        p = y + sig.o[k]
        m = p + sig.v[k]
        mf = sens(m)
        r = sig.r[k]
        if dvsc:
            ym = mf - r if st.kind == "error" else mf
            xe = c + obs.M * (ym - float(obs.C @ c)) if cur else c  # eq. 3.23: the current estimate
            xh = xe[:nx]
            s_hat = float(ctl.G @ (xd[k] - xh))
            q = s_hat * (1.0 / ctl.phi)
            if ctl.switching == "sgn":
                sw = 1.0 if q > 0 else (-1.0 if q < 0 else 0.0)
            else:
                sw = 1.0 if q > 1.0 else (-1.0 if q < -1.0 else q)
            uc = (float(ctl.G_IA @ xh) + float(ctl.G @ (xd[k + 1] - xd[k])) + ctl.K * sw) * (1.0 / ctl.GB)
            dh = float(obs.d_row @ xe)
            ul = uc - dh if st.feedforward else uc
            out["d_hat"][k], out["s_hat"][k] = dh, s_hat
            out["s"][k] = float(ctl.G @ (xd[k] - x)) if same else np.nan
        else:
            ym = mf
            e = r - mf
            if ctl.order:
                ul = float(ctl.C[0] @ c) + float(ctl.D[0, 0]) * e
            else:
                ul = float(ctl.D[0, 0]) * e
            uc = ul
        u = act(ul)
        dk = sig.d[k]
        out["y"][k], out["y_meas"][k], out["u"][k], out["u_c"][k] = y, ym, u, uc
        out["d"][k] = dk[0] if rate > 1 else dk
        out["pes"][k], out["pes_true"][k] = r - m, r - p
        if P.A_fast is not None:
            Af, Bf = P.A_fast, P.B_sub[-1]
            for j in range(P.rate):
                x = Af @ x + Bf * (u + (dk[j] if rate > 1 else dk))
        elif rate > 1:
            x = P.A @ x + P.B * u + dk @ P.B_sub
        else:
            x = P.A @ x + P.B * (u + dk)
        if dvsc:
            u_obs = u if st.observer_input == "applied" else ul
            c = obs.A @ xe + obs.B * u_obs if cur else Aoh @ c + obs.B * u_obs + obs.H * ym  # eq. 3.22 / 2.28
        elif ctl.order:
            c = ctl.A @ c + ctl.B[:, 0] * e
        if flush > 0:
            x[np.abs(x) < flush] = 0.0
            c[np.abs(c) < flush] = 0.0
        if not (np.all(np.isfinite(x)) and np.all(np.isfinite(c))):
            raise SimulationError(f"non-finite state in trajectory 0 at step {k + 1} (t = {k + 1} samples)")
        X[k + 1], Cst[k + 1] = x, c
    return out, X, Cst
