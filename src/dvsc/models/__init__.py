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
    disk_drive_plant,
    disk_drive_plant_discrete,
    disk_drive_transfer_function,
    goh_plant,
    goh_plant_discrete,
)
from .rpv import RPV_TABLE_3_1_EIGENVALUES, RPVParameters, rpv_plant
from .windage import (
    WindageParameters,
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
]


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
    """
    mism = WindageParameters.mismatched()
    models = {
        "goh": goh_plant(),
        "goh_discrete": goh_plant_discrete(),
        "disk_drive": disk_drive_plant(),
        "disk_drive_discrete": disk_drive_plant_discrete(),
        "windage": windage_model(),
        "windage_discrete": windage_model_discrete(),
        "windage_mismatched": windage_model(mism),
        "windage_mismatched_discrete": windage_model_discrete(mism),
        "rpv": rpv_plant(),
    }
    out = {}
    for name, sys in models.items():
        A, B, C, D = (np.asarray(m) for m in (sys.A, sys.B, sys.C, sys.D))
        out[name] = statespace(A, B, C, D, sys.dt if sys.isdtime(strict=True) else None, name=name)
    return out
