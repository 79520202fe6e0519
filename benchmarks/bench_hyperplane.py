"""Benchmark: the constrained LQR-hyperplane weight (Section 2.4.2) by dvsc vs the same problem in cvxpy.

Problem instances: the Chapter 5 plant (n = 4, alpha = -0.92, Qd = rho C'C for
rho in {1e14, 1e16, 1e17}) and random single-input n = 8 plants. For each
instance:

* dvsc: :func:`dvsc.design.nearest_weight` (``method="constrained"``) from
  ``(A, B, Qd, alpha)``: scaling, constraint, metric coordinates, the dual
  Newton solve and the polish, i.e. everything up to ``Q``; timed with
  ``engine="numba"`` (the JSON ``dvsc_s``) and ``engine="numpy"``
  (``dvsc_numpy_s``, the default engine);
* cvxpy: the same convex problem ``min ||X - Xd||_F s.t. X >= 0, <W, X> = c``
  in the same metric coordinates (:func:`dvsc.design.weight_problem`, built
  outside the timed region, which favours cvxpy), normalised to
  ``||Xd||_F = ||W||_F = 1`` so that the solver sees well-scaled data
  (the raw Chapter 5 data span 1e-8..1e10 and Clarabel fails on them), with
  Clarabel's tolerances tightened to 1e-10 (at 1e-12 and beyond it reports
  "inaccurate" or fails). Timed: ``Problem.solve`` (canonicalisation + solve).

The answers are compared in the same normalised coordinates:
``max |X_dvsc - X_cvxpy| / max |X_cvxpy|``. On the Chapter 5 and
rank-deficient-Qd instances the projection is degenerate (zero eigenvalues
of ``Xd - lam W``, no strict complementarity) and Clarabel stalls near
``sqrt(tol)`` (~1e-6) with a larger objective than ours; ``max_rel_diff``
is therefore taken over extra non-degenerate random n = 8 instances
(full-rank Qd, constraint active) where it converges, and the degenerate
figure is reported beside it (``max_rel_diff_degenerate``). Printed: per-instance times and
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
        from dvsc.design import nearest_psd_on_hyperplane, weight_problem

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

    opts = dict(solver="CLARABEL", tol_gap_abs=TOL, tol_gap_rel=TOL, tol_feas=TOL, tol_ktratio=TOL, max_iter=1000)
    print(f"cvxpy {cp.__version__}, solver CLARABEL, tolerances {TOL:g}; {args.reps} reps per instance")
    print(f"{'instance':<24} {'numpy [ms]':>10} {'numba [ms]':>10} {'cvxpy [ms]':>11} {'ratio':>7} {'rel diff':>10}  status")
    t_d, t_c, t_n, diffs, rows = [], [], [], [], []
    t0 = time.perf_counter()
    from dvsc.design.hyperplane import _kernels

    if not _kernels():
        raise SystemExit("numba kernels unavailable (DVSC_DESIGN_JIT=0?)")
    _kernels()["balance"](np.eye(2), np.ones(2))
    nearest_weight(np.diag([0.5, 0.2]), np.ones((2, 1)), np.eye(2), -0.5, engine="numba")
    print(f"numba kernels ready in {time.perf_counter() - t0:.1f} s (compile on first use, then disk cache)")
    for name, A, B, Qd, alpha in _instances(args.random, args.seed):
        tn = []
        for _ in range(args.reps):
            t0 = time.perf_counter()
            nearest_weight(A, B, Qd, alpha, method="constrained", engine="numpy")
            tn.append(time.perf_counter() - t0)
        td = []
        for _ in range(args.reps):
            t0 = time.perf_counter()
            ws = nearest_weight(A, B, Qd, alpha, method="constrained", engine="numba")
            td.append(time.perf_counter() - t0)
        t_n.extend(tn)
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
        # the same problem: our z-coordinate solution against cvxpy's; diff_q: our returned Q (polished
        # for accuracy in the plant's scaled x-coordinates) mapped into z, which adds cond(Ctrb) rounding
        diff = float(np.max(np.abs(core - Xc)) / np.max(np.abs(Xc)))
        diff_q = float(np.max(np.abs(Xdv - Xc)) / np.max(np.abs(Xc)))
        lam = nearest_psd_on_hyperplane(Xh, Wh, ch).multiplier
        S = core - (Xh - lam * Wh)
        kkt = max(-np.linalg.eigvalsh(core)[0], -np.linalg.eigvalsh((S + S.T) / 2)[0], abs(np.sum(core * S)),
                  abs(np.sum(Wh * core) - ch))
        md, mc = statistics.median(td), statistics.median(tc)
        t_d.extend(td)
        t_c.extend(tc)
        diffs.append(diff)
        obj_d, obj_c = np.linalg.norm(core - Xh), np.linalg.norm(Xc - Xh)
        rows.append({"instance": name, "dvsc_s": md, "cvxpy_s": mc, "rel_diff": diff, "rel_diff_q": diff_q, "kkt": kkt,
                     "status": status, "obj_dvsc": obj_d, "obj_cvxpy": obj_c,
                     "con_dvsc": abs(np.sum(Wh * Xdv) - ch), "con_cvxpy": abs(np.sum(Wh * Xc) - ch)})
        print(f"{name:<24} {statistics.median(tn) * 1e3:10.3f} {md * 1e3:10.3f} {mc * 1e3:11.3f} {mc / md:7.1f} {diff:10.2e}  {status}"
              f" (obj dvsc {obj_d:.12g}, cvxpy {obj_c:.12g}; our KKT residual {kkt:.1e}; Q-map diff {diff_q:.1e})")
    dvsc_s = statistics.median(t_d)
    numpy_s = statistics.median(t_n)
    cvxpy_s = statistics.median(t_c)
    ratio = cvxpy_s / dvsc_s
    nondeg = [r["rel_diff"] for r in rows if r["instance"].startswith("nondegenerate")]
    degen = [r["rel_diff"] for r in rows if not r["instance"].startswith("nondegenerate")]
    max_rel = max(nondeg) if nondeg else max(diffs)
    print(f"median dvsc (numba engine) {dvsc_s * 1e3:.3f} ms; numpy engine {numpy_s * 1e3:.3f} ms")
    print(f"median cvxpy {cvxpy_s * 1e3:.3f} ms")
    print(f"ratio (cvxpy/dvsc numba) {ratio:.1f}x; (cvxpy/dvsc numpy) {cvxpy_s / numpy_s:.1f}x")
    within = sum(d <= 1e-8 for d in nondeg)
    print(f"max relative difference, non-degenerate instances: {max_rel:.2e} ({within}/{len(nondeg)} within 1e-8; "
          f"cvxpy's accuracy, not ours, limits this: see the KKT residuals)")
    print(f"max relative difference, degenerate instances (Chapter 5 and rank-deficient Qd; cvxpy stalls "
          f"near sqrt(tol) and its objective is larger than ours): {max(degen):.2e}")
    worse = [r["instance"] for r in rows if r["obj_dvsc"] > r["obj_cvxpy"] * (1 + 1e-12)]
    print("instances where cvxpy found a smaller objective (by > 1e-12 relative):", ", ".join(worse) if worse else "none")
    print(f"largest KKT residual of our solutions: {max(r['kkt'] for r in rows):.1e}")
    print(json.dumps({"dvsc_s": dvsc_s, "cvxpy_s": cvxpy_s, "ratio": ratio, "max_rel_diff": max_rel,
                      "max_rel_diff_degenerate": max(degen), "dvsc_numpy_s": numpy_s,
                      "ratio_numpy": cvxpy_s / numpy_s, "engine": "numba", "instances": len(rows),
                      "reps": args.reps, "solver": "CLARABEL", "solver_tol": TOL,
                      "max_kkt_residual": max(r["kkt"] for r in rows),
                      "nondegenerate_within_1e-8": f"{within}/{len(nondeg)}"}))


if __name__ == "__main__":
    main()
