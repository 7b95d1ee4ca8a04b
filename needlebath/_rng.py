"""The one random generator of needlebath's kernels: xoshiro256** (Blackman & Vigna 2018),
its seeding, ziggurat normal and exponential variates, the Box-Muller normal of the MD,
and the same generator in plain Python.

Shared by the DSMC (:mod:`needlebath.dsmc`, both collision operators) and the explicit MD
(:mod:`needlebath.explicit_md`).

Why our own generator: the numba kernels run without the GIL inside threads, and each
replica must draw its own reproducible stream. Replica i of every method is seeded from
``numpy.random.SeedSequence(seed).spawn(replicas)[i]`` (:func:`replica_streams`), so its
numbers do not depend on how many workers ran it; its starting needle is drawn from the
same stream (:func:`maxwellian_start`). The plain-Python twin (:class:`PyXoshiro`) draws the bit-identical
stream, which lets the plain reference DSMC be checked against the kernel step by step.

A generator state is a ``numpy.uint64`` array of the four xoshiro words. Normal and
exponential variates come from ziggurats (Marsaglia & Tsang, J. Stat. Softw. 5, 2000) with
256 equal-area layers: one 64-bit draw gives the layer (low 8 bits), the sign (bit 8) and
the abscissa (top 53 bits); fewer than 2 % of draws need a logarithm or exponential.
"""

from __future__ import annotations

import math

import numpy as np

from needlebath._numba import jit

__all__ = ["replica_streams", "streams_of", "seed_states", "maxwellian_start", "PyXoshiro", "STATE_WORDS",
           "next_u64", "uniform", "uniform_open", "exponential", "normal", "normal_box_muller"]

#: Length of a generator state array (the 4 xoshiro words).
STATE_WORDS = 4
_MASK = (1 << 64) - 1
_TWO_M53 = 2.0 ** -53


def streams_of(seq: np.random.SeedSequence, streams: int = 1) -> np.ndarray:
    """``streams`` generator states drawn from one SeedSequence, shape (streams, 4), uint64:
    the words of ``seq.generate_state(4 streams)`` in order (so stream 0 does not depend on
    how many streams are drawn)."""
    words = seq.generate_state(STATE_WORDS * streams, dtype=np.uint64).reshape(streams, STATE_WORDS)
    for w in words:
        if not w.any():  # the all-zero state is the one fixed point of xoshiro
            w[0] = np.uint64(0x9E3779B97F4A7C15)
    return words


def replica_streams(seed: int, replicas: int, streams: int = 1) -> np.ndarray:
    """The generator states of every replica of a run, shape (replicas, streams, 4), uint64.

    Replica i's streams come from ``SeedSequence(seed).spawn(replicas)[i]``
    (:func:`streams_of`), so its numbers depend on the root seed and i alone, never on the
    number of workers. Every method seeds its replicas here: the DSMC one stream, the MD
    two (the dynamics, and the Monte Carlo of its bath profile).
    """
    return np.stack([streams_of(child, streams) for child in np.random.SeedSequence(seed).spawn(replicas)])


def seed_states(seed: int, replicas: int) -> np.ndarray:
    """One generator state per replica, shape (replicas, 4): stream 0 of :func:`replica_streams`."""
    return replica_streams(seed, replicas, 1)[:, 0].copy()


def maxwellian_start(state, temperature, mass, inertia, gamma_T, gamma_R):
    """A needle drawn from the Maxwellian at (gamma_T, gamma_R) with a uniform orientation,
    from the generator state ``state`` (advanced in place, plain Python: called once per
    replica). Returns (vx, vy, omega, theta); velocities ~ N(0, gamma_T T/M) per component,
    omega ~ N(0, gamma_R T/I), theta uniform in [0, 2 pi)."""
    py = PyXoshiro(state)
    sv = math.sqrt(gamma_T * temperature / mass)
    vx = sv * py.normal()
    vy = sv * py.normal()
    omega = math.sqrt(gamma_R * temperature / inertia) * py.normal()
    theta = 2.0 * math.pi * py.uniform()
    state[:4] = np.array(py.s, dtype=np.uint64)
    return vx, vy, omega, theta


def _ziggurat(f, finv, r, v, layers=256):
    """Layer edges X (decreasing, X[0] = v/f(r) for the base strip with its tail,
    X[1] = r, X[layers] = 0) and F = f(X) of a ziggurat of ``layers`` equal-area layers."""
    x = np.zeros(layers + 1)
    x[0] = v / f(r)
    x[1] = r
    for i in range(2, layers):
        x[i] = finv(f(x[i - 1]) + v / x[i - 1])
    x[layers] = 0.0
    fx = np.array([f(t) for t in x])
    fx[0] = 0.0  # unused: layer 0 is handled by the "x < X[1]" test and the tail
    return x, fx


def _normal_tables():
    # one-sided f(x) = exp(-x^2/2), 256 layers: r from Marsaglia & Tsang (2000); v is the
    # layer area r f(r) + int_r^inf f, so that the last edge closes at x = 0
    r = 3.6541528853610088
    v = r * math.exp(-0.5 * r * r) + math.sqrt(math.pi / 2) * math.erfc(r / math.sqrt(2.0))
    return (r,) + _ziggurat(lambda t: math.exp(-0.5 * t * t),
                            lambda y: math.sqrt(-2.0 * math.log(min(y, 1.0))), r, v)


def _exp_tables():
    r = 7.69711747013104972
    v = r * math.exp(-r) + math.exp(-r)
    return (r,) + _ziggurat(lambda t: math.exp(-t), lambda y: -math.log(min(y, 1.0)), r, v)


