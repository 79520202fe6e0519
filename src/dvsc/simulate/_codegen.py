"""Generate unrolled numba kernels for small loops (the fast path; large loops use :mod:`._generic`).

Why: with the sizes and the zero pattern known when the code is written,
every dot product of the :class:`~dvsc.simulate.program.Program` becomes
straight-line scalar code. In the batched kernel the innermost loop runs
over a block of trajectories (structure of arrays ``state[i, t]``), so LLVM
vectorises the whole step across them; in the single-trajectory kernel
(the folded form, :func:`~dvsc.simulate.program.fold`) the states stay in
registers and only ``q -> sat -> z(k+1)`` sits on the loop-carried chain.

The source depends only on the *pattern*: sizes, which entries are exactly
zero (their terms are left out: ``x + 0 * y == x`` for finite ``y``), the
switching kind and the in-kernel noise draws. Values come from a constant
vector at run time, and the recorded series and state recording are chosen
by run-time arguments (a series not recorded is stored to a scratch column),
so neither a new design of the same pattern nor another ``record=`` compiles
again. Compile time grows with the number of terms, hence
:data:`UNROLL_MAX_TERMS` (:mod:`dvsc.simulate.engine`).
"""

from __future__ import annotations

import numpy as np

from .program import NL_NONE, NL_SGN, Folded, Program

__all__ = ["BLOCK", "FASTMATH", "SUMMARY_ROWS", "single_pattern", "single_source", "single_values", "batch_pattern",
           "batch_source", "batch_values", "plant_masks", "values"]

BLOCK = 64  # trajectories per block (the SIMD loop runs over them)
FASTMATH = {"contract"}  # allow fused multiply-add (results then differ from numpy by ~1 ulp per operation)
SUMMARY_ROWS = 9  # sum e^2, max|e|, sum u^2, max|u|, outside, reaching violations, previous |S|, sum pes, sum pes^2

_RNG_CONST = [
    "U0 = np.uint64(0)", "U1 = np.uint64(1)", "U8 = np.uint64(8)", "U27 = np.uint64(27)", "U30 = np.uint64(30)",
    "U31 = np.uint64(31)", "U255 = np.uint64(255)", "UM1 = np.uint64(0xBF58476D1CE4E5B9)",
    "UM2 = np.uint64(0x94D049BB133111EB)", "UM52 = np.uint64(0xFFFFFFFFFFFFF)",
]


class _Src:
    def __init__(self):
        self.lines: list[str] = []

    def __call__(self, indent: int, s: str):
        self.lines.append("    " * indent + s)

    def text(self) -> str:
        return "\n".join(self.lines) + "\n"


def _tree(terms: list[str]) -> str:
    """Balanced sum (short dependency chains); ``0.0`` if empty."""
    if not terms:
        return "0.0"
    while len(terms) > 1:
        terms = [f"({terms[i]} + {terms[i + 1]})" if i + 1 < len(terms) else terms[i] for i in range(0, len(terms), 2)]
    return terms[0]


def _chain(terms: list[str]) -> str:
    """Left-to-right sum; ``0.0`` if empty."""
    return " + ".join(terms) if terms else "0.0"


def _mask(a: np.ndarray) -> tuple:
    return tuple(map(tuple, (np.asarray(a) != 0).reshape(np.shape(a)[0] if np.ndim(a) == 2 else 1, -1)))


def values(*arrays: np.ndarray, tail: float = 0.0) -> np.ndarray:
    """The constant vector: the nonzero entries of the arrays, row-major, in the order given, then ``tail``."""
    parts = [np.asarray(a, float).ravel() for a in arrays]
    return np.ascontiguousarray(np.concatenate([p[p != 0] for p in parts] + [np.array([float(tail)])]))


class _Consts:
    """Emits ``name = cst[i]`` for the nonzero entries of each mask, in :func:`values` order."""

    def __init__(self, o: _Src, ind: int):
        self.o, self.ind, self.i = o, ind, 0

    def take(self, tag: str, mask: tuple) -> list[list[str | None]]:
        out = []
        for r, row in enumerate(mask):
            names = []
            for j, nz in enumerate(row):
                if nz:
                    nm = f"{tag}_{r}_{j}"
                    self.o(self.ind, f"{nm} = cst[{self.i}]")
                    self.i += 1
                    names.append(nm)
                else:
                    names.append(None)
            out.append(names)
        return out


