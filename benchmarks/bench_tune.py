"""Benchmark: one update of every plot of ``dvsc tune`` on the Chapter 5 design (issue 13.2).

The tuner must feel live: one update of all fast plots and the readout
within 200 ms of compute on this 2-core machine. This script loads
``examples/chapter5.toml`` as ``dvsc tune`` does (check, family sampled,
frequency grid, the file's design once: that compiles the simulation
kernel, outside the measurement), then times ``--updates`` updates with
different slider values (seeded: alpha, rho and phi all move, so every
update designs a new hyperplane and analyses its loops; the target filter
is reused because its weights do not move), each one

* :func:`dvsc.tune.tune_update` (hyperplane, loops, recovery error, margins,
  implemented loop and its sensitivity, the one-track step, PES when the
  file has disturbances), plus
* the conversion to plot columns and readout HTML (:mod:`dvsc.tune.panels`),
* assigning them to a page's Bokeh models (:class:`dvsc.tune.app.TunerApp`,
  no browser: the server-side cost of one update).

Wall-clock time and the CPU time of the computing thread are reported
(median, p90, max) with the median of each part; then the slow part
(family table of 9 members and the recovery limit at 1e4 times rho) once.
Like the command, it runs with one BLAS thread (``OPENBLAS_NUM_THREADS=1``,
set before numpy is imported): OpenBLAS's thread pool made one update 5x
slower on 2 shared cores.

The last line printed is one JSON object: ``median_ms``, ``p90_ms``,
``max_ms``, ``median_cpu_ms``, ``p90_cpu_ms``, ``budget_ms``, ``within_budget_wall`` /
``within_budget_cpu`` (p90 below the budget), ``load_average`` (the machine's 1-minute load when
the run ended: wall times on 2 shared cores grow with it, CPU times much less), ``parts_median_ms``,
``slow_part_s``, ``updates``.
"""

from __future__ import annotations

import os

for _var in ("OPENBLAS_NUM_THREADS", "OMP_NUM_THREADS", "MKL_NUM_THREADS"):
    os.environ.setdefault(_var, "1")  # before numpy is imported (see the module docstring)

import argparse  # noqa: E402
import json  # noqa: E402
import time  # noqa: E402
from pathlib import Path  # noqa: E402

import numpy as np  # noqa: E402

from dvsc.tune.panels import plot_data, readout_html, warnings_html  # noqa: E402
from dvsc.tune.session import TuneSession, tune_slow, tune_update  # noqa: E402

FILE = Path(__file__).resolve().parents[1] / "examples" / "chapter5.toml"
BUDGET_MS = 200.0


def settings_sequence(init, n: int, seed: int) -> list:
    """``n`` settings as a user drags alpha, rho and phi: every one different."""
    rng = np.random.default_rng(seed)
    out = []
    for _ in range(n):
        out.append(init.replace(alpha=round(float(rng.uniform(-0.97, -0.6)), 2),
                                rho=float(f"{10 ** rng.uniform(12.0, 17.0):.3g}"),
                                phi=float(f"{init.phi * 10 ** rng.uniform(-0.5, 0.5):.3g}")))
    return out


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--updates", type=int, default=20)
    ap.add_argument("--seed", type=int, default=13)
    args = ap.parse_args()

    t0 = time.perf_counter()
    session = TuneSession.load(FILE)
    load_s = time.perf_counter() - t0
    warm_s = session.warm_up()
    from bokeh.document import Document  # the page's models, without a server or browser

    from dvsc.tune.app import TunerApp, Workers

    workers = Workers()
    app = TunerApp(session, Document(), workers, start=False)
    walls, cpus, parts = [], [], {}
    for s in settings_sequence(session.initial_settings(), args.updates, args.seed):
        w0, c0 = time.perf_counter(), time.thread_time()
        view = tune_update(session, s)
        data = plot_data(view)
        text = readout_html(view) + warnings_html(view)
        t_apply = time.perf_counter()
        app._apply(view)
        walls.append(time.perf_counter() - w0)
        cpus.append(time.thread_time() - c0)
        if view.error is not None:
            raise SystemExit(f"no design at {s}: {view.error}")
        assert data["loops"]["omega"].size and text
        for k, v in view.timings.items():
            parts.setdefault(k, []).append(v)
        parts.setdefault("panels + Bokeh models", []).append(time.perf_counter() - t_apply)
    workers.shutdown()
    t1 = time.perf_counter()
    slow = tune_slow(session, session.initial_settings())
    slow_s = time.perf_counter() - t1

    ms = np.array(walls) * 1e3
    cpu = np.array(cpus) * 1e3
    med = {k: float(np.median(v) * 1e3) for k, v in parts.items()}
    print(f"dvsc tune on {FILE.name}: load {load_s:.2f} s, first design (kernel compile) {warm_s:.2f} s")
    print(f"{args.updates} updates (alpha, rho, phi moved): wall median {np.median(ms):.0f} ms, "
          f"p90 {np.percentile(ms, 90):.0f} ms, max {ms.max():.0f} ms; CPU median {np.median(cpu):.0f} ms, "
          f"p90 {np.percentile(cpu, 90):.0f} ms (budget {BUDGET_MS:.0f} ms)")
    for k, v in sorted(med.items(), key=lambda kv: -kv[1]):
        print(f"  {k:24s} {v:7.1f} ms (median)")
    print(f"slow part: family of {len(slow.rows)} members + recovery at rho x 1e4: {slow_s:.2f} s")
    print(json.dumps({
        "benchmark": "tune_update", "file": "examples/chapter5.toml", "updates": args.updates,
        "median_ms": round(float(np.median(ms)), 1), "p90_ms": round(float(np.percentile(ms, 90)), 1),
        "max_ms": round(float(ms.max()), 1), "median_cpu_ms": round(float(np.median(cpu)), 1),
        "p90_cpu_ms": round(float(np.percentile(cpu, 90)), 1), "budget_ms": BUDGET_MS,
        "within_budget_wall": bool(np.percentile(ms, 90) < BUDGET_MS),
        "within_budget_cpu": bool(np.percentile(cpu, 90) < BUDGET_MS),
        "load_average": round(os.getloadavg()[0], 2),
        "parts_median_ms": {k: round(v, 1) for k, v in med.items()}, "slow_part_s": round(slow_s, 2),
        "load_s": round(load_s, 2), "first_design_s": round(warm_s, 2)}))


if __name__ == "__main__":
    main()
