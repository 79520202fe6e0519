"""Issue 12, item 2: results bit-identical whatever the workers, the chunking or the order of completion.

A 3 members x 4 seeds x 2 alphas x 2 scenarios campaign (campaign_helpers)
on a LocalCluster of 2 workers (and of 1 worker: test_campaign_cli, through
the command), and cut into other chunks
(so that chunks complete in another order, and edge chunks are ragged)
equals the plain in-process loop bit for bit; one stored run equals an
independent simulation of it (the numpy reference loop, with the seed the
documented rule gives its coordinates); the memory of a chunk stays within
the documented bound and only a few numbers leave a task.
"""

from __future__ import annotations

import dataclasses
import pickle
import tracemalloc

import numpy as np
import pytest
from campaign_helpers import assert_same_store, store_arrays, write_campaign

from dvsc.campaign import run_campaign
from dvsc.campaign.plan import chunk_memory
from dvsc.campaign.runs import simulate_chunk
from dvsc.campaign.scenarios import run_seed
from dvsc.simulate import LoopStructure, Recording, simulate_batch, simulate_loop


def test_two_workers_equal_the_in_process_loop(campaign_file, reference, cluster2, tmp_path):
    _, client = cluster2
    res = run_campaign(campaign_file, tmp_path, client=client)
    assert (res.chunks, res.computed, res.kept) == (12, 12, 0)
    assert len({r["pid"] for r in res.extra["records"]}) == 2  # both workers ran chunks
    assert_same_store(store_arrays(tmp_path), reference[2])
    assert res.summary["metrics"] == reference[1].summary["metrics"]


def test_other_chunks_and_completion_order_change_nothing(reference, cluster2, tmp_path):
    # chunk_size 3: one member x 3 seeds per chunk, the seed axis cut 3 + 1 (a ragged edge chunk); 24 tasks
    # complete in whatever order the two workers finish them
    _, client = cluster2
    f = write_campaign(tmp_path, chunk_size="3")
    res = run_campaign(f, tmp_path / "out", client=client)
    assert res.chunks == 24
    order = [r["cid"] for r in res.extra["records"]]
    assert sorted(order) == list(range(24))
    a, b = store_arrays(tmp_path / "out"), reference[2]
    assert_same_store(a, b)


def test_a_stored_run_equals_an_independent_simulation(plan, reference):
    """Member 1, seed value 2, alpha index 1, each scenario: the numpy reference loop with the documented seed."""
    c = plan.common
    arrays = reference[2]
    m, s, a = 1, 2, 1
    design = c.designs[a]
    assert design.alpha == plan.coords["alpha"][a]
    for k, sc in enumerate(c.scenarios):
        seed = run_seed(c.base_seed, plan.coords["seed"][s], sc.stream)
        st = LoopStructure(kind=sc.loop, feedforward=c.feedforward, reference=sc.reference, setpoint=sc.setpoint)
        b = simulate_batch([c.plants[m]], c.observer, design.controller, n_steps=sc.n_steps, ts=c.ts, seeds=[seed],
                           structure=st, disturbances=sc.disturbances, method="reference",
                           recording=Recording(series=("y",), states=False))
        # FMA contraction in the kernel: agreement to rounding, not bit for bit, with the numpy loop
        for metric, key in (("three_sigma_pes", "three_sigma_pes"), ("peak_u", "peak_u"),
                            ("fraction_outside", "fraction_outside")):
            scale = c.scale if metric == "three_sigma_pes" else 1.0
            np.testing.assert_allclose(arrays[metric][m, s, a, 0, 0, k], b.summary[key][0] * scale, rtol=1e-9)
        if sc.settles:
            one = simulate_loop(c.plants[m], design.controller, observer=c.observer, n_steps=sc.n_steps, ts=c.ts,
                                structure=st, disturbances=dataclasses.replace(sc.disturbances, seed=seed), method="reference")
            assert arrays["settling_time"][m, s, a, 0, 0, k] == pytest.approx(one.settling_time(sc.settle_tolerance))
        else:
            assert np.isnan(arrays["settling_time"][m, s, a, 0, 0, k])
        assert arrays["stable"][m, s, a, 0, 0, k]


def test_chunk_memory_within_the_documented_bound(plan):
    """Peak numpy memory of a chunk's simulation <= chunk_memory(runs, steps, series), and the bound is not loose."""
    c = plan.common
    step = [i for i, s in enumerate(c.scenarios) if s.settles][0]
    long = dataclasses.replace(c.scenarios[step], n_steps=20_000)  # recorded y (settling time) dominates
    c = dataclasses.replace(c, scenarios=tuple(long if i == step else s for i, s in enumerate(c.scenarios)))
    cid = [k for k in range(c.n_chunks) if c.region(k)[5].start == step][0]
    simulate_chunk(c, cid)  # kernels loaded
    tracemalloc.start()
    simulate_chunk(c, cid)
    _, peak = tracemalloc.get_traced_memory()
    tracemalloc.stop()
    bound = chunk_memory(c.runs_in(cid), long.n_steps, 1, True)
    base = chunk_memory(c.runs_in(cid), long.n_steps, 0, False)
    assert 0.5 * (bound - base) < peak <= bound


def test_only_a_few_numbers_leave_a_task(reference):
    recs = reference[1].extra["records"]
    assert recs and all(set(r) == {"cid", "runs", "unstable", "sha256", "seconds", "pid"} for r in recs)
    assert max(len(pickle.dumps(r)) for r in recs) < 400


def test_a_design_point_without_controller_stores_nan_not_stable(plan):
    c = plan.common
    c = dataclasses.replace(c, designs=tuple(dataclasses.replace(d, controller=None, F=None, error="refused")
                                             for d in c.designs))
    got = simulate_chunk(c, 0)
    assert not got["stable"].any()
    assert all(np.isnan(v).all() for k, v in got.items() if k != "stable")


def test_design_grid_of_rho_and_phi(tmp_path):
    f = write_campaign(tmp_path, seeds="1", rho="[1e4, 1e6]", phi="[1e-3, 2e-3]", scenarios='["track following"]')
    res = run_campaign(f, tmp_path / "out", engine="local")
    ds = res.dataset().load()
    assert dict(ds.sizes) == {"member": 3, "seed": 1, "alpha": 2, "rho": 2, "phi": 2, "scenario": 1, "state": 2}
    assert ds.rho.values.tolist() == [1e4, 1e6] and ds.phi.values.tolist() == [1e-3, 2e-3]
    assert ds.design_rho.values[:, :, 0].tolist() == [[1e4, 1e6], [1e4, 1e6]]
    # eqs. 2.42-2.47 with alpha and phi given: K = phi (1 - alpha)
    K = ds.K.values
    for i, a in enumerate(ds.alpha.values):
        np.testing.assert_allclose(K[i, :, :], np.outer([1.0, 1.0], ds.phi.values) * (1 - a), rtol=1e-12)
    G = ds.G.values
    assert not np.allclose(G[0], G[1])  # another alpha, another hyperplane (n = 2: alpha alone fixes G)
    assert np.array_equal(G[:, :, 0], G[:, :, 1])  # phi does not change the hyperplane
    assert ds.stable.values.all() and np.isfinite(ds.three_sigma_pes.values).all()
