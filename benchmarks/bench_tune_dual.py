"""Benchmark: one update of the two-actuator ``dvsc tune`` page against one grid point of ``dvsc design``.

The dual-stage tuner designs the multi-input DVSC of a setting exactly as
``dvsc design`` designs one point of its grid (target filter, multi-input
hyperplane, boundary layers, the implemented controller, the MIMO analysis:
PES, margins of each loop, peak |S|, stroke use) and then adds what the page
shows: the PES spectrum, the frequency responses of the drawings, a
stroke-limited run of 4096 steps and the panels. This script loads
``examples/dual_stage.toml`` with a start from the first point of its grid and
the baseline's first default crossover pair (no search), then for
``--updates`` seeded settings (target crossover, PZT weight, rho and both
alphas move: every update is a new design, the target filter only when its two
weights move) times

* the tuner's update (:meth:`dvsc.tune.DualTuneSession.update`, plus its plot
  columns and readout), and
* the baseline in the same run: the same setting designed as one grid point of
  ``dvsc design`` (:func:`dvsc.pipeline.dual.dual_target` +
  :func:`dvsc.pipeline.dual.design_dual_dvsc`, fresh, no cache),

and prints the ratio of the medians (CPU time of this thread; one BLAS thread as
the command runs). The last line is one JSON object.
"""

from __future__ import annotations

import os

for _var in ("OPENBLAS_NUM_THREADS", "OMP_NUM_THREADS", "MKL_NUM_THREADS"):
    os.environ.setdefault(_var, "1")  # before numpy is imported (the command does the same)

import argparse  # noqa: E402
import json  # noqa: E402
import time  # noqa: E402
from pathlib import Path  # noqa: E402

import numpy as np  # noqa: E402

from dvsc.pipeline.dual import design_dual_dvsc, dual_target  # noqa: E402
from dvsc.project.schema_dual import BASE_PZT, BASE_VCM  # noqa: E402
from dvsc.tune.dual_panels import dual_readout_html  # noqa: E402
from dvsc.tune.dual_session import DualTuneSession  # noqa: E402

FILE = Path(__file__).resolve().parents[1] / "examples" / "dual_stage.toml"


def start_choice(path: Path) -> dict:
    """The first point of the file's [dvsc] grid and the baseline's first default crossover pair (no search)."""
    from dvsc.project.api_dual import check_dual_file
    from dvsc.project.build_dual import settings_of

    chk = check_dual_file(path)
    st = settings_of(chk.spec)
    fs = 1.0 / chk.plant.ts
    return {"dvsc": {"crossover_hz": st.crossovers_hz[0], "pzt_noise": st.pzt_noises[0], "rho": st.rhos[0],
                     "pzt_weight": st.pzt_weights[0], "alphas": list(st.alphas[0])},
            "baseline": {"vcm_crossover_hz": fs / BASE_VCM[0], "pzt_crossover_hz": fs / BASE_PZT[0]}}


def settings_sequence(init, n: int, seed: int) -> list:
    """``n`` settings as a user drags the sliders: every one a new design."""
    rng = np.random.default_rng(seed)
    return [init.replace(crossover_hz=float(f"{rng.uniform(1800.0, 3500.0):.3g}"),
                         pzt_weight=float(f"{10 ** rng.uniform(-1.5, -0.5):.3g}"),
                         rho=float(f"{10 ** rng.uniform(5.0, 7.0):.3g}"),
                         alpha_vcm=round(float(rng.uniform(-0.8, -0.3)), 2),
                         alpha_pzt=round(float(rng.uniform(-0.8, -0.3)), 2)) for _ in range(n)]


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--updates", type=int, default=8)
    ap.add_argument("--seed", type=int, default=17)
    args = ap.parse_args()

    t0 = time.perf_counter()
    session = DualTuneSession.load(FILE, choice=start_choice(FILE))
    load_s = time.perf_counter() - t0
    first = session.update(session.initial_settings())
    if first.error is not None:
        raise SystemExit(f"no design at the start: {first.error}")
    st = session.settings0
    tuner, base = [], []
    for s in settings_sequence(session.initial_settings(), args.updates, args.seed):
        c0 = time.thread_time()
        v = session.update(s)
        v.plot_data()
        dual_readout_html(v)
        tuner.append(time.thread_time() - c0)
        if v.error is not None:
            raise SystemExit(f"no design at {s}: {v.error}")
        c0 = time.thread_time()
        tg = dual_target(session.design_plant, crossover_hz=s.crossover_hz, pzt_noise=s.pzt_noise, weights=st.weights)
        d = design_dual_dvsc(session.design_plant, tg, setup=session.setup, alphas=(s.alpha_vcm, s.alpha_pzt),
                             rho=s.rho, pzt_weight=s.pzt_weight, weights=st.weights, layer_sigmas=s.layer_sigmas,
                             switching=st.switching)
        base.append(time.thread_time() - c0)
        assert d.analysis.three_sigma == v.analysis.three_sigma  # the same design (the tuner's claim)
    t, b = np.median(tuner), np.median(base)
    print(f"dvsc tune on {FILE.name} (two actuators, {session.plant.n} states): load {load_s:.2f} s")
    print(f"{args.updates} updates: tuner median {t:.2f} s CPU (p90 {np.percentile(tuner, 90):.2f} s); one grid "
          f"point of dvsc design median {b:.2f} s CPU; ratio tuner / grid point {t / b:.2f}")
    print(json.dumps({"benchmark": "tune_dual_update", "file": "examples/dual_stage.toml", "updates": args.updates,
                      "tuner_median_cpu_s": round(float(t), 3), "tuner_p90_cpu_s": round(float(np.percentile(tuner, 90)), 3),
                      "grid_point_median_cpu_s": round(float(b), 3), "ratio": round(float(t / b), 3),
                      "load_average": round(os.getloadavg()[0], 2), "load_s": round(load_s, 2)}))


if __name__ == "__main__":
    main()
