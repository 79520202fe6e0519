"""Benchmark: the constrained LQR-hyperplane weight (Section 2.4.2) by dvsc vs the same problem in cvxpy.

Problem instances: the Chapter 5 plant (n = 4, alpha = -0.92, Qd = rho C'C for
rho in {1e14, 1e16, 1e17}) and random single-input n = 8 plants. For each
instance:

* dvsc: the DEFAULT call :func:`dvsc.design.nearest_weight` ``(A, B, Qd, alpha)``
  (``method="constrained"``, the one numpy engine of :mod:`dvsc.design.engine`):
  input checks, metric coordinates of ``Qd``, the dual Newton solve, the
  polish and the result, i.e. everything up to ``Q``. The plant work
  (scaling, reachability basis and inverse, constraint vectors for ``alpha``)
  is reused from ``nearest_weight``'s plant cache when the same ``A, B``
  come again, as they do in the timed repetitions (and in a design sweep); so
  a second figure, ``cold``, times the same call with that cache emptied
  before every call (the first call on a plant), and its ratio is printed too;
* cvxpy: the same convex problem ``min ||X - Xd||_F s.t. X >= 0, <W, X> = c``
  in the same metric coordinates (:func:`dvsc.design.weight_problem`, built
  outside the timed region, which favours cvxpy), normalised to
  ``||Xd||_F = ||W||_F = 1`` so that the solver sees well-scaled data
  (the raw Chapter 5 data span 1e-8..1e10 and Clarabel fails on them), with
  Clarabel's tolerances tightened to 1e-12. Timed: ``Problem.solve``
  (canonicalisation + solve).

Each instance times ``--reps`` dvsc calls back to back (after three warm-up
calls), then ``--reps`` cold dvsc calls, then ``--reps`` cvxpy solves; the ratio is the median cvxpy time
over the median dvsc time over all repetitions. (Alternating single calls
was tried: each dvsc call then runs after a cvxpy solve has flushed the
caches, and takes about twice as long.) The answers are compared in the same
normalised coordinates (``max |X_dvsc - X_cvxpy| / max |X_cvxpy|``); on the
Chapter 5 and rank-deficient-Qd instances the projection is degenerate and
Clarabel stalls near ``sqrt(tol)``, so ``max_rel_diff`` is taken over the
non-degenerate instances. KKT residuals of our solutions are reported in the
metric coordinates (``kkt``: the dual solution; ``kkt_q``: the returned ``Q``
mapped back, which adds ``cond(Ctrb)`` rounding). A second table times a
Chapter 5 ``rho`` family (issue 11): :func:`dvsc.design.qltr_hyperplanes`,
which starts every design from its neighbour's multiplier and Riccati
solution, against separate :func:`dvsc.design.lqr_hyperplane` calls.

Run: ``.venv/bin/python benchmarks/bench_hyperplane.py [--reps 15] [--random 8]``;
the last line is one JSON object ``{"dvsc_s", "cvxpy_s", "ratio", ...}``.
"""

from __future__ import annotations

import argparse
import json
import os
import statistics
import time
import warnings

import numpy as np

import dvsc.design.weight as weight_module
from dvsc.design import (
    lqr_hyperplane,
    nearest_psd_on_hyperplane,
    nearest_weight,
    qltr_hyperplanes,
    weight_problem,
)
from dvsc.lti import dlqe
from dvsc.models import disk_drive_plant_discrete


