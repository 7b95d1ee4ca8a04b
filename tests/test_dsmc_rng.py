"""The DSMC's generator: numba and plain-Python streams agree bit for bit, the ziggurat
normal and exponential have the right distributions, seeding follows SeedSequence.spawn."""

import math

import numba
import numpy as np
import pytest
from scipy import stats

from needlebath._rng import PyXoshiro, exponential, next_u64, normal, seed_states, uniform


@numba.njit
def _draw(s, kinds):
    out = np.empty(kinds.size)
    for i in range(kinds.size):
        k = kinds[i]
        if k == 0:
            out[i] = uniform(s)
        elif k == 1:
            out[i] = normal(s)
        else:
            out[i] = exponential(s)
    return out


@numba.njit
def _raw(s, n):
    out = np.empty(n, dtype=np.uint64)
    for i in range(n):
        out[i] = next_u64(s)
    return out


def test_xoshiro256starstar_reference_values():
    # first outputs of xoshiro256** from state (1, 2, 3, 4), computed by hand from the
    # published C code (Blackman & Vigna): result = rotl(s1 * 5, 7) * 9
    s = np.array([1, 2, 3, 4], dtype=np.uint64)
    out = _raw(s, 6)
    assert int(out[0]) == 11520  # rotl(10, 7) * 9 = 1280 * 9
    # outputs 2-6: the published test vector of xoshiro256** from the seed words (1, 2, 3, 4)
    # (as used by the rand_xoshiro crate's reference test)
    assert [int(x) for x in out[1:]] == [0, 1509978240, 1215971899390074240, 1216172134540287360,
                                         607988272756665600]
    py = PyXoshiro([1, 2, 3, 4])
    assert [py.next_u64() for _ in range(6)] == [int(x) for x in out]


def test_numba_and_python_streams_identical():
    state = seed_states(7, 1)[0]
    kinds = np.random.default_rng(0).integers(0, 3, 5000)
    a = _draw(state.copy(), kinds)
    py = PyXoshiro(state)
    b = [(py.uniform, py.normal, py.exponential)[k]() for k in kinds]
    assert np.array_equal(a, np.array(b))


@pytest.mark.parametrize("kind,dist", [(1, "norm"), (2, "expon")])
def test_ziggurat_distributions(kind, dist):
    s = seed_states(11, 1)[0].copy()
    x = _draw(s, np.full(400_000, kind))
    # KS at a fixed seed: a wrong ziggurat table gives p ~ 0 at this size
    assert stats.kstest(x, dist).pvalue > 1e-3
    # tails (beyond the ziggurat's base strip): counts within 5 sigma of Poisson
    edge, p = (3.7, 2 * stats.norm.sf(3.7)) if kind == 1 else (7.8, math.exp(-7.8))
    tail = np.abs(x) > edge
    expect = p * x.size
    assert abs(tail.sum() - expect) <= 5 * math.sqrt(expect)  # k = 5


def test_seed_states_follow_seedsequence_spawn():
    st = seed_states(42, 3)
    for i, child in enumerate(np.random.SeedSequence(42).spawn(3)):
        assert np.array_equal(st[i], child.generate_state(4, dtype=np.uint64))
    assert np.array_equal(seed_states(42, 5)[:3], st)  # replica i does not depend on R
    assert len({tuple(r) for r in st}) == 3
