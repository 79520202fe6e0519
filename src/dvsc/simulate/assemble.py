"""Turn a loop (plant, controller, blocks, signals) into a :class:`~dvsc.simulate.program.Program`.

The step, in the order every implementation shares (see also the signal
conventions of :mod:`dvsc.simulate.closed_loop`)::

    y   = C x                     plant output            p = y + o      position (o: output disturbance)
    m   = p + v                   measured (v: sensor)    mf = sensor_block(m)
    DVSC: y_meas = mf (tracking) or mf - r (error loop); x_hat = xi[:n_x]
          S_hat = G (x_d - x_hat); sw = sat(S_hat / phi) or sgn
          u_c = (G (I - A) x_hat + G (x_d(k+1) - x_d(k)) + K sw) / GB     (eq. 2.33)
          u_law = u_c - d_hat (feedforward) or u_c;  d_hat = d_row xi
    linear: e = r - mf; u_law = Ck z + Dk e
    u   = actuator_block(u_law)   applied plant input
    x(k+1) = A x + B (u + d)      or, with rate N sub-samples: A x + B u + sum_j B_j d_j
    xi(k+1) = (Ao - Ho Co) xi + Bo u_obs + Ho y_meas                      (eq. 2.28)
    current form (eqs. 3.22-3.23): x_est = xi + Mo (y_meas - Co xi) replaces xi in x_hat, d_hat,
          and xi(k+1) = Ao x_est + Bo u_obs  (rows over xi and the innovation, computed first)
    x_d(k+1) = A_ref x_d + B_ref r
    pes = r - m,  pes_true = r - p,  s = G (x_d - x)
"""

from __future__ import annotations

from typing import Any

import numpy as np

from ..errors import DimensionError, InputError
from .config import LoopStructure
from .inputs import Channel
from .loop import DvscController, LinearController, LtiBlock, Observer, Plant
from .program import NL_SAT, NL_SGN, Builder, Program, scaled, term

__all__ = ["assemble", "fused_terms", "LoopParts"]


class LoopParts:
    """What a run needs to know about its loop, checked for consistent sizes."""

    def __init__(self, plant: Plant, controller: Any, observer: Observer | None, structure: LoopStructure):
        if isinstance(controller, DvscController):
            if not isinstance(observer, Observer):
                raise InputError(f"observer must be a dvsc.simulate.Observer; got {type(observer).__name__}")
            if observer.n_x != controller.n:
                raise DimensionError(f"observer estimates {observer.n_x} plant states (n_x) but the controller "
                                     f"model has {controller.n} states")
        elif isinstance(controller, LinearController):
            if observer is not None:
                raise InputError("a LinearController takes no observer (pass observer=None)")
        else:
            raise InputError("controller must be a dvsc.simulate.DvscController or LinearController; "
                             f"got {type(controller).__name__}")
        self.plant, self.controller, self.observer, self.structure = plant, controller, observer, structure
        self.dvsc = isinstance(controller, DvscController)


def _block_states(b: Builder, name: str, blk: LtiBlock | None) -> None:
    if blk is not None and blk.order:
        b.state(name, blk.order)


def _block_out(b: Builder, name: str, blk: LtiBlock, inp: dict) -> dict:
    row = b.states_row(name, blk.C[0]) if blk.order else {}
    return _add(row, scaled(inp, float(blk.D[0, 0])))


def _block_next(b: Builder, name: str, blk: LtiBlock, inp: dict) -> list[dict]:
    return [_add(b.states_row(name, blk.A[i]), scaled(inp, float(blk.B[i, 0]))) for i in range(blk.order)]


def _add(*rows: dict) -> dict:
    out: dict = {}
    for r in rows:
        for c, v in r.items():
            out[c] = out.get(c, 0.0) + v
    return out


def _channel_states(b: Builder, tag: str, ch: Channel, width: int) -> None:
    for q, f in enumerate(ch.fused):
        if f.nf:
            b.state(f"f_{tag}{q}", f.nf)
    if ch.shared is not None:
        for j in range(width):
            b.shared(f"{tag}[{j}]")
    if ch.lanes is not None:
        for j in range(width):
            b.lane(f"{tag}[{j}]")


