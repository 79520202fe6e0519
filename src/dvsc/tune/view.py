"""What one update of the tuner shows: :class:`TuneView` (fast part) and :class:`SlowView` (family, recovery limit).

Both are plain results (no Bokeh): the app copies their arrays into its
plots and their :meth:`~TuneView.readout` into its text, the benchmark and
the tests read them directly. Every number a person reads is formatted by
:mod:`dvsc._format`; margins of an unstable loop are never shown as margins
(the line says UNSTABLE and why, first).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from .._format import db, deg, num, percent, quantity, settling, yesno
from .._result import Result

__all__ = ["TuneView", "SlowView", "margin_text", "peak_text", "limit_warning", "LAYER_SIGMAS", "PLATEAU_DB"]

#: The boundary layer should hold the sliding variable's noise: phi below
#: LAYER_SIGMAS * sigma_S is "thinner than the noise" (issue 11.1's documented default, 4 sigma:
#: S then stays inside the layer ~99.99 % of the time for Gaussian noise).
LAYER_SIGMAS = 4.0
#: Recovery errors within this many dB over four decades of rho are a plateau: the limit is reached.
PLATEAU_DB = 0.5


def margin_text(m: Any) -> tuple[str, str]:
    """``(gain margin, phase margin)`` lines of a :class:`dvsc.analysis.margins.Margins`, or why there are none.

    Parameters
    ----------
    m : Margins or None

    Returns
    -------
    (str, str)

    Raises
    ------
    Nothing
        Pure formatting.

    Examples
    --------
    >>> import control
    >>> from dvsc.analysis.margins import margins
    >>> margin_text(margins(control.ss([[1.0]], [[1.0]], [[0.5]], [[0.0]], 0.1)))
    ('12.0 dB at 31.4 rad/s', '75.5 deg at 5.05 rad/s (first gain crossover)')
    >>> margin_text(None)
    ('n/a', 'n/a')
    """
    if m is None:
        return "n/a", "n/a"
    if m.unstable_reason is not None or m.gm_db is None or m.pm is None:
        why = f"closed loop UNSTABLE ({m.unstable_reason}): no margins"
        return why, why
    gm = f"{db(m.gm_db)} at {quantity(m.wcg, 'rad/s')}" if m.wcg is not None else f"{db(m.gm_db)} (no phase crossover)"
    pm = f"{deg(m.pm)} at {quantity(m.wcp, 'rad/s')} (first gain crossover)" if m.wcp is not None \
        else f"{deg(m.pm)} (no gain crossover)"
    return gm, pm


def peak_text(m: Any) -> str:
    """Peak ``|S|`` of a Margins in dB with its frequency, or why there is none.

    Parameters
    ----------
    m : Margins or None

    Returns
    -------
    str

    Raises
    ------
    Nothing
        Pure formatting.

    Examples
    --------
    >>> peak_text(None)
    'n/a'
    """
    if m is None:
        return "n/a"
    if m.unstable_reason is not None or m.peak_sensitivity is None:
        return f"closed loop UNSTABLE ({m.unstable_reason})"
    w = f" at {quantity(m.w_peak_sensitivity, 'rad/s')}" if m.w_peak_sensitivity is not None else ""
    return f"{db(20 * math.log10(m.peak_sensitivity))}{w}"


@dataclass(frozen=True, repr=False)
class TuneView(Result):
    """One update of the tuner's fast part: loops, recovery error, sensitivity, step, PES, readout.

    Attributes
    ----------
    settings : TuneSettings
    document : dict or None
        The design-file document of the settings (what Save writes).
    error : str or None
        Why there is no design at this setting (then the arrays are empty).
    parameters : DvscParameters or None
        The six DVSC quantities.
    analysis : HyperplaneAnalysis or None
        The pipeline's analysis of the design loop on the nominal plant.
    target : TargetDesign or None
    omega, target_db, recovered_db, relative_error_db : ndarray
        Target and recovered loop ``sigma_max`` (dB), relative recovery error
        ``sigma_max(E_o) / sigma_max(C Phi H)`` (dB, eq. 4.7).
    tolerance_db : float
        The recovery tolerance (the file's auto-rho tolerance, default -20 dB).
    sensitivity_db, baseline_sensitivity_db : ndarray
        ``|S|`` of the implemented DVSC loop and of the baseline (empty without one) on the member plant.
    implemented_margins, baseline_margins : Margins or None
    implemented_is_design : bool
        The implemented loop is the design loop (nominal plant, no augmentation): one set of margins.
    t, position, reference, u, s_over_phi : ndarray
        The step (reporting unit, input unit, ``S_hat / phi``).
    step_metrics : dict
    step_name : str
    pes, baseline_pes : PesPanel or None
    pes_source : str or None
        The scenario the disturbance models come from.
    member : str
    unit, input_unit : str
        Reporting (position) and control units.
    warnings, notes : tuple of str
    timings : dict
        Seconds per part of the update.

    Examples
    --------
    >>> from dvsc.tune.settings import TuneSettings
    >>> v = TuneView(TuneSettings(-0.9, 1e6, 1e-3), None, "alpha = 0 is not allowed")
    >>> v.readout()[0]
    ('no design', 'alpha = 0 is not allowed')
    """

    settings: Any
    document: dict | None = field(default=None, metadata={"json": False})
    error: str | None = None
    parameters: Any = None
    analysis: Any = field(default=None, metadata={"json": False})
    target: Any = field(default=None, metadata={"json": False})
    omega: np.ndarray = field(default_factory=lambda: np.zeros(0), repr=False)
    target_db: np.ndarray = field(default_factory=lambda: np.zeros(0), repr=False)
    recovered_db: np.ndarray = field(default_factory=lambda: np.zeros(0), repr=False)
    relative_error_db: np.ndarray = field(default_factory=lambda: np.zeros(0), repr=False)
    tolerance_db: float = -20.0
    sensitivity_db: np.ndarray = field(default_factory=lambda: np.zeros(0), repr=False)
    baseline_sensitivity_db: np.ndarray = field(default_factory=lambda: np.zeros(0), repr=False)
    implemented_margins: Any = field(default=None, metadata={"json": False})
    baseline_margins: Any = field(default=None, metadata={"json": False})
    implemented_is_design: bool = True
    t: np.ndarray = field(default_factory=lambda: np.zeros(0), repr=False)
    position: np.ndarray = field(default_factory=lambda: np.zeros(0), repr=False)
    reference: np.ndarray = field(default_factory=lambda: np.zeros(0), repr=False)
    u: np.ndarray = field(default_factory=lambda: np.zeros(0), repr=False)
    s_over_phi: np.ndarray = field(default_factory=lambda: np.zeros(0), repr=False)
    step_metrics: dict = field(default_factory=dict)
    step_name: str = ""
    pes: Any = field(default=None, metadata={"json": False})
    baseline_pes: Any = field(default=None, metadata={"json": False})
    pes_source: str | None = None
    member: str = "nominal"
    unit: str = ""
    input_unit: str = ""
    warnings: tuple = ()
    notes: tuple = ()
    timings: dict = field(default_factory=dict)

    @property
    def sigma_S_over_phi(self) -> float | None:
        """``sigma_S / phi`` under the disturbance models (None without them)."""
        if self.pes is None or self.pes.sigma_S is None or self.parameters is None:
            return None
        return float(self.pes.sigma_S / self.parameters.phi)

    def readout(self) -> list[tuple[str, str]]:
        """``(label, text)`` lines: crossover, margins, peak ``|S|``, DVSC parameters, step, PES, baseline."""
        if self.error is not None:
            return [("no design", self.error)]
        a, p, out = self.analysis, self.parameters, []
        tc = None if self.target is None else self.target.crossover
        out.append(("target crossover", quantity(tc, "rad/s") if tc is not None else "no 0 dB crossing on the grid"))
        out.append(("recovered crossover", quantity(a.crossover, "rad/s") if a.crossover is not None
                    else "no 0 dB crossing on the grid"))
        out.append(("recovery error below crossover", db(a.recovery_error_db) if a.recovery_error_db is not None
                    else "n/a (the target loop does not cross 0 dB on the grid)"))
        if a.margins is None or a.gain_margin_db is None or a.phase_margin_deg is None:
            why = a.margin_note or "margins could not be computed"
            out.append(("design loop", f"closed loop UNSTABLE ({why}): no margins" if "UNSTABLE" not in why.upper()
                        and not a.closed_loop_stable else why))
        else:
            gm, pm = margin_text(a.margins)
            out += [("gain margin", gm), ("phase margin", pm), ("peak |S|", peak_text(a.margins))]
        if not self.implemented_is_design:
            gm, pm = margin_text(self.implemented_margins)
            where = f"implemented loop ({self.member}, observer {self.settings.augmentation})"
            if self.implemented_margins is not None and self.implemented_margins.unstable_reason is not None:
                out.append((where, gm))
            else:
                out += [(f"{where}: gain margin", gm), (f"{where}: phase margin", pm),
                        (f"{where}: peak |S|", peak_text(self.implemented_margins))]
        out.append(("alpha, phi", f"{num(p.alpha)}, {num(p.phi)}"))
        out.append(("K, gamma, epsilon", f"{num(p.K)}, {num(p.gamma)}, {num(p.epsilon)}"))
        if self.step_metrics:
            m = self.step_metrics
            out.append((f"{self.step_name}: settling", settling(m.get("settling_time"), m.get("horizon"))))
            out.append((f"{self.step_name}: peak control", quantity(m["peak_u"], self.input_unit)))
            out.append((f"{self.step_name}: outside the layer", percent(100.0 * m["fraction_outside"])))
        if self.pes is not None and self.pes.three_sigma is not None:
            pct = f" = {percent(self.pes.three_sigma_percent)} of track pitch" \
                if self.pes.three_sigma_percent is not None else ""
            out.append(("3-sigma PES", f"{num(self.pes.three_sigma)}{pct} (disturbances of '{self.pes_source}')"))
            r = self.sigma_S_over_phi
            out.append(("sigma_S / phi", num(r) if r is not None else "n/a"))
        else:
            why = self.pes.note if self.pes is not None and self.pes.note else \
                "not available for this file (no [[disturbances]], and no scenario has noise)"
            out += [("3-sigma PES", why), ("sigma_S / phi", why)]
        if self.baseline_margins is not None:
            gm, pm = margin_text(self.baseline_margins)
            out += [("baseline: gain margin", gm), ("baseline: phase margin", pm),
                    ("baseline: peak |S|", peak_text(self.baseline_margins))]
            if self.baseline_pes is not None and self.baseline_pes.three_sigma is not None:
                out.append(("baseline: 3-sigma PES", num(self.baseline_pes.three_sigma)))
        else:
            out.append(("baseline", "not available for this file (no baseline controller)"))
        return out

    def readout_text(self) -> str:
        """:meth:`readout` as lines ``label: text``."""
        return "\n".join(f"{k}: {v}" for k, v in self.readout())

    def summary(self) -> str:
        """One line: the error, or crossover, margins and the first warning."""
        if self.error is not None:
            return f"no design: {self.error}"
        d = dict(self.readout())
        first = f"; {self.warnings[0]}" if self.warnings else ""
        return (f"crossover {d['recovered crossover']}, GM {d.get('gain margin', d.get('design loop'))}, "
                f"PM {d.get('phase margin', d.get('design loop'))}{first}")


@dataclass(frozen=True, repr=False)
class SlowView(Result):
    """The tuner's slow part: the family table and the recovery limit at a much larger rho.

    Attributes
    ----------
    settings : TuneSettings
    family : FamilyResult or None
        :func:`dvsc.pipeline.evaluate_family` of the design (None without a ``[family]``).
    rows : tuple of dict
        One per member: ``name, stable, gain_margin, phase_margin, peak_sensitivity, settling``
        (formatted text), worst member marked.
    far_rho : float or None
        The larger rho tried (qLTR only).
    far_error_db : float or None
        The recovery error there.
    warnings, notes : tuple of str
    seconds : float

    Examples
    --------
    >>> SlowView(None).rows
    ()
    """

    settings: Any
    family: Any = field(default=None, metadata={"json": False})
    rows: tuple = ()
    far_rho: float | None = None
    far_error_db: float | None = None
    warnings: tuple = ()
    notes: tuple = ()
    seconds: float = 0.0

    @staticmethod
    def member_rows(fam: Any, horizon: float | None) -> tuple:
        """Formatted table rows of a :class:`dvsc.pipeline.FamilyResult`."""
        rows = []
        for m in fam.members:
            st = next(iter(m.scenarios.values()), {}) if m.scenarios else {}
            unstable = not m.stable
            rows.append({
                "name": ("(worst) " if m.name == fam.worst_member else "") + m.name,
                "stable": yesno(m.stable),
                "gain_margin": "UNSTABLE" if unstable else (db(m.gain_margin_db) if m.gain_margin_db is not None
                                                            else "n/a"),
                "phase_margin": "UNSTABLE" if unstable else (deg(m.phase_margin_deg) if m.phase_margin_deg is not None
                                                             else "n/a"),
                "peak_sensitivity": "UNSTABLE" if unstable else (
                    db(m.peak_sensitivity_db) if m.peak_sensitivity_db is not None else "n/a"),
                "settling": (settling(st.get("settling_time"), horizon) if "error" not in st else "failed") if st
                else "n/a",
            })
        return tuple(rows)


def limit_warning(err: float, far_rho: float, far_err: float, tolerance_db: float, zero_info: Any) -> list[str]:
    """The recovery-limit warning: above the tolerance, and either on a plateau (the limit) or improvable.

    Parameters
    ----------
    err : float
        Relative recovery error below the target crossover at the setting's rho (dB).
    far_rho, far_err : float
        A much larger rho and the error there.
    tolerance_db : float
    zero_info : sequence of ZeroInfo
        The plant's classified zeros (:func:`dvsc.analysis.zeros.classify_zeros`).

    Returns
    -------
    list of str
        Empty when the error is within the tolerance.

    Raises
    ------
    Nothing
        Pure formatting.

    Examples
    --------
    >>> limit_warning(-25.0, 1e18, -25.0, -20.0, ())
    []
    >>> limit_warning(-18.9, 1e18, -18.9, -20.0, ())[0][:40]
    'non-minimum-phase limit reached: the rec'
    """
    if err <= tolerance_db:
        return []
    zeros = [z for z in zero_info if z.outside_unit_circle]
    e, t = db(err), db(tolerance_db)
    if e == t:  # one decimal hides the difference: show it
        e, t = f"{err:.4f} dB", f"{tolerance_db:.4f} dB"
    if err - far_err < PLATEAU_DB:
        cause = ("the plant's zero(s) outside the unit circle: " + "; ".join(z.explanation.split(":")[0]
                                                                             for z in zeros)) if zeros else \
            "the plant (no zero outside the unit circle was found; see dvsc check)"
        return [f"non-minimum-phase limit reached: the recovery error {e} stays above the tolerance {t} and a "
                f"1e4 times larger rho ({num(far_rho)}) gives {db(far_err)}; recovery is limited by {cause}"]
    return [f"the recovery error {e} is above the tolerance {t}; a larger rho improves it ({db(far_err)} at "
            f"rho = {num(far_rho)})"]
