"""Benchmark: ``dvsc design`` on examples/resonant_drive.toml, family included (issue 10: under 30 CPU s).

Runs the command as a user does, in a fresh Python process each time (``python -m dvsc design FILE
--out DIR``), and measures that process's CPU time (user + system, from ``resource.getrusage`` of the
child: imports, design, the servo evaluation of DVSC and the baseline on all 25 plants with their
simulated cross-check, figures and files). numba keeps compiled kernels in its cache
(``dvsc.simulate._kcache``), so the first run after a change of dvsc's simulation code also pays their
compilation: ``--repeat N`` runs N times and reports every run, the first one separately (``cold``:
whatever the cache held) and the best of the others (``warm``). The last line printed is one JSON
object.

Usage: ``python benchmarks/bench_design_file.py [--repeat 2] [--file examples/resonant_drive.toml]``
"""

from __future__ import annotations

import argparse
import json
import os
import resource
import subprocess
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
EXAMPLE = ROOT / "examples" / "resonant_drive.toml"
#: The budget of issue 10 ("dvsc design on the example, family included, takes under 30 CPU s").
BUDGET_CPU_S = 30.0


def one_run(file: Path) -> dict:
    """CPU and wall seconds of one ``dvsc design`` process (its children included)."""
    before = resource.getrusage(resource.RUSAGE_CHILDREN)
    t0 = time.perf_counter()
    with tempfile.TemporaryDirectory() as out:
        p = subprocess.run([sys.executable, "-m", "dvsc", "design", str(file), "--out", out, "--quiet"],
                           capture_output=True, text=True, env=dict(os.environ))
        ok = p.returncode == 0 and (Path(out) / "design" / "design.json").is_file()
    wall = time.perf_counter() - t0
    after = resource.getrusage(resource.RUSAGE_CHILDREN)
    cpu = (after.ru_utime - before.ru_utime) + (after.ru_stime - before.ru_stime)
    return {"cpu_s": round(cpu, 2), "wall_s": round(wall, 2), "ok": ok, "stderr": p.stderr.strip()[-300:] if not ok
            else ""}


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeat", type=int, default=2)
    ap.add_argument("--file", type=Path, default=EXAMPLE)
    a = ap.parse_args(argv)
    runs = []
    for i in range(max(1, a.repeat)):
        r = one_run(a.file)
        runs.append(r)
        print(f"run {i + 1}: {r['cpu_s']:.2f} CPU s, {r['wall_s']:.2f} s wall" + ("" if r["ok"] else " FAILED"))
    warm = min((r["cpu_s"] for r in runs[1:]), default=runs[0]["cpu_s"])
    res = {"benchmark": "design_file", "file": str(a.file.relative_to(ROOT) if a.file.is_relative_to(ROOT) else a.file),
           "cold_cpu_s": runs[0]["cpu_s"], "warm_cpu_s": warm, "budget_cpu_s": BUDGET_CPU_S,
           "within_budget": warm < BUDGET_CPU_S, "runs": runs, "cpus": os.cpu_count()}
    print(f"dvsc design {res['file']}: {warm:.2f} CPU s (warm kernel cache; first run {runs[0]['cpu_s']:.2f} CPU s); "
          f"budget {BUDGET_CPU_S:g} CPU s: {'OK' if res['within_budget'] else 'OVER'}")
    print(json.dumps(res))
    return 0 if all(r["ok"] for r in runs) else 1


if __name__ == "__main__":
    raise SystemExit(main())
