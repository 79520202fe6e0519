"""Thesis matrices for the LTI tests, written out directly from the thesis
(H2's dvsc.models may not exist yet; these fixtures keep tests/lti independent).

Sources: eq. 2.51 (Goh plant), listing C.1 (Chapter 5 disk drive, ERRATA
c = 1/9.7631e7, d = 1.5962e3 c), eq. 2.58 / listing A.2 (windage), Section
3.4.1 / listing B.1 (RPV, ERRATA: 2x6 C, row 4 of A = [0 0 1 0 0 0]).
"""

from __future__ import annotations

import numpy as np

from dvsc.lti import tf2ss

TS_DISK = 40e-6
TS_RPV = 1e-4


def goh():
    """Eq. 2.51 in controller canonical form (eqs. 2.52-2.55)."""
    return tf2ss([4.3817e10, 4.3247e15], [1.0, 1.5962e3, 9.7631e7, 0.0, 0.0])


def disk_drive():
    """Listing C.1 ``Acont``, ``Bcont``, ``Ccont`` (eqs. 5.3-5.5 with the ERRATA)."""
    mu, J, Kt, r = 1e-4, 5e-5, 1000.0, 2.0
    c = 1.0 / 9.7631e7
    d = 1.5962e3 * c
    A = np.array(
        [[0, 1, 0, 0], [0, 0, 1, 0], [0, 0, 0, 1], [0, -mu / (J * c), -1 / c, -d / c]], dtype=float
    )
    B = np.array([[0], [0], [0], [Kt * r / (J * c)]], dtype=float)
    C = np.array([[1.0, 0, 0, 0]])
    return A, B, C


def windage(f1=1.0, f2=1.0, z=1.0):
    """Eq. 2.58 with listing A.2 (Table 2.1 in Hz times 2 pi; Ka = wn1^2 wn2^2 / zwn1^2)."""
    wn1 = 600 * 2 * np.pi * f1
    zp1 = 0.008 * z
    zz1 = 0.2 * z
    zwn1 = 750 * 2 * np.pi * f1
    wn2 = 1200 * 2 * np.pi * f2
    zp2 = 0.006 * z
    Ka = wn1**2 * wn2**2 / zwn1**2
    num = Ka * np.array([1, 2 * zz1 * zwn1, zwn1**2])
    den = np.convolve([1, 2 * zp1 * wn1, wn1**2], [1, 2 * zp2 * wn2, wn2**2])
    return tf2ss(num, den)


def windage_mismatched():
    """Listing A.2 as printed: percent_f1 = 0.8, percent_f2 = 1.2, percent_z = 1.2."""
    return windage(0.8, 1.2, 1.2)


def rpv():
    """Section 3.4.1 RPV (listing B.1), continuous."""
    A = np.array(
        [
            [-0.02567, -36.6170, -18.8970, -32.0900, 3.2509, -0.76257],
            [9.257e-5, -1.8997, 0.98312, -7.256e-4, -0.1708, -4.965e-3],
            [0.012338, 11.720, -2.6316, 8.758e-4, -31.6040, 22.3960],
            [0, 0, 1, 0, 0, 0],
            [0, 0, 0, 0, -30.0, 0],
            [0, 0, 0, 0, 0, -30.0],
        ]
    )
    B = np.vstack([np.zeros((4, 2)), 30 * np.eye(2)])
    C = np.array([[0, 1.0, 0, 0, 0, 0], [0, 0, 0, 1.0, 0, 0]])
    return A, B, C


def rpv_augmented():
    """Listing B.1: Aaug = [zeros(2,8); B A], Baug = [eye(2); zeros(6,2)], Caug = [zeros(2,2) C]."""
    A, B, C = rpv()
    Aa = np.vstack([np.zeros((2, 8)), np.hstack([B, A])])
    Ba = np.vstack([np.eye(2), np.zeros((6, 2))])
    Ca = np.hstack([np.zeros((2, 2)), C])
    return Aa, Ba, Ca


def continuous_models():
    """name -> (A, B, ts) for every thesis model discretized in the thesis."""
    Ag, Bg, _, _ = goh()
    Ad, Bd, _ = disk_drive()
    Aw, Bw, _, _ = windage()
    Awm, Bwm, _, _ = windage_mismatched()
    Ar, Br, _ = rpv()
    Ara, Bra, _ = rpv_augmented()
    return {
        "goh": (Ag, Bg, TS_DISK),
        "disk_drive": (Ad, Bd, TS_DISK),
        "windage": (Aw, Bw, TS_DISK),
        "windage_mismatched": (Awm, Bwm, TS_DISK),
        "rpv": (Ar, Br, TS_RPV),
        "rpv_augmented": (Ara, Bra, TS_RPV),
    }
