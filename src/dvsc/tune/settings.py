"""What the tuner's controls set, and the design file each setting stands for.

A :class:`TuneSettings` is one position of every control (alpha, rho, phi,
the target filter weights or crossover, the hyperplane method, the observer
augmentation, the family member shown). :func:`settings_document` turns it,
with the original file's parsed TOML, into the TOML document of a design
file; the tuner validates that document with the design-file schema
(:func:`dvsc.project.parse_design`) and designs from the parsed sections
exactly as ``dvsc design`` does, so a saved file reproduces what the tuner
showed by construction.

Scaled weights keep the file's form: a number stays a number, a diagonal
list a list and a matrix a matrix, each entry multiplied by the slider's
factor (``1.0 * x == x``, so the unmoved slider writes the file's values back).
"""

from __future__ import annotations

import copy
import dataclasses
import math
from dataclasses import dataclass
from typing import Any

import numpy as np

from ..errors import InputError

__all__ = ["TuneSettings", "settings_document", "scale_weight", "weight_matrix", "NOMINAL", "TARGET_METHODS",
           "HYPERPLANE_METHODS", "AUGMENTATIONS", "snap", "SNAP_DIGITS", "DEFAULT_DISTURBANCE_WEIGHT"]

#: The family "member" that is the file's own plant.
NOMINAL = "nominal"
#: Target filters: Kalman weights, a requested crossover, or the weights of the file's ``[[disturbances]]``.
TARGET_METHODS = ("kalman", "crossover", "disturbances")
HYPERPLANE_METHODS = ("qltr", "lqr", "placement")
AUGMENTATIONS = ("none", "bias", "disturbance-state")
#: Log-slider values (rho, phi, Q scale, crossover) are rounded to this many
#: significant digits, so that readouts and saved files show 2e14, not 199526231496887.9.
SNAP_DIGITS = 3
#: Process-noise weight of the bias state when the tuner switches a file
#: without an augmented observer to ``augmentation = "bias"`` (the pipeline's own default).
DEFAULT_DISTURBANCE_WEIGHT = 1.0


def snap(x: float, digits: int = SNAP_DIGITS, *, up: bool = False) -> float:
    """``x`` rounded to ``digits`` significant digits (what a log slider sets).

    Parameters
    ----------
    x : float
        A finite positive or negative number (0 stays 0).
    digits : int
    up : bool
        Round a positive ``x`` up (never below ``x``), e.g. for a boundary layer that must hold ``4 sigma``.

    Returns
    -------
    float

    Raises
    ------
    InputError
        ``x`` not finite.

    Examples
    --------
    >>> snap(10 ** 14.3), snap(3.14159e-5), snap(0.0), snap(6.6125e-6, up=True)
    (200000000000000.0, 3.14e-05, 0.0, 6.62e-06)
    """
    x = float(x)
    if not math.isfinite(x):
        raise InputError(f"expected a finite number; got {x!r}")
    if x == 0:
        return x
    s = float(f"{x:.{digits - 1}e}")
    if up and s < x:
        mant, exp = f"{s:.{digits - 1}e}".split("e")
        s = float(f"{float(mant) + 10.0 ** (1 - digits):.{digits - 1}f}e{exp}")
    return s


