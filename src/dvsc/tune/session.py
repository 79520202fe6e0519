"""A design file loaded for tuning, and the computation of one update (no Bokeh here).

:class:`TuneSession` holds what does not change while the sliders move:
the checked file, the sampled plant and its family, the frequency grid, the
step scenario, the disturbance models, a baseline controller, and caches of
the design steps keyed by the settings each depends on (the target filter
by the target weights; hyperplane and analysis by target, alpha and the
hyperplane; the observer by target and augmentation). So moving phi redoes
only the step and the PES; moving alpha or rho redoes hyperplane, loops,
step and PES; the target filter is redesigned only when its weights move.

Every update goes the way ``dvsc design`` goes: the settings become a
design-file document (:func:`dvsc.tune.settings.settings_document`), the
schema validates it (:func:`dvsc.project.parse_design`, so a bad setting
gets the file's own message), and the design steps run on the parsed
sections as ``dvsc design`` runs them: the target filter and the observer
through :mod:`dvsc.project.api`'s own builders, the hyperplanes and their
analysis through :mod:`dvsc.pipeline` with :mod:`dvsc.project.build`'s
arguments. A saved file therefore reproduces the tuned design exactly.

The servo sections of issue 10 (``[[disturbances]]``, ``[baseline]``,
``[[blocks]]``, ``[pes]``), as :func:`dvsc.project.check_file` built them,
feed the servo panels (:mod:`dvsc.tune.servo`); without them the noise of
the file's scenarios does.
"""

from __future__ import annotations

import dataclasses
import math
import threading
import time
from pathlib import Path
from typing import Any, Callable

import numpy as np

from .. import pipeline as P
from .._format import num, quantity
from ..design import solve_constraints
from ..errors import DesignFileError, DvscError, InputError
from ..models.disturbances import as_disturbances
from ..project import api as project_api
from ..project.api import check_file
from ..project.build import family_members, frequency_kwargs, hyperplane_kwargs, scenario_of
from ..project.build_servo import tuned_baseline
from ..project.schema import parse_design
from ..project.schema_dual import refusal
from ..project.schema_loop import DEFAULT_TOLERANCE_DB
from . import servo
from .settings import NOMINAL, TuneSettings, settings_document, snap, weight_matrix
from .memo import CACHE_SIZE, LruCache, first_line
from .savefile import save_design
from .view import LAYER_SIGMAS, SlowView, TuneView, limit_warning

__all__ = ["TuneSession", "tune_update", "tune_slow", "CACHE_SIZE", "FAR_RHO_FACTOR", "DEFAULT_STEP_SAMPLES"]

#: The recovery limit check designs at rho * FAR_RHO_FACTOR (four decades more).
FAR_RHO_FACTOR = 1e4
#: Samples of the step when the file has no step scenario.
DEFAULT_STEP_SAMPLES = 500


def _db(x: np.ndarray) -> np.ndarray:
    with np.errstate(divide="ignore", invalid="ignore"):
        out = 20.0 * np.log10(np.abs(np.asarray(x, float)))
    out[~np.isfinite(out)] = np.nan
    return out


