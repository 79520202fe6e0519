"""C99 code for one control step of the DVSC law as implemented (issue 10.6).

The generated files need nothing but a C99 compiler (no headers beyond the
header itself, no libm). Every number is written with 17 significant
digits, so the C arrays hold exactly the doubles dvsc computed with.

One call of ``<prefix>_step(&state, y, &out)`` per sample, as drive firmware
calls it (signals and signs as :mod:`dvsc.design.implemented`)::

    y          measured position relative to the target (the PES the sensor gives), output units
    y_c        = output blocks (y)                       (y_c = y without output blocks)
    x_est      = xi (prediction observer, eq. 2.28)  or  xi + M (y_c - C_a . xi) (current estimator, eq. 3.23)
    x_hat      = x_est[0 .. n_x-1],  d_hat = d_row . x_est                           (eqs. 2.25-2.32)
    S          = -G . x_hat                              (sliding variable, x_d = 0: track following)
    u_c        = (G (I - A) . x_hat + K sw) / (G B),  sw = sat(S / phi) or sgn(S)     (eq. 2.33)
    u_law      = u_c - d_hat (feedforward) or u_c
    u          = input blocks (u_law)                    -> the plant input, returned
    xi        <- A_a xi + B_a u_o + H (y_c - C_a . xi)   (prediction, eq. 2.28)
               or A_a x_est + B_a u_o                    (current, eq. 3.22)
               u_o = u (observer fed the plant input) or u_law

The state struct holds the observer state and the blocks' states; every
new state is computed from the old ones before any is stored, so the step
is exactly the discrete system of :class:`dvsc.design.implemented.ImplementedController`
with the nonlinear law (its ``full_statespace`` with ``v`` the law's
correction). ``<prefix>_init`` sets every state to zero (the loop at rest).
"""

from __future__ import annotations

import dataclasses
from pathlib import Path

import numpy as np

from .._result import Result
from ..design.blocks import series_matrices
from ..design.implemented import ImplementedController
from ..errors import InputError

__all__ = ["CCode", "c_code", "write_c"]


def _f(x: float) -> str:
    """A double as C source, exactly (17 significant digits round-trip)."""
    v = float(x)
    if v != v or v in (float("inf"), float("-inf")):
        raise InputError(f"cannot export a non-finite number ({v!r})")
    s = repr(v)
    return s if ("e" in s or "." in s) else s + ".0"


def _vec(name: str, v: np.ndarray, n_min: int = 1) -> str:
    vals = [_f(x) for x in np.ravel(v)] or ["0.0"]
    return f"static const double {name}[{max(len(vals), n_min)}] = {{{', '.join(vals)}}};"


def _mat(name: str, M: np.ndarray) -> str:
    M = np.atleast_2d(np.asarray(M, float))
    if M.size == 0:
        return f"static const double {name}[1][1] = {{{{0.0}}}};"
    rows = ["{" + ", ".join(_f(x) for x in r) + "}" for r in M]
    return f"static const double {name}[{M.shape[0]}][{M.shape[1]}] = {{\n    " + ",\n    ".join(rows) + "\n};"


@dataclasses.dataclass(frozen=True, repr=False)
class CCode(Result):
    """Generated C99 files for one controller.

    Attributes
    ----------
    header, source : str
        ``<prefix>.h`` and ``<prefix>.c``.
    prefix : str
        Name of the functions and types (``<prefix>_step``, ``<prefix>_init``, ``<prefix>_state``).
    n_observer, n_input_block, n_output_block : int

    Examples
    --------
    >>> k = implemented_example()
    >>> code = c_code(k, prefix="ctl")
    >>> "void ctl_init(ctl_state *st)" in code.header, code.n_observer
    (True, 2)
    """

    header: str = dataclasses.field(repr=False)
    source: str = dataclasses.field(repr=False)
    prefix: str = "dvsc"
    n_observer: int = 0
    n_input_block: int = 0
    n_output_block: int = 0


