"""What the two-actuator tuner's controls set, and the design file each setting stands for.

A :class:`DualTuneSettings` is one position of every control of a two-actuator
(dual-stage) page: the multi-input DVSC's target crossover and PZT process
noise, the PZT input weight, ``rho``, the two preset sliding eigenvalues, the
boundary layer in sigmas, and the family member shown.
:func:`dual_settings_document` turns it, with the original file's parsed TOML
and the baseline the file's design chose, into a two-actuator design file
whose ``[dvsc]`` grid is that one point and whose ``[baseline]`` is that one
crossover pair: ``dvsc design`` on it runs the same design steps on the same
numbers, so a saved file reproduces what the tuner showed.
"""

from __future__ import annotations

import copy
import dataclasses
from dataclasses import dataclass
from typing import Any

from ..errors import InputError

__all__ = ["DualTuneSettings", "dual_settings_document", "NOMINAL"]

#: The family "member" that is the file's own plant.
NOMINAL = "nominal"


@dataclass(frozen=True)
class DualTuneSettings:
    """One position of the two-actuator tuner's controls.

    Attributes
    ----------
    crossover_hz : float
        Target crossover (Hz).
    pzt_noise : float
        The PZT's process noise in the target relative to the VCM's (``[dvsc] weights``).
    pzt_weight : float
        The PZT's input weight relative to the VCM's.
    rho : float
        ``Qd = rho C_h'C_h``.
    alpha_vcm, alpha_pzt : float
        Preset sliding eigenvalues of the two channels, in (-1, 0).
    layer_sigmas : float
        Boundary layer of each channel in standard deviations of its sliding variable.
    observer : {"prediction", "current"}
        The law on ``x_hat(k|k-1)`` (eq. 2.28) or on the current estimate ``x_hat(k|k)``
        (:mod:`dvsc.pipeline.dual_current`).
    member : str
        The family member shown (:data:`NOMINAL`: the file's plant).

    Examples
    --------
    >>> s = DualTuneSettings(2000.0, 0.3, 0.1, 1e6, -0.5, -0.6, 4.0)
    >>> s.replace(rho=1e7).rho, s.label()[:40]
    (10000000.0, 'crossover_hz=2000 pzt_noise=0.3 pzt_weig')
    """

    crossover_hz: float
    pzt_noise: float
    pzt_weight: float
    rho: float
    alpha_vcm: float
    alpha_pzt: float
    layer_sigmas: float
    observer: str = "prediction"
    member: str = NOMINAL

    def replace(self, **kw: Any) -> "DualTuneSettings":
        """A copy with some fields changed."""
        return dataclasses.replace(self, **kw)

    def label(self) -> str:
        """Every field in one short line (the page's status tags carry it, so a test knows what is shown)."""
        parts = []
        for f in dataclasses.fields(self):
            v = getattr(self, f.name)
            parts.append(f"{f.name}={v:g}" if isinstance(v, float) else f"{f.name}={v}")
        return " ".join(parts)

    def point(self) -> dict:
        """The DVSC's parameters as :func:`dvsc.pipeline.dual_design.choice_of` writes them."""
        out = {"crossover_hz": float(self.crossover_hz), "pzt_noise": float(self.pzt_noise), "rho": float(self.rho),
               "pzt_weight": float(self.pzt_weight), "alphas": [float(self.alpha_vcm), float(self.alpha_pzt)]}
        if self.observer != "prediction":  # as choice_of writes it (choices of before the key load unchanged)
            out["observer"] = self.observer
        return out

    @classmethod
    def of_choice(cls, choice: dict, layer_sigmas: float) -> "DualTuneSettings":
        """The settings of a design's choice (:func:`dvsc.pipeline.dual_design.choice_of`).

        Raises
        ------
        InputError
            Not a choice of a two-actuator design.
        """
        try:
            c = choice["dvsc"]
            a = [float(x) for x in c["alphas"]]
            if len(a) != 2:
                raise ValueError
            obs = c.get("observer", "prediction")
            if not isinstance(obs, str):
                raise ValueError
            return cls(float(c["crossover_hz"]), float(c["pzt_noise"]), float(c["pzt_weight"]), float(c["rho"]),
                       a[0], a[1], float(layer_sigmas), obs)
        except (KeyError, TypeError, ValueError):
            raise InputError(f"expected the choice of a two-actuator design ({{'dvsc': {{crossover_hz, pzt_noise, "
                             f"rho, pzt_weight, alphas}}, 'baseline': ...}}); got {choice!r:.200}") from None


def dual_settings_document(source: dict, s: DualTuneSettings, baseline: dict) -> dict:
    """The two-actuator design file of settings ``s`` (parsed-TOML form; module docstring).

    Parameters
    ----------
    source : dict
        The original file's parsed TOML (not changed).
    s : DualTuneSettings
    baseline : dict
        ``{"vcm_crossover_hz", "pzt_crossover_hz"}`` of the baseline shown.

    Returns
    -------
    dict

    Raises
    ------
    Nothing
        The schema validates the result (:func:`dvsc.project.schema_dual.parse_dual_design`).

    Examples
    --------
    >>> src = {"dvsc": {"crossover_hz": [2000.0, 3000.0], "rho": [1e6]}, "baseline": {"kind": "decoupled"}}
    >>> d = dual_settings_document(src, DualTuneSettings(2500.0, 1.0, 0.1, 1e7, -0.5, -0.6, 4.0),
    ...                            {"vcm_crossover_hz": 800.0, "pzt_crossover_hz": 2500.0})
    >>> d["dvsc"]["crossover_hz"], d["dvsc"]["alphas"], d["dvsc"]["observer"], d["baseline"]["vcm_crossover_hz"]
    ([2500.0], [[-0.5, -0.6]], ['prediction'], [800.0])
    >>> src["dvsc"]["rho"]  # the original is not changed
    [1000000.0]
    """
    doc = copy.deepcopy(source)
    d = doc.setdefault("dvsc", {})
    d.update(crossover_hz=[float(s.crossover_hz)], pzt_noise=[float(s.pzt_noise)], pzt_weight=[float(s.pzt_weight)],
             rho=[float(s.rho)], alphas=[[float(s.alpha_vcm), float(s.alpha_pzt)]],
             layer_sigmas=float(s.layer_sigmas), observer=[s.observer])
    b = doc.setdefault("baseline", {})
    b.update(vcm_crossover_hz=[float(baseline["vcm_crossover_hz"])],
             pzt_crossover_hz=[float(baseline["pzt_crossover_hz"])])
    return doc
