"""Counter-based Gaussian streams shared by the compiled kernels and the numpy reference.

Why: the batched and single-trajectory kernels draw their noise *inside*
the closed-loop step (no noise array is ever materialised), and the numpy
reference implementation must reproduce exactly the same numbers. A
counter-based generator makes draw ``c`` of a stream a pure function of
``(stream, c)``, so it vectorises across trajectories in the kernel and
across draws in numpy.

Uniform 64-bit words: SplitMix64 in random-access form (Steele, Lea and
Flood, "Fast splittable pseudorandom number generators", OOPSLA 2014)::

    word(c) = mix64(base + gamma * (c + 1))          (uint64 arithmetic)

with a per-stream odd ``gamma`` (as in Java's SplittableRandom), so two
streams never overlap as shifted copies. Normals: the 256-layer ziggurat of
Marsaglia and Tsang (2000) in numpy's 52-bit form (one word per draw; the
fast path, taken 99.3 % of the time, is a table look-up and a multiply).
A rejected draw takes its extra uniforms from an auxiliary SplitMix64
stream ``mix64(mix64(base ^ AUX_SALT) + gamma (64 c + j + 1))``, j = 0, 1, ...,
so the slow path is a pure function of ``(stream, c)`` too.

Stream keys ``(base, gamma)`` come from a :class:`numpy.random.SeedSequence`
and a trajectory index (:func:`stream_keys`).

The compiled twin (:func:`dvsc.simulate._rng_jit.zig_normal`) lives in its
own module so that this one imports without numba. The integer part is
bit-exact in numpy and in the kernels; the normals
agree bit for bit on the fast path, and to the last bit of ``exp``/``log1p``
(libm) on the rare slow path.
"""

from __future__ import annotations

import math

import numpy as np

__all__ = ["WI", "KI", "FI", "stream_keys", "normals", "mix64"]

_M64 = (1 << 64) - 1
GOLDEN = 0x9E3779B97F4A7C15
MUL1 = 0xBF58476D1CE4E5B9
MUL2 = 0x94D049BB133111EB
AUX_SALT = 0x5851F42D4C957F2D
ZIG_R = 3.6541528853610088
M52 = (1 << 52) - 1


def _tables():
    """Marsaglia-Tsang ziggurat tables for f(x) = exp(-x^2/2), 256 layers, 52-bit uniforms."""
    r = ZIG_R
    f = lambda x: math.exp(-0.5 * x * x)  # noqa: E731
    v = r * f(r) + math.sqrt(math.pi / 2) * math.erfc(r / math.sqrt(2.0))  # area of each layer
    m1 = 2.0**52
    ki = np.zeros(256, np.uint64)
    wi = np.zeros(256)
    fi = np.zeros(256)
    dn = tn = r
    q = v / f(dn)
    ki[0] = np.uint64(int((dn / q) * m1))
    ki[1] = 0
    wi[0] = q / m1
    wi[255] = dn / m1
    fi[0] = 1.0
    fi[255] = f(dn)
    for i in range(254, 0, -1):
        dn = math.sqrt(-2.0 * math.log(v / dn + f(dn)))
        ki[i + 1] = np.uint64(int((dn / tn) * m1))
        tn = dn
        fi[i] = f(dn)
        wi[i] = dn / m1
    return wi, ki, fi


WI, KI, FI = _tables()
WI.setflags(write=False)
KI.setflags(write=False)
FI.setflags(write=False)
_INV_R = 1.0 / ZIG_R


# ------------------------------------------------------------------ numpy (reference)
def mix64(z: np.ndarray) -> np.ndarray:
    """SplitMix64 finaliser on uint64 arrays (wrapping arithmetic)."""
    z = np.asarray(z, np.uint64)
    z = (z ^ (z >> np.uint64(30))) * np.uint64(MUL1)
    z = (z ^ (z >> np.uint64(27))) * np.uint64(MUL2)
    return z ^ (z >> np.uint64(31))