def implemented_example() -> ImplementedController:
    """A small implemented DVSC controller (a double integrator), for the examples."""
    from ..design.implemented import implemented_controller

    A, B, C = [[1.0, 1e-4], [0.0, 1.0]], [[5e-9], [1e-4]], [[1.0, 0.0]]
    return implemented_controller((A, B, C), [1e4, 1.0], K=0.5, phi=1.0, H=[0.5, 2e3], ts=1e-4)


def _blocks(blocks: tuple) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    if not blocks:
        return np.zeros((0, 0)), np.zeros((0, 1)), np.zeros((1, 0)), np.ones((1, 1))
    return series_matrices(*((b.A, b.B, b.C, b.D) for b in blocks))


#: The header's comment on the observer state, per form (prediction: the text of every earlier export).
_XI_NOTE = {False: "observer state: [x_hat (n_x); disturbance states]",
            True: "current estimator's predicted state xi (x_est = xi + M (y_c - C xi), eq. 3.23)"}


#: The current estimate (eq. 3.23), before the law: the innovation of the predicted state xi.
_CURRENT_ESTIMATE = ("    /* current estimate (eq. 3.23): x_est = xi + M_OBS (y_c - C_OBS . xi) */", "    innov = y_c;",
                     "    for (i = 0; i < NA; ++i) innov -= C_OBS[i] * st->xi[i];",
                     "    for (i = 0; i < NA; ++i) x_est[i] = st->xi[i] + M_OBS[i] * innov;")


def _update_prediction(uo: str) -> tuple:
    """xi_new = A xi + B u_o + H (y_c - C xi) (eq. 2.28)."""
    return ("    /* observer update (prediction form, eq. 2.28) */", "    innov = y_c;",
            "    for (i = 0; i < NA; ++i) innov -= C_OBS[i] * st->xi[i];",
            "    for (i = 0; i < NA; ++i) {", f"        acc = B_OBS[i] * {uo} + H_OBS[i] * innov;",
            "        for (j = 0; j < NA; ++j) acc += A_OBS[i][j] * st->xi[j];", "        xi_new[i] = acc;", "    }")


def _update_current(uo: str) -> tuple:
    """xi_new = A x_est + B u_o (eq. 3.22)."""
    return ("    /* observer update (current form, eq. 3.22): xi_new = A_OBS x_est + B_OBS u_o */",
            "    for (i = 0; i < NA; ++i) {", f"        acc = B_OBS[i] * {uo};",
            "        for (j = 0; j < NA; ++j) acc += A_OBS[i][j] * x_est[j];", "        xi_new[i] = acc;", "    }")


def _ident(prefix: str) -> str:
    if not prefix or not (prefix[0].isalpha() or prefix[0] == "_") or not all(c.isalnum() or c == "_" for c in prefix):
        raise InputError(f"prefix must be a C identifier (letters, digits, _; not starting with a digit); got {prefix!r}")
    return prefix


