"""Generate specialised, fully unrolled numba kernels for one loop structure.

Why: with the state dimensions known when the code is written, every
matrix-vector product becomes straight-line scalar code. In the batched
kernel the innermost loop runs over trajectories (structure-of-arrays
layout ``state[i, t]``), so LLVM vectorises the whole closed-loop step
across trajectories (AVX2/AVX-512); in the single-trajectory kernel all
states stay in registers from step to step.

The generated source depends only on the *structure*: dimensions, which
entries of the shared matrices are exactly zero (their terms are left out,
which changes no result: ``x + 0 * y == x`` for finite ``y``), and which
inputs exist. Values are read from a constant vector at run time, so a new
design with the same structure reuses the compiled code. Sources are
written to a cache folder (``$DVSC_KERNEL_CACHE``, else
``~/.cache/dvsc/kernels``, else a temporary folder) named by a hash of the
source, and numba's ``cache=True`` stores the machine code beside them, so
each structure compiles once per machine.

Arithmetic order is that of :func:`dvsc.simulate.closed_loop._reference_loop`
up to the summation order within a dot product (left to right here), so the
batched kernel agrees with the numpy reference to a few ulps of the largest
term. The single-trajectory kernel is latency-bound and uses the same algebra
folded into shorter dependency chains (:func:`_body_single`); it agrees with
the reference to rounding too (~1e-15 relative on stable loops).

Noise terms (:class:`~dvsc.simulate.ShapedNoise`, :class:`~dvsc.simulate.WhiteNoise`)
can be generated inside both kernels from the counter streams of
:mod:`dvsc.simulate._rng` (``Structure.noise``).
"""

from __future__ import annotations

import hashlib
import importlib.util
import os
import sys
import tempfile
from dataclasses import dataclass
from pathlib import Path

import numpy as np

__all__ = ["Structure", "get_kernel", "const_vector", "BLOCK"]

BLOCK = 64  # trajectories per block (the SIMD loop runs over them)
FASTMATH = {"contract"}  # allow fused multiply-add (results then differ from numpy by ~1 ulp per operation)
_VERSION = "7"
_loaded: dict[str, object] = {}


@dataclass(frozen=True)
class Structure:
    n: int
    m: int
    nc: int
    per_plant: bool
    xd_mode: int  # 0: x_d = 0, 1: reference-model generator, 2: given array (single only)
    d_kind: int  # 0 none, 1 shared column, 2 per trajectory
    v_kind: int
    r_kind: int  # 0 none/zero, 1 shared, 2 per trajectory
    sgn: bool
    record: int  # batch: 0 summary only, 1 outputs, 2 outputs + states; single: 1 outputs, 2 + states
    single: bool
    nz: tuple  # nonzero masks of the shared constants (tuple of tuples of bool)
    # noise generated in the kernel: one (target, n_f, n_w, first_draw) per term; target 0 = input
    # disturbance d, 1 = sensor noise v; d_term = Cd f + Dw w, f(k+1) = Ad f + Bw w, w ~ N(0, I)
    noise: tuple = ()
    # single kernel: which outputs are written (names of _SINGLE_OUT)
    outs: tuple = ("y", "y_meas", "u", "u_c", "d_hat", "s_hat", "s", "d")


def _mask(a: np.ndarray) -> tuple:
    return tuple(bool(v) for v in (np.asarray(a) != 0).ravel())


def const_vector(L, Aref, Bref, per_plant: bool, noise=(), single: bool = False) -> tuple[np.ndarray, tuple]:
    """The flat constant vector and the nonzero masks for ``L`` (a LoopArrays).

    ``noise``: one ``(Ad, Bw, Cd, Dw)`` per in-kernel noise term. ``single``: add the
    folded matrices of the single-trajectory kernel (see :func:`_body_single`).
    """
    parts = []
    if not per_plant:
        parts += [L.Ap.ravel(), L.Bp.ravel(), L.Cp.ravel()]
    parts += [L.Aoh.ravel(), L.Bo, L.Ho, L.d_row, L.d_row_est, L.gIA, L.G, Aref.ravel(), Bref]
    for Ad, Bw, Cd, Dw in noise:
        parts += [np.asarray(Ad, float).ravel(), np.asarray(Bw, float).ravel(), np.asarray(Cd, float).ravel(),
                  np.asarray(Dw, float).ravel()]
    if single:
        m, n, nc = L.Aoh.shape[0], L.Ap.shape[0], L.G.size
        Kx = -np.asarray(L.d_row, float).copy()
        Kx[:nc] += np.asarray(L.gIA, float) / L.GB  # u = Kx xi + a2 / GB + (K / GB) sw
        Bo, Bp = np.asarray(L.Bo, float), np.asarray(L.Bp, float)
        parts += [(L.Aoh + np.outer(Bo, Kx)).ravel(), np.outer(L.Ho, L.Cp).ravel(), Bo / L.GB, Bo * (L.K / L.GB),
                  np.outer(Bp, Kx).ravel(), Bp / L.GB, Bp * (L.K / L.GB), np.asarray(L.G, float) / L.phi]
    parts += [np.array([L.K, 1.0 / L.GB, 1.0 / L.phi, L.phi])]
    c = np.ascontiguousarray(np.concatenate([np.asarray(p, float).ravel() for p in parts]))
    masks = tuple(_mask(p) for p in parts[:-1])
    return c, masks


