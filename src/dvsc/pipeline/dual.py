"""Design steps for dual-stage drives (issue 17): family, multi-input qLTR DVSC, decoupled baseline, scores.

The steps the example and (later) the design files share:

1. **plant and family**: :func:`dual_family` perturbs a
   :class:`~dvsc.models.dual_stage.DualStagePlant` over temperature (every mode
   frequency and damping of both actuators: :data:`TEMPERATURES`) and the PZT
   gain (+-5 %), product of both;
2. **target filter**: :func:`dual_target`, the Kalman filter of the two-input
   plant with noise at both inputs (PZT share ``pzt_noise``), ``Q`` scaled so the
   target loop crosses 0 dB at the requested frequency
   (:func:`dvsc.pipeline.target.design_target`, method "crossover");
3. **multi-input DVSC**: :func:`design_dual_dvsc`, qLTR with ``Qd = rho C_h'C_h``
   and ``R = diag(1, pzt_weight)`` (:func:`dvsc.design.multi_hyperplane.multi_lqr_hyperplane`),
   the boundary layer of each channel from the noise, ``phi_i = layer_sigmas
   sigma_{S_i}`` (the analytic covariance of ``S`` in the implemented loop; issue
   11's rule per channel), ``K_i``, ``gamma_i``, ``epsilon_i`` from eqs.
   2.42-2.47 per channel; :func:`search_dual_dvsc` picks target crossover,
   ``rho``, PZT weight and alphas on a grid by the least analytic 3-sigma PES
   subject to the floors (module constant :data:`DEFAULT_FLOORS`: GM >= 6 dB,
   PM >= 30 deg of the loop broken at the sensor, peak ``|S|`` <= 6 dB) and the
   stroke (3-sigma of the PZT displacement at most ``stroke_fraction`` of the
   stroke), on the nominal plant and then on every family member;
4. **baseline**: :func:`dvsc.pipeline.dual_search.search_dual_baseline`, the decoupled PID+notch / integral
   +notch structure (:mod:`dvsc.design.dual_baseline`) on a grid of crossover
   pairs, chosen by the same criterion;
5. **scores**: :func:`evaluate_dual_family` (every controller on every member,
   :func:`dvsc.analysis.mimo.mimo_analysis`; mean and worst, the worst member named).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Any, ClassVar, Sequence

import numpy as np

from .._format import num
from .._result import Result
from .._validate import as_positive
from ..analysis.mimo import MimoAnalysis, dual_loop, mimo_analysis
from ..analysis.pes import pes_analysis
from ..design.blocks import discrete_block, notch
from ..design.dual_baseline import aliased_hz
from ..design.multi import solve_multi_constraints
from ..design.multi_hyperplane import MultiHyperplaneDesign, multi_lqr_hyperplane
from ..design.multi_implemented import MultiImplementedController, multi_implemented_controller
from ..errors import InputError
from .family import MarginFloors
from .plant import SampledPlant
from .servo_parts import ServoSetup
from .target import TargetDesign, design_target

__all__ = ["mode_notches", "TEMPERATURES", "DEFAULT_FLOORS", "DEFAULT_STROKE_FRACTION", "DEFAULT_LAYER_SIGMAS", "dual_family",
           "dual_target", "DualDvscDesign", "design_dual_dvsc", "DualFamily", "evaluate_dual_family", "FAMILY_FIGURES"]

#: Temperature corners: (name, factor on every mode frequency, factor on every damping) of both actuators.
TEMPERATURES = (("cold", 1.03, 0.8), ("room", 1.0, 1.0), ("hot", 0.97, 1.25))
#: Floors on the loop broken at the sensor and the ceiling on peak |S| (issue 11's documented defaults).
DEFAULT_FLOORS = MarginFloors(gain_margin_db=6.0, phase_margin_deg=30.0, peak_sensitivity_db=6.0)
#: Largest accepted 3-sigma PZT displacement as a fraction of the stroke (the limit is then reached in
#: about 0.3 % of the samples of a Gaussian displacement at 1.0; 0.5 keeps it to ~1e-9)
DEFAULT_STROKE_FRACTION = 0.5
#: Boundary layer per channel in standard deviations of that sliding variable (issue 11's default)
DEFAULT_LAYER_SIGMAS = 4.0


def dual_family(plant: Any, *, temperatures: Sequence[tuple] = TEMPERATURES,
                pzt_gains: Sequence[float] = (0.95, 1.0, 1.05)) -> tuple[tuple[str, Any], ...]:
    """The family over temperature and PZT gain (product), as ``(name, DualStagePlant)`` pairs.

    Parameters
    ----------
    plant : DualStagePlant
        The nominal plant.
    temperatures : sequence of (name, frequency factor, damping factor)
    pzt_gains : sequence of float
        Factors on the PZT gain.

    Returns
    -------
    tuple of (str, DualStagePlant)
        Names such as ``"hot, PZT +5%"``.

    Raises
    ------
    InputError
        Not a dual-stage plant; bad factors.

    Examples
    --------
    >>> from dvsc.models.dual_stage import example_dual_stage
    >>> [n for n, _ in dual_family(example_dual_stage(), pzt_gains=(0.95, 1.05))][:2]
    ['cold, PZT -5%', 'cold, PZT +5%']
    """
    if not hasattr(plant, "perturbed"):
        raise InputError(f"plant must be a DualStagePlant; got {type(plant).__name__}")
    out = []
    for tname, f, z in temperatures:
        for g in pzt_gains:
            gv = as_positive(g, "pzt_gains")
            tag = "nominal" if gv == 1.0 else f"{(gv - 1) * 100:+.0f}%"
            member = plant.perturbed(vcm={"frequency": f, "damping": z}, pzt={"frequency": f, "damping": z, "gain": gv})
            out.append((f"{tname}, PZT {tag}", member))
    return tuple(out)


def mode_notches(plant: Any, *, depth_db: float = 20.0, width_fraction: float = 0.3,
                 nyquist_fraction: float = 0.9) -> tuple[tuple, tuple]:
    """Fixed notches on every flexible mode of both actuators (at its aliased frequency), and a Nyquist zero on the PZT.

    The DVSC is designed on the plant behind these blocks
    (:meth:`~dvsc.models.dual_stage.DualStagePlant.with_input_blocks`): the model-based compensator
    then does not rely on cancelling lightly damped modes that move with temperature.

    Parameters
    ----------
    plant : DualStagePlant
        The bare plant.
    depth_db, width_fraction : float
        Notch depth, and width as a fraction of the centre frequency.
    nyquist_fraction : float
        Modes aliasing above this fraction of Nyquist get no notch (the Nyquist zero takes them).

    Returns
    -------
    (tuple of FixedBlock, tuple of FixedBlock)
        VCM blocks, PZT blocks.

    Raises
    ------
    InputError
        Bad depth or width (:func:`dvsc.design.blocks.notch`).

    Examples
    --------
    >>> from dvsc.models.dual_stage import example_dual_stage
    >>> v, p = mode_notches(example_dual_stage())
    >>> len(v), [b.name for b in p]
    (6, ['Nyquist zero', 'notch 9000 Hz', 'notch 6000 Hz'])
    """
    ts = plant.ts
    nyq = 0.5 / ts

    def notches(act: Any) -> list:
        out = []
        for _, f, _ in act.modes:
            fa = aliased_hz(f, ts)
            if f > 0 and fa < nyquist_fraction * nyq:
                out.append(notch(fa, depth_db, width_fraction * fa, ts, name=f"notch {fa:.0f} Hz"))
        return out

    return tuple(notches(plant.vcm)), (discrete_block(([0.5, 0.5], [1.0, 0.0]), ts, name="Nyquist zero"),
                                       *notches(plant.pzt))


def _view(plant: Any) -> SampledPlant:
    """The two-input design model with the head position as its one output (for the target filter)."""
    return SampledPlant(plant.A, plant.B, plant.head, np.zeros((1, 2)), plant.ts, output_unit=plant.output_unit)


def dual_target(plant: Any, *, crossover_hz: float, pzt_noise: float = 1.0, omega: Any = None) -> TargetDesign:
    """Target filter of the two-input plant: Kalman filter with noise at both inputs, scaled to a crossover.

    Parameters
    ----------
    plant : DualStagePlant
    crossover_hz : float
        Where the target loop ``C_h Phi H`` crosses 0 dB.
    pzt_noise : float
        Process noise at the PZT input relative to the VCM's (> 0).
    omega : array_like, optional
        Analysis grid (rad/s).

    Returns
    -------
    TargetDesign

    Raises
    ------
    InfeasibleError
        No scale reaches the crossover.

    Examples
    --------
    >>> from dvsc.models.dual_stage import example_dual_stage
    >>> t = dual_target(example_dual_stage(), crossover_hz=2000.0)
    >>> round(t.crossover / (2 * np.pi), 3), t.H.shape
    (2000.0, (22, 1))
    """
    fc = as_positive(crossover_hz, "crossover_hz")
    return design_target(_view(plant), method="crossover", G="input", Q=[1.0, as_positive(pzt_noise, "pzt_noise")],
                         R=1.0, crossover=2 * math.pi * fc, omega=omega)


@dataclass(frozen=True, repr=False)
class DualDvscDesign(Result):
    """A multi-input DVSC design for a dual-stage plant (module docstring, step 3).

    Attributes
    ----------
    alphas : (2,) ndarray
    rho, pzt_weight, target_crossover_hz : float
    layer_sigmas : float
    sigma_S : (2,) ndarray
        Standard deviation of each sliding variable in the implemented loop (from the models).
    parameters : MultiDvscParameters
        ``phi, K, gamma, epsilon`` per channel.
    analysis : MimoAnalysis
        On the nominal plant.
    hyperplane : MultiHyperplaneDesign
        (not in ``to_dict``)
    controller : MultiImplementedController
        (not in ``to_dict``)
    target : TargetDesign
        (not in ``to_dict``)
    plant : DualStagePlant
        The design plant (with its input blocks, if any; not in ``to_dict``).

    Examples
    --------
    >>> from dvsc.models.dual_stage import example_dual_stage
    >>> from dvsc.models.disturbances import force_noise, sensor_noise
    >>> p = example_dual_stage()
    >>> s = ServoSetup(disturbances=(force_noise(1.5e-4), sensor_noise(1.2e-3)), track_pitch=0.1)
    >>> d = design_dual_dvsc(p, dual_target(p, crossover_hz=2000.0), setup=s, alphas=[-0.5, -0.6], rho=1e6)
    >>> d.analysis.stable, d.parameters.m
    (True, 2)
    """

    _plot_kind: ClassVar[str | None] = None

    alphas: np.ndarray
    rho: float
    pzt_weight: float
    target_crossover_hz: float | None
    layer_sigmas: float
    sigma_S: np.ndarray
    parameters: Any
    analysis: MimoAnalysis
    hyperplane: MultiHyperplaneDesign = field(repr=False, metadata={"json": False})
    controller: MultiImplementedController = field(repr=False, metadata={"json": False})
    target: TargetDesign = field(repr=False, metadata={"json": False})
    plant: Any = field(default=None, repr=False, metadata={"json": False})


def _sigma_S(loop: Any) -> np.ndarray:
    out = []
    for name in ("S_vcm", "S_pzt"):
        out.append(pes_analysis(loop.servo_view(name), spectrum=False).three_sigma / 3.0)
    return np.array(out)


def design_dual_dvsc(plant: Any, target: TargetDesign, *, setup: ServoSetup, alphas: Any = (-0.5, -0.6),
                     rho: float = 1e6, pzt_weight: float = 1.0, layer_sigmas: float = DEFAULT_LAYER_SIGMAS,
                     phi: Any = None, switching: str = "sat", directions: Any = "auto",
                     evaluate_on: Any = None, name: str = "dual-stage DVSC") -> DualDvscDesign:
    """The multi-input qLTR DVSC design (module docstring, step 3) with its nominal analysis.

    Parameters
    ----------
    plant : DualStagePlant
    target : TargetDesign
        :func:`dual_target`.
    setup : ServoSetup
        Disturbances and track pitch (the boundary layers come from the noise).
    alphas : (2,) array_like
        One per channel, in (-1, 0).
    rho : float
        ``Qd = rho C_h'C_h``.
    pzt_weight : float
        ``R = diag(1, pzt_weight)``.
    layer_sigmas : float
        ``phi_i = layer_sigmas sigma_{S_i}`` (unless ``phi`` is given).
    phi : float or (2,) array_like, optional
    switching : {"sat", "sgn", "unit"}
    directions : "auto", "optimal" or (2, 2) array_like
    evaluate_on : DualStagePlant, optional
        The plant the boundary layers and the analysis are computed on (default ``plant``): the full plant
        when ``plant`` is a reduced design model (:meth:`~dvsc.models.dual_stage.DualStagePlant.reduced`).
    name : str

    Returns
    -------
    DualDvscDesign

    Raises
    ------
    InputError, InfeasibleError, DesignError, RiccatiError
        From the hyperplane design or the constraints.

    Examples
    --------
    >>> from dvsc.models.dual_stage import example_dual_stage
    >>> from dvsc.models.disturbances import force_noise, sensor_noise
    >>> p = example_dual_stage()
    >>> s = ServoSetup(disturbances=(force_noise(1.5e-4), sensor_noise(1.2e-3)), track_pitch=0.1)
    >>> d = design_dual_dvsc(p, dual_target(p, crossover_hz=2000.0), setup=s, rho=1e6)
    >>> bool(np.allclose(d.parameters.phi, 4.0 * d.sigma_S))
    True
    """
    A, B, Ch = plant.A, plant.B, plant.head
    hd = multi_lqr_hyperplane(A, B, as_positive(rho, "rho") * Ch.T @ Ch, alphas, R=[1.0, as_positive(pzt_weight,
                              "pzt_weight")], directions=directions, dt=plant.ts)
    al = hd.alphas
    ls = as_positive(layer_sigmas, "layer_sigmas")
    trial = solve_multi_constraints(alpha=al, dt=plant.ts, phi=1.0)
    k1 = multi_implemented_controller((A, B, Ch), hd.G, K=trial.K, phi=trial.phi, H=target.H, ts=plant.ts,
                                      switching=switching, names=("vcm", "pzt"), name=name)
    ev = plant if evaluate_on is None else evaluate_on
    loop = dual_loop(ev, k1, disturbances=setup.disturbances)
    sig = _sigma_S(loop) if loop.stable else np.full(2, math.nan)
    if phi is None:
        if not loop.stable:
            ph = trial.phi
        else:
            ph = ls * sig
    else:
        ph = phi
    params = solve_multi_constraints(alpha=al, dt=plant.ts, phi=np.broadcast_to(np.asarray(ph, float), (2,)).copy())
    k = multi_implemented_controller((A, B, Ch), hd.G, K=params.K, phi=params.phi, H=target.H, ts=plant.ts,
                                     switching=switching, names=("vcm", "pzt"), name=name)
    an = mimo_analysis(dual_loop(ev, k, disturbances=setup.disturbances), name=name, track_pitch=setup.track_pitch)
    tc = None if target.crossover is None else target.crossover / (2 * math.pi)
    return DualDvscDesign(al, float(rho), float(pzt_weight), tc, ls, sig, params, an, hd, k, target, plant)


#: Per-member figures summarised over the family (and whether larger is worse).
FAMILY_FIGURES = {"three_sigma_percent": True, "three_sigma": True, "vcm_crossover_hz": False,
                  "pzt_crossover_hz": False, "crossover_hz": False, "pm_deg": False, "gm_db": False,
                  "peak_sensitivity_db": True, "peak_input_sensitivity_db": True, "stroke_fraction": True}


@dataclass(frozen=True, repr=False)
class DualFamily(Result):
    """Every controller on every member: analyses, mean and worst per figure, the worst member.

    Attributes
    ----------
    controllers, members : tuple of str
    rows : dict
        Controller -> tuple of :class:`~dvsc.analysis.mimo.MimoAnalysis` (members in order).
    mean, worst : dict
        Controller -> figure -> mean over the stable members / ``{"value", "member"}``.
    worst_member : dict
        Controller -> (name, why).
    n_stable : dict

    Examples
    --------
    >>> a = MimoAnalysis("B", "hot", True, None, 0.9, three_sigma=0.1, three_sigma_percent=5.0)
    >>> f = evaluate_dual_family((), {}, ServoSetup(), rows={"B": (a,)})
    >>> f.mean["B"]["three_sigma_percent"], f.worst_member["B"][0]
    (5.0, 'hot')
    """

    _plot_kind: ClassVar[str | None] = None

    controllers: tuple
    members: tuple
    rows: dict = field(metadata={"json": False})
    mean: dict
    worst: dict
    worst_member: dict
    n_stable: dict

    def to_dict(self) -> dict:
        d = super().to_dict()
        d["rows"] = {c: [r.to_dict() for r in rs] for c, rs in self.rows.items()}
        return d


def evaluate_dual_family(members: Sequence[tuple], controllers: dict, setup: ServoSetup, *,
                         rows: dict | None = None) -> DualFamily:
    """Every controller on every member (:func:`~dvsc.analysis.mimo.mimo_analysis`), mean and worst.

    Parameters
    ----------
    members : sequence of (name, DualStagePlant)
    controllers : dict
        Name -> MultiImplementedController or DualBaseline (the nominal designs).
    setup : ServoSetup
    rows : dict, optional
        Precomputed analyses (name -> tuple of MimoAnalysis) instead of computing them.

    Returns
    -------
    DualFamily

    Raises
    ------
    InputError
        Repeated member names.

    Examples
    --------
    >>> from dvsc.models.dual_stage import example_dual_stage
    >>> from dvsc.design.dual_baseline import tune_dual_baseline
    >>> from dvsc.models.disturbances import sensor_noise
    >>> p = example_dual_stage()
    >>> b = tune_dual_baseline(p, vcm_crossover_hz=800.0, pzt_crossover_hz=2500.0)
    >>> f = evaluate_dual_family(dual_family(p, temperatures=[("room", 1.0, 1.0)], pzt_gains=[0.95, 1.05]),
    ...                          {"baseline": b}, ServoSetup(disturbances=(sensor_noise(1e-3),), track_pitch=0.1))
    >>> f.members, f.n_stable["baseline"]
    (('room, PZT -5%', 'room, PZT +5%'), 2)
    """
    names = [n for n, _ in members]
    if len(set(names)) != len(names):
        raise InputError(f"member names must be unique; got {names}")
    if rows is None:
        rows = {c: tuple(mimo_analysis(dual_loop(mp, k, disturbances=setup.disturbances), name=c, member=mn,
                                       track_pitch=setup.track_pitch) for mn, mp in members)
                for c, k in controllers.items()}
    mean, worst, wm, ns = {}, {}, {}, {}
    for c, rs in rows.items():
        mean[c], worst[c] = {}, {}
        for key, high in FAMILY_FIGURES.items():
            vals = [(getattr(r, key), r.member) for r in rs if r.stable and getattr(r, key) is not None
                    and math.isfinite(getattr(r, key))]
            if not vals:
                continue
            mean[c][key] = float(np.mean([v for v, _ in vals]))
            v, m = (max(vals) if high else min(vals)) if key != "gm_db" else min(vals, key=lambda t: abs(t[0]))
            worst[c][key] = {"value": float(v), "member": m}
        ns[c] = sum(r.stable for r in rs)
        bad = [r for r in rs if not r.stable]
        if bad:
            b = max(bad, key=lambda r: r.spectral_radius)
            wm[c] = (b.member, f"closed loop UNSTABLE ({b.unstable_reason})")
        elif rs:
            b = max(rs, key=lambda r: r.three_sigma)
            wm[c] = (b.member, f"largest 3-sigma PES {num(b.three_sigma)}")
    mnames = tuple(names) if names else tuple(r.member for r in next(iter(rows.values()), ()))
    return DualFamily(tuple(rows), mnames, dict(rows), mean, worst, wm, ns)
