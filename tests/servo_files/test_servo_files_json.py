"""The closed loops rebuilt from design.json's exported matrices alone (numpy, scipy) give the same poles and PES.

Everything the rebuild uses comes from ``design.json``: the plant (A, B, C, D at ts), each controller's
state space (DVSC: from the measured position y to [u, S, d_hat]; baseline: from e = r - y_m to u) and
the disturbance models (harmonics, PSD table, discrete noise models driven by unit white noise).
"""

from __future__ import annotations

import numpy as np
import pytest

#: The PSD share is an integral on a grid (rebuild: 400k linear points; dvsc: its own grid plus pole points).
PSD_RTOL = 2e-3


def _loop(doc: dict, name: str):
    """Closed loop ``z(k+1) = Acl z + Bcl [d_in, d_out, n]``, output pes = y + d_out + n (r = 0)."""
    p = {k: np.atleast_2d(np.array(doc["servo"]["plant"][k], float)) for k in "ABCD"}
    k = doc["servo"]["controllers"][name]
    Ak, Bk, Ck, Dk = (np.atleast_2d(np.array(k[x], float)) for x in "ABCD")
    if k["kind"] == "dvsc":  # u = Ck[0] z + Dk[0] y_m
        Bk, Ck, Dk = Bk[:, :1], Ck[:1], Dk[:1, :1]
    else:  # u = C z + D e, e = -y_m
        Bk, Dk = -Bk, -Dk
    A, B, C = p["A"], p["B"], p["C"]
    m = Ak.shape[0]
    # y_m = C x + d_out + n;  u = Ck z + Dk y_m;  x' = A x + B (u + d_in);  z' = Ak z + Bk y_m
    Acl = np.block([[A + B @ Dk @ C, B @ Ck], [Bk @ C, Ak]])
    E = np.hstack([np.ones((1, 1)), np.ones((1, 1))])  # y_m from [d_out, n]
    Bcl = np.hstack([np.vstack([B, np.zeros((m, 1))]), np.vstack([B @ Dk @ E, Bk @ E])])  # columns d_in, d_out, n
    Ccl = np.hstack([C, np.zeros((1, m))])
    Dcl = np.array([[0.0, 1.0, 1.0]])
    return Acl, Bcl, Ccl, Dcl, float(doc["servo"]["plant"]["ts"])


def _resp(A, b, c, d, f, ts):
    z = np.exp(2j * np.pi * np.asarray(f) * ts)
    out = []
    for i in range(0, z.size, 4000):
        zz = z[i:i + 4000]
        X = np.linalg.solve(zz[:, None, None] * np.eye(A.shape[0]) - A, np.broadcast_to(b, (zz.size,) + b.shape))
        out.append((c @ X)[:, 0, 0] + d)
    return np.concatenate(out)


@pytest.mark.parametrize("name", ["DVSC", "PID+notch"])
def test_rebuilt_loop_has_the_same_poles_and_pes(design_doc, name):
    sv = design_doc["servo"]
    Acl, Bcl, Ccl, Dcl, ts = _loop(design_doc, name)
    poles = np.linalg.eigvals(Acl)
    ref = np.array(sv["nominal_loops"][name]["poles_real"]) + 1j * np.array(sv["nominal_loops"][name]["poles_imag"])
    assert poles.size == ref.size
    key = lambda z: (round(abs(z), 9), round(np.angle(z), 6))  # noqa: E731
    np.testing.assert_allclose(sorted(poles, key=key), sorted(ref, key=key), rtol=1e-7, atol=1e-9)
    assert max(abs(poles)) < 1 and sv["nominal_loops"][name]["stable"]
    row = sv["family"]["rows"][name][0]
    shares = {s["name"]: s["variance"] for s in row["shares"]}
    col = {"input": 0, "output": 1, "sensor": 2}
    got = {}
    for d in sv["disturbance_models"]:
        j = col[d["where"]]
        b, dd = Bcl[:, [j]], Dcl[0, j]
        if d["kind"] == "harmonic":
            T = _resp(Acl, b, Ccl, dd, d["frequencies_hz"], ts)
            got[d["name"]] = float(np.sum((np.array(d["amplitudes"]) * np.abs(T)) ** 2) / 2)
        elif d["kind"] == "psd":
            f = np.linspace(d["freq_hz"][0], min(d["freq_hz"][-1], 0.5 / ts), 400_001)
            S = np.interp(f, d["freq_hz"], d["psd"])
            got[d["name"]] = float(np.trapezoid(np.abs(_resp(Acl, b, Ccl, dd, f, ts)) ** 2 * S, f))
        else:  # discrete shaping model driven by unit white noise at ts, in series with the loop:
            # the variance is the energy of the impulse response (summed until it has decayed)
            Aw = np.atleast_2d(np.array(d["A"], float)) if np.size(d["A"]) else np.zeros((0, 0))
            q = Aw.shape[0]
            Bw = np.array(d["B"], float).reshape(q, -1) if q else np.zeros((0, np.array(d["D"]).shape[-1]))
            Cw = np.array(d["C"], float).reshape(1, q) if q else np.zeros((1, 0))
            Dw = np.array(d["D"], float).reshape(1, -1)
            Aa = np.block([[Acl, b @ Cw], [np.zeros((q, Acl.shape[0])), Aw]])
            Ba = np.vstack([b @ Dw, Bw])
            Ca = np.hstack([Ccl, dd * Cw])
            x, energy = Ba.copy(), float(np.sum((dd * Dw) ** 2))
            for _ in range(400_000):
                h = Ca @ x
                energy += float(np.sum(h * h))
                x = Aa @ x
                if np.max(np.abs(x)) < 1e-20 * np.max(np.abs(Ba)):
                    break
            got[d["name"]] = energy
    for nm, v in got.items():
        rel = PSD_RTOL if nm == "disk flutter" else 1e-7
        assert v == pytest.approx(shares[nm], rel=rel), nm
    models = sum(got.values())
    assert 3 * np.sqrt(models) == pytest.approx(3 * np.sqrt(row["rms_rro"] ** 2 + row["sigma_nrro"] ** 2), rel=1e-3)