def _channel_row(b: Builder, tag: str, ch: Channel, j: int, term_index: dict) -> dict:
    """Sub-sample ``j`` of the signal: materialised columns plus the in-kernel noise outputs."""
    row: dict = {}
    if ch.shared is not None:
        row = _add(row, term(b.col("is", f"{tag}[{j}]")))
    if ch.lanes is not None:
        row = _add(row, term(b.col("il", f"{tag}[{j}]")))
    for q, f in enumerate(ch.fused):
        nm = f"f_{tag}{q}"
        if f.nf:
            row = _add(row, b.states_row(nm, f.Cd))
        w = term_index[(tag, q)]
        row = _add(row, {b.col("w", w, i): float(f.Dw[i]) for i in range(f.nw) if f.Dw[i] != 0})
    return row


def fused_terms(d: Channel, o: Channel, v: Channel) -> list:
    """The in-kernel noise terms in kernel order (key ``q`` of the kernels is entry ``q``)."""
    return list(d.fused) + list(o.fused) + list(v.fused)


def assemble(parts: LoopParts, d: Channel, o: Channel, v: Channel, r_plan: tuple[str, Any], *,
             xd_given: bool, rate: int) -> Program:
    """The :class:`Program` of a loop (see the module docstring).

    ``d``, ``o``, ``v``: the input disturbance (``rate`` columns), output
    disturbance and sensor noise; ``r_plan``: from
    :func:`~dvsc.simulate.inputs.plan_setpoint`; ``xd_given``: ``x_d`` is an
    input (two shared rows ``x_d(k)``, ``x_d(k+1)``).
    """
    return _Assembly(parts, d, o, v, r_plan, xd_given, rate).build()