@dataclass(frozen=True)
class TuneSettings:
    """One position of every control of the tuner.

    Parameters
    ----------
    alpha : float
        The real sliding eigenvalue (eq. 2.47), in (-1, 1), not 0.
    rho : float
        qLTR weight (``Qd = rho C'C``); with ``hyperplane = "lqr"`` the factor on ``Qd``.
    phi : float
        Boundary layer thickness (``dt`` stays the file's; eqs. 2.42-2.44 give K, gamma, epsilon).
    target : {"kalman", "crossover", "disturbances"}
        Target filter: Kalman weights (``Q = q_scale Q0``), a requested crossover, or the weights of the
        file's ``[[disturbances]]`` (times ``q_scale``).
    q_scale : float
        Factor on the process-noise weight (``target = "kalman"`` or ``"disturbances"``).
    crossover : float or None
        Requested target crossover in rad/s (``target = "crossover"``).
    hyperplane : {"qltr", "lqr", "placement"}
    poles : tuple of complex
        Placement poles (``hyperplane = "placement"``; alpha is added when ``n - 1`` are given).
    augmentation : {"none", "bias", "disturbance-state"}
        Observer augmentation (prediction form, eqs. 2.26-2.32).
    feedforward : bool
        Subtract the disturbance estimate (augmented observers only).
    member : str
        The family member whose plant the loop analysis and the step use (:data:`NOMINAL`: the file's plant).

    Examples
    --------
    >>> s = TuneSettings(alpha=-0.92, rho=1e14, phi=4e-5)
    >>> s.replace(rho=1e15).rho, s.member
    (1000000000000000.0, 'nominal')
    """

    alpha: float
    rho: float
    phi: float
    target: str = "kalman"
    q_scale: float = 1.0
    crossover: float | None = None
    hyperplane: str = "qltr"
    poles: tuple = ()
    augmentation: str = "none"
    feedforward: bool = False
    member: str = NOMINAL

    def replace(self, **changes: Any) -> "TuneSettings":
        """A copy with some fields changed."""
        return dataclasses.replace(self, **changes)

    def label(self) -> str:
        """Every field in one short line (the page's status tags carry it, so a test knows what is shown).

        Examples
        --------
        >>> TuneSettings(alpha=-0.92, rho=1e14, phi=4e-5).label()[:45]
        'alpha=-0.92 rho=1e+14 phi=4e-05 target=kalman'
        """
        parts = []
        for f in dataclasses.fields(self):
            v = getattr(self, f.name)
            parts.append(f"{f.name}={v:g}" if isinstance(v, float) else f"{f.name}={v}")
        return " ".join(parts)

    def key(self, *names: str) -> tuple:
        """The values of ``names`` (all fields when none), hashable: the cache key of a design step."""
        names = names or tuple(f.name for f in dataclasses.fields(self))
        return tuple(getattr(self, n) for n in names)


def scale_weight(w: Any, factor: float) -> Any:
    """A weight in design-file form (number, diagonal list, matrix) times ``factor``, same form.

    Parameters
    ----------
    w : float, list of float or list of lists
    factor : float

    Returns
    -------
    float, list or list of lists

    Raises
    ------
    InputError
        ``w`` is not a number, a list of numbers or a list of lists.

    Examples
    --------
    >>> scale_weight(2.0, 3.0), scale_weight([1, 0], 10.0), scale_weight([[1, 2], [3, 4]], 0.5)
    (6.0, [10.0, 0.0], [[0.5, 1.0], [1.5, 2.0]])
    """
    f = float(factor)
    if isinstance(w, bool) or isinstance(w, str):
        raise InputError(f"a weight must be a number, a list or a matrix; got {w!r}")
    if isinstance(w, (int, float)):
        return f * float(w)
    if isinstance(w, (list, tuple)) and all(isinstance(x, (int, float)) and not isinstance(x, bool) for x in w):
        return [f * float(x) for x in w]
    if isinstance(w, (list, tuple)) and all(isinstance(r, (list, tuple)) for r in w):
        return [[f * float(x) for x in r] for r in w]
    raise InputError(f"a weight must be a number, a list or a matrix; got {w!r}")


def weight_matrix(M: Any) -> Any:
    """A square weight matrix in the design file's shortest form: a diagonal list when it is diagonal.

    Parameters
    ----------
    M : (q, q) array_like

    Returns
    -------
    list of float or list of lists

    Raises
    ------
    InputError
        ``M`` is not square.

    Examples
    --------
    >>> weight_matrix([[2.0, 0.0], [0.0, 0.5]]), weight_matrix([[1.0, 1.0], [1.0, 1.0]])
    ([2.0, 0.5], [[1.0, 1.0], [1.0, 1.0]])
    """
    A = np.atleast_2d(np.asarray(M, float))
    if A.shape[0] != A.shape[1]:
        raise InputError(f"a weight matrix must be square; got shape {A.shape}")
    if np.array_equal(A, np.diag(np.diag(A))):
        return [float(x) for x in np.diag(A)]
    return [[float(x) for x in r] for r in A]


def _poles_toml(poles: tuple) -> list:
    out: list = []
    for p in poles:
        c = complex(p)
        out.append([c.real, c.imag] if c.imag != 0 else c.real)
    return out