class TuneSession:
    """A design file loaded for tuning (module docstring).

    Parameters
    ----------
    check : CheckResult
        :func:`dvsc.project.check_file` of the file.
    baseline : BaselineController or discrete system, optional
        A baseline controller shown beside the DVSC design (sensitivity, margins, PES).
    disturbances : sequence of disturbance models, optional
        For the PES panel (default: from the file's scenarios, :func:`dvsc.tune.servo.scenario_disturbances`).

    Attributes
    ----------
    path : str
    spec : DesignSpec
    plant : SampledPlant
    omega : ndarray
    members : dict
        Member name -> :class:`dvsc.pipeline.FamilyMember`.
    step : dvsc.pipeline.Scenario
    disturbances : tuple
    pes_source : str or None
    baseline : object or None
    tolerance_db : float

    Examples
    --------
    >>> s = TuneSession.load("examples/chapter5.toml")
    >>> s.plant.n, len(s.members), s.step.name
    (4, 9, 'one-track step')
    """

    def __init__(self, check: Any, *, baseline: Any = None, disturbances: Any = None) -> None:
        spec = check.spec
        if getattr(check, "kind", None) == "dual-stage":  # two actuators: dvsc.tune.dual_session
            raise refusal(spec.path, "TuneSession (use dvsc.tune.DualTuneSession)")
        self.check = check
        self.path = spec.path
        self.spec = spec
        self.plant = check.plant
        self.omega = P.frequency_grid(self.plant.ts, **frequency_kwargs(spec.frequency))
        self.dt = float(check.parameters.dt)
        self.switching = spec.dvsc.switching
        self.members = {m.name: m for m in family_members(spec)} if spec.family is not None else {}
        steps = [s for s in spec.scenarios if s.kind == "step"]
        if steps:
            self.step = scenario_of(steps[0])
        else:
            self.step = P.Scenario("one-unit step (tuner)", "step", DEFAULT_STEP_SAMPLES * self.plant.ts, amplitude=1.0)
        self.notes: list[str] = []
        setup = getattr(check, "servo", None)  # the servo sections of issue 10 ([[disturbances]], [baseline], ...)
        self.setup = setup
        if disturbances is not None:
            self.disturbances, self.pes_source = as_disturbances(disturbances), "given"
        elif setup is not None and setup.disturbances:
            self.disturbances, self.pes_source = tuple(setup.disturbances), "[[disturbances]]"
        else:
            self.disturbances, self.pes_source, notes = servo.scenario_disturbances(spec)
            self.notes += list(notes)
        if setup is not None and setup.samples:
            self.notes.append("sample-file disturbances (" + ", ".join(x.name for x in setup.samples) + ") are not "
                              "in the tuner's analytic PES (dvsc design includes them)")
        self.input_blocks = tuple(setup.input_blocks) if setup is not None else ()
        self.output_blocks = tuple(setup.output_blocks) if setup is not None else ()
        if self.input_blocks or self.output_blocks:
            self.notes.append("the step is simulated without the fixed [[blocks]]; the implemented loop's |S|, "
                              "margins and PES include them")
        self.pes_options: dict[str, Any] = {"track_pitch": (setup.track_pitch if setup is not None else None) or (
            1.0 / self.plant.tpi if self.plant.tpi else None)}
        if setup is not None:
            self.pes_options.update(output=setup.output, combine=setup.combine)
        if baseline is None and setup is not None:
            baseline = setup.baseline
            b = getattr(spec, "baseline", None)
            if baseline is None and b is not None and getattr(b, "tuned", False):
                baseline = tuned_baseline(spec, self.plant, self.plant.ts)
        self.baseline = baseline
        h = spec.hyperplane
        self.tolerance_db = float(h.auto.tolerance_db) if h.method == "qltr" else DEFAULT_TOLERANCE_DB
        self.lock = threading.RLock()
        self._targets, self._designs, self._observers, self._baselines = LruCache(), LruCache(), LruCache(), LruCache()
        self._kalman0: Any = None
        self._initial: TuneSettings | None = None

    @classmethod
    def load(cls, path: str | Path, **kw: Any) -> "TuneSession":
        """Check the file like ``dvsc check`` and load it.

        Parameters
        ----------
        path : str or Path
        **kw
            ``baseline``, ``disturbances``.

        Returns
        -------
        TuneSession

        Raises
        ------
        DesignFileError
            Every problem of the file, as ``dvsc check`` prints them.
        """
        return cls(check_file(path), **kw)

    # ------------------------------------------------------------------
    # what the sliders mean
    # ------------------------------------------------------------------
    def _with(self, spec: Any) -> Any:
        return dataclasses.replace(self.check, spec=spec)

    def _target_of(self, spec: Any) -> Any:
        # the target filter exactly as `dvsc design` makes it (dvsc.project.api), cached by the [target] section
        key = repr(spec.target)
        return key, self._targets.get(key, lambda: project_api._target(self._with(spec), self.omega))

    def kalman0(self) -> tuple:
        """``(G, Q, R)`` in design-file form that ``target = "kalman"``, ``q_scale = 1`` means.

        The file's own weights for a Kalman target; for a crossover or disturbance target the weights
        its design found (so that switching to "kalman" keeps the same filter until Q is moved).
        """
        if self._kalman0 is None:
            t = self.spec.source.get("target", {})
            if t.get("method") == "kalman":
                self._kalman0 = (t.get("G", "input"), t["Q"], float(t.get("R", 1.0)))
            else:
                d = self._target_of(self.spec)[1]
                G = "input" if np.array_equal(d.G, self.plant.B) else [[float(x) for x in r] for r in d.G]
                self._kalman0 = (G, weight_matrix(d.Q), float(d.R))
        return self._kalman0

    def qd0(self) -> Any:
        """The LQR weight that ``rho = 1`` means with ``hyperplane = "lqr"`` (the file's Qd, else C'C)."""
        h = self.spec.source.get("hyperplane", {})
        if h.get("method") == "lqr":
            return h["Qd"]
        C = self.plant.C
        return weight_matrix(C.T @ C)

    def initial_settings(self) -> TuneSettings:
        """The file's own design as settings (designs the target, or searches rho, when the file asks for it).

        Returns
        -------
        TuneSettings

        Raises
        ------
        DvscError
            The file's target or auto-rho search fails.
        """
        if self._initial is not None:
            return self._initial
        spec, prm = self.spec, self.check.parameters
        t, h, o = spec.target, spec.hyperplane, spec.observer
        with self.lock:
            _, target = self._target_of(spec)
            crossover = float(t.crossover) if t.method == "crossover" else (
                snap(target.crossover) if target.crossover is not None else None)
            poles: tuple = ()
            if h.method == "qltr":
                if h.rho == "auto":
                    a = h.auto
                    res = P.auto_rho(self.plant, target, prm.alpha, omega=self.omega, tolerance_db=a.tolerance_db,
                                     rho_min=a.rho_min, rho_max=a.rho_max, refine=a.refine,
                                     diagnostics=self.check.diagnostics, lqr_method=h.lqr_method)
                    if res.rho is None:
                        raise InputError(f"{spec.path}: hyperplane.rho = \"auto\": {res.message}")
                    rho = float(res.rho)  # exact: the search's result sits on the tolerance
                else:
                    rho = float(h.rho[0])
            else:
                rho = 1.0
            if h.method == "placement":
                poles = tuple(complex(p) for p in h.poles)
            self._initial = TuneSettings(alpha=float(prm.alpha), rho=rho, phi=float(prm.phi), target=t.method,
                                         q_scale=float(getattr(t, "q_scale", 1.0)), crossover=crossover,
                                         hyperplane=h.method, poles=poles, augmentation=o.augmentation,
                                         feedforward=bool(o.feedforward))
        return self._initial

    def document(self, s: TuneSettings) -> dict:
        """The design-file document of settings ``s`` (parsed-TOML form; :func:`settings_document`).

        Parameters
        ----------
        s : TuneSettings

        Returns
        -------
        dict

        Raises
        ------
        InputError
            Settings that no design file can express.
        """
        k0 = self.kalman0() if s.target == "kalman" else None
        return settings_document(self.spec.source, s, dt=self.dt, kalman0=k0, qd0=self.qd0())

    def member_plant(self, name: str) -> Any:
        """The sampled plant of family member ``name`` (:data:`NOMINAL`: the file's plant)."""
        if name == NOMINAL:
            return self.plant
        if name not in self.members:
            raise InputError(f"unknown family member {name!r}; members are: {', '.join(self.members) or 'none'}")
        return self.members[name].plant

    def default_poles(self, view: TuneView) -> tuple:
        """Placement poles that start from the design shown: ``eig(A - B F)`` without the pole at alpha."""
        if view.analysis is None:
            return ()
        ps = list(np.asarray(view.analysis.closed_loop_poles, complex))
        if ps:
            ps.pop(int(np.argmin([abs(p - view.settings.alpha) for p in ps])))
        return tuple(complex(round(p.real, 9), round(p.imag, 9)) for p in sorted(ps, key=lambda z: (z.real, z.imag)))

    # ------------------------------------------------------------------
    # one update
    # ------------------------------------------------------------------
    def warm_up(self) -> float:
        """Compile the simulation kernel and fill the caches with the file's design; seconds taken."""
        t0 = time.perf_counter()
        self.update(self.initial_settings())
        return time.perf_counter() - t0

    def _parsed(self, s: TuneSettings) -> tuple[dict, Any]:
        doc = self.document(s)
        return doc, parse_design(doc, self.path)

    def _design(self, spec: Any, tkey: str, target: Any, alpha: float, tm: dict | None = None) -> tuple[Any, Any]:
        h = spec.hyperplane
        rhos = list(h.rho) if h.method == "qltr" else None
        key = (tkey, alpha, repr(hyperplane_kwargs(h, rhos)))
        tm = {} if tm is None else tm

        def make() -> tuple[Any, Any]:
            t0 = time.perf_counter()
            (d,) = P.design_hyperplanes(self.plant, target.H, alpha, **hyperplane_kwargs(h, rhos))
            t1 = time.perf_counter()
            a = P.analyse_hyperplane(self.plant, target, d, alpha, self.omega, rho=rhos[0] if rhos else None)
            tm["hyperplane"], tm["analysis"] = t1 - t0, time.perf_counter() - t1
            return d, a

        return self._designs.get(key, make)

    def _observer(self, spec: Any, tkey: str, target: Any) -> Any:
        # the observer exactly as `dvsc design` makes it (dvsc.project.api: augmented gains, stability check)
        key = (tkey, repr(spec.observer))
        return self._observers.get(key, lambda: project_api._observer(self._with(spec), target))

    def _baseline_panels(self, member: Any) -> tuple:
        # the baseline does not move with the sliders: one loop per member plant
        bl = servo.baseline_loop(member, self.baseline, disturbances=self.disturbances)
        return servo.loop_panel(bl, self.omega), servo.pes_panel(bl, **self.pes_options) if self.disturbances else None

    def update(self, s: TuneSettings) -> TuneView:
        """Compute everything the fast plots and the readout show for settings ``s`` (:func:`tune_update`)."""
        with self.lock:
            return self._update(s)

    def _update(self, s: TuneSettings) -> TuneView:
        tm: dict[str, float] = {}
        clock = [time.perf_counter()]

        def lap(name: str) -> None:
            now = time.perf_counter()
            tm[name] = tm.get(name, 0.0) + now - clock[0]
            clock[0] = now

        try:
            doc, spec = self._parsed(s)
            params = solve_constraints(**spec.dvsc.given)
            lap("schema")
            tkey, target = self._target_of(spec)
            lap("target")
            design, a = self._design(spec, tkey, target, float(params.alpha), tm)
            clock[0] = time.perf_counter()
        except (DvscError, ValueError, np.linalg.LinAlgError) as exc:
            return TuneView(s, None, first_line(exc), timings=tm, member=s.member, notes=tuple(self.notes))
        try:
            observer = self._observer(spec, tkey, target)
            member = self.member_plant(s.member)
        except (DvscError, ValueError, np.linalg.LinAlgError) as exc:
            return TuneView(s, None, f"observer (augmentation {spec.observer.augmentation!r}): {first_line(exc)}",
                            timings=tm, member=s.member, notes=tuple(self.notes))
        lap("observer")
        warnings: list[str] = []
        notes: list[str] = list(self.notes)
        rec = a.recovery
        ts = rec.target.sigma_loop[:, 0]
        rel = np.asarray(rec.sigma_E[:, 0], float) / np.where(ts > 0, ts, np.nan)
        view: dict[str, Any] = dict(
            omega=self.omega, target_db=_db(ts), recovered_db=_db(rec.compensator.sigma_loop[:, 0]),
            relative_error_db=_db(rel))
        if not a.closed_loop_stable or a.margins is None or a.margins.unstable_reason is not None:
            why = a.margin_note or (a.margins.unstable_reason if a.margins is not None else None) or \
                "a closed-loop pole on or outside the unit circle"
            warnings.append(f"closed loop UNSTABLE inside the boundary layer ({why}): its margins are not shown")
        ff = bool(spec.observer.feedforward)
        same = s.member == NOMINAL and spec.observer.augmentation == "none" and not (
            self.input_blocks or self.output_blocks)
        try:
            loop = servo.dvsc_loop(member, self.plant, observer, design.G, params, feedforward=ff,
                                   switching=self.switching, disturbances=self.disturbances,
                                   input_blocks=self.input_blocks, output_blocks=self.output_blocks)
            lp = servo.loop_panel(loop, self.omega, margins=not same)
            view["sensitivity_db"] = lp.S_db
            view["implemented_margins"] = a.margins if same else lp.margins
            if lp.note:
                notes.append(f"implemented loop: {lp.note}")
            if not same and not lp.stable:
                warnings.append(f"the implemented loop ({s.member}, observer {spec.observer.augmentation}) is "
                                f"UNSTABLE ({lp.unstable_reason}): its margins are not shown")
        except (DvscError, ValueError, np.linalg.LinAlgError) as exc:
            loop = None
            notes.append(f"implemented loop not available: {first_line(exc)}")
        lap("implemented loop")
        if self.baseline is not None:
            try:
                bp, bpes = self._baselines.get(s.member, lambda: self._baseline_panels(member))
                view["baseline_sensitivity_db"] = bp.S_db
                view["baseline_margins"] = bp.margins
                view["baseline_pes"] = bpes
            except (DvscError, ValueError, np.linalg.LinAlgError) as exc:
                notes.append(f"baseline not available: {first_line(exc)}")
        lap("baseline")
        try:
            run = P.run_scenario(self.step, self.plant, observer, design.G, params, sim_plant=member,
                                 switching=self.switching, feedforward=ff)
            r, scale = run.result, run.scale
            view.update(t=np.asarray(r.t), position=np.asarray(r.y) * scale, reference=np.asarray(r.r) * scale,
                        u=np.asarray(r.u), s_over_phi=np.asarray(r.s_hat) / params.phi, step_metrics=dict(run.metrics))
            if not math.isfinite(run.metrics.get("settling_time") or math.inf):
                notes.append(f"the step '{self.step.name}' did not settle within its "
                             f"{quantity(self.step.duration, 's')}")
        except (DvscError, ValueError, np.linalg.LinAlgError) as exc:
            notes.append(f"step not simulated: {first_line(exc)}")
        lap("step")
        if loop is not None and self.disturbances:
            pp = servo.pes_panel(loop, **self.pes_options)
            view["pes"] = pp
            if pp.sigma_S is not None and pp.sigma_S > 0:
                if params.phi < pp.sigma_S:
                    warnings.append(f"the boundary layer phi = {num(params.phi)} is thinner than the noise itself "
                                    f"(sigma_S = {num(pp.sigma_S)} under the disturbances of '{self.pes_source}'): S "
                                    "is outside the layer most of the time and the linear analysis does not describe "
                                    "the loop; widen phi")
                elif params.phi < LAYER_SIGMAS * pp.sigma_S:
                    warnings.append(f"the boundary layer phi = {num(params.phi)} is thinner than {LAYER_SIGMAS:g} "
                                    f"sigma_S = {num(LAYER_SIGMAS * pp.sigma_S)} under the disturbances of "
                                    f"'{self.pes_source}': S leaves the layer now and then, and the linear analysis "
                                    "only approximates the loop")
        lap("pes")
        p = self.plant
        return TuneView(s, doc, None, params, a, target, tolerance_db=self.tolerance_db,
                        implemented_is_design=same, step_name=self.step.name, pes_source=self.pes_source,
                        member=s.member, unit=p.unit or "", input_unit=p.input_unit or "", warnings=tuple(warnings),
                        notes=tuple(notes), timings=tm, **view)

    # ------------------------------------------------------------------
    # the slow part
    # ------------------------------------------------------------------
    def slow(self, s: TuneSettings, stale: Callable[[], bool] | None = None) -> SlowView | None:
        """The family table and the recovery limit (:func:`tune_slow`).

        ``stale()`` true (the page's settings moved on) before or between the two parts: None, the work skipped.
        """
        with self.lock:
            return self._slow(s, stale or (lambda: False))

    def _slow(self, s: TuneSettings, stale: Callable[[], bool]) -> SlowView | None:
        t0 = time.perf_counter()
        if stale():
            return None
        try:
            doc, spec = self._parsed(s)
            params = solve_constraints(**spec.dvsc.given)
            tkey, target = self._target_of(spec)
            design, a = self._design(spec, tkey, target, float(params.alpha))
            observer = self._observer(spec, tkey, target)
        except (DvscError, ValueError, np.linalg.LinAlgError) as exc:
            return SlowView(s, notes=(f"no design: {first_line(exc)}",), seconds=time.perf_counter() - t0)
        warnings, notes = [], []
        fam = rows = None
        if self.members:
            fam = P.evaluate_family(self.plant, list(self.members.values()), a.F, a.G, params, observer,
                                    omega=self.omega, scenarios=[self.step],
                                    feedforward=bool(spec.observer.feedforward),
                                    switching=self.switching)
            rows = SlowView.member_rows(fam, self.step.duration)
            if not fam.all_stable:
                bad = [m.name for m in fam.members if not m.stable]
                warnings.append(f"UNSTABLE on {len(bad)} of {len(fam.members)} family members ({'; '.join(bad[:3])}"
                                f"{'; ...' if len(bad) > 3 else ''})")
        far_rho = far_err = None
        if stale():
            return None
        if s.hyperplane == "qltr" and a.recovery_error_db is not None:
            far_rho = snap(s.rho * FAR_RHO_FACTOR)
            far_s = s.replace(rho=far_rho)
            try:
                _, fspec = self._parsed(far_s)
                _, fa = self._design(fspec, tkey, target, float(params.alpha))
                far_err = fa.recovery_error_db
            except (DvscError, ValueError, np.linalg.LinAlgError) as exc:
                notes.append(f"recovery at rho = {num(far_rho)} not computed: {first_line(exc)}")
            if far_err is not None:
                warnings += limit_warning(a.recovery_error_db, far_rho, far_err, self.tolerance_db,
                                          self.check.diagnostics.zero_info)
        return SlowView(s, fam, rows or (), far_rho, far_err, tuple(warnings), tuple(notes), time.perf_counter() - t0)

    # ------------------------------------------------------------------
    # save
    # ------------------------------------------------------------------
    def save(self, s: TuneSettings, path: str | Path, *, overwrite: bool = False) -> Path:
        """Write settings ``s`` as a design file that ``dvsc design`` reproduces exactly (:func:`save_design`)."""
        return save_design(self, s, path, overwrite=overwrite)

    def default_save_path(self) -> Path:
        """``<stem>-tuned.toml`` next to the original file."""
        p = Path(self.path).resolve()
        return p.with_name(f"{p.stem}-tuned.toml")