def _zig_fast(o: _Src, ind: int, base: str, gamma: str, c1: str, dest: str):
    """Ziggurat fast path of draw ``c1 - 1``: ``dest`` = candidate normal; defines ``zbad``."""
    o(ind, f"z = {base} + {gamma} * {c1}")
    o(ind, "z = (z ^ (z >> U30)) * UM1")
    o(ind, "z = (z ^ (z >> U27)) * UM2")
    o(ind, "z = z ^ (z >> U31)")
    o(ind, "ix = z & U255")
    o(ind, "zr = z >> U8")
    o(ind, "zabs = (zr >> U1) & UM52")
    o(ind, "zx = np.float64(zabs) * WI[ix]")
    o(ind, f"{dest} = -zx if (zr & U1) != U0 else zx")
    o(ind, "zbad = zabs >= KI[ix]")


def _switch(o: _Src, ind: int, dst: str, q: str, nl: int):
    if nl == NL_SGN:
        o(ind, f"{dst} = 1.0 if {q} > 0.0 else (-1.0 if {q} < 0.0 else 0.0)")
    elif nl == NL_NONE:
        o(ind, f"{dst} = 0.0")
    else:
        o(ind, f"{dst} = 1.0 if {q} > 1.0 else (-1.0 if {q} < -1.0 else {q})")


def _header(o: _Src, noise: bool, signature: str):
    o(0, "import numpy as np")
    o(0, "from numba import njit")
    if noise:
        o(0, "from numba.cpython.unsafe.numbers import trailing_zeros")
        o(0, "from dvsc.simulate._rng_jit import WI, KI, zig_normal")
    o(0, "")
    o(0, f"@njit(cache=True, nogil=True, error_model='numpy', fastmath={FASTMATH!r})")
    o(0, f"def kernel({signature}):")
    o(1, "INF = np.inf")
    if noise:
        for ln in _RNG_CONST:
            o(1, ln)


# ---------------------------------------------------------------------------------------- single
def single_pattern(F: Folded, draws: tuple) -> tuple:
    """Hashable description of the single kernel's source."""
    return ("single", F.n, F.nc, F.nis, F.nw, F.nl, _mask(F.Q[None, :]), _mask(F.M), _mask(F.msw[None, :]),
            _mask(F.E) if F.E.size else (), _mask(F.esw[None, :]) if F.esw.size else (), tuple(draws))


def single_values(F: Folded) -> np.ndarray:
    return values(F.Q, F.M, F.msw, F.E, F.esw)


