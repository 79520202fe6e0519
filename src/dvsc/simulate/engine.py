"""Run a :class:`~dvsc.simulate.program.Program`: choose the kernel, allocate, run, unpack.

Two kernel families: unrolled code generated per pattern (:mod:`._codegen`,
fast, compile time grows with the number of terms) for loops of up to
:data:`UNROLL_MAX_TERMS` multiply-adds per step, and the loop-based kernels
of :mod:`._generic` (compiled once per machine, any size) above. Recorded
series and state recording are run-time arguments of both.
"""

from __future__ import annotations

import os
from concurrent.futures import ThreadPoolExecutor
from dataclasses import dataclass

import numpy as np

from . import _codegen as cg
from ._kcache import load_source
from .program import Program, fold

__all__ = ["UNROLL_MAX_TERMS", "run_single", "run_batch", "SingleOut", "BatchOut", "kernel_kind"]

#: Largest number of multiply-adds per step compiled as unrolled code. Measured on the 2-core machine
#: (steps per CPU-s, dense random loops with white input noise): unrolled vs loop-based kernels run
#: 4.5e7 vs 8.6e6 (single) and 7.0e7 vs 4.3e7 (batched) at 43 terms, 1.3e7 vs 3.6e6 and 1.9e7 vs 1.7e7
#: at 355 / 211 terms; an unrolled kernel compiles in ~1 CPU-s + ~0.01 CPU-s per term (4 CPU-s at 355),
#: the loop-based ones once per machine (~2-3 CPU-s for any size). The Chapter 5 loop: 77-117 terms.
UNROLL_MAX_TERMS = int(os.environ.get("DVSC_UNROLL_MAX_TERMS", "400"))

_patterns: dict = {}


def _kernel(pattern: tuple, make, entry: str = "kernel"):
    k = _patterns.get((pattern, entry))
    if k is None:
        k = load_source(make(pattern), entry)
        _patterns[(pattern, entry)] = k
    return k


def kernel_kind(p: Program, *, single: bool, folded=None) -> str:
    """``"unrolled"`` or ``"generic"``: which kernel family runs ``p`` (``folded``: ``fold(p)`` if known)."""
    terms = (fold(p) if folded is None else folded).terms() if single else p.terms()
    return "unrolled" if terms <= UNROLL_MAX_TERMS else "generic"


