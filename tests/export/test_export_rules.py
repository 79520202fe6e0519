"""``dvsc export`` of a file with ``[rules]``: the rules' controller, current estimator in C (eqs. 3.22-3.23).

``tests/rules/robust_small.toml`` has ``[rules] robust = true``; its robust design runs the current
estimator (eq. 3.23, ``x_est = xi + M (y - C xi)``, ``xi(k+1) = A x_est + B u``) behind an automatic
notch. The exported C step, compiled with the system compiler, closes the loop around the file's plant
on a realization of the file's force and sensor noise for 1e4 steps; dvsc simulates the same loop
(:func:`dvsc.simulate.simulate_loop`, compiled kernel). The plant input and output of both must agree to
1e-12 of their largest value. A second loop exercises the current form with what the robust design
lacks: bias augmentation, feedforward of ``d_hat``, an output block, the observer fed the plant input.
"""

from __future__ import annotations

import json
import shutil
import subprocess
from pathlib import Path

import numpy as np
import pytest
import scipy.linalg

from dvsc.design.blocks import notch, second_order_section
from dvsc.design.implemented import augmented_model, implemented_controller
from dvsc.export import write_c
from dvsc.pipeline import servo_sim as SS
from dvsc.project import api
from dvsc.project.api_export import ROBUST_RULES, RULES, export_file
from dvsc.project.build import family_members
from dvsc.project.rules_run import rules_design
from dvsc.simulate import Disturbances, Plant, Recording, simulate_loop

ROBUST = Path(__file__).resolve().parents[1] / "rules" / "robust_small.toml"
PLAIN = Path(__file__).resolve().parents[2] / "examples" / "rhp_zero_rules.toml"
STEPS = 10_000
#: As tests/export/test_export_c.py: the C step and the compiled kernel add the same terms in other
#: orders (the kernel folds M into the law's rows and fuses multiply-adds): rounding only.
MATCH_REL = 1e-12

CC = shutil.which("cc")

HARNESS = r"""
#include <stdio.h>
#include "ctl.h"
#include "plant.h"
int main(int argc, char **argv)
{
    FILE *fi = fopen(argv[1], "rb"), *fo = fopen(argv[2], "wb");
    static double din[N_STEPS], dout[N_STEPS], dsen[N_STEPS];
    double x[NP] = {0.0}, xn[NP], y, m, u;
    ctl_state st;
    int k, i, j;
    (void)argc;
    if (!fi || !fo) return 2;
    if (fread(din, sizeof(double), N_STEPS, fi) != N_STEPS) return 3;
    if (fread(dout, sizeof(double), N_STEPS, fi) != N_STEPS) return 3;
    if (fread(dsen, sizeof(double), N_STEPS, fi) != N_STEPS) return 3;
    ctl_init(&st);
    for (k = 0; k < N_STEPS; ++k) {
        y = 0.0;
        for (i = 0; i < NP; ++i) y += PC[i] * x[i];
        m = y + dout[k] + dsen[k];
        u = ctl_step(&st, m, NULL);
        for (i = 0; i < NP; ++i) {
            double acc = PB[i] * (u + din[k]);
            for (j = 0; j < NP; ++j) acc += PA[i][j] * x[j];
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


def _vec(name: str, v: np.ndarray) -> str:
    return f"static const double {name}[{np.size(v)}] = {{{', '.join(repr(float(x)) for x in np.ravel(v))}}};"


def _c_loop(k, plant, din, dout, dsen, tmp_path: Path) -> np.ndarray:
    """The exported step of ``k`` around ``plant`` (rate 1) in C: ``(N, 2)`` of ``u, y``."""
    n = din.size
    write_c(k, tmp_path, prefix="ctl")
    rows = ", ".join("{" + ", ".join(repr(float(v)) for v in r) + "}" for r in np.atleast_2d(plant.A))
    (tmp_path / "plant.h").write_text("\n".join([
        f"#define N_STEPS {n}", f"#define NP {plant.n}",
        f"static const double PA[{plant.n}][{plant.n}] = {{{rows}}};", _vec("PB", plant.B), _vec("PC", plant.C), ""]))
    (tmp_path / "main.c").write_text(HARNESS)
    exe = tmp_path / "loop"
    cc = subprocess.run([CC, "-std=c99", "-O2", "-Wall", "-Wextra", "-Werror", "-pedantic", "-o", str(exe),
                         str(tmp_path / "main.c"), str(tmp_path / "ctl.c")], capture_output=True, text=True,
                        cwd=tmp_path)
    assert cc.returncode == 0, cc.stderr
    np.concatenate([din, dout, dsen]).astype("<f8").tofile(tmp_path / "in.bin")
    run = subprocess.run([str(exe), str(tmp_path / "in.bin"), str(tmp_path / "out.bin")], capture_output=True,
                         timeout=60)
    assert run.returncode == 0, run.stderr
    return np.fromfile(tmp_path / "out.bin", "<f8").reshape(n, 2)


def _dvsc_loop(k, plant, din, dout, dsen):
    obs, ctl, st = SS.sim_controller(k)
    return simulate_loop(plant, ctl, observer=obs, n_steps=din.size, ts=k.ts, structure=st,
                         disturbances=Disturbances(input=din, output=dout, sensor=dsen),
                         recording=Recording(series=("y", "u", "s_hat")))


def _rel(out: np.ndarray, r) -> list[float]:
    return [float(np.max(np.abs(out[:, j] - ref)) / np.max(np.abs(ref))) for j, ref in ((0, r.u), (1, r.y))]


@pytest.fixture(scope="module")
def exported(tmp_path_factory):
    """``dvsc export`` of the robust file, and the file's checked spec."""
    d = tmp_path_factory.mktemp("export-rules")
    res = export_file(ROBUST, out=d)
    chk, _ = api._check(ROBUST)
    return res, chk


