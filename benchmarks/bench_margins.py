"""Benchmark: ``loop_margins`` with the certified (level-set) peak search against the exhaustive one.

The loops are the implemented servo loops of the example design files, built
exactly as ``dvsc design`` builds them (target filter, observer, the first
hyperplane of ``[hyperplane]``, the tuned baseline where the file has one):
the DVSC loop of ``examples/chapter5.toml``, the DVSC and baseline loops of
``examples/resonant_drive.toml`` and ``examples/rhp_zero.toml``, the DVSC loop of
``examples/resonant_actuator.toml``; plus the sharp loop of the tests (a closed-loop
mode of damping 0.001). Each is analysed on the default 2000-point pole-refined
grid of :func:`dvsc.analysis.servo.frequency_grid`.

"before": the same ``loop_margins`` call with the level-set search switched off,
i.e. the exhaustive refinement of every local maximum of the grid and every
complex pole's bracket (``dvsc.analysis.closedloop._refine_all_maxima``, the
algorithm before this change, kept as the fallback). "after": the default.
The two are timed alternately (A/B/A/B...), CPU time (``time.process_time``),
best of ``--repeat``, in the same process. Agreement: the difference of the
two peak values (dB) and of both against a dense independent evaluation (50
points per grid interval) must stay below 0.01 dB.

The last line printed is one JSON object: per loop ``before_ms``, ``after_ms``,
``speedup``, ``peak_db``, ``diff_db``, ``dense_deficit_db``; and ``loadavg``.
"""

from __future__ import annotations

import argparse
import importlib
import json
import os
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
FILES = ("chapter5.toml", "resonant_drive.toml", "resonant_actuator.toml", "rhp_zero.toml")


def example_loops() -> dict:
    """Name -> ServoLoop of the example files (as ``dvsc design`` assembles them)."""
    from dvsc.pipeline import servo as SV
    from dvsc.pipeline.servo import ServoSetup
    from dvsc.project.api import _designs, _omega, check_file, observer_of, target_of
    from dvsc.project.servo_run import _baseline

    out = {}
    for name in FILES:
        chk = check_file(ROOT / "examples" / name)
        om = _omega(chk.spec, chk.plant.ts)
        target = target_of(chk, om)
        ob = observer_of(chk, target)
        (an,), _ = _designs(chk, target, om, lambda s: None, chosen_only=True)
        setup = chk.servo if chk.servo is not None else ServoSetup()
        ctrl = SV.dvsc_controller(chk.plant, an.G, chk.parameters, ob, feedforward=bool(chk.spec.observer.feedforward),
                                  setup=setup)
        out[f"{name} DVSC"] = SV.loop_of(chk.plant, ctrl, setup)
        if chk.servo is not None:
            b, _ = _baseline(chk)
            if b is not None:
                out[f"{name} baseline"] = SV.loop_of(chk.plant, b, setup)
    return out


def sharp_loop(zeta: float = 0.001, theta: float = 0.3, dt: float = 1e-3):
    """The loop of tests/analysis: S = (z - p)(z - p*) / ((z - lam)(z - lam*)), closed-loop damping zeta."""
    import control

    r = np.exp(-zeta * theta / np.sqrt(1 - zeta**2))
    lam, p = r * np.exp(1j * theta), 0.5 * np.exp(1j * theta)
    num_S, den_S = np.real(np.poly([p, np.conj(p)])), np.real(np.poly([lam, np.conj(lam)]))
    return control.ss(control.tf(den_S - num_S, num_S, dt))


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeat", type=int, default=5, help="timed runs of each side (best is reported)")
    args = ap.parse_args()
    from dvsc.analysis.margins import margins
    from dvsc.analysis.servo import frequency_grid, loop_margins
    from dvsc.lti.freqresp import ReducedSystems

    CL = importlib.import_module("dvsc.analysis.closedloop")
    certified = CL._certified_peak

    cases = {}
    for name, loop in example_loops().items():
        cases[name] = (lambda lp=loop, w=frequency_grid(loop): loop_margins(lp, omega=w), (*loop.L, loop.ts))
    sh = sharp_loop()
    cases["sharp loop (damping 0.001)"] = (lambda: margins(sh), (sh.A, sh.B, sh.C, sh.D, sh.dt))

    def run(fn, exhaustive: bool):
        CL._certified_peak = (lambda *a: None) if exhaustive else certified
        try:
            t = time.process_time()
            m = fn()
            return time.process_time() - t, m
        finally:
            CL._certified_peak = certified

    out = {}
    print(f"{'loop':34s} {'before':>9s} {'after':>8s} {'speedup':>8s} {'peak dB':>12s} {'diff dB':>9s} {'dense':>9s}")
    for name, (fn, sysd) in cases.items():
        run(fn, False), run(fn, True)  # warm caches (numba kernel, imports)
        tb, ta = [], []
        for _ in range(args.repeat):  # alternate A/B so that the load of the machine hits both alike
            t, mb = run(fn, True)
            tb.append(t)
            t, ma = run(fn, False)
            ta.append(t)
        red = ReducedSystems(*sysd[:4], dt=sysd[4])
        w = ma.omega
        dense = np.concatenate([np.linspace(w[i], w[i + 1], 50, endpoint=False) for i in range(w.size - 1)] + [w[-1:]])
        ref = float(np.max(1.0 / np.abs(1.0 + red(dense)[:, 0, 0])))
        diff = ma.peak_sensitivity_db - mb.peak_sensitivity_db
        deficit = 20 * np.log10(ref) - ma.peak_sensitivity_db
        b, a = min(tb), min(ta)
        out[name] = {"before_ms": round(b * 1e3, 2), "after_ms": round(a * 1e3, 2), "speedup": round(b / a, 1),
                     "peak_db": ma.peak_sensitivity_db, "diff_db": diff, "dense_deficit_db": deficit}
        print(f"{name:34s} {b * 1e3:7.1f}ms {a * 1e3:6.1f}ms {b / a:7.1f}x {ma.peak_sensitivity_db:12.6f} "
              f"{diff:9.1e} {deficit:9.1e}")
    print(json.dumps({"loops": out, "loadavg": os.getloadavg()}))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