def _instances(n_random: int, seed: int):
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
    # non-degenerate instances: full-rank Qd with the PSD constraint active, so that the projection
    # problem is strictly complementary (no zero eigenvalue of Xd - lam W) and an interior-point
    # solver can converge to ~1e-9 (on the degenerate ones above it stalls near sqrt(tol))
    made = 0
    while made < n_random:
        n = 8
        A = rng.standard_normal((n, n)) / np.sqrt(n)
        B = rng.standard_normal((n, 1))
        alpha = float(rng.uniform(0.1, 0.95) * rng.choice([-1, 1]))
        ev = np.linalg.eigvals(A)
        Ct = np.column_stack([np.linalg.matrix_power(A, k) @ B[:, 0] for k in range(n)])
        if min(np.min(np.abs(ev - alpha)), np.min(np.abs(ev - 1 / alpha))) < 1e-2 or np.linalg.cond(Ct) > 1e5:
            continue
        V = np.linalg.qr(rng.standard_normal((n, n)))[0]
        Qz = V @ np.diag(10.0 ** rng.uniform(-1, 1, n)) @ V.T  # well-conditioned in metric coordinates
        Linv = np.linalg.inv(np.column_stack([np.linalg.matrix_power(A, k) @ B[:, 0] for k in range(n)]))
        Qd = Linv.T @ Qz @ Linv
        Qd = 0.5 * (Qd + Qd.T)
        wp = weight_problem(A, B, Qd, alpha)
        sol = nearest_psd_on_hyperplane(wp.Xd, wp.W, wp.c)
        d = np.linalg.eigvalsh(wp.Xd - sol.multiplier * wp.W)
        gap = np.min(np.abs(d)) / np.max(np.abs(d))
        if sol.iterations < 2 or gap < 1e-3:  # constraint inactive (trivial) or degenerate: skip
            continue
        made += 1
        yield f"nondegenerate n=8 #{made}", A, B, Qd, alpha


TOL = 1e-12  # Clarabel: 1e-10 stops at ~1e-7 relative; 1e-12 reaches ~1e-8 (often 'optimal_inaccurate')


def _cvxpy_problem(Xh, Wh, ch):
    import cvxpy as cp  # the optional dependency ([bench] extra): imported only when the benchmark runs

    n = Xh.shape[0]
    X = cp.Variable((n, n), symmetric=True)
    prob = cp.Problem(cp.Minimize(cp.sum_squares(X - Xh)), [X >> 0, cp.trace(Wh @ X) == ch])
    return prob, X


def _kkt(X, Xh, Wh, lam, ch):
    S = X - (Xh - lam * Wh)
    return max(-np.linalg.eigvalsh(X)[0], -np.linalg.eigvalsh((S + S.T) / 2)[0], abs(np.sum(X * S)),
               abs(np.sum(Wh * X) - ch))


def _timed(f, reps, cpu=None):
    """Wall time of each of ``reps`` calls; the CPU time of each (``time.process_time``) appended to ``cpu``."""
    out = []
    for _ in range(reps):
        c0, t0 = time.process_time(), time.perf_counter()
        f()
        out.append(time.perf_counter() - t0)
        if cpu is not None:
            cpu.append(time.process_time() - c0)
    return out


def _instance_row(name, A, B, Qd, alpha, reps, opts):
    wp = weight_problem(A, B, Qd, alpha)
    wn = np.linalg.norm(wp.W)
    s = max(np.linalg.norm(wp.Xd), abs(wp.c) / wn)
    Xh, Wh, ch = wp.Xd / s, wp.W / wn, wp.c / (wn * s)
    for _ in range(3):  # warm up
        nearest_weight(A, B, Qd, alpha)
    tdc, tcc = [], []
    td = _timed(lambda: nearest_weight(A, B, Qd, alpha), reps, tdc)
    t_cold = _timed(lambda: (weight_module._PLANTS.clear(), nearest_weight(A, B, Qd, alpha)), reps)
    tc, status, X = [], "", None
    for _ in range(reps):
        prob, X = _cvxpy_problem(Xh, Wh, ch)
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            tc += _timed(lambda: prob.solve(**opts), 1, tcc)
        status = prob.status
    ws = nearest_weight(A, B, Qd, alpha)
    Xq = (wp.L_s.T @ (ws.Q * wp.T[:, None] * wp.T[None, :]) @ wp.L_s) / s  # our returned Q, same coordinates
    core = nearest_psd_on_hyperplane(Xh, Wh, ch)
    Xc = X.value
    return {
        "instance": name, "dvsc_s": statistics.median(td), "cvxpy_s": statistics.median(tc), "td": td, "tc": tc, "t_cold": t_cold,
        "dvsc_best_s": min(td), "cvxpy_best_s": min(tc), "dvsc_cpu_s": min(tdc), "cvxpy_cpu_s": min(tcc),
        "rel_diff": float(np.max(np.abs(core.X - Xc)) / np.max(np.abs(Xc))),
        "kkt": _kkt(core.X, Xh, Wh, core.multiplier, ch), "kkt_q": _kkt(Xq, Xh, Wh, ws.multiplier * wn / s, ch),
        "status": status, "iterations": ws.iterations,
        "obj_dvsc": float(np.linalg.norm(core.X - Xh)), "obj_cvxpy": float(np.linalg.norm(Xc - Xh)),
    }


