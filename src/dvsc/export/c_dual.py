"""C99 code for one control step of the multi-input (dual-stage) DVSC law as implemented (issue 17).

The same writer as :mod:`dvsc.export.c` (its number format, arrays and identifier rules): one call of
``<prefix>_step(&state, y, r, &out)`` per sample, with the signals of
:class:`dvsc.design.multi_implemented.MultiImplementedController` and the loop of
:func:`dvsc.pipeline.dual_sim.simulate_dual` (``m`` actuators, channel ``i``)::

    y, r       measured head position and target (output units); the observer sees e = y - r - C . xa
    S          = -G . x_hat                                   (one sliding variable per actuator)
    v          = (G B)^-1 [G (I - A) . x_hat + K .* sw],  sw_i = sat(S_i / phi_i), sgn(S_i),
                 or the unit vector w / max(||w||, 1), w = Phi^-1 S      (the per-channel boundary-layer law)
               with the same (G B)^-1 and G (I - A) as dvsc's simulation (so the same rounding)
    start-up   the first SETTLE_STEPS steps: v = -F . x_hat (the linear law inside the layers) and no
               command limit, so the loop settles into track following from rest (dvsc's transient)
    v'         = v + v_aw,  v_aw = -F_aw . xa                  (anti-windup: the other actuators take over)
    u_i        = input blocks_i (v'_i)                        -> what actuator i gets (the outputs)
    limit      |u_l| > U_MAX on the limited channel l (the PZT): d = +-U_MAX - u_l, u_l = +-U_MAX
    update     z_i <- A_i z_i + B_i v'_i,   x_hat <- (A - H C) x_hat + H e + B . v,
               xa <- A . xa + B . v_aw + B_u d       (the model of what the limit took away)

with the anti-windup compensator ``xa, F_aw, B_u`` of
:func:`dvsc.design.multi_implemented.anti_windup` (only with a command limit; without one ``v' = v``):
the observer and the law see the loop they would have had without the limit.

A DVSC with a current observer (:class:`dvsc.pipeline.dual_current.CurrentDvscController`) keeps
``x_bar`` as its observer state and runs the law on the current estimate, as
:func:`dvsc.pipeline.dual_sim.simulate_dual` does::

    correct    x_hat = x_bar + M (e - C . x_bar)              (filter form; e as above)
    S, v       as above, from x_hat
    update     x_bar <- A . x_hat + B . v                     (the compensator: that of the prediction twin)

Every new state is computed from the old ones before any is stored. ``<prefix>_init`` sets every
state to zero and the start-up counter to ``SETTLE_STEPS``; set ``st.settle = 0`` after it to skip
the start-up. The unit-vector law needs ``sqrt`` (``<math.h>``, link with ``-lm``); ``sat`` and ``sgn``
need no library.

The sums are accumulated in ``<PREFIX>_ACC`` (``double`` unless defined before the header, e.g.
``-D<PREFIX>_ACC="long double"``). The law applies ``(G B)^-1``, whose condition number (~4e3 in the
example) costs as many ulps on the commands: any two double-precision runs of the loop, dvsc's own
simulation included, agree on the VCM command to about ``cond(G B) eps`` of its size, not better
(tests/dual_files/test_dual_files_export.py measures it).
"""

from __future__ import annotations

import dataclasses
from pathlib import Path
from typing import Any, Sequence

import numpy as np

from .._result import Result
from ..design.multi_implemented import AntiWindup, MultiImplementedController, anti_windup as _anti_windup
from ..pipeline.dual_current import CurrentDvscController
from ..errors import InputError
from .c import _blocks, _f, _ident, _mat, _vec, _write

__all__ = ["DualCCode", "multi_c_code", "write_multi_c", "multi_controller_export", "multi_example"]