_DIR: list[Path] = []


def _cache_dir() -> Path:
    if _DIR:
        return _DIR[0]
    cands = []
    if os.environ.get("DVSC_KERNEL_CACHE"):
        cands.append(Path(os.environ["DVSC_KERNEL_CACHE"]))
    cands.append(Path.home() / ".cache" / "dvsc" / "kernels")
    cands.append(Path(tempfile.gettempdir()) / f"dvsc-kernels-{os.getuid() if hasattr(os, 'getuid') else 0}")
    for d in cands:
        try:
            d.mkdir(parents=True, exist_ok=True)
            probe = d / ".probe"
            probe.write_text("ok")
            _DIR.append(d)
            return d
        except OSError:
            continue
    raise OSError("no writable folder for the generated kernels; set DVSC_KERNEL_CACHE")


class _Src:
    def __init__(self):
        self.lines: list[str] = []

    def __call__(self, indent: int, s: str):
        self.lines.append("    " * indent + s)


def _dot(terms: list[tuple[str, str]]) -> str:
    """``a1*x1 + a2*x2 + ...`` (left to right); ``0.0`` if empty."""
    if not terms:
        return "0.0"
    return " + ".join(f"{a} * {x}" for a, x in terms)


def _law_outputs(S: Structure, o: _Src, ind: int, P: dict):
    """Emit u_c, u, d_hat and the true S (shared by the batched and single kernels)."""
    m, nc = S.m, S.nc
    o(ind, "uc = (a1 + a2 + KK * sw) * INVGB")
    o(ind, f"u = uc - ({_dot([(P['drow'][j], f'xi{j}') for j in range(m) if P['drow'][j] is not None])})")
    o(ind, f"dh = {_dot([(P['dest'][j], f'xi{j}') for j in range(m) if P['dest'][j] is not None])}")
    if S.n == S.nc:
        if S.xd_mode:
            o(ind, f"sT = {_dot([(P['G'][j], f'(xd{j} - x{j})') for j in range(nc) if P['G'][j] is not None])}")
        else:
            o(ind, f"sT = {_dot([(P['G'][j], f'(0.0 - x{j})') for j in range(nc) if P['G'][j] is not None])}")
    else:
        o(ind, "sT = np.nan")


