"""The servo-loop panels of the tuner: the loop that is implemented, the baseline, PES and sigma_S.

These use the servo core of issue 10 (:mod:`dvsc.design.implemented`,
:mod:`dvsc.analysis.servo`, :mod:`dvsc.analysis.pes`):

* the DVSC controller as it runs inside the boundary layer (observer
  augmentation and feedforward included) around the selected family
  member's plant, its sensitivity ``S`` and its margins (PM at the first
  gain crossover), stated as unstable in words when it is;
* a baseline controller (when the session has one) on the same plant;
* the analytic 3-sigma PES, its spectrum and cumulative 3-sigma, and
  ``sigma_S`` (the RMS of the sliding variable, issue 11.1) under the
  file's disturbance models.

Disturbance models from a design file: the file's scenarios carry noise
today (``sensor_noise``, ``noise`` and ``sinusoids`` at the plant input);
:func:`scenario_disturbances` turns those of the first scenario that has
any into models of :mod:`dvsc.models.disturbances` and says which scenario
they came from. A constant ``bias`` is not noise: it has no share in the
3-sigma (its static error shows in the step).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import numpy as np

from ..analysis.pes import pes_analysis
from ..analysis.servo import ServoLoop, loop_functions, loop_margins, servo_loop
from ..design.implemented import implemented_controller
from ..errors import DvscError
from ..models.disturbances import force_noise, nrro, rro, sensor_noise
from ..project.build import disturbance_system

__all__ = ["scenario_disturbances", "dvsc_loop", "baseline_loop", "LoopPanel", "loop_panel", "PesPanel", "pes_panel",
           "margin_grid", "SPECTRUM_POINTS"]

#: Linear points of the PES spectrum grid (0 to Nyquist); pes_analysis adds points at the lightly damped poles.
#: 600 keep one update of the PES panel at ~10 ms on the Chapter 5 loop.
SPECTRUM_POINTS = 600


def _first_line(exc: BaseException) -> str:
    s = str(exc).strip()
    return s.splitlines()[0] if s else type(exc).__name__


def scenario_disturbances(spec: Any) -> tuple[tuple, str | None, tuple]:
    """Disturbance models from the design file's scenarios: ``(models, scenario name, notes)``.

    Parameters
    ----------
    spec : DesignSpec
        A validated design file.

    Returns
    -------
    (tuple, str or None, tuple of str)
        The models (empty when no scenario has noise), the scenario they come from, and what was left out.

    Raises
    ------
    Nothing
        A signal that cannot be a model is left out with a note.

    Examples
    --------
    >>> from dvsc.project.schema import parse_design, EXAMPLE_DOC
    >>> doc = dict(EXAMPLE_DOC, scenarios=[{"name": "noisy", "kind": "step", "amplitude": 1, "duration": 0.1,
    ...                                     "sensor_noise": {"std": 1e-3}}])
    >>> models, name, notes = scenario_disturbances(parse_design(doc, "x.toml"))
    >>> [m.name for m in models], name, notes
    (['sensor noise'], 'noisy', ())
    """
    for sc in spec.scenarios:
        models: list = []
        notes: list[str] = []
        if sc.sensor_noise is not None and sc.sensor_noise.std > 0:
            models.append(sensor_noise(sc.sensor_noise.std))
        for i, sig in enumerate(sc.disturbances):
            where = getattr(sig, "at", "input")
            try:
                if sig.kind == "noise" and sig.std > 0:
                    name = f"noise {i + 1} at the plant {where}"
                    if sig.model is None and where == "input":
                        models.append(force_noise(sig.std, name=name))
                    else:
                        import control  # ~1 s to import; only files with shaped noise get here

                        filt = control.ss(*disturbance_system(sig.model, 0.0, for_noise=True))
                        if where == "input":
                            models.append(force_noise(filter=filt, rms=sig.std, name=name))
                        else:
                            models.append(nrro(filt, rms=sig.std, where="output", name=name))
                elif sig.kind == "sinusoids":
                    for a, f, ph in zip(sig.amplitudes, sig.frequencies_hz, sig.phases_deg):
                        if a > 0 and f > 0:
                            models.append(rro(f, [a], [ph], where=where,
                                              name=f"sinusoid {f:g} Hz at the plant {where}"))
                        elif a > 0:
                            notes.append(f"the 0 Hz sinusoid of amplitude {a:g} is a constant: not part of the 3-sigma")
                elif sig.kind == "bias":
                    notes.append(f"the constant bias {sig.value:g} is not noise: its static error shows in the step, "
                                 "not in the 3-sigma")
            except DvscError as exc:
                notes.append(f"disturbance {i + 1} of scenario {sc.name!r} left out: {_first_line(exc)}")
        if models:
            return tuple(models), sc.name, tuple(notes)
    return (), None, ()


def dvsc_loop(plant: Any, design_plant: Any, observer: Any, G: Any, params: Any, *, feedforward: bool,
              switching: str = "sat", disturbances: tuple = (), input_blocks: tuple = (),
              output_blocks: tuple = ()) -> ServoLoop:
    """The DVSC loop as implemented inside the boundary layer, around ``plant``.

    Parameters
    ----------
    plant : SampledPlant
        The plant the loop is closed around (a family member or the nominal).
    design_plant : SampledPlant
        The controller's model.
    observer : ObserverDesign
        The observer that runs (possibly augmented).
    G : array_like
        Sliding row.
    params : DvscParameters
        ``K`` and ``phi``.
    feedforward : bool
    switching : {"sat", "sgn"}
    disturbances : tuple
        Disturbance models kept with the loop (for :func:`pes_panel`).
    input_blocks, output_blocks : tuple of FixedBlock
        The file's ``[[blocks]]``, part of the controller.

    Returns
    -------
    ServoLoop

    Raises
    ------
    DvscError
        What the assembly raises.

    Examples
    --------
    >>> from dvsc import pipeline as P
    >>> p = P.plant_from_modes([(1.0, 0.0, 0.0)], ts=1e-3)
    >>> t = P.design_target(p, G="input", Q=1e4)
    >>> (d,) = P.design_hyperplanes(p, t.H, -0.5, rhos=[1e2])
    >>> loop = dvsc_loop(p, p, P.design_observer(p, t), d.G, P.dvsc_parameters(alpha=-0.5, dt=1e-3, phi=1e-3),
    ...                  feedforward=False)
    >>> loop.controller_kind, loop.stable
    ('dvsc', True)
    """
    m = design_plant
    k = implemented_controller((m.A, m.B, m.C), np.ravel(np.asarray(G, float)), K=params.K, phi=params.phi,
                               observer=observer.observer, feedforward=bool(feedforward), switching=switching,
                               input_blocks=input_blocks, output_blocks=output_blocks, ts=m.ts)
    return servo_loop((plant.A, plant.B, plant.C, plant.D), k, disturbances=disturbances, ts=plant.ts)


def baseline_loop(plant: Any, baseline: Any, *, disturbances: tuple = ()) -> ServoLoop:
    """The baseline controller (a :class:`dvsc.design.baseline.BaselineController` or a discrete system) on ``plant``.

    Parameters
    ----------
    plant : SampledPlant
    baseline : BaselineController or discrete SISO system
    disturbances : tuple

    Returns
    -------
    ServoLoop

    Raises
    ------
    DvscError
        A baseline at another sample time, not SISO ...

    Examples
    --------
    >>> from dvsc import pipeline as P
    >>> from dvsc.design.baseline import pid
    >>> p = P.plant_from_modes([(1.0, 0.0, 0.0)], ts=1e-3)
    >>> baseline_loop(p, pid(20.0, 0.0, 2.0, 1e-3, tau=2e-3)).controller_kind
    'baseline'
    """
    return servo_loop((plant.A, plant.B, plant.C, plant.D), baseline, disturbances=disturbances, ts=plant.ts)


def margin_grid(omega: Any, ts: float) -> np.ndarray:
    """The analysis grid below Nyquist plus Nyquist itself (the margin search grid of the pipeline).

    Parameters
    ----------
    omega : array_like
        rad/s.
    ts : float

    Returns
    -------
    ndarray

    Raises
    ------
    ValueError
        ``omega`` not numbers.

    Examples
    --------
    >>> margin_grid([1.0, 10.0, 1e4], 1e-3).tolist() == [1.0, 10.0, math.pi / 1e-3]
    True
    """
    w = np.asarray(omega, float)
    nyq = math.pi / ts
    return np.unique(np.concatenate([w[w < nyq], [nyq]]))


@dataclass(frozen=True)
class LoopPanel:
    """``|S|`` and the margins of one implemented loop.

    Attributes
    ----------
    omega : ndarray
    S_db : ndarray
        ``20 log10 |S|`` (``nan`` where the response is not finite).
    margins : Margins or None
        None when the margins could not be computed (``note`` says why).
    stable : bool
    unstable_reason : str or None
    note : str or None

    Examples
    --------
    >>> LoopPanel(np.ones(1), np.zeros(1), None, True, None, None).stable
    True
    """

    omega: np.ndarray
    S_db: np.ndarray
    margins: Any
    stable: bool
    unstable_reason: str | None
    note: str | None


def _db(x: np.ndarray) -> np.ndarray:
    a = np.abs(np.asarray(x))
    with np.errstate(divide="ignore", invalid="ignore"):
        out = 20.0 * np.log10(a)
    out[~np.isfinite(out)] = np.nan
    return out


def loop_panel(loop: ServoLoop, omega: Any, *, margins: bool = True) -> LoopPanel:
    """``|S|`` on ``omega`` and the margins (searched on the same grid to Nyquist, refined by the library).

    Parameters
    ----------
    loop : ServoLoop
    omega : array_like
        rad/s.
    margins : bool
        Compute the margins (False: only ``|S|``).

    Returns
    -------
    LoopPanel

    Raises
    ------
    InputError
        Bad frequencies.

    Examples
    --------
    >>> from dvsc.design.baseline import pid
    >>> from dvsc import pipeline as P
    >>> p = P.plant_from_modes([(1.0, 0.0, 0.0)], ts=1e-3)
    >>> lp = loop_panel(baseline_loop(p, pid(20.0, 0.0, 2.0, 1e-3, tau=2e-3)), np.logspace(-1, 3, 50))
    >>> lp.stable, lp.margins.pm is not None
    (True, True)
    """
    w = np.asarray(omega, float)
    lf = loop_functions(loop, omega=w)
    m, note = None, None
    if margins:
        try:
            m = loop_margins(loop, omega=margin_grid(w, loop.ts))
        except (DvscError, ValueError, np.linalg.LinAlgError) as exc:
            note = f"margins could not be computed: {_first_line(exc)}"
    return LoopPanel(w, _db(lf.S), m, bool(lf.stable), lf.unstable_reason, note)


@dataclass(frozen=True)
class PesPanel:
    """Analytic PES of one loop: spectrum, cumulative 3-sigma, 3-sigma, ``sigma_S``.

    Attributes
    ----------
    analysis : PesAnalysis or None
        None when it could not be computed (``note``).
    freq_hz, psd, cumulative_three_sigma : ndarray
    three_sigma : float or None
        Output units.
    three_sigma_percent : float or None
        % of the track pitch (plants with ``tpi``).
    sigma_S : float or None
    note : str or None

    Examples
    --------
    >>> PesPanel(None, np.zeros(0), np.zeros(0), np.zeros(0), None, None, None, "no disturbances").note
    'no disturbances'
    """

    analysis: Any
    freq_hz: np.ndarray
    psd: np.ndarray
    cumulative_three_sigma: np.ndarray
    three_sigma: float | None
    three_sigma_percent: float | None
    sigma_S: float | None
    note: str | None


def pes_panel(loop: ServoLoop, *, track_pitch: float | None = None, output: str = "pes",
              combine: str = "rss") -> PesPanel:
    """The analytic PES of ``loop`` under its own disturbance models (:func:`dvsc.analysis.pes.pes_analysis`).

    Parameters
    ----------
    loop : ServoLoop
        Assembled with ``disturbances=``.
    track_pitch : float, optional
        In output units, for % of the track pitch (``1 / tpi`` for a plant in inches).
    output : {"pes", "off_track"}
    combine : {"rss", "linear"}
        As :func:`dvsc.analysis.pes.pes_analysis` (the file's ``[pes]``).

    Returns
    -------
    PesPanel

    Raises
    ------
    Nothing
        A failure is reported in ``note``.

    Examples
    --------
    >>> from dvsc.design.baseline import pid
    >>> from dvsc import pipeline as P
    >>> p = P.plant_from_modes([(1.0, 0.0, 0.0)], ts=1e-3)
    >>> pp = pes_panel(baseline_loop(p, pid(20.0, 0.0, 2.0, 1e-3, tau=2e-3), disturbances=(sensor_noise(1e-3),)))
    >>> pp.three_sigma > 0, pp.sigma_S, pp.freq_hz.size > 0
    (True, None, True)
    """
    empty = np.zeros(0)
    if not loop.disturbances:
        return PesPanel(None, empty, empty, empty, None, None, None, "no disturbance models")
    if not loop.stable:
        return PesPanel(None, empty, empty, empty, None, None, None,
                        f"closed loop UNSTABLE ({loop.unstable_reason}): no PES")
    nyq = 0.5 / loop.ts
    grid = np.linspace(0.0, nyq, SPECTRUM_POINTS + 1)[1:-1]
    try:
        pa = pes_analysis(loop, track_pitch=track_pitch, output=output, combine=combine, freq_hz=grid)
    except (DvscError, ValueError, np.linalg.LinAlgError) as exc:
        return PesPanel(None, empty, empty, empty, None, None, None, f"PES could not be computed: {_first_line(exc)}")
    return PesPanel(pa, np.asarray(pa.freq_hz), np.asarray(pa.psd), np.asarray(pa.cumulative_three_sigma),
                    float(pa.three_sigma), pa.three_sigma_percent, pa.sigma_S, None)
