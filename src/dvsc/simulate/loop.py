"""Building blocks of the simulated loop: plant, observer, DVSC law, linear controller, fixed blocks.

All are frozen dataclasses of plain float arrays, so the engine does not
depend on how they were designed::

    plant       x(k+1) = A x + B (u + d),   y = C x               (single input, single output)
    observer    xi(k+1) = (Ao - Ho Co) xi + Bo u + Ho y_meas      (eq. 2.28)
                x_hat = xi[:n_x],  d_hat = d_row @ xi
    DVSC law    u_c = (1/GB) [G (I - A) x_hat + G dx_d + K sat(S_hat/phi)]   (eq. 2.33)
                S_hat = G (x_d - x_hat),  u = u_c - d_hat (feedforward on) or u_c
    linear      z(k+1) = Ak z + Bk e,  u = Ck z + Dk e,  e = r - y_meas   (e.g. PID + notch)
    block       w(k+1) = Ab w + Bb s,  s_out = Cb w + Db s               (any discrete SISO LTI)

Systems may be given as matrices or as python-control ``StateSpace`` /
``TransferFunction`` objects (:func:`dvsc._validate.as_system`).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any, ClassVar, Literal

import numpy as np

from .._validate import SystemData, as_matrix, as_positive, as_system, as_vector, is_system, positive_int
from ..design.control_law import dvsc_law_terms
from ..errors import DimensionError, InputError

__all__ = ["Plant", "Observer", "DvscController", "LinearController", "LtiBlock", "as_plant"]


def _col(x: Any, name: str, n: int) -> np.ndarray:
    """A real vector of ``n`` entries (a row or column matrix is accepted); text and complex refused."""
    v = as_vector(x, name)
    if v.size != n:
        raise DimensionError(f"{name} must have {n} entries (one per state); got {v.size}")
    return v


def _siso(sys_or_A: Any, B: Any, C: Any, D: Any, *, dt: float | None, name: str) -> SystemData:
    """A discrete single-input single-output system through :func:`as_system`."""
    if isinstance(sys_or_A, SystemData):
        s = sys_or_A
    else:
        if B is not None and np.ndim(B) == 1 and np.ndim(sys_or_A) == 2 and np.shape(B)[0] == np.shape(sys_or_A)[0]:
            B = np.reshape(as_vector(B, f"{name} B"), (-1, 1))  # a vector of n entries is the input column
        s = as_system(sys_or_A, B, C, D, dt=dt, name=name, domain="any")
    if s.B.shape[1] != 1 or s.C.shape[0] != 1:
        raise DimensionError(f"{name} must be single-input single-output; got B {s.B.shape}, C {s.C.shape}")
    return s


@dataclass(frozen=True)
class Plant:
    """Simulated discrete plant ``x(k+1) = A x + B (u + d)``, ``y = C x`` (single input and output).

    Parameters
    ----------
    A, B, C : array_like
        Plant matrices at the controller rate (``B`` and ``C`` as vectors of
        ``n`` entries, or as a column / row).
    B_sub : array_like, optional
        ``(rate, n)``: the input-disturbance vectors of a plant built with
        :meth:`multirate` (``B_j = Af^(rate-1-j) Bf``); ``None`` for a
        single-rate plant.
    dt : float, optional
        Sample time (s) of ``A, B, C`` when known.
    A_fast : array_like, optional
        ``Af`` of a :meth:`multirate` plant: the reference loop then steps the
        fast model (an independent check of the ``B_sub`` formula); without it
        the reference uses ``B_sub`` as the kernels do.

    Raises
    ------
    InputError, DimensionError
        Non-numeric, complex or non-finite entries; shapes that do not fit.

    Examples
    --------
    >>> p = Plant([[1.0, 0.01], [0.0, 1.0]], [5e-5, 0.01], [1.0, 0.0])
    >>> p.n, p.rate
    (2, 1)
    """

    A: np.ndarray
    B: np.ndarray  # (n,)
    C: np.ndarray  # (n,)
    B_sub: np.ndarray | None = None
    dt: float | None = None
    A_fast: np.ndarray | None = None

    def __post_init__(self):
        A = as_matrix(self.A, "plant A", square=True)
        n = A.shape[0]
        object.__setattr__(self, "A", A)
        object.__setattr__(self, "B", _col(self.B, "plant B", n))
        object.__setattr__(self, "C", _col(self.C, "plant C", n))
        if self.B_sub is not None:
            bs = as_matrix(self.B_sub, "plant B_sub", shape=(None, n))
            object.__setattr__(self, "B_sub", bs)
        if self.dt is not None:
            object.__setattr__(self, "dt", as_positive(self.dt, "plant dt"))
        if self.A_fast is not None and self.B_sub is None:
            raise InputError("A_fast belongs to a multirate plant: give B_sub too (or build it with Plant.multirate)")
        if self.A_fast is not None:
            object.__setattr__(self, "A_fast", as_matrix(self.A_fast, "plant A_fast", shape=(n, n)))

    @property
    def n(self) -> int:
        """Number of states."""
        return self.A.shape[0]

    @property
    def rate(self) -> int:
        """Input-disturbance samples per controller period (1 unless built by :meth:`multirate`)."""
        return 1 if self.B_sub is None else int(self.B_sub.shape[0])

    @classmethod
    def multirate(cls, Af: Any, Bf: Any, C: Any, rate: int, *, dt: float | None = None) -> "Plant":
        """Plant at the controller rate from its model at ``rate`` times that rate.

        With ``u`` held over the controller period and an input disturbance
        ``d_j`` held over sub-period ``j``, exactly::

            x(k+1) = Af^rate x(k) + (sum_j B_j) u(k) + sum_j B_j d_j(k),   B_j = Af^(rate-1-j) Bf

        Parameters
        ----------
        Af, Bf, C : array_like
            Fast-rate model (sample time ``ts / rate``).
        rate : int
            Integer ratio of the rates (>= 1).
        dt : float, optional
            Controller sample time ``ts`` (s).

        Returns
        -------
        Plant

        Raises
        ------
        InputError
            ``rate`` not a positive int.

        Examples
        --------
        >>> p = Plant.multirate([[1.0, 0.005], [0.0, 1.0]], [1.25e-5, 0.005], [1.0, 0.0], 2)
        >>> p.rate, float(p.A[0, 1])
        (2, 0.01)
        """
        rate = positive_int(rate, "rate")
        Af = as_matrix(Af, "Af", square=True)
        n = Af.shape[0]
        Bf = _col(Bf, "Bf", n)[:, None]
        rows = [Bf[:, 0]]
        for _ in range(int(rate) - 1):
            rows.append(Af @ rows[-1])
        B_sub = np.array(rows[::-1])  # row j = Af^(rate-1-j) Bf
        A = np.linalg.matrix_power(Af, int(rate))
        return cls(A, B_sub.sum(axis=0), _col(C, "plant C", n), B_sub, dt, Af)

    @classmethod
    def from_system(cls, sys: Any, *, ts: float | None = None, rate: int = 1) -> "Plant":
        """A plant from a discrete ``control.StateSpace`` / ``TransferFunction``.

        With ``rate > 1`` the system is the fast-rate model (sample time
        ``ts / rate``) and the result is :meth:`multirate`.

        Parameters
        ----------
        sys : StateSpace or TransferFunction
            Discrete, single input and output, ``D = 0``.
        ts : float, optional
            Controller sample time; must agree with ``sys.dt * rate``.
        rate : int

        Returns
        -------
        Plant

        Raises
        ------
        InputError
            A continuous system, ``D != 0``, or a ``ts`` contradicting ``sys.dt``.

        Examples
        --------
        >>> import control
        >>> Plant.from_system(control.ss([[1.0]], [[0.1]], [[1.0]], [[0.0]], 0.1)).dt
        0.1
        """
        rate = positive_int(rate, "rate")
        fast_dt = None if ts is None else as_positive(ts, "ts") / int(rate)
        s = as_system(sys, dt=fast_dt, name="plant", domain="discrete")
        if s.B.shape[1] != 1 or s.C.shape[0] != 1:
            raise DimensionError(f"plant must be single-input single-output; got B {s.B.shape}, C {s.C.shape}")
        if np.any(s.D != 0):
            raise InputError("plant must have D = 0 (the loop has no direct feedthrough)")
        if rate == 1:
            return cls(s.A, s.B[:, 0], s.C[0], None, s.dt)
        return cls.multirate(s.A, s.B, s.C[0], int(rate), dt=s.dt * int(rate))

    def to_dict(self) -> dict:
        """JSON-ready matrices."""
        out = {"A": self.A.tolist(), "B": self.B.tolist(), "C": self.C.tolist(), "dt": self.dt}
        if self.B_sub is not None:
            out["B_sub"] = self.B_sub.tolist()
            out["A_fast"] = self.A_fast.tolist()
        return out


def as_plant(plant: Any, *, ts: float | None = None) -> tuple[Plant, float | None]:
    """``(Plant, dt)`` from a :class:`Plant`, a tuple ``(A, B, C)`` or a discrete ``control.StateSpace``.

    Parameters
    ----------
    plant : Plant, tuple or StateSpace / TransferFunction
    ts : float, optional
        The simulation's sample time; a system's (or Plant's) own ``dt`` must agree.

    Returns
    -------
    (Plant, float or None)
        The plant and its sample time when it carries one.

    Raises
    ------
    InputError
        Anything else, a continuous system, or a contradicting ``ts``.

    Examples
    --------
    >>> p, dt = as_plant(([[1.0]], [0.5], [1.0]))
    >>> p.n, dt
    (1, None)
    """
    if isinstance(plant, Plant):
        if ts is not None and plant.dt is not None and abs(as_positive(ts, "ts") - plant.dt) > _DT_REL * plant.dt:
            raise InputError(f"ts={ts} contradicts the plant's dt={plant.dt}")
        return plant, plant.dt
    if isinstance(plant, tuple) and len(plant) in (3, 4):
        if len(plant) == 4 and np.any(as_matrix(plant[3], "plant D") != 0):
            raise InputError("plant must have D = 0 (the loop has no direct feedthrough)")
        return Plant(plant[0], plant[1], plant[2]), None
    if is_system(plant):
        p = Plant.from_system(plant, ts=ts)
        return p, p.dt
    raise InputError("plant must be a Plant, a tuple (A, B, C) or a discrete control.StateSpace; "
                     f"got {type(plant).__name__}")


#: Relative agreement required between a given ``ts`` and a system's own ``dt``
#: (as :func:`dvsc._validate.as_system` checks it: equal to rounding of a decimal value).
_DT_REL = 1e-12


@dataclass(frozen=True)
class Observer:
    """Prediction (eq. 2.28) or current (eqs. 3.22-3.23) observer on the plant or an augmented model.

    Prediction: ``xi(k+1) = A xi + B u + H (y - C xi)``, ``x_est = xi``. Current:
    ``x_est = xi + M (y - C xi)``, ``xi(k+1) = A x_est + B u`` (``xi`` the predicted
    estimate; the law uses ``x_est``). ``x_hat = x_est[:n_x]``, ``d_hat = d_row @ x_est``.
    Build one with :meth:`plant`, :meth:`bias` or :meth:`disturbance_state` (then
    ``dataclasses.replace(o, form="current", M=M)`` with ``H = A M``), or from matrices.

    Parameters
    ----------
    A, B, C, H : array_like
        Observer model (``m`` states) and gain.
    n_x : int
        How many leading states estimate the plant (1..m).
    d_row : array_like
        ``d_hat = d_row @ xi`` (zeros: no disturbance estimate).
    kind : str
        A label (``"plant"``, ``"bias"``, ``"disturbance_state"``, ``"custom"``).
    form : {"prediction", "current"}
    M : array_like, optional
        Current-estimator gain (``form="current"`` only; ``H`` must then be ``A M``).

    Raises
    ------
    InputError, DimensionError

    Examples
    --------
    >>> o = Observer.plant([[1.0]], [[0.5]], [[1.0]], [0.4])
    >>> o.m, float(o.A_obs[0, 0])
    (1, 0.6)
    """

    A: np.ndarray
    B: np.ndarray
    C: np.ndarray
    H: np.ndarray
    n_x: int
    d_row: np.ndarray
    kind: str = "custom"
    form: Literal["prediction", "current"] = "prediction"
    M: Any = None

    def __post_init__(self):
        A = as_matrix(self.A, "observer A", square=True)
        m = A.shape[0]
        object.__setattr__(self, "A", A)
        object.__setattr__(self, "B", _col(self.B, "observer B", m))
        object.__setattr__(self, "C", _col(self.C, "observer C", m))
        object.__setattr__(self, "H", _col(self.H, "observer H", m))
        object.__setattr__(self, "d_row", _col(self.d_row, "observer d_row", m))
        n_x = positive_int(self.n_x, "observer n_x")
        if n_x > m:
            raise InputError(f"observer n_x must be an int in 1..{m}; got {n_x}")
        object.__setattr__(self, "n_x", n_x)
        if self.form not in ("prediction", "current") or (self.M is None) != (self.form == "prediction"):
            raise InputError(f"observer form must be 'prediction' (no M) or 'current' (with M); got {self.form!r}")
        if self.M is not None:
            M = _col(self.M, "observer M", m)
            if np.any(np.abs(self.H - A @ M) > 1e-12 * (np.abs(A) @ np.abs(M))):  # the prediction gain of eq. 3.23
                raise InputError("a current-form observer's H must be A M")
            object.__setattr__(self, "M", M)

    @property
    def m(self) -> int:
        """Number of observer states."""
        return self.A.shape[0]

    @property
    def A_obs(self) -> np.ndarray:
        """``A - H C``, the observer error dynamics."""
        return self.A - np.outer(self.H, self.C)

    @property
    def poles(self) -> np.ndarray:
        """Eigenvalues of :attr:`A_obs`."""
        return np.linalg.eigvals(self.A_obs)

    @staticmethod
    def _model(sys_or_A: Any, B: Any, C: Any, name: str) -> SystemData:
        return _siso(sys_or_A, B, C, None, dt=None, name=name)

    @classmethod
    def plant(cls, A: Any, B: Any = None, C: Any = None, H: Any = None) -> "Observer":
        """Observer on the plant alone (no disturbance estimate, ``d_hat = 0``).

        ``Observer.plant(A, B, C, H)`` or ``Observer.plant(sys, H)`` with a
        ``control.StateSpace`` model.

        Examples
        --------
        >>> import control
        >>> Observer.plant(control.ss([[1.0]], [[0.5]], [[1.0]], [[0.0]], 0.1), [0.4]).kind
        'plant'
        """
        if H is None and C is None and B is not None and is_system(A):
            A, B, C, H = A, None, None, B
        s = cls._model(A, B, C, "observer model")
        n = s.A.shape[0]
        return cls(s.A, s.B[:, 0], s.C[0], H, n, np.zeros(n), "plant")

    @classmethod
    def bias(cls, A: Any, B: Any = None, C: Any = None, H: Any = None) -> "Observer":
        """Bias estimator, eqs. (2.26-2.28): ``xi = [x; d]``, ``d(k+1) = d(k)``; ``H`` has n+1 entries.

        Examples
        --------
        >>> Observer.bias([[1.0]], [[0.5]], [[1.0]], [0.5, 0.1]).m
        2
        """
        if H is None and C is None and B is not None and is_system(A):
            A, B, C, H = A, None, None, B
        s = cls._model(A, B, C, "observer model")
        A, B, Cm = s.A, s.B, s.C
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

        Examples
        --------
        >>> Observer.disturbance_state([[1.0]], [[0.5]], [[1.0]], [[0.9]], [[1.0]], [0.5, 0.1]).m
        2
        """
        s = cls._model(A, B, C, "observer model")
        A, B, Cm = s.A, s.B, s.C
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
        """JSON-ready matrices."""
        return {"A": self.A.tolist(), "B": self.B.tolist(), "C": self.C.tolist(), "H": self.H.tolist(),
                "n_x": self.n_x, "d_row": self.d_row.tolist(), "kind": self.kind,
                **({} if self.M is None else {"form": self.form, "M": self.M.tolist()})}


@dataclass(frozen=True)
class DvscController:
    """The DVSC law of eq. (2.33) on the design model ``(A, B)`` with hyperplane ``G``.

    Parameters
    ----------
    A, B : array_like
        Design model (``n`` states, one input).
    G : array_like
        Hyperplane row (``n`` real entries).
    K : float
        Switching gain (> 0, as :func:`dvsc.design.dvsc_law` requires).
    phi : float
        Boundary-layer width (> 0).
    switching : {"sat", "sgn"}
        ``sat(S/phi)`` (eq. 2.34, with the ERRATA's ``S < -phi``) or ``sgn(S)``.

    Raises
    ------
    InputError
        Complex or text entries, ``K <= 0``, ``phi <= 0``, or ``G B`` zero to
        rounding (the rule of :func:`dvsc.design.dvsc_law_terms`).

    Examples
    --------
    >>> c = DvscController([[1.0, 0.01], [0.0, 1.0]], [5e-5, 0.01], [10.0, 1.0], K=0.025, phi=0.05)
    >>> round(c.GB, 6)
    0.0105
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
        object.__setattr__(self, "K", as_positive(self.K, "K"))
        object.__setattr__(self, "phi", as_positive(self.phi, "phi"))
        if self.switching not in ("sat", "sgn"):
            raise InputError(f"switching must be 'sat' or 'sgn'; got {self.switching!r}")
        dvsc_law_terms(A, self.B[:, None], self.G)  # the G B rule of dvsc_law (zero to rounding is refused)

    @property
    def n(self) -> int:
        """Number of model states."""
        return self.A.shape[0]

    @property
    def GB(self) -> float:
        """``G B``."""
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
        """From any object with a ``G`` attribute (e.g. a ``HyperplaneDesign``).

        Examples
        --------
        >>> from types import SimpleNamespace
        >>> DvscController.from_design(SimpleNamespace(G=[1.0]), [[1.0]], [0.5], K=0.1, phi=0.2).GB
        0.5
        """
        return cls(A, B, as_vector(design.G, "design.G"), K, phi, switching)

    def to_dict(self) -> dict:
        """JSON-ready parameters."""
        return {"A": self.A.tolist(), "B": self.B.tolist(), "G": self.G.tolist(), "K": self.K, "phi": self.phi,
                "switching": self.switching}


@dataclass(frozen=True)
class LtiBlock:
    """A fixed discrete SISO block ``w(k+1) = A w + B s``, ``out = C w + D s`` (notch, filter, delay).

    Parameters
    ----------
    A, B, C, D : array_like or a python-control system
        ``LtiBlock(sys)`` with a discrete ``StateSpace`` / ``TransferFunction``,
        or the matrices (``A`` may be 0x0 for a static gain: pass ``A=None``).
    dt : float, optional
        Sample time of the block; must equal the loop's when given.
    name : str
        Used in messages.

    Raises
    ------
    InputError, DimensionError
        A continuous system, shapes that do not fit, non-real entries.

    Examples
    --------
    >>> import control
    >>> b = LtiBlock(control.tf([1.0, 0.0], [1.0, -0.5], 1e-4))
    >>> b.order, b.dc_gain()
    (1, 2.0)
    """

    A: Any
    B: Any = None
    C: Any = None
    D: Any = None
    dt: float | None = None
    name: str = "block"
    kind: ClassVar[str] = "block"

    def __post_init__(self):
        if self.A is None:  # a static gain D
            d = as_matrix(self.D if self.D is not None else 1.0, f"{self.name} D", shape=(1, 1))
            arrs = (np.zeros((0, 0)), np.zeros((0, 1)), np.zeros((1, 0)), d)
            dt = None if self.dt is None else as_positive(self.dt, f"{self.name} dt")
        else:
            s = _siso(self.A, self.B, self.C, self.D, dt=self.dt, name=self.name)
            if is_system(self.A) and s.dt is None:
                raise InputError(f"{self.name} must be a discrete system (dt > 0); discretize it first")
            arrs, dt = (s.A, s.B, s.C, s.D), s.dt
        for k, v in zip("ABCD", arrs):
            object.__setattr__(self, k, np.ascontiguousarray(v, float))
        object.__setattr__(self, "dt", dt)

    @property
    def order(self) -> int:
        """Number of states."""
        return self.A.shape[0]

    def dc_gain(self) -> float:
        """``C (I - A)^-1 B + D`` (raises :class:`InputError` for a pole at z = 1)."""
        if self.order == 0:
            return float(self.D[0, 0])
        M = np.eye(self.order) - self.A
        if np.linalg.matrix_rank(M) < self.order:
            raise InputError(f"{self.name} has a pole at z = 1 (no finite DC gain)")
        return float((self.C @ np.linalg.solve(M, self.B) + self.D)[0, 0])

    def to_dict(self) -> dict:
        """JSON-ready matrices."""
        return {"A": self.A.tolist(), "B": self.B.tolist(), "C": self.C.tolist(), "D": self.D.tolist(),
                "dt": self.dt, "name": self.name}


@dataclass(frozen=True)
class LinearController(LtiBlock):
    """A linear controller from the measured error ``e = r - y_meas`` to the plant input (e.g. PID + notch).

    ``z(k+1) = A z + B e``, ``u = C z + D e``; sign convention: positive
    ``e`` when the position is below the reference (negative feedback).

    Parameters
    ----------
    A, B, C, D : array_like or a python-control system
        As :class:`LtiBlock` (a discrete ``StateSpace`` / ``TransferFunction``, or matrices).
    dt : float, optional
    name : str

    Raises
    ------
    InputError, DimensionError

    Examples
    --------
    >>> import control
    >>> LinearController(control.ss([[0.5]], [[1.0]], [[0.2]], [[1.5]], 1e-4)).order
    1
    """

    name: str = "controller"
    kind: ClassVar[str] = "linear"
