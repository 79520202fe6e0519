"""The exported C controller, compiled with the system compiler, against dvsc's own simulation (issue 10.6).

The harness closes the loop in C around the example's plant (the simulator's exact sub-sampled model)
with the example's disturbance samples (RRO, flutter, sensor, force, the torque record at twice the
rate), 1e4 steps; dvsc simulates the same loop (:func:`dvsc.simulate.simulate_loop`, compiled kernel).
The plant input and output of both must agree to 1e-12 of their largest value.
"""

from __future__ import annotations

import dataclasses
import shutil
import subprocess
from pathlib import Path

import numpy as np
import pytest

from dvsc.design.blocks import notch, second_order_section
from dvsc.export import c_code, write_c
from dvsc.pipeline import servo as SV
from dvsc.pipeline import servo_sim as SS
from dvsc.project import api
from dvsc.simulate import Disturbances, Recording, simulate_loop

EXAMPLE = Path(__file__).resolve().parents[2] / "examples" / "resonant_drive.toml"
STEPS = 10_000
#: The C step and dvsc's compiled kernel add the same terms in other orders (and the kernel fuses
#: multiply-adds): they differ by rounding only, ~1e-15 of the signals' size after 1e4 steps.
MATCH_REL = 1e-12

CC = shutil.which("cc")
pytestmark = pytest.mark.skipif(CC is None, reason="no system C compiler (cc)")

HARNESS = r"""
#include <stdio.h>
#include "ctl.h"
#include "plant.h"
int main(int argc, char **argv)
{
    FILE *fi = fopen(argv[1], "rb"), *fo = fopen(argv[2], "wb");
    static double din[N_STEPS * RATE], dout[N_STEPS], dsen[N_STEPS];
    double x[NP] = {0.0}, xn[NP], y, m, u;
    ctl_state st;
    int k, i, j;
    (void)argc;
    if (!fi || !fo) return 2;
    if (fread(din, sizeof(double), N_STEPS * RATE, fi) != N_STEPS * RATE) return 3;
    if (fread(dout, sizeof(double), N_STEPS, fi) != N_STEPS) return 3;
    if (fread(dsen, sizeof(double), N_STEPS, fi) != N_STEPS) return 3;
    ctl_init(&st);
    for (k = 0; k < N_STEPS; ++k) {
        y = 0.0;
        for (i = 0; i < NP; ++i) y += PC[i] * x[i];
        m = y + dout[k] + dsen[k];
        u = ctl_step(&st, m, NULL);
        for (i = 0; i < NP; ++i) {
            double acc = PB[i] * u;
            for (j = 0; j < NP; ++j) acc += PA[i][j] * x[j];
            for (j = 0; j < RATE; ++j) acc += PBS[j][i] * din[k * RATE + j];
            xn[i] = acc;
        }
        for (i = 0; i < NP; ++i) x[i] = xn[i];
        fwrite(&u, sizeof(double), 1, fo);
        fwrite(&y, sizeof(double), 1, fo);
    }
    fclose(fo);
    return 0;
}
"""


def _arr(name: str, M: np.ndarray) -> str:
    M = np.atleast_2d(M)
    rows = ", ".join("{" + ", ".join(repr(float(v)) for v in r) + "}" for r in M)
    return f"static const double {name}[{M.shape[0]}][{M.shape[1]}] = {{{rows}}};"


@pytest.fixture(scope="module")
def example():
    chk, key = api._check(EXAMPLE)
    omega = api._omega(chk.spec, chk.plant.ts)
    target = api._target(chk, omega)
    observer = api._observer(chk, target)
    (an,), _ = api._designs(chk, target, omega, lambda s: None, chosen_only=True)
    return chk, an, observer


def _controller(example, blocks: bool):
    chk, an, observer = example
    setup = chk.servo
    if blocks:
        ts = chk.plant.ts
        setup = dataclasses.replace(setup, input_blocks=(notch(14200.0, 6.0, 3000.0, ts),),
                                    output_blocks=(second_order_section([1.0, -0.5, 0.0], [1.0, -0.45, 0.0], ts),))
    k = SV.dvsc_controller(chk.plant, an.G, chk.parameters, observer, feedforward=chk.spec.observer.feedforward,
                           switching=chk.spec.dvsc.switching, setup=setup)
    return chk, setup, k