def _body(S: Structure, o: _Src, ind: int, cst_names: dict, lane: str | None):
    """The closed-loop step for one trajectory, on scalar locals x{i}, xi{i}, xd{i}.

    Reads ``rk``, ``dk``, ``vk`` (already loaded); defines nx{i}, nxi{i}, nxd{i},
    y, ym, sh, uc, u, dh, sT, acc.
    """
    n, m, nc = S.n, S.m, S.nc
    P = cst_names

    def A(i, j):
        return f"PM[{i * n + j}, {lane}]" if S.per_plant else P["A"][i][j]

    def B(i):
        return f"PM[{n * n + i}, {lane}]" if S.per_plant else P["B"][i]

    def C(i):
        return f"PM[{n * n + n + i}, {lane}]" if S.per_plant else P["C"][i]

    pm_nz_A = (lambda i, j: True) if S.per_plant else (lambda i, j: P["A"][i][j] is not None)
    pm_nz_B = (lambda i: True) if S.per_plant else (lambda i: P["B"][i] is not None)
    pm_nz_C = (lambda i: True) if S.per_plant else (lambda i: P["C"][i] is not None)

    def keep(name, *idx):
        v = P[name]
        for k in idx:
            v = v[k]
        return v is not None

    # reference model
    if S.xd_mode == 1:
        for i in range(nc):
            t = [(P["Aref"][i][j], f"xd{j}") for j in range(nc) if keep("Aref", i, j)]
            rt = f" + {P['Bref'][i]} * rk" if keep("Bref", i) else ""
            o(ind, f"nxd{i} = {_dot(t)}{rt}")
    # output
    o(ind, f"y = {_dot([(C(j), f'x{j}') for j in range(n) if pm_nz_C(j)])}")
    o(ind, "ym = y + vk" if _has_v(S) else "ym = y")
    # law
    if S.xd_mode:
        o(ind, f"sh = {_dot([(P['G'][j], f'(xd{j} - xi{j})') for j in range(nc) if keep('G', j)])}")
        o(ind, f"a2 = {_dot([(P['G'][j], f'(nxd{j} - xd{j})') for j in range(nc) if keep('G', j)])}")
    else:
        o(ind, f"sh = {_dot([(P['G'][j], f'(0.0 - xi{j})') for j in range(nc) if keep('G', j)])}")
        o(ind, "a2 = 0.0")
    o(ind, f"a1 = {_dot([(P['gIA'][j], f'xi{j}') for j in range(nc) if keep('gIA', j)])}")
    o(ind, "q = sh * INVPHI")
    if S.sgn:
        o(ind, "sw = 1.0 if q > 0.0 else (-1.0 if q < 0.0 else 0.0)")
    else:
        o(ind, "sw = 1.0 if q > 1.0 else (-1.0 if q < -1.0 else q)")
    _law_outputs(S, o, ind, P)
    o(ind, "ud = u + dk" if _has_d(S) else "ud = u")
    for i in range(n):
        t = [(A(i, j), f"x{j}") for j in range(n) if pm_nz_A(i, j)]
        bt = f" + {B(i)} * ud" if pm_nz_B(i) else ""
        o(ind, f"nx{i} = {_dot(t)}{bt}")
        o(ind, f"nx{i} = 0.0 if abs(nx{i}) < flush else nx{i}")
    for i in range(m):
        t = [(P["Aoh"][i][j], f"xi{j}") for j in range(m) if keep("Aoh", i, j)]
        bt = f" + {P['Bo'][i]} * u" if keep("Bo", i) else ""
        ht = f" + {P['Ho'][i]} * ym" if keep("Ho", i) else ""
        o(ind, f"nxi{i} = {_dot(t)}{bt}{ht}")
        o(ind, f"nxi{i} = 0.0 if abs(nxi{i}) < flush else nxi{i}")
    o(ind, "acc = " + " + ".join([f"abs(nx{i})" for i in range(n)] + [f"abs(nxi{i})" for i in range(m)]))


def _tree(terms: list[str]) -> str:
    """Balanced sum (short dependency chains); ``0.0`` if empty."""
    if not terms:
        return "0.0"
    while len(terms) > 1:
        terms = [f"({terms[i]} + {terms[i + 1]})" if i + 1 < len(terms) else terms[i] for i in range(0, len(terms), 2)]
    return terms[0]


def _prod(a: str, x: str) -> str:
    return f"{a} * {x}"