@dataclasses.dataclass(frozen=True, repr=False)
class DualCCode(Result):
    """Generated C99 files for one multi-input controller.

    Attributes
    ----------
    header, source : str
        ``<prefix>.h`` and ``<prefix>.c``.
    prefix : str
    m : int
        Actuators (outputs of the step).
    n_observer : int
        Observer states.
    n_blocks : tuple of int
        Input-block states per actuator.
    u_max : float or None
        Command limit of the limited channel (None: none).
    settle_steps : int

    Examples
    --------
    >>> code = multi_c_code(multi_example(), prefix="ds")
    >>> "void ds_step(ds_state *st, double y, double r, ds_outputs *out)" in code.header, code.m
    (True, 2)
    """

    header: str = dataclasses.field(repr=False)
    source: str = dataclasses.field(repr=False)
    prefix: str = "dvsc"
    m: int = 0
    n_observer: int = 0
    n_blocks: tuple = ()
    u_max: float | None = None
    settle_steps: int = 0


def multi_example() -> MultiImplementedController:
    """A small two-input DVSC controller (two first-order actuators on one output), for the examples.

    Returns
    -------
    MultiImplementedController

    Examples
    --------
    >>> multi_example().outputs
    ('u_vcm', 'u_pzt', 'S_vcm', 'S_pzt')
    """
    from ..design.multi_implemented import multi_implemented_controller

    return multi_implemented_controller(([[1.0, 0.0], [0.0, 0.5]], [[1e-4, 0.0], [0.0, 1e-3]], [[1.0, 1.0]]),
                                        [[1e4, 0.0], [0.0, 1e3]], K=[0.5, 0.6], phi=[1.0, 1.0], H=[[0.3], [0.1]],
                                        ts=1e-4, names=("vcm", "pzt"))


def _chains(blocks: Sequence[Sequence[Any]], m: int) -> list:
    """Per channel ``(A, B, C, D)`` of its blocks in signal order (the law's output first, the actuator's last)."""
    bl = tuple(tuple(b) for b in blocks) if blocks is not None else ((),) * m
    if len(bl) != m:
        raise InputError(f"blocks must give one sequence of input blocks per actuator ({m}); got {len(bl)}")
    # DualStagePlant.with_input_blocks order: the first block is next to the actuator
    return [_blocks(tuple(reversed(b))) for b in bl]


def _limit(u_max: Any, limited: Any, m: int) -> tuple[float | None, int]:
    """``(u_max or None, limited channel in 0 .. m-1)``; ``limited`` may count from the end (-1: the last)."""
    if isinstance(limited, bool) or not isinstance(limited, (int, np.integer)) or not -m <= limited < m:
        raise InputError(f"limited must be an actuator index in -{m} .. {m - 1}; got {limited!r}")
    lc = int(limited) % m
    if u_max is None:
        return None, lc
    try:
        u = float(u_max)
    except (TypeError, ValueError):
        u = float("nan")
    if not 0.0 < u < float("inf"):
        raise InputError(f"u_max must be a positive finite number or None; got {u_max!r}")
    return u, lc


