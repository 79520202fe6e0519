"""Closed-loop simulation throughput (issue 5, item 8).

The Chapter 5 loop (4-state plant, 4-state prediction observer, DVSC law
with sat; the design of listing C.2, built by ``bench_compile.chapter5``), measured as
closed-loop steps per second:

* batched: 2e4 trajectories x 2e3 steps, random input disturbance (white
  noise through the windage filter, eq. 2.58, ZOH form, RMS 1e-3 A: our
  choice; the thesis gives none), one seed for the batch. Reported end to
  end (the noise is drawn and filtered inside the kernel, counter-based
  streams of ``dvsc.simulate._rng``) and with the disturbance given as a
  2e4 x 2e3 array instead;
* single: one trajectory of 2e6 steps with the same disturbance, end to
  end, recording the series the metrics need (y, u, S_hat; states not):
  ``single_steps_per_s``; and recording every series (``single_all_outputs``);
* regulation: the batched run with no disturbance from random initial
  conditions (states decay towards zero), with the default subnormal flush
  and without it; and a single regulation run started at 1e-300 so that it
  lives in the subnormal range (flush on / off);
* python-control: ``nlsys`` + ``input_output_response`` on the same loop
  (same equations), short horizon, in the same run.

Each figure is the best of ``--repeat`` runs (the machine may be shared);
the subnormal no-flush run (~8 s) is run once.
The last line printed is one JSON object.

    .venv/bin/python benchmarks/bench_simulation.py [--quick]
"""

from __future__ import annotations

import argparse
import json
import os
import time

import numpy as np