def _body_single(S: Structure, o: _Src, ind: int, P: dict):
    """The closed-loop step for the single-trajectory kernel, folded for latency.

    The loop-carried dependency chain of the plain step (S_hat -> sat -> u_c -> u
    -> observer and plant update) is about 50 cycles. Here the updates are
    written as ``xi(k+1) = M xi + (Ho C) x + Bo a2 / GB + (Bo K / GB) sw + Ho v`` and
    ``x(k+1) = A x + (B Kx) xi + B a2 / GB + (B K / GB) sw + B d`` with
    ``M = Aoh + Bo Kx``, ``u = Kx xi + a2 / GB + (K / GB) sw`` (the same algebra,
    other rounding: the results agree with the reference loop to ~1e-15
    relative), with balanced sums, so that only ``sat`` and one multiply-add
    sit on the chain. The recorded series use the plain formulas.
    """
    n, m, nc = S.n, S.m, S.nc

    def nzt(name, *idx):
        v = P[name]
        for k in idx:
            v = v[k]
        return v

    if S.xd_mode == 1:
        for i in range(nc):
            t = [(P["Aref"][i][j], f"xd{j}") for j in range(nc) if P["Aref"][i][j] is not None]
            rt = f" + {P['Bref'][i]} * rk" if P["Bref"][i] is not None else ""
            o(ind, f"nxd{i} = {_dot(t)}{rt}")
    gq = [_prod(nzt("FGp", j), f"xi{j}") for j in range(nc) if nzt("FGp", j) is not None]
    if S.xd_mode:
        gd = [_prod(nzt("FGp", j), f"xd{j}") for j in range(nc) if nzt("FGp", j) is not None]
        o(ind, f"q = {_tree(gd)} - {_tree(gq)}")
    else:
        o(ind, f"q = -{_tree(gq)}")
    if S.sgn:
        o(ind, "sw = 1.0 if q > 0.0 else (-1.0 if q < 0.0 else 0.0)")
    else:
        o(ind, "sw = 1.0 if q > 1.0 else (-1.0 if q < -1.0 else q)")
    if S.xd_mode:
        o(ind, f"a2 = {_dot([(P['G'][j], f'(nxd{j} - xd{j})') for j in range(nc) if P['G'][j] is not None])}")
    has_v = _has_v(S)
    has_d = _has_d(S)
    for i in range(m):
        t = [_prod(nzt("FM", i, j), f"xi{j}") for j in range(m) if nzt("FM", i, j) is not None]
        t += [_prod(nzt("FHC", i, j), f"x{j}") for j in range(n) if nzt("FHC", i, j) is not None]
        if S.xd_mode and nzt("FBoG", i) is not None:
            t.append(_prod(nzt("FBoG", i), "a2"))
        if has_v and P["Ho"][i] is not None:
            t.append(_prod(P["Ho"][i], "vk"))
        sw = f" + {nzt('FBoK', i)} * sw" if nzt("FBoK", i) is not None else ""
        o(ind, f"nxi{i} = {_tree(t)}{sw}")
    for i in range(n):
        t = [_prod(P["A"][i][j], f"x{j}") for j in range(n) if P["A"][i][j] is not None]
        t += [_prod(nzt("FBx", i, j), f"xi{j}") for j in range(m) if nzt("FBx", i, j) is not None]
        if S.xd_mode and nzt("FBG", i) is not None:
            t.append(_prod(nzt("FBG", i), "a2"))
        if has_d and P["B"][i] is not None:
            t.append(_prod(P["B"][i], "dk"))
        sw = f" + {nzt('FBK', i)} * sw" if nzt("FBK", i) is not None else ""
        o(ind, f"nx{i} = {_tree(t)}{sw}")
    # the flush as a (predicted, almost never taken) branch: no select on the dependency chain
    names = [f"nx{i}" for i in range(n)] + [f"nxi{i}" for i in range(m)]
    o(ind, "if " + " or ".join(f"abs({v}) < flush" for v in names) + ":")
    for v in names:
        o(ind + 1, f"{v} = 0.0 if abs({v}) < flush else {v}")
    # recorded series (off the chain), plain formulas as in the reference loop
    o(ind, f"y = {_dot([(P['C'][j], f'x{j}') for j in range(n) if P['C'][j] is not None])}")
    o(ind, "ym = y + vk" if has_v else "ym = y")
    if S.xd_mode:
        o(ind, f"sh = {_dot([(P['G'][j], f'(xd{j} - xi{j})') for j in range(nc) if P['G'][j] is not None])}")
    else:
        o(ind, f"sh = {_dot([(P['G'][j], f'(0.0 - xi{j})') for j in range(nc) if P['G'][j] is not None])}")
        o(ind, "a2 = 0.0")
    o(ind, f"a1 = {_dot([(P['gIA'][j], f'xi{j}') for j in range(nc) if P['gIA'][j] is not None])}")
    _law_outputs(S, o, ind, P)
    # u (plain formula) too: where it overflows, the reference loop's next state does
    o(ind, "acc = " + " + ".join([f"abs(nx{i})" for i in range(n)] + [f"abs(nxi{i})" for i in range(m)] + ["abs(u)"]))


def _names(S: Structure, lines: _Src, ind: int):
    """Load the constants into locals; return the name table (None for an exactly-zero entry)."""
    n, m, nc = S.n, S.m, S.nc
    masks = list(S.nz)
    idx = [0]
    table: dict = {}

    def take(name, shape):
        mask = masks.pop(0)
        size = int(np.prod(shape))
        names = []
        for q in range(size):
            if mask[q]:
                nm = f"c_{name}_{q}"
                lines(ind, f"{nm} = cst[{idx[0] + q}]")
                names.append(nm)
            else:
                names.append(None)
        idx[0] += size
        if len(shape) == 2:
            table[name] = [names[r * shape[1]:(r + 1) * shape[1]] for r in range(shape[0])]
        else:
            table[name] = names

    if not S.per_plant:
        take("A", (n, n))
        take("B", (n,))
        take("C", (n,))
    take("Aoh", (m, m))
    take("Bo", (m,))
    take("Ho", (m,))
    take("drow", (m,))
    take("dest", (m,))
    take("gIA", (nc,))
    take("G", (nc,))
    take("Aref", (nc, nc))
    take("Bref", (nc,))
    for q, (_, nf, nw, _) in enumerate(S.noise):
        take(f"N{q}A", (nf, nf))
        take(f"N{q}B", (nf, nw))
        take(f"N{q}C", (nf,))
        take(f"N{q}D", (nw,))
    if S.single:
        take("FM", (m, m))
        take("FHC", (m, n))
        take("FBoG", (m,))
        take("FBoK", (m,))
        take("FBx", (n, m))
        take("FBG", (n,))
        take("FBK", (n,))
        take("FGp", (nc,))
    base = idx[0]
    lines(ind, f"KK = cst[{base}]")
    lines(ind, f"INVGB = cst[{base + 1}]")
    lines(ind, f"INVPHI = cst[{base + 2}]")
    lines(ind, f"PHI = cst[{base + 3}]")
    return table


