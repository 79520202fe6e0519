"""``dvsc design``'s servo part: DVSC as implemented beside the baseline, on the same plants and disturbances.

With any of ``[baseline]``, ``[[disturbances]]``, ``[[blocks]]`` in the file,
:func:`servo_design` builds the controllers that run - the chosen DVSC
design as implemented (:func:`dvsc.pipeline.servo.dvsc_controller`:
observer, augmentation, feedforward, the file's blocks) and the baseline
(tuned to ``crossover_hz`` on the nominal plant when asked) - and scores
both on the nominal plant and every ``[family]`` member with the same
metrics (:func:`dvsc.pipeline.servo.evaluate_family`): stability,
crossover, PM at the first crossover, GM, exact peak |S|, analytic and
simulated 3-sigma PES. The nominal loops also get their S / T / KS and the
PES spectrum with its cumulative 3-sigma (the figures of the report).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Any, Callable

import numpy as np

from .._format import num
from .._result import Result
from ..errors import DesignFileError, DvscError

__all__ = ["ServoDesign", "servo_design", "NOMINAL"]

#: The nominal plant's name in the tables.
NOMINAL = "nominal"


def _first_line(exc: BaseException) -> str:
    s = str(exc).strip()
    return s.splitlines()[0] if s else type(exc).__name__


@dataclass(frozen=True, repr=False)
class ServoDesign(Result):
    """The servo evaluation of a design file (module docstring).

    Attributes
    ----------
    setup : dvsc.pipeline.servo_parts.ServoSetup
    controllers : dict
        Name -> ImplementedController (``"DVSC"``) or BaselineController.
    family : dvsc.pipeline.servo.ServoFamily
        Every controller on the nominal plant (first row) and each family member.
    nominal : dict
        Name -> LoopEvaluation of the nominal loop with its PES spectrum.
    functions : dict
        Name -> dvsc.analysis.servo.LoopFunctions of the nominal loop.
    plant : dict
        The nominal discrete plant ``A, B, C, D, ts`` (what the loops close around).
    notes : tuple of str

    Examples
    --------
    >>> ServoDesign(None, {}, None, {}, {}, {}).names
    ()
    """

    setup: Any
    controllers: dict = field(metadata={"json": False})
    family: Any
    nominal: dict = field(metadata={"json": False})
    functions: dict = field(metadata={"json": False})
    plant: dict
    notes: tuple = ()

    @property
    def names(self) -> tuple:
        """The controllers' names, DVSC first."""
        return tuple(self.controllers)

    def table(self) -> list[dict]:
        """One row per controller: mean / worst 3-sigma PES over the members, nominal crossover, PM, GM, peak |S|."""
        out = []
        for c in self.names:
            nom = self.family.row(c, self.family.members[0])
            m, w = self.family.mean[c], self.family.worst[c]
            out.append({"controller": c, "stable": f"{self.family.n_stable[c]}/{len(self.family.members)}",
                        "mean_three_sigma": m.get("three_sigma"), "worst_three_sigma": w.get("three_sigma", {}),
                        "mean_percent": m.get("three_sigma_percent"), "worst_percent": w.get("three_sigma_percent", {}),
                        "mean_simulated": m.get("simulated_three_sigma"), "nominal": nom,
                        "worst_pm": w.get("phase_margin_deg", {}), "worst_gm": w.get("gain_margin_db", {}),
                        "worst_peak_s": w.get("peak_sensitivity_db", {})})
        return out

    def summary(self) -> str:
        """Lines: the nominal loops, then the family summary per controller."""
        unit = self.setup.unit
        lines = [self.nominal[c].headline(unit) for c in self.names]
        if len(self.family.members) > 1:
            lines += self.family.summary().splitlines()
        lines += [f"note: {n}" for n in self.notes]
        return "\n".join(lines)

    def to_dict(self) -> dict:
        from ..pipeline.servo import controller_export

        spectra, funcs = {}, {}
        for c, e in self.nominal.items():
            pa = e.pes
            if pa is not None and pa.freq_hz.size:
                spectra[c] = {"freq_hz": pa.freq_hz, "psd": pa.psd, "cumulative_three_sigma": pa.cumulative_three_sigma,
                              "psd_by_source": pa.psd_by_source, "rro_hz": pa.rro_hz, "rro_amplitude": pa.rro_amplitude}
        for c, f in self.functions.items():
            funcs[c] = {"freq_hz": f.omega / (2 * math.pi), "S_db": _db(f.S), "T_db": _db(f.T), "KS_db": _db(f.KS),
                        "L_db": _db(f.L), "L_phase_deg": np.degrees(np.angle(f.L))}
        loops = {}
        for c, k in self.controllers.items():
            from ..pipeline.servo import loop_of
            from ..pipeline.plant import discrete_plant

            p = self.plant
            lp = loop_of(discrete_plant(p["A"], p["B"], p["C"], p["D"], ts=p["ts"]), k, self.setup)
            ev = np.linalg.eigvals(lp.A)
            loops[c] = {"poles_real": ev.real, "poles_imag": ev.imag, "spectral_radius": lp.spectral_radius,
                        "stable": lp.stable}
        return {"setup": self.setup.to_dict(), "plant": self.plant, "nominal_loops": loops,
                "disturbance_models": [_model_export(d, self.plant["ts"]) for d in self.setup.disturbances],
                "controllers": {c: controller_export(k) for c, k in self.controllers.items()},
                "nominal": {c: e.to_dict() for c, e in self.nominal.items()},
                "family": self.family.to_dict(), "table": self.table(), "spectra": spectra, "loop_functions": funcs,
                "notes": list(self.notes),
                "conventions": ("loops close around the plant (A, B, C, D at ts, input delay state included); "
                                "DVSC: controllers.DVSC maps [y] (measured position, before its output blocks) to "
                                "[u, S(, d_hat)] (u: plant input after its input blocks), inside the boundary layer; "
                                "baseline: maps e = r - y_m to u; exogenous inputs of the loop r, d_in (added to u), "
                                "d_out (added to y), n (sensor); scored pes = y + d_out + n - r. Disturbance models: "
                                "discrete (A, B, C, D) driven by unit white noise at ts, harmonics sum a sin(2 pi f t "
                                "+ phase), PSD tables one-sided (units^2/Hz, linear between points, up to Nyquist)")}