@pytest.mark.parametrize("blocks", [False, True], ids=["example", "with-blocks"])
def test_exported_c_matches_dvsc_simulation(example, blocks, tmp_path):
    chk, setup, k = _controller(example, blocks)
    ts = chk.plant.ts
    rate = SS.input_rate(setup)
    assert rate == 2  # the torque record enters at twice the controller rate
    dist = SS.realize(setup, STEPS, ts)
    (plant,) = SS.sim_plants([chk.plant], rate)
    obs, ctl, st = SS.sim_controller(k)
    r = simulate_loop(plant, ctl, observer=obs, n_steps=STEPS, ts=ts, structure=st,
                      disturbances=Disturbances(input=np.ravel(dist["input"]), output=dist["output"],
                                                sensor=dist["sensor"], input_rate=rate),
                      recording=Recording(series=("y", "u", "s_hat")))
    assert np.max(np.abs(r.s_hat)) < k.law.phi  # inside the boundary layer here: the loop is linear ...
    write_c(k, tmp_path, prefix="ctl")
    (tmp_path / "plant.h").write_text("\n".join([
        f"#define N_STEPS {STEPS}", f"#define RATE {rate}", f"#define NP {plant.n}",
        _arr("PA", plant.A), f"static const double PB[{plant.n}] = {{{', '.join(repr(float(v)) for v in plant.B)}}};",
        f"static const double PC[{plant.n}] = {{{', '.join(repr(float(v)) for v in plant.C)}}};",
        _arr("PBS", plant.B_sub), ""]))
    (tmp_path / "main.c").write_text(HARNESS)
    exe = tmp_path / "loop"
    cc = subprocess.run([CC, "-std=c99", "-O2", "-Wall", "-Wextra", "-Werror", "-pedantic", "-o", str(exe),
                         str(tmp_path / "main.c"), str(tmp_path / "ctl.c")], capture_output=True, text=True,
                        cwd=tmp_path)
    assert cc.returncode == 0, cc.stderr
    data = np.concatenate([np.ravel(dist["input"]), dist["output"], dist["sensor"]])
    data.astype("<f8").tofile(tmp_path / "in.bin")
    run = subprocess.run([str(exe), str(tmp_path / "in.bin"), str(tmp_path / "out.bin")], capture_output=True,
                         timeout=60)
    assert run.returncode == 0, run.stderr
    out = np.fromfile(tmp_path / "out.bin", "<f8").reshape(STEPS, 2)
    for j, ref in ((0, r.u), (1, r.y)):
        err = np.max(np.abs(out[:, j] - ref)) / np.max(np.abs(ref))
        assert err <= MATCH_REL, (j, err)


def test_exported_c_with_saturation_matches(example, tmp_path):
    """A boundary layer 1000x thinner: the law switches (sat) most of the time and the C step still matches."""
    chk, setup, k = _controller(example, False)
    law = dataclasses.replace(k.law, phi=k.law.phi * 1e-3, K=k.law.K * 1e-3)
    k = dataclasses.replace(k, law=law)
    ts = chk.plant.ts
    n = 2000
    dist = SS.realize(setup, n, ts)
    rate = SS.input_rate(setup)
    (plant,) = SS.sim_plants([chk.plant], rate)
    obs, ctl, st = SS.sim_controller(k)
    r = simulate_loop(plant, ctl, observer=obs, n_steps=n, ts=ts, structure=st,
                      disturbances=Disturbances(input=np.ravel(dist["input"]), output=dist["output"],
                                                sensor=dist["sensor"], input_rate=rate),
                      recording=Recording(series=("y", "u", "s_hat")))
    assert np.mean(np.abs(r.s_hat) > law.phi) > 0.5  # mostly outside the layer: sat is exercised
    code = c_code(k, prefix="ctl")
    (tmp_path / "ctl.h").write_text(code.header)
    (tmp_path / "ctl.c").write_text(code.source)
    (tmp_path / "plant.h").write_text("\n".join([
        f"#define N_STEPS {n}", f"#define RATE {rate}", f"#define NP {plant.n}", _arr("PA", plant.A),
        f"static const double PB[{plant.n}] = {{{', '.join(repr(float(v)) for v in plant.B)}}};",
        f"static const double PC[{plant.n}] = {{{', '.join(repr(float(v)) for v in plant.C)}}};",
        _arr("PBS", plant.B_sub), ""]))
    (tmp_path / "main.c").write_text(HARNESS)
    exe = tmp_path / "loop"
    cc = subprocess.run([CC, "-std=c99", "-O2", "-o", str(exe), str(tmp_path / "main.c"), str(tmp_path / "ctl.c")],
                        capture_output=True, text=True)
    assert cc.returncode == 0, cc.stderr
    np.concatenate([np.ravel(dist["input"]), dist["output"], dist["sensor"]]).astype("<f8").tofile(tmp_path / "in.bin")
    assert subprocess.run([str(exe), str(tmp_path / "in.bin"), str(tmp_path / "out.bin")], timeout=60).returncode == 0
    out = np.fromfile(tmp_path / "out.bin", "<f8").reshape(n, 2)
    err = np.max(np.abs(out[:, 0] - r.u)) / np.max(np.abs(r.u))
    assert err <= MATCH_REL, err
