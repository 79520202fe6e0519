"""Building blocks of the OBDVSC loop of Figure 2.8: plant, observer, DVSC law.

All three are frozen dataclasses of plain float arrays, so the engine does
not depend on how they were designed::

    plant       x(k+1) = Ap x + Bp (u + d),     y = Cp x (+ v)
    observer    xi(k+1) = (Ao - Ho Co) xi + Bo u + Ho y          (eq. 2.28)
                x_hat = xi[:n_x],  d_hat = d_row @ xi
    controller  u_c = (1/GB) [G (I - A) x_hat + G dx_d + K sat(S_hat/phi)]   (eq. 2.33)
                S_hat = G (x_d - x_hat),  u = u_c - d_hat (feedforward on) or u_c
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any, Literal

import numpy as np

from .._validate import as_matrix, as_positive, as_scalar, as_vector, check_AB, check_AC
from ..errors import DimensionError, InputError

__all__ = ["Plant", "Observer", "DvscController", "as_plant"]


def _col(x: Any, name: str, n: int) -> np.ndarray:
    v = np.asarray(x, dtype=float)
    if v.ndim == 2 and v.shape[1] != 1 and v.shape[0] == 1:
        v = v.T
    v = as_vector(v, name)
    if v.size != n:
        raise DimensionError(f"{name} must have {n} entries (one per state); got {v.size}")
    return v


def _arr(v: np.ndarray) -> Any:
    return np.asarray(v).tolist()


@dataclass(frozen=True)
class Plant:
    """Simulated discrete plant ``x(k+1) = A x + B (u + d)``, ``y = C x`` (single input/output)."""

    A: np.ndarray
    B: np.ndarray  # (n,)
    C: np.ndarray  # (n,)

    def __post_init__(self):
        A = as_matrix(self.A, "plant A", square=True)
        n = A.shape[0]
        object.__setattr__(self, "A", A)
        object.__setattr__(self, "B", _col(self.B, "plant B", n))
        object.__setattr__(self, "C", _col(self.C, "plant C", n))

    @property
    def n(self) -> int:
        return self.A.shape[0]

    def to_dict(self) -> dict:
        return {"A": _arr(self.A), "B": _arr(self.B), "C": _arr(self.C)}


def as_plant(plant: Any) -> tuple[Plant, float | None]:
    """``(Plant, dt)`` from a :class:`Plant`, a tuple ``(A, B, C)`` or a discrete ``control.StateSpace``."""
    if isinstance(plant, Plant):
        return plant, None
    if isinstance(plant, tuple) and len(plant) in (3, 4):
        return Plant(plant[0], plant[1], plant[2]), None
    try:
        import control
    except ImportError:  # pragma: no cover
        control = None
    if control is not None and isinstance(plant, (control.StateSpace, control.TransferFunction)):
        from .._validate import as_statespace_arrays

        A, B, C, D, dt = as_statespace_arrays(plant, "plant")
        if not dt:
            raise InputError("plant must be a discrete system (dt > 0); discretize it with dvsc.lti.c2d_sys first")
        if np.any(np.asarray(D) != 0):
            raise InputError("plant must have D = 0 (the loop has no direct feedthrough)")
        return Plant(A, B, C), dt
    raise InputError(f"plant must be a Plant, a tuple (A, B, C) or a discrete control.StateSpace; got {type(plant).__name__}")


@dataclass(frozen=True)
class Observer:
    """Prediction observer on the plant or an augmented model (eqs. 2.26-2.32).

    ``xi(k+1) = A xi + B u + H (y - C xi)``; ``x_hat = xi[:n_x]``;
    ``d_hat = d_row @ xi``. Build one with :meth:`plant`, :meth:`bias` or
    :meth:`disturbance_state`, or directly from augmented matrices.
    """

    A: np.ndarray
    B: np.ndarray
    C: np.ndarray
    H: np.ndarray
    n_x: int
    d_row: np.ndarray
    kind: str = "custom"

    def __post_init__(self):
        A = as_matrix(self.A, "observer A", square=True)
        m = A.shape[0]
        object.__setattr__(self, "A", A)
        object.__setattr__(self, "B", _col(self.B, "observer B", m))
        object.__setattr__(self, "C", _col(self.C, "observer C", m))
        object.__setattr__(self, "H", _col(self.H, "observer H", m))
        object.__setattr__(self, "d_row", _col(self.d_row, "observer d_row", m))
        if not (isinstance(self.n_x, (int, np.integer)) and 1 <= self.n_x <= m):
            raise InputError(f"observer n_x must be an int in 1..{m}; got {self.n_x!r}")
        object.__setattr__(self, "n_x", int(self.n_x))

    @property
    def m(self) -> int:
        return self.A.shape[0]

    @property
    def A_obs(self) -> np.ndarray:
        """``A - H C``, the observer error dynamics."""
        return self.A - np.outer(self.H, self.C)

    @property
    def poles(self) -> np.ndarray:
        return np.linalg.eigvals(self.A_obs)

    @classmethod
    def plant(cls, A: Any, B: Any, C: Any, H: Any) -> "Observer":
        """Observer on the plant alone (no disturbance estimate, ``d_hat = 0``)."""
        A, B = check_AB(A, B)
        n = A.shape[0]
        return cls(A, B, C, H, n, np.zeros(n), "plant")

    @classmethod
    def bias(cls, A: Any, B: Any, C: Any, H: Any) -> "Observer":
        """Bias estimator, eqs. (2.26-2.28): ``xi = [x; d]``, ``d(k+1) = d(k)``; ``H`` has n+1 entries."""
        A, B = check_AB(A, B)
        A, Cm = check_AC(A, C)
        n = A.shape[0]
        Aa = np.block([[A, B], [np.zeros((1, n)), np.ones((1, 1))]])
        Ba = np.concatenate([B[:, 0], [0.0]])
        Ca = np.concatenate([Cm[0], [0.0]])
        d_row = np.zeros(n + 1)
        d_row[n] = 1.0
        return cls(Aa, Ba, Ca, H, n, d_row, "bias")

    @classmethod
    def disturbance_state(cls, A: Any, B: Any, C: Any, Ads: Any, Cds: Any, H: Any) -> "Observer":
        """Disturbance-state observer, eqs. (2.29-2.32): ``xi = [x; x_ds]``, ``d_hat = C_ds x_ds_hat``.

        The unknown ``w_ds`` is not fed to the observer (``D_ds = 0`` in the thesis).
        """
        A, B = check_AB(A, B)
        A, Cm = check_AC(A, C)
        Ads = as_matrix(Ads, "Ads", square=True)
        q = Ads.shape[0]
        Cds = as_matrix(Cds, "Cds", shape=(1, q))
        n = A.shape[0]
        Aa = np.block([[A, B @ Cds], [np.zeros((q, n)), Ads]])
        Ba = np.concatenate([B[:, 0], np.zeros(q)])
        Ca = np.concatenate([Cm[0], np.zeros(q)])
        d_row = np.concatenate([np.zeros(n), Cds[0]])
        return cls(Aa, Ba, Ca, H, n, d_row, "disturbance_state")

    def to_dict(self) -> dict:
        return {"A": _arr(self.A), "B": _arr(self.B), "C": _arr(self.C), "H": _arr(self.H),
                "n_x": self.n_x, "d_row": _arr(self.d_row), "kind": self.kind}


@dataclass(frozen=True)
class DvscController:
    """The DVSC law of eq. (2.33) on the design model ``(A, B)`` with hyperplane ``G``.

    ``switching="sat"`` uses ``sat(S/phi)`` (eq. 2.34, with the ERRATA's
    ``S < -phi``); ``"sgn"`` uses ``sgn(S)``.
    """

    A: np.ndarray
    B: np.ndarray
    G: np.ndarray
    K: float
    phi: float
    switching: Literal["sat", "sgn"] = "sat"

    def __post_init__(self):
        A = as_matrix(self.A, "controller A", square=True)
        n = A.shape[0]
        object.__setattr__(self, "A", A)
        object.__setattr__(self, "B", _col(self.B, "controller B", n))
        object.__setattr__(self, "G", _col(self.G, "controller G", n))
        object.__setattr__(self, "K", as_scalar(self.K, "K"))
        object.__setattr__(self, "phi", as_positive(self.phi, "phi"))
        if self.switching not in ("sat", "sgn"):
            raise InputError(f"switching must be 'sat' or 'sgn'; got {self.switching!r}")
        if self.GB == 0:
            raise InputError("G B must be nonzero (the DVSC law divides by it)")

    @property
    def n(self) -> int:
        return self.A.shape[0]

    @property
    def GB(self) -> float:
        return float(self.G @ self.B)

    @property
    def G_IA(self) -> np.ndarray:
        """``G (I - A)``."""
        return self.G - self.G @ self.A

    @property
    def F(self) -> np.ndarray:
        """Equivalent linear feedback inside the layer, eq. (4.2): ``G (A - (1 - K/phi) I) / (G B)``."""
        return (self.G @ self.A - (1.0 - self.K / self.phi) * self.G) / self.GB

    @classmethod
    def from_design(cls, design: Any, A: Any, B: Any, *, K: float, phi: float,
                    switching: Literal["sat", "sgn"] = "sat") -> "DvscController":
        """From any object with a ``G`` attribute (e.g. H3's ``HyperplaneDesign``)."""
        return cls(A, B, np.asarray(design.G, float).ravel(), K, phi, switching)

    def to_dict(self) -> dict:
        return {"A": _arr(self.A), "B": _arr(self.B), "G": _arr(self.G), "K": self.K, "phi": self.phi,
                "switching": self.switching}