def _db(x: Any) -> np.ndarray:
    return 20 * np.log10(np.maximum(np.abs(np.asarray(x)), np.finfo(float).tiny))


def _model_export(d: Any, ts: float) -> dict:
    out = {"name": d.name, "kind": d.kind, "where": d.where}
    if d.kind == "harmonic":
        out.update(frequencies_hz=d.frequencies_hz, amplitudes=d.amplitudes, phases_deg=d.phases_deg)
    elif d.kind == "psd":
        out.update(freq_hz=d.freq_hz, psd=d.psd)
    else:
        m = d.discrete(ts)
        out.update(A=m.A, B=m.B, C=m.C, D=m.D, ts=ts, driven_by="unit white noise at ts")
    return out


def _baseline(chk: Any) -> tuple[Any, list[str]]:
    spec, setup = chk.spec, chk.servo
    if spec.baseline is None:
        return None, []
    if setup.baseline is not None:
        return setup.baseline, []
    from .build_servo import tuned_baseline

    b = spec.baseline
    try:
        k = tuned_baseline(spec, chk.plant, chk.plant.ts)
    except (DvscError, ValueError, np.linalg.LinAlgError) as exc:
        raise DesignFileError(spec.path, [f"{spec.path}: baseline.crossover_hz = {b.crossover_hz!r}: the PID cannot "
                                          f"be tuned: {_first_line(exc)}"]) from exc
    p = k.parameters
    return k, [f"baseline {k.name} tuned on the nominal plant: crossover {num(b.crossover_hz)} Hz, phase margin "
               f"{num(b.phase_margin_deg)} deg there, lead {num(p['lead_deg'])} deg, integral corner "
               f"{num(p['integral_hz'])} Hz (kp = {num(p['kp'])}, ki = {num(p['ki'])}, kd = {num(p['kd'])})"]


