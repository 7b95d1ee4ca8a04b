"""Slow, plain reference implementations that the tests hold the numba kernels against.

Nothing here is used by :func:`explicit_md.run`.
"""

from __future__ import annotations

import math

import numpy as np

__all__ = ["signed_distance", "disk_window", "first_contact_scan", "collide"]


def signed_distance(p, dv, theta, omega, t):
    """d(t) = (p + dv t) . n(theta + omega t) and lam(t) = (p + dv t) . u(theta + omega t).

    Vectorised over ``t`` (numpy array), plain numpy.
    """
    t = np.asarray(t, dtype=float)
    a = theta + omega * t
    rx = p[0] + dv[0] * t
    ry = p[1] + dv[1] * t
    return ry * np.cos(a) - rx * np.sin(a), rx * np.cos(a) + ry * np.sin(a)


def disk_window(p, dv, half):
    """[t_in, t_out] of |p + dv t| <= half (None if the line misses the disk)."""
    A = dv[0] ** 2 + dv[1] ** 2
    b = p[0] * dv[0] + p[1] * dv[1]
    c = p[0] ** 2 + p[1] ** 2 - half ** 2
    if A == 0.0:
        return (-math.inf, math.inf) if c <= 0 else None
    disc = b * b - A * c
    if disc <= 0:
        return None
    s = math.sqrt(disc)
    return (-b - s) / A, (-b + s) / A


def first_contact_scan(p, dv, theta, omega, side, t0, t1, *, grid=200_001, tol=1e-13):
    """First t in [t0, t1] where side * d(t) reaches zero, by a fine grid scan and bisection.

    Returns None if side * d stays positive on the grid. A root that dips below zero
    for less than the grid spacing is missed: the tests build cases whose contacts the
    grid resolves.
    """
    t = np.linspace(t0, t1, grid)
    d, _ = signed_distance(p, dv, theta, omega, t)
    f = side * d
    neg = np.nonzero(f <= 0.0)[0]
    if len(neg) == 0:
        return None
    k = neg[0]
    if k == 0:
        return t0
    lo, hi = t[k - 1], t[k]
    for _ in range(200):
        mid = 0.5 * (lo + hi)
        dm, _ = signed_distance(p, dv, theta, omega, mid)
        if side * dm > 0:
            lo = mid
        else:
            hi = mid
        if hi - lo < tol:
            break
    return 0.5 * (lo + hi)


def collide(v1, omega, v2, theta, lam, restitution, m, M, inertia):
    """The collision rule of PHYSICS.md, written out plainly.

    Returns the needle's velocity, angular velocity and the point's velocity after the
    contact at signed distance ``lam`` along the axis u = (cos theta, sin theta).
    """
    n = np.array([-math.sin(theta), math.cos(theta)])
    v1 = np.asarray(v1, dtype=float)
    v2 = np.asarray(v2, dtype=float)
    g = (v1 - v2) @ n + lam * omega
    J = -(1.0 + restitution) * g / (1.0 / m + 1.0 / M + lam ** 2 / inertia)
    return v1 + J * n / M, omega + lam * J / inertia, v2 - J * n / m