def c_code(controller: ImplementedController, *, prefix: str = "dvsc", name: str = "") -> CCode:
    """C99 source and header of one control step of ``controller`` (module docstring).

    Parameters
    ----------
    controller : ImplementedController
        The DVSC controller as implemented (prediction or current-estimator observer; regulation or
        reference ``"error"``).
    prefix : str
        A C identifier for the functions, types and macros.
    name : str
        A description put in the files' comments (e.g. the design file).

    Returns
    -------
    CCode

    Raises
    ------
    InputError
        Not an ImplementedController, an unknown observer form, a reference model (``x_d`` generator),
        a non-finite number, a bad prefix.

    Examples
    --------
    >>> code = c_code(implemented_example())
    >>> "double dvsc_step(dvsc_state *st, double y, dvsc_outputs *out)" in code.source
    True
    """
    if not isinstance(controller, ImplementedController):
        raise InputError(f"controller must be an ImplementedController; got {type(controller).__name__}")
    p = _ident(prefix)
    P = p.upper()
    k, law, o = controller, controller.law, controller.observer
    if o.form not in ("prediction", "current"):
        raise InputError(f"the C export implements the prediction (eq. 2.28) and current (eq. 3.23) observer forms; "
                         f"this controller's is {o.form!r}")
    cur = o.form == "current"
    if k.reference == "model":
        raise InputError("the C export implements track following (x_d = 0); this controller has a reference model")
    n, m = o.n_x, o.A.shape[0]
    Au, Bu, Cu, Du = _blocks(k.input_blocks)
    Ay, By, Cy, Dy = _blocks(k.output_blocks)
    nu, ny = Au.shape[0], Ay.shape[0]
    G = law.G
    G_IA = G - G @ law.A
    uo = "u" if k.observer_input == "plant" else "u_law"
    what = f" for {name}" if name else ""
    xe = "x_est" if cur else "st->xi"
    conv = k.conventions
    header = f"""/* {p}.h: one control step of the DVSC law as implemented{what}.
 * Generated by dvsc (dvsc.export.c); dependency-free C99, double precision.
 *
 * Call {p}_init(&st) once, then at every sample (ts = {_f(k.ts)} s):
 *     u = {p}_step(&st, y, &out);
 * y: measured position relative to the target track (output units), before any output block;
 * u: the plant input (input units), after the input blocks. out (may be NULL) also gets the
 * sliding variable S = -G x_hat, the switching term, the disturbance estimate d_hat and the law's
 * output before the input blocks.
 *
 * Conventions (dvsc): {conv}
 */
#ifndef {P}_H
#define {P}_H

#define {P}_TS {_f(k.ts)}
#define {P}_N_OBSERVER {m}
#define {P}_N_STATES {n}
#define {P}_N_INPUT_BLOCK {nu}
#define {P}_N_OUTPUT_BLOCK {ny}

typedef struct {{
    double xi[{max(m, 1)}];       /* {_XI_NOTE[cur]} */
    double zu[{max(nu, 1)}];       /* input-block states (unused when {P}_N_INPUT_BLOCK is 0) */
    double zy[{max(ny, 1)}];       /* output-block states (unused when {P}_N_OUTPUT_BLOCK is 0) */
}} {p}_state;

typedef struct {{
    double u;      /* plant input */
    double s;      /* sliding variable S = -G x_hat */
    double sw;     /* switching term sat(S / phi) or sgn(S) */
    double d_hat;  /* disturbance estimate (0 without augmentation) */
    double u_law;  /* law output before the input blocks */
}} {p}_outputs;

void {p}_init({p}_state *st);
double {p}_step({p}_state *st, double y, {p}_outputs *out);

#endif /* {P}_H */
"""
    sw = ("sw = (q > 1.0) ? 1.0 : ((q < -1.0) ? -1.0 : q);" if law.switching == "sat"
          else "sw = (s > 0.0) ? 1.0 : ((s < 0.0) ? -1.0 : 0.0);")
    lines = [f"/* {p}.c: generated by dvsc (dvsc.export.c){what}; see {p}.h. */", f'#include "{p}.h"', "",
             f"#define NX {n}", f"#define NA {m}", f"#define NU {nu}", f"#define NY {ny}", "",
             _mat("A_OBS", o.A), _vec("B_OBS", o.B), _vec("C_OBS", o.C),
             _vec("M_OBS", o.M) if cur else _vec("H_OBS", o.H), _vec("D_ROW", o.d_row),
             _vec("G_IA", G_IA), _vec("G_ROW", G),
             f"static const double K_GAIN = {_f(law.K)};", f"static const double PHI = {_f(law.phi)};",
             f"static const double INV_PHI = {_f(1.0 / law.phi)};", f"static const double INV_GB = {_f(1.0 / law.GB)};",
             _mat("A_U", Au), _vec("B_U", Bu), _vec("C_U", Cu), f"static const double D_U = {_f(Du[0, 0])};",
             _mat("A_Y", Ay), _vec("B_Y", By), _vec("C_Y", Cy), f"static const double D_Y = {_f(Dy[0, 0])};", "",
             f"void {p}_init({p}_state *st)", "{", "    int i;",
             f"    for (i = 0; i < {max(m, 1)}; ++i) st->xi[i] = 0.0;",
             f"    for (i = 0; i < {max(nu, 1)}; ++i) st->zu[i] = 0.0;",
             f"    for (i = 0; i < {max(ny, 1)}; ++i) st->zy[i] = 0.0;", "}", "",
             f"double {p}_step({p}_state *st, double y, {p}_outputs *out)", "{",
             "    int i, j;", "    double y_c, s, q, sw, u_c, u_law, u, d_hat, g_ia, innov, acc;",
             f"    double xi_new[{max(m, 1)}], zu_new[{max(nu, 1)}], zy_new[{max(ny, 1)}];",
             *([f"    double x_est[{max(m, 1)}];"] if cur else []),
             "    (void)PHI;", "    (void)G_ROW;",
             "    /* output blocks: y_c = C_Y zy + D_Y y */", "    y_c = D_Y * y;",
             "    for (i = 0; i < NY; ++i) y_c += C_Y[i] * st->zy[i];",
             "    for (i = 0; i < NY; ++i) {", "        acc = B_Y[i] * y;",
             "        for (j = 0; j < NY; ++j) acc += A_Y[i][j] * st->zy[j];", "        zy_new[i] = acc;", "    }",
             *(_CURRENT_ESTIMATE if cur else ()),
             f"    /* sliding variable and law (eq. 2.33), x_hat = {'x_est' if cur else 'xi'}[0 .. NX-1] */",
             "    s = 0.0; g_ia = 0.0; d_hat = 0.0;",
             f"    for (i = 0; i < NX; ++i) {{ s -= G_ROW[i] * {xe}[i]; g_ia += G_IA[i] * {xe}[i]; }}",
             f"    for (i = 0; i < NA; ++i) d_hat += D_ROW[i] * {xe}[i];",
             "    q = s * INV_PHI;", f"    {sw}",
             "    u_c = (g_ia + K_GAIN * sw) * INV_GB;",
             f"    u_law = {'u_c - d_hat' if k.feedforward else 'u_c'};",
             "    /* input blocks: u = C_U zu + D_U u_law */", "    u = D_U * u_law;",
             "    for (i = 0; i < NU; ++i) u += C_U[i] * st->zu[i];",
             "    for (i = 0; i < NU; ++i) {", "        acc = B_U[i] * u_law;",
             "        for (j = 0; j < NU; ++j) acc += A_U[i][j] * st->zu[j];", "        zu_new[i] = acc;", "    }",
             *(_update_current(uo) if cur else _update_prediction(uo)),
             "    for (i = 0; i < NA; ++i) st->xi[i] = xi_new[i];",
             "    for (i = 0; i < NU; ++i) st->zu[i] = zu_new[i];",
             "    for (i = 0; i < NY; ++i) st->zy[i] = zy_new[i];",
             "    if (out) { out->u = u; out->s = s; out->sw = sw; out->d_hat = d_hat; out->u_law = u_law; }",
             "    return u;", "}", ""]
    return CCode(header, "\n".join(lines), p, m, nu, ny)