def servo_design(chk: Any, analysis: Any, observer: Any, *, members: list, say: Callable[[str], None],
                 rules: Any = None) -> ServoDesign:
    """DVSC as implemented and the baseline on the nominal plant and ``members`` (module docstring).

    Parameters
    ----------
    chk : CheckResult
        With its servo setup (``chk.servo``).
    analysis : dvsc.pipeline.HyperplaneAnalysis
        The chosen design.
    observer : dvsc.pipeline.ObserverDesign
    members : list of dvsc.pipeline.FamilyMember
        The family (may be empty).
    say : callable
    rules : dvsc.pipeline.rules_design.RulesDesign, optional
        With ``[rules]``: its design is THE DVSC controller (``G``, parameters, observer with feedforward).

    Returns
    -------
    ServoDesign

    Raises
    ------
    DesignFileError
        The baseline cannot be tuned.
    """
    from ..analysis.servo import loop_functions
    from ..pipeline import servo as SV

    spec, plant, setup = chk.spec, chk.plant, chk.servo
    baseline, notes = _baseline(chk)
    if rules is not None:  # the construction dvsc simulate and dvsc export reuse (rules_cache)
        from .rules_cache import controller_of

        params = rules.parameters
        dvsc, _ = controller_of(chk, rules)
        notes.append("the DVSC design is the one of [rules] robust = true (reduced design model, automatic "
                     "notches), not of [dvsc] / [hyperplane] / [observer]" if hasattr(rules, "removed") else
                     "the DVSC design is the one of [rules] (issue 11), not of [dvsc] / [hyperplane] / [observer]")
    else:
        params = chk.parameters
        dvsc = SV.dvsc_controller(plant, analysis.G, params, observer, feedforward=spec.observer.feedforward,
                                  switching=spec.dvsc.switching, setup=setup, name="DVSC")
    if setup.disturbances:
        from .rules_run import layer_warnings

        notes += [f"DVSC boundary layer: {w}" for w in layer_warnings(SV.loop_of(plant, dvsc, setup), params.phi)]
    controllers: dict = {"DVSC": dvsc}
    if baseline is not None:
        bname = baseline.name if baseline.name != "DVSC" else "baseline"
        controllers[bname] = baseline
    names = [m.name for m in members]
    nominal = NOMINAL if NOMINAL not in names else "nominal (design model)"
    plants = [(nominal, plant)] + [(m.name, m.plant) for m in members]
    say(f"servo loops: {', '.join(controllers)} on {len(plants)} plant(s)")
    fam = SV.evaluate_family(plants, controllers, setup, simulate=setup.simulate_steps > 0, progress=say)
    nom, funcs = {}, {}
    for c, k in controllers.items():
        row = fam.row(c, nominal)
        if row.stable:
            e = SV.evaluate_loop(plant, k, setup, name=c, member=nominal, spectrum=True)
            import dataclasses

            e = dataclasses.replace(row, pes=e.pes)
        else:
            e = row
        nom[c] = e
        funcs[c] = loop_functions(SV.loop_of(plant, k, setup))
    for c, e in nom.items():
        if e.stable and e.fraction_outside:
            notes.append(f"{c}: |S| left the boundary layer in {100 * e.fraction_outside:.3g} % of the simulated "
                         "steps; the analytic PES describes the loop inside the layer")
    pd = {"A": plant.A, "B": plant.B, "C": plant.C, "D": plant.D, "ts": plant.ts, "state_names": list(plant.state_names)}
    return ServoDesign(setup, controllers, fam, nom, funcs, pd, tuple(notes))
