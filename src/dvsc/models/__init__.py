"""Thesis plants, disturbance models and augmentations.

Every model is a function of a frozen parameter dataclass whose defaults are
the thesis values (with the ERRATA.md corrections), returning a continuous
python-control ``StateSpace``; ``*_discrete`` variants give the exact ZOH
discretization (via :func:`dvsc.lti.c2d`).

=========================  ==========================================  ===============
function                   model                                       thesis
=========================  ==========================================  ===============
``goh_plant``              Goh et al. VCM actuator (Example 2.1)       eqs. 2.51-2.57
``disk_drive_plant``       symbolic 4th-order drive (Chapter 5)        eqs. 5.1-5.10
``windage_model``          windage disturbance shaping filter          eqs. 2.58-2.62
``rpv_plant``              remotely piloted vehicle (Example 3.1)      Sec. 3.4.1
``augment_integrators``    free integrators at the plant input         eqs. 3.8-3.9
``augment_bias``           bias-estimator model                        eqs. 2.26-2.27
``augment_disturbance_state``  disturbance-state model                 eqs. 2.31-2.32
=========================  ==========================================  ===============
"""

from __future__ import annotations

import numpy as np

from ._common import statespace
from .augment import augment_bias, augment_disturbance_state, augment_integrators
from .disk_drive import (
    DiskDriveParameters,
    GohParameters,
    disk_drive_matrices,
    disk_drive_plant,
    disk_drive_plant_discrete,
    disk_drive_transfer_function,
    goh_matrices,
    goh_plant,
    goh_plant_discrete,
)
from .disturbances import (
    FilteredNoise,
    Harmonics,
    NoiseModel,
    PsdNoise,
    as_disturbances,
    force_noise,
    nrro,
    nrro_psd,
    rro,
    sensor_noise,
    stationary_covariance,
)
from .rpv import RPV_TABLE_3_1_EIGENVALUES, RPVParameters, rpv_matrices, rpv_plant
from .windage import (
    WindageParameters,
    windage_matrices,
    windage_model,
    windage_model_discrete,
    windage_transfer_function,
)

__all__ = [
    "GohParameters",
    "goh_plant",
    "goh_plant_discrete",
    "DiskDriveParameters",
    "disk_drive_plant",
    "disk_drive_plant_discrete",
    "disk_drive_transfer_function",
    "WindageParameters",
    "windage_model",
    "windage_model_discrete",
    "windage_transfer_function",
    "RPVParameters",
    "rpv_plant",
    "RPV_TABLE_3_1_EIGENVALUES",
    "augment_integrators",
    "augment_bias",
    "augment_disturbance_state",
    "catalogue",
    "catalogue_matrices",
    "goh_matrices",
    "disk_drive_matrices",
    "windage_matrices",
    "rpv_matrices",
    "rro",
    "nrro",
    "nrro_psd",
    "sensor_noise",
    "force_noise",
    "Harmonics",
    "FilteredNoise",
    "PsdNoise",
    "NoiseModel",
    "as_disturbances",
    "stationary_covariance",
]


def catalogue_matrices() -> dict[str, tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray, float | None]]:
    """Every thesis model as plain ``(A, B, C, D, dt)`` (``dt`` None: continuous).

    Same models and keys as :func:`catalogue`, without python-control (its
    import costs ~1.3 s CPU), so ``dvsc models`` starts fast.

    Examples
    --------
    >>> m = catalogue_matrices()
    >>> m["disk_drive_discrete"][4], m["rpv"][2].shape
    (4e-05, (2, 6))

    Returns
    -------
    dict[str, tuple]
        ``name -> (A, B, C, D, dt)``.
    """
    mism = WindageParameters.mismatched()
    ts = DiskDriveParameters().ts
    goh_ts = GohParameters().ts
    wts = WindageParameters().ts
    return {
        "goh": (*goh_matrices(), None),
        "goh_discrete": (*goh_matrices(ts=goh_ts), goh_ts),
        "disk_drive": (*disk_drive_matrices(), None),
        "disk_drive_discrete": (*disk_drive_matrices(ts=ts), ts),
        "windage": (*windage_matrices(), None),
        "windage_discrete": (*windage_matrices(ts=wts), wts),
        "windage_mismatched": (*windage_matrices(mism), None),
        "windage_mismatched_discrete": (*windage_matrices(mism, ts=mism.ts), mism.ts),
        "rpv": (*rpv_matrices(), None),
    }


def catalogue() -> dict:
    """All thesis models by name, continuous and 40 us ZOH discrete.

    Used by the ``dvsc models`` command. Keys (stable):

    - ``goh``, ``goh_discrete``: Example 2.1 plant (eqs. 2.51-2.57)
    - ``disk_drive``, ``disk_drive_discrete``: Chapter 5 plant (eqs. 5.3-5.10)
    - ``windage``, ``windage_discrete``: actual (Table 2.1) disturbance model
    - ``windage_mismatched``, ``windage_mismatched_discrete``: observer's
      model of listing A.2 (eqs. 2.60-2.62)
    - ``rpv``: Example 3.1 plant (Section 3.4.1)

    Returns
    -------
    dict[str, control.StateSpace]

    Examples
    --------
    >>> sorted(catalogue())[:2]
    ['disk_drive', 'disk_drive_discrete']

    Raises
    ------
    DvscError
        Never for the thesis defaults (kept for symmetry with the model functions).
    """
    return {name: statespace(A, B, C, D, dt, name=name) for name, (A, B, C, D, dt) in catalogue_matrices().items()}
