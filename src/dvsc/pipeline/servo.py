"""The implemented servo loop scored as drive engineers score it (issue 10): margins, peak |S|, 3-sigma PES.

For each controller - the DVSC controller as implemented
(:func:`dvsc_controller`: observer form, augmentation, feedforward, fixed
blocks; :func:`dvsc.design.implemented.implemented_controller`) and the
baseline (:mod:`dvsc.design.baseline`) - on one plant
(:func:`evaluate_loop`):

* the loop that runs (:func:`dvsc.analysis.servo.servo_loop`); an unstable
  loop is stated as such and has no margins;
* PM at the first gain crossover (the headline), GM at the first phase
  crossover above it, every crossing listed, and the exact peak ``|S|``
  (:func:`dvsc.analysis.servo.loop_margins`);
* the analytic 3-sigma PES (:func:`dvsc.analysis.pes.pes_analysis`: RRO per
  harmonic, NRRO from the discrete Lyapunov equation), each disturbance's
  share, in output units and % of track pitch; sample files enter through
  their exact linear response (:mod:`dvsc.pipeline.servo_sim`, the loop
  inside the boundary layer), as one more independent source.

:func:`evaluate_family` does it for every member of a plant family (the
controllers stay the nominal designs) and adds the simulated 3-sigma of the
same loops under one realization of the same disturbances (DVSC with its
full nonlinear law), for the cross-check; it reports mean and worst per
controller and names the worst member.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Any, Sequence

import numpy as np

from .._format import db, deg, num, percent, quantity
from .._result import Result
from ..analysis.pes import pes_analysis
from ..analysis.servo import frequency_grid, loop_margins, servo_loop
from ..design.implemented import ImplementedController, implemented_controller
from ..errors import InputError
from .plant import SampledPlant
from .servo_parts import JOINT, ServoSetup, family_figures

__all__ = ["dvsc_controller", "LoopEvaluation", "evaluate_loop", "with_samples", "ServoFamily", "summarise_family",
           "evaluate_family", "loop_of", "controller_export", "MEMBER_FIGURES"]

#: Log-spaced points of the default margin grid (:func:`dvsc.analysis.servo.frequency_grid` adds points at and
#: around every complex pole of the loop, and the peak of |S| is refined at every lightly damped closed-loop
#: pole, so sharp peaks do not depend on it). 250 find the same crossings and peak as 2000 on the example
#: loops; the refinement visits every local maximum of the grid, which a denser grid multiplies (~0.2 s
#: instead of ~1.3 s per loop for a PID + notch loop with 280 grid maxima at 2000 points).
MARGIN_GRID_POINTS = 250

#: Per-member figures summarised over a family (mean, worst), and whether a larger value is worse.
MEMBER_FIGURES = {"three_sigma": True, "three_sigma_percent": True, "simulated_three_sigma": True,
                  "crossover_hz": False, "phase_margin_deg": False, "gain_margin_db": False,
                  "peak_sensitivity_db": True}


def dvsc_controller(plant: SampledPlant, G: Any, params: Any, observer: Any, *, feedforward: bool,
                    switching: str = "sat", setup: ServoSetup | None = None, name: str = "DVSC") -> ImplementedController:
    """The DVSC controller as implemented around the design model, with the setup's fixed blocks.

    Parameters
    ----------
    plant : SampledPlant
        The nominal design model.
    G : array_like
        Sliding hyperplane row.
    params : DvscParameters
        ``K`` and ``phi``.
    observer : dvsc.pipeline.ObserverDesign
        The observer that runs (target filter or augmented; prediction form).
    feedforward : bool
    switching : {"sat", "sgn"}
    setup : ServoSetup, optional
        Its ``input_blocks`` / ``output_blocks`` become part of the controller.
    name : str

    Returns
    -------
    ImplementedController

    Raises
    ------
    InputError
        As :func:`dvsc.design.implemented.implemented_controller`.

    Examples
    --------
    >>> from dvsc.pipeline.plant import plant_from_modes
    >>> from dvsc.pipeline.target import design_target
    >>> from dvsc.pipeline.hyperplanes import design_hyperplanes, dvsc_parameters
    >>> from dvsc.pipeline.scenarios import design_observer
    >>> p = plant_from_modes([(1.0, 0.0, 0.0)], ts=0.1)
    >>> t = design_target(p, G="input", Q=1.0)
    >>> (d,) = design_hyperplanes(p, t.H, -0.5, rhos=[10.0])
    >>> k = dvsc_controller(p, d.G, dvsc_parameters(alpha=-0.5, dt=0.1, phi=1.0), design_observer(p, t),
    ...                     feedforward=False)
    >>> k.inputs, k.outputs
    (('y',), ('u', 'S'))
    """
    s = setup or ServoSetup()
    return implemented_controller((plant.A, plant.B, plant.C), np.ravel(np.asarray(G, float)), K=params.K,
                                  phi=params.phi, observer=observer.observer, feedforward=feedforward,
                                  input_blocks=s.input_blocks, output_blocks=s.output_blocks, switching=switching,
                                  ts=plant.ts, name=name)


def loop_of(plant: SampledPlant, controller: Any, setup: ServoSetup) -> Any:
    """The assembled loop of ``controller`` around ``plant`` with the setup's disturbance models.

    Parameters
    ----------
    plant : SampledPlant
    controller : ImplementedController or BaselineController
    setup : ServoSetup

    Returns
    -------
    dvsc.analysis.servo.ServoLoop
    """
    return servo_loop((plant.A, plant.B, plant.C, plant.D), controller, disturbances=setup.disturbances, ts=plant.ts)


@dataclass(frozen=True, repr=False)
class LoopEvaluation(Result):
    """One controller on one plant: stability, headline margins, peak |S|, analytic (and simulated) 3-sigma PES.

    Attributes
    ----------
    controller, member : str
    stable : bool
    unstable_reason : str or None
    spectral_radius : float
    crossover_hz : float or None
        The first gain crossover (Hz).
    phase_margin_deg, gain_margin_db : float or None
        PM at the first gain crossover, GM at the first phase crossover above it (None when unstable).
    gain_crossings, phase_crossings : tuple of (float, float)
        Every crossing: (Hz, PM deg) and (Hz, GM dB).
    peak_sensitivity_db, peak_sensitivity_hz : float or None
        Exact peak of |S| (None when unstable).
    three_sigma : float
        Analytic 3-sigma of the scored output (output units; inf when unstable), sample files included.
    three_sigma_percent : float or None
        In % of the track pitch.
    rms_rro, sigma_nrro : float
        RMS of the RRO harmonics (models), standard deviation of the random models.
    rms_recorded : float
        RMS of the repeatable and recorded part together: the RRO harmonics and every sample file, added
        coherently (a periodic record and the RRO share spindle harmonics); the 3-sigma uses it with ``sigma_nrro``.
    shares : tuple of dict
        Per disturbance: name, kind, where, variance, fraction, three_sigma.
    sigma_S : float or None
        RMS of the sliding variable (DVSC), from the models.
    simulated_three_sigma, simulated_percent : float or None
        From :func:`evaluate_family`'s simulation.
    fraction_outside : float or None
        Share of the simulated steps with ``|S| > phi`` (DVSC).
    margins, pes : objects of dvsc.analysis (not in ``to_dict()``)

    Examples
    --------
    >>> e = LoopEvaluation("PID", "nominal", False, "pole at z = 1.1", 1.1)
    >>> e.headline()
    'PID on nominal: closed loop UNSTABLE (pole at z = 1.1)'
    """

    controller: str
    member: str
    stable: bool
    unstable_reason: str | None
    spectral_radius: float
    crossover_hz: float | None = None
    phase_margin_deg: float | None = None
    gain_margin_db: float | None = None
    gain_crossings: tuple = ()
    phase_crossings: tuple = ()
    peak_sensitivity_db: float | None = None
    peak_sensitivity_hz: float | None = None
    three_sigma: float = math.inf
    three_sigma_percent: float | None = None
    rms_rro: float = math.inf
    sigma_nrro: float = math.inf
    rms_recorded: float = math.inf
    shares: tuple = ()
    sigma_S: float | None = None
    simulated_three_sigma: float | None = None
    simulated_percent: float | None = None
    fraction_outside: float | None = None
    margins: Any = field(default=None, repr=False, metadata={"json": False})
    pes: Any = field(default=None, repr=False, metadata={"json": False})

    @property
    def agreement(self) -> float | None:
        """``simulated / analytic - 1`` (None without a simulation or when unstable)."""
        if self.simulated_three_sigma is None or not self.stable or not self.three_sigma > 0:
            return None
        return self.simulated_three_sigma / self.three_sigma - 1.0

    def headline(self, unit: str = "output units") -> str:
        """One line: instability first, else crossover, PM, GM, peak |S| and the 3-sigma PES."""
        head = f"{self.controller} on {self.member}"
        if not self.stable:
            return f"{head}: closed loop UNSTABLE ({self.unstable_reason})"
        xo = "no gain crossover" if self.crossover_hz is None else f"crossover {quantity(self.crossover_hz, 'Hz')}"
        pm = "PM inf" if self.phase_margin_deg is None else f"PM {deg(self.phase_margin_deg)}"
        gm = "GM inf" if self.gain_margin_db is None or not math.isfinite(self.gain_margin_db) else \
            f"GM {db(self.gain_margin_db)}"
        pct = "" if self.three_sigma_percent is None else f" = {percent(self.three_sigma_percent)} of track"
        sim = "" if self.simulated_three_sigma is None else f" (simulated {num(self.simulated_three_sigma)})"
        return (f"{head}: {xo}, {pm} (first crossover), {gm}, peak |S| {db(self.peak_sensitivity_db)}; 3-sigma PES "
                f"{num(self.three_sigma)} {unit}{pct}{sim}")


def _hz(w: float | None) -> float | None:
    return None if w is None else float(w) / (2 * math.pi)


def evaluate_loop(plant: SampledPlant, controller: Any, setup: ServoSetup, *, name: str, member: str = "nominal",
                  spectrum: bool = False, omega: Any = None, samples_variance: dict | None = None) -> LoopEvaluation:
    """Margins, peak |S| and analytic 3-sigma PES of ``controller`` around ``plant`` (module docstring).

    Parameters
    ----------
    plant : SampledPlant
    controller : ImplementedController or BaselineController
    setup : ServoSetup
    name : str
        The controller's name in tables.
    member : str
        The plant's name.
    spectrum : bool
        Keep the PES spectrum and cumulative 3-sigma (in ``.pes``).
    omega : array_like, optional
        Margin search grid (rad/s); default :func:`dvsc.analysis.servo.frequency_grid` with
        :data:`MARGIN_GRID_POINTS` points.
    samples_variance : dict, optional
        Name -> variance of the scored output due to each sample file (:mod:`dvsc.pipeline.servo_sim`).

    Returns
    -------
    LoopEvaluation

    Raises
    ------
    InputError
        A controller the loop cannot take.

    Examples
    --------
    >>> from dvsc.design.baseline import pid
    >>> from dvsc.models.disturbances import sensor_noise
    >>> from dvsc.pipeline.plant import discrete_plant
    >>> p = discrete_plant([[0.5]], [[1.0]], [[1.0]], ts=1e-3)
    >>> e = evaluate_loop(p, pid(0.25, 0.0, 0.0, 1e-3), ServoSetup(disturbances=(sensor_noise(0.1),)), name="P")
    >>> e.stable, round(e.three_sigma, 6)
    (True, 0.309839)
    """
    loop = loop_of(plant, controller, setup)
    m = loop_margins(loop, omega=frequency_grid(loop, points=MARGIN_GRID_POINTS) if omega is None else omega)
    rad = loop.spectral_radius
    if not loop.stable:
        return LoopEvaluation(name, member, False, loop.unstable_reason, rad, margins=m)
    pa = pes_analysis(loop, output=setup.output, track_pitch=setup.track_pitch, combine=setup.combine,
                      spectrum=spectrum)
    e = LoopEvaluation(
        name, member, True, None, rad, _hz(m.wcp), m.pm if m.wcp is not None else None,
        m.gm_db if m.wcg is not None else None,
        tuple((_hz(c.omega), c.margin) for c in m.gain_crossings),
        tuple((_hz(c.omega), c.margin) for c in m.phase_crossings),
        m.peak_sensitivity_db, _hz(m.w_peak_sensitivity), sigma_S=pa.sigma_S, margins=m, pes=pa)
    return with_samples(e, setup, samples_variance or {})


def with_samples(e: LoopEvaluation, setup: ServoSetup, samples_variance: dict) -> LoopEvaluation:
    """``e`` with its 3-sigma, split and shares made from its models' PES and the sample files' variances.

    Without sample files the deterministic part is the RRO alone; with them, ``samples_variance``'s
    joint variance (:data:`dvsc.pipeline.servo_sim.JOINT`: files and harmonics together, coherent)
    replaces the sum of the parts.

    Parameters
    ----------
    e : LoopEvaluation
        A stable loop's evaluation (``e.pes`` holds the models' analysis).
    setup : ServoSetup
    samples_variance : dict
        Sample-file name -> variance of the scored output.

    Returns
    -------
    LoopEvaluation
    """
    import dataclasses

    pa = e.pes
    joint = samples_variance.get(JOINT)
    files = {k: v for k, v in samples_variance.items() if k != JOINT}
    shares = [{"name": s.name, "kind": s.kind, "where": s.where, "variance": s.variance} for s in pa.shares]
    for k, v in files.items():
        sm = next(x for x in setup.samples if x.name == k)
        shares.append({"name": k, "kind": "samples", "where": sm.where, "variance": float(v)})
    var_rro = pa.rms_rro ** 2
    var_det = var_rro + sum(float(v) for v in files.values()) if joint is None else float(joint)
    var_n = pa.sigma_nrro ** 2
    total = var_det + var_n
    three = 3.0 * math.sqrt(total) if setup.combine == "rss" else 3.0 * (math.sqrt(var_det) + math.sqrt(var_n))
    for sh in shares:
        sh["fraction"] = sh["variance"] / total if total > 0 else 0.0
        sh["three_sigma"] = 3.0 * math.sqrt(max(sh["variance"], 0.0))
    pitch = setup.track_pitch
    return dataclasses.replace(e, three_sigma=three, three_sigma_percent=None if pitch is None else 100.0 * three / pitch,
                               rms_rro=math.sqrt(var_rro), rms_recorded=math.sqrt(var_det), sigma_nrro=math.sqrt(var_n),
                               shares=tuple(shares))


@dataclass(frozen=True, repr=False)
class ServoFamily(Result):
    """Every controller on every member: per-member evaluations, mean and worst per controller, the worst member.

    Attributes
    ----------
    controllers : tuple of str
    members : tuple of str
    rows : dict
        Controller -> tuple of :class:`LoopEvaluation` (one per member, in order).
    mean, worst : dict
        Controller -> figure (:data:`MEMBER_FIGURES`) -> mean over the stable members / ``{"value", "member"}``.
    worst_member : dict
        Controller -> ``(name, why)``: an unstable member if any (largest spectral radius), else the one
        with the largest 3-sigma PES.
    n_stable : dict
        Controller -> number of stable members.

    Examples
    --------
    >>> e = LoopEvaluation("PID", "hot", True, None, 0.9, three_sigma=0.1)
    >>> f = summarise_family({"PID": (e,)})
    >>> f.worst_member["PID"], f.mean["PID"]["three_sigma"]
    (('hot', 'largest 3-sigma PES 0.1'), 0.1)
    """

    controllers: tuple
    members: tuple
    rows: dict
    mean: dict
    worst: dict
    worst_member: dict
    n_stable: dict

    def row(self, controller: str, member: str) -> LoopEvaluation:
        """The evaluation of one controller on one member."""
        return self.rows[controller][self.members.index(member)]

    def summary(self) -> str:
        """One line per controller: stable count, mean / worst 3-sigma PES, the worst member."""
        out = []
        for c in self.controllers:
            m, w = self.mean[c], self.worst[c]
            key = "three_sigma_percent" if "three_sigma_percent" in w else "three_sigma"
            fmt = percent if key == "three_sigma_percent" else num
            pes = (f"3-sigma PES mean {fmt(m[key])}, worst {fmt(w[key]['value'])} ({w[key]['member']})"
                   if key in w and m.get(key) is not None else "no 3-sigma PES")
            wm = self.worst_member[c]
            out.append(f"{c}: {self.n_stable[c]}/{len(self.members)} stable; {pes}; worst member {wm[0]} ({wm[1]})")
        return "\n".join(out)

    def to_dict(self) -> dict:
        return {"controllers": list(self.controllers), "members": list(self.members),
                "rows": {c: [r.to_dict() for r in rs] for c, rs in self.rows.items()},
                "mean": self.mean, "worst": self.worst,
                "worst_member": {c: {"name": w[0], "why": w[1]} for c, w in self.worst_member.items()},
                "n_stable": self.n_stable}


def summarise_family(rows: dict) -> ServoFamily:
    """Mean and worst of :data:`MEMBER_FIGURES` per controller and the worst member (see :class:`ServoFamily`).

    Parameters
    ----------
    rows : dict
        Controller -> sequence of :class:`LoopEvaluation`, the same members in the same order.

    Returns
    -------
    ServoFamily
    """
    ctrls = tuple(rows)
    members = tuple(r.member for r in next(iter(rows.values()))) if rows else ()
    mean, worst, ns, worst_row = family_figures(rows, MEMBER_FIGURES, "gain_margin_db")
    wm = {}
    for c, b in worst_row.items():
        if not b.stable:
            wm[c] = (b.member, f"closed loop UNSTABLE ({b.unstable_reason})")
        else:
            pct = f" = {percent(b.three_sigma_percent)} of track" if b.three_sigma_percent is not None else ""
            wm[c] = (b.member, f"largest 3-sigma PES {num(b.three_sigma)}{pct}")
    return ServoFamily(ctrls, members, dict(rows), mean, worst, wm, ns)


def evaluate_family(members: Sequence[Any], controllers: dict, setup: ServoSetup, *, simulate: bool = True,
                    omega: Any = None, progress: Any = None) -> ServoFamily:
    """Every controller on every member plant, analysed and (optionally) simulated (module docstring).

    Parameters
    ----------
    members : sequence of (name, SampledPlant)
        The plants (the nominal one among them if it should be in the table).
    controllers : dict
        Name -> ImplementedController or BaselineController (the nominal designs).
    setup : ServoSetup
    simulate : bool
        Also simulate each loop (``setup.simulate_steps`` scored steps; 0 skips it).
    omega : array_like, optional
        Margin search grid (rad/s).
    progress : callable, optional
        Called with a short text per controller.

    Returns
    -------
    ServoFamily

    Raises
    ------
    InputError
        No members or no controllers; member names repeated.

    Examples
    --------
    >>> from dvsc.design.baseline import pid
    >>> from dvsc.models.disturbances import sensor_noise
    >>> from dvsc.pipeline.plant import discrete_plant
    >>> ps = [(f"a={a}", discrete_plant([[a]], [[1.0]], [[1.0]], ts=1e-3)) for a in (0.5, 0.6)]
    >>> f = evaluate_family(ps, {"P": pid(0.25, 0.0, 0.0, 1e-3)}, ServoSetup(disturbances=(sensor_noise(0.1),)),
    ...                     simulate=False)
    >>> f.members, f.n_stable["P"]
    (('a=0.5', 'a=0.6'), 2)
    """
    from .servo_sim import samples_variances, simulate_three_sigma  # numba: only when a family is evaluated

    if not members or not controllers:
        raise InputError("evaluate_family needs at least one member and one controller")
    names = [n for n, _ in members]
    dup = sorted({n for n in names if names.count(n) > 1})
    if dup:
        raise InputError(f"family member names must be unique; repeated: {', '.join(dup)}")
    say = progress or (lambda s: None)
    rows = {}
    for cname, k in controllers.items():
        say(f"{cname}: loops of {len(members)} plants")
        evs = [evaluate_loop(p, k, setup, name=cname, member=n, omega=omega) for n, p in members]
        ok = [i for i, e in enumerate(evs) if e.stable]
        plants = [members[i][1] for i in ok]
        if setup.samples and plants:
            for i, v in zip(ok, samples_variances(plants, k, setup)):
                evs[i] = with_samples(evs[i], setup, v)
        if simulate and setup.simulate_steps > 0 and plants:
            say(f"{cname}: simulating {len(plants)} loops x {setup.transient_steps + setup.simulate_steps} steps")
            for i, sim in zip(ok, simulate_three_sigma(plants, k, setup)):
                evs[i] = _with_sim(evs[i], sim, setup.track_pitch)
        rows[cname] = tuple(evs)
    return summarise_family(rows)


def _with_sim(e: LoopEvaluation, sim: dict, pitch: float | None) -> LoopEvaluation:
    import dataclasses

    v = sim.get("three_sigma")
    return dataclasses.replace(e, simulated_three_sigma=v, simulated_percent=None if (v is None or pitch is None)
                               else 100.0 * v / pitch, fraction_outside=sim.get("fraction_outside"))


def controller_export(controller: Any) -> dict:
    """A controller as plain JSON: its discrete state space with signal names, conventions and parameters.

    DVSC (:class:`~dvsc.design.implemented.ImplementedController`): the linear
    part inside the boundary layer from the measured output (and reference,
    where used) to the plant input, fixed blocks and augmentation included,
    plus the full law's parameters (``G``, ``K``, ``phi``, ``alpha``, ``F``,
    ``GB``, switching), the observer (``A_a, B_a, C_a, H, M, d_row``) and
    the extra input ``v`` of the nonlinear correction. Baseline
    (:class:`~dvsc.design.baseline.BaselineController`): from ``e = r - y_m``
    to ``u``.

    Parameters
    ----------
    controller : ImplementedController or BaselineController

    Returns
    -------
    dict

    Raises
    ------
    InputError
        Another object.

    Examples
    --------
    >>> from dvsc.design.baseline import pid
    >>> d = controller_export(pid(2.0, 0.0, 0.0, 1e-4))
    >>> d["kind"], d["inputs"], d["D"]
    ('baseline', ['e'], [[2.0]])
    """
    if isinstance(controller, ImplementedController):
        k, law, o = controller, controller.law, controller.observer
        return {"kind": "dvsc", "name": k.name, "ts": k.ts, "inputs": list(k.inputs), "outputs": list(k.outputs),
                "states": list(k.states), "A": k.A.tolist(), "B": k.B.tolist(), "C": k.C.tolist(), "D": k.D.tolist(),
                "Bv": k.Bv.tolist(), "Dv": k.Dv.tolist(), "conventions": k.conventions,
                "law": {"A": law.A.tolist(), "B": law.B.tolist(), "G": law.G.tolist(), "K": law.K, "phi": law.phi,
                        "alpha": law.alpha, "GB": law.GB, "F": law.F.tolist(), "switching": law.switching},
                "observer": {"A": o.A.tolist(), "B": o.B.tolist(), "C": o.C.tolist(), "H": o.H.tolist(),
                             "M": None if o.M is None else o.M.tolist(), "form": o.form,
                             "augmentation": o.augmentation, "n_x": o.n_x, "d_row": o.d_row.tolist()},
                "feedforward": k.feedforward, "reference": k.reference, "observer_input": k.observer_input,
                "input_blocks": [_block(b) for b in k.input_blocks],
                "output_blocks": [_block(b) for b in k.output_blocks]}
    if type(controller).__name__ == "BaselineController":
        c = controller
        return {"kind": "baseline", "name": c.name, "ts": c.ts, "inputs": ["e"], "outputs": ["u"],
                "A": c.A.tolist(), "B": c.B.tolist(), "C": c.C.tolist(), "D": c.D.tolist(),
                "conventions": c.conventions, "law": c.kind, "parameters": c.parameters, "n_core": c.n_core,
                "blocks": [_block(b) for b in c.blocks]}
    raise InputError(f"controller must be an ImplementedController or a BaselineController; got "
                     f"{type(controller).__name__}")


def _block(b: Any) -> dict:
    return {"name": b.name, "kind": b.kind, "num": np.asarray(b.num).tolist(), "den": np.asarray(b.den).tolist(),
            "A": b.A.tolist(), "B": b.B.tolist(), "C": b.C.tolist(), "D": b.D.tolist(), "parameters": b.parameters}
