"""A two-actuator (dual-stage) design file loaded for tuning, and one update's computation (no Bokeh here).

:class:`DualTuneSession` holds what does not change while the sliders move:
the checked file, the nominal plant with the DVSC's controller blocks (the
mode notches and the PZT integrator of ``[dvsc]``), the family, the
disturbances, the response grid, and the decoupled baseline that ``dvsc
design`` chose for the file (from a ``design.json`` of it, or the searches
run once). It starts from the DVSC ``dvsc design`` chose.

One update designs the multi-input DVSC for the settings exactly as ``dvsc
design`` designs a grid point (:func:`dvsc.pipeline.dual.dual_target` on the
blocked plant, :func:`dvsc.pipeline.dual.design_dual_dvsc` with the file's
weights and switching law; the target filter is cached by its two weights, the
design by all of its parameters), analyses it on the member shown
(:func:`dvsc.analysis.mimo.mimo_analysis`: PES, margins of each loop with the
other closed, PZT stroke use), computes the responses of the drawings and a
short stroke-limited run (:func:`dvsc.pipeline.dual_sim.simulate_dual`), with
the baseline beside it. The slow part scores both on every family member as
``dvsc design`` does (:func:`dvsc.pipeline.dual_family.evaluate_dual_family`).
:meth:`DualTuneSession.save` writes the setting as a design file whose one
grid point ``dvsc design`` reproduces (:mod:`dvsc.tune.dual_settings`).
"""

from __future__ import annotations

import threading
import time
from pathlib import Path
from typing import Any, Callable

import numpy as np

from .._format import num
from ..analysis.mimo import dual_loop, dual_responses, mimo_analysis
from ..errors import DvscError, InputError
from ..pipeline.dual import design_dual_dvsc, dual_blocks, dual_target
from ..pipeline.dual_design import CONTROLLERS, RESPONSE_DECADES, RESPONSE_POINTS, redesign_baseline
from ..pipeline.dual_family import evaluate_dual_family
from ..pipeline.dual_search import feasibility
from ..pipeline.dual_sim import simulate_dual
from ..project.api_dual import check_dual_doc, dual_choice
from ..project.build_dual import members_of, settings_of
from ..project.schema import read_design_bytes
from ..project.schema_dual import parse_dual_design
from .dual_panels import DualSlowView, DualView
from .memo import CACHE_SIZE, LruCache, first_line
from .dual_settings import NOMINAL, DualTuneSettings, dual_settings_document
from .savefile import write_design

__all__ = ["DualTuneSession", "TUNE_SIM_STEPS", "CACHE_SIZE"]

#: Scored steps of the tuner's stroke-limited run (at most the file's [pes] simulate_steps): 0.1 s at 25 us on
#: the 22-state example (measured), short enough to follow a slider; `dvsc design` runs the file's own length.
TUNE_SIM_STEPS = 4096