_RNG_CONST = [
    "U0 = np.uint64(0)", "U1 = np.uint64(1)", "U8 = np.uint64(8)", "U27 = np.uint64(27)", "U30 = np.uint64(30)",
    "U31 = np.uint64(31)", "U255 = np.uint64(255)", "UM1 = np.uint64(0xBF58476D1CE4E5B9)",
    "UM2 = np.uint64(0x94D049BB133111EB)", "UM52 = np.uint64(0xFFFFFFFFFFFFF)",
]


def _draws(S: Structure):
    """``(term q, input w, global draw index j)`` for every in-kernel normal of one step."""
    out, j = [], 0
    for q, (_, nf, nw, _) in enumerate(S.noise):
        for w in range(nw):
            out.append((q, w, j))
            j += 1
    return out


def _noise_rows(S: Structure, first: int):
    """Row offset of each term's filter states in the state block."""
    rows, r = [], first
    for (_, nf, _, _) in S.noise:
        rows.append(r)
        r += nf
    return rows, r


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


def _noise_terms(S: Structure, o: _Src, ind: int, P: dict, fst: str, wz: str, store):
    """Noise outputs ``dn``/``vn`` and filter updates for one trajectory.

    ``fst(q, i)``: expression of filter state i of term q; ``wz(j)``: normal j of this step;
    ``store(q, i, expr)``: emit the state update.
    """
    dn, vn = [], []
    draws = _draws(S)
    for q, (target, nf, nw, _) in enumerate(S.noise):
        ws = [wz(j) for (qq, w, j) in draws if qq == q]
        terms = [(P[f"N{q}C"][i], fst(q, i)) for i in range(nf) if P[f"N{q}C"][i] is not None]
        terms += [(P[f"N{q}D"][w], ws[w]) for w in range(nw) if P[f"N{q}D"][w] is not None]
        o(ind, f"nz{q} = {_dot(terms)}")
        (dn if target == 0 else vn).append(f"nz{q}")
        for i in range(nf):
            t = [(P[f"N{q}A"][i][j], fst(q, j)) for j in range(nf) if P[f"N{q}A"][i][j] is not None]
            t += [(P[f"N{q}B"][i][w], ws[w]) for w in range(nw) if P[f"N{q}B"][i][w] is not None]
            o(ind, f"nf{q}_{i} = {_dot(t)}")
        for i in range(nf):
            store(q, i, f"nf{q}_{i}")
    return dn, vn


def _has_d(S: Structure) -> bool:
    return bool(S.d_kind) or any(t[0] == 0 for t in S.noise)


def _has_v(S: Structure) -> bool:
    return bool(S.v_kind) or any(t[0] == 1 for t in S.noise)


