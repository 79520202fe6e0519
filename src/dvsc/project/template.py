"""``dvsc init``: a commented design file that passes ``dvsc check``, for each kind of plant.

The templates are complete, small designs (a double integrator for ``tf``
and ``ss``, a resonant actuator for ``modes``, the thesis's Chapter 5 drive
for ``model``), with every section present or shown commented out, so a new
user edits numbers instead of looking up key names. A test checks that each
template passes :func:`dvsc.project.check_file`.
"""

from __future__ import annotations

import os
from pathlib import Path

from ..errors import InputError

__all__ = ["PLANT_KINDS", "template_text", "write_template"]

#: The plant kinds ``dvsc init --plant`` offers.
PLANT_KINDS = ("modes", "tf", "ss", "model")

_PLANTS = {
    "tf": '''[plant]                   # kind = "model" | "tf" | "ss" | "modes"
kind = "tf"               # a transfer function num(s)/den(s), highest power first
num = [1]                 # 1/s^2: a double integrator (force -> position of a unit mass)
den = [1, 0, 0]
ts = 1e-3                 # sampling time (s)
# time = "continuous"     # or "discrete": num/den are then in z
# input_delay = 0.3       # fraction of a sample, included exactly (adds the state u(k-1))
output_unit = "m"         # unit of the plant output (positions are reported in it)
input_unit = "N"          # unit of the plant input (control effort)
# tpi = 17500             # tracks per output unit: report positions in tracks
''',
    "ss": '''[plant]                   # kind = "model" | "tf" | "ss" | "modes"
kind = "ss"               # state-space matrices: x' = A x + B u, y = C x
A = [[0, 1], [0, 0]]      # a double integrator: position, velocity
B = [0, 1]                # a flat list is a column (one entry per state)
C = [[1, 0]]              # one row
# D = [[0]]               # must be 0 (strictly proper)
ts = 1e-3                 # sampling time (s)
# time = "continuous"     # or "discrete": A, B, C are then the z-domain model
# input_delay = 0.3       # fraction of a sample, included exactly
output_unit = "m"
input_unit = "N"
''',
    "modes": '''[plant]                   # kind = "model" | "tf" | "ss" | "modes"
kind = "modes"            # y/u = sum gain / (s^2 + 2 damping w s + w^2), w = 2 pi frequency_hz
ts = 40e-6                # sampling time (s)
input_delay = 0.4         # fraction of a sample (computation delay), included exactly
tpi = 17500               # tracks per inch: positions are reported in tracks
output_unit = "in"
input_unit = "A"

[[plant.modes]]           # rigid body (frequency 0): gain / s^2
gain = 4.0e7
frequency_hz = 0
damping = 0

[[plant.modes]]           # a flexible mode
gain = 1.2e7
frequency_hz = 3200
damping = 0.03
''',
    "model": '''[plant]                   # kind = "model" | "tf" | "ss" | "modes"
kind = "model"            # a named thesis plant: "disk-drive" (Chapter 5) or "goh" (Example 2.1)
model = "disk-drive"
ts = 40e-6                # sampling time (s)
tpi = 17500               # tracks per inch: positions are reported in tracks
output_unit = "in"
input_unit = "A"
# [plant.parameters]      # change model parameters (Table 5.1 names), e.g.
# J = 5e-5
''',
}

_LOOP = {
    "tf": ('''[target]                  # the target filter loop C (zI - A)^-1 H, H = A M from dlqe(A, G, C, Q, R)
method = "kalman"         # the Kalman weights (lists are diagonals):
G = "input"               # process noise at the plant input (G = B)
Q = 3e4                   # process noise weight: the target loop crosses 0 dB near 20 rad/s
R = 1                     # measurement noise weight
# method = "crossover"    # or ask for the crossover: Q is then scaled until the loop crosses 0 dB at
# crossover = 20          # rad/s
''', "alpha = -0.5\ndt = 1e-3\nphi = 1e-3", "rho = [1e4]", "amplitude = 1             # m\nduration = 0.6"),
    "modes": ('''[target]                  # the target filter loop C (zI - A)^-1 H, H = A M from dlqe(A, G, C, Q, R)
method = "crossover"      # Q is scaled until the target loop crosses 0 dB at:
crossover = 1500          # rad/s
G = "input"               # process noise at the plant input (G = B)
''', "alpha = -0.9\ndt = 40e-6\nphi = 40e-6", "rho = [1e4]", "amplitude = 1             # tracks\nduration = 0.008"),
    "model": ('''[target]                  # listing C.2: dlqe(A, diag([.05 0 0 0]), C, diag([1 0 0 0]), 1)
method = "kalman"
G = [0.05, 0, 0, 0]       # a list is a diagonal matrix
Q = [1, 0, 0, 0]
R = 1
''', "alpha = -0.92\ndt = 40e-6\nphi = 40e-6", "rho = [1e14]", "amplitude = 1             # tracks\nduration = 0.01"),
}
_LOOP["ss"] = _LOOP["tf"]

