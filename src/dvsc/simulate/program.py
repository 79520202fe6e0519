"""The loop as a straight-line program of dot products: what every compiled kernel executes.

Whatever the controller (DVSC with any observer, a linear controller),
fixed blocks and disturbances, one closed-loop step is linear except for one
scalar nonlinearity (``sat`` / ``sgn``). The engine therefore runs a
:class:`Program`: per step, with ``x`` the plant state and ``c`` all other
states (observer, reference model, blocks, noise filters), and the column
vector ``V = [c, inputs shared, inputs per trajectory, per-trajectory
constants, unit normals w(k), 1, s_0, s_1, ...]``::

    s_i = PC[i] x                        i < npx   (plant outputs: y = C x, G x)
    s_i = R[i] V                         (uses only s_j, j < i)
    s_isw = sat(s_iq) or sgn(s_iq)       (the DVSC switching function)
    c(k+1) = Ac V
    x(k+1) = Ap x + sum_p PB[p] s_pin[p]  (plant input(s): u + d, or u and held sub-samples)

Recorded series are scalars (``y``, ``u``, ``s_hat``, ``pes`` ...), chosen at
run time. The structure (sizes, which entries are exactly zero) decides the
compiled code; values are passed at run time, so a new design with the same
structure reuses the kernel. See :mod:`dvsc.simulate.assemble` for how a loop
becomes a program and :mod:`dvsc.simulate.closed_loop` for the conventions.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

__all__ = ["Program", "Builder", "NL_NONE", "NL_SAT", "NL_SGN"]

NL_NONE, NL_SAT, NL_SGN = 0, 1, 2


@dataclass(frozen=True, eq=False)
class Program:
    """A closed-loop step as dot products (see the module docstring); all arrays float64.

    ``PC``, ``Ap``, ``PB`` hold trajectory 0's plant (batches with several
    plants pass the others beside it); ``names`` are the scalars in
    evaluation order, the first ``npx`` of them plant outputs.
    """

    n: int
    nc: int
    nis: int
    nil: int
    nlc: int
    nw: int
    names: tuple
    npx: int
    R: np.ndarray
    Ac: np.ndarray
    PC: np.ndarray
    Ap: np.ndarray
    PB: np.ndarray
    pin: tuple
    iq: int
    isw: int
    nl: int
    states: dict  # name -> slice of c
    draws: tuple  # per normal: (term, multiplier, offset): counter = k * multiplier + offset
    shared_inputs: tuple
    lane_inputs: tuple
    lane_consts: tuple
    record: dict  # series name -> scalar index
    summary: dict = field(default_factory=dict)  # "e", "u", "sh", "pes" -> scalar index (-1: none)

    @property
    def nsc(self) -> int:
        return len(self.names)

    @property
    def guarded(self) -> tuple:
        """Indices into ``z = [x; c]`` that are flushed and checked for non-finite values: all but the
        in-kernel noise filters' states (always driven by noise, so never subnormal; a filter that
        diverged shows in the plant state it drives)."""
        free = set()
        for name, sl in self.states.items():
            if name.startswith("f_"):
                free.update(range(self.n + sl.start, self.n + sl.stop))
        return tuple(i for i in range(self.n + self.nc) if i not in free)

    @property
    def o_is(self) -> int:
        return self.nc

    @property
    def o_il(self) -> int:
        return self.nc + self.nis

    @property
    def o_lc(self) -> int:
        return self.o_il + self.nil

    @property
    def o_w(self) -> int:
        return self.o_lc + self.nlc

    @property
    def o_one(self) -> int:
        return self.o_w + self.nw

    @property
    def o_sc(self) -> int:
        return self.o_one + 1

    @property
    def ncols(self) -> int:
        return self.o_sc + self.nsc

    def index(self, name: str) -> int:
        """Position of scalar ``name``."""
        return self.names.index(name)

    def terms(self) -> int:
        """Number of nonzero multiply-adds per step (the size of the unrolled code)."""
        return int(np.count_nonzero(self.R) + np.count_nonzero(self.Ac) + np.count_nonzero(self.PC)
                   + np.count_nonzero(self.Ap) + np.count_nonzero(self.PB))


class Builder:
    """Collects states, inputs and scalar rows, then makes a :class:`Program`.

    Phase 1 declares states, inputs and normals (:meth:`state`, :meth:`shared`,
    :meth:`lane`, :meth:`lane_const`, :meth:`normals`); :meth:`freeze` fixes
    the column layout; phase 2 adds scalars in evaluation order and the state
    rows. Rows are ``{column: coefficient}`` dicts; :meth:`col` names columns.
    """

    def __init__(self, n: int):
        self.n = n
        self._states: list[tuple[str, int]] = []
        self._is: list[str] = []
        self._il: list[str] = []
        self._lc: list[str] = []
        self._draws: list[tuple[int, int, int]] = []
        self._w_names: list[str] = []
        self._frozen = False
        self._names: list[str] = []
        self._rows: list[dict] = []
        self._prows: list[np.ndarray] = []
        self._srows: dict[str, list] = {}
        self.iq = self.isw = -1
        self.nl = NL_NONE

    # ---------------------------------------------------------------- phase 1
    def state(self, name: str, size: int) -> None:
        assert not self._frozen
        self._states.append((name, int(size)))

    def shared(self, name: str) -> None:
        self._is.append(name)

    def lane(self, name: str) -> None:
        self._il.append(name)

    def lane_const(self, name: str) -> None:
        self._lc.append(name)

    def normals(self, name: str, count: int, term: int, offset: int) -> None:
        """``count`` normals per step of in-kernel term ``term``: draw ``k * count + offset + j``."""
        for j in range(count):
            self._w_names.append(f"{name}[{j}]")
            self._draws.append((term, count, offset + j))

    def freeze(self) -> None:
        self._frozen = True
        self.slices: dict[str, slice] = {}
        r = 0
        for name, size in self._states:
            self.slices[name] = slice(r, r + size)
            r += size
        self.nc = r
        self.o_is = self.nc
        self.o_il = self.o_is + len(self._is)
        self.o_lc = self.o_il + len(self._il)
        self.o_w = self.o_lc + len(self._lc)
        self.o_one = self.o_w + len(self._w_names)
        self.o_sc = self.o_one + 1

    # ---------------------------------------------------------------- columns
    def col(self, kind: str, name: str | None = None, j: int = 0) -> int:
        """Column of state ``name[j]`` (kind "c"), an input ("is", "il", "lc"), normal ("w"),
        the constant ("one") or scalar ``name`` ("s")."""
        if kind == "c":
            return self.slices[name].start + j
        if kind == "is":
            return self.o_is + self._is.index(name)
        if kind == "il":
            return self.o_il + self._il.index(name)
        if kind == "lc":
            return self.o_lc + self._lc.index(name)
        if kind == "w":
            return self.o_w + self._w_names.index(f"{name}[{j}]")
        if kind == "one":
            return self.o_one
        if kind == "s":
            return self.o_sc + self._names.index(name)
        raise KeyError(kind)

    def has(self, kind: str, name: str) -> bool:
        if kind == "c":
            return name in self.slices
        return name in {"is": self._is, "il": self._il, "lc": self._lc, "s": self._names}[kind]

    def states_row(self, name: str, coef: np.ndarray) -> dict:
        """``coef @ c[name]`` as a row."""
        s = self.slices[name]
        return {s.start + j: float(v) for j, v in enumerate(np.ravel(coef)) if v != 0}

    # ---------------------------------------------------------------- phase 2
    def plant_output(self, name: str, row: np.ndarray) -> None:
        assert not self._rows, "plant outputs come first"
        self._names.append(name)
        self._prows.append(np.asarray(row, float).ravel())

    def scalar(self, name: str, *rows: dict) -> None:
        self._rows.append(_sum(rows))
        self._names.append(name)

    def switch(self, name: str, of: str, nl: int) -> None:
        """``name = sat(of)`` / ``sgn(of)``."""
        self.iq = self._names.index(of)
        self._rows.append({})
        self._names.append(name)
        self.isw = len(self._names) - 1
        self.nl = nl

    def state_rows(self, name: str, rows: list[dict]) -> None:
        self._srows[name] = rows

    def build(self, *, Ap: np.ndarray, PB: np.ndarray, pin: tuple[str, ...], record: dict, summary: dict) -> Program:
        nsc = len(self._names)
        npx = len(self._prows)
        ncols = self.o_sc + nsc
        R = np.zeros((nsc, ncols))
        for i, row in enumerate(self._rows):
            k = npx + i
            for c, v in row.items():
                if c >= self.o_sc + k:
                    raise AssertionError(f"scalar {self._names[k]} uses a later scalar")
                R[k, c] += v
        Ac = np.zeros((self.nc, ncols))
        for name, sl in self.slices.items():
            rows = self._srows[name]
            assert len(rows) == sl.stop - sl.start, name
            for j, row in enumerate(rows):
                for c, v in row.items():
                    Ac[sl.start + j, c] += v
        PC = np.array(self._prows) if npx else np.zeros((0, self.n))
        ix = {nm: i for i, nm in enumerate(self._names)}
        return Program(
            n=self.n, nc=self.nc, nis=len(self._is), nil=len(self._il), nlc=len(self._lc), nw=len(self._w_names),
            names=tuple(self._names), npx=npx, R=R, Ac=Ac, PC=PC, Ap=np.ascontiguousarray(Ap, float),
            PB=np.ascontiguousarray(np.atleast_2d(PB), float), pin=tuple(ix[p] for p in pin),
            iq=self.iq, isw=self.isw, nl=self.nl, states=dict(self.slices), draws=tuple(self._draws),
            shared_inputs=tuple(self._is), lane_inputs=tuple(self._il), lane_consts=tuple(self._lc),
            record={k: ix[v] for k, v in record.items()},
            summary={k: (ix[v] if v is not None else -1) for k, v in summary.items()})


def _sum(rows) -> dict:
    out: dict = {}
    for r in rows:
        for c, v in r.items():
            out[c] = out.get(c, 0.0) + v
    return {c: v for c, v in out.items() if v != 0}


def term(col: int, coef: float = 1.0) -> dict:
    """A one-column row."""
    return {col: float(coef)} if coef != 0 else {}


def scaled(row: dict, a: float) -> dict:
    """``a * row``."""
    return {c: v * a for c, v in row.items() if v * a != 0}


#: Scalars kept as their own values in the folded form when they combine several terms: the
#: disturbance channels depend only on noise-filter states, inputs and normals (never on the switching
#: function), so substituting them into every state row would only multiply the terms (a 4-state
#: shaping filter at the plant input: n x 4 products instead of 4 + n).
KEEP = ("d", "o", "v") + tuple(f"d{j}" for j in range(64))


@dataclass(frozen=True, eq=False)
class Folded:
    """A program with its linear scalars substituted (the single-trajectory kernels' form).

    Columns ``B = [x (n), c (nc), inputs (nis), normals (nw), 1, p (npre)]``, where ``p = P B[:nb]`` are
    the kept disturbance scalars (:data:`KEEP`), computed first; per step::

        p = P B;  q = Q B;  sw = nl(q);  z(k+1) = M B + msw sw  (z = [x; c]);  series_r = E_r B + esw_r sw

    so that only ``q -> sw -> z(k+1)`` is on the loop-carried chain.
    """

    n: int
    nc: int
    nis: int
    nw: int
    P: np.ndarray
    Q: np.ndarray
    M: np.ndarray
    msw: np.ndarray
    E: np.ndarray
    esw: np.ndarray
    nl: int
    series: tuple  # names of the rows of E
    guarded: tuple = ()  # z indices flushed and checked (Program.guarded)

    @property
    def nb(self) -> int:
        return self.n + self.nc + self.nis + self.nw + 1

    @property
    def npre(self) -> int:
        return self.P.shape[0]

    def terms(self) -> int:
        return int(sum(np.count_nonzero(a) for a in (self.P, self.Q, self.M, self.msw, self.E, self.esw)))


def fold(p: Program) -> Folded:
    """Substitute the linear scalars of ``p`` (single trajectory: no lane inputs); see :class:`Folded`."""
    if p.nil or p.nlc:
        raise ValueError("fold is for single-trajectory programs")
    n, nc = p.n, p.nc
    nb = n + nc + p.nis + p.nw + 1
    # base columns of V (c, inputs, normals, one) -> positions in B
    vmap = np.concatenate([np.arange(n, n + nc), np.arange(n + nc, n + nc + p.nis),
                           np.arange(n + nc + p.nis, nb)])
    nbase = p.o_sc
    raw = np.zeros((p.nsc, nb))  # scalar i over B[:nb] (only for the kept ones)
    pre: list[int] = []
    ex = np.zeros((p.nsc, nb + p.nsc))  # scalar i = ex[i] [B, p] + sw_coef[i] sw (p columns reserved)
    sw_coef = np.zeros(p.nsc)
    for i in range(p.nsc):
        if i < p.npx:
            ex[i, :n] = p.PC[i]
            continue
        if i == p.isw:
            sw_coef[i] = 1.0
            continue
        row = p.R[i]
        ex[i, vmap] = row[:nbase]
        for j in np.flatnonzero(row[nbase:]):
            ex[i] += row[nbase + j] * ex[j]
            sw_coef[i] += row[nbase + j] * sw_coef[j]
        if p.names[i] in KEEP and np.count_nonzero(ex[i]) > 1 and not np.any(ex[i, :n]) and sw_coef[i] == 0:
            raw[i] = ex[i, :nb]
            ex[i] = 0.0
            ex[i, nb + len(pre)] = 1.0
            pre.append(i)
    if p.iq >= 0 and sw_coef[p.iq] != 0:
        raise ValueError("the switching function depends on its own output")
    ncol = nb + len(pre)
    ex = ex[:, :ncol]
    M = np.zeros((n + nc, ncol))
    msw = np.zeros(n + nc)
    M[:n, :n] = p.Ap
    for k, i in enumerate(p.pin):
        M[:n] += np.outer(p.PB[k], ex[i])
        msw[:n] += p.PB[k] * sw_coef[i]
    for r in range(nc):
        row = p.Ac[r]
        M[n + r, vmap] = row[:nbase]
        for j in np.flatnonzero(row[nbase:]):
            M[n + r] += row[nbase + j] * ex[j]
            msw[n + r] += row[nbase + j] * sw_coef[j]
    series = tuple(p.record)
    E = np.array([ex[p.record[s]] for s in series]).reshape(len(series), ncol)
    esw = np.array([sw_coef[p.record[s]] for s in series])
    Q = ex[p.iq] if p.iq >= 0 else np.zeros(ncol)
    P = raw[pre].reshape(len(pre), nb)
    return Folded(n, nc, p.nis, p.nw, P, Q, M, msw, E, esw, p.nl, series, p.guarded)