def _source_batch(S: Structure) -> str:
    """Blocks of BLOCK trajectories; all per-trajectory data is block-major (``[block, row, lane]``).

    Inside a block every state row is ``Zb[i, 0:BLOCK]`` of one C-contiguous
    array, and the innermost loop runs over the lanes from 0, so numba emits
    no negative-index checks and LLVM vectorises the step across lanes.
    In-kernel noise: per step, one vectorised lane loop per normal draws the
    ziggurat fast path from the lanes' counter streams (``KEY[b, 2q]`` base,
    ``KEY[b, 2q + 1]`` gamma), the few rejected lanes are redrawn by the
    scalar :func:`dvsc.simulate._rng.zig_normal`; the shaping filters' states
    live in the state block beside the loop's.
    """
    n, m, nc = S.n, S.m, S.nc
    BL = BLOCK
    ox, oxi, oxd, osum = 0, n, n + m, n + m + nc
    frows, wrow = _noise_rows(S, osum + 7)  # rows wrow.. hold this step's normals (scratch)
    draws = _draws(S)
    o = _Src()
    o(0, "import numpy as np")
    o(0, "from numba import njit")
    if S.noise:
        o(0, "from numba.cpython.unsafe.numbers import trailing_zeros")
        o(0, "from dvsc.simulate._rng import WI, KI, zig_normal")
    o(0, "")
    o(0, f"@njit(cache=True, nogil=True, error_model='numpy', fastmath={FASTMATH!r})")
    o(0, "def kernel(b0, b1, cst, PM, Z, R, D, V, KEY, OY, OU, OSH, ODH, OD, OX, STATUS, N, k0, flush):")
    P = _names(S, o, 1)
    o(1, "INF = np.inf")
    if S.noise:
        for ln in _RNG_CONST:
            o(1, ln)
    o(1, "for b in range(b0, b1):")
    o(2, "Zb = Z[b]")
    if S.noise:
        o(2, "KEYb = KEY[b]")
    if S.per_plant:
        o(2, "PMb = PM[b]")
    if S.d_kind == 2:
        o(2, "Db = D[b]")
    if S.v_kind == 2:
        o(2, "Vb = V[b]")
    if S.r_kind == 2:
        o(2, "Rb = R[b]")
    if S.record >= 1:
        o(2, "OYb = OY[b]")
        o(2, "OUb = OU[b]")
        o(2, "OSHb = OSH[b]")
        o(2, "ODHb = ODH[b]")
        if any(t[0] == 0 for t in S.noise):
            o(2, "ODb = OD[b]")
    if S.record >= 2:
        o(2, "OXb = OX[b]")
    o(2, "for k in range(N):")
    o(3, "mon = 1.0 if k >= k0 else 0.0")
    if S.d_kind == 1:
        o(3, "dk0 = D[k, 0]")
    if S.v_kind == 1:
        o(3, "vk0 = V[k, 0]")
    if S.r_kind == 1:
        o(3, "rk = R[k, 0]")
    if S.r_kind == 0:
        o(3, "rk = 0.0")
    for (q, w, j) in draws:
        nw, off = S.noise[q][2], S.noise[q][3]
        o(3, f"c1 = np.uint64(k * {nw} + {w + off + 1})")
        o(3, "msk = U0")
        o(3, f"for t in range({BL}):")
        _zig_fast(o, 4, f"KEYb[{2 * q}, t]", f"KEYb[{2 * q + 1}, t]", "c1", f"Zb[{wrow + j}, t]")
        o(4, "msk |= (U1 << np.uint64(t)) if zbad else U0")
        o(3, "while msk != U0:  # the ~1.5 % of lanes the fast path rejected")
        o(4, "t = trailing_zeros(msk)")
        o(4, "msk &= msk - U1")
        o(4, f"Zb[{wrow + j}, t] = zig_normal(KEYb[{2 * q}, t], KEYb[{2 * q + 1}, t], c1 - U1)")
    # shaping filters: their own lane loop (vectorises on its own), outputs in the scratch rows
    drow, vrow = wrow + len(draws), wrow + len(draws) + 1
    if S.noise:
        o(3, f"for t in range({BL}):")
        for q, (_, nf, _, _) in enumerate(S.noise):
            for i in range(nf):
                o(4, f"f{q}_{i} = Zb[{frows[q] + i}, t]")
        for (q, w, j) in draws:
            o(4, f"w{j} = Zb[{wrow + j}, t]")
        dn, vn = _noise_terms(S, o, 4, P, lambda q, i: f"f{q}_{i}", lambda j: f"w{j}",
                              lambda q, i, e: o(4, f"Zb[{frows[q] + i}, t] = {e}"))
        if dn:
            o(4, f"Zb[{drow}, t] = " + " + ".join(dn))
        if vn:
            o(4, f"Zb[{vrow}, t] = " + " + ".join(vn))
    o(3, "nbad = 0")
    o(3, f"for t in range({BL}):")
    ind = 4
    for i in range(n):
        o(ind, f"x{i} = Zb[{ox + i}, t]")
    for i in range(m):
        o(ind, f"xi{i} = Zb[{oxi + i}, t]")
    if S.xd_mode:
        for i in range(nc):
            o(ind, f"xd{i} = Zb[{oxd + i}, t]")
    dparts, vparts = [], []
    if S.d_kind == 2:
        dparts.append("Db[k, t]")
    elif S.d_kind == 1:
        dparts.append("dk0")
    if S.v_kind == 2:
        vparts.append("Vb[k, t]")
    elif S.v_kind == 1:
        vparts.append("vk0")
    if any(t[0] == 0 for t in S.noise):
        dparts.append(f"Zb[{drow}, t]")
    if any(t[0] == 1 for t in S.noise):
        vparts.append(f"Zb[{vrow}, t]")
    if dparts:
        o(ind, "dk = " + " + ".join(dparts))
    if vparts:
        o(ind, "vk = " + " + ".join(vparts))
    if S.r_kind == 2:
        o(ind, "rk = Rb[k, t]")
    body = _Src()
    _body(S, body, ind, P, "t")
    import re

    o.lines += [re.sub(r"PM\[(\d+), t\]", lambda mm: f"PMb[{mm.group(1)}, t]", ln) for ln in body.lines]
    for i in range(n):
        o(ind, f"Zb[{ox + i}, t] = nx{i}")
    for i in range(m):
        o(ind, f"Zb[{oxi + i}, t] = nxi{i}")
    if S.xd_mode:
        for i in range(nc):
            o(ind, f"Zb[{oxd + i}, t] = nxd{i}")
    q = osum
    o(ind, "e = y - rk")
    o(ind, f"Zb[{q}, t] += mon * (e * e)")
    o(ind, "ae = mon * abs(e)")
    o(ind, f"s1 = Zb[{q + 1}, t]")
    o(ind, f"Zb[{q + 1}, t] = ae if ae > s1 else s1")
    o(ind, f"Zb[{q + 2}, t] += mon * (u * u)")
    o(ind, "au = mon * abs(u)")
    o(ind, f"s3 = Zb[{q + 3}, t]")
    o(ind, f"Zb[{q + 3}, t] = au if au > s3 else s3")
    o(ind, "ash = abs(sh)")
    o(ind, "outf = 1.0 if ash > PHI else 0.0")
    o(ind, f"Zb[{q + 4}, t] += mon * outf")
    o(ind, f"pv = Zb[{q + 6}, t]")
    o(ind, f"Zb[{q + 5}, t] += mon * (1.0 if (pv >= 0.0 and not (ash < pv)) else 0.0)")
    o(ind, f"Zb[{q + 6}, t] = ash if ash > PHI else -1.0")
    if S.record >= 1:
        o(ind, "OYb[k, t] = y")
        o(ind, "OUb[k, t] = u")
        o(ind, "OSHb[k, t] = sh")
        o(ind, "ODHb[k, t] = dh")
        if any(t[0] == 0 for t in S.noise):
            o(ind, "ODb[k, t] = dk")
    if S.record >= 2:
        for i in range(n):
            o(ind, f"OXb[k + 1, {ox + i}, t] = nx{i}")
        for i in range(m):
            o(ind, f"OXb[k + 1, {oxi + i}, t] = nxi{i}")
    o(ind, "nbad += 0 if acc < INF else 1")
    o(3, "if nbad > 0:")
    o(4, f"for t in range({BL}):")
    o(5, "a = " + " + ".join([f"abs(Zb[{ox + i}, t])" for i in range(n)] + [f"abs(Zb[{oxi + i}, t])" for i in range(m)]))
    o(5, "if not (a < INF):")
    o(6, "STATUS[b, t] = k + 1")
    o(4, "break")
    o(1, "return 0")
    return "\n".join(o.lines) + "\n"


