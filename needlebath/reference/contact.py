"""Plain reference of the two-body needle-point motion, written from docs/physics.md apart from
:mod:`needlebath._contact`: the signed distance, a brute-force first-contact scan, the
collision rule with the collapse regularisation, and a whole two-body encounter. The MD's
event kernel and the encounter operator are held to it."""

from __future__ import annotations

import math

import numpy as np

__all__ = ["signed_distance", "disk_window", "first_contact_scan", "collide", "collide_regularised",
           "two_body_encounter"]


def signed_distance(p, dv, theta, omega, t):
    """d(t) = (p + dv t) . n(theta + omega t) and lam(t) = (p + dv t) . u(theta + omega t).

    The point's distance from the needle's line (contact: d = 0, eq 1) and its position along
    the axis, u = (cos a, sin a), n = (-sin a, cos a), in free flight. Vectorised over ``t``
    (numpy array), plain numpy.

    Parameters
    ----------
    p : sequence of float
        The point's position relative to the needle's centre at t = 0, shape (2,), in L.
    dv : sequence of float
        The point's velocity relative to the needle's centre, shape (2,), in sqrt(T/M).
    theta : float
        The needle's angle at t = 0 (rad).
    omega : float
        The needle's angular velocity, in sqrt(T/M) / L.
    t : float or array_like
        Times, in L sqrt(M/T).

    Returns
    -------
    tuple of (numpy.ndarray, numpy.ndarray)
        d(t) and lam(t), in L, each of the shape of ``t``.
    """
    t = np.asarray(t, dtype=float)
    a = theta + omega * t
    rx = p[0] + dv[0] * t
    ry = p[1] + dv[1] * t
    return ry * np.cos(a) - rx * np.sin(a), rx * np.cos(a) + ry * np.sin(a)


def disk_window(p, dv, half):
    """[t_in, t_out] of |p + dv t| <= half (None if the line misses the disk).

    Parameters
    ----------
    p : sequence of float
        The point's position relative to the needle's centre, shape (2,), in L.
    dv : sequence of float
        Its velocity relative to the needle's centre, shape (2,), in sqrt(T/M).
    half : float
        The disk's radius, L/2 for the needle's disk.

    Returns
    -------
    tuple of (float, float) or None
        The times of entry and exit, in L sqrt(M/T) (either may be negative); (-inf, inf)
        for a point at rest inside; None when the line misses or only touches the disk.
    """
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

    A root that dips below zero for less than the grid spacing is missed: the tests build
    cases whose contacts the grid resolves.

    Parameters
    ----------
    p, dv : sequence of float
        The point's position (L) and velocity (sqrt(T/M)) relative to the needle's centre
        at t = 0, shape (2,).
    theta : float
        The needle's angle at t = 0 (rad).
    omega : float
        Its angular velocity, in sqrt(T/M) / L.
    side : int
        +1 or -1: the side of the needle the point is on (the sign of d).
    t0, t1 : float
        The time interval scanned, in L sqrt(M/T).
    grid : int
        Number of grid times.
    tol : float
        Width in time at which the bisection stops.

    Returns
    -------
    float or None
        The contact time (t0 when side * d <= 0 there already); None if side * d stays
        positive on the grid.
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
    """The collision rule of docs/physics.md ("Collision rule"), written out plainly (the
    paper's eqs 5-7).

    With n = (-sin theta, cos theta) and g = (v1 - v2) . n + lam omega the normal relative
    velocity of the contact (eq 2), the impulse on the needle along n is
    J = -(1 + alpha) g / (1/m + 1/M + lam^2 / I) (eq 7); the tangential relative velocity is
    unchanged (eq 6).

    Parameters
    ----------
    v1 : sequence of float
        The needle's velocity, shape (2,), in sqrt(T/M).
    omega : float
        Its angular velocity, in sqrt(T/M) / L.
    v2 : sequence of float
        The point's velocity, shape (2,), in sqrt(T/M).
    theta : float
        The needle's angle (rad); its axis is u = (cos theta, sin theta).
    lam : float
        Signed distance of the contact from the needle's centre along u, in L.
    restitution : float
        Normal restitution coefficient alpha.
    m, M : float
        Masses of the point and of the needle.
    inertia : float
        The needle's moment of inertia I, in M L^2.

    Returns
    -------
    tuple of (numpy.ndarray, float, numpy.ndarray)
        The needle's velocity, angular velocity and the point's velocity after the contact.
    """
    n = np.array([-math.sin(theta), math.cos(theta)])
    v1 = np.asarray(v1, dtype=float)
    v2 = np.asarray(v2, dtype=float)
    g = (v1 - v2) @ n + lam * omega
    J = -(1.0 + restitution) * g / (1.0 / m + 1.0 / M + lam ** 2 / inertia)
    return v1 + J * n / M, omega + lam * J / inertia, v2 - J * n / m