class _Assembly:
    """The stages of :func:`assemble`: declare, output side, controller, plant input, state rows."""

    def __init__(self, parts: LoopParts, d: Channel, o: Channel, v: Channel, r_plan, xd_given: bool, rate: int):
        self.parts, self.d, self.o, self.v, self.r_plan, self.xd_given, self.rate = parts, d, o, v, r_plan, xd_given, rate
        self.P, self.ctl, self.obs, self.st = parts.plant, parts.controller, parts.observer, parts.structure
        self.dvsc = parts.dvsc
        self.current = self.dvsc and self.obs.form == "current"  # the program's rows (hence its kernel) differ
        self.generator = self.dvsc and self.st.kind == "tracking" and self.st.reference is not None and not xd_given
        self.nm = self.ctl.n if self.dvsc else 0
        self.true_s = self.dvsc and self.P.n == self.nm
        self.b = Builder(self.P.n)
        self.term_index: dict = {}

    def S(self, name: str) -> int:
        return self.b.col("s", name)

    def build(self) -> Program:
        self.declare()
        self.output_side()
        if self.dvsc:
            self.dvsc_law()
        else:
            self.linear_law()
        pin, PB = self.plant_input()
        self.records()
        self.state_rows()
        rec = {"y": "y", "y_meas": "y_meas", "u": "u", "u_c": "u_c" if self.dvsc else "u_law",
               "d": "d" if self.rate == 1 else "d0", "pes": "pes", "pes_true": "pes_true"}
        if self.dvsc:
            rec.update(d_hat="d_hat", s_hat="s_hat")
            if self.true_s:
                rec["s"] = "s"
        summary = {"e": "e", "u": "u", "sh": "s_hat" if self.dvsc else None, "pes": "pes"}
        return self.b.build(Ap=self.P.A, PB=PB, pin=pin, record=rec, summary=summary)

    def declare(self) -> None:
        """Phase 1: states, inputs, normals."""
        b, st = self.b, self.st
        if self.dvsc:
            b.state("xi", self.obs.m)
            if self.generator:
                b.state("xd", self.nm)
        elif self.ctl.order:
            b.state("xk", self.ctl.order)
        _block_states(b, "zs", st.sensor_block)
        _block_states(b, "za", st.actuator_block)
        for tag, ch, width in (("d", self.d, self.rate), ("o", self.o, 1), ("v", self.v, 1)):
            _channel_states(b, tag, ch, width)
        key = 0  # in-kernel terms in the order of fused_terms(d, o, v): their stream keys are passed so
        for tag, ch in (("d", self.d), ("o", self.o), ("v", self.v)):
            for q, f in enumerate(ch.fused):
                self.term_index[(tag, q)] = f"w_{tag}{q}"
                b.normals(f"w_{tag}{q}", f.nw, key, f.off)
                key += 1
        if self.xd_given:
            for j in range(self.nm):
                b.shared(f"xd[{j}]")
            for j in range(self.nm):
                b.shared(f"xdn[{j}]")
        rk = self.r_plan[0]
        if rk == "shared":
            b.shared("r")
        elif rk == "lanes":
            b.lane("r")
        elif rk == "lane_const":
            b.lane_const("r")
        b.freeze()

    def output_side(self) -> None:
        """Plant outputs, set point, output disturbance, sensor noise, the measurement and its block."""
        b, S, st = self.b, self.S, self.st
        b.plant_output("y", self.P.C)
        if self.true_s:
            b.plant_output("gx", self.ctl.G)
        rk, rv = self.r_plan
        if rk == "zero":
            b.scalar("r", {})
        elif rk == "const":
            b.scalar("r", term(b.col("one"), rv))
        else:
            b.scalar("r", term(b.col({"shared": "is", "lanes": "il", "lane_const": "lc"}[rk], "r")))
        b.scalar("o", _channel_row(b, "o", self.o, 0, self.term_index))
        b.scalar("v", _channel_row(b, "v", self.v, 0, self.term_index))
        b.scalar("p", term(S("y")), term(S("o")))
        b.scalar("m", term(S("p")), term(S("v")))
        if st.sensor_block is not None:
            b.scalar("mf", _block_out(b, "zs", st.sensor_block, term(S("m"))))
        else:
            b.scalar("mf", term(S("m")))

    def _gxd(self) -> dict:
        """``G x_d(k)`` as a row: the generator's states, the given ``x_d`` input, or nothing."""
        b, G = self.b, self.ctl.G
        if self.generator:
            return b.states_row("xd", G)
        if self.xd_given:
            return {b.col("is", f"xd[{j}]"): float(G[j]) for j in range(self.nm) if G[j] != 0}
        return {}

    def est(self, coef: np.ndarray) -> dict:
        """``coef @ x_est`` as a row: ``coef @ xi`` (prediction), ``coef @ xi + (coef @ M) innov`` (current)."""
        row = self.b.states_row("xi", coef)
        if not self.current:
            return row
        return _add(row, term(self.S("innov"), float(coef @ self.obs.M)))

    def dvsc_law(self) -> None:
        """Eq. (2.33) with the observer's estimate (eq. 2.28, or eq. 3.23) and the feedforward of d_hat."""
        b, S, st, ctl, obs, nm = self.b, self.S, self.st, self.ctl, self.obs, self.nm
        G, phi, GB = ctl.G, ctl.phi, ctl.GB

        def xh(coef):
            return self.est(np.concatenate([coef, np.zeros(obs.m - nm)]))

        if st.kind == "error":
            b.scalar("y_meas", term(S("mf")), term(S("r"), -1.0))
        else:
            b.scalar("y_meas", term(S("mf")))
        if self.current:  # the current estimate needs the innovation before the law
            b.scalar("innov", term(S("y_meas")), b.states_row("xi", -obs.C))
        Gxd = self._gxd()
        b.scalar("s_hat", Gxd, xh(-G))
        b.scalar("q", scaled(Gxd, 1.0 / phi), xh(-G / phi))
        b.switch("sw", "q", NL_SGN if ctl.switching == "sgn" else NL_SAT)
        if self.generator:
            A_ref, B_ref = st.reference.A_ref, st.reference.B_ref
            a2 = _add(b.states_row("xd", (G @ A_ref - G) / GB), term(S("r"), float(G @ B_ref) / GB))
        elif self.xd_given:
            a2 = _add({b.col("is", f"xdn[{j}]"): float(G[j]) / GB for j in range(nm) if G[j] != 0},
                      {b.col("is", f"xd[{j}]"): -float(G[j]) / GB for j in range(nm) if G[j] != 0})
        else:
            a2 = {}
        b.scalar("u_c", xh(ctl.G_IA / GB), a2, term(S("sw"), ctl.K / GB))
        b.scalar("d_hat", self.est(obs.d_row))
        ff = self.est(-obs.d_row) if st.feedforward else {}
        b.scalar("u_law", term(S("u_c")), ff)

    def linear_law(self) -> None:
        """``e = r - m_f``, ``u_law = Ck z + Dk e``."""
        b, S, ctl = self.b, self.S, self.ctl
        b.scalar("y_meas", term(S("mf")))
        b.scalar("e_c", term(S("r")), term(S("mf"), -1.0))
        lin = _block_out(b, "xk", ctl, term(S("e_c"))) if ctl.order else scaled(term(S("e_c")), float(ctl.D[0, 0]))
        b.scalar("u_law", lin)

    def plant_input(self) -> tuple[tuple, np.ndarray]:
        """``u = actuator_block(u_law)`` and the plant's input scalars with their B vectors."""
        b, S, st, P, rate = self.b, self.S, self.st, self.P, self.rate
        if st.actuator_block is not None:
            b.scalar("u", _block_out(b, "za", st.actuator_block, term(S("u_law"))))
        else:
            b.scalar("u", term(S("u_law")))
        for j in range(rate):
            b.scalar(f"d{j}" if rate > 1 else "d", _channel_row(b, "d", self.d, j, self.term_index))
        if rate == 1:
            b.scalar("ud", term(S("u")), term(S("d")))
            return ("ud",), P.B[None, :]
        if self.d.empty:
            return ("u",), P.B[None, :]
        return ("u",) + tuple(f"d{j}" for j in range(rate)), np.vstack([P.B[None, :], P.B_sub])

    def records(self) -> None:
        """True S, the innovation, PES and the error."""
        b, S = self.b, self.S
        if self.true_s:
            b.scalar("s", self._gxd(), term(S("gx"), -1.0))
        if self.dvsc and not self.current:
            b.scalar("innov", term(S("y_meas")), b.states_row("xi", -self.obs.C))
        b.scalar("pes", term(S("r")), term(S("m"), -1.0))
        b.scalar("pes_true", term(S("r")), term(S("p"), -1.0))
        b.scalar("e", term(S("y")), term(S("r"), -1.0))

    def state_rows(self) -> None:
        """Next states of the observer / controller, reference model, blocks and noise filters."""
        b, S, st, obs = self.b, self.S, self.st, self.obs
        if self.dvsc:
            # innovation form, xi(k+1) = A xi + B u + H (y_meas - C xi): the same as (A - H C) xi + B u + H y_meas
            # (eq. 2.28) without the dense H C, which costs a sparse modal model most of its terms
            u_obs = S("u") if st.observer_input == "applied" else S("u_law")
            if self.current:  # xi(k+1) = A x_est + B u_obs (eq. 3.22)
                b.state_rows("xi", [_add(self.est(obs.A[i]), term(u_obs, obs.B[i])) for i in range(obs.m)])
            else:
                b.state_rows("xi", [_add(b.states_row("xi", obs.A[i]), term(u_obs, obs.B[i]),
                                         term(S("innov"), obs.H[i])) for i in range(obs.m)])
            if self.generator:
                A_ref, B_ref = st.reference.A_ref, st.reference.B_ref
                b.state_rows("xd", [_add(b.states_row("xd", A_ref[i]), term(S("r"), B_ref[i]))
                                    for i in range(self.nm)])
        elif self.ctl.order:
            b.state_rows("xk", _block_next(b, "xk", self.ctl, term(S("e_c"))))
        if st.sensor_block is not None and st.sensor_block.order:
            b.state_rows("zs", _block_next(b, "zs", st.sensor_block, term(S("m"))))
        if st.actuator_block is not None and st.actuator_block.order:
            b.state_rows("za", _block_next(b, "za", st.actuator_block, term(S("u_law"))))
        for tag, ch in (("d", self.d), ("o", self.o), ("v", self.v)):
            for q, f in enumerate(ch.fused):
                if not f.nf:
                    continue
                name = f"f_{tag}{q}"
                w = self.term_index[(tag, q)]
                b.state_rows(name, [_add(b.states_row(name, f.Ad[i]),
                                         {b.col("w", w, j): float(f.Bw[i, j]) for j in range(f.nw) if f.Bw[i, j] != 0})
                                    for i in range(f.nf)])