def single_source(pat: tuple) -> str:
    """Kernel ``kernel(cst, IN, KEY, Z0, OUT, RECROW, OZ, ZF, N, flush) -> status`` (see the module docstring)."""
    _, n, nc, nis, nw, nl, mQ, mM, mS, mE, mES, draws = pat
    nz = n + nc
    o = _Src()
    _header(o, bool(draws), "cst, IN, KEY, Z0, OUT, RECROW, OZ, ZF, N, flush")
    C = _Consts(o, 1)
    Q, M, MS = C.take("cq", mQ)[0], C.take("cm", mM), C.take("cs", mS)[0]
    E = C.take("ce", mE) if mE else []
    ES = C.take("cz", mES)[0] if mES else []
    nser = len(E)
    base = [f"z{i}" for i in range(nz)] + [f"in{j}" for j in range(nis)] + [f"w{j}" for j in range(nw)] + [None]

    def terms(row):
        return [(a if b is None else f"{a} * {b}") for a, b in zip(row, base) if a is not None]

    for r in range(nser):
        o(1, f"ro{r} = max(RECROW[{r}], 0)")
        o(1, f"rr{r} = RECROW[{r}] >= 0")
    o(1, "NS = OUT.shape[1] - 1")
    o(1, "SM = -1 if OZ.shape[0] > 1 else 0")
    for i in range(nz):
        o(1, f"z{i} = Z0[{i}]")
    nterm = max([d[0] for d in draws], default=-1) + 1
    for q in range(nterm):
        o(1, f"kb{q} = KEY[{2 * q}]")
        o(1, f"kg{q} = KEY[{2 * q + 1}]")
    o(1, "status = -1")
    if draws:
        # normals for 64 steps at a time: vectorised fast path, rejected draws redone by
        # zig_normal outside the step loop (a call inside it would spill the loop's registers)
        o(1, f"WB = np.empty(({len(draws)}, 64))")
        o(1, "for kc in range(0, N, 64):")
        o(2, "ke = min(kc + 64, N)")
        for j, (q, mul, off) in enumerate(draws):
            o(2, "msk = U0")
            o(2, "for i in range(ke - kc):")
            o(3, f"c1 = np.uint64((kc + i) * {mul} + {off + 1})")
            _zig_fast(o, 3, f"kb{q}", f"kg{q}", "c1", f"WB[{j}, i]")
            o(3, "msk |= (U1 << np.uint64(i)) if zbad else U0")
            o(2, "while msk != U0:")
            o(3, "i = trailing_zeros(msk)")
            o(3, "msk &= msk - U1")
            o(3, f"WB[{j}, i] = zig_normal(kb{q}, kg{q}, np.uint64((kc + i) * {mul} + {off}))")
        o(2, "for k in range(kc, ke):")
        ind = 3
        for j in range(nw):
            o(ind, f"w{j} = WB[{j}, k - kc]")
    else:
        o(1, "for k in range(N):")
        ind = 2
    for j in range(nis):
        o(ind, f"in{j} = IN[k, {j}]")
    if nl != NL_NONE:
        o(ind, f"q = {_tree(terms(Q))}")
        _switch(o, ind, "sw", "q", nl)
    for i in range(nz):
        sw = f" + {MS[i]} * sw" if MS[i] is not None and nl != NL_NONE else ""
        o(ind, f"n{i} = {_tree(terms(M[i]))}{sw}")
    # the flush as a (predicted, almost never taken) branch: no select on the dependency chain
    o(ind, "if " + " or ".join(f"abs(n{i}) < flush" for i in range(nz)) + ":")
    for i in range(nz):
        o(ind + 1, f"n{i} = 0.0 if abs(n{i}) < flush else n{i}")
    for r in range(nser):  # recorded series (off the chain)
        sw = f" + {ES[r]} * sw" if ES[r] is not None and nl != NL_NONE else ""
        o(ind, f"OUT[ro{r}, k if rr{r} else NS] = {_chain(terms(E[r]))}{sw}")
    o(ind, "acc = " + " + ".join(f"abs(n{i})" for i in range(nz)))
    o(ind, "kk = (k + 1) & SM")
    for i in range(nz):
        o(ind, f"OZ[kk, {i}] = n{i}")
        o(ind, f"z{i} = n{i}")
    o(ind, "if not (acc < INF):")
    o(ind + 1, "status = k + 1")
    o(ind + 1, "break")
    if draws:
        o(2, "if status >= 0:")
        o(3, "break")
    for i in range(nz):
        o(1, f"ZF[{i}] = z{i}")
    o(1, "return status")
    return o.text()


# ---------------------------------------------------------------------------------------- batch
def batch_pattern(p: Program, per_plant: bool, plant_masks: tuple) -> tuple:
    """Hashable description of the batched kernel's source; ``plant_masks``: union zero patterns of PC, Ap, PB."""
    rec = tuple(sorted(p.record.values()))
    summ = tuple(p.summary.get(k, -1) for k in ("e", "u", "sh", "pes"))
    return ("batch", p.n, p.nc, p.nis, p.nil, p.nlc, p.nw, p.npx, p.nsc, p.iq, p.isw, p.nl, p.pin,
            _mask(p.R), _mask(p.Ac) if p.nc else (), per_plant, plant_masks, rec, summ, p.draws)


def plant_masks(PC: np.ndarray, Ap: np.ndarray, PB: np.ndarray) -> tuple:
    """Zero patterns of the plant matrices (stacked over trajectories: union)."""
    def m(a):
        a = np.asarray(a)
        return _mask(np.any(a != 0, axis=0) if a.ndim == 3 else a)

    return m(PC), m(Ap), m(PB)