def collide_regularised(v1, omega, v2, theta, lam, side, restitution, collapse_speed, m, M, inertia):
    """The collision rule with the MD's regularisation of inelastic collapse, plainly.

    The point is on side ``side`` (+1/-1) of the needle; it approaches at gin = side * g.
    It leaves at gout = alpha gin, raised to v_c when alpha < 1 and alpha gin < v_c (module
    doc of ``explicit_md.md``). The contact is a *hop* (a regularised contact of a
    sustained contact) when it was raised and arrived slower than 2 v_c.

    Parameters
    ----------
    v1 : sequence of float
        The needle's velocity, shape (2,), in sqrt(T/M).
    omega : float
        Its angular velocity, in sqrt(T/M) / L.
    v2 : sequence of float
        The point's velocity, shape (2,), in sqrt(T/M).
    theta : float
        The needle's angle (rad).
    lam : float
        Signed distance of the contact from the needle's centre along its axis, in L.
    side : int
        +1 or -1: the side of the needle the point is on.
    restitution : float
        Normal restitution coefficient alpha.
    collapse_speed : float
        v_c, the smallest normal speed of separation after an inelastic contact, in sqrt(T/M).
    m, M : float
        Masses of the point and of the needle.
    inertia : float
        The needle's moment of inertia I, in M L^2.

    Returns
    -------
    tuple
        (v1', omega', v2', kind, gout): the velocities after the contact, kind
        ``"collision"`` or ``"hop"``, and the normal speed of separation gout, in sqrt(T/M).
    """
    n = np.array([-math.sin(theta), math.cos(theta)])
    v1 = np.asarray(v1, dtype=float)
    v2 = np.asarray(v2, dtype=float)
    g = (v1 - v2) @ n + lam * omega
    gin = side * g
    gout = restitution * gin
    raised = restitution < 1.0 and gout < collapse_speed
    if raised:
        gout = collapse_speed
    # g' = -side gout: an effective restitution gout / gin in the plain rule
    J = -(g + side * gout) / (1.0 / m + 1.0 / M + lam ** 2 / inertia)
    kind = "hop" if raised and gin < 2.0 * collapse_speed else "collision"
    return v1 + J * n / M, omega + lam * J / inertia, v2 - J * n / m, kind, gout


def two_body_encounter(x1, v1, theta, omega, x2, v2, *, restitution, collapse_speed, m, inertia,
                       t_end, M=1.0, half=0.5, grid=200_001):
    """Every contact of one needle and one point moving alone until ``t_end``.

    Plain stepping: free flight, the first contact on a fine grid
    (:func:`first_contact_scan`, restarted 1e-9 after each contact, when the separating
    point is clear of the needle), the rule :func:`collide_regularised`. The point's side
    is read once, when it is inside the disk |r| <= L/2 and cannot change side without a
    contact. Used to hold the kernel's counters to a contact sequence built independently.

    Parameters
    ----------
    x1, v1 : sequence of float
        The needle's centre (L) and velocity (sqrt(T/M)), shape (2,).
    theta : float
        The needle's angle (rad).
    omega : float
        Its angular velocity, in sqrt(T/M) / L.
    x2, v2 : sequence of float
        The point's position (L) and velocity (sqrt(T/M)), shape (2,).
    restitution : float
        Normal restitution coefficient alpha.
    collapse_speed : float
        v_c of the collapse regularisation, in sqrt(T/M).
    m : float
        The point's mass.
    inertia : float
        The needle's moment of inertia I, in M L^2.
    t_end : float
        The time the motion is followed for, in L sqrt(M/T).
    M : float
        The needle's mass.
    half : float
        The needle's half-length L/2.
    grid : int
        Grid times of each first-contact scan.

    Returns
    -------
    (contacts, final)
        ``contacts``: list of (t, lam, kind, gout); ``final``: dict of the needle's
        ``v``, ``omega`` and the point's ``v`` after the last contact.
    """
    x1, v1, x2, v2 = (np.array(a, dtype=float) for a in (x1, v1, x2, v2))
    t = 0.0
    side = None
    out = []
    while t < t_end:
        p = x2 - x1
        dv = v2 - v1
        win = disk_window(p, dv, half)
        if win is None or win[1] <= 0.0:
            break
        t0, t1 = max(win[0], 0.0), min(win[1], t_end - t)
        if t0 >= t1:
            break
        if side is None:
            d, _ = signed_distance(p, dv, theta, omega, t0)
            side = 1 if float(d) > 0 else -1
        tc = first_contact_scan(p, dv, theta, omega, side, t0 + (1e-9 if out else 0.0), t1, grid=grid)
        if tc is None:
            break
        x1, x2, theta = x1 + v1 * tc, x2 + v2 * tc, theta + omega * tc
        t += tc
        u = np.array([math.cos(theta), math.sin(theta)])
        lam = float((x2 - x1) @ u)
        v1, omega, v2, kind, gout = collide_regularised(v1, omega, v2, theta, lam, side, restitution,
                                                        collapse_speed, m, M, inertia)
        out.append((t, lam, kind, gout))
    return out, {"v": v1, "omega": omega, "point_v": v2}
