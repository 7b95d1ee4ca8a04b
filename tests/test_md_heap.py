"""The kernel's 4-ary event heap against a plain reference (Python's sorted keys)."""

import numpy as np

from needlebath.explicit_md import _heap as H


def test_heap_random_updates_match_reference():
    rng = np.random.default_rng(3)
    for n in (1, 2, 5, 17, 300):
        keys = rng.uniform(0, 10, n)
        keys[rng.random(n) < 0.1] = np.inf
        hkey = np.empty(n)
        hid = np.empty(n, np.int64)
        hpos = np.empty(n, np.int64)
        H.heap_build(hkey, hid, hpos, keys.copy())
        ref = keys.copy()
        for _ in range(3000):
            i = int(rng.integers(n))
            key = np.inf if rng.random() < 0.05 else float(rng.uniform(-5, 15))
            H.heap_update(hkey, hid, hpos, i, key)
            ref[i] = key
            assert hkey[0] == ref.min()
            assert ref[hid[0]] == ref.min()
        np.testing.assert_array_equal(hid[hpos], np.arange(n))
        np.testing.assert_array_equal(np.sort(hkey), np.sort(ref))
        parents = (np.arange(1, n) - 1) // 4
        assert np.all(hkey[parents] <= hkey[1:])
