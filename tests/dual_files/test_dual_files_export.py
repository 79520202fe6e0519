"""``dvsc export`` of the two-actuator example: the C controller, compiled with the system compiler, against dvsc's
own stroke-limited simulation (issue 17, Done when: the example runs through export; the structure of
tests/export/test_export_c.py).

The harness closes the loop in C around the bare nominal plant (VCM + PZT, the end stop on the PZT displacement)
with the file's disturbance samples (RRO, flutter, sensor, force at the VCM); the exported step gives the VCM
and PZT commands after the controller's input blocks and the PZT command limit. dvsc simulates the same loop
(:func:`dvsc.pipeline.dual_sim.simulate_dual`: the plant with the controller's blocks, numpy), 1e4 scored steps
after the file's start-up. The commands and the measured position of both must agree to 1e-12 of their
largest value.

How close two double-precision runs of this loop can be is set by the law itself: it applies ``(G B)^-1``
(condition number ~4e3 here), so the VCM command of dvsc's numpy simulation is itself only within ~8e-13
of its value computed in extended precision. The C sums are therefore checked twice: accumulated in
``long double`` (``-DCTL_ACC="long double"``, the export's switch), against 1e-12; and as exported (double
sums), the PZT command and the position against 1e-12 and the VCM command against ``2 cond(G B) eps``
(two double evaluations of the law, each within about ``cond(G B) eps`` of the exact value); with the law
saturating or the limits acting, the VCM command of both builds against that bound.
"""

from __future__ import annotations

import dataclasses
import json
import shutil
import subprocess
from pathlib import Path

import numpy as np
import pytest

from dvsc.design.multi_implemented import anti_windup
from dvsc.errors import InputError
from dvsc.export.c_dual import multi_c_code, multi_controller_export
from dvsc.pipeline.dual_design import redesign
from dvsc.pipeline.dual_sim import simulate_dual
from dvsc.pipeline.servo_sim import realize
from dvsc.project import api_dual
from dvsc.project.build_dual import settings_of

STEPS = 10_000
#: The C step and numpy add the same terms in other orders: they differ by rounding only (~1e-15 of the
#: signals' size after 1e4 steps)
MATCH_REL = 1e-12

CC = shutil.which("cc")
needs_cc = pytest.mark.skipif(CC is None, reason="no system C compiler (cc) to build the exported controller")

HARNESS = r"""
#include <stdio.h>
#include "ctl.h"
#include "plant.h"
int main(int argc, char **argv)
{
    FILE *fi = fopen(argv[1], "rb"), *fo = fopen(argv[2], "wb");
    static double din[N_TOTAL], dout[N_TOTAL];
    double x[NP] = {0.0}, xn[NP], yp, y, ym;
    ctl_state st;
    ctl_outputs o;
    int k, i, j;
    (void)argc;
    if (!fi || !fo) return 2;
    if (fread(din, sizeof(double), N_TOTAL, fi) != N_TOTAL) return 3;
    if (fread(dout, sizeof(double), N_TOTAL, fi) != N_TOTAL) return 3;
    ctl_init(&st);
    for (k = 0; k < N_TOTAL; ++k) {
        { CTL_ACC a = 0.0, b = 0.0;
          for (i = 0; i < NP; ++i) { a += CP[i] * x[i]; b += CV[i] * x[i]; }
          yp = (double)a; y = (double)b; }
        if (k >= SETTLE && STROKE > 0.0) yp = (yp > STROKE) ? STROKE : ((yp < -STROKE) ? -STROKE : yp);
        y += yp;
        ym = y + dout[k];
        ctl_step(&st, ym, 0.0, &o);
        for (i = 0; i < NP; ++i) {
            CTL_ACC acc = PB[i][0] * o.u[0] + PB[i][1] * o.u[1] + PB[i][0] * din[k];
            for (j = 0; j < NP; ++j) acc += PA[i][j] * x[j];
            xn[i] = (double)acc;
        }
        for (i = 0; i < NP; ++i) x[i] = xn[i];
        fwrite(o.u, sizeof(double), 2, fo);
        fwrite(&ym, sizeof(double), 1, fo);
        fwrite(&o.limited, sizeof(int), 1, fo);
    }
    fclose(fo);
    return 0;
}
"""


