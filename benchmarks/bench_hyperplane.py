"""Benchmark: the constrained LQR-hyperplane weight (Section 2.4.2) by dvsc vs the same problem in cvxpy.

Problem instances: the Chapter 5 plant (n = 4, alpha = -0.92, Qd = rho C'C for
rho in {1e14, 1e16, 1e17}) and random single-input n = 8 plants. For each
instance:

* dvsc: :func:`dvsc.design.nearest_weight` (``method="constrained"``) from
  ``(A, B, Qd, alpha)``: scaling, constraint, metric coordinates, the dual
  Newton solve and the polish, i.e. everything up to ``Q``;
* cvxpy: the same convex problem ``min ||X - Xd||_F s.t. X >= 0, <W, X> = c``
  in the same metric coordinates (:func:`dvsc.design.weight_problem`, built
  outside the timed region, which favours cvxpy), normalised to
  ``||Xd||_F = ||W||_F = 1`` so that the solver sees well-scaled data
  (the raw Chapter 5 data span 1e-8..1e10 and Clarabel fails on them), with
  Clarabel's tolerances tightened to 1e-10 (at 1e-12 and beyond it reports
  "inaccurate" or fails). Timed: ``Problem.solve`` (canonicalisation + solve).

The answers are compared in the same normalised coordinates:
``max |X_dvsc - X_cvxpy| / max |X_cvxpy|``. Printed: per-instance times and
differences, both medians, the ratio, and as the last line one JSON object
``{"dvsc_s", "cvxpy_s", "ratio", "max_rel_diff", ...}``.

Run: ``.venv/bin/python benchmarks/bench_hyperplane.py [--reps 7] [--random 8]``.
"""

from __future__ import annotations

import argparse
import json
import statistics
import time
import warnings

import numpy as np


def _instances(n_random: int, seed: int):
    from dvsc.models import disk_drive_plant_discrete

    s = disk_drive_plant_discrete()
    A, B, C = (np.asarray(m, dtype=float) for m in (s.A, s.B, s.C))
    for rho in (1e14, 1e16, 1e17):
        yield f"chapter5 rho={rho:g}", A, B, rho * C.T @ C, -0.92
    rng = np.random.default_rng(seed)
    made = 0
    while made < n_random:
        n = 8
        A = rng.standard_normal((n, n)) / np.sqrt(n)
        B = rng.standard_normal((n, 1))
        M = rng.standard_normal((n, int(rng.integers(2, n + 1))))
        alpha = float(rng.uniform(0.1, 0.95) * rng.choice([-1, 1]))
        ev = np.linalg.eigvals(A)
        Ct = np.column_stack([np.linalg.matrix_power(A, k) @ B[:, 0] for k in range(n)])
        if min(np.min(np.abs(ev - alpha)), np.min(np.abs(ev - 1 / alpha))) < 1e-2 or np.linalg.cond(Ct) > 1e5:
            continue
        made += 1
        yield f"random n=8 #{made}", A, B, M @ M.T, alpha