def _csr(M: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    rows, cols = np.nonzero(M)
    ptr = np.zeros(M.shape[0] + 1, np.int64)
    np.add.at(ptr, rows + 1, 1)
    return np.cumsum(ptr), cols.astype(np.int64), np.ascontiguousarray(M[rows, cols], float)


def _guard_mask(p: Program) -> np.ndarray:
    """``Program.guarded`` as a boolean mask over ``z = [x; c]``."""
    m = np.zeros(p.n + p.nc, np.bool_)
    m[list(p.guarded)] = True
    return m


def _draw_arrays(p: Program):
    d = np.array(p.draws, np.int64).reshape(-1, 3)
    return (np.ascontiguousarray(d[:, 0]), np.ascontiguousarray(d[:, 1]), np.ascontiguousarray(d[:, 2]))


@dataclass
class SingleOut:
    series: dict  # name -> (N,) array for the recorded names
    Z: np.ndarray | None  # (N + 1, n + nc) states, or None
    z_final: np.ndarray
    status: int
    kind: str


def run_single(p: Program, IN: np.ndarray, KEY: np.ndarray, z0: np.ndarray, names: tuple, record_states: bool,
               N: int, flush: float) -> SingleOut:
    """One trajectory of ``N`` steps; ``IN`` (N, nis); ``KEY`` stream keys (2 per in-kernel term)."""
    nz = p.n + p.nc
    IN = np.ascontiguousarray(IN, float).reshape(N, p.nis) if p.nis else np.zeros((1, 1))
    KEY = np.ascontiguousarray(KEY, np.uint64) if KEY.size else np.zeros(1, np.uint64)
    z0 = np.ascontiguousarray(z0, float)
    ZF = np.empty(nz)
    OZ = np.empty((N + 1, nz)) if record_states else np.empty((1, nz))
    if record_states:
        OZ[0] = z0
    F = fold(p)
    kind = kernel_kind(p, single=True, folded=F)
    if kind == "unrolled":
        OUT = np.empty((max(len(names), 1), N + 1))
        row = {nm: r for r, nm in enumerate(names)}
        RECROW = np.array([row.get(s, -1) for s in F.series], np.int64)
        kern = _kernel(cg.single_pattern(F, p.draws), cg.single_source)
        status = kern(cg.single_values(F), IN, KEY, z0, OUT, RECROW, OZ, ZF, N, float(flush))
        series = {nm: OUT[r, :N] for nm, r in row.items()}
    else:
        # numba (0.4 s import, measured with -X importtime) only when a large loop is run
        from ._generic import dims, run_single as gen

        OUT = np.empty((max(len(names), 1), N))
        RECI = np.array([p.record[nm] for nm in names], np.int64)
        Rp, Rc, Rv = _csr(p.R)
        Ap_, Acc, Acv = _csr(p.Ac)
        PCp, PCc, PCv = _csr(p.PC)
        XUp, XUc, XUv = _csr(np.hstack([p.Ap, p.PB.T]))
        DRQ, DRM, DRO = _draw_arrays(p)
        status = gen(dims(p, len(names)), Rp, Rc, Rv, Ap_, Acc, Acv, PCp, PCc, PCv, XUp, XUc, XUv,
                     np.array(p.pin, np.int64), IN, DRQ, DRM, DRO, KEY, z0, OUT, RECI, OZ, ZF, _guard_mask(p), N,
                     float(flush))
        series = {nm: OUT[r] for r, nm in enumerate(names)}
    return SingleOut(series, OZ if record_states else None, ZF, int(status), kind)


@dataclass
class BatchOut:
    series: dict  # name -> (T, N)
    Z: np.ndarray | None  # (T, N + 1, n + nc)
    z_final: np.ndarray  # (T, n + nc)
    summary: np.ndarray  # (T, 9)
    status: np.ndarray  # (T,)
    kind: str


def blocks(a: np.ndarray, T: int) -> np.ndarray:
    """(T, ...) per trajectory -> block-major (nb, ..., BLOCK); padded lanes repeat the last trajectory."""
    BL = cg.BLOCK
    nb = (T + BL - 1) // BL
    pad = np.minimum(np.arange(nb * BL), T - 1)
    a = np.asarray(a)[pad].reshape((nb, BL) + np.shape(a)[1:])
    return np.ascontiguousarray(np.moveaxis(a, 1, -1))


def unblock(a: np.ndarray, T: int) -> np.ndarray:
    """Block-major (nb, ..., BLOCK) -> (T, ...)."""
    a = np.moveaxis(a, -1, 1)
    return a.reshape((-1,) + a.shape[2:])[:T]


def _run_blocks(kern, nb: int, args: tuple, threads: int) -> None:
    """Split the ``nb`` blocks over threads (the kernels release the GIL)."""
    threads = max(1, min(int(threads), nb))
    if threads == 1:
        kern(0, nb, *args)
        return
    # interleaved chunks so that a slow (diverging, early-stopping) region does not idle a thread
    chunk = max(1, min(64, nb // (4 * threads) or 1))
    bounds = [(b, min(nb, b + chunk)) for b in range(0, nb, chunk)]
    with ThreadPoolExecutor(max_workers=threads) as ex:
        list(ex.map(lambda ab: kern(ab[0], ab[1], *args), bounds))


def run_batch(p: Program, T: int, plants: tuple | None, INS, INL, LC, KEY, z0: np.ndarray, names: tuple,
              record_states: bool, N: int, k0: int, flush: float, phi: float, threads: int) -> BatchOut:
    """``T`` trajectories. ``plants``: ``(PC, Ap, PB)`` stacked per trajectory, or None (``p``'s plant);
    ``INS`` (N, nis); ``INL`` (T, N, nil); ``LC`` (T, nlc); ``KEY`` (T, 2 terms); ``z0`` (T, n + nc)."""
    BL = cg.BLOCK
    nb = (T + BL - 1) // BL
    nz = p.n + p.nc
    INS = np.ascontiguousarray(INS, float) if p.nis else np.zeros((1, 1))
    INLb = blocks(INL, T) if p.nil else np.zeros((1, 1, 1, 1))
    LCb = blocks(LC, T) if p.nlc else np.zeros((1, 1, 1))
    KEYb = blocks(KEY, T) if p.draws else np.zeros((1, 1, 1), np.uint64)
    status = np.full((nb, BL), -1, np.int64)
    OUT = np.empty((nb, len(names), N + 1, BL)) if names else np.empty((1, 1, 1, BL))
    OZ = np.empty((nb, N + 1, nz, BL)) if record_states else np.empty((1, 1, nz, BL))
    per_plant = plants is not None
    PC, Ap, PB = plants if per_plant else (p.PC, p.Ap, p.PB)
    kind = kernel_kind(p, single=False)
    if kind == "unrolled":
        pm = cg.plant_masks(PC, Ap, PB)
        pat = cg.batch_pattern(p, per_plant, pm)
        Z = np.zeros((T, cg.batch_rows(pat)))
        Z[:, :nz] = z0
        Z[:, nz + 6] = -1.0
        Zb = blocks(Z, T)
        if record_states:
            OZ[:, 0] = Zb[:, :nz]
        if per_plant:
            sel = [np.asarray(a)[:, np.asarray(m, bool)] for a, m in zip((PC, Ap, PB), pm)]
            PM = blocks(np.concatenate(sel, axis=1), T)
        else:
            PM = np.zeros((1, 1, 1))
        rec = sorted(p.record.values())
        row = {p.record[nm]: r for r, nm in enumerate(names)}
        RECROW = np.array([row.get(i, -1) for i in rec], np.int64)
        kern = _kernel(pat, cg.batch_source, "kernel" if names else "kernel0")
        args = (cg.batch_values(p, per_plant, phi), PM, INS, INLb, LCb, KEYb, Zb.reshape(nb, -1), OUT, RECROW, OZ,
                status, N, int(k0), float(flush))
    else:
        # numba (0.4 s import, measured with -X importtime) only when a large loop is run
        from ._generic import dims, run_batch as gen

        Z = np.zeros((T, nz + cg.SUMMARY_ROWS))
        Z[:, :nz] = z0
        Z[:, nz + 6] = -1.0
        Zb = blocks(Z, T)
        if record_states:
            OZ[:, 0] = Zb[:, :nz]
        Rp, Rc, Rv = _csr(p.R)
        Ap_, Acc, Acv = _csr(p.Ac)
        pat_pc = np.any(np.asarray(PC) != 0, axis=0) if per_plant else p.PC != 0
        XU = np.concatenate([np.asarray(Ap), np.swapaxes(np.asarray(PB), -1, -2)], axis=-1)
        pat_xu = np.any(XU != 0, axis=0) if per_plant else XU != 0
        PCp, PCc, _ = _csr(pat_pc.astype(float))
        XUp, XUc, _ = _csr(pat_xu.astype(float))
        if per_plant:
            PCv = blocks(np.asarray(PC)[:, pat_pc], T)
            XUv = blocks(XU[:, pat_xu], T)
        else:
            PCv = np.ascontiguousarray(np.broadcast_to(p.PC[pat_pc][None, :, None], (1, int(pat_pc.sum()), BL)))
            XUv = np.ascontiguousarray(np.broadcast_to(XU[pat_xu][None, :, None], (1, int(pat_xu.sum()), BL)))
        DRQ, DRM, DRO = _draw_arrays(p)
        RECI = np.array([p.record[nm] for nm in names], np.int64)
        SUMI = np.array([p.summary.get(k, -1) for k in ("e", "u", "sh", "pes")], np.int64)
        kern = gen
        args = (dims(p, len(names)), Rp, Rc, Rv, Ap_, Acc, Acv, PCp, PCc, PCv, XUp, XUc, XUv,
                np.array(p.pin, np.int64), INS, INLb, LCb, DRQ, DRM, DRO, KEYb, Zb, OUT, RECI, OZ, SUMI, status,
                _guard_mask(p), N, int(k0), float(flush), float(phi))
    _run_blocks(kern, nb, args, threads)
    Zt = unblock(Zb, T)
    series = {nm: unblock(OUT[:, r, :N], T) for r, nm in enumerate(names)}
    return BatchOut(series, unblock(OZ, T) if record_states else None, Zt[:, :nz].copy(),
                    Zt[:, nz:nz + cg.SUMMARY_ROWS].copy(), unblock(status, T), kind)