def _arr(name, M):
    M = np.atleast_2d(M)
    rows = ", ".join("{" + ", ".join(repr(float(v)) for v in r) + "}" for r in M)
    return f"static const double {name}[{M.shape[0]}][{M.shape[1]}] = {{{rows}}};"


def _vec(name, v):
    return f"static const double {name}[{len(v)}] = {{{', '.join(repr(float(x)) for x in v)}}};"


@pytest.fixture(scope="module")
def exported(cli, session, small):
    """``dvsc export small --out OUT`` (the design cached by ``session``): ``(cli result, OUT, check, design)``."""
    _, out = session
    r = cli(["export", small, "--out", out, "--prefix", "ctl"])
    assert r.exit_code == 0, r.output + repr(r.exception)
    chk, key = api_dual._check(small)
    choice = json.loads((out / "design" / "design.json").read_text())["choice"]
    d, _ = redesign(chk.plant, chk.setup, settings_of(chk.spec), choice)
    return r, out, chk, d


def _close_loop(tmp_path, code, chk, *, stroke, settle, wide=False):
    """Compile the exported files with the harness (sums in ``long double`` when ``wide``) and run
    ``settle + STEPS`` steps: ``(u (total, 2), y_m, limited)``."""
    plant = chk.plant  # bare: the controller's input blocks are in the exported step
    tmp_path.mkdir(parents=True, exist_ok=True)
    total = settle + STEPS
    (tmp_path / "ctl.h").write_text(code.header)
    (tmp_path / "ctl.c").write_text(code.source)
    (tmp_path / "plant.h").write_text("\n".join([
        f"#define N_TOTAL {total}", f"#define SETTLE {settle}", f"#define NP {plant.n}",
        f"#define STROKE {float(stroke)!r}", _arr("PA", plant.A), _arr("PB", plant.B), _vec("CP", plant.C[1]),
        _vec("CV", plant.C[0] - plant.C[1]), ""]))
    (tmp_path / "main.c").write_text(HARNESS)
    exe = tmp_path / "loop"
    flags = ["-DCTL_ACC=long double"] if wide else []
    cc = subprocess.run([CC, "-std=c99", "-O2", "-Wall", "-Wextra", "-Werror", "-pedantic", *flags, "-o", str(exe),
                         str(tmp_path / "main.c"), str(tmp_path / "ctl.c"), "-lm"], capture_output=True, text=True,
                        cwd=tmp_path)
    assert cc.returncode == 0, cc.stderr
    d = realize(chk.setup, total, plant.ts, samples=False)  # what simulate_dual draws (same setup, seed)
    d_in = np.asarray(d["input"], float).reshape(total, -1)[:, 0]
    np.concatenate([d_in, d["output"] + d["sensor"]]).astype("<f8").tofile(tmp_path / "in.bin")
    run = subprocess.run([str(exe), str(tmp_path / "in.bin"), str(tmp_path / "out.bin")], capture_output=True,
                         timeout=60)
    assert run.returncode == 0, run.stderr
    rec = np.dtype([("u", "<f8", (2,)), ("y", "<f8"), ("lim", "<i4")])
    out = np.fromfile(tmp_path / "out.bin", rec)
    assert out.shape == (total,)
    return out["u"], out["y"], out["lim"]


def _errors(c_u, c_y, sim, settle):
    """Largest difference of the scored VCM command, PZT command and measured position, relative to their largest
    value."""
    return [float(np.max(np.abs(got - ref)) / np.max(np.abs(ref)))
            for got, ref in ((c_u[settle:, 0], sim.u[:, 0]), (c_u[settle:, 1], sim.u[:, 1]), (c_y[settle:], sim.pes))]