def batch_values(p: Program, per_plant: bool, phi: float) -> np.ndarray:
    """Constants of the batched kernel (the plant's too unless it varies by trajectory); ``phi`` last."""
    if per_plant:
        return values(p.R, p.Ac, tail=phi)
    return values(p.R, p.Ac, p.PC, p.Ap, p.PB, tail=phi)


def batch_source(pat: tuple) -> str:
    """Kernel ``kernel(b0, b1, cst, PM, INS, INL, LC, KEY, Z, OUT, RECROW, OZ, STATUS, N, k0, flush)``.

    Per block ``b``: ``Z[b]`` rows ``[x (n), c (nc), summary (9), normals scratch (nw)]`` by lane;
    ``PM[b]`` the per-trajectory plant entries (``per_plant``); ``OUT[b]`` (rows, N + 1, lanes).
    """
    (_, n, nc, nis, nil, nlc, nw, npx, nsc, iq, isw, nl, pin, mR, mAc, per_plant, pm, rec, summ, draws) = pat
    mPC, mAp, mPB = pm
    BL = BLOCK
    o_is, o_il = nc, nc + nis
    o_lc, o_w = o_il + nil, o_il + nil + nlc
    o_one = o_w + nw
    o_sc = o_one + 1
    osum, wrow = n + nc, n + nc + SUMMARY_ROWS
    o = _Src()
    _header(o, bool(draws), "b0, b1, cst, PM, INS, INL, LC, KEY, Z, OUT, RECROW, OZ, STATUS, N, k0, flush")
    C = _Consts(o, 1)
    R = C.take("cr", mR)
    Ac = C.take("ca", mAc) if nc else []
    if per_plant:  # per-trajectory plant entries: PMb[row, t], rows in this order
        idx = [0]

        def lane(mask, tag):
            out = []
            for row in mask:
                names = []
                for nzv in row:
                    if nzv:
                        names.append(f"PMb[{idx[0]}, t]")
                        idx[0] += 1
                    else:
                        names.append(None)
                out.append(names)
            return out

        PC, Ap, PB = lane(mPC, "pc"), lane(mAp, "ap"), lane(mPB, "pb")
    else:
        PC, Ap, PB = C.take("cp", mPC), C.take("cx", mAp), C.take("cb", mPB)
    for r, i in enumerate(rec):
        o(1, f"ro{i} = max(RECROW[{r}], 0)")
        o(1, f"rr{i} = RECROW[{r}] >= 0")
    o(1, f"PHI = cst[{C.i}]")
    o(1, "NS = OUT.shape[2] - 1")
    o(1, "SM = -1 if OZ.shape[1] > 1 else 0")
    cols = ([f"c{j}" for j in range(nc)] + [f"is{j}" for j in range(nis)] + [f"il{j}" for j in range(nil)]
            + [f"lc{j}" for j in range(nlc)] + [f"w{j}" for j in range(nw)] + [None] + [f"s{j}" for j in range(nsc)])

    def dot(row):
        return _chain([(a if b is None else f"{a} * {b}") for a, b in zip(row, cols) if a is not None])

    o(1, "for b in range(b0, b1):")
    o(2, "Zb = Z[b]")
    o(2, "OUTb = OUT[b if OUT.shape[0] > 1 else 0]")
    o(2, "OZb = OZ[b if OZ.shape[0] > 1 else 0]")
    if draws:
        o(2, "KEYb = KEY[b]")
    if per_plant:
        o(2, "PMb = PM[b]")
    if nil:
        o(2, "INLb = INL[b]")
    if nlc:
        o(2, "LCb = LC[b]")
    o(2, "for k in range(N):")
    o(3, "mon = 1.0 if k >= k0 else 0.0")
    for i in rec:
        o(3, f"kk{i} = k if rr{i} else NS")
    o(3, "kz = (k + 1) & SM")
    for j in range(nis):
        o(3, f"is{j} = INS[k, {j}]")
    for j, (q, mul, off) in enumerate(draws):
        o(3, f"c1 = np.uint64(k * {mul} + {off + 1})")
        o(3, "msk = U0")
        o(3, f"for t in range({BL}):")
        _zig_fast(o, 4, f"KEYb[{2 * q}, t]", f"KEYb[{2 * q + 1}, t]", "c1", f"Zb[{wrow + j}, t]")
        o(4, "msk |= (U1 << np.uint64(t)) if zbad else U0")
        o(3, "while msk != U0:  # the ~1.5 % of lanes the fast path rejected")
        o(4, "t = trailing_zeros(msk)")
        o(4, "msk &= msk - U1")
        o(4, f"Zb[{wrow + j}, t] = zig_normal(KEYb[{2 * q}, t], KEYb[{2 * q + 1}, t], c1 - U1)")
    o(3, "nbad = 0")
    o(3, f"for t in range({BL}):")
    ind = 4
    for i in range(n):
        o(ind, f"x{i} = Zb[{i}, t]")
    for i in range(nc):
        o(ind, f"c{i} = Zb[{n + i}, t]")
    for j in range(nil):
        o(ind, f"il{j} = INLb[k, {j}, t]")
    for j in range(nlc):
        o(ind, f"lc{j} = LCb[{j}, t]")
    for j in range(nw):
        o(ind, f"w{j} = Zb[{wrow + j}, t]")
    for i in range(npx):
        o(ind, f"s{i} = {_chain([f'{a} * x{j}' for j, a in enumerate(PC[i]) if a is not None])}")
    for i in range(npx, nsc):
        if i == isw:
            _switch(o, ind, f"s{i}", f"s{iq}", nl)
        else:
            o(ind, f"s{i} = {dot(R[i])}")
    for r in range(nc):
        o(ind, f"n{r} = {dot(Ac[r])}")
        o(ind, f"Zb[{n + r}, t] = 0.0 if abs(n{r}) < flush else n{r}")
    for i in range(n):
        t_ = [f"{a} * x{j}" for j, a in enumerate(Ap[i]) if a is not None]
        t_ += [f"{PB[k][i]} * s{pin[k]}" for k in range(len(pin)) if PB[k][i] is not None]
        o(ind, f"m{i} = {_chain(t_)}")
        o(ind, f"Zb[{i}, t] = 0.0 if abs(m{i}) < flush else m{i}")
    ie, iu, ish, ipes = summ
    q = osum
    o(ind, f"e = s{ie}")
    o(ind, f"Zb[{q}, t] += mon * (e * e)")
    o(ind, "ae = mon * abs(e)")
    o(ind, f"Zb[{q + 1}, t] = max(Zb[{q + 1}, t], ae)")
    o(ind, f"Zb[{q + 2}, t] += mon * (s{iu} * s{iu})")
    o(ind, f"au = mon * abs(s{iu})")
    o(ind, f"Zb[{q + 3}, t] = max(Zb[{q + 3}, t], au)")
    if ish >= 0:
        o(ind, f"ash = abs(s{ish})")
        o(ind, f"Zb[{q + 4}, t] += mon * (1.0 if ash > PHI else 0.0)")
        o(ind, f"pv = Zb[{q + 6}, t]")
        o(ind, f"Zb[{q + 5}, t] += mon * (1.0 if (pv >= 0.0 and not (ash < pv)) else 0.0)")
        o(ind, f"Zb[{q + 6}, t] = ash if ash > PHI else -1.0")
    o(ind, f"Zb[{q + 7}, t] += mon * s{ipes}")
    o(ind, f"Zb[{q + 8}, t] += mon * (s{ipes} * s{ipes})")
    for i in rec:
        o(ind, f"OUTb[ro{i}, kk{i}, t] = s{i}")
    for i in range(n):
        o(ind, f"OZb[kz, {i}, t] = Zb[{i}, t]")
    for i in range(nc):
        o(ind, f"OZb[kz, {n + i}, t] = Zb[{n + i}, t]")
    o(ind, "acc = " + " + ".join([f"abs(m{i})" for i in range(n)] + [f"abs(n{i})" for i in range(nc)]))
    o(ind, "nbad += 0 if acc < INF else 1")
    o(3, "if nbad > 0:")
    o(4, f"for t in range({BL}):")
    o(5, "a = " + " + ".join(f"abs(Zb[{i}, t])" for i in range(n + nc)))
    o(5, "if not (a < INF) and STATUS[b, t] < 0:")
    o(6, "STATUS[b, t] = k + 1")
    o(4, "break")
    o(1, "return 0")
    return o.text()