def _cvxpy_problem(Xh, Wh, ch):
    import cvxpy as cp

    n = Xh.shape[0]
    X = cp.Variable((n, n), symmetric=True)
    prob = cp.Problem(cp.Minimize(cp.sum_squares(X - Xh)), [X >> 0, cp.trace(Wh @ X) == ch])
    return prob, X


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--reps", type=int, default=7, help="timed repetitions per instance (median taken)")
    ap.add_argument("--random", type=int, default=8, help="number of random n = 8 plants")
    ap.add_argument("--seed", type=int, default=2024)
    args = ap.parse_args()

    import cvxpy as cp

    from dvsc.design import nearest_psd_on_hyperplane, nearest_weight, weight_problem

    opts = dict(solver="CLARABEL", tol_gap_abs=1e-10, tol_gap_rel=1e-10, tol_feas=1e-10, max_iter=500)
    print(f"cvxpy {cp.__version__}, solver CLARABEL, tolerances 1e-10; {args.reps} reps per instance")
    print(f"{'instance':<22} {'dvsc [ms]':>10} {'cvxpy [ms]':>11} {'ratio':>7} {'rel diff':>10}  status")
    t_d, t_c, diffs, rows = [], [], [], []
    for name, A, B, Qd, alpha in _instances(args.random, args.seed):
        nearest_weight(A, B, Qd, alpha, method="constrained")  # warm-up
        td = []
        for _ in range(args.reps):
            t0 = time.perf_counter()
            ws = nearest_weight(A, B, Qd, alpha, method="constrained")
            td.append(time.perf_counter() - t0)
        # the same problem, in the same metric coordinates, normalised for the SDP solver
        wp = weight_problem(A, B, Qd, alpha)
        wn = np.linalg.norm(wp.W)
        s = max(np.linalg.norm(wp.Xd), abs(wp.c) / wn)
        Xh, Wh, ch = wp.Xd / s, wp.W / wn, wp.c / (wn * s)
        Xdv = (wp.L_s.T @ (ws.Q * wp.T[:, None] * wp.T[None, :]) @ wp.L_s) / s  # dvsc's answer, same coordinates
        core = nearest_psd_on_hyperplane(Xh, Wh, ch).X  # (and the un-polished core solution)
        tc, status = [], ""
        for _ in range(args.reps):
            prob, X = _cvxpy_problem(Xh, Wh, ch)
            with warnings.catch_warnings():
                warnings.simplefilter("ignore")
                t0 = time.perf_counter()
                prob.solve(**opts)
                tc.append(time.perf_counter() - t0)
            status = prob.status
        Xc = X.value
        diff = float(np.max(np.abs(Xdv - Xc)) / np.max(np.abs(Xc)))
        diff_core = float(np.max(np.abs(core - Xc)) / np.max(np.abs(Xc)))
        md, mc = statistics.median(td), statistics.median(tc)
        t_d.extend(td)
        t_c.extend(tc)
        diffs.append(diff)
        obj_d, obj_c = np.linalg.norm(Xdv - Xh), np.linalg.norm(Xc - Xh)
        rows.append({"instance": name, "dvsc_s": md, "cvxpy_s": mc, "rel_diff": diff, "rel_diff_core": diff_core,
                     "status": status, "obj_dvsc": obj_d, "obj_cvxpy": obj_c,
                     "con_dvsc": abs(np.sum(Wh * Xdv) - ch), "con_cvxpy": abs(np.sum(Wh * Xc) - ch)})
        print(f"{name:<22} {md * 1e3:10.3f} {mc * 1e3:11.3f} {mc / md:7.1f} {diff:10.2e}  {status}"
              f" (obj dvsc {obj_d:.12g}, cvxpy {obj_c:.12g})")
    dvsc_s = statistics.median(t_d)
    cvxpy_s = statistics.median(t_c)
    ratio = cvxpy_s / dvsc_s
    max_rel = max(diffs)
    print(f"median dvsc  {dvsc_s * 1e3:.3f} ms")
    print(f"median cvxpy {cvxpy_s * 1e3:.3f} ms")
    print(f"ratio (cvxpy/dvsc) {ratio:.1f}x; max relative difference {max_rel:.2e}")
    worse = [r["instance"] for r in rows if r["obj_dvsc"] > r["obj_cvxpy"] * (1 + 1e-12)]
    print("instances where cvxpy found a smaller objective:", ", ".join(worse) if worse else "none")
    print(json.dumps({"dvsc_s": dvsc_s, "cvxpy_s": cvxpy_s, "ratio": ratio, "max_rel_diff": max_rel,
                      "instances": len(rows), "reps": args.reps, "solver": "CLARABEL", "solver_tol": 1e-10}))


if __name__ == "__main__":
    main()
