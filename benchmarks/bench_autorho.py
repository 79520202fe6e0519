"""Benchmark: the auto-rho search on a 32-state resonant plant, reused work against the naive path.

Issue 15.5 / 14. The plant: a rigid body plus 15 flexible modes (16 modes,
32 states) from 800 Hz to 20 kHz, sampled at 20 us; the target filter has
noise at the plant input (``G = B``, ``Q = 1e-2``, ``R = 1``), alpha = -0.9,
qLTR weights ``Qd = rho C'C`` scanned over rho = 1 .. 1e20 (decades, then 6
bisection steps), tolerance -20 dB, distance metric ``"given"`` (the
reachability metric is undefined here: its Krylov matrix has condition 1e14).

Measured in the same run on the same plant, CPU time (``time.process_time``),
best of ``--repeat``:

* ``before``: the naive path (``auto_rho(..., reuse=False)``): for each rho
  a full qLTR design and :func:`dvsc.analysis.recovery.recovery_error`
  (target loop, compensator loop, direct and identity forms of ``E_o``, modal
  residues), as ``dvsc design`` did;
* ``after``: :class:`dvsc.pipeline.RecoveryCriterion` (resolvent products
  of the plant computed once on the frequencies below the target crossover,
  ``M_o`` per rho by Sherman-Morrison-Woodbury in O(n) per frequency, the
  hyperplane warm-started where the design layer accepts ``X0``).

Also reported: the criterion alone (per design, without the hyperplane
design), the resonant example of ``examples/resonant_actuator.toml`` (9
states), and the largest difference of the criterion between the two paths.
The last line printed is one JSON object.
"""

from __future__ import annotations

import argparse
import json
import time

import numpy as np

from dvsc import pipeline as P
from dvsc.analysis.recovery import recovery_error

TS = 20e-6
MODES_HZ = np.geomspace(800.0, 20000.0, 15)


def plant_32():
    modes = [(4e7, 0.0, 0.0)] + [(4e6 * (1.2 if i % 2 == 0 else 0.8) / (1 + i), float(f), 0.03)
                                 for i, f in enumerate(MODES_HZ)]
    return P.plant_from_modes(modes, ts=TS)


def plant_resonant():
    modes = [(4.0e7, 0.0, 0.0), (1.2e7, 3200.0, 0.03), (0.8e7, 6800.0, 0.02), (1.0e7, 15500.0, 0.015)]
    return P.plant_from_modes(modes, ts=40e-6, input_delay=0.4)


def best_time(fn, repeat: int):
    best, out = float("inf"), None
    for _ in range(repeat):
        t0 = time.process_time()
        out = fn()
        best = min(best, time.process_time() - t0)
    return best, out


def search(plant, target, alpha, kw, repeat):
    before, r0 = best_time(lambda: P.auto_rho(plant, target, alpha, reuse=False, **kw), repeat)
    after, r1 = best_time(lambda: P.auto_rho(plant, target, alpha, reuse=True, **kw), repeat)
    same = {p.rho: p.error_db for p in r0.scan}
    diff = max((abs(p.error_db - same[p.rho]) for p in r1.scan if p.error_db is not None and same.get(p.rho) is not None),
               default=0.0)
    designs = sum(p.error_db is not None for p in r1.scan)
    return {"before_s": before, "after_s": after, "speedup": before / after, "rho_before": r0.rho,
            "rho_after": r1.rho, "evaluations": r1.evaluations, "designs_ok": designs,
            "max_criterion_diff_db": diff, "reached": r1.reached}


def criterion_only(plant, target, alpha, kw, repeat):
    """Per-design cost of the criterion alone (designs computed once, outside the timing)."""
    crit = P.RecoveryCriterion(plant, target, alpha, metric=kw.get("metric", "reachability"))
    Fs = []
    for k in range(0, 21):
        try:
            Fs.append(np.atleast_2d(crit.design(10.0**k).F))
        except (ValueError, np.linalg.LinAlgError):
            continue
    def naive():
        for F in Fs:
            recovery_error(plant.A, plant.B, plant.C, F, target.H, target.omega, dt=plant.ts, on_defective="skip")

    def reused():
        c = P.RecoveryCriterion(plant, target, alpha)  # setup included: one reduction for all rho
        for F in Fs:
            c.error_db(F)

    tn, _ = best_time(naive, repeat)
    tr, _ = best_time(reused, repeat)
    return {"designs": len(Fs), "naive_s": tn, "reused_s": tr, "speedup": tn / tr if tr else None}


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeat", type=int, default=2)
    args = ap.parse_args()
    out = {}
    p32 = plant_32()
    t32 = P.design_target(p32, G="input", Q=1e-2)
    kw = {"tolerance_db": -20.0, "rho_min": 1.0, "rho_max": 1e20, "refine": 6, "metric": "given"}
    out["plant32"] = {"states": p32.n, "target_crossover": t32.crossover,
                      **search(p32, t32, -0.9, kw, args.repeat)}
    out["plant32_criterion_only"] = criterion_only(p32, t32, -0.9, kw, args.repeat)
    pr = plant_resonant()
    tr = P.design_target(pr, method="crossover", crossover=1500.0, G="input")
    kwr = {"tolerance_db": -18.0, "rho_min": 1.0, "rho_max": 1e20, "refine": 6}
    out["resonant9"] = {"states": pr.n, **search(pr, tr, -0.9, kwr, args.repeat)}
    for k, v in out.items():
        print(k, {a: (f"{b:.4g}" if isinstance(b, float) else b) for a, b in v.items()})
    print(json.dumps({"before_s": out["plant32"]["before_s"], "after_s": out["plant32"]["after_s"],
                      "speedup": out["plant32"]["speedup"], "details": out}, sort_keys=True))


if __name__ == "__main__":
    main()
