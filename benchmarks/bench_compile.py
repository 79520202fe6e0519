"""Kernel compile cost and speed: a 32-state resonant plant vs the Chapter 5 plant (issue 15.5).

For each plant the first ``simulate_obdvsc`` call runs in a fresh process with
empty kernel caches (``DVSC_KERNEL_CACHE`` and ``NUMBA_CACHE_DIR`` point to new
temporary folders), so its CPU time is the whole cold cost: code generation,
numba compilation and a short run. Then, in the same process:

* ``record_cpu_s``: a second call with another ``record=`` selection (it must
  not compile again);
* ``batch_compile_cpu_s``: the first ``simulate_batch`` call (cold);
* ``single_steps_per_s`` / ``batched_steps_per_s``: steady-state speed, best
  of ``--repeat`` runs, recording ``y, u, s_hat`` (single) / summaries only
  (batched), with white input noise generated in the kernel.

Plants:

* ``resonant32``: rigid body + 15 lightly damped modes (2 to 20 kHz, damping
  0.02 to 0.05, alternating signs), ts = 20 us, continuous model sampled with
  ``dvsc.lti.c2d``: 32 states, 32-state prediction observer (Kalman gain),
  hyperplane from an LQR gain (both Riccati equations by SciPy) with
  ``G`` its left eigenvector at the real closed-loop eigenvalue nearest 0
  (so that ``A_eq = A - B F``, eq. 2.37).
* ``chapter5``: the Chapter 5 loop (listing C.2: 4 states, qLTR hyperplane
  rho = 1e14, alpha = -0.92).

CPU seconds are ``time.process_time()`` of the measuring process (all its
threads); the machine may be shared, so wall times would mislead. The last
line printed is one JSON object.

    .venv/bin/python benchmarks/bench_compile.py [--quick] [--plants resonant32,chapter5]
"""

from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
import tempfile
import time

import numpy as np


def _lqr_hyperplane(Ad, Bd, C, H, rho, alpha=None):
    """``G`` as the left eigenvector of ``Ad - Bd F`` (SciPy LQR gain) at a real eigenvalue (eq. 2.37)."""
    import scipy.linalg as sla

    from dvsc.lti import left_eigenvector

    n = Ad.shape[0]
    X = sla.solve_discrete_are(Ad, Bd, rho * C.T @ C + 1e-6 * np.eye(n), np.array([[1.0]]))
    F = np.linalg.solve(1.0 + Bd.T @ X @ Bd, Bd.T @ X @ Ad)
    ev = np.linalg.eigvals(Ad - Bd @ F)
    real = ev[np.abs(ev.imag) <= 1e-12 * np.abs(ev)].real
    a = float(real[np.argmin(np.abs(real if alpha is None else real - alpha))])
    return np.ravel(left_eigenvector(Ad - Bd @ F, a, B=Bd)), a


def resonant32():
    """The 32-state benchmark loop: ``(A, B, C, ts, H, G, K, phi)``."""
    import scipy.linalg as sla

    from dvsc.lti import c2d

    ts = 20e-6
    fs = np.geomspace(2e3, 2.0e4, 15)
    zs = np.linspace(0.02, 0.05, 15)
    gs = np.array([(-1) ** i * 0.3 / (1 + i) for i in range(15)])
    n = 32
    A = np.zeros((n, n))
    B = np.zeros((n, 1))
    C = np.zeros((1, n))
    kr = 1e8
    A[0, 1] = 1.0
    B[1, 0] = kr
    C[0, 0] = 1.0
    for i, (f, z, g) in enumerate(zip(fs, zs, gs)):
        w = 2 * np.pi * f
        j = 2 + 2 * i
        A[j, j + 1] = 1.0
        A[j + 1, j] = -w * w
        A[j + 1, j + 1] = -2 * z * w
        B[j + 1, 0] = g * kr
        C[0, j] = 1.0
    Ad, Bd = c2d(A, B, ts)
    # SciPy's Riccati solvers (this loop only has to be stable; its design quality does not matter here)
    P = sla.solve_discrete_are(Ad.T, C.T, 1e6 * Bd @ Bd.T, np.array([[1.0]]))
    H = Ad @ P @ C.T @ np.linalg.inv(C @ P @ C.T + 1.0)
    G, alpha = _lqr_hyperplane(Ad, Bd, C, H, 1e12)
    phi = 1e-6
    return Ad, Bd, C, ts, H, G, phi * (1 - alpha), phi


def chapter5():
    """The Chapter 5 loop (listing C.2): ``(A, B, C, ts, H, G, K, phi)``."""
    from dvsc.design import qltr_hyperplanes
    from dvsc.lti import dlqe
    from dvsc.models import DiskDriveParameters, disk_drive_plant_discrete

    sysd = disk_drive_plant_discrete(DiskDriveParameters())
    A, B, C = (np.asarray(m, float) for m in (sysd.A, sysd.B, sysd.C))
    ts = float(sysd.dt)
    alpha = -0.92
    try:
        kf = dlqe(A, np.diag([0.05, 0.0, 0.0, 0.0]), C, np.diag([1.0, 0.0, 0.0, 0.0]), 1.0)
        H = A @ kf.M
        G = np.ravel(qltr_hyperplanes(A, B, C, H, alpha, [1e14]).designs[0].G)
        DESIGN["chapter5"] = "qLTR rho 1e14 (listing C.2)"
    except Exception as exc:  # the design layer may be mid-change; the kernel's cost does not depend on it
        from dvsc.lti import left_eigenvector, place

        H = place(A.T, C.T, [0.95, 0.9, 0.85, 0.8]).F.T
        F = place(A, B, [alpha, 0.5, 0.4, 0.3]).F
        G = np.ravel(left_eigenvector(A - B @ F, alpha, B=B))
        DESIGN["chapter5"] = f"fallback: placement hyperplane ({type(exc).__name__} in the qLTR design)"
    phi = ts
    return A, B, C, ts, H, G, phi * (1 - alpha), phi


