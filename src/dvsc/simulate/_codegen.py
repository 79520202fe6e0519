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
           "batch_source", "batch_rows", "batch_values", "plant_masks", "values"]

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


def _codes(a: np.ndarray) -> np.ndarray:
    """0: exactly zero (term left out), 1 / -1: exactly +-1 (no multiply), 2: a run-time constant."""
    a = np.asarray(a, float)
    return np.where(a == 0, 0, np.where(a == 1, 1, np.where(a == -1, -1, 2)))


def _mask(a: np.ndarray) -> tuple:
    c = _codes(a)
    return tuple(map(tuple, c.reshape(c.shape[0] if c.ndim == 2 else 1, -1).tolist()))


def values(*arrays: np.ndarray, tail: float = 0.0) -> np.ndarray:
    """The constant vector: the entries of code 2 (:func:`_codes`), row-major, in the order given, then ``tail``."""
    parts = [np.asarray(a, float).ravel() for a in arrays]
    return np.ascontiguousarray(np.concatenate([p[_codes(p) == 2] for p in parts] + [np.array([float(tail)])]))


def _mul(a: str, x: str | None) -> str:
    """The term ``a * x`` for a coefficient name or the exact ``"+"`` / ``"-"`` of :class:`_Consts`."""
    if a == "+":
        return "1.0" if x is None else x
    if a == "-":
        return "-1.0" if x is None else f"(-{x})"
    return a if x is None else f"{a} * {x}"


class _Consts:
    """Emits ``name = cst[i]`` for the nonzero entries of each mask, in :func:`values` order."""

    def __init__(self, o: _Src, ind: int):
        self.o, self.ind, self.i = o, ind, 0

    def take(self, tag: str, mask: tuple) -> list[list[str | None]]:
        out = []
        for r, row in enumerate(mask):
            names: list[str | None] = []
            for j, code in enumerate(row):
                if code == 2:
                    nm = f"{tag}_{r}_{j}"
                    self.o(self.ind, f"{nm} = cst[{self.i}]")
                    self.i += 1
                    names.append(nm)
                else:
                    names.append({0: None, 1: "+", -1: "-"}[code])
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
    return ("single", F.n, F.nc, F.nis, F.nw, F.nl, _mask(F.P) if F.npre else (), _mask(F.Q[None, :]), _mask(F.M),
            _mask(F.msw[None, :]), _mask(F.E) if F.E.size else (), _mask(F.esw[None, :]) if F.esw.size else (),
            tuple(draws), tuple(F.guarded))


def single_values(F: Folded) -> np.ndarray:
    """Constants of the single kernel, in :func:`single_source` order."""
    return values(F.P, F.Q, F.M, F.msw, F.E, F.esw)


def single_source(pat: tuple) -> str:
    """Kernel ``kernel(cst, IN, KEY, Z0, OUT, RECROW, OZ, ZF, N, flush) -> status`` (see the module docstring)."""
    _, n, nc, nis, nw, nl, mP, mQ, mM, mS, mE, mES, draws, guarded = pat
    nz = n + nc
    o = _Src()
    _header(o, bool(draws), "cst, IN, KEY, Z0, OUT, RECROW, OZ, ZF, N, flush")
    C = _Consts(o, 1)
    Pk = C.take("cp", mP) if mP else []
    Q, M, MS = C.take("cq", mQ)[0], C.take("cm", mM), C.take("cs", mS)[0]
    E = C.take("ce", mE) if mE else []
    ES = C.take("cz", mES)[0] if mES else []
    nser = len(E)
    base = ([f"z{i}" for i in range(nz)] + [f"in{j}" for j in range(nis)] + [f"w{j}" for j in range(nw)] + [None]
            + [f"p{j}" for j in range(len(Pk))])

    def terms(row):
        return [_mul(a, b) for a, b in zip(row, base) if a is not None]

    for r in range(nser):
        o(1, f"ro{r} = max(RECROW[{r}], 0)")
        o(1, f"rr{r} = RECROW[{r}] >= 0")
    o(1, "RS = OZ.shape[0] > 1")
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
    for j, row in enumerate(Pk):
        o(ind, f"p{j} = {_tree(terms(row))}")
    if nl != NL_NONE:
        o(ind, f"q = {_tree(terms(Q))}")
        _switch(o, ind, "sw", "q", nl)
    for i in range(nz):
        sw = f" + {_mul(MS[i], 'sw')}" if MS[i] is not None and nl != NL_NONE else ""
        o(ind, f"n{i} = {_tree(terms(M[i]))}{sw}")
    # the flush as a (predicted, almost never taken) branch: no select on the dependency chain
    o(ind, "if " + " or ".join(f"abs(n{i}) < flush" for i in guarded) + ":")
    for i in guarded:
        o(ind + 1, f"n{i} = 0.0 if abs(n{i}) < flush else n{i}")
    for r in range(nser):  # recorded series (off the chain; a predictable branch per series)
        sw = f" + {_mul(ES[r], 'sw')}" if ES[r] is not None and nl != NL_NONE else ""
        o(ind, f"if rr{r}:")
        o(ind + 1, f"OUT[ro{r}, k] = {_chain(terms(E[r]))}{sw}")
    o(ind, "acc = " + " + ".join(f"abs(n{i})" for i in guarded))
    o(ind, "if RS:")
    for i in range(nz):
        o(ind + 1, f"OZ[k + 1, {i}] = n{i}")
    for i in range(nz):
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
            _mask(p.R), _mask(p.Ac) if p.nc else (), per_plant, plant_masks, rec, summ, p.draws, p.guarded)