def test_export_of_rules_file_is_the_robust_design(exported):
    """controller.json holds the matrices of the robust design's controller (what ``dvsc design`` runs)."""
    res, chk = exported
    rules = rules_design(chk, family_members(chk.spec) if chk.spec.family is not None else [], lambda s: None)
    assert hasattr(rules, "removed") and rules.form == "current"  # robust rules chose the current estimator
    doc = json.loads(Path(res.files[2]).read_text(encoding="utf-8"))
    assert doc["design"] == ROBUST_RULES and res.design == ROBUST_RULES
    assert doc["rho"] == rules.rho
    c, k = doc["controller"], rules.controller
    for f in ("A", "B", "C", "D"):
        assert np.array_equal(np.array(c[f], float), getattr(k, f)), f
    assert c["observer"]["form"] == "current"
    assert np.array_equal(np.array(c["observer"]["M"], float), k.observer.M)
    assert np.array_equal(np.array(c["law"]["G"], float), k.law.G)
    assert (c["law"]["K"], c["law"]["phi"]) == (k.law.K, k.law.phi)
    assert len(c["input_blocks"]) == len(k.input_blocks) >= 1  # the automatic notch(es)
    src = Path(res.files[1]).read_text(encoding="utf-8")
    assert "M_OBS" in src and "H_OBS" not in src


def test_export_of_plain_rules_file_is_what_dvsc_design_scores(tmp_path):
    """``[rules]`` without robust: the exported controller is ``dvsc design``'s DVSC controller, bit for bit."""
    res = export_file(PLAIN, out=tmp_path)
    k = api.design_file(PLAIN).servo.controllers["DVSC"]
    doc = json.loads(Path(res.files[2]).read_text(encoding="utf-8"))
    assert doc["design"] == RULES
    for f in ("A", "B", "C", "D"):
        assert np.array_equal(np.array(doc["controller"][f], float), getattr(k, f)), f
    assert np.array_equal(np.array(doc["controller"]["law"]["G"], float), k.law.G)


@pytest.mark.skipif(CC is None, reason="no system C compiler (cc)")
def test_exported_rules_c_matches_dvsc_simulation(exported, tmp_path):
    """The robust controller's exported C step (current form, notch) in closed loop: 1e4 steps of noise."""
    res, chk = exported
    k = res.controller
    assert k.observer.form == "current"
    dist = SS.realize(chk.servo, STEPS, chk.plant.ts)
    din, dout, dsen = (np.ravel(dist[w]) for w in ("input", "output", "sensor"))
    assert np.any(din) and np.any(dsen)  # the file's force and sensor noise
    (plant,) = SS.sim_plants([chk.plant], 1)
    r = _dvsc_loop(k, plant, din, dout, dsen)
    out = _c_loop(k, plant, din, dout, dsen, tmp_path)
    assert np.all(np.isfinite(out)) and np.max(np.abs(r.y)) > 0
    err = _rel(out, r)
    assert max(err) <= MATCH_REL, err


@pytest.mark.skipif(CC is None, reason="no system C compiler (cc)")
def test_current_form_with_bias_feedforward_and_blocks_matches(tmp_path):
    """Current estimator with bias augmentation, feedforward, input and output blocks; the law saturates too."""
    ts = 1e-4
    A, B, C = np.array([[1.0, ts], [0.0, 1.0]]), np.array([[ts * ts / 2], [ts]]), np.array([[1.0, 0.0]])
    Aa, _, Ca, _, _ = augmented_model(A, B, C, "bias")
    P = scipy.linalg.solve_discrete_are(Aa.T, Ca.T, np.diag([1e-6, 1e-2, 1e-2]), np.array([[1e-4]]))
    M = P @ Ca.T @ np.linalg.inv(Ca @ P @ Ca.T + 1e-4)  # current-estimator (filtered) Kalman gain, eq. 3.23
    k = implemented_controller((A, B, C), [1e3, 1.0], K=0.004, phi=0.01, H=M[:, 0], form="current",
                               augmentation="bias", feedforward=True, ts=ts,
                               input_blocks=(notch(1200.0, 6.0, 300.0, ts),),
                               output_blocks=(second_order_section([1.0, -0.5, 0.0], [1.0, -0.45, 0.0], ts),))
    assert k.feedforward and k.observer.form == "current" and np.any(k.observer.d_row)
    n = 4000
    rng = np.random.default_rng(7)
    din = 0.05 + 0.02 * rng.standard_normal(n)  # a bias for d_hat to take and feed forward
    dsen = 1e-4 * rng.standard_normal(n)
    dout = np.zeros(n)
    plant = Plant(A, B, C, dt=ts)
    r = _dvsc_loop(k, plant, din, dout, dsen)
    assert np.mean(np.abs(r.s_hat) > k.law.phi) > 0.01  # the switching term leaves the layer at times
    assert np.max(np.abs(r.y)) < 1.0  # a bounded loop
    err = _rel(_c_loop(k, plant, din, dout, dsen, tmp_path), r)
    assert max(err) <= MATCH_REL, err