def _source_single(S: Structure) -> str:
    n, m, nc = S.n, S.m, S.nc
    draws = _draws(S)
    o = _Src()
    o(0, "import numpy as np")
    o(0, "from numba import njit")
    if S.noise:
        o(0, "from numba.cpython.unsafe.numbers import trailing_zeros")
        o(0, "from dvsc.simulate._rng import WI, KI, zig_normal")
    o(0, "")
    o(0, f"@njit(cache=True, nogil=True, error_model='numpy', fastmath={FASTMATH!r})")
    o(0, "def kernel(cst, X0, XI0, XD0, R, XDIN, D, V, KEY, F0, OY, OYM, OU, OUC, ODH, OSH, OS, OD, OX, OXI, OXD, "
         "XF, N, flush):")
    P = _names(S, o, 1)
    o(1, "INF = np.inf")
    if S.noise:
        for ln in _RNG_CONST:
            o(1, ln)
        r = 0
        for q, (_, nf, _, _) in enumerate(S.noise):
            o(1, f"kb{q} = KEY[{2 * q}]")
            o(1, f"kg{q} = KEY[{2 * q + 1}]")
            for i in range(nf):
                o(1, f"f{q}_{i} = F0[{r}]")
                r += 1
    for i in range(n):
        o(1, f"x{i} = X0[{i}]")
    for i in range(m):
        o(1, f"xi{i} = XI0[{i}]")
    if S.xd_mode == 1:
        for i in range(nc):
            o(1, f"xd{i} = XD0[{i}]")
    elif S.xd_mode == 2:
        for i in range(nc):
            o(1, f"xd{i} = XDIN[0, {i}]")
    o(1, "status = -1")
    if S.noise:
        # normals for 64 steps at a time: vectorised fast path, rejected draws redone by
        # zig_normal outside the step loop (a call inside it would spill the loop's registers)
        o(1, f"WB = np.empty(({len(draws)}, 64))")
        o(1, "for kc in range(0, N, 64):")
        o(2, "ke = min(kc + 64, N)")
        for (q, w, j) in draws:
            nw, off = S.noise[q][2], S.noise[q][3]
            o(2, "msk = U0")
            o(2, "for i in range(ke - kc):")
            o(3, f"c1 = np.uint64((kc + i) * {nw} + {w + off + 1})")
            _zig_fast(o, 3, f"kb{q}", f"kg{q}", "c1", f"WB[{j}, i]")
            o(3, "msk |= (U1 << np.uint64(i)) if zbad else U0")
            o(2, "while msk != U0:")
            o(3, "i = trailing_zeros(msk)")
            o(3, "msk &= msk - U1")
            o(3, f"WB[{j}, i] = zig_normal(kb{q}, kg{q}, np.uint64((kc + i) * {nw} + {w + off}))")
        o(2, "for k in range(kc, ke):")
        ind = 3
        for (q, w, j) in draws:
            o(ind, f"w{j} = WB[{j}, k - kc]")
    else:
        o(1, "for k in range(N):")
        ind = 2
    o(ind, "rk = R[k]" if S.r_kind else "rk = 0.0")
    dparts = ["D[k]"] if S.d_kind else []
    vparts = ["V[k]"] if S.v_kind else []
    if S.noise:

        def store(q, i, e):
            pass

        dn, vn = _noise_terms(S, o, ind, P, lambda q, i: f"f{q}_{i}", lambda j: f"w{j}", store)
        dparts += dn
        vparts += vn
    o(ind, "dk = " + (" + ".join(dparts) if dparts else "0.0"))
    o(ind, "vk = " + (" + ".join(vparts) if vparts else "0.0"))
    if S.xd_mode == 2:
        # x_d(k+1) from the given array; the body's (empty) generator lines are dropped
        for i in range(nc):
            o(ind, f"nxd{i} = XDIN[k + 1, {i}]")
        src = _Src()
        _body_single(Structure(**{**S.__dict__, "xd_mode": 1}), src, ind, P)
        o.lines += [ln for ln in src.lines if not ln.strip().startswith("nxd")]
    else:
        _body_single(S, o, ind, P)
    names = {"y": ("OY", "y"), "y_meas": ("OYM", "ym"), "u": ("OU", "u"), "u_c": ("OUC", "uc"),
             "d_hat": ("ODH", "dh"), "s_hat": ("OSH", "sh"), "s": ("OS", "sT"), "d": ("OD", "dk")}
    for key in S.outs:
        arr, var = names[key]
        o(ind, f"{arr}[k] = {var}")
    for q, (_, nf, _, _) in enumerate(S.noise):
        for i in range(nf):
            o(ind, f"f{q}_{i} = nf{q}_{i}")
    for i in range(n):
        o(ind, f"x{i} = nx{i}")
    for i in range(m):
        o(ind, f"xi{i} = nxi{i}")
    if S.xd_mode:
        for i in range(nc):
            o(ind, f"xd{i} = nxd{i}")
    o(ind, "if not (acc < INF):")
    o(ind + 1, "status = k + 1")
    o(ind + 1, "break")
    if S.record >= 2:
        for i in range(n):
            o(ind, f"OX[k + 1, {i}] = x{i}")
        for i in range(m):
            o(ind, f"OXI[k + 1, {i}] = xi{i}")
        if S.xd_mode:
            for i in range(nc):
                o(ind, f"OXD[k + 1, {i}] = xd{i}")
    if S.noise:
        o(2, "if status >= 0:")
        o(3, "break")
    for i in range(n):
        o(1, f"XF[{i}] = x{i}")
    for i in range(m):
        o(1, f"XF[{n + i}] = xi{i}")
    o(1, "return status")
    return "\n".join(o.lines) + "\n"