class DualTuneSession:
    """A two-actuator design file loaded for tuning (module docstring).

    Parameters
    ----------
    check : DualCheckResult
        :func:`dvsc.project.api_dual.check_dual_doc` of the file.
    key : str
        Its design-cache key (the file's hash; for ``design``).
    choice : dict, optional
        The design's choice (:func:`dvsc.pipeline.dual_design.choice_of`); default: from ``design`` or the
        searches of ``dvsc design`` (:func:`dvsc.project.api_dual.dual_choice`).
    design : str or Path, optional
        A ``design.json`` that ``dvsc design`` wrote for this file (its choice is reused).
    progress : callable, optional
        Called with a short text while the searches run.

    Attributes
    ----------
    path : str
    spec : DualDesignSpec
    plant : DualStagePlant
        The bare nominal plant.
    design_plant : DualStagePlant
        With the DVSC's controller blocks.
    settings0 : DualSettings
        The file's ``[dvsc]`` / ``[baseline]`` (weights, switching, floors, stroke fraction).
    choice, choice_source : dict, str
    baseline : DualBaseline
    members : dict
        Member name -> bare plant.
    freq_hz : ndarray
        The grid of the drawings (as ``dvsc design``'s).

    Raises
    ------
    DesignFileError
        ``design`` is not a design of this file.
    DesignError
        The searches find no admissible point.

    Examples
    --------
    >>> s = DualTuneSession.load("examples/dual_stage.toml", choice=EXAMPLE_CHOICE)
    >>> s.plant.n, len(s.members), s.initial_settings().crossover_hz
    (22, 9, 2500.0)
    """

    def __init__(self, check: Any, key: str, *, choice: dict | None = None, design: str | Path | None = None,
                 progress: Callable[[str], None] | None = None) -> None:
        self.check, self.key = check, key
        self.spec = check.spec
        self.path = self.spec.path
        self.plant = check.plant
        self.setup = check.setup
        self.settings0 = settings_of(self.spec)
        if choice is None:
            choice, self.choice_source = dual_choice(check, key, design=design, progress=progress)
        else:
            self.choice_source = "given"
        self.choice = choice
        st = self.settings0
        self.blocks = dual_blocks(self.plant, notch_depth_db=st.notch_depth_db, integrator_hz=st.integrator_hz)
        self.design_plant = self.plant.with_input_blocks(*self.blocks) if any(self.blocks) else self.plant
        self.baseline = redesign_baseline(self.plant, st, choice)
        self.members = dict(members_of(self.spec, self.plant)) if self.spec.family is not None else {}
        nyq = 0.5 / self.plant.ts
        self.freq_hz = np.geomspace(nyq * RESPONSE_DECADES, nyq * (1 - 1e-6), RESPONSE_POINTS)
        self.sim_steps = min(int(self.setup.simulate_steps), TUNE_SIM_STEPS)
        self.lock = threading.RLock()
        self._targets, self._designs, self._analyses, self._baselines = LruCache(), LruCache(), LruCache(), LruCache()
        self._family_baseline: Any = None

    @classmethod
    def load(cls, path: str | Path, **kw: Any) -> "DualTuneSession":
        """Check the file like ``dvsc check`` and load it (``choice``, ``design``, ``progress`` as the class)."""
        chk, key = check_dual_doc(*read_design_bytes(path))
        return cls(chk, key, **kw)

    # ------------------------------------------------------------------
    def initial_settings(self) -> DualTuneSettings:
        """The DVSC that ``dvsc design`` chose, as settings."""
        return DualTuneSettings.of_choice(self.choice, self.settings0.layer_sigmas)

    def document(self, s: DualTuneSettings) -> dict:
        """The design-file document of settings ``s`` (:func:`dual_settings_document`, the baseline shown)."""
        return dual_settings_document(self.spec.source, s, self.choice["baseline"])

    def member_plant(self, name: str) -> Any:
        """The bare plant of family member ``name`` (:data:`NOMINAL`: the file's plant)."""
        if name == NOMINAL:
            return self.plant
        if name not in self.members:
            raise InputError(f"unknown family member {name!r}; members are: {', '.join(self.members) or 'none'}")
        return self.members[name]

    def _blocked(self, plant: Any) -> Any:
        return plant.with_input_blocks(*self.blocks) if any(self.blocks) else plant

    def _target(self, s: DualTuneSettings) -> Any:
        key = (s.crossover_hz, s.pzt_noise)
        return self._targets.get(key, lambda: dual_target(self.design_plant, crossover_hz=s.crossover_hz,
                                                          pzt_noise=s.pzt_noise, weights=self.settings0.weights))

    def design(self, s: DualTuneSettings) -> Any:
        """The multi-input DVSC of ``s`` (as ``dvsc design`` designs a grid point; with the nominal PES spectrum).

        Raises
        ------
        DvscError, ValueError, LinAlgError
            The design steps refuse the setting (the update shows the reason).
        """
        st = self.settings0
        key = (s.crossover_hz, s.pzt_noise, s.pzt_weight, s.rho, s.alpha_vcm, s.alpha_pzt, s.layer_sigmas, s.observer)

        def make() -> Any:
            tg = self._target(s)
            return design_dual_dvsc(self.design_plant, tg, setup=self.setup, alphas=(s.alpha_vcm, s.alpha_pzt),
                                    rho=s.rho, pzt_weight=s.pzt_weight, weights=st.weights,
                                    layer_sigmas=s.layer_sigmas, switching=st.switching, spectrum=True,
                                    name=CONTROLLERS[0], observer=s.observer)

        return self._designs.get(key, make)

    def _analysis(self, plant: Any, ctrl: Any, name: str, member: str, spectrum: bool = True) -> tuple:
        loop = dual_loop(plant, ctrl, disturbances=self.setup.disturbances)
        a = mimo_analysis(loop, name=name, member=member, track_pitch=self.setup.track_pitch,
                          output=self.setup.output, combine=self.setup.combine, spectrum=spectrum)
        return a, dual_responses(loop, self.freq_hz)

    def _simulate(self, plant: Any, ctrl: Any, name: str, a: Any) -> Any:
        if self.sim_steps <= 0 or not a.stable:
            return None
        return simulate_dual(plant, ctrl, self.setup, n_steps=self.sim_steps,
                             transient_steps=self.setup.transient_steps, name=name)

    def _baseline_parts(self, member: str) -> tuple:
        def make() -> tuple:
            pl = self.member_plant(member)
            a, r = self._analysis(pl, self.baseline, CONTROLLERS[1], member)
            return a, r, self._simulate(pl, self.baseline, CONTROLLERS[1], a)

        return self._baselines.get(member, make)

    # ------------------------------------------------------------------
    def update(self, s: DualTuneSettings) -> DualView:
        """Everything the fast plots and the readout show for settings ``s`` (module docstring).

        Returns
        -------
        DualView
            With ``error`` set when the setting has no design (the reason in the file's terms).
        """
        with self.lock:
            return self._update(s)

    def _update(self, s: DualTuneSettings) -> DualView:
        tm: dict[str, float] = {}
        t0 = time.perf_counter()
        try:
            parse_dual_design(self.document(s), self.path)  # a setting no design file can hold: the file's message
            d = self.design(s)
            pl = self.member_plant(s.member)
        except (DvscError, ValueError, np.linalg.LinAlgError) as exc:
            return DualView(s, error=first_line(exc), timings={"design": time.perf_counter() - t0})
        tm["design"] = time.perf_counter() - t0
        t0 = time.perf_counter()
        warnings: list[str] = []
        notes: list[str] = []
        bp = self._blocked(pl)
        if s.member == NOMINAL:
            a = d.analysis
            r = dual_responses(dual_loop(bp, d.controller, disturbances=self.setup.disturbances), self.freq_hz)
        else:
            akey = (s.crossover_hz, s.pzt_noise, s.pzt_weight, s.rho, s.alpha_vcm, s.alpha_pzt, s.layer_sigmas,
                    s.observer, s.member)
            a, r = self._analyses.get(akey, lambda: self._analysis(bp, d.controller, CONTROLLERS[0], s.member))
        tm["analysis"] = time.perf_counter() - t0
        t0 = time.perf_counter()
        ba, br, bsim = self._baseline_parts(s.member)
        tm["baseline"] = time.perf_counter() - t0
        t0 = time.perf_counter()
        sim = None
        try:
            sim = self._simulate(bp, d.controller, CONTROLLERS[0], a)
        except (DvscError, ValueError, np.linalg.LinAlgError) as exc:
            notes.append(f"stroke-limited run not simulated: {first_line(exc)}")
        tm["simulation"] = time.perf_counter() - t0
        st = self.settings0
        why = feasibility(a, st.floors, st.stroke_fraction)
        if not a.stable:
            warnings.append(f"closed loop UNSTABLE on {s.member} ({a.unstable_reason}): no PES, margins or run")
        elif why is not None:
            warnings.append(f"below the file's floors: {why}")
        if sim is not None and sim.fraction_at_limit > 0:
            warnings.append(f"the PZT is at its stroke limit {num(100 * sim.fraction_at_limit)} % of the run")
        if sim is None and a.stable and self.sim_steps <= 0:
            notes.append("[pes] simulate_steps = 0: no stroke-limited run")
        return DualView(s, None, d, a, r, ba, br, sim, bsim, feasible=why is None, warnings=tuple(warnings),
                        notes=tuple(notes), timings=tm, stroke=self.plant.stroke, unit=self.plant.output_unit or "",
                        floors=st.floors, stroke_fraction=st.stroke_fraction)

    # ------------------------------------------------------------------
    def slow(self, s: DualTuneSettings, stale: Callable[[], bool] | None = None) -> DualSlowView | None:
        """Both controllers on every family member, as ``dvsc design`` scores them (None: skipped, stale)."""
        with self.lock:
            return self._slow(s, stale or (lambda: False))

    def _slow(self, s: DualTuneSettings, stale: Callable[[], bool]) -> DualSlowView | None:
        t0 = time.perf_counter()
        if not self.members:
            return DualSlowView(s, None, seconds=time.perf_counter() - t0)
        if stale():
            return None
        try:
            d = self.design(s)
        except (DvscError, ValueError, np.linalg.LinAlgError) as exc:
            return DualSlowView(s, None, notes=(f"no design: {first_line(exc)}",), seconds=time.perf_counter() - t0)
        mem = tuple(self.members.items())
        if self._family_baseline is None:
            self._family_baseline = evaluate_dual_family(mem, {CONTROLLERS[1]: self.baseline}, self.setup)
        if stale():
            return None
        fd = evaluate_dual_family(tuple((n, self._blocked(p)) for n, p in mem), {CONTROLLERS[0]: d.controller},
                                  self.setup)
        fam = evaluate_dual_family(mem, {}, self.setup, rows={CONTROLLERS[0]: fd.rows[CONTROLLERS[0]],
                                                              CONTROLLERS[1]: self._family_baseline.rows[CONTROLLERS[1]]})
        st = self.settings0
        bad = [r.member for r in fam.rows[CONTROLLERS[0]] if feasibility(r, st.floors, st.stroke_fraction)]
        warnings = ()
        if bad:
            warnings = (f"the DVSC misses the file's floors on {len(bad)} of {len(mem)} members ("
                        f"{'; '.join(bad[:3])}{'; ...' if len(bad) > 3 else ''})",)
        return DualSlowView(s, fam, warnings=warnings, seconds=time.perf_counter() - t0)

    # ------------------------------------------------------------------
    def save(self, s: DualTuneSettings, path: str | Path, *, overwrite: bool = False) -> Path:
        """Write settings ``s`` as a design file that ``dvsc design`` reproduces (one grid point, the baseline shown).

        Parameters
        ----------
        s : DualTuneSettings
        path : str or Path
            Relative paths: next to the original file.
        overwrite : bool

        Returns
        -------
        Path
            The file written (atomically).

        Raises
        ------
        InputError
            ``path`` exists and ``overwrite`` is False, is the original file, or is not a ``.toml`` path.
        DesignFileError
            The settings are not a valid design file.
        """
        b = self.choice["baseline"]
        text = (f"target crossover {num(s.crossover_hz)} Hz, PZT noise {num(s.pzt_noise)}, PZT weight "
                f"{num(s.pzt_weight)}, rho = {s.rho:g}, alphas {s.alpha_vcm:g} / {s.alpha_pzt:g}, layers "
                f"{s.layer_sigmas:g} sigma, observer {s.observer}; baseline crossovers {num(b['vcm_crossover_hz'])} / "
                f"{num(b['pzt_crossover_hz'])} Hz.")
        return write_design(self.path, path, self.document(s), text, parse_dual_design, overwrite=overwrite)

    def default_save_path(self) -> Path:
        """``<stem>-tuned.toml`` next to the original file."""
        p = Path(self.path).resolve()
        return p.with_name(f"{p.stem}-tuned.toml")


#: The choice of the docstring examples: grid values of examples/dual_stage.toml and the baseline's default
#: crossovers fs/45, fs/12 (no search, so that the examples stay fast).
EXAMPLE_CHOICE = {"dvsc": {"crossover_hz": 2500.0, "pzt_noise": 1.0, "rho": 1e6, "pzt_weight": 0.1,
                           "alphas": [-0.5, -0.6]},
                  "baseline": {"vcm_crossover_hz": 40000.0 / 45, "pzt_crossover_hz": 40000.0 / 12}}