def multi_c_code(controller: MultiImplementedController, blocks: Sequence[Sequence[Any]] | None = None, *,
                 u_max: float | None = None, limited: int = -1, settle_steps: int = 0, prefix: str = "dvsc",
                 name: str = "", anti_windup: AntiWindup | None = None) -> DualCCode:
    """C99 source and header of one control step of a multi-input ``controller`` (module docstring).

    Parameters
    ----------
    controller : MultiImplementedController or CurrentDvscController
        The DVSC controller as implemented (its outputs ``u_i`` are the input blocks' inputs ``v_i``).
    blocks : sequence of sequences of blocks, optional
        Per actuator, its fixed input blocks (``A, B, C, D`` each) in
        :meth:`~dvsc.models.dual_stage.DualStagePlant.with_input_blocks` order (the first next to the
        actuator), e.g. ``design.plant.input_blocks``. Default: none.
    u_max : float, optional
        Command limit of the channel ``limited`` (module docstring); None: no limit.
    limited : int
        Its index (default the last actuator: the PZT).
    settle_steps : int
        Start-up steps with the linear law and no command limit.
    prefix : str
        A C identifier for the functions, types and macros.
    name : str
        A description put in the files' comments.
    anti_windup : AntiWindup, optional
        With ``u_max``: the compensator (default
        :func:`~dvsc.design.multi_implemented.anti_windup` of ``controller``, ``blocks`` and ``limited``,
        as :func:`dvsc.pipeline.dual_sim.simulate_dual` builds it).

    Returns
    -------
    DualCCode

    Raises
    ------
    InputError
        Not a MultiImplementedController, blocks of the wrong count, a bad limit, count or prefix, a
        non-finite number.

    Examples
    --------
    >>> code = multi_c_code(multi_example(), u_max=2.0, settle_steps=16)
    >>> "#define DVSC_U_MAX 2.0" in code.header, "#define DVSC_SETTLE_STEPS 16" in code.header
    (True, True)
    """
    _check_controller(controller)
    cur = isinstance(controller, CurrentDvscController)
    p = _ident(prefix)
    P = p.upper()
    k, law = controller, controller.law
    m, n = law.m, law.A.shape[0]
    if isinstance(settle_steps, bool) or not isinstance(settle_steps, (int, np.integer)) or settle_steps < 0:
        raise InputError(f"settle_steps must be an integer >= 0; got {settle_steps!r}")
    um, lc = _limit(u_max, limited, m)
    chains = _chains(blocks, m)
    nz = [c[0].shape[0] for c in chains]
    what = f" for {name}" if name else ""
    names = [o[2:] for o in k.outputs[:m]]
    gbi = np.linalg.inv(law.GB)
    aw = _compensator(k, blocks, um, lc, anti_windup)
    header = f"""/* {p}.h: one control step of the {m}-actuator DVSC law as implemented{what}.
 * Generated by dvsc (dvsc.export.c_dual); C99, double precision{', sqrt from <math.h> (-lm)'
                                                                   if law.switching == 'unit' else ', no library'}.
 *
 * Call {p}_init(&st) once, then at every sample (ts = {_f(k.ts)} s):
 *     {p}_step(&st, y, r, &out);
 * y: measured head position, r: target (output units); out.u[i]: the command of actuator i
 * ({', '.join(f'{i} = {x}' for i, x in enumerate(names))}), after its input blocks and the command limit.
 * out also gets the sliding variables S = -G x_hat, the switching terms, the law's outputs v before the
 * blocks and whether the limit acted. The first {P}_SETTLE_STEPS steps (st.settle) run the linear law
 * u = -F x_hat without the command limit (start-up from rest); st.settle = 0 skips them.
 *
 * Conventions (dvsc): {k.conventions}
 */
#ifndef {P}_H
#define {P}_H

#define {P}_TS {_f(k.ts)}
#define {P}_N_ACTUATORS {m}
#define {P}_N_OBSERVER {n}
#define {P}_U_MAX {_f(um) if um is not None else '0.0'}
#define {P}_LIMITED {lc if um is not None else -1}
#define {P}_SETTLE_STEPS {int(settle_steps)}
#define {P}_ANTI_WINDUP {int(aw is not None)}
#ifndef {P}_ACC
#define {P}_ACC double   /* type of the sums (define it as long double for wider accumulation) */
#endif

typedef struct {{
    double xi[{max(n, 1)}];       /* observer state ({'x_bar, the prediction of the current estimate' if cur else 'x_hat'}) */
""" + "".join(f"    double z{i}[{max(nz[i], 1)}];       /* input-block states of {names[i]} */\n" for i in range(m)) + \
        (f"    double xa[{n}];       /* anti-windup model: what the command limit took away */\n"
         if aw is not None else "") + \
        f"""    long settle;       /* start-up steps left (linear law, no command limit) */
}} {p}_state;

typedef struct {{
    double u[{m}];      /* actuator commands ({', '.join(names)}) */
    double s[{m}];      /* sliding variables S = -G x_hat */
    double sw[{m}];     /* switching terms (S_i / phi_i during the start-up) */
    double v[{m}];      /* inputs of the blocks: the law's outputs with the anti-windup feedback */
    int limited;       /* 1 when the command limit acted this step */
}} {p}_outputs;

void {p}_init({p}_state *st);
void {p}_step({p}_state *st, double y, double r, {p}_outputs *out);

#endif /* {P}_H */
"""
    L = [f"/* {p}.c: generated by dvsc (dvsc.export.c_dual){what}; see {p}.h. */"]
    if law.switching == "unit":
        L.append("#include <math.h>")
    obs = [_mat("A_OBS", law.A), _vec("M_OBS", k.M[:, 0]), _vec("C_OBS", k.model_C[0])] if cur else \
        [_mat("A_HC", k.applied_form()[0]), _vec("H_OBS", k.H)]
    L += [f'#include "{p}.h"', "", f"#define NX {n}", f"#define M {m}", "",
          *obs, _mat("B_OBS", law.B), _mat("G_MAT", law.G),
          _mat("G_IA", law.G - law.G @ law.A),
          _mat("F_MAT", law.F), _mat("GB_INV", gbi), _vec("K_GAIN", law.K), _vec("PHI", law.phi)]
    for i, (Az, Bz, Cz, Dz) in enumerate(chains):
        L += [_mat(f"A_Z{i}", Az), _vec(f"B_Z{i}", Bz), _vec(f"C_Z{i}", Cz),
              f"static const double D_Z{i} = {_f(Dz[0, 0])};"]
    if aw is not None:
        L += [_mat("A_AW", aw.A), _mat("B_AW", aw.B), _mat("F_AW", aw.F), _vec("BU_AW", aw.Bu), _vec("C_AW", aw.C)]
    L += ["", f"void {p}_init({p}_state *st)", "{", "    int i;",
          f"    for (i = 0; i < {max(n, 1)}; ++i) st->xi[i] = 0.0;"]
    if aw is not None:
        L += [f"    for (i = 0; i < {n}; ++i) st->xa[i] = 0.0;"]
    L += [f"    for (i = 0; i < {max(nz[i], 1)}; ++i) st->z{i}[i] = 0.0;" for i in range(m)]
    L += [f"    st->settle = {P}_SETTLE_STEPS;", "}", "",
          f"void {p}_step({p}_state *st, double y, double r, {p}_outputs *out)", "{",
          "    int i, j, lin;", f"    {P}_ACC acc;", "    double e, w[M], t[M], v[M], vc[M], u[M];",
          f"    double xi_new[{max(n, 1)}];", f"    {'double xh[NX], innov;' if cur else 'const double *xh = st->xi;'}"]
    if aw is not None:
        L += ["    double d, vaw[M];", f"    double xa_new[{n}];"]
    L += [f"    double z{i}_new[{max(nz[i], 1)}];" for i in range(m)]
    L += ["    lin = st->settle > 0;", "    if (lin) st->settle -= 1;", "    e = y - r;",
          "    out->limited = 0;"]
    if aw is not None:
        L += ["    d = 0.0;","    /* anti-windup: the observer sees the loop without the limit, e = y - r - C xa */",
              "    acc = 0.0;", f"    for (j = 0; j < {n}; ++j) acc += C_AW[j] * st->xa[j];",
              "    e -= (double)acc;"]
    if cur:
        L += ["    /* current estimate (filter form): x_hat = x_bar + M (e - C x_bar) */", "    acc = 0.0;",
              "    for (j = 0; j < NX; ++j) acc += C_OBS[j] * st->xi[j];", "    innov = e - (double)acc;",
              "    for (i = 0; i < NX; ++i) xh[i] = st->xi[i] + M_OBS[i] * innov;"]
    L += [
          "    /* sliding variables S = -G x_hat */",
          "    for (i = 0; i < M; ++i) {", "        acc = 0.0;",
          "        for (j = 0; j < NX; ++j) acc += G_MAT[i][j] * xh[j];",
          "        out->s[i] = -(double)acc;", "    }",
          "    if (lin) {  /* the linear law inside the layers: v = -F x_hat */",
          "        for (i = 0; i < M; ++i) {", "            acc = 0.0;",
          "            for (j = 0; j < NX; ++j) acc += F_MAT[i][j] * xh[j];",
          "            v[i] = -(double)acc;", "            out->sw[i] = out->s[i] / PHI[i];", "        }",
          "    } else {  /* the full law: v = (G B)^-1 [G (I - A) x_hat + K sw], = -F x_hat inside the layers */"]
    if law.switching == "sat":
        L += ["        for (i = 0; i < M; ++i) {", "            w[i] = out->s[i] / PHI[i];",
              "            out->sw[i] = (w[i] > 1.0) ? 1.0 : ((w[i] < -1.0) ? -1.0 : w[i]);", "        }"]
    elif law.switching == "sgn":
        L += ["        for (i = 0; i < M; ++i) {", "            w[i] = out->s[i] / PHI[i];",
              "            out->sw[i] = (w[i] > 0.0) ? 1.0 : ((w[i] < 0.0) ? -1.0 : 0.0);", "        }"]
    else:
        L += ["        acc = 0.0;",
              "        for (i = 0; i < M; ++i) { w[i] = out->s[i] / PHI[i]; acc += w[i] * w[i]; }",
              "        acc = sqrt((double)acc);", "        if (acc < 1.0) acc = 1.0;",
              "        for (i = 0; i < M; ++i) out->sw[i] = w[i] / (double)acc;"]
    L += ["        for (i = 0; i < M; ++i) {", "            acc = 0.0;",
          "            for (j = 0; j < NX; ++j) acc += G_IA[i][j] * xh[j];",
          "            t[i] = (double)acc + K_GAIN[i] * out->sw[i];", "        }",
          "        for (i = 0; i < M; ++i) {", "            acc = 0.0;",
          "            for (j = 0; j < M; ++j) acc += GB_INV[i][j] * t[j];",
          "            v[i] = (double)acc;", "        }",
          "    }", "    for (i = 0; i < M; ++i) vc[i] = v[i];  /* the law's outputs (the observer's input) */"]
    if aw is not None:
        L += ["    /* anti-windup feedback: the other actuators take over, v = v + v_aw, v_aw = -F_aw xa */",
              "    for (i = 0; i < M; ++i) {", "        acc = 0.0;",
              f"        for (j = 0; j < {n}; ++j) acc += F_AW[i][j] * st->xa[j];", "        vaw[i] = -(double)acc;",
              "        v[i] += vaw[i];", "    }"]
    L += ["    /* input blocks: u_i = C_i z_i + D_i v_i */"]
    for i in range(m):
        L += [f"    u[{i}] = D_Z{i} * v[{i}];", f"    for (j = 0; j < {nz[i]}; ++j) u[{i}] += C_Z{i}[j] * st->z{i}[j];"]
    if um is not None:
        L += [f"    /* command limit on {names[lc]}, behind its blocks: d = what the limit took away */",
              f"    if (!lin && (u[{lc}] > {P}_U_MAX || u[{lc}] < -{P}_U_MAX)) {{",
              f"        w[0] = (u[{lc}] > 0.0) ? {P}_U_MAX : -{P}_U_MAX;",
              *([f"        d = w[0] - u[{lc}];"] if aw is not None else []), f"        u[{lc}] = w[0];",
              "        out->limited = 1;", "    }"]
    for i in range(m):
        L += [f"    for (i = 0; i < {nz[i]}; ++i) {{", f"        acc = B_Z{i}[i] * v[{i}];",
              f"        for (j = 0; j < {nz[i]}; ++j) acc += A_Z{i}[i][j] * st->z{i}[j];",
              f"        z{i}_new[i] = (double)acc;", "    }"]
    if cur:
        L += ["    /* observer update: x_bar <- A x_hat + B v, fed the law's outputs */",
              "    for (i = 0; i < NX; ++i) {", "        acc = 0.0;",
              "        for (j = 0; j < NX; ++j) acc += A_OBS[i][j] * xh[j];"]
    else:
        L += ["    /* observer update (prediction form, eq. 2.28), fed the law's outputs */",
              "    for (i = 0; i < NX; ++i) {", "        acc = H_OBS[i] * e;",
              "        for (j = 0; j < NX; ++j) acc += A_HC[i][j] * st->xi[j];"]
    L += ["        for (j = 0; j < M; ++j) acc += B_OBS[i][j] * vc[j];", "        xi_new[i] = (double)acc;", "    }",
          "    for (i = 0; i < NX; ++i) st->xi[i] = xi_new[i];"]
    if aw is not None:
        L += ["    /* anti-windup model: xa <- A xa + B v_aw + B_u d */", f"    for (i = 0; i < {n}; ++i) {{",
              "        acc = BU_AW[i] * d;", f"        for (j = 0; j < {n}; ++j) acc += A_AW[i][j] * st->xa[j];",
              "        for (j = 0; j < M; ++j) acc += B_AW[i][j] * vaw[j];",
              "        xa_new[i] = (double)acc;", "    }", f"    for (i = 0; i < {n}; ++i) st->xa[i] = xa_new[i];"]
    L += [f"    for (i = 0; i < {nz[i]}; ++i) st->z{i}[i] = z{i}_new[i];" for i in range(m)]
    L += ["    for (i = 0; i < M; ++i) { out->u[i] = u[i]; out->v[i] = v[i]; }", "}", ""]
    return DualCCode(header, "\n".join(L), p, m, n, tuple(nz), um, int(settle_steps))