_RNG_HASH: list[str] = []


def _rng_hash() -> str:
    """Hash of ``_rng.py``: numba's cache checks only the kernel's own file, not the
    ``zig_normal`` it calls, so the kernel key must change when the generator does."""
    if not _RNG_HASH:
        _RNG_HASH.append(hashlib.sha1(Path(__file__).with_name("_rng.py").read_bytes()).hexdigest()[:12])
    return _RNG_HASH[0]


_by_structure: dict = {}


def get_kernel(S: Structure):
    """The compiled kernel for structure ``S`` (generated, written, imported once)."""
    k = _by_structure.get(S)
    if k is not None:  # the source is a function of S alone: skip generating and hashing it again
        return k
    k = _get_kernel(S)
    _by_structure[S] = k
    return k


def _get_kernel(S: Structure):
    src = _source_single(S) if S.single else _source_batch(S)
    key = hashlib.sha1((_VERSION + _rng_hash() + src).encode()).hexdigest()[:20]
    if key in _loaded:
        return _loaded[key]
    d = _cache_dir()
    path = d / f"dvsc_k_{key}.py"
    if not path.exists() or path.read_text() != src:
        tmp = path.with_suffix(f".{os.getpid()}.tmp")
        tmp.write_text(src)
        os.replace(tmp, path)
    name = f"dvsc_generated_{key}"
    spec = importlib.util.spec_from_file_location(name, path)
    mod = importlib.util.module_from_spec(spec)
    sys.modules[name] = mod
    spec.loader.exec_module(mod)
    _loaded[key] = mod.kernel
    return mod.kernel
