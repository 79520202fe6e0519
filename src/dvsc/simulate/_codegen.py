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
kernels agree with the numpy reference to a few ulps of the largest term.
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
_VERSION = "6"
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


def _mask(a: np.ndarray) -> tuple:
    return tuple(bool(v) for v in (np.asarray(a) != 0).ravel())


def const_vector(L, Aref, Bref, per_plant: bool) -> tuple[np.ndarray, tuple]:
    """The flat constant vector and the nonzero masks for ``L`` (a LoopArrays)."""
    parts = []
    if not per_plant:
        parts += [L.Ap.ravel(), L.Bp.ravel(), L.Cp.ravel()]
    parts += [L.Aoh.ravel(), L.Bo, L.Ho, L.d_row, L.d_row_est, L.gIA, L.G, Aref.ravel(), Bref,
              np.array([L.K, 1.0 / L.GB, 1.0 / L.phi, L.phi])]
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
    o(ind, "ym = y + vk" if S.v_kind else "ym = y")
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
    o(ind, "uc = (a1 + a2 + KK * sw) * INVGB")
    o(ind, f"u = uc - ({_dot([(P['drow'][j], f'xi{j}') for j in range(m) if keep('drow', j)])})")
    o(ind, f"dh = {_dot([(P['dest'][j], f'xi{j}') for j in range(m) if keep('dest', j)])}")
    if S.n == S.nc:
        if S.xd_mode:
            o(ind, f"sT = {_dot([(P['G'][j], f'(xd{j} - x{j})') for j in range(nc) if keep('G', j)])}")
        else:
            o(ind, f"sT = {_dot([(P['G'][j], f'(0.0 - x{j})') for j in range(nc) if keep('G', j)])}")
    else:
        o(ind, "sT = np.nan")
    o(ind, "ud = u + dk" if S.d_kind else "ud = u")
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
    base = idx[0]
    lines(ind, f"KK = cst[{base}]")
    lines(ind, f"INVGB = cst[{base + 1}]")
    lines(ind, f"INVPHI = cst[{base + 2}]")
    lines(ind, f"PHI = cst[{base + 3}]")
    return table


def _source_batch(S: Structure) -> str:
    """Blocks of BLOCK trajectories; all per-trajectory data is block-major (``[block, row, lane]``).

    Inside a block every state row is ``Zb[i, 0:BLOCK]`` of one C-contiguous
    array, and the innermost loop runs over the lanes from 0, so numba emits
    no negative-index checks and LLVM vectorises the step across lanes.
    """
    n, m, nc = S.n, S.m, S.nc
    BL = BLOCK
    ox, oxi, oxd, osum = 0, n, n + m, n + m + nc
    o = _Src()
    o(0, "import numpy as np")
    o(0, "from numba import njit")
    o(0, "")
    o(0, f"@njit(cache=True, nogil=True, error_model='numpy', fastmath={FASTMATH!r})")
    o(0, "def kernel(b0, b1, cst, PM, Z, R, D, V, OY, OU, OSH, ODH, OX, STATUS, N, k0, flush):")
    P = _names(S, o, 1)
    o(1, "INF = np.inf")
    o(1, "for b in range(b0, b1):")
    o(2, "Zb = Z[b]")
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
    if S.record >= 2:
        o(2, "OXb = OX[b]")
    o(2, "for k in range(N):")
    o(3, "mon = 1.0 if k >= k0 else 0.0")
    if S.d_kind == 1:
        o(3, "dk = D[k, 0]")
    if S.v_kind == 1:
        o(3, "vk = V[k, 0]")
    if S.r_kind == 1:
        o(3, "rk = R[k, 0]")
    if S.r_kind == 0:
        o(3, "rk = 0.0")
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
    if S.d_kind == 2:
        o(ind, "dk = Db[k, t]")
    if S.v_kind == 2:
        o(ind, "vk = Vb[k, t]")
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
    o = _Src()
    o(0, "import numpy as np")
    o(0, "from numba import njit")
    o(0, "")
    o(0, f"@njit(cache=True, nogil=True, error_model='numpy', fastmath={FASTMATH!r})")
    o(0, "def kernel(cst, X0, XI0, XD0, R, XDIN, D, V, OY, OYM, OU, OUC, ODH, OSH, OS, OX, OXI, OXD, XF, N, flush):")
    P = _names(S, o, 1)
    o(1, "INF = np.inf")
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
    o(1, "for k in range(N):")
    ind = 2
    o(ind, "rk = R[k]" if S.r_kind else "rk = 0.0")
    o(ind, "dk = D[k]" if S.d_kind else "dk = 0.0")
    o(ind, "vk = V[k]" if S.v_kind else "vk = 0.0")
    if S.xd_mode == 2:
        # x_d(k+1) from the given array; the body's (empty) generator lines are dropped
        for i in range(nc):
            o(ind, f"nxd{i} = XDIN[k + 1, {i}]")
        src = _Src()
        _body(Structure(**{**S.__dict__, "xd_mode": 1}), src, ind, P, None)
        o.lines += [ln for ln in src.lines if not ln.strip().startswith("nxd")]
    else:
        _body(S, o, ind, P, None)
    o(ind, "OY[k] = y")
    o(ind, "OYM[k] = ym")
    o(ind, "OU[k] = u")
    o(ind, "OUC[k] = uc")
    o(ind, "ODH[k] = dh")
    o(ind, "OSH[k] = sh")
    o(ind, "OS[k] = sT")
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
    for i in range(n):
        o(1, f"XF[{i}] = x{i}")
    for i in range(m):
        o(1, f"XF[{n + i}] = xi{i}")
    o(1, "return status")
    return "\n".join(o.lines) + "\n"


def get_kernel(S: Structure):
    """The compiled kernel for structure ``S`` (generated, written, imported once)."""
    src = _source_single(S) if S.single else _source_batch(S)
    key = hashlib.sha1((_VERSION + src).encode()).hexdigest()[:20]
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