_NORM_R, _NORM_X, _NORM_F = _normal_tables()
_EXP_R, _EXP_X, _EXP_F = _exp_tables()

# --- numba versions (compiled once, linked into the kernels) --------------------------

_U5 = np.uint64(5)
_U9 = np.uint64(9)
_U7 = np.uint64(7)
_U57 = np.uint64(57)
_U17 = np.uint64(17)
_U45 = np.uint64(45)
_U19 = np.uint64(19)
_U11 = np.uint64(11)
_U1 = np.uint64(1)
_U255 = np.uint64(255)
_U256 = np.uint64(256)


@jit()
def next_u64(s):
    """xoshiro256** step on the state array ``s`` (modified in place)."""
    s0 = s[0]
    s1 = s[1]
    s2 = s[2]
    s3 = s[3]
    x = s1 * _U5
    result = ((x << _U7) | (x >> _U57)) * _U9
    t = s1 << _U17
    s2 ^= s0
    s3 ^= s1
    s1 ^= s2
    s0 ^= s3
    s2 ^= t
    s3 = (s3 << _U45) | (s3 >> _U19)
    s[0] = s0
    s[1] = s1
    s[2] = s2
    s[3] = s3
    return result


@jit()
def uniform(s):
    """Uniform on [0, 1) with 53 random bits."""
    return float(next_u64(s) >> _U11) * _TWO_M53


@jit()
def uniform_open(s):
    """Uniform on (0, 1] (safe inside a logarithm)."""
    return float((next_u64(s) >> _U11) + _U1) * _TWO_M53


@jit()
def exponential(s):
    """Standard exponential variate (ziggurat, 256 layers; tail by memorylessness)."""
    extra = 0.0
    while True:
        bits = next_u64(s)
        i = int(bits & _U255)
        x = float(bits >> _U11) * _TWO_M53 * _EXP_X[i]
        if x < _EXP_X[i + 1]:
            return extra + x
        if i == 0:  # the tail beyond R is R + Exp(1)
            extra += _EXP_R
            continue
        if _EXP_F[i] + uniform(s) * (_EXP_F[i + 1] - _EXP_F[i]) < math.exp(-x):
            return extra + x


@jit()
def normal(s):
    """Standard normal variate (ziggurat, 256 layers per sign; Marsaglia tail)."""
    while True:
        bits = next_u64(s)
        i = int(bits & _U255)
        sign = 1.0 if (bits & _U256) else -1.0
        x = float(bits >> _U11) * _TWO_M53 * _NORM_X[i]
        if x < _NORM_X[i + 1]:
            return sign * x
        if i == 0:
            while True:
                a = -math.log(uniform_open(s)) / _NORM_R
                b = -math.log(uniform_open(s))
                if 2.0 * b >= a * a:
                    return sign * (_NORM_R + a)
        if _NORM_F[i] + uniform(s) * (_NORM_F[i + 1] - _NORM_F[i]) < math.exp(-0.5 * x * x):
            return sign * x


@jit()
def normal_box_muller(s):
    """Standard normal variate by Box-Muller from two uniforms on (0, 1] (two 64-bit draws,
    the cosine branch only). The MD's normal variate: its trajectories are defined by it."""
    u1 = uniform_open(s)
    u2 = uniform_open(s)
    return math.sqrt(-2.0 * math.log(u1)) * math.cos(2.0 * math.pi * u2)


# --- plain Python twin ---------------------------------------------------------------

class PyXoshiro:
    """The same stream as the numba functions above, in plain Python (slow; for tests)."""

    def __init__(self, state):
        st = [int(w) for w in state]
        self.s = st[:4]

    def next_u64(self) -> int:
        s = self.s
        x = (s[1] * 5) & _MASK
        result = ((((x << 7) | (x >> 57)) & _MASK) * 9) & _MASK
        t = (s[1] << 17) & _MASK
        s[2] ^= s[0]
        s[3] ^= s[1]
        s[1] ^= s[2]
        s[0] ^= s[3]
        s[2] ^= t
        s[3] = ((s[3] << 45) | (s[3] >> 19)) & _MASK
        return result

    def uniform(self) -> float:
        return float(self.next_u64() >> 11) * _TWO_M53

    def uniform_open(self) -> float:
        return float((self.next_u64() >> 11) + 1) * _TWO_M53

    def exponential(self) -> float:
        extra = 0.0
        while True:
            bits = self.next_u64()
            i = bits & 255
            x = float(bits >> 11) * _TWO_M53 * float(_EXP_X[i])
            if x < _EXP_X[i + 1]:
                return extra + x
            if i == 0:
                extra += _EXP_R
                continue
            if _EXP_F[i] + self.uniform() * (_EXP_F[i + 1] - _EXP_F[i]) < math.exp(-x):
                return extra + x

    def normal(self) -> float:
        while True:
            bits = self.next_u64()
            i = bits & 255
            sign = 1.0 if bits & 256 else -1.0
            x = float(bits >> 11) * _TWO_M53 * float(_NORM_X[i])
            if x < _NORM_X[i + 1]:
                return sign * x
            if i == 0:
                while True:
                    a = -math.log(self.uniform_open()) / _NORM_R
                    b = -math.log(self.uniform_open())
                    if 2.0 * b >= a * a:
                        return sign * (_NORM_R + a)
            if _NORM_F[i] + self.uniform() * (_NORM_F[i + 1] - _NORM_F[i]) < math.exp(-0.5 * x * x):
                return sign * x

    def normal_box_muller(self) -> float:
        u1 = self.uniform_open()
        u2 = self.uniform_open()
        return math.sqrt(-2.0 * math.log(u1)) * math.cos(2.0 * math.pi * u2)
