"""Fresh bath points entering the needle's disk: the arrival process that both the dilute
encounter operator and the MD's needle-disk bath draw from (numba).

The disk of radius L/2 around the needle centre (the needle is its diameter) moves at the
needle's velocity V during a free flight. Points of an equilibrium bath (density n,
Maxwellian phi(u) at T, thermal speed sd = sqrt(T/m) per component) cross into it at the
rate n L |u - V| phi(u) d^2u: whatever the direction of the relative velocity w = u - V,
the disk's cross-section is its diameter L, and the impact parameter b (the signed distance
of the point's relative line from the centre) is uniform on [-L/2, L/2] (docs/physics.md, "The
dilute limit is an encounter operator").

Exact thinning (Lewis-Shedler): |u - V| <= |V| + |u|, so candidates arrive at the constant
rate n L (|V| + E|u|), E|u| = sd sqrt(pi/2), with u from the mixture ~ (|V| + |u|) phi(u)
(weight |V|: the Maxwellian; weight E|u|: density ~ |u| phi(u), i.e. speed sd chi_3 and a
uniform direction), each accepted with probability |u - V| / (|V| + |u|). The bound holds
over the whole flight, so the wait to the next accepted entry is drawn at once, and drawn
again (the process is memoryless) whenever V changes.

* :func:`entry_candidate`: one velocity from the mixture.
* :func:`next_entry`: the wait to the next accepted entry and the entering point's velocity.
* :func:`entry_point`: where on the rim a point with relative velocity w and impact
  parameter b enters.
"""

from __future__ import annotations

import math

from needlebath._numba import jit
from needlebath._rng import exponential, normal, uniform

__all__ = ["entry_candidate", "next_entry", "entry_point", "MAX_CANDIDATES", "mean_speed"]

#: Thinning candidates drawn for one entry before :func:`next_entry` gives up (a
#: non-finite or absurd state).
MAX_CANDIDATES = 10**8
_TWO_PI = 2.0 * math.pi
_SQRT_HALF_PI = math.sqrt(0.5 * math.pi)


@jit(inline="always")
def mean_speed(sd):
    """E|u| = sd sqrt(pi/2) of a two-dimensional Maxwellian with sd per component."""
    return sd * _SQRT_HALF_PI


@jit(inline="always")
def entry_candidate(speed, sd, mean_u, rng):
    """A point velocity from the mixture ~ (|V| + |u|) phi(u), speed = |V|, mean_u = E|u|:
    with weight |V| the Maxwellian, with weight E|u| the density ~ |u| phi(u) (speed
    sd chi_3, direction uniform). Returns (ux, uy, |u|)."""
    if uniform(rng) * (speed + mean_u) < speed:
        ux = sd * normal(rng)
        uy = sd * normal(rng)
        return ux, uy, math.sqrt(ux * ux + uy * uy)
    a = normal(rng)
    c = normal(rng)
    d = normal(rng)
    u = sd * math.sqrt(a * a + c * c + d * d)
    phi = _TWO_PI * uniform(rng)
    return u * math.cos(phi), u * math.sin(phi), u


@jit(inline="always")
def next_entry(vx, vy, n, sd, mean_u, rng):
    """Wait to the next entry into the disk of a needle moving at (vx, vy), by thinning at
    the constant rate n L (|V| + E|u|) (L = 1).

    Returns (wait, ux, uy, candidates): the wait (time units) and the entering point's
    velocity; wait is NaN when it cannot be drawn (non-finite state), candidates < 0 when
    more than MAX_CANDIDATES were needed."""
    speed = math.sqrt(vx * vx + vy * vy)
    inv_rate = 1.0 / (n * (speed + mean_u))
    if not inv_rate < math.inf:
        return math.nan, 0.0, 0.0, 0
    wait = 0.0
    cand = 0
    while True:
        cand += 1
        if cand > MAX_CANDIDATES:
            return math.nan, 0.0, 0.0, -cand
        wait += exponential(rng) * inv_rate
        ux, uy, u = entry_candidate(speed, sd, mean_u, rng)
        rx = ux - vx
        ry = uy - vy
        if uniform(rng) * (speed + u) < math.sqrt(rx * rx + ry * ry):
            return wait, ux, uy, cand


@jit(inline="always")
def entry_point(wx, wy, b, half):
    """Position, relative to the disk's centre, at which a point with relative velocity
    (wx, wy) (not zero) and impact parameter b (|b| <= half, L units) crosses into the
    disk of radius half: b along the normal (-w_y, w_x)/|w| and -sqrt(half^2 - b^2) along
    w/|w|."""
    w = math.sqrt(wx * wx + wy * wy)
    ex = wx / w
    ey = wy / w
    a = math.sqrt(max(half * half - b * b, 0.0))
    return -a * ex - b * ey, -a * ey + b * ex