def best(fn, repeat):
    ts = []
    for _ in range(repeat):
        t0 = time.perf_counter()
        fn()
        ts.append(time.perf_counter() - t0)
    return min(ts)


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--quick", action="store_true", help="smaller sizes (smoke run)")
    ap.add_argument("--repeat", type=int, default=3)
    args = ap.parse_args()

    import sys

    sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
    from bench_compile import DESIGN, chapter5

    from dvsc.models import DiskDriveParameters, windage_model
    from dvsc.simulate import DvscController, Observer, ShapedNoise, simulate_batch, simulate_obdvsc

    A, B, C, ts, H, G, K, phi = chapter5()
    obs, ctl = Observer.plant(A, B, C, H), DvscController(A, B, G, K, phi)
    tpi = float(DiskDriveParameters().tpi)
    print(f"design: {DESIGN['chapter5']}")
    plant = (A, B, C)
    T, N = (2000, 2000) if args.quick else (20_000, 2_000)
    N1 = 200_000 if args.quick else 2_000_000
    dist = ShapedNoise(windage_model(), rms=1e-3, method="zoh")
    rng = np.random.default_rng(0)
    x0 = np.zeros((T, 4))
    x0[:, 0] = rng.uniform(-25, 25, T) / tpi
    threads = int(os.environ.get("NUMBA_NUM_THREADS", len(os.sched_getaffinity(0))))
    print(f"Chapter 5 loop: plant 4 states, observer 4 states, sat law; threads = {threads}, "
          f"cpu_count = {os.cpu_count()}, load average = {os.getloadavg()[0]:.2f}")

    # warm-up (compiles or loads the cached kernels)
    simulate_batch(plant, obs, ctl, n_steps=50, ts=ts, n_traj=70, disturbance=dist, seeds=1, record="none")
    simulate_batch(plant, obs, ctl, n_steps=50, ts=ts, n_traj=70, disturbance=np.zeros((70, 50)) + 1e-4,
                   record="none")
    simulate_batch(plant, obs, ctl, n_steps=50, ts=ts, n_traj=70, x0=x0[:70], record="none")
    simulate_obdvsc(plant, obs, ctl, n_steps=50, ts=ts, disturbance=dist, seed=1, record_states=False)
    rec = ("y", "u", "s_hat")  # what off-track %, RMS, peak/RMS u, boundary layer and reaching need
    simulate_obdvsc(plant, obs, ctl, n_steps=50, ts=ts, disturbance=dist, seed=1, record_states=False, record=rec)
    simulate_obdvsc(plant, obs, ctl, n_steps=50, ts=ts, x0=[1e-300, 0, 0, 0], record_states=False, record=rec)

    t_b = best(lambda: simulate_batch(plant, obs, ctl, n_steps=N, ts=ts, n_traj=T, disturbance=dist, seeds=1,
                                      record="none"), args.repeat)
    d_arr = np.empty((T, N))
    from dvsc.simulate._filters import filter_batch

    f = dist.discrete(ts)
    out = np.zeros((N, T))
    filter_batch(f.Ad, f.Bw, f.Cd[0], f.Dw[0], np.zeros((T, 4)), rng.standard_normal((N, T, 1)), out)
    d_arr[:] = out.T
    del out
    t_k = best(lambda: simulate_batch(plant, obs, ctl, n_steps=N, ts=ts, n_traj=T, disturbance=d_arr,
                                      record="none"), args.repeat)
    t_s = best(lambda: simulate_obdvsc(plant, obs, ctl, n_steps=N1, ts=ts, disturbance=dist, seed=1,
                                       record_states=False, record=rec), args.repeat)
    t_sa = best(lambda: simulate_obdvsc(plant, obs, ctl, n_steps=N1, ts=ts, disturbance=dist, seed=1,
                                        record_states=False), args.repeat)
    t_r = best(lambda: simulate_batch(plant, obs, ctl, n_steps=N, ts=ts, n_traj=T, x0=x0, record="none"),
               args.repeat)
    t_r0 = best(lambda: simulate_batch(plant, obs, ctl, n_steps=N, ts=ts, n_traj=T, x0=x0, record="none",
                                       flush=0.0), args.repeat)
    t_r1 = best(lambda: simulate_obdvsc(plant, obs, ctl, n_steps=N1, ts=ts, x0=[25 / tpi, 0, 0, 0],
                                        record_states=False, record=rec), args.repeat)
    # subnormal stress: a regulation run that starts near the bottom of the normal range
    # (the Chapter 5 loop's slowest mode, the observer pole 0.99992, keeps a 25-track run above 1e-90 for
    # 2e6 steps, so the ordinary runs above never meet subnormals)
    t_sub = best(lambda: simulate_obdvsc(plant, obs, ctl, n_steps=N1, ts=ts, x0=[1e-300, 0, 0, 0],
                                         record_states=False, record=rec), args.repeat)
    t_sub0 = best(lambda: simulate_obdvsc(plant, obs, ctl, n_steps=N1, ts=ts, x0=[1e-300, 0, 0, 0],
                                          record_states=False, record=rec, flush=0.0), 1)

    # python-control nlsys on the same loop: state [x (4), x_hat (4)], input d
    import control

    G, K, phi, GB = ctl.G, ctl.K, ctl.phi, ctl.GB
    gIA = ctl.G_IA
    Aoh, Bo, Ho = obs.A_obs, obs.B, obs.H

    def upd(t, z, d, params):
        x, xh = z[:4], z[4:]
        y = C[0] @ x
        sh = -(G @ xh)
        q = sh / phi
        sw = 1.0 if q > 1 else (-1.0 if q < -1 else q)
        u = (gIA @ xh + K * sw) / GB
        return np.concatenate([A @ x + B[:, 0] * (u + d[0]), Aoh @ xh + Bo * u + Ho * y])

    def out_fn(t, z, d, params):
        return z[:1]

    sysnl = control.nlsys(upd, out_fn, inputs=1, outputs=1, states=8, dt=ts)
    Nn = 2000
    tt = np.arange(Nn) * ts
    dd = d_arr[0, :Nn]
    z0 = np.concatenate([[1 / tpi, 0, 0, 0], np.zeros(4)])
    t_n = best(lambda: control.input_output_response(sysnl, tt, dd, z0), 1)
    # same loop with dvsc, to check that the two agree
    rz = simulate_obdvsc(plant, obs, ctl, n_steps=Nn, ts=ts, x0=z0[:4], disturbance=dd)
    resp = control.input_output_response(sysnl, tt, dd, z0)
    agree = float(np.max(np.abs(np.asarray(resp.outputs).ravel() - rz.y)) / np.max(np.abs(rz.y)))

    res = {
        "batched_steps_per_s": T * N / t_b,
        "batched_kernel_steps_per_s": T * N / t_k,
        "single_steps_per_s": N1 / t_s,
        "single_all_outputs_steps_per_s": N1 / t_sa,
        "regulation_steps_per_s": T * N / t_r,
        "regulation_no_flush_steps_per_s": T * N / t_r0,
        "single_regulation_steps_per_s": N1 / t_r1,
        "subnormal_regulation_flush_steps_per_s": N1 / t_sub,
        "subnormal_regulation_no_flush_steps_per_s": N1 / t_sub0,
        "nlsys_steps_per_s": Nn / t_n,
    }
    print(f"batched   {T} x {N}, windage noise, end to end : {res['batched_steps_per_s']:.3e} steps/s ({t_b:.3f} s)")
    print(f"batched   {T} x {N}, disturbance given (kernel): {res['batched_kernel_steps_per_s']:.3e} steps/s ({t_k:.3f} s)")
    print(f"single    1 x {N1}, windage noise, end to end : {res['single_steps_per_s']:.3e} steps/s ({t_s:.3f} s)"
          f"; recording all 8 series: {res['single_all_outputs_steps_per_s']:.3e} steps/s ({t_sa:.3f} s)")
    print(f"regulation {T} x {N}, no disturbance, flush   : {res['regulation_steps_per_s']:.3e} steps/s ({t_r:.3f} s)")
    print(f"regulation {T} x {N}, no disturbance, no flush: {res['regulation_no_flush_steps_per_s']:.3e} steps/s ({t_r0:.3f} s)")
    print(f"regulation 1 x {N1}, single trajectory       : {res['single_regulation_steps_per_s']:.3e} steps/s ({t_r1:.3f} s)")
    print(f"regulation 1 x {N1} from 1e-300 (subnormal range), flush   : "
          f"{res['subnormal_regulation_flush_steps_per_s']:.3e} steps/s ({t_sub:.3f} s)")
    print(f"regulation 1 x {N1} from 1e-300 (subnormal range), no flush: "
          f"{res['subnormal_regulation_no_flush_steps_per_s']:.3e} steps/s ({t_sub0:.3f} s)")
    print(f"python-control nlsys + input_output_response, 1 x {Nn}: {res['nlsys_steps_per_s']:.3e} steps/s "
          f"({t_n:.3f} s); max relative output difference vs dvsc {agree:.1e}")
    print(f"speed-up batched/nlsys = {res['batched_steps_per_s'] / res['nlsys_steps_per_s']:.0f}x, "
          f"regulation/disturbed = {res['regulation_steps_per_s'] / res['batched_steps_per_s']:.2f}")
    print(json.dumps(res))


if __name__ == "__main__":
    main()
