"""Start-up cost of the quick commands (issue 15.4): CPU time of each as a child process.

Each command runs ``--repeat`` times as ``python -m dvsc ...``; the CPU time of a run is the
child's user + system time from ``resource.getrusage(RUSAGE_CHILDREN)`` (so the load of other
processes on the machine does not count, unlike wall time). The best and the median run are
reported; the budget is 1 s CPU for each command (issue 15.4). The last line of the output is
JSON::

    {"budget_s": 1.0, "commands": {"--help": {"cpu_s": ..., "cpu_median_s": ..., "wall_s": ..., "ok": true}, ...},
     "all_within_budget": true, "loadavg": [...]}

The commands are ``--help``, ``--version``, ``models`` and ``check`` of every ``examples/*.toml``.

Usage: ``python benchmarks/bench_startup.py [--repeat 5]``.
"""

from __future__ import annotations

import argparse
import json
import os
import resource
import statistics
import subprocess
import sys
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
#: CPU budget of each command (issue 15.4: "each under 1 s CPU on this machine").
BUDGET_S = 1.0

COMMANDS = {
    "--help": ["--help"],
    "--version": ["--version"],
    "models": ["models"],
    # issue 15.4: `dvsc check` on every example file
    **{f"check {f.name}": ["check", str(f)] for f in sorted((ROOT / "examples").glob("*.toml"))},
}


def child_cpu(argv: list[str]) -> tuple[float, float, int]:
    """``(cpu_s, wall_s, returncode)`` of one run of ``python -m dvsc argv``."""
    before = resource.getrusage(resource.RUSAGE_CHILDREN)
    t0 = time.perf_counter()
    proc = subprocess.run([sys.executable, "-m", "dvsc", *argv], capture_output=True, text=True)
    wall = time.perf_counter() - t0
    after = resource.getrusage(resource.RUSAGE_CHILDREN)
    cpu = (after.ru_utime - before.ru_utime) + (after.ru_stime - before.ru_stime)
    if proc.returncode != 0:
        sys.stderr.write(f"{' '.join(argv)} exited {proc.returncode}: {proc.stderr[-500:]}\n")
    return cpu, wall, proc.returncode


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeat", type=int, default=5, help="runs per command (best and median are reported)")
    args = ap.parse_args()
    for argv in COMMANDS.values():  # warm the file and bytecode caches once
        child_cpu(argv)
    out = {}
    print(f"{'command':32s} {'best CPU':>9s} {'median':>9s} {'wall':>7s}")
    for name, argv in COMMANDS.items():
        runs = [child_cpu(argv) for _ in range(args.repeat)]
        cpus = [r[0] for r in runs]
        best = min(cpus)
        ok = all(r[2] == 0 for r in runs) and best < BUDGET_S
        out[name] = {"cpu_s": round(best, 3), "cpu_median_s": round(statistics.median(cpus), 3),
                     "wall_s": round(min(r[1] for r in runs), 3), "ok": ok}
        print(f"{name:32s} {best:8.3f}s {statistics.median(cpus):8.3f}s {min(r[1] for r in runs):6.2f}s"
              + ("" if ok else "  OVER BUDGET or failed"))
    print(json.dumps({"budget_s": BUDGET_S, "commands": out, "all_within_budget": all(v["ok"] for v in out.values()),
                      "loadavg": os.getloadavg()}))
    return 0


if __name__ == "__main__":
    sys.exit(main())