def plant_masks(PC: np.ndarray, Ap: np.ndarray, PB: np.ndarray) -> tuple:
    """Zero patterns of the plant matrices (stacked over trajectories: union)."""
    def m(a):
        a = np.asarray(a)
        if a.ndim == 3:  # per-trajectory values: every entry that is nonzero somewhere is a run-time value
            return tuple(map(tuple, (2 * np.any(a != 0, axis=0).astype(int)).tolist()))
        return _mask(a)

    return m(PC), m(Ap), m(PB)


def batch_values(p: Program, per_plant: bool, phi: float) -> np.ndarray:
    """Constants of the batched kernel (the plant's too unless it varies by trajectory); ``phi`` last."""
    if per_plant:
        return values(p.R, p.Ac, tail=phi)
    return values(p.R, p.Ac, p.PC, p.Ap, p.PB, tail=phi)


def batch_rows(pat: tuple) -> int:
    """Rows of a block of the batched kernel's state array: states, summary, normals, recorded series."""
    _, n, nc, _, _, _, nw, _, _, _, _, _, _, _, _, _, _, rec, _, _, _ = pat
    return n + nc + SUMMARY_ROWS + nw + len(rec)


def batch_source(pat: tuple) -> str:
    """Kernels ``kernel`` (series recorded) and ``kernel0`` (none), both
    ``(b0, b1, cst, PM, INS, INL, LC, KEY, Z, OUT, RECROW, OZ, STATUS, N, k0, flush)``.

    Two functions rather than a run-time branch around two lane loops in one: with both in one function
    the register allocator serves both and the loop without stores ran 25 % slower (measured). numba
    compiles each on its first call, so only the one used costs compile time.

    Per block ``b``: ``Z[b]`` is flat, row ``r`` of lane ``t`` at ``r * 64 + t``; rows ``[x (n), c (nc),
    summary (9), normals (nw), recorded series]``. Every access in the lane loop is then a constant offset
    from one base pointer, so LLVM proves them independent and vectorises the loop however many rows
    there are (with a 2-D array and its run-time row stride it needs one alias check per row pair and
    gives up past its limit). Recorded series and states are copied out after the lane loop.
    ``PM[b]``: the per-trajectory plant entries (``per_plant``); ``OUT[b]``: (series, N + 1, lanes).
    """
    (_, n, nc, nis, nil, nlc, nw, npx, nsc, iq, isw, nl, pin, mR, mAc, per_plant, pm, rec, summ, draws, guarded) = pat
    mPC, mAp, mPB = pm
    BL = BLOCK
    osum, wrow = n + nc, n + nc + SUMMARY_ROWS
    rrow = wrow + nw  # first recorded-series row

    def Z(row: int) -> str:
        return f"Zb[{row * BL} + t]"

    o = _Src()
    for with_rec in (True, False):
        _batch_kernel(o, pat, with_rec)
    return o.text()