def _check_match(tmp_path, code, chk, k, sim, *, stroke, settle, label, strict=True, vcm_bound=None):
    """Both builds (module docstring; ``strict=False``: the VCM command of the wide build against the bound as
    well, for the runs with the law saturating or the limits acting; ``vcm_bound``: the anti-windup's rounding
    added to the bound); returns the outputs of the build as exported."""
    wide = _errors(*_close_loop(tmp_path / "wide", code, chk, stroke=stroke, settle=settle, wide=True)[:2], sim, settle)
    c_u, c_y, lim = _close_loop(tmp_path / "double", code, chk, stroke=stroke, settle=settle)
    plain = _errors(c_u, c_y, sim, settle)
    bound = 2.0 * np.linalg.cond(k.law.GB) * np.finfo(float).eps + (0.0 if vcm_bound is None else vcm_bound)
    print(f"dual export, {label}: max relative difference (u_vcm, u_pzt, y_m) long-double sums {wide}, "
          f"double sums {plain} (VCM bound {bound:.3g})")
    assert wide[1] <= MATCH_REL and wide[2] <= MATCH_REL and wide[0] <= (MATCH_REL if strict else max(MATCH_REL, bound))
    assert plain[1] <= MATCH_REL and plain[2] <= MATCH_REL and plain[0] <= max(MATCH_REL, bound), (plain, bound)
    return c_u, c_y, lim


@needs_cc
def test_exported_dual_c_matches_dvsc_simulation(exported, tmp_path):
    r, out, chk, d = exported
    folder = out / "export"
    assert {p.name for p in folder.iterdir()} == {"ctl.h", "ctl.c", "controller.json"}
    assert "exported the DVSC controller as c (design reused from" in r.output
    settle = chk.setup.transient_steps
    sim = simulate_dual(d.plant, d.controller, chk.setup, n_steps=STEPS, transient_steps=settle, name="DVSC")
    assert sim.fraction_outside < 0.05  # mostly inside the layers here (the switching case is the next test)

    class Files:  # the files dvsc export wrote, as they are
        header = (folder / "ctl.h").read_text()
        source = (folder / "ctl.c").read_text()

    assert f"#define CTL_SETTLE_STEPS {settle}" in Files.header and "#define CTL_N_ACTUATORS 2" in Files.header
    _check_match(tmp_path, Files, chk, d.controller, sim, stroke=chk.plant.stroke, settle=settle, label="the file")
    # controller.json: the very controller (matrices at full precision) and the design's choice
    doc = json.loads((folder / "controller.json").read_text())
    k = doc["controller"]
    assert np.array_equal(np.array(k["law"]["G"]), d.controller.law.G)
    assert np.array_equal(np.array(k["A"]), d.controller.A)
    assert np.array_equal(np.array(k["observer"]["H"]), d.controller.H)
    assert k["actuators"] == ["vcm", "pzt"] and k["inputs"] == ["y", "r"] and k["settle_steps"] == settle
    assert [len(k["input_blocks"][a]) for a in ("vcm", "pzt")] == [len(b) for b in d.plant.input_blocks]
    assert k["command_limit"] == {"actuator": "pzt", "u_max": chk.plant.stroke / abs(chk.plant.pzt.dc_gain)}
    aw = anti_windup(_twin(d.controller), d.plant.input_blocks)  # the compensator simulate_dual and the C step use
    assert k["anti_windup"]["actuator"] == "pzt" and np.array_equal(np.array(k["anti_windup"]["A"]), aw.A)
    assert np.array_equal(np.array(k["anti_windup"]["F"]), aw.F) and np.array_equal(k["anti_windup"]["Bu"], aw.Bu)
    assert np.array_equal(np.array(k["anti_windup"]["B"]), d.controller.law.B)
    assert doc["choice"] == json.loads((out / "design" / "design.json").read_text())["choice"]


@needs_cc
def test_exported_prediction_form_matches_too(exported, tmp_path):
    """The example's search chose the current observer; the prediction form of eq. 2.28 (the other choice of
    ``[dvsc] observer``) exports and matches dvsc's simulation as well."""
    _, out, chk, d = exported
    choice = json.loads((out / "design" / "design.json").read_text())["choice"]
    assert choice["dvsc"].get("observer") == "current" and type(d.controller).__name__ == "CurrentDvscController"
    choice["dvsc"]["observer"] = "prediction"
    dp, _ = redesign(chk.plant, chk.setup, settings_of(chk.spec), choice)
    k, settle = dp.controller, chk.setup.transient_steps
    assert type(k).__name__ == "MultiImplementedController"
    sim = simulate_dual(dp.plant, k, chk.setup, n_steps=STEPS, transient_steps=settle, name="DVSC")
    code = multi_c_code(k, dp.plant.input_blocks, u_max=chk.plant.stroke / abs(chk.plant.pzt.dc_gain),
                        settle_steps=settle, prefix="ctl")
    assert "A_HC" in code.source and "M_OBS" not in code.source
    _check_match(tmp_path, code, chk, k, sim, stroke=chk.plant.stroke, settle=settle, label="prediction form")


