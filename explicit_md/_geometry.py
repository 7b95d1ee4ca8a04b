"""Straight-line geometry of the MD (numba): when a point moving at constant velocity
meets a circle, a square or a growing disk.

Private module. Every function here is a pure function of positions (L) and velocities
(L per time unit) and returns times; none reads the state arrays. A point moves on the
line p(tau) = p + v tau; with A = |v|^2, b = p.v and c = |p|^2 - r^2 it is inside the
disk |p| < r between the roots of A tau^2 + 2 b tau + c = 0, tau = (-b -+ sqrt(b^2 - A c)) / A.
"""

from __future__ import annotations

import math

from needlebath._numba import jit

__all__ = ["cone_wake", "wall_time", "square_exit", "disk_exit", "chord", "closest2",
           "wall_after"]

INF = math.inf

_jit = jit(error_model="python")
#: small or rarely called helpers are inlined into their callers (numba IR) instead of being
#: compiled on their own
_inline = jit(error_model="python", inline="always")


@_jit
def cone_wake(px, py, vx, vy, rw, c, xn, yn, w, tmax):
    """Earliest tau in [0, tmax] at which |p + v tau| <= rw + c tau and the point lies in
    the square |x|, |y| <= w; inf if never.

    Both are necessary for the point to come within rw of a needle whose speed is at most c
    and whose centre stays in the square |X|, |Y| <= w - rw: the wake-up time of an inactive
    point. (px, py) is the point relative to the needle centre (xn, yn); the square is in
    window coordinates. The first condition is the quadratic
    (|v|^2 - c^2) tau^2 + 2 (p.v - rw c) tau + |p|^2 - rw^2 <= 0; the square is a slab test.
    """
    cq = px * px + py * py - rw * rw
    if cq <= 0.0:
        return 0.0
    a = vx * vx + vy * vy - c * c
    b = px * vx + py * vy - rw * c
    disc = b * b - a * cq
    if disc < 0.0:
        return INF
    sq = math.sqrt(disc)
    den = -b + sq
    if den <= 0.0:
        return INF
    r1 = cq / den
    if a > 0.0:
        r2 = den / a
    else:
        r2 = INF
    # slab test of the square (coordinates relative to the needle centre)
    lo = 0.0
    hi = tmax
    for k in range(2):
        p = px + xn if k == 0 else py + yn
        v = vx if k == 0 else vy
        if v == 0.0:
            if p < -w or p > w:
                return INF
        else:
            ta = (-w - p) / v
            tb = (w - p) / v
            if ta > tb:
                ta, tb = tb, ta
            if ta > lo:
                lo = ta
            if tb < hi:
                hi = tb
    if r1 > lo:
        lo = r1
    if r2 < hi:
        hi = r2
    if lo > hi:
        return INF
    return lo


@_jit
def wall_time(x, y, vx, vy, hb):
    """Time to the next wall of the square [-hb, hb]^2 and which (0: x-wall, 1: y-wall)."""
    tx = INF
    ty = INF
    if vx > 0.0:
        tx = (hb - x) / vx
    elif vx < 0.0:
        tx = (-hb - x) / vx
    if vy > 0.0:
        ty = (hb - y) / vy
    elif vy < 0.0:
        ty = (-hb - y) / vy
    if tx < 0.0:
        tx = 0.0
    if ty < 0.0:
        ty = 0.0
    if tx <= ty:
        return tx, 0
    return ty, 1


@_inline
def square_exit(x, y, vx, vy, w):
    """Time after which (x, y) moving at (vx, vy) leaves the square |x|, |y| <= w (0 if it
    is outside and leaving, inf if it is at rest)."""
    tau = INF
    for k in range(2):
        p = x if k == 0 else y
        v = vx if k == 0 else vy
        if v > 0.0:
            tk = (w - p) / v
        elif v < 0.0:
            tk = (-w - p) / v
        else:
            tk = INF
        if tk < tau:
            tau = tk
    if tau < 0.0:
        tau = 0.0
    return tau


@_inline
def disk_exit(x, y, vx, vy, r):
    """Time after which (x, y) moving at (vx, vy) leaves the disk |p| < r about the origin
    (0 if it is outside and leaving, inf if it is at rest)."""
    A = vx * vx + vy * vy
    if A == 0.0:
        return INF
    b = x * vx + y * vy
    c = x * x + y * y - r * r
    disc = b * b - A * c
    if disc < 0.0:
        disc = 0.0
    tau = (-b + math.sqrt(disc)) / A
    return tau if tau > 0.0 else 0.0


@_inline
def chord(x, y, vx, vy, cx, cy, R, t):
    """Times (tin, tout) at which the line p(tau) = (x, y) + v (tau - t) enters and leaves
    the disk |p - c| < R; (inf, inf) if it misses, (-inf, inf) if it is at rest inside."""
    dx = x - cx
    dy = y - cy
    A = vx * vx + vy * vy
    c = dx * dx + dy * dy - R * R
    if A == 0.0:
        if c < 0.0:
            return -INF, INF
        return INF, INF
    b = dx * vx + dy * vy
    disc = b * b - A * c
    if disc <= 0.0:
        return INF, INF
    sq = math.sqrt(disc)
    return t + (-b - sq) / A, t + (-b + sq) / A


@_inline
def closest2(x, y, vx, vy, v2, cx, cy, lo, hi):
    """Squared smallest distance from (cx, cy) of the path (x, y) + v s, s in [lo, hi]
    (v2 = |v|^2)."""
    dx = x - cx
    dy = y - cy
    s = -(dx * vx + dy * vy) / v2 if v2 > 0.0 else 0.0
    if s < lo:
        s = lo
    elif s > hi:
        s = hi
    qx = dx + vx * s
    qy = dy + vy * s
    return qx * qx + qy * qy


@_inline
def wall_after(x, y, vx, vy, t, tau, cx, cy, hb):
    """Time at which the line through (x, y) at time t reaches the wall of the window of
    half-side hb around c, from its position at time tau."""
    px = x + vx * (tau - t) - cx
    py = y + vy * (tau - t) - cy
    tw, wid = wall_time(px, py, vx, vy, hb)
    return tau + tw
