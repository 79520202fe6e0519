"""Benchmark: the cost of a checked ``dlqr`` (solve + double-double refinement + certification).

Plants (all discrete, ``Q = rho C'C``, ``R = 1``): the Chapter 5 drive
(4 states, listing C.1 at ts = 40 us, rho = 1e14), the RHP-zero demo drive of
``examples/rhp_zero.toml`` (its design model, rho = 1e6 relative to its gain),
the resonant drive of ``examples/resonant_drive.toml`` (17 design states) and a
seeded random stable 32-state plant. Each call is timed by CPU time
(``time.process_time``), best of ``--repeat``; with ``--compare MODULE_DIR``
the same calls run in a child process with ``PYTHONPATH=MODULE_DIR`` first (an
older copy of ``dvsc``), alternating with this tree's, so that both are
measured under the same load. ``--profile NAME`` prints a cProfile of one plant.

The last line printed is one JSON object: per plant ``ms`` (and ``ms_compare``),
the residual and forward error reported, and ``loadavg``.
"""

from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]


def plants() -> dict:
    """Name -> (A, B, Q, R) of the benchmark problems."""
    from dvsc.models import disk_drive_plant_discrete

    out = {}
    Pd = disk_drive_plant_discrete()
    A, B, C = (np.asarray(x, float) for x in (Pd.A, Pd.B, Pd.C))
    out["chapter5 (4 states)"] = (A, B, 1e14 * C.T @ C, np.eye(1))
    from dvsc.project.api import check_file

    for name in ("rhp_zero.toml", "resonant_drive.toml"):
        p = check_file(ROOT / "examples" / name).plant
        A, B, C = p.A, p.B, p.C
        g = float(np.linalg.norm(C @ np.linalg.pinv(np.eye(A.shape[0]) - A + 1e-9 * np.eye(A.shape[0])) @ B)) or 1.0
        out[f"{name} ({A.shape[0]} states)"] = (A, B, 1e6 / g**2 * C.T @ C + 1e-9 * np.eye(A.shape[0]), np.eye(1))
    rng = np.random.default_rng(32)
    A = rng.standard_normal((32, 32))
    A *= 0.97 / np.max(np.abs(np.linalg.eigvals(A)))
    B = rng.standard_normal((32, 2))
    C = rng.standard_normal((2, 32))
    out["random (32 states, 2 inputs)"] = (A, B, C.T @ C, np.eye(2))
    return out


def time_all(repeat: int) -> dict:
    from dvsc.lti import dlqr

    res = {}
    for name, (A, B, Q, R) in plants().items():
        r = dlqr(A, B, Q, R)  # warm up
        best = np.inf
        for _ in range(repeat):
            t = time.process_time()
            r = dlqr(A, B, Q, R)
            best = min(best, time.process_time() - t)
        res[name] = {"ms": round(best * 1e3, 3), "residual": r.residual, "forward_error": r.forward_error,
                     "newton_steps": r.newton_steps, "method": r.method}
    return res


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeat", type=int, default=7)
    ap.add_argument("--rounds", type=int, default=3, help="alternations with --compare")
    ap.add_argument("--compare", default=None, help="a directory holding an older dvsc package")
    ap.add_argument("--profile", default=None, help="print a cProfile of the plant whose name starts so")
    ap.add_argument("--child", action="store_true", help=argparse.SUPPRESS)
    args = ap.parse_args()
    if args.child:
        print(json.dumps(time_all(args.repeat)))
        return 0
    if args.profile:
        import cProfile
        import pstats

        from dvsc.lti import dlqr

        A, B, Q, R = next(v for k, v in plants().items() if k.startswith(args.profile))
        dlqr(A, B, Q, R)
        cProfile.runctx("for _ in range(10): dlqr(A, B, Q, R)", globals(), {"dlqr": dlqr, "A": A, "B": B, "Q": Q,
                                                                               "R": R}, "/tmp/bench_riccati.prof")
        pstats.Stats("/tmp/bench_riccati.prof").sort_stats("cumulative").print_stats(30)
        return 0
    env = dict(os.environ, OPENBLAS_NUM_THREADS="1")

    def child(path: str | None) -> dict:
        e = dict(env, PYTHONPATH=path) if path else env
        out = subprocess.run([sys.executable, __file__, "--child", "--repeat", str(args.repeat)], env=e,
                             capture_output=True, text=True, check=True)
        return json.loads(out.stdout.strip().splitlines()[-1])

    now: dict = {}
    old: dict = {}
    for _ in range(args.rounds if args.compare else 1):
        for target, path in ((now, None), (old, args.compare)) if args.compare else ((now, None),):
            got = child(path)
            for k, v in got.items():
                if k not in target or v["ms"] < target[k]["ms"]:
                    target[k] = v
    print(f"{'plant':32s} {'ms':>8s}" + (f" {'before ms':>10s} {'speedup':>8s}" if old else "")
          + f" {'residual':>9s} {'fwd err':>9s}")
    for k, v in now.items():
        line = f"{k:32s} {v['ms']:8.2f}"
        if old:
            line += f" {old[k]['ms']:10.2f} {old[k]['ms'] / v['ms']:7.2f}x"
            v["ms_compare"] = old[k]["ms"]
        print(line + f" {v['residual']:9.1e} {v['forward_error']:9.1e}")
    print(json.dumps({"plants": now, "loadavg": os.getloadavg()}))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