def _twin(k):
    """The prediction-form controller whose compensator a current-observer DVSC uses (itself for the prediction form)."""
    return k.model_twin() if hasattr(k, "model_twin") else k


def _aw_rounding(k, blocks, free, u_vcm):
    """First-order rounding bound on the VCM command from the anti-windup (the small-stroke case): each run
    computes the PZT command, ``n`` terms, to ``gamma_n max|u_pzt|`` (Higham, Accuracy and Stability, eq. 3.5;
    ``max|u_pzt|`` the unlimited run's: with the compensator the PZT command is that loop's), and the deficit
    ``d`` with it; the compensator carries an error in ``d`` to its VCM command ``v_aw = -F_aw xi`` with at
    most the l1 norm of its impulse response (the l-infinity gain). Two runs: twice that, relative to the VCM
    command's largest value."""
    aw = anti_windup(_twin(k), blocks)
    eps = np.finfo(float).eps
    n = 1 + sum(np.atleast_2d(b.A).shape[0] for b in blocks[aw.limited] if np.size(b.A))
    gamma = n * eps / (1 - n * eps)
    x, l1, A = aw.Bu.copy(), 0.0, aw.closed
    for _ in range(20 * STEPS):  # its slowest pole, |z| ~ 0.993, decays by ~1e-600 over these steps
        l1 += abs(float(aw.F[0] @ x))
        x = A @ x
    return 2.0 * gamma * l1 * np.max(np.abs(free.u[:, 1])) / np.max(np.abs(u_vcm))


@needs_cc
@pytest.mark.parametrize("case", ["switching", "at-stroke-limit", "small-stroke"])
def test_exported_dual_c_matches_with_the_law_and_the_limit_active(exported, case, tmp_path):
    """Layers 0.4x as wide (the law saturates, sat, on ~10 % of the steps), a stroke 0.9x the unlimited run's largest
    PZT displacement (the end stop and the command limit act on a few steps), or a stroke half the unlimited loop's PZT 3-sigma (0.18x the example's: the limit acts on ~15 %
    of the steps and the anti-windup carries the VCM): the C step still matches. In the last case the VCM
    command also carries the compensator's rounding (:func:`_aw_rounding`: bound 1.8e-11 with the law's, measured
    4.6e-12 / 7.5e-12 with long-double / double sums); the PZT command and the position stay within 1e-12."""
    _, _, chk, d = exported
    k, stroke = d.controller, chk.plant.stroke
    vcm_bound = None
    if case == "switching":
        k = dataclasses.replace(k, law=dataclasses.replace(k.law, phi=k.law.phi * 0.4, K=k.law.K * 0.4))
    settle = chk.setup.transient_steps
    if case == "at-stroke-limit":  # 0.9 of the unlimited run's largest PZT displacement: the limit acts now and then
        free = simulate_dual(d.plant, k, chk.setup, n_steps=STEPS, transient_steps=settle, stroke=None)
        stroke = 0.9 * float(np.max(np.abs(free.pzt)))
    if case == "small-stroke":
        free = simulate_dual(d.plant, k, chk.setup, n_steps=STEPS, transient_steps=settle, stroke=None)
        stroke = 0.5 * free.pzt_three_sigma
    u_max = stroke / abs(chk.plant.pzt.dc_gain)
    sim = simulate_dual(d.plant, k, chk.setup, n_steps=STEPS, transient_steps=settle, stroke=stroke, name="DVSC")
    if case != "switching":  # the limit acts: the VCM command carries the compensator's rounding too
        vcm_bound = _aw_rounding(k, d.plant.input_blocks, free, sim.u[:, 0])
    code = multi_c_code(k, d.plant.input_blocks, u_max=u_max, settle_steps=settle, prefix="ctl")
    c_u, _, lim = _check_match(tmp_path, code, chk, k, sim, stroke=stroke, settle=settle, label=case,
                               strict=False, vcm_bound=vcm_bound)
    if case == "switching":
        assert sim.fraction_outside > 0.05  # sat is exercised
    else:
        assert sim.fraction_command_limited * STEPS >= 5 and sim.fraction_at_limit * STEPS >= 5
        assert np.max(np.abs(c_u[settle:, 1])) == u_max  # the C step clipped the PZT command exactly there
        assert np.mean(lim[settle:]) == sim.fraction_command_limited  # ... on the same steps
    if case == "small-stroke":
        assert sim.fraction_command_limited > 0.1 and np.max(np.abs(sim.pes_aw)) > np.max(np.abs(sim.pes)) / 10