def settings_document(source: dict, s: TuneSettings, *, dt: float, kalman0: Any, qd0: Any) -> dict:
    """The design-file document (parsed-TOML form) of the original file ``source`` tuned to ``s``.

    ``[dvsc]`` becomes ``alpha, dt, phi`` (the file's ``switching`` kept);
    ``[target]``, ``[hyperplane]`` and ``[observer]`` are rewritten for the
    settings; every other section (plant, scenarios, family, sweep,
    frequency, meta) is kept as it was.

    Parameters
    ----------
    source : dict
        The original file's parsed TOML.
    s : TuneSettings
    dt : float
        The DVSC sampling period (the file's).
    kalman0 : (G, Q, R) or None
        The Kalman weights that ``target = "kalman"`` with ``q_scale = 1`` means, in design-file form
        (the file's own, or those its crossover / disturbance target found); needed for ``"kalman"`` only.
    qd0 : float, list or list of lists
        The LQR weight that ``rho = 1`` means with ``hyperplane = "lqr"``.

    Returns
    -------
    dict

    Raises
    ------
    InputError
        Unknown target, hyperplane or augmentation; a crossover target without a crossover;
        ``disturbance-state`` for a file without a disturbance model; placement without poles.

    Examples
    --------
    >>> src = {"plant": {"kind": "tf", "num": [1], "den": [1, 0, 0], "ts": 1e-3},
    ...        "target": {"method": "kalman", "G": "input", "Q": 1.0},
    ...        "dvsc": {"alpha": -0.5, "dt": 1e-3, "phi": 1e-3},
    ...        "hyperplane": {"method": "qltr", "rho": [1e2, 1e4]}}
    >>> doc = settings_document(src, TuneSettings(alpha=-0.6, rho=1e3, phi=2e-3, q_scale=10.0), dt=1e-3,
    ...                         kalman0=("input", 1.0, 1.0), qd0=[[1.0, 0.0], [0.0, 0.0]])
    >>> doc["dvsc"], doc["target"]["Q"], doc["hyperplane"]
    ({'alpha': -0.6, 'dt': 0.001, 'phi': 0.002}, 10.0, {'method': 'qltr', 'rho': [1000.0], 'lqr_method': 'constrained'})
    """
    doc = copy.deepcopy(source)
    old_d = source.get("dvsc", {})
    dv: dict[str, Any] = {"alpha": float(s.alpha), "dt": float(dt), "phi": float(s.phi)}
    if "switching" in old_d:
        dv["switching"] = old_d["switching"]
    doc["dvsc"] = dv

    old_t = source.get("target", {})
    g = old_t.get("G", "input")
    if s.target == "kalman":
        if kalman0 is None:
            raise InputError("target = 'kalman' needs the Kalman weights it starts from")
        g0, q0, r0 = kalman0
        t: dict[str, Any] = {"method": "kalman", "G": g0, "Q": scale_weight(q0, s.q_scale), "R": r0}
    elif s.target == "crossover":
        if s.crossover is None:
            raise InputError("target = 'crossover' needs a crossover (rad/s)")
        t = {"method": "crossover", "crossover": float(s.crossover), "G": g}
    elif s.target == "disturbances":
        t = {"method": "disturbances", "q_scale": float(s.q_scale)}
    else:
        raise InputError(f"target must be one of {', '.join(TARGET_METHODS)}; got {s.target!r}")
    doc["target"] = t

    old_h = source.get("hyperplane", {})
    lqr_method = old_h.get("lqr_method", "constrained")
    if s.hyperplane == "qltr":
        h: dict[str, Any] = {"method": "qltr", "rho": [float(s.rho)], "lqr_method": lqr_method}
    elif s.hyperplane == "lqr":
        h = {"method": "lqr", "Qd": scale_weight(qd0, s.rho), "lqr_method": lqr_method}
        if old_h.get("method") == "lqr" and "R" in old_h:
            h["R"] = old_h["R"]
    elif s.hyperplane == "placement":
        if not s.poles:
            raise InputError("hyperplane = 'placement' needs poles")
        domain = old_h.get("domain", "z") if old_h.get("method") == "placement" else "z"
        h = {"method": "placement", "poles": _poles_toml(s.poles), "domain": domain}
    else:
        raise InputError(f"hyperplane must be one of {', '.join(HYPERPLANE_METHODS)}; got {s.hyperplane!r}")
    doc["hyperplane"] = h

    old_o = source.get("observer", {})
    old_aug = old_o.get("augmentation", "none")
    if s.augmentation == "none":
        o: dict[str, Any] = {"augmentation": "none"}
    elif s.augmentation == old_aug:
        o = copy.deepcopy(old_o)
        o["feedforward"] = bool(s.feedforward)
    elif s.augmentation == "bias":
        o = {"augmentation": "bias", "disturbance_weight": DEFAULT_DISTURBANCE_WEIGHT,
             "feedforward": bool(s.feedforward)}
    elif s.augmentation == "disturbance-state":
        raise InputError("augmentation 'disturbance-state' needs a disturbance model ([observer.disturbance]); "
                         "this file has none")
    else:
        raise InputError(f"augmentation must be one of {', '.join(AUGMENTATIONS)}; got {s.augmentation!r}")
    if "form" in old_o:
        o["form"] = old_o["form"]
    doc["observer"] = o
    return doc
