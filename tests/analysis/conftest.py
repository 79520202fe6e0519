"""Shared references for the analysis tests: responses in 50-digit arithmetic (mpmath)."""

from __future__ import annotations

import numpy as np
import pytest


def _mp_loop(A, B, C, omega, dt, dps):
    """Yield ``C (zI - A)^{-1} B`` as an mpmath matrix per frequency (the doubles taken as exact data)."""
    mp = pytest.importorskip("mpmath")
    A, B, C = (np.asarray(x, dtype=float) for x in (A, B, C))
    n, m = A.shape[0], B.shape[1]
    Am = mp.matrix(A.tolist())
    Bc = [mp.matrix(B[:, c].tolist()) for c in range(m)]
    Cm = mp.matrix(C.tolist())
    for wk in omega:
        jw = mp.mpc(0, mp.mpf(float(wk)))
        z = jw if dt is None else mp.exp(jw * mp.mpf(float(dt)))
        M = z * mp.eye(n) - Am
        cols = [Cm * mp.lu_solve(M, b) for b in Bc]
        yield mp.matrix([[cols[c][a] for c in range(m)] for a in range(C.shape[0])])


def _mp_response(A, B, C, omega, dt, dps=50):
    """``C (zI - A)^{-1} B`` (``z = exp(j w dt)``, or ``s = j w`` for ``dt=None``), (nw, p, m) complex."""
    mp = pytest.importorskip("mpmath")
    with mp.workdps(dps):
        return np.array([[[complex(G[a, c]) for c in range(G.cols)] for a in range(G.rows)]
                         for G in _mp_loop(A, B, C, omega, dt, dps)])


def _mp_sigma(A, B, C, omega, dt, dps=50):
    """Singular values (descending) of the response for 1x1 and 2x2 systems, computed in ``dps`` digits."""
    mp = pytest.importorskip("mpmath")
    out = []
    with mp.workdps(dps):
        for G in _mp_loop(A, B, C, omega, dt, dps):
            if (G.rows, G.cols) == (1, 1):
                out.append([float(abs(G[0, 0]))])
                continue
            assert (G.rows, G.cols) == (2, 2)
            g11, g12, g21, g22 = G[0, 0], G[0, 1], G[1, 0], G[1, 1]
            a = abs(g11) ** 2 + abs(g21) ** 2
            d = abs(g12) ** 2 + abs(g22) ** 2
            b = abs(mp.conj(g11) * g12 + mp.conj(g21) * g22)
            smax = mp.sqrt((a + d + mp.sqrt((a - d) ** 2 + 4 * b**2)) / 2)
            out.append([float(smax), float(abs(g11 * g22 - g12 * g21) / smax)])
    return np.array(out)


@pytest.fixture(scope="session")
def mp_response():
    return _mp_response


@pytest.fixture(scope="session")
def mp_sigma():
    return _mp_sigma
