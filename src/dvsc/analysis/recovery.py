"""Recovery error of a model-based compensator loop (Lemmas 3.3 / 4.1, Theorems 3.1 / 4.1).

For recovery at the plant output the compensator loop ``G K`` should
approximate the target filter loop ``C Phi H``. The recovery error matrix is

    E_o = C Phi H - G K                                   (eqs. 3.25, 4.7)
        = Gamma (I + M_o)^{-1} M_o,   Gamma = I + C Phi H (eqs. 3.26, 4.10)
    M_o = C (sI - A + BF)^{-1} H                          (eq. 3.27)

and the modal form of ``M_o`` (:mod:`dvsc.analysis.modal`, eqs. 3.43/4.20)
says which modes keep it from vanishing.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any, Literal

import numpy as np

from .._result import Result
from ..errors import DesignError, DimensionError, InputError
from ..lti.freqresp import as_omega, freqresp, singular_values
from ._common import DT_REQUIRED, db, jsonable
from .loops import check_ltr, compensator_loop_batch, compensator_loop, plant_args, target_loop
from .modal import DEFECT_TOL, ModalResidues, modal_residues
from .responses import LoopResponse, inverse_stack

__all__ = ["ModalResidues", "modal_residues", "RecoveryResult", "recovery_error"]


@dataclass(frozen=True, repr=False)
class RecoveryResult(Result):
    """Recovery error of one design over frequency (Lemma 3.3 / 4.1).

    Attributes
    ----------
    omega : ndarray (nw,)
    dt : float or None
    target, compensator : LoopResponse
        ``C Phi H`` and ``G K``.
    E, M : ndarray (nw, p, p), complex
        ``E_o`` and ``M_o = C (sI - A + BF)^{-1} H`` (eq. 3.27). ``E`` is
        evaluated as ``Gamma (I + M_o)^{-1} M_o`` (eq. 3.26), which keeps its
        digits when recovery is good: the definition ``C Phi H - G K``
        (eq. 3.25) subtracts two nearly equal loops and, with cheap-control
        gains of size ``1/sqrt(rho)``, loses up to ``|F|`` times round-off.
    E_direct : ndarray (nw, p, p), complex
        ``C Phi H - G K`` as defined (eq. 3.25).
    sigma_E, sigma_M : ndarray (nw, p)
        Singular values of ``E`` and ``M``.
    identity_error : float or None
        ``max_w |E_direct - E| / (|Gamma| |(I + M_o)^{-1} M_o|)`` (2-norms):
        how well eq. 3.26 holds numerically (round-off level for well
        conditioned designs; it grows like ``|F| eps`` as ``rho -> 0``).
        None when no grid point is finite (every frequency on a pole).
    residues : ModalResidues or None
        Modal form of ``M_o`` (None if skipped because ``A - BF`` is defective).
    modal_error : float or None
        ``max_w |M_o - sum_i R_i/(s - lambda_i)| / max_w |M_o|``.
    nyquist : float or None
        ``pi / dt`` (discrete) or None.
    target_crossover, compensator_crossover : float or None
        Lowest 0 dB crossing of ``sigma_max`` of each loop (rad/s); None when
        the loop does not cross 0 dB on the grid.
    max_error_db_below_crossover, max_error_db_below_nyquist : float or None
        ``max 20 log10 sigma_max(E_o)`` over the grid points with
        ``w <= target_crossover`` and with ``w <= nyquist`` (the whole grid
        in continuous time); ``-inf`` for exact recovery; None (with the
        reason in ``notes``) when no grid point qualifies.
    max_relative_error_db_below_crossover : float or None
        The same for ``sigma_max(E_o) / sigma_max(C Phi H)``.
    defect_message : str or None
        Why residues were skipped.
    notes : tuple of str
        Why a figure is None (e.g. the target loop does not cross 0 dB on the grid).

    Examples
    --------
    >>> r = recovery_error([[1.0]], [[1.0]], [[1.0]], [[0.5]], [[0.1]], np.logspace(-2, 1.4, 30), dt=0.1)
    >>> round(r.target_crossover, 4), r.notes
    (1.0004, ())
    """

    _plot_kind = "recovery"

    omega: np.ndarray
    dt: float | None
    target: LoopResponse = field(repr=False)
    compensator: LoopResponse = field(repr=False)
    E: np.ndarray = field(repr=False)
    M: np.ndarray = field(repr=False)
    E_direct: np.ndarray = field(repr=False)
    sigma_E: np.ndarray = field(repr=False)
    sigma_M: np.ndarray = field(repr=False)
    identity_error: float | None
    residues: ModalResidues | None = field(repr=False)
    modal_error: float | None
    nyquist: float | None
    target_crossover: float | None
    compensator_crossover: float | None
    max_error_db_below_crossover: float | None
    max_error_db_below_nyquist: float | None
    max_relative_error_db_below_crossover: float | None
    defect_message: str | None = None
    notes: tuple[str, ...] = ()

    def summary(self) -> dict[str, Any]:
        """The scalar figures only."""
        return {
            "target_crossover": self.target_crossover,
            "compensator_crossover": self.compensator_crossover,
            "max_error_db_below_crossover": self.max_error_db_below_crossover,
            "max_error_db_below_nyquist": self.max_error_db_below_nyquist,
            "max_relative_error_db_below_crossover": self.max_relative_error_db_below_crossover,
            "identity_error": self.identity_error,
            "modal_error": self.modal_error,
            "nyquist": self.nyquist,
            "eigvec_condition": None if self.residues is None else self.residues.eigvec_condition,
            "defect_message": self.defect_message,
            "notes": list(self.notes),
        }

    def to_dict(self) -> dict[str, Any]:
        d = self.summary()
        d.update(
            {
                "omega": jsonable(self.omega),
                "dt": self.dt,
                "sigma_E_db": jsonable(db(self.sigma_E)),
                "sigma_M_db": jsonable(db(self.sigma_M)),
                "target": self.target.to_dict(),
                "compensator": self.compensator.to_dict(),
                "residues": None if self.residues is None else self.residues.to_dict(),
            }
        )
        return d


def _finite_max(x: np.ndarray) -> float | None:
    x = np.asarray(x, dtype=float)
    x = x[np.isfinite(x)]
    return float(x.max()) if x.size else None


def _masked_max_db(x: np.ndarray, mask: np.ndarray) -> float | None:
    v = _finite_max(x[mask]) if np.any(mask) else None
    return None if v is None else float(db(v))


def _identity_error(E_direct: np.ndarray, T: np.ndarray, IMinvM: np.ndarray) -> float | None:
    """How well eq. 3.26 holds: max relative difference between the definition and the identity."""
    eye = np.eye(T.shape[-1])
    with np.errstate(all="ignore"):
        num = np.linalg.norm(E_direct - (eye + T) @ IMinvM, ord=2, axis=(1, 2))
        den = np.linalg.norm(eye + T, ord=2, axis=(1, 2)) * np.linalg.norm(IMinvM, ord=2, axis=(1, 2))
        ratio = np.where(den > 0, num / np.where(den > 0, den, 1.0), num)
    return _finite_max(ratio)


def _modal_part(Acl, C, H, M, w, dt, on_defective, defect_tol):
    """(residues, modal_error, defect_message)."""
    try:
        residues = modal_residues(Acl, C, H, defect_tol=defect_tol)
    except DesignError as exc:
        if on_defective == "raise":
            raise
        return None, None, str(exc)
    Mm = residues.evaluate(w, dt=dt)
    with np.errstate(all="ignore"):
        scale = _finite_max(np.linalg.norm(M, ord=2, axis=(1, 2)))
        diff = _finite_max(np.linalg.norm(M - Mm, ord=2, axis=(1, 2)))
    if scale is None or diff is None:
        return residues, None, None
    return residues, (diff / scale if scale > 0 else 0.0), None


def _figures(w, sE, tgt, nyq):
    """The dB figures below crossover / Nyquist and notes on any that are not defined."""
    notes = []
    wc = tgt.crossover
    if wc is None:
        notes.append(
            f"the target loop does not cross 0 dB on the grid ({w.size} frequencies, "
            f"{w.min():.3g} to {w.max():.3g} rad/s), so the error below crossover is not defined; "
            "widen omega (or check dt: discrete matrices need dt)"
        )
        below_c = np.zeros(w.shape, dtype=bool)
    else:
        below_c = w <= wc
    below_n = w <= nyq if nyq is not None else np.ones(w.shape, dtype=bool)
    if not np.any(below_n):
        notes.append(f"no grid frequency is at or below the Nyquist frequency {nyq:.6g} rad/s")
    with np.errstate(all="ignore"):
        rel = sE[:, 0] / tgt.sigma_loop[:, 0]
    return (_masked_max_db(sE[:, 0], below_c), _masked_max_db(sE[:, 0], below_n),
            _masked_max_db(rel, below_c), tuple(notes))


def recovery_error(
    A: Any,
    B: Any,
    C: Any = None,
    F: Any = None,
    H: Any = None,
    omega: Any = None,
    *,
    dt: Any = DT_REQUIRED,
    on_defective: Literal["raise", "skip"] = "raise",
    defect_tol: float = DEFECT_TOL,
) -> RecoveryResult:
    """Recovery error matrix ``E_o`` and its summary figures (Lemma 3.3 / 4.1).

    Implements eqs. (3.25)-(3.27) and (4.7)-(4.10), with the modal residues
    of eqs. (3.43)/(4.20).

    Parameters
    ----------
    A, B, C : array_like
        Design plant; or pass a control system first:
        ``recovery_error(sys, F, H, omega)``.
    F : (m, n) array_like
        State feedback, ``u = -F x_hat`` (LQR gain, or ``F`` of eq. 4.2).
    H : (n, p) array_like
        Prediction-form observer gain (the target filter gain).
    omega : array_like
        Frequencies, rad/s (at least the span around the target crossover).
    dt : float or None
        Required with matrices: the sample time (s) of discrete matrices, or
        ``None`` for continuous ones (omitting it is an error: discrete data
        read as continuous give meaningless figures).
    on_defective : {"raise", "skip"}
        What to do if ``A - BF`` is defective: raise :class:`DesignError`
        (default) or return the result with ``residues=None`` and a
        ``defect_message``.
    defect_tol : float
        See :func:`dvsc.analysis.modal_residues`.

    Returns
    -------
    RecoveryResult
        Figures that the grid cannot define are None, with a note.

    Raises
    ------
    InputError
        ``dt`` omitted with plain matrices, bad data or options.
    DimensionError
        Shapes that do not fit, or stacks of gains.
    DesignError
        ``A - BF`` defective and ``on_defective="raise"``.

    Examples
    --------
    >>> r = recovery_error([[1.0]], [[1.0]], [[1.0]], [[0.5]], [[0.1]], np.logspace(-2, 1.4, 30), dt=0.1)
    >>> round(r.max_relative_error_db_below_crossover, 2)
    -12.89
    """
    A, B, C, F, H, omega, dt = plant_args(A, (B, C, F, H, omega), dt, needs_B=True)
    A, C, H, B, F = check_ltr(A, B, C, F, H)
    if H.ndim != 2 or F.ndim != 2:
        raise DimensionError("F and H must be single matrices")
    if on_defective not in ("raise", "skip"):
        raise InputError(f"on_defective must be 'raise' or 'skip'; got {on_defective!r}")
    w = as_omega(omega)
    eye = np.eye(C.shape[0])
    tgt = target_loop(A, C, H, w, dt=dt)
    comp = compensator_loop(A, B, C, F, H, w, dt=dt)
    E_direct = tgt.loop - compensator_loop_batch(A, B, C, F, H, w, dt=dt, method="product")
    Acl = A - B @ F
    M = freqresp(Acl, H, C, None, w, dt=dt)
    with np.errstate(all="ignore"):
        IMinvM = inverse_stack(eye + M) @ M
        E = (eye + tgt.loop) @ IMinvM
    sE, sM = singular_values(E), singular_values(M)
    residues, modal_err, msg = _modal_part(Acl, C, H, M, w, dt, on_defective, defect_tol)
    nyq = None if dt is None else float(np.pi / dt)
    below_c, below_n, rel_c, notes = _figures(w, sE, tgt, nyq)
    return RecoveryResult(
        omega=w, dt=dt, target=tgt, compensator=comp, E=E, M=M, E_direct=E_direct, sigma_E=sE, sigma_M=sM,
        identity_error=_identity_error(E_direct, tgt.loop, IMinvM), residues=residues, modal_error=modal_err,
        nyquist=nyq, target_crossover=tgt.crossover, compensator_crossover=comp.crossover,
        max_error_db_below_crossover=below_c, max_error_db_below_nyquist=below_n,
        max_relative_error_db_below_crossover=rel_c, defect_message=msg, notes=notes,
    )