def _batch_kernel(o: _Src, pat: tuple, with_rec: bool) -> None:
    """One of the two batched kernels of :func:`batch_source`."""
    (_, n, nc, nis, nil, nlc, nw, npx, nsc, iq, isw, nl, pin, mR, mAc, per_plant, pm, rec, summ, draws, guarded) = pat
    mPC, mAp, mPB = pm
    BL = BLOCK
    osum, wrow = n + nc, n + nc + SUMMARY_ROWS

    def Z(row: int) -> str:
        return f"Zb[{row * BL} + t]"

    signature = "b0, b1, cst, PM, INS, INL, LC, KEY, Z, OUT, RECROW, OZ, STATUS, N, k0, flush"
    if with_rec:
        _header(o, bool(draws), signature)
    else:
        o(0, "")
        o(0, f"@njit(cache=True, nogil=True, error_model='numpy', fastmath={FASTMATH!r})")
        o(0, f"def kernel0({signature}):")
        o(1, "INF = np.inf")
        if draws:
            for ln in _RNG_CONST:
                o(1, ln)
    C = _Consts(o, 1)
    R = C.take("cr", mR)
    Ac = C.take("ca", mAc) if nc else []
    if per_plant:  # per-trajectory plant entries: PMb[row, t], rows in this order
        idx = [0]

        def lane(mask):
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

        PC, Ap, PB = lane(mPC), lane(mAp), lane(mPB)
    else:
        PC, Ap, PB = C.take("cp", mPC), C.take("cx", mAp), C.take("cb", mPB)
    o(1, f"PHI = cst[{C.i}]")
    for r, i in enumerate(rec):
        o(1, f"ro{i} = RECROW[{r}]")
    o(1, "RS = OZ.shape[1] > 1")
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
    # the summaries count steps k >= k0: accumulated from the start and reset at k0 (bit for bit the sums
    # over k >= k0; cheaper than masking every term); the previous |S| carries over for the reaching test
    o(3, "if k == k0:")
    o(4, f"for i in ({', '.join(str(osum + j) for j in (0, 1, 2, 3, 4, 5, 7, 8))}):")
    o(5, f"for t in range({BL}):")
    o(6, f"Zb[i * {BL} + t] = 0.0")
    for j in range(nis):
        o(3, f"is{j} = INS[k, {j}]")
    for j, (q, mul, off) in enumerate(draws):
        o(3, f"c1 = np.uint64(k * {mul} + {off + 1})")
        o(3, "msk = U0")
        o(3, f"for t in range({BL}):")
        _zig_fast(o, 4, f"KEYb[{2 * q}, t]", f"KEYb[{2 * q + 1}, t]", "c1", Z(wrow + j))
        o(4, "msk |= (U1 << np.uint64(t)) if zbad else U0")
        o(3, "while msk != U0:  # the ~1.5 % of lanes the fast path rejected")
        o(4, "t = trailing_zeros(msk)")
        o(4, "msk &= msk - U1")
        o(4, f"{Z(wrow + j)} = zig_normal(KEYb[{2 * q}, t], KEYb[{2 * q + 1}, t], c1 - U1)")
    o(3, "nbad = 0")
    _lane_loop(o, 3, pat, R, Ac, PC, Ap, PB, Z, with_rec)
    _batch_tail(o, pat, Z, with_rec)


