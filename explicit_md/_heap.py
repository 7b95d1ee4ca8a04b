"""The MD's event queue: a 4-ary min-heap of point indices keyed by their next event time.

Private module (numba). ``hkey[k]`` is the key at heap position k, ``hid[k]`` the point
there and ``hpos[i]`` the position of point i, so a point's key can be changed in place
in O(log N). A 4-ary heap has half the depth of a binary one: fewer unpredictable branches
per sift at N ~ 10^3 - 10^4 points. The smallest key is ``hkey[0]``, its point ``hid[0]``.
"""

from __future__ import annotations

import math

from needlebath._numba import jit

__all__ = ["heap_update", "heap_build", "heap_reset"]

_jit = jit(error_model="python")
#: small or rarely called helpers are inlined into their callers (numba IR) instead of being
#: compiled on their own
_inline = jit(error_model="python", inline="always")


@_jit
def heap_update(hkey, hid, hpos, i, key):
    """Set point i's key and restore the heap order (O(log N))."""
    k = hpos[i]
    n = hkey.shape[0]
    if key < hkey[k]:
        while k > 0:
            parent = (k - 1) >> 2
            if hkey[parent] <= key:
                break
            hkey[k] = hkey[parent]
            hid[k] = hid[parent]
            hpos[hid[k]] = k
            k = parent
    else:
        while True:
            c = 4 * k + 1
            if c >= n:
                break
            best = c
            bk = hkey[c]
            last = min(c + 4, n)
            for j in range(c + 1, last):
                if hkey[j] < bk:
                    bk = hkey[j]
                    best = j
            if bk >= key:
                break
            hkey[k] = bk
            hid[k] = hid[best]
            hpos[hid[k]] = k
            k = best
    hkey[k] = key
    hid[k] = i
    hpos[i] = k


@_inline
def heap_reset(hkey, hid, hpos):
    """Every point keyed +inf, point i at position i (a valid heap)."""
    for i in range(hkey.shape[0]):
        hkey[i] = math.inf
        hid[i] = i
        hpos[i] = i


@_jit
def heap_build(hkey, hid, hpos, keys):
    """Fill the heap with points 0..N-1 keyed ``keys``."""
    heap_reset(hkey, hid, hpos)
    for i in range(keys.shape[0]):
        heap_update(hkey, hid, hpos, i, keys[i])