def tune_update(session: TuneSession, settings: TuneSettings) -> TuneView:
    """One update of the tuner's fast part: every plot and the readout for ``settings``.

    Parameters
    ----------
    session : TuneSession
    settings : TuneSettings

    Returns
    -------
    TuneView
        With ``error`` set (and no arrays) when the setting has no design; the reason in the file's terms.

    Raises
    ------
    Nothing
        Design failures are part of the view.

    Examples
    --------
    >>> s = TuneSession.load("examples/chapter5.toml")
    >>> v = tune_update(s, s.initial_settings())
    >>> dict(v.readout())["recovered crossover"], dict(v.readout())["gain margin"]
    ('1.12e3 rad/s', '23.4 dB at 1.75e4 rad/s')
    >>> tune_update(s, s.initial_settings().replace(alpha=0.0)).error
    'dvsc.alpha = 0.0: expected the real sliding eigenvalue alpha = 1 - K/phi, inside (-1, 1) and not 0 (eq. 2.47)'
    """
    return session.update(settings)


def tune_slow(session: TuneSession, settings: TuneSettings) -> SlowView:
    """The tuner's slow part: the family table and the recovery error at a 1e4 times larger rho.

    Parameters
    ----------
    session : TuneSession
    settings : TuneSettings

    Returns
    -------
    SlowView

    Raises
    ------
    Nothing
        Failures are notes of the view.

    Examples
    --------
    >>> import pathlib, tempfile
    >>> from dvsc.project import write_template
    >>> s = TuneSession.load(write_template(pathlib.Path(tempfile.mkdtemp()) / "t.toml", plant="tf"))
    >>> sv = tune_slow(s, s.initial_settings())  # no [family]: no rows; the recovery at 1e4 times rho
    >>> len(sv.rows), sv.far_rho, round(sv.far_error_db, 1), sv.warnings  # within the -20 dB tolerance: no warning
    (0, 100000000.0, -33.2, ())
    """
    return session.slow(settings)
