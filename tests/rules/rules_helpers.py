"""Shared problems, cached designs and simulation helpers of the design-rule tests (issue 11).

The plants and disturbances are :mod:`dvsc.pipeline.rules_demo`'s (physical
parameters only); designs are computed once per session (``lru_cache``).
Noise sequences for the simulator are drawn from the disturbance models'
own discrete shaping models (unit white noise through ``(A, B, C, D)`` at
the controller rate, :meth:`~dvsc.models.disturbances.FilteredNoise.discrete`),
so simulation and the analytic covariance see the same statistics.
"""

from __future__ import annotations

import functools
from pathlib import Path

import numpy as np
import scipy.signal

from dvsc.models.disturbances import as_disturbances
from dvsc.pipeline.family import MarginFloors
from dvsc.pipeline.rules_demo import demo_drive, demo_family, demo_rhp_drive
from dvsc.pipeline.rules_design import auto_design
from dvsc.simulate import Disturbances, DvscController, Plant, simulate_obdvsc

#: The family test's target crossover (rad/s): fast enough that large rho destabilizes the -4 % member.
FAMILY_CROSSOVER = 6000.0
#: Narrower relative rho range for the tests (the library default spans 24 decades).
TEST_RHO_RANGE = (1e-2, 1e12)


@functools.lru_cache(maxsize=None)
def drive_design(integral: bool = True):
    d = demo_drive()
    return d, auto_design(d.plant, d.disturbances, track_pitch=d.track_pitch, integral=integral,
                          rho_range=TEST_RHO_RANGE, refine=3)


@functools.lru_cache(maxsize=None)
def rhp_design():
    d = demo_rhp_drive()
    return d, auto_design(d.plant, d.disturbances, track_pitch=d.track_pitch, rho_range=TEST_RHO_RANGE, refine=3)


#: The servo-loop issue's resonant example (issue 10.7), read through dvsc.project.
RESONANT_FILE = Path(__file__).resolve().parents[2] / "examples" / "resonant_drive.toml"


@functools.lru_cache(maxsize=None)
def file_problem(path: str = str(RESONANT_FILE)):
    """(DemoProblem, family members, baseline) of a design file: plant, ``[[disturbances]]`` models, ``[pes]``.

    Sample-sequence disturbances (the recorded torque) have no analytic model; they are left out of the
    rules' design and of the simulation alike.
    """
    from dvsc.pipeline.rules_demo import DemoProblem
    from dvsc.project.api import check_file
    from dvsc.project.build import family_members
    from dvsc.project.build_servo import tuned_baseline

    chk = check_file(path)
    spec, p, setup = chk.spec, chk.plant, chk.servo
    base = setup.baseline if setup.baseline is not None or spec.baseline is None else tuned_baseline(spec, p, p.ts)
    fam = tuple(family_members(spec)) if spec.family is not None else ()
    return DemoProblem(p, tuple(setup.disturbances), setup.track_pitch, (), spec.name), fam, base


@functools.lru_cache(maxsize=None)
def file_design():
    d, _, _ = file_problem()
    return d, auto_design(d.plant, d.disturbances, track_pitch=d.track_pitch, rho_range=TEST_RHO_RANGE, refine=3)


@functools.lru_cache(maxsize=None)
def family_designs():
    """(problem, members, design without the family, design with it) at the fast target; stability floors only."""
    d, fam = demo_drive(), demo_family()
    kw = dict(track_pitch=d.track_pitch, crossover=FAMILY_CROSSOVER, floors=MarginFloors(), rho_range=(1e2, 1e12),
              refine=3, rule="smallest")
    free = auto_design(d.plant, d.disturbances, **kw)
    fam_d = auto_design(d.plant, d.disturbances, members=fam, **kw)
    return d, fam, free, fam_d


def noise_samples(disturbances, n: int, ts: float, seed: int) -> dict:
    """Samples of every disturbance summed by where it enters: ``{"input", "output", "sensor"}`` arrays."""
    rng = np.random.default_rng(seed)
    out = {"input": np.zeros(n), "output": np.zeros(n), "sensor": np.zeros(n)}
    for d in as_disturbances(disturbances):
        if d.kind == "harmonic":
            x = d.sample(n, ts)
        elif d.kind == "psd":  # Gaussian with the table's one-sided PSD: E|X_k|^2 = N^2 S(f_k) df / 2 (irfft)
            f = np.fft.rfftfreq(n, ts)
            c = n * np.sqrt(d.psd_at(f) / (n * ts)) / 2.0
            c[0] = c[-1] = 0.0
            x = np.fft.irfft(c * (rng.standard_normal(f.size) + 1j * rng.standard_normal(f.size)), n)
        else:
            m = d.discrete(ts)
            w = rng.standard_normal((n, m.B.shape[1]))
            if m.A.shape[0] == 0:
                x = w @ m.D[0]
            else:
                _, x, _ = scipy.signal.dlsim((m.A, m.B, m.C, m.D, ts), w)
                x = np.ravel(x)
        out[d.where] += x
    return out


def simulate_design(problem, design, *, n_steps: int, setpoint: float = 0.0, bias: float = 0.0, noise_seed=None,
                    phi: float | None = None, method: str = "kernel"):
    """The full nonlinear DVSC law of ``design`` on ``problem``'s plant (error loop of Figures 4.3/5.6)."""
    p = problem.plant
    prm = design.parameters
    ph = prm.phi if phi is None else phi
    ctl = DvscController(p.A, p.B[:, 0], design.G, prm.K if phi is None else ph * (1.0 - design.alpha), ph, "sat")
    obs = design.observer.observer
    if noise_seed is None:
        dist = Disturbances(input=np.full(n_steps, bias) if bias else None)
    else:
        s = noise_samples(problem.disturbances, n_steps, p.ts, noise_seed)
        dist = Disturbances(input=s["input"] + bias, output=s["output"], sensor=s["sensor"])
    return simulate_obdvsc(Plant(p.A, p.B[:, 0], p.C[0]), obs, ctl, n_steps=n_steps, ts=p.ts, setpoint=setpoint,
                           loop="error", feedforward=obs.kind != "plant", disturbances=dist, method=method)