def _mix_int(z: int) -> int:
    z &= _M64
    z = ((z ^ (z >> 30)) * MUL1) & _M64
    z = ((z ^ (z >> 27)) * MUL2) & _M64
    return z ^ (z >> 31)


def _mix_gamma(z: np.ndarray) -> np.ndarray:
    """Odd gammas with enough bit transitions (SplittableRandom.mixGamma)."""
    g = mix64(z) | np.uint64(1)
    t = g ^ (g >> np.uint64(1))
    if hasattr(np, "bitwise_count"):
        n = np.bitwise_count(t)
    else:  # numpy < 2
        n = np.array([bin(int(x)).count("1") for x in np.atleast_1d(t)]).reshape(np.shape(t))
    return np.where(n < 24, g ^ np.uint64(0xAAAAAAAAAAAAAAAA), g)


def stream_keys(ss: np.random.SeedSequence, index) -> tuple[np.ndarray, np.ndarray]:
    """``(base, gamma)`` uint64 keys of the streams ``index`` (int or array) of ``ss``."""
    a, b, c = (np.uint64(int(w)) for w in ss.generate_state(3, np.uint64))
    idx = np.asarray(index, np.uint64)
    with np.errstate(over="ignore"):
        h = mix64(b + (idx + np.uint64(1)) * np.uint64(GOLDEN))
        base = mix64(a ^ h)
        gamma = _mix_gamma(c ^ mix64(h + np.uint64(GOLDEN)))
    return base, gamma


def _slow_py(base: int, gamma: int, c: int, idx: int, rabs: int, x: float) -> float:
    """Ziggurat slow path (python ints); mirrors :func:`_zig_slow`."""
    ab = _mix_int(base ^ AUX_SALT)
    j = 0

    def word():
        nonlocal j
        w = _mix_int(ab + gamma * (c * 64 + j + 1))
        j += 1
        return w

    while True:
        if idx == 0:
            while True:
                xx = -_INV_R * math.log1p(-((word() >> 11) * 2.0**-53))
                yy = -math.log1p(-((word() >> 11) * 2.0**-53))
                if yy + yy > xx * xx:
                    return -(ZIG_R + xx) if (rabs >> 8) & 1 else ZIG_R + xx
        if (FI[idx - 1] - FI[idx]) * ((word() >> 11) * 2.0**-53) + FI[idx] < math.exp(-0.5 * x * x):
            return x
        z = word()
        idx = z & 255
        r = z >> 8
        rabs = (r >> 1) & M52
        x = rabs * float(WI[idx])
        if r & 1:
            x = -x
        if rabs < int(KI[idx]):
            return x


def normals(base, gamma, c) -> np.ndarray:
    """Standard normals ``N(stream, c)`` (numpy reference); arguments broadcast.

    ``base``, ``gamma``: uint64 stream keys (:func:`stream_keys`); ``c``: draw counters (>= 0).
    """
    base, gamma, c = np.broadcast_arrays(np.asarray(base, np.uint64), np.asarray(gamma, np.uint64),
                                         np.asarray(c, np.uint64))
    with np.errstate(over="ignore"):
        z = mix64(base + gamma * (c + np.uint64(1)))
    idx = (z & np.uint64(255)).astype(np.intp)
    r = z >> np.uint64(8)
    rabs = (r >> np.uint64(1)) & np.uint64(M52)
    x = rabs.astype(np.float64) * WI[idx]
    x = np.where((r & np.uint64(1)) != 0, -x, x)
    bad = np.flatnonzero((rabs >= KI[idx]).ravel())
    if bad.size:
        xf = x.reshape(-1)
        bf, gf, cf, rf = base.reshape(-1), gamma.reshape(-1), c.reshape(-1), rabs.reshape(-1)
        idf = idx.reshape(-1)
        for i in bad:
            xf[i] = _slow_py(int(bf[i]), int(gf[i]), int(cf[i]), int(idf[i]), int(rf[i]), float(xf[i]))
        x = xf.reshape(x.shape)
    return x