_REST = '''[dvsc]                    # exactly three of alpha, dt, phi, K, gamma, epsilon (eqs. 2.42-2.47)
{dvsc}
# switching = "sat"       # or "sgn"

[hyperplane]              # "qltr": Qd = rho C'C | "lqr": Qd = ..., R = 1 | "placement": poles = [...]
method = "qltr"
{rho}               # or rho = "auto" with [hyperplane.auto] tolerance_db = -20
# lqr_method = "constrained"   # nearest Q >= 0; "least_squares" may be indefinite (Remark 5.2)

# [observer]              # augmentation = "none" | "bias" | "disturbance-state"
# augmentation = "bias"   # estimate a constant input bias; give poles = [...] or disturbance_weight = 1
# disturbance_weight = 1
# feedforward = true      # u = u_c - d_hat

[[scenarios]]             # kind = "step" | "seek" (trajectory = {{zeta, wn, tau}}) | "initial"
name = "unit step"
kind = "step"
{scenario}
  # [[scenarios.disturbances]]   # at the plant input: kind = "bias" | "sinusoids" | "noise"
  # kind = "bias"
  # value = 0.1
  # [scenarios.sensor_noise]     # white noise on the measurement
  # std = 1e-6
  # seed = 1

# [family]                # robustness: the design evaluated on perturbed plants
# perturb = "relative"    # values multiply the nominal value ("absolute": replace it)
# [family.grid]           # all combinations of the listed factors
# "plant.input_delay" = [0.5, 1.5]
{sweep}
# [frequency]             # analysis grid (rad/s): default Nyquist/1e5 .. Nyquist, 600 points
# points = 600

# Servo loops (issue 10): DVSC as implemented next to a baseline, scored by the 3-sigma PES
# (see examples/resonant_drive.toml and the README section "Servo loops as drive engineers score them").
# [[blocks]]              # fixed blocks of the DVSC controller: notch | peak | sos | tf | ss
# kind = "notch"
# at = "input"            # "input": at its output (before the plant); "output": at its measurement
# center_hz = 3000
# depth_db = 20
# width_hz = 1000
# [baseline]              # pid (gains kp, ki, kd, tau, or crossover_hz to tune it) | lead-lag | tf | ss
# kind = "pid"
# crossover_hz = 500
# phase_margin_deg = 40
# [[disturbances]]        # rro | nrro (filter) | psd (table) | sensor | force | samples (a file)
# kind = "rro"
# spindle_hz = 120
# amplitudes = [1e-3, 5e-4]
# [[disturbances]]
# kind = "sensor"
# std = 1e-4
# [pes]
# track_pitch = 0.1       # output units (default 1 / plant.tpi)
'''

_SWEEP_ON = '''
[sweep]                   # qLTR designs over alpha x rho (lists, or {start, stop, num}; rho log spaced)
alpha = [-0.7, -0.5]
rho = [1e2, 1e4]
'''
_SWEEP_OFF = '''
# [sweep]                 # qLTR designs over alpha x rho (lists, or {start, stop, num}; rho log spaced)
# alpha = {start = -0.9, stop = -0.3, num = 4}
# rho = {start = 1e2, stop = 1e8, num = 4}
# scenario = "unit step"  # settling time per cell
'''


def template_text(plant: str = "modes", *, sweep: bool = False) -> str:
    """The commented design file for ``plant`` (see the module docstring).

    Parameters
    ----------
    plant : {"modes", "tf", "ss", "model"}
        The kind of plant.
    sweep : bool
        Include an active ``[sweep]`` (commented out otherwise).

    Returns
    -------
    str

    Raises
    ------
    InputError
        An unknown plant kind.

    Examples
    --------
    >>> import tomllib
    >>> tomllib.loads(template_text("tf"))["plant"]["den"]
    [1, 0, 0]
    """
    if plant not in PLANT_KINDS:
        raise InputError(f"--plant must be one of {', '.join(PLANT_KINDS)}; got {plant!r}")
    target, dvsc, rho, scen = _LOOP[plant]
    head = (f"# A dvsc design file (plant kind {plant!r}), written by `dvsc init`.\n"
            "# Check it with `dvsc check FILE`; every key is listed in the README's design-files section.\n\n"
            f'[meta]\nname = "my-design"\ndescription = "edit me"\n\n')
    return head + _PLANTS[plant] + "\n" + target + "\n" + _REST.format(
        dvsc=dvsc, rho=rho, scenario=scen, sweep=_SWEEP_ON if sweep else _SWEEP_OFF)


def write_template(path: str | Path, plant: str = "modes", *, force: bool = False, sweep: bool = False) -> Path:
    """``dvsc init [--plant KIND] FILE``: write the commented template (an existing file only with ``force``).

    Parameters
    ----------
    path : str or Path
        The file to write.
    plant : {"modes", "tf", "ss", "model"}
        The kind of plant.
    force : bool
        Replace an existing regular file.
    sweep : bool
        Include an active ``[sweep]``.

    Returns
    -------
    Path

    Raises
    ------
    InputError
        The file exists (without ``force``), or is not a regular file, or the kind is unknown.

    Examples
    --------
    >>> import pathlib, tempfile
    >>> p = write_template(pathlib.Path(tempfile.mkdtemp()) / "new.toml", plant="tf")
    >>> p.read_text().splitlines()[0]
    "# A dvsc design file (plant kind 'tf'), written by `dvsc init`."
    >>> write_template(p)  # doctest: +ELLIPSIS
    Traceback (most recent call last):
    ...
    dvsc.errors.InputError: ... exists; use --force to replace it
    """
    text = template_text(plant, sweep=sweep)
    p = Path(path)
    if os.path.lexists(p):
        if not p.is_file() or p.is_symlink():
            raise InputError(f"{p} exists and is not a regular file; not replaced")
        if not force:
            raise InputError(f"{p} exists; use --force to replace it")
    if not p.parent.is_dir():
        raise InputError(f"{p.parent} is not a directory; create it first")
    tmp = p.with_name(f".{p.name}.{os.getpid()}.partial")
    try:
        with open(tmp, "x", encoding="utf-8") as fh:  # "x": never through an existing file or link
            fh.write(text)
        if force:
            os.replace(tmp, p)
        else:
            os.link(tmp, p)  # fails if p appeared meanwhile: never replaces a file without --force
    except FileExistsError:
        raise InputError(f"{p} exists; use --force to replace it") from None
    finally:
        tmp.unlink(missing_ok=True)
    return p