STEP_HARNESS = r"""
#include <stdio.h>
#include "ctl.h"
int main(int argc, char **argv)
{
    FILE *fi = fopen(argv[1], "rb"), *fo = fopen(argv[2], "wb");
    ctl_state st;
    ctl_outputs o;
    int i;
    (void)argc;
    if (!fi || !fo) return 2;
    for (;;) {
        ctl_init(&st);
        st.settle = 0;
        if (fread(st.xi, sizeof(double), CTL_N_OBSERVER, fi) != CTL_N_OBSERVER) break;
        ctl_step(&st, 0.0, 0.0, &o);
        for (i = 0; i < CTL_N_ACTUATORS; ++i) fwrite(&o.sw[i], sizeof(double), 1, fo);
        for (i = 0; i < CTL_N_ACTUATORS; ++i) fwrite(&o.v[i], sizeof(double), 1, fo);
    }
    fclose(fo);
    return 0;
}
"""


@needs_cc
@pytest.mark.parametrize("switching", ["sat", "sgn", "unit"])
def test_exported_dual_law_step_by_step(exported, switching, tmp_path):
    """One step of the exported law from given observer states, S from 0.1 to 10 layers: the switching terms
    and the law's outputs against the law evaluated in numpy (as :func:`dvsc.pipeline.dual_sim.simulate_dual`),
    within the rounding error bound of the two evaluations (``gamma_n = n eps / (1 - n eps)`` per dot product of
    ``n`` terms, the ``(G B)^-1`` product of a rounded vector; Higham, Accuracy and Stability, eq. 3.5)."""
    _, _, chk, d = exported
    k = d.controller
    law = dataclasses.replace(k.law, switching=switching)
    k = dataclasses.replace(k, law=law)
    code = multi_c_code(k, d.plant.input_blocks, prefix="ctl")
    assert ("#include <math.h>" in code.source) == (switching == "unit")
    (tmp_path / "ctl.h").write_text(code.header)
    (tmp_path / "ctl.c").write_text(code.source)
    (tmp_path / "main.c").write_text(STEP_HARNESS)
    exe = tmp_path / "step"
    cc = subprocess.run([CC, "-std=c99", "-O2", "-Wall", "-Wextra", "-Werror", "-pedantic", "-o", str(exe),
                         str(tmp_path / "main.c"), str(tmp_path / "ctl.c"), "-lm"], capture_output=True, text=True)
    assert cc.returncode == 0, cc.stderr
    rng = np.random.default_rng(17)
    n = law.A.shape[0]
    X = rng.standard_normal((400, n))
    E = X - np.outer(X @ k.model_C[0], k.M[:, 0]) if hasattr(k, "M") else X  # the estimates the law sees
    W = -(E @ law.G.T) / law.phi
    X *= (10.0 ** rng.uniform(-1.0, 1.0, 400) / np.max(np.abs(W), axis=1))[:, None]  # max |S_i / phi_i| in 0.1 .. 10
    X.astype("<f8").tofile(tmp_path / "x.bin")
    run = subprocess.run([str(exe), str(tmp_path / "x.bin"), str(tmp_path / "o.bin")], capture_output=True, timeout=60)
    assert run.returncode == 0, run.stderr
    got = np.fromfile(tmp_path / "o.bin", "<f8").reshape(len(X), 4)
    GIA, GBi, eps = law.G - law.G @ law.A, np.linalg.inv(law.GB), np.finfo(float).eps
    gamma = lambda m: m * eps / (1 - m * eps)  # noqa: E731
    outside = 0
    for xi, g in zip(X, got):
        # the law's estimate: the observer state itself (prediction form), or the current estimate of the
        # filter form x_hat = x_bar + M (e - C x_bar) with e = y - r = 0 (as dvsc.pipeline.dual_sim computes it)
        x = xi + k.M[:, 0] * (0.0 - float(k.model_C[0] @ xi)) if hasattr(k, "M") else xi
        # ... computed to gamma_{n+2} (|x_bar| + |M| |C| |x_bar|) in each run (zero for the prediction form)
        x_err = gamma(n + 2) * (np.abs(xi) + np.abs(k.M[:, 0]) * (np.abs(k.model_C[0]) @ np.abs(xi))) \
            if hasattr(k, "M") else np.zeros(n)
        S = -(law.G @ x)
        w = S / law.phi
        sw = {"sat": np.clip(w, -1.0, 1.0), "sgn": np.sign(S), "unit": w / max(float(np.sqrt(w @ w)), 1.0)}[switching]
        outside += bool(np.any(np.abs(w) > 1.0))
        t = GIA @ x + law.K * sw
        v = GBi @ t
        # |S| and |w| are exact to gamma_n |G| |x|; sw to a few ulps more (one division, the unit vector's norm)
        s_err = (gamma(n + 4) * (np.abs(law.G) @ np.abs(x)) + 2 * np.abs(law.G) @ x_err) / law.phi
        assert np.all(np.abs(g[:2] - sw) <= 2 * s_err + 8 * eps * np.abs(sw)), (g[:2], sw)
        t_err = gamma(n + 2) * (np.abs(GIA) @ np.abs(x) + np.abs(law.K * sw)) + np.abs(law.K) * np.abs(g[:2] - sw) \
            + 2 * np.abs(GIA) @ x_err
        v_err = gamma(2) * (np.abs(GBi) @ np.abs(t)) + np.abs(GBi) @ t_err
        assert np.all(np.abs(g[2:] - v) <= 2 * v_err), (g[2:], v, v_err)
    assert 0.2 * len(X) < outside < len(X)  # inside and outside the layers