def _compensator(k: Any, blocks: Any, um: float | None, lc: int,
                 given: AntiWindup | None) -> AntiWindup | None:
    """The anti-windup compensator of the limited channel (None without a limit)."""
    if um is None:
        return None
    if given is None:  # a current observer's compensator is its prediction twin's (law and model only)
        return _anti_windup(k.model_twin() if isinstance(k, CurrentDvscController) else k, blocks, limited=lc)
    if not isinstance(given, AntiWindup) or given.limited != lc or given.A.shape != k.law.A.shape:
        raise InputError("anti_windup must be an AntiWindup of this controller's limited actuator")
    return given


def _check_controller(controller: Any) -> None:
    if not isinstance(controller, (MultiImplementedController, CurrentDvscController)):
        raise InputError(f"controller must be a MultiImplementedController or a CurrentDvscController; got "
                         f"{type(controller).__name__}")


def _block_json(b: Any) -> dict:
    from ..pipeline.servo import _block  # the one-actuator export's block format (controller.json)

    return _block(b)


def multi_controller_export(controller: MultiImplementedController, blocks: Sequence[Sequence[Any]] | None = None, *,
                            u_max: float | None = None, limited: int = -1, settle_steps: int = 0,
                            anti_windup: AntiWindup | None = None) -> dict:
    """The multi-input controller as plain JSON, in the one-actuator ``controller.json`` format.

    The keys of :func:`dvsc.pipeline.servo.controller_export` for a DVSC (``kind``, signal names, the
    linear part ``A, B, C, D`` inside the layers, ``Bv, Dv``, ``law``, ``observer``, ``input_blocks``),
    with per-channel ``K``, ``phi``, ``alpha`` and matrix ``GB``; ``input_blocks`` maps each actuator to
    its blocks (the first next to the actuator); ``command_limit`` and ``settle_steps`` as
    :func:`multi_c_code`; ``anti_windup`` its compensator with the limit (``A, B, F, Bu, C, rho`` of
    :class:`~dvsc.design.multi_implemented.AntiWindup`, module docstring), else None.

    Parameters
    ----------
    controller : MultiImplementedController or CurrentDvscController
    blocks : sequence of sequences of blocks, optional
    u_max : float, optional
    limited : int
    settle_steps : int
    anti_windup : AntiWindup, optional
        As :func:`multi_c_code`.

    Returns
    -------
    dict

    Raises
    ------
    InputError
        As :func:`multi_c_code`.

    Examples
    --------
    >>> d = multi_controller_export(multi_example(), u_max=2.0)
    >>> d["kind"], d["inputs"], d["command_limit"], d["anti_windup"]["actuator"]
    ('dvsc', ['y', 'r'], {'actuator': 'pzt', 'u_max': 2.0}, 'pzt')
    """
    _check_controller(controller)
    k, law = controller, controller.law
    m = law.m
    um, lc = _limit(u_max, limited, m)
    _chains(blocks, m)
    names = [o[2:] for o in k.outputs[:m]]
    bl = tuple(tuple(b) for b in blocks) if blocks is not None else ((),) * m
    aw = _compensator(k, blocks, um, lc, anti_windup)
    awj = None if aw is None else {"actuator": names[lc], "rho": aw.rho, "A": aw.A.tolist(), "B": aw.B.tolist(),
                                   "F": aw.F.tolist(), "Bu": aw.Bu.tolist(), "C": aw.C.tolist()}
    return {"kind": "dvsc", "actuators": names, "name": k.name, "ts": k.ts, "inputs": list(k.inputs),
            "outputs": list(k.outputs), "states": list(k.states), "A": k.A.tolist(), "B": k.B.tolist(),
            "C": k.C.tolist(), "D": k.D.tolist(), "Bv": k.Bv.tolist(), "Dv": k.Dv.tolist(),
            "conventions": k.conventions,
            "law": {"A": law.A.tolist(), "B": law.B.tolist(), "G": law.G.tolist(), "K": law.K.tolist(),
                    "phi": law.phi.tolist(), "alpha": law.alpha.tolist(), "GB": law.GB.tolist(),
                    "F": law.F.tolist(), "switching": law.switching},
            "observer": {"A": law.A.tolist(), "B": law.B.tolist(), "C": k.model_C.tolist(), "H": k.H.tolist(),
                         **({"M": k.M.tolist(), "form": "current"} if isinstance(k, CurrentDvscController)
                            else {"form": "prediction"})},
            "reference": "error", "observer_input": "plant",
            "input_blocks": {names[i]: [_block_json(b) for b in bl[i]] for i in range(m)},
            "command_limit": None if um is None else {"actuator": names[lc], "u_max": um},
            "anti_windup": awj, "settle_steps": int(settle_steps)}


def write_multi_c(controller: MultiImplementedController, out_dir: str | Path,
                  blocks: Sequence[Sequence[Any]] | None = None, **kw: Any) -> list[Path]:
    """Write ``<prefix>.h`` and ``<prefix>.c`` of :func:`multi_c_code` into ``out_dir`` (created if missing).

    Parameters
    ----------
    controller : MultiImplementedController or CurrentDvscController
    out_dir : str or Path
    blocks : sequence of sequences of blocks, optional
    **kw
        ``u_max``, ``limited``, ``settle_steps``, ``prefix``, ``name`` of :func:`multi_c_code`.

    Returns
    -------
    list of Path
        The header and the source.

    Raises
    ------
    InputError
        As :func:`multi_c_code`.

    Examples
    --------
    >>> import tempfile
    >>> [p.name for p in write_multi_c(multi_example(), tempfile.mkdtemp(), prefix="ds")]
    ['ds.h', 'ds.c']
    """
    return _write(multi_c_code(controller, blocks, **kw), out_dir)