def write_c(controller: ImplementedController, out_dir: str | Path, *, prefix: str = "dvsc", name: str = "") -> list[Path]:
    """Write ``<prefix>.h`` and ``<prefix>.c`` of :func:`c_code` into ``out_dir`` (created if missing).

    Parameters
    ----------
    controller : ImplementedController
    out_dir : str or Path
    prefix, name : str
        As :func:`c_code`.

    Returns
    -------
    list of Path
        The header and the source.

    Raises
    ------
    InputError
        As :func:`c_code`.

    Examples
    --------
    >>> import tempfile
    >>> [p.name for p in write_c(implemented_example(), tempfile.mkdtemp())]
    ['dvsc.h', 'dvsc.c']
    """
    return _write(c_code(controller, prefix=prefix, name=name), out_dir)


def _write(code: CCode, out_dir: str | Path) -> list[Path]:
    """``<prefix>.h`` and ``<prefix>.c`` of a generated ``code`` (a CCode or DualCCode: header, source, prefix)."""
    d = Path(out_dir)
    d.mkdir(parents=True, exist_ok=True)
    h, c = d / f"{code.prefix}.h", d / f"{code.prefix}.c"
    h.write_text(code.header, encoding="utf-8")
    c.write_text(code.source, encoding="utf-8")
    return [h, c]