def _family(reps):
    """Chapter 5 rho family: qltr_hyperplanes (warm starts) against separate lqr_hyperplane calls."""

    sd = disk_drive_plant_discrete()
    A, B, C = (np.asarray(m, dtype=float) for m in (sd.A, sd.B, sd.C))
    H = A @ dlqe(A, np.diag([0.05, 0, 0, 0]), C, np.diag([1.0, 0, 0, 0]), 1.0).M
    rhos = np.logspace(6, 17, 23)
    fam = min(_timed(lambda: qltr_hyperplanes(A, B, C, H, -0.92, rhos), reps))
    sep = min(_timed(lambda: [lqr_hyperplane(A, B, r * C.T @ C, -0.92) for r in rhos], reps))
    q = qltr_hyperplanes(A, B, C, H, -0.92, rhos)
    diff = max(float(np.max(np.abs(d.F - lqr_hyperplane(A, B, r * C.T @ C, -0.92).F) / np.abs(d.F)))
               for r, d in zip(rhos, q))
    return {"family_rhos": len(rhos), "family_s": fam, "separate_s": sep, "family_speedup": sep / fam,
            "family_max_rel_diff_F": diff}


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--reps", type=int, default=15, help="timed repetitions per instance (median taken)")
    ap.add_argument("--random", type=int, default=8, help="number of random n = 8 plants")
    ap.add_argument("--seed", type=int, default=2024)
    args = ap.parse_args()

    import cvxpy as cp  # optional dependency, see _cvxpy_problem

    opts = dict(solver="CLARABEL", tol_gap_abs=TOL, tol_gap_rel=TOL, tol_feas=TOL, tol_ktratio=TOL, max_iter=1000)
    print(f"cvxpy {cp.__version__}, solver CLARABEL, tolerances {TOL:g}; {args.reps} reps per instance")
    print(f"{'instance':<24} {'dvsc [ms]':>10} {'cvxpy [ms]':>11} {'ratio':>7} {'rel diff':>10} {'KKT':>8} "
          f"{'KKT(Q)':>8} {'its':>4}  status")
    rows = []
    for inst in _instances(args.random, args.seed):
        r = _instance_row(*inst, args.reps, opts)
        rows.append(r)
        print(f"{r['instance']:<24} {r['dvsc_s'] * 1e3:10.3f} {r['cvxpy_s'] * 1e3:11.3f} "
              f"{r['cvxpy_s'] / r['dvsc_s']:7.1f} {r['rel_diff']:10.2e} {r['kkt']:8.1e} {r['kkt_q']:8.1e} "
              f"{r['iterations']:4d}  {r['status']}")
    dvsc_s = statistics.median([t for r in rows for t in r["td"]])
    cvxpy_s = statistics.median([t for r in rows for t in r["tc"]])
    ratio = cvxpy_s / dvsc_s
    cold_s = statistics.median([t for r in rows for t in r["t_cold"]])
    # best of N per instance (what each solver costs without the machine's other load), wall and CPU time,
    # then the median over the instances, for each solver alike
    best = {k: statistics.median([r[k] for r in rows]) for k in ("dvsc_best_s", "cvxpy_best_s", "dvsc_cpu_s", "cvxpy_cpu_s")}
    ratio_best = best["cvxpy_best_s"] / best["dvsc_best_s"]
    ratio_cpu = best["cvxpy_cpu_s"] / best["dvsc_cpu_s"]
    nondeg = [r["rel_diff"] for r in rows if r["instance"].startswith("nondegenerate")]
    degen = [r["rel_diff"] for r in rows if not r["instance"].startswith("nondegenerate")]
    within = sum(d <= 1e-8 for d in nondeg)
    print(f"median dvsc (default call, numpy engine) {dvsc_s * 1e6:.1f} us; median cvxpy {cvxpy_s * 1e3:.3f} ms")
    print(f"ratio (cvxpy / dvsc) {ratio:.1f}x")
    print(f"cold (plant cache emptied before every call: the first call on a plant) median dvsc "
          f"{cold_s * 1e6:.1f} us, ratio {cvxpy_s / cold_s:.1f}x")
    print(f"best of {args.reps} per instance, median over instances: dvsc {best['dvsc_best_s'] * 1e6:.1f} us, cvxpy "
          f"{best['cvxpy_best_s'] * 1e3:.3f} ms, ratio {ratio_best:.1f}x; CPU time (process_time): dvsc "
          f"{best['dvsc_cpu_s'] * 1e6:.1f} us, cvxpy {best['cvxpy_cpu_s'] * 1e3:.3f} ms, ratio {ratio_cpu:.1f}x; "
          f"load average {os.getloadavg()[0]:.2f}")
    print(f"max relative difference, non-degenerate instances: {max(nondeg):.2e} ({within}/{len(nondeg)} within "
          f"1e-8; cvxpy's accuracy, not ours, limits this: see the KKT residuals)")
    print(f"max relative difference, degenerate instances (Chapter 5, rank-deficient Qd): {max(degen):.2e}")
    worse = [r["instance"] for r in rows if r["obj_dvsc"] > r["obj_cvxpy"] * (1 + 1e-12)]
    print("instances where cvxpy found a smaller objective (by > 1e-12 relative):", ", ".join(worse) or "none")
    kkt, kkt_q = max(r["kkt"] for r in rows), max(r["kkt_q"] for r in rows)
    print(f"largest KKT residual: dual solution {kkt:.1e}, returned Q mapped to z {kkt_q:.1e}")
    fam = _family(max(3, args.reps // 5))
    print(f"Chapter 5 rho family ({fam['family_rhos']} rhos): qltr_hyperplanes {fam['family_s'] * 1e3:.1f} ms, "
          f"separate lqr_hyperplane calls {fam['separate_s'] * 1e3:.1f} ms ({fam['family_speedup']:.1f}x; "
          f"F agrees to {fam['family_max_rel_diff_F']:.1e})")
    print(json.dumps({"dvsc_s": dvsc_s, "cvxpy_s": cvxpy_s, "ratio": ratio, "ratio_best": ratio_best,
                      "dvsc_cold_s": cold_s, "ratio_cold": cvxpy_s / cold_s,
                      "ratio_cpu": ratio_cpu, **best, "load_average": os.getloadavg()[0], "max_rel_diff": max(nondeg),
                      "max_rel_diff_degenerate": max(degen), "engine": "numpy", "instances": len(rows),
                      "reps": args.reps, "solver": "CLARABEL", "solver_tol": TOL, "max_kkt_residual": kkt,
                      "max_kkt_residual_q": kkt_q, "nondegenerate_within_1e-8": f"{within}/{len(nondeg)}", **fam}))


if __name__ == "__main__":
    main()
