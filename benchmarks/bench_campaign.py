"""Campaign throughput (issue 12): a campaign on the local Dask cluster against one ``simulate_batch`` call.

The work: examples/campaign.toml's track-following scenario (double
integrator, bias observer, RRO + shaped NRRO + sensor noise drawn in the
kernel) on ``members`` plants x ``seeds`` disturbance realizations, ``steps``
steps each. It is run twice in the same process:

* as a campaign (:func:`dvsc.campaign.run_campaign`) on a LocalCluster of
  ``workers`` single-threaded worker processes, after a small warm-up campaign
  on the same cluster (kernels loaded in every worker); the rate counts the
  chunks' wall time (scatter, tasks, region writes, markers, collection);
* as one :func:`dvsc.simulate.simulate_batch` call of the same runs (same
  plants, controllers and seeds) with ``workers`` threads in this process.

Both are repeated ``--repeat`` times, alternately (so a change of the
machine's load hits both), and the best time of each is kept: on a shared
machine the best run is the one least disturbed by others.

``efficiency = campaign_steps_per_s / batched_steps_per_s`` (goal >= 0.8 on 2
workers). The last line is JSON: runs, steps, campaign_steps_per_s,
batched_steps_per_s, efficiency (and the per-worker rate, the end-to-end
wall time of the campaign command and the machine's load).

Usage::

    .venv/bin/python benchmarks/bench_campaign.py [--workers 2] [--members 4] [--seeds 512] [--steps 100000]
"""

from __future__ import annotations

import argparse
import json
import os
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]


def campaign_file(folder: Path, members: int, seeds: int, steps: int, chunk: int) -> Path:
    text = (ROOT / "examples" / "campaign.toml").read_text()
    head = text.split("[family]")[0]
    gains = [round(0.8 + 0.4 * k / max(members - 1, 1), 6) for k in range(members)]
    body = head + (
        "[campaign]\nmembers = \"family\"\n"
        f"seeds = {seeds}\nscenarios = [\"track following\"]\nhorizon = {steps * 1e-3!r}\nchunk_size = {chunk}\n"
        "[campaign.family]\n[campaign.family.factors]\n"
        f"loop_gain = {gains}\n")
    p = folder / f"bench-{members}x{seeds}x{steps}.toml"
    p.write_text(body)
    return p


def batched(plan, threads: int) -> tuple[float, int]:
    """Seconds of one simulate_batch call of every run of ``plan``, and its steps."""
    from dvsc.campaign.scenarios import run_seed
    from dvsc.simulate import LoopStructure, Recording, simulate_batch

    c = plan.common
    (sc,) = c.scenarios
    (d,) = c.designs
    plants = [p for p in c.plants for _ in c.seeds]
    seeds = [run_seed(c.base_seed, s, sc.stream) for _ in c.plants for s in c.seeds]
    st = LoopStructure(kind=sc.loop, feedforward=c.feedforward, reference=sc.reference, setpoint=sc.setpoint)
    kw = dict(n_steps=sc.n_steps, ts=c.ts, seeds=seeds, structure=st, disturbances=sc.disturbances,
              recording=Recording(series=(), states=False), threads=threads)
    simulate_batch(plants[:2], c.observer, d.controller, **dict(kw, seeds=seeds[:2], n_steps=100))  # kernel loaded
    t = time.perf_counter()
    simulate_batch(plants, c.observer, d.controller, **kw)
    return time.perf_counter() - t, len(plants) * sc.n_steps


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--workers", type=int, default=2)
    ap.add_argument("--members", type=int, default=4)
    ap.add_argument("--seeds", type=int, default=512)
    ap.add_argument("--steps", type=int, default=100_000)
    ap.add_argument("--chunk", type=int, default=256, help="runs per chunk")
    ap.add_argument("--repeat", type=int, default=3)
    a = ap.parse_args()

    from dvsc._format import num
    from dvsc.campaign import run_campaign
    from dvsc.campaign.engine import local_cluster

    tmp = Path(tempfile.mkdtemp(prefix="bench-campaign-"))
    big = campaign_file(tmp, a.members, a.seeds, a.steps, a.chunk)
    small = campaign_file(tmp, a.members, 2 * a.workers, 200, 1)
    cluster, client = local_cluster(a.workers, dashboard=False)
    t_camp, t_batch, wall = [], [], []
    try:
        run_campaign(small, tmp / "warm", client=client)  # every worker loads the kernels
        for _ in range(a.repeat):
            t0 = time.perf_counter()
            res = run_campaign(big, tmp / "out", client=client, restart=True)
            wall.append(time.perf_counter() - t0)
            t_camp.append(res.seconds)
            tb, steps_b = batched(res.extra["plan"], a.workers)
            t_batch.append(tb)
    finally:
        client.close()
        cluster.close()
    plan = res.extra["plan"]
    steps = plan.steps
    assert steps_b == steps and res.computed == res.chunks
    camp_rate = steps / min(t_camp)
    batch_rate = steps / min(t_batch)
    eff = camp_rate / batch_rate
    load = os.getloadavg()[0]
    print(f"{num(plan.runs)} runs x {num(a.steps)} steps = {num(float(steps))} steps, {res.chunks} chunks, "
          f"{a.workers} workers (load average {load:.1f})")
    print(f"campaign: {', '.join(f'{t:.2f}' for t in t_camp)} s for the chunks (best {num(camp_rate)} steps/s, "
          f"{num(camp_rate / a.workers)} per worker); whole command {min(wall):.2f} s (design, store, summary, figures)")
    print(f"one simulate_batch call, {a.workers} threads: {', '.join(f'{t:.2f}' for t in t_batch)} s "
          f"(best {num(batch_rate)} steps/s)")
    print(f"efficiency {eff:.3f}")
    print(json.dumps({"runs": plan.runs, "steps": steps, "campaign_steps_per_s": camp_rate,
                      "batched_steps_per_s": batch_rate, "efficiency": eff, "workers": a.workers,
                      "per_worker_steps_per_s": camp_rate / a.workers, "campaign_command_s": min(wall),
                      "chunks": res.chunks, "load_average": load}))


if __name__ == "__main__":
    main()
