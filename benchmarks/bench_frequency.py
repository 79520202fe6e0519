"""Benchmark: singular values of many discrete designs at many frequencies.

Issue 4, item 6. Two families of 50 seeded random stable discrete designs
(ts = 1e-3 s): 4 states (1 input, 1 output) and 14 states (2 inputs,
2 outputs), each at 700 log-spaced frequencies from 1e-1 rad/s to just
below the Nyquist frequency. dvsc's batched Hessenberg evaluator
(``dvsc.analysis.sigma_batch``, one call per family) against python-control's
``singular_values_response`` (one call per design), measured in the same
run on the same systems. Each side gets one untimed warm-up call (numba
loads its compiled kernel from the cache, python-control builds its
objects); the reported time is the best of ``--repeat`` timed runs.

Agreement: ``max |sigma_dvsc - sigma_pc| / sigma_max`` over every design,
frequency and singular value (normwise relative per frequency).

The last line printed is one JSON object with keys ``dvsc_s``,
``python_control_s``, ``ratio`` (python-control time / dvsc time) and
``max_rel_diff``.
"""

from __future__ import annotations

import argparse
import json
import time

import control
import numpy as np

from dvsc.analysis import sigma_batch

TS = 1e-3
N_DESIGNS = 50
N_FREQ = 700


def designs(rng: np.random.Generator, n: int, p: int, m: int, count: int):
    A = rng.standard_normal((count, n, n))
    rad = np.abs(np.linalg.eigvals(A)).max(axis=1)
    A /= (rad * rng.uniform(1.02, 1.5, count))[:, None, None]
    B = rng.standard_normal((count, n, m))
    C = rng.standard_normal((count, p, n))
    D = np.zeros((count, p, m))
    return A, B, C, D


def run_dvsc(families, w):
    return [sigma_batch(A, B, C, D, w, dt=TS) for (A, B, C, D) in families]


def run_pc(families, w):
    out = []
    for A, B, C, D in families:
        svs = []
        for k in range(A.shape[0]):
            sys = control.ss(A[k], B[k], C[k], D[k], TS)
            r = control.singular_values_response(sys, w)
            svs.append(np.asarray(r.magnitude).reshape(-1, w.size).T)
        out.append(np.stack(svs))
    return out


def best_time(fn, repeat):
    best = np.inf
    result = None
    for _ in range(repeat):
        t0 = time.perf_counter()
        result = fn()
        best = min(best, time.perf_counter() - t0)
    return best, result


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--repeat", type=int, default=5)
    ap.add_argument("--seed", type=int, default=2000)
    args = ap.parse_args()
    rng = np.random.default_rng(args.seed)
    families = [designs(rng, 4, 1, 1, N_DESIGNS), designs(rng, 14, 2, 2, N_DESIGNS)]
    w = np.logspace(-1, np.log10(0.999 * np.pi / TS), N_FREQ)

    t0 = time.perf_counter()
    run_dvsc(families, w)
    first = time.perf_counter() - t0
    run_pc([tuple(x[:1] for x in f) for f in families], w)  # warm-up

    t_dvsc, sv_dvsc = best_time(lambda: run_dvsc(families, w), args.repeat)
    t_pc, sv_pc = best_time(lambda: run_pc(families, w), args.repeat)

    max_rel = 0.0
    for name, a, b in zip(("4-state SISO", "14-state 2x2"), sv_dvsc, sv_pc):
        rel = float(np.max(np.abs(a - b) / b[..., :1]))
        max_rel = max(max_rel, rel)
        print(f"{name}: {a.shape[0]} designs x {a.shape[1]} frequencies, max rel diff {rel:.2e}")
    print(f"dvsc first call (includes loading the compiled kernel): {first:.3f} s")
    print(f"dvsc sigma_batch:                    {t_dvsc:.4f} s (best of {args.repeat})")
    print(f"python-control singular_values_response: {t_pc:.4f} s (best of {args.repeat})")
    print(f"ratio (python-control / dvsc): {t_pc / t_dvsc:.1f}x")
    print(
        json.dumps(
            {
                "dvsc_s": round(t_dvsc, 6),
                "python_control_s": round(t_pc, 6),
                "ratio": round(t_pc / t_dvsc, 2),
                "max_rel_diff": max_rel,
            }
        )
    )


if __name__ == "__main__":
    main()
