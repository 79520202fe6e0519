"""The design points of a campaign's grid, computed once on the client (nominal design model).

The target filter and the observer are those of ``dvsc design`` (its step
functions in :mod:`dvsc.project.api`, ``target.method = "disturbances"``
included); then, for each alpha, the hyperplane of every rho (qLTR; "as
designed" with ``rho = "auto"`` runs the auto-rho search per alpha), and the
DVSC quantities with alpha and / or phi replaced, the other given values kept
(as ``dvsc sweep`` does). A point that cannot be designed is kept with its
reason (:attr:`DesignPoint.error`); its runs are stored as NaN, not stable.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from types import SimpleNamespace
from typing import Any, Callable

import numpy as np

from ..errors import DesignFileError, DvscError

__all__ = ["DesignPoint", "design_points", "linear_stability", "first_line", "refuse"]


def refuse(path: str, key: str, text: str) -> DesignFileError:
    """One design-file problem ``<path>: <key>: <text>``.

    Parameters
    ----------
    path, key, text : str

    Returns
    -------
    DesignFileError

    Raises
    ------
    TypeError
        Non-text arguments.

    Examples
    --------
    >>> refuse("f.toml", "campaign", "too large").problems
    ['f.toml: campaign: too large']
    """
    return DesignFileError(path, [f"{path}: {key}: {text}"])


@dataclass(frozen=True)
class DesignPoint:
    """The controller at one ``(alpha, rho, phi)`` of the grid.

    Parameters
    ----------
    alpha, rho, phi : float
        Coordinates (``rho`` is NaN for a hyperplane without a qLTR weight, and
        for "as designed" with ``rho = "auto"``, whose rho is :attr:`design_rho`).
    design_rho : float
        The rho the hyperplane was designed with (NaN without one).
    controller : DvscController or None
        None when the point could not be designed (:attr:`error` says why).
    F : ndarray or None
        Equivalent feedback inside the boundary layer (eq. 4.2).
    error : str or None

    Examples
    --------
    >>> DesignPoint(-0.5, 1e4, 1e-3, 1e4, None, None, "no design").ok
    False
    """

    alpha: float
    rho: float
    phi: float
    design_rho: float
    controller: Any
    F: Any
    error: str | None = None

    @property
    def ok(self) -> bool:
        """Whether the point has a controller."""
        return self.controller is not None


def first_line(exc: BaseException) -> str:
    s = str(exc).strip()
    return s.splitlines()[0] if s else type(exc).__name__


def design_points(inp: Any, say: Callable[[str], None]) -> tuple[tuple, Any, tuple]:
    """Every design point of the grid (C order over alpha, rho, phi), the simulated observer, the three axes."""
    from .. import pipeline as P  # design-time only
    from ..design.control_law import equivalent_feedback
    from ..project.build import frequency_kwargs, hyperplane_kwargs
    from ..simulate import DvscController

    spec, plant, camp, params = inp.spec, inp.plant, inp.campaign, inp.parameters
    h = spec.hyperplane
    omega = P.frequency_grid(plant.ts, **frequency_kwargs(spec.frequency))
    say("designing the target filter and the observer")
    # the target filter and the observer exactly as `dvsc design` makes them (target.method = "disturbances"
    # included), with its key-path messages: dvsc.project.api's step functions (private there today; H10 is
    # asked to publish them as target_of / observer_of)
    from ..project import api as PA

    target_of = getattr(PA, "target_of", None) or PA._target
    observer_of = getattr(PA, "observer_of", None) or PA._observer
    chk = SimpleNamespace(spec=spec, plant=plant, servo=inp.servo, parameters=params)
    target = target_of(chk, omega)
    observer = observer_of(chk, target)
    alphas = camp.alpha if camp.alpha is not None else (params.alpha,)
    phis = camp.phi if camp.phi is not None else (params.phi,)
    qltr = h.method == "qltr"
    if camp.rho is not None:
        rhos: tuple = camp.rho
    elif qltr and h.rho != "auto":
        rhos = (h.rho[0],)
    else:
        rhos = (math.nan,)
    switching = spec.dvsc.switching
    points = []
    for a in alphas:
        say(f"designing the hyperplanes for alpha = {a:g}")
        designs: dict[float, tuple[Any, str | None, float]] = {}
        for r in rhos:
            try:
                if qltr and math.isnan(r):  # "as designed" with rho = "auto"
                    au = h.auto
                    res = P.auto_rho(plant, target, a, omega=omega, tolerance_db=au.tolerance_db, rho_min=au.rho_min,
                                     rho_max=au.rho_max, refine=au.refine, lqr_method=h.lqr_method)
                    if res.rho is None:
                        raise DvscError(res.message)
                    designs[r] = (res.design, None, float(res.rho))
                else:
                    kw = hyperplane_kwargs(h, [r] if qltr else None)
                    (d,) = P.design_hyperplanes(plant, target.H, a, **kw)
                    designs[r] = (d, None, float(r) if qltr else math.nan)
            except (DvscError, np.linalg.LinAlgError, ValueError) as exc:
                designs[r] = (None, f"the hyperplane cannot be designed: {first_line(exc)}", float(r))
        for r in rhos:
            for p in phis:
                d, err, drho = designs[r]
                ctrl = F = None
                if d is not None:
                    try:
                        given = dict(spec.dvsc.given)
                        if camp.alpha is not None:
                            given["alpha"] = a
                        if camp.phi is not None:
                            given["phi"] = p
                        prm = params if (camp.alpha is None and camp.phi is None) else P.dvsc_parameters(**given)
                        G = np.ravel(np.asarray(d.G, float))
                        ctrl = DvscController(plant.A, plant.B[:, 0], G, prm.K, prm.phi, switching)
                        F = np.ravel(equivalent_feedback(plant.A, plant.B, G, prm.alpha))
                    except (DvscError, np.linalg.LinAlgError, ValueError) as exc:
                        ctrl, F, err = None, None, f"the DVSC quantities cannot be solved: {first_line(exc)}"
                points.append(DesignPoint(float(a), float(r), float(p), drho, ctrl, F, err))
    return tuple(points), observer, (tuple(map(float, alphas)), tuple(map(float, rhos)), tuple(map(float, phis)))


def linear_stability(points: tuple, members: list, observer: Any, feedforward: bool) -> np.ndarray:
    """``(designs, members)``: spectral radius of the loop inside the boundary layer below 1."""
    from ..pipeline.family import inside_layer_loop  # design-time only (python-control)

    out = np.zeros((len(points), len(members)), bool)
    for i, d in enumerate(points):
        if not d.ok:
            continue
        for j, m in enumerate(members):
            Acl, _ = inside_layer_loop(m, d.F, observer, feedforward)
            out[i, j] = bool(np.max(np.abs(np.linalg.eigvals(Acl))) < 1.0)
    return out