def _lane_loop(o: _Src, base: int, pat: tuple, R, Ac, PC, Ap, PB, Z, with_rec: bool) -> None:
    """One closed-loop step of the 64 lanes of a block (the vectorised loop)."""
    (_, n, nc, nis, nil, nlc, nw, npx, nsc, iq, isw, nl, pin, mR, mAc, per_plant, pm, rec, summ, draws, guarded) = pat
    osum, wrow = n + nc, n + nc + SUMMARY_ROWS
    rrow = wrow + nw
    cols = ([f"c{j}" for j in range(nc)] + [f"is{j}" for j in range(nis)] + [f"il{j}" for j in range(nil)]
            + [f"lc{j}" for j in range(nlc)] + [f"w{j}" for j in range(nw)] + [None] + [f"s{j}" for j in range(nsc)])

    def dot(row):
        return _chain([_mul(a, b) for a, b in zip(row, cols) if a is not None])

    o(base, f"for t in range({BLOCK}):")
    ind = base + 1
    for i in range(n):
        o(ind, f"x{i} = {Z(i)}")
    for i in range(nc):
        o(ind, f"c{i} = {Z(n + i)}")
    for j in range(nil):
        o(ind, f"il{j} = INLb[k, {j}, t]")
    for j in range(nlc):
        o(ind, f"lc{j} = LCb[{j}, t]")
    for j in range(nw):
        o(ind, f"w{j} = {Z(wrow + j)}")
    for i in range(npx):
        o(ind, f"s{i} = {_chain([_mul(a, f'x{j}') for j, a in enumerate(PC[i]) if a is not None])}")
    for i in range(npx, nsc):
        if i == isw:
            _switch(o, ind, f"s{i}", f"s{iq}", nl)
        else:
            o(ind, f"s{i} = {dot(R[i])}")
    for r in range(nc):
        o(ind, f"n{r} = {dot(Ac[r])}")
    for i in range(n):
        t_ = [_mul(a, f"x{j}") for j, a in enumerate(Ap[i]) if a is not None]
        t_ += [_mul(PB[k][i], f"s{pin[k]}") for k in range(len(pin)) if PB[k][i] is not None]
        o(ind, f"m{i} = {_chain(t_)}")
    g = set(guarded)
    for i in range(n):
        o(ind, f"{Z(i)} = 0.0 if abs(m{i}) < flush else m{i}" if i in g else f"{Z(i)} = m{i}")
    for r in range(nc):
        o(ind, f"{Z(n + r)} = 0.0 if abs(n{r}) < flush else n{r}" if n + r in g else f"{Z(n + r)} = n{r}")
    ie, iu, ish, ipes = summ
    q = osum
    o(ind, f"e = s{ie}")
    o(ind, f"{Z(q)} += e * e")
    o(ind, "ae = abs(e)")
    o(ind, f"zm1 = {Z(q + 1)}")
    o(ind, f"{Z(q + 1)} = ae if ae > zm1 else zm1")
    o(ind, f"{Z(q + 2)} += s{iu} * s{iu}")
    o(ind, f"au = abs(s{iu})")
    o(ind, f"zm3 = {Z(q + 3)}")
    o(ind, f"{Z(q + 3)} = au if au > zm3 else zm3")
    if ish >= 0:
        o(ind, f"ash = abs(s{ish})")
        o(ind, f"{Z(q + 4)} += 1.0 if ash > PHI else 0.0")
        o(ind, f"pv = {Z(q + 6)}")
        o(ind, f"{Z(q + 5)} += 1.0 if (pv >= 0.0 and not (ash < pv)) else 0.0")
        o(ind, f"{Z(q + 6)} = ash if ash > PHI else -1.0")
    o(ind, f"{Z(q + 7)} += s{ipes}")
    o(ind, f"{Z(q + 8)} += s{ipes} * s{ipes}")
    if with_rec:
        for r, i in enumerate(rec):
            o(ind, f"{Z(rrow + r)} = s{i}")
    o(ind, "acc = " + " + ".join([f"abs(m{i})" for i in range(n)] + [f"abs(n{i - n})" for i in guarded if i >= n]))
    o(ind, "nbad += 0 if acc < INF else 1")


def _batch_tail(o: _Src, pat: tuple, Z, with_rec: bool) -> None:
    """After the lane loop: recorded series and states copied out, non-finite lanes flagged."""
    (_, n, nc, _, _, _, nw, _, _, _, _, _, _, _, _, _, _, rec, _, _, guarded) = pat
    BL = BLOCK
    rrow = n + nc + SUMMARY_ROWS + nw
    for r, i in enumerate(rec if with_rec else ()):  # recorded series out of their scratch rows
        o(3, f"if ro{i} >= 0:")
        o(4, f"OUTk = OUTb[ro{i}, k]")
        o(4, f"for t in range({BL}):")
        o(5, f"OUTk[t] = {Z(rrow + r)}")
    o(3, "if RS:")
    o(4, "OZk = OZb[k + 1]")
    o(4, f"for i in range({n + nc}):")
    o(5, f"for t in range({BL}):")
    o(6, f"OZk[i, t] = Zb[i * {BL} + t]")
    o(3, "if nbad > 0:")
    o(4, f"for t in range({BL}):")
    o(5, "a = " + " + ".join(Z(i).replace("+ t]", "+ t])").replace("Zb[", "abs(Zb[") for i in guarded))
    o(5, "if not (a < INF) and STATUS[b, t] < 0:")
    o(6, "STATUS[b, t] = k + 1")
    o(4, "break")
    o(1, "return 0")