PLANTS = {"resonant32": resonant32, "chapter5": chapter5}
DESIGN = {"resonant32": "SciPy LQR hyperplane (see resonant32)"}
#: input white-noise standard deviation (input units; our choice, small enough to stay near the layer)
NOISE = {"resonant32": 1e-6, "chapter5": 1e-7}


def measure(name: str, quick: bool, repeat: int) -> dict:
    """Run in a fresh process with empty caches (see the module docstring)."""
    from dvsc.simulate import DvscController, Observer, WhiteNoise, simulate_batch, simulate_obdvsc

    A, B, C, ts, H, G, K, phi = PLANTS[name]()
    obs = Observer.plant(A, B, C, H)
    ctl = DvscController(A, B, G, K, phi)
    plant = (A, B, C)
    x0 = np.zeros(A.shape[0])
    x0[0] = 1e-7
    noise = WhiteNoise(NOISE[name])
    common = dict(n_steps=200, ts=ts, x0=x0, disturbance=noise, seed=1)
    t0 = time.process_time()
    simulate_obdvsc(plant, obs, ctl, **common)
    first = time.process_time() - t0
    t0 = time.process_time()
    simulate_obdvsc(plant, obs, ctl, record=("y", "u"), record_states=False, **common)
    rec = time.process_time() - t0
    t0 = time.process_time()
    simulate_batch(plant, obs, ctl, n_steps=200, ts=ts, n_traj=70, x0=x0, disturbance=noise, seeds=1,
                   record="none")
    bfirst = time.process_time() - t0

    big = A.shape[0] > 8
    N1 = (20_000 if quick else 200_000) if big else (200_000 if quick else 2_000_000)
    T, N = ((256, 500) if quick else (2048, 1000)) if big else ((2000, 1000) if quick else (20_000, 2000))

    def best(fn):
        out = []
        for _ in range(repeat):
            s = time.perf_counter()
            fn()
            out.append(time.perf_counter() - s)
        return min(out)

    t_s = best(lambda: simulate_obdvsc(plant, obs, ctl, n_steps=N1, ts=ts, x0=x0, disturbance=noise, seed=1,
                                       record=("y", "u", "s_hat"), record_states=False))
    t_b = best(lambda: simulate_batch(plant, obs, ctl, n_steps=N, ts=ts, n_traj=T, x0=x0, disturbance=noise,
                                      seeds=1, record="none"))
    return {"plant": name, "design": DESIGN.get(name), "states": int(A.shape[0]), "observer_states": int(obs.m),
            "first_call_cpu_s": first, "record_cpu_s": rec, "batch_compile_cpu_s": bfirst,
            "single_steps_per_s": N1 / t_s, "batched_steps_per_s": T * N / t_b,
            "single_steps": N1, "batch": [T, N]}


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--quick", action="store_true", help="smaller runs for the speed figures")
    ap.add_argument("--repeat", type=int, default=3)
    ap.add_argument("--plants", default="resonant32,chapter5")
    ap.add_argument("--child", help=argparse.SUPPRESS)
    args = ap.parse_args()
    if args.child:
        print(json.dumps(measure(args.child, args.quick, args.repeat)))
        return
    results = {}
    print(f"cpu_count = {os.cpu_count()}, load average = {os.getloadavg()[0]:.2f}")
    for name in args.plants.split(","):
        with tempfile.TemporaryDirectory(prefix="dvsc-bench-") as tmp:
            env = dict(os.environ, DVSC_KERNEL_CACHE=os.path.join(tmp, "k"), NUMBA_CACHE_DIR=os.path.join(tmp, "n"))
            cmd = [sys.executable, __file__, "--child", name, "--repeat", str(args.repeat)]
            if args.quick:
                cmd.append("--quick")
            proc = subprocess.run(cmd, env=env, capture_output=True, text=True)
            if proc.returncode != 0:
                print(proc.stdout + proc.stderr, file=sys.stderr)
                raise SystemExit(f"{name}: the measuring process failed (rc {proc.returncode})")
            r = json.loads(proc.stdout.strip().splitlines()[-1])
        results[name] = r
        print(f"{name:10s} {r['states']:2d} states: first simulate_obdvsc {r['first_call_cpu_s']:7.1f} CPU-s, "
              f"new record= {r['record_cpu_s']:6.2f} CPU-s, first simulate_batch {r['batch_compile_cpu_s']:7.1f} CPU-s; "
              f"single {r['single_steps_per_s']:.3e} steps/s, batched {r['batched_steps_per_s']:.3e} steps/s")
    print(json.dumps(results))


if __name__ == "__main__":
    main()