def test_export_arguments_refused_before_any_work(cli, small, tmp_path):
    out = tmp_path / "o"
    r = cli(["export", small, "--out", out, "--prefix", "1bad"])
    assert r.exit_code == 2 and "prefix must be a C identifier" in r.output
    r = cli(["export", small, "--out", out, "--format", "py"])
    assert r.exit_code == 2 and "--format 'py': expected one of c" in r.output
    assert not out.exists()


def test_multi_export_refuses_what_it_cannot_write(exported):
    _, _, chk, d = exported
    with pytest.raises(InputError, match="one sequence of input blocks per actuator"):
        multi_c_code(d.controller, d.plant.input_blocks[:1])
    with pytest.raises(InputError, match="u_max must be a positive finite number"):
        multi_controller_export(d.controller, d.plant.input_blocks, u_max=-1.0)
    with pytest.raises(InputError, match="limited must be an actuator index"):
        multi_c_code(d.controller, d.plant.input_blocks, u_max=1.0, limited=2)
    with pytest.raises(InputError, match="must be a MultiImplementedController"):
        multi_c_code(object())


def test_python_export_file_takes_a_two_actuator_file(exported, small, tmp_path):
    """``dvsc.project.api_export.export_file`` (the Python entry of ``dvsc export``) hands a two-actuator
    file to the dual exporter: the same files, byte for byte, as the command wrote from the same design."""
    from dvsc.project.api_export import export_file

    _, out, _, _ = exported
    r = export_file(small, out=tmp_path / "py", prefix="ctl", design=out / "design" / "design.json")
    names = sorted(Path(f).name for f in r.files)
    assert names == ["controller.json", "ctl.c", "ctl.h"]
    for n in names:
        assert (tmp_path / "py" / "export" / n).read_bytes() == (out / "export" / n).read_bytes(), n
